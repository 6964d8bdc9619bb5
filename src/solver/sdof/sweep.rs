//! Frequency sweeps of an SDOF system: response curves, exact peak and
//! half-power points (5.4.3, 5.4.6).

use super::Sdof;
use super::forced::{ExcitationKind, transfer};
use crate::solver::deadline::CHECK_EVERY;
use crate::solver::optimize::bisect;
use crate::solver::poly::Poly;
use crate::solver::{Deadline, SolverResult, finite};

/// Which derivative of the displacement a curve shows: receptance (p = 0),
/// mobility (p = 1) or accelerance (p = 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Displacement,
    Velocity,
    Acceleration,
}

impl Quantity {
    /// The power p of ω that multiplies the displacement amplitude.
    pub fn power(self) -> i32 {
        match self {
            Quantity::Displacement => 0,
            Quantity::Velocity => 1,
            Quantity::Acceleration => 2,
        }
    }
}

/// Response curves at each frequency of a sweep. `None` marks a point
/// where an undamped system is driven exactly at ωn (no steady state).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Curves {
    pub frequency_ratio: Vec<f64>,
    /// Dimensionless rᵖ·M(r, ζ): amplitude / (K·A·ωnᵖ).
    pub magnification: Vec<Option<f64>>,
    /// K·A·ωᵖ·M(r, ζ) in m, m/s or m/s².
    pub amplitude: Vec<Option<f64>>,
    /// φ + pπ/2, φ ∈ [−π, 0] the displacement's lag: in [−π, 0], [−π/2, π/2]
    /// or [0, π] for displacement, velocity or acceleration, continuous as
    /// ζ → 0.
    pub phase: Vec<Option<f64>>,
}

/// Curves of the `quantity` response to `kind` at the angular frequencies
/// `omegas`; `scale` = K·A (the static displacement).
pub fn curves(
    sys: &Sdof,
    kind: ExcitationKind,
    scale: f64,
    quantity: Quantity,
    omegas: &[f64],
    deadline: &Deadline,
) -> SolverResult<Curves> {
    let n = omegas.len();
    let mut c = Curves {
        frequency_ratio: Vec::with_capacity(n),
        magnification: Vec::with_capacity(n),
        amplitude: Vec::with_capacity(n),
        phase: Vec::with_capacity(n),
    };
    let p = quantity.power();
    let unit = sys.omega_n.powi(p);
    let shift = f64::from(p) * std::f64::consts::FRAC_PI_2;
    for (i, &w) in omegas.iter().enumerate() {
        if i % CHECK_EVERY == 0 {
            deadline.check()?;
        }
        let r = w / sys.omega_n;
        c.frequency_ratio.push(r);
        let (m, phi) = transfer(kind, sys.zeta, r);
        if m.is_infinite() && sys.zeta == 0.0 {
            c.magnification.push(None);
            c.amplitude.push(None);
            c.phase.push(None);
            continue;
        }
        let mag = finite("magnification", r.powi(p) * m)?;
        c.magnification.push(Some(mag));
        c.amplitude
            .push(Some(finite("amplitude", scale * unit * mag)?));
        c.phase.push(Some(phi + shift));
    }
    Ok(c)
}

/// Squared dimensionless amplitude g(s) = P(s)/Q(s) in s = r², with
/// Q = (1 − s)² + 4ζ²s = |D|², P = sᵖ·|N|²: sᵖ (force), sᵖ(1 + 4ζ²s) (base),
/// sᵖ⁺² (rotor). Q is kept in factored form when evaluated.
struct Squared {
    zeta: f64,
    p: Poly,
}

impl Squared {
    fn new(kind: ExcitationKind, zeta: f64, quantity: Quantity) -> Self {
        let pw = quantity.power() as usize;
        let mono = |k: usize| {
            let mut c = vec![0.0; k + 1];
            c[k] = 1.0;
            Poly(c)
        };
        let p = match kind {
            ExcitationKind::Force => mono(pw),
            ExcitationKind::Base => mono(pw).mul(&Poly(vec![1.0, 4.0 * zeta * zeta])),
            ExcitationKind::Rotor => mono(pw + 2),
        };
        Self { zeta, p }
    }

    fn q_poly(&self) -> Poly {
        Poly(vec![1.0, -2.0 * (1.0 - 2.0 * self.zeta * self.zeta), 1.0])
    }

    fn g(&self, s: f64) -> f64 {
        let q = (1.0 - s).powi(2) + 4.0 * self.zeta * self.zeta * s;
        self.p.eval(s) / q
    }

    /// Critical points of g: roots of P′Q − PQ′ in (0, ∞).
    fn critical_points(&self) -> Vec<f64> {
        let q = self.q_poly();
        let n = self
            .p
            .derivative()
            .mul(&q)
            .sub(&self.p.mul(&q.derivative()));
        if n.degree() == 0 {
            return Vec::new();
        }
        n.real_roots(0.0, n.root_bound())
    }
}

/// An interior maximum of a response curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// ω at the maximum [rad/s].
    pub omega: f64,
    /// Dimensionless rᵖ·M there.
    pub magnification: f64,
}

/// The highest interior local maximum of the `quantity` curve, exactly:
/// for a force and displacement the closed form of 5.4.6
/// (ωmax = ωn√(1 − 2ζ²), Mmax = 1/(2ζ√(1 − ζ²))); otherwise the root of
/// d g/ds = 0 found to full precision. `None` when undamped (the curve has a
/// pole) or when the curve has no interior maximum.
pub fn peak(sys: &Sdof, kind: ExcitationKind, quantity: Quantity) -> Option<Peak> {
    let z = sys.zeta;
    if z == 0.0 {
        return None;
    }
    if kind == ExcitationKind::Force && quantity == Quantity::Displacement {
        let s = 1.0 - 2.0 * z * z;
        return (s > 0.0).then(|| Peak {
            omega: sys.omega_n * s.sqrt(),
            magnification: 1.0 / (2.0 * z * ((1.0 - z) * (1.0 + z)).sqrt()),
        });
    }
    let sq = Squared::new(kind, z, quantity);
    let crit = sq.critical_points();
    let is_max = |s: f64| {
        let h = 1e-7 * s;
        sq.g(s) >= sq.g(s - h) && sq.g(s) >= sq.g(s + h)
    };
    crit.into_iter()
        .filter(|&s| s > 0.0 && is_max(s))
        .map(|s| (s, sq.g(s)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(s, g)| Peak {
            omega: sys.omega_n * s.sqrt(),
            magnification: g.sqrt(),
        })
}

/// Half-power points ω₁ < ωmax < ω₂ where the curve is 1/√2 of its peak
/// (5.4.6); for a force and displacement the closed form
/// ω₁,₂² = ωn²(1 − 2ζ² ∓ 2ζ√(1 − ζ²)), otherwise bisection of g(s) = g_max/2
/// on the monotone branches either side of the peak. `None` unless both exist.
pub fn half_power(sys: &Sdof, kind: ExcitationKind, quantity: Quantity) -> Option<(f64, f64)> {
    let pk = peak(sys, kind, quantity)?;
    let (wn, z) = (sys.omega_n, sys.zeta);
    if kind == ExcitationKind::Force && quantity == Quantity::Displacement {
        let base = 1.0 - 2.0 * z * z;
        let spread = 2.0 * z * ((1.0 - z) * (1.0 + z)).sqrt();
        let (lo, hi) = (base - spread, base + spread);
        return (lo > 0.0).then(|| (wn * lo.sqrt(), wn * hi.sqrt()));
    }
    let sq = Squared::new(kind, z, quantity);
    let sp = (pk.omega / wn).powi(2);
    let half = 0.5 * pk.magnification * pk.magnification;
    let crit = sq.critical_points();
    let left = crit
        .iter()
        .copied()
        .filter(|&s| s < sp * (1.0 - 1e-12))
        .fold(0.0, f64::max);
    let right = crit
        .iter()
        .copied()
        .filter(|&s| s > sp * (1.0 + 1e-12))
        .fold(f64::INFINITY, f64::min);
    let f = |s: f64| sq.g(s) - half;
    let lower = bisect(f, left, sp)?;
    let mut hi = (2.0 * sp).min(right);
    while f(hi) > 0.0 && hi < right && hi < 1e300 {
        hi = (hi * 2.0).min(right);
    }
    let upper = bisect(f, sp, hi)?;
    Some((wn * lower.sqrt(), wn * upper.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [ExcitationKind; 3] = [
        ExcitationKind::Force,
        ExcitationKind::Base,
        ExcitationKind::Rotor,
    ];
    const QUANTITIES: [Quantity; 3] = [
        Quantity::Displacement,
        Quantity::Velocity,
        Quantity::Acceleration,
    ];

    fn dense_grid() -> Vec<f64> {
        let n = 200_000;
        (0..n)
            .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / n as f64))
            .collect()
    }

    /// Dense numerical search for the highest interior local maximum of
    /// rᵖM(r) on a log grid over [0.01, 100], refined by golden section.
    fn numeric_peak(kind: ExcitationKind, z: f64, q: Quantity) -> Option<(f64, f64)> {
        let m = |r: f64| r.powi(q.power()) * transfer(kind, z, r).0;
        let rs = dense_grid();
        let i = (1..rs.len() - 1)
            .filter(|&i| m(rs[i]) >= m(rs[i - 1]) && m(rs[i]) >= m(rs[i + 1]))
            .max_by(|&a, &b| m(rs[a]).total_cmp(&m(rs[b])))?;
        let (mut a, mut b) = (rs[i - 1], rs[i + 1]);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if m(c) > m(d) { b = d } else { a = c }
        }
        let r = 0.5 * (a + b);
        Some((r, m(r)))
    }

    #[test]
    fn closed_form_peak_agrees_with_the_general_root_finder() {
        for z in [0.001, 0.05, 0.2, 0.5, 0.7] {
            let sys = Sdof::new(3.0, z).unwrap();
            let exact = peak(&sys, ExcitationKind::Force, Quantity::Displacement).unwrap();
            let sq = Squared::new(ExcitationKind::Force, z, Quantity::Displacement);
            let s = sq.critical_points()[0];
            assert!((3.0 * s.sqrt() - exact.omega).abs() < 1e-12 * 3.0, "ζ={z}");
            assert!((sq.g(s).sqrt() / exact.magnification - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn peaks_agree_with_dense_maximisation() {
        for kind in KINDS {
            for q in QUANTITIES {
                for z in [0.02, 0.1, 0.3, 0.6] {
                    let sys = Sdof::new(1.0, z).unwrap();
                    match (peak(&sys, kind, q), numeric_peak(kind, z, q)) {
                        (Some(p), Some((r, m))) => {
                            assert!(
                                (p.omega - r).abs() < 1e-6,
                                "{kind:?} {q:?} ζ={z}: {} vs {r}",
                                p.omega
                            );
                            assert!(
                                (p.magnification / m - 1.0).abs() < 1e-10,
                                "{kind:?} {q:?} ζ={z}"
                            );
                        }
                        (None, None) => {}
                        (got, want) => panic!("{kind:?} {q:?} ζ={z}: {got:?} vs {want:?}"),
                    }
                }
            }
        }
    }

    #[test]
    fn half_power_points_sit_at_peak_over_root_two() {
        let mut found = 0;
        for kind in KINDS {
            for q in QUANTITIES {
                for z in [0.01, 0.05, 0.2] {
                    let sys = Sdof::new(2.0, z).unwrap();
                    // no interior maximum (checked in peaks_agree_with_dense_maximisation)
                    let Some(pk) = peak(&sys, kind, q) else {
                        continue;
                    };
                    let m = |w: f64| (w / 2.0).powi(q.power()) * transfer(kind, z, w / 2.0).0;
                    let target = pk.magnification / 2f64.sqrt();
                    match half_power(&sys, kind, q) {
                        Some((lo, hi)) => {
                            found += 1;
                            for w in [lo, hi] {
                                assert!(
                                    (m(w) / target - 1.0).abs() < 1e-12,
                                    "{kind:?} {q:?} ζ={z}"
                                );
                            }
                            assert!(lo < pk.omega && pk.omega < hi);
                            // 5.4.6: Δω ≈ 2ζωn for light damping
                            if z <= 0.01 {
                                assert!(((hi - lo) / (2.0 * z * 2.0) - 1.0).abs() < 0.01);
                            }
                        }
                        None => {
                            // then on one side the dense curve never falls to the target
                            let ws: Vec<f64> = dense_grid().iter().map(|r| 2.0 * r).collect();
                            let min_of = |keep: &dyn Fn(f64) -> bool| {
                                ws.iter()
                                    .copied()
                                    .filter(|&w| keep(w))
                                    .map(m)
                                    .fold(f64::INFINITY, f64::min)
                            };
                            let left = min_of(&|w| w < pk.omega);
                            let right = min_of(&|w| w > pk.omega);
                            assert!(
                                left > target || right > target,
                                "{kind:?} {q:?} ζ={z}: {left} {right} {target}"
                            );
                        }
                    }
                }
            }
        }
        assert!(found >= 20, "{found}");
    }

    #[test]
    fn force_half_power_matches_5_4_6() {
        let z: f64 = 0.1;
        let sys = Sdof::new(1.0, z).unwrap();
        let (lo, hi) = half_power(&sys, ExcitationKind::Force, Quantity::Displacement).unwrap();
        let w1 = ((1.0 - 2.0 * z * z) - 2.0 * z * (1.0 - z * z).sqrt()).sqrt();
        let w2 = ((1.0 - 2.0 * z * z) + 2.0 * z * (1.0 - z * z).sqrt()).sqrt();
        assert!((lo - w1).abs() < 1e-15 && (hi - w2).abs() < 1e-15);
        // and the general root finder lands on the same points
        let sq = Squared::new(ExcitationKind::Force, z, Quantity::Displacement);
        let half = 0.5 * sq.g(1.0 - 2.0 * z * z);
        let r1 = bisect(|s| sq.g(s) - half, 0.0, 1.0 - 2.0 * z * z)
            .unwrap()
            .sqrt();
        assert!((r1 - w1).abs() < 1e-13, "{r1} vs {w1}");
    }

    #[test]
    fn curves_reproduce_the_transfer_function() {
        let sys = Sdof::new(2.0, 0.1).unwrap();
        let w = [0.5, 2.0, 7.0];
        let c = curves(
            &sys,
            ExcitationKind::Force,
            0.01,
            Quantity::Velocity,
            &w,
            &Deadline::none(),
        )
        .unwrap();
        for (i, &wi) in w.iter().enumerate() {
            let (m, phi) = transfer(ExcitationKind::Force, 0.1, wi / 2.0);
            assert!((c.amplitude[i].unwrap() - 0.01 * wi * m).abs() < 1e-15);
            assert!((c.phase[i].unwrap() - (phi + std::f64::consts::FRAC_PI_2)).abs() < 1e-15);
        }
    }

    #[test]
    fn undamped_resonance_is_a_gap_not_an_error() {
        let sys = Sdof::new(2.0, 0.0).unwrap();
        let c = curves(
            &sys,
            ExcitationKind::Base,
            1.0,
            Quantity::Displacement,
            &[1.0, 2.0, 3.0],
            &Deadline::none(),
        )
        .unwrap();
        assert_eq!(c.amplitude[1], None);
        assert!((c.amplitude[0].unwrap() - 1.0 / 0.75).abs() < 1e-15);
        assert!((c.amplitude[2].unwrap() - 1.0 / 1.25).abs() < 1e-15);
    }
}
