//! Forward kinematics (Featherstone 2008, ch. 4 joint models, in world coordinates).
//!
//! For body `i` with parent `λ(i)` and joint origin `X_J0` (pose of the joint frame at `q = 0` in the
//! parent body frame), the world pose is `ᵂT_i = ᵂT_λ(i) · X_J0 · J(q_i)` with `J` a rotation about
//! (revolute) or a translation along (prismatic) the joint axis `a`. The joint's motion subspace in
//! world coordinates at the world origin is `S_i = (a_w, p × a_w)` for a revolute joint through the
//! world point `p`, and `S_i = (0, a_w)` for a prismatic joint (`a_w` the world-frame axis).
//!
//! A revolute joint about ±z behind an origin that turns about x by a multiple of π/2 (every joint of
//! a modified-DH URDF such as the Panda's) takes a shorter step, decided once per model
//! (`model::KinematicStep`): the columns of `ᵂR_λ X_J0` are columns of `ᵂR_λ`, so
//! `ᵂR_i` costs one sine, one cosine and 12 products.

use super::{
    Data, InputError, check_vector,
    spatial::{Motion, SpatialInertia},
};
use crate::model::{Joint, JointKind, KinematicStep, Model, OriginRotation};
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

/// The base's world rotation.
const IDENTITY: Matrix3<f64> = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);

/// One outward pass; `MOTION` adds the motion subspaces, `INERTIA` the world inertias.
#[inline(always)]
fn kinematics_pass<const MOTION: bool, const INERTIA: bool>(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) {
    for (i, ((joint, step), &qi)) in model
        .joints
        .iter()
        .zip(&model.kinematic_step)
        .zip(q.as_slice())
        .enumerate()
    {
        // the parent's world pose, read in place (the identity for a joint on the base)
        let (pr, pp) = match joint.parent {
            Some(p) => (
                data.body_pose[p].rotation.matrix(),
                data.body_pose[p].translation.vector,
            ),
            None => (&IDENTITY, Vector3::zeros()),
        };
        // joint frame at q = 0 in world coordinates: position xp, rotation pr R_J0
        let xp = pr * joint.origin.translation.vector + pp;
        let (rot, pos, s) = match *step {
            KinematicStep::RevoluteZBehindQuarterTurnX { k, axis_sign } => {
                // R_x(k π/2) R_z(±q) by columns of pr
                let (c0, c1, c2) = quarter_turn_x_columns(pr, k);
                let (sn, cs) = (qi * axis_sign).sin_cos();
                let axis_w = c2 * axis_sign;
                (
                    Matrix3::from_columns(&[c0 * cs + c1 * sn, c1 * cs - c0 * sn, c2]),
                    xp,
                    Motion {
                        ang: axis_w,
                        lin: xp.cross(&axis_w),
                    },
                )
            }
            KinematicStep::Other(OriginRotation::QuarterTurnX(k)) => {
                let (c0, c1, c2) = quarter_turn_x_columns(pr, k);
                joint_motion(joint, &Matrix3::from_columns(&[c0, c1, c2]), xp, qi)
            }
            KinematicStep::Other(OriginRotation::General) => {
                let xr = pr * joint.origin.rotation.matrix();
                joint_motion(joint, &xr, xp, qi)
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

/// The columns of `pr · R_x(k π/2)`: columns of `pr`, some negated.
#[inline(always)]
fn quarter_turn_x_columns(pr: &Matrix3<f64>, k: u8) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (r0, r1, r2) = (
        pr.column(0).into_owned(),
        pr.column(1).into_owned(),
        pr.column(2).into_owned(),
    );
    match k {
        0 => (r0, r1, r2),
        1 => (r0, r2, -r1),
        2 => (r0, -r1, -r2),
        _ => (r0, -r2, r1),
    }
}

/// World rotation, position and motion subspace of joint `joint`'s frame at coordinate `qi`, from its
/// frame at `q = 0` (world rotation `xr`, position `xp`).
#[inline(always)]
fn joint_motion(
    joint: &Joint,
    xr: &Matrix3<f64>,
    xp: Vector3<f64>,
    qi: f64,
) -> (Matrix3<f64>, Vector3<f64>, Motion) {
    match joint.kind {
        JointKind::Revolute | JointKind::Continuous => {
            let a = joint.axis.into_inner();
            let (rot, axis_w) = if a.x == 0.0 && a.y == 0.0 {
                // axis ±z: R · R_z(±q) by columns, no matrix product; the world axis is ± the third
                // column
                let sign = a.z.signum();
                let (sn, cs) = (qi * sign).sin_cos();
                let (c0, c1) = (xr.column(0).into_owned(), xr.column(1).into_owned());
                let c2 = xr.column(2).into_owned();
                (
                    Matrix3::from_columns(&[c0 * cs + c1 * sn, c1 * cs - c0 * sn, c2]),
                    c2 * sign,
                )
            } else {
                (
                    xr * Rotation3::from_axis_angle(&joint.axis, qi).matrix(),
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
                *xr,
                xp + axis_w * qi,
                Motion {
                    ang: Vector3::zeros(),
                    lin: axis_w,
                },
            )
        }
    }
}

/// World position of the point `point` (coordinates in frame `frame`, a URDF link, m) from the body
/// poses of the last [`forward_kinematics`] call: two rotations of a vector, where
/// [`frame_pose`] composes two poses (the contact point of the predictor, every step of the
/// simulators).
pub fn frame_point(model: &Model, data: &Data, frame: usize, point: &Vector3<f64>) -> Vector3<f64> {
    let f = &model.frames[frame];
    let local = f.placement.rotation * point + f.placement.translation.vector;
    match f.body {
        Some(b) => data.body_pose[b].rotation * local + data.body_pose[b].translation.vector,
        None => local,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::from_urdf_str;
    use std::f64::consts::FRAC_PI_2;

    /// Joints behind each quarter turn about x, about +z and −z, a prismatic joint behind a quarter
    /// turn and a revolute joint behind a general origin.
    fn every_step() -> String {
        let joint = |i: usize, kind: &str, rpy: &str, axis: &str| {
            format!(
                r#"<joint name="j{i}" type="{kind}"><parent link="l{p}"/><child link="l{i}"/>
                <origin xyz="0.1 -0.2 0.3" rpy="{rpy}"/><axis xyz="{axis}"/>
                <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#,
                p = i - 1
            )
        };
        let link = |i: usize| {
            format!(
                r#"<link name="l{i}"><inertial><mass value="1.5"/><origin xyz="0.01 0.02 0.03"/>
                <inertia ixx="0.3" ixy="0.01" ixz="0.02" iyy="0.4" iyz="0.03" izz="0.5"/>
                </inertial></link>"#
            )
        };
        let h = FRAC_PI_2;
        let joints = [
            joint(1, "revolute", "0 0 0", "0 0 1"),
            joint(2, "revolute", &format!("{h} 0 0"), "0 0 -1"),
            joint(3, "continuous", &format!("{} 0 0", 2.0 * h), "0 0 1"),
            joint(4, "revolute", &format!("{} 0 0", -h), "0 0 -1"),
            joint(5, "prismatic", &format!("{h} 0 0"), "0 0 1"),
            joint(6, "revolute", "0.3 -0.2 0.1", "0 0 1"),
            joint(7, "revolute", &format!("{h} 0 0"), "0 0.6 0.8"),
        ];
        let links: String = (0..=7).map(link).collect();
        format!(r#"<robot name="steps">{links}{}</robot>"#, joints.concat())
    }

    #[test]
    fn the_quarter_turn_steps_match_the_general_product() {
        let fast = from_urdf_str(&every_step(), std::path::Path::new("steps.urdf")).unwrap();
        assert!(matches!(
            fast.kinematic_step[..5],
            [
                KinematicStep::RevoluteZBehindQuarterTurnX { k: 0, .. },
                KinematicStep::RevoluteZBehindQuarterTurnX { k: 1, .. },
                KinematicStep::RevoluteZBehindQuarterTurnX { k: 2, .. },
                KinematicStep::RevoluteZBehindQuarterTurnX { k: 3, .. },
                KinematicStep::Other(OriginRotation::QuarterTurnX(1)),
            ]
        ));
        let mut general = fast.clone();
        general.kinematic_step = vec![KinematicStep::Other(OriginRotation::General); fast.nv()];
        let (mut a, mut b) = (Data::new(&fast), Data::new(&general));
        for s in [0.0, 0.7, -2.9] {
            let q = DVector::from_fn(fast.nv(), |i, _| s * (1.0 + 0.3 * i as f64));
            forward_kinematics(&fast, &mut a, &q).unwrap();
            forward_kinematics(&general, &mut b, &q).unwrap();
            for i in 0..fast.nv() {
                let close = |x: &[f64], y: &[f64]| {
                    x.iter()
                        .zip(y)
                        .all(|(x, y)| (x - y).abs() <= 1e-14 * x.abs().max(1.0))
                };
                let (pa, pb) = (&a.body_pose[i], &b.body_pose[i]);
                assert!(
                    close(
                        pa.rotation.matrix().as_slice(),
                        pb.rotation.matrix().as_slice()
                    ),
                    "R, body {i}, s {s}"
                );
                assert!(
                    close(
                        pa.translation.vector.as_slice(),
                        pb.translation.vector.as_slice()
                    ),
                    "p, body {i}"
                );
                let (sa, sb) = (&a.motion_subspace[i], &b.motion_subspace[i]);
                assert!(
                    close(sa.ang.as_slice(), sb.ang.as_slice())
                        && close(sa.lin.as_slice(), sb.lin.as_slice()),
                    "S, body {i}"
                );
                let (ia, ib) = (&a.inertia_world[i], &b.inertia_world[i]);
                assert!(
                    close(ia.i_o.as_slice(), ib.i_o.as_slice())
                        && close(ia.h.as_slice(), ib.h.as_slice()),
                    "I, body {i}"
                );
            }
        }
    }
}
