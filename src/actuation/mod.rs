//! Series-elastic, torque-controlled actuators: the parameters of eqs (1)–(5).

mod params;
mod sea;

pub use params::{ActuatorParams, DEFAULT_SENSOR_CUTOFF_HZ, DEFAULT_TORQUE_LOOP_HZ, JointActuator};
pub use sea::{ActuatorState, link_torque, motor_derivatives, torque_loop_update};
