//! Prints the README's identification accuracy table: every synthetic case
//! of the tests (seeded noise), identified by the solver, against the truth.
//!
//! `cargo run --release --example accuracy`

#[path = "../tests/api/synthetic.rs"]
mod synthetic;

use vibration_service::solver::Deadline;
use vibration_service::solver::identify::{free_decay, frf};
use vibration_service::solver::linalg::C64;
use vibration_service::solver::signal::Signal;

fn pct(got: f64, want: f64) -> String {
    format!("{:.4} %", 100.0 * (got / want - 1.0).abs())
}

fn main() {
    println!("| case | noise | ωn error | ζ error |");
    println!("|---|---|---|---|");
    for zeta in [0.005, 0.02, 0.1] {
        for noise in [0.01, 0.05] {
            let (fs, x) = synthetic::decay(10.0, zeta, 0.3, noise, 7);
            let s = Signal {
                t0: 0.0,
                dt: 1.0 / fs,
                values: x,
            };
            match free_decay::from_signal(&s) {
                Ok(d) => println!(
                    "| free decay ωn = 10 rad/s, ζ = {zeta}, offset 0.3 | {}% | {} | {} |",
                    noise * 100.0,
                    pct(d.omega_n, 10.0),
                    pct(d.zeta, zeta)
                ),
                Err(e) => println!(
                    "| free decay ζ = {zeta} | {}% | failed: {e} | |",
                    noise * 100.0
                ),
            }
        }
    }
    for (n, noise) in [(3, 0.0), (3, 0.02), (5, 0.0), (5, 0.02)] {
        let (alpha, beta) = (0.01, 0.01);
        let w: Vec<f64> = (1..=1500).map(|i| i as f64 * 0.0016).collect();
        let data = synthetic::chain_frf(n, alpha, beta, &w, noise, 9);
        let h: Vec<Vec<C64>> = data
            .iter()
            .map(|(re, im)| re.iter().zip(im).map(|(&a, &b)| C64::new(a, b)).collect())
            .collect();
        let truth = synthetic::chain_modes(n, alpha, beta);
        match frf::identify(&w, &h, None, None, &Deadline::none()) {
            Ok(id) => {
                println!(
                    "FRF {n}-DOF chain, noise {noise}: {} modes found",
                    id.modes.len()
                );
                for (m, (wn, z)) in id.modes.iter().zip(&truth) {
                    println!(
                        "  ωn {:.5} vs {wn:.5} ({}), ζ {:.5} vs {z:.5} ({}), orders {}",
                        m.omega_n,
                        pct(m.omega_n, *wn),
                        m.zeta,
                        pct(m.zeta, *z),
                        m.stable_orders
                    );
                }
            }
            Err(e) => println!("FRF {n}-DOF: failed: {e}"),
        }
    }
}
