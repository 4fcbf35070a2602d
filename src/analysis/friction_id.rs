//! Friction identification (Sec. IV-B): the μ that minimises the mean absolute prediction error of eq (17)
//! over chosen recordings, by a bounded golden-section search, plus the error curve over a grid.

use super::{ImpactAnalysis, abs_error_deg_s, predict_variant};
use crate::predictor::{InertiaVariant, PredictError, PredictorData};
use crate::robot::Robot;
use nalgebra::{DVector, Unit, Vector3};
use serde::Serialize;

/// Result of the identification.
#[derive(Clone, Debug, Serialize)]
pub struct FrictionIdentification {
    /// The minimising μ.
    pub mu: f64,
    /// Mean absolute error at that μ over all joints and recordings [°/s].
    pub mean_abs_error_deg_s: f64,
    /// `(μ, mean absolute error [°/s])` on a grid over the bounds.
    pub curve: Vec<(f64, f64)>,
}

/// Mean absolute error over joints and analyses for `mu` [°/s].
pub fn mean_error_at(
    robot: &Robot,
    analyses: &[ImpactAnalysis],
    normal: &Unit<Vector3<f64>>,
    inertia: InertiaVariant,
    mu: f64,
) -> Result<f64, PredictError> {
    let mut data = PredictorData::new(robot)?;
    let (mut sum, mut k) = (0.0, 0usize);
    for a in analyses {
        let q = DVector::from_column_slice(&a.q);
        let qd = DVector::from_column_slice(&a.qdot_minus);
        let p = predict_variant(robot, &mut data, &q, &qd, normal, inertia, mu)?;
        for e in abs_error_deg_s(&DVector::from_column_slice(&a.fitted_qdot_plus), &p) {
            sum += e;
            k += 1;
        }
    }
    Ok(sum / k.max(1) as f64)
}

/// Golden-section search for μ in `[lo, hi]` (tolerance 1e-4), with the error curve at `grid` points.
pub fn identify_friction(
    robot: &Robot,
    analyses: &[ImpactAnalysis],
    normal: &Unit<Vector3<f64>>,
    inertia: InertiaVariant,
    (lo, hi): (f64, f64),
    grid: usize,
) -> Result<FrictionIdentification, PredictError> {
    let f = |mu: f64| mean_error_at(robot, analyses, normal, inertia, mu);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo, hi);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    while b - a > 1e-4 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d)?;
        }
    }
    let mu = 0.5 * (a + b);
    let curve = (0..grid.max(2)).map(|k| {
        let m = lo + (hi - lo) * k as f64 / (grid.max(2) - 1) as f64;
        f(m).map(|e| (m, e))
    });
    let curve = curve.collect::<Result<Vec<_>, _>>()?;
    Ok(FrictionIdentification {
        mu,
        mean_abs_error_deg_s: f(mu)?,
        curve,
    })
}
