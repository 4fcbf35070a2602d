//! Errors of the robot file (TOML) and of the URDF it references.

use crate::model::ModelError;
use std::path::PathBuf;

/// An error in a robot file (TOML) or in the URDF it references.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotFileError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax error or a key of the wrong type, unknown or missing (the message gives the line).
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: PathBuf,
        /// What the TOML parser said, with line and column.
        message: String,
    },
    /// The referenced URDF is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// An actuator is given for a joint the URDF does not have, or twice.
    #[error("{file}:{line}: [[joint]] '{joint}' {problem}")]
    Joint {
        /// The robot file.
        file: PathBuf,
        /// Line of the `[[joint]]` entry (1-based).
        line: usize,
        /// The joint.
        joint: String,
        /// What is wrong.
        problem: String,
    },
    /// A moving joint of the URDF has no actuator entry.
    #[error("{file}: joint '{joint}' of the URDF has no [[joint]] entry")]
    MissingJoint {
        /// The robot file.
        file: PathBuf,
        /// The joint.
        joint: String,
    },
    /// An actuator parameter is out of range.
    #[error("{file}:{line}: joint '{joint}': {parameter} = {} {reason}", crate::util::Num(*.value))]
    InvalidParameter {
        /// The robot file.
        file: PathBuf,
        /// Line of the `[[joint]]` entry (1-based).
        line: usize,
        /// The joint.
        joint: String,
        /// The parameter, e.g. `motor_inertia`.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// The contact frame is not a frame of the URDF.
    #[error("{file}: contact_frame '{frame}' is not a link of the URDF")]
    UnknownFrame {
        /// The robot file.
        file: PathBuf,
        /// The frame.
        frame: String,
    },
    /// A top-level parameter is out of range.
    #[error("{file}: {parameter} = {} {reason}", crate::util::Num(*.value))]
    InvalidValue {
        /// The robot file.
        file: PathBuf,
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
}
