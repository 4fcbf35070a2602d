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
    /// A speed that is not finite, not positive or above [`MAX_APPROACH_SPEED`].
    #[error("approach speed {0} m/s: must be finite, > 0 and at most {MAX_APPROACH_SPEED} m/s")]
    Speed(f64),
    /// A case whose run would exceed the scenario's step bound (a very slow approach).
    #[error(
        "angle {angle} deg, speed {speed} m/s: the approach takes {duration:.3e} s = {steps:.3e} base steps of {dt} s, more than [simulation] max_steps = {max_steps}"
    )]
    TooManySteps {
        /// Approach angle \[deg\].
        angle: f64,
        /// Approach speed [m/s].
        speed: f64,
        /// The run's duration \[s\].
        duration: f64,
        /// Its base steps.
        steps: f64,
        /// The base step \[s\].
        dt: f64,
        /// The bound.
        max_steps: u64,
    },
    /// A case that cannot be set up (the start configuration's kinematics).
    #[error("angle {angle} deg, speed {speed} m/s: {message}")]
    Case {
        /// Approach angle \[deg\].
        angle: f64,
        /// Approach speed [m/s].
        speed: f64,
        /// What failed.
        message: String,
    },
    /// No case to run.
    #[error("the sweep needs at least one angle and one speed")]
    Empty,
}

/// Fastest approach a sweep accepts [m/s]: a hundred times the paper's ≈ 0.1 m/s impacts, beyond what
/// the arms' joint velocity limits allow at the end effector.
pub const MAX_APPROACH_SPEED: f64 = 10.0;

/// Run `base` (a `line_approach` scenario) for every angle × speed. The angles \[deg\] must lie in
/// (0, 90) and the speeds [m/s] be finite, > 0 and at most [`MAX_APPROACH_SPEED`]; every case is set
/// up and checked against the scenario's step bound before any runs; a case that then fails to
/// simulate gives a row with its error.
pub fn planar_sweep(
    base: &Scenario,
    angles_deg: &[f64],
    speeds: &[f64],
) -> Result<Vec<SweepRow>, SweepError> {
    planar_sweep_with_progress(base, angles_deg, speeds, &|| {})
}

/// [`planar_sweep`], calling `progress` after each case (for a progress bar).
pub fn planar_sweep_with_progress(
    base: &Scenario,
    angles_deg: &[f64],
    speeds: &[f64],
    progress: &(dyn Fn() + Sync),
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
    if let Some(&v) = speeds
        .iter()
        .find(|v| !(v.is_finite() && **v > 0.0 && **v <= MAX_APPROACH_SPEED))
    {
        return Err(SweepError::Speed(v));
    }
    let mut cases = Vec::with_capacity(angles_deg.len() * speeds.len());
    for &a in angles_deg {
        for &v in speeds {
            let sc = prepare_case(base, a, v)?;
            let steps = (sc.duration / sc.settings.dt).ceil();
            if steps > sc.settings.max_steps as f64 {
                return Err(SweepError::TooManySteps {
                    angle: a,
                    speed: v,
                    duration: sc.duration,
                    steps,
                    dt: sc.settings.dt,
                    max_steps: sc.settings.max_steps,
                });
            }
            cases.push((a, v, sc));
        }
    }
    Ok(cases
        .par_iter()
        .map(|(a, v, sc)| {
            let row = run_case(sc, *a, *v);
            progress();
            row
        })
        .collect())
}

/// `base` aimed at `angle` with `speed`, its duration the approach plus 0.15 s.
fn prepare_case(base: &Scenario, angle: f64, speed: f64) -> Result<Scenario, SweepError> {
    let case = |message: String| SweepError::Case {
        angle,
        speed,
        message,
    };
    let mut sc = base.clone();
    let ControllerSpec::LineApproach {
        approach_angle_deg,
        speed: v,
        ramp_time,
        ..
    } = &mut sc.controller
    else {
        return Err(SweepError::NotLineApproach(base.name.clone()));
    };
    // path length from the start to the plate: the ramp takes at most half of it
    let mut data = Data::new(&sc.robot.model);
    dynamics::forward_kinematics(&sc.robot.model, &mut data, &sc.q0)
        .map_err(|e| case(e.to_string()))?;
    let tip = dynamics::frame_pose(&sc.robot.model, &data, sc.robot.contact.frame)
        .translation
        .vector;
    let path = (tip.z - sc.environment.plate.top_centre().z) / angle.to_radians().sin();
    if !(path.is_finite() && path > 0.0) {
        return Err(case(format!(
            "the start is not above the plate (path {path} m)"
        )));
    }
    *approach_angle_deg = angle;
    *v = speed;
    *ramp_time = ramp_time.min(path / speed);
    sc.duration = *ramp_time + (path - 0.5 * speed * *ramp_time) / speed + 0.15;
    Ok(sc)
}

fn run_case(sc: &Scenario, angle: f64, speed: f64) -> SweepRow {
    let mut starts = 0;
    let result = (|| -> Result<(PerVariant<f64>, PerVariant<f64>), String> {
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
