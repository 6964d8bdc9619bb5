//! The README's identification accuracy table: the synthetic cases of
//! `identify.rs` (same generators, seeds and grids) identified by the
//! solver, each against its truth, and the table in the README against
//! what the solver finds today.
//!
//! `cargo test --test api accuracy -- --nocapture` prints the table.

use vibration_service::solver::Deadline;
use vibration_service::solver::identify::{free_decay, frf, half_power};
use vibration_service::solver::linalg::C64;
use vibration_service::solver::signal::Signal;

use crate::synthetic;

/// (found, true) for ωn, then for ζ.
type Found = ((f64, f64), (f64, f64));

/// One row: the case, its noise, and what was found; why, where the
/// identification failed.
struct Row {
    case: String,
    noise: f64,
    found: Result<Found, String>,
}

impl Row {
    /// The row as the README prints it.
    fn markdown(&self) -> String {
        let err = |got: f64, want: f64| format!("{:.3} %", 100.0 * (got / want - 1.0).abs());
        match &self.found {
            Ok((wn, zeta)) => format!(
                "| {} | {}% | {:.5} ({}) | {:.5} ({}) |",
                self.case,
                self.noise * 100.0,
                wn.0,
                err(wn.0, wn.1),
                zeta.0,
                err(zeta.0, zeta.1)
            ),
            Err(e) => format!(
                "| {} | {}% | failed: {e} | |",
                self.case,
                self.noise * 100.0
            ),
        }
    }
}

fn decay_rows(rows: &mut Vec<Row>) {
    for zeta in [0.005, 0.02, 0.1] {
        for noise in [0.01, 0.05] {
            let (fs, x) = synthetic::decay(10.0, zeta, 0.3, noise, 42);
            let s = Signal {
                t0: 0.0,
                dt: 1.0 / fs,
                values: x,
            };
            rows.push(Row {
                case: format!("free decay, ωn = 10, ζ = {zeta}, offset 0.3"),
                noise,
                found: free_decay::from_signal(&s, &Deadline::none())
                    .map(|d| ((d.omega_n, 10.0), (d.zeta, zeta)))
                    .map_err(|e| e.to_string()),
            });
        }
    }
}

fn half_power_rows(rows: &mut Vec<Row>) {
    let w: Vec<f64> = (1..=600).map(|i| i as f64 * 0.06).collect();
    for zeta in [0.05, 0.3] {
        for noise in [0.0, 0.01] {
            let x = synthetic::amplitude_curve(20.0, zeta, 0.01, &w, noise, 3);
            let case = format!("half-power curve, ωn = 20, ζ = {zeta}");
            let h = match half_power::analyse(&w, &x, &Deadline::none()) {
                Ok(h) => h,
                Err(e) => {
                    rows.push(Row {
                        case,
                        noise,
                        found: Err(e.to_string()),
                    });
                    continue;
                }
            };
            let mut push = |how: &str, wn: f64, z: f64| {
                rows.push(Row {
                    case: format!("{case}: {how}"),
                    noise,
                    found: Ok(((wn, 20.0), (z, zeta))),
                })
            };
            push("least-squares fit", h.fit.0, h.fit.1);
            if let Some((ew, ez)) = h.exact {
                push("exact half-power inversion", ew, ez);
            }
            if let Some((a, b)) = h.band {
                push("half-power rule", h.peak.0, (b - a) / (2.0 * h.peak.0));
            }
        }
    }
}

fn frf_rows(rows: &mut Vec<Row>) {
    let w: Vec<f64> = (1..=1500).map(|i| i as f64 * 0.0016).collect();
    let noise = 0.02;
    for n in [3, 5] {
        let data = synthetic::chain_frf(n, 0.01, 0.01, &w, noise, 17);
        let h: Vec<Vec<C64>> = data
            .iter()
            .map(|(re, im)| re.iter().zip(im).map(|(&a, &b)| C64::new(a, b)).collect())
            .collect();
        let truth = synthetic::chain_modes(n, 0.01, 0.01);
        let case = |i: usize| format!("FRF, {n}-DOF chain, Rayleigh damping, mode {i}");
        match frf::identify(&w, &h, &frf::Choice::Auto, None, &Deadline::none()) {
            Ok(id) if id.modes.len() == n => {
                for (i, (m, &(wn, z))) in id.modes.iter().zip(&truth).enumerate() {
                    rows.push(Row {
                        case: case(i + 1),
                        noise,
                        found: Ok(((m.omega_n, wn), (m.zeta, z))),
                    });
                }
            }
            Ok(id) => rows.push(Row {
                case: case(0),
                noise,
                found: Err(format!("{} modes found of {n}", id.modes.len())),
            }),
            Err(e) => rows.push(Row {
                case: case(0),
                noise,
                found: Err(e.to_string()),
            }),
        }
    }
}

/// The table's rows in the README, between its header and the first line
/// that is not a row.
fn readme_rows() -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    readme
        .lines()
        .skip_while(|l| !l.starts_with("| case | noise | ωn found (error) | ζ found (error) |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(str::to_owned)
        .collect()
}

#[test]
fn the_readme_accuracy_table_is_what_the_solver_finds() {
    let mut rows = Vec::new();
    decay_rows(&mut rows);
    half_power_rows(&mut rows);
    frf_rows(&mut rows);
    let table: Vec<String> = rows.iter().map(Row::markdown).collect();
    println!("| case | noise | ωn found (error) | ζ found (error) |");
    println!("| --- | --- | --- | --- |");
    for line in &table {
        println!("{line}");
    }
    assert!(
        rows.iter().all(|r| r.found.is_ok()),
        "an identification failed:\n{}",
        table.join("\n")
    );
    let readme = readme_rows();
    let stale: Vec<String> = table
        .iter()
        .zip(&readme)
        .filter(|(got, doc)| got != doc)
        .map(|(got, doc)| format!("  README: {doc}\n  solver: {got}"))
        .collect();
    assert!(
        stale.is_empty() && readme.len() == table.len(),
        "the README's accuracy table ({} rows) is not what the solver finds ({} rows):\n{}\n\
         the whole table, to paste into the README:\n{}",
        readme.len(),
        table.len(),
        stale.join("\n"),
        table.join("\n")
    );
}
