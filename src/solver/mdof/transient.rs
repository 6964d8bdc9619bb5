//! Response of M ẍ + C ẋ + K x = p f(t) (a force distributed as p), or of
//! the motion z = x − r y relative to a support accelerating as a(t),
//! M z̈ + C ż + K z = −M r a(t) (r: each DOF's displacement per unit of the
//! support's; all ones for a chain on a moving base), to any load in time,
//! exactly per piece ([`crate::solver::response`]) in the state form
//! y = [x; ẋ] (5.6.5).

use nalgebra::{DMatrix, DVector};

use super::state::state_form;
use super::sweep::modal_superposition::off_diagonal_is_negligible;
use super::{Model, sweep};
use crate::solver::linalg::{self, product, view};
use crate::solver::response::input::Input;
use crate::solver::response::modal::{Modes, respond_modal};
use crate::solver::response::{self, Plant};
use crate::solver::{Deadline, SolverResult, all_finite};

/// Where the load acts.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// The force on DOF j is pⱼ f(t) [N].
    Force(Vec<f64>),
    /// The support accelerates as a(t) [m/s²]; DOF j moves rⱼ with it.
    Base(Vec<f64>),
    /// A force of its own on each of these DOFs: channel k of the input
    /// is the force on DOF `dofs[k]` [N].
    Forces(Vec<usize>),
}

impl Distribution {
    /// The loads' matrix F (n × channels) of M ẍ + C ẋ + K x = F u(t):
    /// p for a force, −M r for a base acceleration (the relative motion's
    /// equation), the unit vectors of the DOFs for forces per DOF.
    pub fn loads(&self, model: &Model) -> DMatrix<f64> {
        let n = model.dofs();
        match self {
            Distribution::Force(p) => DMatrix::from_column_slice(n, 1, p),
            Distribution::Base(r) => -(&model.mass * DMatrix::from_column_slice(n, 1, r)),
            Distribution::Forces(dofs) => {
                DMatrix::from_fn(n, dofs.len(), |i, k| if dofs[k] == i { 1.0 } else { 0.0 })
            }
        }
    }

    /// F of a single-channel load ([`Distribution::loads`]); `None` for
    /// forces per DOF.
    pub fn load_vector(&self, model: &Model) -> Option<DVector<f64>> {
        (!matches!(self, Distribution::Forces(_))).then(|| self.loads(model).column(0).into_owned())
    }
}

/// How a transient was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical damping: the undamped modes decouple the equations, each
    /// mode is stepped alone and the motion is Φ q (5.6.5).
    ModalCoordinates,
    /// Otherwise: the state form y = [x; ẋ] stepped whole.
    StateForm,
    /// A periodic load's steady state, each harmonic's answer by the
    /// sweeps' method ([`super::periodic`]).
    SteadyState(sweep::Method),
}

impl Method {
    /// Name reported to clients.
    pub fn name(self) -> String {
        let exact = "exact for the load's pieces (a record linear between samples) by matrix exponentials with the load's generator";
        match self {
            Method::ModalCoordinates => format!("modal coordinates: {exact}"),
            Method::StateForm => format!("state form: {exact}"),
            Method::SteadyState(m) => format!(
                "steady state: the sum of each harmonic's answer ({})",
                m.name()
            ),
        }
    }
}

/// Motion per reported DOF, `displacement[k][sample]` of DOF
/// `outputs[k]` (relative to the support for a base acceleration, which
/// adds the absolute acceleration).
#[derive(Debug, Clone, PartialEq)]
pub struct Transient {
    pub method: Method,
    /// `load[channel][sample]`: u(t⁺) per channel of the input.
    pub load: Vec<Vec<f64>>,
    pub displacement: Vec<Vec<f64>>,
    pub velocity: Vec<Vec<f64>>,
    pub acceleration: Vec<Vec<f64>>,
    pub absolute_acceleration: Option<Vec<Vec<f64>>>,
    /// rᵀ(K x + C ẋ), the force on the support (r: each DOF's motion with
    /// it, the distribution of a base acceleration, else 1 each); `None`
    /// for a periodic load's steady state.
    pub transmitted_force: Vec<f64>,
}

/// ẏ = A y + B f with A of [`state_form`] and B = [0; M⁻¹ p] (force) or
/// [0; −r] (base acceleration: M⁻¹ M r = r).
pub fn plant(model: &Model, distribution: &Distribution) -> SolverResult<Plant> {
    let n = model.dofs();
    let form = state_form(model)?;
    let lower = match distribution {
        // M⁻¹(−M r) = −r exactly
        Distribution::Base(r) => -DMatrix::from_column_slice(n, 1, r),
        _ => &form.m_inv * distribution.loads(model),
    };
    let mut b = DMatrix::zeros(2 * n, lower.ncols());
    b.view_mut((n, 0), lower.shape()).copy_from(&lower);
    Ok(Plant { a: form.a, b })
}

/// λᵣ, M-orthonormal Φ and dᵣ.
pub type ClassicalModes = (Vec<f64>, DMatrix<f64>, Vec<f64>);

/// The undamped modes (λ, M-orthonormal Φ) and the modal damping dᵣ =
/// φᵣᵀCφᵣ when they decouple the damping (ΦᵀCΦ diagonal to the sweeps'
/// [`classical`](crate::solver::mdof::sweep::SweepParams::classical)
/// tolerance); `None` for M, K that are not a symmetric definite pair or
/// damping that couples the modes.
pub fn classical_modes(model: &Model) -> SolverResult<Option<ClassicalModes>> {
    if !model.is_symmetric() {
        return Ok(None);
    }
    let Some((lambda, phi)) = linalg::sym_gen_eigen(&model.stiffness, &model.mass)? else {
        return Ok(None);
    };
    let n = model.dofs();
    let Some(c) = &model.damping else {
        return Ok(Some((lambda, phi, vec![0.0; n])));
    };
    let d = linalg::matmul(&phi.transpose(), &linalg::matmul(c, &phi));
    let diag: Vec<f64> = (0..n).map(|r| d[(r, r)]).collect();
    Ok(off_diagonal_is_negligible(n, &diag, |i, j| d[(i, j)]).then_some((lambda, phi, diag)))
}

/// The response from x(t₀) = x₀, ẋ(t₀) = v₀ on `times`, at the DOFs
/// `outputs`: in modal coordinates when the damping is classical
/// ([`classical_modes`]), else in the state form.
#[allow(clippy::too_many_arguments)]
pub fn transient(
    model: &Model,
    distribution: &Distribution,
    input: &Input,
    t0: f64,
    (x0, v0): (&[f64], &[f64]),
    times: &[f64],
    outputs: &[usize],
    deadline: &Deadline,
) -> SolverResult<Transient> {
    let problem = Problem {
        model,
        distribution,
        input,
        t0,
        x0,
        v0,
        times,
        outputs,
        deadline,
    };
    let (method, ([displacement, velocity, acceleration, transmitted], load)) =
        match classical_modes(model)? {
            Some(modes) => (
                Method::ModalCoordinates,
                in_modal_coordinates(&problem, modes)?,
            ),
            None => (Method::StateForm, in_state_form(&problem)?),
        };
    let load: Vec<Vec<f64>> = (0..load.nrows())
        .map(|c| load.row(c).iter().copied().collect())
        .collect();
    let acceleration = series(&acceleration);
    let absolute_acceleration = match distribution {
        Distribution::Base(r) => Some(absolute(&acceleration, r, outputs, &load[0])),
        _ => None,
    };
    let out = Transient {
        method,
        displacement: series(&displacement),
        velocity: series(&velocity),
        acceleration,
        absolute_acceleration,
        transmitted_force: transmitted.as_slice().to_vec(),
        load,
    };
    for s in out
        .displacement
        .iter()
        .chain(&out.velocity)
        .chain(&out.acceleration)
        .chain(out.absolute_acceleration.iter().flatten())
        .chain(std::iter::once(&out.transmitted_force))
    {
        all_finite("displacement", s)?;
    }
    Ok(out)
}

/// z̈ⱼ + rⱼ a(t) per output DOF j: the absolute acceleration of a DOF that
/// moves rⱼ with a support accelerating as a.
pub fn absolute(relative: &[Vec<f64>], r: &[f64], outputs: &[usize], a: &[f64]) -> Vec<Vec<f64>> {
    relative
        .iter()
        .zip(outputs)
        .map(|(z, &j)| z.iter().zip(a).map(|(z, a)| z + r[j] * a).collect())
        .collect()
}

/// What [`transient`] was asked, for either of its paths.
#[derive(Clone, Copy)]
struct Problem<'a> {
    model: &'a Model,
    distribution: &'a Distribution,
    input: &'a Input,
    t0: f64,
    x0: &'a [f64],
    v0: &'a [f64],
    times: &'a [f64],
    outputs: &'a [usize],
    deadline: &'a Deadline,
}

/// Displacement, velocity and acceleration, one column per output DOF
/// (samples × outputs: each series contiguous), the force on the support
/// (samples × 1), and the load (a row per channel).
type Motion = ([DMatrix<f64>; 4], DMatrix<f64>);

/// r: how far each DOF moves with the support: the distribution of a base
/// acceleration, 1 each otherwise.
pub(super) fn support(model: &Model, distribution: &Distribution) -> DVector<f64> {
    match distribution {
        Distribution::Base(r) => DVector::from_column_slice(r),
        _ => DVector::from_element(model.dofs(), 1.0),
    }
}

/// g = [rᵀK, rᵀC] (1 × 2n): g y = rᵀ(K x + C ẋ) is the force the model
/// puts on its support (with K r = −k_s, the springs to the support: the
/// reaction of a support that moves the DOFs by r).
pub(super) fn support_row(model: &Model, r: &DVector<f64>) -> DMatrix<f64> {
    let n = model.dofs();
    let mut g = DMatrix::zeros(1, 2 * n);
    g.view_mut((0, 0), (1, n))
        .copy_from(&(r.transpose() * &model.stiffness));
    if let Some(c) = &model.damping {
        g.view_mut((0, n), (1, n)).copy_from(&(r.transpose() * c));
    }
    g
}

/// The columns of `m`, each a series.
fn series(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    let t = m.nrows();
    (0..m.ncols())
        .map(|j| m.as_slice()[j * t..(j + 1) * t].to_vec())
        .collect()
}

/// M ẍ + C ẋ + K x = F u(t) with x = Φ q: q̈ᵣ + dᵣ q̇ᵣ + λᵣ qᵣ = (ΦᵀF u)ᵣ,
/// from q₀ = ΦᵀM x₀, q̇₀ = ΦᵀM v₀ (F of [`Distribution::loads`]). The outputs are rows of Φ times Q, Q̇ and Q̈ (one matrix
/// product each).
fn in_modal_coordinates(
    p: &Problem,
    (lambda, phi, damping): ClassicalModes,
) -> SolverResult<Motion> {
    let n = p.model.dofs();
    let phi_t_m = phi.transpose() * &p.model.mass;
    let q0: Vec<f64> = (&phi_t_m * DVector::from_column_slice(p.x0))
        .iter()
        .chain((&phi_t_m * DVector::from_column_slice(p.v0)).iter())
        .copied()
        .collect();
    let modes = Modes {
        participation: product(view(&phi).transpose(), view(&p.distribution.loads(p.model))),
        lambda,
        damping,
    };
    let r = respond_modal(&modes, p.input, p.t0, &q0, p.times, p.deadline)?;
    // Q̈ = P U − D Q̇ − Λ Q
    let mut qdd = linalg::matmul(&modes.participation, &r.inputs);
    for ((i, k), v) in qdd.iter_mut().enumerate().map(|(e, v)| ((e % n, e / n), v)) {
        *v -= modes.damping[i] * r.states[(n + i, k)] + modes.lambda[i] * r.states[(i, k)];
    }
    // (Φ_out Q)ᵀ = Qᵀ Φ_outᵀ: samples × outputs
    let phi_out = phi.select_rows(p.outputs);
    let phi_t = view(&phi_out).transpose();
    let states = view(&r.states);
    // g y = g [Φ 0; 0 Φ] [q; q̇]
    let g = support_row(p.model, &support(p.model, p.distribution));
    let mut g_modal = DMatrix::zeros(1, 2 * n);
    g_modal
        .view_mut((0, 0), (1, n))
        .copy_from(&(g.columns(0, n) * &phi));
    g_modal
        .view_mut((0, n), (1, n))
        .copy_from(&(g.columns(n, n) * &phi));
    Ok((
        [
            product(states.subrows(0, n).transpose(), phi_t),
            product(states.subrows(n, n).transpose(), phi_t),
            product(view(&qdd).transpose(), phi_t),
            product(states.transpose(), view(&g_modal).transpose()),
        ],
        r.inputs,
    ))
}

/// The state form ẏ = A y + B f stepped whole; the acceleration is the
/// lower half of A y + B f.
fn in_state_form(problem: &Problem) -> SolverResult<Motion> {
    let n = problem.model.dofs();
    let p = plant(problem.model, problem.distribution)?;
    let y0: Vec<f64> = problem.x0.iter().chain(problem.v0).copied().collect();
    let r = response::respond(
        &p,
        problem.input,
        problem.t0,
        &y0,
        problem.times,
        problem.deadline,
    )?;
    let velocity_rows: Vec<usize> = problem.outputs.iter().map(|&j| n + j).collect();
    // (A_out Y + B_out U)ᵀ: samples × outputs
    let (a_out, b_out) = (
        p.a.select_rows(&velocity_rows),
        p.b.select_rows(&velocity_rows),
    );
    let mut acceleration = product(view(&r.states).transpose(), view(&a_out).transpose());
    acceleration += product(view(&r.inputs).transpose(), view(&b_out).transpose());
    let g = support_row(problem.model, &support(problem.model, problem.distribution));
    Ok((
        [
            r.states.select_rows(problem.outputs).transpose(),
            r.states.select_rows(&velocity_rows).transpose(),
            acceleration,
            product(view(&r.states).transpose(), view(&g).transpose()),
        ],
        r.inputs,
    ))
}

#[cfg(test)]
mod tests {
    //! The two ways of stepping against each other: for classical damping
    //! the modal path and the state form must agree (both exact per piece);
    //! the state form itself is checked against RK4 by the API tests.
    use super::*;
    use crate::solver::mdof::model::{Spring, assemble};
    use crate::solver::response::input::Shape;

    /// A 5-mass chain on the ground, dashpots c = 0.002 k (stiffness
    /// proportional, so classical) or, with `lone`, one dashpot only.
    fn chain(lone: bool) -> Model {
        let springs: Vec<Spring> = (0..5)
            .map(|i| Spring {
                i,
                j: i.checked_sub(1),
                stiffness: 1e3 * (1.0 + i as f64),
                damping: if lone {
                    if i == 2 { 4.0 } else { 0.0 }
                } else {
                    2.0 * (1.0 + i as f64)
                },
            })
            .collect();
        assemble(&[1.0, 2.0, 1.5, 0.8, 1.2], &springs)
    }

    fn both(
        model: &Model,
        distribution: &Distribution,
        input: &Input,
        times: &[f64],
        outputs: &[usize],
    ) -> (Motion, Motion) {
        let deadline = Deadline::none();
        let x0 = [0.01, 0.0, -0.02, 0.0, 0.005];
        let v0 = [0.0, 0.3, 0.0, -0.1, 0.0];
        let problem = Problem {
            model,
            distribution,
            input,
            t0: 0.0,
            x0: &x0,
            v0: &v0,
            times,
            outputs,
            deadline: &deadline,
        };
        let modes = classical_modes(model).unwrap().expect("classical");
        let a = in_modal_coordinates(&problem, modes).unwrap();
        let b = in_state_form(&problem).unwrap();
        (a, b)
    }

    fn assert_same(what: &str, (a, _): &Motion, (b, _): &Motion) {
        for (q, (x, y)) in [
            "displacement",
            "velocity",
            "acceleration",
            "transmitted force",
        ]
        .iter()
        .zip(a.iter().zip(b))
        {
            assert_eq!(x.shape(), y.shape(), "{what} {q}");
            let scale = y.amax();
            let diff = (x - y).amax();
            assert!(
                diff <= 1e-9 * scale,
                "{what} {q}: differs by {diff:e} of {scale:e}"
            );
        }
    }

    #[test]
    fn modal_coordinates_agree_with_the_state_form_for_a_record() {
        let model = chain(false);
        // uneven instants, a rough record
        let times: Vec<f64> = (0..400)
            .map(|k| k as f64 * 2e-3 + 1e-4 * ((k * 7) % 3) as f64)
            .collect();
        let values = vec![
            times
                .iter()
                .map(|t| (37.0 * t).sin() + (t * 91.0).cos().powi(3))
                .collect(),
        ];
        let input = Input::Sampled {
            times: times.clone(),
            values,
        };
        let outputs = [4, 1];
        for d in [
            Distribution::Force(vec![0.0, 1.0, 0.0, -2.0, 0.5]),
            Distribution::Base(vec![1.0; 5]),
        ] {
            let (a, b) = both(&model, &d, &input, &times, &outputs);
            assert_same(&format!("{d:?}"), &a, &b);
        }
        // a record of its own on DOFs 3 and 0
        let Input::Sampled { values, .. } = &input else {
            unreachable!()
        };
        let second: Vec<f64> = times.iter().map(|t| 2.0 * (53.0 * t).cos() - 1.0).collect();
        let two = Input::Sampled {
            times: times.clone(),
            values: vec![values[0].clone(), second],
        };
        let d = Distribution::Forces(vec![3, 0]);
        let (a, b) = both(&model, &d, &two, &times, &outputs);
        assert_same("forces per DOF", &a, &b);
        assert_eq!(a.1.nrows(), 2, "both records come back as inputs");
    }

    #[test]
    fn modal_coordinates_agree_with_the_state_form_for_pulses_and_impulses() {
        let model = chain(false);
        let times: Vec<f64> = (0..120).map(|k| k as f64 * 5e-3).collect();
        let amplitudes = vec![1.0];
        for shape in [
            Shape::HalfSine {
                start: 0.02,
                duration: 0.13,
            },
            Shape::Haversine {
                start: 0.0,
                duration: 0.2,
            },
            Shape::Impulse { start: 0.05 },
            Shape::Ramp { start: 0.1 },
        ] {
            let input = Input::Shaped {
                shape,
                amplitudes: amplitudes.clone(),
            };
            let (a, b) = both(
                &model,
                &Distribution::Force(vec![1.0, 0.0, 0.0, 0.0, 3.0]),
                &input,
                &times,
                &[0, 2, 4],
            );
            assert_same(&format!("{shape:?}"), &a, &b);
        }
    }

    #[test]
    fn only_classical_damping_takes_the_modal_path() {
        let times = [0.0, 0.1];
        let input = Input::Shaped {
            shape: Shape::Step { start: 0.0 },
            amplitudes: vec![1.0],
        };
        let d = Distribution::Base(vec![1.0; 5]);
        for (lone, want) in [(false, Method::ModalCoordinates), (true, Method::StateForm)] {
            let r = transient(
                &chain(lone),
                &d,
                &input,
                0.0,
                (&[0.0; 5], &[0.0; 5]),
                &times,
                &[3],
                &Deadline::none(),
            )
            .unwrap();
            assert_eq!(r.method, want, "lone dashpot: {lone}");
            assert_eq!(r.displacement.len(), 1);
        }
    }
}
