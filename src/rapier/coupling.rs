//! The series-elastic coupling of the Rapier world: the joint torques `τ_J = K(θ − q) + D(θ̇ − q̇)`
//! (eq 2), less the joint friction, applied to the links as equal and opposite torques (forces for prismatic joints) about the
//! world joint axis, the Hunt–Crossley contact force (eq 6) when Rapier's contact is replaced, and the
//! motor side `(θ, θ̇, τ_m)` (eq 3 and the sensor low-pass) integrated by RK4 against the mid-step
//! link state, with the simulator's functions. No allocation per step.

use super::RapierWorld;
use crate::actuation::{ActuatorState, link_torque, motor_derivatives};
use crate::convert::to_glam_vec;
use crate::dynamics;
use crate::model::JointKind;
use nalgebra::DVector;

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
    /// Link state at the start of the pipeline step, then the mid-step average.
    pub(super) q_mid: DVector<f64>,
    pub(super) qd_mid: DVector<f64>,
    /// Joint torques τ_J.
    pub(super) tau: DVector<f64>,
    /// The link velocity read after the previous pipeline step [rad/s] (leapfrog coupling).
    pub(super) qd_prev: DVector<f64>,
    /// The link velocity at the start of the pipeline step the forces use [rad/s]: Rapier's velocity
    /// (classic coupling), or its synchronous estimate (leapfrog coupling, see [`Coupling`](super::Coupling)).
    pub(super) qd_sync: DVector<f64>,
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
        }
    }
}

impl RapierWorld {
    /// Joint torques τ_J on the links (equal and opposite on parent and child about the world joint
    /// axis) from the motor state `self.act` and, with Hunt–Crossley, the contact force on the sphere's
    /// link. Returns the normal force applied \[N\] (0 without Hunt–Crossley or contact).
    pub(super) fn apply_forces(&mut self, hc: bool) -> f64 {
        let model = &self.robot.model;
        let qd = &self.coupling.qd_sync;
        let tau = &mut self.coupling.tau;
        link_torque(&self.robot.actuators, &self.q, qd, &self.act, tau);
        // joint friction on the link side, as in the simulator (regression: the Rapier world ignored
        // the scenario's joint friction)
        if let Some(f) = &self.env.joint_friction {
            for (i, t) in tau.iter_mut().enumerate() {
                *t -= f.torque(i, qd[i]);
            }
        }
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut self.ws.data, &self.q);
        let ph = &mut self.physics;
        // Rapier's mutable body access may allocate (its modified-body list): marked as Rapier's
        super::set_in_rapier_call(true);
        for h in &ph.links {
            let rb = &mut ph.bodies[*h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (i, j) in model.joints().iter().enumerate() {
            let s = self.ws.data.motion_subspace[i];
            match j.kind {
                JointKind::Prismatic => {
                    let f = to_glam_vec(&(s.lin * tau[i]));
                    ph.bodies[ph.links[i]].add_force(f, false);
                    if let Some(p) = j.parent {
                        ph.bodies[ph.links[p]].add_force(-f, false);
                    }
                }
                _ => {
                    let t = to_glam_vec(&(s.ang * tau[i]));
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
        let Some(c) = self.contact_geometry_with(true) else {
            return 0.0;
        };
        if c.penetration <= 0.0 {
            return 0.0;
        }
        let vn = c.normal_velocity();
        let f_n = self.env.contact_law.normal_force(c.penetration, -vn);
        let f = c.normal * f_n + self.env.friction.force(f_n, &(c.velocity - c.normal * vn));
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
