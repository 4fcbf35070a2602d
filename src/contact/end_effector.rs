//! The end-effector sphere of a [`Robot`] against a [`Plate`]: the sphere centre, the contact point's
//! velocity `v = J(q) q̇` (the linear rows of the point Jacobian) and the contact geometry, computed
//! once here for the flexible-joint simulator, the Rapier world and the scenario checks.
//!
//! The sphere's tip is the origin of the contact frame; its centre lies `radius` behind the tip along
//! the frame's −z axis: `c = p_frame − r · R_frame e_z` (world frame, m).

use super::Plate;
use crate::dynamics::{Data, frame_point, point_jacobian};
use crate::model::Model;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Vector3};

/// The sphere–plate contact of the end effector, from the robot's kinematics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndEffectorContact {
    /// Signed penetration δ \[m\] (> 0 in contact, < 0 the gap).
    pub penetration: f64,
    /// Deepest point of the sphere, world frame \[m\].
    pub point: Vector3<f64>,
    /// Unit normal out of the plate, world frame.
    pub normal: Vector3<f64>,
    /// Velocity of the robot's material point at `point`, world frame [m/s].
    pub velocity: Vector3<f64>,
    /// The body carrying the sphere.
    pub body: usize,
}

impl EndEffectorContact {
    /// Normal velocity `n · v` [m/s] (negative: approaching); the penetration rate is `−n · v`.
    pub fn normal_velocity(&self) -> f64 {
        self.normal.dot(&self.velocity)
    }
}

/// The sphere's centre in its contact frame: `radius` behind the tip along −z \[m\].
pub fn sphere_centre_in_frame(radius: f64) -> Vector3<f64> {
    -Vector3::z() * radius
}

/// Centre (world frame, m) of a sphere of `radius` whose tip is the origin of `frame`, with the
/// kinematics in `data` current.
pub fn sphere_centre_at(model: &Model, data: &Data, frame: usize, radius: f64) -> Vector3<f64> {
    frame_point(model, data, frame, &sphere_centre_in_frame(radius))
}

/// Centre of the end-effector sphere (world frame, m) and the body carrying it. The kinematics in
/// `data` must be current. `None` when the contact frame is fixed to the base (the robot loader
/// rejects such a robot; a hand-built one can have it).
pub fn sphere_centre(robot: &Robot, data: &Data) -> Option<(Vector3<f64>, usize)> {
    let frame = robot.contact.frame;
    let body = robot.model.frames().get(frame)?.body?;
    Some((
        sphere_centre_at(&robot.model, data, frame, robot.contact.radius),
        body,
    ))
}

/// `v = J q̇` from the linear rows of a 6 × n point Jacobian [m/s].
pub fn point_velocity(jac: &DMatrix<f64>, qdot: &DVector<f64>) -> Vector3<f64> {
    let mut v = Vector3::zeros();
    // column-major: column j starts at j · rows; its first three entries are the linear rows
    for (col, qd) in jac
        .as_slice()
        .chunks_exact(jac.nrows())
        .zip(qdot.as_slice())
    {
        v += Vector3::new(col[0], col[1], col[2]) * *qd;
    }
    v
}

/// The end-effector contact when the sphere is within `margin` \[m\] of the plate (0: touching or
/// penetrating), with the kinematics in `data` current. `jac` (6 × n) receives the point Jacobian at
/// the contact point, for applying the contact force as `Jᵀ f`.
pub fn end_effector_contact(
    robot: &Robot,
    plate: &Plate,
    data: &Data,
    qdot: &DVector<f64>,
    margin: f64,
    jac: &mut DMatrix<f64>,
) -> Option<EndEffectorContact> {
    let (centre, body) = sphere_centre(robot, data)?;
    let c = plate.sphere_contact(&centre, robot.contact.radius, margin)?;
    point_jacobian(&robot.model, data, Some(body), &c.point, jac);
    Some(EndEffectorContact {
        penetration: c.penetration,
        point: c.point,
        normal: c.normal,
        velocity: point_velocity(jac, qdot),
        body,
    })
}
