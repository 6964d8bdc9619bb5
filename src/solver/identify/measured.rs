//! Identification from FRFs of any measured quantity: receptance X/F,
//! mobility V/F = iω·X/F or accelerance A/F = −ω²·X/F.
//!
//! The FRFs are turned into receptances (divided by (iω)ᵖ), identified by
//! [`frf::identify`], and the fit is given back in the measured units, so
//! that its residuals compare like with like. A frequency ω = 0 carries no
//! information on a mobility or accelerance (both vanish there) and is left
//! out for them.

use super::frf::{self, Mode};
use crate::solver::linalg::C64;
use crate::solver::sdof::sweep::Quantity;
use crate::solver::{Deadline, SolverResult};

/// (iω)ᵖ for the measured quantity's power p of iω.
pub fn derivative_factor(quantity: Quantity, w: f64) -> C64 {
    match quantity {
        Quantity::Displacement => C64::new(1.0, 0.0),
        Quantity::Velocity => C64::new(0.0, w),
        Quantity::Acceleration => C64::new(-w * w, 0.0),
    }
}

/// One identified mode, with its shape.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredMode {
    pub mode: Mode,
    /// The residues scaled by the largest one: 1 at the output that moves
    /// most, phases relative to it.
    pub shape: Vec<C64>,
}

/// The identification in the measured units.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredFit {
    pub modes: Vec<MeasuredMode>,
    /// Indices (into the frequencies given) of the frequencies used.
    pub used: Vec<usize>,
    /// The fitted FRFs at the frequencies used, per output, in the
    /// measured quantity.
    pub reconstructed: Vec<Vec<C64>>,
    /// √(mean |H − Ĥ|²) over outputs and frequencies used, measured units.
    pub residual_rms: f64,
    /// The same over √(mean |H|²) (0 when H is 0).
    pub relative_residual: f64,
    /// Largest model order used.
    pub max_order: usize,
    /// The stabilisation diagram ([`frf::Identified::diagram`]).
    pub diagram: Vec<frf::DiagramPole>,
}

/// The frequencies of `w` that carry information on `quantity`.
pub fn usable(w: &[f64], quantity: Quantity) -> Vec<usize> {
    (0..w.len())
        .filter(|&k| quantity == Quantity::Displacement || w[k] > 0.0)
        .collect()
}

/// Identifies the modes of FRFs `h[o][k]` of `quantity` at `w[k]` (rad/s);
/// `settings` as in [`frf::identify`].
pub fn identify(
    w: &[f64],
    h: &[Vec<C64>],
    quantity: Quantity,
    settings: &frf::Settings,
    deadline: &Deadline,
) -> SolverResult<MeasuredFit> {
    let used = usable(w, quantity);
    let wu: Vec<f64> = used.iter().map(|&k| w[k]).collect();
    let factors: Vec<C64> = wu
        .iter()
        .map(|&wk| derivative_factor(quantity, wk))
        .collect();
    let receptance: Vec<Vec<C64>> = h
        .iter()
        .map(|ho| used.iter().zip(&factors).map(|(&k, f)| ho[k] / f).collect())
        .collect();
    let id = frf::identify(&wu, &receptance, settings, deadline)?;
    let reconstructed: Vec<Vec<C64>> = id
        .reconstructed
        .iter()
        .map(|fo| fo.iter().zip(&factors).map(|(x, f)| x * f).collect())
        .collect();
    let (mut err, mut size) = (0.0, 0.0);
    for (ho, fo) in h.iter().zip(&reconstructed) {
        for (&k, v) in used.iter().zip(fo) {
            err += (ho[k] - v).norm_sqr();
            size += ho[k].norm_sqr();
        }
    }
    let count = (reconstructed.len() * used.len()).max(1) as f64;
    Ok(MeasuredFit {
        modes: id.modes.into_iter().map(with_shape).collect(),
        used,
        reconstructed,
        residual_rms: (err / count).sqrt(),
        relative_residual: if size > 0.0 { (err / size).sqrt() } else { 0.0 },
        max_order: id.max_order,
        diagram: id.diagram,
    })
}

/// The mode with its shape: residues over the largest residue (or as they
/// are when all vanish).
fn with_shape(mode: Mode) -> MeasuredMode {
    let shape = super::indicators::unit_scaled(&mode.residues);
    MeasuredMode { mode, shape }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FRFs of two well-separated modes, x/F = Σ 1/(ωr² − ω² + 2iζrωrω),
    /// at two outputs with shapes (1, 0.5) and (0.5, −1).
    fn receptances(w: &[f64]) -> Vec<Vec<C64>> {
        let modes = [(10.0, 0.02, [1.0, 0.5]), (25.0, 0.03, [0.5, -1.0])];
        (0..2)
            .map(|o| {
                w.iter()
                    .map(|&wk| {
                        modes
                            .iter()
                            .map(|&(wr, z, phi)| {
                                let d = C64::new(wr * wr - wk * wk, 2.0 * z * wr * wk);
                                phi[o] * phi[0] / d
                            })
                            .sum()
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn a_mobility_gives_the_modes_of_its_receptance() {
        let w: Vec<f64> = (0..400).map(|k| 0.1 * k as f64).collect();
        let x = receptances(&w);
        let deadline = Deadline::after(std::time::Duration::from_secs(10));
        let from_x = identify(
            &w,
            &x,
            Quantity::Displacement,
            &frf::Settings {
                choice: frf::Choice::Count(2),
                ..Default::default()
            },
            &deadline,
        )
        .unwrap();
        let v: Vec<Vec<C64>> = x
            .iter()
            .map(|xo| {
                xo.iter()
                    .zip(&w)
                    .map(|(h, &wk)| h * C64::new(0.0, wk))
                    .collect()
            })
            .collect();
        let from_v = identify(
            &w,
            &v,
            Quantity::Velocity,
            &frf::Settings {
                choice: frf::Choice::Count(2),
                ..Default::default()
            },
            &deadline,
        )
        .unwrap();
        assert_eq!(
            from_v.used.len(),
            w.len() - 1,
            "ω = 0 is left out of a mobility"
        );
        assert_eq!(from_x.used.len(), w.len());
        for (a, b) in from_x.modes.iter().zip(&from_v.modes) {
            assert!((a.mode.omega_n - b.mode.omega_n).abs() < 1e-6 * a.mode.omega_n);
            assert!((a.mode.zeta - b.mode.zeta).abs() < 1e-6);
        }
        let (lo, hi) = (&from_v.modes[0], &from_v.modes[1]);
        assert!((lo.mode.omega_n - 10.0).abs() < 1e-6, "{}", lo.mode.omega_n);
        assert!((hi.mode.omega_n - 25.0).abs() < 1e-6, "{}", hi.mode.omega_n);
        // shapes (1, 0.5) and (−0.5, 1) scaled by their largest residue
        assert!(
            (lo.shape[1] - C64::new(0.5, 0.0)).norm() < 1e-6,
            "{:?}",
            lo.shape
        );
        assert!(
            (hi.shape[0] - C64::new(-0.5, 0.0)).norm() < 1e-6,
            "{:?}",
            hi.shape
        );
        assert!(
            from_v.relative_residual < 1e-6,
            "{}",
            from_v.relative_residual
        );
        let rebuilt = &from_v.reconstructed[0][10];
        assert!((rebuilt - v[0][from_v.used[10]]).norm() < 1e-6 * v[0][from_v.used[10]].norm());
    }
}
