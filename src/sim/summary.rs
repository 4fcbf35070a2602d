//! What a simulated impact shows: the ante-impact state, the three predictions (eq 16 with `M`,
//! `M + B_ρ`, `M + B_θ`) and the gross post-impact velocity fitted as in Sec. IV, compared by
//! [`compare_jump`](crate::predictor::compare_jump) (eq 17).

use super::Simulator;
use crate::fit::{DEFAULT_FIT_DEGREE, DEFAULT_FIT_WINDOW, FitError, gross_velocity};
use crate::predictor::{
    Contact, PerVariant, PredictError, PredictorData, PredictorSettings, compare_jump,
    predict_variants,
};
use nalgebra::{DVector, Unit};
use serde::Serialize;

/// Summary of the first impact of a simulation (all velocities in rad/s).
#[derive(Clone, Debug, Serialize)]
pub struct ImpactSummary {
    /// Simulated duration \[s\].
    pub duration: f64,
    /// First contact time \[s\].
    pub contact_time: f64,
    /// Joint positions at the impact \[rad\].
    pub q: Vec<f64>,
    /// Ante-impact joint velocity [rad/s].
    pub qdot_minus: Vec<f64>,
    /// Predicted post-impact velocities [rad/s] per variant: `link` (M), `rho` (M + B_ρ), `theta` (M + B_θ).
    pub predicted_qdot_plus: PerVariant<Vec<f64>>,
    /// Gross post-impact velocity of the simulated response (3rd-order fit over 100 ms) [rad/s].
    pub gross_qdot_plus: Vec<f64>,
    /// Per-joint absolute error of each prediction, eq (17) [°/s].
    pub abs_error_deg_s: PerVariant<Vec<f64>>,
    /// `|q̇⁺_pred − q̇⁺_gross| / |q̇⁺_gross − q̇⁻|` per variant [-].
    pub relative_error: PerVariant<f64>,
    /// Friction coefficient used in the predictions.
    pub mu: f64,
    /// Peak penetration over the base steps \[m\].
    pub peak_penetration: f64,
    /// Peak normal force over the base steps \[N\].
    pub peak_normal_force: f64,
}

/// Why no summary could be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SummaryError {
    /// The sphere never touched the plate.
    #[error("no contact happened in {0} s")]
    NoContact(f64),
    /// Too little recording after the impact for the 100 ms fit.
    #[error("the fit of the gross post-impact velocity failed: {0}")]
    Fit(#[from] FitError),
    /// A prediction failed.
    #[error(transparent)]
    Predict(#[from] PredictError),
}

/// Summarise the first impact of a finished simulation; `mu` is used in the predictions (paper law).
pub fn summarize(sim: &Simulator, mu: f64) -> Result<ImpactSummary, SummaryError> {
    let robot = sim.robot();
    let rec = sim.recording();
    let (Some(t_imp), Some((q, qd))) = (sim.impact_time(), sim.pre_impact_state()) else {
        return Err(SummaryError::NoContact(sim.time()));
    };
    let columns: Vec<Vec<f64>> = (0..rec.n).map(|j| rec.column(&rec.q, j)).collect();
    let gross = gross_velocity(
        &rec.t,
        &columns,
        t_imp,
        DEFAULT_FIT_WINDOW,
        DEFAULT_FIT_DEGREE,
    )?;
    let plate_normal = sim.environment().plate.pose.rotation * nalgebra::Vector3::z();
    let contact = Contact::end_effector(robot, Unit::new_normalize(plate_normal));
    let mut data = PredictorData::new(robot)?;
    let settings = PredictorSettings {
        mu,
        ..Default::default()
    };
    let preds = predict_variants(&robot.model, &mut data, q, qd, &contact, &settings)?;
    let cmp = compare_jump(qd, &preds.qdot_plus, &gross);
    let v = |p: &DVector<f64>| -> Vec<f64> { p.iter().copied().collect() };
    Ok(ImpactSummary {
        duration: sim.time(),
        contact_time: t_imp,
        q: v(q),
        qdot_minus: v(qd),
        predicted_qdot_plus: preds.qdot_plus.map(|_, p| v(p)),
        gross_qdot_plus: v(&gross),
        abs_error_deg_s: cmp.abs_error_deg_s,
        relative_error: cmp.relative_error,
        mu,
        peak_penetration: sim.peak_penetration(),
        peak_normal_force: sim.peak_normal_force(),
    })
}
