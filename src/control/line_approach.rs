//! The planar study's controller (Sec. III): track a straight line of the end-effector tip in the
//! vertical x-z plane, approach angle `α` below the horizontal, speed `v`, towards a point `depth`
//! below the surface, while holding the tip orientation `φ = q₁ + q₂ + q₃` (planar 3-DoF robots only).
//!
//! Reference: `p_d(t) = p₀ + d s(t)`, `d = (cos α, 0, −sin α)`, speed ramping smoothly
//! `ṡ = v (1 − cos(π t / T_a)) / 2` over `T_a`, then constant, and held once the end point is reached.
//! Task-space inverse dynamics on the rigid model (8) with `M_θ = M + B_θ`:
//! `ẍ_c = ẍ_d + K_d (ẋ_d − ẋ) + K_p (x_d − x)`, `q̈_c = J_task⁻¹ (ẍ_c − J̇ q̇)`, `u = M_θ q̈_c + h(q, q̇)`.

use super::ControlError;
use crate::actuation::InertiaVariant;
use crate::contact::point_velocity;
use crate::dynamics::{self, Data};
use crate::robot::Robot;
use nalgebra::{DVector, Matrix3, Vector3};

/// What the controller does once the tip has hit the surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AfterImpact {
    /// Keep tracking the reference into the surface (the paper's QP controller).
    #[default]
    Track,
    /// Switch to gravity compensation `u = g(q)` (the experiments' controller after the push).
    Gravity,
}

/// Straight-line approach controller.
#[derive(Clone, Debug)]
pub struct LineApproach {
    /// Start of the line: the tip at t = 0 (world) \[m\].
    pub start: Vector3<f64>,
    /// Unit direction of motion (world).
    pub direction: Vector3<f64>,
    /// Cruise speed [m/s].
    pub speed: f64,
    /// Speed ramp duration `T_a` \[s\].
    pub ramp_time: f64,
    /// Path length to the end point \[m\].
    pub length: f64,
    /// Orientation to hold, `q₁ + q₂ + q₃` at t = 0 \[rad\].
    pub orientation: f64,
    /// Position gain `K_p` [1/s²].
    pub kp: f64,
    /// Velocity gain `K_d` [1/s].
    pub kd: f64,
    /// Behaviour after the impact.
    pub after_impact: AfterImpact,
    /// Motor inertia added to `M` in the controller's internal model; default `M + B_θ`.
    pub model_inertia: InertiaVariant,
    data: Data,
}

impl LineApproach {
    /// A controller starting from configuration `q0`, moving along `direction` (unit, world) at `speed`
    /// for a path of `length`, with ramp `ramp_time` and gains `kp`, `kd`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        robot: &Robot,
        q0: &DVector<f64>,
        direction: Vector3<f64>,
        speed: f64,
        ramp_time: f64,
        length: f64,
        kp: f64,
        kd: f64,
        after_impact: AfterImpact,
    ) -> Result<Self, ControlError> {
        if robot.model.nv() != 3 {
            return Err(ControlError::NotPlanar {
                joints: robot.model.nv(),
            });
        }
        let mut data = Data::new(&robot.model);
        dynamics::forward_kinematics(&robot.model, &mut data, q0)?;
        let start = dynamics::frame_pose(&robot.model, &data, robot.contact.frame)
            .translation
            .vector;
        Ok(Self {
            start,
            direction: direction.normalize(),
            speed,
            ramp_time,
            length,
            orientation: q0.iter().sum(),
            kp,
            kd,
            after_impact,
            model_inertia: InertiaVariant::MotorTheta,
            data,
        })
    }

    /// Path coordinate, speed and acceleration of the reference at time `t`.
    pub fn reference(&self, t: f64) -> (f64, f64, f64) {
        let (v, ta) = (self.speed, self.ramp_time);
        let (s, sd, sdd) = if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t < ta {
            let w = std::f64::consts::PI / ta;
            (
                0.5 * v * (t - (w * t).sin() / w),
                0.5 * v * (1.0 - (w * t).cos()),
                0.5 * v * w * (w * t).sin(),
            )
        } else {
            (0.5 * v * ta + v * (t - ta), v, 0.0)
        };
        if s >= self.length {
            (self.length, 0.0, 0.0)
        } else {
            (s, sd, sdd)
        }
    }

    pub(crate) fn torque(
        &mut self,
        robot: &Robot,
        t: f64,
        q: &DVector<f64>,
        qdot: &DVector<f64>,
        impact_time: Option<f64>,
        u: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        let model = &robot.model;
        if model.nv() != 3 || q.len() != 3 || qdot.len() != 3 || u.len() != 3 {
            return Err(ControlError::NotPlanar { joints: model.nv() });
        }
        if impact_time.is_some() && self.after_impact == AfterImpact::Gravity {
            u.copy_from(dynamics::gravity_torques(model, &mut self.data, q)?);
            return Ok(());
        }
        let frame = robot.contact.frame;
        let (bias_lin, _) =
            dynamics::frame_bias_acceleration(model, &mut self.data, q, qdot, frame)?;
        let x = dynamics::frame_pose(model, &self.data, frame)
            .translation
            .vector;
        let jac = dynamics::frame_jacobian(model, &mut self.data, frame);
        // tip x, tip z rows and the tip velocity, copied to the stack (no allocation at 1 kHz)
        let jt_xz = [
            [jac[(0, 0)], jac[(0, 1)], jac[(0, 2)]],
            [jac[(2, 0)], jac[(2, 1)], jac[(2, 2)]],
        ];
        let v = point_velocity(jac, qdot);
        let (s, sd, sdd) = self.reference(t);
        let (xd, vd, ad) = (
            self.start + self.direction * s,
            self.direction * sd,
            self.direction * sdd,
        );
        let a_cmd = ad + (vd - v) * self.kd + (xd - x) * self.kp;
        let phi: f64 = q.iter().sum();
        let phid: f64 = qdot.iter().sum();
        let phi_cmd = -self.kd * phid + self.kp * (self.orientation - phi);
        // tasks: tip x, tip z, orientation φ
        let jt = Matrix3::new(
            jt_xz[0][0],
            jt_xz[0][1],
            jt_xz[0][2],
            jt_xz[1][0],
            jt_xz[1][1],
            jt_xz[1][2],
            1.0,
            1.0,
            1.0,
        );
        let rhs = Vector3::new(a_cmd.x - bias_lin.x, a_cmd.z - bias_lin.z, phi_cmd);
        let qdd = jt
            .lu()
            .solve(&rhs)
            .filter(|x| x.iter().all(|v| v.is_finite()))
            .ok_or(ControlError::SingularTask { time: t })?;
        // u = (M + B) q̈_c + h(q, q̇), B = B_θ by default
        let h = dynamics::bias_forces(model, &mut self.data, q, qdot)?;
        let h = Vector3::new(h[0], h[1], h[2]);
        let m = dynamics::crba(model, &mut self.data, q)?;
        for i in 0..3 {
            let b = robot.actuators.joints[i].inertia_of(self.model_inertia);
            u[i] = h[i] + b * qdd[i] + (0..3).map(|j| m[(i, j)] * qdd[j]).sum::<f64>();
        }
        Ok(())
    }
}
