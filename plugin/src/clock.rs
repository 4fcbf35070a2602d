//! The plugin's own physics clock: the app's `Time<Fixed>` is left alone.

use crate::PluginError;
use bevy::prelude::*;

/// The plugin's physics clock (its own, like Avian's `Time<Physics>`): each run of the plugin's
/// schedule adds `speed ×` the schedule's delta time, and `Step` runs the physics periods that fit
/// (at most `max_steps_per_run`; beyond that the world runs in slow motion instead of falling behind).
/// `Default`: speed 1 (real time), at most 400 periods (0.1 s at 4 kHz) per run.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Resource, Debug, PartialEq, Clone)]
pub struct ImpactMapClock {
    speed: f64,
    max_steps_per_run: u32,
    elapsed: f64,
}

impl Default for ImpactMapClock {
    fn default() -> Self {
        Self {
            speed: 1.0,
            max_steps_per_run: 400,
            elapsed: 0.0,
        }
    }
}

impl ImpactMapClock {
    /// A clock running at `speed` × the schedule's time (finite, ≥ 0; 0 holds the world) with at most
    /// `max_steps_per_run` (≥ 1) physics periods per run.
    pub fn new(speed: f64, max_steps_per_run: u32) -> Result<Self, PluginError> {
        let mut c = Self::default();
        c.set_speed(speed)?;
        if max_steps_per_run == 0 {
            return Err(PluginError::Clock {
                setting: "max_steps_per_run",
                value: 0.0,
                expected: "must be >= 1",
            });
        }
        c.max_steps_per_run = max_steps_per_run;
        Ok(c)
    }
    /// Change the speed (finite, ≥ 0).
    pub fn set_speed(&mut self, speed: f64) -> Result<(), PluginError> {
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(PluginError::Clock {
                setting: "speed",
                value: speed,
                expected: "must be finite and >= 0",
            });
        }
        self.speed = speed;
        Ok(())
    }
    /// Relative speed of the physics clock.
    pub fn speed(&self) -> f64 {
        self.speed
    }
    /// Most physics periods per run of the schedule.
    pub fn max_steps_per_run(&self) -> u32 {
        self.max_steps_per_run
    }
    /// Schedule time fed to the clock since the app started, times the speed \[s\].
    pub fn elapsed(&self) -> f64 {
        self.elapsed
    }
    /// Feed `delta` \[s\] of schedule time: returns the physics time due, `speed × delta` \[s\].
    pub(crate) fn tick(&mut self, delta: f64) -> f64 {
        let dt = self.speed * delta.max(0.0);
        self.elapsed += dt;
        dt
    }
}

/// Physics periods of `period` \[s\] due for `dt` \[s\] of physics time owed to one world, given its
/// remainder `carry` (under one period), at most `max`; the new remainder is left in `carry`.
pub(crate) fn periods_due(carry: &mut f64, dt: f64, period: f64, max: u32) -> u32 {
    if !(period.is_finite() && period > 0.0) {
        return 0;
    }
    *carry += dt;
    let due = (*carry / period + 1e-9).floor();
    let n = due.min(f64::from(max));
    // the remainder (under one period) carries; a capped run drops its backlog (slow motion)
    // instead of accumulating it
    *carry = if due > n {
        0.0
    } else {
        (*carry - n * period).max(0.0)
    };
    n as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The remainder carries to the next run, the cap turns a backlog into slow motion, speed scales,
    /// and a bad period runs nothing.
    #[test]
    fn steps_carry_the_remainder_and_the_cap_drops_the_backlog() {
        let period = 2.5e-4;
        let mut c = ImpactMapClock::default();
        let mut carry = 0.0;
        let mut take = |c: &mut ImpactMapClock, delta: f64, period: f64| {
            let dt = c.tick(delta);
            periods_due(&mut carry, dt, period, c.max_steps_per_run())
        };
        // 1/64 s = 62.5 periods: 62, then 63 with the carried half period
        assert_eq!(take(&mut c, 1.0 / 64.0, period), 62);
        assert_eq!(take(&mut c, 1.0 / 64.0, period), 63);
        // a 1 s frame is capped at 400 periods, and the backlog is not kept
        assert_eq!(take(&mut c, 1.0, period), 400);
        assert_eq!(take(&mut c, 0.0, period), 0);
        let mut half = ImpactMapClock::new(0.5, 400).unwrap();
        let mut carry_half = 0.0;
        let dt = half.tick(0.01);
        assert_eq!(periods_due(&mut carry_half, dt, period, 400), 20);
        assert!((half.elapsed() - 0.005).abs() < 1e-15);
        assert_eq!(take(&mut c, 0.01, f64::NAN), 0);
        assert_eq!(take(&mut c, 0.01, 0.0), 0);
    }
}
