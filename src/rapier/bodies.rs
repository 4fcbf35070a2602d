//! Bodies of the user's scene in the robot's Rapier world: fixed, kinematic or dynamic rigid bodies
//! with a shape, which every robot link touches through its URDF collision geometry (and the
//! end-effector sphere). At each contact start between a link and a body the world predicts the
//! post-impact velocities with the refined map: against a fixed body as against the plate, against
//! a kinematic body with its velocity, against a dynamic body with the two-body map
//! ([`predict_two_body`](crate::predictor::predict_two_body)), and reports them beside what Rapier
//! simulated ([`BodyContactEvent`]).

use super::{RapierError, RapierWorld};
use crate::convert::{from_glam_pose, from_glam_rot, from_glam_vec, to_glam_pose, to_glam_vec};
use crate::predictor::{
    Contact, ContactObject, ContactPoint, FrictionLaw, ObjectImpact, PerVariant, PredictError,
    PredictorSettings, predict_variants_against,
};
use nalgebra::{IsometryMatrix3, Matrix3, Point3, Unit, Vector3};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, MassProperties, RigidBodyBuilder,
    RigidBodyHandle,
};
use serde::{Deserialize, Serialize};

/// Most user bodies in one world.
pub const MAX_BODIES: usize = 4096;
/// Most triangles of one triangle-mesh body.
pub const MAX_TRIANGLES: usize = 1 << 20;

/// A user body of a [`RapierWorld`], in the order of [`RapierWorld::add_body`] (from 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct BodyId(pub usize);

/// How a body moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BodyKind {
    /// Never moves (a table, the floor); the impact map's fixed surface.
    Fixed,
    /// Moves with the velocity it is given, whatever it touches (a conveyor, a moving target); the
    /// impact map sees its velocity and an infinite mass.
    Kinematic,
    /// Moves under gravity and contacts (a ball, a box); the two-body impact map.
    Dynamic(BodyMass),
}

/// The mass properties of a dynamic body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BodyMass {
    /// From the shape and a uniform density [kg/m³] (> 0).
    Density(f64),
    /// Given: mass \[kg\] (> 0), centre of mass in the body frame \[m\], rotational inertia about the
    /// centre of mass in body axes [kg·m²] (symmetric positive definite).
    Given {
        /// Mass \[kg\].
        mass: f64,
        /// Centre of mass, body frame \[m\].
        com: Vector3<f64>,
        /// Inertia about the centre of mass, body axes [kg·m²].
        inertia: Matrix3<f64>,
    },
}

/// A body's collision shape, in its body frame.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyShape {
    /// A box of the given half extents \[m\] along the body axes.
    Cuboid {
        /// Half extents \[m\], each > 0.
        half_extents: Vector3<f64>,
    },
    /// A ball of the given radius \[m\] (> 0) centred at the body origin.
    Ball {
        /// Radius \[m\].
        radius: f64,
    },
    /// A capsule along the body's y axis (Bevy's `Capsule3d`): half the length of its segment and its
    /// radius \[m\].
    Capsule {
        /// Half the segment length \[m\] (≥ 0).
        half_length: f64,
        /// Radius \[m\] (> 0).
        radius: f64,
    },
    /// A cylinder along the body's y axis (Bevy's `Cylinder`): half height and radius \[m\] (> 0).
    Cylinder {
        /// Half height \[m\].
        half_height: f64,
        /// Radius \[m\].
        radius: f64,
    },
    /// The half-space below the plane through the body origin with the given outward normal (body
    /// frame); fixed bodies only.
    HalfSpace {
        /// Outward unit normal, body frame.
        normal: Vector3<f64>,
    },
    /// A triangle mesh: vertices \[m\] (body frame) and triangles as vertex indices; fixed and
    /// kinematic bodies, or dynamic with [`BodyMass::Given`]. Caveat: Rapier reports the robot
    /// sphere's contact with a triangle mesh one physics period later than with a solid shape in
    /// the same place, so the ante-impact state the prediction starts from can already hold part of
    /// the impulse.
    TriMesh {
        /// Vertices \[m\], body frame.
        vertices: Vec<Point3<f64>>,
        /// Triangles (indices into `vertices`).
        indices: Vec<[u32; 3]>,
    },
}

/// A body to add to the world.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyDesc {
    /// Name used in messages.
    pub name: String,
    /// How it moves.
    pub kind: BodyKind,
    /// Its shape, body frame.
    pub shape: BodyShape,
    /// Pose of the body frame in the world.
    pub pose: IsometryMatrix3<f64>,
    /// Velocity of the body origin's centre of mass, world [m/s] (kinematic and dynamic bodies);
    /// default zero.
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity, world [rad/s]; default zero.
    pub angular_velocity: Vector3<f64>,
    /// Coulomb friction coefficient [-] (≥ 0); the pair's μ is the mean with the robot's (the
    /// scenario's μ); default 0.3.
    pub friction: f64,
    /// Restitution [-] in [0, 1]; the pair's is the mean with the robot's (the settings'); default 0.
    pub restitution: f64,
    /// Scale of gravity on a dynamic body [-] (0: it floats); default 1.
    pub gravity_scale: f64,
}

impl BodyDesc {
    /// A body of `kind` and `shape` at `pose`, at rest, μ = 0.3, e = 0.
    pub fn new(
        name: impl Into<String>,
        kind: BodyKind,
        shape: BodyShape,
        pose: IsometryMatrix3<f64>,
    ) -> Self {
        Self {
            name: name.into(),
            kind,
            shape,
            pose,
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            friction: 0.3,
            restitution: 0.0,
            gravity_scale: 1.0,
        }
    }
}

/// The state of a user body (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// Pose of the body frame.
    pub pose: IsometryMatrix3<f64>,
    /// Velocity of its centre of mass [m/s].
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity [rad/s].
    pub angular_velocity: Vector3<f64>,
}

/// A contact between a robot link and a user body, at its start.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyContact {
    /// End of the physics period in which the contact started \[s\].
    pub time: f64,
    /// The body.
    pub body: BodyId,
    /// The robot's model body (link) that touched it.
    pub link: usize,
    /// The contact point on the robot's link, world frame \[m\].
    pub point: Vector3<f64>,
    /// Unit normal out of the body towards the robot, world frame.
    pub normal: Vector3<f64>,
    /// The pair's friction coefficient and restitution, used in the predictions.
    pub mu: f64,
    /// The pair's restitution.
    pub restitution: f64,
    /// The ante-impact joint velocity [rad/s] (the period's start).
    pub qdot_minus: Vec<f64>,
    /// The refined map's `q̇⁺` per variant [rad/s]; `None` when the prediction failed (`error`) or
    /// the link was not approaching the body (`J_N q̇⁻ ≥ 0`: not an impact).
    pub predicted_qdot_plus: Option<PerVariant<Vec<f64>>>,
    /// The predicted normal impulse `Λ_N` per variant [N·s] (with `predicted_qdot_plus`).
    pub predicted_impulse: Option<PerVariant<f64>>,
    /// A dynamic body's predicted twist after, per variant.
    pub predicted_object: Option<PerVariant<ObjectImpact>>,
    /// A dynamic or kinematic body's velocity and angular velocity before the contact (the period's
    /// start), world [m/s, rad/s].
    pub object_velocity_minus: Option<(Vector3<f64>, Vector3<f64>)>,
    /// A dynamic body's velocity and angular velocity simulated by Rapier at the end of the period
    /// of the contact start (just after its impulse), world [m/s, rad/s].
    pub simulated_object_velocity_plus: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Why there is no prediction, if it failed.
    pub error: Option<PredictError>,
}

/// A change of contact between a robot link and a user body.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyContactEvent {
    /// A link started touching a body.
    Started(Box<BodyContact>),
    /// A link stopped touching a body (end of the period in which it separated, s).
    Ended {
        /// Time \[s\].
        time: f64,
        /// The body.
        body: BodyId,
        /// The robot's model body.
        link: usize,
        /// A dynamic body's velocity and angular velocity at the separation, world [m/s, rad/s].
        object_velocity: Option<(Vector3<f64>, Vector3<f64>)>,
    },
}

/// The deepest contact point of a link on a body in one scan: its distance \[m\] (≤ 0 touching),
/// the point on the link and the normal out of the body (world).
#[derive(Clone, Copy)]
struct Touch {
    dist: f64,
    point: Vector3<f64>,
    normal: Vector3<f64>,
}

/// A body in the world and what the contact scan keeps of it.
pub(super) struct UserBody {
    pub(super) desc: BodyDesc,
    pub(super) handle: RigidBodyHandle,
    pub(super) collider: ColliderHandle,
    /// Twist at the start of the current physics period (world).
    before: (Vector3<f64>, Vector3<f64>),
    /// Removed ([`RapierWorld::remove_body`]): its slot stays so that ids stay valid.
    removed: bool,
}

impl RapierWorld {
    /// Add a body of the user's scene to the world; it collides with every robot link and with
    /// the other bodies, and [`RapierWorld::take_body_contacts`] tells of each contact with a link.
    pub fn add_body(&mut self, desc: BodyDesc) -> Result<BodyId, RapierError> {
        if self.user_bodies.len() >= MAX_BODIES {
            return Err(bad_body(
                &desc.name,
                "count",
                format!("at most {MAX_BODIES} bodies"),
            ));
        }
        check_body(&desc)?;
        let ph = &mut self.physics;
        let builder = match desc.kind {
            BodyKind::Fixed => RigidBodyBuilder::fixed(),
            BodyKind::Kinematic => RigidBodyBuilder::kinematic_velocity_based(),
            BodyKind::Dynamic(_) => RigidBodyBuilder::dynamic(),
        };
        let handle = ph.bodies.insert(
            builder
                .pose(to_glam_pose(&desc.pose))
                .linvel(to_glam_vec(&desc.linear_velocity))
                .angvel(to_glam_vec(&desc.angular_velocity))
                .gravity_scale(desc.gravity_scale),
        );
        let shape = match &desc.shape {
            BodyShape::Cuboid { half_extents: h } => ColliderBuilder::cuboid(h.x, h.y, h.z),
            BodyShape::Ball { radius } => ColliderBuilder::ball(*radius),
            BodyShape::Capsule {
                half_length,
                radius,
            } => ColliderBuilder::capsule_y(*half_length, *radius),
            BodyShape::Cylinder {
                half_height,
                radius,
            } => ColliderBuilder::cylinder(*half_height, *radius),
            BodyShape::HalfSpace { normal } => ColliderBuilder::halfspace(
                rapier3d_f64::na::Unit::new_unchecked(to_glam_vec(&normal.normalize())),
            ),
            BodyShape::TriMesh { vertices, indices } => {
                let v = vertices.iter().map(|p| to_glam_vec(&p.coords)).collect();
                ColliderBuilder::trimesh(v, indices.clone())
                    .map_err(|e| bad_body(&desc.name, "shape", format!("triangle mesh: {e}")))?
            }
        };
        let shape = match desc.kind {
            BodyKind::Dynamic(BodyMass::Density(d)) => shape.density(d),
            BodyKind::Dynamic(BodyMass::Given { mass, com, inertia }) => shape
                .density(0.0)
                .mass_properties(MassProperties::with_inertia_matrix(
                    to_glam_vec(&com),
                    mass,
                    crate::convert::to_glam_mat(&inertia),
                )),
            _ => shape.density(0.0),
        };
        let collider = ph.colliders.insert_with_parent(
            shape.friction(desc.friction).restitution(desc.restitution),
            handle,
            &mut ph.bodies,
        );
        let before = (desc.linear_velocity, desc.angular_velocity);
        self.user_bodies.push(UserBody {
            desc,
            handle,
            collider,
            before,
            removed: false,
        });
        Ok(BodyId(self.user_bodies.len() - 1))
    }

    /// The user bodies in the world (removed ones not counted).
    pub fn body_count(&self) -> usize {
        self.user_bodies.iter().filter(|b| !b.removed).count()
    }

    /// The description a body was added with (`None`: no such body, or removed).
    pub fn body_desc(&self, id: BodyId) -> Option<&BodyDesc> {
        self.body(id).map(|b| &b.desc)
    }

    fn body(&self, id: BodyId) -> Option<&UserBody> {
        self.user_bodies.get(id.0).filter(|b| !b.removed)
    }

    /// Take a body out of the world (its contacts end without an event); other ids stay valid.
    pub fn remove_body(&mut self, id: BodyId) -> Result<(), RapierError> {
        let handle = self.body(id).ok_or(RapierError::UnknownBody(id.0))?.handle;
        let ph = &mut self.physics;
        ph.bodies.remove(
            handle,
            &mut ph.islands,
            &mut ph.colliders,
            &mut ph.impulse_joints,
            &mut ph.multibody_joints,
            &mut ph.soft_bodies,
            true,
        );
        self.user_bodies[id.0].removed = true;
        // its contacts end without an event, for every robot of the world
        if let Some(t) = self.body_touching.get_mut(id.0) {
            *t = 0;
        }
        for g in &mut self.guests {
            if let Some(t) = g.body_touching.get_mut(id.0) {
                *t = 0;
            }
        }
        Ok(())
    }

    /// The current pose and twist of a user body (world frame).
    pub fn body_state(&self, id: BodyId) -> Option<BodyState> {
        let b = self.body(id)?;
        let rb = &self.physics.bodies[b.handle];
        Some(BodyState {
            pose: from_glam_pose(rb.position()),
            linear_velocity: from_glam_vec(rb.linvel()),
            angular_velocity: from_glam_vec(rb.angvel()),
        })
    }

    /// Place a fixed or kinematic body (a dynamic one is moved too, and keeps its velocity), e.g.
    /// from an entity the user moves.
    pub fn set_body_pose(
        &mut self,
        id: BodyId,
        pose: &IsometryMatrix3<f64>,
    ) -> Result<(), RapierError> {
        let b = self.body(id).ok_or(RapierError::UnknownBody(id.0))?;
        if !pose.to_homogeneous().iter().all(|x| x.is_finite()) {
            return Err(bad_body(&b.desc.name, "pose", "is not finite".into()));
        }
        let handle = b.handle;
        self.physics.bodies[handle].set_position(to_glam_pose(pose), true);
        Ok(())
    }

    /// Set the velocity of a kinematic or dynamic body (world, m/s and rad/s).
    pub fn set_body_velocity(
        &mut self,
        id: BodyId,
        linear: &Vector3<f64>,
        angular: &Vector3<f64>,
    ) -> Result<(), RapierError> {
        let b = self.body(id).ok_or(RapierError::UnknownBody(id.0))?;
        if !(linear.iter().chain(angular.iter()).all(|x| x.is_finite())) {
            return Err(bad_body(&b.desc.name, "velocity", "is not finite".into()));
        }
        let handle = b.handle;
        let rb = &mut self.physics.bodies[handle];
        rb.set_linvel(to_glam_vec(linear), true);
        rb.set_angvel(to_glam_vec(angular), true);
        Ok(())
    }

    /// Take the link–body contact events since the last call (oldest first; at most
    /// [`MAX_PENDING_EVENTS`] are kept, the oldest dropped beyond).
    pub fn take_body_contacts(&mut self) -> Vec<BodyContactEvent> {
        std::mem::take(&mut self.body_events)
    }

    /// The bodies' twists at the start of a physics period (for the ante-impact state).
    pub(super) fn remember_body_velocities(&mut self) {
        for b in self.user_bodies.iter_mut().filter(|b| !b.removed) {
            let rb = &self.physics.bodies[b.handle];
            b.before = (from_glam_vec(rb.linvel()), from_glam_vec(rb.angvel()));
        }
    }

    /// After a physics period ending at `t`: which links touch which bodies; a new contact gets its
    /// predictions ([`BodyContactEvent::Started`]), a lost one [`BodyContactEvent::Ended`].
    pub(super) fn scan_body_contacts(&mut self, t: f64) {
        for i in 0..self.user_bodies.len() {
            if self.user_bodies[i].removed {
                continue;
            }
            let mut now = 0u128;
            // the deepest point of each touching link (a body touches a handful at once)
            let mut deepest = [(usize::MAX, None::<Touch>); MAX_TOUCHING_LINKS];
            let collider = self.user_bodies[i].collider;
            for pair in self.physics.narrow_phase.contact_pairs_with(collider) {
                let robot_is_1 = pair.collider2 == collider;
                let other = if robot_is_1 {
                    pair.collider1
                } else {
                    pair.collider2
                };
                // links beyond the 128th are not watched (the touching set is a 128-bit mask)
                let Some(link) = self.link_of_collider(other).filter(|&l| l < 128) else {
                    continue;
                };
                for m in pair.manifolds() {
                    for c in &m.points {
                        if !(c.dist <= 0.0 || c.data.impulse > 0.0) {
                            continue;
                        }
                        let slot = deepest
                            .iter()
                            .position(|(l, _)| *l == link)
                            .or_else(|| deepest.iter().position(|(l, _)| *l == usize::MAX));
                        let Some(slot) = slot else { continue };
                        now |= 1 << link;
                        let robot_collider = &self.physics.colliders[other];
                        let local = if robot_is_1 { c.local_p1 } else { c.local_p2 };
                        let p = from_glam_pose(robot_collider.position())
                            * Point3::from(from_glam_vec(local));
                        let n = from_glam_vec(m.data.normal);
                        let n = if robot_is_1 { -n } else { n };
                        let d = &mut deepest[slot];
                        if d.1.is_none_or(|d| c.dist < d.dist) {
                            *d = (
                                link,
                                Some(Touch {
                                    dist: c.dist,
                                    point: p.coords,
                                    normal: n,
                                }),
                            );
                        }
                    }
                }
            }
            if self.body_touching.len() <= i {
                self.body_touching.resize(self.user_bodies.len(), 0);
            }
            let was = self.body_touching[i];
            if now == 0 && was == 0 {
                continue;
            }
            self.body_touching[i] = now;
            let mut changed = now ^ was;
            while changed != 0 {
                let link = changed.trailing_zeros() as usize;
                changed &= changed - 1;
                let touch = deepest
                    .iter()
                    .find(|(l, _)| *l == link)
                    .and_then(|(_, t)| *t);
                let bit = 1u128 << link;
                if now & bit != 0 && was & bit == 0 {
                    if let Some(d) = touch {
                        let event = self.body_contact(t, BodyId(i), link, d.point, d.normal);
                        self.body_monitor
                            .body_contact_started(&event, &self.coupling.q_start);
                        self.push_body_event(BodyContactEvent::Started(Box::new(event)));
                    }
                } else if now & bit == 0 && was & bit != 0 {
                    let b = &self.user_bodies[i];
                    let rb = &self.physics.bodies[b.handle];
                    let object_velocity = matches!(b.desc.kind, BodyKind::Dynamic(_))
                        .then(|| (from_glam_vec(rb.linvel()), from_glam_vec(rb.angvel())));
                    if self.body_monitor.pending_pair() == Some((link, Some(BodyId(i))))
                        && let Some((v, _)) = object_velocity
                    {
                        self.body_monitor.body_velocity(v, true);
                    }
                    self.body_monitor.contact_ended(t);
                    self.push_body_event(BodyContactEvent::Ended {
                        time: t,
                        body: BodyId(i),
                        link,
                        object_velocity,
                    });
                }
            }
        }
    }

    /// After the scan: the followed body's current velocity, and the body monitor's sample at `t`
    /// (its report, once the fit window has passed, joins the plate's).
    pub(super) fn sample_body_monitor(&mut self, t: f64) {
        if let Some(id) = self.body_monitor.followed_body()
            && let Some(s) = self.body_state(id)
        {
            self.body_monitor.body_velocity(s.linear_velocity, false);
        }
        if let Some(r) = self.body_monitor.sample(t, &self.q) {
            self.reports.push(r);
        }
    }

    fn push_body_event(&mut self, e: BodyContactEvent) {
        if self.body_events.len() >= MAX_PENDING_EVENTS {
            self.body_events.remove(0);
        }
        self.body_events.push(e);
    }

    /// The model body whose link carries `collider`, if it is the robot's.
    fn link_of_collider(&self, collider: ColliderHandle) -> Option<usize> {
        let parent = self.physics.colliders.get(collider)?.parent()?;
        self.physics.links.iter().position(|h| *h == parent)
    }

    /// The predictions for a contact of `link` with body `id` at `point` (world) with the normal out
    /// of the body; the ante-impact state is the period's start.
    fn body_contact(
        &mut self,
        t: f64,
        id: BodyId,
        link: usize,
        point: Vector3<f64>,
        normal: Vector3<f64>,
    ) -> BodyContact {
        let b = &self.user_bodies[id.0];
        let rb = &self.physics.bodies[b.handle];
        let robot_mu = self.env.friction.mu;
        let mu = CoefficientCombineRule::combine(
            robot_mu,
            b.desc.friction,
            CoefficientCombineRule::Average,
            CoefficientCombineRule::Average,
        );
        let restitution = CoefficientCombineRule::combine(
            self.settings.restitution,
            b.desc.restitution,
            CoefficientCombineRule::Average,
            CoefficientCombineRule::Average,
        );
        // the contact point in the link's frame (Rapier's link frames are the model's body frames)
        let link_pose = from_glam_pose(self.physics.bodies[self.physics.links[link]].position());
        let local = link_pose.inverse() * Point3::from(point);
        // where that point was at the period's start, to place the object's centre of mass with the
        // lever it has now
        crate::dynamics::kinematics::forward_kinematics_unchecked(
            &self.robot.model,
            &mut self.ws.data,
            &self.coupling.q_start,
        );
        let p_start = self.to_world(&(self.ws.data.body_pose[link] * local).coords);
        let com_now = from_glam_vec(rb.center_of_mass());
        let (v0, w0) = b.before;
        let object = match b.desc.kind {
            BodyKind::Fixed => None,
            BodyKind::Kinematic => Some(ContactObject::kinematic(
                com_now + (p_start - point),
                v0,
                w0,
            )),
            BodyKind::Dynamic(_) => {
                let rot = from_glam_rot(*rb.rotation()).to_rotation_matrix();
                let li = rb
                    .mass_properties()
                    .local_mprops
                    .reconstruct_inertia_matrix();
                let li = Matrix3::from_column_slice(&[
                    li.x_axis.x,
                    li.x_axis.y,
                    li.x_axis.z,
                    li.y_axis.x,
                    li.y_axis.y,
                    li.y_axis.z,
                    li.z_axis.x,
                    li.z_axis.y,
                    li.z_axis.z,
                ]);
                let inertia = rot.matrix() * li * rot.matrix().transpose();
                Some(
                    ContactObject::at_rest(rb.mass(), inertia, com_now + (p_start - point))
                        .moving(v0, w0),
                )
            }
        };
        let simulated = matches!(b.desc.kind, BodyKind::Dynamic(_))
            .then(|| (from_glam_vec(rb.linvel()), from_glam_vec(rb.angvel())));
        let contact = Contact {
            point: ContactPoint::BodyPoint {
                body: link,
                point: local.coords,
            },
            // the predictor works in the robot's base frame
            normal: Unit::new_normalize(self.rotate_to_base(&normal)),
        };
        let object_in_base = object.map(|o| self.object_to_base(&o));
        // Coulomb's law, not the paper's sliding: a link meets a body in any direction, often with
        // little slip, where sliding friction throughout would reverse it (Rapier's solver sticks)
        let settings = PredictorSettings {
            mu,
            restitution,
            friction_law: FrictionLaw::Coulomb,
            ..Default::default()
        };
        let mut out = BodyContact {
            time: t,
            body: id,
            link,
            point,
            normal,
            mu,
            restitution,
            qdot_minus: self.coupling.qd_start.iter().copied().collect(),
            predicted_qdot_plus: None,
            predicted_impulse: None,
            predicted_object: None,
            object_velocity_minus: object.map(|o| (o.linear_velocity, o.angular_velocity)),
            simulated_object_velocity_plus: simulated,
            error: None,
        };
        match predict_variants_against(
            &self.robot.model,
            &mut self.body_predictor,
            &self.coupling.q_start,
            &self.coupling.qd_start,
            &contact,
            object_in_base.as_ref(),
            &settings,
        ) {
            Ok(p) => {
                let approaching = p.impulse_normal.theta > 0.0;
                if approaching {
                    out.predicted_qdot_plus =
                        Some(p.qdot_plus.map(|_, x| x.iter().copied().collect()));
                    out.predicted_impulse = Some(p.impulse_normal);
                    out.predicted_object = p.object.map(|o| o.map(|_, x| self.impact_to_world(x)));
                }
            }
            Err(e) => out.error = Some(e),
        }
        out
    }

    /// A point of the robot's base frame in the world frame (the same for the world's first robot).
    pub(super) fn to_world(&self, p: &Vector3<f64>) -> Vector3<f64> {
        match &self.base {
            Some(b) => (b * Point3::from(*p)).coords,
            None => *p,
        }
    }

    /// A world-frame vector in the robot's base frame.
    pub(super) fn rotate_to_base(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match &self.base {
            Some(b) => b.rotation.inverse() * v,
            None => *v,
        }
    }

    /// A world-frame vector of the robot's base frame in the world frame.
    fn rotate_to_world(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match &self.base {
            Some(b) => b.rotation * v,
            None => *v,
        }
    }

    /// An object given in the world frame, in the robot's base frame.
    fn object_to_base(&self, o: &ContactObject) -> ContactObject {
        let Some(b) = &self.base else { return *o };
        let r = b.rotation.inverse();
        ContactObject {
            inertia: r.matrix() * o.inertia * r.matrix().transpose(),
            com: (b.inverse() * Point3::from(o.com)).coords,
            linear_velocity: r * o.linear_velocity,
            angular_velocity: r * o.angular_velocity,
            ..*o
        }
    }

    /// A predicted object twist of the robot's base frame, in the world frame.
    fn impact_to_world(&self, x: &ObjectImpact) -> ObjectImpact {
        ObjectImpact {
            linear_velocity_plus: self.rotate_to_world(&x.linear_velocity_plus),
            angular_velocity_plus: self.rotate_to_world(&x.angular_velocity_plus),
            point_velocity_minus: self.rotate_to_world(&x.point_velocity_minus),
            point_velocity_plus: self.rotate_to_world(&x.point_velocity_plus),
        }
    }
}

/// Most links of the robot that one body touches at once that the scan follows (more are not
/// reported).
const MAX_TOUCHING_LINKS: usize = 8;

/// Most link–body contact events kept between two [`RapierWorld::take_body_contacts`].
pub const MAX_PENDING_EVENTS: usize = 1024;

fn bad_body(name: &str, field: &'static str, problem: String) -> RapierError {
    RapierError::Body {
        body: name.to_string(),
        field,
        problem,
    }
}

/// Check a body's values: finite pose and velocities, positive sizes, μ ≥ 0, e in [0, 1], mass
/// properties for a dynamic body, and the shapes each kind can have.
fn check_body(d: &BodyDesc) -> Result<(), RapierError> {
    let bad = |field: &'static str, problem: String| bad_body(&d.name, field, problem);
    if !d.pose.to_homogeneous().iter().all(|x| x.is_finite()) {
        return Err(bad("pose", "is not finite".into()));
    }
    if !(d.linear_velocity.iter().chain(d.angular_velocity.iter())).all(|x| x.is_finite()) {
        return Err(bad("velocity", "is not finite".into()));
    }
    if !(d.friction.is_finite() && d.friction >= 0.0) {
        return Err(bad(
            "friction",
            format!("{}: must be finite and >= 0", d.friction),
        ));
    }
    if !d.gravity_scale.is_finite() {
        return Err(bad(
            "gravity_scale",
            format!("{}: must be finite", d.gravity_scale),
        ));
    }
    if !(0.0..=1.0).contains(&d.restitution) {
        return Err(bad(
            "restitution",
            format!("{}: must lie in [0, 1]", d.restitution),
        ));
    }
    let positive = |what: &str, x: f64| -> Result<(), RapierError> {
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            Err(bad(
                "shape",
                format!("{what} = {x} m: must be finite and > 0"),
            ))
        }
    };
    match &d.shape {
        BodyShape::Cuboid { half_extents: h } => {
            for (k, x) in h.iter().enumerate() {
                positive(["half extent x", "half extent y", "half extent z"][k], *x)?;
            }
        }
        BodyShape::Ball { radius } => positive("radius", *radius)?,
        BodyShape::Capsule {
            half_length,
            radius,
        } => {
            positive("radius", *radius)?;
            if !(half_length.is_finite() && *half_length >= 0.0) {
                return Err(bad(
                    "shape",
                    format!("half length = {half_length} m: must be >= 0"),
                ));
            }
        }
        BodyShape::Cylinder {
            half_height,
            radius,
        } => {
            positive("radius", *radius)?;
            positive("half height", *half_height)?;
        }
        BodyShape::HalfSpace { normal } => {
            if !(normal.iter().all(|x| x.is_finite()) && normal.norm() > 1e-12) {
                return Err(bad(
                    "shape",
                    "half-space normal must be finite and non-zero".into(),
                ));
            }
            if d.kind != BodyKind::Fixed {
                return Err(bad("kind", "a half-space can only be a fixed body".into()));
            }
        }
        BodyShape::TriMesh { vertices, indices } => {
            if indices.is_empty() || indices.len() > MAX_TRIANGLES {
                return Err(bad(
                    "shape",
                    format!(
                        "triangle mesh with {} triangles: needs 1 to {MAX_TRIANGLES}",
                        indices.len()
                    ),
                ));
            }
            if let Some(v) = vertices
                .iter()
                .position(|p| !p.iter().all(|x| x.is_finite()))
            {
                return Err(bad(
                    "shape",
                    format!("triangle mesh vertex {v} is not finite"),
                ));
            }
            if let Some(t) = indices
                .iter()
                .position(|t| t.iter().any(|&i| i as usize >= vertices.len()))
            {
                return Err(bad(
                    "shape",
                    format!(
                        "triangle {t} names a vertex beyond the {} given",
                        vertices.len()
                    ),
                ));
            }
            if matches!(d.kind, BodyKind::Dynamic(BodyMass::Density(_))) {
                return Err(bad(
                    "mass",
                    "a dynamic triangle mesh needs given mass properties (BodyMass::Given)".into(),
                ));
            }
        }
    }
    match d.kind {
        BodyKind::Dynamic(BodyMass::Density(rho)) if !(rho.is_finite() && rho > 0.0) => Err(bad(
            "mass",
            format!("density {rho} kg/m^3: must be finite and > 0"),
        )),
        BodyKind::Dynamic(BodyMass::Given { mass, com, inertia }) => {
            let object = ContactObject::at_rest(mass, inertia, com);
            // the predictor's own check of mass and inertia, at the body's centre of mass
            crate::predictor::two_body::check_object(&object)
                .map_err(|e| bad("mass", e.to_string()))
        }
        _ => Ok(()),
    }
}
