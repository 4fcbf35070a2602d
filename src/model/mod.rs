//! The immutable robot [`Model`] (kinematic tree, inertias, limits, frames, geometry), loaded from a
//! URDF. The robot (a model plus actuators and the end-effector contact) is one layer up, in
//! [`crate::robot`].
//!
//! Bodies and joints share one index: body `i` is moved by joint `i`, which is also the index of the
//! joint's coordinate in `q`. Indices are depth-first from the root, children in the order their joints
//! appear in the URDF, so a parent always precedes its children and, for a serial chain written in
//! order, the order is the URDF's. Fixed joints do not create bodies: the links they attach are merged
//! into the moving body they hang from (their inertia is added to it), but every link stays
//! addressable as a [`Frame`].

mod error;
mod mass_check;
mod origin;
mod urdf;
mod urdf_xml;

pub use error::{Line, MAX_LISTED_PROBLEMS, ModelError};
#[cfg(test)]
pub(crate) use mass_check::mass_matrix_by_jacobians;
pub(crate) use origin::{KinematicStep, OriginRotation};
pub use urdf::{
    INERTIA_TOLERANCE, InertiaCheck, MASS_CHECK_SAMPLES, MAX_ABS_VALUE, MAX_JOINTS, MAX_XML_DEPTH,
    UrdfOptions, from_urdf_file, from_urdf_file_with, from_urdf_str, from_urdf_str_with,
};

use nalgebra::{IsometryMatrix3, Matrix3, Unit, Vector3};

/// Standard gravity [m/s²] (the value of Gaz et al.'s model code).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// What a moving joint does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

/// Joint limits from the URDF `<limit>` element. Unlimited bounds are infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit [rad or m] (−∞ if none).
    pub lower: f64,
    /// Upper position limit [rad or m] (+∞ if none).
    pub upper: f64,
    /// Velocity limit [rad/s or m/s] (∞ if none or zero in the file).
    pub velocity: f64,
    /// Effort limit [N·m or N] (∞ if none or zero in the file).
    pub effort: f64,
}

/// A moving joint and the body it moves (same index).
#[derive(Clone, Debug)]
pub struct Joint {
    /// Joint name (URDF).
    pub name: String,
    /// Joint type.
    pub kind: JointKind,
    /// Parent body (`None`: the fixed base).
    pub parent: Option<usize>,
    /// Joint frame at q = 0 in the parent body's frame (URDF `<origin>`, composed with the placement
    /// of the parent link in its body when fixed joints were merged).
    pub origin: IsometryMatrix3<f64>,
    /// Unit joint axis in the joint frame (URDF `<axis>`, normalised).
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
    /// Name of the link this joint moves (the body's name).
    pub child_link: String,
}

/// Mass properties of a body (the link moved by a joint plus all links fixed to it), in the body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Mass \[kg\], ≥ 0 (0 for a massless body; the model's mass matrix is still positive definite).
    pub mass: f64,
    /// Centre of mass in the body frame \[m\] (the origin for a massless body).
    pub com: Vector3<f64>,
    /// Barycentric inertia tensor [kg·m²], axes of the body frame (symmetric positive semi-definite,
    /// principal moments meeting the triangle inequality, unless loaded with
    /// [`InertiaCheck::Warn`]).
    pub inertia: Matrix3<f64>,
}

/// Where a frame (every URDF link is one) is attached.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Frame (link) name.
    pub name: String,
    /// The body it is fixed to (`None`: fixed to the base, i.e. the world).
    pub body: Option<usize>,
    /// Its pose in the body frame (in the world frame if `body` is `None`).
    pub placement: IsometryMatrix3<f64>,
}

/// A geometric primitive from a URDF `<visual>` or `<collision>`, in metres.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Geometry {
    /// Box with full side lengths.
    Box {
        /// Side lengths \[m\].
        size: Vector3<f64>,
    },
    /// Cylinder along its local z axis, centred.
    Cylinder {
        /// Radius \[m\].
        radius: f64,
        /// Length \[m\].
        length: f64,
    },
    /// Capsule along its local z axis, centred (length between the cap centres).
    Capsule {
        /// Radius \[m\].
        radius: f64,
        /// Length \[m\].
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius \[m\].
        radius: f64,
    },
    /// A mesh file (kept for completeness; the project's assets use primitives only).
    Mesh {
        /// File name as written.
        filename: String,
        /// Scale factors.
        scale: Vector3<f64>,
    },
}

/// A piece of visual or collision geometry attached to a frame.
#[derive(Clone, Debug)]
pub struct Shape {
    /// The frame (link) it belongs to.
    pub frame: usize,
    /// Pose of the geometry in that frame.
    pub origin: IsometryMatrix3<f64>,
    /// The primitive.
    pub geometry: Geometry,
    /// RGBA colour (visuals with a material colour), components in [0, 1].
    pub rgba: Option<[f64; 4]>,
}

/// An immutable, validated robot model with a fixed base. Build it with [`from_urdf_file`] or
/// [`from_urdf_str`]; compute with the free functions of [`crate::dynamics`].
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) source: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) visuals: Vec<Shape>,
    pub(crate) collisions: Vec<Shape>,
    pub(crate) gravity: Vector3<f64>,
    /// Sum of the masses of all moving bodies (links fixed to the base excluded).
    pub(crate) total_mass: f64,
    /// Whether joint `i`'s parent is body `i − 1` for every joint (a serial chain: every joint supports
    /// every body after it).
    pub(crate) serial_chain: bool,
    /// What forward kinematics does for each joint (same index as `joints`).
    pub(crate) kinematic_step: Vec<KinematicStep>,
    /// What the loader ignored or accepted with a caveat, one line each.
    pub(crate) warnings: Vec<String>,
    /// The parent frame of each frame (the parent link of its URDF joint; `None` for the root).
    pub(crate) frame_parents: Vec<Option<usize>>,
}

impl Model {
    /// Robot name (URDF `<robot name>`).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Where the URDF came from (a path, or `<embedded …>`).
    pub fn source(&self) -> &str {
        &self.source
    }
    /// What the URDF loader ignored (unknown elements, once per kind) or accepted with a caveat (mimic
    /// joints, inertias under [`InertiaCheck::Warn`]), one line each; empty for a clean file.
    pub fn load_warnings(&self) -> &[String] {
        &self.warnings
    }
    /// Number of joint coordinates (= moving joints = bodies).
    pub fn nv(&self) -> usize {
        self.joints.len()
    }
    /// Moving joints, in coordinate order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Bodies, same index as [`Model::joints`].
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// All frames (one per URDF link).
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Visual geometry.
    pub fn visuals(&self) -> &[Shape] {
        &self.visuals
    }
    /// Collision geometry.
    pub fn collisions(&self) -> &[Shape] {
        &self.collisions
    }
    /// Gravity in the world frame [m/s²]; default (0, 0, −9.80665).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// A copy of this model with another gravity vector (world frame, m/s²).
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }
    /// Total mass of the moving bodies \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }
    /// Joint names in coordinate order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }
    /// Index of a moving joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    /// The parent frame of frame `i` (the parent link of the joint, moving or fixed, that attaches
    /// it); `None` for the root link.
    pub fn frame_parent(&self, i: usize) -> Option<usize> {
        self.frame_parents.get(i).copied().flatten()
    }
    /// Index of a frame (link) by name.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// Whether body `ancestor` is `body` or lies on the path from `body` to the base.
    pub fn supports(&self, ancestor: usize, body: usize) -> bool {
        let mut b = Some(body);
        while let Some(i) = b {
            if i == ancestor {
                return true;
            }
            b = self.joints[i].parent;
        }
        false
    }
}
