//! Building the Rapier side of a [`RapierWorld`](super::RapierWorld) from our [`Model`]: one
//! multibody link per moving joint, joint frames at the URDF origins, exact link mass properties
//! (colliders carry no density), colliders from the URDF collision geometry plus the end-effector
//! sphere, a fixed base and the fixed plate. Also the reads of the multibody state back into model
//! order.

use super::{ContactMode, RapierError, RapierSettings};
use crate::convert::{to_glam_mat, to_glam_pose, to_glam_vec};
use crate::model::{Geometry, JointKind, Model};
use crate::robot::Robot;
use crate::sim::{Environment, SimError};
use nalgebra::{DMatrix, DVector, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    ActiveHooks, BroadPhaseBvh, CCDSolver, ColliderBuilder, ColliderHandle, ColliderSet,
    GenericJointBuilder, ImpulseJointSet, IntegrationParameters, IslandManager, JointAxesMask,
    MassProperties, MultibodyJointHandle, MultibodyJointSet, NarrowPhase, PairFilterContext,
    PhysicsHooks, PhysicsPipeline, RigidBodyBuilder, RigidBodyHandle, RigidBodySet, SoftBodySet,
    SolverFlags,
};

/// Drops Rapier's solver contact between the sphere and the plate (Hunt–Crossley mode).
#[derive(Clone, Copy)]
pub(super) struct DropPlateContact {
    pub(super) sphere: ColliderHandle,
    pub(super) plate: ColliderHandle,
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

/// Rapier's sets, pipeline and the handles of our bodies.
pub(super) struct Physics {
    pub(super) bodies: RigidBodySet,
    pub(super) colliders: ColliderSet,
    pub(super) pipeline: PhysicsPipeline,
    pub(super) islands: IslandManager,
    pub(super) broad_phase: BroadPhaseBvh,
    pub(super) narrow_phase: NarrowPhase,
    pub(super) impulse_joints: ImpulseJointSet,
    pub(super) multibody_joints: MultibodyJointSet,
    pub(super) soft_bodies: SoftBodySet,
    pub(super) ccd: CCDSolver,
    pub(super) params: IntegrationParameters,
    pub(super) hooks: DropPlateContact,
    /// The fixed base.
    pub(super) base: RigidBodyHandle,
    /// One rigid body per model body.
    pub(super) links: Vec<RigidBodyHandle>,
    /// The multibody.
    pub(super) mb: MultibodyJointHandle,
    /// Multibody link id and generalized-velocity index of each model body.
    pub(super) link_ids: Vec<(usize, usize)>,
}

/// The joint coordinate of a multibody link's joint.
fn coord(c: [f64; 6], kind: JointKind) -> f64 {
    match kind {
        JointKind::Prismatic => c[0],
        _ => c[3],
    }
}

/// One robot's bodies in a world's sets: its fixed base, one rigid body per model body, the
/// multibody, and the end-effector sphere's collider.
pub(super) struct Arm {
    /// The fixed base.
    pub(super) base: RigidBodyHandle,
    /// One rigid body per model body.
    pub(super) links: Vec<RigidBodyHandle>,
    /// The multibody.
    pub(super) mb: MultibodyJointHandle,
    /// Multibody link id and generalized-velocity index of each model body.
    pub(super) link_ids: Vec<(usize, usize)>,
    /// The end-effector sphere's collider.
    pub(super) sphere: ColliderHandle,
}

/// Insert `robot` into the sets with its base at `base_pose` (world frame) at `(q0, q̇0)`: one
/// multibody link per moving joint with exact mass properties, the end-effector sphere and the URDF
/// collision geometry (with the stage, the visuals of every moving link), all with friction `mu` and
/// the settings' restitution; no Rapier joint damping, no self contacts.
#[allow(clippy::too_many_arguments)]
pub(super) fn build_arm(
    robot: &Robot,
    mu: f64,
    settings: &RapierSettings,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
    multibody_joints: &mut MultibodyJointSet,
    base_pose: &nalgebra::IsometryMatrix3<f64>,
    q0: &DVector<f64>,
    qdot0: &DVector<f64>,
) -> Result<Arm, RapierError> {
    let model = &robot.model;
    let n = model.nv();
    let base = bodies.insert(RigidBodyBuilder::fixed().pose(to_glam_pose(base_pose)));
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
            .ok_or_else(|| RapierError::Joint(j.name.clone()))?;
        mb = Some(h);
    }
    let mb = mb.ok_or(RapierError::Sim(SimError::NoJoints))?;
    // the end-effector sphere (the contact spec), and the URDF collision geometry
    let r = robot.contact.radius;
    let cframe = &model.frames()[robot.contact.frame];
    let cbody = cframe
        .body
        .ok_or(RapierError::Sim(SimError::ContactFrameFixed(
            robot.contact.frame,
        )))?;
    let centre_in_body =
        cframe.placement * nalgebra::Point3::from(crate::contact::sphere_centre_in_frame(r));
    let sphere = colliders.insert_with_parent(
        ColliderBuilder::ball(r)
            .translation(to_glam_vec(&centre_in_body.coords))
            .density(0.0)
            .friction(mu)
            .restitution(settings.restitution),
        links[cbody],
        bodies,
    );
    // the URDF collision geometry, and with the stage the visuals of every moving link
    let stage_visuals = model
        .visuals()
        .iter()
        .filter(|s| settings.stage_collisions && model.frames()[s.frame].body.is_some());
    for s in model.collisions().iter().chain(stage_visuals) {
        let f = &model.frames()[s.frame];
        let pose = f.placement * s.origin;
        let builder = match &s.geometry {
            Geometry::Sphere { radius } => {
                // the end effector as the URDF draws it: a sphere on the contact body around the
                // contact sphere's centre. The robot file's sphere replaces it (a larger URDF sphere
                // left in place touched first, and the impact monitor saw no contact start)
                if f.body == Some(cbody)
                    && (pose.translation.vector - centre_in_body.coords).norm() < radius.max(r)
                {
                    continue;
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
        // the robot's surfaces all have the scenario's μ (the sphere's), for every pair
        colliders.insert_with_parent(
            builder
                .position(to_glam_pose(&pose))
                .density(0.0)
                .friction(mu)
                .restitution(settings.restitution),
            parent,
            bodies,
        );
    }
    // initial state, no Rapier joint damping, no self contacts
    let (m, _) = multibody_joints.get_mut(mb).expect("inserted above");
    m.forward_kinematics(bodies, true);
    m.set_self_contacts_enabled(false);
    m.damping_mut().fill(0.0);
    let link_ids: Vec<(usize, usize)> = links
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
    for (i, &(_, a)) in link_ids.iter().enumerate() {
        disp[a] = q0[i];
    }
    m.apply_displacements(&disp);
    for (i, &(_, a)) in link_ids.iter().enumerate() {
        m.generalized_velocity_mut()[a] = qdot0[i];
    }
    m.forward_kinematics(bodies, false);
    m.update_rigid_bodies(bodies, true);
    for h in &links {
        bodies[*h].recompute_mass_properties_from_colliders(colliders);
    }
    Ok(Arm {
        base,
        links,
        mb,
        link_ids,
        sphere,
    })
}

impl Physics {
    /// Build the multibody of `robot` (its base at the world origin), its colliders and the plate, at
    /// `(q0, q̇0)`.
    pub(super) fn build(
        robot: &Robot,
        env: &Environment,
        settings: &RapierSettings,
        q0: &DVector<f64>,
        qdot0: &DVector<f64>,
    ) -> Result<Self, RapierError> {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut multibody_joints = MultibodyJointSet::new();
        let arm = build_arm(
            robot,
            env.friction.mu,
            settings,
            &mut bodies,
            &mut colliders,
            &mut multibody_joints,
            &nalgebra::IsometryMatrix3::identity(),
            q0,
            qdot0,
        )?;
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
        if settings.stage_collisions {
            let stage = super::Stage::for_plate(&env.plate);
            let ground = bodies.insert(RigidBodyBuilder::fixed());
            colliders.insert_with_parent(
                ColliderBuilder::halfspace(rapier3d_f64::na::Unit::new_unchecked(Vector::Z))
                    .translation(Vector::new(0.0, 0.0, stage.floor_z))
                    .friction(env.friction.mu),
                ground,
                &mut bodies,
            );
            if let Some((c, h)) = stage.pedestal {
                colliders.insert_with_parent(
                    ColliderBuilder::cuboid(h.x, h.y, h.z)
                        .translation(to_glam_vec(&c))
                        .friction(env.friction.mu),
                    ground,
                    &mut bodies,
                );
            }
        }
        let params = IntegrationParameters {
            num_solver_iterations: settings.solver_iterations,
            // exact contact distances for the contact-start test (recycled points can be stale by centimetres)
            contact_recycling: false,
            dt: 1.0 / settings.physics_hz,
            ..Default::default()
        };
        Ok(Self {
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
            hooks: DropPlateContact {
                sphere: arm.sphere,
                plate,
            },
            base: arm.base,
            links: arm.links,
            mb: arm.mb,
            link_ids: arm.link_ids,
        })
    }

    /// Exchange the Rapier sets (bodies, colliders, joints, pipeline, phases, islands) with `other`,
    /// keeping each side's robot handles: a guest robot steps in its host's sets this way.
    pub(super) fn swap_sets(&mut self, other: &mut Physics) {
        std::mem::swap(&mut self.bodies, &mut other.bodies);
        std::mem::swap(&mut self.colliders, &mut other.colliders);
        std::mem::swap(&mut self.pipeline, &mut other.pipeline);
        std::mem::swap(&mut self.islands, &mut other.islands);
        std::mem::swap(&mut self.broad_phase, &mut other.broad_phase);
        std::mem::swap(&mut self.narrow_phase, &mut other.narrow_phase);
        std::mem::swap(&mut self.impulse_joints, &mut other.impulse_joints);
        std::mem::swap(&mut self.multibody_joints, &mut other.multibody_joints);
        std::mem::swap(&mut self.soft_bodies, &mut other.soft_bodies);
        std::mem::swap(&mut self.ccd, &mut other.ccd);
    }

    /// Make this the physics of a guest robot whose multibody `arm` lives in another world's sets:
    /// its own sets emptied, its handles `arm`'s, no plate.
    pub(super) fn adopt(&mut self, arm: Arm) {
        self.bodies = RigidBodySet::new();
        self.colliders = ColliderSet::new();
        self.multibody_joints = MultibodyJointSet::new();
        self.narrow_phase = NarrowPhase::new();
        self.broad_phase = BroadPhaseBvh::new();
        self.islands = IslandManager::new();
        self.hooks = DropPlateContact {
            sphere: arm.sphere,
            plate: ColliderHandle::invalid(),
        };
        self.base = arm.base;
        self.links = arm.links;
        self.mb = arm.mb;
        self.link_ids = arm.link_ids;
    }

    /// Read the multibody's joint coordinates and velocities into `q`, `qd` (model order).
    pub(super) fn read_state(&self, model: &Model, q: &mut DVector<f64>, qd: &mut DVector<f64>) {
        let (m, _) = self
            .multibody_joints
            .get(self.mb)
            .expect("inserted at build");
        let v = m.generalized_velocity();
        for (i, &(link_id, a)) in self.link_ids.iter().enumerate() {
            q[i] = m
                .link(link_id)
                .map_or(0.0, |l| coord(l.joint().coords(), model.joints()[i].kind));
            qd[i] = v[a];
        }
    }

    /// Set the joint positions (and zero velocities) of the multibody \[rad\].
    pub(super) fn set_configuration(&mut self, model: &Model, q: &DVector<f64>) {
        let (m, _) = self
            .multibody_joints
            .get_mut(self.mb)
            .expect("inserted at build");
        let mut disp = vec![0.0; m.ndofs()];
        for (i, &(link_id, a)) in self.link_ids.iter().enumerate() {
            let cur = m
                .link(link_id)
                .map_or(0.0, |l| coord(l.joint().coords(), model.joints()[i].kind));
            disp[a] = q[i] - cur;
        }
        m.apply_displacements(&disp);
        m.generalized_velocity_mut().fill(0.0);
        m.forward_kinematics(&self.bodies, false);
        m.update_rigid_bodies(&mut self.bodies, true);
    }

    /// The multibody's joint-space mass matrix rebuilt from its body Jacobians (linear rows at the
    /// link CoM, world frame) and the link mass properties: `M = Σ Jᵢᵀ diag(mᵢ, Iᵢ) Jᵢ` [kg·m²],
    /// model order.
    pub(super) fn mass_matrix_from_jacobians(&self, n: usize) -> DMatrix<f64> {
        let (m, _) = self
            .multibody_joints
            .get(self.mb)
            .expect("inserted at build");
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
}
