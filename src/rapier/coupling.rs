//! The series-elastic coupling of the Rapier world: the joint torques `τ_J = K(θ − q) + D(θ̇ − q̇)`
//! (eq 2), less the joint friction, applied to the links as equal and opposite torques (forces for
//! prismatic joints) about the world joint axis, the Hunt–Crossley contact force (eq 6) when Rapier's
//! contact is replaced, and the motor side `(θ, θ̇, τ_m)` (eq 3 and the sensor low-pass). No allocation
//! per step.
//!
//! **Explicit couplings** ([`Coupling::Classic`](super::Coupling::Classic),
//! [`Coupling::Leapfrog`](super::Coupling::Leapfrog)): the links feel `τ_J` of the state at the step's
//! start; the motor side is integrated by RK4 against the mid-step link state, with the simulator's
//! functions. The joint-7 spring mode (≈ 1.4 krad/s) and the damping rate `D / I` (≈ 2 krad/s) need 4
//! such steps per 250 µs period.
//!
//! **Implicit coupling** ([`Coupling::Implicit`](super::Coupling::Implicit), the default). Rapier
//! integrates the links by semi-implicit Euler, `v' = v + h M⁻¹(τ − h(q, v))`, `q' = q + h v'`, whose
//! velocity `v` is the mean over the step just taken (a leapfrog half step behind `q`). The motor side
//! is stepped the same way, `ω' = ω + h (τ_act − τ_J) / B`, `θ' = θ + h ω'` (eq 3). The step's joint
//! torque depends on the unknown velocity changes of the step, `x = v' − v`, `y = ω' − ω`:
//!
//! `τ_J = K(θ − q) + β h K (y − x) + D(ω + y/2 − v − x/2) = τ₀ + c (y − x)`,
//! `τ₀ = K(θ − q) + D(ω − v)`, `c = β h K + D/2`, `β = 1/4`:
//!
//! the spring at Newmark's average-acceleration point (for the undamped spring the step's map has
//! determinant 1 and is stable at every `h`: no numerical damping), the damping at the synchronous
//! velocities `v + x/2`, `ω + y/2`. The joint friction is linearised the same way,
//! `τ_f(v + x/2) ≈ τ_f(v) + τ_f'(v) x/2`, with `τ_f'` taken as `max(τ_f', 0)` in the matrix so that it
//! stays positive definite (a negative slope, e.g. of a sigmoid with `φ1 < 0`, stays explicit). The
//! motor row is diagonal, `(B + h c) y = h(τ_act − τ₀ + c x)`; eliminating it leaves one symmetric
//! positive-definite system for the links,
//!
//! `(M(q) + h diag(c (1 − s) + τ_f'/2)) x = h (τ₀ + s (τ_act − τ₀) − τ_f(v) − h(q, v))`,
//! `s = h c / (B + h c)`,
//!
//! (CRBA, RNEA, Cholesky of our model: Rapier's multibody mass matrix is the same, `tests/rapier.rs`).
//! Rapier is given the resulting `τ_J − τ_f` as an ordinary torque, so its contact impulses act on top;
//! after its step the motor row is solved again with the velocity change Rapier actually produced (the
//! links keep the torque of the predicted change: paying them the difference in the next step was
//! tried and agreed worse with the simulator: with Rapier's rigid contact, the gross q̇⁺
//! of `panda_type01` 0.21 against 0.065 °/s from the simulator's at most per joint), and
//! the sensor low-pass `τ̇_m = ω_c (K(θ − q) − τ_m)` is integrated exactly for a spring torque linear
//! over the step. One pipeline step per physics period suffices in free flight.
//!
//! **Hunt–Crossley contact in the implicit coupling.** The normal force of eq (6) is taken into the same
//! solve by backward Euler (L-stable: the contact is stiff and strongly damped, `d_c / k_c` = 1000 s/m):
//! with `w = Jᵀ n` (the contact point's linear Jacobian along the plate normal), `δ̇ = −wᵀ v`,
//! `f_N ≈ f₀ + h k (δ̇ − wᵀ x) − d wᵀ x` with `k = ∂f_N/∂δ`, `d = ∂f_N/∂δ̇` at the step's start
//! ([`HuntCrossley::force_and_derivatives`](crate::contact::HuntCrossley::force_and_derivatives)), which
//! adds `h (h k + d) w wᵀ` to the matrix and `h w (f₀ + h k δ̇)` to the right side. The force applied at
//! the contact point is that `f_N` of the predicted `x` (not below 0). The tangential regularised
//! Coulomb force stays explicit, at the step's slip (taking it into the solve, linearised in the slip
//! with `f_N` held at its predicted start value, was tried: the gross q̇⁺ of `panda_type01` moved to
//! 0.29 °/s from the simulator's on joint 6, against 0.043 explicit). The sub-steps of a contact period
//! then follow accuracy and the friction's explicit rate, not the normal force's stability
//! (`RapierWorld::contact_substeps_for_period`).

use super::RapierWorld;
use super::contact::normal_row;
use crate::actuation::{ActuatorState, JointActuator, link_torque, motor_derivatives};
use crate::contact::EndEffectorContact;
use crate::convert::to_glam_vec;
use crate::dynamics;
use crate::dynamics::{cholesky, crba::crba_after_kinematics, rnea::rnea_after_kinematics};
use crate::model::JointKind;
use nalgebra::{DVector, Vector3};

/// `β` of the implicit coupling's spring: Newmark's average acceleration (unconditionally stable).
const BETA: f64 = 0.25;

/// The implicit coupling's `c = β h K + D/2` of joint actuator `a` for a step `h` [N·m·s/rad]: how the
/// step's joint torque follows the relative velocity change `y − x` (module doc).
fn implicit_gain(a: &JointActuator, h: f64) -> f64 {
    BETA * h * a.stiffness + 0.5 * a.damping
}

/// The sensor low-pass `τ̇_m = ω_c (τ_s(t) − τ_m)` over one step for a spring torque rising linearly
/// from `start` to `end` [N·m], integrated exactly: `τ_m(h) = end + α (τ_m − start) − (end − start)
/// (1 − α) / (ω_c h)` with `α = e^(−ω_c h)`; `wc_h = ω_c h` (0: the filter holds).
fn low_pass_over_ramp(tau_m: f64, start: f64, end: f64, wc_h: f64) -> f64 {
    if wc_h > 1e-9 {
        let alpha = (-wc_h).exp();
        end + alpha * (tau_m - start) - (end - start) * (1.0 - alpha) / wc_h
    } else {
        tau_m
    }
}

/// Buffers of the coupling (allocated once).
#[derive(Clone, Debug)]
pub(super) struct CouplingWorkspace {
    /// The motor state at the start of the pipeline step.
    pub(super) start: ActuatorState,
    /// The motor state at an RK4 stage.
    pub(super) stage: ActuatorState,
    /// Stage derivatives `(θ̇, θ̈, τ̇_m)` of the four RK4 stages.
    pub(super) k: [[DVector<f64>; 3]; 4],
    /// Link state at the start of the physics period (the ante-impact state of a contact start).
    pub(super) q_start: DVector<f64>,
    pub(super) qd_start: DVector<f64>,
    /// Link state at the start of the pipeline step, then (explicit couplings) the mid-step average.
    pub(super) q_mid: DVector<f64>,
    pub(super) qd_mid: DVector<f64>,
    /// Joint torques τ_J.
    pub(super) tau: DVector<f64>,
    /// The link velocity read after the previous pipeline step [rad/s] (leapfrog coupling).
    pub(super) qd_prev: DVector<f64>,
    /// The link velocity at the start of the pipeline step the forces use [rad/s]: Rapier's velocity
    /// (classic coupling), or its synchronous estimate (leapfrog coupling, see [`Coupling`](super::Coupling)).
    pub(super) qd_sync: DVector<f64>,
    /// Implicit coupling: `τ₀ = K(θ − q) + D(ω − v)` of the step's start [N·m].
    pub(super) tau0: DVector<f64>,
    /// Implicit coupling: the predicted link velocity change `x` of the step [rad/s].
    pub(super) dv: DVector<f64>,
    /// Implicit coupling: the effective damping `c (1 − s) + τ_f'/2` of the step [N·m·s/rad].
    pub(super) damping: DVector<f64>,
    /// Implicit coupling with Hunt–Crossley contact: the contact normal's joint row `Jᵀ n` \[m\].
    pub(super) normal_row: DVector<f64>,
}

impl CouplingWorkspace {
    pub(super) fn new(act: &ActuatorState) -> Self {
        let n = act.theta.len();
        Self {
            start: act.clone(),
            stage: act.clone(),
            k: std::array::from_fn(|_| std::array::from_fn(|_| DVector::zeros(n))),
            q_start: DVector::zeros(n),
            qd_start: DVector::zeros(n),
            q_mid: DVector::zeros(n),
            qd_mid: DVector::zeros(n),
            tau: DVector::zeros(n),
            qd_prev: DVector::zeros(n),
            qd_sync: DVector::zeros(n),
            tau0: DVector::zeros(n),
            dv: DVector::zeros(n),
            damping: DVector::zeros(n),
            normal_row: DVector::zeros(n),
        }
    }
}

impl RapierWorld {
    /// Joint torques τ_J on the links (equal and opposite on parent and child about the world joint
    /// axis) from the motor state `self.act` and, with Hunt–Crossley, the contact force on the sphere's
    /// link. Returns the normal force applied \[N\] (0 without Hunt–Crossley or contact).
    /// With `implicit`, the torques of the implicit coupling for a step `h` (module doc); otherwise the
    /// explicit ones of the link velocity `coupling.qd_sync`.
    pub(super) fn apply_forces(&mut self, hc: bool, implicit: Option<f64>) -> f64 {
        dynamics::kinematics::forward_kinematics_unchecked(
            &self.robot.model,
            &mut self.ws.data,
            &self.q,
        );
        // the implicit coupling takes the Hunt–Crossley force into its solve
        let mut contact = None;
        let mut implicit_force = None;
        if let Some(h) = implicit {
            contact = if hc {
                self.contact_geometry_after_kinematics(true)
                    .filter(|c| c.penetration > 0.0)
            } else {
                None
            };
            implicit_force = self.implicit_joint_torques(h, contact.as_ref());
        } else {
            let qd = &self.coupling.qd_sync;
            let tau = &mut self.coupling.tau;
            link_torque(&self.robot.actuators, &self.q, qd, &self.act, tau);
            // joint friction on the link side, as in the simulator (regression: the Rapier world
            // ignored the scenario's joint friction)
            if let Some(f) = &self.env.joint_friction {
                for (i, t) in tau.iter_mut().enumerate() {
                    *t -= f.torque(i, qd[i]);
                }
            }
        }
        let model = &self.robot.model;
        let tau = &self.coupling.tau;
        let ph = &mut self.physics;
        // Rapier's mutable body access may allocate (its modified-body list): marked as Rapier's
        super::set_in_rapier_call(true);
        for h in &ph.links {
            let rb = &mut ph.bodies[*h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        // a guest robot's base may turn about the vertical: its joint axes into the world frame
        let rot = self.base.map(|b| b.rotation);
        let world = |v: Vector3<f64>| rot.map_or(v, |r| r * v);
        for (i, j) in model.joints().iter().enumerate() {
            let s = self.ws.data.motion_subspace[i];
            match j.kind {
                JointKind::Prismatic => {
                    let f = to_glam_vec(&world(s.lin * tau[i]));
                    ph.bodies[ph.links[i]].add_force(f, false);
                    if let Some(p) = j.parent {
                        ph.bodies[ph.links[p]].add_force(-f, false);
                    }
                }
                _ => {
                    let t = to_glam_vec(&world(s.ang * tau[i]));
                    ph.bodies[ph.links[i]].add_torque(t, false);
                    if let Some(p) = j.parent {
                        ph.bodies[ph.links[p]].add_torque(-t, false);
                    }
                }
            }
        }
        super::set_in_rapier_call(false);
        if !hc {
            return 0.0;
        }
        let (c, f_n, f) = match (contact, implicit_force) {
            (Some(c), Some((f_n, f))) => (c, f_n, f),
            _ if implicit.is_some() => return 0.0,
            _ => {
                let Some(c) = self.contact_geometry_after_kinematics(true) else {
                    return 0.0;
                };
                if c.penetration <= 0.0 {
                    return 0.0;
                }
                let vn = c.normal_velocity();
                let f_n = self.env.contact_law.normal_force(c.penetration, -vn);
                let f =
                    c.normal * f_n + self.env.friction.force(f_n, &(c.velocity - c.normal * vn));
                (c, f_n, f)
            }
        };
        let ph = &mut self.physics;
        super::set_in_rapier_call(true);
        ph.bodies[ph.links[c.body]].add_force_at_point(
            to_glam_vec(&f),
            to_glam_vec(&c.point),
            false,
        );
        super::set_in_rapier_call(false);
        f_n
    }

    /// The implicit coupling's link torques `τ_J − τ_f` for a step `h` into `coupling.tau`, with the
    /// predicted velocity change in `coupling.dv` and `τ₀` in `coupling.tau0` (module doc). Forward
    /// kinematics must be current at `self.q`. With a Hunt–Crossley `contact` (its point Jacobian in
    /// `ws.jac`), the normal force is taken in the same solve by backward Euler (module doc), the
    /// tangential force explicitly, and both are returned as `(f_N, force)` \[N\] (world frame), to be
    /// applied at the contact point.
    fn implicit_joint_torques(
        &mut self,
        h: f64,
        contact: Option<&EndEffectorContact>,
    ) -> Option<(f64, Vector3<f64>)> {
        let model = &self.robot.model;
        let data = &mut self.ws.data;
        crba_after_kinematics(model, data);
        // h(q, v): Coriolis, centrifugal and gravity torques into data.tau
        rnea_after_kinematics(model, data, &self.qd, None, true);
        let w = &mut self.coupling;
        let friction = self.env.joint_friction.as_ref();
        data.chol.copy_from(&data.mass_matrix);
        for (i, a) in self.robot.actuators.joints.iter().enumerate() {
            let (v, omega) = (self.qd[i], self.act.theta_dot[i]);
            let c = implicit_gain(a, h);
            let s = h * c / (a.motor_inertia + h * c);
            let tau0 = a.spring_torque(self.act.theta[i], self.q[i]) + a.damping * (omega - v);
            let (f0, g) = friction.map_or((0.0, 0.0), |f| {
                (f.torque(i, v), 0.5 * f.slope(i, v).max(0.0))
            });
            w.tau0[i] = tau0;
            // τ̂ − τ_f(v) − h(q, v), and the effective damping c (1 − s) + τ_f'/2
            w.tau[i] = tau0 + s * (self.act.tau_act[i] - tau0) - f0;
            w.dv[i] = h * (w.tau[i] - data.tau[i]);
            w.damping[i] = c * (1.0 - s) + g;
            data.chol[(i, i)] += h * w.damping[i];
        }
        // the contact's normal row w = Jᵀ n: f_N ≈ f₀ + h k δ̇ − (h k + d) wᵀ x (backward Euler)
        let n = w.dv.len();
        let normal_terms = contact.map(|c| {
            normal_row(&self.ws.jac, &c.normal, w.normal_row.as_mut_slice());
            let vn = c.normal_velocity();
            let (f0, k, d) = self
                .env
                .contact_law
                .force_and_derivatives(c.penetration, -vn);
            let base = f0 - h * k * vn;
            let gain = h * k + d;
            for j in 0..n {
                let wj = w.normal_row[j];
                w.dv[j] += h * wj * base;
                for l in 0..n {
                    data.chol[(j, l)] += h * gain * wj * w.normal_row[l];
                }
            }
            (c, base, gain)
        });
        if cholesky::factor_in_place(&mut data.chol) {
            cholesky::solve_in_place(&data.chol, &mut w.dv);
        } else {
            // not positive definite (cannot happen for a valid model): no velocity-change terms
            w.dv.fill(0.0);
        }
        for i in 0..w.tau.len() {
            w.tau[i] -= w.damping[i] * w.dv[i];
        }
        normal_terms.map(|(c, base, gain)| {
            let f_n = (base - gain * w.normal_row.dot(&w.dv)).max(0.0);
            // the regularised Coulomb force stays explicit, at the step's slip (its rate μ f_N / v_s
            // is in the contact sub-step count)
            let vn = c.normal_velocity();
            let f_t = self.env.friction.force(f_n, &(c.velocity - c.normal * vn));
            (f_n, c.normal * f_n + f_t)
        })
    }

    /// The implicit coupling's motor step after Rapier's step `h` (module doc): the motor row with the
    /// link velocity change Rapier produced (`self.qd − coupling.qd_prev`), semi-implicit Euler for
    /// `(θ, ω)`, and the sensor low-pass integrated exactly for a spring torque linear over the step.
    /// `coupling.q_mid` holds the link positions of the step's start.
    pub(super) fn advance_motors_implicit(&mut self, h: f64) {
        let w = &self.coupling;
        let s = &mut self.act;
        for (i, a) in self.robot.actuators.joints.iter().enumerate() {
            let c = implicit_gain(a, h);
            let x = self.qd[i] - w.qd_prev[i];
            let y = h * (s.tau_act[i] - w.tau0[i] + c * x) / (a.motor_inertia + h * c);
            let spring_start = a.spring_torque(s.theta[i], w.q_mid[i]);
            s.theta_dot[i] += y;
            s.theta[i] += h * s.theta_dot[i];
            let spring_end = a.spring_torque(s.theta[i], self.q[i]);
            let wc_h = a.sensor_rate(1.0, 0.0) * h;
            s.tau_measured[i] =
                low_pass_over_ramp(s.tau_measured[i], spring_start, spring_end, wc_h);
        }
    }

    /// Integrate the motor state `(θ, θ̇, τ_m)` over `h` with the link state held at the mid-step
    /// values in `coupling.q_mid`, `coupling.qd_mid` (eq 3 + sensor low-pass), by RK4, in place.
    pub(super) fn advance_motors(&mut self, h: f64) {
        let p = &self.robot.actuators;
        let w = &mut self.coupling;
        w.start.copy_from(&self.act);
        w.stage.copy_from(&self.act);
        for stage in 0..4 {
            let c = [0.0, 0.5, 0.5, 1.0][stage] * h;
            if stage > 0 {
                let (done, rest) = w.k.split_at_mut(stage);
                let prev = &done[stage - 1];
                w.stage.theta.copy_from(&w.start.theta);
                w.stage.theta.axpy(c, &prev[0], 1.0);
                w.stage.theta_dot.copy_from(&w.start.theta_dot);
                w.stage.theta_dot.axpy(c, &prev[1], 1.0);
                w.stage.tau_measured.copy_from(&w.start.tau_measured);
                w.stage.tau_measured.axpy(c, &prev[2], 1.0);
                let [d_theta, d_theta_dot, d_tau_m] = &mut rest[0];
                d_theta.copy_from(&w.stage.theta_dot);
                motor_derivatives(p, &w.q_mid, &w.qd_mid, &w.stage, d_theta_dot, d_tau_m);
            } else {
                let [d_theta, d_theta_dot, d_tau_m] = &mut w.k[0];
                d_theta.copy_from(&w.stage.theta_dot);
                motor_derivatives(p, &w.q_mid, &w.qd_mid, &w.stage, d_theta_dot, d_tau_m);
            }
        }
        let k = &w.k;
        for (x, i) in [
            (&mut self.act.theta, 0usize),
            (&mut self.act.theta_dot, 1),
            (&mut self.act.tau_measured, 2),
        ] {
            x.axpy(h / 6.0, &k[0][i], 1.0);
            x.axpy(h / 3.0, &k[1][i], 1.0);
            x.axpy(h / 3.0, &k[2][i], 1.0);
            x.axpy(h / 6.0, &k[3][i], 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::low_pass_over_ramp;

    /// The exact low-pass step against RK4 with 10 000 sub-steps of the same ODE, for slow, matched and
    /// fast filters (ω_c h = 0.05, 1, 20), and the limits: a constant input is approached as
    /// `e^(−ω_c h)`, and ω_c = 0 holds the state.
    #[test]
    fn the_low_pass_step_is_exact_for_a_linear_ramp() {
        for wc_h in [0.05, 1.0, 20.0] {
            let (tau_m, a, b) = (3.0, -2.0, 5.0);
            let f = |t: f64, y: f64| wc_h * (a + (b - a) * t - y);
            let (mut y, n) = (tau_m, 10_000);
            let dt = 1.0 / n as f64;
            for k in 0..n {
                let t = k as f64 * dt;
                let k1 = f(t, y);
                let k2 = f(t + dt / 2.0, y + dt / 2.0 * k1);
                let k3 = f(t + dt / 2.0, y + dt / 2.0 * k2);
                let k4 = f(t + dt, y + dt * k3);
                y += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            let exact = low_pass_over_ramp(tau_m, a, b, wc_h);
            assert!((exact - y).abs() < 1e-10, "ω_c h = {wc_h}: {exact} vs {y}");
            let constant = low_pass_over_ramp(tau_m, a, a, wc_h);
            assert!((constant - (a + (tau_m - a) * (-wc_h).exp())).abs() < 1e-12);
        }
        assert_eq!(low_pass_over_ramp(3.0, -2.0, 5.0, 0.0), 3.0);
    }
}
