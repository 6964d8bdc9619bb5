//! The spectra against independent truths: Smallwood's published filter,
//! closed forms for a half-sine pulse and a harmonic, RK4 with a fine step,
//! and a dense evaluation of the free vibration.

use super::*;
use crate::solver::TAU;

/// The rest an oscillator starts from.
const REST: Extremes = Extremes { max: 0.0, min: 0.0 };

fn osc(f_hz: f64, zeta: f64) -> Sdof {
    Sdof::new(TAU * f_hz, zeta).unwrap()
}

/// A record of smooth noise starting at 0 (a fixed linear congruential
/// sequence, filtered).
fn noise(n: usize) -> Vec<f64> {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut smooth = 0.0;
    let mut out = vec![0.0];
    for _ in 1..n {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        smooth = 0.8 * smooth + u;
        out.push(10.0 * smooth);
    }
    out
}

fn close(what: &str, got: f64, want: f64, scale: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * scale,
        "{what}: got {got}, want {want} (difference {:e}, tolerance {:e})",
        (got - want).abs(),
        tol * scale
    );
}

/// Smallwood's ramp-invariant filter for the absolute acceleration (ISO
/// 18431-4): with A = ζωnT, B = ωd T, E = e^{−A}, y_k = 2E cos B y_{k−1} −
/// E² y_{k−2} + (1 − E sin B/B) x_k + 2E(sin B/B − cos B) x_{k−1} + (E² −
/// E sin B/B) x_{k−2}.
fn smallwood(x: &[f64], o: &Sdof, t: f64) -> Vec<f64> {
    let (a, b) = (
        o.zeta * o.omega_n * t,
        o.omega_n * (1.0 - o.zeta * o.zeta).sqrt() * t,
    );
    let e = (-a).exp();
    let sb = b.sin() / b;
    let (b0, b1, b2) = (1.0 - e * sb, 2.0 * e * (sb - b.cos()), e * e - e * sb);
    let (a1, a2) = (2.0 * e * b.cos(), -e * e);
    let mut y = vec![0.0; x.len()];
    for k in 0..x.len() {
        let at = |s: &[f64], j: usize| if k >= j { s[k - j] } else { 0.0 };
        y[k] = a1 * at(&y, 1) + a2 * at(&y, 2) + b0 * x[k] + b1 * at(x, 1) + b2 * at(x, 2);
    }
    y
}

#[test]
fn the_absolute_acceleration_is_smallwood_s_filter() {
    let (a, dt) = (noise(3000), 1e-4);
    let oscillators: Vec<Sdof> = [(5.0, 0.0), (80.0, 0.05), (700.0, 0.3), (3000.0, 0.9)]
        .into_iter()
        .chain((0..9).map(|i| (20.0 * 1.7f64.powi(i), 0.02)))
        .map(|(f, z)| osc(f, z))
        .collect();
    let got = peaks(&a, dt, &oscillators, &Deadline::none()).unwrap();
    for (o, p) in oscillators.iter().zip(&got) {
        let y = smallwood(&a, o, dt);
        let max = y.iter().copied().fold(0.0, f64::max);
        let min = y.iter().copied().fold(0.0, f64::min);
        let scale = max - min;
        let what = format!("ωn {} ζ {}", o.omega_n, o.zeta);
        close(&what, p.acceleration.primary.max, max, scale, 1e-11);
        close(&what, p.acceleration.primary.min, min, scale, 1e-11);
    }
}

/// The half-sine pulse A sin(πt/τ) on [0, τ], undamped: during the pulse
/// ẍ = A ωn²/(ωn² − p²)(sin pt − (p/ωn) sin ωn t) with p = π/τ, and after it
/// ẍ oscillates with amplitude ωn |∫₀^τ a e^{−iωn s} ds| = 2A ωn p
/// |cos(ωn τ/2)|/|p² − ωn²|.
#[test]
fn a_half_sine_pulse_gives_its_closed_forms() {
    let (amp, tau, n) = (3.0, 0.01, 10_001);
    let dt = tau / (n - 1) as f64;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let p = std::f64::consts::PI / tau;
    let a: Vec<f64> = t.iter().map(|&t| amp * (p * t).sin()).collect();
    let oscillators: Vec<Sdof> = [7.0, 31.0, 90.0, 180.0, 420.0, 1500.0]
        .into_iter()
        .map(|f| osc(f, 0.0))
        .collect();
    let got = peaks(&a, dt, &oscillators, &Deadline::none()).unwrap();
    for (o, s) in oscillators.iter().zip(&got) {
        let w = o.omega_n;
        let during: Vec<f64> = t
            .iter()
            .map(|&t| amp * w * w / (w * w - p * p) * ((p * t).sin() - p / w * (w * t).sin()))
            .collect();
        let max = during.iter().copied().fold(0.0, f64::max);
        let min = during.iter().copied().fold(0.0, f64::min);
        let residual = 2.0 * amp * w * p * (w * tau / 2.0).cos().abs() / (p * p - w * w).abs();
        let what = format!("f {} Hz", w / TAU);
        // the record is the pulse linear between samples: O((p dt)²) off
        close(&what, s.acceleration.primary.max, max, amp, 1e-6);
        close(&what, s.acceleration.primary.min, min, amp, 1e-6);
        close(&what, s.acceleration.residual.max, residual, amp, 1e-6);
        close(&what, s.acceleration.residual.min, -residual, amp, 1e-6);
        // undamped: ẍ = −ωn² z
        close(
            &what,
            s.displacement.maximax() * w * w,
            s.acceleration.maximax(),
            amp,
            1e-9,
        );
    }
}

/// A sinusoid A sin Ωt whose amplitude grows slowly from 0 (over many decay
/// times) leaves no transient: the relative displacement's maximax is the
/// steady amplitude A/|ωn² − Ω² + 2iζωnΩ|, and ẍ's is A|ωn² + 2iζωnΩ|/|…|
/// (while the record lasts: its abrupt end sets off a free vibration).
#[test]
fn a_slowly_growing_harmonic_gives_the_steady_amplitude() {
    let (amp, big_omega, zeta) = (2.0, TAU * 5.0, 0.1);
    let (fs, ramp, hold) = (2000.0, 40.0, 20.0);
    let n = ((ramp + hold) * fs) as usize;
    let a: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            let envelope = if t < ramp {
                0.5 - 0.5 * (std::f64::consts::PI * t / ramp).cos()
            } else {
                1.0
            };
            amp * envelope * (big_omega * t).sin()
        })
        .collect();
    let oscillators: Vec<Sdof> = [1.5, 3.0, 4.8, 5.0, 6.0, 12.0, 40.0]
        .into_iter()
        .map(|f| osc(f, zeta))
        .collect();
    let got = peaks(&a, 1.0 / fs, &oscillators, &Deadline::none()).unwrap();
    for (o, s) in oscillators.iter().zip(&got) {
        let w = o.omega_n;
        let den = (w * w - big_omega * big_omega).hypot(2.0 * zeta * w * big_omega);
        let what = format!("f {} Hz", w / TAU);
        let z = amp / den;
        close(&what, s.displacement.primary.abs_max(), z, z, 2e-3);
        let acc = amp * (w * w).hypot(2.0 * zeta * w * big_omega) / den;
        close(&what, s.acceleration.primary.abs_max(), acc, acc, 2e-3);
    }
}

/// RK4 on z̈ = −2ζωn ż − ωn² z − a(t), a linear between samples, with
/// `per` substeps a sample; then `free` periods of free vibration.
fn rk4(a: &[f64], dt: f64, o: &Sdof, per: usize, free: f64) -> ([Extremes; 3], [Extremes; 3]) {
    let (w, z) = (o.omega_n, o.zeta);
    let f = |y: [f64; 2], u: f64| [y[1], -2.0 * z * w * y[1] - w * w * y[0] - u];
    let acc = |y: [f64; 2]| -2.0 * z * w * y[1] - w * w * y[0];
    let track = |e: &mut [Extremes; 3], y: [f64; 2]| {
        for (q, v) in [y[0], y[1], acc(y)].into_iter().enumerate() {
            e[q].max = e[q].max.max(v);
            e[q].min = e[q].min.min(v);
        }
    };
    let step = |y: [f64; 2], u0: f64, u1: f64, h: f64| {
        let um = 0.5 * (u0 + u1);
        let add = |y: [f64; 2], k: [f64; 2], s: f64| [y[0] + s * k[0], y[1] + s * k[1]];
        let k1 = f(y, u0);
        let k2 = f(add(y, k1, h / 2.0), um);
        let k3 = f(add(y, k2, h / 2.0), um);
        let k4 = f(add(y, k3, h), u1);
        [
            y[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            y[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ]
    };
    let (mut primary, mut residual) = ([REST; 3], [REST; 3]);
    let mut y = [0.0, 0.0];
    for win in a.windows(2) {
        let h = dt / per as f64;
        for j in 0..per {
            let s = j as f64 / per as f64;
            let u0 = win[0] + (win[1] - win[0]) * s;
            let u1 = win[0] + (win[1] - win[0]) * (s + 1.0 / per as f64);
            y = step(y, u0, u1, h);
        }
        track(&mut primary, y);
    }
    track(&mut residual, y);
    let period = TAU / w;
    let h = period / 4000.0;
    for _ in 0..(free * 4000.0) as usize {
        y = step(y, 0.0, 0.0, h);
        track(&mut residual, y);
    }
    (primary, residual)
}

#[test]
fn an_arbitrary_record_agrees_with_fine_rk4() {
    let (a, dt) = (noise(600), 2e-3);
    let oscillators = [
        osc(0.7, 0.05),
        osc(9.0, 0.02),
        osc(40.0, 0.4),
        osc(120.0, 0.0),
    ];
    let got = peaks(&a, dt, &oscillators, &Deadline::none()).unwrap();
    for (o, s) in oscillators.iter().zip(&got) {
        let (primary, residual) = rk4(&a, dt, o, 200, 3.0);
        for (q, phases) in [s.displacement, s.velocity, s.acceleration]
            .iter()
            .enumerate()
        {
            let scale = primary[q].abs_max();
            let what = format!("f {} Hz, quantity {q}", o.omega_n / TAU);
            close(&what, phases.primary.max, primary[q].max, scale, 1e-8);
            close(&what, phases.primary.min, primary[q].min, scale, 1e-8);
            // RK4's residual is sampled 4 000 times a period: (π/4000)²/2 low
            close(&what, phases.residual.max, residual[q].max, scale, 1e-6);
            close(&what, phases.residual.min, residual[q].min, scale, 1e-6);
        }
    }
}

#[test]
fn free_extremes_match_a_dense_evaluation() {
    for (y0, y1, sigma, wd) in [
        (1.0, 0.0, 0.0, 3.0),
        (0.3, -5.0, 0.2, 2.0),
        (-2.0, 1.0, 1.5, 0.7),
        (0.0, 4.0, 0.05, 10.0),
        (1e-3, 2e-1, 3.0, 1.0),
        (0.0, 0.0, 1.0, 1.0),
    ] {
        let got = free_extremes(y0, y1, sigma, wd);
        let (p, q) = (y0, (y1 + sigma * y0) / wd);
        let mut want = REST;
        let end = 6.0 * TAU / wd;
        for k in 0..=600_000 {
            let t = end * k as f64 / 600_000.0;
            let y = (-sigma * t).exp() * (p * (wd * t).cos() + q * (wd * t).sin());
            want.max = want.max.max(y);
            want.min = want.min.min(y);
        }
        let scale = p.hypot(q).max(1e-300);
        let what = format!("y0 {y0} y1 {y1} σ {sigma} ωd {wd}");
        close(&what, got.max, want.max, scale, 1e-9);
        close(&what, got.min, want.min, scale, 1e-9);
    }
}

#[test]
fn an_overdamped_oscillator_is_refused_and_a_late_deadline_stops() {
    let a = noise(100);
    let over = Sdof::new(1.0, 1.0).unwrap();
    assert!(matches!(
        peaks(&a, 0.01, &[over], &Deadline::none()),
        Err(SolverError::InvalidInput { .. })
    ));
    let past = Deadline::after(std::time::Duration::ZERO);
    assert!(matches!(
        peaks(&a, 0.01, &[osc(1.0, 0.1)], &past),
        Err(SolverError::DeadlineExceeded)
    ));
}
