//! Second-order jets: a value with its first and second derivatives along
//! one coordinate, (f, f′, f″), carried through every operation of an
//! expression (forward-mode automatic differentiation).
//!
//! Rules (truncated Taylor arithmetic):
//! - (u ± w)″ = u″ ± w″;
//! - (u w)′ = u′w + u w′, (u w)″ = u″w + 2u′w′ + u w″;
//! - c = u / w: c′ = (u′ − c w′)/w, c″ = (u″ − 2c′w′ − c w″)/w;
//! - f(u): f(u)′ = f′(u) u′, f(u)″ = f″(u) u′² + f′(u) u″.
//!
//! One evaluation of an expression of n operations costs O(n) and gives V,
//! V′ and V″ exactly up to rounding: unlike symbolic differentiation, the
//! cost cannot grow with the shape of the expression.

/// (f, f′, f″) at one point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Jet {
    pub value: f64,
    pub d1: f64,
    pub d2: f64,
}

impl Jet {
    /// A quantity that does not depend on the coordinate.
    pub fn constant(value: f64) -> Self {
        Self {
            value,
            d1: 0.0,
            d2: 0.0,
        }
    }

    /// The coordinate itself at q: (q, 1, 0).
    pub fn variable(q: f64) -> Self {
        Self {
            value: q,
            d1: 1.0,
            d2: 0.0,
        }
    }

    /// Undefined: NaN in every part.
    pub fn nan() -> Self {
        Self {
            value: f64::NAN,
            d1: f64::NAN,
            d2: f64::NAN,
        }
    }

    fn is_constant(&self) -> bool {
        self.d1 == 0.0 && self.d2 == 0.0
    }

    /// f(u) from f(u₀), f′(u₀), f″(u₀): the chain rule to second order.
    fn chain(self, f: f64, df: f64, ddf: f64) -> Self {
        Self {
            value: f,
            d1: df * self.d1,
            d2: ddf * self.d1 * self.d1 + df * self.d2,
        }
    }

    /// u^w: for a constant exponent p, (u^p)′ = p u^{p−1} u′; otherwise
    /// e^{w ln u} (defined for u > 0).
    pub fn pow(self, w: Self) -> Self {
        if w.is_constant() {
            let (u, p) = (self.value, w.value);
            if self.is_constant() {
                return Self::constant(u.powf(p));
            }
            // c·u^e, 0 when c = 0 (so (q¹)″ = 0 at q = 0, not 0·∞)
            let term = |c: f64, e: f64| if c == 0.0 { 0.0 } else { c * u.powf(e) };
            self.chain(u.powf(p), term(p, p - 1.0), term(p * (p - 1.0), p - 2.0))
        } else {
            (w * self.ln()).exp()
        }
    }

    pub fn exp(self) -> Self {
        let e = self.value.exp();
        self.chain(e, e, e)
    }

    pub fn ln(self) -> Self {
        let u = self.value;
        self.chain(u.ln(), 1.0 / u, -1.0 / (u * u))
    }

    /// atan2(y, x) = arg(x + iy): with r = x² + y² and n = x y′ − y x′,
    /// θ′ = n/r and θ″ = (n′ r − n r′)/r², n′ = x y″ − y x″, r′ = 2(x x′ + y y′).
    pub fn atan2(y: Self, x: Self) -> Self {
        let r = x.value * x.value + y.value * y.value;
        let n = x.value * y.d1 - y.value * x.d1;
        let dn = x.value * y.d2 - y.value * x.d2;
        let dr = 2.0 * (x.value * x.d1 + y.value * y.d1);
        Self {
            value: y.value.atan2(x.value),
            d1: n / r,
            d2: (dn * r - n * dr) / (r * r),
        }
    }

    /// c·(u, u′, u″).
    fn scale(self, c: f64) -> Self {
        Self {
            value: c * self.value,
            d1: c * self.d1,
            d2: c * self.d2,
        }
    }

    /// A step function of u (floor, round, …): f′ = f″ = 0 where defined.
    fn step(self, f: fn(f64) -> f64) -> Self {
        Self::constant(f(self.value))
    }
}

impl std::ops::Add for Jet {
    type Output = Self;

    fn add(self, w: Self) -> Self {
        Self {
            value: self.value + w.value,
            d1: self.d1 + w.d1,
            d2: self.d2 + w.d2,
        }
    }
}

impl std::ops::Sub for Jet {
    type Output = Self;

    fn sub(self, w: Self) -> Self {
        Self {
            value: self.value - w.value,
            d1: self.d1 - w.d1,
            d2: self.d2 - w.d2,
        }
    }
}

impl std::ops::Neg for Jet {
    type Output = Self;

    fn neg(self) -> Self {
        Self {
            value: -self.value,
            d1: -self.d1,
            d2: -self.d2,
        }
    }
}

impl std::ops::Mul for Jet {
    type Output = Self;

    /// (u w)′ = u′w + u w′, (u w)″ = u″w + 2u′w′ + u w″.
    fn mul(self, w: Self) -> Self {
        Self {
            value: self.value * w.value,
            d1: self.d1 * w.value + self.value * w.d1,
            d2: self.d2 * w.value + 2.0 * self.d1 * w.d1 + self.value * w.d2,
        }
    }
}

impl std::ops::Div for Jet {
    type Output = Self;

    /// c = u / w: c′ = (u′ − c w′)/w, c″ = (u″ − 2c′w′ − c w″)/w.
    fn div(self, w: Self) -> Self {
        let value = self.value / w.value;
        let d1 = (self.d1 - value * w.d1) / w.value;
        let d2 = (self.d2 - 2.0 * d1 * w.d1 - value * w.d2) / w.value;
        Self { value, d1, d2 }
    }
}

/// A function of one argument, by its name in expressions.
pub type Unary = fn(Jet) -> Jet;
/// A function of two arguments, by its name in expressions.
pub type Binary = fn(Jet, Jet) -> Jet;

/// The functions of one argument: name and jet rule.
pub const FUNCTIONS: &[(&str, Unary)] = &[
    ("abs", |u| {
        let s = if u.value < 0.0 { -1.0 } else { 1.0 };
        u.chain(u.value.abs(), s, 0.0)
    }),
    ("signum", |u| u.step(f64::signum)),
    ("sin", |u| {
        let (s, c) = u.value.sin_cos();
        u.chain(s, c, -s)
    }),
    ("cos", |u| {
        let (s, c) = u.value.sin_cos();
        u.chain(c, -s, -c)
    }),
    ("tan", |u| {
        let t = u.value.tan();
        let sec2 = 1.0 + t * t;
        u.chain(t, sec2, 2.0 * t * sec2)
    }),
    ("asin", |u| {
        let x = u.value;
        let r = 1.0 / (1.0 - x * x).sqrt();
        u.chain(x.asin(), r, x * r * r * r)
    }),
    ("acos", |u| {
        let x = u.value;
        let r = 1.0 / (1.0 - x * x).sqrt();
        u.chain(x.acos(), -r, -x * r * r * r)
    }),
    ("atan", |u| {
        let x = u.value;
        let r = 1.0 / (1.0 + x * x);
        u.chain(x.atan(), r, -2.0 * x * r * r)
    }),
    ("sinh", |u| {
        let x = u.value;
        u.chain(x.sinh(), x.cosh(), x.sinh())
    }),
    ("cosh", |u| {
        let x = u.value;
        u.chain(x.cosh(), x.sinh(), x.cosh())
    }),
    ("tanh", |u| {
        let t = u.value.tanh();
        let s = 1.0 - t * t;
        u.chain(t, s, -2.0 * t * s)
    }),
    ("asinh", |u| {
        let x = u.value;
        let r = 1.0 / (x * x + 1.0).sqrt();
        u.chain(x.asinh(), r, -x * r * r * r)
    }),
    ("acosh", |u| {
        let x = u.value;
        let r = 1.0 / (x * x - 1.0).sqrt();
        u.chain(x.acosh(), r, -x * r * r * r)
    }),
    ("atanh", |u| {
        let x = u.value;
        let r = 1.0 / (1.0 - x * x);
        u.chain(x.atanh(), r, 2.0 * x * r * r)
    }),
    ("floor", |u| u.step(f64::floor)),
    ("round", |u| u.step(f64::round)),
    ("ceil", |u| u.step(f64::ceil)),
    ("trunc", |u| u.step(f64::trunc)),
    ("fract", |u| u.chain(u.value.fract(), 1.0, 0.0)),
    ("exp", Jet::exp),
    ("sqrt", |u| {
        let s = u.value.sqrt();
        u.chain(s, 0.5 / s, -0.25 / (s * s * s))
    }),
    ("cbrt", |u| {
        let c = u.value.cbrt();
        u.chain(c, 1.0 / (3.0 * c * c), -2.0 / (9.0 * c.powi(5)))
    }),
    ("ln", Jet::ln),
    ("log", Jet::ln),
    ("log2", |u| Jet {
        value: u.value.log2(),
        ..u.ln().scale(1.0 / std::f64::consts::LN_2)
    }),
    ("log10", |u| Jet {
        value: u.value.log10(),
        ..u.ln().scale(1.0 / std::f64::consts::LN_10)
    }),
];

/// The functions of two arguments, written `name(a, b)`.
pub const FUNCTIONS_OF_TWO: &[(&str, Binary)] = &[
    ("atan2", Jet::atan2),
    ("min", |u, w| if w.value < u.value { w } else { u }),
    ("max", |u, w| if w.value > u.value { w } else { u }),
];

/// The named constants.
pub const CONSTANTS: &[(&str, f64)] = &[
    ("PI", std::f64::consts::PI),
    ("TAU", std::f64::consts::TAU),
    ("E", std::f64::consts::E),
];

/// Whether `name` is a function or constant (so not free for a parameter).
pub fn is_reserved(name: &str) -> bool {
    FUNCTIONS.iter().any(|(n, _)| *n == name)
        || FUNCTIONS_OF_TWO.iter().any(|(n, _)| *n == name)
        || CONSTANTS.iter().any(|(n, _)| *n == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f′ and f″ by central differences of f at x with step h.
    fn differences(f: impl Fn(f64) -> f64, x: f64, h: f64) -> (f64, f64) {
        let (a, b, c) = (f(x - h), f(x), f(x + h));
        ((c - a) / (2.0 * h), (c - 2.0 * b + a) / (h * h))
    }

    #[test]
    fn every_unary_operator_matches_its_central_differences() {
        // u = 0.2 q + 0.1 (so the chain rule is tested too) at a point inside
        // every function's domain (acosh needs u > 1)
        for (name, f) in FUNCTIONS {
            let at = |q: f64| f(Jet::variable(q) * Jet::constant(0.2) + Jet::constant(0.1));
            let q = if *name == "acosh" { 6.0 } else { 0.7 };
            let jet = at(q);
            let exact = |x: f64| at(x).value;
            let (d1, d2) = differences(exact, q, 1e-4);
            assert!((jet.d1 - d1).abs() < 1e-7, "{name}: {} vs {d1}", jet.d1);
            assert!((jet.d2 - d2).abs() < 1e-5, "{name}: {} vs {d2}", jet.d2);
        }
    }

    #[test]
    fn products_quotients_and_powers_follow_the_closed_forms() {
        let q = 0.8;
        let x = Jet::variable(q);
        // q³ / (1 + q²)
        let f = x.pow(Jet::constant(3.0)) / (Jet::constant(1.0) + x * x);
        let exact = |q: f64| q.powi(3) / (1.0 + q * q);
        let (d1, d2) = differences(exact, q, 1e-4);
        assert!((f.value - exact(q)).abs() < 1e-15);
        assert!(
            (f.d1 - d1).abs() < 1e-7 && (f.d2 - d2).abs() < 1e-5,
            "{f:?}"
        );
        // q^q = e^{q ln q}: (q^q)′ = q^q (ln q + 1), (q^q)″ = q^q ((ln q + 1)² + 1/q)
        let f = x.pow(x);
        let l = q.ln() + 1.0;
        let v = q.powf(q);
        assert!((f.d1 - v * l).abs() < 1e-14 && (f.d2 - v * (l * l + 1.0 / q)).abs() < 1e-14);
        // atan2(q, 1 − q) against differences
        let f = Jet::atan2(x, Jet::constant(1.0) - x);
        let (d1, d2) = differences(|q| q.atan2(1.0 - q), q, 1e-4);
        assert!(
            (f.d1 - d1).abs() < 1e-7 && (f.d2 - d2).abs() < 1e-5,
            "{f:?}"
        );
    }
}
