//! SDOF benchmarks: the sweep at 10⁵ frequencies against a plain loop over
//! the formula of 5.4.3 (the baseline), and small requests end to end over
//! loopback against `GET /health` (the baseline of the HTTP stack).
//!
//! The energy method's scan of the pendulum against a loop over the closed
//! forms of V′ and V″ (the baseline), and a scan at the operation budget
//! (`energy::MAX_OPERATIONS`), whose time is the budget's meaning.
//!
//! The shock response spectrum of 10⁵ samples on 200 natural frequencies
//! against a plain loop of Smallwood's recursion, one frequency at a time,
//! tracking |ẍ| only (the baseline); and the oscillators' set-up alone, on
//! a 12-sample record at an ordinary and at an extreme ωn·dt (the measure
//! behind `spectrum::SETUP_STEPS`).
//!
//! Run with `cargo bench --bench sdof`; compare the ratios printed by
//! criterion for each group.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use serde_json::json;
use vibration_service::config::ServeConfig;
use vibration_service::solver::Deadline;
use vibration_service::solver::energy::{self, Expression};
use vibration_service::solver::grid::linspace;
use vibration_service::solver::sdof::Sdof;
use vibration_service::solver::sdof::forced::ExcitationKind;
use vibration_service::solver::sdof::sweep::{self, Quantity};
use vibration_service::solver::spectrum;
use vibration_service::startup::Application;

/// Baseline: M = 1/√((1 − r²)² + (2ζr)²), φ = atan2(−2ζr, 1 − r²), X = K F₀ M.
fn formula_loop(wn: f64, z: f64, omegas: &[f64]) -> (Vec<f64>, Vec<f64>) {
    omegas
        .iter()
        .map(|&w| {
            let r = w / wn;
            let (a, b) = (1.0 - r * r, 2.0 * z * r);
            (1.0 / (a * a + b * b).sqrt(), (-b).atan2(a))
        })
        .unzip()
}

fn sdof_sweep(c: &mut Criterion) {
    let sys = Sdof::new(10.0, 0.05).unwrap();
    let omegas = linspace(0.1, 100.0, 100_000);
    let mut g = c.benchmark_group("sdof_sweep_1e5");
    g.bench_function("baseline_formula_loop", |b| {
        b.iter(|| formula_loop(10.0, 0.05, black_box(&omegas)))
    });
    g.bench_function("solver_curves", |b| {
        b.iter(|| {
            sweep::curves(
                &sys,
                ExcitationKind::Force,
                1.0,
                Quantity::Displacement,
                black_box(&omegas),
                &Deadline::none(),
            )
        })
    });
    g.bench_function("exact_peak_and_half_power_base_acceleration", |b| {
        b.iter(|| {
            let p = sweep::peak(
                black_box(&sys),
                ExcitationKind::Base,
                Quantity::Acceleration,
            );
            (
                p,
                sweep::half_power(&sys, ExcitationKind::Base, Quantity::Acceleration),
            )
        })
    });
    g.finish();
}

fn end_to_end(c: &mut Criterion) {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    let config = ServeConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        // the workers are the service's binary, not this bench's
        worker_exe: Some(env!("CARGO_BIN_EXE_vibration-service").into()),
        ..Default::default()
    };
    let addr = rt.block_on(async {
        let app = Application::build(&config).await.unwrap();
        let addr = app.local_addr().unwrap();
        tokio::spawn(app.run_until_stopped());
        addr
    });
    let client = reqwest::Client::new();
    let url = |p: &str| format!("http://{addr}{p}");
    let props = json!({"system": {"mass": 2000, "stiffness": 10000, "damping": 2000}});
    let sweep = json!({"system": {"mass": 1, "stiffness": 100, "damping": 0.5},
        "excitation": {"kind": "force", "amplitude": 1},
        "frequencies": {"unit": "hz", "start": 0.1, "end": 10, "points": 100_000}});
    let mut g = c.benchmark_group("end_to_end");
    g.bench_function("baseline_get_health", |b| {
        b.iter(|| {
            rt.block_on(async {
                client
                    .get(url("/health"))
                    .send()
                    .await
                    .unwrap()
                    .bytes()
                    .await
                    .unwrap()
            })
        })
    });
    g.bench_function("post_sdof_properties", |b| {
        b.iter(|| {
            rt.block_on(async {
                let r = client
                    .post(url("/v1/sdof/properties"))
                    .json(&props)
                    .send()
                    .await
                    .unwrap();
                assert!(r.status().is_success());
                r.bytes().await.unwrap()
            })
        })
    });
    g.sample_size(20);
    g.bench_function("post_sdof_sweep_1e5_json", |b| {
        b.iter(|| {
            rt.block_on(async {
                let r = client
                    .post(url("/v1/sdof/sweep"))
                    .json(&sweep)
                    .send()
                    .await
                    .unwrap();
                assert!(r.status().is_success());
                r.bytes().await.unwrap()
            })
        })
    });
    g.finish();
}

/// The pendulum of 5.2.4: V = −m g L cos θ, a = m L², on [−1, 4].
fn linearize(c: &mut Criterion) {
    let p: Vec<(String, f64)> = [("m", 1.0), ("g", 9.81), ("L", 2.0)]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
    let a = Expression::parse("inertia", "m*L^2", "theta", &p).unwrap();
    let v = Expression::parse("potential", "-m*g*L*cos(theta)", "theta", &p).unwrap();
    let points = 20_000;
    let mut g = c.benchmark_group("linearize_pendulum_2e4");
    g.bench_function("baseline_closed_form_loop", |b| {
        b.iter(|| {
            linspace(-1.0, 4.0, points + 1)
                .iter()
                .map(|&q| {
                    let (s, c) = black_box(q).sin_cos();
                    (9.81 * 2.0 * s, 9.81 * 2.0 * c)
                })
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("solver_equilibria", |b| {
        b.iter(|| energy::equilibria(&a, &v, -1.0, 4.0, points, &Deadline::none()).unwrap())
    });
    g.finish();
    // the costliest scan allowed: a product of 1 000 factors (the longest)
    let product = vec!["q"; 1000].join("*");
    let v = Expression::parse("potential", &product, "q", &[]).unwrap();
    let one = Expression::parse("inertia", "1", "q", &[]).unwrap();
    let points = energy::MAX_OPERATIONS / v.cost() - 1;
    let mut g = c.benchmark_group("linearize_at_the_budget");
    g.sample_size(10);
    g.bench_function("product_of_1000_factors", |b| {
        b.iter(|| energy::equilibria(&one, &v, 1.0, 2.0, points, &Deadline::none()).unwrap())
    });
    g.finish();
}

/// Baseline: y_k = 2E cos B y_{k−1} − E² y_{k−2} + b₀x_k + b₁x_{k−1} +
/// b₂x_{k−2} (A = ζωnT, B = ωd T, E = e^{−A}), max |y|.
fn smallwood_loop(a: &[f64], o: &Sdof, dt: f64) -> f64 {
    let (big_a, big_b) = (
        o.zeta * o.omega_n * dt,
        o.omega_n * (1.0 - o.zeta * o.zeta).sqrt() * dt,
    );
    let e = (-big_a).exp();
    let sb = big_b.sin() / big_b;
    let (b0, b1, b2) = (1.0 - e * sb, 2.0 * e * (sb - big_b.cos()), e * e - e * sb);
    let (a1, a2) = (2.0 * e * big_b.cos(), -e * e);
    let (mut y1, mut y2, mut x1, mut x2, mut hi) = (0.0, 0.0, 0.0, 0.0, 0.0f64);
    for &x in a {
        let y = a1 * y1 + a2 * y2 + b0 * x + b1 * x1 + b2 * x2;
        hi = hi.max(y.abs());
        (y2, y1, x2, x1) = (y1, y, x1, x);
    }
    hi
}

fn shock_spectrum(c: &mut Criterion) {
    let (fs, n) = (10_000.0, 100_000);
    let a: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            100.0 * (-3.0 * t).exp() * (2.0 * std::f64::consts::PI * 77.0 * t).sin()
        })
        .collect();
    let oscillators: Vec<Sdof> = vibration_service::solver::grid::logspace(1.0, 1000.0, 200)
        .unwrap()
        .into_iter()
        .map(|f| Sdof::new(2.0 * std::f64::consts::PI * f, 0.05).unwrap())
        .collect();
    let mut g = c.benchmark_group("shock_spectrum_1e5x200");
    g.sample_size(10);
    g.bench_function("baseline_smallwood_loop", |b| {
        b.iter(|| {
            oscillators
                .iter()
                .map(|o| smallwood_loop(black_box(&a), o, 1.0 / fs))
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("solver_peaks", |b| {
        b.iter(|| {
            spectrum::peaks(black_box(&a), 1.0 / fs, &oscillators, &Deadline::none()).unwrap()
        })
    });
    g.finish();
}

/// The filters' set-up alone: 10⁴ oscillators on a 12-sample record, at an
/// ordinary ωn·dt (1 Hz to 1 kHz at 10 kHz) and at an extreme one (7×10⁸ Hz
/// at 1.2×10⁻⁷ Hz, ωn·dt ≈ 4×10¹⁶, the most squarings of the exponential).
fn shock_spectrum_setup(c: &mut Criterion) {
    let a = [
        0.0, 1.0, 3.0, 2.0, -1.0, -4.0, -2.0, 1.0, 2.0, 1.0, 0.0, 0.0,
    ];
    let bank = |lo: f64, hi: f64| -> Vec<Sdof> {
        vibration_service::solver::grid::logspace(lo, hi, 10_000)
            .unwrap()
            .into_iter()
            .map(|f| Sdof::new(2.0 * std::f64::consts::PI * f, 0.05).unwrap())
            .collect()
    };
    let mut g = c.benchmark_group("shock_spectrum_setup_1e4x12");
    g.sample_size(10);
    for (name, oscillators, fs) in [
        ("ordinary", bank(1.0, 1000.0), 10_000.0),
        ("extreme", bank(6.9e8, 7.9e8), 1.192_092_896e-7),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                spectrum::peaks(black_box(&a), 1.0 / fs, &oscillators, &Deadline::none()).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    sdof_sweep,
    linearize,
    shock_spectrum,
    shock_spectrum_setup,
    end_to_end
);
criterion_main!(benches);
