//! The experiments' controller (Sec. IV): a virtual end-effector force `F` applied through the
//! end-effector Jacobian for a set duration, then removed; gravity compensation throughout:
//! `u = g(q) + J_EE(q)ᵀ F` for `t < duration`, `u = g(q)` after.

use crate::dynamics::{self, Data, InputError};
use crate::robot::Robot;
use nalgebra::{DVector, Vector3};

/// Virtual-force push.
#[derive(Clone, Debug)]
pub struct VirtualForce {
    /// Force on the end effector (contact frame origin), world frame \[N\].
    pub force: Vector3<f64>,
    /// How long it is applied from t = 0 \[s\].
    pub duration: f64,
    data: Data,
}

impl VirtualForce {
    /// A push of `force` [N, world] for `duration` \[s\] on `robot`'s end effector.
    pub fn new(robot: &Robot, force: Vector3<f64>, duration: f64) -> Self {
        Self {
            force,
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
        let model = &robot.model;
        u.copy_from(dynamics::gravity_torques(model, &mut self.data, q)?);
        if t < self.duration {
            // the poses and motion subspaces are current after gravity_torques
            let jac = dynamics::frame_jacobian(model, &mut self.data, robot.contact.frame);
            for j in 0..model.nv() {
                u[j] += jac[(0, j)] * self.force.x
                    + jac[(1, j)] * self.force.y
                    + jac[(2, j)] * self.force.z;
            }
        }
        Ok(())
    }
}
