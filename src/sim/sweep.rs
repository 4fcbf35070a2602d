//! The planar study over approach angles and speeds (Sec. III generalised): for each case the
//! `line_approach` scenario is re-aimed (same start, plate and gains) and the three predictions are
//! compared with the simulated gross post-impact velocity. Cases run in parallel (rayon).

use super::{ControllerSpec, Scenario, summarize};
use rayon::prelude::*;
use serde::Serialize;

/// One case of the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// Approach angle below the horizontal [deg].
    pub approach_angle_deg: f64,
    /// Approach speed [m/s].
    pub speed: f64,
    /// `|q̇⁺_pred − q̇⁺_gross| / |q̇⁺_gross − q̇⁻|` for `M`, `M + B_ρ`, `M + B_θ` (None: the case failed).
    pub relative_error: Option<[f64; 3]>,
    /// Largest per-joint absolute error [°/s] for `M`, `M + B_ρ`, `M + B_θ`.
    pub max_abs_error_deg_s: Option<[f64; 3]>,
    /// Contact starts in the run (1: the tip stays on the plate; more: it bounced, and the single-impact
    /// map cannot describe the gross motion over the fit window).
    pub contact_starts: usize,
    /// Why the case failed, if it did.
    pub error: Option<String>,
}

/// Run `base` (a `line_approach` scenario) for every angle × speed.
pub fn planar_sweep(base: &Scenario, angles_deg: &[f64], speeds: &[f64]) -> Vec<SweepRow> {
    let cases: Vec<(f64, f64)> = angles_deg
        .iter()
        .flat_map(|&a| speeds.iter().map(move |&v| (a, v)))
        .collect();
    cases
        .par_iter()
        .map(|&(a, v)| run_case(base, a, v))
        .collect()
}

fn run_case(base: &Scenario, angle: f64, speed: f64) -> SweepRow {
    let mut starts = 0;
    let result = (|| -> Result<([f64; 3], [f64; 3]), String> {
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
        let mut data = crate::dynamics::Data::new(&sc.robot.model);
        crate::dynamics::forward_kinematics(&sc.robot.model, &mut data, &sc.q0)
            .map_err(|e| e.to_string())?;
        let tip = crate::dynamics::frame_pose(&sc.robot.model, &data, sc.robot.contact.frame)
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
        Ok((
            s.relative_error,
            [
                max(&s.abs_error_deg_s.link),
                max(&s.abs_error_deg_s.rho),
                max(&s.abs_error_deg_s.theta),
            ],
        ))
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
