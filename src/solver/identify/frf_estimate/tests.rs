//! FRF estimation against truths built in the test: segments that are each
//! a circular convolution with a known FIR filter (so every estimator is
//! exact to rounding), the bias of H1 under input noise and of H2 under
//! output noise in their closed forms, and white noise's density 2σ²/f_s.

use super::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

const FS: f64 = 256.0;
const N: usize = 128;

fn noise(rng: &mut StdRng, len: usize, sigma: f64) -> Vec<f64> {
    (0..len)
        .map(|_| sigma * rng.sample::<f64, _>(StandardNormal))
        .collect()
}

/// H(f) = Σₘ hₘ e^{−2πi f m / f_s} of an FIR filter.
fn fir_frf(h: &[f64], f: f64) -> C64 {
    h.iter()
        .enumerate()
        .map(|(m, &v)| C64::from_polar(v, -std::f64::consts::TAU * f * m as f64 / FS))
        .sum()
}

/// yₙ = Σₘ hₘ x_{(n−m) mod N} within each segment of N samples.
fn circular(x: &[f64], h: &[f64]) -> Vec<f64> {
    x.chunks(N)
        .flat_map(|seg| {
            (0..N).map(move |i| {
                h.iter()
                    .enumerate()
                    .map(|(m, &v)| v * seg[(i + N - m) % N])
                    .sum::<f64>()
            })
        })
        .collect()
}

/// yₙ = Σₘ hₘ x_{n−m} (x = 0 before the record).
fn linear(x: &[f64], h: &[f64]) -> Vec<f64> {
    (0..x.len())
        .map(|i| (0..h.len().min(i + 1)).map(|m| h[m] * x[i - m]).sum())
        .collect()
}

fn settings(estimator: Estimator, window: Window, overlap: usize) -> Settings {
    Settings {
        segment: N,
        overlap,
        input_window: window,
        output_window: window,
        estimator,
        detrend: false,
    }
}

const H_A: [f64; 4] = [0.5, -0.3, 0.2, 0.1];
const H_B: [f64; 3] = [-0.2, 0.7, 0.05];

#[test]
fn every_estimator_is_exact_on_segments_that_are_circular_convolutions() {
    let mut rng = StdRng::seed_from_u64(7);
    let x = noise(&mut rng, 16 * N, 1.0);
    let y = vec![circular(&x, &H_A), circular(&x, &H_B)];
    for est in [Estimator::H1, Estimator::H2, Estimator::Hv] {
        let e = estimate(
            std::slice::from_ref(&x),
            &y,
            FS,
            &settings(est, Window::Rectangular, 0),
            &Deadline::none(),
        )
        .unwrap();
        assert_eq!((e.averages, e.dropped), (16, 0), "{est:?}");
        for (b, &f) in e.frequency_hz.iter().enumerate() {
            for (i, h) in [&H_A[..], &H_B[..]].iter().enumerate() {
                let want = fir_frf(h, f);
                let got = e.frf[0][i][b];
                assert!(
                    (got - want).norm() < 1e-12,
                    "{est:?} output {i} at {f} Hz: {got} against {want}"
                );
                assert!(e.coherence[i][b] > 1.0 - 1e-12, "{}", e.coherence[i][b]);
            }
        }
    }
}

#[test]
fn two_inputs_are_separated_through_their_spectral_matrix() {
    // y = a * x₁ + b * x₂ with independent, then correlated, inputs
    let mut rng = StdRng::seed_from_u64(11);
    let x1 = noise(&mut rng, 12 * N, 1.0);
    let own = noise(&mut rng, 12 * N, 1.0);
    let x2: Vec<f64> = x1.iter().zip(&own).map(|(a, b)| 0.6 * a + b).collect();
    let y: Vec<f64> = circular(&x1, &H_A)
        .iter()
        .zip(circular(&x2, &H_B))
        .map(|(a, b)| a + b)
        .collect();
    let e = estimate(
        &[x1, x2],
        std::slice::from_ref(&y),
        FS,
        &settings(Estimator::H1, Window::Rectangular, 0),
        &Deadline::none(),
    )
    .unwrap();
    for (b, &f) in e.frequency_hz.iter().enumerate() {
        for (j, h) in [&H_A[..], &H_B[..]].iter().enumerate() {
            let (got, want) = (e.frf[j][0][b], fir_frf(h, f));
            assert!(
                (got - want).norm() < 1e-11,
                "input {j} at {f} Hz: {got} against {want}"
            );
        }
        assert!(e.coherence[0][b] > 1.0 - 1e-12);
    }
}

/// The mean of |Ĥ/H| over the bins of an estimate of H_A.
fn mean_ratio(e: &Estimate) -> f64 {
    let r: Vec<f64> = e
        .frequency_hz
        .iter()
        .zip(&e.frf[0][0])
        .map(|(&f, h)| h.norm() / fir_frf(&H_A, f).norm())
        .collect();
    r.iter().sum::<f64>() / r.len() as f64
}

#[test]
fn h1_is_unbiased_by_output_noise_and_h2_by_input_noise() {
    // white x of variance 1 and input noise of variance ¼: H1 → H / (1 + ¼)
    let mut rng = StdRng::seed_from_u64(3);
    let x = noise(&mut rng, 400 * N, 1.0);
    let y = linear(&x, &H_A);
    let noisy_x: Vec<f64> = x
        .iter()
        .zip(noise(&mut rng, x.len(), 0.5))
        .map(|(a, b)| a + b)
        .collect();
    let noisy_y: Vec<f64> = y
        .iter()
        .zip(noise(&mut rng, y.len(), 0.5 * 0.4))
        .map(|(a, b)| a + b)
        .collect();
    let run = |x: &[f64], y: &[f64], est| {
        estimate(
            &[x.to_vec()],
            &[y.to_vec()],
            FS,
            &settings(est, Window::Hann, N / 2),
            &Deadline::none(),
        )
        .unwrap()
    };
    let h1_out = mean_ratio(&run(&x, &noisy_y, Estimator::H1));
    let h2_in = mean_ratio(&run(&noisy_x, &y, Estimator::H2));
    let h1_in = mean_ratio(&run(&noisy_x, &y, Estimator::H1));
    assert!(
        (h1_out - 1.0).abs() < 0.02,
        "H1 with output noise: {h1_out}"
    );
    assert!((h2_in - 1.0).abs() < 0.02, "H2 with input noise: {h2_in}");
    assert!((h1_in - 0.8).abs() < 0.02, "H1 with input noise: {h1_in}");
}

#[test]
fn white_noise_has_the_density_two_sigma_squared_over_the_rate() {
    let mut rng = StdRng::seed_from_u64(5);
    let sigma = 1.5;
    let x = noise(&mut rng, 200 * N, sigma);
    for window in [Window::Rectangular, Window::Hann, Window::FlatTop] {
        let e = estimate(
            std::slice::from_ref(&x),
            std::slice::from_ref(&x),
            FS,
            &settings(Estimator::H1, window, N / 2),
            &Deadline::none(),
        )
        .unwrap();
        let inner = &e.input_psd[0][1..e.input_psd[0].len() - 1];
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        let want = 2.0 * sigma * sigma / FS;
        assert!(
            (mean / want - 1.0).abs() < 0.02,
            "{window:?}: {mean} against {want}"
        );
        assert_eq!(e.input_psd, e.output_psd);
    }
}

#[test]
fn the_windows_have_their_defining_values() {
    let hann = Window::Hann.samples(8);
    assert!(hann[0] == 0.0 && (hann[4] - 1.0).abs() < 1e-15, "{hann:?}");
    let top = Window::FlatTop.samples(8);
    assert!(
        (top[4] - 1.0).abs() < 1e-8 && top[0].abs() < 1e-3,
        "{top:?}"
    );
    let force = Window::Force { width: 0.25 }.samples(8);
    assert_eq!(force, [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    // w = e^{−σ n/f_s}
    let exp = Window::Exponential { end: 0.01 };
    let (w, sigma) = (exp.samples(N), exp.decay_rate(N, FS));
    for (n, v) in w.iter().enumerate() {
        assert!((v - (-sigma * n as f64 / FS).exp()).abs() < 1e-14);
    }
    assert!((w[N - 1] - 0.01).abs() < 1e-15);
}

#[test]
fn too_short_records_and_multi_input_h2_are_refused() {
    let x = vec![vec![1.0; N - 1]];
    let e = estimate(
        &x,
        &x,
        FS,
        &settings(Estimator::H1, Window::Hann, 0),
        &Deadline::none(),
    );
    assert!(matches!(
        e,
        Err(SolverError::InvalidInput {
            parameter: "segment",
            ..
        })
    ));
    let x = vec![vec![1.0; N]; 2];
    let e = estimate(
        &x,
        &x,
        FS,
        &settings(Estimator::H2, Window::Hann, 0),
        &Deadline::none(),
    );
    assert!(matches!(
        e,
        Err(SolverError::InvalidInput {
            parameter: "estimator",
            ..
        })
    ));
}

#[test]
fn a_detrended_rectangular_segment_has_no_dc_bin() {
    let mut rng = StdRng::seed_from_u64(13);
    let x: Vec<f64> = noise(&mut rng, 8 * N, 1.0)
        .iter()
        .map(|v| v + 3.0)
        .collect();
    let y = linear(&x, &H_A);
    let mut s = settings(Estimator::H1, Window::Rectangular, 0);
    s.detrend = true;
    let e = estimate(&[x], &[y], FS, &s, &Deadline::none()).unwrap();
    assert_eq!(
        (e.dropped, e.frequency_hz[0]),
        (1, FS / N as f64),
        "{:?}",
        &e.frequency_hz[..3]
    );
}
