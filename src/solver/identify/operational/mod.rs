//! Operational (output-only) modal analysis: modes from responses to an
//! unmeasured broadband excitation, by frequency-domain decomposition
//! ([`fdd`]) or covariance-driven stochastic subspace identification
//! ([`ssi`]).

pub mod fdd;
pub mod ssi;

use crate::solver::linalg::C64;

/// One identified mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// ωn [rad/s] and ζ.
    pub omega_n: f64,
    pub zeta: f64,
    /// The shape at the outputs, its largest component 1.
    pub shape: Vec<C64>,
    /// SSI: the model orders at which the pole was stable.
    pub stable_orders: Option<usize>,
    /// FDD: the bell the damping was read from.
    pub bell: Option<fdd::Bell>,
}

/// (ωn [rad/s], ζ, shape at two sensors) of [`two_modes`].
#[cfg(test)]
pub(crate) const TWO_MODES: [(f64, f64, [f64; 2]); 2] =
    [(6.0, 0.02, [1.0, 0.4]), (17.0, 0.03, [-0.5, 1.0])];

/// Two sensors' records of [`TWO_MODES`] at `fs` Hz, each mode the real
/// part of x_{t+1} = μ x_t + e_t (μ = e^{λ/f_s}, the mode's exact discrete
/// pole; e_t seeded complex white noise): a 4-state model with those poles
/// and shapes.
#[cfg(test)]
pub(crate) fn two_modes(n: usize, fs: f64) -> Vec<Vec<f64>> {
    let mut seed = 12345u64;
    let mut noise = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut y = vec![vec![0.0; n]; 2];
    for &(w, z, phi) in &TWO_MODES {
        let mu = (crate::solver::identify::stabilisation::pole_of(w, z) / fs).exp();
        let mut x = C64::new(0.0, 0.0);
        for t in 0..n {
            x = mu * x + C64::new(noise(), noise());
            for (c, yc) in y.iter_mut().enumerate() {
                yc[t] += phi[c] * x.re;
            }
        }
    }
    y
}
