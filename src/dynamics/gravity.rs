//! Gravity torques `g(q)` from the bodies' weights at their centres of mass: RNEA with `q̇ = q̈ = 0`
//! (Featherstone 2008, ch. 5) without the velocity terms and the inertia tensors.
//!
//! RNEA's gravity is the fictitious base acceleration `a_0 = (0, −g)`. With no joint velocity or
//! acceleration every body has acceleration `a_0`, and the force that body `j` needs, about the world
//! origin, is `I_j a_0 = (h_j × a_0, m_j a_0)` with `h_j = m_j c_j` (`m_j` its mass, `c_j` its centre of mass in
//! world coordinates): the rotational part of `I_j` does not enter. The backward pass is RNEA's,
//! `τ_i = S_iᵀ f_i`, `f_λ(i) += f_i`, so `τ = g(q)`, the `g` of eq (2). Cross-checked against
//! [`rnea`](super::rnea()) with `q̇ = q̈ = 0` in `tests/dynamics.rs` (the same operations as RNEA's
//! on these terms, so the same values).

use super::{Data, InputError, check_vector, kinematics::poses_and_subspaces_unchecked};
use crate::model::Model;
use crate::spatial::Force;
use multiversion::multiversion;
use nalgebra::DVector;

/// Gravity torques `g(q)` [N·m] into `data.tau`. Leaves the body poses and the joints' world motion
/// subspaces of `q` in `data` (enough for [`frame_jacobian`](super::frame_jacobian) and
/// [`frame_pose`](super::frame_pose)), but not the world inertias: run
/// [`forward_kinematics`](super::forward_kinematics) before CRBA-, RNEA- or ABA-based code that reads
/// them.
pub fn gravity_torques<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
) -> Result<&'a DVector<f64>, InputError> {
    check_vector(model, "q", q)?;
    poses_and_subspaces_unchecked(model, data, q);
    gravity_after_kinematics(model, data);
    Ok(&data.tau)
}

/// The two passes on the poses and motion subspaces already in `data`.
#[multiversion(targets("x86_64+avx+avx2"))]
fn gravity_after_kinematics(model: &Model, data: &mut Data) {
    let a0 = -model.gravity;
    for (i, b) in model.bodies.iter().enumerate() {
        let pose = &data.body_pose[i];
        // the terms of RNEA's `I_i a_0` with the world inertia's `h = m c` (spatial.rs), in its order
        let h = (pose.rotation * b.com + pose.translation.vector) * b.mass;
        data.force[i] = Force {
            ang: h.cross(&a0),
            lin: a0 * b.mass,
        };
    }
    for i in (0..model.nv()).rev() {
        let f = data.force[i];
        data.tau[i] = data.motion_subspace[i].dot(&f);
        if let Some(p) = model.joints[i].parent {
            data.force[p] += f;
        }
    }
}
