//! The rate schedule shared by both simulators (the flexible-joint simulator and the Rapier world):
//! the low-level torque loop (eq 4b), the high-level controller and the recorder run every k-th base
//! step (zero-order holds between), so a run is deterministic. Each rate must be a whole number of base
//! steps.

use super::{SimError, Stop};
use crate::actuation::{ActuatorParams, ActuatorState};

/// How many base steps apart the three holds fall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RateSchedule {
    /// Base steps per torque-loop period.
    pub torque_loop_every: u64,
    /// Base steps per control period.
    pub control_every: u64,
    /// Base steps per record period.
    pub record_every: u64,
}

/// What falls due at one base step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Due {
    /// The controller computes a new command `u`.
    pub control: bool,
    /// The torque loop computes a new `τ_act` (eq 4b).
    pub torque_loop: bool,
    /// The recorder takes a sample.
    pub record: bool,
}

/// Base steps in one period of `rate_hz` for a base step `dt` \[s\]; an error names `what`.
pub fn period_steps(rate_hz: f64, dt: f64, what: &'static str) -> Result<u64, SimError> {
    let k = (1.0 / (rate_hz * dt)).round();
    if !(rate_hz.is_finite() && rate_hz > 0.0 && k.is_finite())
        || k < 1.0
        || ((k * dt * rate_hz) - 1.0).abs() > 1e-9
    {
        return Err(SimError::RateMismatch {
            what,
            rate_hz,
            step_s: dt,
        });
    }
    Ok(k as u64)
}

/// The torque-loop rate shared by all joints \[Hz\]; an error names the first joint that differs.
pub fn torque_loop_hz(actuators: &ActuatorParams) -> Result<f64, SimError> {
    let first = actuators.joints.first().ok_or(SimError::NoJoints)?;
    if let Some(j) = actuators
        .joints
        .iter()
        .find(|a| a.torque_loop_hz != first.torque_loop_hz)
    {
        return Err(SimError::TorqueLoopRates {
            joint: j.joint.clone(),
            rate_hz: j.torque_loop_hz,
            first_joint: first.joint.clone(),
            first_hz: first.torque_loop_hz,
        });
    }
    Ok(first.torque_loop_hz)
}

impl RateSchedule {
    /// The schedule for base step `dt` \[s\], the actuators' torque-loop rate and the given control and
    /// record rates \[Hz\].
    pub fn new(
        actuators: &ActuatorParams,
        control_hz: f64,
        record_hz: f64,
        dt: f64,
    ) -> Result<Self, SimError> {
        Ok(Self {
            torque_loop_every: period_steps(torque_loop_hz(actuators)?, dt, "torque-loop")?,
            control_every: period_steps(control_hz, dt, "control")?,
            record_every: period_steps(record_hz, dt, "record")?,
        })
    }

    /// What falls due at base step `step`.
    pub fn due(&self, step: u64) -> Due {
        Due {
            control: step.is_multiple_of(self.control_every),
            torque_loop: step.is_multiple_of(self.torque_loop_every),
            record: step.is_multiple_of(self.record_every),
        }
    }
}

/// A simulator advanced in fixed base steps (both simulators are): what [`advance`] and [`run`] need.
pub trait BaseStepper {
    /// The simulator's error (it must hold a [`SimError`]).
    type Error: From<SimError>;
    /// Length of one base step \[s\].
    fn base_period(&self) -> f64;
    /// Base steps taken so far.
    fn steps_taken(&self) -> u64;
    /// Take one base step; the contact event of that step, if any.
    fn base_step(&mut self) -> Result<Option<Stop>, Self::Error>;
    /// Called once when a run reaches its end time (the simulators record a final sample).
    fn finish_run(&mut self);
    /// The most base steps one call may take ([`SimSettings::max_steps`](super::SimSettings::max_steps)).
    fn max_steps(&self) -> u64;
}

/// Advance until `t_end` \[s\] or until a contact starts or ends, whichever is first. `t_end` must be
/// finite.
pub fn advance<S: BaseStepper>(sim: &mut S, t_end: f64) -> Result<Stop, S::Error> {
    if !t_end.is_finite() {
        return Err(SimError::BadSetting {
            setting: "t_end",
            value: t_end,
            expected: "must be finite (s)",
        }
        .into());
    }
    let steps = (t_end / sim.base_period() - 1e-9).ceil().max(0.0);
    let todo = steps - sim.steps_taken() as f64;
    if todo > sim.max_steps() as f64 {
        return Err(SimError::TooManySteps {
            t_end,
            steps: todo,
            step_s: sim.base_period(),
            max_steps: sim.max_steps(),
        }
        .into());
    }
    let end_step = steps as u64;
    while sim.steps_taken() < end_step {
        if let Some(stop) = sim.base_step()? {
            return Ok(stop);
        }
    }
    Ok(Stop::Reached)
}

/// Run to `t_end` \[s\], returning every contact event on the way.
pub fn run<S: BaseStepper>(sim: &mut S, t_end: f64) -> Result<Vec<Stop>, S::Error> {
    let mut events = Vec::new();
    loop {
        match advance(sim, t_end)? {
            Stop::Reached => {
                sim.finish_run();
                return Ok(events);
            }
            e => events.push(e),
        }
    }
}

/// The divergence guard on the full state of either simulator: link `q`, `q̇` and the motor side
/// `θ`, `θ̇`, `τ_m` finite, and the speeds `q̇`, `θ̇` within `max_speed` \[rad/s\].
pub fn check_link_and_motor(
    time: f64,
    max_speed: f64,
    q: &[f64],
    qdot: &[f64],
    act: &ActuatorState,
) -> Result<(), SimError> {
    check_state(
        time,
        max_speed,
        &[
            ("q", q, false),
            ("qdot", qdot, true),
            ("theta", act.theta.as_slice(), false),
            ("theta_dot", act.theta_dot.as_slice(), true),
            ("tau_measured", act.tau_measured.as_slice(), false),
        ],
    )
}

/// The divergence guard of both simulators: every value finite, speeds within `max_speed` [rad/s].
/// `channels` are `(name, values, is_speed)`.
pub fn check_state(
    time: f64,
    max_speed: f64,
    channels: &[(&'static str, &[f64], bool)],
) -> Result<(), SimError> {
    // the common case in one branch-free pass: `|v| <= bound` fails for NaN, and for ±inf with the
    // largest finite bound; only a failure walks the channels again to name the value
    let all_fine = channels.iter().all(|&(_, values, is_speed)| {
        let bound = if is_speed { max_speed } else { f64::MAX };
        values.iter().fold(true, |ok, v| ok & (v.abs() <= bound))
    });
    if all_fine {
        return Ok(());
    }
    for &(name, values, is_speed) in channels {
        for (j, v) in values.iter().enumerate() {
            if !v.is_finite() {
                return Err(SimError::NonFinite {
                    time,
                    quantity: format!("{name}[{j}]"),
                });
            }
            if is_speed && v.abs() > max_speed {
                return Err(SimError::Diverged {
                    time,
                    quantity: format!("{name}[{j}]"),
                    value: *v,
                    bound: max_speed,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_steps_rejects_rates_that_do_not_divide() {
        assert_eq!(period_steps(1000.0, 5e-5, "control").unwrap(), 20);
        assert_eq!(period_steps(4000.0, 2.5e-4, "torque-loop").unwrap(), 1);
        for bad in [3000.0, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e9] {
            assert!(
                matches!(
                    period_steps(bad, 5e-5, "control"),
                    Err(SimError::RateMismatch { .. })
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn check_state_names_the_quantity() {
        let q = [0.0, f64::NAN];
        let qd = [0.0, 150.0];
        let e = check_state(0.1, 100.0, &[("q", &q[..1], false), ("qdot", &qd, true)]).unwrap_err();
        assert!(e.to_string().contains("qdot[1]"), "{e}");
        let e = check_state(0.1, 100.0, &[("q", &q, false)]).unwrap_err();
        assert!(e.to_string().contains("q[1] is not finite"), "{e}");
    }

    /// The one-pass check and the naming walk agree at the edges: a speed of exactly the bound and the
    /// largest finite position pass; ±inf and NaN anywhere fail and are named.
    #[test]
    fn check_state_fast_path_agrees_at_the_edges() {
        let ok = [0.0, -100.0, 100.0];
        let big = [f64::MAX, -f64::MAX];
        assert!(check_state(0.0, 100.0, &[("q", &big, false), ("qdot", &ok, true)]).is_ok());
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let v = [0.0, 0.0, bad];
            let e =
                check_state(0.0, 100.0, &[("q", &ok, false), ("theta", &v, false)]).unwrap_err();
            assert!(e.to_string().contains("theta[2]"), "{e}");
        }
        let fast = [0.0, 100.000_000_000_1];
        let e = check_state(0.0, 100.0, &[("qdot", &fast, true)]).unwrap_err();
        assert!(e.to_string().contains("qdot[1]"), "{e}");
    }
}
