//! Prints the README's identification accuracy table: every synthetic case
//! of the tests (seeded noise), identified by the solver, against the truth.
//!
//! `cargo run --release --example accuracy`

#[path = "../tests/api/synthetic.rs"]
mod synthetic;

use vibration_service::solver::identify::free_decay;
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
}
