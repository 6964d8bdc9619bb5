//! MDOF benchmarks, each beside an in-process baseline (and, for scipy, the
//! companion script `benches/scipy_baseline.py` run in the same session):
//! - symmetric eigenproblems of n = 2 … 16: the service's path (cyclic
//!   Jacobi up to 4) vs Jacobi, faer's and nalgebra's solvers;
//! - dense modal n = 100 … 1000: the service's path (LAPACK's dsygvd from
//!   n = 300 when one is loaded) vs faer alone and nalgebra, and the whole
//!   undamped modal analysis the endpoint runs;
//! - the 10 lowest modes of a 10⁵-DOF chain (sparse shift-invert Lanczos);
//! - sweep n = 200 × 1000 frequencies: modal superposition (classical);
//!   non-classical with one dashpot (low-rank Woodbury) and with a dashpot
//!   beside every spring (complex modes of the state matrix, and the
//!   Hessenberg reduction with shifted solves), all vs a fresh complex LU
//!   per frequency; and the resonance search over every output after the
//!   grid (for the low-rank model on its complex modes);
//! - the general eigensolver (N = 400, 600): the service's multishift QR
//!   shift count vs faer's default;
//! - damped free response n = 50 × 10⁴ samples: blocked e^{Ah} stepping vs
//!   one matrix-vector product per step;
//! - 200 000 of glibc's `atan2` after a faer product, with the AVX upper
//!   state cleared (`linalg::product`) and left dirty (faer called bare).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};
use vibration_service::solver::Deadline;
use vibration_service::solver::linalg::{self, C64};
use vibration_service::solver::mdof::forced::{complex_force, steady_state};
use vibration_service::solver::mdof::modal::{self, Normalization};
use vibration_service::solver::mdof::model::{Spring, assemble};
use vibration_service::solver::mdof::sparse::{Lumped, lowest_modes};
use vibration_service::solver::mdof::state::state_form;
use vibration_service::solver::mdof::{Model, free, sweep};

/// A chain of n masses (1 … 2 kg) between two walls, springs 1 … 3 N/m.
fn chain(n: usize, dashpot_on_first: f64) -> Model {
    let mut springs = vec![Spring {
        i: 0,
        j: None,
        stiffness: 2.0,
        damping: dashpot_on_first,
    }];
    for i in 0..n - 1 {
        springs.push(Spring {
            i,
            j: Some(i + 1),
            stiffness: 1.0 + (i % 3) as f64,
            damping: 0.0,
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

/// [`chain`] with 0.5 N·s/m on the first mass and a dashpot beside every
/// spring, not proportional to it (non-classical, full-rank damping).
fn dashpot_chain(n: usize) -> Model {
    let mut m = chain(n, 0.5);
    let c = m.damping.as_mut().unwrap();
    for i in 0..n - 1 {
        let d = 0.01 * (1.0 + (i % 5) as f64);
        c[(i, i)] += d;
        c[(i + 1, i + 1)] += d;
        c[(i, i + 1)] -= d;
        c[(i + 1, i)] -= d;
    }
    m
}

/// A dense SPD pair (K, M) of size n.
fn dense_pair(n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut s: u64 = 42;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let b = DMatrix::from_fn(n, n, |_, _| rnd());
    let k = &b * b.transpose() + DMatrix::identity(n, n);
    let c = DMatrix::from_fn(n, n, |_, _| rnd());
    let m = &c * c.transpose() + DMatrix::identity(n, n) * n as f64;
    (k, m)
}

/// Baseline: nalgebra's Cholesky reduction and symmetric eigensolver.
fn nalgebra_gen_eigen(k: &DMatrix<f64>, m: &DMatrix<f64>) -> DVector<f64> {
    let l = m.clone().cholesky().unwrap().l();
    let li = l.clone().try_inverse().unwrap();
    let a = &li * k * li.transpose();
    nalgebra::SymmetricEigen::new(a).eigenvalues
}

fn modal(c: &mut Criterion) {
    let mut g = c.benchmark_group("dense_modal");
    g.sample_size(10);
    eprintln!(
        "dense_modal: LAPACK {}",
        linalg::lapack::get().map_or("not loaded (faer only)", |l| l.name.as_str())
    );
    for n in [100, 200, 300, 500, 1000] {
        let (k, m) = dense_pair(n);
        // the service's path: LAPACK's dsygvd from n = LAPACK_FROM when
        // loaded, faer otherwise
        g.bench_function(format!("service_n{n}"), |b| {
            b.iter(|| linalg::sym_gen_eigen(black_box(&k), &m).unwrap())
        });
        g.bench_function(format!("faer_only_n{n}"), |b| {
            b.iter(|| linalg::faer_sym_gen_eigen(black_box(&k), &m).unwrap())
        });
        // what /v1/modal adds: normalization, modal mass and stiffness
        let model = Model::dense(m.clone(), k.clone(), None);
        g.bench_function(format!("endpoint_undamped_n{n}"), |b| {
            b.iter(|| modal::undamped(black_box(&model), None, Normalization::Mass).unwrap())
        });
        if n <= 500 {
            g.bench_function(format!("baseline_nalgebra_n{n}"), |b| {
                b.iter(|| nalgebra_gen_eigen(black_box(&k), &m))
            });
        }
    }
    g.finish();
    let n = 100_000;
    let masses: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64 / 7.0).collect();
    let mut springs = vec![Spring {
        i: 0,
        j: None,
        stiffness: 2.0,
        damping: 0.0,
    }];
    springs.extend((0..n - 1).map(|i| Spring {
        i,
        j: Some(i + 1),
        stiffness: 1.0 + (i % 3) as f64,
        damping: 0.0,
    }));
    let mut g = c.benchmark_group("sparse_modal");
    g.sample_size(10);
    g.bench_function("lowest_10_of_1e5_chain", |b| {
        b.iter(|| {
            lowest_modes(
                &Lumped {
                    masses: &masses,
                    springs: &springs,
                },
                10,
                usize::MAX,
                &Deadline::none(),
            )
            .unwrap()
        })
    });
    g.finish();
}

fn sweeps(c: &mut Criterion) {
    let n = 200;
    let omegas: Vec<f64> = (0..1000).map(|i| 0.01 + i as f64 * 0.003).collect();
    let f = complex_force(
        &(0..n)
            .map(|i| if i == 0 { 1.0 } else { 0.0 })
            .collect::<Vec<_>>(),
        &vec![0.0; n],
    );
    let outputs: Vec<usize> = (0..n).collect();
    let mut classical = chain(n, 0.0);
    classical.add_rayleigh(0.01, 0.01);
    let general = chain(n, 0.5);
    let dashpots = dashpot_chain(n);
    let mut g = c.benchmark_group("sweep_n200_x1000");
    g.sample_size(10);
    g.bench_function("classical_modal_superposition", |b| {
        b.iter(|| {
            let e = sweep::reduce(&classical, &f, &outputs).unwrap();
            sweep::evaluate(&e, black_box(&omegas), n, 0, &Deadline::none()).unwrap()
        })
    });
    // the every-dashpot chain's complex modes fail the expansion check
    // (sweep::verify): the API's choice is the Hessenberg path, after the
    // attempt
    for (name, model, method) in [
        (
            "nonclassical_one_dashpot_low_rank",
            &general,
            sweep::Method::LowRankDamping,
        ),
        (
            "nonclassical_every_dashpot_api_choice",
            &dashpots,
            sweep::Method::Hessenberg,
        ),
    ] {
        assert_eq!(sweep::reduce(model, &f, &outputs).unwrap().method(), method);
        g.bench_function(name, |b| {
            b.iter(|| {
                let e = sweep::reduce(model, &f, &outputs).unwrap();
                sweep::evaluate(&e, black_box(&omegas), n, 0, &Deadline::none()).unwrap()
            })
        });
    }
    g.bench_function("nonclassical_every_dashpot_hessenberg", |b| {
        b.iter(|| {
            let e = sweep::reduce_by_hessenberg(&dashpots, &f, &outputs).unwrap();
            sweep::evaluate(&e, black_box(&omegas), n, 0, &Deadline::none()).unwrap()
        })
    });
    g.bench_function("baseline_pointwise_lu", |b| {
        b.iter(|| {
            omegas
                .iter()
                .map(|&w| steady_state(&general, &f, w).unwrap())
                .collect::<Vec<DVector<C64>>>()
        })
    });
    g.finish();

    // what /v1/mdof/sweep does after the grid: resonances and
    // anti-resonances of every output, refined between grid points
    let coarse: Vec<f64> = (0..400).map(|i| 0.01 + i as f64 * 0.0075).collect();
    let mut g = c.benchmark_group("sweep_extrema_n200_x400_all_outputs");
    g.sample_size(10);
    for (name, model) in [
        ("every_dashpot", &dashpots),
        ("rayleigh", &classical),
        ("one_dashpot_low_rank", &general),
    ] {
        let e = sweep::reduce(model, &f, &outputs).unwrap();
        let grid = sweep::evaluate(&e, &coarse, n, 0, &Deadline::none()).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| sweep::extrema(&e, black_box(&coarse), &grid, 0, &Deadline::none()).unwrap())
        });
    }
    g.finish();
}

fn free_response(c: &mut Criterion) {
    let n = 50;
    let mut model = chain(n, 0.3);
    model.add_rayleigh(0.0, 0.01);
    let x0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
    let v0 = vec![0.0; n];
    let times: Vec<f64> = (0..10_000).map(|i| i as f64 * 0.01).collect();
    let mut g = c.benchmark_group("free_response_n50_x1e4");
    g.sample_size(10);
    g.bench_function("blocked_expm_stepping", |b| {
        b.iter(|| {
            free::free_response(&model, black_box(&x0), &v0, &times, &Deadline::none()).unwrap()
        })
    });
    g.bench_function("baseline_one_matvec_per_step", |b| {
        b.iter(|| {
            let a = state_form(&model).unwrap().a;
            let phi = linalg::expm(&(a * 0.01));
            let mut y = DVector::from_iterator(2 * n, x0.iter().chain(&v0).copied());
            let mut out = Vec::with_capacity(times.len());
            for _ in 0..times.len() {
                out.push(y.clone());
                y = &phi * &y;
            }
            out
        })
    });
    g.finish();
}

/// The general eigensolver behind the state-eigen sweep and the damped
/// modes: the service's shift count ([`linalg::eigen`]) against faer's
/// default driver, on chain state matrices (dashpots beside every spring)
/// and a random one.
fn general_eigen(c: &mut Criterion) {
    let dashpots = |n: usize| state_form(&dashpot_chain(n)).unwrap().a;
    let mut s: u64 = 7;
    let random = DMatrix::from_fn(400, 400, |_, _| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    });
    let mut g = c.benchmark_group("general_eigen");
    g.sample_size(10);
    for (name, a) in [
        ("chain_state_N400", dashpots(200)),
        ("chain_state_N600", dashpots(300)),
        ("random_N400", random),
    ] {
        g.bench_function(format!("service_{name}"), |b| {
            b.iter(|| linalg::eigen(black_box(&a)).unwrap())
        });
        g.bench_function(format!("faer_default_{name}"), |b| {
            b.iter(|| {
                faer::linalg::solvers::Eigen::new_from_real(linalg::view(black_box(&a))).unwrap()
            })
        });
    }
    g.finish();
}

/// A sweep's 200 000 phases (`atan2`) right after a 200 × 200 by 200 × 256
/// product: through [`linalg::product`], which clears the upper halves of
/// the AVX registers on its way out (`linalg::avx`), and through faer
/// bare, which leaves them dirty.
fn avx_upper_state(c: &mut Criterion) {
    let a = DMatrix::from_fn(200, 200, |i, j| 1.0 / (1 + i + j) as f64);
    let b = DMatrix::from_fn(200, 256, |i, j| (i * j % 7) as f64);
    let z: Vec<C64> = (0..200_000)
        .map(|i| C64::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()))
        .collect();
    let phases = |z: &[C64]| z.iter().map(|c| c.im.atan2(c.re)).sum::<f64>();
    let mut g = c.benchmark_group("atan2_x2e5_after_a_product");
    g.bench_function("cleared", |bch| {
        bch.iter(|| {
            let p = linalg::product(linalg::view(&a), linalg::view(&b));
            (p[(0, 0)], phases(black_box(&z)))
        })
    });
    g.bench_function("dirty_faer_bare", |bch| {
        bch.iter(|| {
            let mut p = DMatrix::zeros(200, 256);
            faer::linalg::matmul::matmul(
                linalg::view_mut(&mut p),
                faer::Accum::Replace,
                linalg::view(&a),
                linalg::view(&b),
                1.0,
                faer::Par::Seq,
            );
            (p[(0, 0)], phases(black_box(&z)))
        })
    });
    g.finish();
}

/// Symmetric eigenproblems of a few DOFs (the small `/v1/modal` requests
/// answered on the server): the service's `sym_eigen` (cyclic Jacobi up to
/// `JACOBI_UP_TO`) against faer's tridiagonal QR and nalgebra's unblocked
/// implicit QR (faster than faer there, but less accurate on a rigid-body
/// mode: docs/BENCHMARKS.md).
fn small_sym_eigen(c: &mut Criterion) {
    let mut g = c.benchmark_group("small_sym_eigen");
    for n in [2, 4, 8, 12, 16] {
        let (a, _) = dense_pair(n);
        g.bench_function(format!("service_n{n}"), |b| {
            b.iter(|| linalg::sym_eigen(black_box(&a)).unwrap())
        });
        g.bench_function(format!("jacobi_n{n}"), |b| {
            b.iter(|| linalg::jacobi::sym_eigen(black_box(&a)).unwrap())
        });
        g.bench_function(format!("faer_n{n}"), |b| {
            b.iter(|| linalg::faer_sym_eigen(black_box(&a)).unwrap())
        });
        g.bench_function(format!("nalgebra_n{n}"), |b| {
            b.iter(|| nalgebra::SymmetricEigen::new(black_box(a.clone())))
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    small_sym_eigen,
    modal,
    sweeps,
    general_eigen,
    free_response,
    avx_upper_state
);
criterion_main!(benches);
