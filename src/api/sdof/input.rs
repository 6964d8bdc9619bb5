//! The SDOF system and excitation of a request, and their checks.

use crate::api::rules::Rule;
use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::common::{Frequency, PositiveFrequency, PositiveFrequencyDoc};
use crate::api::domain::{MagnitudeValue, Mass, RatioValue, Stiffness};
use crate::http::validate::Check;
use crate::solver::SolverError;
use crate::solver::sdof::Sdof;
use crate::solver::sdof::forced::{Drive, ExcitationKind};
use crate::solver::sdof::rotor;

/// An SDOF system as sent: physical or modal form (see [`SdofDoc`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SdofInput {
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub mass: Option<Mass>,
    pub stiffness: Option<Stiffness>,
    pub damping: Option<MagnitudeValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub natural_frequency: Option<PositiveFrequency>,
    pub damping_ratio: Option<RatioValue>,
}

/// Physical form: m ẍ + c ẋ + k x = k C + F(t).
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PhysicalSdof {
    /// Mass m [kg]. With rotor excitation, the mass without the rotor.
    pub mass: Mass,
    /// Stiffness k [N/m].
    pub stiffness: Stiffness,
    /// Dashpot coefficient c [N·s/m]; default 0.
    pub damping: Option<MagnitudeValue>,
}

/// Modal form: (1/ωn²)ẍ + (2ζ/ωn)ẋ + x = C + K·F(t).
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ModalSdof {
    /// Undamped natural frequency ωn (of the whole machine, rotor included).
    #[schema(value_type = PositiveFrequencyDoc)]
    pub natural_frequency: PositiveFrequency,
    /// Damping ratio ζ (dimensionless); default 0.
    pub damping_ratio: Option<RatioValue>,
    /// Stiffness k [N/m]: needed to turn a force into a displacement
    /// (K = 1/k) and for rotor excitation (K = m₀ωn²/k).
    pub stiffness: Option<Stiffness>,
}

/// A single-degree-of-freedom system: `{mass, stiffness, damping?}` or
/// `{natural_frequency, damping_ratio?, stiffness?}`.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = Sdof)]
pub enum SdofDoc {
    Physical(PhysicalSdof),
    Modal(ModalSdof),
}

/// A checked system with whatever physical parameters it determines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct System {
    pub sdof: Sdof,
    pub mass: Option<f64>,
    pub stiffness: Option<f64>,
    pub damping: Option<f64>,
    pub physical: bool,
}

impl SdofInput {
    /// Checks the form and ranges (pointer `p`, e.g. "/system").
    pub fn check(&self, check: &mut Check, p: &str) -> Option<System> {
        let modal = self.natural_frequency.is_some() || self.damping_ratio.is_some();
        let physical = self.mass.is_some() || self.damping.is_some();
        if modal && physical {
            check.fail(
                p,
                "give either the physical form (mass, stiffness, damping) or the modal form (natural_frequency, damping_ratio, stiffness), not a mix",
            );
            return None;
        }
        let stiffness = self.stiffness.map(Stiffness::get);
        if let Some(f) = &self.natural_frequency {
            let wn = f.rad_s(check, &format!("{p}/natural_frequency"));
            let z = self.damping_ratio.map_or(0.0, RatioValue::get);
            let sdof = Sdof::new(wn, z).ok()?;
            let physical = stiffness.map(|k| sdof.physical(k));
            return check.is_ok().then_some(System {
                sdof,
                mass: physical.map(|(m, _)| m),
                stiffness,
                damping: physical.map(|(_, c)| c),
                physical: false,
            });
        }
        if modal {
            check.fail(
                format!("{p}/natural_frequency"),
                "required in the modal form",
            );
            return None;
        }
        let Some(m) = self.mass else {
            check.fail(
                format!("{p}/mass"),
                "required: give mass and stiffness (physical form) or natural_frequency (modal form)",
            );
            return None;
        };
        let m = m.get();
        if stiffness.is_none() {
            check.fail(format!("{p}/stiffness"), "required in the physical form");
        }
        let c = self.damping.map_or(0.0, MagnitudeValue::get);
        let k = stiffness?;
        if !check.is_ok() {
            return None;
        }
        match Sdof::from_physical(m, k, c) {
            Ok(sdof) => Some(System {
                sdof,
                mass: Some(m),
                stiffness: Some(k),
                damping: Some(c),
                physical: true,
            }),
            Err(e) => {
                check.rule(Rule::Domain, p, e.to_string());
                None
            }
        }
    }
}

/// Kind of excitation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    Force,
    Base,
    Rotor,
}

/// A harmonic excitation as sent (see [`ExcitationDoc`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcitationInput {
    pub kind: Kind,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub amplitude: Option<MagnitudeValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub frequency: Option<Frequency>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub rotor_mass: Option<Mass>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub eccentricity: Option<MagnitudeValue>,
}

crate::api::common::tag!(ForceTag, "force");
crate::api::common::tag!(BaseTag, "base");
crate::api::common::tag!(RotorTag, "rotor");

/// External force F₀ sin ωt on the mass (needs the stiffness: K = 1/k).
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceExcitation {
    pub kind: ForceTag,
    /// Force amplitude F₀ [N].
    pub amplitude: MagnitudeValue,
    #[schema(value_type = crate::api::common::FrequencyDoc)]
    pub frequency: Frequency,
}

/// Base motion y = Y₀ sin ωt through the spring and dashpot (K = 1).
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseExcitation {
    pub kind: BaseTag,
    /// Base displacement amplitude Y₀ [m].
    pub amplitude: MagnitudeValue,
    #[schema(value_type = crate::api::common::FrequencyDoc)]
    pub frequency: Frequency,
}

/// Rotating unbalance: mass m₀ on a crank of length Y₀ turning at ω
/// (K = m₀/(m + m₀); in the modal form needs the stiffness).
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RotorExcitation {
    pub kind: RotorTag,
    /// Eccentric rotor mass m₀ [kg].
    pub rotor_mass: Mass,
    /// Crank length Y₀ [m].
    pub eccentricity: MagnitudeValue,
    #[schema(value_type = crate::api::common::FrequencyDoc)]
    pub frequency: Frequency,
}

/// A harmonic excitation: force, base motion or rotor, by `kind`.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = Excitation, discriminator(property_name = "kind", mapping(
    ("force" = "#/components/schemas/ForceExcitation"),
    ("base" = "#/components/schemas/BaseExcitation"),
    ("rotor" = "#/components/schemas/RotorExcitation"),
)))]
pub enum ExcitationDoc {
    Force(ForceExcitation),
    Base(BaseExcitation),
    Rotor(RotorExcitation),
}

/// A force of amplitude F₀ in a sweep.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepForce {
    pub kind: ForceTag,
    /// Force amplitude F₀ [N].
    pub amplitude: MagnitudeValue,
}

/// Base motion of amplitude Y₀ in a sweep.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepBase {
    pub kind: BaseTag,
    /// Base displacement amplitude Y₀ [m].
    pub amplitude: MagnitudeValue,
}

/// A rotating unbalance in a sweep.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepRotor {
    pub kind: RotorTag,
    /// Eccentric rotor mass m₀ [kg].
    pub rotor_mass: Mass,
    /// Crank length Y₀ [m].
    pub eccentricity: MagnitudeValue,
}

/// The excitation of a sweep (its frequency comes from the grid).
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = SweepExcitation, discriminator(property_name = "kind", mapping(
    ("force" = "#/components/schemas/SweepForce"),
    ("base" = "#/components/schemas/SweepBase"),
    ("rotor" = "#/components/schemas/SweepRotor"),
)))]
pub enum SweepExcitationDoc {
    Force(SweepForce),
    Base(SweepBase),
    Rotor(SweepRotor),
}

/// A checked system and excitation: the standard form seen by the
/// excitation (for a rotor, ωn and ζ of the mass plus rotor), the static
/// gain K times the amplitude, and ω (NaN in a sweep).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excited {
    pub system: System,
    pub drive: Drive,
}

impl ExcitationInput {
    /// Checks the excitation against the system (pointer `p`, e.g.
    /// "/excitation"; `sys_p` the system's). `sweep` forbids a frequency.
    pub fn check(
        &self,
        check: &mut Check,
        p: &str,
        sys_p: &str,
        system: Option<System>,
        sweep: bool,
    ) -> Option<Excited> {
        let omega = match (&self.frequency, sweep) {
            (Some(_), true) => {
                check.fail(
                    format!("{p}/frequency"),
                    "not allowed in a sweep: the frequencies come from `frequencies`",
                );
                f64::NAN
            }
            (Some(f), false) => f.rad_s(check, &format!("{p}/frequency")),
            (None, true) => f64::NAN,
            (None, false) => {
                check.fail(format!("{p}/frequency"), "required");
                f64::NAN
            }
        };
        let mut forbid = |name: &str, present: bool| {
            if present {
                check.fail(
                    format!("{p}/{name}"),
                    format!("not a field of a {:?} excitation", self.kind).to_lowercase(),
                );
            }
        };
        match self.kind {
            Kind::Force | Kind::Base => {
                forbid("rotor_mass", self.rotor_mass.is_some());
                forbid("eccentricity", self.eccentricity.is_some());
            }
            Kind::Rotor => forbid("amplitude", self.amplitude.is_some()),
        }
        let system = system?;
        let (kind, gain, amplitude, sdof) = match self.kind {
            Kind::Force | Kind::Base => {
                let Some(a) = self.amplitude else {
                    check.fail(format!("{p}/amplitude"), "required");
                    return None;
                };
                let a = a.get();
                if self.kind == Kind::Base {
                    (ExcitationKind::Base, 1.0, a, system.sdof)
                } else {
                    let Some(k) = system.stiffness else {
                        check.rule(Rule::Excitation,
                            format!("{sys_p}/stiffness"),
                            "a force excitation needs the stiffness to turn force into displacement (K = 1/k)",
                        );
                        return None;
                    };
                    (ExcitationKind::Force, 1.0 / k, a, system.sdof)
                }
            }
            Kind::Rotor => rotor(check, p, sys_p, self, &system)?,
        };
        check
            .is_ok()
            .then_some(Excited {
                system,
                drive: Drive {
                    kind,
                    gain,
                    amplitude,
                    omega,
                },
            })
            .map(|mut e| {
                e.system.sdof = sdof;
                e
            })
    }
}

/// Rotor excitation: the standard form and gain of
/// [`rotor::on_physical`] or [`rotor::on_modal`].
fn rotor(
    check: &mut Check,
    p: &str,
    sys_p: &str,
    e: &ExcitationInput,
    system: &System,
) -> Option<(ExcitationKind, f64, f64, Sdof)> {
    let (Some(m0), Some(y0)) = (e.rotor_mass, e.eccentricity) else {
        if e.rotor_mass.is_none() {
            check.fail(format!("{p}/rotor_mass"), "required");
        }
        if e.eccentricity.is_none() {
            check.fail(format!("{p}/eccentricity"), "required");
        }
        return None;
    };
    let (m0, y0) = (m0.get(), y0.get());
    let drive = match (
        system.physical,
        system.mass,
        system.stiffness,
        system.damping,
    ) {
        (true, Some(m), Some(k), Some(c)) => rotor::on_physical(m, k, c, m0),
        (false, Some(_), Some(k), _) => {
            rotor::on_modal(&system.sdof, k, m0).map(|gain| (system.sdof, gain))
        }
        _ => {
            check.rule(
                Rule::Excitation,
                format!("{sys_p}/stiffness"),
                "rotor excitation in the modal form needs the stiffness (K = m₀ωn²/k)",
            );
            return None;
        }
    };
    match drive {
        Ok((sdof, gain)) => Some((ExcitationKind::Rotor, gain, y0, sdof)),
        Err(SolverError::InvalidInput {
            parameter: "rotor_mass",
            condition,
            message,
        }) => {
            check.rule(condition.into(), format!("{p}/rotor_mass"), message);
            None
        }
        Err(err) => {
            check.rule(Rule::Domain, sys_p, err.to_string());
            None
        }
    }
}
