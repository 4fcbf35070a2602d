//! Analytic sensitivities of the refined impact map, eqs (13)–(16), with respect to its parameters:
//! the diagonal motor inertia `B` in `M_θ = M(q) + B`, the friction coefficient μ and the
//! restitution `e`. For the identification of `B_θ` (or `K_T`) and μ from recorded impacts.
//!
//! ## Derivation (paper's sliding law, eq 16)
//! With `y = M_θ⁻¹ J̃ᵀ`, `δ = J_N y`, `Λ = −(1 + e) v_n / δ` (eq 15) and `q̇⁺ = q̇⁻ + y Λ` (eq 13), and
//! `x = M_θ⁻¹ J_Nᵀ`:
//! * a diagonal entry `b_j` of `B`: `∂M_θ/∂b_j = e_j e_jᵀ`, so `∂y/∂b_j = −M_θ⁻¹ e_j y_j`,
//!   `∂δ/∂b_j = −x_j y_j`, `∂Λ/∂b_j = −Λ (∂δ/∂b_j) / δ` and
//!   `∂q̇⁺/∂b_j = (∂y/∂b_j) Λ + y ∂Λ/∂b_j`;
//! * μ: `J̃ = J_N − μ w` with `w = u_Tᵀ J_T` (eq 13), so `∂y/∂μ = −M_θ⁻¹ wᵀ`, `∂δ/∂μ = −x · w`, and the
//!   same chain; `u_T` (eq 11) does not depend on μ. With no ante-impact slip (`|v_t| <` the threshold)
//!   the friction term is dropped and `∂q̇⁺/∂μ = 0`. At μ = 0 the derivative is the right-hand one
//!   (friction turning on along `−u_T`);
//! * `e`: `∂q̇⁺/∂e = y Λ / (1 + e)`.
//!
//! Without an impact (`v_n ≥ 0`) `q̇⁺ = q̇⁻` and every sensitivity is zero. The Coulomb law's sticking
//! and redirected branches are other functions of the parameters; their sensitivities are not derived
//! here ([`PredictError::Unsupported`]). Checked against central finite differences
//! (`tests/identify.rs`).

use super::{
    Contact, FrictionLaw, FrictionMode, InertiaVariant, Outcome, PredictError, PredictorData,
    PredictorSettings, predict,
};
use crate::dynamics::cholesky;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// The map's answer and its derivatives at one state.
#[derive(Clone, Debug)]
pub struct MapSensitivity {
    /// `q̇⁺` [rad/s] (eq 16).
    pub qdot_plus: DVector<f64>,
    /// `∂q̇⁺/∂b_j` [rad/s per kg·m²], column `j` for the diagonal entry `b_j` of `B` (n × n).
    pub d_motor_inertia: DMatrix<f64>,
    /// `∂q̇⁺/∂μ` [rad/s].
    pub d_mu: DVector<f64>,
    /// `∂q̇⁺/∂e` [rad/s].
    pub d_restitution: DVector<f64>,
    /// Whether the map was applied (`J_N q̇⁻ < 0`).
    pub impact: bool,
}

/// Predict `q̇⁺` with `M_θ = M(q) + diag(b)` and return it with its sensitivities (module docs).
/// `data` is overwritten (its `b_theta` becomes `b`); `settings.inertia` is ignored (the inertia is
/// `b`) and `settings.friction_law` must give the sliding answer.
pub fn predict_with_sensitivity(
    model: &Model,
    data: &mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contact: &Contact,
    settings: &PredictorSettings,
    b: &DVector<f64>,
) -> Result<MapSensitivity, PredictError> {
    let n = model.nv();
    crate::dynamics::check_vector(model, "b", b)?;
    if let Some(j) = b.iter().position(|x| *x < 0.0) {
        return Err(PredictError::NegativeMotorInertia {
            name: "b",
            joint: j,
            value: b[j],
        });
    }
    data.b_theta.copy_from(b);
    let s = PredictorSettings {
        inertia: InertiaVariant::MotorTheta,
        ..*settings
    };
    let p = predict(model, data, q, qdot_minus, contact, &s)?.clone();
    let mut out = MapSensitivity {
        qdot_plus: p.qdot_plus.clone(),
        d_motor_inertia: DMatrix::zeros(n, n),
        d_mu: DVector::zeros(n),
        d_restitution: DVector::zeros(n),
        impact: p.outcome == Outcome::Impact,
    };
    if !out.impact {
        return Ok(out);
    }
    if settings.friction_law == FrictionLaw::Coulomb
        && matches!(
            p.friction_mode,
            FrictionMode::Sticking | FrictionMode::SlidingRedirected
        )
    {
        return Err(PredictError::Unsupported(
            "sensitivities are derived for the sliding answer (eq 16); this impact sticks or slides on a redirected cone under the Coulomb law",
        ));
    }
    // M_θ⁻¹ column by column (n is small); data.chol holds the factor of M_θ after `predict`
    let mut chol = p.mass_matrix.clone();
    if !cholesky::factor_in_place(&mut chol) {
        return Err(PredictError::NotPositiveDefinite);
    }
    let solve = |rhs: &mut DVector<f64>| cholesky::solve_in_place(&chol, rhs);
    let mut m_inv = DMatrix::identity(n, n);
    for j in 0..n {
        let mut col = m_inv.column(j).into_owned();
        solve(&mut col);
        m_inv.set_column(j, &col);
    }
    let jn = p.jacobian_normal.row(0).transpose();
    let jt = p.jacobian_tilde.row(0).transpose();
    let x = &m_inv * &jn;
    let y = &m_inv * &jt;
    let delta = jn.dot(&y);
    let lambda = p.impulse_normal;
    // motor inertias
    for j in 0..n {
        let dy = m_inv.column(j) * (-y[j]);
        let d_delta = -x[j] * y[j];
        let d_lambda = -lambda * d_delta / delta;
        let col = dy * lambda + &y * d_lambda;
        out.d_motor_inertia.set_column(j, &col);
    }
    // μ: w = u_Tᵀ J_T, with u_T from the ante-impact slip (defined also at μ = 0)
    let normal = contact.normal.into_inner();
    let v = p.contact_velocity_minus;
    let v_t = v - normal * normal.dot(&v);
    if v_t.norm() >= settings.tangential_speed_threshold {
        let u = v_t / v_t.norm();
        let (t1, t2) = contact.tangent_basis();
        let (u1, u2) = (u.dot(&t1), u.dot(&t2));
        let w = (p.jacobian_tangential.row(0) * u1 + p.jacobian_tangential.row(1) * u2).transpose();
        let dy = -(&m_inv * &w);
        let d_delta = jn.dot(&dy);
        let d_lambda = -lambda * d_delta / delta;
        out.d_mu = dy * lambda + &y * d_lambda;
    }
    out.d_restitution = &y * (lambda / (1.0 + settings.restitution));
    Ok(out)
}
