//! Frame and point Jacobians with world-aligned axes at the point (Pinocchio's LOCAL_WORLD_ALIGNED).
//!
//! Column `j` of the 6 × n Jacobian of a point `p` on body `b` is, for each joint `j` supporting `b`,
//! linear part `S_j,lin + S_j,ang × p` (the velocity of the point for unit `q̇_j`) and angular part
//! `S_j,ang`; columns of joints not supporting `b` are zero. Rows: linear x, y, z, then angular x, y, z.
//! Requires a prior [`forward_kinematics`](super::forward_kinematics).

use super::{Data, kinematics::frame_point};
use crate::model::Model;
use nalgebra::{DMatrix, Vector3};

/// Write the 6 × n Jacobian of the world point `p` rigidly attached to body `body` into `out`
/// (`body = None`: a point on the fixed base, all zeros).
pub fn point_jacobian(
    model: &Model,
    data: &Data,
    body: Option<usize>,
    p: &Vector3<f64>,
    out: &mut DMatrix<f64>,
) {
    debug_assert_eq!(out.shape(), (6, model.nv()));
    out.fill(0.0);
    let mut b = body;
    while let Some(j) = b {
        let s = &data.motion_subspace[j];
        let v = s.point_velocity(p);
        for r in 0..3 {
            out[(r, j)] = v[r];
            out[(r + 3, j)] = s.ang[r];
        }
        b = model.joints[j].parent;
    }
}

/// Write the linear rows of [`point_jacobian`] (3 × n: the velocity of the world point `p` on body
/// `body` per unit `q̇_j`, world frame) into `out`; the angular rows are not computed.
pub fn point_linear_jacobian(
    model: &Model,
    data: &Data,
    body: Option<usize>,
    p: &Vector3<f64>,
    out: &mut DMatrix<f64>,
) {
    debug_assert_eq!(out.shape(), (3, model.nv()));
    let o = out.as_mut_slice(); // column-major: column j at 3 j
    o.fill(0.0);
    let mut b = body;
    while let Some(j) = b {
        let v = data.motion_subspace[j].point_velocity(p);
        o[3 * j..3 * j + 3].copy_from_slice(v.as_slice());
        b = model.joints[j].parent;
    }
}

/// Write the 6 × n Jacobian of the origin of frame `frame` into `data.jacobian` and return it.
pub fn frame_jacobian<'a>(model: &Model, data: &'a mut Data, frame: usize) -> &'a DMatrix<f64> {
    let p = frame_point(model, data, frame, &Vector3::zeros());
    let body = model.frames[frame].body;
    let mut jac = std::mem::take(&mut data.jacobian);
    point_jacobian(model, data, body, &p, &mut jac);
    data.jacobian = jac;
    &data.jacobian
}

/// The velocity-product ("bias") acceleration `J̇ q̇` of frame `frame`'s origin: classical linear
/// acceleration and angular acceleration [m/s², rad/s²] at `q̈ = 0`, world frame. Runs forward kinematics
/// and the RNEA forward pass without gravity (Featherstone 2008, §2.11: the classical acceleration of a
/// point is `a_lin + a_ang × p + ω × v_p` for the spatial acceleration `(a_ang, a_lin)`).
pub fn frame_bias_acceleration(
    model: &Model,
    data: &mut Data,
    q: &nalgebra::DVector<f64>,
    qdot: &nalgebra::DVector<f64>,
    frame: usize,
) -> Result<(Vector3<f64>, Vector3<f64>), super::InputError> {
    super::check_vector(model, "q", q)?;
    super::check_vector(model, "qdot", qdot)?;
    super::kinematics::forward_kinematics_unchecked(model, data, q);
    super::rnea::rnea_after_kinematics(model, data, qdot, None, false);
    let Some(b) = model.frames[frame].body else {
        return Ok((Vector3::zeros(), Vector3::zeros()));
    };
    let p = frame_point(model, data, frame, &Vector3::zeros());
    let (v, a) = (data.velocity[b], data.acceleration[b]);
    let vp = v.point_velocity(&p);
    Ok((a.lin + a.ang.cross(&p) + v.ang.cross(&vp), a.ang))
}
