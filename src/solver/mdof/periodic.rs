//! Steady state of M ẍ + C ẋ + K x = b f(t) under a periodic load f(t) =
//! f̄ + Σₙ aₙ cos nΩt + bₙ sin nΩt, the sum of each harmonic's answer (5.4,
//! 5.6.4): x(t) = K⁻¹b f̄ + Σₙ Re(Xₙ e^{inΩt}), Xₙ = (aₙ − i bₙ) H(nΩ) b with
//! H(ω) = (K − ω²M + iωC)⁻¹, evaluated at the outputs by one reduction of
//! the model for b ([`sweep::reduce`]), as the sweeps do; ẋ and ẍ are iω
//! and −ω² times each term. b = p for a force, −M r for a base
//! acceleration (which needs no mean: a mean acceleration carries the
//! support away). The force on the support is rᵀ(K x + C ẋ), as in the
//! transient ([`support_row`]): per harmonic rᵀ(K + inΩC) Xₙ
//! from the whole Xₙ, so the reduction keeps every DOF.

use nalgebra::{DMatrix, DVector};

use super::Model;
use super::modal::{self, Normalization};
use super::sweep;
use super::transient::{Distribution, Method, Transient, absolute, support, support_row};
use crate::solver::deadline::CHECK_EVERY;
use crate::solver::linalg::C64;
use crate::solver::sdof::transient::Harmonic;
use crate::solver::{Condition, Deadline, SolverError, SolverResult, all_finite};

/// The steady state at the DOFs `outputs` on `times` (fundamental Ω =
/// `omega`).
#[allow(clippy::too_many_arguments)]
pub fn periodic(
    model: &Model,
    distribution: &Distribution,
    omega: f64,
    mean: f64,
    harmonics: &[Harmonic],
    times: &[f64],
    outputs: &[usize],
    deadline: &Deadline,
) -> SolverResult<Transient> {
    let b = distribution.load_vector(model).ok_or_else(|| {
        SolverError::invalid(
            "input",
            Condition::Domain,
            "a periodic load is one function of time: give it one distribution",
        )
    })?;
    let every: Vec<usize> = (0..model.dofs()).collect();
    let reduced = sweep::reduce(model, &b.map(|v| C64::new(v, 0.0)), &every)?;
    let g = support_row(model, &support(model, distribution));
    let static_x = if mean == 0.0 {
        vec![0.0; every.len()]
    } else {
        static_deflection(model, &b, &reduced, &every)?
            .iter()
            .map(|x| x * mean)
            .collect()
    };
    // per harmonic: nΩ, the load's amplitude aₙ − i bₙ, Xₙ at the outputs
    // and the force on the support
    let mut terms = Vec::with_capacity(harmonics.len());
    for h in harmonics {
        deadline.check()?;
        let w = h.order as f64 * omega;
        let load = C64::new(h.cosine, -h.sine);
        let x: Vec<C64> = reduced
            .at(w)
            .ok_or(SolverError::Resonance { omega_rad_s: w })?
            .iter()
            .map(|x| x * load)
            .collect();
        let force = support_force(&g, w, &x);
        terms.push((
            w,
            load,
            outputs.iter().map(|&j| x[j]).collect::<Vec<_>>(),
            force,
        ));
    }
    let (k, s) = (outputs.len(), times.len());
    let mut load = vec![mean; s];
    let mut displacement: Vec<Vec<f64>> = outputs.iter().map(|&j| vec![static_x[j]; s]).collect();
    let static_x: Vec<C64> = static_x.iter().map(|&x| C64::new(x, 0.0)).collect();
    let mut transmitted = vec![support_force(&g, 0.0, &static_x).re; s];
    let mut velocity = vec![vec![0.0; s]; k];
    let mut acceleration = vec![vec![0.0; s]; k];
    for (i, &t) in times.iter().enumerate() {
        if i % CHECK_EVERY == 0 {
            deadline.check()?;
        }
        for (w, amplitude, x, force) in &terms {
            let e = C64::from_polar(1.0, w * t);
            load[i] += (amplitude * e).re;
            transmitted[i] += (force * e).re;
            for (o, xo) in x.iter().enumerate() {
                let z = xo * e;
                displacement[o][i] += z.re;
                velocity[o][i] -= w * z.im;
                acceleration[o][i] -= w * w * z.re;
            }
        }
    }
    let absolute_acceleration = match distribution {
        Distribution::Base(r) => Some(absolute(&acceleration, r, outputs, &load)),
        _ => None,
    };
    let out = Transient {
        method: Method::SteadyState(reduced.method()),
        load: vec![load],
        displacement,
        velocity,
        acceleration,
        absolute_acceleration,
        transmitted_force: transmitted,
    };
    for series in out
        .displacement
        .iter()
        .chain(&out.velocity)
        .chain(&out.acceleration)
        .chain(std::iter::once(&out.transmitted_force))
    {
        all_finite("displacement", series)?;
    }
    Ok(out)
}

/// rᵀ(K + iωC) X, the force on the support of the motion X e^{iωt}, from
/// g = [rᵀK, rᵀC] ([`support_row`]).
fn support_force(g: &DMatrix<f64>, omega: f64, x: &[C64]) -> C64 {
    let n = x.len();
    let dot = |from: usize| -> C64 {
        x.iter()
            .enumerate()
            .map(|(j, x)| x * g[(0, from + j)])
            .sum()
    };
    dot(0) + C64::new(0.0, omega) * dot(n)
}

/// x = K⁻¹ b at the outputs: the reduction at ω = 0 when no mode is
/// rigid; with rigid-body modes (Kφ = 0, [`modal::is_rigid`]) that b does
/// not drive (φᵀb = 0), Σ φᵣ φᵣᵀb / λᵣ over the others (M-orthonormal
/// shapes, 5.6.5). A rigid mode that b drives has no static deflection:
/// the mean force accelerates the model for ever.
fn static_deflection(
    model: &Model,
    b: &DVector<f64>,
    reduced: &sweep::Evaluator,
    outputs: &[usize],
) -> SolverResult<Vec<f64>> {
    let modes = modal::undamped(model, None, Normalization::Mass)?;
    if !modes.modes.iter().any(|m| m.rigid) {
        let x = reduced.at(0.0).ok_or(SolverError::Singular {
            what: "the stiffness matrix",
        })?;
        return Ok(x.iter().map(|x| x.re).collect());
    }
    let driven = |m: &modal::Mode| m.shape.dot(b).abs() > RIGID_DRIVE * m.shape.norm() * b.norm();
    if !modes.symmetric || modes.modes.iter().any(|m| m.rigid && driven(m)) {
        return Err(SolverError::invalid(
            "mean",
            Condition::Domain,
            "the mean load drives a rigid-body mode, which it accelerates for ever: no steady state",
        ));
    }
    Ok(outputs
        .iter()
        .map(|&j| {
            modes
                .modes
                .iter()
                .filter(|m| !m.rigid)
                .map(|m| m.shape[j] * m.shape.dot(b) / m.eigenvalue)
                .sum()
        })
        .collect())
}

/// |φᵀb| / (|φ| |b|) above which a load drives a mode.
const RIGID_DRIVE: f64 = 1e-9;

#[cfg(test)]
mod tests {
    //! The mean's static deflection around rigid-body modes, in closed form.
    use super::*;
    use crate::solver::mdof::model::{Spring, assemble};

    /// Masses 1 and 2 joined by a spring of 50 N/m, free in space.
    fn free_pair() -> Model {
        let spring = Spring {
            i: 0,
            j: Some(1),
            stiffness: 50.0,
            damping: 0.0,
        };
        assemble(&[1.0, 2.0], &[spring])
    }

    fn mean_only(p: Vec<f64>) -> SolverResult<Transient> {
        let d = Distribution::Force(p);
        periodic(
            &free_pair(),
            &d,
            1.0,
            3.0,
            &[],
            &[0.0, 1.0],
            &[0, 1],
            &Deadline::none(),
        )
    }

    #[test]
    fn a_mean_that_spares_the_rigid_mode_stretches_the_spring_about_the_centre_of_mass() {
        // 50 (x₀ − x₁) = 3 and x₀ + 2 x₁ = 0 (the rigid mode takes none)
        let r = mean_only(vec![1.0, -1.0]).unwrap();
        let (x0, x1) = (r.displacement[0][1], r.displacement[1][1]);
        assert!(
            (x0 - 0.04).abs() < 1e-14 && (x1 + 0.02).abs() < 1e-14,
            "{x0} {x1}"
        );
    }

    #[test]
    fn a_mean_that_drives_the_rigid_mode_has_no_steady_state() {
        let e = mean_only(vec![1.0, 0.0]).unwrap_err();
        assert!(
            matches!(
                e,
                SolverError::InvalidInput {
                    parameter: "mean",
                    ..
                }
            ),
            "{e:?}"
        );
    }
}
