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
    pub load: Vec<f64>,
    pub displacement: Vec<Vec<f64>>,
    pub velocity: Vec<Vec<f64>>,
    pub acceleration: Vec<Vec<f64>>,
    pub absolute_acceleration: Option<Vec<Vec<f64>>>,
}

/// ẏ = A y + B f with A of [`state_form`] and B = [0; M⁻¹ p] (force) or
/// [0; −r] (base acceleration: M⁻¹ M r = r).
pub fn plant(model: &Model, distribution: &Distribution) -> SolverResult<Plant> {
    let n = model.dofs();
    let form = state_form(model)?;
    let lower = match distribution {
        Distribution::Force(p) => &form.m_inv * DVector::from_column_slice(p),
        Distribution::Base(r) => -DVector::from_column_slice(r),
    };
    let mut b = DMatrix::zeros(2 * n, 1);
    b.view_mut((n, 0), (n, 1)).copy_from(&lower);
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
    let (method, ([displacement, velocity, acceleration], load)) = match classical_modes(model)? {
        Some(modes) => (
            Method::ModalCoordinates,
            in_modal_coordinates(
                model,
                modes,
                distribution,
                input,
                t0,
                (x0, v0),
                times,
                outputs,
                deadline,
            )?,
        ),
        None => (
            Method::StateForm,
            in_state_form(
                model,
                distribution,
                input,
                t0,
                (x0, v0),
                times,
                outputs,
                deadline,
            )?,
        ),
    };
    let load: Vec<f64> = load.iter().copied().collect();
    let acceleration = series(&acceleration);
    let absolute_acceleration = match distribution {
        Distribution::Force(_) => None,
        Distribution::Base(r) => Some(
            acceleration
                .iter()
                .zip(outputs)
                .map(|(a, &j)| a.iter().zip(&load).map(|(a, g)| a + r[j] * g).collect())
                .collect(),
        ),
    };
    let out = Transient {
        method,
        displacement: series(&displacement),
        velocity: series(&velocity),
        acceleration,
        absolute_acceleration,
        load,
    };
    for s in out
        .displacement
        .iter()
        .chain(&out.velocity)
        .chain(&out.acceleration)
        .chain(out.absolute_acceleration.iter().flatten())
    {
        all_finite("displacement", s)?;
    }
    Ok(out)
}

/// Displacement, velocity and acceleration, one column per output DOF
/// (samples × outputs: each series contiguous), and the load (one row).
type Motion = ([DMatrix<f64>; 3], DMatrix<f64>);

/// The columns of `m`, each a series.
fn series(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    let t = m.nrows();
    (0..m.ncols())
        .map(|j| m.as_slice()[j * t..(j + 1) * t].to_vec())
        .collect()
}

/// M ẍ + C ẋ + K x = b f(t) with x = Φ q: q̈ᵣ + dᵣ q̇ᵣ + λᵣ qᵣ = (Φᵀb)ᵣ f,
/// from q₀ = ΦᵀM x₀, q̇₀ = ΦᵀM v₀; b = p for a force, −M r for a base
/// acceleration. The outputs are rows of Φ times Q, Q̇ and Q̈ (one matrix
/// product each).
#[allow(clippy::too_many_arguments)]
fn in_modal_coordinates(
    model: &Model,
    (lambda, phi, damping): ClassicalModes,
    distribution: &Distribution,
    input: &Input,
    t0: f64,
    (x0, v0): (&[f64], &[f64]),
    times: &[f64],
    outputs: &[usize],
    deadline: &Deadline,
) -> SolverResult<Motion> {
    let n = model.dofs();
    let b = match distribution {
        Distribution::Force(p) => DVector::from_column_slice(p),
        Distribution::Base(r) => -(&model.mass * DVector::from_column_slice(r)),
    };
    let phi_t_m = phi.transpose() * &model.mass;
    let q0: Vec<f64> = (&phi_t_m * DVector::from_column_slice(x0))
        .iter()
        .chain((&phi_t_m * DVector::from_column_slice(v0)).iter())
        .copied()
        .collect();
    let modes = Modes {
        participation: DMatrix::from_column_slice(n, 1, (phi.transpose() * &b).as_slice()),
        lambda,
        damping,
    };
    let r = respond_modal(&modes, input, t0, &q0, times, deadline)?;
    let qdd = DMatrix::from_fn(n, times.len(), |i, k| {
        modes.participation[(i, 0)] * r.inputs[(0, k)]
            - modes.damping[i] * r.states[(n + i, k)]
            - modes.lambda[i] * r.states[(i, k)]
    });
    // (Φ_out Q)ᵀ = Qᵀ Φ_outᵀ: samples × outputs
    let phi_out = phi.select_rows(outputs);
    let phi_t = view(&phi_out).transpose();
    let states = view(&r.states);
    Ok((
        [
            product(states.subrows(0, n).transpose(), phi_t),
            product(states.subrows(n, n).transpose(), phi_t),
            product(view(&qdd).transpose(), phi_t),
        ],
        r.inputs,
    ))
}

/// The state form ẏ = A y + B f stepped whole; the acceleration is the
/// lower half of A y + B f.
#[allow(clippy::too_many_arguments)]
fn in_state_form(
    model: &Model,
    distribution: &Distribution,
    input: &Input,
    t0: f64,
    (x0, v0): (&[f64], &[f64]),
    times: &[f64],
    outputs: &[usize],
    deadline: &Deadline,
) -> SolverResult<Motion> {
    let n = model.dofs();
    let p = plant(model, distribution)?;
    let y0: Vec<f64> = x0.iter().chain(v0).copied().collect();
    let r = response::respond(&p, input, t0, &y0, times, deadline)?;
    let velocity_rows: Vec<usize> = outputs.iter().map(|&j| n + j).collect();
    // (A_out Y + B_out U)ᵀ: samples × outputs
    let (a_out, b_out) = (
        p.a.select_rows(&velocity_rows),
        p.b.select_rows(&velocity_rows),
    );
    let mut acceleration = product(view(&r.states).transpose(), view(&a_out).transpose());
    acceleration += product(view(&r.inputs).transpose(), view(&b_out).transpose());
    Ok((
        [
            r.states.select_rows(outputs).transpose(),
            r.states.select_rows(&velocity_rows).transpose(),
            acceleration,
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
        let modes = classical_modes(model).unwrap().expect("classical");
        let a = in_modal_coordinates(
            model,
            modes,
            distribution,
            input,
            0.0,
            (&x0, &v0),
            times,
            outputs,
            &deadline,
        )
        .unwrap();
        let b = in_state_form(
            model,
            distribution,
            input,
            0.0,
            (&x0, &v0),
            times,
            outputs,
            &deadline,
        )
        .unwrap();
        (a, b)
    }

    fn assert_same(what: &str, (a, _): &Motion, (b, _): &Motion) {
        for (q, (x, y)) in ["displacement", "velocity", "acceleration"]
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
