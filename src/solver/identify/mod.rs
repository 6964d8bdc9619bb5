//! Parameter identification from measurements: free decays (5.3.2),
//! half-power curves (5.4.6) and multi-mode FRFs.

pub mod free_decay;
pub mod frf;
pub mod frf_estimate;
pub mod half_power;
pub mod indicators;
pub mod measured;
pub mod operational;
pub mod stabilisation;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};

use super::{Deadline, SolverError, SolverResult};

/// A model y(x; p) that also writes ∂y/∂p into its last argument.
pub type Model<'a> = &'a dyn Fn(&[f64], f64, &mut [f64]) -> f64;

/// A least-squares fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub params: Vec<f64>,
    /// √(Σ rᵢ²/n).
    pub residual_rms: f64,
    /// Whether Levenberg–Marquardt reported convergence.
    pub converged: bool,
}

struct CurveProblem<'a> {
    x: &'a [f64],
    y: &'a [f64],
    model: Model<'a>,
    p: DVector<f64>,
    deadline: &'a Deadline,
    /// Set when the deadline stopped the iteration.
    late: std::cell::Cell<bool>,
}

impl CurveProblem<'_> {
    /// Whether to go on: false (and `late` set) past the deadline.
    fn in_time(&self) -> bool {
        let ok = self.deadline.check().is_ok();
        if !ok {
            self.late.set(true);
        }
        ok
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for CurveProblem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, p: &DVector<f64>) {
        self.p.copy_from(p);
    }

    fn params(&self) -> DVector<f64> {
        self.p.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        if !self.in_time() {
            return None;
        }
        let mut g = vec![0.0; self.p.len()];
        let r = DVector::from_iterator(
            self.x.len(),
            self.x
                .iter()
                .zip(self.y)
                .map(|(&x, &y)| (self.model)(self.p.as_slice(), x, &mut g) - y),
        );
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        if !self.in_time() {
            return None;
        }
        let np = self.p.len();
        let mut j = DMatrix::zeros(self.x.len(), np);
        let mut g = vec![0.0; np];
        for (i, &x) in self.x.iter().enumerate() {
            (self.model)(self.p.as_slice(), x, &mut g);
            for k in 0..np {
                j[(i, k)] = g[k];
            }
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// Minimises Σ (y(xᵢ; p) − yᵢ)² from `seed` by Levenberg–Marquardt
/// (MINPACK's algorithm, the `levenberg-marquardt` crate), checking the
/// deadline at every evaluation.
pub fn curve_fit(
    x: &[f64],
    y: &[f64],
    seed: &[f64],
    model: Model,
    deadline: &Deadline,
) -> SolverResult<Fit> {
    let problem = CurveProblem {
        x,
        y,
        model,
        p: DVector::from_column_slice(seed),
        deadline,
        late: std::cell::Cell::new(false),
    };
    let (done, report) = LevenbergMarquardt::new()
        .with_patience(200)
        .minimize(problem);
    if done.late.get() {
        return Err(SolverError::DeadlineExceeded);
    }
    let p = done.p.as_slice().to_vec();
    let mut g = vec![0.0; p.len()];
    let ss: f64 = x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| (model(&p, xi, &mut g) - yi).powi(2))
        .sum();
    Ok(Fit {
        residual_rms: (ss / x.len().max(1) as f64).sqrt(),
        converged: report.termination.was_successful(),
        params: p,
    })
}

/// With a static test (deflection d under force F) and the identified ωn
/// and ζ: k = F/d, m = k/ωn², c = 2ζ√(km). Returns (k, m, c).
pub fn physical(omega_n: f64, zeta: f64, force: f64, deflection: f64) -> (f64, f64, f64) {
    let k = force / deflection;
    let m = k / (omega_n * omega_n);
    (k, m, 2.0 * zeta * (k * m).sqrt())
}

/// Ordinary least-squares line y = a + b x: returns (a, b).
pub fn line_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - b * mx, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_an_exponential_exactly() {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = x.iter().map(|t| 2.0 * (-0.7 * t).exp()).collect();
        let model = |p: &[f64], t: f64, g: &mut [f64]| {
            let e = (-p[1] * t).exp();
            g[0] = e;
            g[1] = -p[0] * t * e;
            p[0] * e
        };
        let fit = curve_fit(&x, &y, &[1.0, 0.3], &model, &Deadline::none()).unwrap();
        assert!(fit.converged, "{fit:?}");
        assert!((fit.params[0] - 2.0).abs() < 1e-10 && (fit.params[1] - 0.7).abs() < 1e-10);
        let (a, b) = line_fit(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]);
        assert!((a - 1.0).abs() < 1e-15 && (b - 2.0).abs() < 1e-15);
    }

    #[test]
    fn a_passed_deadline_stops_the_fit() {
        let x = [0.0, 1.0, 2.0];
        let model = |p: &[f64], t: f64, g: &mut [f64]| {
            g[0] = t;
            p[0] * t
        };
        let late = Deadline::after(std::time::Duration::ZERO);
        assert_eq!(
            curve_fit(&x, &x, &[0.5], &model, &late),
            Err(SolverError::DeadlineExceeded)
        );
    }
}
