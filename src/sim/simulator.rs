//! The [`Simulator`]: state, workspace and the RK4 step (see the module docs for the scheme).

use super::schedule::{self, BaseStepper, RateSchedule, check_link_and_motor};
use super::{Environment, ForwardDynamics, SimError, SimSettings, Stop};
use super::{Recording, Sample};
use crate::actuation::{ActuatorState, torque_loop_update};
use crate::contact::{Plate, end_effector_contact, sphere_centre};
use crate::control::Controller;
use crate::dynamics::{self, Data, cholesky};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, DVectorView, Vector3};

/// Preallocated buffers of the derivative evaluation.
#[derive(Clone, Debug)]
struct Workspace {
    data: Data,
    jac: DMatrix<f64>,
    act: ActuatorState,
    q: DVector<f64>,
    qd: DVector<f64>,
    prev_q: DVector<f64>,
    sub_q: DVector<f64>,
    sub_qd: DVector<f64>,
    prev_qd: DVector<f64>,
    tau: DVector<f64>,
    k: [DVector<f64>; 4],
    y0: DVector<f64>,
    ytmp: DVector<f64>,
    /// Embedded-pair stages (up to Dormand–Prince's 7) and the error estimate.
    kd: [DVector<f64>; 7],
    err: DVector<f64>,
    /// The slow terms of the multirate scheme ([`ForwardDynamics::FrozenMidpoint`]).
    frozen: Frozen,
}

/// The slow terms of [`ForwardDynamics::FrozenMidpoint`], evaluated once per window of
/// [`SimSettings::frozen_steps`] base steps at the window's predicted midpoint; the Cholesky factor of
/// `M(q_m)` lives in `Data::chol`.
#[derive(Clone, Debug)]
struct Frozen {
    /// Whether the terms have been evaluated (false before the first step). They belong to the
    /// current window (its predicted midpoint) until the base step that starts the next one
    /// re-freezes.
    valid: bool,
    /// Predicted midpoint configuration `q_m` \[rad\], n.
    q: DVector<f64>,
    /// Predicted midpoint velocity `q̇_m` [rad/s], n.
    qd: DVector<f64>,
    /// Bias `h(q_m, q̇_m)` = Coriolis, centrifugal and gravity torques [N·m], n.
    bias: DVector<f64>,
    /// Sphere centre at `q_m`, world frame \[m\] (None: the contact frame is fixed to the base).
    centre: Option<Vector3<f64>>,
    /// Jacobian of the sphere centre at `q_m`, 6 × n (rows: linear x, y, z [m/rad], angular x, y, z
    /// [rad/rad]).
    jac: DMatrix<f64>,
    /// Mean link acceleration since the last freeze [rad/s²], n: the midpoint predictor's `a`.
    accel: DVector<f64>,
    /// Link velocity at the start of the current window [rad/s], n.
    qd_start: DVector<f64>,
    /// Base steps taken since the freeze (the window is over at [`SimSettings::frozen_steps`]).
    steps: usize,
    /// Reciprocals of the diagonal of the Cholesky factor of `M(q_m)` [1/(kg^½·m)], n: the stages'
    /// solves multiply instead of dividing ([`cholesky::solve_slice_with_reciprocals`]).
    inv_diag: Vec<f64>,
}

/// A sphere–plate contact of the multirate scheme.
#[derive(Clone, Copy, Debug)]
struct FrozenContact {
    /// Penetration δ \[m\] (negative: the gap).
    penetration: f64,
    /// Unit normal out of the plate (world).
    normal: Vector3<f64>,
    /// Velocity of the sphere's material point at the contact point (world) [m/s].
    velocity: Vector3<f64>,
    /// Contact point minus sphere centre (world) \[m\].
    lever: Vector3<f64>,
}

/// The contact force on the sphere at penetration `pen` \[m\] with unit normal `normal` and contact-point
/// velocity `v` [m/s], world frame \[N\]: the normal force of eq (6) plus the regularised Coulomb
/// friction against the tangential velocity.
fn contact_force(
    env: &super::Environment,
    pen: f64,
    normal: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Vector3<f64> {
    let vn = normal.dot(v);
    let f_n = env.contact_law.normal_force(pen, -vn);
    normal * f_n + env.friction.force(f_n, &(v - normal * vn))
}

/// The sphere–plate contact of the multirate scheme at link state `(q, q̇)`: the sphere centre moved
/// from the frozen midpoint by `J_m,lin (q − q_m)`, the contact point's velocity `v_c + ω × (p − c)`.
fn frozen_contact(
    frozen: &Frozen,
    plate: &Plate,
    radius: f64,
    q: &[f64],
    qd: &[f64],
    margin: f64,
) -> Option<FrozenContact> {
    let mut centre = frozen.centre?;
    let (mut v, mut w) = (Vector3::zeros(), Vector3::zeros());
    // the 6 × n Jacobian is column-major: column j is its 6 entries from 6 j
    let (cols, _) = frozen.jac.as_slice().as_chunks::<6>();
    for (j, c) in cols.iter().enumerate().take(q.len()) {
        let (lin, ang) = (
            Vector3::new(c[0], c[1], c[2]),
            Vector3::new(c[3], c[4], c[5]),
        );
        centre += lin * (q[j] - frozen.q[j]);
        v += lin * qd[j];
        w += ang * qd[j];
    }
    let c = plate.sphere_contact(&centre, radius, margin)?;
    let lever = c.point - centre;
    Some(FrozenContact {
        penetration: c.penetration,
        normal: c.normal,
        velocity: v + w.cross(&lever),
        lever,
    })
}

/// The blocks of the state vector `y = (q, q̇, θ, θ̇, τ_m)`, n values each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Part {
    /// Link positions q \[rad\].
    Q = 0,
    /// Link velocities q̇ [rad/s].
    Qdot = 1,
    /// Motor positions θ \[rad\].
    Theta = 2,
    /// Motor velocities θ̇ [rad/s].
    ThetaDot = 3,
    /// Measured torque τ_m [N·m].
    TauMeasured = 4,
}

/// Number of blocks in `y`.
const PARTS: usize = 5;

/// Block `p` of a state vector of `n` joints.
fn part(y: &DVector<f64>, n: usize, p: Part) -> DVectorView<'_, f64> {
    y.rows(p as usize * n, n)
}

/// Block `p` of a state vector of `n` joints as a slice (the hot paths copy through slices: nalgebra's
/// `copy_from` and `axpy` walk the entries one by one).
fn block(y: &DVector<f64>, n: usize, p: Part) -> &[f64] {
    &y.as_slice()[p as usize * n..(p as usize + 1) * n]
}

/// Block `p` of a state vector of `n` joints as a mutable slice.
fn block_mut(y: &mut DVector<f64>, n: usize, p: Part) -> &mut [f64] {
    &mut y.as_mut_slice()[p as usize * n..(p as usize + 1) * n]
}

/// `dst ← src` through the slices (nalgebra's `copy_from` walks the entries one by one).
#[inline]
fn copy(dst: &mut DVector<f64>, src: &DVector<f64>) {
    dst.as_mut_slice().copy_from_slice(src.as_slice());
}

/// `y ← (((s + a₀ x₀) + a₁ x₁) + …)` in one pass over `y` for up to 4 terms, `s` = `src` or (None)
/// `y` itself: the bits of a copy and one `y += a x` per term in turn (each entry sees the same
/// additions in the same order). Zipped slices, so the loops have no index checks.
fn axpy_n(y: &mut [f64], src: Option<&[f64]>, a: &[f64], x: &[&[f64]]) {
    let m = y.len();
    let s = src.map(|s| &s[..m]);
    match (a, x, s) {
        (&[a0], &[x0], Some(s)) => {
            for ((y, s), x0) in y.iter_mut().zip(s).zip(x0) {
                *y = s + a0 * x0;
            }
        }
        (&[a0], &[x0], None) => {
            for (y, x0) in y.iter_mut().zip(x0) {
                *y += a0 * x0;
            }
        }
        (&[a0, a1], &[x0, x1], Some(s)) => {
            for ((y, s), (x0, x1)) in y.iter_mut().zip(s).zip(x0.iter().zip(x1)) {
                *y = s + a0 * x0 + a1 * x1;
            }
        }
        (&[a0, a1], &[x0, x1], None) => {
            for (y, (x0, x1)) in y.iter_mut().zip(x0.iter().zip(x1)) {
                *y = *y + a0 * x0 + a1 * x1;
            }
        }
        (&[a0, a1, a2], &[x0, x1, x2], Some(s)) => {
            for ((y, s), ((x0, x1), x2)) in y.iter_mut().zip(s).zip(x0.iter().zip(x1).zip(x2)) {
                *y = s + a0 * x0 + a1 * x1 + a2 * x2;
            }
        }
        (&[a0, a1, a2], &[x0, x1, x2], None) => {
            for (y, ((x0, x1), x2)) in y.iter_mut().zip(x0.iter().zip(x1).zip(x2)) {
                *y = *y + a0 * x0 + a1 * x1 + a2 * x2;
            }
        }
        (&[a0, a1, a2, a3], &[x0, x1, x2, x3], Some(s)) => {
            let xs = x0.iter().zip(x1).zip(x2.iter().zip(x3));
            for ((y, s), ((x0, x1), (x2, x3))) in y.iter_mut().zip(s).zip(xs) {
                *y = s + a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3;
            }
        }
        (&[a0, a1, a2, a3], &[x0, x1, x2, x3], None) => {
            let xs = x0.iter().zip(x1).zip(x2.iter().zip(x3));
            for (y, ((x0, x1), (x2, x3))) in y.iter_mut().zip(xs) {
                *y = *y + a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3;
            }
        }
        _ => unreachable!("axpy_n takes 1 to 4 terms, as many coefficients as vectors"),
    }
}

/// `y ← s + h Σ_t c_t x_t` over the nonzero `c_t` of `coeffs` (in order; `s` = `src` or, None, `y`),
/// in passes of up to 4 terms (one pass for the Bogacki–Shampine rows): the bits of a copy and `y +=
/// a x` term by term.
fn axpy_terms(y: &mut [f64], src: Option<&[f64]>, h: f64, coeffs: &[f64], xs: &[DVector<f64>]) {
    let mut a = [0.0; 7];
    let mut x: [&[f64]; 7] = [&[]; 7];
    let mut m = 0;
    for (c, k) in coeffs.iter().zip(xs) {
        if *c != 0.0 {
            a[m] = h * c;
            x[m] = k.as_slice();
            m += 1;
        }
    }
    let mut src = src;
    let mut done = 0;
    while done < m {
        let take = (m - done).min(4);
        axpy_n(y, src, &a[done..done + take], &x[done..done + take]);
        src = None;
        done += take;
    }
    if let (0, Some(src)) = (m, src) {
        y.copy_from_slice(src);
    }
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
    schedule: RateSchedule,
    in_contact: bool,
    impact_time: Option<f64>,
    pre_impact: Option<(DVector<f64>, DVector<f64>)>,
    last_contact: ContactEval,
    /// Gap \[m\] and closing speed [m/s] at the current state (None: more than 5 cm away).
    gap: Option<(f64, f64)>,
    peak_penetration: f64,
    peak_normal_force: f64,
    /// The adaptive contact step to try next \[s\].
    h_contact: f64,
    ws: Workspace,
    recording: Recording,
    /// The joint friction laid out per joint for the stages (None: off).
    friction: Option<super::joint_friction::FrictionTable>,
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
        check_start(&robot, &env, &q0, &qdot0, &settings)?;
        let schedule = RateSchedule::new(
            &robot.actuators,
            settings.control_hz,
            settings.record_hz,
            settings.dt,
        )?;
        let mut u = DVector::zeros(n);
        controller.torque(&robot, 0.0, &q0, &qdot0, None, &mut u)?;
        let act = ActuatorState::at_equilibrium(&robot.actuators, &q0, &qdot0, &u);
        let mut y = DVector::zeros(PARTS * n);
        block_mut(&mut y, n, Part::Q).copy_from_slice(q0.as_slice());
        block_mut(&mut y, n, Part::Qdot).copy_from_slice(qdot0.as_slice());
        block_mut(&mut y, n, Part::Theta).copy_from_slice(act.theta.as_slice());
        block_mut(&mut y, n, Part::ThetaDot).copy_from_slice(act.theta_dot.as_slice());
        block_mut(&mut y, n, Part::TauMeasured).copy_from_slice(act.tau_measured.as_slice());
        let ws = Workspace {
            data: Data::new(model),
            jac: DMatrix::zeros(6, n),
            act: act.clone(),
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            prev_q: DVector::zeros(n),
            sub_q: DVector::zeros(n),
            sub_qd: DVector::zeros(n),
            prev_qd: DVector::zeros(n),
            tau: DVector::zeros(n),
            k: std::array::from_fn(|_| DVector::zeros(PARTS * n)),
            y0: DVector::zeros(PARTS * n),
            ytmp: DVector::zeros(PARTS * n),
            kd: std::array::from_fn(|_| DVector::zeros(PARTS * n)),
            err: DVector::zeros(PARTS * n),
            frozen: Frozen {
                valid: false,
                q: DVector::zeros(n),
                qd: DVector::zeros(n),
                bias: DVector::zeros(n),
                centre: None,
                jac: DMatrix::zeros(6, n),
                accel: DVector::zeros(n),
                qd_start: DVector::zeros(n),
                steps: 0,
                inv_diag: vec![0.0; n],
            },
        };
        let friction = env
            .joint_friction
            .as_ref()
            .map(|f| super::joint_friction::FrictionTable::new(f, n));
        let mut sim = Self {
            env,
            settings,
            controller,
            y,
            tau_act: act.tau_act.clone(),
            u,
            step: 0,
            schedule,
            in_contact: false,
            impact_time: None,
            pre_impact: None,
            last_contact: ContactEval::default(),
            gap: None,
            peak_penetration: f64::NEG_INFINITY,
            peak_normal_force: 0.0,
            h_contact: settings.dt / settings.contact_substeps as f64,
            ws,
            recording: Recording::new(n),
            friction,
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
    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.step as f64 * self.settings.dt
    }
    fn part(&self, p: Part) -> DVectorView<'_, f64> {
        part(&self.y, self.robot.model.nv(), p)
    }
    /// Link positions \[rad\].
    pub fn q(&self) -> DVector<f64> {
        self.part(Part::Q).into_owned()
    }
    /// Link velocities [rad/s].
    pub fn qdot(&self) -> DVector<f64> {
        self.part(Part::Qdot).into_owned()
    }
    /// Motor positions θ \[rad\].
    pub fn theta(&self) -> DVector<f64> {
        self.part(Part::Theta).into_owned()
    }
    /// Motor velocities θ̇ [rad/s].
    pub fn theta_dot(&self) -> DVector<f64> {
        self.part(Part::ThetaDot).into_owned()
    }
    /// Time of the first contact, once it happened, located to the sub-step \[s\].
    pub fn impact_time(&self) -> Option<f64> {
        self.impact_time
    }
    /// `(q, q̇⁻)` at the start of the sub-step in which the first contact began (the base step when
    /// the contact was not located inside it).
    pub fn pre_impact_state(&self) -> Option<&(DVector<f64>, DVector<f64>)> {
        self.pre_impact.as_ref()
    }
    /// Whether the sphere touches the plate now.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }
    /// Largest penetration seen at the base steps so far \[m\] (negative: the smallest gap).
    pub fn peak_penetration(&self) -> f64 {
        self.peak_penetration
    }
    /// Largest normal force seen at the base steps so far \[N\].
    pub fn peak_normal_force(&self) -> f64 {
        self.peak_normal_force
    }
    /// The recording so far.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }
    /// The recording, to drop samples already used ([`Recording::drop_oldest`]): a long run streamed
    /// to a file keeps its memory bounded that way.
    pub fn recording_mut(&mut self) -> &mut Recording {
        &mut self.recording
    }
    /// Take the recording out.
    pub fn into_recording(self) -> Recording {
        self.recording
    }

    /// Advance until `t_end` \[s\] or until a contact starts or ends, whichever is first. `t_end` must
    /// be finite.
    pub fn advance(&mut self, t_end: f64) -> Result<Stop, SimError> {
        schedule::advance(self, t_end)
    }

    /// Run to `t_end`, returning every contact event on the way.
    pub fn run(&mut self, t_end: f64) -> Result<Vec<Stop>, SimError> {
        schedule::run(self, t_end)
    }

    fn base_step(&mut self) -> Result<Option<Stop>, SimError> {
        let t = self.time();
        self.load_actuator_state();
        let due = self.schedule.due(self.step);
        if due.control {
            let ws = &self.ws;
            self.controller
                .torque(&self.robot, t, &ws.q, &ws.qd, self.impact_time, &mut self.u)?;
        }
        if due.torque_loop {
            let ws = &mut self.ws;
            copy(&mut ws.act.tau_act, &self.tau_act);
            torque_loop_update(&self.robot.actuators, &ws.q, &self.u, &mut ws.act);
            copy(&mut self.tau_act, &ws.act.tau_act);
        }
        if due.record {
            self.record_sample();
        }
        if self.settings.forward_dynamics == ForwardDynamics::FrozenMidpoint
            && (!self.ws.frozen.valid || self.ws.frozen.steps == self.settings.frozen_steps)
        {
            self.freeze(t)?;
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
        copy(&mut self.ws.prev_q, &self.ws.q);
        copy(&mut self.ws.prev_qd, &self.ws.qd);
        // the first contact's start, located to the sub-step: (time, state before that sub-step)
        let mut first_touch: Option<f64> = None;
        match self.settings.contact_tolerance {
            Some(tol) if fine => self.adaptive_contact_step(t, tol, &mut first_touch)?,
            _ => {
                for k in 0..subs {
                    let locate = fine && !self.in_contact && self.impact_time.is_none();
                    if locate && first_touch.is_none() {
                        // keep the state before this sub-step: it is q̇⁻ if the contact starts in it
                        self.keep_sub_start();
                    }
                    // far from the plate (not `fine`) the sphere cannot reach it within the step: no
                    // contact query
                    self.rk4(h, fine)?;
                    if locate && first_touch.is_none() && self.penetration_of_y() > 0.0 {
                        first_touch = Some(t + (k + 1) as f64 * h);
                        copy(&mut self.ws.prev_q, &self.ws.sub_q);
                        copy(&mut self.ws.prev_qd, &self.ws.sub_qd);
                    }
                }
            }
        }
        self.step += 1;
        self.load_actuator_state();
        self.check_state()?;
        if self.ws.frozen.valid {
            // the mean link acceleration since the freeze, for the next window's midpoint
            let ws = &mut self.ws;
            ws.frozen.steps += 1;
            let inv = 1.0 / (ws.frozen.steps as f64 * self.settings.dt);
            for ((a, qd), qd0) in ws
                .frozen
                .accel
                .iter_mut()
                .zip(ws.qd.iter())
                .zip(ws.frozen.qd_start.iter())
            {
                *a = (qd - qd0) * inv;
            }
        }
        let ce = self.measure_contact();
        self.last_contact = ce;
        self.peak_penetration = self.peak_penetration.max(ce.penetration);
        self.peak_normal_force = self.peak_normal_force.max(ce.normal_force);
        let now = ce.penetration > 0.0;
        let t_after = self.time();
        let event = match (self.in_contact, now) {
            (false, true) => {
                if self.impact_time.is_none() {
                    // to the sub-step when it was located there, else the end of the base step
                    self.impact_time = Some(first_touch.unwrap_or(t_after));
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

    /// The slow terms of the multirate scheme for the window of [`SimSettings::frozen_steps`] base
    /// steps starting at time `t` \[s\] from the state in `ws.q`, `ws.qd`: `M(q_m)` factored (and its
    /// pivots' reciprocals), `h(q_m, q̇_m)`, the sphere centre and its Jacobian (see
    /// [`ForwardDynamics::FrozenMidpoint`]).
    fn freeze(&mut self, t: f64) -> Result<(), SimError> {
        let model = &self.robot.model;
        // the window of `frozen_steps` base steps the terms are frozen for
        let dt = self.settings.frozen_steps as f64 * self.settings.dt;
        let ws = &mut self.ws;
        let fz = &mut ws.frozen;
        fz.steps = 0;
        copy(&mut fz.qd_start, &ws.qd);
        for i in 0..ws.q.len() {
            let a = fz.accel[i];
            fz.q[i] = ws.q[i] + ws.qd[i] * dt / 2.0 + a * dt * dt / 8.0;
            fz.qd[i] = ws.qd[i] + a * dt / 2.0;
        }
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut ws.data, &fz.q);
        crate::dynamics::crba::crba_after_kinematics(model, &mut ws.data);
        crate::dynamics::rnea::rnea_after_kinematics(model, &mut ws.data, &fz.qd, None, true);
        copy(&mut fz.bias, &ws.data.tau);
        ws.data
            .chol
            .as_mut_slice()
            .copy_from_slice(ws.data.mass_matrix.as_slice());
        if !cholesky::factor_in_place(&mut ws.data.chol) {
            fz.valid = false;
            return Err(SimError::MassMatrix { time: t });
        }
        cholesky::diagonal_reciprocals(&ws.data.chol, &mut fz.inv_diag);

        fz.centre = sphere_centre(&self.robot, &ws.data).map(|(c, body)| {
            dynamics::point_jacobian(model, &ws.data, Some(body), &c, &mut fz.jac);
            c
        });
        fz.valid = true;
        Ok(())
    }

    fn keep_sub_start(&mut self) {
        let n = self.robot.model.nv();
        self.ws
            .sub_q
            .as_mut_slice()
            .copy_from_slice(block(&self.y, n, Part::Q));
        self.ws
            .sub_qd
            .as_mut_slice()
            .copy_from_slice(block(&self.y, n, Part::Qdot));
    }

    /// Penetration of the sphere at the positions of `self.y` \[m\] (negative: the gap; −1 beyond 5 cm).
    fn penetration_of_y(&mut self) -> f64 {
        let n = self.robot.model.nv();
        self.ws
            .q
            .as_mut_slice()
            .copy_from_slice(block(&self.y, n, Part::Q));
        let ws = &mut self.ws;
        if ws.frozen.valid {
            let r = self.robot.contact.radius;
            return frozen_contact(
                &ws.frozen,
                &self.env.plate,
                r,
                ws.q.as_slice(),
                ws.qd.as_slice(),
                0.05,
            )
            .map_or(-1.0, |c| c.penetration);
        }
        dynamics::kinematics::forward_kinematics_unchecked(&self.robot.model, &mut ws.data, &ws.q);
        let Some((centre, _)) = sphere_centre(&self.robot, &ws.data) else {
            return -1.0;
        };
        self.env
            .plate
            .sphere_contact(&centre, self.robot.contact.radius, 0.05)
            .map_or(-1.0, |c| c.penetration)
    }

    fn load_actuator_state(&mut self) {
        let n = self.robot.model.nv();
        self.ws.load(&self.y, n);
    }

    /// Contact state at `ws.q`, `ws.qd` (from `load_actuator_state`): penetration and normal force
    /// (eq 6) for the recording and the events, and the gap and closing speed within 5 cm (stored in
    /// `self.gap`) for the choice of the next step size. Multirate scheme: at the sphere centre
    /// linearised about the midpoint of the step just taken (no kinematics); otherwise one forward
    /// kinematics; then one plate query.
    fn measure_contact(&mut self) -> ContactEval {
        let ws = &mut self.ws;
        if ws.frozen.valid {
            let r = self.robot.contact.radius;
            let Some(FrozenContact {
                penetration,
                normal,
                velocity: v,
                ..
            }) = frozen_contact(
                &ws.frozen,
                &self.env.plate,
                r,
                ws.q.as_slice(),
                ws.qd.as_slice(),
                0.05,
            )
            else {
                self.gap = None;
                return ContactEval {
                    penetration: -1.0,
                    normal_force: 0.0,
                };
            };
            let closing = -normal.dot(&v);
            self.gap = Some((-penetration, closing));
            return ContactEval {
                penetration,
                normal_force: self.env.contact_law.normal_force(penetration, closing),
            };
        }
        dynamics::kinematics::forward_kinematics_unchecked(&self.robot.model, &mut ws.data, &ws.q);
        let Some(c) = end_effector_contact(
            &self.robot,
            &self.env.plate,
            &ws.data,
            &ws.qd,
            0.05,
            &mut ws.jac,
        ) else {
            self.gap = None;
            return ContactEval {
                penetration: -1.0,
                normal_force: 0.0,
            };
        };
        let closing = -c.normal_velocity();
        self.gap = Some((-c.penetration, closing));
        ContactEval {
            penetration: c.penetration,
            normal_force: self.env.contact_law.normal_force(c.penetration, closing),
        }
    }

    /// One base step in (or near) contact by the embedded pair of `contact_method` with error control: steps of at most
    /// the rest of the base step, each accepted when its scaled error is ≤ 1; the step that makes the
    /// first contact is halved until it is no longer than `dt / contact_substeps`, so the contact start
    /// is located as finely as the fixed scheme locates it.
    fn adaptive_contact_step(
        &mut self,
        t: f64,
        tol: f64,
        first_touch: &mut Option<f64>,
    ) -> Result<(), SimError> {
        let dt = self.settings.dt;
        let h_event = dt / self.settings.contact_substeps as f64;
        let h_min = dt * 1e-7;
        let mut done = 0.0;
        while done < dt * (1.0 - 1e-12) {
            let h = self.h_contact.min(dt - done);
            let locate = !self.in_contact && self.impact_time.is_none() && first_touch.is_none();
            if locate {
                self.keep_sub_start();
            }
            let pair = self.settings.contact_method.pair();
            let err = self.embedded_step(pair, h, tol)?;
            if err <= 1.0 {
                // accepted: self.y holds the new state
                if locate && self.penetration_of_y() > 0.0 {
                    if h > h_event * (1.0 + 1e-9) {
                        // the contact starts inside a long step: undo it and retry with half the step
                        copy(&mut self.y, &self.ws.y0);
                        self.h_contact = (h / 2.0).max(h_event);
                        continue;
                    }
                    *first_touch = Some(t + done + h);
                    copy(&mut self.ws.prev_q, &self.ws.sub_q);
                    copy(&mut self.ws.prev_qd, &self.ws.sub_qd);
                }
                done += h;
                let grow = if err > 0.0 {
                    0.9 * err.powf(-pair.exponent)
                } else {
                    5.0
                };
                let next = h * grow.clamp(0.2, 5.0);
                // keep the trial step when the last one was cut only by the end of the base step
                self.h_contact = if h < self.h_contact {
                    self.h_contact.max(next)
                } else {
                    next
                };
            } else {
                copy(&mut self.y, &self.ws.y0);
                self.h_contact = h * (0.9 * err.powf(-pair.exponent)).clamp(0.2, 1.0);
                if self.h_contact < h_min {
                    return Err(SimError::ContactStepTooSmall {
                        time: t + done,
                        step: self.h_contact,
                        floor: h_min,
                    });
                }
            }
        }
        Ok(())
    }

    /// One step of `h` by the embedded pair `pair` from `self.y` (kept in `ws.y0`), with the contact;
    /// writes the higher-order result into `self.y` and returns the scaled error norm (≤ 1:
    /// acceptable).
    fn embedded_step(&mut self, pair: &EmbeddedPair, h: f64, tol: f64) -> Result<f64, SimError> {
        let mut kd = std::mem::replace(&mut self.ws.kd, std::array::from_fn(|_| DVector::zeros(0)));
        let mut y0 = std::mem::take(&mut self.ws.y0);
        let mut yt = std::mem::take(&mut self.ws.ytmp);
        copy(&mut y0, &self.y);
        let mut stages = || -> Result<(), SimError> {
            self.derivative(&y0, &mut kd[0], true)?;
            for (s, row) in pair.a.iter().enumerate() {
                // yt = y0 + h Σ_j a_j k_j
                axpy_terms(
                    yt.as_mut_slice(),
                    Some(y0.as_slice()),
                    h,
                    row,
                    &kd[..row.len()],
                );
                let (_, rest) = kd.split_at_mut(s + 1);
                self.derivative(&yt, &mut rest[0], true)?;
            }
            Ok(())
        };
        let result = stages();
        let mut norm = f64::INFINITY;
        if result.is_ok() {
            // the solution is the last stage's argument (first same as last): yt
            let n = self.robot.model.nv();
            let err = &mut self.ws.err;
            err.fill(0.0);
            axpy_terms(err.as_mut_slice(), None, h, pair.e, &kd[..pair.e.len()]);
            const SCALE: [f64; PARTS] = [1e-3, 1.0, 1e-3, 1.0, 10.0];
            let mut sum = 0.0;
            // block by block over slices (the same terms in the same order as one loop over i)
            let (e, a, b) = (err.as_slice(), y0.as_slice(), yt.as_slice());
            for (p, scale) in SCALE.iter().enumerate() {
                let (r, abs_tol) = (p * n..(p + 1) * n, tol * scale);
                for ((e, a), b) in e[r.clone()].iter().zip(&a[r.clone()]).zip(&b[r]) {
                    let sc = abs_tol + tol * a.abs().max(b.abs());
                    sum += (e / sc).powi(2);
                }
            }
            norm = (sum / err.len() as f64).sqrt();
            if !norm.is_finite() {
                norm = f64::INFINITY;
            }
            copy(&mut self.y, &yt);
        }
        self.ws.kd = kd;
        self.ws.y0 = y0;
        self.ws.ytmp = yt;
        result.map(|()| norm)
    }

    fn rk4(&mut self, h: f64, contact: bool) -> Result<(), SimError> {
        let mut k = std::mem::replace(&mut self.ws.k, std::array::from_fn(|_| DVector::zeros(0)));
        let mut y0 = std::mem::take(&mut self.ws.y0);
        let mut yt = std::mem::take(&mut self.ws.ytmp);
        copy(&mut y0, &self.y);
        let mut stages = || -> Result<(), SimError> {
            self.derivative(&y0, &mut k[0], contact)?;
            axpy_n(
                yt.as_mut_slice(),
                Some(y0.as_slice()),
                &[h / 2.0],
                &[k[0].as_slice()],
            );
            self.derivative(&yt, &mut k[1], contact)?;
            axpy_n(
                yt.as_mut_slice(),
                Some(y0.as_slice()),
                &[h / 2.0],
                &[k[1].as_slice()],
            );
            self.derivative(&yt, &mut k[2], contact)?;
            axpy_n(
                yt.as_mut_slice(),
                Some(y0.as_slice()),
                &[h],
                &[k[2].as_slice()],
            );
            self.derivative(&yt, &mut k[3], contact)
        };
        let result = stages();
        if result.is_ok() {
            axpy_n(
                self.y.as_mut_slice(),
                None,
                &[h / 6.0, h / 3.0, h / 3.0, h / 6.0],
                &[
                    k[0].as_slice(),
                    k[1].as_slice(),
                    k[2].as_slice(),
                    k[3].as_slice(),
                ],
            );
        }
        self.ws.k = k;
        self.ws.y0 = y0;
        self.ws.ytmp = yt;
        result
    }

    /// `dy = f(y)` for the held `τ_act`; the contact force only if `contact` (the sphere may touch).
    /// Reads the blocks of `y` and writes those of `dy` in place (no copies through the workspace).
    fn derivative(
        &mut self,
        y: &DVector<f64>,
        dy: &mut DVector<f64>,
        contact: bool,
    ) -> Result<(), SimError> {
        let model = &self.robot.model;
        let n = model.nv();
        let ws = &mut self.ws;
        let (q, rest) = y.as_slice().split_at(n);
        let (qd, rest) = rest.split_at(n);
        let (theta, rest) = rest.split_at(n);
        let (theta_dot, tau_m) = rest.split_at(n);
        let (dq, rest) = dy.as_mut_slice().split_at_mut(n);
        let (dqd, rest) = rest.split_at_mut(n);
        let (dtheta, rest) = rest.split_at_mut(n);
        let (dtheta_dot, dtau_m) = rest.split_at_mut(n);
        dq.copy_from_slice(qd);
        dtheta.copy_from_slice(theta_dot);
        // link-side joint torque τ + D K⁻¹ τ̇ (eq 2), the motor side (eq 3) and the sensor filter
        let tau = ws.tau.as_mut_slice();
        crate::actuation::joint_stage(
            &self.robot.actuators,
            q,
            qd,
            theta,
            theta_dot,
            tau_m,
            self.tau_act.as_slice(),
            tau,
            dtheta_dot,
            dtau_m,
        );
        if let Some(f) = &self.friction {
            f.subtract(qd, tau);
        }
        if self.settings.forward_dynamics == ForwardDynamics::FrozenMidpoint {
            // the multirate scheme: contact at the linearised sphere centre, q̈ with the frozen
            // factor of M(q_m) and the frozen bias
            let fz = &ws.frozen;
            debug_assert!(fz.valid, "freeze runs before the stages of a base step");
            let r = self.robot.contact.radius;
            if contact
                && let Some(FrozenContact {
                    penetration: pen,
                    normal,
                    velocity: v,
                    lever,
                }) = frozen_contact(fz, &self.env.plate, r, q, qd, 0.0)
                && pen > 0.0
            {
                let f = contact_force(&self.env, pen, &normal, &v);
                let m = lever.cross(&f);
                let (cols, _) = fz.jac.as_slice().as_chunks::<6>();
                for (t, c) in tau.iter_mut().zip(cols) {
                    *t +=
                        c[0] * f.x + c[1] * f.y + c[2] * f.z + c[3] * m.x + c[4] * m.y + c[5] * m.z;
                }
            }
            for ((a, t), b) in dqd.iter_mut().zip(&*tau).zip(fz.bias.as_slice()) {
                *a = t - b;
            }
            cholesky::solve_slice_with_reciprocals(&ws.data.chol, &fz.inv_diag, dqd);
        } else {
            ws.q.as_mut_slice().copy_from_slice(q);
            ws.qd.as_mut_slice().copy_from_slice(qd);
            // contact: τ_ext = Jᵀ (f_N n + f_t), eq (6)
            dynamics::kinematics::forward_kinematics_unchecked(model, &mut ws.data, &ws.q);
            if contact
                && let Some(c) = end_effector_contact(
                    &self.robot,
                    &self.env.plate,
                    &ws.data,
                    &ws.qd,
                    0.0,
                    &mut ws.jac,
                )
                && c.penetration > 0.0
            {
                let f = contact_force(&self.env, c.penetration, &c.normal, &c.velocity);
                for j in 0..n {
                    ws.tau[j] += ws.jac[(0, j)] * f.x + ws.jac[(1, j)] * f.y + ws.jac[(2, j)] * f.z;
                }
            }
            // q̈ = M⁻¹ (τ_J + τ_ext − h), kinematics already current
            let time = self.step as f64 * self.settings.dt;
            if self.settings.forward_dynamics == ForwardDynamics::Aba {
                crate::dynamics::aba::aba_after_kinematics(model, &mut ws.data, &ws.qd, &ws.tau)
                    .map_err(|_| SimError::MassMatrix { time })?;
            } else {
                crate::dynamics::crba::crba_after_kinematics(model, &mut ws.data);
                crate::dynamics::rnea::rnea_after_kinematics(
                    model,
                    &mut ws.data,
                    &ws.qd,
                    None,
                    true,
                );
                copy(&mut ws.data.qddot, &ws.tau);
                ws.data.qddot -= &ws.data.tau;
                ws.data
                    .chol
                    .as_mut_slice()
                    .copy_from_slice(ws.data.mass_matrix.as_slice());
                if !cholesky::factor_in_place(&mut ws.data.chol) {
                    return Err(SimError::MassMatrix { time });
                }
                cholesky::solve_in_place(&ws.data.chol, &mut ws.data.qddot);
            }
            dqd.copy_from_slice(ws.data.qddot.as_slice());
        }
        Ok(())
    }

    /// The divergence guard on the state just loaded into the workspace (`load_actuator_state`).
    fn check_state(&self) -> Result<(), SimError> {
        let ws = &self.ws;
        check_link_and_motor(
            self.time(),
            self.settings.max_speed,
            ws.q.as_slice(),
            ws.qd.as_slice(),
            &ws.act,
        )
    }

    fn record_sample(&mut self) {
        let n = self.robot.model.nv();
        let y = &self.y;
        let view = |p: Part| part(y, n, p);
        let (q, qd, th, thd) = (
            view(Part::Q),
            view(Part::Qdot),
            view(Part::Theta),
            view(Part::ThetaDot),
        );
        self.recording.push(
            Sample {
                t: self.step as f64 * self.settings.dt,
                q: q.as_slice(),
                qdot: qd.as_slice(),
                theta: th.as_slice(),
                theta_dot: thd.as_slice(),
                tau_act: self.tau_act.as_slice(),
                u: self.u.as_slice(),
                normal_force: self.last_contact.normal_force,
                penetration: self.last_contact.penetration,
            },
            &self.robot.actuators,
        );
    }
}

/// What both simulators (flexible and rigid) check before they start: the initial state, the settings,
/// the robot and the joint friction.
pub(crate) fn check_start(
    robot: &Robot,
    env: &Environment,
    q0: &DVector<f64>,
    qdot0: &DVector<f64>,
    settings: &SimSettings,
) -> Result<(), SimError> {
    dynamics::check_vector(&robot.model, "q0", q0)?;
    dynamics::check_vector(&robot.model, "qdot0", qdot0)?;
    settings.validate()?;
    check_robot(robot)?;
    if let Some(f) = &env.joint_friction {
        f.validate(robot.model.nv())?;
    }
    Ok(())
}

/// The checks a hand-built [`Robot`] (public fields) needs before a simulator indexes it: one actuator
/// per joint, a contact frame that exists and moves.
pub(crate) fn check_robot(robot: &Robot) -> Result<(), SimError> {
    let n = robot.model.nv();
    if robot.actuators.joints.len() != n {
        return Err(SimError::ActuatorCount {
            expected: n,
            got: robot.actuators.joints.len(),
        });
    }
    match robot.model.frames().get(robot.contact.frame) {
        Some(f) if f.body.is_some() => Ok(()),
        _ => Err(SimError::ContactFrameFixed(robot.contact.frame)),
    }
}

impl BaseStepper for Simulator {
    type Error = SimError;
    fn base_period(&self) -> f64 {
        self.settings.dt
    }
    fn steps_taken(&self) -> u64 {
        self.step
    }
    fn base_step(&mut self) -> Result<Option<Stop>, SimError> {
        Simulator::base_step(self)
    }
    fn finish_run(&mut self) {
        self.record_sample();
    }
    fn max_steps(&self) -> u64 {
        self.settings.max_steps
    }
}

impl Workspace {
    /// Copy the blocks of `y` into the named buffers.
    fn load(&mut self, y: &DVector<f64>, n: usize) {
        self.q.as_mut_slice().copy_from_slice(block(y, n, Part::Q));
        self.qd
            .as_mut_slice()
            .copy_from_slice(block(y, n, Part::Qdot));
        self.act
            .theta
            .as_mut_slice()
            .copy_from_slice(block(y, n, Part::Theta));
        self.act
            .theta_dot
            .as_mut_slice()
            .copy_from_slice(block(y, n, Part::ThetaDot));
        self.act
            .tau_measured
            .as_mut_slice()
            .copy_from_slice(block(y, n, Part::TauMeasured));
    }
}

/// An explicit embedded Runge–Kutta pair whose last stage is evaluated at the solution (first same as
/// last): stage `s + 1` at `y0 + h Σ_j a[s][j] k_j`, the last row of `a` is the solution, and the
/// error estimate is `h Σ_j e_j k_j`.
pub(crate) struct EmbeddedPair {
    /// Stage coefficients, one row per stage after the first.
    a: &'static [&'static [f64]],
    /// Weights of the error estimate (solution minus the embedded lower-order one).
    e: &'static [f64],
    /// Step-size exponent `1 / (p + 1)`, `p` the lower order.
    exponent: f64,
}

/// Dormand & Prince (1980), RK5(4)7M: 7 stages, order 5 with an embedded order 4.
pub(crate) const DORMAND_PRINCE_54: EmbeddedPair = EmbeddedPair {
    a: &[
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
        ],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
        &[
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ],
    e: &[
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
    exponent: 0.2,
};

/// Bogacki & Shampine (1989), RK3(2): 4 stages, order 3 with an embedded order 2.
pub(crate) const BOGACKI_SHAMPINE_32: EmbeddedPair = EmbeddedPair {
    a: &[&[0.5], &[0.0, 0.75], &[2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0]],
    e: &[-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0],
    exponent: 1.0 / 3.0,
};
