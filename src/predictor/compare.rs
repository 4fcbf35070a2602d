//! The three predictions at one impact state, and their comparison with an observed jump: the one
//! comparison used by the simulator's impact summary, the Rapier monitor, the analysis of recorded
//! logs and the plugin's HUD.
//!
//! * [`predict_variants`]: eq (16) with `M`, `M + B_ρ` and `M + B_θ` (same μ, restitution and law).
//! * [`compare_jump`]: per joint and variant the absolute error of eq (17),
//!   `e_j = |q̇⁺_obs,j − q̇⁺_pred,j|` [°/s], and the relative error of the whole jump,
//!   `|q̇⁺_pred − q̇⁺_obs| / |q̇⁺_obs − q̇⁻|` [-].

use super::{
    Contact, ContactObject, ObjectImpact, PerVariant, PredictError, PredictorData,
    PredictorSettings, predict, predict_two_body,
};
use crate::model::Model;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// What eq (16) gives with each inertia variant.
#[derive(Clone, Debug, PartialEq)]
pub struct VariantPredictions {
    /// Post-impact velocity `q̇⁺` per variant [rad/s].
    pub qdot_plus: PerVariant<DVector<f64>>,
    /// Normal impulse `Λ_N` (eq 15) per variant [N·s].
    pub impulse_normal: PerVariant<f64>,
    /// The struck object's twist after, per variant ([`predict_variants_against`] with an object);
    /// `None` against a fixed surface.
    pub object: Option<PerVariant<ObjectImpact>>,
}

/// The comparison of the predictions with an observed post-impact velocity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JumpComparison {
    /// Per-joint absolute error of each prediction, eq (17) [°/s].
    pub abs_error_deg_s: PerVariant<Vec<f64>>,
    /// `|q̇⁺_pred − q̇⁺_obs| / |q̇⁺_obs − q̇⁻|` per variant [-] (with no jump: infinite, or NaN where the
    /// prediction is exact too).
    pub relative_error: PerVariant<f64>,
}

/// Predict `q̇⁺` at `(q, q̇⁻)` with every inertia variant; `settings.inertia` is ignored, the other
/// settings (μ, restitution, friction law) apply to all three.
pub fn predict_variants(
    model: &Model,
    data: &mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contact: &Contact,
    settings: &PredictorSettings,
) -> Result<VariantPredictions, PredictError> {
    predict_variants_against(model, data, q, qdot_minus, contact, None, settings)
}

/// [`predict_variants`] against a fixed surface (`object = None`) or a free or kinematic object
/// ([`predict_two_body`]): each variant's `M_θ` with the object's inertia.
pub fn predict_variants_against(
    model: &Model,
    data: &mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contact: &Contact,
    object: Option<&ContactObject>,
    settings: &PredictorSettings,
) -> Result<VariantPredictions, PredictError> {
    let mut impulse = PerVariant::default();
    let mut twist: PerVariant<Option<ObjectImpact>> = PerVariant::default();
    let qdot_plus = PerVariant::try_from_fn(|inertia| {
        let s = PredictorSettings {
            inertia,
            ..*settings
        };
        let p = match object {
            None => predict(model, data, q, qdot_minus, contact, &s)?,
            Some(o) => predict_two_body(model, data, q, qdot_minus, contact, o, &s)?,
        };
        impulse[inertia] = p.impulse_normal;
        twist[inertia] = p.object;
        Ok::<_, PredictError>(p.qdot_plus.clone())
    })?;
    let object = match (twist.link, twist.rho, twist.theta) {
        (Some(link), Some(rho), Some(theta)) => Some(PerVariant { link, rho, theta }),
        _ => None,
    };
    Ok(VariantPredictions {
        qdot_plus,
        impulse_normal: impulse,
        object,
    })
}

/// Per-joint `|a − b|` in °/s (eq 17 when `a` is the observed and `b` the predicted `q̇⁺`).
pub fn abs_error_deg_s(a: &DVector<f64>, b: &DVector<f64>) -> Vec<f64> {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs().to_degrees())
        .collect()
}

/// Compare the predictions with the observed post-impact velocity `observed` (a fitted gross
/// velocity) for the jump from `qdot_minus`.
pub fn compare_jump(
    qdot_minus: &DVector<f64>,
    predicted: &PerVariant<DVector<f64>>,
    observed: &DVector<f64>,
) -> JumpComparison {
    let jump = (observed - qdot_minus).norm();
    JumpComparison {
        abs_error_deg_s: predicted.map(|_, p| abs_error_deg_s(observed, p)),
        relative_error: predicted.map(|_, p| (p - observed).norm() / jump),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_jump_errors_in_degrees_and_relative_to_the_jump() {
        let qm = DVector::from_vec(vec![1.0, 0.0]);
        let obs = DVector::from_vec(vec![0.0, 0.0]);
        let pred = PerVariant {
            link: DVector::from_vec(vec![0.5, 0.0]),
            rho: DVector::from_vec(vec![0.0, 0.1]),
            theta: obs.clone(),
        };
        let c = compare_jump(&qm, &pred, &obs);
        assert!((c.abs_error_deg_s.link[0] - 0.5f64.to_degrees()).abs() < 1e-12);
        assert!((c.abs_error_deg_s.rho[1] - 0.1f64.to_degrees()).abs() < 1e-12);
        assert_eq!(c.abs_error_deg_s.theta, vec![0.0, 0.0]);
        assert!((c.relative_error.link - 0.5).abs() < 1e-15);
        assert!((c.relative_error.rho - 0.1).abs() < 1e-15);
        assert_eq!(c.relative_error.theta, 0.0);
    }
}
