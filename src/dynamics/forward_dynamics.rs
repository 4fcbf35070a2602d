//! Forward dynamics `q̈ = M(q)⁻¹ (τ − h(q, q̇))` of the rigid link side (Featherstone 2008, ch. 6:
//! CRBA + RNEA + Cholesky), allocation-free: the crate's own factorisation
//! ([`cholesky`](super::cholesky)) works in a buffer of [`Data`].

use super::{
    Data, InputError, check_vector, cholesky, crba::crba_after_kinematics,
    kinematics::forward_kinematics_unchecked, rnea::rnea_after_kinematics,
};
use crate::model::Model;
use nalgebra::DVector;

/// Joint accelerations [rad/s²] into `data.qddot`; `data.mass_matrix` holds `M(q)` and `data.tau` the
/// bias `h(q, q̇)` afterwards.
pub fn forward_dynamics<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qdot: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<&'a DVector<f64>, InputError> {
    check_vector(model, "q", q)?;
    check_vector(model, "qdot", qdot)?;
    check_vector(model, "tau", tau)?;
    forward_kinematics_unchecked(model, data, q);
    crba_after_kinematics(model, data);
    rnea_after_kinematics(model, data, qdot, None, true);
    data.qddot.copy_from(tau);
    data.qddot -= &data.tau;
    data.chol.copy_from(&data.mass_matrix);
    // M is symmetric positive definite for a valid model (positive masses, PD inertias); extreme values
    // (1e308 kg) can still break it numerically: an error, not a panic.
    if !cholesky::factor_in_place(&mut data.chol) {
        return Err(InputError::MassMatrixNotPositiveDefinite);
    }
    cholesky::solve_in_place(&data.chol, &mut data.qddot);
    if !data.qddot.iter().all(|x| x.is_finite()) {
        return Err(InputError::NonFiniteResult { what: "qddot" });
    }
    Ok(&data.qddot)
}
