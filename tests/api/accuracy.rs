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
        match frf::identify(&w, &h, &frf::Settings::default(), &Deadline::none()) {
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

/// Issue 23's goal for the refined poles: on 3- and 5-DOF chains with 2 %
/// complex noise, ζ within 5 % and ωn within 0.1 % for every seed; never
/// worse overall than the diagram's poles; and each error within 4 of the
/// fit's own standard deviations.
#[test]
fn refined_poles_meet_the_goal_and_their_uncertainty_covers_the_error() {
    let w: Vec<f64> = (1..=400).map(|i| i as f64 * 0.006).collect();
    for n in [3, 5] {
        let truth = synthetic::chain_modes(n, 0.01, 0.01);
        let mut worst = [0.0f64; 2]; // ζ error: diagram, refined
        let mut chi2 = (0.0, 0.0); // Σ (error/sd)² over ωn and ζ, and the count
        for seed in 0..8u64 {
            let data = synthetic::chain_frf(n, 0.01, 0.01, &w, 0.02, seed);
            let h: Vec<Vec<C64>> = data
                .iter()
                .map(|(re, im)| re.iter().zip(im).map(|(&a, &b)| C64::new(a, b)).collect())
                .collect();
            for (j, refine) in [false, true].into_iter().enumerate() {
                let settings = frf::Settings {
                    choice: frf::Choice::Count(n),
                    refine,
                    ..Default::default()
                };
                let id = frf::identify(&w, &h, &settings, &Deadline::none()).unwrap();
                assert_eq!(id.modes.len(), n, "{n}-DOF chain, seed {seed}");
                for (i, (m, &(wn, z))) in id.modes.iter().zip(&truth).enumerate() {
                    let case = format!("{n}-DOF chain, seed {seed}, mode {i}, refine {refine}");
                    let (ew, ez) = ((m.omega_n - wn).abs(), (m.zeta - z).abs());
                    worst[j] = worst[j].max(ez / z);
                    if !refine {
                        assert_eq!((m.omega_n_sd, m.zeta_sd), (None, None), "{case}");
                        continue;
                    }
                    assert!(ew < 1e-3 * wn, "{case}: ωn {} vs {wn}", m.omega_n);
                    assert!(ez < 0.05 * z, "{case}: ζ {} vs {z}", m.zeta);
                    let (sw, sz) = (m.omega_n_sd.unwrap(), m.zeta_sd.unwrap());
                    assert!(ew < 4.0 * sw && ez < 4.0 * sz, "{case}: {m:?}");
                    chi2.0 += (ew / sw).powi(2) + (ez / sz).powi(2);
                    chi2.1 += 2.0;
                }
            }
        }
        // the standard deviations are the errors' scale, not just a bound
        let mean = chi2.0 / chi2.1;
        assert!(
            (0.25..4.0).contains(&mean),
            "{n}-DOF: mean (error/sd)² {mean}"
        );
        assert!(
            worst[1] <= worst[0],
            "{n}-DOF: worst ζ error refined {} against the diagram's {}",
            worst[1],
            worst[0]
        );
    }
}
