//! Property-based fuzzing of every input format (issue 14): URDF, robot TOML, scenario TOML, predictor
//! cases (the JSON cases' numbers), recording CSV and CLI number lists. Each property asserts what a
//! user is promised: no panic, an error that is one line, and no non-finite number in a result.
//!
//! Cases per format: `IMPACT_MAP_FUZZ_CASES` (default 2000, what CI runs). Inputs are valid files with
//! random byte edits (replace, delete, insert), random numbers spliced into number fields, or random
//! text.

mod common;

use common::garble;
use impact_map::analysis::{self, AnalysisSettings, JointRecording};
use impact_map::assets;
use impact_map::predictor::{self, Contact, FrictionLaw, PredictorData, PredictorSettings};
use impact_map::sim::Scenario;
use nalgebra::{DVector, Unit, Vector3};
use proptest::prelude::*;
use std::path::Path;

fn cases() -> u32 {
    std::env::var("IMPACT_MAP_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Replace the `k`-th number-looking token of `text` with `value`'s text.
fn splice_number(text: &str, k: usize, value: &str) -> String {
    let mut out = String::with_capacity(text.len() + value.len());
    let bytes = text.as_bytes();
    let (mut i, mut n) = (0, 0);
    let count = text
        .as_bytes()
        .windows(2)
        .filter(|w| !w[0].is_ascii_digit() && w[1].is_ascii_digit())
        .count()
        .max(1);
    let target = k % count;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_digit());
        if starts && n == target {
            let mut j = i;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit() || matches!(bytes[j], b'.' | b'e' | b'-'))
            {
                j += 1;
            }
            out.push_str(value);
            out.push_str(&text[j..]);
            return out;
        }
        if starts {
            n += 1;
        }
        out.push(bytes[i] as char);
        i += 1;
    }
    out
}

/// Numbers a careless or hostile user types.
fn hostile_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e-320".to_string()),
        Just("0".to_string()),
        Just("-0".to_string()),
        Just("".to_string()),
        Just("1e999".to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        (-1e3f64..1e3).prop_map(|x| x.to_string()),
    ]
}

/// One line per problem: a single problem is one line; several (`ModelError::Several`) are a
/// `FILE: N problems` line, then one non-empty line each.
fn one_line(e: &impl std::fmt::Display) -> Result<(), TestCaseError> {
    let s = e.to_string();
    prop_assert!(!s.trim().is_empty(), "empty error message");
    let lines: Vec<&str> = s.lines().collect();
    if lines.len() > 1 {
        prop_assert!(lines[0].ends_with(" problems"), "multi-line error: {s}");
        prop_assert!(
            lines.iter().all(|l| !l.trim().is_empty()),
            "empty line: {s}"
        );
        prop_assert!(!s.ends_with('\n'), "trailing newline: {s}");
    }
    Ok(())
}

fn urdf(text: &str) -> Result<impact_map::Model, impact_map::model::ModelError> {
    impact_map::model::from_urdf_str(text, Path::new("fuzz.urdf"))
}

fn robot(text: &str) -> Result<impact_map::Robot, impact_map::robot::RobotFileError> {
    impact_map::Robot::from_toml_str(text, Path::new("fuzz.toml"), |_| {
        Ok((assets::PANDA_URDF.to_string(), "panda.urdf".into()))
    })
}

fn scenario(text: &str) -> Result<Scenario, impact_map::sim::ScenarioError> {
    Scenario::from_toml_str(text, Path::new("fuzz_scenario.toml"), |name| {
        assets::embedded_robot(
            Path::new(name)
                .file_name()
                .and_then(|s| s.to_str())
                .unwrap_or(name),
        )
    })
}

/// A loaded model's dynamics at q = 0 are finite (a validated model must not give NaN).
fn model_is_finite(m: &impact_map::Model) -> Result<(), TestCaseError> {
    let mut d = impact_map::dynamics::Data::new(m);
    let q = DVector::zeros(m.nv());
    if let Ok(mm) = impact_map::dynamics::crba(m, &mut d, &q) {
        prop_assert!(mm.iter().all(|x| x.is_finite()), "M(0) not finite");
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// URDF: garbled Panda files and spliced hostile numbers load or fail with one line.
    #[test]
    fn urdf_inputs(
        edits in proptest::collection::vec((0usize..40_000, any::<u8>(), 0u8..3), 0..8),
        k in 0usize..2000,
        number in hostile_number(),
    ) {
        let text = splice_number(&garble(assets::PANDA_URDF, &edits), k, &number);
        match urdf(&text) {
            Ok(m) => model_is_finite(&m)?,
            Err(e) => one_line(&e)?,
        }
    }

    /// Robot TOML: garbled files and hostile numbers.
    #[test]
    fn robot_toml_inputs(
        edits in proptest::collection::vec((0usize..4000, any::<u8>(), 0u8..3), 0..8),
        k in 0usize..400,
        number in hostile_number(),
    ) {
        let base = assets::PANDA_TOML;
        let text = splice_number(&garble(base, &edits), k, &number);
        match robot(&text) {
            Ok(r) => {
                prop_assert!(r.actuators.b_theta().iter().all(|x| x.is_finite() && *x >= 0.0));
                model_is_finite(&r.model)?;
            }
            Err(e) => one_line(&e)?,
        }
    }

    /// Scenario TOML: garbled files and hostile numbers; a loaded scenario builds a simulator or fails
    /// with one line.
    #[test]
    fn scenario_toml_inputs(
        edits in proptest::collection::vec((0usize..3000, any::<u8>(), 0u8..3), 0..6),
        k in 0usize..300,
        number in hostile_number(),
    ) {
        let base = assets::embedded("scenarios/planar_rrr_30deg.toml").expect("embedded");
        let text = splice_number(&garble(base, &edits), k, &number);
        match scenario(&text) {
            Ok(sc) => {
                if let Err(e) = sc.simulator() {
                    one_line(&e)?;
                }
            }
            Err(e) => one_line(&e)?,
        }
    }

    /// Predictor cases (the numbers of a cases JSON): any state, friction, restitution and normal
    /// gives a finite prediction or a one-line error.
    #[test]
    fn predictor_cases(
        q in proptest::collection::vec(prop_oneof![-1e3f64..1e3, any::<f64>()], 7),
        qd in proptest::collection::vec(prop_oneof![-1e2f64..1e2, any::<f64>()], 7),
        mu in prop_oneof![0.0f64..1.5, any::<f64>()],
        e in prop_oneof![0.0f64..1.0, any::<f64>()],
        n in proptest::collection::vec(prop_oneof![-1.0f64..1.0, any::<f64>()], 3),
        coulomb in any::<bool>(),
    ) {
        let robot = assets::panda().expect("embedded");
        let mut data = PredictorData::new(&robot).expect("valid");
        let normal = Vector3::new(n[0], n[1], n[2]);
        if !(normal.iter().all(|x| x.is_finite()) && normal.norm() > 1e-12 && normal.norm().is_finite()) {
            return Ok(());
        }
        let contact = Contact::end_effector(&robot, Unit::new_normalize(normal));
        let s = PredictorSettings {
            mu,
            restitution: e,
            friction_law: if coulomb { FrictionLaw::Coulomb } else { FrictionLaw::PaperSliding },
            ..Default::default()
        };
        match predictor::predict(&robot.model, &mut data, &DVector::from_vec(q), &DVector::from_vec(qd), &contact, &s) {
            Ok(p) => {
                prop_assert!(p.qdot_plus.iter().all(|x| x.is_finite()));
                prop_assert!(p.impulse_normal.is_finite() && p.impulse_normal >= 0.0);
                prop_assert!(p.impulse_tangential.iter().all(|x| x.is_finite()));
            }
            Err(err) => one_line(&err)?,
        }
    }

    /// Recording CSV: garbled and spliced recordings of a simulated impact parse and analyse, or
    /// fail with one line; an analysis has only finite numbers.
    #[test]
    fn recording_csv_inputs(
        edits in proptest::collection::vec((0usize..200_000, any::<u8>(), 0u8..3), 0..6),
        k in 0usize..20_000,
        number in hostile_number(),
    ) {
        let text = splice_number(&garble(planar_recording(), &edits), k, &number);
        match JointRecording::from_csv_str(&text, Path::new("fuzz.csv")) {
            Ok(rec) => {
                let r = assets::planar_rrr().expect("embedded");
                match analysis::analyze(&rec, &r, &Vector3::z_axis(), &[0.3, 0.0], &AnalysisSettings::default()) {
                    Ok(a) => {
                        prop_assert!(a.qdot_minus.iter().chain(&a.fitted_qdot_plus).all(|x| x.is_finite()));
                        for p in &a.predictions {
                            prop_assert!(p.abs_error_deg_s.iter().all(|x| x.is_finite()));
                        }
                    }
                    Err(e) => one_line(&e)?,
                }
            }
            Err(e) => one_line(&e)?,
        }
    }

    /// Recording CSV of any shape (issue 34): a byte-order mark, thousands of columns (duplicated or
    /// not) and rows of any width parse or fail with one short line.
    #[test]
    fn recording_csv_shapes(
        bom in any::<bool>(),
        width in 0usize..5_000,
        dup in any::<bool>(),
        rows in 0usize..50,
        row_width in 0usize..5_002,
    ) {
        let mut text = String::from(if bom { "\u{feff}t,q1" } else { "t,q1" });
        for j in 0..width {
            text += &format!(",c{}", if dup { j % 7 } else { j });
        }
        text.push('\n');
        for i in 0..rows {
            text += &format!("{}", i as f64 * 1e-3);
            for _ in 0..row_width.min(width + 1) {
                text += ",0";
            }
            text.push('\n');
        }
        if let Err(e) = JointRecording::from_csv_str(&text, Path::new("shape.csv")) {
            prop_assert!(!e.to_string().contains("missing column 't'"), "{e}");
            one_line(&e)?;
            prop_assert!(e.to_string().len() < 1_000, "long message: {} bytes", e.to_string().len());
        }
    }

    /// CLI number lists (`--q`, `--mu`, `--angles` ...): finite numbers or a one-line error.
    #[test]
    fn cli_number_lists(s in prop_oneof![".{0,60}", proptest::collection::vec(hostile_number(), 0..8).prop_map(|v| v.join(","))]) {
        match impact_map::util::parse_list(&s) {
            Ok(v) => prop_assert!(v.iter().all(|x| x.is_finite())),
            Err(e) => one_line(&e)?,
        }
    }
}

/// The planar scenario's recording as CSV (simulated once, shared by the cases).
fn planar_recording() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        let sc = assets::embedded_scenario("planar_rrr_30deg").expect("embedded");
        let mut sim = sc.simulator().expect("valid");
        sim.run(sc.duration).expect("runs");
        JointRecording::from_simulation(sim.recording()).to_csv()
    })
}
