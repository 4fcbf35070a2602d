//! Least-squares polynomial fit of a sampled signal, the paper's ground-truth procedure (Sec. IV): a
//! 3rd-order polynomial fitted to a joint position over the 100 ms after the impact; its derivative at
//! the impact time is the "virtual rigid-body post-impact velocity" that the predictions are compared
//! with (eq 17).
//!
//! Well conditioned: time is centred and scaled to `s = (t − t_c) / h ∈ [−1, 1]` before the Vandermonde
//! matrix is built, and the least-squares problem is solved by Householder QR (nalgebra), not by the
//! normal equations.

use nalgebra::{DMatrix, DVector};

/// A fitted polynomial `p(t) = Σ_k c_k s^k` in the scaled time `s = (t − centre) / half_width`.
#[derive(Clone, Debug, PartialEq)]
pub struct PolynomialFit {
    /// Coefficients `c_0 … c_d` in the scaled time.
    pub coefficients: Vec<f64>,
    /// Centre of the fitted window `t_c` \[s\].
    pub centre: f64,
    /// Half width of the window `h` \[s\] (> 0).
    pub half_width: f64,
    /// Root-mean-square residual of the fit [signal units].
    pub rms_residual: f64,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// Fewer samples than coefficients (or mismatched lengths).
    #[error("{got} samples cannot determine a degree-{degree} polynomial (need at least {need})")]
    TooFewSamples {
        /// Samples given.
        got: usize,
        /// Samples needed.
        need: usize,
        /// Degree.
        degree: usize,
    },
    /// NaN/inf samples or a window of zero length.
    #[error("samples are not finite or the time window has zero length")]
    BadSamples,
    /// The QR factor is rank-deficient (repeated time stamps).
    #[error("the fit is rank deficient (repeated time stamps?)")]
    RankDeficient,
    /// The recording ends before the fit window does.
    #[error(
        "the recording ends {have_ms:.1} ms after the impact, before the {need_ms:.0} ms fit window ends (simulate or record longer)"
    )]
    WindowCutShort {
        /// Recorded time after the impact \[ms\].
        have_ms: f64,
        /// The fit window \[ms\].
        need_ms: f64,
    },
}

impl PolynomialFit {
    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        let s = (t - self.centre) / self.half_width;
        self.coefficients
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * s + c)
    }

    /// First time derivative at time `t` [signal units / s].
    pub fn derivative(&self, t: f64) -> f64 {
        let s = (t - self.centre) / self.half_width;
        let d = self.coefficients.len();
        let mut acc = 0.0;
        for k in (1..d).rev() {
            acc = acc * s + k as f64 * self.coefficients[k];
        }
        acc / self.half_width
    }
}

/// Fit a polynomial of `degree` to samples `(t[i], y[i])` by least squares.
pub fn fit_polynomial(t: &[f64], y: &[f64], degree: usize) -> Result<PolynomialFit, FitError> {
    let need = degree + 1;
    if t.len() != y.len() || t.len() < need {
        return Err(FitError::TooFewSamples {
            got: t.len().min(y.len()),
            need,
            degree,
        });
    }
    if !t.iter().chain(y).all(|v| v.is_finite()) {
        return Err(FitError::BadSamples);
    }
    let (lo, hi) = t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let half_width = 0.5 * (hi - lo);
    if half_width <= 0.0 {
        return Err(FitError::BadSamples);
    }
    let centre = 0.5 * (hi + lo);
    let a = DMatrix::from_fn(t.len(), need, |i, k| {
        ((t[i] - centre) / half_width).powi(k as i32)
    });
    let b = DVector::from_column_slice(y);
    let qr = a.clone().qr();
    let r = qr.r();
    if (0..need).any(|k| r[(k, k)].abs() < 1e-12 * r[(0, 0)].abs().max(1.0)) {
        return Err(FitError::RankDeficient);
    }
    let qtb = qr.q().transpose() * &b;
    let c = r
        .solve_upper_triangular(&qtb)
        .ok_or(FitError::RankDeficient)?;
    let res = &a * &c - &b;
    Ok(PolynomialFit {
        coefficients: c.iter().copied().collect(),
        centre,
        half_width,
        rms_residual: (res.norm_squared() / t.len() as f64).sqrt(),
    })
}
