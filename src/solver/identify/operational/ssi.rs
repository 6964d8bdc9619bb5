//! Covariance-driven stochastic subspace identification (Peeters & De
//! Roeck 1999, "Reference-based stochastic subspace identification for
//! output-only modal analysis", MSSP 13(6)).
//!
//! For responses y_t = C x_t + v_t of x_{t+1} = A x_t + w_t driven by white
//! noise, the output correlations are R_k = E[y_{t+k} y_tᵀ] = C A^{k−1} G.
//! The block Toeplitz matrix T (qi × qi) with blocks T_ab = R_{i+a−b}
//! factors as O Γ, O = [C; CA; …; CA^{i−1}] the observability matrix. Its
//! SVD T = U S Vᵀ gives O = U₁ S₁^{½} at model order n (the n largest
//! singular values), C its first q rows, and A from the shift
//! O↑ A = O↓ (O without its last, and without its first, block row).
//! Since S₁^{½} only scales the states, A's eigenvalues are those of
//! Â = U↑⁺ U↓, and the mode shapes are φ = U₁,first Ψ̂ for Â's
//! eigenvectors Ψ̂. A discrete pole μ gives λ = f_s ln μ.

use nalgebra::DMatrix;

use super::Mode;
use crate::solver::identify::indicators::unit_scaled;
use crate::solver::identify::stabilisation::{Choice, Diagram, DiagramPole, modal};
use crate::solver::linalg::{C64, eigen};
use crate::solver::{Condition, Deadline, SolverError, SolverResult};

/// How to identify.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// i, block rows of T (lags 1 … 2i − 1 of the correlations).
    pub block_rows: usize,
    /// Largest model order n of the diagram (even; at most q·i).
    pub max_order: usize,
    pub choice: Choice,
    /// [lo, hi] ωn [rad/s] a mode may have.
    pub band: (f64, f64),
}

/// The identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Ssi {
    pub modes: Vec<Mode>,
    /// Every physical pole of every order 2, 4, … `max_order`.
    pub diagram: Vec<DiagramPole>,
}

fn invalid(parameter: &'static str, condition: Condition, message: String) -> SolverError {
    SolverError::invalid(parameter, condition, message)
}

/// R_k = Σ_{t<N−k} y_{t+k} y_tᵀ / (N − k) for k = 0 … `lags`, from the
/// records `y[channel][t]` less their means.
pub fn correlations(
    y: &[Vec<f64>],
    lags: usize,
    deadline: &Deadline,
) -> SolverResult<Vec<DMatrix<f64>>> {
    let (q, n) = (y.len(), y.first().map_or(0, Vec::len));
    let mut m = DMatrix::<f64>::zeros(q, n);
    for (c, record) in y.iter().enumerate() {
        let mean = record.iter().sum::<f64>() / n as f64;
        for (t, v) in record.iter().enumerate() {
            m[(c, t)] = v - mean;
        }
    }
    (0..=lags)
        .map(|k| {
            deadline.check()?;
            let later = m.columns(k, n - k);
            let now = m.columns(0, n - k);
            Ok(later * now.transpose() / (n - k) as f64)
        })
        .collect()
}

/// The modes of the records `y[channel][t]` sampled at `fs` Hz.
pub fn identify(y: &[Vec<f64>], fs: f64, s: &Settings, deadline: &Deadline) -> SolverResult<Ssi> {
    let (q, n, i) = (y.len(), y.first().map_or(0, Vec::len), s.block_rows);
    if i < 2 || n <= 2 * i {
        return Err(invalid(
            "block_rows",
            Condition::Domain,
            format!(
                "{i} block rows need records longer than {} samples and at least 2",
                2 * i
            ),
        ));
    }
    if s.max_order < 2 || s.max_order > q * (i - 1) {
        return Err(invalid(
            "max_order",
            Condition::Domain,
            format!(
                "a model order of {} needs 2 … channels × (block rows − 1) = {}",
                s.max_order,
                q * (i - 1)
            ),
        ));
    }
    let r = correlations(y, 2 * i - 1, deadline)?;
    let t = DMatrix::from_fn(q * i, q * i, |row, col| {
        r[i + row / q - col / q][(row % q, col % q)]
    });
    deadline.check()?;
    let u = left_singular_vectors(&t, s.max_order)?;
    // U↑ᵀU↑ and U↑ᵀU↓ at the largest order: each order's are leading blocks
    let up = u.rows(0, q * (i - 1));
    let down = u.rows(q, q * (i - 1));
    let gram = up.transpose() * up;
    let cross = up.transpose() * down;
    let mut diagram = Diagram::default();
    let mut shapes: Vec<Vec<C64>> = Vec::new();
    for order in (2..=s.max_order).step_by(2) {
        deadline.check()?;
        let poles = poles_at(&u, &gram, &cross, order, q, fs);
        let now: Vec<(f64, f64)> = poles.iter().map(|(l, _)| modal(*l)).collect();
        diagram.add(order, &now);
        shapes.extend(poles.into_iter().map(|(_, shape)| shape));
    }
    let groups = diagram.modes(s.band, &s.choice)?;
    let modes = groups
        .iter()
        .map(|g| Mode {
            omega_n: g.omega_n,
            zeta: g.zeta,
            shape: unit_scaled(&shapes[g.last]),
            stable_orders: Some(g.orders),
            bell: None,
        })
        .collect();
    Ok(Ssi {
        modes,
        diagram: diagram.sorted(),
    })
}

/// The first `n` left singular vectors of `t` (faer's SVD).
fn left_singular_vectors(t: &DMatrix<f64>, n: usize) -> SolverResult<DMatrix<f64>> {
    let _clean = crate::solver::linalg::avx::Clean;
    crate::solver::linalg::parallelism(0);
    let svd = crate::solver::linalg::view(t)
        .thin_svd()
        .map_err(|_| SolverError::NotConverged {
            what: "the SVD of the correlations",
        })?;
    let u = svd.U();
    Ok(DMatrix::from_fn(t.nrows(), n, |r, c| u[(r, c)]))
}

/// The physical poles λ (Im λ > 0, Re λ < 0) and shapes at order `n`:
/// Â = G⁻¹ W from the leading n × n blocks of G = U↑ᵀU↑ and W = U↑ᵀU↓.
fn poles_at(
    u: &DMatrix<f64>,
    gram: &DMatrix<f64>,
    cross: &DMatrix<f64>,
    n: usize,
    q: usize,
    fs: f64,
) -> Vec<(C64, Vec<C64>)> {
    let g = gram.view((0, 0), (n, n)).into_owned();
    let w = cross.view((0, 0), (n, n)).into_owned();
    let Some(a) = g.lu().solve(&w) else {
        return Vec::new();
    };
    let Ok((mu, psi)) = eigen(&a) else {
        return Vec::new();
    };
    let c = u.view((0, 0), (q, n)).map(|v| C64::new(v, 0.0));
    mu.iter()
        .enumerate()
        .filter(|(_, m)| m.norm() > 0.0)
        .map(|(k, m)| (k, C64::new(m.norm().ln(), m.arg()) * fs))
        .filter(|(_, l)| l.im > 0.0 && l.re < 0.0)
        .map(|(k, l)| {
            let shape = (&c * psi.column(k)).iter().copied().collect();
            (l, shape)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::identify::indicators::mac;
    use crate::solver::identify::operational::{TWO_MODES, two_modes};

    /// SSI finds the two modes of [`two_modes`] (an exact 4-state model).
    #[test]
    fn finds_the_poles_of_two_modes_under_white_noise() {
        let (fs, modes) = (50.0, TWO_MODES);
        let y = two_modes(60_000, fs);
        let s = Settings {
            block_rows: 20,
            max_order: 12,
            choice: Choice::Count(2),
            band: (0.0, std::f64::consts::PI * fs),
        };
        let id = identify(&y, fs, &s, &Deadline::none()).unwrap();
        assert_eq!(id.modes.len(), 2, "{id:?}");
        for (m, &(w, z, phi)) in id.modes.iter().zip(&modes) {
            assert!((m.omega_n - w).abs() < 0.005 * w, "{m:?}");
            assert!((m.zeta - z).abs() < 0.15 * z, "{m:?}");
            let phi: Vec<C64> = phi.iter().map(|&v| C64::new(v, 0.0)).collect();
            assert!(mac(&m.shape, &phi) > 0.999, "{m:?}");
        }
        assert!(id.diagram.iter().all(|p| p.order % 2 == 0));
    }

    #[test]
    fn correlations_are_the_lagged_means() {
        let y = vec![vec![1.0, 3.0, 1.0, 3.0], vec![0.0, 2.0, 2.0, 0.0]];
        let r = correlations(&y, 1, &Deadline::none()).unwrap();
        // centred: (−1, 1, −1, 1) and (−1, 1, 1, −1)
        assert_eq!(r[0], DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]));
        // R_1[a][b] = Σ y_a(t+1) y_b(t) / 3
        let r1 = DMatrix::from_row_slice(2, 2, &[-1.0, -1.0 / 3.0, 1.0 / 3.0, -1.0 / 3.0]);
        assert!((&r[1] - r1).amax() < 1e-15, "{}", r[1]);
    }

    #[test]
    fn too_short_records_and_orders_are_refused() {
        let y = vec![vec![0.0; 30]];
        let s = |i, n| Settings {
            block_rows: i,
            max_order: n,
            choice: Choice::Auto,
            band: (0.0, 1.0),
        };
        assert!(identify(&y, 1.0, &s(15, 4), &Deadline::none()).is_err());
        assert!(identify(&y, 1.0, &s(5, 6), &Deadline::none()).is_err());
    }
}
