//! # impact-map
//!
//! Post-impact velocity prediction and simulation for torque-controlled flexible-joint robots, after
//! C. A. Rey Arias, W. Weekers, M. Morganti, V. Padois, A. Saccon, *Refined Post-Impact Velocity
//! Prediction for Torque-Controlled Flexible-Joint Robots*, IEEE RA-L (HAL hal-04148817). Equation
//! numbers in the documentation, such as "eq (16)", refer to that paper.
//!
//! The crate is organised as an immutable [`model::Model`] (built once from a URDF and validated) and a
//! [`dynamics::Data`] workspace of preallocated buffers; the algorithms are free functions, for example
//! [`dynamics::crba`]`(&model, &mut data, &q)`. Everything is `f64` and SI; joint order is the URDF's
//! (depth first from the root, children in the order their joints appear in the file).
//!
//! ```
//! use impact_map::{assets, dynamics};
//! use nalgebra::DVector;
//!
//! let robot = assets::panda().expect("embedded Panda loads");
//! let mut data = dynamics::Data::new(&robot.model);
//! let q = DVector::from_vec(vec![0.0, 0.0, 0.0, -1.571, 0.0, 1.571, 0.785]);
//! let m = dynamics::crba(&robot.model, &mut data, &q).unwrap();
//! assert!(m[(0, 0)] > 0.0);
//! ```
#![warn(missing_docs)]

pub mod actuation;
pub mod analysis;
pub mod assets;
pub mod campaign;
pub mod contact;
pub mod control;
pub mod convert;
pub mod dynamics;
pub mod fit;
pub mod model;
pub mod predictor;
#[cfg(feature = "rapier")]
pub mod rapier;
pub mod robot;
pub mod sim;
pub mod spatial;
pub mod util;

pub use model::Model;
pub use robot::Robot;
