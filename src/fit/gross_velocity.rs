//! The gross post-impact velocity (Sec. IV): per joint, the 3rd-order least-squares polynomial on the
//! positions sampled in `[t_impact, t_impact + window]`, differentiated at `t_impact`.

use super::{FitError, fit_polynomial};
use nalgebra::DVector;

/// The paper's fit window after the impact \[s\].
pub const DEFAULT_FIT_WINDOW: f64 = 0.1;
/// The paper's polynomial degree.
pub const DEFAULT_FIT_DEGREE: usize = 3;

/// Fit each joint's positions `q[j][i]` (times `t[i]`) over `[t_impact, t_impact + window]` with a
/// polynomial of `degree`; return the derivatives at `t_impact` [rad/s]. The recording must cover the
/// window (to within 2 % of it, one sample at 1 kHz over 100 ms): a window cut short is an error, not a
/// fit over what is left (regression: a run ending 3 ms after the contact reported a 3 ms "100 ms" fit).
pub fn gross_velocity(
    t: &[f64],
    q: &[Vec<f64>],
    t_impact: f64,
    window: f64,
    degree: usize,
) -> Result<DVector<f64>, FitError> {
    let last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    if last < t_impact + window * 0.98 {
        return Err(FitError::WindowCutShort {
            have_ms: ((last - t_impact) * 1e3).max(0.0),
            need_ms: window * 1e3,
        });
    }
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
