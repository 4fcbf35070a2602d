//! Series-elastic, torque-controlled actuators: the parameters of eqs (1)–(5).

mod params;

pub use params::{ActuatorParams, DEFAULT_SENSOR_CUTOFF_HZ, DEFAULT_TORQUE_LOOP_HZ, JointActuator};
