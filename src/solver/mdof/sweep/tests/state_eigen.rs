//! The complex-mode expansions: the physical and modal state forms, their
//! modes against the physical state matrix's, and the check that sends a
//! wrong expansion to the exact path.

use super::*;

/// The same expansion built from the physical state matrix A (with M
/// and C) and from the state form in modal coordinates.
fn both_state_expansions(model: &Model, f: &DVector<C64>, outputs: &[usize]) -> [Evaluator; 2] {
    let Some(Modal::Coupled(coupled)) = modal_expansion(model, f, outputs).unwrap() else {
        panic!("the damping should couple the modes");
    };
    let (modal, _) = modal_state_expansion(&coupled, outputs)
        .unwrap()
        .expect("modal form");
    let (a, _) = state_and_input(model, f).unwrap();
    let physical = symmetric_state_expansion(model, &a, f, outputs)
        .unwrap()
        .expect("physical form");
    [modal, physical]
}

#[test]
fn modal_and_physical_state_forms_agree_with_direct_solves() {
    // light and heavy dashpots everywhere, and a free-free chain held
    // by a dashpot alone (a rigid-body mode: λᵣ = 0, unscaled in the
    // modal form; the state matrix's eigenvalue 0 is simple)
    let mut free = chain(5, 0.3, false);
    free.stiffness[(0, 0)] -= 1.0;
    let (rigid, _) = linalg::sym_gen_eigen(&free.stiffness, &free.mass)
        .unwrap()
        .unwrap();
    assert!(rigid[0].abs() < 1e-12, "{rigid:?}");
    for model in [chain(6, 0.08, false), chain(5, 30.0, false), free] {
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        for (which, e) in both_state_expansions(&model, &f, &outputs)
            .into_iter()
            .enumerate()
        {
            assert_eq!(e.method(), Method::StateEigen);
            agrees_with_direct_solves(&model, &f, &e, &format!("form {which}, n = {n}"));
        }
    }
}

/// The physical state matrix's eigenvalues in the closed upper half plane.
fn physical_spectrum(model: &Model) -> Vec<C64> {
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.0; n]);
    let (a, _) = state_and_input(model, &f).unwrap();
    let (lambda, _) = linalg::eigen(&a).unwrap();
    lambda.into_iter().filter(|l| l.im >= 0.0).collect()
}

/// Whichever path [`reduce`] takes, its response within 10⁻¹⁰ of direct
/// solves.
fn sweep_agrees_with_direct_solves(model: &Model, what: &str) -> Method {
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let e = reduce(model, &f, &outputs).unwrap();
    agrees_with_direct_solves(model, &f, &e, what);
    e.method()
}

#[test]
fn the_modal_state_modes_are_the_physical_state_matrix_s() {
    for model in [
        chain(6, 0.08, false),
        chain(40, 0.05, false),
        chain(25, 0.5, false),
        chain(8, 3.0, false),
    ] {
        let n = model.dofs();
        let (lambda_r, d, top) = linked_modes(&model);
        let (modal, q) = dense_state_modes(&lambda_r, &d, top).unwrap().unwrap();
        same_spectrum(&modal, &physical_spectrum(&model), 1e-10)
            .unwrap_or_else(|e| panic!("n = {n}: {e}"));
        // each pair solves λ²q + λDq + Λq = 0
        let dq = times(&d, &q);
        for (k, &l) in modal.iter().enumerate() {
            let qk = q.column(k);
            let scale = qk.iter().fold(0.0f64, |m, x| m.max(x.norm()));
            for i in 0..lambda_r.len() {
                let r = qk[i] * (l * l + lambda_r[i]) + dq[(i, k)] * l;
                assert!(
                    r.norm() <= 1e-9 * scale * (1.0 + l.norm_sqr() + top),
                    "n = {n}, λ = {l}"
                );
            }
        }
        sweep_agrees_with_direct_solves(&model, &format!("chain of {n}"));
    }
}

#[test]
fn the_expansion_check_catches_a_missing_or_moved_mode() {
    let model = chain(12, 0.1, false);
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let Some(Modal::Coupled(coupled)) = modal_expansion(&model, &f, &outputs).unwrap() else {
        panic!("the damping should couple the modes");
    };
    let (_, spectral) = modal_state_expansion(&coupled, &outputs)
        .unwrap()
        .expect("well-conditioned");
    assert!(solves_modal_equation(&coupled, &spectral));
    let physical = Dynamic::of(&model);
    assert!(spectral.mapped(&coupled.phi).solves(&physical, &f));
    // one mode left out
    let k = spectral.lambda.len() / 2;
    let mut fewer = spectral.mapped(&coupled.phi);
    fewer.lambda.remove(k);
    fewer.conj.remove(k);
    fewer.shapes = fewer.shapes.remove_column(k);
    fewer.lefts = fewer.lefts.remove_column(k);
    assert!(!fewer.solves(&physical, &f));
    // the lowest, most lightly damped mode's eigenvalue moved by 10⁻⁶ of
    // itself: its peak moves by about 3·10⁻⁴ of the largest response (a middle
    // mode's, under its smaller peak, by less than the 10⁻⁹ accepted)
    let lowest = (0..spectral.lambda.len())
        .min_by(|&a, &b| {
            spectral.lambda[a]
                .norm()
                .total_cmp(&spectral.lambda[b].norm())
        })
        .unwrap();
    let mut moved = spectral.mapped(&coupled.phi);
    moved.lambda[lowest] *= 1.0 + 1e-6;
    assert!(!moved.solves(&physical, &f));
}

#[test]
fn twin_chains_with_double_eigenvalues_agree_with_direct_solves() {
    // two identical, unconnected damped chains: every eigenvalue is
    // double and semisimple (one eigenvector per chain), where an
    // eigensolver's vectors need not be the symmetric expansion's
    let one = chain(5, 0.1, false);
    let n = 2 * one.dofs();
    let mut twin = one.clone();
    let grow = |m: &DMatrix<f64>| {
        let h = m.nrows();
        DMatrix::from_fn(2 * h, 2 * h, |i, j| {
            if i / h == j / h {
                m[(i % h, j % h)]
            } else {
                0.0
            }
        })
    };
    twin.mass = grow(&one.mass);
    twin.stiffness = grow(&one.stiffness);
    twin.damping = one.damping.as_ref().map(grow);
    assert_eq!(twin.dofs(), n);
    let (lambda_r, d, top) = linked_modes(&twin);
    let (modal, _) = dense_state_modes(&lambda_r, &d, top).unwrap().unwrap();
    same_spectrum(&modal, &physical_spectrum(&twin), 1e-9).unwrap();
    sweep_agrees_with_direct_solves(&twin, "twin chains");
}

#[test]
fn a_linked_rigid_body_mode_is_kept_unscaled_in_the_modal_state_form() {
    // free-free with a dashpot to the ground: the rigid-body mode is
    // damped, so linked, and λ = 0 has no Λ^−½
    let mut free = chain(6, 0.3, false);
    free.stiffness[(0, 0)] -= 1.0;
    let (lambda_r, _, top) = linked_modes(&free);
    assert!(
        lambda_r
            .iter()
            .any(|l| l.abs() <= SweepParams::DEFAULT.rigid_mode * top)
    );
    check_against_direct(&free, Method::StateEigen);
}

#[test]
fn an_indefinite_symmetric_mass_takes_the_physical_state_form() {
    // no modal coordinates without a definite M: the physical A, with
    // the symmetric left eigenvectors, still gives the exact response
    let mut model = chain(4, 0.2, false);
    model.mass[(3, 3)] = -0.5;
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
    let outputs: Vec<usize> = (0..n).collect();
    assert!(modal_expansion(&model, &f, &outputs).unwrap().is_none());
    check_against_direct(&model, Method::StateEigen);
}

/// Two copies of `one`, joined by a spring of stiffness `eps` between
/// their last masses: every eigenvalue is split into a pair ~eps apart.
fn weakly_joined_twins(one: &Model, eps: f64) -> Model {
    let h = one.dofs();
    let grow = |m: &DMatrix<f64>| {
        DMatrix::from_fn(2 * h, 2 * h, |i, j| {
            if i / h == j / h {
                m[(i % h, j % h)]
            } else {
                0.0
            }
        })
    };
    let mut twin = one.clone();
    twin.mass = grow(&one.mass);
    twin.stiffness = grow(&one.stiffness);
    twin.damping = one.damping.as_ref().map(grow);
    for (i, j, v) in [(h - 1, h - 1, eps), (2 * h - 1, 2 * h - 1, eps)] {
        twin.stiffness[(i, j)] += v;
    }
    twin.stiffness[(h - 1, 2 * h - 1)] -= eps;
    twin.stiffness[(2 * h - 1, h - 1)] -= eps;
    twin
}

#[test]
fn every_sweep_path_agrees_with_direct_solves_on_near_degenerate_models() {
    // Without the expansion check the 300-DOF chain's sweep took the dense
    // eigensolver's modes, off by 1.4·10⁻³ of the largest response (its
    // vectors on near-double eigenvalues); each such expansion must be
    // caught and sent to an exact path.
    // The grid reaches past the highest natural frequency and holds
    // every fifth of them, where the response is most sensitive, from the
    // tenth on: about the lowest few, K − ω²M + iωC is so ill-conditioned
    // that a direct solve and the Hessenberg path differ by 10⁻⁸ there.
    for (name, model) in [
        ("banded dashpot chain, 300 DOFs", banded_dashpot_chain(300)),
        ("banded dashpot chain, 400 DOFs", banded_dashpot_chain(400)),
        (
            "weakly joined twin chains, 2 × 150 DOFs",
            weakly_joined_twins(&chain(150, 0.05, false), 1e-6),
        ),
    ] {
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let e = reduce(&model, &f, &outputs).unwrap();
        let (undamped, _) = linalg::sym_gen_eigen(&model.stiffness, &model.mass)
            .unwrap()
            .unwrap();
        let top = undamped.iter().fold(0.0f64, |m, &l| m.max(l)).sqrt();
        let low = undamped[10].sqrt();
        let mut omegas: Vec<f64> = (0..40)
            .map(|j| low + (top * 1.05 - low) * j as f64 / 39.0)
            .collect();
        omegas.extend(undamped.iter().skip(10).step_by(5).map(|l| l.sqrt()));
        let grid = evaluate(&e, &omegas, n, 0, &Deadline::none()).unwrap();
        let (mut error, mut largest) = (0.0f64, 0.0f64);
        for (j, &w) in omegas.iter().enumerate() {
            let direct = steady_state(&model, &f, w).unwrap();
            for (o, d) in direct.iter().enumerate() {
                let got = grid[o][j].expect("finite");
                error = error.max((got - d).norm());
                largest = largest.max(d.norm());
            }
        }
        eprintln!("{name}: {:?}, {:e}", e.method(), error / largest);
        assert!(
            error <= 1e-9 * largest,
            "{name} ({:?}): off by {:e} of the largest response",
            e.method(),
            error / largest
        );
    }
}
