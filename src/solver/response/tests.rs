//! The exact stepping against closed forms (Duhamel's integral for a step,
//! an impulse and a ramp; the undamped half-sine pulse) and against RK4
//! with a fine step for records and pulses on damped systems.

use nalgebra::DMatrix;

use super::input::{Input, Shape};
use super::*;

/// ẍ + 2ζω ẋ + ω² x = u/m as ẏ = A y + B u, y = [x, ẋ].
fn sdof(omega: f64, zeta: f64, mass: f64) -> Plant {
    Plant {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -omega * omega, -2.0 * zeta * omega]),
        b: DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / mass]),
    }
}

fn grid(end: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| end * i as f64 / (n - 1) as f64).collect()
}

fn run(plant: &Plant, input: &Input, times: &[f64]) -> Vec<f64> {
    let r = respond(plant, input, 0.0, &[0.0, 0.0], times, &Deadline::none()).unwrap();
    r.states.row(0).iter().copied().collect()
}

fn assert_close(what: &str, got: &[f64], want: impl Fn(f64) -> f64, times: &[f64], tol: f64) {
    let scale = times.iter().map(|&t| want(t).abs()).fold(0.0, f64::max);
    for (&t, &g) in times.iter().zip(got) {
        let w = want(t);
        assert!(
            (g - w).abs() <= tol * scale,
            "{what} at t = {t}: {g} against {w} (scale {scale})"
        );
    }
}

const W: f64 = 3.0;
const Z: f64 = 0.05;
const M: f64 = 2.0;

fn wd() -> f64 {
    W * (1.0 - Z * Z).sqrt()
}

#[test]
fn a_step_force_gives_duhamel_s_closed_form() {
    // x = (F/k)[1 − e^{−ζωt}(cos ωd t + ζ/√(1−ζ²) sin ωd t)]
    let (f, k) = (5.0, M * W * W);
    let input = Input::Shaped {
        shape: Shape::Step { start: 0.0 },
        amplitudes: vec![f],
    };
    let times = grid(20.0, 401);
    let x = run(&sdof(W, Z, M), &input, &times);
    let want = |t: f64| {
        (f / k)
            * (1.0
                - (-Z * W * t).exp()
                    * ((wd() * t).cos() + Z / (1.0 - Z * Z).sqrt() * (wd() * t).sin()))
    };
    assert_close("step", &x, want, &times, 1e-12);
}

#[test]
fn an_impulse_gives_the_impulse_response() {
    // x = I/(m ωd) e^{−ζω(t−t₁)} sin ωd (t − t₁) for t ≥ t₁
    let (i, t1) = (0.7, 1.25);
    let input = Input::Shaped {
        shape: Shape::Impulse { start: t1 },
        amplitudes: vec![i],
    };
    let times = grid(15.0, 301);
    let x = run(&sdof(W, Z, M), &input, &times);
    let want = |t: f64| {
        if t < t1 {
            0.0
        } else {
            i / (M * wd()) * (-Z * W * (t - t1)).exp() * (wd() * (t - t1)).sin()
        }
    };
    assert_close("impulse", &x, want, &times, 1e-12);
}

#[test]
fn a_ramp_gives_duhamel_s_closed_form() {
    // x = (r/k)[t − 2ζ/ω + e^{−ζωt}((2ζ/ω) cos ωd t + ((2ζ² − 1)/ωd) sin ωd t)]
    let (r, k) = (0.8, M * W * W);
    let input = Input::Shaped {
        shape: Shape::Ramp { start: 0.0 },
        amplitudes: vec![r],
    };
    let times = grid(12.0, 241);
    let x = run(&sdof(W, Z, M), &input, &times);
    let want = |t: f64| {
        (r / k)
            * (t - 2.0 * Z / W
                + (-Z * W * t).exp()
                    * (2.0 * Z / W * (wd() * t).cos()
                        + (2.0 * Z * Z - 1.0) / wd() * (wd() * t).sin()))
    };
    assert_close("ramp", &x, want, &times, 1e-12);
}

#[test]
fn an_undamped_half_sine_pulse_gives_its_closed_form() {
    // During the pulse (r = Ω/ω ≠ 1): x = (F/k)/(1 − r²) (sin Ωt − r sin ωt);
    // after it, free vibration from the state at T.
    let (f, dur) = (2.0, 0.4);
    let k = M * W * W;
    let om = std::f64::consts::PI / dur;
    let r = om / W;
    let input = Input::Shaped {
        shape: Shape::HalfSine {
            start: 0.0,
            duration: dur,
        },
        amplitudes: vec![f],
    };
    let times = grid(6.0, 601);
    let x = run(&sdof(W, 0.0, M), &input, &times);
    let during = |t: f64| f / k / (1.0 - r * r) * ((om * t).sin() - r * (W * t).sin());
    let speed = |t: f64| f / k / (1.0 - r * r) * (om * (om * t).cos() - r * W * (W * t).cos());
    let want = |t: f64| {
        if t <= dur {
            during(t)
        } else {
            let s = t - dur;
            during(dur) * (W * s).cos() + speed(dur) / W * (W * s).sin()
        }
    };
    assert_close("half-sine", &x, want, &times, 1e-11);
}

/// RK4 on ẏ = A y + B u(t) with `per` substeps between output instants.
fn rk4(plant: &Plant, input: &Input, times: &[f64], per: usize) -> Vec<f64> {
    let f = |t: f64, y: &DVector<f64>| {
        let mut u = vec![0.0; 1];
        input.value(t, &mut u);
        &plant.a * y + &plant.b * DVector::from_column_slice(&u)
    };
    let mut y = DVector::zeros(2);
    let mut out = vec![0.0];
    for w in times.windows(2) {
        let h = (w[1] - w[0]) / per as f64;
        for j in 0..per {
            let t = w[0] + j as f64 * h;
            let k1 = f(t, &y);
            let k2 = f(t + h / 2.0, &(&y + &k1 * (h / 2.0)));
            let k3 = f(t + h / 2.0, &(&y + &k2 * (h / 2.0)));
            let k4 = f(t + h, &(&y + &k3 * h));
            y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        out.push(y[0]);
    }
    out
}

#[test]
fn a_sampled_record_and_a_haversine_agree_with_fine_rk4() {
    // an irregular record on uneven instants, and a pulse, on a damped system
    let times: Vec<f64> = (0..200)
        .map(|i| 0.05 * i as f64 + 0.01 * (i % 3) as f64)
        .collect();
    let mut values: Vec<f64> = times
        .iter()
        .map(|&t| (2.3 * t).sin() + 0.5 * (7.1 * t).cos() * (-0.1 * t).exp())
        .collect();
    // it ends at 0, so that RK4 (which samples u at the end of each
    // substep) sees no jump where the record stops
    *values.last_mut().unwrap() = 0.0;
    let record = Input::Sampled {
        times: times.clone(),
        values: vec![values],
    };
    let plant = sdof(W, 0.2, M);
    // the output on the record's instants and past its end (free motion)
    let mut out = times.clone();
    out.extend((1..50).map(|i| times[times.len() - 1] + 0.1 * i as f64));
    let x = run(&plant, &record, &out);
    // RK4 needs the kinks on its grid: it steps between the record's instants
    let fine = rk4(&plant, &record, &out, 200);
    assert_close(
        "record",
        &x,
        |t| fine[out.iter().position(|&s| s == t).unwrap()],
        &out,
        1e-9,
    );

    let pulse = Input::Shaped {
        shape: Shape::Haversine {
            start: 0.3,
            duration: 0.9,
        },
        amplitudes: vec![4.0],
    };
    let out: Vec<f64> = [0.0, 0.3, 1.2].into_iter().chain(grid(8.0, 81)).collect();
    let mut sorted = out.clone();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup();
    let x = run(&plant, &pulse, &sorted);
    let fine = rk4(&plant, &pulse, &sorted, 400);
    assert_close(
        "haversine",
        &x,
        |t| fine[sorted.iter().position(|&s| s == t).unwrap()],
        &sorted,
        1e-9,
    );
}

#[test]
fn outputs_in_any_order_and_before_the_start_are_handled() {
    let input = Input::Shaped {
        shape: Shape::Step { start: 0.5 },
        amplitudes: vec![1.0],
    };
    let plant = sdof(W, Z, M);
    let sorted = run(&plant, &input, &[0.0, 1.0, 2.0, 3.0]);
    let shuffled = run(&plant, &input, &[3.0, 1.0, 0.0, 2.0]);
    assert_eq!(sorted, [shuffled[2], shuffled[1], shuffled[3], shuffled[0]]);
    let e = respond(&plant, &input, 1.0, &[0.0, 0.0], &[0.5], &Deadline::none()).unwrap_err();
    assert!(e.to_string().contains("before the start"), "{e}");
}
