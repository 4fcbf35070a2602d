//! The rigid-joint robot model (8) as a simulator: the link dynamics with the inertia of one variant,
//!
//! `(M(q) + B) q̈ + c(q, q̇) + g(q) = u − τ_f(q̇)`,   `B ∈ {0, B_ρ, B_θ}` (eq 8 has `B_θ`),
//!
//! integrated by RK4 at the base step `dt` with the controller's command `u` held at the control rate
//! (as in the flexible simulator), and the impact map (9)–(16) with the same `M + B` applied when the
//! sphere touches the plate while approaching it. This is Fig. 3's "rigid-joint robot with different
//! inertia matrices used in the impact map".
//!
//! **Contact after the impact** (an assumption of this simulator, not of the paper): time stepping in
//! the sense of Moreau. After every step in which the sphere touches the plate and moves into it, the
//! impact map is applied again, so the sphere stays on the plate with `J_N q̇ = 0` for as long as the
//! dynamics press it on, and leaves when they pull it off. The tangential law is
//! [`FrictionLaw::Coulomb`] with the plate's μ (consistent sticking or sliding). Penetration drift is
//! `O(dt²)` per step and not corrected.

use super::{Environment, SimError, SimSettings};
use crate::contact::end_effector_contact;
use crate::control::Controller;
use crate::dynamics::{self, Data, cholesky};
use crate::predictor::{
    Contact, FrictionLaw, InertiaVariant, Outcome, PredictorData, PredictorSettings, predict,
};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Unit};

/// The first impact of a rigid run.
#[derive(Clone, Debug)]
pub struct RigidImpact {
    /// Time \[s\].
    pub time: f64,
    /// Configuration \[rad\].
    pub q: DVector<f64>,
    /// Ante-impact velocity [rad/s].
    pub qdot_minus: DVector<f64>,
    /// Post-impact velocity of the map [rad/s].
    pub qdot_plus: DVector<f64>,
    /// `J_N q̇⁺` [m/s] (0 for the inelastic map, eq 14).
    pub normal_velocity_plus: f64,
    /// Normal impulse `Λ_N` [N·s].
    pub impulse_normal: f64,
}

/// RK4 stage buffers of the rigid simulator (allocated once).
#[derive(Default)]
struct Rk4Stages {
    q0: DVector<f64>,
    v0: DVector<f64>,
    qk: DVector<f64>,
    vk: DVector<f64>,
    v: [DVector<f64>; 4],
    a: [DVector<f64>; 4],
}

impl Rk4Stages {
    fn new(n: usize) -> Self {
        let z = || DVector::zeros(n);
        Self {
            q0: z(),
            v0: z(),
            qk: z(),
            vk: z(),
            v: std::array::from_fn(|_| z()),
            a: std::array::from_fn(|_| z()),
        }
    }
}

/// A rigid-joint simulation (model 8) against one plate.
pub struct RigidSimulator {
    robot: Robot,
    env: Environment,
    settings: SimSettings,
    controller: Controller,
    inertia: InertiaVariant,
    b: DVector<f64>,
    q: DVector<f64>,
    qd: DVector<f64>,
    u: DVector<f64>,
    step: u64,
    control_every: u64,
    record_every: u64,
    impact: Option<RigidImpact>,
    data: Data,
    pdata: PredictorData,
    jac: DMatrix<f64>,
    m: DMatrix<f64>,
    rhs: DVector<f64>,
    stages: Rk4Stages,
    /// Recorded `(t, q, q̇)` at the record rate.
    samples: Vec<(f64, DVector<f64>, DVector<f64>)>,
}

impl RigidSimulator {
    /// A rigid simulation of `robot` with the inertia `variant` in both the dynamics and the impact map.
    pub fn new(
        robot: Robot,
        env: Environment,
        mut controller: Controller,
        inertia: InertiaVariant,
        q0: DVector<f64>,
        qdot0: DVector<f64>,
        settings: SimSettings,
    ) -> Result<Self, SimError> {
        let model = &robot.model;
        let n = model.nv();
        super::simulator::check_start(&robot, &env, &q0, &qdot0, &settings)?;
        let b = match inertia {
            InertiaVariant::Link => DVector::zeros(n),
            InertiaVariant::MotorRho => robot.actuators.b_rho(),
            InertiaVariant::MotorTheta => robot.actuators.b_theta(),
        };
        let mut u = DVector::zeros(n);
        controller.torque(&robot, 0.0, &q0, &qdot0, None, &mut u)?;
        let pdata = PredictorData::new(&robot).map_err(|e| SimError::ImpactMap {
            time: 0.0,
            message: e.to_string(),
        })?;
        Ok(Self {
            control_every: super::schedule::period_steps(
                settings.control_hz,
                settings.dt,
                "control",
            )?,
            record_every: super::schedule::period_steps(settings.record_hz, settings.dt, "record")?,
            data: Data::new(model),
            jac: DMatrix::zeros(6, n),
            m: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
            stages: Rk4Stages::new(n),
            pdata,
            b,
            q: q0,
            qd: qdot0,
            u,
            step: 0,
            impact: None,
            samples: Vec::new(),
            robot,
            env,
            settings,
            controller,
            inertia,
        })
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.step as f64 * self.settings.dt
    }
    /// Link positions \[rad\].
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }
    /// Link velocities [rad/s].
    pub fn qdot(&self) -> &DVector<f64> {
        &self.qd
    }
    /// The inertia variant.
    pub fn inertia(&self) -> InertiaVariant {
        self.inertia
    }
    /// The first impact, once it happened.
    pub fn impact(&self) -> Option<&RigidImpact> {
        self.impact.as_ref()
    }
    /// `(t, q, q̇)` at the record rate.
    pub fn samples(&self) -> &[(f64, DVector<f64>, DVector<f64>)] {
        &self.samples
    }

    /// `q̈` of model (8) at `(q, q̇)` with the held command.
    fn acceleration(
        &mut self,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        out: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        let model = &self.robot.model;
        // one kinematics pass for both M and h (q, q̇ are the integrator's, finite by the step checks)
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut self.data, q);
        crate::dynamics::crba::crba_after_kinematics(model, &mut self.data);
        crate::dynamics::rnea::rnea_after_kinematics(model, &mut self.data, qd, None, true);
        self.m.copy_from(&self.data.mass_matrix);
        for i in 0..model.nv() {
            self.m[(i, i)] += self.b[i];
        }
        self.rhs.copy_from(&self.u);
        self.rhs -= &self.data.tau;
        if let Some(f) = &self.env.joint_friction {
            for j in 0..model.nv() {
                self.rhs[j] -= f.torque(j, qd[j]);
            }
        }
        if !cholesky::factor_in_place(&mut self.m) {
            return Err(SimError::MassMatrix { time: self.time() });
        }
        cholesky::solve_in_place(&self.m, &mut self.rhs);
        out.copy_from(&self.rhs);
        Ok(())
    }

    /// One classical RK4 step of `dt` on `(q, q̇)`, in the preallocated stage buffers.
    fn rk4(&mut self) -> Result<(), SimError> {
        let dt = self.settings.dt;
        let mut st = std::mem::take(&mut self.stages);
        st.q0.copy_from(&self.q);
        st.v0.copy_from(&self.qd);
        for (k, c) in [0.0, 0.5, 0.5, 1.0].into_iter().enumerate() {
            st.qk.copy_from(&st.q0);
            st.vk.copy_from(&st.v0);
            if k > 0 {
                st.qk.axpy(c * dt, &st.v[k - 1], 1.0);
                st.vk.axpy(c * dt, &st.a[k - 1], 1.0);
            }
            let r = self.acceleration(&st.qk, &st.vk, &mut st.a[k]);
            st.v[k].copy_from(&st.vk);
            if let Err(e) = r {
                self.stages = st;
                return Err(e);
            }
        }
        for k in 0..4 {
            let w = if k == 0 || k == 3 { dt / 6.0 } else { dt / 3.0 };
            self.q.axpy(w, &st.v[k], 1.0);
            self.qd.axpy(w, &st.a[k], 1.0);
        }
        self.stages = st;
        Ok(())
    }

    /// The contact step: if the sphere touches the plate and moves into it, apply the impact map.
    fn contact(&mut self) -> Result<(), SimError> {
        let model = &self.robot.model;
        dynamics::forward_kinematics(model, &mut self.data, &self.q)?;
        let Some(c) = end_effector_contact(
            &self.robot,
            &self.env.plate,
            &self.data,
            &self.qd,
            0.0,
            &mut self.jac,
        ) else {
            return Ok(());
        };
        if c.velocity.dot(&c.normal) >= 0.0 {
            return Ok(());
        }
        let contact = Contact::end_effector(&self.robot, Unit::new_normalize(c.normal));
        let settings = PredictorSettings {
            inertia: self.inertia,
            mu: self.env.friction.mu,
            friction_law: FrictionLaw::Coulomb,
            ..Default::default()
        };
        let qd_minus = self.qd.clone();
        let time = self.time();
        let p = predict(
            model,
            &mut self.pdata,
            &self.q,
            &qd_minus,
            &contact,
            &settings,
        )
        .map_err(|e| SimError::ImpactMap {
            time,
            message: e.to_string(),
        })?;
        if p.outcome != Outcome::Impact {
            return Ok(());
        }
        self.qd.copy_from(&p.qdot_plus);
        if self.impact.is_none() {
            self.impact = Some(RigidImpact {
                time,
                q: self.q.clone(),
                qdot_minus: qd_minus,
                normal_velocity_plus: p.contact_velocity_plus.dot(&c.normal),
                qdot_plus: p.qdot_plus.clone(),
                impulse_normal: p.impulse_normal,
            });
        }
        Ok(())
    }

    /// Run to `t_end` \[s\] (finite).
    pub fn run(&mut self, t_end: f64) -> Result<(), SimError> {
        if !t_end.is_finite() {
            return Err(SimError::BadSetting {
                setting: "t_end",
                value: t_end,
                expected: "must be finite",
            });
        }
        let steps_f = (t_end / self.settings.dt - 1e-9).ceil().max(0.0);
        if steps_f - self.step as f64 > self.settings.max_steps as f64 {
            return Err(SimError::TooManySteps {
                t_end,
                steps: steps_f - self.step as f64,
                step_s: self.settings.dt,
                max_steps: self.settings.max_steps,
            });
        }
        let steps = steps_f as u64;
        while self.step < steps {
            if self.step.is_multiple_of(self.record_every) {
                self.samples
                    .push((self.time(), self.q.clone(), self.qd.clone()));
            }
            if self.step.is_multiple_of(self.control_every) {
                let t = self.time();
                let impact = self.impact.as_ref().map(|i| i.time);
                self.controller
                    .torque(&self.robot, t, &self.q, &self.qd, impact, &mut self.u)?;
            }
            self.rk4()?;
            self.step += 1;
            if let Some(j) =
                (0..self.q.len()).find(|&j| !(self.q[j].is_finite() && self.qd[j].is_finite()))
            {
                return Err(SimError::NonFinite {
                    time: self.time(),
                    quantity: format!("q[{j}] or qdot[{j}]"),
                });
            }
            self.contact()?;
            let v = self.qd.amax();
            if v > self.settings.max_speed {
                return Err(SimError::Diverged {
                    time: self.time(),
                    quantity: "|qdot|".into(),
                    value: v,
                    bound: self.settings.max_speed,
                });
            }
        }
        Ok(())
    }
}
