//! Prints the README's identification accuracy table: the synthetic cases of
//! `tests/api/identify.rs` (same generators, seeds and grids), identified by
//! the solver, each against its truth.
//!
//! `cargo run --release --example accuracy`

#[path = "../tests/api/synthetic.rs"]
mod synthetic;

use vibration_service::solver::Deadline;
use vibration_service::solver::identify::{free_decay, frf, half_power};
use vibration_service::solver::linalg::C64;
use vibration_service::solver::signal::Signal;

fn err(got: f64, want: f64) -> String {
    format!("{:.3} %", 100.0 * (got / want - 1.0).abs())
}

fn row(case: &str, noise: f64, wn: (f64, f64), zeta: (f64, f64)) {
    println!(
        "| {case} | {}% | {:.5} ({}) | {:.5} ({}) |",
        noise * 100.0,
        wn.0,
        err(wn.0, wn.1),
        zeta.0,
        err(zeta.0, zeta.1)
    );
}

fn main() {
    println!("| case | noise | ωn found (error) | ζ found (error) |");
    println!("| --- | --- | --- | --- |");
    for zeta in [0.005, 0.02, 0.1] {
        for noise in [0.01, 0.05] {
            let (fs, x) = synthetic::decay(10.0, zeta, 0.3, noise, 42);
            let s = Signal {
                t0: 0.0,
                dt: 1.0 / fs,
                values: x,
            };
            let case = format!("free decay, ωn = 10, ζ = {zeta}, offset 0.3");
            match free_decay::from_signal(&s, &Deadline::none()) {
                Ok(d) => row(&case, noise, (d.omega_n, 10.0), (d.zeta, zeta)),
                Err(e) => println!("| {case} | {noise} | failed: {e} | |"),
            }
        }
    }
    let w: Vec<f64> = (1..=600).map(|i| i as f64 * 0.06).collect();
    for zeta in [0.05, 0.3] {
        for noise in [0.0, 0.01] {
            let x = synthetic::amplitude_curve(20.0, zeta, 0.01, &w, noise, 3);
            let case = format!("half-power curve, ωn = 20, ζ = {zeta}");
            match half_power::analyse(&w, &x, &Deadline::none()) {
                Ok(h) => {
                    row(
                        &format!("{case}: least-squares fit"),
                        noise,
                        (h.fit.0, 20.0),
                        (h.fit.1, zeta),
                    );
                    if let Some((ew, ez)) = h.exact {
                        row(
                            &format!("{case}: exact half-power inversion"),
                            noise,
                            (ew, 20.0),
                            (ez, zeta),
                        );
                    }
                    if let Some((a, b)) = h.band {
                        let rule = (b - a) / (2.0 * h.peak.0);
                        row(
                            &format!("{case}: half-power rule"),
                            noise,
                            (h.peak.0, 20.0),
                            (rule, zeta),
                        );
                    }
                }
                Err(e) => println!("| {case} | {noise} | failed: {e} | |"),
            }
        }
    }
    let w: Vec<f64> = (1..=1500).map(|i| i as f64 * 0.0016).collect();
    for n in [3, 5] {
        let noise = 0.02;
        let data = synthetic::chain_frf(n, 0.01, 0.01, &w, noise, 17);
        let h: Vec<Vec<C64>> = data
            .iter()
            .map(|(re, im)| re.iter().zip(im).map(|(&a, &b)| C64::new(a, b)).collect())
            .collect();
        let truth = synthetic::chain_modes(n, 0.01, 0.01);
        match frf::identify(&w, &h, None, None, &Deadline::none()) {
            Ok(id) => {
                if id.modes.len() != n {
                    println!(
                        "| FRF {n}-DOF chain | {noise} | {} modes found of {n} | |",
                        id.modes.len()
                    );
                }
                for (i, (m, &(wn, z))) in id.modes.iter().zip(&truth).enumerate() {
                    let case = format!("FRF, {n}-DOF chain, Rayleigh damping, mode {}", i + 1);
                    row(&case, noise, (m.omega_n, wn), (m.zeta, z));
                }
            }
            Err(e) => println!("| FRF {n}-DOF chain | {noise} | failed: {e} | |"),
        }
    }
}
