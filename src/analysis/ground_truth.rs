//! The ground truth of a recorded impact (Sec. IV): the ante-impact velocity at the impact sample and the
//! virtual rigid-body post-impact velocity from the polynomial fit.
//!
//! The ante-impact velocity is the measured joint velocity at the last sample before the impact sample
//! when the recording has `dq` columns; otherwise the derivative at the impact time of a quadratic
//! least-squares fit to the `ante_fit_samples` positions before the impact sample.

use super::{
    DEFAULT_FIT_DEGREE, DEFAULT_FIT_WINDOW, DetectedImpact, FitError, JointRecording,
    fit_polynomial, gross_velocity,
};
use nalgebra::DVector;

/// How the ante-impact velocity was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnteMethod {
    /// Measured joint velocity (`dq` columns) at the sample before the impact.
    Measured,
    /// Quadratic fit to the positions before the impact.
    PositionFit,
}

/// Ground-truth settings; `Default`: 100 ms cubic fit (the paper), 20-sample quadratic ante fit.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GroundTruthSettings {
    /// Post-impact fit window \[s\]; default 0.1.
    pub window: f64,
    /// Post-impact polynomial degree; default 3.
    pub degree: usize,
    /// Samples of the ante-impact quadratic fit (when no velocities are recorded); default 20.
    pub ante_fit_samples: usize,
}

impl Default for GroundTruthSettings {
    fn default() -> Self {
        Self {
            window: DEFAULT_FIT_WINDOW,
            degree: DEFAULT_FIT_DEGREE,
            ante_fit_samples: 20,
        }
    }
}

/// The ground truth at a detected impact.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundTruth {
    /// Joint positions at the impact sample \[rad\].
    pub q: DVector<f64>,
    /// Ante-impact joint velocity [rad/s].
    pub qdot_minus: DVector<f64>,
    /// How it was obtained.
    pub ante_method: AnteMethod,
    /// Virtual rigid-body post-impact velocity [rad/s].
    pub qdot_plus: DVector<f64>,
}

/// Errors of the ground truth.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GroundTruthError {
    /// The recording ends less than a fit window after the impact.
    #[error("the recording ends {available:.4} s after the impact; the fit needs {window} s")]
    TooShortAfterImpact {
        /// Recorded time after the impact \[s\].
        available: f64,
        /// Fit window \[s\].
        window: f64,
    },
    /// Too few samples before the impact for the ante-impact fit.
    #[error("only {got} samples before the impact; the ante-impact fit needs {need}")]
    TooShortBeforeImpact {
        /// Samples available.
        got: usize,
        /// Needed.
        need: usize,
    },
    /// A fit failed.
    #[error(transparent)]
    Fit(#[from] FitError),
}

/// Compute the ground truth at `impact`.
pub fn ground_truth(
    rec: &JointRecording,
    impact: &DetectedImpact,
    s: &GroundTruthSettings,
) -> Result<GroundTruth, GroundTruthError> {
    let (i, t0) = (impact.index, impact.time);
    let available = rec.t.last().copied().unwrap_or(t0) - t0;
    if available < s.window * (1.0 - 1e-9) {
        return Err(GroundTruthError::TooShortAfterImpact {
            available,
            window: s.window,
        });
    }
    let n = rec.joints();
    let (qdot_minus, ante_method) = match &rec.qdot {
        Some(v) if i >= 1 => (
            DVector::from_iterator(n, v.iter().map(|c| c[i - 1])),
            AnteMethod::Measured,
        ),
        _ => {
            let m = s.ante_fit_samples;
            if i < m {
                return Err(GroundTruthError::TooShortBeforeImpact { got: i, need: m });
            }
            let ts = &rec.t[i - m..i];
            let mut v = DVector::zeros(n);
            for j in 0..n {
                v[j] = fit_polynomial(ts, &rec.q[j][i - m..i], 2)?.derivative(t0);
            }
            (v, AnteMethod::PositionFit)
        }
    };
    Ok(GroundTruth {
        q: DVector::from_vec(rec.q_at(i)),
        qdot_minus,
        ante_method,
        qdot_plus: gross_velocity(&rec.t, &rec.q, t0, s.window, s.degree)?,
    })
}
