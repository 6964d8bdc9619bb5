//! The many-DOF model and force of a request, and their checks.

use crate::api::rules::Rule;
use nalgebra::{DMatrix, DVector};
use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::domain::{self, MagnitudeValue, Mass, PhaseValue, RatioValue, SignedValue};
use crate::api::mdof::springs::{SpringsDoc, SpringsInput};
use crate::http::validate::Check;
use crate::solver::linalg::C64;
use crate::solver::mdof::Model;
use crate::solver::mdof::forced::complex_force;
use crate::solver::mdof::model::{Spring, assemble};

/// Rayleigh damping C += αM + βK.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Rayleigh {
    /// α [1/s].
    pub alpha: MagnitudeValue,
    /// β [s].
    pub beta: MagnitudeValue,
}

/// Modal damping ratios: one for every mode, or one per mode (ascending).
#[derive(Debug, Clone)]
pub enum ModalDamping {
    All(RatioValue),
    PerMode(Vec<RatioValue>),
}

impl<'de> Deserialize<'de> for ModalDamping {
    /// A number or a list of numbers, each a [`RatioValue`] (an element out
    /// of range is reported at its own index).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = ModalDamping;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a damping ratio or a list of damping ratios")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<ModalDamping, E> {
                RatioValue::new(v).map(ModalDamping::All).map_err(E::custom)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<ModalDamping, E> {
                self.visit_f64(v as f64)
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<ModalDamping, E> {
                self.visit_f64(v as f64)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<ModalDamping, A::Error> {
                let mut all = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
                while let Some(z) = seq.next_element()? {
                    all.push(z);
                }
                Ok(ModalDamping::PerMode(all))
            }
        }
        d.deserialize_any(V)
    }
}

/// ζ of every mode, or a list with one ζ per mode (lowest first).
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = ModalDamping)]
pub enum ModalDampingDoc {
    All(RatioValue),
    PerMode(ModeRatiosDoc),
}

/// One ζ per mode, lowest first (at most --max-sparse-dofs (200 000)).
#[derive(Deserialize, ToSchema)]
#[schema(as = ModeRatios, max_items = 200_000)]
pub struct ModeRatiosDoc(pub Vec<RatioValue>);

/// A 0-based DOF index (a model has at most --max-sparse-dofs (200 000)).
#[derive(Deserialize, ToSchema)]
#[schema(as = DofIndex, minimum = 0, maximum = 199_999)]
pub struct DofIndexDoc(pub u64);

/// A 0-based DOF index of a model for dense work (at most --max-dofs (2000)
/// DOFs).
#[derive(Deserialize, ToSchema)]
#[schema(as = DenseDofIndex, minimum = 0, maximum = 1999)]
pub struct DenseDofIndexDoc(pub u64);

/// One row of an n×n matrix (n at most --max-dofs (2000)).
#[derive(Deserialize, ToSchema)]
#[schema(as = MatrixRow, min_items = 1, max_items = 2000)]
pub struct MatrixRowDoc(pub Vec<SignedValue>);

crate::api::shapes::one_of! {
    /// A linear model: dense matrices, or lumped masses and springs; optional
    /// Rayleigh or modal damping on top.
    pub enum ModelInput as "Model" from ModelFields {
        fields {
            mass: Vec<Vec<SignedValue>>,
            stiffness: Vec<Vec<SignedValue>>,
            damping: Vec<Vec<SignedValue>>,
            masses: Vec<Mass>,
            springs: SpringsInput,
            rayleigh: Rayleigh,
            modal_damping: ModalDamping,
        }
        /// n×n matrices as lists of rows.
        Dense(DenseModel) {
            /// Mass matrix M [kg] as rows (n×n, need not be symmetric).
            #[schema(value_type = Vec<MatrixRowDoc>, min_items = 1, max_items = 2000)]
            mass: Vec<Vec<SignedValue>>,
            /// Stiffness matrix K [N/m] as rows (n×n).
            #[schema(value_type = Vec<MatrixRowDoc>, min_items = 1, max_items = 2000)]
            stiffness: Vec<Vec<SignedValue>>,
            /// Damping matrix C [N·s/m] as rows (n×n); default none.
            #[schema(value_type = Option<Vec<MatrixRowDoc>>, max_items = 2000)]
            damping: Option<Vec<Vec<SignedValue>>>,
            rayleigh: Option<Rayleigh>,
            #[schema(value_type = Option<ModalDampingDoc>)]
            modal_damping: Option<ModalDamping>,
        }
        /// Masses on springs.
        Lumped(LumpedModel) given(masses, springs) {
            /// Mass of each DOF [kg]: at most --max-dofs (2000) for dense work, or
            /// --max-sparse-dofs (200 000) for the k lowest modes.
            #[schema(min_items = 1, max_items = 200000)]
            masses: Vec<Mass>,
            /// Springs and dashpots: a list of spring objects, or a table of
            /// columns; at most --max-springs (1 000 000).
            #[schema(value_type = SpringsDoc)]
            springs: SpringsInput,
            rayleigh: Option<Rayleigh>,
            #[schema(value_type = Option<ModalDampingDoc>)]
            modal_damping: Option<ModalDamping>,
        }
    }
}

fn matrix(check: &mut Check, p: &str, rows: &[Vec<SignedValue>], n: usize) -> Option<DMatrix<f64>> {
    if rows.len() != n {
        check.rule(
            Rule::Sizes,
            p,
            format!("must have {n} rows (one per DOF), got {}", rows.len()),
        );
        return None;
    }
    for (i, row) in rows.iter().enumerate() {
        if row.len() != n {
            check.rule(
                Rule::Sizes,
                format!("{p}/{i}"),
                format!(
                    "must have {n} entries (the matrix is {n}×{n}), got {}",
                    row.len()
                ),
            );
            return None;
        }
    }
    Some(DMatrix::from_fn(n, n, |i, j| rows[i][j].get()))
}

/// The largest model a path takes: DOFs (`--max-dofs` or
/// `--max-sparse-dofs`) and springs (`--max-springs`).
#[derive(Debug, Clone, Copy)]
pub struct ModelSizes {
    pub dofs: usize,
    pub springs: usize,
}

impl ModelInput {
    /// Checks and builds the model (pointer `p`, e.g. "/model").
    pub fn check(&self, check: &mut Check, p: &str, sizes: ModelSizes) -> Option<Model> {
        let (mut model, rayleigh, modal_damping) = match self {
            ModelInput::Dense(d) => (
                dense(d, check, p, sizes.dofs)?,
                d.rayleigh,
                &d.modal_damping,
            ),
            ModelInput::Lumped(l) => {
                let (masses, springs) = lumped_parts(l, check, p, sizes)?;
                (assemble(&masses, &springs), l.rayleigh, &l.modal_damping)
            }
        };
        let n = model.dofs();
        if let Some(r) = rayleigh {
            model.add_rayleigh(r.alpha.get(), r.beta.get());
        }
        if let Some(md) = modal_damping {
            let zetas = match md {
                ModalDamping::All(z) => vec![z.get()],
                ModalDamping::PerMode(z) => {
                    if z.len() != n {
                        check.rule(
                            Rule::Sizes,
                            format!("{p}/modal_damping"),
                            format!("needs one ratio per mode ({n}), got {}", z.len()),
                        );
                    }
                    domain::values(z)
                }
            };
            if check.is_ok()
                && let Err(e) = model.add_modal_damping(&zetas)
            {
                check.rule(Rule::Domain, format!("{p}/modal_damping"), e.to_string());
            }
        }
        check.is_ok().then_some(model)
    }

    /// Whether the model as sent has at most `sizes` DOFs (masses, or rows
    /// of M) and springs: counted, not checked.
    pub fn within(&self, sizes: ModelSizes) -> bool {
        match self {
            ModelInput::Dense(d) => d.mass.len() <= sizes.dofs,
            ModelInput::Lumped(l) => {
                l.masses.len() <= sizes.dofs && l.springs.len() <= sizes.springs
            }
        }
    }

    /// Whether this is a lumped model with more than `dofs` masses.
    pub fn lumped_above(&self, dofs: usize) -> bool {
        matches!(self, ModelInput::Lumped(l) if l.masses.len() > dofs)
    }

    /// Whether any damping is given.
    pub fn has_damping(&self) -> bool {
        match self {
            ModelInput::Dense(d) => {
                d.damping.is_some() || d.rayleigh.is_some() || d.modal_damping.is_some()
            }
            ModelInput::Lumped(l) => {
                l.rayleigh.is_some() || l.modal_damping.is_some() || l.springs.has_damping()
            }
        }
    }

    /// Checks a lumped model's masses and springs without assembling them
    /// (a dense model has none).
    pub fn lumped_parts(
        &self,
        check: &mut Check,
        p: &str,
        sizes: ModelSizes,
    ) -> Option<(Vec<f64>, Vec<Spring>)> {
        match self {
            ModelInput::Lumped(l) => lumped_parts(l, check, p, sizes),
            ModelInput::Dense(_) => {
                check.fail(format!("{p}/masses"), "this path needs a lumped model");
                None
            }
        }
    }
}

/// A dense model's matrices: n×n each, n within --max-dofs, no zero mass row.
fn dense(d: &DenseModel, check: &mut Check, p: &str, max_dofs: usize) -> Option<Model> {
    let (m, k) = (&d.mass, &d.stiffness);
    let n = m.len();
    if n == 0 || n > max_dofs {
        check.fail(
            format!("{p}/mass"),
            format!("needs between 1 and {max_dofs} DOFs (--max-dofs), got {n}"),
        );
        return None;
    }
    let mass = matrix(check, &format!("{p}/mass"), m, n);
    let stiffness = matrix(check, &format!("{p}/stiffness"), k, n);
    let damping = d
        .damping
        .as_ref()
        .map(|c| matrix(check, &format!("{p}/damping"), c, n));
    let (mass, stiffness) = (mass?, stiffness?);
    let damping = match damping {
        Some(None) => return None,
        Some(Some(c)) => Some(c),
        None => None,
    };
    if let Some(i) = (0..n).find(|&i| mass.row(i).iter().all(|&v| v == 0.0)) {
        check.rule(
            Rule::Singular,
            format!("{p}/mass/{i}"),
            "a row of zeros makes the mass matrix singular",
        );
        return None;
    }
    Some(Model::dense(mass, stiffness, damping))
}

/// A lumped model's masses (within the path's DOFs) and springs (indices
/// in range, two different DOFs or one).
fn lumped_parts(
    l: &LumpedModel,
    check: &mut Check,
    p: &str,
    sizes: ModelSizes,
) -> Option<(Vec<f64>, Vec<Spring>)> {
    let (max_dofs, max_springs) = (sizes.dofs, sizes.springs);
    let masses = &l.masses;
    let n = masses.len();
    if n == 0 {
        check.fail(format!("{p}/masses"), "needs at least 1 DOF");
        return None;
    }
    // the schema allows the sparse path's size; this path's limit
    // depends on the operation (`modes`): a cross-field rule
    if n > max_dofs {
        check.rule(
            Rule::Cost,
            format!("{p}/masses"),
            format!("needs between 1 and {max_dofs} DOFs (--max-dofs), got {n}"),
        );
        return None;
    }
    let given = &l.springs;
    if given.len() > max_springs {
        check.fail(
            format!("{p}/springs"),
            format!(
                "has {} springs, more than {max_springs} (--max-springs)",
                given.len()
            ),
        );
        return None;
    }
    let springs = given.check(check, &format!("{p}/springs"), n);
    check.is_ok().then(|| (domain::values(masses), springs))
}

/// Harmonic forces f_j cos(ωt + θ_j), as sent.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceInput {
    /// f_j [N], one per DOF.
    #[schema(min_items = 1, max_items = 2000)]
    pub amplitude: Vec<SignedValue>,
    /// θ_j [rad], one per DOF; default 0.
    #[schema(max_items = 2000)]
    pub phase_rad: Option<Vec<PhaseValue>>,
}

impl ForceInput {
    /// The complex force F_j = f_j e^{iθ_j}, checked against `n` DOFs.
    pub fn check(&self, check: &mut Check, p: &str, n: usize) -> DVector<C64> {
        if self.amplitude.len() != n {
            check.rule(
                Rule::Sizes,
                format!("{p}/amplitude"),
                format!(
                    "needs one amplitude per DOF ({n}), got {}",
                    self.amplitude.len()
                ),
            );
        }
        let amplitude = domain::values(&self.amplitude);
        let phase = self
            .phase_rad
            .as_deref()
            .map_or_else(|| vec![0.0; amplitude.len()], domain::values);
        if phase.len() != self.amplitude.len() {
            check.rule(
                Rule::Sizes,
                format!("{p}/phase_rad"),
                format!("needs one phase per DOF ({n}), got {}", phase.len()),
            );
        }
        if !check.is_ok() {
            return DVector::zeros(0);
        }
        complex_force(&amplitude, &phase)
    }
}
