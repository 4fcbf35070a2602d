//! The default assets, embedded in the library so that the tools work from any directory.
//!
//! * [`panda()`]: `assets/panda.toml` + `assets/panda.urdf` (Franka Emika Panda, Gaz et al. 2019 inertias,
//!   spherical aluminium end effector; actuator values consistent with the paper's Table I).
//! * [`planar_rrr()`]: `assets/planar_rrr.toml` + `assets/planar_rrr.urdf` (the paper's Table I robot).
//! * [`embedded_scenario()`]: `assets/scenarios/*.toml` (`planar_rrr_30deg`, `panda_type01` … `panda_type10`).

use crate::robot::{Robot, RobotFileError};
use std::path::{Path, PathBuf};

/// `assets/panda.urdf`.
pub const PANDA_URDF: &str = include_str!("../assets/panda.urdf");
/// `assets/panda.toml`.
pub const PANDA_TOML: &str = include_str!("../assets/panda.toml");
/// `assets/planar_rrr.urdf`.
pub const PLANAR_RRR_URDF: &str = include_str!("../assets/planar_rrr.urdf");
/// `assets/planar_rrr.toml`.
pub const PLANAR_RRR_TOML: &str = include_str!("../assets/planar_rrr.toml");

/// The embedded files, by their path in `assets/`.
pub const FILES: &[(&str, &str)] = &[
    ("panda.urdf", PANDA_URDF),
    ("panda.toml", PANDA_TOML),
    ("planar_rrr.urdf", PLANAR_RRR_URDF),
    ("planar_rrr.toml", PLANAR_RRR_TOML),
    (
        "scenarios/planar_rrr_30deg.toml",
        include_str!("../assets/scenarios/planar_rrr_30deg.toml"),
    ),
    (
        "scenarios/panda_type01.toml",
        include_str!("../assets/scenarios/panda_type01.toml"),
    ),
    (
        "scenarios/panda_type02.toml",
        include_str!("../assets/scenarios/panda_type02.toml"),
    ),
    (
        "scenarios/panda_type03.toml",
        include_str!("../assets/scenarios/panda_type03.toml"),
    ),
    (
        "scenarios/panda_type04.toml",
        include_str!("../assets/scenarios/panda_type04.toml"),
    ),
    (
        "scenarios/panda_type05.toml",
        include_str!("../assets/scenarios/panda_type05.toml"),
    ),
    (
        "scenarios/panda_type06.toml",
        include_str!("../assets/scenarios/panda_type06.toml"),
    ),
    (
        "scenarios/panda_type07.toml",
        include_str!("../assets/scenarios/panda_type07.toml"),
    ),
    (
        "scenarios/panda_type08.toml",
        include_str!("../assets/scenarios/panda_type08.toml"),
    ),
    (
        "scenarios/panda_type09.toml",
        include_str!("../assets/scenarios/panda_type09.toml"),
    ),
    (
        "scenarios/panda_type10.toml",
        include_str!("../assets/scenarios/panda_type10.toml"),
    ),
];

/// Load an embedded scenario by name (e.g. `"planar_rrr_30deg"`), its robot from the embedded assets.
pub fn embedded_scenario(name: &str) -> Result<crate::sim::Scenario, crate::sim::ScenarioError> {
    let path = format!("scenarios/{name}.toml");
    let label = PathBuf::from(format!("<embedded assets/{path}>"));
    let text = embedded(&path).ok_or_else(|| crate::sim::ScenarioError::Io {
        file: label.clone(),
        source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such embedded scenario"),
    })?;
    crate::sim::Scenario::from_toml_str(text, &label, |robot| {
        embedded_robot(
            Path::new(robot)
                .file_name()
                .and_then(|s| s.to_str())
                .unwrap_or(robot),
        )
    })
}

/// Names of the embedded scenarios.
pub fn scenario_names() -> Vec<&'static str> {
    FILES
        .iter()
        .filter_map(|(n, _)| n.strip_prefix("scenarios/")?.strip_suffix(".toml"))
        .collect()
}

/// Look up an embedded file by its name in `assets/` (e.g. `"panda.urdf"`).
pub fn embedded(name: &str) -> Option<&'static str> {
    FILES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Load an embedded robot file (`"panda.toml"` or `"planar_rrr.toml"`), resolving its URDF among the
/// embedded files.
pub fn embedded_robot(name: &str) -> Result<Robot, RobotFileError> {
    let label = PathBuf::from(format!("<embedded assets/{name}>"));
    let text = embedded(name).ok_or_else(|| RobotFileError::Io {
        file: label.clone(),
        source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such embedded asset"),
    })?;
    Robot::from_toml_str(text, &label, |urdf| {
        let urdf_label = PathBuf::from(format!("<embedded assets/{urdf}>"));
        match embedded(
            Path::new(urdf)
                .file_name()
                .and_then(|s| s.to_str())
                .unwrap_or(urdf),
        ) {
            Some(t) => Ok((t.to_string(), urdf_label)),
            None => Err(RobotFileError::Io {
                file: urdf_label,
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such embedded asset"),
            }),
        }
    })
}

/// The embedded Panda.
pub fn panda() -> Result<Robot, RobotFileError> {
    embedded_robot("panda.toml")
}

/// The embedded planar RRR robot of the paper's Table I.
pub fn planar_rrr() -> Result<Robot, RobotFileError> {
    embedded_robot("planar_rrr.toml")
}

/// `assets/paper/tables_iii_iv.json`: the paper's Tables III and IV, transcribed from its text (the text
/// extraction garbles Table III, so its rows were matched by type and checked against Table IV, whose
/// μ = 0.3 columns repeat Table III's `B_θ` errors). All values \[°/s\], means over the 5 repetitions of
/// each of the 10 experiment types, joints 1–7.
pub const PAPER_TABLES_JSON: &str = include_str!("../assets/paper/tables_iii_iv.json");

/// One experiment type's row of Table III.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct PaperTableIiiRow {
    /// Measured mean ante-impact velocity `q̇⁻` (the bracketed values) \[°/s\].
    pub qdot_minus: Vec<f64>,
    /// Mean virtual rigid-body post-impact velocity from the cubic fit `q̂̇⁺` \[°/s\].
    pub gross_qdot_plus: Vec<f64>,
    /// Mean absolute error of eq (17) with `M + B_θ`, μ = 0.3 \[°/s\].
    pub abs_error_b_theta_mu03: Vec<f64>,
    /// Mean absolute error of eq (17) with `M + B_ρ`, μ = 0.3 \[°/s\].
    pub abs_error_b_rho_mu03: Vec<f64>,
}

/// One experiment type's row of Table IV (predictor with `M + B_θ`).
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct PaperTableIvRow {
    /// Mean absolute error with μ = 0.3 \[°/s\] (equal to Table III's `B_θ` column).
    pub abs_error_b_theta_mu03: Vec<f64>,
    /// Mean absolute error with μ = 0 \[°/s\].
    pub abs_error_b_theta_mu0: Vec<f64>,
}

/// The paper's Tables III and IV (Sec. IV), the published measurements on the real Panda.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct PaperTables {
    /// Where the numbers come from.
    pub source: String,
    /// Units of every value (`deg/s`).
    pub units: String,
    /// Joint names, in the order of every row.
    pub joints: Vec<String>,
    /// Table III rows by experiment type (`"1"` … `"10"`).
    pub table_iii: std::collections::BTreeMap<String, PaperTableIiiRow>,
    /// Table IV rows by experiment type.
    pub table_iv: std::collections::BTreeMap<String, PaperTableIvRow>,
    /// Transcription notes.
    pub notes: Vec<String>,
}

impl PaperTables {
    /// Table III's row of experiment type `ty` (1–10).
    pub fn iii(&self, ty: u32) -> Option<&PaperTableIiiRow> {
        self.table_iii.get(&ty.to_string())
    }
    /// Table IV's row of experiment type `ty` (1–10).
    pub fn iv(&self, ty: u32) -> Option<&PaperTableIvRow> {
        self.table_iv.get(&ty.to_string())
    }
}

/// One experiment type of the paper's Table II: the motion direction and the tool's tilt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperTableIiRow {
    /// Experiment type, 1–10.
    pub number: u32,
    /// Direction of the motion at the impact, world frame (unit: +x, −x or −y).
    pub motion: [f64; 3],
    /// World axis of the tool's tilt (unit: y or x).
    pub tilt_axis: [f64; 3],
    /// Tilt of the tool from "z-axis aligned with gravity" about [`PaperTableIiRow::tilt_axis`] \[deg\].
    pub tilt_deg: f64,
    /// Table II's words.
    pub description: &'static str,
}

impl PaperTableIiRow {
    /// The tool axis (the contact frame's z, world frame) that the tilt gives: `−z` rotated by
    /// `tilt_deg` about `tilt_axis`.
    pub fn tool_axis(&self) -> nalgebra::Vector3<f64> {
        let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::from(self.tilt_axis));
        nalgebra::Rotation3::from_axis_angle(&axis, self.tilt_deg.to_radians())
            * -nalgebra::Vector3::z()
    }
}

/// The paper's Table II: the ten Panda experiment types (motion direction and tool tilt).
pub fn paper_table_ii() -> [PaperTableIiRow; 10] {
    let (x, y, mx, my) = (
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
    );
    let t = |number, motion, tilt_axis, tilt_deg, description| PaperTableIiRow {
        number,
        motion,
        tilt_axis,
        tilt_deg,
        description,
    };
    [
        t(1, x, y, -30.0, "forward (+x), -30 deg about y"),
        t(2, x, y, -20.0, "forward (+x), -20 deg about y"),
        t(3, x, y, -10.0, "forward (+x), -10 deg about y"),
        t(4, x, y, 0.0, "forward (+x), tool z aligned with gravity"),
        t(5, mx, y, 30.0, "backward (-x), 30 deg about y"),
        t(6, mx, y, 20.0, "backward (-x), 20 deg about y"),
        t(7, mx, y, 10.0, "backward (-x), 10 deg about y"),
        t(8, mx, y, 0.0, "backward (-x), tool z aligned with gravity"),
        t(9, my, x, -30.0, "lateral (-y), -30 deg about x"),
        t(10, my, x, 0.0, "lateral (-y), tool z aligned with gravity"),
    ]
}

/// The paper's Tables III and IV, parsed from [`PAPER_TABLES_JSON`].
pub fn paper_tables() -> PaperTables {
    // an internal invariant: the embedded file is checked by the unit test below
    serde_json::from_str(PAPER_TABLES_JSON).expect("the embedded paper tables parse")
}

#[cfg(test)]
mod paper_tables_tests {
    #[test]
    fn embedded_paper_tables_have_ten_types_of_seven_joints() {
        let t = super::paper_tables();
        for ty in 1..=10 {
            let r = t.iii(ty).unwrap();
            let iv = t.iv(ty).unwrap();
            for v in [
                &r.qdot_minus,
                &r.gross_qdot_plus,
                &r.abs_error_b_theta_mu03,
                &r.abs_error_b_rho_mu03,
                &iv.abs_error_b_theta_mu0,
            ] {
                assert_eq!(v.len(), 7);
            }
            // Table IV's mu = 0.3 column repeats Table III's B_theta column
            assert_eq!(iv.abs_error_b_theta_mu03, r.abs_error_b_theta_mu03);
        }
        // type 1, joint 2 (Table III): q̇⁻ = 22.87, q̂̇⁺ = 14.74
        assert_eq!(t.iii(1).unwrap().qdot_minus[1], 22.87);
        assert_eq!(t.iii(1).unwrap().gross_qdot_plus[1], 14.74);
    }
}
