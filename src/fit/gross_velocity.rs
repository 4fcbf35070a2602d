//! The gross post-impact velocity (Sec. IV): per joint, the 3rd-order least-squares polynomial on the
//! positions sampled in `[t_impact, t_impact + window]`, differentiated at `t_impact`.

use super::{FitError, fit_polynomial};
use nalgebra::DVector;

/// The paper's fit window after the impact \[s\].
pub const DEFAULT_FIT_WINDOW: f64 = 0.1;
/// The paper's polynomial degree.
pub const DEFAULT_FIT_DEGREE: usize = 3;

/// Fit each joint's positions `q[j][i]` (times `t[i]`) over `[t_impact, t_impact + window]` with a
/// polynomial of `degree`; return the derivatives at `t_impact` [rad/s].
pub fn gross_velocity(
    t: &[f64],
    q: &[Vec<f64>],
    t_impact: f64,
    window: f64,
    degree: usize,
) -> Result<DVector<f64>, FitError> {
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= t_impact - 1e-12 && t[i] <= t_impact + window + 1e-12)
        .collect();
    let ts: Vec<f64> = idx.iter().map(|&i| t[i]).collect();
    let mut out = DVector::zeros(q.len());
    for (j, qj) in q.iter().enumerate() {
        let ys: Vec<f64> = idx.iter().map(|&i| qj[i]).collect();
        out[j] = fit_polynomial(&ts, &ys, degree)?.derivative(t_impact);
    }
    Ok(out)
}
