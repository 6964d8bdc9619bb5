//! Unit tests of the sweep: each method against direct complex solves
//! (`methods`, `state_eigen`), the grid and partial-fraction evaluation
//! against pointwise solves (`grid`), and the extrema against closed forms
//! and direct solves (`extrema`). The models and checks they share are
//! here.

mod extrema;
mod grid;
mod methods;
mod state_eigen;

use std::time::Duration;

use super::extrema::search_extrema;
use super::low_rank_damping::expansion_pays;
use super::noise_floor::NoiseFloor;
use super::state_eigen::{decoupled_modes, dense_state_modes, times};
use super::*;
use crate::solver::Deadline;
use crate::solver::mdof::forced::{complex_force, steady_state};
use crate::solver::mdof::model::DampingKind;
use crate::solver::mdof::model::{Spring, assemble};
use crate::solver::mdof::state::state_form;

fn chain(n: usize, c: f64, c_first_only: bool) -> Model {
    let mut springs = vec![Spring {
        i: 0,
        j: None,
        stiffness: 1.0,
        damping: c,
    }];
    for i in 0..n - 1 {
        let d = if c_first_only { 0.0 } else { c };
        springs.push(Spring {
            i,
            j: Some(i + 1),
            stiffness: 1.0 + 0.1 * i as f64,
            damping: d,
        });
    }
    let masses: Vec<f64> = (0..n).map(|i| 1.0 + 0.2 * i as f64).collect();
    assemble(&masses, &springs)
}

/// A chain of n masses between two walls with a dashpot beside every
/// spring, its masses, springs and dashpots repeating with periods 7, 3
/// and 5: bands of near-degenerate modes (benches/mdof.rs `dashpot_chain`).
fn banded_dashpot_chain(n: usize) -> Model {
    let mut springs = vec![Spring {
        i: 0,
        j: None,
        stiffness: 2.0,
        damping: 0.5,
    }];
    for i in 0..n - 1 {
        springs.push(Spring {
            i,
            j: Some(i + 1),
            stiffness: 1.0 + (i % 3) as f64,
            damping: 0.01 * (1.0 + (i % 5) as f64),
        });
    }
    springs.push(Spring {
        i: n - 1,
        j: None,
        stiffness: 1.5,
        damping: 0.0,
    });
    let masses: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64 / 7.0).collect();
    assemble(&masses, &springs)
}

/// 5.6.4's undamped chain: wall – k – m – k – m – k – wall, k = m = 1.
fn two_equal_masses() -> Model {
    let spring = |i, j| Spring {
        i,
        j,
        stiffness: 1.0,
        damping: 0.0,
    };
    assemble(
        &[1.0, 1.0],
        &[spring(0, None), spring(0, Some(1)), spring(1, None)],
    )
}

fn check_against_direct(model: &Model, expect: Method) {
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let e = reduce(model, &f, &outputs).unwrap();
    assert_eq!(e.method(), expect);
    for w in [0.05, 0.7, 1.31, 2.9] {
        let direct = steady_state(model, &f, w).unwrap();
        let got = e.at(w).unwrap();
        for o in 0..n {
            assert!(
                (got[o] - direct[o]).norm() <= 1e-10 * direct[o].norm().max(1e-3),
                "{expect:?} ω={w} dof {o}: {} vs {}",
                got[o],
                direct[o]
            );
        }
    }
}

/// Every output of `e` (all DOFs) within 10⁻¹⁰ of the largest |X| of a
/// direct complex solve, at four frequencies.
fn agrees_with_direct_solves(model: &Model, f: &DVector<C64>, e: &Evaluator, what: &str) {
    for w in [0.05, 0.7, 1.31, 2.9] {
        let direct = steady_state(model, f, w).unwrap();
        let got = e.at(w).unwrap();
        let scale = direct.iter().fold(0.0f64, |m, x| m.max(x.norm()));
        for (o, (g, d)) in got.iter().zip(direct.iter()).enumerate() {
            assert!(
                (g - d).norm() <= 1e-10 * scale,
                "{what}, ω = {w}, dof {o}: {g} vs {d}"
            );
        }
    }
}

/// The modal data of a model whose damping couples its modes, with
/// the linked modes' λᵣ and D.
fn linked_modes(model: &Model) -> (Vec<f64>, DMatrix<f64>, f64) {
    let n = model.dofs();
    let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let Some(Modal::Coupled(c)) = modal_expansion(model, &f, &outputs).unwrap() else {
        panic!("the damping should couple the modes");
    };
    let linked = decoupled_modes(&c.d).1;
    let lambda: Vec<f64> = linked.iter().map(|&r| c.lambda[r]).collect();
    let d = DMatrix::from_fn(linked.len(), linked.len(), |i, j| {
        c.d[(linked[i], linked[j])]
    });
    let top = c.lambda.iter().fold(0.0f64, |m, l| m.max(l.abs()));
    (lambda, d, top)
}

/// Every eigenvalue of `a` has one in `b` within tol·|λ| and back.
fn same_spectrum(a: &[C64], b: &[C64], tol: f64) -> Result<(), String> {
    for (x, y, name) in [(a, b, "first"), (b, a, "second")] {
        for l in x {
            let near = y
                .iter()
                .map(|m| (m - l).norm())
                .fold(f64::INFINITY, f64::min);
            if near > tol * l.norm() {
                return Err(format!("{l} of the {name} set is {near:e} from the other"));
            }
        }
    }
    Ok(())
}

/// A damped chain of n unit masses driven at DOF 0: the response decays
/// along it, so that the far end's is far below the near end's.
fn lossy_chain(n: usize, c: f64) -> Model {
    let mut springs: Vec<Spring> = (0..n - 1)
        .map(|i| Spring {
            i,
            j: Some(i + 1),
            stiffness: 1.0,
            damping: c * (1.0 + (i % 3) as f64),
        })
        .collect();
    springs.push(Spring {
        i: 0,
        j: None,
        stiffness: 1.0,
        damping: 0.0,
    });
    assemble(&vec![1.0; n], &springs)
}

/// Every extremum of every output against a direct complex solve at its
/// frequency: those not marked `at_noise` match it to 1e-8; the marked
/// ones are where the true response is tiny (below 1e-6 of ‖X‖), and
/// where the expansion's value is not to be trusted.
fn extrema_against_direct_solves(model: &Model, expect: Method) -> usize {
    let n = model.dofs();
    let mut f = vec![0.0; n];
    f[0] = 1.0;
    let force = complex_force(&f, &vec![0.0; n]);
    let outputs: Vec<usize> = (0..n).collect();
    let e = if expect == Method::Hessenberg {
        reduce_by_hessenberg(model, &force, &outputs).unwrap()
    } else {
        reduce(model, &force, &outputs).unwrap()
    };
    assert_eq!(e.method(), expect);
    let omegas: Vec<f64> = (0..300).map(|i| 0.02 + i as f64 * 0.007).collect();
    let r = evaluate(&e, &omegas, n, 0, &Deadline::none()).unwrap();
    let (res, anti) = extrema(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
    // a grid extremum with noise at its three points is reported at
    // its grid point, marked; every other one is refined off the grid
    let floor = NoiseFloor::of(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
    for x in res.iter().chain(&anti) {
        let k = omegas.partition_point(|&w| w < x.omega);
        let all_noise = k > 0
            && k + 1 < omegas.len()
            && (k - 1..=k + 1).all(|j| floor.at_grid_point(x.output, j));
        if omegas[k.min(omegas.len() - 1)] == x.omega {
            assert!(all_noise && x.at_noise, "{x:?} on a grid point");
        }
    }
    let mut noisy = 0;
    for x in res.iter().chain(&anti) {
        let d = steady_state(model, &force, x.omega).unwrap();
        let (direct, amp) = (d[x.output].norm(), x.amplitude.unwrap());
        if x.at_noise {
            noisy += 1;
            assert!(
                direct < 1e-6 * d.norm(),
                "{x:?}: marked as noise, but the direct solve gives {direct:e} of ‖X‖ = {:e}",
                d.norm()
            );
        } else {
            assert!(
                (amp - direct).abs() <= 1e-8 * direct,
                "{x:?}: not marked as noise, but the direct solve gives {direct:e}"
            );
        }
    }
    noisy
}
