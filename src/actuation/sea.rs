//! The torque-controlled series-elastic joint, eqs (1)–(5), as the simulator integrates it.
//!
//! Per joint `i` (diagonal matrices, so joint by joint):
//! * spring torque (1) `τ = k (θ − q)`, its rate `τ̇ = k (θ̇ − q̇)`;
//! * torque on the link side (2): `τ_J = τ + d k⁻¹ τ̇ = k (θ − q) + d (θ̇ − q̇)`;
//! * motor side (3): `b_ρ θ̈ = τ_act − τ_J`;
//! * torque sensor: first-order low-pass of cut-off `f_c`, `τ̇_m = ω_c (τ − τ_m)`, `ω_c = 2π f_c`;
//! * low-level loop (4b), evaluated at `torque_loop_hz` and held in between (zero-order hold):
//!   `τ_act = u + k_T (u − τ_m) − k_S τ̇_m`, with `k_S = k_T d / k`.
//!
//! With an ideal sensor and a continuous loop, (3) + (4b) reduce to (5): `b_θ θ̈ + τ_J = u`,
//! `b_θ = b_ρ / (1 + k_T)`: the motor appears with the smaller inertia `b_θ`.

use super::{ActuatorParams, JointActuator};
use nalgebra::DVector;

/// The motor-side state of all joints.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorState {
    /// Motor positions θ (through the gear) \[rad\].
    pub theta: DVector<f64>,
    /// Motor velocities θ̇ [rad/s].
    pub theta_dot: DVector<f64>,
    /// Measured (low-pass filtered) spring torque τ_m [N·m].
    pub tau_measured: DVector<f64>,
    /// Actuation torque τ_act held since the last torque-loop update [N·m].
    pub tau_act: DVector<f64>,
}

impl ActuatorState {
    /// Copy `other` into `self` without allocating (both of the same length; the derived
    /// `clone_from` reallocates every vector).
    pub fn copy_from(&mut self, other: &ActuatorState) {
        self.theta.copy_from(&other.theta);
        self.theta_dot.copy_from(&other.theta_dot);
        self.tau_measured.copy_from(&other.tau_measured);
        self.tau_act.copy_from(&other.tau_act);
    }

    /// The state in static equilibrium with the link at `q` carrying joint torque `tau` (e.g. gravity
    /// compensation): `θ = q + τ/k`, `θ̇ = q̇`, `τ_m = τ`, `τ_act = τ`.
    pub fn at_equilibrium(
        params: &ActuatorParams,
        q: &DVector<f64>,
        qdot: &DVector<f64>,
        tau: &DVector<f64>,
    ) -> Self {
        let n = params.joints.len();
        let theta = DVector::from_fn(n, |i, _| q[i] + tau[i] / params.joints[i].stiffness);
        Self {
            theta,
            theta_dot: qdot.clone(),
            tau_measured: tau.clone(),
            tau_act: tau.clone(),
        }
    }
}

/// One joint's spring torque `τ = k (θ − q)` (eq 1) and link-side joint torque `τ_J = τ + d (θ̇ − q̇)`
/// (eq 2) [N·m]: the one place the three functions below compute them.
#[inline(always)]
fn spring_and_joint_torque(
    a: &JointActuator,
    theta: f64,
    q: f64,
    theta_dot: f64,
    qdot: f64,
) -> (f64, f64) {
    let tau = a.spring_torque(theta, q);
    (tau, tau + a.damping * (theta_dot - qdot))
}

/// One joint's motor acceleration `θ̈ = (τ_act − τ_J) / b_ρ` (eq 3) [rad/s²].
#[inline(always)]
fn motor_acceleration(a: &JointActuator, tau_act: f64, tau_j: f64) -> f64 {
    (tau_act - tau_j) / a.motor_inertia
}

/// Joint torque on the link side, `τ_J = k (θ − q) + d (θ̇ − q̇)` (eq 2's `τ + D K⁻¹ τ̇`) [N·m], into `out`.
pub fn link_torque(
    params: &ActuatorParams,
    q: &DVector<f64>,
    qdot: &DVector<f64>,
    s: &ActuatorState,
    out: &mut DVector<f64>,
) {
    for (i, a) in params.joints.iter().enumerate() {
        out[i] = spring_and_joint_torque(a, s.theta[i], q[i], s.theta_dot[i], qdot[i]).1;
    }
}

/// One derivative evaluation of the joints, eqs (1)–(3) and the sensor low-pass, for the simulator's
/// stages: [`link_torque`] and [`motor_derivatives`] in one pass over slices (the same per-joint
/// functions, so the same bits; `tests/actuation.rs` checks the slicing against them). All slices have one entry per joint:
/// link positions `q` \[rad\] and velocities `qdot` [rad/s], motor positions `theta` \[rad\] and
/// velocities `theta_dot` [rad/s], measured torques `tau_measured` and held actuation torques `tau_act`
/// [N·m]. Writes the link-side joint torque `τ_J = k (θ − q) + d (θ̇ − q̇)` [N·m] into `tau_joint`, `θ̈ =
/// (τ_act − τ_J) / b_ρ` [rad/s²] into `theta_ddot` and `τ̇_m = ω_c (τ − τ_m)` [N·m/s] into
/// `tau_measured_dot`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn joint_stage(
    params: &ActuatorParams,
    q: &[f64],
    qdot: &[f64],
    theta: &[f64],
    theta_dot: &[f64],
    tau_measured: &[f64],
    tau_act: &[f64],
    tau_joint: &mut [f64],
    theta_ddot: &mut [f64],
    tau_measured_dot: &mut [f64],
) {
    let n = params.joints.len();
    let (q, qdot, theta, theta_dot) = (&q[..n], &qdot[..n], &theta[..n], &theta_dot[..n]);
    let (tau_measured, tau_act) = (&tau_measured[..n], &tau_act[..n]);
    let (tau_joint, theta_ddot, tau_measured_dot) = (
        &mut tau_joint[..n],
        &mut theta_ddot[..n],
        &mut tau_measured_dot[..n],
    );
    for (i, a) in params.joints.iter().enumerate() {
        let (tau, tau_j) = spring_and_joint_torque(a, theta[i], q[i], theta_dot[i], qdot[i]);
        tau_joint[i] = tau_j;
        theta_ddot[i] = motor_acceleration(a, tau_act[i], tau_j);
        tau_measured_dot[i] = a.sensor_rate(tau, tau_measured[i]);
    }
}

/// The low-level torque loop, eq (4b): `τ_act = u + k_T (u − τ_m) − k_S τ̇_m` with the filtered
/// torque and its rate `τ̇_m = ω_c (τ − τ_m)`; writes `s.tau_act` (to be held until the next update).
pub fn torque_loop_update(
    params: &ActuatorParams,
    q: &DVector<f64>,
    u: &DVector<f64>,
    s: &mut ActuatorState,
) {
    for (i, a) in params.joints.iter().enumerate() {
        let tau_m_dot = a.sensor_rate(a.spring_torque(s.theta[i], q[i]), s.tau_measured[i]);
        s.tau_act[i] =
            u[i] + a.torque_gain * (u[i] - s.tau_measured[i]) - a.derivative_gain() * tau_m_dot;
    }
}

/// Time derivatives of the motor-side state for a held `τ_act`: writes `θ̈` (eq 3) into `theta_ddot` and
/// `τ̇_m` (sensor low-pass) into `tau_measured_dot`.
pub fn motor_derivatives(
    params: &ActuatorParams,
    q: &DVector<f64>,
    qdot: &DVector<f64>,
    s: &ActuatorState,
    theta_ddot: &mut DVector<f64>,
    tau_measured_dot: &mut DVector<f64>,
) {
    for (i, a) in params.joints.iter().enumerate() {
        let (tau, tau_j) = spring_and_joint_torque(a, s.theta[i], q[i], s.theta_dot[i], qdot[i]);
        theta_ddot[i] = motor_acceleration(a, s.tau_act[i], tau_j);
        tau_measured_dot[i] = a.sensor_rate(tau, s.tau_measured[i]);
    }
}
