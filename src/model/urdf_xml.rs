//! Reading URDF XML into plain element records, each with its line (roxmltree parses the XML).
//!
//! It accepts what ROS's urdfdom accepts:
//! - elements the URDF specification does not define (`<ros2_control>`, `<sensor>`, `<gazebo>`, vendor
//!   tags), anywhere, are ignored and named once per kind in the warnings;
//! - optional attributes are optional: `<origin>` without `rpy`, `<texture/>` without a filename, a
//!   material without a colour, `<axis>` absent (x), `<limit>` without bounds (0), `<mimic>` without a
//!   multiplier (1) or offset (0);
//! - mesh file names are kept as written and never opened here;
//! - `<robot>` without a name (urdfdom refuses it) is named by the caller, with a warning.
//!
//! Required by urdfdom and here: `<link name>`, `<joint name type>`, a joint's
//! `<parent link>` and `<child link>`, an `<inertial>`'s `<mass value>` and the six `<inertia>`
//! components, and numbers where numbers are expected (with their count). Every problem is collected
//! with its line and the link or joint holding it; the caller reports them all at once.

use roxmltree::{Document, Node};
use std::collections::BTreeMap;

/// An `<origin>`: translation \[m\] and roll-pitch-yaw \[rad\] (zero when absent).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Pose {
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
}

/// A `<link>`.
#[derive(Debug)]
pub(super) struct Link {
    pub name: String,
    pub line: usize,
    pub inertial: Option<Inertial>,
    pub visuals: Vec<ShapeElement>,
    pub collisions: Vec<ShapeElement>,
}

/// An `<inertial>`: mass \[kg\] and the tensor `[ixx, ixy, ixz, iyy, iyz, izz]` [kg·m²] about the centre of
/// mass at `origin` (link frame).
#[derive(Debug)]
pub(super) struct Inertial {
    pub line: usize,
    pub origin: Pose,
    pub mass: f64,
    pub inertia: [f64; 6],
}

/// A geometry element.
#[derive(Debug)]
pub(super) enum GeometryElement {
    Box([f64; 3]),
    Cylinder { radius: f64, length: f64 },
    Capsule { radius: f64, length: f64 },
    Sphere(f64),
    Mesh { filename: String, scale: [f64; 3] },
}

/// A `<visual>` or `<collision>` with a geometry.
#[derive(Debug)]
pub(super) struct ShapeElement {
    pub line: usize,
    pub origin: Pose,
    pub geometry: GeometryElement,
    /// `<material name>` of a visual.
    pub material: Option<String>,
    /// `<material><color rgba>` of a visual.
    pub rgba: Option<[f64; 4]>,
}

/// A `<joint>`.
#[derive(Debug)]
pub(super) struct JointElement {
    pub name: String,
    pub line: usize,
    /// `type` as written.
    pub kind: String,
    pub origin: Pose,
    pub parent: String,
    pub child: String,
    /// `<axis xyz>`, default (1, 0, 0).
    pub axis: [f64; 3],
    /// `<limit>`: lower, upper, effort, velocity (0 when absent).
    pub limit: [f64; 4],
    pub mimic: Option<Mimic>,
}

/// A `<mimic>`: `q = multiplier · q_joint + offset`.
#[derive(Debug, Clone)]
pub(super) struct Mimic {
    pub line: usize,
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

/// A top-level `<material>`.
#[derive(Debug)]
pub(super) struct Material {
    pub name: String,
    pub rgba: Option<[f64; 4]>,
}

/// What a URDF holds, in file order.
#[derive(Debug, Default)]
pub(super) struct RobotElement {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<JointElement>,
    pub materials: Vec<Material>,
}

/// The result of reading: the records, the problems (`(line, message)`, file order) and the warnings.
pub(super) struct Read {
    pub robot: RobotElement,
    pub problems: Vec<(usize, String)>,
    pub warnings: Vec<String>,
}

/// Elements URDF defines but the dynamics do not read, ignored without a warning.
const SILENT: [&str; 4] = ["transmission", "gazebo", "safety_controller", "calibration"];

struct Reader {
    /// Byte offsets at which lines start (`Document::text_pos_at` scans the text from its start for
    /// each call: a 512-link URDF took 21 µs per link instead of 4).
    line_starts: Vec<usize>,
    problems: Vec<(usize, String)>,
    /// Ignored element kinds: first line and count.
    ignored: BTreeMap<String, (usize, usize)>,
}

/// Read URDF text. `Err((line, message))` when the XML itself is malformed.
pub(super) fn read(text: &str) -> Result<Read, (usize, String)> {
    let doc = Document::parse(text).map_err(|e| (e.pos().row as usize, e.to_string()))?;
    let mut r = Reader {
        line_starts: std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect(),
        problems: Vec::new(),
        ignored: BTreeMap::new(),
    };
    let root = doc.root_element();
    let mut robot = RobotElement::default();
    if root.tag_name().name() != "robot" {
        r.problem(
            root,
            format!(
                "the root element is <{}>, not <robot>",
                root.tag_name().name()
            ),
        );
    } else {
        // urdfdom requires a name; the dynamics do not (UR's xacro output lacks it)
        robot.name = root.attribute("name").unwrap_or_default().to_string();
        for n in root.children().filter(Node::is_element) {
            match n.tag_name().name() {
                "link" => {
                    if let Some(l) = r.link(n) {
                        robot.links.push(l);
                    }
                }
                "joint" => {
                    if let Some(j) = r.joint(n) {
                        robot.joints.push(j);
                    }
                }
                "material" => {
                    let name = n.attribute("name").unwrap_or_default().to_string();
                    let rgba = r.color(n, &format!("material '{name}'"));
                    robot.materials.push(Material { name, rgba });
                }
                _ => r.ignore(n),
            }
        }
    }
    let warnings = r
        .ignored
        .iter()
        .map(|(name, (line, count))| {
            if *count == 1 {
                format!("ignored <{name}> at line {line} (not read by the dynamics)")
            } else {
                format!(
                    "ignored {count} <{name}> elements, the first at line {line} (not read by the dynamics)"
                )
            }
        })
        .collect();
    Ok(Read {
        robot,
        problems: r.problems,
        warnings,
    })
}

impl Reader {
    fn line(&self, n: Node) -> usize {
        self.line_starts
            .partition_point(|&start| start <= n.range().start)
    }

    fn problem(&mut self, n: Node, message: String) {
        let line = self.line(n);
        self.problems.push((line, message));
    }

    fn ignore(&mut self, n: Node) {
        let name = n.tag_name().name();
        if SILENT.contains(&name) {
            return;
        }
        let line = self.line(n);
        let e = self.ignored.entry(name.to_string()).or_insert((line, 0));
        e.1 += 1;
    }

    fn required(&mut self, n: Node, attr: &str, what: &str) -> Option<String> {
        match n.attribute(attr) {
            Some(v) => Some(v.to_string()),
            None => {
                self.problem(n, format!("{what} has no '{attr}' attribute"));
                None
            }
        }
    }

    /// `N` numbers of attribute `attr` of `n`; `None` when absent; a problem (and `None`) when not
    /// numbers or not `N` of them.
    fn numbers<const N: usize>(&mut self, n: Node, attr: &str, owner: &str) -> Option<[f64; N]> {
        let v = n.attribute(attr)?;
        let tokens: Vec<&str> = v.split_whitespace().collect();
        let shown = format!("<{} {attr}=\"{v}\"> in {owner}", n.tag_name().name());
        if let Some(bad) = tokens.iter().find(|x| x.parse::<f64>().is_err()) {
            self.problem(n, format!("{shown}: '{bad}' is not a number"));
            return None;
        }
        if tokens.len() != N {
            self.problem(
                n,
                format!(
                    "{shown}: expected {N} number{}, found {}",
                    if N == 1 { "" } else { "s" },
                    tokens.len()
                ),
            );
            return None;
        }
        let mut out = [0.0; N];
        for (o, t) in out.iter_mut().zip(&tokens) {
            *o = t.parse().unwrap_or(f64::NAN);
        }
        Some(out)
    }

    fn number(&mut self, n: Node, attr: &str, owner: &str) -> Option<f64> {
        self.numbers::<1>(n, attr, owner).map(|[x]| x)
    }

    /// A required number: a problem when absent.
    fn required_number(&mut self, n: Node, attr: &str, owner: &str) -> f64 {
        if n.attribute(attr).is_none() {
            self.problem(
                n,
                format!(
                    "<{}> in {owner} has no '{attr}' attribute",
                    n.tag_name().name()
                ),
            );
            return 0.0;
        }
        self.number(n, attr, owner).unwrap_or(0.0)
    }

    fn origin(&mut self, parent: Node, owner: &str) -> Pose {
        let mut p = Pose::default();
        if let Some(o) = child(parent, "origin") {
            p.xyz = self.numbers(o, "xyz", owner).unwrap_or_default();
            p.rpy = self.numbers(o, "rpy", owner).unwrap_or_default();
        }
        p
    }

    fn color(&mut self, material: Node, owner: &str) -> Option<[f64; 4]> {
        for c in material.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "color" => return self.numbers(c, "rgba", owner),
                // `<texture filename>`: visuals only; a texture without a file is legal
                "texture" => {}
                _ => self.ignore(c),
            }
        }
        None
    }

    fn link(&mut self, n: Node) -> Option<Link> {
        let name = self.required(n, "name", "<link>")?;
        let owner = format!("link '{name}'");
        let mut link = Link {
            name,
            line: self.line(n),
            inertial: None,
            visuals: Vec::new(),
            collisions: Vec::new(),
        };
        for c in n.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "inertial" => link.inertial = Some(self.inertial(c, &owner)),
                "visual" => {
                    if let Some(s) = self.shape(c, &owner, true) {
                        link.visuals.push(s);
                    }
                }
                "collision" => {
                    if let Some(s) = self.shape(c, &owner, false) {
                        link.collisions.push(s);
                    }
                }
                _ => self.ignore(c),
            }
        }
        Some(link)
    }

    fn inertial(&mut self, n: Node, owner: &str) -> Inertial {
        let origin = self.origin(n, owner);
        let mass = match child(n, "mass") {
            Some(m) => self.required_number(m, "value", owner),
            None => {
                self.problem(n, format!("<inertial> in {owner} has no <mass>"));
                0.0
            }
        };
        let mut inertia = [0.0; 6];
        match child(n, "inertia") {
            Some(i) => {
                for (k, a) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
                    .iter()
                    .enumerate()
                {
                    inertia[k] = self.required_number(i, a, owner);
                }
            }
            None => self.problem(n, format!("<inertial> in {owner} has no <inertia>")),
        }
        for c in n.children().filter(Node::is_element) {
            if !matches!(c.tag_name().name(), "origin" | "mass" | "inertia") {
                self.ignore(c);
            }
        }
        Inertial {
            line: self.line(n),
            origin,
            mass,
            inertia,
        }
    }

    /// A visual or collision; `None` (with a problem) without a readable geometry.
    fn shape(&mut self, n: Node, owner: &str, visual: bool) -> Option<ShapeElement> {
        let what = if visual { "visual" } else { "collision" };
        let origin = self.origin(n, owner);
        let Some(g) = child(n, "geometry") else {
            self.problem(n, format!("<{what}> in {owner} has no <geometry>"));
            return None;
        };
        let Some(shape) = g.children().find(Node::is_element) else {
            self.problem(g, format!("<geometry> in {owner} is empty"));
            return None;
        };
        let geometry = match shape.tag_name().name() {
            "box" => GeometryElement::Box(self.numbers(shape, "size", owner).unwrap_or_default()),
            "cylinder" => GeometryElement::Cylinder {
                radius: self.required_number(shape, "radius", owner),
                length: self.required_number(shape, "length", owner),
            },
            "capsule" => GeometryElement::Capsule {
                radius: self.required_number(shape, "radius", owner),
                length: self.required_number(shape, "length", owner),
            },
            "sphere" => GeometryElement::Sphere(self.required_number(shape, "radius", owner)),
            "mesh" => GeometryElement::Mesh {
                filename: self.required(shape, "filename", &format!("<mesh> in {owner}"))?,
                scale: self.numbers(shape, "scale", owner).unwrap_or([1.0; 3]),
            },
            other => {
                self.problem(
                    shape,
                    format!("<geometry> in {owner} holds <{other}>, not a URDF shape"),
                );
                return None;
            }
        };
        let (mut material, mut rgba) = (None, None);
        if visual && let Some(m) = child(n, "material") {
            material = m.attribute("name").map(str::to_string);
            rgba = self.color(m, owner);
        }
        for c in n.children().filter(Node::is_element) {
            if !matches!(c.tag_name().name(), "origin" | "geometry" | "material") {
                self.ignore(c);
            }
        }
        Some(ShapeElement {
            line: self.line(n),
            origin,
            geometry,
            material,
            rgba,
        })
    }

    fn joint(&mut self, n: Node) -> Option<JointElement> {
        let name = self.required(n, "name", "<joint>")?;
        let owner = format!("joint '{name}'");
        let kind = self.required(n, "type", &format!("<{owner}>"))?;
        let mut link_of = |role: &str| -> Option<String> {
            match child(n, role) {
                Some(c) => self.required(c, "link", &format!("<{role}> of {owner}")),
                None => {
                    self.problem(n, format!("{owner} has no <{role}>"));
                    None
                }
            }
        };
        let parent = link_of("parent");
        let child_link = link_of("child");
        let origin = self.origin(n, &owner);
        let axis = match child(n, "axis") {
            Some(a) => self.numbers(a, "xyz", &owner).unwrap_or([1.0, 0.0, 0.0]),
            None => [1.0, 0.0, 0.0],
        };
        let mut limit = [0.0; 4];
        if let Some(l) = child(n, "limit") {
            for (k, a) in ["lower", "upper", "effort", "velocity"].iter().enumerate() {
                limit[k] = self.number(l, a, &owner).unwrap_or(0.0);
            }
        }
        let mimic = match child(n, "mimic") {
            Some(m) => self
                .required(m, "joint", &format!("<mimic> of {owner}"))
                .map(|joint| Mimic {
                    line: self.line(m),
                    joint,
                    multiplier: self.number(m, "multiplier", &owner).unwrap_or(1.0),
                    offset: self.number(m, "offset", &owner).unwrap_or(0.0),
                }),
            None => None,
        };
        for c in n.children().filter(Node::is_element) {
            if !matches!(
                c.tag_name().name(),
                "origin" | "parent" | "child" | "axis" | "limit" | "dynamics" | "mimic"
            ) {
                self.ignore(c);
            }
        }
        Some(JointElement {
            name,
            line: self.line(n),
            kind,
            origin,
            parent: parent?,
            child: child_link?,
            axis,
            limit,
            mimic,
        })
    }
}

/// The first child element of `n` named `name`.
fn child<'a, 'i>(n: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    n.children()
        .find(|c| c.is_element() && c.tag_name().name() == name)
}
