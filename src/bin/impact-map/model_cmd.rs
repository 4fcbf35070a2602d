//! `impact-map model`: model quantities at one configuration.

use crate::common::{joint_vector, load_robot, rows, vec_of};
use impact_map::dynamics::{self, Data};
use nalgebra::DMatrix;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `impact-map model`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Robot file (TOML); default: the embedded Panda (assets/panda.toml).
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Joint positions \[rad\], comma-separated, one per joint.
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// Joint velocities [rad/s]; adds the bias forces h(q, qdot) and the contact-point velocity.
    #[arg(long, allow_hyphen_values = true)]
    qdot: Option<String>,
}

pub fn run(a: &Args) -> Result<ExitCode, String> {
    let robot = load_robot(&a.robot)?;
    let q = joint_vector(&robot, "--q", &a.q)?;
    let qdot = a
        .qdot
        .as_ref()
        .map(|t| joint_vector(&robot, "--qdot", t))
        .transpose()?;
    let model = &robot.model;
    let mut data = Data::new(model);
    let m = dynamics::crba(model, &mut data, &q)
        .map_err(|e| e.to_string())?
        .clone();
    let g = dynamics::gravity_torques(model, &mut data, &q)
        .map_err(|e| e.to_string())?
        .clone();
    dynamics::forward_kinematics(model, &mut data, &q).map_err(|e| e.to_string())?;
    let frame = robot.contact.frame;
    let pose = dynamics::frame_pose(model, &data, frame);
    let jac: DMatrix<f64> = dynamics::frame_jacobian(model, &mut data, frame).clone();
    let jlin = jac.rows(0, 3).into_owned();
    finite("mass_matrix", m.iter())?;
    finite("gravity_torque", g.iter())?;
    finite("contact jacobian_linear", jlin.iter())?;
    let mut out = json!({
        "robot": robot.name,
        "joints": model.joint_names(),
        "q": vec_of(&q),
        "mass_matrix": rows(&m),
        "gravity_torque": vec_of(&g),
        "motor_inertia_rho": vec_of(&robot.actuators.b_rho()),
        "motor_inertia_theta": vec_of(&robot.actuators.b_theta()),
        "contact": {
            "frame": robot.contact.frame_name,
            "position": pose.translation.vector.iter().copied().collect::<Vec<_>>(),
            "jacobian_linear": rows(&jlin),
        },
    });
    if let Some(qd) = &qdot {
        let h = dynamics::bias_forces(model, &mut data, &q, qd)
            .map_err(|e| e.to_string())?
            .clone();
        let v = &jlin * qd;
        finite("bias_torque", h.iter())?;
        finite("contact velocity", v.iter())?;
        out["qdot"] = json!(vec_of(qd));
        out["bias_torque"] = json!(vec_of(&h));
        out["contact"]["velocity"] = json!(v.iter().copied().collect::<Vec<_>>());
    }
    out!(
        "{}",
        serde_json::to_string_pretty(&out).expect("JSON of finite numbers")
    );
    Ok(ExitCode::SUCCESS)
}

/// A computed quantity that overflowed is an error naming it, never a JSON `null` (regression, issue 14
/// class 6: `--qdot 1e308,...` printed nulls with exit 0).
fn finite<'a>(what: &str, mut values: impl Iterator<Item = &'a f64>) -> Result<(), String> {
    if values.all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!(
            "{what} is not finite: the inputs or the model's values are too large for f64"
        ))
    }
}
