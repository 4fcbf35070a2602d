//! Building a validated [`Model`] from URDF text (parsed by `urdf-rs`).
//!
//! Checks, each reported as a [`ModelError`] naming the file and the joint or link: XML/URDF syntax,
//! unsupported joint types (floating, planar, spherical), unknown parent/child links, duplicate names,
//! a link with two parents, not exactly one root, non-finite numbers anywhere in origins, axes, limits
//! and inertials, zero axes, inverted limits, negative masses, moving bodies without positive mass, and
//! inertia tensors that are not positive definite or violate the triangle inequality.

use super::{
    Body, Frame, Geometry, Joint, JointKind, JointLimits, KinematicStep, Model, ModelError,
    STANDARD_GRAVITY, Shape,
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

/// One start tag of a URDF, as the locating scan sees it.
struct Tag {
    name: String,
    attrs: Vec<(String, String)>,
    line: usize,
    /// The enclosing `<link>` or `<joint>`: `link 'name'` / `joint 'name'`.
    owner: Option<String>,
    /// Element depth (1 for `<robot>`).
    depth: usize,
}

/// The start tags of `text` (comments, CDATA, declarations skipped) and, when the text ends inside
/// an element, that element and its line. A scan for error messages only: urdf-rs parses.
fn scan_tags(text: &str) -> (Vec<Tag>, Option<(String, usize)>) {
    let b = text.as_bytes();
    let (mut i, mut line) = (0usize, 1usize);
    let mut tags = Vec::new();
    let mut open: Vec<(String, usize, Option<String>)> = Vec::new();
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
            let unclosed = open.last().map(|(n, l, _)| (n.clone(), *l));
            return (tags, unclosed.or(Some(("(a tag)".into(), line))));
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
            if let Some(k) = open.iter().rposition(|(n, _, _)| n == name) {
                open.truncate(k);
            }
            continue;
        }
        let self_closing = body.ends_with('/');
        let body = body.trim_end_matches('/');
        let name: String = body.chars().take_while(|c| !c.is_whitespace()).collect();
        let attrs = parse_attrs(&body[name.len()..]);
        let owner = if name == "link" || name == "joint" {
            attrs
                .iter()
                .find(|(k, _)| k == "name")
                .map(|(_, v)| format!("{name} '{v}'"))
        } else {
            open.iter().rev().find_map(|(_, _, o)| o.clone())
        };
        tags.push(Tag {
            name: name.clone(),
            attrs,
            line: start_line,
            owner: owner.clone(),
            depth: open.len() + 1,
        });
        if !self_closing {
            open.push((name, start_line, owner));
        }
    }
    (tags, open.last().map(|(n, l, _)| (n.clone(), *l)))
}

/// `key="value"` pairs of a tag body.
fn parse_attrs(body: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = body;
    while let Some(eq) = rest.find('=') {
        let key = rest[..eq].trim().to_string();
        let after = rest[eq + 1..].trim_start();
        let Some(q) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            break;
        };
        let Some(close) = after[1..].find(q) else {
            break;
        };
        out.push((key, after[1..1 + close].to_string()));
        rest = &after[close + 2..];
    }
    out
}

/// How many numbers an attribute of an element must hold, for the attributes urdf-rs reads as
/// numbers.
fn numeric_arity(element: &str, attr: &str) -> Option<usize> {
    Some(match (element, attr) {
        ("origin", "xyz" | "rpy") | ("axis", "xyz") | ("box", "size") | ("mesh", "scale") => 3,
        ("color", "rgba") => 4,
        ("mass", "value")
        | ("inertia", "ixx" | "ixy" | "ixz" | "iyy" | "iyz" | "izz")
        | ("limit", "lower" | "upper" | "effort" | "velocity")
        | ("dynamics", "damping" | "friction")
        | ("cylinder" | "capsule", "radius" | "length")
        | ("sphere", "radius")
        | ("mimic", "multiplier" | "offset")
        | (
            "safety_controller",
            "soft_lower_limit" | "soft_upper_limit" | "k_position" | "k_velocity",
        ) => 1,
        _ => return None,
    })
}

/// The first problem the scan can name with its line and element: a file that ends inside an
/// element, or a number attribute that is not numbers or has the wrong count.
fn locate_problem(text: &str) -> Option<String> {
    let (tags, unclosed) = scan_tags(text);
    for t in &tags {
        for (k, v) in &t.attrs {
            let Some(n) = numeric_arity(&t.name, k) else {
                continue;
            };
            let within = t
                .owner
                .as_deref()
                .map(|o| format!(" in {o}"))
                .unwrap_or_default();
            let tokens: Vec<&str> = v.split_whitespace().collect();
            if let Some(bad) = tokens.iter().find(|x| x.parse::<f64>().is_err()) {
                return Some(format!(
                    "line {}: <{} {k}=\"{v}\">{within}: '{bad}' is not a number",
                    t.line, t.name
                ));
            }
            if tokens.len() != n {
                return Some(format!(
                    "line {}: <{} {k}=\"{v}\">{within}: expected {n} number{}, found {}",
                    t.line,
                    t.name,
                    if n == 1 { "" } else { "s" },
                    tokens.len()
                ));
            }
        }
    }
    unclosed.map(|(name, line)| {
        format!("the file ends inside <{name}> opened at line {line} (truncated?)")
    })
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

/// Elements `<robot>` may hold; another one (a misspelt `<link>`) would be ignored by the parser and
/// surface later as a confusing error.
const ROBOT_CHILDREN: [&str; 5] = ["link", "joint", "material", "transmission", "gazebo"];

/// The first child of `<robot>` that is not a URDF element: `(name, line)`.
fn unknown_robot_child(text: &str) -> Option<(String, usize)> {
    scan_tags(text)
        .0
        .into_iter()
        .find(|t| {
            t.depth == 2 && !ROBOT_CHILDREN.contains(&t.name.as_str()) && !t.name.contains(':')
        })
        .map(|t| (t.name, t.line))
}

/// Relative tolerance of the inertia triangle-inequality check (rounding in published tensors).
const TRIANGLE_TOLERANCE: f64 = 1e-9;

/// Load a model from a URDF file.
pub fn from_urdf_file(path: &Path) -> Result<Model, ModelError> {
    let text = crate::util::read_text(path).map_err(|source| ModelError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    from_urdf_str(&text, path)
}

/// Build a model from URDF text; `file` is only used in error messages and [`Model::source`].
pub fn from_urdf_str(text: &str, file: &Path) -> Result<Model, ModelError> {
    let file = file.to_path_buf();
    // the XML reader recurses per nesting level: 20 000 nested elements overflowed the stack (abort)
    if let Some((depth, line)) = xml_too_deep(text, MAX_XML_DEPTH) {
        return Err(ModelError::Parse {
            file,
            message: format!(
                "elements nested {depth} deep at line {line} (a URDF needs a handful; the limit is {MAX_XML_DEPTH})"
            ),
        });
    }
    // urdf-rs reports malformed XML as errors; guard against a panic in the XML stack anyway, so a
    // garbled file can never abort the caller.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    let robot = match parsed {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => {
            // urdf-rs names neither line nor element ("invalid float literal", "expected 3 found
            // 0", "No elements found"): locate the problem when the scan can
            let message = printable(&match locate_problem(text) {
                Some(m) => m,
                None => e.to_string().replace('\n', " "),
            });
            return Err(ModelError::Parse { file, message });
        }
        Err(_) => {
            return Err(ModelError::Parse {
                file,
                message: "the XML parser failed on this input".into(),
            });
        }
    };
    if let Some((name, line)) = unknown_robot_child(text) {
        return Err(ModelError::Parse {
            file,
            message: printable(&format!(
                "line {line}: unknown element <{name}> in <robot> (URDF has {})",
                ROBOT_CHILDREN.map(|c| format!("<{c}>")).join(", ")
            )),
        });
    }
    Builder { file }.build(&robot)
}

struct Builder {
    file: PathBuf,
}

fn pose(p: &urdf_rs::Pose) -> IsometryMatrix3<f64> {
    let r = Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    IsometryMatrix3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), r)
}

impl Builder {
    fn finite(&self, element: impl FnOnce() -> String, values: &[f64]) -> Result<(), ModelError> {
        if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite {
                file: self.file.clone(),
                element: element(),
                value,
            });
        }
        // regression (fuzz): a mass of 1e308 loaded and gave M(q) = inf
        if let Some(&value) = values.iter().find(|v| v.abs() > MAX_ABS_VALUE) {
            return Err(ModelError::OutOfRange {
                file: self.file.clone(),
                element: element(),
                value,
                limit: MAX_ABS_VALUE,
            });
        }
        Ok(())
    }

    fn finite_pose(&self, what: &str, p: &urdf_rs::Pose) -> Result<(), ModelError> {
        self.finite(|| format!("{what} <origin xyz>"), &p.xyz[..])?;
        self.finite(|| format!("{what} <origin rpy>"), &p.rpy[..])
    }

    fn build(&self, robot: &urdf_rs::Robot) -> Result<Model, ModelError> {
        let file = &self.file;
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ModelError::DuplicateName {
                    file: file.clone(),
                    kind: "link",
                    name: shown(&l.name),
                });
            }
        }
        let mut joint_names: HashMap<&str, ()> = HashMap::new();
        // parent joint of each link, and children joints of each link in file order
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (ji, j) in robot.joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), ()).is_some() {
                return Err(ModelError::DuplicateName {
                    file: file.clone(),
                    kind: "joint",
                    name: shown(&j.name),
                });
            }
            use urdf_rs::JointType as T;
            match j.joint_type {
                T::Revolute | T::Continuous | T::Prismatic | T::Fixed => {}
                T::Floating => return Err(self.unsupported(j, "floating")),
                T::Planar => return Err(self.unsupported(j, "planar")),
                T::Spherical => return Err(self.unsupported(j, "spherical")),
            }
            let lookup = |role: &'static str, name: &str| {
                link_index
                    .get(name)
                    .copied()
                    .ok_or_else(|| ModelError::UnknownLink {
                        file: file.clone(),
                        joint: shown(&j.name),
                        role,
                        link: shown(name),
                    })
            };
            let p = lookup("parent", &j.parent.link)?;
            let c = lookup("child", &j.child.link)?;
            if let Some(prev) = parent_joint[c] {
                return Err(ModelError::TwoParents {
                    file: file.clone(),
                    link: shown(&robot.links[c].name),
                    first: shown(&robot.joints[prev].name),
                    second: shown(&j.name),
                });
            }
            parent_joint[c] = Some(ji);
            children[p].push(ji);
            self.finite_pose(&format!("joint '{}'", j.name), &j.origin)?;
            if j.joint_type != T::Fixed {
                // a direction: any finite size is normalised (unit_axis), so no magnitude bound
                if let Some(&value) = j.axis.xyz.iter().find(|v| !v.is_finite()) {
                    return Err(ModelError::NonFinite {
                        file: self.file.clone(),
                        element: format!("joint '{}' <axis xyz>", j.name),
                        value,
                    });
                }
                let lim = &j.limit;
                for (v, what) in [
                    (lim.lower, "lower"),
                    (lim.upper, "upper"),
                    (lim.velocity, "velocity"),
                    (lim.effort, "effort"),
                ] {
                    if v.is_nan() {
                        return Err(ModelError::NonFinite {
                            file: file.clone(),
                            element: format!("joint '{}' <limit {what}>", j.name),
                            value: v,
                        });
                    }
                }
                if j.joint_type != T::Continuous && lim.lower > lim.upper {
                    return Err(ModelError::InvalidLimits {
                        file: file.clone(),
                        joint: shown(&j.name),
                        lower: lim.lower,
                        upper: lim.upper,
                    });
                }
                let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                // the largest component, not the norm: |(1e308, 1e308, 0)| overflows to infinity
                if a.amax() < 1e-12 {
                    return Err(ModelError::ZeroAxis {
                        file: file.clone(),
                        joint: shown(&j.name),
                    });
                }
            }
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        if roots.len() != 1 {
            return Err(ModelError::Roots {
                file: file.clone(),
                roots: roots.iter().map(|&i| shown(&robot.links[i].name)).collect(),
            });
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
                parent: Option<usize>,
                origin: IsometryMatrix3<f64>,
            },
        }
        let mut joints: Vec<Joint> = Vec::new();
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
                    parent,
                    origin,
                } => {
                    let j = &robot.joints[joint];
                    let kind = match j.joint_type {
                        urdf_rs::JointType::Revolute => JointKind::Revolute,
                        urdf_rs::JointType::Continuous => JointKind::Continuous,
                        _ => JointKind::Prismatic,
                    };
                    let lim = &j.limit;
                    let unlimited = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
                    let (lower, upper) = if kind == JointKind::Continuous {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (lim.lower, lim.upper)
                    };
                    joints.push(Joint {
                        name: shown(&j.name),
                        kind,
                        parent,
                        origin,
                        axis: unit_axis(&j.axis.xyz[..]),
                        limits: JointLimits {
                            lower,
                            upper,
                            velocity: unlimited(lim.velocity),
                            effort: unlimited(lim.effort),
                        },
                        child_link: j.child.link.clone(),
                    });
                    (Some(joints.len() - 1), IsometryMatrix3::identity())
                }
            };
            link_body[l] = body;
            link_placement[l] = placement;
            // push children in reverse so that the first joint in the file is visited first
            for &ji in children[l].iter().rev() {
                let j = &robot.joints[ji];
                let c = link_index[j.child.link.as_str()];
                let origin = placement * pose(&j.origin);
                let via = if j.joint_type == urdf_rs::JointType::Fixed {
                    Via::Fixed {
                        body,
                        placement: origin,
                    }
                } else {
                    Via::Moving {
                        joint: ji,
                        parent: body,
                        origin,
                    }
                };
                stack.push((c, via));
            }
        }
        if visited.iter().any(|v| !v) {
            // links unreachable from the single root form a loop
            return Err(ModelError::Roots {
                file: file.clone(),
                roots: Vec::new(),
            });
        }
        let link_body_final = link_body;
        if joints.is_empty() {
            return Err(ModelError::NoMovingJoint { file: file.clone() });
        }
        if joints.len() > MAX_JOINTS {
            return Err(ModelError::TooManyJoints {
                file: file.clone(),
                got: joints.len(),
                max: MAX_JOINTS,
            });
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
                body: link_body_final[l],
                placement: link_placement[l],
            });
            let inr = &link.inertial;
            let what = format!("link '{}'", link.name);
            self.finite_pose(&format!("{what} <inertial>"), &inr.origin)?;
            let i = &inr.inertia;
            self.finite(|| format!("{what} <mass>"), &[inr.mass.value])?;
            self.finite(
                || format!("{what} <inertia>"),
                &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
            )?;
            if inr.mass.value < 0.0 {
                return Err(ModelError::NegativeMass {
                    file: file.clone(),
                    link: shown(&link.name),
                    mass: inr.mass.value,
                });
            }
            let tensor = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            if inr.mass.value > 0.0 {
                self.check_inertia(&link.name, &tensor)?;
            }
            if let Some(b) = link_body_final[l]
                && inr.mass.value > 0.0
            {
                let in_body = link_placement[l] * pose(&inr.origin);
                let r = in_body.rotation.matrix();
                let c = in_body.translation.vector;
                acc[b].add(&SpatialInertia::from_com(
                    inr.mass.value,
                    &c,
                    &(r * tensor * r.transpose()),
                ));
            }
        }
        let mut bodies = Vec::with_capacity(n);
        for (b, s) in acc.iter().enumerate() {
            if s.mass <= 0.0 {
                return Err(ModelError::NonPositiveMass {
                    file: file.clone(),
                    link: shown(&joints[b].child_link),
                    joint: shown(&joints[b].name),
                    mass: s.mass,
                });
            }
            let c = s.com();
            let i_com =
                s.i_o - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * s.mass;
            let i_com = (i_com + i_com.transpose()) * 0.5;
            bodies.push(Body {
                mass: s.mass,
                com: c,
                inertia: i_com,
            });
        }
        let total_mass = bodies.iter().map(|b| b.mass).sum();

        let shapes = |visual: bool| -> Result<Vec<Shape>, ModelError> {
            let mut out = Vec::new();
            for &l in &frame_order {
                let link = &robot.links[l];
                let items: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry, Option<[f64; 4]>)> = if visual {
                    link.visual
                        .iter()
                        .map(|v| {
                            (
                                &v.origin,
                                &v.geometry,
                                v.material
                                    .as_ref()
                                    .and_then(|m| m.color.as_ref())
                                    .map(|c| c.rgba.0)
                                    .or_else(|| material_color(robot, v)),
                            )
                        })
                        .collect()
                } else {
                    link.collision
                        .iter()
                        .map(|c| (&c.origin, &c.geometry, None))
                        .collect()
                };
                let what = format!(
                    "link '{}' <{}>",
                    link.name,
                    if visual { "visual" } else { "collision" }
                );
                for (origin, g, rgba) in items {
                    self.finite_pose(&what, origin)?;
                    let geometry = self.geometry(&what, g)?;
                    out.push(Shape {
                        frame: frame_of_link[l],
                        origin: pose(origin),
                        geometry,
                        rgba,
                    });
                }
            }
            Ok(out)
        };
        let visuals = shapes(true)?;
        let collisions = shapes(false)?;

        Ok(Model {
            name: robot.name.clone(),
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
        })
    }

    fn unsupported(&self, j: &urdf_rs::Joint, kind: &str) -> ModelError {
        ModelError::UnsupportedJointType {
            file: self.file.clone(),
            joint: shown(&j.name),
            kind: kind.to_string(),
        }
    }

    fn geometry(&self, what: &str, g: &urdf_rs::Geometry) -> Result<Geometry, ModelError> {
        use urdf_rs::Geometry as G;
        let (geom, nums): (Geometry, Vec<f64>) = match g {
            G::Box { size } => (
                Geometry::Box {
                    size: Vector3::new(size[0], size[1], size[2]),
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
            G::Sphere { radius } => (Geometry::Sphere { radius: *radius }, vec![*radius]),
            G::Mesh { filename, scale } => {
                let s = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                (
                    Geometry::Mesh {
                        filename: filename.clone(),
                        scale: Vector3::new(s[0], s[1], s[2]),
                    },
                    s.to_vec(),
                )
            }
        };
        self.finite(|| format!("{what} <geometry>"), &nums)?;
        Ok(geom)
    }

    /// Positive definite with principal moments satisfying `I_a ≤ I_b + I_c` (any body's
    /// barycentric tensor does).
    fn check_inertia(&self, link: &str, tensor: &Matrix3<f64>) -> Result<(), ModelError> {
        let eig = tensor.symmetric_eigen();
        let mut p = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
        p.sort_by(|a, b| a.total_cmp(b));
        let err = |reason| ModelError::InvalidInertia {
            file: self.file.clone(),
            link: shown(link),
            reason,
            principal: p,
        };
        if p[0] <= 0.0 {
            return Err(err("is not positive definite"));
        }
        if p[2] > (p[0] + p[1]) * (1.0 + TRIANGLE_TOLERANCE) {
            return Err(err("violates the triangle inequality"));
        }
        Ok(())
    }
}

fn material_color(robot: &urdf_rs::Robot, v: &urdf_rs::Visual) -> Option<[f64; 4]> {
    let name = &v.material.as_ref()?.name;
    robot
        .materials
        .iter()
        .find(|m| &m.name == name)?
        .color
        .as_ref()
        .map(|c| c.rgba.0)
}

/// The unit vector along a URDF axis, scaled by its largest component first so that huge finite
/// components (`1e308 1e308 0`) do not overflow the norm (regression: that axis normalised to zero and
/// gave `M` a zero row). The caller has checked that the largest component is ≥ 1e-12.
fn unit_axis(xyz: &[f64]) -> Unit<Vector3<f64>> {
    let a = Vector3::new(xyz[0], xyz[1], xyz[2]);
    Unit::new_normalize(a / a.amax())
}

/// A name from the file as an error message shows it: control characters and quotes escaped, so that a
/// name with a newline in it cannot break the one-line error (found by `tests/fuzz.rs::urdf_inputs`: a
/// link name with a newline gave a two-line message). Every joint or link name a [`ModelError`] carries
/// goes through it.
fn shown(name: &str) -> String {
    name.escape_debug().to_string()
}
