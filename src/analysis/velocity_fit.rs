//! The nonlinear least-squares velocity fit of ref. \[1\] (Aouaj et al., ICRA 2021), kept as the comparison
//! method for the polynomial fit of Sec. IV.
//!
//! Per joint, the post-impact velocity over the fit window is modelled as a gross motion plus one damped
//! oscillation, `v(τ) = c + b τ + A e^{−σ τ} sin(ω τ + φ)`, `τ = t − t_impact`, and fitted by
//! Levenberg–Marquardt on the velocity samples (measured `dq`, else central differences of `q`). The gross
//! post-impact velocity is `c`. The fit can stop in a local minimum — the reason the paper prefers the
//! polynomial — so a fit that does not converge, or converges to `σ ≤ 0` or `ω ≤ 0`, is reported as such
//! instead of returning a number.

use super::JointRecording;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// Why the velocity fit gave no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VelocityFitError {
    /// Too few samples in the window.
    #[error("{0} velocity samples in the window; the fit needs at least 12")]
    TooFewSamples(usize),
    /// Levenberg–Marquardt did not converge for a joint.
    #[error(
        "joint {joint}: the nonlinear velocity fit did not converge in {iterations} iterations"
    )]
    NotConverged {
        /// 1-based joint.
        joint: usize,
        /// Iterations run.
        iterations: usize,
    },
    /// The fit converged to a non-physical oscillation.
    #[error(
        "joint {joint}: the nonlinear velocity fit converged to a non-physical oscillation (sigma = {sigma:.3}, omega = {omega:.3})"
    )]
    NonPhysical {
        /// 1-based joint.
        joint: usize,
        /// Decay rate [1/s].
        sigma: f64,
        /// Angular frequency [rad/s].
        omega: f64,
    },
}

const MAX_ITERATIONS: usize = 400;

/// Fit the model of ref. \[1\] to every joint; returns the gross post-impact velocities `c` [rad/s].
pub fn nonlinear_velocity_fit(
    rec: &JointRecording,
    impact_index: usize,
    window: f64,
) -> Result<DVector<f64>, VelocityFitError> {
    let t0 = rec.t[impact_index];
    let dt = rec.dt();
    let idx: Vec<usize> = (impact_index..rec.len())
        .take_while(|&i| rec.t[i] <= t0 + window + 1e-12)
        .filter(|&i| i >= 1 && i + 1 < rec.len())
        .collect();
    if idx.len() < 12 {
        return Err(VelocityFitError::TooFewSamples(idx.len()));
    }
    let tau: Vec<f64> = idx.iter().map(|&i| rec.t[i] - t0).collect();
    let mut out = DVector::zeros(rec.joints());
    for j in 0..rec.joints() {
        let v: Vec<f64> = match &rec.qdot {
            Some(qd) => idx.iter().map(|&i| qd[j][i]).collect(),
            None => idx
                .iter()
                .map(|&i| (rec.q[j][i + 1] - rec.q[j][i - 1]) / (2.0 * dt))
                .collect(),
        };
        out[j] = fit_joint(&tau, &v, window).map_err(|e| match e {
            JointFail::NotConverged(iterations) => VelocityFitError::NotConverged {
                joint: j + 1,
                iterations,
            },
            JointFail::NonPhysical(sigma, omega) => VelocityFitError::NonPhysical {
                joint: j + 1,
                sigma,
                omega,
            },
        })?;
    }
    Ok(out)
}

enum JointFail {
    NotConverged(usize),
    NonPhysical(f64, f64),
}

type P = SVector<f64, 6>;

fn model(p: &P, tau: f64) -> (f64, SVector<f64, 6>) {
    let (c, b, a, s, w, ph) = (p[0], p[1], p[2], p[3], p[4], p[5]);
    let e = (-s * tau).exp();
    let (sn, cs) = (w * tau + ph).sin_cos();
    (
        c + b * tau + a * e * sn,
        SVector::from([
            1.0,
            tau,
            e * sn,
            -tau * a * e * sn,
            a * e * tau * cs,
            a * e * cs,
        ]),
    )
}

fn cost(p: &P, tau: &[f64], v: &[f64]) -> f64 {
    tau.iter()
        .zip(v)
        .map(|(&t, &y)| (y - model(p, t).0).powi(2))
        .sum()
}

fn fit_joint(tau: &[f64], v: &[f64], window: f64) -> Result<f64, JointFail> {
    // initial guess: a straight line, then the oscillation of the residual
    let a = DMatrix::from_fn(tau.len(), 2, |i, k| if k == 0 { 1.0 } else { tau[i] });
    let line = a
        .clone()
        .svd(true, true)
        .solve(&DVector::from_column_slice(v), 1e-12)
        .unwrap_or_else(|_| DVector::zeros(2));
    let res: Vec<f64> = tau
        .iter()
        .zip(v)
        .map(|(&t, &y)| y - line[0] - line[1] * t)
        .collect();
    let amp = res.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
    if amp < 1e-12 {
        return Ok(line[0]);
    }
    let crossings = res.windows(2).filter(|w| w[0] * w[1] < 0.0).count().max(2);
    let mut p = P::from([
        line[0],
        line[1],
        amp,
        3.0 / window,
        std::f64::consts::PI * crossings as f64 / window,
        (res[0] / amp).clamp(-1.0, 1.0).asin(),
    ]);
    let mut c0 = cost(&p, tau, v);
    let mut lambda = 1e-3;
    for it in 0..MAX_ITERATIONS {
        let mut jtj = SMatrix::<f64, 6, 6>::zeros();
        let mut jtr = P::zeros();
        for (&t, &y) in tau.iter().zip(v) {
            let (f, g) = model(&p, t);
            jtj += g * g.transpose();
            jtr += g * (y - f);
        }
        let mut improved = false;
        for _ in 0..20 {
            let mut m = jtj;
            for k in 0..6 {
                m[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = m.lu().solve(&jtr) else {
                lambda *= 10.0;
                continue;
            };
            let trial = p + step;
            let c1 = cost(&trial, tau, v);
            if c1 < c0 {
                let done =
                    (c0 - c1) <= 1e-12 * c0.max(1e-300) || step.norm() <= 1e-12 * (1.0 + p.norm());
                p = trial;
                c0 = c1;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                if done {
                    return finish(&p);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            // no decrease possible: a (local) minimum
            return if it > 0 {
                finish(&p)
            } else {
                Err(JointFail::NotConverged(it))
            };
        }
    }
    Err(JointFail::NotConverged(MAX_ITERATIONS))
}

fn finish(p: &P) -> Result<f64, JointFail> {
    if p[3] <= 0.0 || p[4] <= 0.0 || !p.iter().all(|x| x.is_finite()) {
        return Err(JointFail::NonPhysical(p[3], p[4]));
    }
    Ok(p[0])
}
