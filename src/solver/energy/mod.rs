//! The energy method for a nonlinear one-coordinate system (5.2.4):
//! T = ½ a(q) q̇², V = V(q). Equilibria are the roots of V′(q) = 0;
//! about each, q = q₀ + x linearises to a(q₀) ẍ + V″(q₀) x = 0, so
//! ωn = √(V″/a) when V″ > 0 (stable) and x grows like e^{αt} with
//! α = √(−V″/a) when V″ < 0.
//!
//! Expressions are evaluated over second-order jets ([`Jet`]): one
//! evaluation gives V, V′ and V″ exactly up to rounding, at a cost linear in
//! the expression's length (symbolic derivatives grow with its shape).

mod expression;
mod jet;

pub use expression::{Expression, MAX_EXPRESSION_LEN, MAX_NESTING};
pub use jet::{Jet, is_reserved};

use super::deadline::CHECK_EVERY;
use super::optimize::bisect;
use super::{Condition, Deadline, SolverError, SolverResult};
use expression::bad;

/// Most operations of one request: evaluations of V × the steps of each
/// ([`Expression::cost`]). A grid scan over it is refused before it starts,
/// and a refinement of the roots found before it starts. Its time is
/// measured by `benches/sdof.rs` (`linearize_at_the_budget`).
pub const MAX_OPERATIONS: usize = 200_000_000;
/// Most equilibria (roots of V′) refined and answered in one range.
pub const MAX_EQUILIBRIA: usize = 10_000;
/// Evaluations a root's bisection from its grid interval takes, about: one
/// per bit of the mantissa and a few more.
const EVALUATIONS_PER_ROOT: usize = 64;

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
    check_scan_cost(potential, points)?;
    let q: Vec<f64> = super::grid::linspace(lo, hi, points + 1);
    let mut jets = Vec::with_capacity(q.len());
    for (i, &x) in q.iter().enumerate() {
        if i % CHECK_EVERY == 0 {
            deadline.check()?;
        }
        jets.push(potential.at(x));
    }
    let f: Vec<f64> = jets.iter().map(|j| j.d1).collect();
    let largest = |v: &mut dyn Iterator<Item = f64>| {
        v.filter(|v| v.is_finite())
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let scale = largest(&mut f.iter().copied());
    if scale == 0.0 {
        return Err(bad(
            "potential",
            "V′ vanishes everywhere in the range (or nowhere defined): every position is an equilibrium".into(),
        ));
    }
    let tol = 1e-9 * scale;
    let curvature = largest(&mut jets.iter().map(|j| j.d2));
    let candidates = candidates(&f);
    check_refinement_cost(potential, points, candidates.len())?;
    let dv = |x| potential.at(x).d1;
    let mut roots: Vec<(f64, Option<bool>)> = Vec::new(); // (q₀, Some(rising) | None touching)
    for candidate in candidates {
        deadline.check()?;
        match candidate {
            Candidate::Zero(i) => {
                let before = if i > 0 { f[i - 1] } else { f64::NAN };
                let after = f.get(i + 1).copied().unwrap_or(f64::NAN);
                roots.push((q[i], sign_change(before, after)));
            }
            Candidate::SignChange(i) => {
                if let Some(r) = bisect(dv, q[i], q[i + 1]) {
                    roots.push((r, Some(f[i + 1] > 0.0)));
                }
            }
            Candidate::Touching(i) => {
                let r = bisect(|x| potential.at(x).d2, q[i - 1], q[i + 1]).unwrap_or(q[i]);
                if dv(r).abs() <= tol {
                    roots.push((r, None));
                }
            }
        }
    }
    roots.sort_by(|a, b| a.0.total_cmp(&b.0));
    let gap = 1e-9 * (hi - lo);
    roots.dedup_by(|b, a| (b.0 - a.0).abs() <= gap);
    roots
        .into_iter()
        .map(|(q0, rising)| classify(inertia, potential, q0, rising, 1e-9 * curvature))
        .collect()
}

/// Refuses a scan of more than [`MAX_OPERATIONS`]: (points + 1) × the
/// potential's [`Expression::cost`].
fn check_scan_cost(potential: &Expression, points: usize) -> SolverResult<()> {
    let work = (points + 1).saturating_mul(potential.cost());
    if work > MAX_OPERATIONS {
        return Err(SolverError::invalid(
            "grid_points",
            Condition::Cost,
            format!(
                "({points} grid intervals + 1) × {} steps of the potential = {work} operations, more than {MAX_OPERATIONS}: use fewer grid points or a shorter potential",
                potential.cost()
            ),
        ));
    }
    Ok(())
}

/// Refuses to refine more than [`MAX_EQUILIBRIA`] candidates, or candidates
/// whose bisections would take the request past [`MAX_OPERATIONS`].
fn check_refinement_cost(
    potential: &Expression,
    points: usize,
    candidates: usize,
) -> SolverResult<()> {
    let evaluations = (points + 1).saturating_add(candidates.saturating_mul(EVALUATIONS_PER_ROOT));
    if candidates > MAX_EQUILIBRIA || evaluations.saturating_mul(potential.cost()) > MAX_OPERATIONS
    {
        return Err(SolverError::invalid(
            "range",
            Condition::Cost,
            format!(
                "V′ has {candidates} roots or near-roots on the grid: more than this request may refine (at most {MAX_EQUILIBRIA}, and {MAX_OPERATIONS} operations in all); narrow the range"
            ),
        ));
    }
    Ok(())
}

/// Where on the grid V′ may vanish, by the index of a grid point.
#[derive(Debug, Clone, Copy)]
enum Candidate {
    /// V′(qᵢ) = 0 exactly.
    Zero(usize),
    /// V′ changes sign between qᵢ and qᵢ₊₁.
    SignChange(usize),
    /// |V′| has a local minimum at qᵢ without a sign change: V′ may touch 0.
    Touching(usize),
}

/// Every [`Candidate`] of the sampled V′, in grid order.
fn candidates(f: &[f64]) -> Vec<Candidate> {
    let mut out = Vec::new();
    for i in 0..f.len() {
        if f[i] == 0.0 {
            out.push(Candidate::Zero(i));
        }
        if i + 1 < f.len() && f[i] * f[i + 1] < 0.0 {
            out.push(Candidate::SignChange(i));
        }
        // a local minimum of |V′|, strict on one side at least (not a plateau)
        let touching = i > 0
            && i + 1 < f.len()
            && f[i] != 0.0
            && f[i - 1].signum() == f[i].signum()
            && f[i + 1].signum() == f[i].signum()
            && f[i].abs() <= f[i - 1].abs()
            && f[i].abs() <= f[i + 1].abs()
            && f[i].abs() < f[i - 1].abs().max(f[i + 1].abs());
        if touching {
            out.push(Candidate::Touching(i));
        }
    }
    out
}

fn sign_change(before: f64, after: f64) -> Option<bool> {
    (before.is_finite() && after.is_finite() && before.signum() != after.signum())
        .then_some(after > 0.0)
}

fn classify(
    inertia: &Expression,
    potential: &Expression,
    q0: f64,
    rising: Option<bool>,
    flat: f64,
) -> SolverResult<Equilibrium> {
    let a = inertia.eval(q0);
    let k = potential.at(q0).d2;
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
    fn long_products_cost_what_their_length_costs() {
        // Π exp(q/150) over 150 factors − q = e^q − q: V′ = e^q − 1 vanishes
        // at 0, V″(0) = 1, so ωn = 1. Symbolic second derivatives of this
        // product took longer than any deadline.
        let product = vec!["exp(q/150)"; 150].join("*") + "-q";
        let e = solve("1", &product, "q", &[], -1.0, 2.0);
        assert_eq!(e.len(), 1, "{e:?}");
        assert!(e[0].position.abs() < 1e-12, "{e:?}");
        assert!(
            (e[0].natural_frequency().unwrap() - 1.0).abs() < 1e-12,
            "{e:?}"
        );
    }

    #[test]
    fn scans_and_refinements_over_the_budget_are_refused_before_they_start() {
        let p = params(&[]);
        let one = Expression::parse("inertia", "1", "q", &p).unwrap();
        let long = vec!["exp(q/150)"; 150].join("*");
        let v = Expression::parse("potential", &long, "q", &p).unwrap();
        let points = MAX_OPERATIONS / v.cost() + 1;
        let err = equilibria(&one, &v, -1.0, 1.0, points, &Deadline::none()).unwrap_err();
        assert!(
            matches!(
                &err,
                SolverError::InvalidInput {
                    parameter: "grid_points",
                    ..
                }
            ),
            "{err}"
        );
        // V′ = cos(1000 q) has 63 662 roots in [−100, 100]
        let v = Expression::parse("potential", "sin(1000*q)/1000", "q", &p).unwrap();
        let err = equilibria(&one, &v, -100.0, 100.0, 1_000_000, &Deadline::none()).unwrap_err();
        assert!(
            matches!(
                &err,
                SolverError::InvalidInput {
                    parameter: "range",
                    ..
                }
            ),
            "{err}"
        );
        // and on [−1, 1], with 636 roots q = (k + ½)π/1000, it is answered
        let e = equilibria(&one, &v, -1.0, 1.0, 1_000_000, &Deadline::none()).unwrap();
        let exact: Vec<f64> = (-400..400)
            .map(|k| (f64::from(k) + 0.5) * std::f64::consts::PI / 1000.0)
            .filter(|q| q.abs() <= 1.0)
            .collect();
        assert_eq!(e.len(), exact.len());
        for (e, q) in e.iter().zip(&exact) {
            assert!((e.position - q).abs() < 1e-12, "{e:?} vs {q}");
            // V″ = −1000 sin(1000 q): a minimum where sin(1000 q) = −1
            assert_eq!(e.stable(), (1000.0 * q).sin() < 0.0, "{e:?}");
        }
    }

    #[test]
    fn a_constant_slope_has_no_equilibrium_and_no_candidate() {
        // V′ = 2 everywhere: a plateau of |V′| is no touching root
        let e = solve("1", "2*q", "q", &[], -1.0, 1.0);
        assert!(e.is_empty(), "{e:?}");
        assert!(candidates(&[2.0; 100]).is_empty());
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
