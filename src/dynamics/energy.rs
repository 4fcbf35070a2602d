//! Kinetic and potential energy of the rigid link side.
//!
//! `T = ½ Σ_i v_iᵀ I_i v_i = ½ q̇ᵀ M(q) q̇` with world-frame body velocities `v_i` and inertias `I_i`;
//! `V = −Σ_i m_i gᵀ c_i` (zero at the world origin's height; links fixed to the base are constant and
//! left out).

use super::{
    Data, InputError, check_vector, kinematics::forward_kinematics_unchecked, spatial::Motion,
};
use crate::model::Model;
use nalgebra::DVector;

/// Kinetic energy \[J\] of the link side at `(q, q̇)`.
pub fn kinetic_energy(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    qdot: &DVector<f64>,
) -> Result<f64, InputError> {
    check_vector(model, "q", q)?;
    check_vector(model, "qdot", qdot)?;
    forward_kinematics_unchecked(model, data, q);
    let mut t = 0.0;
    for i in 0..model.nv() {
        let vp = match model.joints[i].parent {
            Some(p) => data.velocity[p],
            None => Motion::zero(),
        };
        let v = vp.add_scaled(&data.motion_subspace[i], qdot[i]);
        data.velocity[i] = v;
        t += 0.5 * v.dot(&data.inertia_world[i].mul_motion(&v));
    }
    Ok(t)
}

/// Gravitational potential energy \[J\] at `q`.
pub fn potential_energy(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<f64, InputError> {
    check_vector(model, "q", q)?;
    forward_kinematics_unchecked(model, data, q);
    Ok(-data
        .inertia_world
        .iter()
        .map(|b| model.gravity.dot(&b.h))
        .sum::<f64>())
}
