//! Contacts between the robots of one world ([`RapierWorld::add_robot`]): at each contact start
//! between a link of robot `a` and a link of robot `b`, the two-robot impact map predicts both
//! robots' `q̇⁺` with each inertia variant.
//!
//! ## The two-robot map
//! Stack both robots, `(q̇_a, q̇_b)` with inertia `diag(M_a + B_a, M_b + B_b)` and the contact
//! Jacobian `[J_a, −J_b]` (the linear rows of each robot's point Jacobian at the contact, world
//! frame). As for a free object ([`predict_two_body`](crate::predictor::predict_two_body)), the
//! relative contact velocity changes by `W Λ` with `W = J_a M_a⁻¹ J_aᵀ + J_b M_b⁻¹ J_bᵀ`: robot `b`
//! enters robot `a`'s map as a [`PointPartner`] with `W_b = J_b M_b⁻¹ J_bᵀ` and its point velocity
//! `J_b q̇_b⁻` ([`predict_against_point`]), and takes the opposite impulse,
//! `q̇_b⁺ = q̇_b⁻ − M_b⁻¹ J_bᵀ Λ`. Both robots use the same inertia variant (`M`, `M + B_ρ` or
//! `M + B_θ`) in each prediction. The contact law is Coulomb's ([`FrictionLaw::Coulomb`]), μ and `e`
//! the means of the two robots' (Rapier's pair rule).

use super::{RapierWorld, RobotId};
use crate::convert::{from_glam_pose, from_glam_vec};
use crate::dynamics::{self, Data};
use crate::predictor::{
    Contact, ContactPoint, FrictionLaw, InertiaVariant, PerVariant, PointPartner, PredictError,
    PredictorData, PredictorSettings, predict_against_point,
};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, IsometryMatrix3, Matrix3, Point3, Unit, Vector3};
use rapier3d_f64::prelude::ColliderHandle;

/// A contact between links of two robots of one world, at its start.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotContact {
    /// End of the physics period in which the contact started \[s\].
    pub time: f64,
    /// The two robots (`robots[0] < robots[1]`).
    pub robots: [RobotId; 2],
    /// Their model bodies (links) in contact.
    pub links: [usize; 2],
    /// The contact point on the first robot's link, world frame \[m\].
    pub point: Vector3<f64>,
    /// Unit normal out of the second robot's link towards the first's, world frame.
    pub normal: Vector3<f64>,
    /// The pair's Coulomb μ and restitution, used in the predictions.
    pub mu: f64,
    /// The pair's restitution.
    pub restitution: f64,
    /// Each robot's joint velocity before the impact [rad/s] (the period's start).
    pub qdot_minus: [Vec<f64>; 2],
    /// Each robot's predicted `q̇⁺` per variant [rad/s]; `None` when the links were not approaching
    /// (no impact) or the prediction failed (`error`).
    pub predicted_qdot_plus: Option<[PerVariant<Vec<f64>>; 2]>,
    /// The predicted normal impulse on the first robot per variant [N·s].
    pub predicted_impulse: Option<PerVariant<f64>>,
    /// Why there is no prediction, if it failed.
    pub error: Option<PredictError>,
}

/// A change of contact between two robots' links.
#[derive(Clone, Debug, PartialEq)]
pub enum RobotContactEvent {
    /// Two links started touching.
    Started(Box<RobotContact>),
    /// They stopped touching (end of the period in which they separated, s).
    Ended {
        /// Time \[s\].
        time: f64,
        /// The two robots.
        robots: [RobotId; 2],
        /// Their links.
        links: [usize; 2],
    },
}

/// A touching pair of links in one scan: the robots, the links, the deepest point's distance \[m\],
/// the point on the first robot's link and the normal out of the second's (world).
pub(super) type Touch = ([usize; 2], [usize; 2], f64, Vector3<f64>, Vector3<f64>);

/// One robot's side of a robot–robot contact: its model, base, state at the period's start, and
/// the contact point in its link's frame.
struct Side<'a> {
    robot: &'a Robot,
    base: IsometryMatrix3<f64>,
    q: &'a DVector<f64>,
    qd: &'a DVector<f64>,
    link: usize,
    local: Vector3<f64>,
}

/// The linear point Jacobian (3 × n, the robot's base frame) of `s`'s contact point at its `q`, and
/// the point (base frame).
fn point_rows(s: &Side<'_>) -> (DMatrix<f64>, Vector3<f64>) {
    let model = &s.robot.model;
    let mut d = Data::new(model);
    dynamics::kinematics::forward_kinematics_unchecked(model, &mut d, s.q);
    let p = (d.body_pose[s.link] * Point3::from(s.local)).coords;
    let mut jac = DMatrix::zeros(6, model.nv());
    dynamics::point_jacobian(model, &d, Some(s.link), &p, &mut jac);
    (jac.rows(0, 3).into_owned(), p)
}

/// `(M + B_v)(q)` of `s`'s robot [kg·m²].
fn inertia(s: &Side<'_>, v: InertiaVariant) -> Result<DMatrix<f64>, PredictError> {
    let mut d = Data::new(&s.robot.model);
    let mut m = dynamics::crba(&s.robot.model, &mut d, s.q)?.clone();
    for (i, b) in s.robot.actuators.motor_inertia(v).iter().enumerate() {
        m[(i, i)] += b;
    }
    Ok(m)
}

/// Both robots' `q̇⁺` per variant and `a`'s normal impulse, for a contact with world normal `n` (out
/// of `b` towards `a`); `None` when not approaching.
#[allow(clippy::type_complexity)]
fn predict_pair(
    a: &Side<'_>,
    b: &Side<'_>,
    n: &Vector3<f64>,
    mu: f64,
    restitution: f64,
) -> Result<Option<([PerVariant<Vec<f64>>; 2], PerVariant<f64>)>, PredictError> {
    let (jb, _) = point_rows(b);
    let (ra, rb) = (a.base.rotation, b.base.rotation);
    // b's frame → a's frame
    let b_to_a = ra.inverse() * rb;
    let vb = b_to_a * (&jb * b.qd).fixed_rows::<3>(0).into_owned();
    let contact = Contact {
        point: ContactPoint::BodyPoint {
            body: a.link,
            point: a.local,
        },
        normal: Unit::new_normalize(ra.inverse() * n),
    };
    let mut data = PredictorData::new(a.robot)?;
    let mut out_a = PerVariant::<Vec<f64>>::default();
    let mut out_b = PerVariant::<Vec<f64>>::default();
    let mut impulse = PerVariant::default();
    for v in InertiaVariant::ALL {
        let mb = inertia(b, v)?;
        let chol = mb.cholesky().ok_or(PredictError::NotPositiveDefinite)?;
        // W_b = J_b M_b⁻¹ J_bᵀ in b's frame, then in a's
        let w_b = &jb * chol.solve(&jb.transpose());
        let w_b = Matrix3::from_fn(|r, c| w_b[(r, c)]);
        let w_a = b_to_a.matrix() * w_b * b_to_a.matrix().transpose();
        let partner = PointPartner {
            inverse_inertia: w_a,
            point_velocity: vb,
        };
        let settings = PredictorSettings {
            inertia: v,
            mu,
            restitution,
            friction_law: FrictionLaw::Coulomb,
            ..Default::default()
        };
        let p = predict_against_point(
            &a.robot.model,
            &mut data,
            a.q,
            a.qd,
            &contact,
            &partner,
            &settings,
        )?;
        if p.impulse_normal <= 0.0 {
            return Ok(None);
        }
        impulse[v] = p.impulse_normal;
        out_a[v] = p.qdot_plus.iter().copied().collect();
        // the impulse on a, in b's frame; b takes minus it
        let lambda_a = contact.normal.into_inner() * p.impulse_normal + p.impulse_tangential;
        let lambda_b = b_to_a.inverse() * lambda_a;
        let dq_b = chol.solve(&(jb.transpose() * lambda_b));
        out_b[v] = (b.qd - dq_b).iter().copied().collect();
    }
    Ok(Some(([out_a, out_b], impulse)))
}

impl RapierWorld {
    /// The robot (0: this world's own, k: guest k − 1) and model body whose link carries
    /// `collider`.
    fn robot_link_of(&self, collider: ColliderHandle) -> Option<(usize, usize)> {
        let parent = self.physics.colliders.get(collider)?.parent()?;
        std::iter::once(&self.physics.links)
            .chain(self.guests.iter().map(|g| &g.physics.links))
            .enumerate()
            .find_map(|(r, links)| links.iter().position(|h| *h == parent).map(|l| (r, l)))
    }

    fn robot_ref(&self, r: usize) -> &RapierWorld {
        if r == 0 { self } else { &self.guests[r - 1] }
    }

    fn robot_mut(&mut self, r: usize) -> &mut RapierWorld {
        if r == 0 {
            self
        } else {
            &mut self.guests[r - 1]
        }
    }

    /// After a period ending at `t` (the guests' parts done): which links of different robots touch;
    /// a new contact gets both robots' predictions ([`RobotContactEvent::Started`]), a lost one
    /// [`RobotContactEvent::Ended`].
    pub(super) fn scan_robot_contacts(&mut self, t: f64) {
        // (robots, links) touching now, with the deepest point on the first robot's link and the
        // normal out of the second's
        // the buffer of the last scan, reused (no allocation once it has grown)
        let mut now = std::mem::take(&mut self.robot_scan);
        now.clear();
        for pair in self.physics.narrow_phase.contact_pairs() {
            let (Some(x), Some(y)) = (
                self.robot_link_of(pair.collider1),
                self.robot_link_of(pair.collider2),
            ) else {
                continue;
            };
            if x.0 == y.0 {
                continue;
            }
            // the first robot of the pair is the lower index
            let first_is_1 = x.0 < y.0;
            let (ra, rb) = if first_is_1 { (x, y) } else { (y, x) };
            let first = if first_is_1 {
                pair.collider1
            } else {
                pair.collider2
            };
            for m in pair.manifolds() {
                for c in &m.points {
                    if !(c.dist <= 0.0 || c.data.impulse > 0.0) {
                        continue;
                    }
                    let local = if first_is_1 { c.local_p1 } else { c.local_p2 };
                    let p = from_glam_pose(self.physics.colliders[first].position())
                        * Point3::from(from_glam_vec(local));
                    // the manifold normal points out of collider 1
                    let n = from_glam_vec(m.data.normal);
                    let n = if first_is_1 { -n } else { n };
                    let key = ([ra.0, rb.0], [ra.1, rb.1]);
                    match now.iter_mut().find(|e| (e.0, e.1) == key) {
                        Some(e) if c.dist < e.2 => *e = (key.0, key.1, c.dist, p.coords, n),
                        Some(_) => {}
                        None => now.push((key.0, key.1, c.dist, p.coords, n)),
                    }
                }
            }
        }
        let mut was = std::mem::take(&mut self.robot_touching);
        for &(robots, links, _, p, n) in &now {
            if !was.contains(&(robots, links)) {
                let c = self.robot_contact(t, robots, links, p, n);
                // each robot's report, once the fit window has passed
                for (k, &r) in robots.iter().enumerate() {
                    let w = self.robot_mut(r);
                    let q = w.coupling.q_start.clone();
                    if w.body_monitor.robot_contact_started(&c, k, &q) {
                        // the fit's first sample: the positions at the contact time itself
                        let now = w.q.clone();
                        if let Some(r) = w.body_monitor.sample(t, &now) {
                            w.reports.push(r);
                        }
                    }
                }
                self.push_robot_event(RobotContactEvent::Started(Box::new(c)));
            }
        }
        for &(robots, links) in &was {
            if !now.iter().any(|e| (e.0, e.1) == (robots, links)) {
                for &r in &robots {
                    self.robot_mut(r).body_monitor.contact_ended(t);
                }
                self.push_robot_event(RobotContactEvent::Ended {
                    time: t,
                    robots: robots.map(RobotId),
                    links,
                });
            }
        }
        was.clear();
        was.extend(now.iter().map(|e| (e.0, e.1)));
        self.robot_touching = was;
        self.robot_scan = now;
    }

    fn push_robot_event(&mut self, e: RobotContactEvent) {
        if self.robot_events.len() >= super::MAX_PENDING_EVENTS {
            self.robot_events.remove(0);
        }
        self.robot_events.push(e);
    }

    /// The predictions of a robot–robot contact start.
    fn robot_contact(
        &self,
        t: f64,
        robots: [usize; 2],
        links: [usize; 2],
        point: Vector3<f64>,
        normal: Vector3<f64>,
    ) -> RobotContact {
        let side = |k: usize| {
            let w = self.robot_ref(robots[k]);
            let pose = from_glam_pose(self.physics.bodies[w.physics.links[links[k]]].position());
            Side {
                robot: &w.robot,
                base: w.base.unwrap_or_else(IsometryMatrix3::identity),
                q: &w.coupling.q_start,
                qd: &w.coupling.qd_start,
                link: links[k],
                local: (pose.inverse() * Point3::from(point)).coords,
            }
        };
        let (a, b) = (side(0), side(1));
        let (wa, wb) = (self.robot_ref(robots[0]), self.robot_ref(robots[1]));
        let mu = 0.5 * (wa.env.friction.mu + wb.env.friction.mu);
        let restitution = 0.5 * (wa.settings.restitution + wb.settings.restitution);
        let mut out = RobotContact {
            time: t,
            robots: robots.map(RobotId),
            links,
            point,
            normal,
            mu,
            restitution,
            qdot_minus: [
                a.qd.iter().copied().collect(),
                b.qd.iter().copied().collect(),
            ],
            predicted_qdot_plus: None,
            predicted_impulse: None,
            error: None,
        };
        match predict_pair(&a, &b, &normal, mu, restitution) {
            Ok(Some((q, impulse))) => {
                out.predicted_qdot_plus = Some(q);
                out.predicted_impulse = Some(impulse);
            }
            Ok(None) => {}
            Err(e) => out.error = Some(e),
        }
        out
    }

    /// Take the contact events between this world's robots since the last call (oldest first; at
    /// most [`MAX_PENDING_EVENTS`](super::MAX_PENDING_EVENTS) kept).
    pub fn take_robot_contacts(&mut self) -> Vec<RobotContactEvent> {
        std::mem::take(&mut self.robot_events)
    }
}
