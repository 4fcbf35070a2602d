//! The planar study over approach angles and speeds (Sec. III generalised): for each case the
//! `line_approach` scenario is re-aimed (same start, plate and gains) and the three predictions are
//! compared with the simulated gross post-impact velocity. Cases run in parallel (rayon).

use super::{ControllerSpec, Scenario, summarize};
use crate::dynamics::{self, Data};
use crate::predictor::PerVariant;
use rayon::prelude::*;
use serde::Serialize;

/// One case of the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// Approach angle below the horizontal \[deg\].
    pub approach_angle_deg: f64,
    /// Approach speed [m/s].
    pub speed: f64,
    /// `|q̇⁺_pred − q̇⁺_gross| / |q̇⁺_gross − q̇⁻|` per variant (None: the case failed).
    pub relative_error: Option<PerVariant<f64>>,
    /// Largest per-joint absolute error [°/s] per variant.
    pub max_abs_error_deg_s: Option<PerVariant<f64>>,
    /// Contact starts in the run (1: the tip stays on the plate; more: it bounced, and the single-impact
    /// map cannot describe the gross motion over the fit window).
    pub contact_starts: usize,
    /// Why the case failed, if it did.
    pub error: Option<String>,
}

/// Why a sweep cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The base scenario does not use the `line_approach` controller.
    #[error("the sweep needs a line_approach scenario; '{0}' uses another controller")]
    NotLineApproach(String),
    /// An approach angle outside (0°, 90°).
    #[error(
        "approach angle {0} deg: must lie strictly between 0 and 90 (0 never reaches the plate)"
    )]
    Angle(f64),
    /// A speed that is not finite and positive.
    #[error("approach speed {0} m/s: must be finite and > 0")]
    Speed(f64),
    /// No case to run.
    #[error("the sweep needs at least one angle and one speed")]
    Empty,
}

/// Run `base` (a `line_approach` scenario) for every angle × speed. The angles \[deg\] must lie in
/// (0, 90) and the speeds [m/s] be finite and > 0; a case that fails to simulate gives a row with its
/// error.
pub fn planar_sweep(
    base: &Scenario,
    angles_deg: &[f64],
    speeds: &[f64],
) -> Result<Vec<SweepRow>, SweepError> {
    if !matches!(base.controller, ControllerSpec::LineApproach { .. }) {
        return Err(SweepError::NotLineApproach(base.name.clone()));
    }
    if angles_deg.is_empty() || speeds.is_empty() {
        return Err(SweepError::Empty);
    }
    if let Some(&a) = angles_deg.iter().find(|a| !(**a > 0.0 && **a < 90.0)) {
        return Err(SweepError::Angle(a));
    }
    if let Some(&v) = speeds.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(SweepError::Speed(v));
    }
    let cases: Vec<(f64, f64)> = angles_deg
        .iter()
        .flat_map(|&a| speeds.iter().map(move |&v| (a, v)))
        .collect();
    Ok(cases
        .par_iter()
        .map(|&(a, v)| run_case(base, a, v))
        .collect())
}

fn run_case(base: &Scenario, angle: f64, speed: f64) -> SweepRow {
    let mut starts = 0;
    let result = (|| -> Result<(PerVariant<f64>, PerVariant<f64>), String> {
        let mut sc = base.clone();
        let ControllerSpec::LineApproach {
            approach_angle_deg,
            speed: v,
            ramp_time,
            ..
        } = &mut sc.controller
        else {
            return Err("the sweep needs a line_approach scenario".into());
        };
        // path length from the start to the plate: the ramp takes at most half of it
        let mut data = Data::new(&sc.robot.model);
        dynamics::forward_kinematics(&sc.robot.model, &mut data, &sc.q0)
            .map_err(|e| e.to_string())?;
        let tip = dynamics::frame_pose(&sc.robot.model, &data, sc.robot.contact.frame)
            .translation
            .vector;
        let path = (tip.z - sc.environment.plate.top_centre().z) / angle.to_radians().sin();
        *approach_angle_deg = angle;
        *v = speed;
        *ramp_time = ramp_time.min(path / speed);
        sc.duration = *ramp_time + (path - 0.5 * speed * *ramp_time) / speed + 0.15;
        let mut sim = sc.simulator().map_err(|e| e.to_string())?;
        let events = sim.run(sc.duration).map_err(|e| e.to_string())?;
        starts = events
            .iter()
            .filter(|e| matches!(e, super::Stop::ContactStarted(_)))
            .count();
        let s = summarize(&sim, sc.environment.friction.mu).map_err(|e| e.to_string())?;
        let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        Ok((s.relative_error, s.abs_error_deg_s.map(|_, e| max(e))))
    })();
    match result {
        Ok((rel, abs)) => SweepRow {
            approach_angle_deg: angle,
            speed,
            relative_error: Some(rel),
            max_abs_error_deg_s: Some(abs),
            contact_starts: starts,
            error: None,
        },
        Err(e) => SweepRow {
            approach_angle_deg: angle,
            speed,
            relative_error: None,
            max_abs_error_deg_s: None,
            contact_starts: starts,
            error: Some(e),
        },
    }
}
