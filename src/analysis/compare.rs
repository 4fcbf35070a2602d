//! The quantitative comparison procedure (Sec. IV-A, after ref. \[1\]): detect the impact, compute the
//! ground truth, predict with every variant (inertia `link | rho | theta` × friction μ) at the detected
//! impact state, and take the per-joint absolute error of eq (17), `e = |q̇⁺_fit − q̇⁺_pred|`, in °/s.

use super::{
    AnteMethod, DetectError, DetectedImpact, DetectorSettings, GroundTruthError,
    GroundTruthSettings, JointRecording, detect_impact, ground_truth, nonlinear_velocity_fit,
};
use crate::predictor::{
    self, Contact, InertiaVariant, PredictError, PredictorData, PredictorSettings, compare_jump,
    predict_variants,
};
use crate::robot::Robot;
use nalgebra::{DVector, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// Settings of the analysis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisSettings {
    /// Impact detector (paper defaults).
    pub detector: DetectorSettings,
    /// Ground truth (paper defaults).
    pub ground_truth: GroundTruthSettings,
}

/// One prediction and its error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantResult {
    /// Inertia variant.
    pub inertia: InertiaVariant,
    /// Friction coefficient.
    pub mu: f64,
    /// Predicted post-impact velocity [rad/s].
    pub qdot_plus: Vec<f64>,
    /// Per-joint absolute error, eq (17) [°/s].
    pub abs_error_deg_s: Vec<f64>,
}

/// The analysis of one recorded impact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactAnalysis {
    /// Impact sample.
    pub impact_index: usize,
    /// Impact time \[s\].
    pub impact_time: f64,
    /// Joint positions at the impact \[rad\].
    pub q: Vec<f64>,
    /// Ante-impact velocity [rad/s].
    pub qdot_minus: Vec<f64>,
    /// How `qdot_minus` was obtained.
    pub ante_method: AnteMethod,
    /// Virtual rigid-body post-impact velocity, polynomial fit [rad/s].
    pub fitted_qdot_plus: Vec<f64>,
    /// Gross post-impact velocity by the nonlinear fit of ref. \[1\] [rad/s], when it converged.
    pub nls_qdot_plus: Option<Vec<f64>>,
    /// Why the nonlinear fit gave no answer, if it did not.
    pub nls_note: Option<String>,
    /// Predictions of every variant.
    pub predictions: Vec<VariantResult>,
}

/// Errors of the analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// The recording has another number of joints than the robot.
    #[error("the recording has {got} joints, robot '{robot}' has {expected}")]
    Joints {
        /// Robot name.
        robot: String,
        /// Robot joints.
        expected: usize,
        /// Recording joints.
        got: usize,
    },
    /// No impact detected.
    #[error(transparent)]
    Detect(#[from] DetectError),
    /// Ground truth failed.
    #[error(transparent)]
    GroundTruth(#[from] GroundTruthError),
    /// A prediction failed.
    #[error(transparent)]
    Predict(#[from] PredictError),
    /// A result that is not finite (an overflow of extreme input).
    #[error("{what} of joint {joint} is not finite (the recording's values overflow the analysis)")]
    NonFinite {
        /// The quantity.
        what: &'static str,
        /// 1-based joint.
        joint: usize,
    },
}

impl ImpactAnalysis {
    /// The result of a variant, if it was computed.
    pub fn variant(&self, inertia: InertiaVariant, mu: f64) -> Option<&VariantResult> {
        self.predictions
            .iter()
            .find(|p| p.inertia == inertia && (p.mu - mu).abs() < 1e-12)
    }
}

/// Predict `q̇⁺` at the ground-truth state for one variant (paper sliding law).
pub fn predict_variant(
    robot: &Robot,
    data: &mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    normal: &Unit<Vector3<f64>>,
    inertia: InertiaVariant,
    mu: f64,
) -> Result<DVector<f64>, PredictError> {
    let contact = Contact::end_effector(robot, *normal);
    let s = PredictorSettings {
        inertia,
        mu,
        ..Default::default()
    };
    Ok(
        predictor::predict(&robot.model, data, q, qdot_minus, &contact, &s)?
            .qdot_plus
            .clone(),
    )
}

/// Analyse one recording against `robot` for a surface with unit normal `normal`, with every inertia
/// variant for each friction coefficient in `mus`.
pub fn analyze(
    rec: &JointRecording,
    robot: &Robot,
    normal: &Unit<Vector3<f64>>,
    mus: &[f64],
    s: &AnalysisSettings,
) -> Result<ImpactAnalysis, AnalysisError> {
    if rec.joints() != robot.model.nv() {
        return Err(AnalysisError::Joints {
            robot: robot.name.clone(),
            expected: robot.model.nv(),
            got: rec.joints(),
        });
    }
    let impact: DetectedImpact = detect_impact(rec, &s.detector)?;
    let gt = ground_truth(rec, &impact, &s.ground_truth)?;
    let (nls_qdot_plus, nls_note) =
        match nonlinear_velocity_fit(rec, impact.index, s.ground_truth.window) {
            Ok(v) => (Some(v.iter().copied().collect()), None),
            Err(e) => (None, Some(e.to_string())),
        };
    let mut data = PredictorData::new(robot)?;
    let contact = Contact::end_effector(robot, *normal);
    let mut predictions = Vec::new();
    for &mu in mus {
        let settings = PredictorSettings {
            mu,
            ..Default::default()
        };
        let p = predict_variants(
            &robot.model,
            &mut data,
            &gt.q,
            &gt.qdot_minus,
            &contact,
            &settings,
        )?;
        let cmp = compare_jump(&gt.qdot_minus, &p.qdot_plus, &gt.qdot_plus);
        for inertia in InertiaVariant::ALL {
            predictions.push(VariantResult {
                inertia,
                mu,
                qdot_plus: p.qdot_plus[inertia].iter().copied().collect(),
                abs_error_deg_s: cmp.abs_error_deg_s[inertia].clone(),
            });
        }
    }
    let v = |x: &DVector<f64>| x.iter().copied().collect::<Vec<f64>>();
    // non-finite results are errors naming the quantity, never printed (issue 14, class 6)
    for (what, x) in [
        ("qdot_minus", &gt.qdot_minus),
        ("fitted_qdot_plus", &gt.qdot_plus),
        ("q", &gt.q),
    ] {
        if let Some(j) = x.iter().position(|e| !e.is_finite()) {
            return Err(AnalysisError::NonFinite { what, joint: j + 1 });
        }
    }
    for p in &predictions {
        if let Some(j) = p.abs_error_deg_s.iter().position(|e| !e.is_finite()) {
            return Err(AnalysisError::NonFinite {
                what: "abs_error_deg_s",
                joint: j + 1,
            });
        }
    }
    Ok(ImpactAnalysis {
        impact_index: impact.index,
        impact_time: impact.time,
        q: v(&gt.q),
        qdot_minus: v(&gt.qdot_minus),
        ante_method: gt.ante_method,
        fitted_qdot_plus: v(&gt.qdot_plus),
        nls_qdot_plus,
        nls_note,
        predictions,
    })
}
