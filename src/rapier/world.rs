//! [`RapierWorld`]: the Rapier multibody robot, its series-elastic joints, the plate and the monitor.

use super::{ImpactMonitor, ImpactReport};
use crate::actuation::{ActuatorState, link_torque, motor_derivatives, torque_loop_update};
use crate::control::Controller;
use crate::convert::{to_glam_mat, to_glam_pose, to_glam_vec};
use crate::dynamics::{self, Data, InputError};
use crate::model::{Geometry, JointKind, Robot};
use crate::sim::{Environment, Recording, Scenario, SimError};
use nalgebra::{DMatrix, DVector, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    ActiveHooks, BroadPhaseBvh, CCDSolver, ColliderBuilder, ColliderHandle, ColliderSet,
    GenericJointBuilder, ImpulseJointSet, IntegrationParameters, IslandManager, JointAxesMask,
    MassProperties, MultibodyJointHandle, MultibodyJointSet, NarrowPhase, PairFilterContext,
    PhysicsHooks, PhysicsPipeline, RigidBodyBuilder, RigidBodyHandle, RigidBodySet, SoftBodySet,
    SolverFlags,
};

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

/// Settings of the Rapier world. `Default`: 4 kHz physics (the torque-loop rate), 4 Rapier solver
/// sub-steps, 20 sub-steps (12.5 µs) near and in contact with Hunt–Crossley, Rapier contact.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RapierSettings {
    /// Physics rate [Hz]; default 4000. The torque loop, controller and recording periods must be multiples.
    pub physics_hz: f64,
    /// Rapier's `num_solver_iterations` (its internal sub-steps) per pipeline step; default 1.
    pub solver_iterations: usize,
    /// Pipeline steps per physics period, each with the joint torques re-evaluated (the explicit
    /// series-elastic coupling needs it: the joint-7 spring mode is ≈ 1.4 krad/s); default 4.
    pub coupling_substeps: usize,
    /// Steps per physics period near and in contact with the Hunt–Crossley law; default 20.
    pub contact_substeps: usize,
    /// Contact law; default Rapier's.
    pub contact: ContactMode,
    /// Restitution of the sphere and the plate in Rapier's contact [-]; default 0 (inelastic, eq 14).
    pub restitution: f64,
}

impl Default for RapierSettings {
    fn default() -> Self {
        Self {
            physics_hz: 4000.0,
            solver_iterations: 1,
            coupling_substeps: 4,
            contact_substeps: 20,
            contact: ContactMode::Rapier,
            restitution: 0.0,
        }
    }
}

/// Errors of the Rapier world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RapierError {
    /// Rates or vectors that do not fit.
    #[error("rapier world: {0}")]
    Settings(String),
    /// Bad input vectors.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The state turned non-finite or diverged.
    #[error("rapier world, t = {time:.6} s: {quantity} is not finite or exceeds 100 rad/s")]
    Diverged {
        /// Time [s].
        time: f64,
        /// The quantity.
        quantity: String,
    },
}

impl From<SimError> for RapierError {
    fn from(e: SimError) -> Self {
        RapierError::Settings(e.to_string())
    }
}

/// The sphere–plate contact from our kinematics.
#[derive(Clone, Copy, Debug)]
struct SphereContact {
    penetration: f64,
    point: Vector3<f64>,
    normal: Vector3<f64>,
    velocity: Vector3<f64>,
    body: usize,
}

/// The sphere–plate contact as the engine sees it, for display and for callers that react to contact:
/// the current contact or, once it has ended, the last one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactState {
    /// Whether the sphere touches the plate now.
    pub active: bool,
    /// Time of the contact start [s].
    pub start_time: f64,
    /// Contact point on the plate surface, world frame [m].
    pub point: Vector3<f64>,
    /// Unit normal out of the plate, world frame.
    pub normal: Vector3<f64>,
    /// Penetration depth of the sphere into the plate [m] (positive in contact).
    pub penetration: f64,
    /// Normal contact force of the last pipeline step [N]: Hunt–Crossley (6), or Rapier's normal impulse
    /// divided by the step.
    pub normal_force: f64,
    /// Normal impulse accumulated since the contact start [N·s] (`∫ f_n dt`). Beware comparing it with
    /// the rigid map's `Λ_N` (eqs 12–13): on the Panda the contact first takes an impulse close to `Λ_N`
    /// of `M + B_θ` within 0.5 ms, then the joint springs keep pushing the links onto the plate for a few
    /// ms more (`tests/rapier.rs` prints the history).
    pub impulse: f64,
    /// End time of the contact [s], `None` while it lasts.
    pub end_time: Option<f64>,
}

/// Drops Rapier's solver contact between the sphere and the plate (Hunt–Crossley mode).
struct DropPlateContact {
    sphere: ColliderHandle,
    plate: ColliderHandle,
}

impl PhysicsHooks for DropPlateContact {
    fn filter_contact_pair(&self, c: &PairFilterContext) -> Option<SolverFlags> {
        let pair = (c.collider1, c.collider2);
        if pair == (self.sphere, self.plate) || pair == (self.plate, self.sphere) {
            None
        } else {
            Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
        }
    }
}

/// A scenario in a Rapier world.
pub struct RapierWorld {
    robot: Robot,
    env: Environment,
    settings: RapierSettings,
    controller: Controller,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    params: IntegrationParameters,
    hooks: DropPlateContact,
    base: RigidBodyHandle,
    links: Vec<RigidBodyHandle>,
    mb: MultibodyJointHandle,
    /// Multibody link id and generalized-velocity index of each model body.
    link_ids: Vec<(usize, usize)>,
    sphere: ColliderHandle,
    act: ActuatorState,
    u: DVector<f64>,
    step: u64,
    loop_every: u64,
    control_every: u64,
    record_every: u64,
    data: Data,
    jac: DMatrix<f64>,
    q: DVector<f64>,
    qd: DVector<f64>,
    tau: DVector<f64>,
    in_contact: bool,
    near: bool,
    impact_count: usize,
    monitor: ImpactMonitor,
    recording: Recording,
    last_force: f64,
    last_penetration: f64,
    contact_state: Option<ContactState>,
    touching_sub: bool,
}

fn period(rate: f64, physics: f64, what: &str) -> Result<u64, RapierError> {
    let k = (physics / rate).round();
    if k < 1.0 || (k * rate - physics).abs() > 1e-6 * physics {
        return Err(RapierError::Settings(format!(
            "{what} rate {rate} Hz does not divide the physics rate {physics} Hz"
        )));
    }
    Ok(k as u64)
}

impl RapierWorld {
    /// Build the world of `scenario` (its robot, plate, controller and initial state).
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
            settings,
        )
    }

    /// Build a world for `robot` against the environment's plate, starting at `(q0, q̇0)` with the motors
    /// at equilibrium under the controller's first command.
    pub fn new(
        robot: Robot,
        env: Environment,
        mut controller: Controller,
        q0: &DVector<f64>,
        qdot0: &DVector<f64>,
        settings: RapierSettings,
    ) -> Result<Self, RapierError> {
        let model = &robot.model;
        let n = model.nv();
        dynamics::check_vector(model, "q0", q0)?;
        dynamics::check_vector(model, "qdot0", qdot0)?;
        if !(settings.physics_hz.is_finite() && settings.physics_hz > 0.0)
            || settings.solver_iterations == 0
            || settings.contact_substeps == 0
            || settings.coupling_substeps == 0
        {
            return Err(RapierError::Settings("physics_hz, solver_iterations, coupling_substeps and contact_substeps must be positive, restitution in [0, 1]".into()));
        }
        let loop_hz = robot.actuators.joints[0].torque_loop_hz;
        let loop_every = period(loop_hz, settings.physics_hz, "torque-loop")?;
        let control_every = period(
            crate::control::DEFAULT_CONTROL_HZ,
            settings.physics_hz,
            "control",
        )?;
        let record_every = period(1000.0, settings.physics_hz, "record")?;

        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut multibody_joints = MultibodyJointSet::new();
        let base = bodies.insert(RigidBodyBuilder::fixed());
        // links with exact mass properties (colliders carry no density)
        let mut links = Vec::with_capacity(n);
        for b in model.bodies() {
            let mp = MassProperties::with_inertia_matrix(
                to_glam_vec(&b.com),
                b.mass,
                to_glam_mat(&b.inertia),
            );
            links.push(
                bodies.insert(
                    RigidBodyBuilder::dynamic()
                        .can_sleep(false)
                        .additional_mass_properties(mp),
                ),
            );
        }
        let mut mb = None;
        for (i, j) in model.joints().iter().enumerate() {
            let parent = j.parent.map_or(base, |p| links[p]);
            let a_rot = Rotation::from_rotation_arc(Vector::X, to_glam_vec(&j.axis.into_inner()));
            let origin = to_glam_pose(&j.origin);
            let mask = match j.kind {
                JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
                _ => JointAxesMask::LOCKED_REVOLUTE_AXES,
            };
            let joint = GenericJointBuilder::new(mask)
                .local_frame1(Pose::from_parts(
                    origin.translation,
                    origin.rotation * a_rot,
                ))
                .local_frame2(Pose::from_rotation(a_rot))
                .contacts_enabled(false)
                .build();
            let h = multibody_joints
                .insert(parent, links[i], joint, true)
                .ok_or_else(|| {
                    RapierError::Settings(format!(
                        "joint '{}' cannot be added to the multibody",
                        j.name
                    ))
                })?;
            mb = Some(h);
        }
        let mb = mb.ok_or_else(|| RapierError::Settings("the robot has no joint".into()))?;
        // the end-effector sphere (the contact spec), and the URDF collision geometry
        let r = robot.contact.radius;
        let cframe = &model.frames()[robot.contact.frame];
        let cbody = cframe.body.ok_or_else(|| {
            RapierError::Settings("the contact frame is fixed to the base".into())
        })?;
        let centre_in_body = cframe.placement * nalgebra::Point3::new(0.0, 0.0, -r);
        let sphere = colliders.insert_with_parent(
            ColliderBuilder::ball(r)
                .translation(to_glam_vec(&centre_in_body.coords))
                .density(0.0)
                .friction(env.friction.mu)
                .restitution(settings.restitution),
            links[cbody],
            &mut bodies,
        );
        for s in model.collisions() {
            let f = &model.frames()[s.frame];
            let pose = f.placement * s.origin;
            let builder = match &s.geometry {
                Geometry::Sphere { radius } => {
                    if f.body == Some(cbody)
                        && (radius - r).abs() < 1e-12
                        && (pose.translation.vector - centre_in_body.coords).norm() < 1e-9
                    {
                        continue; // the contact sphere itself
                    }
                    ColliderBuilder::ball(*radius)
                }
                Geometry::Box { size } => {
                    ColliderBuilder::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0)
                }
                Geometry::Cylinder { radius, length } => {
                    ColliderBuilder::cylinder(length / 2.0, *radius)
                }
                Geometry::Capsule { radius, length } => {
                    ColliderBuilder::capsule_z(length / 2.0, *radius)
                }
                _ => continue,
            };
            // URDF cylinders and capsules are along z; rapier's cylinder is along y
            let pose = match &s.geometry {
                Geometry::Cylinder { .. } => {
                    pose * nalgebra::Rotation3::from_axis_angle(
                        &Vector3::x_axis(),
                        std::f64::consts::FRAC_PI_2,
                    )
                }
                _ => pose,
            };
            let parent = f.body.map_or(base, |b| links[b]);
            colliders.insert_with_parent(
                builder.position(to_glam_pose(&pose)).density(0.0),
                parent,
                &mut bodies,
            );
        }
        // the plate
        let plate_body =
            bodies.insert(RigidBodyBuilder::fixed().pose(to_glam_pose(&env.plate.pose)));
        let hx = env.plate.half_extents;
        let mut plate_builder = ColliderBuilder::cuboid(hx.x, hx.y, hx.z)
            .friction(env.friction.mu)
            .restitution(settings.restitution);
        if settings.contact == ContactMode::HuntCrossley {
            plate_builder = plate_builder.active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS);
        }
        let plate = colliders.insert_with_parent(plate_builder, plate_body, &mut bodies);

        // initial state, no Rapier joint damping, no self contacts
        let link_ids: Vec<(usize, usize)>;
        {
            let (m, _) = multibody_joints.get_mut(mb).expect("inserted");
            m.forward_kinematics(&bodies, true);
            m.set_self_contacts_enabled(false);
            m.damping_mut().fill(0.0);
            let ids: Vec<(usize, usize)> = links
                .iter()
                .map(|h| {
                    let l = m
                        .links()
                        .find(|l| l.rigid_body_handle() == *h)
                        .expect("every link is in the multibody");
                    (l.link_id(), l.assembly_id())
                })
                .collect();
            let mut disp = vec![0.0; m.ndofs()];
            for (i, &(_, a)) in ids.iter().enumerate() {
                disp[a] = q0[i];
            }
            m.apply_displacements(&disp);
            for (i, &(_, a)) in ids.iter().enumerate() {
                m.generalized_velocity_mut()[a] = qdot0[i];
            }
            m.forward_kinematics(&bodies, false);
            m.update_rigid_bodies(&mut bodies, true);
            link_ids = ids;
        }
        for h in &links {
            bodies[*h].recompute_mass_properties_from_colliders(&colliders);
        }
        let mut u = DVector::zeros(n);
        controller.torque(&robot, 0.0, q0, qdot0, None, &mut u)?;
        let act = ActuatorState::at_equilibrium(&robot.actuators, q0, qdot0, &u);
        let params = IntegrationParameters {
            num_solver_iterations: settings.solver_iterations,
            // exact contact distances for the contact-start test (recycled points can be stale by centimetres)
            contact_recycling: false,
            dt: 1.0 / settings.physics_hz,
            ..Default::default()
        };
        let monitor = ImpactMonitor::new(&robot);
        Ok(Self {
            data: Data::new(model),
            jac: DMatrix::zeros(6, n),
            q: q0.clone(),
            qd: qdot0.clone(),
            tau: DVector::zeros(n),
            recording: Recording::new(n),
            env,
            settings,
            controller,
            bodies,
            colliders,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints,
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            params,
            hooks: DropPlateContact { sphere, plate },
            base,
            links,
            mb,
            link_ids,
            sphere,
            act,
            u,
            step: 0,
            loop_every,
            control_every,
            record_every,
            in_contact: false,
            near: false,
            impact_count: 0,
            monitor,
            robot,
            last_force: 0.0,
            last_penetration: -1.0,
            contact_state: None,
            touching_sub: false,
        })
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.step as f64 / self.settings.physics_hz
    }
    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    /// Joint positions read from the multibody [rad].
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
        self.impact_count
    }
    /// The current sphere–plate contact, or the last one once it has ended; `None` before the first.
    pub fn contact(&self) -> Option<&ContactState> {
        self.contact_state.as_ref()
    }
    /// The recording (simulator format, 1 kHz).
    pub fn recording(&self) -> &Recording {
        &self.recording
    }
    /// The rigid-body handles of the links (model body order) and of the fixed base.
    pub fn link_handles(&self) -> (&[RigidBodyHandle], RigidBodyHandle) {
        (&self.links, self.base)
    }
    /// The Rapier bodies.
    pub fn bodies(&self) -> &RigidBodySet {
        &self.bodies
    }

    /// The multibody's joint-space mass matrix rebuilt from its body Jacobians (linear rows at the link
    /// CoM, world frame) and the link mass properties: `M = Σ Jᵢᵀ diag(mᵢ, Iᵢ) Jᵢ` [kg·m²], model order.
    pub fn mass_matrix_from_jacobians(&self) -> DMatrix<f64> {
        let n = self.robot.model.nv();
        let (m, _) = self.multibody_joints.get(self.mb).expect("inserted");
        let mut out = DMatrix::zeros(n, n);
        for (i, h) in self.links.iter().enumerate() {
            let rb = &self.bodies[*h];
            let (link_id, _) = self.link_ids[i];
            let jac = m.body_jacobian(link_id);
            let mass = rb.mass();
            let rot = crate::convert::from_glam_rot(*rb.rotation()).to_rotation_matrix();
            let li = rb
                .mass_properties()
                .local_mprops
                .reconstruct_inertia_matrix();
            let li = nalgebra::Matrix3::new(
                li.x_axis.x,
                li.y_axis.x,
                li.z_axis.x,
                li.x_axis.y,
                li.y_axis.y,
                li.z_axis.y,
                li.x_axis.z,
                li.y_axis.z,
                li.z_axis.z,
            );
            let iw = rot.matrix() * li * rot.matrix().transpose();
            let mut w = DMatrix::zeros(6, 6);
            for k in 0..3 {
                w[(k, k)] = mass;
            }
            w.view_mut((3, 3), (3, 3)).copy_from(&iw);
            let mut jm = DMatrix::zeros(6, n);
            for (b, &(_, a)) in self.link_ids.iter().enumerate() {
                for r in 0..6 {
                    jm[(r, b)] = jac[(r, a)];
                }
            }
            out += jm.transpose() * w * jm;
        }
        out
    }

    /// Set the joint positions (and zero velocities) of the multibody, for tests [rad].
    pub fn set_configuration(&mut self, q: &DVector<f64>) {
        let (m, _) = self.multibody_joints.get_mut(self.mb).expect("inserted");
        let mut disp = vec![0.0; m.ndofs()];
        for (i, &(link_id, a)) in self.link_ids.iter().enumerate() {
            let cur = m.link(link_id).map_or(0.0, |l| {
                coord(l.joint().coords(), self.robot.model.joints()[i].kind)
            });
            disp[a] = q[i] - cur;
        }
        m.apply_displacements(&disp);
        m.generalized_velocity_mut().fill(0.0);
        m.forward_kinematics(&self.bodies, false);
        m.update_rigid_bodies(&mut self.bodies, true);
        self.read_state();
    }

    fn read_state(&mut self) {
        let (m, _) = self.multibody_joints.get(self.mb).expect("inserted");
        let v = m.generalized_velocity();
        for (i, &(link_id, a)) in self.link_ids.iter().enumerate() {
            self.q[i] = m.link(link_id).map_or(0.0, |l| {
                coord(l.joint().coords(), self.robot.model.joints()[i].kind)
            });
            self.qd[i] = v[a];
        }
    }

    /// Sphere–plate contact from our kinematics at the current `q`: (penetration, point, normal, point velocity, body).
    fn contact_geometry(&mut self) -> Option<SphereContact> {
        let model = &self.robot.model;
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut self.data, &self.q);
        let frame = self.robot.contact.frame;
        let pose = dynamics::frame_pose(model, &self.data, frame);
        let body = model.frames()[frame].body.expect("checked at build");
        let r = self.robot.contact.radius;
        let centre = pose.translation.vector - pose.rotation * Vector3::z() * r;
        let c = self.env.plate.sphere_contact(&centre, r, 0.05)?;
        dynamics::point_jacobian(model, &self.data, Some(body), &c.point, &mut self.jac);
        let v = (0..model.nv()).fold(Vector3::zeros(), |acc, j| {
            acc + Vector3::new(self.jac[(0, j)], self.jac[(1, j)], self.jac[(2, j)]) * self.qd[j]
        });
        Some(SphereContact {
            penetration: c.penetration,
            point: c.point,
            normal: c.normal,
            velocity: v,
            body,
        })
    }

    /// Normal impulse Rapier's solver applied between the sphere and the plate in the last pipeline step [N·s].
    fn rapier_impulse(&self) -> f64 {
        self.narrow_phase
            .contact_pair(self.sphere, self.hooks.plate)
            .map_or(0.0, |p| p.total_impulse_magnitude())
    }

    /// Update the contact state after a pipeline step of length `h`.
    /// `t` is the start of the pipeline step [s].
    fn update_contact_state(
        &mut self,
        t: f64,
        now: bool,
        hc: bool,
        h: f64,
        geom: Option<SphereContact>,
    ) {
        let impulse = if hc {
            // the force of apply_forces acted over the whole step
            self.last_force * h
        } else {
            self.rapier_impulse()
        };
        if now {
            let start = !self.touching_sub;
            let st = self.contact_state.get_or_insert(ContactState {
                active: true,
                start_time: t,
                point: Vector3::zeros(),
                normal: Vector3::z(),
                penetration: 0.0,
                normal_force: 0.0,
                impulse: 0.0,
                end_time: None,
            });
            if start {
                st.start_time = t;
                st.impulse = 0.0;
            }
            st.active = true;
            st.end_time = None;
            st.impulse += impulse;
            st.normal_force = impulse / h;
            if let Some(g) = geom {
                st.point = g.point;
                st.normal = g.normal;
                st.penetration = g.penetration;
            }
        } else if let Some(st) = self.contact_state.as_mut() {
            if st.active {
                st.end_time = Some(t);
            }
            st.active = false;
            st.normal_force = 0.0;
            if let Some(g) = geom {
                st.penetration = g.penetration;
            }
        }
        self.touching_sub = now;
    }

    fn rapier_touching(&self) -> bool {
        self.narrow_phase
            .contact_pair(self.sphere, self.hooks.plate)
            .is_some_and(|p| {
                p.manifolds()
                    .iter()
                    .any(|m| m.points.iter().any(|c| c.dist <= 0.0))
            })
    }

    /// Advance one physics period (1/physics_hz); returns the impact reports completed in it.
    pub fn step(&mut self) -> Result<Vec<ImpactReport>, RapierError> {
        let mut reports = Vec::new();
        let t = self.time();
        if self.step.is_multiple_of(self.control_every) {
            self.controller.torque(
                &self.robot,
                t,
                &self.q,
                &self.qd,
                if self.impact_count > 0 { Some(t) } else { None },
                &mut self.u,
            )?;
        }
        if self.step.is_multiple_of(self.loop_every) {
            torque_loop_update(&self.robot.actuators, &self.q, &self.u, &mut self.act);
        }
        if self.step.is_multiple_of(self.record_every) {
            self.record();
        }
        let hc = self.settings.contact == ContactMode::HuntCrossley;
        let subs = if hc && (self.in_contact || self.near) {
            self.settings
                .contact_substeps
                .max(self.settings.coupling_substeps)
        } else {
            self.settings.coupling_substeps
        };
        let h = 1.0 / (self.settings.physics_hz * subs as f64);
        self.params.dt = h;
        let (q_before, qd_before) = (self.q.clone(), self.qd.clone());
        let mut touching = false;
        let mut contact_info = None;
        for k in 0..subs {
            // coupling: the link feels the spring of the motor state at the start of the step; the motor
            // state is then integrated against the mid-step link state (q, q̇ averaged over the step).
            // Start-of-step and end-of-step link states give first-order errors of opposite sign; the
            // average is second order (the free-motion test halves the step to check it).
            let (q0, qd0) = (self.q.clone(), self.qd.clone());
            let act = self.act.clone();
            self.apply_forces(hc, &act);
            self.pipeline.step(
                to_glam_vec(&self.robot.model.gravity()),
                &self.params,
                &mut self.islands,
                &mut self.broad_phase,
                &mut self.narrow_phase,
                &mut self.bodies,
                &mut self.colliders,
                &mut self.impulse_joints,
                &mut self.multibody_joints,
                &mut self.soft_bodies,
                &mut self.ccd,
                &self.hooks,
                &(),
            );
            self.read_state();
            let q_mid = (&q0 + &self.q) * 0.5;
            let qd_mid = (&qd0 + &self.qd) * 0.5;
            self.act = self.motor_state_after(h, &q_mid, &qd_mid);
            let geom = self.contact_geometry();
            self.near = geom.is_some_and(|g| {
                let (pen, n, v) = (g.penetration, g.normal, g.velocity);
                pen > -(2.0 * (-n.dot(&v)).max(0.0) / self.settings.physics_hz + 1e-7)
            });
            let now = if hc {
                geom.is_some_and(|g| g.penetration > 0.0)
            } else {
                self.rapier_touching()
            };
            if now && !touching {
                contact_info = geom.map(|g| (g.point, g.normal));
            }
            touching |= now;
            self.update_contact_state(t + k as f64 * h, now, hc, h, geom);
            if let Some(SphereContact {
                penetration: pen, ..
            }) = geom
            {
                self.last_penetration = pen;
            }
            self.check()?;
        }
        self.step += 1;
        let t_after = self.time();
        match (self.in_contact, touching) {
            (false, true) => {
                self.impact_count += 1;
                let (p, n) = contact_info.unwrap_or((Vector3::zeros(), Vector3::z()));
                self.monitor.contact_started(
                    &self.robot,
                    t_after,
                    &q_before,
                    &qd_before,
                    p,
                    n,
                    self.env.friction.mu,
                );
            }
            (true, false) => self.monitor.contact_ended(t_after),
            _ => {}
        }
        self.in_contact = touching;
        if let Some(r) = self.monitor.sample(t_after, &self.q) {
            reports.push(r);
        }
        Ok(reports)
    }

    /// Run for `duration` [s]; returns every impact report.
    pub fn run(&mut self, duration: f64) -> Result<Vec<ImpactReport>, RapierError> {
        let steps = (duration * self.settings.physics_hz).round() as u64;
        let mut out = Vec::new();
        for _ in 0..steps {
            out.extend(self.step()?);
        }
        self.record();
        Ok(out)
    }

    /// Joint torques τ_J on the links (equal and opposite on parent and child about the world joint
    /// axis) and, with Hunt–Crossley, the contact force on the sphere's link.
    fn apply_forces(&mut self, hc: bool, act: &ActuatorState) {
        let model = &self.robot.model;
        link_torque(&self.robot.actuators, &self.q, &self.qd, act, &mut self.tau);
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut self.data, &self.q);
        for h in &self.links {
            let rb = &mut self.bodies[*h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (i, j) in model.joints().iter().enumerate() {
            let s = self.data.motion_subspace[i];
            match j.kind {
                JointKind::Prismatic => {
                    let f = to_glam_vec(&(s.lin * self.tau[i]));
                    self.bodies[self.links[i]].add_force(f, false);
                    if let Some(p) = j.parent {
                        self.bodies[self.links[p]].add_force(-f, false);
                    }
                }
                _ => {
                    let t = to_glam_vec(&(s.ang * self.tau[i]));
                    self.bodies[self.links[i]].add_torque(t, false);
                    if let Some(p) = j.parent {
                        self.bodies[self.links[p]].add_torque(-t, false);
                    }
                }
            }
        }
        self.last_force = 0.0;
        if hc
            && let Some(SphereContact {
                penetration: pen,
                point,
                normal: n,
                velocity: v,
                body,
            }) = self.contact_geometry()
            && pen > 0.0
        {
            let vn = n.dot(&v);
            let f_n = self.env.contact_law.normal_force(pen, -vn);
            let f = n * f_n + self.env.friction.force(f_n, &(v - n * vn));
            self.last_force = f_n;
            self.bodies[self.links[body]].add_force_at_point(
                to_glam_vec(&f),
                to_glam_vec(&point),
                false,
            );
        }
    }

    /// The motor state `(θ, θ̇, τ_m)` after `h` with the link state `(q, q̇)` held (eq 3 + sensor
    /// low-pass, the simulator's functions), by RK4.
    fn motor_state_after(&self, h: f64, q: &DVector<f64>, qd: &DVector<f64>) -> ActuatorState {
        let p = &self.robot.actuators;
        let n = q.len();
        let base = &self.act;
        let (mut thdd, mut tmd) = (DVector::zeros(n), DVector::zeros(n));
        let mut st = base.clone();
        let mut k: Vec<(DVector<f64>, DVector<f64>, DVector<f64>)> = Vec::with_capacity(4);
        for stage in 0..4 {
            let c = [0.0, 0.5, 0.5, 1.0][stage] * h;
            if stage > 0 {
                let (dth, dthd, dtm) = &k[stage - 1];
                st.theta = &base.theta + dth * c;
                st.theta_dot = &base.theta_dot + dthd * c;
                st.tau_measured = &base.tau_measured + dtm * c;
            }
            motor_derivatives(p, q, qd, &st, &mut thdd, &mut tmd);
            k.push((st.theta_dot.clone(), thdd.clone(), tmd.clone()));
        }
        let mut out = base.clone();
        for (x, i) in [
            (&mut out.theta, 0usize),
            (&mut out.theta_dot, 1),
            (&mut out.tau_measured, 2),
        ] {
            let pick = |e: &(DVector<f64>, DVector<f64>, DVector<f64>)| -> DVector<f64> {
                match i {
                    0 => e.0.clone(),
                    1 => e.1.clone(),
                    _ => e.2.clone(),
                }
            };
            *x += (pick(&k[0]) + pick(&k[1]) * 2.0 + pick(&k[2]) * 2.0 + pick(&k[3])) * (h / 6.0);
        }
        out
    }

    fn check(&self) -> Result<(), RapierError> {
        for (name, v) in [("qdot", &self.qd), ("theta_dot", &self.act.theta_dot)] {
            if let Some(j) = v.iter().position(|x| !x.is_finite() || x.abs() > 100.0) {
                return Err(RapierError::Diverged {
                    time: self.time(),
                    quantity: format!("{name}[{j}]"),
                });
            }
        }
        Ok(())
    }

    fn record(&mut self) {
        let r = &mut self.recording;
        let t = self.step as f64 / self.settings.physics_hz;
        if r.t.last().is_some_and(|&x| x >= t) {
            return;
        }
        r.t.push(t);
        r.q.extend(self.q.iter());
        r.qdot.extend(self.qd.iter());
        r.theta.extend(self.act.theta.iter());
        r.theta_dot.extend(self.act.theta_dot.iter());
        for (i, a) in self.robot.actuators.joints.iter().enumerate() {
            r.tau.push(a.spring_torque(self.act.theta[i], self.q[i]));
        }
        r.tau_act.extend(self.act.tau_act.iter());
        r.u.extend(self.u.iter());
        r.normal_force.push(self.last_force);
        r.penetration.push(self.last_penetration);
    }
}

fn coord(c: [f64; 6], kind: JointKind) -> f64 {
    match kind {
        JointKind::Prismatic => c[0],
        _ => c[3],
    }
}
