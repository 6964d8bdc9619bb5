//! Resonances and anti-resonances against closed forms and direct solves,
//! the noise marking, and the deadline.

use super::*;

#[test]
fn non_classical_peaks_are_found_on_a_coarse_grid() {
    // a dashpot on mass 1 only, then on every spring: each mode's peak
    // lies off the coarse grid
    for (model, method) in [
        (chain(3, 0.05, true), Method::LowRankDamping),
        (chain(3, 0.02, false), Method::StateEigen),
    ] {
        coarse_grid_peaks(&model, method);
    }
}

fn coarse_grid_peaks(model: &Model, method: Method) {
    let f = complex_force(&[1.0, 0.0, 0.0], &[0.0; 3]);
    let e = reduce(model, &f, &[0, 2]).unwrap();
    assert_eq!(e.method(), method);
    let coarse = [0.2, 0.9, 1.6, 2.3, 3.0];
    let r = evaluate(&e, &coarse, 2, 0, &Deadline::none()).unwrap();
    let (res, _) = extrema(&e, &coarse, &r, 0, &Deadline::none()).unwrap();
    // the truth: maxima of |X| on a fine grid of direct solves
    for o in [0, 2] {
        let fine: Vec<f64> = (0..28_000).map(|i| 0.2 + i as f64 * 1e-4).collect();
        let amp: Vec<f64> = fine
            .iter()
            .map(|&w| steady_state(model, &f, w).unwrap()[o].norm())
            .collect();
        let peaks: Vec<f64> = (1..fine.len() - 1)
            .filter(|&k| amp[k] > amp[k - 1] && amp[k] >= amp[k + 1])
            .map(|k| fine[k])
            .collect();
        let out = if o == 0 { 0 } else { 1 };
        let found: Vec<f64> = res
            .iter()
            .filter(|x| x.output == out)
            .map(|x| x.omega)
            .collect();
        assert_eq!(
            found.len(),
            peaks.len(),
            "dof {o}: {found:?} vs fine grid {peaks:?}"
        );
        for (a, b) in found.iter().zip(&peaks) {
            assert!((a - b).abs() < 2e-4, "dof {o}: {found:?} vs {peaks:?}");
        }
    }
}

#[test]
fn extrema_stop_at_the_deadline() {
    let model = chain(6, 0.05, false);
    let f = complex_force(&[1.0; 6], &[0.0; 6]);
    let e = reduce(&model, &f, &[0, 5]).unwrap();
    let omegas: Vec<f64> = (1..200).map(|k| 0.01 * k as f64).collect();
    let r = evaluate(&e, &omegas, 2, 0, &Deadline::none()).unwrap();
    let past = Deadline::after(std::time::Duration::ZERO);
    assert!(matches!(
        extrema(&e, &omegas, &r, 0, &past),
        Err(crate::solver::SolverError::DeadlineExceeded)
    ));
}

#[test]
fn undamped_extrema_are_exact() {
    // 5.6.4: equal two-mass chain, force on mass 1: poles at 1, √3, zero at √2
    let model = two_equal_masses();
    let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
    let e = reduce(&model, &f, &[0, 1]).unwrap();
    let omegas: Vec<f64> = (0..=100).map(|i| 0.5 + i as f64 * 0.015).collect();
    let r = evaluate(&e, &omegas, 2, 0, &Deadline::none()).unwrap();
    let (res, anti) = extrema(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
    let mass1: Vec<f64> = res
        .iter()
        .filter(|x| x.output == 0)
        .map(|x| x.omega)
        .collect();
    assert_eq!(mass1.len(), 2);
    assert!((mass1[0] - 1.0).abs() < 1e-14 && (mass1[1] - 3f64.sqrt()).abs() < 1e-14);
    let zeros: Vec<f64> = anti
        .iter()
        .filter(|x| x.output == 0)
        .map(|x| x.omega)
        .collect();
    assert_eq!(zeros.len(), 1, "{anti:?}");
    assert!((zeros[0] - 2f64.sqrt()).abs() < 1e-14);
}

#[test]
fn classical_peaks_are_found_on_a_coarse_grid() {
    let mut model = two_equal_masses();
    model.add_rayleigh(0.0, 0.02);
    let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
    let e = reduce(&model, &f, &[0]).unwrap();
    let coarse = [0.5, 1.0, 1.5, 2.0];
    let r = evaluate(&e, &coarse, 1, 0, &Deadline::none()).unwrap();
    let (res, _) = extrema(&e, &coarse, &r, 0, &Deadline::none()).unwrap();
    assert_eq!(res.len(), 2, "{res:?}");
    // the damped peaks sit just below ωᵣ = 1, √3
    assert!(
        (res[0].omega - 1.0).abs() < 1e-3 && (res[1].omega - 3f64.sqrt()).abs() < 1e-2,
        "{res:?}"
    );
    for x in &res {
        for dw in [-1e-6, 1e-6] {
            assert!(e.at(x.omega + dw).unwrap()[0].norm() <= x.amplitude.unwrap() * (1.0 + 1e-12));
        }
    }
}

#[test]
fn damped_peaks_are_refined_between_grid_points() {
    let mut model = chain(3, 0.0, false);
    model.add_rayleigh(0.0, 0.02);
    let f = complex_force(&[1.0, 0.0, 0.0], &[0.0; 3]);
    let e = reduce(&model, &f, &[0]).unwrap();
    let omegas: Vec<f64> = (0..60).map(|i| 0.1 + i as f64 * 0.05).collect();
    let r = evaluate(&e, &omegas, 1, 0, &Deadline::none()).unwrap();
    let (res, _) = extrema(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
    assert!(!res.is_empty());
    for x in &res {
        // a maximum: no nearby frequency gives more
        let a = x.amplitude.unwrap();
        for dw in [-1e-6, 1e-6] {
            assert!(e.at(x.omega + dw).unwrap()[0].norm() <= a * (1.0 + 1e-12));
        }
    }
}

#[test]
fn extrema_on_rounding_noise_are_marked() {
    // dashpots beside every spring (state eigen, then Hessenberg), and
    // Rayleigh damping (modal superposition): DOFs far from the drive
    // respond at ~1e-16
    let state = lossy_chain(60, 0.1);
    assert!(extrema_against_direct_solves(&state, Method::StateEigen) > 0);
    // the same model through the Hessenberg reduction: B = Q's output
    // rows, Z the shifted solves
    assert!(extrema_against_direct_solves(&state, Method::Hessenberg) > 0);
    let mut rayleigh = lossy_chain(60, 0.0);
    rayleigh.add_rayleigh(0.0, 0.2);
    assert!(extrema_against_direct_solves(&rayleigh, Method::ModalSuperposition) > 0);
    // a short chain has none
    assert_eq!(
        extrema_against_direct_solves(&lossy_chain(5, 0.1), Method::StateEigen),
        0
    );
}

#[test]
fn extrema_on_the_exact_path_are_located_on_the_modes_it_declined() {
    // the 200-DOF banded chain's complex modes pass the check in modal
    // coordinates but not against the model (off by 6·10⁻⁹ near its
    // lowest modes): the grid takes the Hessenberg path, the search
    // locates on those modes, and every amplitude comes from the exact path
    let model = banded_dashpot_chain(200);
    let n = model.dofs();
    let mut f = vec![0.0; n];
    f[0] = 1.0;
    let force = complex_force(&f, &vec![0.0; n]);
    let outputs = [0, 99, 199];
    let e = reduce(&model, &force, &outputs).unwrap();
    assert!(
        matches!(
            e,
            Evaluator::Hessenberg {
                search: Some(_),
                ..
            }
        ),
        "expected the exact path with a search on the declined modes"
    );
    let omegas: Vec<f64> = (0..300).map(|i| 0.01 + i as f64 * 0.01).collect();
    let r = evaluate(&e, &omegas, outputs.len(), 0, &Deadline::none()).unwrap();
    let (res, anti) = extrema(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
    assert!(res.len() > 100, "{} resonances", res.len());
    // to 10⁻⁸ of itself, or 10⁻⁹ of the output's largest response on the
    // grid (a notch far down the chain is rounding noise for any method)
    let largest: Vec<f64> = r
        .iter()
        .map(|s| s.iter().flatten().fold(0.0f64, |m, x| m.max(x.norm())))
        .collect();
    for x in res.iter().chain(&anti).filter(|x| !x.at_noise) {
        let d = steady_state(&model, &force, x.omega).unwrap();
        let (direct, amp) = (d[outputs[x.output]].norm(), x.amplitude.unwrap());
        assert!(
            (amp - direct).abs() <= 1e-8 * direct + 1e-9 * largest[x.output],
            "{x:?}: the direct solve gives {direct:e}"
        );
    }
}
