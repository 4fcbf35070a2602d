//! Commands in, state out: [`ImpactCommand`] on a robot replaces its scenario's controller (read in
//! `Prepare` when it changes, evaluated at the scenario's control rate with gravity compensation
//! added), and [`ImpactRobotState`] holds the robot's state after each `Writeback`.

use crate::{ImpactMapStatus, ImpactRobot, ImpactWorld};
use bevy::prelude::*;
use impact_map::control::Command;
use nalgebra::{DVector, Vector3};

/// What drives a robot (on the [`ImpactRobot`] entity), on top of gravity compensation `g(q)`.
/// Changing it takes effect at the next control instant; a bad command (wrong length, not finite,
/// negative gains) is refused with [`ImpactMapStatus::error`] and the previous one kept.
#[derive(Component, Clone, Debug, Default, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
pub enum ImpactCommand {
    /// The scenario's own controller (its scripted push), the default.
    #[default]
    Scenario,
    /// Joint torques [N·m] on top of `g(q)`, model joint order.
    Torque(Vec<f64>),
    /// A joint impedance: `u = g(q) + K (q* − q) + D (q̇* − q̇)`.
    Impedance {
        /// Target positions `q*` \[rad\].
        q: Vec<f64>,
        /// Target velocities `q̇*` [rad/s].
        qdot: Vec<f64>,
        /// Stiffness per joint [N·m/rad], ≥ 0.
        stiffness: Vec<f64>,
        /// Damping per joint [N·m·s/rad], ≥ 0.
        damping: Vec<f64>,
    },
    /// A virtual force \[N\] at the contact frame's origin, Bevy world frame: `u = g(q) + J_cᵀ F`
    /// (the paper's Sec. IV push).
    CartesianForce(Vec3),
}

impl ImpactCommand {
    /// A joint impedance holding `q` \[rad\] at rest, with the same stiffness [N·m/rad] and damping
    /// [N·m·s/rad] on every joint.
    pub fn hold(q: &[f64], stiffness: f64, damping: f64) -> Self {
        let n = q.len();
        Self::Impedance {
            q: q.to_vec(),
            qdot: vec![0.0; n],
            stiffness: vec![stiffness; n],
            damping: vec![damping; n],
        }
    }
}

/// The state of a robot after the last `Writeback` (on the [`ImpactRobot`] entity), model joint
/// order.
#[derive(Component, Clone, Debug, Default, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
pub struct ImpactRobotState {
    /// World time \[s\].
    pub time: f64,
    /// Link positions `q` \[rad\].
    pub q: Vec<f64>,
    /// Link velocities `q̇` [rad/s].
    pub qdot: Vec<f64>,
    /// Motor positions `θ` \[rad\] (through the gear).
    pub theta: Vec<f64>,
    /// Motor velocities `θ̇` [rad/s].
    pub theta_dot: Vec<f64>,
    /// Joint (spring) torques `τ_J = K (θ − q) + D (θ̇ − q̇)`, eq (2) [N·m].
    pub tau_j: Vec<f64>,
    /// The commanded link-side torque `u` last evaluated [N·m] is not kept here; the measured spring
    /// torque `τ_m` (300 Hz sensor low-pass) is [N·m].
    pub tau_measured: Vec<f64>,
    /// Normal force of the end-effector sphere on the plate in the last step \[N\] (0 off contact).
    pub plate_normal_force: f64,
}

/// `Prepare`: push changed commands into the worlds (robot frame).
pub(crate) fn sync_commands(
    mut robots: Query<
        (
            &mut ImpactWorld,
            Ref<ImpactCommand>,
            &GlobalTransform,
            &mut ImpactMapStatus,
        ),
        With<ImpactRobot>,
    >,
) {
    for (mut w, command, g, mut status) in &mut robots {
        if !command.is_changed() && w.command_applied {
            continue;
        }
        let c = to_core(&command, g.rotation());
        w.command_applied = true;
        if let Err(e) = w.world.set_command(c) {
            status.error = Some(format!("command refused: {e}"));
        }
    }
}

/// The core's command for `command` on a robot whose frame has the world rotation `rotation` (a
/// Cartesian force is given in the Bevy world frame).
pub(crate) fn to_core(command: &ImpactCommand, rotation: Quat) -> Option<Command> {
    let rot = rotation.as_dquat().inverse();
    match command {
        ImpactCommand::Scenario => None,
        ImpactCommand::Torque(t) => Some(Command::Torque(DVector::from_column_slice(t))),
        ImpactCommand::Impedance {
            q,
            qdot,
            stiffness,
            damping,
        } => Some(Command::Impedance {
            q: DVector::from_column_slice(q),
            qdot: DVector::from_column_slice(qdot),
            stiffness: DVector::from_column_slice(stiffness),
            damping: DVector::from_column_slice(damping),
        }),
        ImpactCommand::CartesianForce(f) => {
            let f = rot * f.as_dvec3();
            Some(Command::CartesianForce(Vector3::new(f.x, f.y, f.z)))
        }
    }
}

/// Run condition of [`sync_commands`]: a command changed, or a world was (re)built since.
pub(crate) fn commands_pending(
    robots: Query<(&ImpactWorld, Ref<ImpactCommand>), With<ImpactRobot>>,
) -> bool {
    robots
        .iter()
        .any(|(w, c)| c.is_changed() || !w.command_applied)
}

/// `Writeback` part: the robot's state.
pub(crate) fn write_state(w: &ImpactWorld, state: &mut ImpactRobotState) {
    write_state_of_world(&w.world, state);
}

/// The state of a freshly built world.
pub(crate) fn state_of(world: &impact_map::rapier::RapierWorld) -> ImpactRobotState {
    let mut s = ImpactRobotState::default();
    write_state_of_world(world, &mut s);
    s
}

/// The state of the robot of `rw` (a world, or a robot of it: `RapierWorld::robot_at`).
pub(crate) fn write_state_of_world(
    rw: &impact_map::rapier::RapierWorld,
    state: &mut ImpactRobotState,
) {
    let v = |x: &DVector<f64>| x.iter().copied().collect::<Vec<f64>>();
    let act = rw.actuators();
    state.time = rw.time();
    state.q = v(rw.q());
    state.qdot = v(rw.qdot());
    state.theta = v(&act.theta);
    state.theta_dot = v(&act.theta_dot);
    state.tau_j = v(&rw.joint_torque());
    state.tau_measured = v(&act.tau_measured);
    state.plate_normal_force = rw
        .contact()
        .filter(|c| c.active)
        .map_or(0.0, |c| c.normal_force);
}

/// The robot's joint gains (on the [`ImpactRobot`] entity), per joint in model order: the spring
/// stiffness `k` [N·m/rad] and damping `d` [N·m·s/rad] of eqs (1)–(3) and the torque-loop gain
/// `k_T` [-] of eq (4b). Filled from the world when it is built; edit them (an inspector, a game)
/// and the experiment restarts with them, the apparent inertias following eq (5),
/// `b_θ = b_ρ / (1 + k_T)`. Values out of range are refused with [`ImpactMapStatus::error`], the
/// running world kept.
#[derive(Component, Clone, Debug, Default, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
pub struct ImpactGains {
    /// Spring stiffness per joint [N·m/rad], > 0.
    pub stiffness: Vec<f64>,
    /// Spring damping per joint [N·m·s/rad], ≥ 0.
    pub damping: Vec<f64>,
    /// Torque-loop gain per joint [-], ≥ 0.
    pub torque_gain: Vec<f64>,
}

impl ImpactGains {
    /// The gains of a robot's actuators.
    pub fn of(actuators: &impact_map::actuation::ActuatorParams) -> Self {
        let col = |f: fn(&impact_map::actuation::JointActuator) -> f64| {
            actuators.joints.iter().map(f).collect()
        };
        Self {
            stiffness: col(|j| j.stiffness),
            damping: col(|j| j.damping),
            torque_gain: col(|j| j.torque_gain),
        }
    }
}

/// Run condition of [`sync_gains`]: some robot's gains changed.
pub(crate) fn gains_changed(robots: Query<Ref<ImpactGains>, With<ImpactWorld>>) -> bool {
    robots.iter().any(|g| g.is_changed())
}

/// `Prepare`, before the restarts: edited gains become a [`RestartWorld`](crate::RestartWorld) with
/// the world's scenario and these gains (checked first: bad ones set the status error instead).
pub(crate) fn sync_gains(
    mut robots: Query<(
        Entity,
        &mut ImpactWorld,
        Ref<ImpactGains>,
        &mut ImpactMapStatus,
    )>,
    mut restart: MessageWriter<crate::RestartWorld>,
) {
    for (e, mut w, gains, mut status) in &mut robots {
        if !gains.is_changed() {
            continue;
        }
        let current = ImpactGains::of(&w.scenario().robot.actuators);
        if *gains == current || w.gains_requested.as_ref() == Some(&*gains) {
            continue;
        }
        w.gains_requested = Some((*gains).clone());
        let mut scenario = w.scenario().clone();
        match scenario.robot.actuators.with_gains(
            &gains.stiffness,
            &gains.damping,
            &gains.torque_gain,
        ) {
            Ok(a) => {
                scenario.robot.actuators = a;
                restart.write(crate::RestartWorld {
                    robot: Some(e),
                    scenario: Some(scenario),
                    settings: None,
                });
            }
            Err(err) => status.error = Some(format!("gains refused: {err}")),
        }
    }
}
