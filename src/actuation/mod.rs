//! Series-elastic, torque-controlled actuators: the parameters of eqs (1)–(5).

mod params;
mod sea;
mod variant;

pub use params::{
    ActuatorError, ActuatorParams, DEFAULT_SENSOR_CUTOFF_HZ, DEFAULT_TORQUE_LOOP_HZ, JointActuator,
};
pub use sea::{ActuatorState, joint_stage, link_torque, motor_derivatives, torque_loop_update};
pub use variant::{InertiaVariant, PerVariant};
