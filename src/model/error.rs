//! Errors raised while building a [`Model`](super::Model) from a URDF. Every variant names the file
//! and the element at fault.

use std::fmt;
use std::path::PathBuf;

/// The line of a URDF element, shown as `:LINE` after the file name (nothing when unknown).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Line(pub Option<usize>);

impl fmt::Display for Line {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(l) => write!(f, ":{l}"),
            None => Ok(()),
        }
    }
}

/// The most problems [`ModelError::Several`] lists; the rest are counted.
pub const MAX_LISTED_PROBLEMS: usize = 20;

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
        "{file}{line}: joint '{joint}' has type '{kind}', which is not supported (use revolute, continuous, prismatic or fixed)"
    )]
    UnsupportedJointType {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// The joint.
        joint: String,
        /// Its type as written.
        kind: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("{file}{line}: joint '{joint}' names {role} link '{link}', which is not defined")]
    UnknownLink {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// Two links or two joints share a name.
    #[error("{file}{line}: {kind} name '{name}' is used twice")]
    DuplicateName {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// `"link"` or `"joint"`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A link is the child of two joints.
    #[error("{file}{line}: link '{link}' is the child of two joints ('{first}' and '{second}')")]
    TwoParents {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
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
    /// A link's mass is negative.
    #[error("{file}{line}: link '{link}' has negative mass {mass} kg")]
    NegativeMass {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// The link.
        link: String,
        /// The mass.
        mass: f64,
    },
    /// An inertia tensor that is not physical.
    #[error(
        "{file}{line}: link '{link}': inertia tensor {reason} (principal moments {principal:?} kg m^2)"
    )]
    InvalidInertia {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// The link.
        link: String,
        /// `"is not positive definite"` or `"violates the triangle inequality"`.
        reason: &'static str,
        /// Its principal moments.
        principal: [f64; 3],
    },
    /// A number that is NaN or infinite where a finite value is required.
    #[error("{file}{line}: {element} contains a non-finite number ({value})")]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// What holds it, e.g. `joint 'j1' <origin xyz>`.
        element: String,
        /// The value.
        value: f64,
    },
    /// A number beyond [`MAX_ABS_VALUE`](super::MAX_ABS_VALUE) (the dynamics would overflow).
    #[error(
        "{file}{line}: {element} holds {value:e}, beyond the model's bound of ±{limit:e} (SI units)"
    )]
    OutOfRange {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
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
    #[error("{file}{line}: joint '{joint}' has a zero-length axis")]
    ZeroAxis {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// The joint.
        joint: String,
    },
    /// Joint limits with lower > upper.
    #[error("{file}{line}: joint '{joint}' has lower limit {lower} above upper limit {upper}")]
    InvalidLimits {
        /// The file.
        file: PathBuf,
        /// The line of the element at fault in the file.
        line: Line,
        /// The joint.
        joint: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A moving joint whose motion moves no mass (massless bodies, or point masses on its axis): the mass
    /// matrix is singular at `q`, so the dynamics are undefined.
    #[error(
        "{file}{line}: joint '{joint}' moves no mass: the mass matrix is singular at q = [{}] (give its link, or a link beyond it, a mass with an inertia off its axis)", q.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ")
    )]
    SingularMassMatrix {
        /// The file.
        file: PathBuf,
        /// The line of the joint.
        line: Line,
        /// The joint.
        joint: String,
        /// The configuration that showed it \[rad or m\].
        q: Vec<f64>,
    },
    /// A `<mimic>` that cannot be modelled: it names a joint that does not move, or a joint that is
    /// itself a mimic.
    #[error("{file}{line}: joint '{joint}' mimics '{leader}', {reason}")]
    InvalidMimic {
        /// The file.
        file: PathBuf,
        /// The line of the `<mimic>`.
        line: Line,
        /// The mimicking joint.
        joint: String,
        /// The joint it names.
        leader: String,
        /// Why it cannot be modelled.
        reason: &'static str,
    },
    /// An element the loader ignored, listed with the problems of a tree that does not hold together
    /// (a misspelt `<link>` is ignored, and its joints then name a link that is not defined).
    #[error("{file}: {message}")]
    Ignored {
        /// The file.
        file: PathBuf,
        /// What was ignored, and where.
        message: String,
    },
    /// Several problems in one file, listed one per line (the first
    /// [`MAX_LISTED_PROBLEMS`], then a count of the rest).
    #[error("{file}: {} problems\n{}{}", errors.len() + more, errors.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"), if *more > 0 { format!("\n... and {more} more") } else { String::new() })]
    Several {
        /// The file.
        file: PathBuf,
        /// The problems listed, in file order.
        errors: Vec<ModelError>,
        /// How many more were found.
        more: usize,
    },
    /// A URDF without any moving joint.
    #[error("{file}: the robot has no moving joint")]
    NoMovingJoint {
        /// The file.
        file: PathBuf,
    },
}
