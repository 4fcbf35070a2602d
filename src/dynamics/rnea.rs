//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, ch. 5, Table 5.1), world-frame form.
//!
//! Gravity enters as a fictitious base acceleration `a_0 = (0, −g)`. Forward pass over bodies
//! (parents first): `v_i = v_λ + S_i q̇_i`, `a_i = a_λ + S_i q̈_i + v_i ×ₘ S_i q̇_i` (in world
//! coordinates `Ṡ_i = v_i ×ₘ S_i`), `f_i = I_i a_i + v_i ×* I_i v_i`. Backward pass (children first):
//! `τ_i = S_iᵀ f_i`, `f_λ += f_i`. The result is `τ = M(q) q̈ + h(q, q̇)` of eq (2) (link side, no
//! spring or motor terms).

use super::{
    Data, InputError, check_vector, kinematics::forward_kinematics_unchecked, spatial::Motion,
};
use crate::model::Model;
use multiversion::multiversion;
use nalgebra::{DVector, Vector3};

/// Inverse dynamics `τ = M(q) q̈ + h(q, q̇)` [N·m] into `data.tau` (runs forward kinematics first).
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qdot: &DVector<f64>,
    qddot: &DVector<f64>,
) -> Result<&'a DVector<f64>, InputError> {
    check_vector(model, "q", q)?;
    check_vector(model, "qdot", qdot)?;
    check_vector(model, "qddot", qddot)?;
    forward_kinematics_unchecked(model, data, q);
    rnea_after_kinematics(model, data, qdot, Some(qddot), true);
    Ok(&data.tau)
}

/// Bias forces `h(q, q̇)` = Coriolis, centrifugal and gravity torques [N·m] (RNEA with `q̈ = 0`).
pub fn bias_forces<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qdot: &DVector<f64>,
) -> Result<&'a DVector<f64>, InputError> {
    check_vector(model, "q", q)?;
    check_vector(model, "qdot", qdot)?;
    forward_kinematics_unchecked(model, data, q);
    rnea_after_kinematics(model, data, qdot, None, true);
    Ok(&data.tau)
}

/// RNEA on the kinematics already in `data`. `qddot = None` means zero; `with_gravity = false` drops
/// the gravity term (gives the velocity-product terms alone).
#[multiversion(targets("x86_64+avx+avx2"))]
pub(crate) fn rnea_after_kinematics(
    model: &Model,
    data: &mut Data,
    qdot: &DVector<f64>,
    qddot: Option<&DVector<f64>>,
    with_gravity: bool,
) {
    let n = model.nv();
    let a0 = Motion {
        ang: Vector3::zeros(),
        lin: if with_gravity {
            -model.gravity
        } else {
            Vector3::zeros()
        },
    };
    for i in 0..n {
        let s = data.motion_subspace[i];
        let (vp, ap) = match model.joints[i].parent {
            Some(p) => (data.velocity[p], data.acceleration[p]),
            None => (Motion::zero(), a0),
        };
        let sqd = Motion {
            ang: s.ang * qdot[i],
            lin: s.lin * qdot[i],
        };
        let v = Motion {
            ang: vp.ang + sqd.ang,
            lin: vp.lin + sqd.lin,
        };
        let mut a = ap.add_scaled(&v.cross_motion(&sqd), 1.0);
        if let Some(qdd) = qddot {
            a = a.add_scaled(&s, qdd[i]);
        }
        let inertia = &data.inertia_world[i];
        let mut f = inertia.mul_motion(&a);
        f += v.cross_force(&inertia.mul_motion(&v));
        data.velocity[i] = v;
        data.acceleration[i] = a;
        data.force[i] = f;
    }
    for i in (0..n).rev() {
        let f = data.force[i];
        data.tau[i] = data.motion_subspace[i].dot(&f);
        if let Some(p) = model.joints[i].parent {
            data.force[p] += f;
        }
    }
}
