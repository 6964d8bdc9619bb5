//! Response of an SDOF system to a load that is any function of time: a
//! force on the mass or an acceleration of the support, sampled or of a
//! built-in shape (exact by [`crate::solver::response`]), or periodic
//! (the steady state as the sum of its harmonics' answers, 5.4).
//!
//! Force: ẍ + 2ζωn ẋ + ωn² x = (ωn²/k) F(t) (5.4.1 with K = 1/k, m = k/ωn²).
//! Base acceleration a(t): the motion z = x − y relative to the support
//! obeys z̈ + 2ζωn ż + ωn² z = −a(t), and the mass's absolute acceleration
//! is ẍ = z̈ + a = −2ζωn ż − ωn² z.

use nalgebra::DMatrix;

use super::Sdof;
use crate::solver::deadline::CHECK_EVERY;
use crate::solver::linalg::C64;
use crate::solver::response::input::Input;
use crate::solver::response::{self, Plant};
use crate::solver::{Deadline, SolverError, SolverResult, all_finite};

/// What the load is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Support {
    /// A force [N] on the mass of a system of stiffness k [N/m].
    Force { stiffness: f64 },
    /// An acceleration [m/s²] of the support.
    BaseAcceleration,
}

/// The motion on the requested instants. Displacement, velocity and
/// acceleration are the mass's own for a force, and relative to the
/// support for a base acceleration, which adds the absolute ones (the
/// support starting at rest at 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Transient {
    pub load: Vec<f64>,
    pub displacement: Vec<f64>,
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
    pub absolute_displacement: Option<Vec<f64>>,
    pub absolute_acceleration: Option<Vec<f64>>,
}

/// The state-space form: y = [x, ẋ] for a force (B = [0, ωn²/k]); y = [z,
/// ż, d, ḋ] for a base acceleration, with the support's displacement d
/// carried along (B = [0, −1, 0, 1]), so that the absolute displacement
/// z + d is as exact as z.
pub fn plant(sys: &Sdof, support: Support) -> Plant {
    let (w, z) = (sys.omega_n, sys.zeta);
    let (k2, c2) = (-w * w, -2.0 * z * w);
    match support {
        Support::Force { stiffness } => Plant {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, k2, c2]),
            b: DMatrix::from_row_slice(2, 1, &[0.0, w * w / stiffness]),
        },
        Support::BaseAcceleration => Plant {
            a: DMatrix::from_row_slice(
                4,
                4,
                &[
                    0.0, 1.0, 0.0, 0.0, //
                    k2, c2, 0.0, 0.0, //
                    0.0, 0.0, 0.0, 1.0, //
                    0.0, 0.0, 0.0, 0.0,
                ],
            ),
            b: DMatrix::from_row_slice(4, 1, &[0.0, -1.0, 0.0, 1.0]),
        },
    }
}

/// The response to `input` from x(t₀) = x₀, ẋ(t₀) = v₀ (relative for a
/// base acceleration), exact for the input's pieces.
#[allow(clippy::too_many_arguments)]
pub fn transient(
    sys: &Sdof,
    support: Support,
    input: &Input,
    t0: f64,
    (x0, v0): (f64, f64),
    times: &[f64],
    deadline: &Deadline,
) -> SolverResult<Transient> {
    let p = plant(sys, support);
    let y0: Vec<f64> = match support {
        Support::Force { .. } => vec![x0, v0],
        Support::BaseAcceleration => vec![x0, v0, 0.0, 0.0],
    };
    let r = response::respond(&p, input, t0, &y0, times, deadline)?;
    let row = |i: usize| -> Vec<f64> { r.states.row(i).iter().copied().collect() };
    let load: Vec<f64> = r.inputs.row(0).iter().copied().collect();
    let (x, v) = (row(0), row(1));
    // ẍ = A₂·y + B₂ u: the equation of motion, with the load from the right
    let relative: Vec<f64> = (0..times.len())
        .map(|i| p.a[(1, 0)] * x[i] + p.a[(1, 1)] * v[i] + p.b[(1, 0)] * load[i])
        .collect();
    let out = match support {
        Support::Force { .. } => Transient {
            load,
            displacement: x,
            velocity: v,
            acceleration: relative,
            absolute_displacement: None,
            absolute_acceleration: None,
        },
        Support::BaseAcceleration => {
            let d = row(2);
            let absolute_acceleration = (0..times.len())
                .map(|i| p.a[(1, 0)] * x[i] + p.a[(1, 1)] * v[i])
                .collect();
            Transient {
                load,
                absolute_displacement: Some(x.iter().zip(&d).map(|(a, b)| a + b).collect()),
                displacement: x,
                velocity: v,
                acceleration: relative,
                absolute_acceleration: Some(absolute_acceleration),
            }
        }
    };
    out.check_finite()?;
    Ok(out)
}

/// One harmonic of a periodic load: a cos nΩt + b sin nΩt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    pub order: u64,
    pub cosine: f64,
    pub sine: f64,
}

/// The steady state under the periodic load mean + Σ aₙ cos nΩt + bₙ sin nΩt
/// (5.4): each harmonic's complex amplitude (aₙ − i bₙ) times the
/// receptance H(nΩ) = g/(ωn² − (nΩ)² + 2iζωn nΩ) (g = ωn²/k for a force,
/// −1 for a base acceleration), summed; a base acceleration must have no
/// mean, and its support moves by −(aₙ − i bₙ)/(nΩ)² per harmonic.
pub fn periodic(
    sys: &Sdof,
    support: Support,
    omega: f64,
    mean: f64,
    harmonics: &[Harmonic],
    times: &[f64],
    deadline: &Deadline,
) -> SolverResult<Transient> {
    let (w, z) = (sys.omega_n, sys.zeta);
    let gain = match support {
        Support::Force { stiffness } => w * w / stiffness,
        Support::BaseAcceleration => -1.0,
    };
    let mut amplitudes = Vec::with_capacity(harmonics.len());
    for h in harmonics {
        let big = h.order as f64 * omega;
        let denominator = C64::new(w * w - big * big, 2.0 * z * w * big);
        if denominator.norm() == 0.0 {
            return Err(SolverError::Resonance { omega_rad_s: big });
        }
        let load = C64::new(h.cosine, -h.sine);
        amplitudes.push((big, load, load * gain / denominator));
    }
    let n = times.len();
    let static_x = gain * mean / (w * w);
    let mut out = Transient {
        load: vec![mean; n],
        displacement: vec![static_x; n],
        velocity: vec![0.0; n],
        acceleration: vec![0.0; n],
        absolute_displacement: None,
        absolute_acceleration: None,
    };
    let mut support_x = vec![0.0; n];
    for (i, &t) in times.iter().enumerate() {
        if i % CHECK_EVERY == 0 {
            deadline.check()?;
        }
        for &(big, load, x) in &amplitudes {
            let e = C64::from_polar(1.0, big * t);
            out.load[i] += (load * e).re;
            out.displacement[i] += (x * e).re;
            out.velocity[i] += (x * e * C64::new(0.0, big)).re;
            out.acceleration[i] -= big * big * (x * e).re;
            support_x[i] -= (load * e).re / (big * big);
        }
    }
    if support == Support::BaseAcceleration {
        out.absolute_acceleration = Some(
            out.acceleration
                .iter()
                .zip(&out.load)
                .map(|(a, g)| a + g)
                .collect(),
        );
        out.absolute_displacement = Some(
            out.displacement
                .iter()
                .zip(&support_x)
                .map(|(a, b)| a + b)
                .collect(),
        );
    }
    out.check_finite()?;
    Ok(out)
}

/// The force on the support through the spring and the dashpot,
/// F = k x + c ẋ with c = 2ζ√(km), m = k/ωn² (relative motion for a base
/// acceleration).
pub fn transmitted_force(sys: &Sdof, stiffness: f64, motion: &Transient) -> Vec<f64> {
    let c = 2.0 * sys.zeta * stiffness / sys.omega_n;
    motion
        .displacement
        .iter()
        .zip(&motion.velocity)
        .map(|(x, v)| stiffness * x + c * v)
        .collect()
}

impl Transient {
    fn check_finite(&self) -> SolverResult<()> {
        all_finite("displacement", &self.displacement)?;
        all_finite("velocity", &self.velocity)?;
        all_finite("acceleration", &self.acceleration)?;
        for s in [&self.absolute_displacement, &self.absolute_acceleration]
            .into_iter()
            .flatten()
        {
            all_finite("displacement", s)?;
        }
        Ok(())
    }
}
