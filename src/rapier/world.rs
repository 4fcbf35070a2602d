//! [`RapierWorld`]: the Rapier multibody robot, its series-elastic joints, the plate and the monitor,
//! stepped on the simulator's rate schedule and speaking its [`Stop`] event contract.

use super::build::Physics;
use super::coupling::CouplingWorkspace;
use super::{ContactState, ImpactMonitor, ImpactReport, MonitorError};
use crate::actuation::{ActuatorState, torque_loop_update};
use crate::control::{Command, ControlError, Controller};
use crate::convert::to_glam_vec;
use crate::dynamics::{self, Data, InputError};
use crate::predictor::PredictError;
use crate::robot::Robot;
use crate::sim::schedule::{self, BaseStepper, RateSchedule, check_link_and_motor};
use crate::sim::{Environment, Recording, Sample, Scenario, SimError, SimSettings, Stop};
use nalgebra::{DMatrix, DVector};
use rapier3d_f64::prelude::{RigidBodyHandle, RigidBodySet};

/// Which contact law acts between the end-effector sphere and the plate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ContactMode {
    /// Rapier's own contact solver: rigid, inelastic (restitution 0), Coulomb friction μ.
    #[default]
    Rapier,
    /// The exponentially-extended Hunt–Crossley law (6) applied as a force (Rapier's contact dropped).
    HuntCrossley,
}

/// How the series-elastic coupling meets Rapier's integrator (semi-implicit Euler: `v' = v + h a(x)`,
/// `x' = x + h v'`, so its velocity is the mean over the step just taken, half a step behind the
/// positions: the leapfrog reading).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Coupling {
    /// The forces of a step (the joint damping `D(θ̇ − q̇)`, the joint friction, the Hunt–Crossley
    /// damping) use the link velocity at the step's start, estimated from Rapier's two last velocities
    /// `v_{n−1/2}`, `v_{n−3/2}` as `v_n = v_{n−1/2} + (v_{n−1/2} − v_{n−3/2}) / 2`; the motor side is
    /// integrated against the step's mean link state `((q_n + q_{n+1})/2, v_{n+1/2})`. Second order in
    /// free motion (`tests/rapier.rs`). Not the default: with Rapier's rigid contact and the doubled
    /// torque-loop gain it reverses which predictor is closest (`M + B_ρ` 1.60, `M + B_θ` 2.55 °/s on
    /// `panda_type01`; the plugin's headless test), probably because the estimate extrapolates across
    /// the contact impulse for one step; not yet resolved.
    Leapfrog,
    /// Rapier's velocity read as the velocity at the step's start, and the motor side against
    /// `((q_n + q_{n+1})/2, (v_{n−1/2} + v_{n+1/2})/2)`: first order, with 4 coupling sub-steps
    /// per period ([`RapierSettings::explicit`]).
    Classic,
    /// The joint springs, dampers and friction taken implicitly over each step, links and motors
    /// together (Newmark's average-acceleration spring, trapezoidal damping; the math is in the
    /// `rapier::coupling` module's source doc): stable at any step and accurate with one pipeline
    /// step per 250 µs period in free flight (the default, with `coupling_substeps = 1`).
    #[default]
    Implicit,
}

/// Settings of the Rapier world. `Default`: 4 kHz physics (the torque-loop rate), 1 Rapier solver
/// iteration, the implicit coupling with 1 pipeline step per period, with Hunt–Crossley 20 sub-steps
/// (12.5 µs) near contact and in contact as many as the contact's stiffness needs (at most 20), Rapier
/// contact, restitution 0. The control and record rates and the divergence bound come from the
/// scenario's `[simulation]` ([`SimSettings`]). [`RapierSettings::explicit`]: the explicit coupling
/// with 4 sub-steps.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RapierSettings {
    /// Physics rate \[Hz\]; default 4000. The torque loop, controller and recording periods must be multiples.
    pub physics_hz: f64,
    /// Rapier's `num_solver_iterations` (its internal sub-steps) per pipeline step; default 1.
    pub solver_iterations: usize,
    /// Pipeline steps per physics period, each with the joint torques re-evaluated; default 1 (the
    /// implicit coupling). The explicit couplings need 4: the joint-7 spring mode is ≈ 1.4 krad/s.
    pub coupling_substeps: usize,
    /// Steps per physics period near and in contact with the Hunt–Crossley law; default 20. With
    /// `adaptive_contact_substeps`, the most steps per period in contact.
    pub contact_substeps: usize,
    /// In Hunt–Crossley contact, choose the steps of each period from the contact's stiffness and
    /// damping (see `RapierWorld::contact_substeps_for_period`): as many as the impact needs, fewer while the
    /// sphere rests on the plate; default true (false: always `contact_substeps`).
    pub adaptive_contact_substeps: bool,
    /// Contact law; default Rapier's.
    pub contact: ContactMode,
    /// How the joint torques meet Rapier's integrator; default [`Coupling::Implicit`].
    pub coupling: Coupling,
    /// Restitution of the sphere and the plate in Rapier's contact [-], in [0, 1]; default 0
    /// (inelastic, eq 14).
    pub restitution: f64,
    /// Most samples the recording keeps (a ring: when full, the oldest tenth is dropped); default
    /// [`DEFAULT_MAX_RECORD_SAMPLES`] (10 min at 1 kHz, ≈ 140 MB for the Panda). A scene left running
    /// keeps its memory bounded; `RapierWorld::set_recording(false)` stops recording altogether.
    pub max_record_samples: usize,
    /// Add the stage ([`Stage`](super::Stage): a floor, a pedestal under the plate, link colliders from
    /// the URDF visuals) to the world, so the links collide with the plate, the pedestal and the floor;
    /// default false (only the end-effector sphere and the URDF collision geometry collide).
    pub stage_collisions: bool,
}

/// Default [`RapierSettings::max_record_samples`]: 600 000 samples (10 min at 1 kHz).
pub const DEFAULT_MAX_RECORD_SAMPLES: usize = 600_000;

impl Default for RapierSettings {
    fn default() -> Self {
        Self {
            physics_hz: 4000.0,
            solver_iterations: 1,
            coupling_substeps: 1,
            contact_substeps: 20,
            adaptive_contact_substeps: true,
            contact: ContactMode::Rapier,
            coupling: Coupling::Implicit,
            restitution: 0.0,
            max_record_samples: DEFAULT_MAX_RECORD_SAMPLES,
            stage_collisions: false,
        }
    }
}

impl RapierSettings {
    /// The explicit [`Coupling::Classic`] with 4 coupling sub-steps per period (benched and tested
    /// beside the implicit default).
    pub fn explicit() -> Self {
        Self {
            coupling: Coupling::Classic,
            coupling_substeps: 4,
            ..Self::default()
        }
    }

    /// Check the ranges: `physics_hz` finite and > 0, the step counts ≥ 1, `restitution` in [0, 1].
    pub fn validate(&self) -> Result<(), RapierError> {
        let bad = |setting: &'static str, value: f64, expected: &'static str| {
            Err(RapierError::BadSetting {
                setting,
                value,
                expected,
            })
        };
        if !(self.physics_hz.is_finite() && self.physics_hz > 0.0) {
            return bad("physics_hz", self.physics_hz, "must be finite and > 0");
        }
        for (setting, v) in [
            ("solver_iterations", self.solver_iterations),
            ("coupling_substeps", self.coupling_substeps),
            ("contact_substeps", self.contact_substeps),
        ] {
            if v == 0 {
                return bad(setting, 0.0, "must be >= 1");
            }
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return bad("restitution", self.restitution, "must lie in [0, 1]");
        }
        if self.max_record_samples < 10 {
            return bad(
                "max_record_samples",
                self.max_record_samples as f64,
                "must be >= 10",
            );
        }
        Ok(())
    }
}

/// Errors of the Rapier world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RapierError {
    /// A Rapier setting out of range.
    #[error("rapier settings: {setting} = {value} {expected}")]
    BadSetting {
        /// The setting.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// The shared simulation settings or state (rates, divergence guard): the simulator's error.
    #[error("rapier world: {0}")]
    Sim(#[from] SimError),
    /// Bad input vectors.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The controller cannot produce a command.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The monitor's predictor could not be set up for this robot.
    #[error("rapier world: {0}")]
    Predict(#[from] PredictError),
    /// A joint Rapier's multibody does not accept.
    #[error("rapier world: joint '{0}' cannot be added to the multibody")]
    Joint(String),
    /// A user body with a value out of range ([`RapierWorld::add_body`]).
    #[error("rapier world: body '{body}': {field} {problem}")]
    Body {
        /// The body's name.
        body: String,
        /// The field.
        field: &'static str,
        /// What is wrong, with the value.
        problem: String,
    },
    /// A robot base pose that is not finite or tilts the vertical ([`RapierWorld::add_robot`]).
    #[error("rapier world: robot {0}")]
    RobotBase(String),
    /// A body id the world does not have.
    #[error("rapier world: no body {0}")]
    UnknownBody(usize),
    /// A contact-law parameter out of range (`RapierWorld::set_contact_law`).
    #[error("rapier world: contact law: {0}")]
    ContactLaw(#[from] crate::contact::ContactLawError),
}

/// A robot of a [`RapierWorld`]: `RobotId::FIRST` (0) is the world's own, the others come from
/// [`RapierWorld::add_robot`] in order (1, 2, …).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct RobotId(pub usize);

impl RobotId {
    /// The world's own robot.
    pub const FIRST: RobotId = RobotId(0);
}

/// What the pipeline steps of one period saw of the plate contact.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SubSteps {
    /// Whether the sphere touched the plate in any step.
    touching: bool,
    /// Point and normal of the first touching step.
    contact_info: Option<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)>,
}

/// Buffers of our kinematics inside the world.
pub(super) struct Workspace {
    pub(super) data: Data,
    pub(super) jac: DMatrix<f64>,
}

/// A scenario in a Rapier world.
pub struct RapierWorld {
    pub(super) robot: Robot,
    pub(super) env: Environment,
    pub(super) settings: RapierSettings,
    rates: SimSettings,
    controller: Controller,
    pub(super) physics: Physics,
    /// Link state read from the multibody (model order).
    pub(super) q: DVector<f64>,
    pub(super) qd: DVector<f64>,
    /// Motor side and the held command.
    pub(super) act: ActuatorState,
    u: DVector<f64>,
    pub(super) coupling: CouplingWorkspace,
    pub(super) ws: Workspace,
    step: u64,
    schedule: RateSchedule,
    /// Contact state at the end of the last physics period, and whether Hunt–Crossley sub-steps apply.
    in_contact: bool,
    near: bool,
    contact_starts: usize,
    impact_time: Option<f64>,
    monitor: ImpactMonitor,
    pub(super) reports: Vec<ImpactReport>,
    recording: Recording,
    /// Recording on (default) or off (long interactive runs keep no history).
    record: bool,
    pub(super) last_force: f64,
    last_penetration: f64,
    pub(super) contact_state: Option<ContactState>,
    pub(super) touching_sub: bool,
    /// The user's bodies ([`RapierWorld::add_body`]) and their contact events.
    pub(super) user_bodies: Vec<super::bodies::UserBody>,
    pub(super) body_events: Vec<super::BodyContactEvent>,
    /// The predictor's workspace for link–body contacts.
    pub(super) body_predictor: crate::predictor::PredictorData,
    /// Reports of link–body impacts (the same fit as the plate's).
    pub(super) body_monitor: ImpactMonitor,
    /// A command from outside that replaces the scenario's controller while set.
    command: Option<Command>,
    command_data: Data,
    /// The world's other robots ([`RapierWorld::add_robot`]): their state, with empty sets of their
    /// own; this world's sets are lent to them for their part of each step.
    pub(super) guests: Vec<RapierWorld>,
    /// A guest's plate contact over the period's steps (unused: a guest has no plate).
    guest_substeps: SubSteps,
    /// The pose of this robot's base in the world (`None`: the origin, the world's first robot).
    pub(super) base: Option<nalgebra::IsometryMatrix3<f64>>,
    /// Per user body, the links of this robot touching it at the end of the last period (a bit per
    /// model body, up to 128).
    pub(super) body_touching: Vec<u128>,
    /// The robots' (robots, links) pairs touching at the end of the last period, and their events.
    pub(super) robot_touching: Vec<([usize; 2], [usize; 2])>,
    pub(super) robot_events: Vec<super::RobotContactEvent>,
    /// The robot–robot contact scan's buffer.
    pub(super) robot_scan: Vec<super::robot_contacts::Touch>,
}

impl RapierWorld {
    /// Build the world of `scenario` (its robot, plate, controller, initial state and `[simulation]`
    /// rates and divergence bound).
    pub fn from_scenario(
        scenario: &Scenario,
        settings: RapierSettings,
    ) -> Result<Self, RapierError> {
        let controller = scenario.build_controller()?;
        Self::new(
            scenario.robot.clone(),
            scenario.environment.clone(),
            controller,
            &scenario.q0,
            &scenario.qdot0,
            &scenario.settings,
            settings,
        )
    }

    /// Add another robot to this world, its base at `base` (world frame: a translation and a
    /// rotation about the vertical, so that its gravity is the world's), driven by `controller` from
    /// `(q0, q̇0)` with the motors at equilibrium, on this world's rates and settings (Rapier's
    /// contact). It collides with the first robot, the other robots and the user bodies; it has no
    /// plate. Read it with [`RapierWorld::robot_at`], drive it with [`RapierWorld::robot_at_mut`].
    pub fn add_robot(
        &mut self,
        robot: Robot,
        controller: Controller,
        q0: &DVector<f64>,
        qdot0: &DVector<f64>,
        base: &nalgebra::IsometryMatrix3<f64>,
    ) -> Result<RobotId, RapierError> {
        let z = base.rotation * nalgebra::Vector3::z();
        if !base.to_homogeneous().iter().all(|x| x.is_finite())
            || (z - nalgebra::Vector3::z()).norm() > 1e-9
        {
            return Err(RapierError::RobotBase(format!(
                "{}: the base pose must be finite and keep the vertical (a translation and a rotation about z)",
                robot.name
            )));
        }
        // its own world first (every check of a new world), with an unreachable plate
        let mut env = self.env.clone();
        env.plate.pose.translation.vector.z = -1e6;
        let settings = RapierSettings {
            contact: ContactMode::Rapier,
            ..self.settings
        };
        let mut guest = Self::new(robot, env, controller, q0, qdot0, &self.rates, settings)?;
        guest.set_recording(false);
        // then its multibody in this world's sets, at its base
        let ph = &mut self.physics;
        let arm = super::build::build_arm(
            &guest.robot,
            guest.env.friction.mu,
            &guest.settings,
            &mut ph.bodies,
            &mut ph.colliders,
            &mut ph.multibody_joints,
            base,
            q0,
            qdot0,
        )?;
        guest.physics.adopt(arm);
        guest.base = Some(*base);
        guest.step = self.step;
        self.guests.push(guest);
        Ok(RobotId(self.guests.len()))
    }

    /// The robot `id` of this world: [`RobotId::FIRST`] is the world's own ([`RapierWorld::robot`]),
    /// the others are added by [`RapierWorld::add_robot`]. Its `q()`, `qdot()`, `actuators()`,
    /// `reports()`, `take_body_contacts()` and `joint_torque()` are that robot's.
    pub fn robot_at(&self, id: RobotId) -> Option<&RapierWorld> {
        match id.0 {
            0 => Some(self),
            k => self.guests.get(k - 1),
        }
    }

    /// The robot `id` for commands ([`RapierWorld::set_command`]) and its reports
    /// ([`RapierWorld::take_reports`]); `RobotId::FIRST` is this world itself.
    pub fn robot_at_mut(&mut self, id: RobotId) -> Option<&mut RapierWorld> {
        match id.0 {
            0 => Some(self),
            k => self.guests.get_mut(k - 1),
        }
    }

    /// The robots in this world, the first included.
    pub fn robot_count(&self) -> usize {
        1 + self.guests.len()
    }

    /// Run `f` on guest `g` with this world's sets and user bodies lent to it.
    fn with_guest<R>(
        &mut self,
        g: usize,
        f: impl FnOnce(&mut RapierWorld) -> Result<R, RapierError>,
    ) -> Result<R, RapierError> {
        let guest = &mut self.guests[g];
        self.physics.swap_sets(&mut guest.physics);
        std::mem::swap(&mut self.user_bodies, &mut guest.user_bodies);
        let r = f(guest);
        std::mem::swap(&mut self.user_bodies, &mut guest.user_bodies);
        self.physics.swap_sets(&mut guest.physics);
        r
    }

    /// Check that `scenario` builds a world with `settings`, as [`RapierWorld::from_scenario`] would,
    /// without building its Rapier side (the same checks, cheaper than a build).
    pub fn check_scenario(
        scenario: &Scenario,
        settings: &RapierSettings,
    ) -> Result<(), RapierError> {
        let mut controller = scenario.build_controller()?;
        Self::check_inputs(
            &scenario.robot,
            &scenario.environment,
            &mut controller,
            &scenario.q0,
            &scenario.qdot0,
            &scenario.settings,
            settings,
        )?;
        crate::predictor::PredictorData::new(&scenario.robot)?;
        Ok(())
    }

    /// The checks of a new world: the initial state, the settings and rates, the robot, the joint
    /// friction, the rate schedule and the controller's first command `u` (returned with the
    /// schedule).
    fn check_inputs(
        robot: &Robot,
        env: &Environment,
        controller: &mut Controller,
        q0: &DVector<f64>,
        qdot0: &DVector<f64>,
        rates: &SimSettings,
        settings: &RapierSettings,
    ) -> Result<(RateSchedule, DVector<f64>), RapierError> {
        let model = &robot.model;
        dynamics::check_vector(model, "q0", q0)?;
        dynamics::check_vector(model, "qdot0", qdot0)?;
        settings.validate()?;
        rates.validate()?;
        crate::sim::check_robot(robot)?;
        if let Some(f) = &env.joint_friction {
            f.validate(model.nv()).map_err(SimError::from)?;
        }
        let schedule = RateSchedule::new(
            &robot.actuators,
            rates.control_hz,
            rates.record_hz,
            1.0 / settings.physics_hz,
        )?;
        let mut u = DVector::zeros(model.nv());
        controller.torque(robot, 0.0, q0, qdot0, None, &mut u)?;
        Ok((schedule, u))
    }

    /// Build a world for `robot` against the environment's plate, starting at `(q0, q̇0)` with the motors
    /// at equilibrium under the controller's first command. `rates` gives the control and record rates
    /// and the divergence bound (its `dt` and `contact_substeps` are the simulator's and unused here).
    pub fn new(
        robot: Robot,
        env: Environment,
        mut controller: Controller,
        q0: &DVector<f64>,
        qdot0: &DVector<f64>,
        rates: &SimSettings,
        settings: RapierSettings,
    ) -> Result<Self, RapierError> {
        let model = &robot.model;
        let n = model.nv();
        let (schedule, u) =
            Self::check_inputs(&robot, &env, &mut controller, q0, qdot0, rates, &settings)?;
        let physics = Physics::build(&robot, &env, &settings, q0, qdot0)?;
        let act = ActuatorState::at_equilibrium(&robot.actuators, q0, qdot0, &u);
        let monitor = ImpactMonitor::new(&robot)?;
        let body_predictor = crate::predictor::PredictorData::new(&robot)?;
        let body_monitor = ImpactMonitor::new(&robot)?;
        let command_data = Data::new(model);
        Ok(Self {
            ws: Workspace {
                data: Data::new(model),
                jac: DMatrix::zeros(6, n),
            },
            coupling: {
                let mut c = CouplingWorkspace::new(&act);
                c.qd_prev.copy_from(qdot0);
                c
            },
            q: q0.clone(),
            qd: qdot0.clone(),
            recording: Recording::new(n),
            record: true,
            env,
            settings,
            rates: *rates,
            controller,
            physics,
            act,
            u,
            step: 0,
            schedule,
            in_contact: false,
            near: false,
            contact_starts: 0,
            impact_time: None,
            monitor,
            reports: Vec::new(),
            robot,
            last_force: 0.0,
            last_penetration: -1.0,
            contact_state: None,
            touching_sub: false,
            user_bodies: Vec::new(),
            body_events: Vec::new(),
            body_predictor,
            body_monitor,
            command: None,
            command_data,
            guests: Vec::new(),
            guest_substeps: SubSteps::default(),
            base: None,
            body_touching: Vec::new(),
            robot_touching: Vec::new(),
            robot_events: Vec::new(),
            robot_scan: Vec::new(),
        })
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.step as f64 / self.settings.physics_hz
    }
    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    /// The environment (plate, contact law, friction).
    pub fn environment(&self) -> &Environment {
        &self.env
    }
    /// The Rapier settings.
    pub fn settings(&self) -> &RapierSettings {
        &self.settings
    }
    /// Joint positions read from the multibody \[rad\].
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }
    /// Joint velocities read from the multibody [rad/s].
    pub fn qdot(&self) -> &DVector<f64> {
        &self.qd
    }
    /// The motor-side state.
    pub fn actuators(&self) -> &ActuatorState {
        &self.act
    }
    /// Contact starts so far (impacts and chatter).
    pub fn contact_starts(&self) -> usize {
        self.contact_starts
    }
    /// Time of the first contact, once it happened \[s\].
    pub fn impact_time(&self) -> Option<f64> {
        self.impact_time
    }
    /// Whether the sphere touches the plate now.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }
    /// The current sphere–plate contact, or the last one once it has ended; `None` before the first.
    pub fn contact(&self) -> Option<&ContactState> {
        self.contact_state.as_ref()
    }
    /// The recording (simulator format, at the scenario's record rate).
    pub fn recording(&self) -> &Recording {
        &self.recording
    }
    /// Switch the recording on or off (off: nothing is kept, for long interactive runs).
    pub fn set_recording(&mut self, on: bool) {
        self.record = on;
    }
    /// Impact reports completed and not yet taken.
    pub fn reports(&self) -> &[ImpactReport] {
        &self.reports
    }
    /// Replace the scenario's controller by `command` from the next control instant on (`None`: the
    /// scenario's controller again, at its own time). A bad command is refused and the current one
    /// kept.
    pub fn set_command(&mut self, command: Option<Command>) -> Result<(), RapierError> {
        if let Some(c) = &command {
            c.validate(&self.robot)?;
        }
        self.command = command;
        Ok(())
    }
    /// The command in force (`None`: the scenario's controller).
    pub fn command(&self) -> Option<&Command> {
        self.command.as_ref()
    }
    /// The joint torque `τ_J = K (θ − q) + D (θ̇ − q̇)` the links feel now (eq 2) [N·m], model order.
    pub fn joint_torque(&self) -> DVector<f64> {
        let mut out = DVector::zeros(self.q.len());
        crate::actuation::link_torque(
            &self.robot.actuators,
            &self.q,
            &self.qd,
            &self.act,
            &mut out,
        );
        out
    }
    /// Take the completed impact reports out.
    pub fn take_reports(&mut self) -> Vec<ImpactReport> {
        std::mem::take(&mut self.reports)
    }
    /// Impacts on the plate that gave no report, and why (for user bodies:
    /// [`RapierWorld::body_monitor_failures`]).
    pub fn monitor_failures(&self) -> &[MonitorError] {
        self.monitor.failures()
    }
    /// Link–body impacts that gave no report, and why.
    pub fn body_monitor_failures(&self) -> &[MonitorError] {
        self.body_monitor.failures()
    }
    /// The rigid-body handles of the links (model body order) and of the fixed base.
    pub fn link_handles(&self) -> (&[RigidBodyHandle], RigidBodyHandle) {
        (&self.physics.links, self.physics.base)
    }
    /// The Rapier bodies.
    pub fn bodies(&self) -> &RigidBodySet {
        &self.physics.bodies
    }

    /// The multibody's joint-space mass matrix rebuilt from its body Jacobians (linear rows at the link
    /// CoM, world frame) and the link mass properties: `M = Σ Jᵢᵀ diag(mᵢ, Iᵢ) Jᵢ` [kg·m²], model order.
    pub fn mass_matrix_from_jacobians(&self) -> DMatrix<f64> {
        self.physics
            .mass_matrix_from_jacobians(self.robot.model.nv())
    }

    /// Set the joint positions (and zero velocities) of the multibody, for tests \[rad\].
    pub fn set_configuration(&mut self, q: &DVector<f64>) -> Result<(), RapierError> {
        dynamics::check_vector(&self.robot.model, "q", q)?;
        self.physics.set_configuration(&self.robot.model, q);
        self.physics
            .read_state(&self.robot.model, &mut self.q, &mut self.qd);
        self.coupling.qd_prev.copy_from(&self.qd);
        Ok(())
    }

    /// Advance one physics period (1/physics_hz). Returns the contact event of the period, if any
    /// (the same [`Stop`] contract as the simulator); completed impact reports are queued
    /// ([`RapierWorld::take_reports`]). The world's other robots ([`RapierWorld::add_robot`]) advance
    /// with it, in the same pipeline steps.
    pub fn step(&mut self) -> Result<Option<Stop>, RapierError> {
        let hc = self.settings.contact == ContactMode::HuntCrossley;
        let (t, subs) = self.begin_period(None)?;
        for g in 0..self.guests.len() {
            self.with_guest(g, |guest| guest.begin_period(Some(subs)).map(|_| ()))?;
        }
        let h = 1.0 / (self.settings.physics_hz * subs as f64);
        self.physics.params.dt = h;
        let mut sub = SubSteps::default();
        let gravity = to_glam_vec(&self.robot.model.gravity());
        for k in 0..subs {
            self.before_pipeline(hc, h);
            for g in 0..self.guests.len() {
                self.with_guest(g, |guest| {
                    guest.before_pipeline(false, h);
                    Ok(())
                })?;
            }
            let ph = &mut self.physics;
            super::set_in_rapier_call(true);
            ph.pipeline.step(
                gravity,
                &ph.params,
                &mut ph.islands,
                &mut ph.broad_phase,
                &mut ph.narrow_phase,
                &mut ph.bodies,
                &mut ph.colliders,
                &mut ph.impulse_joints,
                &mut ph.multibody_joints,
                &mut ph.soft_bodies,
                &mut ph.ccd,
                &ph.hooks,
                &(),
            );
            super::set_in_rapier_call(false);
            self.after_pipeline(t, k, h, hc, &mut sub)?;
            for g in 0..self.guests.len() {
                self.with_guest(g, |guest| {
                    let mut gs = guest.guest_substeps;
                    let r = guest.after_pipeline(t, k, h, false, &mut gs);
                    guest.guest_substeps = gs;
                    r
                })?;
            }
        }
        let event = self.end_period(sub);
        for g in 0..self.guests.len() {
            self.with_guest(g, |guest| {
                let gs = std::mem::take(&mut guest.guest_substeps);
                guest.end_period(gs);
                Ok(())
            })?;
        }
        if !self.guests.is_empty() {
            let t_after = self.time();
            self.scan_robot_contacts(t_after);
        }
        Ok(event)
    }

    /// The start of a physics period: the control, torque-loop and record instants that fall on it,
    /// the pipeline steps it takes (`subs`: given by the world's first robot to the others), the
    /// link state at its start (the ante-impact state if a contact starts in it). Returns its start
    /// time and the step count.
    fn begin_period(&mut self, subs: Option<usize>) -> Result<(f64, usize), RapierError> {
        let t = self.time();
        let due = self.schedule.due(self.step);
        if due.control {
            match &self.command {
                Some(c) => c.torque(
                    &self.robot,
                    &mut self.command_data,
                    &self.q,
                    &self.qd,
                    &mut self.u,
                )?,
                None => self.controller.torque(
                    &self.robot,
                    t,
                    &self.q,
                    &self.qd,
                    self.impact_time,
                    &mut self.u,
                )?,
            }
        }
        if due.torque_loop {
            torque_loop_update(&self.robot.actuators, &self.q, &self.u, &mut self.act);
        }
        if due.record {
            self.record_sample();
        }
        let hc = self.settings.contact == ContactMode::HuntCrossley;
        let subs = subs.unwrap_or_else(|| {
            if hc && self.in_contact && self.settings.adaptive_contact_substeps {
                self.contact_substeps_for_period()
            } else if hc && (self.in_contact || self.near) {
                self.settings
                    .contact_substeps
                    .max(self.settings.coupling_substeps)
            } else {
                self.settings.coupling_substeps
            }
        });
        self.coupling.q_start.copy_from(&self.q);
        self.coupling.qd_start.copy_from(&self.qd);
        if !self.user_bodies.is_empty() {
            self.remember_body_velocities();
        }
        Ok((t, subs))
    }

    /// Before a pipeline step of length `h`: the coupling's link velocity and mid-step state, and the
    /// joint (and Hunt–Crossley) forces on the links.
    fn before_pipeline(&mut self, hc: bool, h: f64) {
        // coupling: the link feels the spring of the motor state at the start of the step; the motor
        // state is then integrated against the mid-step link state (see `Coupling`)
        let leapfrog = self.settings.coupling == Coupling::Leapfrog;
        let implicit = self.settings.coupling == Coupling::Implicit;
        let c = &mut self.coupling;
        c.qd_sync.copy_from(&self.qd);
        if leapfrog {
            // v_n = v_{n-1/2} + (v_{n-1/2} - v_{n-3/2}) / 2
            c.qd_sync *= 1.5;
            c.qd_sync.axpy(-0.5, &c.qd_prev, 1.0);
        }
        c.q_mid.copy_from(&self.q);
        c.qd_mid.copy_from(&self.qd);
        c.qd_prev.copy_from(&self.qd);
        self.last_force = self.apply_forces(hc, implicit.then_some(h));
    }

    /// After pipeline step `k` (of length `h`, in the period starting at `t`): the link state, the
    /// motor side, the contact state and the divergence check.
    fn after_pipeline(
        &mut self,
        t: f64,
        k: usize,
        h: f64,
        hc: bool,
        sub: &mut SubSteps,
    ) -> Result<(), RapierError> {
        let leapfrog = self.settings.coupling == Coupling::Leapfrog;
        let implicit = self.settings.coupling == Coupling::Implicit;
        self.physics
            .read_state(&self.robot.model, &mut self.q, &mut self.qd);
        if implicit {
            self.advance_motors_implicit(h);
        } else {
            let c = &mut self.coupling;
            c.q_mid += &self.q;
            c.q_mid *= 0.5;
            if leapfrog {
                c.qd_mid.copy_from(&self.qd);
            } else {
                c.qd_mid += &self.qd;
                c.qd_mid *= 0.5;
            }
            self.advance_motors(h);
        }
        let geom = self.contact_geometry();
        self.near = geom.is_some_and(|g| {
            g.penetration
                > -(2.0 * (-g.normal_velocity()).max(0.0) / self.settings.physics_hz + 1e-7)
        });
        let now = if hc {
            geom.is_some_and(|g| g.penetration > 0.0)
        } else {
            self.rapier_touching()
        };
        if now && !sub.touching {
            sub.contact_info = geom.map(|g| (g.point, g.normal));
        }
        sub.touching |= now;
        self.update_contact_state(t + k as f64 * h, now, hc, h, geom);
        if let Some(g) = geom {
            self.last_penetration = g.penetration;
        }
        self.check()
    }

    /// The end of a physics period: the time, the body contacts, the plate contact's event and the
    /// monitors.
    fn end_period(&mut self, sub: SubSteps) -> Option<Stop> {
        self.step += 1;
        let t_after = self.time();
        if !self.user_bodies.is_empty() {
            self.scan_body_contacts(t_after);
        }
        let event = match (self.in_contact, sub.touching) {
            (false, true) => {
                self.contact_starts += 1;
                self.impact_time.get_or_insert(t_after);
                let (p, n) = sub
                    .contact_info
                    .unwrap_or((nalgebra::Vector3::zeros(), nalgebra::Vector3::z()));
                self.monitor.contact_started(
                    &self.robot,
                    t_after,
                    &self.coupling.q_start,
                    &self.coupling.qd_start,
                    p,
                    n,
                    self.env.friction.mu,
                    self.settings.restitution,
                );
                Some(Stop::ContactStarted(t_after))
            }
            (true, false) => {
                self.monitor.contact_ended(t_after);
                Some(Stop::ContactEnded(t_after))
            }
            _ => None,
        };
        self.in_contact = sub.touching;
        if let Some(r) = self.monitor.sample(t_after, &self.q) {
            self.reports.push(r);
        }
        if !self.user_bodies.is_empty() || self.body_monitor.is_sampling() {
            self.sample_body_monitor(t_after);
        }
        event
    }

    /// Advance until `t_end` \[s\] or until a contact starts or ends, whichever is first (the
    /// simulator's [`Stop`] contract). `t_end` must be finite.
    pub fn advance(&mut self, t_end: f64) -> Result<Stop, RapierError> {
        schedule::advance(self, t_end)
    }

    /// Run to `t_end` \[s\], returning every contact event on the way (reports:
    /// [`RapierWorld::take_reports`]).
    pub fn run(&mut self, t_end: f64) -> Result<Vec<Stop>, RapierError> {
        schedule::run(self, t_end)
    }

    fn check(&self) -> Result<(), RapierError> {
        Ok(check_link_and_motor(
            self.time(),
            self.rates.max_speed,
            self.q.as_slice(),
            self.qd.as_slice(),
            &self.act,
        )?)
    }

    fn record_sample(&mut self) {
        if !self.record {
            return;
        }
        let max = self.settings.max_record_samples;
        if self.recording.len() >= max {
            self.recording.drop_oldest(max.div_ceil(10));
        }
        self.recording.push(
            Sample {
                t: self.time(),
                q: self.q.as_slice(),
                qdot: self.qd.as_slice(),
                theta: self.act.theta.as_slice(),
                theta_dot: self.act.theta_dot.as_slice(),
                tau_act: self.act.tau_act.as_slice(),
                u: self.u.as_slice(),
                normal_force: self.last_force,
                penetration: self.last_penetration,
            },
            &self.robot.actuators,
        );
    }
}

impl BaseStepper for RapierWorld {
    type Error = RapierError;
    fn base_period(&self) -> f64 {
        1.0 / self.settings.physics_hz
    }
    fn steps_taken(&self) -> u64 {
        self.step
    }
    fn base_step(&mut self) -> Result<Option<Stop>, RapierError> {
        self.step()
    }
    fn finish_run(&mut self) {
        self.record_sample();
    }
    fn max_steps(&self) -> u64 {
        self.rates.max_steps
    }
}
