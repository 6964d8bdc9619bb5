//! Steady state of M ẍ + C ẋ + K x = Re(F e^{iωt}) (5.6.4, 5.6.5).

use nalgebra::{DMatrix, DVector};

use super::Model;
use super::modal::{Normalization, undamped};
use crate::solver::linalg::{self, C64};
use crate::solver::{SolverError, SolverResult};

/// Relative distance of ω² to an eigenvalue under which an undamped system
/// counts as driven at resonance.
pub const RESONANCE_TOLERANCE: f64 = 1e-12;

/// The complex force F_j = f_j e^{iθ_j} of f_j cos(ωt + θ_j).
pub fn complex_force(amplitude: &[f64], phase: &[f64]) -> DVector<C64> {
    DVector::from_iterator(
        amplitude.len(),
        amplitude
            .iter()
            .zip(phase)
            .map(|(&f, &t)| C64::from_polar(f, t)),
    )
}

/// The dynamic stiffness D(ω) = K − ω²M + iωC.
pub fn dynamic_stiffness(model: &Model, omega: f64) -> DMatrix<C64> {
    let n = model.dofs();
    DMatrix::from_fn(n, n, |i, j| {
        let re = model.stiffness[(i, j)] - omega * omega * model.mass[(i, j)];
        let im = model.damping.as_ref().map_or(0.0, |c| omega * c[(i, j)]);
        C64::new(re, im)
    })
}

/// X solving D(ω) X = F, so that x_j = |X_j| cos(ωt + arg X_j) (ERRATA 5:
/// the phase is atan2, not a logarithm). An undamped system driven at a
/// natural frequency is [`SolverError::Resonance`].
pub fn steady_state(model: &Model, force: &DVector<C64>, omega: f64) -> SolverResult<DVector<C64>> {
    if model.damping.is_none() {
        let modes = undamped(model, None, Normalization::Mass)?;
        let w2 = omega * omega;
        for m in &modes.modes {
            if m.eigenvalue_im == 0.0
                && (m.eigenvalue - w2).abs() <= RESONANCE_TOLERANCE * w2.max(m.eigenvalue.abs())
            {
                return Err(SolverError::Resonance {
                    omega_rad_s: m.eigenvalue.max(0.0).sqrt(),
                });
            }
        }
    }
    let d = dynamic_stiffness(model, omega);
    let x = linalg::solve_complex(
        &d,
        &DMatrix::from_column_slice(force.len(), 1, force.as_slice()),
    )?;
    Ok(x.column(0).into_owned())
}

/// x_j(t) = |X_j| cos(ωt + arg X_j) at each instant: `[dof][sample]`.
pub fn series(x: &DVector<C64>, omega: f64, times: &[f64]) -> Vec<Vec<f64>> {
    x.iter()
        .map(|xj| {
            times
                .iter()
                .map(|&t| xj.norm() * (omega * t + xj.arg()).cos())
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::mdof::model::{Spring, assemble};

    fn two_mass(c: f64) -> Model {
        let (k, m) = (1.0, 1.0);
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: k,
                damping: c,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: k,
                damping: c,
            },
            Spring {
                i: 1,
                j: None,
                stiffness: k,
                damping: c,
            },
        ];
        assemble(&[m, m], &springs)
    }

    #[test]
    fn satisfies_the_equation_of_motion() {
        let model = two_mass(0.05);
        let f = complex_force(&[1.0, 0.5], &[0.0, 0.7]);
        let w = 1.3;
        let x = steady_state(&model, &f, w).unwrap();
        // residual of M ẍ + C ẋ + K x − f(t) at a few instants
        let times = [0.0, 0.4, 2.1];
        let xs = series(&x, w, &times);
        for (k, &t) in times.iter().enumerate() {
            let pos = DVector::from_fn(2, |j, _| xs[j][k]);
            let vel = DVector::from_fn(2, |j, _| -x[j].norm() * w * (w * t + x[j].arg()).sin());
            let acc = -&pos * (w * w);
            let ft = DVector::from_fn(2, |j, _| f[j].norm() * (w * t + f[j].arg()).cos());
            let r =
                &model.mass * acc + model.damping.as_ref().unwrap() * vel + &model.stiffness * pos
                    - ft;
            assert!(r.norm() < 1e-13, "{r}");
        }
    }

    #[test]
    fn antiresonance_of_mass_1_at_root_2k_over_m() {
        // 5.6.4: force on mass 1 of the equal two-mass chain; X₁ = 0 at √(2k/m)
        let model = two_mass(0.0);
        let x = steady_state(
            &model,
            &complex_force(&[1.0, 0.0], &[0.0, 0.0]),
            2f64.sqrt(),
        )
        .unwrap();
        assert!(x[0].norm() < 1e-15, "{}", x[0]);
        assert!((x[1].re + 1.0).abs() < 1e-14); // X₂ = −F/k there
        let err = steady_state(
            &model,
            &complex_force(&[1.0, 0.0], &[0.0, 0.0]),
            3f64.sqrt(),
        )
        .unwrap_err();
        assert!(
            matches!(err, SolverError::Resonance { omega_rad_s } if (omega_rad_s - 3f64.sqrt()).abs() < 1e-12)
        );
    }
}
