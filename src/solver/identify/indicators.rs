//! Indicators of mode shapes: the modal assurance criterion between two
//! shapes (Allemang & Brown 1982), and how far one shape is from a real
//! (normal) mode: the modal phase collinearity (Pappa, Elliott & Schenk
//! 1993) and the mean phase deviation (Reynders, Houbrechts & De Roeck
//! 2012).

use crate::solver::linalg::C64;
use crate::solver::{Deadline, SolverResult};

/// MAC(a, b) = |aᴴb|² / ((aᴴa)(bᴴb)), in [0, 1]: 1 for shapes that differ
/// by a complex factor, 0 for orthogonal ones. Both non-zero.
pub fn mac(a: &[C64], b: &[C64]) -> f64 {
    let dot: C64 = a.iter().zip(b).map(|(a, b)| a.conj() * b).sum();
    let norm = |v: &[C64]| v.iter().map(|z| z.norm_sqr()).sum::<f64>();
    (dot.norm_sqr() / (norm(a) * norm(b))).min(1.0)
}

/// The shape over its largest component, so that component is 1 (the
/// shape as it is when every component vanishes).
pub fn unit_scaled(shape: &[C64]) -> Vec<C64> {
    let largest = shape
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .filter(|r| r.norm() > 0.0)
        .unwrap_or(C64::new(1.0, 0.0));
    shape.iter().map(|r| r / largest).collect()
}

/// MAC(aᵢ, bⱼ) for every pair: rows `a`, columns `b`.
pub fn mac_matrix(
    a: &[Vec<C64>],
    b: &[Vec<C64>],
    deadline: &Deadline,
) -> SolverResult<Vec<Vec<f64>>> {
    a.iter()
        .map(|ai| {
            deadline.check()?;
            Ok(b.iter().map(|bj| mac(ai, bj)).collect())
        })
        .collect()
}

/// The second moments of the points (Re φⱼ, Im φⱼ): S_xx = Σ(Re φⱼ)²,
/// S_yy = Σ(Im φⱼ)², S_xy = Σ Re φⱼ Im φⱼ.
fn moments(shape: &[C64]) -> (f64, f64, f64) {
    shape.iter().fold((0.0, 0.0, 0.0), |(xx, yy, xy), z| {
        (xx + z.re * z.re, yy + z.im * z.im, xy + z.re * z.im)
    })
}

/// MPC = ((S_xx − S_yy)² + 4S_xy²) / (S_xx + S_yy)² = ((λ₁ − λ₂)/(λ₁ + λ₂))²
/// with λ₁ ≥ λ₂ the eigenvalues of [[S_xx, S_xy], [S_xy, S_yy]]: 1 when
/// every component has one phase (mod π), as in a normal mode; lower as
/// the components' phases spread. Independent of the shape's scaling.
pub fn modal_phase_collinearity(shape: &[C64]) -> f64 {
    let (xx, yy, xy) = moments(shape);
    let total = xx + yy;
    if total == 0.0 {
        return 1.0;
    }
    (((xx - yy).powi(2) + 4.0 * xy * xy) / (total * total)).min(1.0)
}

/// The complexity √(λ₂/λ₁) ∈ [0, 1], λ₁ ≥ λ₂ the eigenvalues of
/// [[S_xx, S_xy], [S_xy, S_yy]]: the RMS of the shape's part in
/// quadrature with its principal direction over that of its part along
/// it. 0 for a normal mode, 1 when no direction dominates (a travelling
/// wave); independent of the shape's scaling.
pub fn complexity(shape: &[C64]) -> f64 {
    let (xx, yy, xy) = moments(shape);
    let total = xx + yy;
    let spread = ((xx - yy).powi(2) + 4.0 * xy * xy).sqrt();
    let (major, minor) = (0.5 * (total + spread), 0.5 * (total - spread).max(0.0));
    if major <= 0.0 {
        0.0
    } else {
        (minor / major).sqrt().min(1.0)
    }
}

/// MPD [rad] = Σ|φⱼ| δⱼ / Σ|φⱼ|, δⱼ ∈ [0, π/2] the angle between the line
/// through φⱼ and the principal axis of the points (Re φⱼ, Im φⱼ), at
/// θ = ½ atan2(2S_xy, S_xx − S_yy): 0 for a normal mode.
pub fn mean_phase_deviation(shape: &[C64]) -> f64 {
    let (xx, yy, xy) = moments(shape);
    let theta = 0.5 * (2.0 * xy).atan2(xx - yy);
    let axis = C64::from_polar(1.0, theta);
    let (mut weighted, mut total) = (0.0, 0.0);
    for z in shape {
        let r = z.norm();
        if r > 0.0 {
            // |cos δ| = |Re(z conj(axis))| / |z|
            let cos = ((z * axis.conj()).re.abs() / r).min(1.0);
            weighted += r * cos.acos();
            total += r;
        }
    }
    if total == 0.0 { 0.0 } else { weighted / total }
}

#[cfg(test)]
mod tests {
    //! The indicators on shapes whose values follow from their definitions.
    use super::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    #[test]
    fn mac_is_one_for_a_complex_multiple_and_zero_for_orthogonal_shapes() {
        let a = [c(1.0, 0.0), c(-2.0, 0.5), c(0.3, 0.1)];
        let scaled: Vec<C64> = a.iter().map(|z| z * c(-0.4, 2.0)).collect();
        assert!((mac(&a, &scaled) - 1.0).abs() < 1e-15);
        // [1, i] and [1, −i]: aᴴb = 1 + (−i)(−i) = 0
        assert_eq!(
            mac(&[c(1.0, 0.0), c(0.0, 1.0)], &[c(1.0, 0.0), c(0.0, -1.0)]),
            0.0
        );
        // [1, 0] and [1, 1]: 1 / (1 · 2)
        let half = mac(&[c(1.0, 0.0), c(0.0, 0.0)], &[c(1.0, 0.0), c(1.0, 0.0)]);
        assert!((half - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_normal_mode_rotated_is_collinear_and_a_travelling_wave_is_not() {
        let rotated: Vec<C64> = [1.0, -0.5, 0.25]
            .iter()
            .map(|&v| C64::from_polar(v, 0.7))
            .collect();
        assert!((modal_phase_collinearity(&rotated) - 1.0).abs() < 1e-14);
        assert!(mean_phase_deviation(&rotated) < 1e-7);
        assert!(complexity(&rotated) < 1e-7);
        // equal magnitudes at phases 0, 90°: the points span a circle's
        // axes, no principal direction; MPC 0, every component 45° off
        let wave = [c(1.0, 0.0), c(0.0, 1.0), c(-1.0, 0.0), c(0.0, -1.0)];
        assert!(modal_phase_collinearity(&wave).abs() < 1e-15);
        assert!((complexity(&wave) - 1.0).abs() < 1e-15);
        // two components 60° apart, equal magnitudes: axis halfway, 30° each
        let pair = [
            C64::from_polar(1.0, 0.0),
            C64::from_polar(1.0, std::f64::consts::PI / 3.0),
        ];
        // λ = (2 ± 1)/2: √(0.5/1.5)
        assert!((complexity(&pair) - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let mpd = mean_phase_deviation(&pair);
        assert!((mpd - std::f64::consts::PI / 6.0).abs() < 1e-12, "{mpd}");
        // MPC of the pair: S_xx = 1.25, S_yy = 0.75, S_xy = √3/4
        let want = ((0.5f64).powi(2) + 4.0 * 3.0 / 16.0) / 4.0;
        assert!((modal_phase_collinearity(&pair) - want).abs() < 1e-15);
    }
}
