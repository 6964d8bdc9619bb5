//! The SDOF system and excitation of a request, and their checks.

use crate::api::rules::Rule;

use crate::api::common::{Frequency, PositiveFrequency};
use crate::api::domain::{MagnitudeValue, Mass, RatioValue, Stiffness};
use crate::http::validate::Check;
use crate::solver::SolverError;
use crate::solver::sdof::Sdof;
use crate::solver::sdof::forced::{Drive, ExcitationKind};
use crate::solver::sdof::rotor;

crate::api::shapes::one_of! {
    /// A single-degree-of-freedom system: `{mass, stiffness, damping?}` or
    /// `{natural_frequency, damping_ratio?, stiffness?}`.
    pub enum SdofInput as "Sdof" from SdofFields {
        fields {
            mass: Mass,
            stiffness: Stiffness,
            damping: MagnitudeValue,
            natural_frequency: PositiveFrequency,
            damping_ratio: RatioValue,
        }
        /// Physical form: m ẍ + c ẋ + k x = k C + F(t).
        Physical(PhysicalSdof) {
            /// Mass m [kg]. With rotor excitation, the mass without the rotor.
            mass: Mass,
            /// Stiffness k [N/m].
            stiffness: Stiffness,
            /// Dashpot coefficient c [N·s/m]; default 0.
            damping: Option<MagnitudeValue>,
        }
        /// Modal form: (1/ωn²)ẍ + (2ζ/ωn)ẋ + x = C + K·F(t).
        Modal(ModalSdof) given(natural_frequency, damping_ratio) {
            /// Undamped natural frequency ωn (of the whole machine, rotor included).
            natural_frequency: PositiveFrequency,
            /// Damping ratio ζ (dimensionless); default 0.
            damping_ratio: Option<RatioValue>,
            /// Stiffness k [N/m]: needed to turn a force into a displacement
            /// (K = 1/k) and for rotor excitation (K = m₀ωn²/k).
            stiffness: Option<Stiffness>,
        }
    }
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
    /// The system in standard form (pointer `p`, e.g. "/system"): the
    /// physical form must give ωn and ζ in range ([`Rule::Domain`]).
    pub fn check(&self, check: &mut Check, p: &str) -> Option<System> {
        match self {
            SdofInput::Modal(modal) => {
                let wn = modal.natural_frequency.rad_s();
                let z = modal.damping_ratio.map_or(0.0, RatioValue::get);
                let sdof = match Sdof::new(wn, z) {
                    Ok(sdof) => sdof,
                    Err(e) => {
                        check.rule(Rule::Domain, p, e.to_string());
                        return None;
                    }
                };
                let stiffness = modal.stiffness.map(Stiffness::get);
                let physical = stiffness.map(|k| sdof.physical(k));
                Some(System {
                    sdof,
                    mass: physical.map(|(m, _)| m),
                    stiffness,
                    damping: physical.map(|(_, c)| c),
                    physical: false,
                })
            }
            SdofInput::Physical(physical) => {
                let (m, k) = (physical.mass.get(), physical.stiffness.get());
                let c = physical.damping.map_or(0.0, MagnitudeValue::get);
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
    }
}

crate::api::common::tag!(ForceTag, "force");
crate::api::common::tag!(BaseTag, "base");
crate::api::common::tag!(RotorTag, "rotor");

crate::api::shapes::one_of! {
    /// A harmonic excitation: force, base motion or rotor, by `kind`.
    pub enum ExcitationInput as "Excitation" from ExcitationFields {
        fields {
            kind: String,
            amplitude: MagnitudeValue,
            frequency: Frequency,
            rotor_mass: Mass,
            eccentricity: MagnitudeValue,
        }
        /// External force F₀ sin ωt on the mass (needs the stiffness: K = 1/k).
        Force(ForceExcitation) kind ForceTag {
            /// Force amplitude F₀ [N].
            amplitude: MagnitudeValue,
            frequency: Frequency,
        }
        /// Base motion y = Y₀ sin ωt through the spring and dashpot (K = 1).
        Base(BaseExcitation) kind BaseTag {
            /// Base displacement amplitude Y₀ [m].
            amplitude: MagnitudeValue,
            frequency: Frequency,
        }
        /// Rotating unbalance: mass m₀ on a crank of length Y₀ turning at ω
        /// (K = m₀/(m + m₀); in the modal form needs the stiffness).
        Rotor(RotorExcitation) kind RotorTag {
            /// Eccentric rotor mass m₀ [kg].
            rotor_mass: Mass,
            /// Crank length Y₀ [m].
            eccentricity: MagnitudeValue,
            frequency: Frequency,
        }
    }
}

crate::api::shapes::one_of! {
    /// The excitation of a sweep (its frequency comes from the grid).
    pub enum SweepExcitation from SweepExcitationFields {
        fields {
            kind: String,
            amplitude: MagnitudeValue,
            rotor_mass: Mass,
            eccentricity: MagnitudeValue,
        }
        /// A force of amplitude F₀ in a sweep.
        Force(SweepForce) kind ForceTag {
            /// Force amplitude F₀ [N].
            amplitude: MagnitudeValue,
        }
        /// Base motion of amplitude Y₀ in a sweep.
        Base(SweepBase) kind BaseTag {
            /// Base displacement amplitude Y₀ [m].
            amplitude: MagnitudeValue,
        }
        /// A rotating unbalance in a sweep.
        Rotor(SweepRotor) kind RotorTag {
            /// Eccentric rotor mass m₀ [kg].
            rotor_mass: Mass,
            /// Crank length Y₀ [m].
            eccentricity: MagnitudeValue,
        }
    }
}

/// What drives the system, whatever its frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Load {
    /// A force of amplitude F₀ [N].
    Force(f64),
    /// Base motion of amplitude Y₀ [m].
    Base(f64),
    /// A rotor of mass m₀ [kg] on a crank of length Y₀ [m].
    Rotor { mass: f64, eccentricity: f64 },
}

impl ExcitationInput {
    /// The load and its angular frequency ω [rad/s].
    pub fn load(&self) -> (Load, f64) {
        match self {
            ExcitationInput::Force(f) => (Load::Force(f.amplitude.get()), f.frequency.rad_s()),
            ExcitationInput::Base(b) => (Load::Base(b.amplitude.get()), b.frequency.rad_s()),
            ExcitationInput::Rotor(r) => (
                Load::Rotor {
                    mass: r.rotor_mass.get(),
                    eccentricity: r.eccentricity.get(),
                },
                r.frequency.rad_s(),
            ),
        }
    }
}

impl SweepExcitation {
    /// The load of every frequency of the sweep.
    pub fn load(&self) -> Load {
        match self {
            SweepExcitation::Force(f) => Load::Force(f.amplitude.get()),
            SweepExcitation::Base(b) => Load::Base(b.amplitude.get()),
            SweepExcitation::Rotor(r) => Load::Rotor {
                mass: r.rotor_mass.get(),
                eccentricity: r.eccentricity.get(),
            },
        }
    }
}

/// A checked system and excitation: the standard form seen by the
/// excitation (for a rotor, ωn and ζ of the mass plus rotor), the static
/// gain K times the amplitude, and ω (NaN in a sweep).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excited {
    pub system: System,
    pub drive: Drive,
}

impl Load {
    /// The load at ω (NaN in a sweep) on the system (pointer `p`, e.g.
    /// "/excitation"; `sys_p` the system's): a force needs the stiffness
    /// and a rotor the machine's mass ([`Rule::Excitation`]).
    pub fn check(
        self,
        check: &mut Check,
        (p, sys_p): (&str, &str),
        system: Option<System>,
        omega: f64,
    ) -> Option<Excited> {
        let system = system?;
        let (kind, gain, amplitude, sdof) = match self {
            Load::Base(a) => (ExcitationKind::Base, 1.0, a, system.sdof),
            Load::Force(a) => {
                let Some(k) = system.stiffness else {
                    check.rule(
                        Rule::Excitation,
                        format!("{sys_p}/stiffness"),
                        "a force excitation needs the stiffness to turn force into displacement (K = 1/k)",
                    );
                    return None;
                };
                (ExcitationKind::Force, 1.0 / k, a, system.sdof)
            }
            Load::Rotor { mass, eccentricity } => {
                let (gain, sdof) = rotor(check, (p, sys_p), mass, &system)?;
                (ExcitationKind::Rotor, gain, eccentricity, sdof)
            }
        };
        Some(Excited {
            system: System { sdof, ..system },
            drive: Drive {
                kind,
                gain,
                amplitude,
                omega,
            },
        })
    }
}

/// Rotor excitation: the gain and standard form of
/// [`rotor::on_physical`] or [`rotor::on_modal`].
fn rotor(
    check: &mut Check,
    (p, sys_p): (&str, &str),
    m0: f64,
    system: &System,
) -> Option<(f64, Sdof)> {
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
        Ok((sdof, gain)) => Some((gain, sdof)),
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
