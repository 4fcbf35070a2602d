//! High-level controllers, evaluated at the control rate (default 1 kHz) and held in between
//! (zero-order hold). They output the desired link-side torque `u` of eq (4).
//!
//! * [`VirtualForce`]: the experiments' controller of Sec. IV, `u = g(q) + J_EEᵀ F` while the push
//!   lasts, then `u = g(q)` (gravity compensation throughout, as the Franka does).
//! * [`JointTorque`]: constant joint torques on top of gravity compensation for a set duration, then
//!   `u = g(q)`; the Panda scenarios' push (Sec. IV's "actuation torques", see its module doc).
//! * [`LineApproach`]: the planar study's controller of Sec. III, task-space inverse dynamics tracking a
//!   straight line into the surface. The paper uses a task-based QP; inverse dynamics on the rigid model
//!   `M + B_θ` is our stand-in. The internal model matters: built on `M + B_ρ` it reacts to the impact
//!   within the 100 ms fit window and shifts the fitted gross velocity (by 23.8 % of the jump on
//!   `planar_rrr_30deg`, `tests/simulator.rs`), so it uses `M + B_θ` by default
//!   ([`LineApproach::model_inertia`]).

mod command;
mod joint_torque;
mod line_approach;
mod virtual_force;

pub use command::Command;
pub use joint_torque::JointTorque;
pub use line_approach::{AfterImpact, LineApproach};
pub use virtual_force::VirtualForce;

use crate::dynamics::InputError;

/// Why a controller cannot produce a command.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A state vector of the wrong length or not finite.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The line-approach controller is for planar 3-joint robots.
    #[error(
        "the line_approach controller is for planar 3-joint robots; this robot has {joints} joints"
    )]
    NotPlanar {
        /// Joints of the robot.
        joints: usize,
    },
    /// A [`Command`] with a value out of range.
    #[error("command {field}: {problem}")]
    BadCommand {
        /// The field: `torque`, `q`, `qdot`, `stiffness`, `damping` or `force`.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The task Jacobian (tip x, tip z, orientation) is singular: no joint acceleration realises the
    /// commanded task acceleration.
    #[error("t = {time:.6} s: the line-approach task Jacobian is singular at this configuration")]
    SingularTask {
        /// Time \[s\].
        time: f64,
    },
}
use crate::robot::Robot;
use nalgebra::DVector;

/// Default control rate \[Hz\] (the Franka control interface runs at 1 kHz).
pub const DEFAULT_CONTROL_HZ: f64 = 1000.0;

/// A configured high-level controller.
#[derive(Clone, Debug)]
pub enum Controller {
    /// Virtual end-effector force + gravity compensation (Sec. IV).
    VirtualForce(VirtualForce),
    /// Joint-torque push + gravity compensation (the Panda scenarios).
    JointTorque(JointTorque),
    /// Straight-line approach by task-space inverse dynamics (Sec. III).
    LineApproach(LineApproach),
    /// No command, `u = 0` (passive robot; for tests of the open-loop physics).
    Passive,
}

impl Controller {
    /// Desired link-side torques `u` [N·m] at time `t` \[s\] from the measured link state;
    /// `impact_time` is the first contact time once the simulator has seen it.
    pub fn torque(
        &mut self,
        robot: &Robot,
        t: f64,
        q: &DVector<f64>,
        qdot: &DVector<f64>,
        impact_time: Option<f64>,
        u: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        match self {
            Controller::VirtualForce(c) => Ok(c.torque(robot, t, q, u)?),
            Controller::JointTorque(c) => Ok(c.torque(robot, t, q, u)?),
            Controller::LineApproach(c) => c.torque(robot, t, q, qdot, impact_time, u),
            Controller::Passive => {
                u.fill(0.0);
                Ok(())
            }
        }
    }
}
