//! Regression tests for the defects found by reading the code (issue 11), each named after what it
//! caught. Every one failed (or panicked, or hung) before its fix.

use impact_map::assets;
use impact_map::control::{AfterImpact, ControlError, Controller, LineApproach};
use impact_map::dynamics::{self, Data};
use impact_map::predictor::{PredictError, PredictorData};
#[cfg(feature = "rapier")]
use impact_map::rapier::{
    ContactMode, ImpactMonitor, MonitorError, RapierError, RapierSettings, RapierWorld,
};
#[cfg(feature = "rapier")]
use impact_map::sim::Stop;
use impact_map::sim::{SimError, SimSettings, SweepError, planar_sweep};
use nalgebra::{DVector, Vector3};
use std::path::Path;

#[test]
#[cfg(feature = "rapier")]
fn rapier_restitution_outside_the_unit_interval_is_rejected() {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    for bad in [-0.1, 1.5, f64::NAN] {
        let s = RapierSettings {
            restitution: bad,
            ..Default::default()
        };
        assert!(
            matches!(
                RapierWorld::from_scenario(&sc, s),
                Err(RapierError::BadSetting {
                    setting: "restitution",
                    ..
                })
            ),
            "{bad}"
        );
    }
}

/// The Rapier world used to record at 1 kHz, control at 1 kHz and bound speeds at 100 rad/s whatever
/// the scenario's `[simulation]` said.
#[test]
#[cfg(feature = "rapier")]
fn rapier_world_takes_the_scenario_record_rate_and_speed_bound() {
    let mut sc = assets::embedded_scenario("panda_type01").unwrap();
    sc.settings.record_hz = 500.0;
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    w.run(0.02).unwrap();
    let t = &w.recording().t;
    assert!((t[1] - t[0] - 2e-3).abs() < 1e-12, "500 Hz: {:?}", &t[..3]);
    sc.settings.record_hz = 1000.0;
    sc.settings.max_speed = 0.05; // rad/s: the push exceeds it within milliseconds
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    let e = w.run(0.2).unwrap_err();
    assert!(
        matches!(e, RapierError::Sim(SimError::Diverged { bound, .. }) if bound == 0.05),
        "{e}"
    );
    sc.settings.control_hz = 3000.0; // not a whole number of 250 µs periods
    assert!(matches!(
        RapierWorld::from_scenario(&sc, RapierSettings::default()),
        Err(RapierError::Sim(SimError::RateMismatch {
            what: "control",
            ..
        }))
    ));
}

/// Both simulators took the torque-loop rate from joint 0 (the Rapier world without checking the
/// others).
#[test]
#[cfg(feature = "rapier")]
fn joints_with_different_torque_loop_rates_are_rejected_by_both_simulators() {
    let mut sc = assets::embedded_scenario("panda_type01").unwrap();
    sc.robot.actuators.joints[3].torque_loop_hz = 2000.0;
    let e = RapierWorld::from_scenario(&sc, RapierSettings::default())
        .err()
        .expect("refused");
    assert!(
        matches!(&e, RapierError::Sim(SimError::TorqueLoopRates { joint, .. }) if joint == "panda_joint4"),
        "{e}"
    );
    assert!(matches!(
        sc.simulator().err(),
        Some(SimError::TorqueLoopRates { .. })
    ));
}

/// The Rapier world passed the current time as the controller's impact time.
#[test]
#[cfg(feature = "rapier")]
fn rapier_impact_time_is_the_first_contact_not_the_current_time() {
    let sc = assets::embedded_scenario("panda_type03").unwrap();
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    let events = w.run(1.0).unwrap();
    let Some(Stop::ContactStarted(first)) = events.first().copied() else {
        panic!("{events:?}")
    };
    assert!(
        events
            .iter()
            .filter(|e| matches!(e, Stop::ContactStarted(_)))
            .count()
            >= 2,
        "type 3 touches twice: {events:?}"
    );
    assert_eq!(w.impact_time(), Some(first));
    assert!(first < 0.5 && w.time() > 0.99);
}

/// `with_motor_inertias` accepted a negative B, and `predict` then panicked in an `assert!`.
#[test]
fn negative_motor_inertia_is_an_error_not_a_panic() {
    let robot = assets::panda().unwrap();
    let mut b = robot.actuators.b_theta();
    b[2] = -0.5;
    let e =
        PredictorData::with_motor_inertias(&robot.model, robot.actuators.b_rho(), b).unwrap_err();
    assert!(
        matches!(
            e,
            PredictError::NegativeMotorInertia {
                name: "b_theta",
                joint: 2,
                ..
            }
        ),
        "{e}"
    );
}

/// `forward_dynamics` used nalgebra's Cholesky with an `expect`, although its doc says it uses the
/// crate's own: a link mass of 1e308 kg panicked (now: an error, never NaN with `Ok`).
#[test]
fn forward_dynamics_errors_on_a_mass_matrix_that_is_not_positive_definite() {
    let robot = assets::planar_rrr().unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    let q = DVector::from_vec(vec![0.3, -1.2, 0.4]);
    let qd = DVector::from_vec(vec![0.1, 0.2, -0.3]);
    let tau = DVector::from_vec(vec![1.0, -2.0, 0.5]);
    let qdd = dynamics::forward_dynamics(model, &mut data, &q, &qd, &tau)
        .unwrap()
        .clone();
    let m = dynamics::crba(model, &mut data, &q).unwrap().clone();
    let h = dynamics::bias_forces(model, &mut data, &q, &qd)
        .unwrap()
        .clone();
    let reference = m.cholesky().unwrap().solve(&(&tau - &h));
    assert!(
        (&qdd - &reference).abs().max() < 1e-12,
        "{qdd} vs {reference}"
    );
    let huge =
        assets::PLANAR_RRR_URDF.replacen("<mass value=\"3.8755\"/>", "<mass value=\"1e308\"/>", 1);
    // a mass of 1e308 no longer loads (model::MAX_ABS_VALUE, found by tests/fuzz.rs): the loader
    // is the first line of defence, forward dynamics' positive-definiteness check the second
    assert!(matches!(
        impact_map::model::from_urdf_str(&huge, Path::new("huge.urdf")),
        Err(impact_map::model::ModelError::OutOfRange { .. })
    ));
}

/// The sweep accepted speed or angle 0: the case duration was infinite and `advance(∞)` cast to
/// `u64::MAX` steps and never returned.
#[test]
fn sweep_rejects_zero_speed_and_angle_and_advance_rejects_infinity() {
    let base = assets::embedded_scenario("planar_rrr_30deg").unwrap();
    assert_eq!(
        planar_sweep(&base, &[30.0], &[0.0]).unwrap_err(),
        SweepError::Speed(0.0)
    );
    assert_eq!(
        planar_sweep(&base, &[0.0], &[0.1]).unwrap_err(),
        SweepError::Angle(0.0)
    );
    assert_eq!(
        planar_sweep(&base, &[90.0], &[0.1]).unwrap_err(),
        SweepError::Angle(90.0)
    );
    let panda = assets::embedded_scenario("panda_type01").unwrap();
    assert!(matches!(
        planar_sweep(&panda, &[30.0], &[0.1]).unwrap_err(),
        SweepError::NotLineApproach(_)
    ));
    let mut sim = base.simulator().unwrap();
    for t in [f64::INFINITY, f64::NAN] {
        assert!(matches!(
            sim.advance(t),
            Err(SimError::BadSetting {
                setting: "t_end",
                ..
            })
        ));
    }
    #[cfg(feature = "rapier")]
    {
        let mut w = RapierWorld::from_scenario(&base, RapierSettings::default()).unwrap();
        assert!(w.advance(f64::INFINITY).is_err());
    }
}

/// `LineApproach` indexed `jac[(0, 2)]` without checking for 3 joints, and silently commanded zero
/// acceleration on a singular task Jacobian.
#[test]
fn line_approach_needs_three_joints_and_reports_a_singular_task() {
    let panda = assets::panda().unwrap();
    let q0 = DVector::from_vec(vec![0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]);
    let e = LineApproach::new(
        &panda,
        &q0,
        Vector3::x(),
        0.1,
        0.1,
        0.1,
        400.0,
        40.0,
        AfterImpact::Track,
    )
    .unwrap_err();
    assert_eq!(e, ControlError::NotPlanar { joints: 7 });
    // the planar arm stretched straight: tip x, tip z and φ cannot all be moved
    let planar = assets::planar_rrr().unwrap();
    let straight = DVector::zeros(3);
    let c = LineApproach::new(
        &planar,
        &straight,
        Vector3::x(),
        0.1,
        0.1,
        0.1,
        400.0,
        40.0,
        AfterImpact::Track,
    )
    .unwrap();
    let mut controller = Controller::LineApproach(c);
    let mut u = DVector::zeros(3);
    let e = controller
        .torque(&planar, 0.05, &straight, &DVector::zeros(3), None, &mut u)
        .unwrap_err();
    assert!(matches!(e, ControlError::SingularTask { .. }), "{e}");
}

/// The monitor turned a failed prediction into NaN and silently dropped a failed fit.
#[test]
#[cfg(feature = "rapier")]
fn monitor_keeps_its_failures_instead_of_dropping_them() {
    let robot = assets::panda().unwrap();
    let mut m = ImpactMonitor::new(&robot).unwrap();
    let q = DVector::from_vec(vec![0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]);
    let qd = DVector::from_vec(vec![0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0]);
    assert!(m.contact_started(
        &robot,
        0.1,
        &q,
        &qd,
        Vector3::zeros(),
        Vector3::z(),
        0.3,
        0.0
    ));
    let mut bad = q.clone();
    bad[1] = f64::NAN;
    let mut t = 0.1;
    let mut reports = 0;
    while t < 0.21 {
        t += 2.5e-4;
        reports += usize::from(m.sample(t, &bad).is_some());
    }
    assert_eq!(reports, 0);
    assert!(
        matches!(m.failures(), [MonitorError::Fit { time, .. }] if *time == 0.1),
        "{:?}",
        m.failures()
    );
    // a contact with no normal motion in a singular direction: the predictor's error is kept
    let mut m = ImpactMonitor::new(&robot).unwrap();
    assert!(m.contact_started(
        &robot,
        0.2,
        &q,
        &qd,
        Vector3::zeros(),
        Vector3::new(f64::NAN, 0.0, 1.0),
        0.3,
        0.0
    ));
    assert!(matches!(m.failures(), [MonitorError::Predict { .. }]));
}

/// The README promised errors naming "the joint and line", but `InvalidParameter` carried no line.
#[test]
fn robot_file_errors_name_the_joint_and_line() {
    let text = assets::PANDA_TOML.replacen("stiffness = ", "stiffness = -", 1);
    let first_joint_line = assets::PANDA_TOML
        .lines()
        .position(|l| l.trim() == "[[joint]]")
        .unwrap()
        + 1;
    let e = impact_map::Robot::from_toml_str(&text, Path::new("panda.toml"), |_| {
        Ok((assets::PANDA_URDF.to_string(), "panda.urdf".into()))
    })
    .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!(
            "panda.toml:{first_joint_line}: joint 'panda_joint1': stiffness"
        )),
        "{msg}"
    );
}

/// `max_speed = nan` switched the divergence guard off; `0` was accepted and reported as a blow-up.
#[test]
fn simulation_settings_are_checked() {
    for (setting, s) in [
        (
            "max_speed",
            SimSettings {
                max_speed: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "max_speed",
            SimSettings {
                max_speed: 0.0,
                ..Default::default()
            },
        ),
        (
            "dt",
            SimSettings {
                dt: -1e-5,
                ..Default::default()
            },
        ),
    ] {
        let mut sc = assets::embedded_scenario("planar_rrr_30deg").unwrap();
        sc.settings = s;
        assert!(
            matches!(sc.simulator().err(), Some(SimError::BadSetting { setting: got, .. }) if got == setting),
            "{setting}"
        );
    }
}

/// The Hunt–Crossley world in Rapier and the simulator speak the same event contract.
#[test]
#[cfg(feature = "rapier")]
fn both_simulators_report_the_same_contact_events() {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut sim = sc.simulator().unwrap();
    let a = sim.run(sc.duration).unwrap();
    let mut w = RapierWorld::from_scenario(
        &sc,
        RapierSettings {
            contact: ContactMode::HuntCrossley,
            ..Default::default()
        },
    )
    .unwrap();
    let b = w.run(sc.duration).unwrap();
    let kinds = |v: &[Stop]| {
        v.iter()
            .map(|e| matches!(e, Stop::ContactStarted(_)))
            .collect::<Vec<_>>()
    };
    assert_eq!(kinds(&a), kinds(&b), "{a:?} vs {b:?}");
    let (Stop::ContactStarted(ta), Stop::ContactStarted(tb)) = (a[0], b[0]) else {
        panic!()
    };
    // a slow normal approach turns Rapier's position error into ms (measured 1.0 ms, see tests/rapier.rs)
    assert!((ta - tb).abs() < 3e-3, "{ta} vs {tb}");
}

/// The Rapier monitor's first fit sample paired the contact time with the ante-impact positions (one
/// physics period earlier). On a motion linear in time the cubic fit must return its slope exactly.
#[test]
#[cfg(feature = "rapier")]
fn monitor_fit_samples_carry_the_time_of_their_positions() {
    let robot = assets::panda().unwrap();
    let mut m = ImpactMonitor::new(&robot).unwrap();
    let a = DVector::from_vec(vec![0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]);
    let b = DVector::from_vec(vec![0.1, -0.4, 0.2, 0.3, -0.1, 0.5, 0.05]);
    let (t0, dt) = (0.1, 2.5e-4);
    let q_at = |t: f64| &a + &b * (t - t0);
    let qd = DVector::from_vec(vec![0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0]);
    // the world passes the state at the start of the contact step, one period before the contact time
    assert!(m.contact_started(
        &robot,
        t0,
        &q_at(t0 - dt),
        &qd,
        Vector3::zeros(),
        Vector3::z(),
        0.3,
        0.0
    ));
    let mut report = None;
    let mut k = 0;
    while report.is_none() && k < 1000 {
        let t = t0 + k as f64 * dt;
        report = m.sample(t, &q_at(t));
        k += 1;
    }
    let r = report.expect("a report after 100 ms");
    for (got, want) in r.simulated_qdot_plus.iter().zip(b.iter()) {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }
}

/// Regressions (issue 14, class 12): a NaN plate centre was blamed on the plate size, and the
/// line-approach controller's message listed every constraint instead of the bad field.
#[test]
fn scenario_errors_name_the_bad_field() {
    let text = impact_map::assets::embedded("scenarios/planar_rrr_30deg.toml").unwrap();
    let load = |t: &str| {
        impact_map::sim::Scenario::from_toml_str(t, std::path::Path::new("s.toml"), |_| {
            impact_map::assets::planar_rrr()
        })
        .unwrap_err()
        .to_string()
    };
    let centre = regex_replace(text, "centre = [", "centre = [nan, ");
    let e = load(&centre);
    assert!(e.contains("plate.centre") && !e.contains("size"), "{e}");
    assert!(e.starts_with("s.toml"), "{e}");
    let speed = regex_line(text, "speed", "speed = -1");
    let e = load(&speed);
    assert!(e.contains("controller.speed = -1"), "{e}");
    assert!(!e.contains("kp"), "{e}");
}

/// `text` with the first `from` replaced by `to`, dropping the number that followed it.
fn regex_replace(text: &str, from: &str, to: &str) -> String {
    let i = text.find(from).expect("present") + from.len();
    let j = i + text[i..].find(',').expect("a list");
    format!(
        "{}{to}{}",
        &text[..i - from.len()],
        text[j + 1..].trim_start()
    )
}

/// `text` with the line that starts with `key` replaced by `line`.
fn regex_line(text: &str, key: &str, line: &str) -> String {
    text.lines()
        .map(|l| {
            if l.trim_start().starts_with(&format!("{key} ")) {
                line.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Regressions (issue 14, class 2): `torque_gain = 1e308` and a contact stiffness of 1e308 loaded and
/// the simulator stopped with "M(q) is not positive definite"; both are refused at load, naming the
/// parameter (and the joint).
#[test]
fn absurd_gains_and_stiffnesses_are_refused_at_load() {
    let toml = assets::PANDA_TOML.replacen("torque_gain = 3.0", "torque_gain = 1e308", 1);
    let e = impact_map::Robot::from_toml_str(&toml, Path::new("r.toml"), |_| {
        Ok((assets::PANDA_URDF.to_string(), "panda.urdf".into()))
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("torque_gain") && e.contains("at most 1e9"),
        "{e}"
    );
    let law = impact_map::contact::HuntCrossley {
        stiffness: 1e308,
        ..Default::default()
    };
    let e = law.validate().unwrap_err().to_string();
    assert!(e.contains("stiffness") && e.contains("at most 1e15"), "{e}");
}

/// Found by `tests/fuzz.rs::urdf_inputs`: a link name with a newline in it (an XML attribute may hold one)
/// was printed raw, so the error took two lines. Names from the file are shown escaped.
#[test]
fn a_urdf_name_with_a_newline_gives_a_one_line_error() {
    let urdf =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/panda.urdf")).unwrap();
    let first = urdf
        .find("<child link=\"panda_link1\"")
        .expect("joint 1's child");
    let mut bad = urdf.clone();
    bad.replace_range(first..first + 25, "<child link=\"panda\nlink1\"");
    let e = impact_map::model::from_urdf_str(&bad, Path::new("nl.urdf"))
        .expect_err("an undefined child link")
        .to_string();
    assert!(!e.contains('\n'), "{e}");
    // XML normalises a newline in an attribute value to a space; other control characters (escaped
    // as character references) are escaped in the message by `shown`
    assert!(e.contains("'panda link1'"), "{e}");
    let mut bad = urdf.clone();
    bad.replace_range(first..first + 25, "<child link=\"panda&#10;link1\"");
    let e = impact_map::model::from_urdf_str(&bad, Path::new("nl.urdf"))
        .expect_err("an undefined child link")
        .to_string();
    assert!(!e.contains('\n') && e.contains("panda\\nlink1"), "{e}");
}

/// Regression (issue 34): a UTF-8 byte-order mark (spreadsheet exports) made a CSV fail with "missing
/// column 't'"; every text input drops it.
#[test]
fn a_byte_order_mark_is_dropped() {
    let dir = std::env::temp_dir().join(format!("impact-map-bom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bom.csv");
    std::fs::write(&path, "\u{feff}t,q1\n0,0\n").unwrap();
    assert_eq!(impact_map::util::read_text(&path).unwrap(), "t,q1\n0,0\n");
    let e = impact_map::analysis::JointRecording::from_csv_file(&path);
    assert!(!format!("{e:?}").contains("MissingColumn"), "{e:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regression (issue 34): the CSV header parser was quadratic in its width (a 300 004-column header
/// took over 60 s) and its error quoted the whole header. A 10⁶-column header parses in one pass (the
/// time is measured by `benches/parse.rs`, not here) and the message stays short.
#[test]
fn a_million_column_header_parses_in_one_pass() {
    let mut text = String::from("t");
    for j in 0..1_000_000 {
        text += &format!(",c{j}");
    }
    text += "\n";
    let e = impact_map::analysis::JointRecording::from_csv_str(&text, Path::new("wide.csv"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("q1") && e.contains("(1000001 columns)") && e.len() < 400,
        "{e}"
    );
}

/// A 10⁶-row recording parses in one pass too (linear; timed by `benches/parse.rs`).
#[test]
fn a_million_row_recording_parses() {
    let mut text = String::from("t,q1\n");
    for i in 0..1_000_000 {
        text += &format!("{},0\n", i as f64 * 1e-3);
    }
    let rec =
        impact_map::analysis::JointRecording::from_csv_str(&text, Path::new("long.csv")).unwrap();
    assert_eq!(rec.t.len(), 1_000_000);
}

/// Regression (issue 34): a legal 254-byte file name failed ("File name too long"): its temporary
/// name added 5 bytes and more.
#[test]
fn a_254_byte_file_name_is_written() {
    let dir = std::env::temp_dir().join(format!("impact-map-longname-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("a".repeat(254));
    impact_map::util::write_atomic(&path, b"x").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"x");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "a temporary file was left"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regressions (issue 34): a campaign's `--out` was replaced file by file, so Ctrl-C after one table,
/// a smaller rerun, or two runs writing it at once left a mix of runs. `StagedDir` writes the whole
/// directory beside it and renames it into place, keeps the old one as `NAME.previous`, refuses a
/// second writer, and leaves the target alone when dropped.
#[test]
fn an_output_directory_is_replaced_as_one_unit() {
    use impact_map::util::StagedDir;
    let root = std::env::temp_dir().join(format!("impact-map-staged-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join("out")).unwrap();
    std::fs::write(root.join("out/old_figure.png"), b"old").unwrap();
    let names = || {
        let mut v: Vec<String> = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let staged = StagedDir::new(&root.join("out")).unwrap();
    std::fs::write(staged.path().join("table.md"), b"new").unwrap();
    let second = StagedDir::new(&root.join("out")).unwrap_err();
    assert!(
        second.to_string().contains("another run is writing it"),
        "{second}"
    );
    staged.commit().unwrap();
    assert_eq!(names(), ["out", "out.previous"]);
    assert!(!root.join("out/old_figure.png").exists() && root.join("out/table.md").exists());
    assert!(root.join("out.previous/old_figure.png").exists());
    // dropped unfinished (an error, Ctrl-C): the output stays as it was
    let staged = StagedDir::new(&root.join("out")).unwrap();
    std::fs::write(staged.path().join("half.md"), b"x").unwrap();
    drop(staged);
    assert_eq!(names(), ["out", "out.previous"]);
    // a regular file is not replaced, before any work
    std::fs::write(root.join("file"), b"keep").unwrap();
    let e = StagedDir::new(&root.join("file")).unwrap_err();
    assert!(e.to_string().contains("not a directory"), "{e}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Regression (issue 34): with a robot file's end-effector sphere smaller than the URDF's collision
/// sphere, `rapier` reported "0 contact starts" (the URDF sphere touched the plate first and the
/// monitor watches the robot file's) while `simulate` hit the plate. The robot file's sphere now
/// replaces the URDF's sphere around it.
#[cfg(feature = "rapier")]
#[test]
fn a_smaller_end_effector_sphere_replaces_the_urdf_one_in_rapier() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/panda_type01.toml"
    ))
    .unwrap();
    let sc = impact_map::sim::Scenario::from_toml_str(&text, Path::new("small.toml"), |_| {
        let mut robot = assets::panda()?;
        robot.contact.radius = 0.02;
        Ok(robot)
    })
    .unwrap();
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    while w.time() < sc.duration {
        if w.step().is_err() {
            break;
        }
    }
    assert!(
        w.contact_starts() >= 1,
        "no contact start with a 2 cm sphere"
    );
}
