//! Errors raised while building a [`Model`](super::Model) from a URDF. Every variant names the file
//! and the element at fault.

use std::path::PathBuf;

/// An error in a URDF: it names the file (or `<embedded>`), and the joint or link concerned.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The XML could not be parsed as a URDF (malformed XML, missing required attribute, unparsable number).
    #[error("{file}: not a valid URDF: {message}")]
    Parse {
        /// The file.
        file: PathBuf,
        /// What the parser said (often with the line).
        message: String,
    },
    /// A joint type impact-map does not model (floating, planar, spherical).
    #[error(
        "{file}: joint '{joint}' has type '{kind}', which is not supported (use revolute, continuous, prismatic or fixed)"
    )]
    UnsupportedJointType {
        /// The file.
        file: PathBuf,
        /// The joint.
        joint: String,
        /// Its type as written.
        kind: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("{file}: joint '{joint}' names {role} link '{link}', which is not defined")]
    UnknownLink {
        /// The file.
        file: PathBuf,
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// Two links or two joints share a name.
    #[error("{file}: {kind} name '{name}' is used twice")]
    DuplicateName {
        /// The file.
        file: PathBuf,
        /// `"link"` or `"joint"`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A link is the child of two joints.
    #[error("{file}: link '{link}' is the child of two joints ('{first}' and '{second}')")]
    TwoParents {
        /// The file.
        file: PathBuf,
        /// The link.
        link: String,
        /// The first joint.
        first: String,
        /// The second joint.
        second: String,
    },
    /// The kinematic graph does not have exactly one root (several trees, or a loop and no root).
    #[error("{file}: expected exactly one root link, found {}", if roots.is_empty() { "none (the joints form a loop)".to_string() } else { format!("{} ({})", roots.len(), roots.join(", ")) })]
    Roots {
        /// The file.
        file: PathBuf,
        /// The links without a parent joint.
        roots: Vec<String>,
    },
    /// A moving body (a link moved by a joint, with the links fixed to it) has no positive mass.
    #[error(
        "{file}: link '{link}' is moved by joint '{joint}' but its mass is {mass} kg (with the links fixed to it); a moving body needs an <inertial> with positive mass"
    )]
    NonPositiveMass {
        /// The file.
        file: PathBuf,
        /// The link.
        link: String,
        /// The joint that moves it.
        joint: String,
        /// The (merged) mass.
        mass: f64,
    },
    /// A link's mass is negative.
    #[error("{file}: link '{link}' has negative mass {mass} kg")]
    NegativeMass {
        /// The file.
        file: PathBuf,
        /// The link.
        link: String,
        /// The mass.
        mass: f64,
    },
    /// An inertia tensor that is not physical.
    #[error(
        "{file}: link '{link}': inertia tensor {reason} (principal moments {principal:?} kg m^2)"
    )]
    InvalidInertia {
        /// The file.
        file: PathBuf,
        /// The link.
        link: String,
        /// `"is not positive definite"` or `"violates the triangle inequality"`.
        reason: &'static str,
        /// Its principal moments.
        principal: [f64; 3],
    },
    /// A number that is NaN or infinite where a finite value is required.
    #[error("{file}: {element} contains a non-finite number ({value})")]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// What holds it, e.g. `joint 'j1' <origin xyz>`.
        element: String,
        /// The value.
        value: f64,
    },
    /// A number beyond [`MAX_ABS_VALUE`](super::MAX_ABS_VALUE) (the dynamics would overflow).
    #[error("{file}: {element} holds {value:e}, beyond the model's bound of ±{limit:e} (SI units)")]
    OutOfRange {
        /// The file.
        file: PathBuf,
        /// What holds it.
        element: String,
        /// The value.
        value: f64,
        /// The bound.
        limit: f64,
    },
    /// More moving joints than [`MAX_JOINTS`](super::MAX_JOINTS) (the n × n buffers grow as n²).
    #[error("{file}: {got} moving joints, more than the limit of {max}")]
    TooManyJoints {
        /// The file.
        file: PathBuf,
        /// Moving joints in the file.
        got: usize,
        /// The limit.
        max: usize,
    },
    /// A joint axis of zero length.
    #[error("{file}: joint '{joint}' has a zero-length axis")]
    ZeroAxis {
        /// The file.
        file: PathBuf,
        /// The joint.
        joint: String,
    },
    /// Joint limits with lower > upper.
    #[error("{file}: joint '{joint}' has lower limit {lower} above upper limit {upper}")]
    InvalidLimits {
        /// The file.
        file: PathBuf,
        /// The joint.
        joint: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A URDF without any moving joint.
    #[error("{file}: the robot has no moving joint")]
    NoMovingJoint {
        /// The file.
        file: PathBuf,
    },
}
