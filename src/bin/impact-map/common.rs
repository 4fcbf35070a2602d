//! Helpers shared by the subcommands: loading the robot, parsing vectors, JSON conversion.

use impact_map::{Robot, assets};
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

/// Load `--robot FILE`, or the embedded Panda; the URDF loader's warnings go to stderr, one line each.
pub fn load_robot(path: &Option<PathBuf>) -> Result<Robot, String> {
    let robot = match path {
        Some(p) => Robot::from_file(p).map_err(|e| e.to_string())?,
        None => assets::panda().map_err(|e| e.to_string())?,
    };
    for w in robot.model.load_warnings() {
        eprintln!("warning: {}: {w}", robot.model.source());
    }
    Ok(robot)
}

/// Parse a comma-separated joint vector of the robot's length.
pub fn joint_vector(robot: &Robot, flag: &str, text: &str) -> Result<DVector<f64>, String> {
    let v = impact_map::util::parse_list(text).map_err(|e| format!("{flag}: {e}"))?;
    let n = robot.model.nv();
    if v.len() != n {
        return Err(format!(
            "{flag}: {} values given, robot '{}' has {n} joints",
            v.len(),
            robot.name
        ));
    }
    Ok(DVector::from_vec(v))
}

/// Rows of a matrix as nested vectors.
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// A vector as a `Vec`.
pub fn vec_of(v: &DVector<f64>) -> Vec<f64> {
    v.iter().copied().collect()
}
