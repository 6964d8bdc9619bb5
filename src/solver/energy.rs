//! The energy method for a nonlinear one-coordinate system (5.2.4):
//! T = ½ a(q) q̇², V = V(q). Equilibria are the roots of V′(q) = 0;
//! about each, q = q₀ + x linearises to a(q₀) ẍ + V″(q₀) x = 0, so
//! ωn = √(V″/a) when V″ > 0 (stable) and x grows like e^{αt} with
//! α = √(−V″/a) when V″ < 0.
//!
//! Expressions are parsed by `exmex`; V′ and V″ are its symbolic partial
//! derivatives, evaluated exactly up to rounding.

use exmex::prelude::*;

use super::deadline::CHECK_EVERY;
use super::poly::bisect;
use super::{Deadline, SolverError, SolverResult};

/// Longest expression accepted, in bytes.
pub const MAX_EXPRESSION_LEN: usize = 2000;
/// Deepest parenthesis nesting accepted.
pub const MAX_NESTING: usize = 64;

/// An expression of the coordinate and named parameters.
#[derive(Debug, Clone)]
pub struct Expression {
    expr: FlatEx<f64>,
    /// Values in exmex's (sorted) variable order; the coordinate's slot is
    /// overwritten at each evaluation.
    values: Vec<f64>,
    coordinate_slot: Option<usize>,
}

/// Why an expression was refused: `which` is "inertia" or "potential".
fn bad(which: &'static str, message: String) -> SolverError {
    SolverError::InvalidInput {
        parameter: which,
        message,
    }
}

/// Runs an exmex call, turning a panic inside it into an error.
fn guarded<T>(which: &'static str, f: impl FnOnce() -> exmex::ExResult<T>) -> SolverResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(bad(which, format!("cannot be used: {e}"))),
        Err(_) => Err(bad(which, "cannot be parsed".into())),
    }
}

impl Expression {
    /// Parses `text`; every symbol must be `coordinate` or a key of
    /// `parameters` (an unknown symbol is an error naming it).
    pub fn parse(
        which: &'static str,
        text: &str,
        coordinate: &str,
        parameters: &[(String, f64)],
    ) -> SolverResult<Self> {
        if text.len() > MAX_EXPRESSION_LEN {
            return Err(bad(
                which,
                format!("is longer than {MAX_EXPRESSION_LEN} bytes"),
            ));
        }
        let mut depth = 0usize;
        for c in text.chars() {
            match c {
                '(' | '{' => depth += 1,
                ')' | '}' => depth = depth.saturating_sub(1),
                _ => {}
            }
            if depth > MAX_NESTING {
                return Err(bad(
                    which,
                    format!("nests parentheses deeper than {MAX_NESTING}"),
                ));
            }
        }
        if text.trim().is_empty() {
            return Err(bad(which, "is empty".into()));
        }
        let expr = guarded(which, || FlatEx::<f64>::parse(text))?;
        Self::bind(which, expr, coordinate, parameters)
    }

    fn bind(
        which: &'static str,
        expr: FlatEx<f64>,
        coordinate: &str,
        parameters: &[(String, f64)],
    ) -> SolverResult<Self> {
        let mut values = Vec::with_capacity(expr.var_names().len());
        let mut coordinate_slot = None;
        for (i, name) in expr.var_names().iter().enumerate() {
            if name == coordinate {
                coordinate_slot = Some(i);
                values.push(0.0);
            } else if let Some((_, v)) = parameters.iter().find(|(p, _)| p == name) {
                values.push(*v);
            } else {
                let known: Vec<&str> = parameters.iter().map(|(p, _)| p.as_str()).collect();
                return Err(bad(
                    which,
                    format!(
                        "unknown symbol `{name}`: neither the coordinate `{coordinate}` nor a parameter ({})",
                        if known.is_empty() {
                            "none given".into()
                        } else {
                            known.join(", ")
                        }
                    ),
                ));
            }
        }
        Ok(Self {
            expr,
            values,
            coordinate_slot,
        })
    }

    /// d/dq of the expression, symbolically.
    pub fn derivative(&self, which: &'static str) -> SolverResult<Self> {
        match self.coordinate_slot {
            Some(slot) => {
                let d = guarded(which, || self.expr.clone().partial(slot))?;
                Self {
                    expr: d,
                    values: Vec::new(),
                    coordinate_slot: None,
                }
                .rebind(which, self)
            }
            None => {
                let zero = guarded(which, || FlatEx::<f64>::parse("0"))?;
                Ok(Self {
                    expr: zero,
                    values: Vec::new(),
                    coordinate_slot: None,
                })
            }
        }
    }

    /// After differentiation the variable list may shrink (a symbol can
    /// vanish): rebuild the slots by name from the parent's bindings.
    fn rebind(mut self, which: &'static str, parent: &Self) -> SolverResult<Self> {
        let names: Vec<String> = self.expr.var_names().to_vec();
        let parent_names = parent.expr.var_names();
        let mut values = Vec::with_capacity(names.len());
        let mut slot = None;
        for (i, name) in names.iter().enumerate() {
            let j = parent_names
                .iter()
                .position(|p| p == name)
                .ok_or_else(|| bad(which, format!("derivative introduced `{name}`")))?;
            if Some(j) == parent.coordinate_slot {
                slot = Some(i);
            }
            values.push(parent.values[j]);
        }
        self.values = values;
        self.coordinate_slot = slot;
        Ok(self)
    }

    /// The value at q (NaN where the expression is undefined).
    pub fn eval(&self, q: f64) -> f64 {
        let mut v = self.values.clone();
        if let Some(s) = self.coordinate_slot {
            v[s] = q;
        }
        self.expr.eval(&v).unwrap_or(f64::NAN)
    }
}

/// What kind of stationary point of V an equilibrium is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stationary {
    /// V″ > 0, or V′ rises through zero with V″ = 0: stable.
    Minimum,
    /// V″ < 0, or V′ falls through zero with V″ = 0: unstable.
    Maximum,
    /// V′ touches zero without changing sign: unstable (an inflection of V).
    Inflection,
}

/// One equilibrium q₀ and its linearisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    pub position: f64,
    pub kind: Stationary,
    /// a(q₀).
    pub inertia: f64,
    /// V″(q₀).
    pub stiffness: f64,
}

impl Equilibrium {
    /// Stable: a minimum of V.
    pub fn stable(&self) -> bool {
        self.kind == Stationary::Minimum
    }

    /// ωn = √(V″/a) for a stable equilibrium with V″ > 0.
    pub fn natural_frequency(&self) -> Option<f64> {
        (self.stable() && self.stiffness > 0.0).then(|| (self.stiffness / self.inertia).sqrt())
    }

    /// α = √(−V″/a) for an unstable equilibrium with V″ < 0 (x ∝ e^{αt}).
    pub fn growth_rate(&self) -> Option<f64> {
        (self.stiffness < 0.0).then(|| (-self.stiffness / self.inertia).sqrt())
    }
}

/// Every root of V′ in [lo, hi]: V′ is sampled at `points` + 1 grid points;
/// each sign change is bisected to full precision, and each local minimum
/// of |V′| without a sign change is refined (the root of V″ between its
/// neighbours) and kept when V′ vanishes there to 1e-9 of max|V′| on the
/// grid (a touching root). V″ within 1e-9 of max|V″| on the grid counts as
/// zero; the equilibrium is then classified by the sign change of V′.
pub fn equilibria(
    inertia: &Expression,
    potential: &Expression,
    lo: f64,
    hi: f64,
    points: usize,
    deadline: &Deadline,
) -> SolverResult<Vec<Equilibrium>> {
    let dv = potential.derivative("potential")?;
    let ddv = dv.derivative("potential")?;
    let q: Vec<f64> = super::grid::linspace(lo, hi, points + 1);
    let sample = |e: &Expression| -> SolverResult<Vec<f64>> {
        let mut out = Vec::with_capacity(q.len());
        for (i, &x) in q.iter().enumerate() {
            if i % CHECK_EVERY == 0 {
                deadline.check()?;
            }
            out.push(e.eval(x));
        }
        Ok(out)
    };
    let f = sample(&dv)?;
    let scale = f
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return Err(bad(
            "potential",
            "V′ vanishes everywhere in the range (or nowhere defined): every position is an equilibrium".into(),
        ));
    }
    let tol = 1e-9 * scale;
    let curvature = sample(&ddv)?
        .into_iter()
        .map(f64::abs)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let mut roots: Vec<(f64, Option<bool>)> = Vec::new(); // (q₀, Some(rising) | None touching)
    for i in 0..q.len() {
        if f[i] == 0.0 {
            let before = if i > 0 { f[i - 1] } else { f64::NAN };
            let after = f.get(i + 1).copied().unwrap_or(f64::NAN);
            roots.push((q[i], sign_change(before, after)));
        }
        if i + 1 < q.len()
            && f[i] * f[i + 1] < 0.0
            && let Some(r) = bisect(|x| dv.eval(x), q[i], q[i + 1])
        {
            roots.push((r, Some(f[i + 1] > 0.0)));
        }
        let touching = i > 0
            && i + 1 < q.len()
            && f[i] != 0.0
            && f[i - 1].signum() == f[i].signum()
            && f[i + 1].signum() == f[i].signum()
            && f[i].abs() <= f[i - 1].abs()
            && f[i].abs() <= f[i + 1].abs();
        if touching {
            let r = bisect(|x| ddv.eval(x), q[i - 1], q[i + 1]).unwrap_or(q[i]);
            if dv.eval(r).abs() <= tol {
                roots.push((r, None));
            }
        }
    }
    roots.sort_by(|a, b| a.0.total_cmp(&b.0));
    let gap = 1e-9 * (hi - lo);
    roots.dedup_by(|b, a| (b.0 - a.0).abs() <= gap);
    roots
        .into_iter()
        .map(|(q0, rising)| classify(inertia, &ddv, q0, rising, 1e-9 * curvature))
        .collect()
}

fn sign_change(before: f64, after: f64) -> Option<bool> {
    (before.is_finite() && after.is_finite() && before.signum() != after.signum())
        .then_some(after > 0.0)
}

fn classify(
    inertia: &Expression,
    ddv: &Expression,
    q0: f64,
    rising: Option<bool>,
    flat: f64,
) -> SolverResult<Equilibrium> {
    let a = inertia.eval(q0);
    let k = ddv.eval(q0);
    // V″ below 1e-9 of its largest size on the grid is a zero of V″
    let k = if k.abs() <= flat { 0.0 } else { k };
    if !(a.is_finite() && a > 0.0) {
        return Err(bad(
            "inertia",
            format!("a(q) must be positive at the equilibrium q = {q0}, got {a}"),
        ));
    }
    if !k.is_finite() {
        return Err(bad("potential", format!("V″ is not finite at q = {q0}")));
    }
    let kind = if k > 0.0 {
        Stationary::Minimum
    } else if k < 0.0 {
        Stationary::Maximum
    } else {
        match rising {
            Some(true) => Stationary::Minimum,
            Some(false) => Stationary::Maximum,
            None => Stationary::Inflection,
        }
    };
    Ok(Equilibrium {
        position: q0,
        kind,
        inertia: a,
        stiffness: k,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(p: &[(&str, f64)]) -> Vec<(String, f64)> {
        p.iter().map(|(k, v)| (k.to_string(), *v)).collect()
    }

    fn solve(a: &str, v: &str, q: &str, p: &[(&str, f64)], lo: f64, hi: f64) -> Vec<Equilibrium> {
        let p = params(p);
        let a = Expression::parse("inertia", a, q, &p).unwrap();
        let v = Expression::parse("potential", v, q, &p).unwrap();
        equilibria(&a, &v, lo, hi, 20_000, &Deadline::none()).unwrap()
    }

    #[test]
    fn pendulum_hangs_stably_and_stands_unstably() {
        let (m, g, l) = (1.0, 9.81, 2.0);
        let e = solve(
            "m*L^2",
            "-m*g*L*cos(theta)",
            "theta",
            &[("m", m), ("g", g), ("L", l)],
            -1.0,
            4.0,
        );
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(e[0].position.abs() < 1e-15 && e[0].stable());
        assert!((e[0].natural_frequency().unwrap() - (g / l).sqrt()).abs() < 1e-12);
        assert!((e[1].position - std::f64::consts::PI).abs() < 1e-14 && !e[1].stable());
        assert!((e[1].growth_rate().unwrap() - (g / l).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn touching_and_flat_roots() {
        // V = (q − 1)³: V′ = 3(q − 1)² touches zero at 1 → inflection
        let e = solve("1", "(q-1)^3", "q", &[], -2.0, 3.3);
        assert_eq!(e.len(), 1, "{e:?}");
        assert!((e[0].position - 1.0).abs() < 1e-6 && e[0].kind == Stationary::Inflection);
        // V = q⁴: V″(0) = 0 but V′ rises through 0 → a stable minimum, no ωn
        let e = solve("1", "q^4", "q", &[], -1.3, 1.0);
        assert_eq!(e.len(), 1, "{e:?}");
        assert!(e[0].stable() && e[0].natural_frequency().is_none());
    }

    #[test]
    fn unknown_symbols_and_bad_syntax_are_named() {
        let p = params(&[("m", 1.0)]);
        let err = Expression::parse("potential", "m*g*cos(theta)", "theta", &p).unwrap_err();
        assert!(err.to_string().contains("`g`"), "{err}");
        assert!(Expression::parse("potential", "m*(theta", "theta", &p).is_err());
        assert!(Expression::parse("potential", "", "theta", &p).is_err());
        let deep = "(".repeat(100) + "theta" + &")".repeat(100);
        assert!(Expression::parse("potential", &deep, "theta", &p).is_err());
    }
}
