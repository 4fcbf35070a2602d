//! Every bad-URDF and bad-robot-file case yields its own error variant, naming the element; garbled
//! text never panics.

mod common;

use common::garble;
use impact_map::model::{ModelError, from_urdf_str};
use impact_map::robot::RobotFileError;
use impact_map::{Robot, assets};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

/// A valid two-link URDF; tests replace pieces of it.
const GOOD: &str = r#"<robot name="two">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.1 0 0" rpy="0.3 0.2 0.1"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="jt" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.2 0 0" rpy="0 0 0"/></joint>
</robot>"#;

fn load(text: &str) -> Result<impact_map::Model, ModelError> {
    from_urdf_str(text, Path::new("test.urdf"))
}

#[test]
fn good_urdf_loads_with_fixed_frames_addressable() {
    let m = load(GOOD).unwrap();
    assert_eq!(m.nv(), 2);
    assert_eq!(m.joint_names(), vec!["j1", "j2"]);
    assert!(m.frame_index("tool").is_some());
    assert!(m.frame_index("base").is_some());
    assert_eq!(m.frames()[m.frame_index("tool").unwrap()].body, Some(1));
}

#[test]
fn fixed_link_inertia_is_merged_into_parent_body() {
    let merged = GOOD.replace(r#"<link name="tool"/>"#, r#"<link name="tool"><inertial><origin xyz="0 0 0"/><mass value="0.25"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>"#);
    let m = load(&merged).unwrap();
    let b = &m.bodies()[1];
    assert!((b.mass - 0.75).abs() < 1e-15);
    // CoM: (0.5 * 0.1 + 0.25 * 0.2) / 0.75 along x
    assert!((b.com.x - (0.05 + 0.05) / 0.75).abs() < 1e-15);
}

#[test]
fn unsupported_joint_types() {
    for kind in ["floating", "planar"] {
        let text = GOOD.replace(
            r#"name="j2" type="continuous""#,
            &format!(r#"name="j2" type="{kind}""#),
        );
        match load(&text) {
            Err(ModelError::UnsupportedJointType { joint, kind: k, .. }) => {
                assert_eq!(joint, "j2");
                assert_eq!(k, kind);
            }
            other => panic!("{kind}: {other:?}"),
        }
    }
}

/// `GOOD` with link `l2` stripped of its `<inertial>`.
fn without_l2_inertial() -> String {
    let start = GOOD.find(r#"<link name="l2">"#).unwrap();
    let end = start + GOOD[start..].find("</link>").unwrap() + "</link>".len();
    format!("{}<link name=\"l2\"/>{}", &GOOD[..start], &GOOD[end..])
}

#[test]
fn a_joint_that_moves_no_mass_is_refused_by_name() {
    match load(&without_l2_inertial()) {
        Err(ModelError::SingularMassMatrix { joint, line, q, .. }) => {
            assert_eq!(joint, "j2");
            assert_eq!(line.0, Some(11));
            assert_eq!(q.len(), 2);
        }
        other => panic!("{other:?}"),
    }
}

/// Pinocchio keeps the tensor of a zero-mass link (Bolt's feet): so does the loader, and the joint it
/// hangs from then moves that rotational inertia.
#[test]
fn a_zero_mass_link_keeps_its_tensor() {
    let text = GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="0"/>"#);
    let m = load(&text).unwrap();
    let b = &m.bodies()[1];
    assert_eq!(b.mass, 0.0);
    // the tensor (0.002, 0.003, 0.004) turned by rpy (0.3, 0.2, 0.1): its trace is kept
    assert!((b.inertia.trace() - 0.009).abs() < 1e-15, "{}", b.inertia);
}

#[test]
fn negative_mass() {
    let text = GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="-0.5"/>"#);
    assert!(matches!(load(&text), Err(ModelError::NegativeMass { link, .. }) if link == "l2"));
}

#[test]
fn inertia_not_positive_definite() {
    let text = GOOD.replace(r#"ixx="0.002" ixy="0""#, r#"ixx="-0.002" ixy="0""#);
    assert!(
        matches!(load(&text), Err(ModelError::InvalidInertia { link, reason: "is not positive semi-definite", .. }) if link == "l2")
    );
}

#[test]
fn inertia_violates_triangle_inequality() {
    let text = GOOD.replace(r#"izz="0.004""#, r#"izz="0.009""#);
    assert!(
        matches!(load(&text), Err(ModelError::InvalidInertia { link, reason: "violates the triangle inequality", .. }) if link == "l2")
    );
}

#[test]
fn several_roots() {
    let text = GOOD.replace(
        r#"<link name="tool"/>"#,
        r#"<link name="tool"/><link name="stray"/>"#,
    );
    match load(&text) {
        Err(ModelError::Roots { roots, .. }) => {
            assert_eq!(roots, vec!["base".to_string(), "stray".to_string()])
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn unknown_parent_and_child_links() {
    let text = GOOD.replace(r#"<parent link="l1"/>"#, r#"<parent link="nope"/>"#);
    assert!(
        matches!(load(&text), Err(ModelError::UnknownLink { joint, role: "parent", link, .. }) if joint == "j2" && link == "nope")
    );
    let text = GOOD.replace(r#"<child link="tool"/>"#, r#"<child link="nada"/>"#);
    assert!(
        matches!(load(&text), Err(ModelError::UnknownLink { joint, role: "child", .. }) if joint == "jt")
    );
}

#[test]
fn nan_numbers() {
    let text = GOOD.replace(
        r#"<origin xyz="0 0 0.2" rpy="0 0 0"/>"#,
        r#"<origin xyz="0 NaN 0.2" rpy="0 0 0"/>"#,
    );
    match load(&text) {
        Err(ModelError::NonFinite { element, .. }) => assert!(element.contains("j2"), "{element}"),
        other => panic!("{other:?}"),
    }
    let text = GOOD.replace(r#"<mass value="1.0"/>"#, r#"<mass value="nan"/>"#);
    assert!(
        matches!(load(&text), Err(ModelError::NonFinite { element, .. }) if element.contains("l1"))
    );
}

#[test]
fn unparsable_numbers() {
    let text = GOOD.replace(r#"<mass value="1.0"/>"#, r#"<mass value="one"/>"#);
    assert!(
        matches!(load(&text), Err(ModelError::Parse { .. })),
        "{:?}",
        load(&text)
    );
    let text = GOOD.replace(r#"xyz="0 0 0.3""#, r#"xyz="0 zero 0.3""#);
    assert!(matches!(load(&text), Err(ModelError::Parse { .. })));
}

#[test]
fn zero_axis_inverted_limits_duplicates_two_parents() {
    let text = GOOD.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    assert!(matches!(load(&text), Err(ModelError::ZeroAxis { joint, .. }) if joint == "j2"));
    let text = GOOD.replace(r#"lower="-2" upper="2""#, r#"lower="2" upper="-2""#);
    assert!(matches!(load(&text), Err(ModelError::InvalidLimits { joint, .. }) if joint == "j1"));
    let text = GOOD.replace(
        r#"<link name="tool"/>"#,
        r#"<link name="tool"/><link name="l1"/>"#,
    );
    assert!(matches!(
        load(&text),
        Err(ModelError::DuplicateName { kind: "link", .. })
    ));
    let text = GOOD.replace(
        r#"<parent link="l2"/><child link="tool"/>"#,
        r#"<parent link="l2"/><child link="l1"/>"#,
    );
    assert!(matches!(load(&text), Err(ModelError::TwoParents { link, .. }) if link == "l1"));
}

/// Regression (issue 14, class 7): the axis `1e308 1e308 0` overflowed when normalised (its norm is
/// infinite), passed the zero-axis check and gave `M` a zero row. It is the unit axis (1, 1, 0)/√2.
#[test]
fn huge_finite_axis_normalises_without_overflow() {
    let text = GOOD.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="1e308 1e308 0"/>"#);
    let model = load(&text).unwrap();
    let a = model.joints().iter().find(|j| j.name == "j2").unwrap().axis;
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (a.x - s).abs() < 1e-15 && (a.y - s).abs() < 1e-15 && a.z == 0.0,
        "{a:?}"
    );
    let mut data = impact_map::dynamics::Data::new(&model);
    let q = nalgebra::DVector::zeros(model.nv());
    let m = impact_map::dynamics::crba(&model, &mut data, &q).unwrap();
    assert!((0..model.nv()).all(|i| m[(i, i)] > 0.0), "no zero row: {m}");
}

#[test]
fn error_messages_name_the_file_and_line() {
    let msg = load(&without_l2_inertial()).unwrap_err().to_string();
    assert!(
        msg.starts_with("test.urdf:11: ") && msg.contains("'j2'"),
        "{msg}"
    );
    let text = GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="-0.5"/>"#);
    let msg = load(&text).unwrap_err().to_string();
    assert!(
        msg.starts_with("test.urdf:8: ") && msg.contains("'l2'"),
        "{msg}"
    );
}

fn robot_file(body: &str) -> Result<Robot, RobotFileError> {
    Robot::from_toml_str(body, Path::new("r.toml"), |_| {
        Ok((GOOD.to_string(), PathBuf::from("two.urdf")))
    })
}

const GOOD_TOML: &str = r#"
urdf = "two.urdf"
contact_frame = "tool"
end_effector_radius = 0.02
[[joint]]
name = "j1"
stiffness = 1e4
damping = 10
motor_inertia = 0.4
torque_gain = 3
[[joint]]
name = "j2"
stiffness = 1e4
damping = 10
motor_inertia = 0.4
apparent_inertia = 0.1
"#;

#[test]
fn robot_file_derives_b_theta_and_k_t() {
    let r = robot_file(GOOD_TOML).unwrap();
    assert!((r.actuators.joints[0].apparent_inertia - 0.1).abs() < 1e-15);
    assert!((r.actuators.joints[1].torque_gain - 3.0).abs() < 1e-12);
    assert_eq!(r.actuators.joints[0].sensor_cutoff_hz, 300.0);
    assert_eq!(r.actuators.joints[0].torque_loop_hz, 4000.0);
}

#[test]
fn robot_file_errors_name_the_joint() {
    let e = robot_file(&GOOD_TOML.replace("apparent_inertia = 0.1", "apparent_inertia = 0.5"))
        .unwrap_err();
    assert!(
        matches!(&e, RobotFileError::InvalidParameter { joint, parameter: "apparent_inertia", .. } if joint == "j2"),
        "{e}"
    );
    let e = robot_file(&GOOD_TOML.replacen("stiffness = 1e4", "stiffness = -1", 1)).unwrap_err();
    assert!(
        matches!(&e, RobotFileError::InvalidParameter { joint, parameter: "stiffness", .. } if joint == "j1"),
        "{e}"
    );
    let e = robot_file(
        &GOOD_TOML.replace("torque_gain = 3", "torque_gain = 3\napparent_inertia = 0.1"),
    )
    .unwrap_err();
    assert!(
        matches!(&e, RobotFileError::Joint { joint, .. } if joint == "j1"),
        "{e}"
    );
    let e = robot_file(&GOOD_TOML.replace("name = \"j2\"", "name = \"j9\"")).unwrap_err();
    assert!(
        matches!(&e, RobotFileError::Joint { joint, .. } if joint == "j9"),
        "{e}"
    );
    let e = robot_file(&GOOD_TOML.replace("contact_frame = \"tool\"", "contact_frame = \"hand\""))
        .unwrap_err();
    assert!(matches!(&e, RobotFileError::UnknownFrame { .. }), "{e}");
    let e = robot_file(&GOOD_TOML.replace(
        "damping = 10\nmotor_inertia = 0.4\napparent",
        "damping = 10\nmotor_inertia = 0.4\nbogus = 1\napparent",
    ))
    .unwrap_err();
    match &e {
        RobotFileError::Toml { message, .. } => assert!(
            message.contains("bogus") && message.contains("line"),
            "{message}"
        ),
        other => panic!("{other}"),
    }
    let only_one = &GOOD_TOML[..GOOD_TOML.rfind("[[joint]]").unwrap()];
    assert!(
        matches!(robot_file(only_one), Err(RobotFileError::MissingJoint { joint, .. }) if joint == "j2")
    );
}

#[test]
fn embedded_assets_load_and_missing_files_are_errors() {
    assert_eq!(assets::panda().unwrap().model.nv(), 7);
    assert_eq!(assets::planar_rrr().unwrap().model.nv(), 3);
    assert!(matches!(
        Robot::from_file(Path::new("/nonexistent/robot.toml")),
        Err(RobotFileError::Io { .. })
    ));
    let from_disk =
        Robot::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/panda.toml")).unwrap();
    assert_eq!(from_disk.model.nv(), 7);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    /// Garbled URDF text (random byte edits of a valid file) never panics the loader.
    #[test]
    fn garbled_urdf_never_panics(edits in proptest::collection::vec((0usize..2000, any::<u8>(), 0u8..3), 1..12)) {
        let _ = load(&garble(assets::PLANAR_RRR_URDF, &edits));
    }

    /// Garbled robot-file text never panics.
    #[test]
    fn garbled_toml_never_panics(edits in proptest::collection::vec((0usize..600, any::<u8>(), 0u8..3), 1..12)) {
        let _ = robot_file(&garble(GOOD_TOML, &edits));
    }

    /// Arbitrary text never panics either loader.
    #[test]
    fn arbitrary_text_never_panics(s in ".{0,400}") {
        let _ = load(&s);
        let _ = robot_file(&s);
    }
}

/// Regression (issue 14, class 8): a URDF with 20 000 nested elements overflowed the stack (abort,
/// exit 134) instead of "malformed URDF". Nesting beyond 64 is a parse error naming depth and line.
#[test]
fn deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    let deep = format!(
        "{}{}{}",
        "<robot name=\"r\">\n",
        "<a>".repeat(20_000),
        "</a>".repeat(20_000)
    ) + "</robot>\n";
    match load(&deep) {
        Err(ModelError::Parse { message, .. }) => {
            assert!(message.contains("nested 65 deep at line 2"), "{message}")
        }
        other => panic!("{other:?}"),
    }
    // comments, CDATA and self-closing tags do not count
    let ok = GOOD.replace("<robot", "<!-- <a><a><a> --><robot");
    assert!(load(&ok).is_ok());
}

/// Regression (issue 14, class 9): memory grew as n² with the joint count (2.2 GB at 5 003 joints); a
/// model has at most `MAX_JOINTS` (512) moving joints.
#[test]
fn more_than_max_joints_is_an_error() {
    let mut urdf = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
    for i in 1..=600 {
        urdf += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.1\" iyy=\"0.1\" izz=\"0.1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n<joint name=\"j{i}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{i}\"/><axis xyz=\"0 0 1\"/></joint>\n",
            i - 1
        );
    }
    urdf += "</robot>\n";
    match load(&urdf) {
        Err(ModelError::TooManyJoints { got, max, .. }) => {
            assert_eq!((got, max), (600, impact_map::model::MAX_JOINTS))
        }
        other => panic!("{:?}", other.map(|m| m.nv())),
    }
}

fn parse_message(text: &str) -> String {
    match load(text) {
        Err(ModelError::Parse { message, .. }) => message,
        other => panic!("expected a parse error, got {:?}", other.map(|m| m.nv())),
    }
}

/// Regressions (issue 14, class 12): urdf-rs's messages named neither line nor element ("invalid
/// float literal", "expected 3 found 0", "No elements found"), and a misspelt element surfaced as
/// "the joints form a loop". Each now names the line, the element and its link or joint.
#[test]
fn urdf_errors_locate_the_problem() {
    let m = parse_message(&GOOD.replace(r#"<mass value="1.0"/>"#, r#"<mass value="1.x0"/>"#));
    assert!(
        m.contains("line 4") && m.contains("link 'l1'") && m.contains("'1.x0' is not a number"),
        "{m}"
    );
    let m = parse_message(&GOOD.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz=""/>"#));
    assert!(
        m.contains("joint 'j2'") && m.contains("expected 3 numbers, found 0"),
        "{m}"
    );
    let m = parse_message(&GOOD[..GOOD.len() / 2]);
    assert!(
        m.contains("ends inside <") && m.contains("opened at line"),
        "{m}"
    );
    // a misspelt element is ignored, and a failed load names it among its problems, one per line
    let text = GOOD
        .replace("<link name=\"l2\">", "<lnk name=\"l2\">")
        .replacen(
            "</link>\n  <link name=\"tool\"/>",
            "</lnk>\n  <link name=\"tool\"/>",
            1,
        );
    match load(&text) {
        Err(ModelError::Several { errors, more, .. }) => {
            assert_eq!((errors.len(), more), (3, 0));
            let all = errors.iter().map(|e| e.to_string()).collect::<Vec<_>>();
            assert!(all.iter().all(|m| !m.contains('\n')), "{all:?}");
            assert!(
                all[0].contains("joint 'j2' names child link 'l2'"),
                "{all:?}"
            );
            assert!(
                all[1].contains("joint 'jt' names parent link 'l2'"),
                "{all:?}"
            );
            assert!(all[2].contains("<lnk> at line 7"), "{all:?}");
        }
        other => panic!("{other:?}"),
    }
}

/// Regression (found by tests/fuzz.rs): a link mass of 1e308 loaded and gave M(q) = inf; every URDF
/// number but the axis direction is bounded by `model::MAX_ABS_VALUE` (1e9, SI units).
#[test]
fn a_number_beyond_the_model_bound_is_refused() {
    let text = GOOD.replace(r#"<mass value="1.0"/>"#, r#"<mass value="1e308"/>"#);
    match load(&text) {
        Err(ModelError::OutOfRange { element, value, .. }) => {
            assert!(element.contains("l1") && value == 1e308, "{element}")
        }
        other => panic!("{:?}", other.map(|m| m.nv())),
    }
}
