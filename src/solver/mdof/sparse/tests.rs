//! Unit tests of the sparse lowest-modes solver against dense eigensolvers
//! and closed forms of uniform chains.

use super::*;

fn chain(n: usize, grounded: bool) -> (Vec<f64>, Vec<Spring>) {
    let masses = vec![1.0; n];
    let mut springs: Vec<Spring> = (0..n - 1)
        .map(|i| Spring {
            i,
            j: Some(i + 1),
            stiffness: 1.0,
            damping: 0.0,
        })
        .collect();
    if grounded {
        springs.push(Spring {
            i: 0,
            j: None,
            stiffness: 1.0,
            damping: 0.0,
        });
        springs.push(Spring {
            i: n - 1,
            j: None,
            stiffness: 1.0,
            damping: 0.0,
        });
    }
    (masses, springs)
}

/// λ_j = 4 sin²(jπ / (2(n + 1))) of n unit masses and n + 1 unit springs.
fn fixed_fixed(n: usize, j: usize) -> f64 {
    4.0 * (j as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64))
        .sin()
        .powi(2)
}

/// Two identical, unconnected fixed-fixed chains of n masses.
fn two_chains(n: usize) -> (Vec<f64>, Vec<Spring>) {
    let (mut m, mut s) = chain(n, true);
    let (m2, s2) = chain(n, true);
    m.extend(m2);
    s.extend(s2.into_iter().map(|x| Spring {
        i: x.i + n,
        j: x.j.map(|j| j + n),
        ..x
    }));
    (m, s)
}

#[test]
fn fixed_fixed_chain_matches_the_closed_form() {
    // n equal masses, n + 1 equal springs: λ_j = 4 sin²(jπ / (2(n + 1)))
    let n = 2000;
    let (m, s) = chain(n, true);
    let model = Lumped {
        masses: &m,
        springs: &s,
    };
    let found = lowest_modes(&model, 6, usize::MAX, &Deadline::none()).unwrap();
    assert!(found.count_confirmed);
    let modes = found.modes;
    for (j, mode) in modes.iter().enumerate() {
        let exact = 4.0
            * ((j + 1) as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64))
                .sin()
                .powi(2);
        assert!(
            (mode.eigenvalue / exact - 1.0).abs() < 1e-9,
            "mode {j}: {} vs {exact}",
            mode.eigenvalue
        );
        assert!((model.modal_mass(&mode.shape) - 1.0).abs() < 1e-10);
        assert!(model.residual(mode.eigenvalue, &mode.shape) < 1e-8);
    }
}

#[test]
fn a_filling_spring_graph_is_refused_before_numeric_work() {
    // every mass tied to every other: the factor is dense, n(n+1)/2
    let n = 60;
    let mut springs = Vec::new();
    for i in 0..n {
        springs.push(Spring {
            i,
            j: None,
            stiffness: 1.0,
            damping: 0.0,
        });
        for j in i + 1..n {
            springs.push(Spring {
                i,
                j: Some(j),
                stiffness: 1.0,
                damping: 0.0,
            });
        }
    }
    let masses = vec![1.0; n];
    let model = Lumped {
        masses: &masses,
        springs: &springs,
    };
    assert_eq!(factor_nonzeros(&model).unwrap(), n * (n + 1) / 2);
    match lowest_modes(&model, 2, 1000, &Deadline::none()) {
        Err(SolverError::InvalidInput {
            parameter, message, ..
        }) => {
            assert_eq!(parameter, "springs");
            assert!(message.contains("1830 values"), "{message}");
        }
        other => panic!("not refused: {:?}", other.map(|m| m.modes.len())),
    }
    // the chain's factor is a band: 2n − 1
    let (m, s) = chain(500, true);
    let chain = Lumped {
        masses: &m,
        springs: &s,
    };
    assert_eq!(factor_nonzeros(&chain).unwrap(), 2 * 500 - 1);
    assert!(lowest_modes(&chain, 2, 2 * 500 - 1, &Deadline::none()).is_ok());
}

#[test]
fn free_free_chain_finds_the_rigid_mode() {
    // λ_j = 4 sin²(jπ / (2n)), j = 0 … (rigid body at 0)
    let n = 500;
    let (m, s) = chain(n, false);
    let model = Lumped {
        masses: &m,
        springs: &s,
    };
    let found = lowest_modes(&model, 3, usize::MAX, &Deadline::none()).unwrap();
    assert!(found.count_confirmed);
    let modes = found.modes;
    assert!(modes[0].eigenvalue.abs() < 1e-9, "{}", modes[0].eigenvalue);
    // the rigid-body rule of the dense path, against a bound of λ_max:
    // Gershgorin gives 4 for this chain, λ_max = 4 sin²((n − 1)π/2n)
    let bound = model.eigenvalue_bound();
    let lam_max = 4.0
        * ((n - 1) as f64 * std::f64::consts::PI / (2.0 * n as f64))
            .sin()
            .powi(2);
    assert!(bound >= lam_max && bound <= 1.01 * lam_max, "{bound}");
    assert!(crate::solver::mdof::modal::is_rigid(
        modes[0].eigenvalue,
        bound
    ));
    assert!(!crate::solver::mdof::modal::is_rigid(
        modes[1].eigenvalue,
        bound
    ));
    for (j, mode) in modes.iter().enumerate().skip(1) {
        let exact = 4.0
            * (j as f64 * std::f64::consts::PI / (2.0 * n as f64))
                .sin()
                .powi(2);
        assert!(
            (mode.eigenvalue / exact - 1.0).abs() < 1e-7,
            "mode {j}: {} vs {exact}",
            mode.eigenvalue
        );
    }
}

#[test]
fn inertia_counts_the_eigenvalues_below_a_shift() {
    // two identical fixed-fixed chains: λ_j = 4 sin²(jπ / (2(n + 1))),
    // each twice; a shift between λ_j and λ_{j+1} has 2j below it
    let n = 40;
    let (m, s) = two_chains(n);
    let model = Lumped {
        masses: &m,
        springs: &s,
    };
    let exact = |j: usize| fixed_fixed(n, j);
    assert_eq!(eigenvalues_below(&model, 0.5 * exact(1)).unwrap(), Some(0));
    for j in 1..n {
        let sigma = 0.5 * (exact(j) + exact(j + 1));
        assert_eq!(
            eigenvalues_below(&model, sigma).unwrap(),
            Some(2 * j),
            "σ = {sigma}"
        );
    }
    assert_eq!(eigenvalues_below(&model, 5.0).unwrap(), Some(2 * n));
}

#[test]
fn deflated_lanczos_finds_the_next_modes() {
    // with the 3 lowest deflated, the next 2 of a fixed-fixed chain
    let n = 500;
    let (m, s) = chain(n, true);
    let model = Lumped {
        masses: &m,
        springs: &s,
    };
    let (llt, shift, _) = factor(&model).unwrap();
    let first = lanczos_modes(&model, &llt, shift, 3, &[], &Deadline::none()).unwrap();
    let next = lanczos_modes(&model, &llt, shift, 2, &first, &Deadline::none()).unwrap();
    let exact = |j: usize| fixed_fixed(n, j);
    for (k, mode) in next.iter().enumerate() {
        assert!(
            (mode.eigenvalue / exact(k + 4) - 1.0).abs() < 1e-9,
            "{} vs {}",
            mode.eigenvalue,
            exact(k + 4)
        );
        for f in &first {
            let dot: f64 = (0..n).map(|i| m[i] * mode.shape[i] * f.shape[i]).sum();
            assert!(dot.abs() < 1e-9);
        }
    }
}

#[test]
fn repeated_eigenvalues_of_two_identical_chains_are_all_found() {
    // two disconnected fixed-fixed chains: every eigenvalue is double
    let n = 300;
    let (m, s) = two_chains(n);
    let model = Lumped {
        masses: &m,
        springs: &s,
    };
    let found = lowest_modes(&model, 5, usize::MAX, &Deadline::none()).unwrap();
    assert!(found.count_confirmed);
    let modes = found.modes;
    let exact = |j: usize| fixed_fixed(n, j);
    let want = [exact(1), exact(1), exact(2), exact(2), exact(3)];
    for (mode, w) in modes.iter().zip(want) {
        assert!(
            (mode.eigenvalue / w - 1.0).abs() < 1e-9,
            "{:?} vs {want:?}",
            modes.iter().map(|m| m.eigenvalue).collect::<Vec<_>>()
        );
    }
    for a in 0..5 {
        for b in 0..a {
            let dot: f64 = (0..2 * n)
                .map(|i| m[i] * modes[a].shape[i] * modes[b].shape[i])
                .sum();
            assert!(dot.abs() < 1e-9, "modes {a}, {b}: φᵀMφ = {dot}");
        }
    }
}
