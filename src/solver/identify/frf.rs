//! Experimental modal analysis: several modes at once from measured FRFs.
//!
//! Poles by the least-squares complex frequency-domain method (LSCF, the
//! estimator inside PolyMAX): each FRF is modelled as Nₒ(z)/D(z) with
//! polynomials in z = e^{iωΔt}, Δt = π/ω_max, and a denominator shared by
//! all outputs. Minimising Σₒ,ₖ |Nₒ(zₖ) − Hₒ(ωₖ) D(zₖ)|² with real
//! coefficients and eliminating the numerators leaves the reduced normal
//! equations M α = 0, M = Σₒ (Tₒ − Sₒᵀ R⁻¹ Sₒ) (R, Sₒ, Tₒ are Toeplitz in
//! the moments Σₖ zₖᵐ, Σₖ Hₒ zₖᵐ, Σₖ |Hₒ|² zₖᵐ), solved with α_p = 1. The
//! poles λ = ln(z_r)/Δt of D's roots give ωn = |λ|, ζ = −Re λ/|λ|.
//!
//! A stabilisation diagram over model orders keeps only poles that recur:
//! a pole is stable when the previous order has one within 1 % in frequency
//! and 5 % in damping; stable poles are grouped by frequency and a group
//! seen at enough orders is a mode. Mode shapes are the residues of a
//! least-squares frequency-domain (LSFD) fit with the poles fixed:
//! Hₒ(ω) = Σᵣ [Rₒᵣ/(iω − λᵣ) + R̄ₒᵣ/(iω − λ̄ᵣ)] + Uₒ − Lₒ/ω² (upper and
//! lower residual terms for modes outside the band). The chosen poles are
//! then refined with the residues by weighted nonlinear least squares
//! ([`refine`]), which also gives their uncertainties.

use nalgebra::{DMatrix, DVector};

pub use super::stabilisation::{Choice, DiagramPole};
use super::stabilisation::{Diagram, modal, pole_of};
use crate::solver::linalg::{C64, eigen};
use crate::solver::{Deadline, SolverError, SolverResult};

mod refine;

/// Complex values per output, per frequency (or per mode).
pub type Series = Vec<Vec<C64>>;

/// One identified mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    pub omega_n: f64,
    pub zeta: f64,
    /// λ = −ζωn + iωn√(1 − ζ²).
    pub pole: C64,
    /// Residues Rₒ, one per output.
    pub residues: Vec<C64>,
    /// Model orders at which the mode was found stable.
    pub stable_orders: usize,
    /// Standard deviations of ωn [rad/s] and ζ from the refinement's
    /// covariance (None when the poles could not be refined).
    pub omega_n_sd: Option<f64>,
    pub zeta_sd: Option<f64>,
}

/// The identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    pub modes: Vec<Mode>,
    /// The LSFD model at each frequency, per output.
    pub reconstructed: Vec<Vec<C64>>,
    /// √(mean |H − Ĥ|²) over outputs and frequencies.
    pub residual_rms: f64,
    /// The same, over √(mean |H|²).
    pub relative_residual: f64,
    /// Largest model order used.
    pub max_order: usize,
    /// Every physical pole of every model order: the stabilisation diagram.
    pub diagram: Vec<DiagramPole>,
}

/// How to identify.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Which modes to report.
    pub choice: Choice,
    /// The largest order of the diagram (default 40, or 4 × the modes
    /// asked for, at most what the frequencies allow).
    pub max_order: Option<usize>,
    /// Refine the chosen poles by nonlinear least squares ([`refine`]).
    pub refine: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            choice: Choice::Auto,
            max_order: None,
            refine: true,
        }
    }
}

fn invalid(parameter: &'static str, message: impl Into<String>) -> SolverError {
    SolverError::invalid(parameter, crate::solver::Condition::Data, message)
}

/// The largest model order of the diagram: `settings.max_order`, or the
/// [`default_order`](super::stabilisation::default_order) at most what
/// `nf` frequencies allow.
pub fn order(settings: &Settings, nf: usize) -> usize {
    let default_order = super::stabilisation::default_order(&settings.choice);
    settings
        .max_order
        .unwrap_or(default_order.min((nf / 2).saturating_sub(1)).max(2))
}

/// Numbers in the refinement's design matrix for `nf` frequencies at
/// model order p: 2nf rows (re and im) by at most 2p + 2 columns (every
/// pole of the highest order, in the band or out of it, and the residual
/// terms).
pub fn refinement_size(nf: usize, order: usize) -> usize {
    nf.saturating_mul(2)
        .saturating_mul(refinement_columns(order))
}

/// The most columns the refinement's basis may have at model order p:
/// 2p + 2 (p poles, two columns each, and the two residual terms); a
/// model with more is not refined, so that [`refinement_size`] holds.
fn refinement_columns(order: usize) -> usize {
    2 * order + 2
}

/// The least number of frequencies an order-p fit needs: 2(p + 1)
/// (each frequency gives two real equations per output).
pub fn points_needed(order: usize) -> usize {
    2 * (order + 1)
}

/// Symmetric Toeplitz-like block from moments: B[j][l] = Re(sign · m[l − j])
/// for a moment table m indexed from −p to p.
fn toeplitz(moments: &[C64], p: usize, sign: f64) -> DMatrix<f64> {
    DMatrix::from_fn(p + 1, p + 1, |j, l| sign * moments[p + l - j].re)
}

/// Poles at order p from the moment tables (cut to order p).
fn poles_at(
    order: usize,
    pmax: usize,
    r: &[C64],
    s: &[Vec<C64>],
    t: &[Vec<C64>],
    dt: f64,
) -> Vec<C64> {
    let cut = |m: &[C64]| m[pmax - order..=pmax + order].to_vec();
    let rm = toeplitz(&cut(r), order, 1.0);
    let Some(chol) = rm.clone().cholesky() else {
        return Vec::new();
    };
    let mut m = DMatrix::zeros(order + 1, order + 1);
    for (so, to) in s.iter().zip(t) {
        let sm = toeplitz(&cut(so), order, -1.0);
        let tm = toeplitz(&cut(to), order, 1.0);
        let rs = chol.solve(&sm);
        m += tm - sm.transpose() * rs;
    }
    let a = m.view((0, 0), (order, order)).into_owned();
    let b = -m.view((0, order), (order, 1)).into_owned();
    let Some(alpha) = a.lu().solve(&b) else {
        return Vec::new();
    };
    // companion matrix of zᵖ + α_{p−1}z^{p−1} + … + α₀
    let mut c = DMatrix::zeros(order, order);
    for i in 0..order {
        c[(0, i)] = -alpha[order - 1 - i];
        if i + 1 < order {
            c[(i + 1, i)] = 1.0;
        }
    }
    let Ok((roots, _)) = eigen(&c) else {
        return Vec::new();
    };
    roots
        .into_iter()
        .filter(|z| z.norm() > 0.0)
        .map(|z| C64::new(z.norm().ln(), z.arg()) / dt)
        .filter(|l| l.im > 0.0 && l.re < 0.0 && -l.re / l.norm() < 1.0)
        .collect()
}

/// Moment tables Σₖ wₖ zₖᵐ for m = −p..p.
fn moments(z: &[C64], weight: impl Fn(usize) -> C64, p: usize) -> Vec<C64> {
    let mut out = vec![C64::new(0.0, 0.0); 2 * p + 1];
    for (k, &zk) in z.iter().enumerate() {
        let w = weight(k);
        let (mut up, mut down) = (w, w);
        let zinv = zk.conj();
        out[p] += w;
        for m in 1..=p {
            up *= zk;
            down *= zinv;
            out[p + m] += up;
            out[p - m] += down;
        }
    }
    out
}

/// Identifies the modes of receptance FRFs `h[o][k]` at `w[k]` (rad/s).
pub fn identify(
    w: &[f64],
    h: &[Vec<C64>],
    settings: &Settings,
    deadline: &Deadline,
) -> SolverResult<Identified> {
    let choice = &settings.choice;
    let modes = choice.count();
    let nf = w.len();
    let pmax = order(settings, nf);
    let needed = modes.map_or(2, |k| 2 * k);
    if pmax < needed || nf < points_needed(pmax) {
        return Err(invalid(
            "frequency",
            format!(
                "{nf} frequencies are too few for model order {}: it needs at least {}",
                pmax.max(needed),
                points_needed(pmax.max(needed))
            ),
        ));
    }
    let wmax = w.iter().copied().fold(0.0, f64::max);
    let dt = std::f64::consts::PI / wmax;
    let z: Vec<C64> = w.iter().map(|&wk| C64::from_polar(1.0, wk * dt)).collect();
    let r = moments(&z, |_| C64::new(1.0, 0.0), pmax);
    let s: Vec<Vec<C64>> = h.iter().map(|ho| moments(&z, |k| ho[k], pmax)).collect();
    let t: Vec<Vec<C64>> = h
        .iter()
        .map(|ho| moments(&z, |k| C64::new(ho[k].norm_sqr(), 0.0), pmax))
        .collect();
    let mut diagram = Diagram::default();
    for order in 2..=pmax {
        deadline.check()?;
        let now: Vec<(f64, f64)> = poles_at(order, pmax, &r, &s, &t, dt)
            .into_iter()
            .map(modal)
            .collect();
        diagram.add(order, &now);
    }
    let wmin = w.iter().copied().fold(f64::INFINITY, f64::min);
    let groups = diagram.modes((wmin, wmax), choice)?;
    if groups.is_empty() {
        return Err(invalid(
            "responses",
            "no stable pole was found: the FRFs show no resonance the model orders tried can resolve",
        ));
    }
    let start: Vec<C64> = groups.iter().map(|g| pole_of(g.omega_n, g.zeta)).collect();
    let nm = start.len();
    let (residues, reconstructed, refined) = if settings.refine {
        // the modes not chosen, in the band and out of it, stay in the model
        let mut model = start.clone();
        if *choice != Choice::Auto {
            let near = |wn: f64| {
                start
                    .iter()
                    .any(|c| (wn - c.norm()).abs() <= 0.02 * c.norm())
            };
            model.extend(
                diagram
                    .modes((wmin, wmax), &Choice::Auto)?
                    .into_iter()
                    .filter(|g| !near(g.omega_n))
                    .map(|g| pole_of(g.omega_n, g.zeta)),
            );
        }
        let fixed = outside(&diagram.poles, pmax, (wmin, wmax));
        let columns = 2 * (model.len() + fixed.len()) + 2;
        let refined = if columns <= refinement_columns(pmax) {
            refine::refine(w, h, &model, &fixed, deadline)?
        } else {
            None
        };
        match refined.filter(|r| r.poles.iter().all(|l| l.norm() >= wmin && l.norm() <= wmax)) {
            Some(r) => {
                let all: Vec<C64> = r.poles.iter().chain(&fixed).copied().collect();
                let (residues, rebuilt) = from_coefficients(&basis(w, &all), &r.coefficients, nm);
                (residues, rebuilt, Some(r))
            }
            None => {
                let (residues, rebuilt) = lsfd(w, h, &start)?;
                (residues, rebuilt, None)
            }
        }
    } else {
        let (residues, rebuilt) = lsfd(w, h, &start)?;
        (residues, rebuilt, None)
    };
    let poles: Vec<C64> = refined.as_ref().map_or(start, |r| r.poles[..nm].to_vec());
    let (mut err, mut size) = (0.0, 0.0);
    for (ho, fo) in h.iter().zip(&reconstructed) {
        for (a, b) in ho.iter().zip(fo) {
            err += (a - b).norm_sqr();
            size += a.norm_sqr();
        }
    }
    let count = (h.len() * nf) as f64;
    let modes = groups
        .iter()
        .zip(&poles)
        .enumerate()
        .map(|(i, (g, &pole))| {
            let (omega_n, zeta) = modal(pole);
            Mode {
                omega_n,
                zeta,
                pole,
                residues: residues.iter().map(|ro| ro[i]).collect(),
                stable_orders: g.orders,
                omega_n_sd: refined
                    .as_ref()
                    .map(|r| r.omega_n_sd[i])
                    .filter(|v| v.is_finite()),
                zeta_sd: refined
                    .as_ref()
                    .map(|r| r.zeta_sd[i])
                    .filter(|v| v.is_finite()),
            }
        })
        .collect();
    Ok(Identified {
        modes,
        reconstructed,
        residual_rms: (err / count).sqrt(),
        relative_residual: if size > 0.0 { (err / size).sqrt() } else { 0.0 },
        max_order: pmax,
        diagram: diagram.sorted(),
    })
}

/// The poles of the diagram's highest order outside the band: in the
/// refinement they stand, with the residual terms, for the modes outside
/// it, as they do in LSCF's own model.
fn outside(diagram: &[DiagramPole], order: usize, band: (f64, f64)) -> Vec<C64> {
    diagram
        .iter()
        .filter(|p| p.order == order && (p.omega_n < band.0 || p.omega_n > band.1))
        .map(|p| pole_of(p.omega_n, p.zeta))
        .collect()
}

/// The LSFD basis at each frequency: per pole λ, p + q and i(p − q) with
/// p = 1/(iω − λ), q = 1/(iω − λ̄) (multiplying Re R and Im R), then the
/// upper residual 1 and the lower residual −1/ω² (0 at ω = 0).
fn basis(w: &[f64], poles: &[C64]) -> Vec<Vec<C64>> {
    let cols = 2 * poles.len() + 2;
    w.iter()
        .map(|&wk| {
            let s = C64::new(0.0, wk);
            let mut b = Vec::with_capacity(cols);
            for &l in poles {
                let (p, q) = (1.0 / (s - l), 1.0 / (s - l.conj()));
                b.push(p + q);
                b.push(C64::new(0.0, 1.0) * (p - q));
            }
            b.push(C64::new(1.0, 0.0));
            let lower = if wk > 0.0 { -1.0 / (wk * wk) } else { 0.0 };
            b.push(C64::new(lower, 0.0));
            b
        })
        .collect()
}

/// Complex rows to the real matrix with re and im rows interleaved.
fn real(rows: &[Vec<C64>]) -> DMatrix<f64> {
    let cols = rows.first().map_or(0, Vec::len);
    DMatrix::from_fn(2 * rows.len(), cols, |i, j| {
        let c = rows[i / 2][j];
        if i % 2 == 0 { c.re } else { c.im }
    })
}

/// Residues by linear least squares with the poles fixed (see the module),
/// per output; returns them and the reconstructed FRFs.
fn lsfd(w: &[f64], h: &[Vec<C64>], poles: &[C64]) -> SolverResult<(Series, Series)> {
    let nf = w.len();
    let nm = poles.len();
    let rows = basis(w, poles);
    let a = real(&rows);
    let svd = a.clone().svd(true, true);
    let mut xs = Vec::with_capacity(h.len());
    for ho in h {
        let b = DVector::from_fn(2 * nf, |i, _| {
            if i % 2 == 0 {
                ho[i / 2].re
            } else {
                ho[i / 2].im
            }
        });
        let x = svd
            .solve(&b, 1e-12 * svd.singular_values.max())
            .map_err(|_| SolverError::Singular {
                what: "residue system",
            })?;
        xs.push(x);
    }
    Ok(from_coefficients(&rows, &xs, nm))
}

/// Residues (the first 2·`nm` coefficients as complex pairs) and the
/// model Σⱼ rowⱼ xⱼ at each frequency, per output.
fn from_coefficients(rows: &[Vec<C64>], xs: &[DVector<f64>], nm: usize) -> (Series, Series) {
    let residues = xs
        .iter()
        .map(|x| (0..nm).map(|r| C64::new(x[2 * r], x[2 * r + 1])).collect())
        .collect();
    let rebuilt = xs
        .iter()
        .map(|x| {
            rows.iter()
                .map(|row| row.iter().zip(x.iter()).map(|(c, &v)| c * v).sum())
                .collect()
        })
        .collect();
    (residues, rebuilt)
}
