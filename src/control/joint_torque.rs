//! A joint-space push (Sec. IV's "actuation torques"): constant joint torques `τ_push` on top of gravity
//! compensation for a set duration, then gravity compensation only:
//! `u = g(q) + τ_push` for `t < duration`, `u = g(q)` after.
//!
//! The paper pushed with a virtual end-effector force (see [`super::VirtualForce`]) but prints neither
//! the force nor the start configuration. A 3-D force has three parameters and cannot, from an unknown
//! start, reproduce the seven measured ante-impact velocities of Table III; seven joint torques can.
//! Like the virtual force, the push ends before the contact, so the controller never acts on the impact.

use crate::dynamics::{self, Data, InputError};
use crate::robot::Robot;
use nalgebra::DVector;

/// Joint-torque push.
#[derive(Clone, Debug)]
pub struct JointTorque {
    /// Push torques added to gravity compensation, one per joint \[N·m\] (link side, the command `u`
    /// of eq 4).
    pub torque: DVector<f64>,
    /// How long the push lasts from t = 0 \[s\].
    pub duration: f64,
    data: Data,
}

impl JointTorque {
    /// A push of `torque` \[N·m\] for `duration` \[s\] on `robot`.
    pub fn new(robot: &Robot, torque: DVector<f64>, duration: f64) -> Self {
        Self {
            torque,
            duration,
            data: Data::new(&robot.model),
        }
    }

    pub(crate) fn torque(
        &mut self,
        robot: &Robot,
        t: f64,
        q: &DVector<f64>,
        u: &mut DVector<f64>,
    ) -> Result<(), InputError> {
        u.copy_from(dynamics::gravity_torques(&robot.model, &mut self.data, q)?);
        if t < self.duration {
            *u += &self.torque;
        }
        Ok(())
    }
}
