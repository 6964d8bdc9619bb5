//! Real polynomials and their real roots in an interval.
//!
//! Used for the exact peak and half-power points of SDOF response curves:
//! every squared amplitude curve of 5.4.3 is a ratio of low-degree
//! polynomials in s = (ω/ωn)², so its extrema are polynomial roots.

use super::optimize::bisect;

/// A polynomial Σ cᵢ sⁱ, coefficients in ascending order.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly(pub Vec<f64>);

impl Poly {
    /// Value at `s` by Horner's rule.
    pub fn eval(&self, s: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, &c| acc * s + c)
    }

    /// Degree, ignoring trailing zero coefficients (the zero polynomial has degree 0).
    pub fn degree(&self) -> usize {
        self.0.iter().rposition(|&c| c != 0.0).unwrap_or(0)
    }

    /// d/ds Σ cᵢ sⁱ = Σ i cᵢ sⁱ⁻¹.
    pub fn derivative(&self) -> Poly {
        Poly(
            self.0
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, &c)| i as f64 * c)
                .collect(),
        )
    }

    /// Product of two polynomials.
    pub fn mul(&self, other: &Poly) -> Poly {
        let mut out = vec![0.0; self.0.len() + other.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in other.0.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        Poly(out)
    }

    /// Difference `self − other`.
    pub fn sub(&self, other: &Poly) -> Poly {
        let n = self.0.len().max(other.0.len());
        Poly(
            (0..n)
                .map(|i| self.0.get(i).unwrap_or(&0.0) - other.0.get(i).unwrap_or(&0.0))
                .collect(),
        )
    }

    /// Every real root in the open interval (lo, hi), ascending, each to full
    /// double precision.
    ///
    /// Method: the roots of p′ split (lo, hi) into pieces where p is
    /// monotone (recursively); each piece holds at most one root, found by
    /// bisection to the last representable bit. Double roots (touching) are
    /// reported too: where p′ vanishes and |p| is at rounding level.
    pub fn real_roots(&self, lo: f64, hi: f64) -> Vec<f64> {
        let deg = self.degree();
        if deg == 0 {
            return Vec::new();
        }
        let crit = self.derivative().real_roots(lo, hi);
        let mut knots = Vec::with_capacity(crit.len() + 2);
        knots.push(lo);
        knots.extend(crit.iter().copied());
        knots.push(hi);
        let scale = self.0.iter().map(|c| c.abs()).fold(0.0, f64::max);
        let mut roots: Vec<f64> = Vec::new();
        for w in knots.windows(2) {
            if let Some(r) = bisect(|s| self.eval(s), w[0], w[1]) {
                roots.push(r);
            }
        }
        for &c in &crit {
            let tol = 1e-12 * scale * (1.0 + c.abs()).powi(deg as i32);
            if self.eval(c).abs() <= tol
                && !roots
                    .iter()
                    .any(|r| (r - c).abs() <= 1e-9 * (1.0 + c.abs()))
            {
                roots.push(c);
            }
        }
        roots.sort_by(f64::total_cmp);
        roots
    }

    /// An upper bound on the magnitude of every root (Cauchy's bound
    /// 1 + max |cᵢ/cₙ|).
    pub fn root_bound(&self) -> f64 {
        let n = self.degree();
        let lead = self.0[n];
        1.0 + self.0[..n]
            .iter()
            .map(|c| (c / lead).abs())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_all_roots_of_a_cubic() {
        // (s − 1)(s − 2)(s − 5) = s³ − 8s² + 17s − 10
        let p = Poly(vec![-10.0, 17.0, -8.0, 1.0]);
        let r = p.real_roots(0.0, p.root_bound());
        assert_eq!(r.len(), 3, "{r:?}");
        for (got, want) in r.iter().zip([1.0, 2.0, 5.0]) {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
    }

    #[test]
    fn finds_a_touching_root_and_ignores_complex_ones() {
        // (s − 3)² (s² + 1)
        let p = Poly(vec![9.0, -6.0, 1.0]).mul(&Poly(vec![1.0, 0.0, 1.0]));
        let r = p.real_roots(0.0, 10.0);
        assert_eq!(r.len(), 1, "{r:?}");
        assert!((r[0] - 3.0).abs() < 1e-7, "{r:?}");
    }
}
