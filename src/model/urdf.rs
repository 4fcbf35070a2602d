//! Building a validated [`Model`] from URDF text (read by [`super::urdf_xml`]).
//!
//! Every problem is collected, each as a [`ModelError`] naming the file, the line and the joint or link,
//! and reported at once ([`ModelError::Several`] when there are more than one): XML syntax, missing
//! required attributes, numbers that are not numbers, unsupported joint types (floating, planar,
//! spherical), unknown parent/child links, duplicate names, a link with two parents, not exactly one
//! root, non-finite or out-of-range numbers, zero axes, inverted limits, negative masses, mimics that
//! name no moving joint.
//!
//! Inertia is checked where it enters the dynamics, on the composite body of each moving joint (its
//! link and the links welded to it, merged): its barycentric tensor must be positive semi-definite and
//! meet the triangle inequality `I_a ≤ I_b + I_c`, within [`INERTIA_TOLERANCE`] of its largest
//! principal moment (a point mass, zero tensor, and a slender rod, `(I, I, 0)`, pass). Links welded to
//! the base are not checked: they never move. A zero-mass link keeps its tensor, as Pinocchio does. When
//! a moving body has no mass or a singular tensor, the mass matrix is checked to be positive definite at
//! [`MASS_CHECK_SAMPLES`] configurations ([`super::mass_check`]); a joint that moves no mass is refused.
//! [`InertiaCheck::Warn`] loads an impossible composite tensor with a warning instead of refusing it.

use super::mass_check::first_singular_joint;
use super::urdf_xml::{self, GeometryElement, JointElement, Pose, RobotElement};
use super::{
    Body, Frame, Geometry, Joint, JointKind, JointLimits, KinematicStep, Line, MAX_LISTED_PROBLEMS,
    Model, ModelError, STANDARD_GRAVITY, Shape,
};
use crate::spatial::SpatialInertia;
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Unit, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The most moving joints a model may have: its workspaces hold n × n matrices (mass matrix, Cholesky,
/// Jacobians), so memory grows as n² (2.2 GB at 5 003 joints before this limit).
pub const MAX_JOINTS: usize = 512;

/// Largest magnitude of any number of a URDF (SI units: 1e9 kg, 1e9 m, 1e9 kg·m²): far beyond any
/// robot, and small enough that `M(q)`, the bias forces and the energies stay finite.
pub const MAX_ABS_VALUE: f64 = 1e9;

/// The deepest element nesting a URDF may have (a URDF needs about 5).
pub const MAX_XML_DEPTH: usize = 64;

/// `(depth, line)` of the first point where the element nesting of `text` exceeds `limit`, by a
/// scan of the tags (comments, CDATA, processing instructions and declarations skipped), without
/// recursion; `None` when it never does. Malformed XML is left for the parser to report.
fn xml_too_deep(text: &str, limit: usize) -> Option<(usize, usize)> {
    let b = text.as_bytes();
    let (mut i, mut depth, mut line) = (0usize, 0usize, 1usize);
    let find = |from: usize, pat: &[u8]| {
        b[from..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map(|p| from + p + pat.len())
    };
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'<' => {
                let rest = &b[i..];
                let end = if rest.starts_with(b"<!--") {
                    find(i, b"-->")
                } else if rest.starts_with(b"<![CDATA[") {
                    find(i, b"]]>")
                } else if rest.starts_with(b"<?") {
                    find(i, b"?>")
                } else {
                    let close = find(i, b">")?;
                    if rest.starts_with(b"</") {
                        depth = depth.saturating_sub(1);
                    } else if !rest.starts_with(b"<!") && b[close - 2] != b'/' {
                        depth += 1;
                        if depth > limit {
                            return Some((depth, line));
                        }
                    }
                    Some(close)
                };
                let next = end?;
                line += b[i..next].iter().filter(|&&c| c == b'\n').count();
                i = next;
            }
            _ => i += 1,
        }
    }
    None
}

/// The element that `text` ends inside, and its line, when it ends inside one (a truncated file):
/// a scan of the tags (comments, CDATA, processing instructions and declarations skipped).
fn unclosed_element(text: &str) -> Option<(String, usize)> {
    let b = text.as_bytes();
    let (mut i, mut line) = (0usize, 1usize);
    let mut open: Vec<(String, usize)> = Vec::new();
    let find = |from: usize, pat: &[u8]| {
        b[from..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map(|p| from + p + pat.len())
    };
    while i < b.len() {
        if b[i] == b'\n' {
            line += 1;
            i += 1;
            continue;
        }
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        let end = if rest.starts_with(b"<!--") {
            find(i, b"-->")
        } else if rest.starts_with(b"<![CDATA[") {
            find(i, b"]]>")
        } else if rest.starts_with(b"<?") {
            find(i, b"?>")
        } else {
            find(i, b">")
        };
        let Some(next) = end else {
            return open.pop().or(Some(("(a tag)".into(), line)));
        };
        let body = String::from_utf8_lossy(&b[i + 1..next - 1]).into_owned();
        let start_line = line;
        line += b[i..next].iter().filter(|&&c| c == b'\n').count();
        i = next;
        if body.starts_with('!') || body.starts_with('?') {
            continue;
        }
        if let Some(name) = body.strip_prefix('/') {
            let name = name.trim();
            if let Some(k) = open.iter().rposition(|(n, _)| n == name) {
                open.truncate(k);
            }
            continue;
        }
        if !body.ends_with('/') {
            let name: String = body.chars().take_while(|c| !c.is_whitespace()).collect();
            open.push((name, start_line));
        }
    }
    open.pop()
}

/// `s` with control characters (a newline inside a quoted value of a garbled file) escaped: an error
/// message stays one line.
fn printable(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Tolerance of the inertia checks, relative to the tensor's scale `I_max` (its largest principal
/// moment, or the largest about the body origin when larger: merging links reduces that tensor to the
/// centre of mass, with rounding of its size): a principal moment may be as low as `−tol · I_max`, and
/// `I_a ≤ I_b + I_c + tol · I_max`. iCub's point-mass links leave `−5e-20 kg·m²` of rounding.
pub const INERTIA_TOLERANCE: f64 = 1e-9;

/// Configurations at which the mass matrix of a model with a massless or singular body is checked.
pub const MASS_CHECK_SAMPLES: usize = 8;

/// What the loader does with a moving body whose composite inertia tensor is impossible (not positive
/// semi-definite, or violating the triangle inequality). Robot-file key `inertia_check`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum InertiaCheck {
    /// Refuse the file (default).
    #[default]
    Refuse,
    /// Load it, with a warning in [`Model::load_warnings`].
    Warn,
}

/// Options of the URDF loader.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct UrdfOptions {
    /// What to do with an impossible inertia on a moving body; default [`InertiaCheck::Refuse`].
    pub inertia_check: InertiaCheck,
}

impl UrdfOptions {
    /// The options with this inertia check.
    pub fn with_inertia_check(mut self, check: InertiaCheck) -> Self {
        self.inertia_check = check;
        self
    }
}

/// Load a model from a URDF file, with the default options.
pub fn from_urdf_file(path: &Path) -> Result<Model, ModelError> {
    from_urdf_file_with(path, &UrdfOptions::default())
}

/// Load a model from a URDF file.
pub fn from_urdf_file_with(path: &Path, options: &UrdfOptions) -> Result<Model, ModelError> {
    let text = crate::util::read_text(path).map_err(|source| ModelError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    from_urdf_str_with(&text, path, options)
}

/// Build a model from URDF text with the default options; `file` is only used in error messages and
/// [`Model::source`].
pub fn from_urdf_str(text: &str, file: &Path) -> Result<Model, ModelError> {
    from_urdf_str_with(text, file, &UrdfOptions::default())
}

/// Build a model from URDF text; `file` is only used in error messages and [`Model::source`].
pub fn from_urdf_str_with(
    text: &str,
    file: &Path,
    options: &UrdfOptions,
) -> Result<Model, ModelError> {
    let file = file.to_path_buf();
    let parse = |message: String| ModelError::Parse {
        file: file.clone(),
        message: printable(&message),
    };
    // refuse absurd nesting before building a tree of it (20 000 nested elements once overflowed the
    // stack of a recursive reader)
    if let Some((depth, line)) = xml_too_deep(text, MAX_XML_DEPTH) {
        return Err(parse(format!(
            "elements nested {depth} deep at line {line} (a URDF needs a handful; the limit is {MAX_XML_DEPTH})"
        )));
    }
    let read = match urdf_xml::read(text) {
        Ok(r) => r,
        Err((line, message)) => {
            return Err(parse(match unclosed_element(text) {
                Some((name, at)) => {
                    format!("the file ends inside <{name}> opened at line {at} (truncated?)")
                }
                None => format!("line {line}: {message}"),
            }));
        }
    };
    let mut b = Builder {
        file: file.clone(),
        options: *options,
        errors: read
            .problems
            .into_iter()
            .map(|(line, m)| parse(format!("line {line}: {m}")))
            .collect(),
        warnings: read.warnings,
    };
    let model = b.build(&read.robot);
    let Builder {
        mut errors,
        warnings,
        ..
    } = b;
    let structural = errors.iter().any(|e| {
        matches!(
            e,
            ModelError::UnknownLink { .. }
                | ModelError::Roots { .. }
                | ModelError::NoMovingJoint { .. }
        )
    });
    if structural {
        // an ignored element may be why the tree is wrong (a misspelt <link>): list those too
        errors.extend(
            warnings
                .iter()
                .filter(|w| w.starts_with("ignored"))
                .map(|w| ModelError::Ignored {
                    file: file.clone(),
                    message: w.clone(),
                }),
        );
    }
    match (model, errors.len()) {
        (Some(mut m), 0) => {
            m.warnings = warnings;
            Ok(m)
        }
        (_, 0) => unreachable!("the builder gives up only with an error"),
        (_, 1) => Err(errors.remove(0)),
        (_, n) => {
            errors.truncate(MAX_LISTED_PROBLEMS);
            Err(ModelError::Several {
                file,
                more: n - errors.len(),
                errors,
            })
        }
    }
}

struct Builder {
    file: PathBuf,
    options: UrdfOptions,
    errors: Vec<ModelError>,
    warnings: Vec<String>,
}

fn pose(p: &Pose) -> IsometryMatrix3<f64> {
    let r = Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    IsometryMatrix3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), r)
}

/// What the dynamics do with a joint type, or `Err(name)` of an unsupported one.
enum Kind {
    Moving(JointKind),
    Fixed,
    Unsupported(&'static str),
    Unknown,
}

fn kind_of(j: &JointElement) -> Kind {
    match j.kind.as_str() {
        "revolute" => Kind::Moving(JointKind::Revolute),
        "continuous" => Kind::Moving(JointKind::Continuous),
        "prismatic" => Kind::Moving(JointKind::Prismatic),
        "fixed" => Kind::Fixed,
        "floating" => Kind::Unsupported("floating"),
        "planar" => Kind::Unsupported("planar"),
        "spherical" => Kind::Unsupported("spherical"),
        _ => Kind::Unknown,
    }
}

impl Builder {
    fn push(&mut self, e: ModelError) {
        self.errors.push(e);
    }

    /// Whether every value is finite and within [`MAX_ABS_VALUE`]; an error for the first that is not.
    fn finite(&mut self, line: usize, element: impl FnOnce() -> String, values: &[f64]) -> bool {
        if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
            self.push(ModelError::NonFinite {
                file: self.file.clone(),
                line: Line(Some(line)),
                element: element(),
                value,
            });
            return false;
        }
        // regression (fuzz): a mass of 1e308 loaded and gave M(q) = inf
        if let Some(&value) = values.iter().find(|v| v.abs() > MAX_ABS_VALUE) {
            self.push(ModelError::OutOfRange {
                file: self.file.clone(),
                line: Line(Some(line)),
                element: element(),
                value,
                limit: MAX_ABS_VALUE,
            });
            return false;
        }
        true
    }

    fn finite_pose(&mut self, line: usize, what: &str, p: &Pose) -> bool {
        self.finite(line, || format!("{what} <origin xyz>"), &p.xyz[..])
            & self.finite(line, || format!("{what} <origin rpy>"), &p.rpy[..])
    }

    /// The model, or `None` when the problems found so far stop the build (they are in `errors`).
    fn build(&mut self, robot: &RobotElement) -> Option<Model> {
        let file = self.file.clone();
        if robot.links.is_empty() {
            if self.errors.is_empty() {
                self.push(ModelError::Parse {
                    file,
                    message: "the robot has no <link>".into(),
                });
            }
            return None;
        }
        // problems of the graph (names, links); a root count after one of them would only repeat it
        let before = self.errors.len();
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                self.push(ModelError::DuplicateName {
                    file: file.clone(),
                    line: Line(Some(l.line)),
                    kind: "link",
                    name: shown(&l.name),
                });
            }
        }
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        // parent joint of each link, and children joints of each link in file order
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (ji, j) in robot.joints.iter().enumerate() {
            let line = Line(Some(j.line));
            if joint_names.insert(j.name.as_str(), ji).is_some() {
                self.push(ModelError::DuplicateName {
                    file: file.clone(),
                    line,
                    kind: "joint",
                    name: shown(&j.name),
                });
            }
            let kind = kind_of(j);
            match kind {
                Kind::Moving(_) | Kind::Fixed => {}
                Kind::Unsupported(k) => self.push(ModelError::UnsupportedJointType {
                    file: file.clone(),
                    line,
                    joint: shown(&j.name),
                    kind: k.to_string(),
                }),
                Kind::Unknown => self.push(ModelError::Parse {
                    file: file.clone(),
                    message: printable(&format!(
                        "line {}: joint '{}' has type '{}', which URDF does not define",
                        j.line, j.name, j.kind
                    )),
                }),
            }
            let lookup = |b: &mut Self, role: &'static str, name: &str| {
                let found = link_index.get(name).copied();
                if found.is_none() {
                    b.push(ModelError::UnknownLink {
                        file: file.clone(),
                        line,
                        joint: shown(&j.name),
                        role,
                        link: shown(name),
                    });
                }
                found
            };
            let p = lookup(self, "parent", &j.parent);
            let c = lookup(self, "child", &j.child);
            if let (Some(p), Some(c)) = (p, c) {
                if let Some(prev) = parent_joint[c] {
                    self.push(ModelError::TwoParents {
                        file: file.clone(),
                        line,
                        link: shown(&robot.links[c].name),
                        first: shown(&robot.joints[prev].name),
                        second: shown(&j.name),
                    });
                } else {
                    parent_joint[c] = Some(ji);
                    children[p].push(ji);
                }
            }
            self.finite_pose(j.line, &format!("joint '{}'", j.name), &j.origin);
            if let Kind::Moving(kind) = kind {
                // a direction: any finite size is normalised (unit_axis), so no magnitude bound
                if let Some(&value) = j.axis.iter().find(|v| !v.is_finite()) {
                    self.push(ModelError::NonFinite {
                        file: file.clone(),
                        line,
                        element: format!("joint '{}' <axis xyz>", j.name),
                        value,
                    });
                } else if Vector3::from(j.axis).amax() < 1e-12 {
                    // the largest component, not the norm: |(1e308, 1e308, 0)| overflows to infinity
                    self.push(ModelError::ZeroAxis {
                        file: file.clone(),
                        line,
                        joint: shown(&j.name),
                    });
                }
                let [lower, upper, effort, velocity] = j.limit;
                for (v, what) in [
                    (lower, "lower"),
                    (upper, "upper"),
                    (velocity, "velocity"),
                    (effort, "effort"),
                ] {
                    if v.is_nan() {
                        self.push(ModelError::NonFinite {
                            file: file.clone(),
                            line,
                            element: format!("joint '{}' <limit {what}>", j.name),
                            value: v,
                        });
                    }
                }
                if kind != JointKind::Continuous && lower > upper {
                    self.push(ModelError::InvalidLimits {
                        file: file.clone(),
                        line,
                        joint: shown(&j.name),
                        lower,
                        upper,
                    });
                }
            }
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        if roots.len() != 1 && self.errors.len() == before {
            self.push(ModelError::Roots {
                file: file.clone(),
                roots: roots.iter().map(|&i| shown(&robot.links[i].name)).collect(),
            });
        }
        if !self.errors.is_empty() {
            return None;
        }

        // Depth-first pre-order traversal from the root (children in file order): a moving joint gets
        // its body index when its child link is visited, so parents precede children.
        enum Via {
            Fixed {
                body: Option<usize>,
                placement: IsometryMatrix3<f64>,
            },
            Moving {
                joint: usize,
                kind: JointKind,
                parent: Option<usize>,
                origin: IsometryMatrix3<f64>,
            },
        }
        let mut joints: Vec<Joint> = Vec::new();
        let mut joint_lines: Vec<usize> = Vec::new();
        let mut link_body: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut link_placement: Vec<IsometryMatrix3<f64>> =
            vec![IsometryMatrix3::identity(); robot.links.len()];
        let mut visited = vec![false; robot.links.len()];
        let mut frame_order: Vec<usize> = Vec::new();
        let mut stack = vec![(
            roots[0],
            Via::Fixed {
                body: None,
                placement: IsometryMatrix3::identity(),
            },
        )];
        while let Some((l, via)) = stack.pop() {
            visited[l] = true;
            frame_order.push(l);
            let (body, placement) = match via {
                Via::Fixed { body, placement } => (body, placement),
                Via::Moving {
                    joint,
                    kind,
                    parent,
                    origin,
                } => {
                    let j = &robot.joints[joint];
                    let [lower, upper, effort, velocity] = j.limit;
                    let unlimited = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
                    let (lower, upper) = if kind == JointKind::Continuous {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (lower, upper)
                    };
                    joints.push(Joint {
                        name: shown(&j.name),
                        kind,
                        parent,
                        origin,
                        axis: unit_axis(&j.axis),
                        limits: JointLimits {
                            lower,
                            upper,
                            velocity: unlimited(velocity),
                            effort: unlimited(effort),
                        },
                        child_link: j.child.clone(),
                    });
                    joint_lines.push(j.line);
                    (Some(joints.len() - 1), IsometryMatrix3::identity())
                }
            };
            link_body[l] = body;
            link_placement[l] = placement;
            // push children in reverse so that the first joint in the file is visited first
            for &ji in children[l].iter().rev() {
                let j = &robot.joints[ji];
                let c = link_index[j.child.as_str()];
                let origin = placement * pose(&j.origin);
                let via = match kind_of(j) {
                    Kind::Moving(kind) => Via::Moving {
                        joint: ji,
                        kind,
                        parent: body,
                        origin,
                    },
                    _ => Via::Fixed {
                        body,
                        placement: origin,
                    },
                };
                stack.push((c, via));
            }
        }
        if visited.iter().any(|v| !v) {
            // links unreachable from the single root form a loop
            self.push(ModelError::Roots {
                file: file.clone(),
                roots: Vec::new(),
            });
            return None;
        }
        if joints.is_empty() {
            self.push(ModelError::NoMovingJoint { file: file.clone() });
            return None;
        }
        if joints.len() > MAX_JOINTS {
            self.push(ModelError::TooManyJoints {
                file: file.clone(),
                got: joints.len(),
                max: MAX_JOINTS,
            });
            return None;
        }
        for j in &robot.joints {
            if let Some(m) = &j.mimic {
                let leader = robot.joints.iter().find(|k| k.name == m.joint);
                // while mimics are modelled as independent joints, a mimic of nothing is harmless
                // (Alex's hands name joints of another file): a warning, like any other mimic
                let reason = match leader {
                    None => None,
                    Some(k) if !matches!(kind_of(k), Kind::Moving(_)) => {
                        Some("which does not move")
                    }
                    Some(k) if k.mimic.is_some() => Some("which is itself a mimic"),
                    _ => None,
                };
                let line = Line(Some(m.line));
                if let Some(reason) = reason {
                    self.push(ModelError::InvalidMimic {
                        file: file.clone(),
                        line,
                        joint: shown(&j.name),
                        leader: shown(&m.joint),
                        reason,
                    });
                } else if self.finite(
                    m.line,
                    || format!("joint '{}' <mimic>", j.name),
                    &[m.multiplier, m.offset],
                ) {
                    let missing = if leader.is_none() {
                        ", a joint this file does not have"
                    } else {
                        ""
                    };
                    self.warnings.push(format!(
                        "line {}: joint '{}' mimics '{}'{missing} (multiplier {}, offset {}); it is modelled as an independent joint",
                        m.line, j.name, m.joint, m.multiplier, m.offset
                    ));
                }
            }
        }

        // Frames and inertias.
        let n = joints.len();
        let mut acc = vec![SpatialInertia::zero(); n];
        let mut frames = Vec::with_capacity(robot.links.len());
        let mut frame_of_link = vec![0usize; robot.links.len()];
        for &l in &frame_order {
            let link = &robot.links[l];
            frame_of_link[l] = frames.len();
            frames.push(Frame {
                name: link.name.clone(),
                body: link_body[l],
                placement: link_placement[l],
            });
            let Some(inr) = &link.inertial else { continue };
            let what = format!("link '{}'", link.name);
            let i = &inr.inertia;
            let ok = self.finite_pose(inr.line, &format!("{what} <inertial>"), &inr.origin)
                & self.finite(inr.line, || format!("{what} <mass>"), &[inr.mass])
                & self.finite(inr.line, || format!("{what} <inertia>"), i);
            if !ok {
                continue;
            }
            if inr.mass < 0.0 {
                self.push(ModelError::NegativeMass {
                    file: file.clone(),
                    line: Line(Some(inr.line)),
                    link: shown(&link.name),
                    mass: inr.mass,
                });
                continue;
            }
            let tensor = Matrix3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5]);
            // a link welded to the base never moves: its inertia does not enter the dynamics
            if let Some(b) = link_body[l] {
                let in_body = link_placement[l] * pose(&inr.origin);
                let r = in_body.rotation.matrix();
                let c = in_body.translation.vector;
                acc[b].add(&SpatialInertia::from_com(
                    inr.mass,
                    &c,
                    &(r * tensor * r.transpose()),
                ));
            }
        }
        let mut bodies = Vec::with_capacity(n);
        let mut degenerate = false;
        for (b, s) in acc.iter().enumerate() {
            // a massless body keeps its rotational inertia (the same about every point)
            let (c, i_com) = if s.mass > 0.0 {
                let c = s.com();
                let i =
                    s.i_o - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * s.mass;
                (c, i)
            } else {
                (Vector3::zeros(), s.i_o)
            };
            let i_com = (i_com + i_com.transpose()) * 0.5;
            let line = Line(Some(joint_lines[b]));
            // the scale of the rounding in I_c: the tensor about the body origin it was reduced from
            let scale = s.i_o.symmetric_eigen().eigenvalues.amax();
            degenerate |= !self.check_body(&joints[b], line, s.mass, &i_com, scale);
            bodies.push(Body {
                mass: s.mass,
                com: c,
                inertia: i_com,
            });
        }
        let total_mass = bodies.iter().map(|b| b.mass).sum();

        let mut visuals = Vec::new();
        let mut collisions = Vec::new();
        for &l in &frame_order {
            let link = &robot.links[l];
            for (visual, items) in [(true, &link.visuals), (false, &link.collisions)] {
                let what = format!(
                    "link '{}' <{}>",
                    link.name,
                    if visual { "visual" } else { "collision" }
                );
                for item in items {
                    if !self.finite_pose(item.line, &what, &item.origin) {
                        continue;
                    }
                    let Some(geometry) = self.geometry(item.line, &what, &item.geometry) else {
                        continue;
                    };
                    let rgba = if visual {
                        item.rgba.or_else(|| {
                            let name = item.material.as_ref()?;
                            robot.materials.iter().find(|m| &m.name == name)?.rgba
                        })
                    } else {
                        None
                    };
                    let shape = Shape {
                        frame: frame_of_link[l],
                        origin: pose(&item.origin),
                        geometry,
                        rgba,
                    };
                    if visual {
                        visuals.push(shape);
                    } else {
                        collisions.push(shape);
                    }
                }
            }
        }
        if !self.errors.is_empty() {
            return None;
        }
        let name = if robot.name.is_empty() {
            let stem = file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "robot".into());
            self.warnings.push(format!(
                "<robot> has no name; named '{stem}' after the file"
            ));
            stem
        } else {
            robot.name.clone()
        };
        let model = Model {
            name,
            source: file.display().to_string(),
            bodies,
            frames,
            visuals,
            collisions,
            gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
            total_mass,
            serial_chain: joints
                .iter()
                .enumerate()
                .all(|(i, j)| j.parent == i.checked_sub(1)),
            kinematic_step: joints.iter().map(KinematicStep::of).collect(),
            joints,
            warnings: Vec::new(),
            frame_parents: frame_order
                .iter()
                .map(|&l| {
                    parent_joint[l]
                        .map(|ji| frame_of_link[link_index[robot.joints[ji].parent.as_str()]])
                })
                .collect(),
        };
        if degenerate && let Some((j, q)) = first_singular_joint(&model, MASS_CHECK_SAMPLES) {
            self.push(ModelError::SingularMassMatrix {
                file,
                line: Line(Some(joint_lines[j])),
                joint: model.joints[j].name.clone(),
                q,
            });
            return None;
        }
        Some(model)
    }

    fn geometry(&mut self, line: usize, what: &str, g: &GeometryElement) -> Option<Geometry> {
        use GeometryElement as G;
        let (geom, nums): (Geometry, Vec<f64>) = match g {
            G::Box(size) => (
                Geometry::Box {
                    size: Vector3::from(*size),
                },
                size.to_vec(),
            ),
            G::Cylinder { radius, length } => (
                Geometry::Cylinder {
                    radius: *radius,
                    length: *length,
                },
                vec![*radius, *length],
            ),
            G::Capsule { radius, length } => (
                Geometry::Capsule {
                    radius: *radius,
                    length: *length,
                },
                vec![*radius, *length],
            ),
            G::Sphere(radius) => (Geometry::Sphere { radius: *radius }, vec![*radius]),
            G::Mesh { filename, scale } => (
                Geometry::Mesh {
                    filename: filename.clone(),
                    scale: Vector3::from(*scale),
                },
                scale.to_vec(),
            ),
        };
        self.finite(line, || format!("{what} <geometry>"), &nums)
            .then_some(geom)
    }

    /// Check a composite body's barycentric tensor: positive semi-definite with principal moments
    /// meeting `I_a ≤ I_b + I_c`, within [`INERTIA_TOLERANCE`] of the largest principal moment or of
    /// `scale` (the largest of the tensor about the body origin, from which merging reduced it). An impossible tensor is
    /// an error, or a warning under [`InertiaCheck::Warn`]. Returns whether the body is regular
    /// (positive mass and a positive definite tensor); a degenerate one asks for the mass-matrix check.
    fn check_body(
        &mut self,
        joint: &Joint,
        line: Line,
        mass: f64,
        tensor: &Matrix3<f64>,
        scale: f64,
    ) -> bool {
        let eig = tensor.symmetric_eigen();
        let mut p = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
        p.sort_by(|a, b| a.total_cmp(b));
        let tol = INERTIA_TOLERANCE * p[2].abs().max(scale);
        let reason = if p[0] < -tol {
            Some("is not positive semi-definite")
        } else if p[2] > p[0] + p[1] + tol {
            Some("violates the triangle inequality")
        } else {
            None
        };
        if let Some(reason) = reason {
            let e = ModelError::InvalidInertia {
                file: self.file.clone(),
                line,
                link: shown(&joint.child_link),
                reason,
                principal: p,
            };
            match self.options.inertia_check {
                InertiaCheck::Refuse => self.push(e),
                InertiaCheck::Warn => self
                    .warnings
                    .push(format!("{e} (loaded: inertia_check = \"warn\")")),
            }
        }
        mass > 0.0 && p[0] > tol
    }
}

/// The unit vector along a URDF axis, scaled by its largest component first so that huge finite
/// components (`1e308 1e308 0`) do not overflow the norm (regression: that axis normalised to zero and
/// gave `M` a zero row). The caller has checked that the largest component is ≥ 1e-12.
fn unit_axis(xyz: &[f64; 3]) -> Unit<Vector3<f64>> {
    let a = Vector3::from(*xyz);
    Unit::new_normalize(a / a.amax())
}

/// A name from the file as an error message shows it: control characters and quotes escaped, so that a
/// name with a newline in it cannot break the one-line error (found by `tests/fuzz.rs::urdf_inputs`: a
/// link name with a newline gave a two-line message). Every joint or link name a [`ModelError`] carries
/// goes through it.
fn shown(name: &str) -> String {
    name.escape_debug().to_string()
}
