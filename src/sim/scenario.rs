//! Scenario files (TOML, `assets/scenarios/*.toml`): robot, initial state, plate, contact law,
//! controller and integration settings. Example (`assets/scenarios/planar_rrr_30deg.toml`):
//!
//! ```toml
//! name = "planar_rrr_30deg"
//! robot = "../planar_rrr.toml"     # relative to this file
//! duration = 0.45                  # simulated time \[s\]
//! [initial]
//! q = [0.35, -1.3, -0.9]           # rad (qdot = [...] optional, default 0)
//! [plate]
//! centre = [0.5, 0.0, -0.31]       # m, world, centre of the cuboid
//! size = [0.6, 0.3, 0.02]          # m, full side lengths
//! rpy = [0.0, 0.0, 0.0]            # rad (optional)
//! mu = 0.0                         # Coulomb friction of the contact and in the predictions
//! [contact]                        # optional: eq (6) parameters (defaults: Table I)
//! [controller]
//! type = "line_approach"           # or "virtual_force" with force = [N, N, N], duration = s,
//!                                  # or "joint_torque" with torque = [N·m per joint], duration = s
//! approach_angle_deg = 30.0
//! speed = 0.1
//! [simulation]                     # optional: dt, contact_substeps, contact_tolerance, control_hz,
//!                                  # record_hz, max_speed, max_steps, contact_method
//!                                  # ("bogacki_shampine32" | "dormand_prince54"), forward_dynamics
//!                                  # ("frozen_midpoint" | "aba" | "crba_cholesky")
//! [joint_friction]                 # optional, link side: viscous = [...], coulomb = [...],
//!                                  # coulomb_speed = 0.01; [joint_friction.sigmoid] phi1/phi2/phi3 (Gaz 2019)
//! ```

use super::{Environment, JointFriction, SimError, SimSettings, Simulator};
use crate::contact::{ContactLawError, HuntCrossley, Plate, RegularizedCoulomb, sphere_centre};
use crate::control::{AfterImpact, Controller, JointTorque, LineApproach, VirtualForce};
use crate::dynamics::{self, Data};
use crate::robot::{Robot, RobotFileError};
use nalgebra::{DVector, Vector3};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The plate entry.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateSpec {
    /// Centre of the cuboid, world \[m\].
    pub centre: [f64; 3],
    /// Full side lengths \[m\].
    pub size: [f64; 3],
    /// Roll-pitch-yaw \[rad\]; default 0.
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Coulomb friction coefficient [-]; default 0.
    #[serde(default)]
    pub mu: f64,
}

/// The controller entry.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// Virtual end-effector force + gravity compensation (Sec. IV).
    VirtualForce {
        /// Force \[N\], world frame.
        force: [f64; 3],
        /// Push duration from t = 0 \[s\].
        duration: f64,
    },
    /// Joint-torque push + gravity compensation (the Panda scenarios, Sec. IV).
    JointTorque {
        /// Push torques, one per joint \[N·m\].
        torque: Vec<f64>,
        /// Push duration from t = 0 \[s\].
        duration: f64,
    },
    /// Straight-line approach (Sec. III).
    LineApproach {
        /// Approach angle below the horizontal \[deg\].
        approach_angle_deg: f64,
        /// Cruise speed [m/s].
        speed: f64,
        /// Speed ramp \[s\]; default 0.1.
        #[serde(default = "default_ramp")]
        ramp_time: f64,
        /// End point depth below the plate's top \[m\]; default 0.01.
        #[serde(default = "default_depth")]
        depth: f64,
        /// Position gain [1/s²]; default 400.
        #[serde(default = "default_kp")]
        kp: f64,
        /// Velocity gain [1/s]; default 40.
        #[serde(default = "default_kd")]
        kd: f64,
        /// `track` (default) or `gravity` after the impact.
        #[serde(default)]
        after_impact: AfterImpact,
    },
}

fn default_ramp() -> f64 {
    0.1
}
fn default_depth() -> f64 {
    0.01
}
fn default_kp() -> f64 {
    400.0
}
fn default_kd() -> f64 {
    40.0
}

/// Integration settings entry (all optional).
pub type SimulationSpec = SimSettings;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Initial {
    q: Vec<f64>,
    #[serde(default)]
    qdot: Option<Vec<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ContactSpec {
    #[serde(default)]
    stiffness: Option<f64>,
    #[serde(default)]
    damping: Option<f64>,
    #[serde(default)]
    exponent: Option<f64>,
    #[serde(default)]
    slip_velocity: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    robot: String,
    duration: f64,
    initial: Initial,
    plate: PlateSpec,
    #[serde(default)]
    contact: ContactSpec,
    controller: ControllerSpec,
    #[serde(default)]
    simulation: SimSettings,
    #[serde(default)]
    joint_friction: Option<JointFriction>,
}

/// A scenario error, naming the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// TOML syntax, unknown or missing keys (with line).
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// The robot file is missing or invalid.
    #[error("{file}: robot: {source}")]
    Robot {
        /// The scenario file.
        file: PathBuf,
        /// The robot-file error.
        source: Box<RobotFileError>,
    },
    /// A contact-law parameter (`[contact]`) out of range.
    #[error("{file}: {source}")]
    ContactLaw {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        source: ContactLawError,
    },
    /// A value that does not make sense.
    #[error("{file}: {message}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A loaded, validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Free description.
    pub description: String,
    /// Where it came from.
    pub source: PathBuf,
    /// The robot.
    pub robot: Robot,
    /// Simulated duration \[s\].
    pub duration: f64,
    /// Initial joint positions \[rad\].
    pub q0: DVector<f64>,
    /// Initial joint velocities [rad/s].
    pub qdot0: DVector<f64>,
    /// The plate, contact law and friction.
    pub environment: Environment,
    /// The controller.
    pub controller: ControllerSpec,
    /// Integration settings.
    pub settings: SimSettings,
}

impl Scenario {
    /// Load a scenario file; its robot path is resolved relative to the file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = crate::util::read_text(path).map_err(|source| ScenarioError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&text, path, |rel| Robot::from_file(&dir.join(rel)))
    }

    /// The `robot` entry of scenario text (the robot file's path, relative to the scenario), for callers
    /// that fetch the robot themselves before [`Scenario::from_toml_str`] (e.g. an asynchronous asset
    /// loader). `file` labels errors.
    pub fn robot_entry(text: &str, file: &Path) -> Result<String, ScenarioError> {
        #[derive(serde::Deserialize)]
        struct Entry {
            robot: String,
        }
        toml::from_str::<Entry>(text)
            .map(|e| e.robot)
            .map_err(|e| ScenarioError::Toml {
                file: file.to_path_buf(),
                message: e.to_string().trim_end().replace('\n', " | "),
            })
    }

    /// Build from TOML text; `load_robot` resolves the `robot` entry.
    pub fn from_toml_str(
        text: &str,
        file: &Path,
        load_robot: impl FnOnce(&str) -> Result<Robot, RobotFileError>,
    ) -> Result<Self, ScenarioError> {
        let f = file.to_path_buf();
        let sf: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Toml {
            file: f.clone(),
            message: e.to_string().trim_end().replace('\n', " | "),
        })?;
        let robot = load_robot(&sf.robot).map_err(|source| ScenarioError::Robot {
            file: f.clone(),
            source: Box::new(source),
        })?;
        let bad = |message: String| ScenarioError::Invalid {
            file: f.clone(),
            message,
        };
        let n = robot.model.nv();
        if sf.initial.q.len() != n || sf.initial.q.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!(
                "initial.q needs {n} finite values (robot '{}'), got {:?}",
                robot.name, sf.initial.q
            )));
        }
        let qdot = sf.initial.qdot.unwrap_or_else(|| vec![0.0; n]);
        if qdot.len() != n || qdot.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!("initial.qdot needs {n} finite values")));
        }
        if !(sf.duration.is_finite() && sf.duration >= sf.simulation.dt) {
            return Err(bad(format!(
                "duration = {} s must be at least one base step of {} s",
                crate::util::Num(sf.duration),
                crate::util::Num(sf.simulation.dt)
            )));
        }
        sf.simulation
            .validate()
            .map_err(|e| bad(format!("[simulation]: {e}")))?;
        let steps = sf.duration / sf.simulation.dt;
        if steps > sf.simulation.max_steps as f64 {
            return Err(bad(format!(
                "duration = {} s takes {steps:.3e} base steps of {} s, more than [simulation] max_steps = {}",
                sf.duration, sf.simulation.dt, sf.simulation.max_steps
            )));
        }
        let p = &sf.plate;
        // each field its own message (regression: a NaN centre was blamed on the size)
        if p.size.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(bad(format!(
                "plate.size = {:?}: each side must be finite and > 0 m",
                p.size
            )));
        }
        if p.centre.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!(
                "plate.centre = {:?}: must be finite (m)",
                p.centre
            )));
        }
        if p.rpy.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!(
                "plate.rpy = {:?}: must be finite (rad)",
                p.rpy
            )));
        }
        if !(p.mu.is_finite() && (0.0..=crate::contact::MAX_MU).contains(&p.mu)) {
            return Err(bad(format!(
                "plate.mu = {} must be in [0, {}] (contact::MAX_MU)",
                crate::util::Num(p.mu),
                crate::contact::MAX_MU
            )));
        }
        let d = HuntCrossley::default();
        let law = HuntCrossley {
            stiffness: sf.contact.stiffness.unwrap_or(d.stiffness),
            damping: sf.contact.damping.unwrap_or(d.damping),
            exponent: sf.contact.exponent.unwrap_or(d.exponent),
        };
        law.validate().map_err(|source| ScenarioError::ContactLaw {
            file: f.clone(),
            source,
        })?;
        let friction = RegularizedCoulomb {
            mu: p.mu,
            slip_velocity: sf
                .contact
                .slip_velocity
                .unwrap_or(RegularizedCoulomb::default().slip_velocity),
        };
        if !friction.slip_velocity.is_finite() || friction.slip_velocity <= 0.0 {
            return Err(bad("contact.slip_velocity must be > 0 m/s".into()));
        }
        let plate = Plate::new(
            Vector3::from(p.centre),
            Vector3::from(p.size),
            Vector3::from(p.rpy),
        );
        let q0 = DVector::from_vec(sf.initial.q);
        // the end-effector sphere must start above the plate (not touching, not beside it below the top)
        let mut data = Data::new(&robot.model);
        dynamics::forward_kinematics(&robot.model, &mut data, &q0)
            .map_err(|e| bad(e.to_string()))?;
        let (centre, _) = sphere_centre(&robot, &data).ok_or_else(|| {
            bad("the contact frame is fixed to the base, so it cannot make contact".into())
        })?;
        let local = plate.pose.inverse() * nalgebra::Point3::from(centre);
        let gap = local.z - plate.half_extents.z - robot.contact.radius;
        if gap <= 0.0
            || local.x.abs() > plate.half_extents.x
            || local.y.abs() > plate.half_extents.y
        {
            return Err(bad(format!(
                "the plate is not below the end effector at initial.q: sphere centre {:.4?} m is {:.4} m above the plate top and {:.4?} m from its centre in the plane",
                centre.as_slice(),
                gap,
                [local.x, local.y]
            )));
        }
        match &sf.controller {
            ControllerSpec::VirtualForce { force, duration } => {
                if force.iter().any(|x| !x.is_finite())
                    || !(duration.is_finite() && *duration >= 0.0)
                {
                    return Err(bad(
                        "controller: force must be finite and duration >= 0".into()
                    ));
                }
            }
            ControllerSpec::JointTorque { torque, duration } => {
                if torque.len() != n
                    || torque.iter().any(|x| !x.is_finite())
                    || !(duration.is_finite() && *duration >= 0.0)
                {
                    return Err(bad(format!(
                        "controller joint_torque: torque needs {n} finite values (robot '{}'), got {}, and duration >= 0",
                        robot.name,
                        torque.len()
                    )));
                }
            }
            ControllerSpec::LineApproach {
                approach_angle_deg,
                speed,
                ramp_time,
                depth,
                kp,
                kd,
                ..
            } => {
                if n != 3 {
                    return Err(bad(format!(
                        "controller line_approach is for planar 3-joint robots; robot '{}' has {n}",
                        robot.name
                    )));
                }
                // the bad field by name (regression: one message listed every constraint)
                if !(*approach_angle_deg > 0.0 && *approach_angle_deg < 90.0) {
                    return Err(bad(format!(
                        "controller.approach_angle_deg = {approach_angle_deg}: must lie strictly between 0 and 90 deg"
                    )));
                }
                for (field, v, positive) in [
                    ("speed", *speed, true),
                    ("ramp_time", *ramp_time, true),
                    ("kp", *kp, true),
                    ("depth", *depth, false),
                    ("kd", *kd, false),
                ] {
                    let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
                    if !ok {
                        return Err(bad(format!(
                            "controller.{field} = {v}: must be finite and {}",
                            if positive { "> 0" } else { ">= 0" }
                        )));
                    }
                }
            }
        }
        Ok(Scenario {
            name: sf.name.unwrap_or_else(|| {
                file.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            }),
            description: sf.description.unwrap_or_default(),
            source: f,
            duration: sf.duration,
            qdot0: DVector::from_vec(qdot),
            q0,
            environment: Environment {
                plate,
                contact_law: law,
                friction,
                joint_friction: sf.joint_friction,
            },
            controller: sf.controller,
            settings: sf.simulation,
            robot,
        })
    }

    /// The controller, configured for this scenario's robot and initial state.
    pub fn build_controller(&self) -> Result<Controller, SimError> {
        Ok(match &self.controller {
            ControllerSpec::VirtualForce { force, duration } => Controller::VirtualForce(
                VirtualForce::new(&self.robot, Vector3::from(*force), *duration),
            ),
            ControllerSpec::JointTorque { torque, duration } => Controller::JointTorque(
                JointTorque::new(&self.robot, DVector::from_column_slice(torque), *duration),
            ),
            ControllerSpec::LineApproach {
                approach_angle_deg,
                speed,
                ramp_time,
                depth,
                kp,
                kd,
                after_impact,
            } => {
                let a = approach_angle_deg.to_radians();
                let dir = Vector3::new(a.cos(), 0.0, -a.sin());
                let mut data = Data::new(&self.robot.model);
                dynamics::forward_kinematics(&self.robot.model, &mut data, &self.q0)?;
                let tip = dynamics::frame_pose(&self.robot.model, &data, self.robot.contact.frame)
                    .translation
                    .vector;
                let top = self.environment.plate.top_centre().z;
                let length = (tip.z - top + depth) / a.sin();
                Controller::LineApproach(LineApproach::new(
                    &self.robot,
                    &self.q0,
                    dir,
                    *speed,
                    *ramp_time,
                    length,
                    *kp,
                    *kd,
                    *after_impact,
                )?)
            }
        })
    }

    /// A simulator at the scenario's initial state.
    pub fn simulator(&self) -> Result<Simulator, SimError> {
        Simulator::new(
            self.robot.clone(),
            self.environment.clone(),
            self.build_controller()?,
            self.q0.clone(),
            self.qdot0.clone(),
            self.settings,
        )
    }

    /// A rigid-joint simulator (model 8) at the scenario's initial state, with `inertia` in the
    /// dynamics and in the impact map.
    pub fn rigid_simulator(
        &self,
        inertia: crate::predictor::InertiaVariant,
    ) -> Result<super::RigidSimulator, SimError> {
        super::RigidSimulator::new(
            self.robot.clone(),
            self.environment.clone(),
            self.build_controller()?,
            inertia,
            self.q0.clone(),
            self.qdot0.clone(),
            self.settings,
        )
    }
}
