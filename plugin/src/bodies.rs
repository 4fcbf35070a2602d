//! The scene's own bodies in the robots' physics: an entity with [`ImpactBody`] joins the Rapier
//! world of a robot (fixed and kinematic bodies join every robot's), every link collides with it,
//! and each contact start of a link with it is an [`ImpactContactStarted`] event (triggered on the
//! body's entity, for observers) and an [`ImpactContactMessage`], carrying the refined map's
//! predictions: against a fixed body as against the plate, against a kinematic body with its
//! velocity, and against a dynamic body the two-body map, with its predicted velocity.
//!
//! Frames: a body's pose is read from its `GlobalTransform` (its `Transform` for an entity without a
//! parent) and put into each robot's frame (the robot entity's `GlobalTransform`); a dynamic body's
//! `Transform` and [`ImpactBodyVelocity`] are written back in the world frame (dynamic bodies are
//! root entities). Event points, normals and velocities are in the world frame.

use crate::{ImpactRobot, ImpactWorld, from_transform, to_transform};
use bevy::math::DVec3;
use bevy::prelude::*;
use impact_map::predictor::PerVariant;
use impact_map::rapier::{BodyContactEvent, BodyDesc, BodyId, BodyKind, BodyMass, BodyShape};
use nalgebra::{IsometryMatrix3, Matrix3, Vector3};

/// How an [`ImpactBody`] moves.
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
pub enum ImpactBodyKind {
    /// Never moves (a table); the map's fixed surface. Moving its `Transform` teleports it.
    Fixed,
    /// Moves with its [`ImpactBodyVelocity`] whatever it touches; the map sees that velocity.
    Kinematic,
    /// Moves under gravity and contacts, mass from the shape and a density [kg/m³] (> 0).
    Dynamic {
        /// Density [kg/m³].
        density: f32,
    },
    /// Moves under gravity and contacts, with given mass properties.
    DynamicWithMass {
        /// Mass \[kg\] (> 0).
        mass: f32,
        /// Principal moments of inertia about the centre of mass, body axes [kg·m²] (each > 0).
        principal_inertia: Vec3,
        /// Centre of mass, body frame \[m\].
        center_of_mass: Vec3,
    },
}

/// An [`ImpactBody`]'s collision shape, in the entity's frame (scale is ignored).
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
pub enum ImpactShape {
    /// A box (Bevy's `Cuboid`: `half_size` \[m\]).
    Cuboid(Cuboid),
    /// A ball at the entity's origin (`radius` \[m\]).
    Sphere(Sphere),
    /// A capsule along the entity's y axis (`radius`, `half_length` \[m\]).
    Capsule(Capsule3d),
    /// A cylinder along the entity's y axis (`radius`, `half_height` \[m\]).
    Cylinder(Cylinder),
    /// The half-space below the plane through the entity's origin with this outward normal (entity
    /// frame); fixed bodies only (a floor).
    HalfSpace(InfinitePlane3d),
}

/// A body of the scene in the impact physics. Spawn it with a `Transform`; it joins the world of
/// [`world`](Self::world)'s robot, or with `None` every robot's world (fixed and kinematic bodies)
/// or the first robot's (dynamic bodies: a free body lives in one world).
///
/// `Default`: a fixed 10 cm cube, μ = 0.3, e = 0, gravity scale 1, every robot's world.
#[derive(Component, Clone, Debug, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq)]
#[require(Transform, ImpactBodyVelocity)]
pub struct ImpactBody {
    /// How it moves.
    pub kind: ImpactBodyKind,
    /// Its shape.
    pub shape: ImpactShape,
    /// Coulomb μ [-] (≥ 0); a contact's μ is the mean with the robot's (its scenario's μ).
    pub friction: f32,
    /// Restitution [-] in [0, 1]; a contact's is the mean with the robot's settings'.
    pub restitution: f32,
    /// Gravity scale of a dynamic body [-] (0: it floats).
    pub gravity_scale: f32,
    /// The [`ImpactRobot`] whose world it joins; `None`: see the type's doc.
    pub world: Option<Entity>,
}

impl Default for ImpactBody {
    fn default() -> Self {
        Self {
            kind: ImpactBodyKind::Fixed,
            shape: ImpactShape::Cuboid(Cuboid::from_length(0.1)),
            friction: 0.3,
            restitution: 0.0,
            gravity_scale: 1.0,
            world: None,
        }
    }
}

impl ImpactBody {
    /// A body of `kind` and `shape` with the defaults otherwise.
    pub fn new(kind: ImpactBodyKind, shape: ImpactShape) -> Self {
        Self {
            kind,
            shape,
            ..Default::default()
        }
    }

    /// The core's description of this body at `pose` (in the robot's frame), with `velocity`
    /// (robot frame).
    fn desc(&self, name: String, pose: IsometryMatrix3<f64>, v: &ImpactBodyVelocity) -> BodyDesc {
        let kind = match self.kind {
            ImpactBodyKind::Fixed => BodyKind::Fixed,
            ImpactBodyKind::Kinematic => BodyKind::Kinematic,
            ImpactBodyKind::Dynamic { density } => {
                BodyKind::Dynamic(BodyMass::Density(f64::from(density)))
            }
            ImpactBodyKind::DynamicWithMass {
                mass,
                principal_inertia: i,
                center_of_mass: c,
            } => BodyKind::Dynamic(BodyMass::Given {
                mass: f64::from(mass),
                com: Vector3::new(c.x, c.y, c.z).cast(),
                inertia: Matrix3::from_diagonal(&Vector3::new(i.x, i.y, i.z).cast()),
            }),
        };
        let shape = match self.shape {
            ImpactShape::Cuboid(c) => BodyShape::Cuboid {
                half_extents: Vector3::new(c.half_size.x, c.half_size.y, c.half_size.z).cast(),
            },
            ImpactShape::Sphere(s) => BodyShape::Ball {
                radius: f64::from(s.radius),
            },
            ImpactShape::Capsule(c) => BodyShape::Capsule {
                half_length: f64::from(c.half_length),
                radius: f64::from(c.radius),
            },
            ImpactShape::Cylinder(c) => BodyShape::Cylinder {
                half_height: f64::from(c.half_height),
                radius: f64::from(c.radius),
            },
            ImpactShape::HalfSpace(p) => BodyShape::HalfSpace {
                normal: Vector3::new(p.normal.x, p.normal.y, p.normal.z).cast(),
            },
        };
        let mut d = BodyDesc::new(name, kind, shape, pose);
        d.linear_velocity = dvec(v.linear.as_dvec3());
        d.angular_velocity = dvec(v.angular.as_dvec3());
        d.friction = f64::from(self.friction);
        d.restitution = f64::from(self.restitution);
        d.gravity_scale = f64::from(self.gravity_scale);
        d
    }

    fn is_dynamic(&self) -> bool {
        matches!(
            self.kind,
            ImpactBodyKind::Dynamic { .. } | ImpactBodyKind::DynamicWithMass { .. }
        )
    }
}

/// The velocity of an [`ImpactBody`] (world frame): set it to drive a kinematic body (read in
/// `Prepare` when it changes) or to launch a dynamic one when it joins a world; the plugin writes a
/// dynamic body's simulated velocity here in `Writeback`.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq)]
pub struct ImpactBodyVelocity {
    /// Velocity of the centre of mass [m/s].
    pub linear: Vec3,
    /// Angular velocity [rad/s].
    pub angular: Vec3,
}

/// A body's velocity in the world frame, f64.
#[derive(Clone, Copy, Debug, Default, PartialEq, Reflect)]
pub struct BodyTwist {
    /// Velocity of the centre of mass [m/s].
    pub linear: DVec3,
    /// Angular velocity [rad/s].
    pub angular: DVec3,
}

/// A robot link started touching an [`ImpactBody`], with the refined map's predictions at that
/// instant. Triggered on the body's entity (`commands.entity(ball).observe(|hit:
/// On<ImpactContactStarted>| ...)`, or `app.add_observer(...)` for every body) and sent as
/// [`ImpactContactMessage::Started`]. World frame.
#[derive(EntityEvent, Clone, Debug, PartialEq)]
pub struct ImpactContactStarted {
    /// The body struck (the event's target).
    #[event_target]
    pub body: Entity,
    /// The [`ImpactRobot`].
    pub robot: Entity,
    /// The [`RobotLink`](crate::RobotLink) entity of the link that touched it.
    pub link: Entity,
    /// That link's name (its URDF link).
    pub link_name: String,
    /// The robot world's time at the end of the physics period of the contact start \[s\].
    pub time: f64,
    /// The contact point on the link, world frame \[m\].
    pub point: DVec3,
    /// Unit normal out of the body towards the robot, world frame.
    pub normal: DVec3,
    /// The contact's Coulomb μ and restitution used in the predictions.
    pub mu: f64,
    /// The contact's restitution.
    pub restitution: f64,
    /// Joint velocity before the impact [rad/s].
    pub qdot_minus: Vec<f64>,
    /// The refined map's `q̇⁺` per inertia variant [rad/s] (`M`, `M + B_ρ`, `M + B_θ`); `None` when
    /// the link was not approaching (no impact) or the prediction failed (`error`).
    pub predicted_qdot_plus: Option<PerVariant<Vec<f64>>>,
    /// A dynamic body's predicted velocity after the impact, per variant.
    pub predicted_body_velocity: Option<PerVariant<BodyTwist>>,
    /// A dynamic body's velocity as Rapier simulated it at the end of the contact start's physics
    /// period (the impact's impulse may take another period or two to complete).
    pub simulated_body_velocity: Option<BodyTwist>,
    /// Why the prediction failed, if it did.
    pub error: Option<String>,
}

/// A robot link stopped touching an [`ImpactBody`]; triggered on the body's entity and sent as
/// [`ImpactContactMessage::Ended`].
#[derive(EntityEvent, Clone, Debug, PartialEq)]
pub struct ImpactContactEnded {
    /// The body (the event's target).
    #[event_target]
    pub body: Entity,
    /// The [`ImpactRobot`].
    pub robot: Entity,
    /// The link's entity.
    pub link: Entity,
    /// The link's name.
    pub link_name: String,
    /// Time of the separation \[s\].
    pub time: f64,
    /// A dynamic body's velocity at the separation, world frame.
    pub body_velocity: Option<BodyTwist>,
}

/// Every contact change between a robot link and an [`ImpactBody`], as a message.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum ImpactContactMessage {
    /// A contact started.
    Started(Box<ImpactContactStarted>),
    /// A contact ended.
    Ended(ImpactContactEnded),
}

/// Contact events written in `Writeback`, triggered for observers by [`trigger_contact_events`].
#[derive(Resource, Default)]
pub(crate) struct PendingTriggers(Vec<ImpactContactMessage>);

impl PendingTriggers {
    pub(crate) fn push(&mut self, m: ImpactContactMessage) {
        self.0.push(m);
    }
}

fn dvec(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn to_dvec(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

/// The pose of an entity in the world: its `GlobalTransform`, or its `Transform` when it has no
/// parent (a body spawned this frame has no propagated `GlobalTransform` yet).
fn world_pose(t: &Transform, g: &GlobalTransform, parented: bool) -> IsometryMatrix3<f64> {
    if parented {
        from_transform(&g.compute_transform())
    } else {
        from_transform(t)
    }
}

/// Whether body `b` (of entity `e`) belongs in the world of robot `robot` (`first`: the first robot).
fn joins(b: &ImpactBody, robot: Entity, first: Option<Entity>) -> bool {
    match b.world {
        Some(w) => w == robot,
        None => !b.is_dynamic() || first == Some(robot),
    }
}

type BodyQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        Ref<'static, ImpactBody>,
        Ref<'static, Transform>,
        &'static GlobalTransform,
        Ref<'static, ImpactBodyVelocity>,
        Option<&'static Name>,
        Has<ChildOf>,
    ),
>;

/// Run condition of [`sync_bodies`]: some body exists or some world still holds one.
pub(crate) fn bodies_present(
    bodies: Query<(), With<ImpactBody>>,
    worlds: Query<&ImpactWorld>,
) -> bool {
    !bodies.is_empty() || worlds.iter().any(|w| !w.bodies.is_empty())
}

/// `Prepare`: add new bodies to their worlds, take out despawned ones (or ones whose
/// [`ImpactBody`] changed: they are added again), move fixed and kinematic bodies to their
/// `Transform`, and give kinematic bodies their [`ImpactBodyVelocity`].
pub(crate) fn sync_bodies(
    mut worlds: Query<
        (
            Entity,
            &mut ImpactWorld,
            &mut crate::ImpactMapStatus,
            &GlobalTransform,
            &Transform,
        ),
        With<ImpactRobot>,
    >,
    bodies: BodyQuery,
) {
    let first = worlds.iter().map(|(e, ..)| e).min();
    for (robot, mut w, mut status, rg, rt) in &mut worlds {
        let robot_pose = if rg == &GlobalTransform::IDENTITY {
            from_transform(rt)
        } else {
            from_transform(&rg.compute_transform())
        };
        let to_robot = robot_pose.inverse();
        let w = &mut *w;
        // despawned, re-parented to another world, or changed: out
        let mut kept = Vec::with_capacity(w.bodies.len());
        for (e, id) in w.bodies.drain(..) {
            let keep = bodies
                .get(e)
                .is_ok_and(|(_, b, ..)| !b.is_changed() && joins(&b, robot, first));
            if keep {
                kept.push((e, id));
            } else {
                let _ = w.world.remove_body(id);
            }
        }
        w.bodies = kept;
        for (e, b, t, g, v, name, parented) in &bodies {
            if !joins(&b, robot, first) {
                continue;
            }
            let pose = to_robot * world_pose(&t, g, parented);
            let rot = robot_pose.rotation.inverse();
            let in_robot = ImpactBodyVelocity {
                linear: to_vec3(&(rot * dvec(v.linear.as_dvec3()))),
                angular: to_vec3(&(rot * dvec(v.angular.as_dvec3()))),
            };
            match w.bodies.iter().find(|(be, _)| *be == e).map(|(_, id)| *id) {
                None => {
                    let name = name.map_or_else(|| format!("{e}"), |n| n.to_string());
                    match w.world.add_body(b.desc(name, pose, &in_robot)) {
                        Ok(id) => w.bodies.push((e, id)),
                        Err(err) => status.error = Some(err.to_string()),
                    }
                }
                Some(id) if !b.is_dynamic() => {
                    if t.is_changed() || parented {
                        let _ = w.world.set_body_pose(id, &pose);
                    }
                    if v.is_changed() && b.kind == ImpactBodyKind::Kinematic {
                        let _ = w.world.set_body_velocity(
                            id,
                            &dvec(in_robot.linear.as_dvec3()),
                            &dvec(in_robot.angular.as_dvec3()),
                        );
                    }
                }
                Some(_) => {}
            }
        }
    }
}

fn to_vec3(v: &Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// The world-frame twist of a robot-frame pair.
fn twist(rot: &nalgebra::Rotation3<f64>, (v, w): (Vector3<f64>, Vector3<f64>)) -> BodyTwist {
    BodyTwist {
        linear: to_dvec(&(rot * v)),
        angular: to_dvec(&(rot * w)),
    }
}

/// The bodies whose `Transform` and velocity `Writeback` writes (not links, not robots).
pub(crate) type WrittenBodies<'w, 's> = Query<
    'w,
    's,
    (
        &'static ImpactBody,
        &'static mut Transform,
        &'static mut ImpactBodyVelocity,
    ),
    (Without<crate::RobotLink>, Without<ImpactRobot>),
>;

/// `Writeback` part: dynamic bodies' `Transform` and velocity from the world (root entities), and
/// the world's contact events as messages (and queued for the observers).
pub(crate) fn write_bodies(
    robot: Entity,
    robot_pose: &IsometryMatrix3<f64>,
    w: &mut ImpactWorld,
    bodies: &mut WrittenBodies,
    out: &mut MessageWriter<ImpactContactMessage>,
    triggers: &mut PendingTriggers,
) {
    let rot = robot_pose.rotation;
    for &(e, id) in &w.bodies {
        let Ok((b, mut t, mut v)) = bodies.get_mut(e) else {
            continue;
        };
        if !b.is_dynamic() {
            continue;
        }
        if let Some(s) = w.world.body_state(id) {
            let pose = robot_pose * s.pose;
            let mut nt = to_transform(&pose);
            nt.scale = t.scale;
            if *t != nt {
                *t = nt;
            }
            let tw = twist(&rot, (s.linear_velocity, s.angular_velocity));
            let nv = ImpactBodyVelocity {
                linear: tw.linear.as_vec3(),
                angular: tw.angular.as_vec3(),
            };
            if *v != nv {
                *v = nv;
            }
        }
    }
    for event in w.world.take_body_contacts() {
        let model = &w.scenario.robot.model;
        if let Some(m) = contact_message(robot, robot_pose, event, &w.bodies, model, &w.links) {
            out.write(m.clone());
            triggers.0.push(m);
        }
    }
}

/// A core link–body contact event of `robot` as the plugin's message: the body's and the link's
/// entities (`bodies` of the world, `links` of the robot, in `model`'s frame order), and points,
/// normals and velocities from the core world's frame into Bevy's (`world_pose`: the core world's
/// pose, the pose of the robot that owns it). `None` for a body no longer in the scene.
pub(crate) fn contact_message(
    robot: Entity,
    world_pose: &IsometryMatrix3<f64>,
    event: BodyContactEvent,
    bodies: &[(Entity, BodyId)],
    model: &impact_map::Model,
    links: &[Entity],
) -> Option<ImpactContactMessage> {
    let rot = world_pose.rotation;
    let entity_of = |id: BodyId| bodies.iter().find(|(_, b)| *b == id).map(|(e, _)| *e);
    Some(match event {
        BodyContactEvent::Started(c) => {
            let body = entity_of(c.body)?;
            let (link, link_name) = link_of(model, links, c.link);
            ImpactContactMessage::Started(Box::new(ImpactContactStarted {
                body,
                robot,
                link,
                link_name,
                time: c.time,
                point: to_dvec(&(world_pose * nalgebra::Point3::from(c.point)).coords),
                normal: to_dvec(&(rot * c.normal)),
                mu: c.mu,
                restitution: c.restitution,
                qdot_minus: c.qdot_minus.clone(),
                predicted_qdot_plus: c.predicted_qdot_plus.clone(),
                predicted_body_velocity: c.predicted_object.map(|p| {
                    p.map(|_, o| twist(&rot, (o.linear_velocity_plus, o.angular_velocity_plus)))
                }),
                simulated_body_velocity: c.simulated_object_velocity_plus.map(|x| twist(&rot, x)),
                error: c.error.as_ref().map(|e| e.to_string()),
            }))
        }
        BodyContactEvent::Ended {
            time,
            body,
            link,
            object_velocity,
        } => {
            let body = entity_of(body)?;
            let (link, link_name) = link_of(model, links, link);
            ImpactContactMessage::Ended(ImpactContactEnded {
                body,
                robot,
                link,
                link_name,
                time,
                body_velocity: object_velocity.map(|x| twist(&rot, x)),
            })
        }
    })
}

/// The entity and name of the link of model body `b`: its first frame (the joint's child link),
/// `links` in `model`'s frame order.
pub(crate) fn link_of(model: &impact_map::Model, links: &[Entity], b: usize) -> (Entity, String) {
    match model.frames().iter().position(|f| f.body == Some(b)) {
        Some(i) => (
            links.get(i).copied().unwrap_or(Entity::PLACEHOLDER),
            model.frames()[i].name.clone(),
        ),
        None => (Entity::PLACEHOLDER, format!("body {b}")),
    }
}

/// Run condition of [`trigger_contact_events`]: some contact event waits for its observers.
pub(crate) fn triggers_pending(p: Res<PendingTriggers>) -> bool {
    !p.0.is_empty()
}

/// Trigger the contact events of this run for the observers (exclusive: triggering runs observers,
/// which need the world; conditioned, so a run without contacts does not hand it a thread).
pub(crate) fn trigger_contact_events(world: &mut World) {
    let events = std::mem::take(&mut world.resource_mut::<PendingTriggers>().0);
    for e in events {
        match e {
            ImpactContactMessage::Started(s) => world.trigger(*s),
            ImpactContactMessage::Ended(s) => world.trigger(s),
        }
    }
}
