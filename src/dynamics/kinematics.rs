//! Forward kinematics (Featherstone 2008, ch. 4 joint models, in world coordinates).
//!
//! For body `i` with parent `λ(i)` and joint origin `X_J0` (pose of the joint frame at `q = 0` in the
//! parent body frame), the world pose is `ᵂT_i = ᵂT_λ(i) · X_J0 · J(q_i)` with `J` a rotation about
//! (revolute) or a translation along (prismatic) the joint axis `a`. The joint's motion subspace in
//! world coordinates at the world origin is `S_i = (a_w, p × a_w)` for a revolute joint through the
//! world point `p`, and `S_i = (0, a_w)` for a prismatic joint (`a_w` the world-frame axis).

use super::{
    Data, InputError, check_vector,
    spatial::{Motion, SpatialInertia},
};
use crate::model::{JointKind, Model};
use multiversion::multiversion;
use nalgebra::{DVector, IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

/// Compute the world pose of every body, the joints' world motion subspaces and the bodies'
/// world-frame spatial inertias into `data`.
pub fn forward_kinematics(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), InputError> {
    check_vector(model, "q", q)?;
    forward_kinematics_unchecked(model, data, q);
    Ok(())
}

/// Placements only: the world pose of every body into `data.body_pose` (for [`frame_pose`]), without
/// the motion subspaces and world inertias that CRBA, RNEA and ABA need (Pinocchio's
/// `forwardKinematics` without velocities). `data`'s other buffers are left stale.
pub fn forward_kinematics_placements(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), InputError> {
    check_vector(model, "q", q)?;
    placements_unchecked(model, data, q);
    Ok(())
}

#[multiversion(targets("x86_64+avx+avx2"))]
fn placements_unchecked(model: &Model, data: &mut Data, q: &DVector<f64>) {
    kinematics_pass::<false, false>(model, data, q);
}

/// The body poses and the joints' world motion subspaces, without the world inertias (what
/// [`gravity_torques`](super::gravity_torques) and the Jacobians need); `data.inertia_world` is left
/// stale.
#[multiversion(targets("x86_64+avx+avx2"))]
pub(crate) fn poses_and_subspaces_unchecked(model: &Model, data: &mut Data, q: &DVector<f64>) {
    kinematics_pass::<true, false>(model, data, q);
}

#[multiversion(targets("x86_64+avx+avx2"))]
pub(crate) fn forward_kinematics_unchecked(model: &Model, data: &mut Data, q: &DVector<f64>) {
    kinematics_pass::<true, true>(model, data, q);
}

/// One outward pass; `MOTION` adds the motion subspaces, `INERTIA` the world inertias.
#[inline(always)]
fn kinematics_pass<const MOTION: bool, const INERTIA: bool>(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) {
    for (i, joint) in model.joints.iter().enumerate() {
        let (pr, pp) = match joint.parent {
            Some(p) => (
                *data.body_pose[p].rotation.matrix(),
                data.body_pose[p].translation.vector,
            ),
            None => (Matrix3::identity(), Vector3::zeros()),
        };
        // joint frame at q = 0 in world coordinates
        let xr = pr * joint.origin.rotation.matrix();
        let xp = pr * joint.origin.translation.vector + pp;
        let (rot, pos, s) = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let a = joint.axis.into_inner();
                let (rot, axis_w) = if a.x == 0.0 && a.y == 0.0 {
                    // axis ±z (the common URDF case): R · R_z(±q) by columns, no matrix product;
                    // the world axis is ± the third column
                    let sign = a.z.signum();
                    let (sn, cs) = (q[i] * sign).sin_cos();
                    let (c0, c1) = (xr.column(0).into_owned(), xr.column(1).into_owned());
                    let c2 = xr.column(2).into_owned();
                    (
                        Matrix3::from_columns(&[c0 * cs + c1 * sn, c1 * cs - c0 * sn, c2]),
                        c2 * sign,
                    )
                } else {
                    (
                        xr * Rotation3::from_axis_angle(&joint.axis, q[i]).matrix(),
                        xr * a,
                    )
                };
                (
                    rot,
                    xp,
                    Motion {
                        ang: axis_w,
                        lin: xp.cross(&axis_w),
                    },
                )
            }
            JointKind::Prismatic => {
                let axis_w = xr * joint.axis.into_inner();
                (
                    xr,
                    xp + axis_w * q[i],
                    Motion {
                        ang: Vector3::zeros(),
                        lin: axis_w,
                    },
                )
            }
        };
        data.body_pose[i] = IsometryMatrix3::from_parts(
            Translation3::from(pos),
            Rotation3::from_matrix_unchecked(rot),
        );
        if MOTION {
            data.motion_subspace[i] = s;
        }
        if INERTIA {
            let b = &model.bodies[i];
            data.inertia_world[i] =
                SpatialInertia::from_com_at_pose(b.mass, &b.com, &b.inertia, &rot, &pos);
        }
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
