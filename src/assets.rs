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
