//! FDD against the exact model of [`two_modes`], and EFDD's parts against
//! closed forms.

use super::*;
use crate::solver::identify::frf_estimate::Window;
use crate::solver::identify::operational::{TWO_MODES, two_modes};

fn settings(segment: usize, choice: Choice) -> Settings {
    Settings {
        spectra: frf_estimate::Settings {
            segment,
            overlap: segment / 2,
            input_window: Window::Hann,
            output_window: Window::Hann,
            estimator: frf_estimate::Estimator::H1,
            detrend: true,
        },
        choice,
        band: (0.0, f64::INFINITY),
        bell_mac: 0.8,
    }
}

#[test]
fn finds_two_modes_and_their_damping() {
    let fs = 20.0;
    let y = two_modes(200_000, fs);
    let id = identify(&y, fs, &settings(8192, Choice::Auto), &Deadline::none()).unwrap();
    assert_eq!(id.modes.len(), 2, "{:?}", id.modes);
    for (m, &(w, z, phi)) in id.modes.iter().zip(&TWO_MODES) {
        assert!((m.omega_n - w).abs() < 0.01 * w, "{m:?}");
        assert!((m.zeta - z).abs() < 0.2 * z, "{m:?}");
        assert!(m.bell.unwrap().extrema >= 2, "{m:?}");
        let phi: Vec<C64> = phi.iter().map(|&v| C64::new(v, 0.0)).collect();
        assert!(mac(&m.shape, &phi) > 0.99, "{m:?}");
    }
    assert_eq!(id.singular_values.len(), 2);
    assert_eq!(id.frequency_hz.len(), 4097);
    assert!(
        id.singular_values[0]
            .iter()
            .zip(&id.singular_values[1])
            .all(|(a, b)| a >= b)
    );
    // a pick 5 % off the second mode chooses it alone
    let near = identify(
        &y,
        fs,
        &settings(8192, Choice::Near(vec![17.0 * 1.05])),
        &Deadline::none(),
    )
    .unwrap();
    assert_eq!(near.modes.len(), 1);
    assert!((near.modes[0].omega_n - 17.0).abs() < 0.17);
    let far = settings(8192, Choice::Near(vec![11.0]));
    assert!(identify(&y, fs, &far, &Deadline::none()).is_err());
}

/// The spectrum of one mode, |1/(ωn² − ω² + 2iζωnω)|², at k f_s/N.
fn sdof(wn: f64, zeta: f64, n: usize, fs: f64) -> Vec<f64> {
    (0..=n / 2)
        .map(|b| {
            let w = std::f64::consts::TAU * b as f64 * fs / n as f64;
            1.0 / ((wn * wn - w * w).powi(2) + (2.0 * zeta * wn * w).powi(2))
        })
        .collect()
}

#[test]
fn efdd_reads_one_modes_damping_off_its_exact_bell() {
    let (fs, n) = (20.0, 8192);
    for (wn, zeta) in [(6.0, 0.02), (17.0, 0.05)] {
        let s = sdof(wn, zeta, n, fs);
        let b0 = (0..s.len()).max_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap();
        // the whole positive half: the correlation function of the mode
        let (w, z, used) = efdd(&s, 1, s.len() - 1, n, fs).unwrap();
        assert!(used >= 5, "{used}");
        assert!((w - wn).abs() < 2e-3 * wn, "{w} {wn}");
        assert!((z - zeta).abs() < 0.03 * zeta, "{z} {zeta}");
        let (w, z, _) = half_power(&s, b0, 1, s.len() - 1, &|b| {
            std::f64::consts::TAU * b as f64 * fs / n as f64
        });
        assert!(
            (w - wn).abs() < 4e-3 * wn && (z - zeta).abs() < 0.05 * zeta,
            "{w} {z}"
        );
    }
}

#[test]
fn prominence_is_over_the_higher_valley() {
    let s = [1.0, 5.0, 2.0, 8.0, 4.0, 4.5, 0.5];
    assert_eq!(prominence(&s, 3, 0, 6), 8.0);
    // 5 is parted from 8 by the valley 2, and from the edge by 1
    assert_eq!(prominence(&s, 1, 0, 6), 2.5);
    assert_eq!(prominence(&s, 5, 0, 6), 4.5 / 4.0);
    let peaks = chosen(&s, 0, 6, &Choice::Count(2), &|b| b as f64).unwrap();
    assert_eq!(peaks, [1, 3]);
}

/// An exact bell cut 3 half-power bandwidths either side of its peak:
/// the correlation function's decrement is 10–25 % off, the fit of the
/// spectrum exact, for a displacement's spectrum and an acceleration's
/// (ω⁴ times it).
#[test]
fn the_bell_fit_is_exact_where_the_cut_bell_misleads_the_decrement() {
    let (fs, n) = (2.0, 8192);
    let rad = |b: usize| std::f64::consts::TAU * b as f64 * fs / n as f64;
    for (wn, zeta) in [(1.31, 0.0245), (0.2846, 0.053)] {
        for power in [0, 4] {
            let s: Vec<f64> = sdof(wn, zeta, n, fs)
                .iter()
                .enumerate()
                .map(|(b, v)| v * rad(b).powi(power))
                .collect();
            let b0 = (0..s.len()).max_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap();
            let width = (3.0 * zeta * wn / std::f64::consts::TAU * n as f64 / fs) as usize;
            let (lo, hi) = (b0 - width, b0 + width);
            let (w, z, _) = efdd(&s, lo, hi, n, fs).unwrap();
            assert!((z / zeta - 1.0).abs() > 0.1, "{z} {zeta}");
            let (w, z) = bell_fit(&s, b0, lo, hi, &rad, (w, z), &Deadline::none())
                .unwrap()
                .unwrap();
            assert!((w - wn).abs() < 1e-9 * wn, "{w} {wn}");
            assert!((z - zeta).abs() < 1e-7 * zeta, "{z} {zeta}");
        }
    }
}

#[test]
fn a_comb_of_peaks_gives_at_most_the_most_modes() {
    // 80 peaks of 100 over valleys of 1
    let s: Vec<f64> = (0..240)
        .map(|b| if b % 3 == 1 { 100.0 } else { 1.0 })
        .collect();
    let all = chosen(&s, 0, 239, &Choice::Auto, &|b| b as f64).unwrap();
    assert_eq!(all.len(), MOST_MODES);
    assert!(all.windows(2).all(|w| w[0] < w[1]));
}
