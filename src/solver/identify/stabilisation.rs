//! The stabilisation diagram shared by the parametric identifications
//! (LSCF on FRFs, covariance SSI on records): poles of increasing model
//! order, each flagged against the order before, and the modes as groups
//! of poles that recur.

use crate::solver::linalg::C64;
use crate::solver::{Condition, SolverError, SolverResult};

/// Relative frequency change allowed for a pole to count as stable.
pub const FREQUENCY_TOLERANCE: f64 = 0.01;
/// Relative damping change allowed for a pole to count as stable.
pub const DAMPING_TOLERANCE: f64 = 0.05;
/// Relative distance within which a chosen frequency picks a mode.
pub const PICK_TOLERANCE: f64 = 0.1;

/// Which modes to report.
#[derive(Debug, Clone, PartialEq)]
pub enum Choice {
    /// Every group of stable poles seen at 3 orders or more and at least
    /// half as often as the most frequent one ([`Diagram::modes`]).
    Auto,
    /// The k groups seen at the most orders.
    Count(usize),
    /// For each of these frequencies [rad/s], the group within 10 % of it
    /// seen at the most orders (a manual choice from the diagram).
    Near(Vec<f64>),
}

impl Choice {
    /// How many modes it asks for, when it says.
    pub fn count(&self) -> Option<usize> {
        match self {
            Choice::Auto => None,
            Choice::Count(k) => Some(*k),
            Choice::Near(picks) => Some(picks.len()),
        }
    }
}

/// The default largest order of a diagram: 40, or for k modes asked for
/// 4k and at least 2k + 20 (room for the noise poles beside them).
pub fn default_order(choice: &Choice) -> usize {
    choice.count().map_or(40, |k| (4 * k).max(2 * k + 20))
}

/// One pole of the stabilisation diagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiagramPole {
    pub order: usize,
    pub omega_n: f64,
    pub zeta: f64,
    /// The order before has a pole within 1 % in frequency.
    pub frequency_stable: bool,
    /// … and within 5 % in damping too (the poles modes are made of).
    pub stable: bool,
}

/// A mode: a group of stable poles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Group {
    /// Medians of the members' ωn [rad/s] and ζ.
    pub omega_n: f64,
    pub zeta: f64,
    /// Distinct orders the members were found at.
    pub orders: usize,
    /// Index in [`Diagram::poles`] of the member at the highest order
    /// (nearest the median ωn there).
    pub last: usize,
}

/// The diagram, built order by order (ascending).
#[derive(Debug, Clone, Default)]
pub struct Diagram {
    /// Every pole added, by order then frequency.
    pub poles: Vec<DiagramPole>,
    previous: Vec<(f64, f64)>,
}

/// The pole λ = −ζωn + iωn√(1 − ζ²) of ωn and ζ.
pub fn pole_of(wn: f64, zeta: f64) -> C64 {
    C64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
}

/// ωn = |λ| and ζ = −Re λ/|λ| of a pole.
pub fn modal(l: C64) -> (f64, f64) {
    let w = l.norm();
    (w, -l.re / w)
}

fn invalid(parameter: &'static str, message: impl Into<String>) -> SolverError {
    SolverError::invalid(parameter, Condition::Data, message)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

impl Diagram {
    /// Adds the poles (ωn, ζ) found at `order`, in the order given (their
    /// indices in [`Diagram::poles`] follow on): a pole is
    /// `frequency_stable` when the order added before has one within
    /// 1 % in ωn, `stable` when that one is also within 5 % in ζ.
    pub fn add(&mut self, order: usize, now: &[(f64, f64)]) {
        for &(wn, zeta) in now {
            let near = |&&(w0, _): &&(f64, f64)| (wn - w0).abs() <= FREQUENCY_TOLERANCE * w0;
            let frequency_stable = self.previous.iter().any(|p| near(&p));
            let stable = self
                .previous
                .iter()
                .filter(near)
                .any(|&(_, z0)| (zeta - z0).abs() <= DAMPING_TOLERANCE * z0);
            self.poles.push(DiagramPole {
                order,
                omega_n: wn,
                zeta,
                frequency_stable,
                stable,
            });
        }
        self.previous = now.to_vec();
    }

    /// The poles sorted by order, then frequency.
    pub fn sorted(&self) -> Vec<DiagramPole> {
        let mut poles = self.poles.clone();
        poles.sort_by(|a, b| a.order.cmp(&b.order).then(a.omega_n.total_cmp(&b.omega_n)));
        poles
    }

    /// Groups the stable poles whose frequencies lie within 1 % of the
    /// group's first member (ascending), scores each group by the number
    /// of distinct orders it appears at, drops groups outside `band`
    /// [rad/s], and keeps those `choice` asks for (by default every group
    /// seen at 3 orders or more and at least half as many as the best
    /// group: physical poles recur at nearly every order once resolved,
    /// noise poles at a few). Ascending ωn.
    pub fn modes(&self, band: (f64, f64), choice: &Choice) -> SolverResult<Vec<Group>> {
        let mut stable: Vec<usize> = (0..self.poles.len())
            .filter(|&k| self.poles[k].stable)
            .collect();
        stable.sort_by(|&a, &b| self.poles[a].omega_n.total_cmp(&self.poles[b].omega_n));
        let mut members: Vec<Vec<usize>> = Vec::new();
        for &k in &stable {
            let w = self.poles[k].omega_n;
            match members.last_mut() {
                Some(g)
                    if (w - self.poles[g[0]].omega_n).abs()
                        <= FREQUENCY_TOLERANCE * self.poles[g[0]].omega_n =>
                {
                    g.push(k)
                }
                _ => members.push(vec![k]),
            }
        }
        let mut scored: Vec<Group> = members.iter().map(|g| self.scored(g)).collect();
        scored.retain(|g| g.omega_n >= band.0 && g.omega_n <= band.1);
        let best = scored.iter().map(|g| g.orders).max().unwrap_or(0);
        let mut kept: Vec<Group> = match choice {
            Choice::Near(picks) => picked(&scored, picks)?,
            Choice::Count(k) => {
                scored.sort_by(|a, b| b.orders.cmp(&a.orders).then(a.zeta.total_cmp(&b.zeta)));
                scored.into_iter().take(*k).collect()
            }
            Choice::Auto => scored
                .into_iter()
                .filter(|g| g.orders >= 3 && 2 * g.orders >= best)
                .collect(),
        };
        kept.sort_by(|a, b| a.omega_n.total_cmp(&b.omega_n));
        Ok(kept)
    }

    /// A group of the poles at indices `g`: medians, orders, last member.
    fn scored(&self, g: &[usize]) -> Group {
        let at = |k: usize| self.poles[k];
        let mut orders: Vec<usize> = g.iter().map(|&k| at(k).order).collect();
        orders.sort_unstable();
        orders.dedup();
        let omega_n = median(g.iter().map(|&k| at(k).omega_n).collect());
        let top = orders[orders.len() - 1];
        let last = g
            .iter()
            .copied()
            .filter(|&k| at(k).order == top)
            .min_by(|&a, &b| {
                (at(a).omega_n - omega_n)
                    .abs()
                    .total_cmp(&(at(b).omega_n - omega_n).abs())
            })
            .unwrap_or(g[0]);
        Group {
            omega_n,
            zeta: median(g.iter().map(|&k| at(k).zeta).collect()),
            orders: orders.len(),
            last,
        }
    }
}

/// For each pick [rad/s], the group within [`PICK_TOLERANCE`] of it seen
/// at the most orders (the nearer of a tie); a pick with none, or two
/// picks of one group, is refused.
fn picked(scored: &[Group], picks: &[f64]) -> SolverResult<Vec<Group>> {
    let mut chosen: Vec<(usize, Group)> = Vec::new();
    for (i, &w) in picks.iter().enumerate() {
        let off = |g: &Group| (g.omega_n - w).abs();
        let Some((k, g)) = scored
            .iter()
            .enumerate()
            .filter(|(_, g)| off(g) <= PICK_TOLERANCE * w)
            .max_by(|(_, a), (_, b)| a.orders.cmp(&b.orders).then(off(b).total_cmp(&off(a))))
        else {
            return Err(invalid(
                "poles",
                format!("pick {i}: no stable pole lies within 10 % of it"),
            ));
        };
        if let Some(j) = chosen.iter().position(|(c, _)| *c == k) {
            return Err(invalid(
                "poles",
                format!("picks {j} and {i} choose the same mode"),
            ));
        }
        chosen.push((k, *g));
    }
    Ok(chosen.into_iter().map(|(_, g)| g).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three orders of one pole drifting within the tolerances, a noise
    /// pole that moves, and a pole that changes its damping.
    fn diagram() -> Diagram {
        let mut d = Diagram::default();
        d.add(2, &[(10.0, 0.02), (30.0, 0.1)]);
        d.add(3, &[(10.05, 0.0205), (33.0, 0.1), (50.0, 0.01)]);
        d.add(4, &[(10.02, 0.0201), (36.0, 0.1), (50.1, 0.02)]);
        d.add(5, &[(10.03, 0.0199), (50.2, 0.0201)]);
        d
    }

    #[test]
    fn flags_follow_the_tolerances() {
        let d = diagram();
        let flags: Vec<(usize, bool, bool)> = d
            .poles
            .iter()
            .map(|p| (p.order, p.frequency_stable, p.stable))
            .collect();
        assert_eq!(
            flags,
            [
                (2, false, false),
                (2, false, false),
                (3, true, true),
                (3, false, false),
                (3, false, false),
                (4, true, true),
                (4, false, false),
                (4, true, false),
                (5, true, true),
                (5, true, true),
            ]
        );
    }

    #[test]
    fn groups_are_the_recurring_poles() {
        let d = diagram();
        let auto = d.modes((0.0, 100.0), &Choice::Auto).unwrap();
        assert_eq!(auto.len(), 1);
        assert_eq!(auto[0].orders, 3);
        assert!((auto[0].omega_n - 10.03).abs() < 1e-12, "{auto:?}");
        assert!((auto[0].zeta - 0.0201).abs() < 1e-12);
        assert_eq!(d.poles[auto[0].last].order, 5);
        assert!(d.modes((20.0, 100.0), &Choice::Auto).unwrap().is_empty());
        let picked = d.modes((0.0, 100.0), &Choice::Near(vec![10.5])).unwrap();
        assert_eq!(picked, auto);
        assert!(d.modes((0.0, 100.0), &Choice::Near(vec![40.0])).is_err());
        assert!(
            d.modes((0.0, 100.0), &Choice::Near(vec![10.0, 10.1]))
                .is_err()
        );
        assert_eq!(d.modes((0.0, 100.0), &Choice::Count(5)).unwrap().len(), 2);
        let (w, z) = modal(pole_of(3.0, 0.2));
        assert!((w - 3.0).abs() < 1e-15 && (z - 0.2).abs() < 1e-15);
    }
}
