//! Random response against closed forms: an SDOF under white base
//! acceleration (σ_z² = G/(8ζωn³), σ_ż² = G/(8ζωn), σ_ẍ² = Miles² (1 +
//! 4ζ²)), the PSD's own integral, and a rank-one cross-spectral matrix.

use super::*;
use crate::solver::mdof::model::{Spring, assemble};

fn sdof(m: f64, k: f64, c: f64) -> Model {
    let mut model = assemble(
        &[m],
        &[Spring {
            i: 0,
            j: None,
            stiffness: k,
            damping: c,
        }],
    );
    if c == 0.0 {
        model.damping = None;
    }
    model
}

fn white(lo: f64, hi: f64, g: f64) -> Psd {
    Psd {
        frequency_hz: vec![lo, hi],
        values: vec![g, g],
        interpolation: Interpolation::LogLog,
    }
}

fn rel(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        ((got - want) / want).abs() <= tol,
        "{what}: got {got}, want {want} (relative {:e}, tolerance {tol:e})",
        ((got - want) / want).abs()
    );
}

#[test]
fn white_base_acceleration_gives_the_closed_forms_and_miles() {
    for (m, k, zeta) in [(2.0f64, 8e4f64, 0.05f64), (1.0, 1e3, 0.3), (5.0, 2e6, 1e-6)] {
        let wn: f64 = (k / m).sqrt();
        let c = 2.0 * zeta * (k * m).sqrt();
        let fn_hz = wn / TAU;
        let g = 0.04;
        let psd = white(fn_hz * 1e-5, fn_hz * 1e5, g);
        let model = sdof(m, k, c);
        let r = response(
            &model,
            &Distribution::Base(vec![1.0]),
            &psd,
            &[0],
            &[],
            &Deadline::none(),
        )
        .unwrap();
        let v = r.variances[0];
        let what = format!("ζ {zeta}");
        rel(&what, v.displacement, g / (8.0 * zeta * wn.powi(3)), 1e-5);
        rel(&what, v.velocity, g / (8.0 * zeta * wn), 1e-5);
        let exact = miles(fn_hz, zeta, g).powi(2) * (1.0 + 4.0 * zeta * zeta);
        rel(&what, v.absolute_acceleration.unwrap(), exact, 1e-5);
    }
}

#[test]
fn a_force_psd_gives_the_receptance_integral() {
    // σ_x² = ∫ G |1/(k − mω² + icω)|² df = G/(2π) · π/(2kc) over the whole line
    let (m, k, c) = (3.0f64, 1.2e4f64, 18.0f64);
    let fn_hz = (k / m).sqrt() / TAU;
    let g = 2.5;
    let r = response(
        &sdof(m, k, c),
        &Distribution::Force(vec![1.0]),
        &white(fn_hz * 1e-6, fn_hz * 1e6, g),
        &[0],
        &[fn_hz],
        &Deadline::none(),
    )
    .unwrap();
    rel("σ_x²", r.variances[0].displacement, g / (4.0 * k * c), 1e-5);
    assert!(r.variances[0].absolute_acceleration.is_none());
    // at fn, |X|² = 1/(cωn)²
    let wn = TAU * fn_hz;
    rel("S_xx(fn)", r.cross[0][0][0].re, g / (c * wn).powi(2), 1e-9);
}

#[test]
fn the_psd_integral_is_its_closed_form() {
    for interpolation in [Interpolation::LogLog, Interpolation::Linear] {
        let psd = Psd {
            frequency_hz: vec![20.0, 80.0, 350.0, 2000.0],
            values: vec![0.01, 0.04, 0.04, 0.007],
            interpolation,
        };
        let n = 2_000_000;
        let (lo, hi) = (20.0f64, 2000.0f64);
        // the trapezoid rule on a fine log grid
        let mut sum = 0.0;
        let mut prev = (lo, psd.at(lo));
        for i in 1..=n {
            let f = lo * (hi / lo).powf(i as f64 / n as f64);
            let g = psd.at(f);
            sum += 0.5 * (g + prev.1) * (f - prev.0);
            prev = (f, g);
        }
        rel(&format!("{interpolation:?}"), psd.mean_square(), sum, 1e-9);
        assert_eq!(psd.at(19.0), 0.0);
        assert_eq!(psd.at(80.0), 0.04);
    }
}

#[test]
fn many_dof_cross_spectra_are_hermitian_and_rank_one() {
    let springs = vec![
        Spring {
            i: 0,
            j: None,
            stiffness: 4e3,
            damping: 3.0,
        },
        Spring {
            i: 0,
            j: Some(1),
            stiffness: 2e3,
            damping: 0.5,
        },
        Spring {
            i: 1,
            j: Some(2),
            stiffness: 1e3,
            damping: 0.0,
        },
    ];
    let model = assemble(&[1.0, 2.0, 0.5], &springs);
    let psd = white(0.5, 200.0, 1.0);
    let grid: Vec<f64> = (1..50).map(|i| 4.0 * i as f64).collect();
    let r = response(
        &model,
        &Distribution::Base(vec![1.0; 3]),
        &psd,
        &[0, 1, 2],
        &grid,
        &Deadline::none(),
    )
    .unwrap();
    for s in &r.cross {
        for j in 0..3 {
            for k in 0..3 {
                let d = s[j][k] - s[k][j].conj();
                assert!(d.norm() <= 1e-12 * s[j][j].re.max(s[k][k].re), "Hermitian");
                // one input: |S_jk|² = S_jj S_kk
                let gap = s[j][k].norm_sqr() - s[j][j].re * s[k][k].re;
                assert!(
                    gap.abs() <= 1e-9 * s[j][j].re * s[k][k].re + 1e-300,
                    "rank one"
                );
            }
        }
    }
    assert!(r.variances.iter().all(|v| v.displacement > 0.0));
}

#[test]
fn an_undamped_model_is_refused() {
    let e = response(
        &sdof(1.0, 1.0, 0.0),
        &Distribution::Force(vec![1.0]),
        &white(0.01, 1.0, 1.0),
        &[0],
        &[],
        &Deadline::none(),
    );
    assert!(matches!(e, Err(SolverError::InvalidInput { .. })));
}
