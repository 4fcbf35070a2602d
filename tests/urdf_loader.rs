//! What real robot descriptions need from the URDF loader: it accepts what urdfdom accepts, checks
//! inertia where it enters the dynamics, and reports every problem of a file at once.

use impact_map::model::{
    InertiaCheck, MAX_LISTED_PROBLEMS, ModelError, UrdfOptions, from_urdf_str, from_urdf_str_with,
};
use std::path::Path;

fn load(text: &str) -> Result<impact_map::Model, ModelError> {
    from_urdf_str(text, Path::new("r.urdf"))
}

/// A two-joint arm: `base → j1 (z) → l1 → j2 (y) → l2`, with `L1` and `L2` as the links' bodies.
fn arm(l1: &str, l2: &str, extra: &str) -> String {
    format!(
        r#"<robot name="arm">
  <link name="base"/>
  <link name="l1">{l1}</link>
  <link name="l2">{l2}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  {extra}
</robot>"#
    )
}

fn inertial(mass: f64, xyz: &str, i: [f64; 6]) -> String {
    format!(
        r#"<inertial><origin xyz="{xyz}"/><mass value="{mass}"/><inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/></inertial>"#,
        i[0], i[1], i[2], i[3], i[4], i[5]
    )
}

const BODY: [f64; 6] = [0.01, 0.0, 0.0, 0.01, 0.0, 0.005];

#[test]
fn unknown_elements_are_ignored_with_one_warning_per_kind() {
    let l1 = format!("{}<sensor name=\"s\"/>", inertial(1.0, "0 0 0.1", BODY));
    let extra = r#"<ros2_control name="a"><joint name="j1"/></ros2_control>
  <ros2_control name="b"/>
  <sensor name="imu"/>
  <gazebo reference="l1"/>
  <transmission name="t"/>"#;
    let m = load(&arm(&l1, &inertial(0.5, "0.1 0 0", BODY), extra)).unwrap();
    let w = m.load_warnings();
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].contains("2 <ros2_control> elements, the first at line 9"),
        "{w:?}"
    );
    assert!(w[1].contains("2 <sensor> elements"), "{w:?}");
}

#[test]
fn optional_attributes_are_optional() {
    let visual = r#"<visual><geometry><box size="0.1 0.1 0.1"/></geometry>
      <material name="grey"><texture/></material></visual>
      <visual><geometry><mesh filename="package://arm/meshes/l1.dae"/></geometry><material name="m"/></visual>"#;
    let l1 = format!("{}{visual}", inertial(1.0, "0 0 0.1", BODY));
    let m = load(&arm(
        &l1,
        &inertial(0.5, "0.1 0 0", BODY),
        r#"<material name="m"/>"#,
    ))
    .unwrap();
    assert!(m.load_warnings().is_empty(), "{:?}", m.load_warnings());
    assert_eq!(m.visuals().len(), 2);
}

/// Baxter's, Talos's and so101's point masses (mass > 0, zero tensor) and finger_edu's slender rod
/// `(I, I, 0)` are valid bodies.
#[test]
fn point_masses_and_slender_rods_load() {
    let point = inertial(0.5, "0.2 0 0", [0.0; 6]);
    assert!(load(&arm(&inertial(1.0, "0 0 0.1", BODY), &point, "")).is_ok());
    let rod = inertial(0.5, "0.2 0 0", [1e-3, 0.0, 0.0, 1e-3, 0.0, 0.0]);
    assert!(load(&arm(&inertial(1.0, "0 0 0.1", BODY), &rod, "")).is_ok());
}

/// A point mass on the axis of the joint that moves it leaves that joint without inertia: refused,
/// by the joint's name. The same mass off the axis is fine (above).
#[test]
fn a_point_mass_on_its_joint_axis_is_refused() {
    let on_axis = inertial(0.5, "0 0.2 0", [0.0; 6]);
    match load(&arm(&inertial(1.0, "0 0 0.1", BODY), &on_axis, "")) {
        Err(ModelError::SingularMassMatrix { joint, .. }) => assert_eq!(joint, "j2"),
        other => panic!("{other:?}"),
    }
}

/// `human.urdf`: massless virtual links between joints that meet at one point; the body beyond them
/// makes the mass matrix positive definite.
#[test]
fn massless_links_between_joints_load_when_the_mass_matrix_is_definite() {
    let m = load(&arm(
        "",
        &inertial(2.0, "0.1 0 0.05", [0.02, 0.0, 0.0, 0.03, 0.0, 0.04]),
        "",
    ))
    .unwrap();
    assert_eq!(m.bodies()[0].mass, 0.0);
}

/// ANYmal, B1, Go1, HyQ and Tiago have an impossible tensor on a link welded to the base: it never
/// moves, so it never enters the dynamics.
#[test]
fn an_impossible_tensor_welded_to_the_base_is_not_checked() {
    let extra = format!(
        r#"<link name="cover">{}</link><joint name="weld" type="fixed"><parent link="base"/><child link="cover"/></joint>"#,
        inertial(1.0, "0 0 0", [-1.0, 0.0, 0.0, 1.0, 0.0, 1.0])
    );
    let good = (
        inertial(1.0, "0 0 0.1", BODY),
        inertial(0.5, "0.1 0 0", BODY),
    );
    assert!(load(&arm(&good.0, &good.1, &extra)).is_ok());
}

#[test]
fn an_impossible_moving_tensor_is_refused_or_loaded_with_a_warning() {
    let bad = inertial(0.5, "0.1 0 0", [0.001, 0.0, 0.0, 0.001, 0.0, 0.005]);
    let text = arm(&inertial(1.0, "0 0 0.1", BODY), &bad, "");
    match load(&text) {
        Err(ModelError::InvalidInertia { link, reason, .. }) => {
            assert_eq!(
                (link.as_str(), reason),
                ("l2", "violates the triangle inequality")
            )
        }
        other => panic!("{other:?}"),
    }
    let warn = UrdfOptions::default().with_inertia_check(InertiaCheck::Warn);
    let m = from_urdf_str_with(&text, Path::new("r.urdf"), &warn).unwrap();
    assert!(
        m.load_warnings()[0].contains("link 'l2': inertia tensor violates the triangle inequality"),
        "{:?}",
        m.load_warnings()
    );
}

/// iCub needed 48 runs to load, one fix per run: every problem is now reported by the first run.
#[test]
fn every_problem_is_reported_at_once() {
    let mut links = String::new();
    for i in 0..25 {
        links += &format!(
            "<link name=\"x{i}\"><inertial><mass value=\"{i}.x\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n"
        );
    }
    let text = arm(
        &inertial(1.0, "0 0 0.1", BODY),
        &inertial(0.5, "0.1 0 0", BODY),
        &links,
    );
    match load(&text) {
        Err(e @ ModelError::Several { .. }) => {
            let ModelError::Several { errors, more, .. } = &e else {
                unreachable!()
            };
            // 25 bad numbers; the 25 extra links are roots too (one more problem)
            assert_eq!(
                (errors.len(), errors.len() + more),
                (MAX_LISTED_PROBLEMS, 26)
            );
            let text = e.to_string();
            let lines: Vec<&str> = text.lines().collect();
            assert_eq!(lines[0], "r.urdf: 26 problems");
            assert!(
                lines[1].contains("line 9: <mass value=\"0.x\"> in link 'x0'"),
                "{text}"
            );
            assert_eq!(lines.len(), 1 + MAX_LISTED_PROBLEMS + 1);
            assert_eq!(lines[lines.len() - 1], "... and 6 more");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_file_without_links_says_so() {
    let e = load(r#"<robot name="empty"></robot>"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("the robot has no <link>"), "{e}");
}

#[test]
fn a_mimic_joint_is_named_in_the_warnings() {
    let text = arm(
        &inertial(1.0, "0 0 0.1", BODY),
        &inertial(0.5, "0.1 0 0", BODY),
        "",
    )
    .replace(
        r#"<origin xyz="0 0 0.3"/>"#,
        r#"<origin xyz="0 0 0.3"/><mimic joint="j1" multiplier="-1"/>"#,
    );
    let m = load(&text).unwrap();
    assert!(
        m.load_warnings()[0].contains("joint 'j2' mimics 'j1' (multiplier -1, offset 0)"),
        "{:?}",
        m.load_warnings()
    );
    // Alex's hands mimic joints of another file: harmless while mimics are independent joints
    let m = load(&text.replace(r#"joint="j1""#, r#"joint="jx""#)).unwrap();
    assert!(
        m.load_warnings()[0].contains("mimics 'jx', a joint this file does not have"),
        "{:?}",
        m.load_warnings()
    );
    // a mimic of a mimic (here itself) is refused
    let e = load(&text.replace(r#"joint="j1""#, r#"joint="j2""#)).unwrap_err();
    assert!(
        e.to_string()
            .contains("mimics 'j2', which is itself a mimic"),
        "{e}"
    );
}

/// `robot init`'s file for the Panda's URDF loads as written, lists the 7 joints with placeholders and
/// picks the deepest leaf (the sphere's contact point, 7 joints from the base).
#[test]
fn robot_init_writes_a_file_that_loads() {
    use impact_map::Robot;
    use impact_map::robot::{PLACEHOLDER_STIFFNESS, deepest_leaf, robot_file_text};
    let urdf = include_str!("../assets/panda.urdf");
    let model = from_urdf_str(urdf, Path::new("panda.urdf")).unwrap();
    let (leaf, depth) = deepest_leaf(&model).unwrap();
    assert_eq!(
        (model.frames()[leaf].name.as_str(), depth),
        ("contact_point", 7)
    );
    let text = robot_file_text(&model, "panda.urdf", None, Path::new("panda.urdf")).unwrap();
    assert_eq!(text.matches("[[joint]]").count(), 7);
    assert!(text.contains("# contact_frame: the deepest leaf link (7 moving joints"));
    let robot = Robot::from_toml_str(&text, Path::new("robot.toml"), |_| {
        Ok((urdf.to_string(), "panda.urdf".into()))
    })
    .unwrap();
    assert_eq!(robot.model.nv(), 7);
    assert!(
        robot
            .actuators
            .stiffness()
            .iter()
            .all(|&k| k == PLACEHOLDER_STIFFNESS)
    );
    let e = robot_file_text(
        &model,
        "panda.urdf",
        Some("panda_link0"),
        Path::new("panda.urdf"),
    );
    assert!(e.unwrap_err().to_string().contains("fixed to the base"));
}
