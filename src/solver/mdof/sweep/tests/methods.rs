//! Method selection, the modal and low-rank paths, and the Hessenberg
//! fallback, each against direct complex solves.

use super::*;

#[test]
fn every_method_agrees_with_pointwise_solves() {
    let mut rayleigh = chain(6, 0.0, false);
    rayleigh.add_rayleigh(0.02, 0.01);
    check_against_direct(&rayleigh, Method::ModalSuperposition);
    let mut modal = chain(5, 0.0, false);
    modal.add_modal_damping(&[0.02]).unwrap();
    check_against_direct(&modal, Method::ModalSuperposition);
    check_against_direct(&chain(7, 0.08, true), Method::LowRankDamping);
    check_against_direct(&chain(6, 0.08, false), Method::StateEigen);
    check_against_direct(&chain(4, 0.0, false), Method::ModalSuperposition);
}

#[test]
fn low_rank_damping_is_exact_at_and_near_the_undamped_frequencies() {
    // one dashpot at mass 1 and one between masses 3 and 4 (rank 2);
    // Λ − ω² vanishes at each ωᵣ, where the Woodbury split must hold
    let mut model = chain(24, 0.0, false);
    for (i, j, c) in [
        (0, 0, 0.3),
        (3, 3, 0.1),
        (4, 4, 0.1),
        (3, 4, -0.1),
        (4, 3, -0.1),
    ] {
        model.damping.get_or_insert_with(|| DMatrix::zeros(24, 24))[(i, j)] += c;
    }
    model.damping_kind = DampingKind::General;
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.4; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let e = reduce(&model, &f, &outputs).unwrap();
    assert_eq!(e.method(), Method::LowRankDamping);
    let (lambda, _) = linalg::sym_gen_eigen(&model.stiffness, &model.mass)
        .unwrap()
        .unwrap();
    let mut omegas = vec![0.0, 1e-3];
    for l in lambda {
        let w = l.sqrt();
        omegas.extend([w, w * (1.0 + 1e-9), w * (1.0 - 5e-4), w * (1.0 + 2e-3)]);
    }
    for w in omegas {
        let direct = steady_state(&model, &f, w).unwrap();
        let got = e.at(w).unwrap();
        for o in 0..n {
            assert!(
                (got[o] - direct[o]).norm() <= 1e-9 * direct.norm(),
                "ω={w} dof {o}: {} vs {}",
                got[o],
                direct[o]
            );
        }
    }
}

#[test]
fn state_expansion_handles_overdamped_and_non_symmetric_models() {
    // a heavy dashpot on mass 1: real (overdamped) poles beside pairs
    let heavy = chain(5, 30.0, false);
    let (lambda, _) = linalg::eigen(&state_form(&heavy).unwrap().a).unwrap();
    assert!(lambda.iter().any(|l| l.im == 0.0), "{lambda:?}");
    check_against_direct(&heavy, Method::StateEigen);
    // a follower-force-like non-symmetric K: the V⁻¹ expansion
    let mut skew = chain(4, 0.1, false);
    skew.stiffness[(0, 1)] += 0.2;
    assert!(!skew.is_symmetric());
    check_against_direct(&skew, Method::StateEigen);
}

#[test]
fn a_rigid_body_mode_without_damping_is_on_its_own() {
    // free-free, dashpots only between the masses: λ = 0 is a double,
    // defective eigenvalue of the state matrix (x = a + bt), which the
    // eigensolver splits into ±7·10⁻⁹ with κ ≈ 7·10⁷; the rigid-body
    // mode's row of D = ΦᵀCΦ is zero, so it is split off exactly
    let mut free = chain(5, 0.3, false);
    free.stiffness[(0, 0)] -= 1.0;
    free.damping.as_mut().unwrap()[(0, 0)] -= 0.3;
    let n = free.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let Some(Modal::Coupled(coupled)) = modal_expansion(&free, &f, &outputs).unwrap() else {
        panic!("the damping should couple the modes");
    };
    assert_eq!(
        decoupled_modes(&coupled.d).0,
        vec![0],
        "only the rigid-body mode is alone"
    );
    // the physical state form holds the defective eigenvalue and declines
    let (a, _) = state_and_input(&free, &f).unwrap();
    assert!(
        symmetric_state_expansion(&free, &a, &f, &outputs)
            .unwrap()
            .is_none()
    );
    let e = reduce(&free, &f, &outputs).unwrap();
    assert_eq!(e.method(), Method::StateEigen);
    let Evaluator::Expansion {
        coefficients: Coefficients::Terms(terms),
        ..
    } = &e
    else {
        panic!("an expansion");
    };
    assert!(
        matches!(terms[0], Term::Mode { lambda, .. } if lambda.abs() < 1e-12),
        "{:?}",
        terms[0]
    );
    agrees_with_direct_solves(&free, &f, &e, "rigid mode on its own");
    let hessenberg = reduce_by_hessenberg(&free, &f, &outputs).unwrap();
    agrees_with_direct_solves(&free, &f, &hessenberg, "Hessenberg");
    // and the extrema are those of the Hessenberg reduction, which
    // needs no eigenvectors
    let omegas: Vec<f64> = (1..120).map(|i| i as f64 * 0.025).collect();
    let found = |e: &Evaluator| {
        let grid = evaluate(e, &omegas, n, 0, &Deadline::none()).unwrap();
        extrema(e, &omegas, &grid, 0, &Deadline::none()).unwrap()
    };
    let ((res, anti), (res_h, anti_h)) = (found(&e), found(&hessenberg));
    for (ours, theirs, what) in [
        (&res, &res_h, "resonances"),
        (&anti, &anti_h, "anti-resonances"),
    ] {
        assert!(!ours.is_empty(), "{what}: none found");
        assert_eq!(ours.len(), theirs.len(), "{what}: {ours:?} vs {theirs:?}");
        for (x, y) in ours.iter().zip(theirs.iter()) {
            assert_eq!(x.output, y.output, "{what}: {x:?} vs {y:?}");
            assert!(
                (x.omega - y.omega).abs() <= 1e-6 * y.omega,
                "{what}: {x:?} vs {y:?}"
            );
        }
    }
}

#[test]
fn the_low_rank_resonance_search_takes_the_complex_modes_when_they_pay() {
    assert!(
        !expansion_pays(200, 1, 1),
        "one output: Woodbury is cheaper"
    );
    assert!(expansion_pays(200, 1, 200) && expansion_pays(200, 25, 3));
    // a 40-mass chain with a dashpot on its first mass: low rank
    let model = chain(40, 0.2, true);
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let e = reduce(&model, &f, &outputs).unwrap();
    assert_eq!(e.method(), Method::LowRankDamping);
    let search = e
        .for_refinement(n, &Deadline::none())
        .unwrap()
        .expect("the complex modes pay for 40 outputs");
    assert_eq!(search.method(), Method::StateEigen);
    agrees_with_direct_solves(&model, &f, &search, "the low-rank model's complex modes");
    let passed = Deadline::after(Duration::ZERO);
    assert!(
        e.for_refinement(n, &passed).unwrap().is_none(),
        "no eigendecomposition that cannot end before the deadline"
    );
    // every extremum found is a local extremum of the direct solve, and
    // the search by Woodbury alone finds no strong one it lacks
    let omegas: Vec<f64> = (1..150).map(|i| i as f64 * 0.02).collect();
    let grid = evaluate(&e, &omegas, n, 0, &Deadline::none()).unwrap();
    let (res, anti) = extrema(&e, &omegas, &grid, 0, &Deadline::none()).unwrap();
    let (res_w, anti_w) = search_extrema(&e, &e, &omegas, &grid, 0, &Deadline::none()).unwrap();
    let direct = |x: &Extremum, w: f64| steady_state(&model, &f, w).unwrap()[x.output].norm();
    let largest: Vec<f64> = grid
        .iter()
        .map(|s| s.iter().flatten().map(|x| x.norm()).fold(0.0, f64::max))
        .collect();
    for (found, by_woodbury, peak) in [(&res, &res_w, true), (&anti, &anti_w, false)] {
        let strong = |x: &&Extremum| !x.at_noise && x.amplitude.unwrap() > 1e-6 * largest[x.output];
        assert!(found.iter().filter(strong).count() > n, "{found:?}");
        for x in found.iter().filter(strong) {
            let (at, left, right) = (
                direct(x, x.omega),
                direct(x, x.omega * (1.0 - 1e-6)),
                direct(x, x.omega * (1.0 + 1e-6)),
            );
            let extremal = if peak {
                at >= left.max(right) * (1.0 - 1e-12)
            } else {
                at <= left.min(right) * (1.0 + 1e-12)
            };
            assert!(
                extremal,
                "{x:?}: |X| = {left:e}, {at:e}, {right:e} by direct solves"
            );
        }
        for y in by_woodbury.iter().filter(strong) {
            assert!(
                found
                    .iter()
                    .any(|x| x.output == y.output && (x.omega - y.omega).abs() <= 1e-6 * y.omega),
                "{y:?} found by Woodbury alone"
            );
        }
    }
}

#[test]
fn decoupled_modes_are_the_rows_of_d_without_off_diagonal_entries() {
    let d = DMatrix::from_row_slice(
        4,
        4,
        &[
            1.0, 0.0, 0.0, 1e-12, //
            0.0, 2.0, 0.5, 0.0, //
            0.0, 0.5, 3.0, 0.0, //
            1e-12, 0.0, 0.0, 0.0,
        ],
    );
    assert_eq!(decoupled_modes(&d), (vec![0, 3], vec![1, 2]));
    assert_eq!(
        decoupled_modes(&DMatrix::identity(2, 2)),
        (vec![0, 1], vec![])
    );
}

#[test]
fn defective_state_matrix_falls_back_to_hessenberg() {
    // two identical critically damped oscillators, one coupled by a
    // dashpot: the state matrix has a defective eigenvalue
    let springs = [
        Spring {
            i: 0,
            j: None,
            stiffness: 4.0,
            damping: 4.0,
        },
        Spring {
            i: 1,
            j: None,
            stiffness: 4.0,
            damping: 4.0,
        },
    ];
    let mut model = assemble(&[1.0, 1.0], &springs);
    model.damping_kind = crate::solver::mdof::model::DampingKind::General;
    let f = complex_force(&[1.0, 0.5], &[0.0, 0.0]);
    let e = reduce(&model, &f, &[0, 1]).unwrap();
    // classical here (C = K), so the modal path is taken; break it
    assert_eq!(e.method(), Method::ModalSuperposition);
    let mut skew = model.clone();
    skew.damping.as_mut().unwrap()[(0, 0)] = 4.0;
    skew.stiffness[(0, 1)] = 1e-9;
    skew.stiffness[(1, 0)] = 1e-9;
    let e = reduce(&skew, &f, &[0, 1]).unwrap();
    for w in [0.3, 2.0, 5.0] {
        let direct = steady_state(&skew, &f, w).unwrap();
        let got = e.at(w).unwrap();
        for o in 0..2 {
            assert!(
                (got[o] - direct[o]).norm() <= 1e-7 * direct[o].norm(),
                "{:?} ω={w}",
                e.method()
            );
        }
    }
}

#[test]
fn hessenberg_grid_agrees_with_pointwise_solves() {
    // dashpots on every spring, forced through the Hessenberg path; a
    // grid longer than one block and not a multiple of the lane count
    let model = chain(9, 0.07, false);
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.2; n]);
    let outputs = [0, 4, 8];
    let e = reduce_by_hessenberg(&model, &f, &outputs).unwrap();
    assert_eq!(e.method(), Method::Hessenberg);
    let omegas: Vec<f64> = (0..301).map(|k| 0.01 * k as f64).collect();
    let grid = evaluate(&e, &omegas, outputs.len(), 1, &Deadline::none()).unwrap();
    for (j, &w) in omegas.iter().enumerate() {
        let direct = steady_state(&model, &f, w).unwrap();
        for (o, &dof) in outputs.iter().enumerate() {
            let want = derivative(direct[dof], w, 1);
            let got = grid[o][j].unwrap();
            assert!(
                (got - want).norm() <= 1e-11 * direct.norm().max(1e-300) * w.max(1.0),
                "ω={w} dof {dof}: {got} vs {want}"
            );
            let one = e.at_output(o, w).unwrap();
            assert!((one - direct[dof]).norm() <= 1e-11 * direct.norm(), "ω={w}");
        }
    }
}
