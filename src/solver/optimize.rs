//! One-dimensional root finders and optimisers: bisection for a root,
//! Brent's method for an extremum.

/// The root of a continuous `f` on (a, b) when f(a) and f(b) have opposite
/// signs (or one end is an exact zero strictly inside), by bisection until
/// the interval cannot shrink; `None` without a sign change.
pub fn bisect(f: impl Fn(f64) -> f64, a: f64, b: f64) -> Option<f64> {
    let (mut lo, mut hi) = (a, b);
    let (flo, fhi) = (f(lo), f(hi));
    if flo.is_nan() || fhi.is_nan() || flo == 0.0 || fhi == 0.0 || flo.signum() == fhi.signum() {
        return None;
    }
    let lo_negative = flo < 0.0;
    for _ in 0..2000 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let fm = f(mid);
        if fm == 0.0 {
            return Some(mid);
        }
        if (fm < 0.0) == lo_negative {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Brent's method (golden section with parabolic steps; Brent 1973,
/// ch. 5) for the maximum (or minimum) of a unimodal `f` on [a, b], to
/// `tolerance` relative: about 10–20 evaluations where golden section
/// alone takes 40.
pub fn brent(f: impl Fn(f64) -> f64, a: f64, b: f64, maximum: bool, tolerance: f64) -> f64 {
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    let f = |x: f64| if maximum { -f(x) } else { f(x) };
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x = a + CGOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let xm = 0.5 * (a + b);
        let tol1 = tolerance * x.abs() + f64::MIN_POSITIVE;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden_step = true;
        if e.abs() > tol1 {
            // parabola through (v, fv), (w, fw), (x, fx)
            let r = (x - w) * (fx - fv);
            let q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_old = e;
            e = d;
            if p.abs() < (0.5 * q * e_old).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden_step = false;
            }
        }
        if golden_step {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_reaches_full_precision() {
        let r = bisect(|x| x * x - 2.0, 0.0, 2.0).unwrap();
        assert!((r - 2f64.sqrt()).abs() <= 4.0 * f64::EPSILON);
        assert!(bisect(|x| x * x + 1.0, -1.0, 1.0).is_none());
    }

    #[test]
    fn brent_finds_the_extremum_of_a_parabola_and_of_a_peak() {
        let x = brent(|x| -(x - 0.3) * (x - 0.3), 0.0, 1.0, true, 1e-10);
        assert!((x - 0.3).abs() < 1e-8, "{x}");
        let x = brent(|x| (x - 2.0f64).cosh(), 1.0, 4.0, false, 1e-10);
        assert!((x - 2.0).abs() < 1e-8, "{x}");
    }
}
