//! Forward kinematics (Featherstone 2008, §4.? joint models; world-frame form).
//!
//! For body `i` with parent `λ(i)` and joint origin `X_J0` (pose of the joint frame at `q = 0` in the
//! parent body frame), the world pose is `ᵂT_i = ᵂT_λ(i) · X_J0 · J(q_i)` with `J` a rotation about
//! (revolute) or a translation along (prismatic) the joint axis `a`. The joint's motion subspace in
//! world coordinates at the world origin is `S_i = (a_w, p × a_w)` for a revolute joint through the
//! world point `p`, and `S_i = (0, a_w)` for a prismatic joint (`a_w` the world-frame axis).

use super::{Data, InputError, check_vector, spatial::{Motion, SpatialInertia}};
use crate::model::{JointKind, Model};
use nalgebra::{DVector, IsometryMatrix3, Rotation3, Translation3, Vector3};

/// Compute the world pose of every body, the joints' world motion subspaces and the bodies'
/// world-frame spatial inertias into `data`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &DVector<f64>) -> Result<(), InputError> {
    check_vector(model, "q", q)?;
    forward_kinematics_unchecked(model, data, q);
    Ok(())
}

pub(crate) fn forward_kinematics_unchecked(model: &Model, data: &mut Data, q: &DVector<f64>) {
    for (i, joint) in model.joints.iter().enumerate() {
        let parent = match joint.parent {
            Some(p) => data.body_pose[p],
            None => IsometryMatrix3::identity(),
        };
        let x = parent * joint.origin;
        let axis_w: Vector3<f64> = x.rotation * joint.axis.into_inner();
        let (pose, s) = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let r = Rotation3::from_axis_angle(&joint.axis, q[i]);
                let p = x.translation.vector;
                (IsometryMatrix3::from_parts(x.translation, x.rotation * r), Motion { ang: axis_w, lin: p.cross(&axis_w) })
            }
            JointKind::Prismatic => {
                let t = Translation3::from(joint.axis.into_inner() * q[i]);
                (x * t, Motion { ang: Vector3::zeros(), lin: axis_w })
            }
        };
        data.body_pose[i] = pose;
        data.motion_subspace[i] = s;
        let b = &model.bodies[i];
        let r = pose.rotation.matrix();
        let c = pose.rotation * b.com + pose.translation.vector;
        data.inertia_world[i] = SpatialInertia::from_com(b.mass, &c, &(r * b.inertia * r.transpose()));
    }
}

/// World pose of frame `frame` (a URDF link) from the body poses of the last
/// [`forward_kinematics`] call.
pub fn frame_pose(model: &Model, data: &Data, frame: usize) -> IsometryMatrix3<f64> {
    let f = &model.frames[frame];
    match f.body {
        Some(b) => data.body_pose[b] * f.placement,
        None => f.placement,
    }
}
