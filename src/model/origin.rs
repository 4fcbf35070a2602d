//! The shape of a joint origin's rotation, found once when the model is built, so that forward
//! kinematics can skip the product `ᵂR_λ · R_J0` for the rotations of DH tables.
//!
//! A DH-derived URDF (the Panda's modified DH table: `rpy = (α, 0, 0)`, α ∈ {0, ±π/2}) has joint origins
//! that turn about x by a multiple of a quarter turn. For `R_J0 = R_x(k π/2)` the columns of
//! `ᵂR_λ R_J0` are columns of `ᵂR_λ`, some negated: `(r₀, r₁, r₂)`, `(r₀, r₂, −r₁)`, `(r₀, −r₁, −r₂)`,
//! `(r₀, −r₂, r₁)` for k = 0…3: no arithmetic, against 27 multiplications and 18 additions for the
//! general product.
//!
//! A quarter turn written in 17 digits (`1.5707963267948966`) gives entries of `cos(π/2) ≈ 6.1e-17`, not
//! 0: an entry within [`SNAP_TOLERANCE`] of the exact quarter turn's is taken as it. The difference is a
//! rotation by less than 1e-15 rad, below the resolution of the file's own numbers (one unit in the last
//! place of 1 is 2.2e-16).

use super::{Joint, JointKind};
use nalgebra::Matrix3;

/// How far (absolute, per entry) an origin rotation may lie from a quarter turn about x and still be
/// taken as it: 4 ε = 8.9e-16.
pub(crate) const SNAP_TOLERANCE: f64 = 4.0 * f64::EPSILON;

/// The rotation part of a joint origin `R_J0` (the joint frame at `q = 0` in the parent body frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum OriginRotation {
    /// `R_x(k π/2)`, k = 0 (the identity), 1, 2 or 3.
    QuarterTurnX(u8),
    /// Any other rotation: forward kinematics multiplies by `Joint::origin`'s matrix.
    General,
}

/// What forward kinematics does for one joint, decided once per model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum KinematicStep {
    /// A revolute (or continuous) joint about `axis_sign · z` of its frame, behind an origin
    /// `R_x(k π/2)` (every joint of a modified-DH URDF): columns of the parent's rotation and one
    /// sine and cosine.
    RevoluteZBehindQuarterTurnX {
        /// The quarter turns k of the origin.
        k: u8,
        /// ±1: the axis is `(0, 0, axis_sign)`.
        axis_sign: f64,
    },
    /// Any other joint: the origin's rotation ([`OriginRotation`]) and the joint's own motion.
    Other(OriginRotation),
}

impl KinematicStep {
    /// The step of `joint`.
    pub(crate) fn of(joint: &Joint) -> Self {
        let turn = OriginRotation::of(joint.origin.rotation.matrix());
        let a = joint.axis.into_inner();
        let revolute = matches!(joint.kind, JointKind::Revolute | JointKind::Continuous);
        match turn {
            OriginRotation::QuarterTurnX(k) if revolute && a.x == 0.0 && a.y == 0.0 => {
                Self::RevoluteZBehindQuarterTurnX {
                    k,
                    axis_sign: a.z.signum(),
                }
            }
            _ => Self::Other(turn),
        }
    }
}

impl OriginRotation {
    /// Classify the rotation matrix `r` (from a URDF `rpy`).
    pub(crate) fn of(r: &Matrix3<f64>) -> Self {
        // (cos, sin) of k π/2
        for (k, (c, s)) in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]
            .into_iter()
            .enumerate()
        {
            let exact = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
            if (r - exact).iter().all(|d| d.abs() <= SNAP_TOLERANCE) {
                return Self::QuarterTurnX(k as u8);
            }
        }
        Self::General
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    // the double nearest π/2, which a URDF's `1.5707963267948966` parses to
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn quarter_turns_about_x_in_17_digits_are_recognised() {
        for (angle, k) in [
            (0.0, 0),
            (FRAC_PI_2, 1),
            (std::f64::consts::PI, 2),
            (-FRAC_PI_2, 3),
        ] {
            let r = Rotation3::from_euler_angles(angle, 0.0, 0.0);
            assert_eq!(
                OriginRotation::of(r.matrix()),
                OriginRotation::QuarterTurnX(k)
            );
        }
    }

    #[test]
    fn other_rotations_are_general() {
        for (roll, pitch) in [
            (1e-6, 0.0),
            (0.3, 0.0),
            (FRAC_PI_2 - 3e-8, 0.0),
            (0.0, FRAC_PI_2),
        ] {
            let r = Rotation3::from_euler_angles(roll, pitch, 0.0);
            assert_eq!(OriginRotation::of(r.matrix()), OriginRotation::General);
        }
        assert_eq!(
            OriginRotation::of(&(Matrix3::identity() * 2.0)),
            OriginRotation::General
        );
    }
}
