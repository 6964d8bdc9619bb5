//! Natural frequencies and mode shapes (5.2.3, 5.6.2) and damped complex
//! modes (5.6.5).

use nalgebra::{DMatrix, DVector};

use super::Model;
use super::state::state_form;
use crate::solver::linalg::{self, C64};
use crate::solver::{SolverError, SolverResult};

/// How mode shapes are scaled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Normalization {
    /// φᵀMφ = 1.
    #[default]
    Mass,
    /// Largest |component| = 1.
    Max,
    /// Euclidean norm 1.
    Unit,
}

/// One undamped mode: K φ = λ M φ, λ = ω².
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// λ = ω² [rad²/s²] (the real part when complex).
    pub eigenvalue: f64,
    /// Imaginary part of λ (0 unless the general path found a complex pair).
    pub eigenvalue_im: f64,
    /// ω = √λ for λ ≥ 0 (0 for a rigid-body mode); for complex λ, Re √λ.
    pub omega: Option<f64>,
    /// α where x ~ e^{αt}: √(−λ) for λ < 0, |Im √λ| for complex λ.
    pub growth_rate: Option<f64>,
    pub shape: DVector<f64>,
    /// φᵀMφ with the chosen normalization.
    pub modal_mass: f64,
    /// φᵀKφ with the chosen normalization.
    pub modal_stiffness: f64,
    pub rigid: bool,
}

/// What a modal answer should say about how its modes were found; the API
/// words each one.
#[derive(Debug, Clone, PartialEq)]
pub enum ModalWarning {
    /// M and K are symmetric but M is not positive definite: the general
    /// eigensolver was used.
    IndefiniteMass,
    /// `pairs` complex eigenvalue pairs of M⁻¹K: unstable (flutter) modes,
    /// whose shapes are the real part of the rotated complex eigenvector.
    Flutter { pairs: usize },
    /// Modes `first`..=`last` (1-based) share the eigenvalue `eigenvalue`;
    /// `orthonormal` when an M-orthonormal basis of it is returned.
    Repeated {
        first: usize,
        last: usize,
        eigenvalue: f64,
        orthonormal: bool,
    },
    /// A state eigenvalue whose eigenvectors coincide: no modal expansion.
    Defective { eigenvalue: C64 },
    /// A repeated state eigenvalue with distinct eigenvectors.
    RepeatedState { eigenvalue: C64 },
    /// Some state eigenvalues are real: overdamped, non-oscillatory modes.
    Overdamped,
}

/// All undamped modes, ascending in λ, and notes on the decomposition.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    pub modes: Vec<Mode>,
    pub warnings: Vec<ModalWarning>,
    /// Whether the symmetric (Cholesky-reduced) path was taken.
    pub symmetric: bool,
}

/// Relative size under which an eigenvalue counts as zero (rigid body).
const ZERO_TOLERANCE: f64 = 1e-10;

/// Whether a real eigenvalue λ is a rigid-body mode: |λ| ≤ 10⁻¹⁰ λ_max,
/// with λ_max the model's largest eigenvalue (or a bound of it, for a
/// path that computes only the lowest ones). The one rule of both paths.
pub fn is_rigid(lam: f64, lam_max: f64) -> bool {
    lam.abs() <= ZERO_TOLERANCE * lam_max.abs()
}
/// Relative gap under which two eigenvalues count as repeated.
const REPEAT_TOLERANCE: f64 = 1e-8;

/// Undamped modes of M ẍ + K x = 0 (5.6.2): the symmetric path (Cholesky
/// reduction, M-orthonormal shapes, also within repeated eigenvalues) when M
/// and K are symmetric and M is positive definite; otherwise eigen(M⁻¹K),
/// which flags complex eigenvalues. `count` keeps the lowest.
pub fn undamped(model: &Model, count: Option<usize>, norm: Normalization) -> SolverResult<Modes> {
    let n = model.dofs();
    let mut warnings = Vec::new();
    let symmetric_pd = if model.is_symmetric() {
        linalg::sym_gen_eigen(&model.stiffness, &model.mass)?
    } else {
        None
    };
    let symmetric = symmetric_pd.is_some();
    let mut raw: Vec<(f64, f64, DVector<f64>)> = match symmetric_pd {
        Some((vals, x)) => vals
            .into_iter()
            .enumerate()
            .map(|(i, v)| (v, 0.0, x.column(i).into_owned()))
            .collect(),
        None => {
            if model.is_symmetric() {
                warnings.push(ModalWarning::IndefiniteMass);
            }
            general(model, &mut warnings)?
        }
    };
    raw.sort_by(|a, b| a.0.total_cmp(&b.0));
    let scale = raw.iter().map(|r| r.0.hypot(r.1)).fold(0.0, f64::max);
    repeated_warnings(&raw, scale, symmetric, &mut warnings);
    raw.truncate(count.unwrap_or(n).min(n));
    let forms = if symmetric {
        // M-orthonormal shapes: XᵀMX = I, XᵀKX = Λ
        raw.iter().map(|r| (1.0, r.0)).collect()
    } else {
        quadratic_forms(model, &raw)
    };
    let modes = raw
        .into_iter()
        .zip(forms)
        .map(|((lam, lam_im, shape), (mass, stiffness))| {
            make_mode(lam, lam_im, shape, (mass, stiffness), scale, norm)
        })
        .collect();
    Ok(Modes {
        modes,
        warnings,
        symmetric,
    })
}

/// eigen(M⁻¹K) with real shapes; complex pairs keep one member.
fn general(
    model: &Model,
    warnings: &mut Vec<ModalWarning>,
) -> SolverResult<Vec<(f64, f64, DVector<f64>)>> {
    let a = linalg::solve(&model.mass, &model.stiffness).map_err(|_| SolverError::Singular {
        what: "the mass matrix",
    })?;
    let (vals, vecs) = linalg::eigen(&a)?;
    let scale = vals
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut out = Vec::new();
    let mut complex = 0;
    for (j, l) in vals.iter().enumerate() {
        let is_real = l.im.abs() <= 1e-9 * scale;
        if !is_real && l.im < 0.0 {
            continue; // the conjugate of a kept eigenvalue
        }
        if !is_real {
            complex += 1;
        }
        out.push((
            l.re,
            if is_real { 0.0 } else { l.im },
            real_shape(vecs.column(j).into_owned()),
        ));
    }
    if complex > 0 {
        warnings.push(ModalWarning::Flutter { pairs: complex });
    }
    Ok(out)
}

/// Rotates a complex vector so its largest component is real, then keeps the
/// real part.
fn real_shape(v: DVector<C64>) -> DVector<f64> {
    let big = v
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or(C64::new(1.0, 0.0));
    let rot = if big.norm() > 0.0 {
        big.conj() / big.norm()
    } else {
        C64::new(1.0, 0.0)
    };
    v.map(|c| (c * rot).re)
}

fn repeated_warnings(
    raw: &[(f64, f64, DVector<f64>)],
    scale: f64,
    symmetric: bool,
    warnings: &mut Vec<ModalWarning>,
) {
    let values: Vec<(f64, f64)> = raw.iter().map(|r| (r.0, r.1)).collect();
    warnings.extend(repeated_eigenvalue_warnings(&values, scale, symmetric));
}

/// A warning for every run of eigenvalues (re, im), sorted, that agree to
/// REPEAT_TOLERANCE of `scale`.
pub fn repeated_eigenvalue_warnings(
    values: &[(f64, f64)],
    scale: f64,
    symmetric: bool,
) -> Vec<ModalWarning> {
    let mut warnings = Vec::new();
    let mut i = 0;
    while i < values.len() {
        let mut j = i + 1;
        while j < values.len()
            && (values[j].0 - values[i].0).abs() <= REPEAT_TOLERANCE * scale.max(f64::MIN_POSITIVE)
            && values[j].1 == values[i].1
        {
            j += 1;
        }
        if j - i > 1 {
            warnings.push(ModalWarning::Repeated {
                first: i + 1,
                last: j,
                eigenvalue: values[i].0,
                orthonormal: symmetric,
            });
        }
        i = j;
    }
    warnings
}

/// (φᵀMφ, φᵀKφ) of each unscaled shape, from two matrix products MΦ and
/// KΦ (the general path; per-mode matrix–vector products took 1.0 s at
/// n = 1000).
fn quadratic_forms(model: &Model, raw: &[(f64, f64, DVector<f64>)]) -> Vec<(f64, f64)> {
    let phi = DMatrix::from_columns(&raw.iter().map(|r| r.2.clone()).collect::<Vec<_>>());
    if phi.ncols() == 0 {
        return Vec::new();
    }
    let (m_phi, k_phi) = (
        linalg::matmul(&model.mass, &phi),
        linalg::matmul(&model.stiffness, &phi),
    );
    (0..phi.ncols())
        .map(|j| {
            let p = phi.column(j);
            (p.dot(&m_phi.column(j)), p.dot(&k_phi.column(j)))
        })
        .collect()
}

/// One mode from an eigenpair and its shape's (φᵀMφ, φᵀKφ): the shape
/// scaled to c·φ has modal mass c²φᵀMφ and modal stiffness c²φᵀKφ.
fn make_mode(
    lam: f64,
    lam_im: f64,
    shape: DVector<f64>,
    (raw_mass, raw_stiffness): (f64, f64),
    scale: f64,
    norm: Normalization,
) -> Mode {
    let rigid = lam_im == 0.0 && is_rigid(lam, scale);
    let (omega, growth) = if lam_im != 0.0 {
        let s = C64::new(lam, lam_im).sqrt();
        (Some(s.re.abs()), Some(s.im.abs()))
    } else if rigid {
        (Some(0.0), None)
    } else if lam > 0.0 {
        (Some(lam.sqrt()), None)
    } else {
        (None, Some((-lam).sqrt()))
    };
    let before = shape.norm_squared();
    let shape = scale_shape(shape, |_| raw_mass, norm);
    let c2 = if before > 0.0 {
        shape.norm_squared() / before
    } else {
        1.0
    };
    Mode {
        eigenvalue: if rigid { 0.0 } else { lam },
        eigenvalue_im: lam_im,
        omega,
        growth_rate: growth,
        shape,
        modal_mass: c2 * raw_mass,
        modal_stiffness: c2 * raw_stiffness,
        rigid,
    }
}

/// Scales a shape (mass: φᵀMφ = 1 when positive, else unit norm) and fixes
/// its sign (the first component of largest magnitude is positive), with
/// the modal mass φᵀMφ given as a function (a lumped or sparse mass needs
/// no dense M).
pub fn scale_shape(
    mut v: DVector<f64>,
    modal_mass: impl FnOnce(&DVector<f64>) -> f64,
    norm: Normalization,
) -> DVector<f64> {
    let scale = match norm {
        Normalization::Mass => {
            let mm = modal_mass(&v);
            if mm > 0.0 { mm.sqrt() } else { v.norm() }
        }
        Normalization::Max => linalg::amax(v.as_slice()),
        Normalization::Unit => v.norm(),
    };
    if scale > 0.0 {
        v /= scale;
    }
    fix_sign(v)
}

/// The sign rule of mode shapes: the first component of largest magnitude
/// is positive.
pub fn fix_sign(mut v: DVector<f64>) -> DVector<f64> {
    let big = linalg::amax(v.as_slice());
    if let Some(first) = v.iter().position(|x| x.abs() >= big * (1.0 - 1e-9))
        && v[first] < 0.0
    {
        v = -v;
    }
    v
}

/// A damped mode: an eigenvalue λ of the state matrix (5.6.5).
#[derive(Debug, Clone, PartialEq)]
pub struct DampedMode {
    pub eigenvalue: C64,
    /// |λ| for an oscillatory mode.
    pub omega_n: Option<f64>,
    /// Im λ for an oscillatory mode.
    pub omega_d: Option<f64>,
    /// −Re λ / |λ| for an oscillatory mode.
    pub zeta: Option<f64>,
    /// −Re λ (e^{λt} decays at this rate).
    pub decay_rate: f64,
    pub oscillatory: bool,
    /// Displacement part of the eigenvector, scaled so that its largest
    /// component is 1 (real).
    pub shape: DVector<C64>,
}

/// Damped modes from eigen(A) of the state form: each oscillatory pair once
/// (Im λ > 0), each real (overdamped) eigenvalue on its own with no
/// frequency; ascending by |λ|. Warns of repeated and defective eigenvalues.
pub fn damped(model: &Model, warnings: &mut Vec<ModalWarning>) -> SolverResult<Vec<DampedMode>> {
    let n = model.dofs();
    let sf = state_form(model)?;
    let (vals, vecs) = linalg::eigen(&sf.a)?;
    let scale = vals
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut modes = Vec::new();
    let mut idx: Vec<usize> = (0..vals.len()).collect();
    idx.sort_by(|&a, &b| vals[a].norm().total_cmp(&vals[b].norm()));
    for &j in &idx {
        let l = vals[j];
        let oscillatory = l.im > 1e-10 * scale;
        if !oscillatory && l.im.abs() > 1e-10 * scale {
            continue; // conjugate partner
        }
        let l = if oscillatory { l } else { C64::new(l.re, 0.0) };
        let mut shape: DVector<C64> = vecs
            .view((0, j), (n, 1))
            .into_owned()
            .column(0)
            .into_owned();
        let big = shape
            .iter()
            .copied()
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
            .unwrap_or(C64::new(1.0, 0.0));
        if big.norm() > 0.0 {
            shape /= big;
        }
        modes.push(DampedMode {
            eigenvalue: l,
            omega_n: oscillatory.then(|| l.norm()),
            omega_d: oscillatory.then_some(l.im),
            zeta: oscillatory.then(|| -l.re / l.norm()),
            decay_rate: -l.re,
            oscillatory,
            shape,
        });
    }
    defective_warnings(&vals, &vecs, scale, warnings);
    if modes.iter().any(|m| !m.oscillatory) {
        warnings.push(ModalWarning::Overdamped);
    }
    Ok(modes)
}

fn defective_warnings(
    vals: &[C64],
    vecs: &DMatrix<C64>,
    scale: f64,
    warnings: &mut Vec<ModalWarning>,
) {
    for a in 0..vals.len() {
        for b in a + 1..vals.len() {
            if (vals[a] - vals[b]).norm() > 1e-6 * scale {
                continue;
            }
            let (va, vb) = (vecs.column(a), vecs.column(b));
            let cos = va.dotc(&vb).norm() / (va.norm() * vb.norm()).max(f64::MIN_POSITIVE);
            if cos > 1.0 - 1e-6 {
                warnings.push(ModalWarning::Defective {
                    eigenvalue: vals[a],
                });
            } else {
                warnings.push(ModalWarning::RepeatedState {
                    eigenvalue: vals[a],
                });
            }
        }
    }
    warnings.dedup();
}

#[cfg(test)]
mod tests;
