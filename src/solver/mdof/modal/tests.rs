//! Unit tests of the undamped modal analysis against worked examples and
//! the orthogonality identities.

use super::*;
use crate::solver::mdof::model::{Spring, assemble};

fn chain(masses: &[f64], ks: &[f64], grounded_ends: (bool, bool)) -> Model {
    let n = masses.len();
    let mut springs = Vec::new();
    if grounded_ends.0 {
        springs.push(Spring {
            i: 0,
            j: None,
            stiffness: ks[0],
            damping: 0.0,
        });
    }
    for i in 0..n - 1 {
        springs.push(Spring {
            i,
            j: Some(i + 1),
            stiffness: ks[1 + i],
            damping: 0.0,
        });
    }
    if grounded_ends.1 {
        springs.push(Spring {
            i: n - 1,
            j: None,
            stiffness: ks[n],
            damping: 0.0,
        });
    }
    assemble(masses, &springs)
}

#[test]
fn two_equal_masses_of_5_2_3() {
    // ω = √(k/m), √(3k/m); shapes (1, 1) and (1, −1)
    let (k, m) = (4.0, 2.0);
    let model = chain(&[m, m], &[k, k, k], (true, true));
    let r = undamped(&model, None, Normalization::Max).unwrap();
    assert!(r.symmetric);
    assert!((r.modes[0].omega.unwrap() - (k / m).sqrt()).abs() < 1e-14);
    assert!((r.modes[1].omega.unwrap() - (3.0 * k / m).sqrt()).abs() < 1e-14);
    let s0 = &r.modes[0].shape;
    let s1 = &r.modes[1].shape;
    assert!(
        (s0[0] - 1.0).abs() < 1e-14 && (s0[1] - 1.0).abs() < 1e-14,
        "{s0}"
    );
    assert!(
        (s1[0] - 1.0).abs() < 1e-14 && (s1[1] + 1.0).abs() < 1e-14,
        "{s1}"
    );
}

#[test]
fn modal_mass_and_stiffness_match_the_matrices_for_every_normalization() {
    // a full (non-diagonal) SPD mass, a lumped chain, a free-free chain
    // (a rigid-body mode) and a non-symmetric model: φᵀMφ and φᵀKφ from
    // the matrices
    let n = 7;
    let mass = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            3.0 + i as f64
        } else {
            0.3 / (1.0 + (i as f64 - j as f64).abs())
        }
    });
    let stiffness = DMatrix::from_fn(n, n, |i, j| {
        let d = (i as f64 - j as f64).abs();
        if i == j {
            4.0 + 0.5 * i as f64
        } else {
            -1.0 / (1.0 + d * d)
        }
    });
    // the same equations with rows scaled (non-symmetric M and K, the
    // general path; the modes are unchanged)
    let rows = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
    let general = Model::dense(&rows * &mass, &rows * &stiffness, None);
    let models = [
        (Model::dense(mass, stiffness, None), true),
        (
            chain(
                &[1.0, 2.5, 0.7, 1.3],
                &[1.0, 2.0, 3.0, 1.5, 0.5],
                (true, true),
            ),
            true,
        ),
        (
            chain(&[1.0, 2.0, 3.0], &[0.0, 1.0, 2.0, 0.0], (false, false)),
            true,
        ),
        (general, false),
    ];
    for (model, symmetric) in &models {
        for norm in [Normalization::Mass, Normalization::Max, Normalization::Unit] {
            let r = undamped(model, None, norm).unwrap();
            assert_eq!(r.symmetric, *symmetric);
            for m in &r.modes {
                let mm = m.shape.dot(&(&model.mass * &m.shape));
                let mk = m.shape.dot(&(&model.stiffness * &m.shape));
                let tol = 1e-12 * (mm.abs() + mk.abs());
                assert!(
                    (m.modal_mass - mm).abs() <= tol,
                    "{norm:?}: {} vs {mm}",
                    m.modal_mass
                );
                assert!(
                    (m.modal_stiffness - mk).abs() <= tol,
                    "{norm:?}: {} vs {mk}",
                    m.modal_stiffness
                );
            }
        }
    }
}

#[test]
fn compute_frequencies_of_5_6_2_both_ways() {
    // ERRATA 3: k1=2, k2=1, k3=1 gives ω = 1.1756, 1.9021 ...
    let r = undamped(
        &chain(&[1.0, 1.0], &[2.0, 1.0, 1.0], (true, true)),
        None,
        Normalization::Unit,
    )
    .unwrap();
    assert!((r.modes[0].omega.unwrap() - 1.1756).abs() < 1e-4);
    assert!((r.modes[1].omega.unwrap() - 1.9021).abs() < 1e-4);
    // ... and the printed ω = 1, 2.236 belongs to k1=1, k2=2, k3=1
    let r = undamped(
        &chain(&[1.0, 1.0], &[1.0, 2.0, 1.0], (true, true)),
        None,
        Normalization::Unit,
    )
    .unwrap();
    assert!((r.modes[0].omega.unwrap() - 1.0).abs() < 1e-12);
    assert!((r.modes[1].omega.unwrap() - 5f64.sqrt()).abs() < 1e-12);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!((r.modes[0].shape[0] - h).abs() < 1e-12 && (r.modes[0].shape[1] - h).abs() < 1e-12);
    assert!((r.modes[1].shape[0] - h).abs() < 1e-12 && (r.modes[1].shape[1] + h).abs() < 1e-12);
}

#[test]
fn double_pendulum_of_5_6_1_both_paths() {
    // m1 = m2 = 1, L1 = L2 = 1: M = [[(m1+m2)L1, m2L2], [m2L1, m2L2]],
    // K = diag((m1+m2)g, m2 g); ω² = g(2 ∓ √2)
    let g = 9.81;
    let mass = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 1.0]);
    let stiffness = DMatrix::from_row_slice(2, 2, &[2.0 * g, 0.0, 0.0, g]);
    let model = Model::dense(mass.clone(), stiffness.clone(), None);
    let r = undamped(&model, None, Normalization::Mass).unwrap();
    assert!(r.symmetric);
    // the same equations with the first one multiplied by 3 (as written
    // in other coordinates) are not symmetric: the general path
    let d = DMatrix::from_diagonal(&DVector::from_vec(vec![3.0, 1.0]));
    let ns = Model::dense(&d * mass, &d * stiffness, None);
    let r2 = undamped(&ns, None, Normalization::Max).unwrap();
    assert!(!r2.symmetric);
    for r in [&r, &r2] {
        assert!((r.modes[0].eigenvalue - g * (2.0 - 2f64.sqrt())).abs() < 1e-10);
        assert!((r.modes[1].eigenvalue - g * (2.0 + 2f64.sqrt())).abs() < 1e-10);
    }
    // same shapes up to scale: (1, √2) and (1, −√2)
    for (m, sign) in r2.modes.iter().zip([1.0, -1.0]) {
        let ratio = m.shape[1] / m.shape[0];
        assert!((ratio - sign * 2f64.sqrt()).abs() < 1e-10, "{}", m.shape);
    }
}

#[test]
fn free_free_chain_has_a_rigid_body_mode() {
    let model = chain(&[1.0, 2.0, 3.0], &[0.0, 5.0, 7.0, 0.0], (false, false));
    let r = undamped(&model, None, Normalization::Mass).unwrap();
    assert!(r.modes[0].rigid && r.modes[0].omega == Some(0.0));
    let s = &r.modes[0].shape;
    assert!((s[0] - s[1]).abs() < 1e-12 && (s[1] - s[2]).abs() < 1e-12);
    assert!((r.modes[0].modal_mass - 1.0).abs() < 1e-12);
}

#[test]
fn negative_stiffness_gives_an_unstable_mode() {
    let model = Model::dense(
        DMatrix::identity(1, 1),
        DMatrix::from_element(1, 1, -4.0),
        None,
    );
    let r = undamped(&model, None, Normalization::Mass).unwrap();
    assert_eq!(r.modes[0].omega, None);
    assert_eq!(r.modes[0].growth_rate, Some(2.0));
}

#[test]
fn repeated_eigenvalues_give_an_orthonormal_basis_and_a_warning() {
    // three equal masses on equal springs to the ground, uncoupled
    let springs: Vec<Spring> = (0..3)
        .map(|i| Spring {
            i,
            j: None,
            stiffness: 2.0,
            damping: 0.0,
        })
        .collect();
    let model = assemble(&[1.0, 1.0, 1.0], &springs);
    let r = undamped(&model, None, Normalization::Mass).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, ModalWarning::Repeated { .. })),
        "{:?}",
        r.warnings
    );
    let phi = DMatrix::from_columns(&r.modes.iter().map(|m| m.shape.clone()).collect::<Vec<_>>());
    assert!((phi.transpose() * &model.mass * &phi - DMatrix::identity(3, 3)).norm() < 1e-12);
}

#[test]
fn damped_modes_of_a_single_oscillator() {
    // m = 1, k = 4, c = 0.4: λ = −ζωn ± iωd with ωn = 2, ζ = 0.1
    let model = Model::dense(
        DMatrix::identity(1, 1),
        DMatrix::from_element(1, 1, 4.0),
        Some(DMatrix::from_element(1, 1, 0.4)),
    );
    let mut w = Vec::new();
    let d = damped(&model, &mut w).unwrap();
    assert_eq!(d.len(), 1);
    assert!((d[0].omega_n.unwrap() - 2.0).abs() < 1e-12);
    assert!((d[0].zeta.unwrap() - 0.1).abs() < 1e-12);
    assert!((d[0].omega_d.unwrap() - 2.0 * (0.99f64).sqrt()).abs() < 1e-12);
    // overdamped: two real eigenvalues, no negative frequencies
    let over = Model::dense(
        DMatrix::identity(1, 1),
        DMatrix::from_element(1, 1, 4.0),
        Some(DMatrix::from_element(1, 1, 10.0)),
    );
    let d = damped(&over, &mut w).unwrap();
    assert_eq!(d.len(), 2);
    assert!(
        d.iter()
            .all(|m| !m.oscillatory && m.omega_n.is_none() && m.decay_rate > 0.0)
    );
    let prod: f64 = d.iter().map(|m| m.decay_rate).product();
    assert!((prod - 4.0).abs() < 1e-10); // λ₁λ₂ = k/m
}
