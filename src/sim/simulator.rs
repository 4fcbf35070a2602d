//! The [`Simulator`]: state, workspace and the RK4 step (see the module docs for the scheme).

use super::Recording;
use crate::actuation::{ActuatorState, link_torque, motor_derivatives, torque_loop_update};
use crate::contact::{HuntCrossley, Plate, RegularizedCoulomb};
use crate::control::Controller;
use crate::dynamics::{self, Data, InputError, cholesky, frame_pose, point_jacobian};
use crate::model::Robot;
use nalgebra::{DMatrix, DVector, Vector3};

/// Integration and sampling settings. `Default`: dt 5e-5 s, 4 contact sub-steps, 1 kHz control and
/// recording, divergence bound 100 rad/s.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimSettings {
    /// Base RK4 step [s]; must divide the torque-loop, control and record periods. Default 5e-5.
    pub dt: f64,
    /// RK4 sub-steps per base step while in (or about to be in) contact; default 4.
    pub contact_substeps: usize,
    /// High-level control rate [Hz]; default 1000.
    pub control_hz: f64,
    /// Recording rate [Hz]; default 1000.
    pub record_hz: f64,
    /// A link or motor speed above this [rad/s] is a divergence; default 100.
    pub max_speed: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            dt: 5e-5,
            contact_substeps: 4,
            control_hz: 1000.0,
            record_hz: 1000.0,
            max_speed: 100.0,
        }
    }
}

/// Optional joint friction on the link side (off by default): `τ_f = f_v q̇ + f_c tanh(q̇ / ω_s)`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFriction {
    /// Viscous coefficients `f_v` [N·m·s/rad], one per joint.
    pub viscous: Vec<f64>,
    /// Coulomb levels `f_c` [N·m], one per joint.
    pub coulomb: Vec<f64>,
    /// Regularisation speed `ω_s` [rad/s] (> 0); e.g. 0.01.
    pub coulomb_speed: f64,
}

/// What the robot hits.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// The plate.
    pub plate: Plate,
    /// Normal contact law, eq (6).
    pub contact_law: HuntCrossley,
    /// Tangential friction.
    pub friction: RegularizedCoulomb,
    /// Joint friction (None: off).
    pub joint_friction: Option<JointFriction>,
}

/// Why [`Simulator::advance`] returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// The requested end time was reached.
    Reached,
    /// The sphere touched the plate during the last step (time: end of that step) [s].
    ContactStarted(f64),
    /// The sphere left the plate during the last step [s].
    ContactEnded(f64),
}

/// A simulation that cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// NaN or infinity in the state.
    #[error("t = {time:.6} s: {quantity} is not finite")]
    NonFinite {
        /// Simulated time [s].
        time: f64,
        /// The quantity, e.g. `qdot[3]`.
        quantity: String,
    },
    /// A speed above the divergence bound (energy blow-up: the step is too large for the contact).
    #[error(
        "t = {time:.6} s: {quantity} = {value:.3e} exceeds {bound} (energy blow-up; reduce dt or raise contact_substeps)"
    )]
    Diverged {
        /// Simulated time [s].
        time: f64,
        /// The quantity.
        quantity: String,
        /// Its value.
        value: f64,
        /// The bound.
        bound: f64,
    },
    /// Rates that do not fit the base step, or bad vectors.
    #[error("simulation settings: {0}")]
    Settings(String),
    /// A controller input error.
    #[error(transparent)]
    Input(#[from] InputError),
}

/// Preallocated buffers of the derivative evaluation.
#[derive(Clone, Debug)]
struct Workspace {
    data: Data,
    jac: DMatrix<f64>,
    act: ActuatorState,
    q: DVector<f64>,
    qd: DVector<f64>,
    prev_q: DVector<f64>,
    prev_qd: DVector<f64>,
    tau: DVector<f64>,
    thdd: DVector<f64>,
    tmd: DVector<f64>,
    k: [DVector<f64>; 4],
    y0: DVector<f64>,
    ytmp: DVector<f64>,
}

/// Contact quantities of one derivative evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct ContactEval {
    penetration: f64,
    normal_force: f64,
}

/// A flexible-joint robot simulation against one plate.
#[derive(Clone)]
pub struct Simulator {
    robot: Robot,
    env: Environment,
    settings: SimSettings,
    controller: Controller,
    /// y = (q, q̇, θ, θ̇, τ_m), 5n.
    y: DVector<f64>,
    /// Held actuation torque τ_act and command u.
    tau_act: DVector<f64>,
    u: DVector<f64>,
    step: u64,
    loop_every: u64,
    control_every: u64,
    record_every: u64,
    in_contact: bool,
    impact_time: Option<f64>,
    pre_impact: Option<(DVector<f64>, DVector<f64>)>,
    last_contact: ContactEval,
    /// Gap [m] and closing speed [m/s] at the current state (None: more than 5 cm away).
    gap: Option<(f64, f64)>,
    peak_penetration: f64,
    peak_normal_force: f64,
    ws: Workspace,
    recording: Recording,
}

fn period_steps(rate_hz: f64, dt: f64, what: &str) -> Result<u64, SimError> {
    let k = (1.0 / (rate_hz * dt)).round();
    if !k.is_finite() || k < 1.0 || ((k * dt * rate_hz) - 1.0).abs() > 1e-9 {
        return Err(SimError::Settings(format!(
            "{what} period 1/{rate_hz} s is not a whole number of base steps dt = {dt} s"
        )));
    }
    Ok(k as u64)
}

impl Simulator {
    /// A simulation starting at rest-consistent actuator state: the motors are placed so that the
    /// springs carry the controller's first command (`θ = q + u/k`, `τ_m = τ_act = u`).
    pub fn new(
        robot: Robot,
        env: Environment,
        mut controller: Controller,
        q0: DVector<f64>,
        qdot0: DVector<f64>,
        settings: SimSettings,
    ) -> Result<Self, SimError> {
        let model = &robot.model;
        let n = model.nv();
        dynamics::check_vector(model, "q0", &q0)?;
        dynamics::check_vector(model, "qdot0", &qdot0)?;
        if !(settings.dt.is_finite() && settings.dt > 0.0) || settings.contact_substeps == 0 {
            return Err(SimError::Settings(format!(
                "dt = {} must be > 0 and contact_substeps >= 1",
                settings.dt
            )));
        }
        let loop_hz = robot.actuators.joints[0].torque_loop_hz;
        if robot
            .actuators
            .joints
            .iter()
            .any(|a| a.torque_loop_hz != loop_hz)
        {
            return Err(SimError::Settings(
                "all joints must share one torque-loop rate".into(),
            ));
        }
        let loop_every = period_steps(loop_hz, settings.dt, "torque-loop")?;
        let control_every = period_steps(settings.control_hz, settings.dt, "control")?;
        let record_every = period_steps(settings.record_hz, settings.dt, "record")?;
        if let Some(f) = &env.joint_friction
            && (f.viscous.len() != n
                || f.coulomb.len() != n
                || !f.coulomb_speed.is_finite()
                || f.coulomb_speed <= 0.0)
        {
            return Err(SimError::Settings(format!(
                "joint_friction needs {n} viscous and coulomb values and coulomb_speed > 0"
            )));
        }
        let mut u = DVector::zeros(n);
        controller.torque(&robot, 0.0, &q0, &qdot0, None, &mut u)?;
        let act = ActuatorState::at_equilibrium(&robot.actuators, &q0, &qdot0, &u);
        let mut y = DVector::zeros(5 * n);
        y.rows_mut(0, n).copy_from(&q0);
        y.rows_mut(n, n).copy_from(&qdot0);
        y.rows_mut(2 * n, n).copy_from(&act.theta);
        y.rows_mut(3 * n, n).copy_from(&act.theta_dot);
        y.rows_mut(4 * n, n).copy_from(&act.tau_measured);
        let ws = Workspace {
            data: Data::new(model),
            jac: DMatrix::zeros(6, n),
            act: act.clone(),
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            prev_q: DVector::zeros(n),
            prev_qd: DVector::zeros(n),
            tau: DVector::zeros(n),
            thdd: DVector::zeros(n),
            tmd: DVector::zeros(n),
            k: std::array::from_fn(|_| DVector::zeros(5 * n)),
            y0: DVector::zeros(5 * n),
            ytmp: DVector::zeros(5 * n),
        };
        let mut sim = Self {
            env,
            settings,
            controller,
            y,
            tau_act: act.tau_act.clone(),
            u,
            step: 0,
            loop_every,
            control_every,
            record_every,
            in_contact: false,
            impact_time: None,
            pre_impact: None,
            last_contact: ContactEval::default(),
            gap: None,
            peak_penetration: f64::NEG_INFINITY,
            peak_normal_force: 0.0,
            ws,
            recording: Recording::new(n),
            robot,
        };
        sim.load_actuator_state();
        sim.last_contact = sim.measure_contact();
        sim.in_contact = sim.last_contact.penetration > 0.0;
        Ok(sim)
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    /// The environment.
    pub fn environment(&self) -> &Environment {
        &self.env
    }
    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.step as f64 * self.settings.dt
    }
    /// Link positions [rad].
    pub fn q(&self) -> DVector<f64> {
        self.y.rows(0, self.robot.model.nv()).into_owned()
    }
    /// Link velocities [rad/s].
    pub fn qdot(&self) -> DVector<f64> {
        let n = self.robot.model.nv();
        self.y.rows(n, n).into_owned()
    }
    /// Motor positions θ [rad].
    pub fn theta(&self) -> DVector<f64> {
        let n = self.robot.model.nv();
        self.y.rows(2 * n, n).into_owned()
    }
    /// Motor velocities θ̇ [rad/s].
    pub fn theta_dot(&self) -> DVector<f64> {
        let n = self.robot.model.nv();
        self.y.rows(3 * n, n).into_owned()
    }
    /// Time of the first contact, once it happened [s].
    pub fn impact_time(&self) -> Option<f64> {
        self.impact_time
    }
    /// `(q, q̇⁻)` at the start of the step in which the first contact began.
    pub fn pre_impact_state(&self) -> Option<&(DVector<f64>, DVector<f64>)> {
        self.pre_impact.as_ref()
    }
    /// Whether the sphere touches the plate now.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }
    /// Largest penetration seen at the base steps so far [m] (negative: the smallest gap).
    pub fn peak_penetration(&self) -> f64 {
        self.peak_penetration
    }
    /// Largest normal force seen at the base steps so far [N].
    pub fn peak_normal_force(&self) -> f64 {
        self.peak_normal_force
    }
    /// The recording so far.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }
    /// Take the recording out.
    pub fn into_recording(self) -> Recording {
        self.recording
    }

    /// Advance until `t_end` [s] or until a contact starts or ends, whichever is first.
    pub fn advance(&mut self, t_end: f64) -> Result<Stop, SimError> {
        let end_step = (t_end / self.settings.dt - 1e-9).ceil().max(0.0) as u64;
        while self.step < end_step {
            if let Some(stop) = self.base_step()? {
                return Ok(stop);
            }
        }
        Ok(Stop::Reached)
    }

    /// Run to `t_end`, returning every contact event on the way.
    pub fn run(&mut self, t_end: f64) -> Result<Vec<Stop>, SimError> {
        let mut events = Vec::new();
        loop {
            match self.advance(t_end)? {
                Stop::Reached => {
                    self.record_sample();
                    return Ok(events);
                }
                e => events.push(e),
            }
        }
    }

    fn base_step(&mut self) -> Result<Option<Stop>, SimError> {
        let t = self.time();
        self.load_actuator_state();
        if self.step.is_multiple_of(self.control_every) {
            let ws = &self.ws;
            self.controller
                .torque(&self.robot, t, &ws.q, &ws.qd, self.impact_time, &mut self.u)?;
        }
        if self.step.is_multiple_of(self.loop_every) {
            let ws = &mut self.ws;
            ws.act.tau_act.copy_from(&self.tau_act);
            torque_loop_update(&self.robot.actuators, &ws.q, &self.u, &mut ws.act);
            self.tau_act.copy_from(&ws.act.tau_act);
        }
        if self.step.is_multiple_of(self.record_every) {
            self.record_sample();
        }
        // fine steps while in contact or about to touch (the gap closes within two base steps);
        // `self.gap` was measured at the end of the previous step, i.e. at this state
        let fine = self.in_contact
            || self.gap.is_some_and(|(gap, closing)| {
                gap < 2.0 * closing.max(0.0) * self.settings.dt + 1e-7
            });
        let subs = if fine {
            self.settings.contact_substeps
        } else {
            1
        };
        let h = self.settings.dt / subs as f64;
        // ws.q, ws.qd hold the state at the start of this step (load_actuator_state)
        self.ws.prev_q.copy_from(&self.ws.q);
        self.ws.prev_qd.copy_from(&self.ws.qd);
        for _ in 0..subs {
            self.rk4(h);
        }
        self.step += 1;
        self.check_state()?;
        self.load_actuator_state();
        let ce = self.measure_contact();
        self.last_contact = ce;
        self.peak_penetration = self.peak_penetration.max(ce.penetration);
        self.peak_normal_force = self.peak_normal_force.max(ce.normal_force);
        let now = ce.penetration > 0.0;
        let t_after = self.time();
        let event = match (self.in_contact, now) {
            (false, true) => {
                if self.impact_time.is_none() {
                    self.impact_time = Some(t_after);
                    self.pre_impact = Some((self.ws.prev_q.clone(), self.ws.prev_qd.clone()));
                }
                Some(Stop::ContactStarted(t_after))
            }
            (true, false) => Some(Stop::ContactEnded(t_after)),
            _ => None,
        };
        self.in_contact = now;
        Ok(event)
    }

    fn load_actuator_state(&mut self) {
        let n = self.robot.model.nv();
        self.ws.q.copy_from(&self.y.rows(0, n));
        self.ws.qd.copy_from(&self.y.rows(n, n));
        self.ws.act.theta.copy_from(&self.y.rows(2 * n, n));
        self.ws.act.theta_dot.copy_from(&self.y.rows(3 * n, n));
        self.ws.act.tau_measured.copy_from(&self.y.rows(4 * n, n));
    }

    /// Contact state at `ws.q`, `ws.qd` (from `load_actuator_state`): penetration and normal force
    /// (eq 6) for the recording and the events, and the gap and closing speed within 5 cm (stored in
    /// `self.gap`) for the choice of the next step size. One forward kinematics, one parry query.
    fn measure_contact(&mut self) -> ContactEval {
        let n = self.robot.model.nv();
        dynamics::kinematics::forward_kinematics_unchecked(
            &self.robot.model,
            &mut self.ws.data,
            &self.ws.q,
        );
        let (centre, body) = self.sphere_centre();
        let Some(c) = self
            .env
            .plate
            .sphere_contact(&centre, self.robot.contact.radius, 0.05)
        else {
            self.gap = None;
            return ContactEval {
                penetration: -1.0,
                normal_force: 0.0,
            };
        };
        point_jacobian(
            &self.robot.model,
            &self.ws.data,
            Some(body),
            &c.point,
            &mut self.ws.jac,
        );
        let ws = &self.ws;
        let v: Vector3<f64> = (0..n).fold(Vector3::zeros(), |acc, j| {
            acc + Vector3::new(ws.jac[(0, j)], ws.jac[(1, j)], ws.jac[(2, j)]) * ws.qd[j]
        });
        let closing = -c.normal.dot(&v);
        self.gap = Some((-c.penetration, closing));
        ContactEval {
            penetration: c.penetration,
            normal_force: self.env.contact_law.normal_force(c.penetration, closing),
        }
    }

    fn sphere_centre(&self) -> (Vector3<f64>, usize) {
        let frame = self.robot.contact.frame;
        let pose = frame_pose(&self.robot.model, &self.ws.data, frame);
        let body = self.robot.model.frames()[frame]
            .body
            .expect("validated: the contact frame moves");
        (
            pose.translation.vector - pose.rotation * Vector3::z() * self.robot.contact.radius,
            body,
        )
    }

    fn rk4(&mut self, h: f64) {
        let mut k = std::mem::replace(&mut self.ws.k, std::array::from_fn(|_| DVector::zeros(0)));
        let mut y0 = std::mem::take(&mut self.ws.y0);
        let mut yt = std::mem::take(&mut self.ws.ytmp);
        y0.copy_from(&self.y);
        self.derivative(&y0, &mut k[0]);
        yt.copy_from(&y0);
        yt.axpy(h / 2.0, &k[0], 1.0);
        self.derivative(&yt, &mut k[1]);
        yt.copy_from(&y0);
        yt.axpy(h / 2.0, &k[1], 1.0);
        self.derivative(&yt, &mut k[2]);
        yt.copy_from(&y0);
        yt.axpy(h, &k[2], 1.0);
        self.derivative(&yt, &mut k[3]);
        self.y.axpy(h / 6.0, &k[0], 1.0);
        self.y.axpy(h / 3.0, &k[1], 1.0);
        self.y.axpy(h / 3.0, &k[2], 1.0);
        self.y.axpy(h / 6.0, &k[3], 1.0);
        self.ws.k = k;
        self.ws.y0 = y0;
        self.ws.ytmp = yt;
    }

    /// `dy = f(y)` for the held `τ_act`; returns the contact quantities.
    fn derivative(&mut self, y: &DVector<f64>, dy: &mut DVector<f64>) -> ContactEval {
        let model = &self.robot.model;
        let n = model.nv();
        let ws = &mut self.ws;
        ws.q.copy_from(&y.rows(0, n));
        ws.qd.copy_from(&y.rows(n, n));
        ws.act.theta.copy_from(&y.rows(2 * n, n));
        ws.act.theta_dot.copy_from(&y.rows(3 * n, n));
        ws.act.tau_measured.copy_from(&y.rows(4 * n, n));
        ws.act.tau_act.copy_from(&self.tau_act);
        // link-side joint torque τ + D K⁻¹ τ̇ (eq 2)
        link_torque(&self.robot.actuators, &ws.q, &ws.qd, &ws.act, &mut ws.tau);
        if let Some(f) = &self.env.joint_friction {
            for i in 0..n {
                ws.tau[i] -=
                    f.viscous[i] * ws.qd[i] + f.coulomb[i] * (ws.qd[i] / f.coulomb_speed).tanh();
            }
        }
        // contact: τ_ext = Jᵀ (f_N n + f_t), eq (6)
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut ws.data, &ws.q);
        let frame = self.robot.contact.frame;
        let pose = frame_pose(model, &ws.data, frame);
        let body = model.frames()[frame]
            .body
            .expect("validated: the contact frame moves");
        let radius = self.robot.contact.radius;
        let centre = pose.translation.vector - pose.rotation * Vector3::z() * radius;
        let mut ce = ContactEval {
            penetration: -1.0,
            normal_force: 0.0,
        };
        if let Some(c) = self.env.plate.sphere_contact(&centre, radius, 0.0) {
            ce.penetration = c.penetration;
            if c.penetration > 0.0 {
                point_jacobian(model, &ws.data, Some(body), &c.point, &mut ws.jac);
                let mut v = Vector3::zeros();
                for j in 0..n {
                    v += Vector3::new(ws.jac[(0, j)], ws.jac[(1, j)], ws.jac[(2, j)]) * ws.qd[j];
                }
                let vn = c.normal.dot(&v);
                let f_n = self.env.contact_law.normal_force(c.penetration, -vn);
                let f = c.normal * f_n + self.env.friction.force(f_n, &(v - c.normal * vn));
                ce.normal_force = f_n;
                for j in 0..n {
                    ws.tau[j] += ws.jac[(0, j)] * f.x + ws.jac[(1, j)] * f.y + ws.jac[(2, j)] * f.z;
                }
            }
        }
        // q̈ = M⁻¹ (τ_J + τ_ext − h), kinematics already current
        crate::dynamics::crba::crba_after_kinematics(model, &mut ws.data);
        crate::dynamics::rnea::rnea_after_kinematics(model, &mut ws.data, &ws.qd, None, true);
        ws.data.qddot.copy_from(&ws.tau);
        ws.data.qddot -= &ws.data.tau;
        ws.data.chol.copy_from(&ws.data.mass_matrix);
        let ok = cholesky::factor_in_place(&mut ws.data.chol);
        assert!(ok, "M(q) is positive definite for a validated model");
        cholesky::solve_in_place(&ws.data.chol, &mut ws.data.qddot);
        motor_derivatives(
            &self.robot.actuators,
            &ws.q,
            &ws.qd,
            &ws.act,
            &mut ws.thdd,
            &mut ws.tmd,
        );
        dy.rows_mut(0, n).copy_from(&ws.qd);
        dy.rows_mut(n, n).copy_from(&ws.data.qddot);
        dy.rows_mut(2 * n, n).copy_from(&ws.act.theta_dot);
        dy.rows_mut(3 * n, n).copy_from(&ws.thdd);
        dy.rows_mut(4 * n, n).copy_from(&ws.tmd);
        ce
    }

    fn check_state(&self) -> Result<(), SimError> {
        let n = self.robot.model.nv();
        let names = ["q", "qdot", "theta", "theta_dot", "tau_measured"];
        for (k, v) in self.y.iter().enumerate() {
            let (name, j) = (names[k / n], k % n);
            if !v.is_finite() {
                return Err(SimError::NonFinite {
                    time: self.time(),
                    quantity: format!("{name}[{j}]"),
                });
            }
            if (name == "qdot" || name == "theta_dot") && v.abs() > self.settings.max_speed {
                return Err(SimError::Diverged {
                    time: self.time(),
                    quantity: format!("{name}[{j}]"),
                    value: *v,
                    bound: self.settings.max_speed,
                });
            }
        }
        Ok(())
    }

    fn record_sample(&mut self) {
        let n = self.robot.model.nv();
        let r = &mut self.recording;
        if r.t
            .last()
            .is_some_and(|&t| t >= self.step as f64 * self.settings.dt)
        {
            return;
        }
        r.t.push(self.step as f64 * self.settings.dt);
        r.q.extend(self.y.rows(0, n).iter());
        r.qdot.extend(self.y.rows(n, n).iter());
        r.theta.extend(self.y.rows(2 * n, n).iter());
        r.theta_dot.extend(self.y.rows(3 * n, n).iter());
        for i in 0..n {
            r.tau
                .push(self.robot.actuators.joints[i].spring_torque(self.y[2 * n + i], self.y[i]));
        }
        r.tau_act.extend(self.tau_act.iter());
        r.u.extend(self.u.iter());
        r.normal_force.push(self.last_contact.normal_force);
        r.penetration.push(self.last_contact.penetration);
    }
}
