//! Partial fractions and blocked grid evaluation against pointwise solves.

use super::*;

#[test]
fn partial_fractions_agree_with_the_expansion() {
    let mut rayleigh = chain(6, 0.0, false);
    rayleigh.add_rayleigh(0.02, 0.01);
    let mut skew = chain(4, 0.1, false);
    skew.stiffness[(0, 1)] += 0.2;
    // pairs, overdamped real poles, a non-symmetric K, modes
    for (model, method) in [
        (chain(6, 0.08, false), Method::StateEigen),
        (chain(5, 30.0, false), Method::StateEigen),
        (skew, Method::StateEigen),
        (rayleigh, Method::ModalSuperposition),
    ] {
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let e = reduce(&model, &f, &outputs).unwrap();
        assert_eq!(e.method(), method);
        for o in 0..n {
            let out = e.output(o, 5.0);
            let fr = out.fractions.as_ref().expect("independent terms");
            for j in 0..500 {
                let w = j as f64 * 0.01;
                let exact = e.at_output(o, w).unwrap();
                // the dispatched path (AVX2 here) and the portable one
                for fast in [fr.at(w).unwrap(), fr.sum(pulp::Scalar::new(), w).unwrap()] {
                    assert!(
                        (fast - exact).norm() <= 1e-13 * exact.norm().max(1e-300),
                        "{method:?} dof {o} ω={w}: {fast} vs {exact}"
                    );
                }
            }
        }
        // and the per-output evaluator against a direct complex solve
        for w in [0.05, 0.7, 1.31, 2.9] {
            let direct = steady_state(&model, &f, w).unwrap();
            for o in 0..n {
                let got = e.output(o, 5.0).at(w).unwrap();
                assert!(
                    (got - direct[o]).norm() <= 1e-10 * direct[o].norm().max(1e-3),
                    "{method:?} dof {o} ω={w}: {got} vs {}",
                    direct[o]
                );
            }
        }
    }
}

#[test]
fn partial_fractions_leave_singular_and_huge_cases_to_exact_division() {
    // undamped: at ω = 1 (a natural frequency of 5.6.4's chain) the
    // fast path declines and the exact one reports the singularity
    let model = two_equal_masses();
    let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
    let e = reduce(&model, &f, &[0, 1]).unwrap();
    let out = e.output(0, 2.0);
    assert!(out.fractions.as_ref().unwrap().at(1.0).is_none());
    assert!(out.at(1.0).is_none());
    let w = 0.5;
    assert!((out.at(w).unwrap() - e.at_output(0, w).unwrap()).norm() <= 1e-15);
    // a frequency bound so large that |d|² could overflow: no fast path
    assert!(e.output(0, 1e200).fractions.is_none());
    // low-rank and Hessenberg evaluators have no fast path
    let low = reduce(
        &chain(7, 0.08, true),
        &complex_force(&[1.0; 7], &[0.0; 7]),
        &[2],
    )
    .unwrap();
    assert_eq!(low.method(), Method::LowRankDamping);
    assert!(low.output(0, 5.0).fractions.is_none());
}

#[test]
fn batched_and_pointwise_evaluation_agree() {
    for model in [chain(6, 0.1, true), {
        let mut m = chain(5, 0.0, false);
        m.add_rayleigh(0.01, 0.02);
        m
    }] {
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.2; n]);
        let outputs: Vec<usize> = (0..n).rev().collect();
        let e = reduce(&model, &f, &outputs).unwrap();
        let omegas: Vec<f64> = (0..700).map(|i| 0.01 + i as f64 * 0.005).collect();
        let batch = evaluate(&e, &omegas, n, 1, &Deadline::none()).unwrap();
        for (j, &w) in omegas.iter().enumerate().step_by(37) {
            let x = e.at(w).unwrap();
            for o in 0..n {
                let want = derivative(x[o], w, 1);
                assert!((batch[o][j].unwrap() - want).norm() <= 1e-12 * want.norm().max(1e-12));
            }
        }
    }
}

/// The polar form, on threads (above `POLAR_THREADS_FROM`) or not, is each
/// value's modulus and lag phase at its own output and frequency, a
/// singular point staying `None`.
#[test]
fn polar_form_is_each_values_modulus_and_phase_in_place() {
    use crate::solver::{lag_phase, modulus};
    for (outputs, len) in [
        (3, 10),
        (
            37,
            1 + crate::solver::mdof::sweep::grid::POLAR_THREADS_FROM / 30,
        ),
    ] {
        let responses: Vec<Vec<Option<C64>>> = (0..outputs)
            .map(|o| {
                (0..len)
                    .map(|j| {
                        let t = (o * len + j) as f64;
                        (j % 17 != 5).then(|| C64::new((0.37 * t).sin() - 0.2, (0.11 * t).cos()))
                    })
                    .collect()
            })
            .collect();
        let got = polar(&responses).unwrap();
        assert_eq!(got.len(), outputs);
        for (o, (p, series)) in got.iter().zip(&responses).enumerate() {
            let amplitude: Vec<Option<f64>> = series.iter().map(|x| x.map(modulus)).collect();
            let phase: Vec<Option<f64>> = series.iter().map(|x| x.map(lag_phase)).collect();
            assert_eq!(p.amplitude, amplitude, "output {o} of {outputs} x {len}");
            assert_eq!(p.phase, phase, "output {o} of {outputs} x {len}");
        }
    }
}
