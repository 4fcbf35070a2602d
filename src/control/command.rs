//! Commands from outside the scenario (a game, a teleoperator, a learning agent), held until
//! replaced and evaluated at the control rate like the scenario's controllers. Gravity compensation
//! `g(q)` is always added, as the Franka's torque interface does:
//! * [`Command::Torque`]: `u = g(q) + τ`;
//! * [`Command::Impedance`]: `u = g(q) + K (q* − q) + D (q̇* − q̇)` (diagonal gains);
//! * [`Command::CartesianForce`]: `u = g(q) + J_c(q)ᵀ F`, the virtual force of the paper's Sec. IV
//!   push at the contact frame's origin.

use super::ControlError;
use crate::dynamics::{self, Data, InputError};
use crate::robot::Robot;
use nalgebra::{DVector, Vector3};

/// A link-side torque command `u` of eq (4), on top of gravity compensation.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Joint torques τ [N·m] (prismatic: N), model joint order.
    Torque(DVector<f64>),
    /// A joint impedance about a target.
    Impedance {
        /// Target positions `q*` \[rad\].
        q: DVector<f64>,
        /// Target velocities `q̇*` [rad/s].
        qdot: DVector<f64>,
        /// Stiffness `K` per joint [N·m/rad], ≥ 0.
        stiffness: DVector<f64>,
        /// Damping `D` per joint [N·m·s/rad], ≥ 0.
        damping: DVector<f64>,
    },
    /// A force `F` \[N\] at the contact frame's origin, world frame (of the robot's world).
    CartesianForce(Vector3<f64>),
}

impl Command {
    /// Check the lengths (the robot's joints) and values (finite; gains ≥ 0).
    pub fn validate(&self, robot: &Robot) -> Result<(), ControlError> {
        let model = &robot.model;
        let bad =
            |field: &'static str, problem: String| ControlError::BadCommand { field, problem };
        let check = |name: &'static str, v: &DVector<f64>| -> Result<(), ControlError> {
            dynamics::check_vector(model, name, v).map_err(|e| bad(name, e.to_string()))
        };
        match self {
            Command::Torque(t) => check("torque", t),
            Command::Impedance {
                q,
                qdot,
                stiffness,
                damping,
            } => {
                check("q", q)?;
                check("qdot", qdot)?;
                check("stiffness", stiffness)?;
                check("damping", damping)?;
                for (name, v) in [("stiffness", stiffness), ("damping", damping)] {
                    if let Some(j) = v.iter().position(|x| *x < 0.0) {
                        return Err(bad(name, format!("joint {j}: {} must be >= 0", v[j])));
                    }
                }
                Ok(())
            }
            Command::CartesianForce(f) => {
                if f.iter().all(|x| x.is_finite()) {
                    Ok(())
                } else {
                    Err(bad("force", format!("{:?} N is not finite", f.as_slice())))
                }
            }
        }
    }

    /// The command's `u` [N·m] at the link state `(q, q̇)` into `u`; `data` is scratch.
    pub fn torque(
        &self,
        robot: &Robot,
        data: &mut Data,
        q: &DVector<f64>,
        qdot: &DVector<f64>,
        u: &mut DVector<f64>,
    ) -> Result<(), InputError> {
        let model = &robot.model;
        u.copy_from(dynamics::gravity_torques(model, data, q)?);
        match self {
            Command::Torque(t) => *u += t,
            Command::Impedance {
                q: target,
                qdot: target_dot,
                stiffness,
                damping,
            } => {
                for j in 0..model.nv() {
                    u[j] +=
                        stiffness[j] * (target[j] - q[j]) + damping[j] * (target_dot[j] - qdot[j]);
                }
            }
            Command::CartesianForce(f) => {
                // the poses and motion subspaces are current after gravity_torques
                let jac = dynamics::frame_jacobian(model, data, robot.contact.frame);
                for j in 0..model.nv() {
                    u[j] += jac[(0, j)] * f.x + jac[(1, j)] * f.y + jac[(2, j)] * f.z;
                }
            }
        }
        Ok(())
    }
}
