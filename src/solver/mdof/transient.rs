//! Response of M ẍ + C ẋ + K x = p f(t) (a force distributed as p), or of
//! the motion z = x − r y relative to a support accelerating as a(t),
//! M z̈ + C ż + K z = −M r a(t) (r: each DOF's displacement per unit of the
//! support's; all ones for a chain on a moving base), to any load in time,
//! exactly per piece ([`crate::solver::response`]) in the state form
//! y = [x; ẋ] (5.6.5).

use nalgebra::{DMatrix, DVector};

use super::Model;
use super::state::state_form;
use crate::solver::response::input::Input;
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

/// Motion per DOF, `displacement[dof][sample]` (relative to the support
/// for a base acceleration, which adds the absolute acceleration).
#[derive(Debug, Clone, PartialEq)]
pub struct Transient {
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

/// The response from x(t₀) = x₀, ẋ(t₀) = v₀ on `times`.
pub fn transient(
    model: &Model,
    distribution: &Distribution,
    input: &Input,
    t0: f64,
    (x0, v0): (&[f64], &[f64]),
    times: &[f64],
    deadline: &Deadline,
) -> SolverResult<Transient> {
    let n = model.dofs();
    let p = plant(model, distribution)?;
    let y0: Vec<f64> = x0.iter().chain(v0).copied().collect();
    let r = response::respond(&p, input, t0, &y0, times, deadline)?;
    let load: Vec<f64> = r.inputs.row(0).iter().copied().collect();
    // ẏ = A y + B f: its lower half is the acceleration
    let rates = &p.a * &r.states + &p.b * &r.inputs;
    let rows = |m: &DMatrix<f64>, from: usize| -> Vec<Vec<f64>> {
        (from..from + n)
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    let acceleration = rows(&rates, n);
    let absolute_acceleration = match distribution {
        Distribution::Force(_) => None,
        Distribution::Base(rr) => Some(
            acceleration
                .iter()
                .zip(rr)
                .map(|(a, &rj)| a.iter().zip(&load).map(|(a, g)| a + rj * g).collect())
                .collect(),
        ),
    };
    let out = Transient {
        displacement: rows(&r.states, 0),
        velocity: rows(&r.states, n),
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
