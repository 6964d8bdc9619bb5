//! Expansion of time and frequency grids into sample points.

use super::{SolverError, SolverResult};

/// `n` evenly spaced points from `a` to `b`, both included
/// (`n = 1` gives `[a]`).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![a],
        _ => {
            let step = (b - a) / (n - 1) as f64;
            let mut v: Vec<f64> = (0..n).map(|i| a + step * i as f64).collect();
            v[n - 1] = b;
            v
        }
    }
}

/// `n` logarithmically spaced points from `a` to `b` (both > 0), both included:
/// x_i = a (b/a)^{i/(n-1)}.
pub fn logspace(a: f64, b: f64, n: usize) -> SolverResult<Vec<f64>> {
    if !(a > 0.0 && b > 0.0) {
        return Err(SolverError::invalid(
            "start",
            super::Condition::Domain,
            "a logarithmic grid needs start and end greater than 0",
        ));
    }
    let (la, lb) = (a.ln(), b.ln());
    let mut v: Vec<f64> = linspace(la, lb, n).into_iter().map(f64::exp).collect();
    if let Some(first) = v.first_mut() {
        *first = a;
    }
    if n > 1 {
        v[n - 1] = b;
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_includes_both_ends_and_is_uniform() {
        let v = linspace(0.0, 1.0, 11);
        assert_eq!(v.len(), 11);
        assert_eq!(v[0], 0.0);
        assert_eq!(v[10], 1.0);
        for w in v.windows(2) {
            assert!((w[1] - w[0] - 0.1).abs() < 1e-15, "{w:?}");
        }
        assert_eq!(linspace(3.0, 5.0, 1), vec![3.0]);
    }

    #[test]
    fn logspace_has_constant_ratio() {
        let v = logspace(1.0, 1000.0, 4).unwrap();
        assert_eq!(v[0], 1.0);
        assert_eq!(v[3], 1000.0);
        assert!(
            (v[1] - 10.0).abs() < 1e-12 && (v[2] - 100.0).abs() < 1e-10,
            "{v:?}"
        );
        assert!(logspace(0.0, 1.0, 3).is_err());
    }
}
