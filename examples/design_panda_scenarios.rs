//! How `assets/scenarios/panda_type01.toml` … `panda_type10.toml` were made: the paper's ten Panda
//! experiment types (Table II), with the measured mean ante-impact velocities of Table III.
//!
//! The paper prints neither its configurations nor its push. Each scenario is chosen from inertia-free
//! information only (never from the paper's post-impact velocities, never with an inertia variant):
//!
//! 1. **Impact configuration** `q_c`: the nearest configuration (Euclidean in joint space) to the
//!    Panda's ready pose `q_ready = (0, −π/4, 0, −3π/4, 0, π/2, π/4)` such that
//!    * the tool axis (contact frame z) is tilted from "z-axis aligned with gravity" as Table II says,
//!      by a rotation about the world axis it names;
//!    * the sphere-centre velocity `v = J(q_c) q̇⁻`, with q̇⁻ Table III's bracketed values, points
//!      [`DESCENT_DEG`] = 15° below the motion axis of Table II (+x types 1–4, −x 5–8, −y 9–10), in the
//!      vertical plane through it: towards the plate, and half-way into the 30° cone around the axis.
//!      (Leaving the descent free puts the nearest configuration on a boundary of the cone: grazing,
//!      1° below the horizontal, for types 1–4, and 29° for types 5–10; a boundary is no neutral rule.)
//!    * every joint stays [`LIMIT_MARGIN_RAD`] inside its limits.
//!
//!    Solved by Gauss–Newton on `‖q − q_ready‖²` with the constraints as penalties of weight
//!    [`PENALTY`] (finite-difference Jacobian), from `q_ready`.
//! 2. **Approach** (Sec. IV): start at standstill at `q_0`, push with constant joint torques `τ` on top of
//!    gravity compensation for [`PUSH_S`], then gravity compensation only; joint friction (Gaz et al.
//!    2019) decelerates the robot while it coasts. `q_0` and `τ` (14 unknowns) are solved by Newton's
//!    method on the full flexible-joint simulator so that `(q, q̇)` at `t_c = PUSH_S + COAST_S` equals
//!    `(q_c, q̇⁻)` (14 equations), with the plate out of reach.
//! 3. **Plate**: its top is placed at the sphere's lowest point at `q_c`, so the contact starts at `t_c`.
//!
//! Run: `cargo run --release --example design_panda_scenarios -- assets/scenarios [DESCENT_DEG]` (the
//! second argument, default 15, is for the book's sensitivity study only).

use impact_map::Robot;
use impact_map::assets;
use impact_map::contact::{HuntCrossley, Plate, RegularizedCoulomb};
use impact_map::control::{Controller, JointTorque};
use impact_map::dynamics::{self, Data};
use impact_map::sim::{Environment, JointFriction, SigmoidFriction, SimSettings, Simulator};
use nalgebra::{DMatrix, DVector, Rotation3, Unit, Vector3};
use std::f64::consts::PI;

/// How long the push lasts \[s\].
const PUSH_S: f64 = 0.25;
/// How long the robot coasts under gravity compensation before the contact \[s\].
const COAST_S: f64 = 0.05;
/// Simulated time after the contact \[s\] (the 100 ms fit window and margin).
const AFTER_S: f64 = 0.25;
/// The bound on the motion direction \[deg\]: within 30° of Table II's axis.
const MAX_DIRECTION_DEG: f64 = 30.0;
/// The descent of the contact velocity below the horizontal motion axis \[deg\]: half the admissible
/// cone, a neutral choice made before any post-impact result was seen (the paper does not print it).
const DESCENT_DEG: f64 = 15.0;
/// Distance kept from every joint limit \[rad\].
const LIMIT_MARGIN_RAD: f64 = 0.1;
/// Weight of the constraint penalties.
const PENALTY: f64 = 1e3;
/// Plate side lengths \[m\] and thickness.
const PLATE_SIZE: [f64; 3] = [0.5, 0.5, 0.02];

struct Type {
    k: u32,
    motion: Vector3<f64>,
    axis: Vector3<f64>,
    angle_deg: f64,
    text: &'static str,
}

/// Table II (`assets::paper_table_ii`).
fn types() -> Vec<Type> {
    assets::paper_table_ii()
        .iter()
        .map(|r| Type {
            k: r.number,
            motion: Vector3::from(r.motion),
            axis: Vector3::from(r.tilt_axis),
            angle_deg: r.tilt_deg,
            text: r.description,
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "assets/scenarios".into());
    // a second argument overrides DESCENT_DEG, for the sensitivity study in the book only
    let descent_deg: f64 = match std::env::args().nth(2) {
        Some(a) => a.parse()?,
        None => DESCENT_DEG,
    };
    let robot = assets::panda()?;
    let paper = assets::paper_tables();
    let friction = JointFriction {
        viscous: vec![],
        coulomb: vec![],
        coulomb_speed: 0.01,
        sigmoid: Some(SigmoidFriction::gaz2019_panda()),
    };
    let q_ready = DVector::from_vec(vec![
        0.0,
        -PI / 4.0,
        0.0,
        -3.0 * PI / 4.0,
        0.0,
        PI / 2.0,
        PI / 4.0,
    ]);
    for ty in types() {
        let row = paper.iii(ty.k).ok_or("no Table III row")?;
        let qdm = DVector::from_iterator(7, row.qdot_minus.iter().map(|v| v.to_radians()));
        let tool_axis =
            Rotation3::from_axis_angle(&Unit::new_normalize(ty.axis), ty.angle_deg.to_radians())
                * -Vector3::z();
        let task = Task {
            robot: &robot,
            qdm: &qdm,
            tool_axis,
            motion: ty.motion,
            descent_deg,
        };
        let qc = nearest_configuration(&task, &q_ready)?;
        let (v, tilt_err, dir_deg) = task.measure(&qc);
        let (q0, tau) = shoot(&robot, &friction, &qc, &qdm)?;
        // plate top at the sphere's lowest point at q_c
        let mut data = Data::new(&robot.model);
        dynamics::forward_kinematics(&robot.model, &mut data, &qc)?;
        let (c, _) = impact_map::contact::sphere_centre(&robot, &data).ok_or("no sphere")?;
        let top = c.z - robot.contact.radius;
        let plate_centre = [c.x, c.y, top - PLATE_SIZE[2] / 2.0];
        let fmt = |v: &DVector<f64>| {
            v.iter()
                .map(|x| format!("{x:.6}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let vec3 = |v: &Vector3<f64>| format!("[{:.4}, {:.4}, {:.4}]", v.x, v.y, v.z);
        let sig = SigmoidFriction::gaz2019_panda();
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let toml = format!(
            "# Panda experiment type {k} of the paper (Table II: {text}),\n\
             # aimed at Table III's measured ante-impact velocities q̇⁻ [deg/s] = [{qdm_deg}].\n\
             # Generated by `cargo run --release --example design_panda_scenarios` (that file states the rule):\n\
             # * impact configuration q_c = [{qc}] rad: the nearest to the ready pose with the tool axis\n\
             #   {axis} (Table II's tilt, error {tilt_err:.1e} deg), the sphere-centre velocity J(q_c) q̇⁻ =\n\
             #   {v} m/s ({dir_deg:.1} deg from {motion}, descending, rule: {descent_deg} deg) and every joint {LIMIT_MARGIN_RAD} rad inside its limits;\n\
             # * from standstill at initial.q, joint torques `torque` on top of gravity compensation for {PUSH_S} s,\n\
             #   then gravity compensation only; joint friction (Gaz et al. 2019) acts while the robot coasts\n\
             #   for {COAST_S} s; q0 and the torques solved so that (q, q̇) = (q_c, q̇⁻) at t = {tc} s;\n\
             # * the plate top at the sphere's lowest point at q_c, so the contact starts at t = {tc} s.\n\
             # Nothing here uses the paper's post-impact velocities or an inertia variant.\n\
             name = \"panda_type{k:02}\"\n\
             description = \"Table II type {k}: {text}\"\n\
             robot = \"../panda.toml\"\n\
             duration = {duration}\n\n\
             [initial]\n\
             q = [{q0}]\n\n\
             [plate]\n\
             centre = [{px:.6}, {py:.6}, {pz:.6}]\n\
             size = [{sx}, {sy}, {sz}]\n\
             mu = 0.3\n\n\
             [controller]\n\
             type = \"joint_torque\"\n\
             torque = [{tau}]\n\
             duration = {PUSH_S}\n\n\
             # link-side joint friction of Gaz et al. (2019), supplementary Table I\n\
             [joint_friction.sigmoid]\n\
             phi1 = [{p1}]\n\
             phi2 = [{p2}]\n\
             phi3 = [{p3}]\n",
            k = ty.k,
            text = ty.text,
            qdm_deg = list(&row.qdot_minus),
            qc = fmt(&qc),
            axis = vec3(&tool_axis),
            v = vec3(&v),
            motion = vec3(&ty.motion),
            tc = PUSH_S + COAST_S,
            duration = PUSH_S + COAST_S + AFTER_S,
            q0 = fmt(&q0),
            px = plate_centre[0],
            py = plate_centre[1],
            pz = plate_centre[2],
            sx = PLATE_SIZE[0],
            sy = PLATE_SIZE[1],
            sz = PLATE_SIZE[2],
            tau = fmt(&tau),
            p1 = list(&sig.phi1),
            p2 = list(&sig.phi2),
            p3 = list(&sig.phi3),
        );
        let path = format!("{dir}/panda_type{:02}.toml", ty.k);
        std::fs::write(&path, toml)?;
        println!(
            "wrote {path}: q_c = {:.3?}, |q_c - q_ready| = {:.3} rad, v = {} m/s ({dir_deg:.1} deg), tilt error {tilt_err:.1e} deg, tau = {:.2?}",
            qc.as_slice(),
            (&qc - &q_ready).norm(),
            vec3(&v),
            tau.as_slice()
        );
    }
    Ok(())
}

struct Task<'a> {
    robot: &'a Robot,
    qdm: &'a DVector<f64>,
    tool_axis: Vector3<f64>,
    motion: Vector3<f64>,
    descent_deg: f64,
}

impl Task<'_> {
    /// The contact-velocity direction the rule asks for: [`DESCENT_DEG`] below the motion axis, in
    /// the vertical plane through it.
    fn direction(&self) -> Vector3<f64> {
        let d = self.descent_deg.to_radians();
        self.motion * d.cos() - Vector3::z() * d.sin()
    }

    /// Sphere-centre velocity `J(q) q̇⁻` [m/s], tool-axis error \[deg\] and direction angle \[deg\].
    fn measure(&self, q: &DVector<f64>) -> (Vector3<f64>, f64, f64) {
        let model = &self.robot.model;
        let mut data = Data::new(model);
        dynamics::forward_kinematics(model, &mut data, q).expect("finite q");
        let frame = self.robot.contact.frame;
        let pose = dynamics::frame_pose(model, &data, frame);
        let z = pose.rotation * Vector3::z();
        let (c, body) = impact_map::contact::sphere_centre(self.robot, &data).expect("sphere");
        let mut jac = DMatrix::zeros(6, 7);
        dynamics::point_jacobian(model, &data, Some(body), &c, &mut jac);
        let v: Vector3<f64> = (jac.rows(0, 3) * self.qdm).fixed_rows::<3>(0).into_owned();
        let tilt = z.angle(&self.tool_axis).to_degrees();
        let dir = v.angle(&self.motion).to_degrees();
        (v, tilt, dir)
    }

    /// Penalty residuals: posture, tilt, direction, descent, limits.
    fn residuals(&self, q: &DVector<f64>, q_ready: &DVector<f64>) -> DVector<f64> {
        let model = &self.robot.model;
        let mut data = Data::new(model);
        dynamics::forward_kinematics(model, &mut data, q).expect("finite q");
        let pose = dynamics::frame_pose(model, &data, self.robot.contact.frame);
        let z = pose.rotation * Vector3::z();
        let (v, _, _) = self.measure(q);
        let mut r = Vec::with_capacity(7 + 3 + 2 + 14);
        r.extend((q - q_ready).iter().copied());
        r.extend((z - self.tool_axis).iter().map(|e| PENALTY * e));
        let target = self.direction();
        r.extend((v / v.norm() - target).iter().map(|e| PENALTY * e));
        for (i, j) in model.joints().iter().enumerate() {
            r.push(PENALTY * (q[i] - (j.limits.upper - LIMIT_MARGIN_RAD)).max(0.0));
            r.push(PENALTY * ((j.limits.lower + LIMIT_MARGIN_RAD) - q[i]).max(0.0));
        }
        DVector::from_vec(r)
    }
}

/// Gauss–Newton on the penalty residuals from `q_ready`.
fn nearest_configuration(task: &Task, q_ready: &DVector<f64>) -> Result<DVector<f64>, String> {
    let mut q = q_ready.clone();
    for _ in 0..200 {
        let r = task.residuals(&q, q_ready);
        let h = 1e-7;
        let mut jac = DMatrix::zeros(r.len(), 7);
        for i in 0..7 {
            let mut qp = q.clone();
            qp[i] += h;
            let rp = task.residuals(&qp, q_ready);
            jac.set_column(i, &((rp - &r) / h));
        }
        let a = jac.transpose() * &jac + DMatrix::identity(7, 7) * 1e-9;
        let dq = a
            .cholesky()
            .ok_or("singular Gauss-Newton step")?
            .solve(&(-(jac.transpose() * &r)));
        // halve the step until the cost decreases
        let cost = r.norm_squared();
        let mut s = 1.0;
        let mut next = &q + &dq * s;
        while task.residuals(&next, q_ready).norm_squared() > cost && s > 1e-6 {
            s *= 0.5;
            next = &q + &dq * s;
        }
        q = next;
        if dq.norm() * s < 1e-12 {
            break;
        }
    }
    let (_, tilt, dir) = task.measure(&q);
    if tilt > 0.01 || dir > MAX_DIRECTION_DEG {
        return Err(format!(
            "no configuration found: tilt error {tilt} deg, direction {dir} deg"
        ));
    }
    Ok(q)
}

/// `(q, q̇)` at the contact time from standstill at `q0` with the push `tau`, plate out of reach.
fn approach(
    robot: &Robot,
    friction: &JointFriction,
    q0: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<(DVector<f64>, DVector<f64>), Box<dyn std::error::Error>> {
    let env = Environment {
        plate: Plate::new(
            Vector3::new(0.5, 0.0, -10.0),
            Vector3::from(PLATE_SIZE),
            Vector3::zeros(),
        ),
        contact_law: HuntCrossley::default(),
        friction: RegularizedCoulomb::default(),
        joint_friction: Some(friction.clone()),
    };
    let ctl = Controller::JointTorque(JointTorque::new(robot, tau.clone(), PUSH_S));
    let mut sim = Simulator::new(
        robot.clone(),
        env,
        ctl,
        q0.clone(),
        DVector::zeros(7),
        SimSettings::default(),
    )?;
    sim.run(PUSH_S + COAST_S)?;
    Ok((sim.q(), sim.qdot()))
}

/// Newton's method on `(q0, τ)` so that the approach ends at `(q_c, q̇⁻)`.
fn shoot(
    robot: &Robot,
    friction: &JointFriction,
    qc: &DVector<f64>,
    qdm: &DVector<f64>,
) -> Result<(DVector<f64>, DVector<f64>), Box<dyn std::error::Error>> {
    // rigid first guess: constant acceleration during the push, then coasting
    let mut data = Data::new(&robot.model);
    let m = dynamics::crba(&robot.model, &mut data, qc)?.clone();
    let mut x = DVector::zeros(14);
    x.rows_mut(0, 7)
        .copy_from(&(qc - qdm * (PUSH_S / 2.0 + COAST_S)));
    x.rows_mut(7, 7).copy_from(&(m * qdm / PUSH_S));
    // velocities weighted by a time scale so both halves count alike
    let scale = 0.1;
    let residual = |x: &DVector<f64>| -> Result<DVector<f64>, Box<dyn std::error::Error>> {
        let (q, qd) = approach(
            robot,
            friction,
            &x.rows(0, 7).into_owned(),
            &x.rows(7, 7).into_owned(),
        )?;
        let mut r = DVector::zeros(14);
        r.rows_mut(0, 7).copy_from(&(q - qc));
        r.rows_mut(7, 7).copy_from(&((qd - qdm) * scale));
        Ok(r)
    };
    for it in 0..20 {
        let r = residual(&x)?;
        let qd_err_deg = (r.rows(7, 7) / scale).amax().to_degrees();
        let q_err = r.rows(0, 7).amax();
        eprintln!(
            "  Newton {it}: |q - q_c| {q_err:.2e} rad, |qdot - qdot_minus| {qd_err_deg:.3e} deg/s"
        );
        if q_err < 1e-6 && qd_err_deg < 1e-3 {
            return Ok((x.rows(0, 7).into_owned(), x.rows(7, 7).into_owned()));
        }
        let mut jac = DMatrix::zeros(14, 14);
        for i in 0..14 {
            let h = if i < 7 { 1e-6 } else { 1e-4 };
            let mut xp = x.clone();
            xp[i] += h;
            jac.set_column(i, &((residual(&xp)? - &r) / h));
        }
        let dx = jac.lu().solve(&(-&r)).ok_or("singular shooting Jacobian")?;
        x += dx;
    }
    Err("the approach did not converge".into())
}
