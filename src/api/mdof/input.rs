//! The many-DOF model and force of a request, and their checks.

use crate::api::rules::Rule;
use nalgebra::{DMatrix, DVector};
use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::common::{Count, PhaseValue, RatioValue, SignedValue};
use crate::api::validate::{Check, MAX_DAMPING_RATIO, MAX_MAGNITUDE, MIN_MAGNITUDE};
use crate::solver::linalg::C64;
use crate::solver::mdof::Model;
use crate::solver::mdof::forced::complex_force;
use crate::solver::mdof::model::{Spring, assemble};

/// A model as sent (see [`ModelDoc`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelInput {
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub mass: Option<Vec<Vec<f64>>>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub stiffness: Option<Vec<Vec<f64>>>,
    pub damping: Option<Vec<Vec<f64>>>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub masses: Option<Vec<f64>>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub springs: Option<Vec<SpringInput>>,
    pub rayleigh: Option<Rayleigh>,
    pub modal_damping: Option<ModalDamping>,
}

/// A spring (with an optional parallel dashpot) between two DOFs, or from one
/// DOF to the ground.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringInput {
    pub dofs: Vec<Count>,
    pub stiffness: f64,
    pub damping: Option<f64>,
}

/// A spring of a lumped model.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(as = Spring)]
pub struct SpringDoc {
    /// `[i, j]` between DOFs i and j (0-based, different), or `[i]` from DOF i
    /// to the ground.
    #[schema(value_type = Vec<DofIndexDoc>, min_items = 1, max_items = 2)]
    pub dofs: Vec<usize>,
    /// Stiffness k [N/m].
    #[schema(minimum = 0, maximum = 1e12)]
    pub stiffness: f64,
    /// Parallel dashpot c [N·s/m]; default 0.
    #[schema(minimum = 0, maximum = 1e12)]
    pub damping: Option<f64>,
}

/// Rayleigh damping C += αM + βK.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Rayleigh {
    /// α [1/s].
    #[schema(minimum = 0, maximum = 1e12)]
    pub alpha: f64,
    /// β [s].
    #[schema(minimum = 0, maximum = 1e12)]
    pub beta: f64,
}

/// Modal damping ratios: one for every mode, or one per mode (ascending).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum ModalDamping {
    All(f64),
    PerMode(Vec<f64>),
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

/// n×n matrices as lists of rows.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DenseModel {
    /// Mass matrix M [kg] as rows (n×n, need not be symmetric).
    #[schema(value_type = Vec<MatrixRowDoc>, min_items = 1, max_items = 2000)]
    pub mass: Vec<Vec<f64>>,
    /// Stiffness matrix K [N/m] as rows (n×n).
    #[schema(value_type = Vec<MatrixRowDoc>, min_items = 1, max_items = 2000)]
    pub stiffness: Vec<Vec<f64>>,
    /// Damping matrix C [N·s/m] as rows (n×n); default none.
    #[schema(value_type = Option<Vec<MatrixRowDoc>>, max_items = 2000)]
    pub damping: Option<Vec<Vec<f64>>>,
    pub rayleigh: Option<Rayleigh>,
    #[schema(value_type = Option<ModalDampingDoc>)]
    pub modal_damping: Option<ModalDamping>,
}

/// Masses on springs.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LumpedModel {
    /// Mass of each DOF [kg]: at most --max-dofs (2000) for dense work, or
    /// --max-sparse-dofs (200 000) for the k lowest modes.
    #[schema(min_items = 1, max_items = 200000)]
    pub masses: Vec<PositiveMass>,
    /// Springs and dashpots: at most --max-springs (1 000 000).
    #[schema(max_items = 1_000_000)]
    pub springs: Vec<SpringDoc>,
    pub rayleigh: Option<Rayleigh>,
    #[schema(value_type = Option<ModalDampingDoc>)]
    pub modal_damping: Option<ModalDamping>,
}

/// A mass [kg].
#[derive(Deserialize, ToSchema)]
#[schema(as = PositiveMass, minimum = 1e-15, maximum = 1e12)]
pub struct PositiveMass(pub f64);

/// A linear model: dense matrices, or lumped masses and springs; optional
/// Rayleigh or modal damping on top.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = Model)]
pub enum ModelDoc {
    Dense(DenseModel),
    Lumped(LumpedModel),
}

fn matrix(check: &mut Check, p: &str, rows: &[Vec<f64>], n: usize) -> Option<DMatrix<f64>> {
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
        if let Some(j) = row
            .iter()
            .position(|v| !(v.is_finite() && v.abs() <= MAX_MAGNITUDE))
        {
            check.fail(
                format!("{p}/{i}/{j}"),
                "must be a finite number with |value| ≤ 1e12",
            );
            return None;
        }
    }
    Some(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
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
        let dense = self.mass.is_some() || self.stiffness.is_some() || self.damping.is_some();
        let lumped = self.masses.is_some() || self.springs.is_some();
        let mut model = match (dense, lumped) {
            (true, true) => {
                check.fail(p, "give either dense matrices (mass, stiffness, damping) or a lumped model (masses, springs), not both");
                return None;
            }
            (false, false) => {
                check.fail(
                    format!("{p}/mass"),
                    "required: give mass and stiffness matrices, or masses and springs",
                );
                return None;
            }
            (true, false) => self.dense(check, p, sizes.dofs)?,
            (false, true) => self.lumped(check, p, sizes)?,
        };
        let n = model.dofs();
        if let Some(r) = self.rayleigh {
            let a = check.non_negative(&format!("{p}/rayleigh/alpha"), r.alpha);
            let b = check.non_negative(&format!("{p}/rayleigh/beta"), r.beta);
            model.add_rayleigh(a, b);
        }
        if let Some(md) = &self.modal_damping {
            let zetas = match md {
                ModalDamping::All(z) => vec![*z],
                ModalDamping::PerMode(z) => {
                    if z.len() != n {
                        check.rule(
                            Rule::Sizes,
                            format!("{p}/modal_damping"),
                            format!("needs one ratio per mode ({n}), got {}", z.len()),
                        );
                    }
                    z.clone()
                }
            };
            for (i, &z) in zetas.iter().enumerate() {
                let ptr = match md {
                    ModalDamping::All(_) => format!("{p}/modal_damping"),
                    ModalDamping::PerMode(_) => format!("{p}/modal_damping/{i}"),
                };
                check.range(&ptr, z, 0.0, MAX_DAMPING_RATIO);
            }
            if check.is_ok()
                && let Err(e) = model.add_modal_damping(&zetas)
            {
                check.rule(Rule::Domain, format!("{p}/modal_damping"), e.to_string());
            }
        }
        check.is_ok().then_some(model)
    }

    fn dense(&self, check: &mut Check, p: &str, max_dofs: usize) -> Option<Model> {
        let (Some(m), Some(k)) = (&self.mass, &self.stiffness) else {
            let missing = if self.mass.is_none() {
                "mass"
            } else {
                "stiffness"
            };
            check.fail(format!("{p}/{missing}"), "required with dense matrices");
            return None;
        };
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
        let damping = self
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

    fn lumped(&self, check: &mut Check, p: &str, sizes: ModelSizes) -> Option<Model> {
        let (masses, springs) = self.lumped_parts(check, p, sizes)?;
        Some(assemble(&masses, &springs))
    }

    /// Whether this is a lumped model with more than `dofs` masses.
    pub fn lumped_above(&self, dofs: usize) -> bool {
        self.masses.as_ref().is_some_and(|m| m.len() > dofs) && self.mass.is_none()
    }

    /// Whether any damping is given.
    pub fn has_damping(&self) -> bool {
        self.damping.is_some()
            || self.rayleigh.is_some()
            || self.modal_damping.is_some()
            || self
                .springs
                .iter()
                .flatten()
                .any(|s| s.damping.is_some_and(|c| c != 0.0))
    }

    /// Checks a lumped model's masses and springs without assembling them.
    pub fn lumped_parts(
        &self,
        check: &mut Check,
        p: &str,
        sizes: ModelSizes,
    ) -> Option<(Vec<f64>, Vec<Spring>)> {
        let (max_dofs, max_springs) = (sizes.dofs, sizes.springs);
        let Some(masses) = &self.masses else {
            check.fail(format!("{p}/masses"), "required with springs");
            return None;
        };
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
        for (i, &m) in masses.iter().enumerate() {
            check.range(&format!("{p}/masses/{i}"), m, MIN_MAGNITUDE, MAX_MAGNITUDE);
        }
        let Some(given) = self.springs.as_deref() else {
            check.fail(
                format!("{p}/springs"),
                "required with masses (may be empty)",
            );
            return None;
        };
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
        let mut springs = Vec::new();
        for (s, sp) in given.iter().enumerate() {
            let sp_p = format!("{p}/springs/{s}");
            let k = check.non_negative(&format!("{sp_p}/stiffness"), sp.stiffness);
            let c = check.non_negative(&format!("{sp_p}/damping"), sp.damping.unwrap_or(0.0));
            let idx: Vec<usize> = sp.dofs.iter().map(|d| d.0).collect();
            for (t, &i) in idx.iter().enumerate() {
                if i >= n {
                    check.rule(
                        Rule::Indices,
                        format!("{sp_p}/dofs/{t}"),
                        format!("DOF {i} is out of range: the model has {n} DOFs (0-based)"),
                    );
                }
            }
            match idx.as_slice() {
                [i] => springs.push(Spring {
                    i: *i,
                    j: None,
                    stiffness: k,
                    damping: c,
                }),
                [i, j] if i != j => springs.push(Spring {
                    i: *i,
                    j: Some(*j),
                    stiffness: k,
                    damping: c,
                }),
                [_, _] => check.rule(
                    Rule::Indices,
                    format!("{sp_p}/dofs"),
                    "a spring joins two different DOFs (use one index for the ground)",
                ),
                _ => check.fail(
                    format!("{sp_p}/dofs"),
                    "one index (to the ground) or two (between DOFs)",
                ),
            }
        }
        check.is_ok().then(|| (masses.clone(), springs))
    }
}

/// Harmonic forces f_j cos(ωt + θ_j), as sent.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceInput {
    /// f_j [N], one per DOF.
    #[schema(value_type = Vec<SignedValue>, min_items = 1, max_items = 2000)]
    pub amplitude: Vec<f64>,
    /// θ_j [rad], one per DOF; default 0.
    #[schema(value_type = Option<Vec<PhaseValue>>, max_items = 2000)]
    pub phase_rad: Option<Vec<f64>>,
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
        for (i, &f) in self.amplitude.iter().enumerate() {
            check.signed(&format!("{p}/amplitude/{i}"), f);
        }
        let phase = self
            .phase_rad
            .clone()
            .unwrap_or_else(|| vec![0.0; self.amplitude.len()]);
        if phase.len() != self.amplitude.len() {
            check.rule(
                Rule::Sizes,
                format!("{p}/phase_rad"),
                format!("needs one phase per DOF ({n}), got {}", phase.len()),
            );
        }
        for (i, &t) in phase.iter().enumerate() {
            check.range(&format!("{p}/phase_rad/{i}"), t, -1e6, 1e6);
        }
        if !check.is_ok() {
            return DVector::zeros(0);
        }
        complex_force(&self.amplitude, &phase)
    }
}
