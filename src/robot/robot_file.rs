//! The robot file (TOML): what users point the tools at. It references the URDF (path relative to the
//! robot file), names the contact frame and the end-effector sphere radius, and gives per-joint
//! actuator parameters of eqs (1)–(5). Example (`assets/panda.toml` is the full one):
//!
//! ```toml
//! urdf = "panda.urdf"              # relative to this file
//! contact_frame = "contact_point"  # frame at the sphere's tip, +z out of the sphere
//! end_effector_radius = 0.03       # m; the sphere centre is this far behind the frame along -z
//! inertia_check = "refuse"         # optional: "warn" loads an impossible link inertia with a warning
//!
//! [actuator_defaults]              # optional; per-joint keys override
//! sensor_cutoff_hz = 300.0         # torque low-pass cut-off \[Hz\] (default 300)
//! torque_loop_hz = 4000.0          # low-level torque loop rate \[Hz\] (default 4000)
//!
//! [[joint]]
//! name = "panda_joint1"
//! stiffness = 15e3                 # K [N m/rad]
//! damping = 15.0                   # D [N m s/rad]
//! motor_inertia = 0.6              # B_rho [kg m^2], reflected through the gear
//! torque_gain = 3.0                # K_T [-]; or apparent_inertia = B_theta [kg m^2], not both
//! ```

use super::RobotFileError;
use crate::actuation::{
    ActuatorParams, DEFAULT_SENSOR_CUTOFF_HZ, DEFAULT_TORQUE_LOOP_HZ, JointActuator,
};
use crate::model::{InertiaCheck, Model, UrdfOptions, from_urdf_str_with};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: Option<String>,
    urdf: String,
    contact_frame: String,
    end_effector_radius: f64,
    #[serde(default)]
    inertia_check: InertiaCheck,
    #[serde(default)]
    actuator_defaults: ActuatorDefaults,
    #[serde(default)]
    joint: Vec<toml::Spanned<JointEntry>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ActuatorDefaults {
    sensor_cutoff_hz: Option<f64>,
    torque_loop_hz: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointEntry {
    name: String,
    stiffness: f64,
    damping: f64,
    motor_inertia: f64,
    torque_gain: Option<f64>,
    apparent_inertia: Option<f64>,
    sensor_cutoff_hz: Option<f64>,
    torque_loop_hz: Option<f64>,
}

/// Largest value of an actuator parameter of a robot file (stiffness [N·m/rad], damping, motor
/// inertia [kg·m²], torque-loop gain, apparent inertia): 1e9, five orders above the Panda's, below
/// where the simulators' states overflow.
pub const MAX_ACTUATOR_VALUE: f64 = 1e9;

/// The end-effector contact: a sphere of `radius` whose tip is the origin of frame `frame`, the
/// sphere's centre lying `radius` behind it along the frame's −z axis.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSpec {
    /// Frame index in the model.
    pub frame: usize,
    /// Frame name.
    pub frame_name: String,
    /// Sphere radius \[m\] (> 0).
    pub radius: f64,
}

/// A robot: the rigid model, its actuators and its end-effector contact.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Name (robot file `name`, else the URDF's).
    pub name: String,
    /// The rigid multibody model (link side, no motor inertia).
    pub model: Model,
    /// Actuator parameters, in the model's joint order.
    pub actuators: ActuatorParams,
    /// End-effector contact sphere.
    pub contact: ContactSpec,
    /// Where the robot file came from.
    pub source: String,
}

impl Robot {
    /// Load a robot file; its `urdf` path is resolved relative to the file's directory.
    pub fn from_file(path: &Path) -> Result<Robot, RobotFileError> {
        let text = crate::util::read_text(path).map_err(|source| RobotFileError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Robot::from_toml_str(&text, path, |urdf| {
            let p = dir.join(urdf);
            crate::util::read_text(&p)
                .map(|t| (t, p.clone()))
                .map_err(|source| RobotFileError::Io { file: p, source })
        })
    }

    /// The `urdf` entry of robot-file text (the path of its URDF, relative to the file), for callers
    /// that fetch the URDF themselves before [`Robot::from_toml_str`] (e.g. an asynchronous asset
    /// loader). `file` labels errors.
    pub fn urdf_entry(text: &str, file: &Path) -> Result<String, RobotFileError> {
        #[derive(serde::Deserialize)]
        struct Entry {
            urdf: String,
        }
        toml::from_str::<Entry>(text)
            .map(|e| e.urdf)
            .map_err(|e| RobotFileError::Toml {
                file: file.to_path_buf(),
                message: e.to_string().trim_end().replace('\n', " | "),
            })
    }

    /// Build a robot from robot-file text. `file` labels errors; `resolve_urdf` maps the file's `urdf`
    /// entry to the URDF text and the path to report for it.
    pub fn from_toml_str(
        text: &str,
        file: &Path,
        resolve_urdf: impl FnOnce(&str) -> Result<(String, PathBuf), RobotFileError>,
    ) -> Result<Robot, RobotFileError> {
        let rf: RobotFile = toml::from_str(text).map_err(|e| RobotFileError::Toml {
            file: file.to_path_buf(),
            message: e.to_string().trim_end().replace('\n', " | "),
        })?;
        let (urdf_text, urdf_path) = resolve_urdf(&rf.urdf)?;
        let options = UrdfOptions::default().with_inertia_check(rf.inertia_check);
        let model = from_urdf_str_with(&urdf_text, &urdf_path, &options)?;
        let file_buf = file.to_path_buf();
        let bad_value =
            |parameter: &'static str, value: f64, reason: &str| RobotFileError::InvalidValue {
                file: file_buf.clone(),
                parameter,
                value,
                reason: reason.to_string(),
            };
        if !(rf.end_effector_radius.is_finite() && rf.end_effector_radius > 0.0) {
            return Err(bad_value(
                "end_effector_radius",
                rf.end_effector_radius,
                "must be a positive length in metres",
            ));
        }
        let frame =
            model
                .frame_index(&rf.contact_frame)
                .ok_or_else(|| RobotFileError::UnknownFrame {
                    file: file.to_path_buf(),
                    frame: rf.contact_frame.clone(),
                })?;
        if model.frames()[frame].body.is_none() {
            return Err(RobotFileError::UnknownFrame {
                file: file.to_path_buf(),
                frame: format!(
                    "{} (fixed to the base, so it cannot make contact)",
                    rf.contact_frame
                ),
            });
        }
        let default_cutoff = rf
            .actuator_defaults
            .sensor_cutoff_hz
            .unwrap_or(DEFAULT_SENSOR_CUTOFF_HZ);
        let default_rate = rf
            .actuator_defaults
            .torque_loop_hz
            .unwrap_or(DEFAULT_TORQUE_LOOP_HZ);
        for (v, p) in [
            (default_cutoff, "actuator_defaults.sensor_cutoff_hz"),
            (default_rate, "actuator_defaults.torque_loop_hz"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad_value(p, v, "must be a positive frequency in Hz"));
            }
        }

        let mut slots: Vec<Option<JointActuator>> = vec![None; model.nv()];
        for spanned in rf.joint {
            // 1-based line of the [[joint]] entry, for the error messages
            let line = text[..spanned.span().start.min(text.len())]
                .matches('\n')
                .count()
                + 1;
            let e = spanned.into_inner();
            let joint_err = |problem: &str| RobotFileError::Joint {
                file: file.to_path_buf(),
                line,
                joint: e.name.clone(),
                problem: problem.to_string(),
            };
            let idx = model
                .joint_index(&e.name)
                .ok_or_else(|| joint_err("is not a moving joint of the URDF"))?;
            if slots[idx].is_some() {
                return Err(joint_err("is given twice"));
            }
            let bad = |parameter: &'static str, value: f64, reason: &str| {
                RobotFileError::InvalidParameter {
                    file: file.to_path_buf(),
                    line,
                    joint: e.name.clone(),
                    parameter,
                    value,
                    reason: reason.to_string(),
                }
            };
            // bounded by MAX_ACTUATOR_VALUE (regression: torque_gain = 1e308 loaded and the first
            // step blew up as "M(q) is not positive definite")
            let positive = |parameter: &'static str, value: f64| {
                if value.is_finite() && value > 0.0 && value <= MAX_ACTUATOR_VALUE {
                    Ok(value)
                } else {
                    Err(bad(
                        parameter,
                        value,
                        &format!("must be finite, > 0 and at most {MAX_ACTUATOR_VALUE:e}"),
                    ))
                }
            };
            let stiffness = positive("stiffness", e.stiffness)?;
            if !(e.damping.is_finite() && e.damping >= 0.0 && e.damping <= MAX_ACTUATOR_VALUE) {
                return Err(bad(
                    "damping",
                    e.damping,
                    &format!("must be finite, >= 0 and at most {MAX_ACTUATOR_VALUE:e}"),
                ));
            }
            let motor_inertia = positive("motor_inertia", e.motor_inertia)?;
            let (torque_gain, apparent_inertia) = match (e.torque_gain, e.apparent_inertia) {
                (Some(_), Some(_)) => {
                    return Err(joint_err(
                        "gives both torque_gain and apparent_inertia; give one (the other follows from eq 4: b_theta = b_rho / (1 + k_T))",
                    ));
                }
                (None, None) => {
                    return Err(joint_err(
                        "needs torque_gain (K_T) or apparent_inertia (B_theta)",
                    ));
                }
                (Some(kt), None) => {
                    let kt = positive("torque_gain", kt)?;
                    (kt, motor_inertia / (1.0 + kt))
                }
                (None, Some(bt)) => {
                    let bt = positive("apparent_inertia", bt)?;
                    if bt >= motor_inertia {
                        return Err(bad(
                            "apparent_inertia",
                            bt,
                            &format!(
                                "must be below motor_inertia = {motor_inertia} (b_theta < b_rho)"
                            ),
                        ));
                    }
                    (motor_inertia / bt - 1.0, bt)
                }
            };
            let sensor_cutoff_hz = positive(
                "sensor_cutoff_hz",
                e.sensor_cutoff_hz.unwrap_or(default_cutoff),
            )?;
            let torque_loop_hz =
                positive("torque_loop_hz", e.torque_loop_hz.unwrap_or(default_rate))?;
            slots[idx] = Some(JointActuator {
                joint: e.name.clone(),
                stiffness,
                damping: e.damping,
                motor_inertia,
                torque_gain,
                apparent_inertia,
                sensor_cutoff_hz,
                torque_loop_hz,
            });
        }
        let mut joints = Vec::with_capacity(model.nv());
        for (i, s) in slots.into_iter().enumerate() {
            match s {
                Some(a) => joints.push(a),
                None => {
                    return Err(RobotFileError::MissingJoint {
                        file: file.to_path_buf(),
                        joint: model.joints()[i].name.clone(),
                    });
                }
            }
        }
        Ok(Robot {
            name: rf.name.unwrap_or_else(|| model.name().to_string()),
            contact: ContactSpec {
                frame,
                frame_name: rf.contact_frame,
                radius: rf.end_effector_radius,
            },
            model,
            actuators: ActuatorParams { joints },
            source: file.display().to_string(),
        })
    }
}
