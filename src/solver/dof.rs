//! Counting degrees of freedom (5.2.4): n = 3r + 2p − N_c in 2D,
//! n = 6r + 3p − N_c in 3D.

use super::{SolverError, SolverResult};

/// A kind of connection, counted by the constraint table of 5.2.4 (2D) and
/// its usual 3D counterpart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Joint {
    /// Roller: prevents motion in one direction (2D 1, 3D 1).
    Roller,
    /// Rigid massless link: prevents relative motion along the link (1, 1).
    RigidLink,
    /// Pin (2D) or hinge (3D): 2 in 2D, 5 in 3D.
    Pin,
    /// Slider (prismatic joint): 2 in 2D, 5 in 3D.
    Slider,
    /// Weld or clamp: 3 in 2D, 6 in 3D.
    Weld,
    /// Non-conformal (point) contact without friction or slip: 1, 1.
    PointContact,
    /// Non-conformal contact with sticking friction: 2 in 2D, 3 in 3D.
    PointContactSticking,
    /// Conformal (line) contact without friction: 2 (2D only).
    LineContact,
    /// Conformal contact with sticking friction: 3 (2D only).
    LineContactSticking,
    /// Ball and socket: 3 (3D only).
    BallJoint,
    /// Universal joint: 4 (3D only).
    Universal,
    /// Cylindrical joint: 4 (3D only).
    Cylindrical,
}

/// Every joint kind, in table order.
pub const JOINTS: [Joint; 12] = [
    Joint::Roller,
    Joint::RigidLink,
    Joint::Pin,
    Joint::Slider,
    Joint::Weld,
    Joint::PointContact,
    Joint::PointContactSticking,
    Joint::LineContact,
    Joint::LineContactSticking,
    Joint::BallJoint,
    Joint::Universal,
    Joint::Cylindrical,
];

/// Spatial dimension of the problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    Two,
    Three,
}

impl Joint {
    /// The number of constraints (reaction components) the joint imposes,
    /// or `None` when the kind does not exist in that dimension.
    pub fn constraints(self, dim: Dimension) -> Option<u64> {
        use Dimension::*;
        use Joint::*;
        match (self, dim) {
            (Roller | RigidLink | PointContact, _) => Some(1),
            (Pin | Slider, Two) => Some(2),
            (Pin | Slider, Three) => Some(5),
            (Weld, Two) => Some(3),
            (Weld, Three) => Some(6),
            (PointContactSticking, Two) => Some(2),
            (PointContactSticking, Three) => Some(3),
            (LineContact, Two) => Some(2),
            (LineContactSticking, Two) => Some(3),
            (BallJoint, Three) => Some(3),
            (Universal | Cylindrical, Three) => Some(4),
            (LineContact | LineContactSticking, Three)
            | (BallJoint | Universal | Cylindrical, Two) => None,
        }
    }
}

impl Dimension {
    /// Coordinates of a rigid body and of a particle: (3, 2) in 2D, (6, 3)
    /// in 3D.
    fn per_body_and_particle(self) -> (u64, u64) {
        match self {
            Dimension::Two => (3, 2),
            Dimension::Three => (6, 3),
        }
    }

    /// The coordinates of r rigid bodies and p particles: 3r + 2p (2D) or
    /// 6r + 3p (3D).
    pub fn coordinates(self, rigid_bodies: u64, particles: u64) -> u64 {
        let (per_body, per_particle) = self.per_body_and_particle();
        per_body * rigid_bodies + per_particle * particles
    }

    /// The formula of [`degrees_of_freedom`], as text.
    pub fn formula(self) -> &'static str {
        match self {
            Dimension::Two => "n = 3r + 2p − N_c",
            Dimension::Three => "n = 6r + 3p − N_c",
        }
    }
}

/// n = 3r + 2p − N_c (2D) or 6r + 3p − N_c (3D); a negative n (more
/// constraints than coordinates) is an error naming `constraints`.
pub fn degrees_of_freedom(
    dim: Dimension,
    rigid_bodies: u64,
    particles: u64,
    constraints: u64,
) -> SolverResult<u64> {
    let coordinates = dim.coordinates(rigid_bodies, particles);
    coordinates
        .checked_sub(constraints)
        .ok_or_else(|| {
            SolverError::invalid(
                "constraints",
                super::Condition::Constraints,
                format!(
                "{constraints} constraints exceed the {coordinates} coordinates of the bodies and particles: the count is over-constrained (or a constraint is redundant)"
                ),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formula_in_both_dimensions() {
        // a pendulum in 2D: one particle, one rigid link → 1 DOF
        assert_eq!(degrees_of_freedom(Dimension::Two, 0, 1, 1), Ok(1));
        // a rigid body pinned in 2D: 3 − 2 = 1
        assert_eq!(degrees_of_freedom(Dimension::Two, 1, 0, 2), Ok(1));
        // a free rigid body in 3D: 6
        assert_eq!(degrees_of_freedom(Dimension::Three, 1, 0, 0), Ok(6));
        assert!(degrees_of_freedom(Dimension::Two, 1, 0, 4).is_err());
    }

    #[test]
    fn every_kind_exists_in_some_dimension() {
        for j in JOINTS {
            let c2 = j.constraints(Dimension::Two);
            let c3 = j.constraints(Dimension::Three);
            assert!(c2.is_some() || c3.is_some(), "{j:?}");
            // a 3D joint never imposes fewer constraints than its 2D form
            if let (Some(a), Some(b)) = (c2, c3) {
                assert!(b >= a, "{j:?}");
            }
        }
    }
}
