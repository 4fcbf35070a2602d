//! The [`Robot`]: the rigid [`Model`](crate::model::Model), its series-elastic actuators
//! ([`crate::actuation`], eqs 1–5) and the end-effector contact sphere, loaded from a robot file (TOML)
//! that references a URDF. This layer sits above `model` and `actuation` and below `dynamics`.

mod error;
mod init;
mod robot_file;

pub use error::RobotFileError;
pub use init::{
    PLACEHOLDER_DAMPING, PLACEHOLDER_MOTOR_INERTIA, PLACEHOLDER_RADIUS, PLACEHOLDER_STIFFNESS,
    PLACEHOLDER_TORQUE_GAIN, deepest_leaf, robot_file_text,
};
pub use robot_file::{ContactSpec, MAX_ACTUATOR_VALUE, Robot};
