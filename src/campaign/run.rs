//! One repetition of a campaign: the scenario of its type with this repetition's jitter, simulated,
//! recorded with sensor noise and analysed like a real log (Sec. IV).

use super::{
    CampaignError, FORCE_JITTER, MUS, POSITION_NOISE_RAD, Q_JITTER_RAD, RunResult, SimulatedModel,
    VELOCITY_NOISE_RAD_S, WorldVariation,
};
use crate::analysis::{self, AnalysisSettings, JointRecording};
use crate::assets;
use crate::sim::{ControllerSpec, Scenario};
use nalgebra::Vector3;

/// Deterministic random numbers (SplitMix64).
pub(super) struct Stream(u64);

/// What a random stream is for; each purpose has its own stream for the same (seed, type, rep).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Purpose {
    /// Initial-position and force jitter of the repetition.
    Jitter = 1,
    /// Sensor noise on the recording.
    Noise = 2,
}

impl Stream {
    /// The stream of `purpose` for repetition `rep` of type `ty` under `seed`: the key is scrambled
    /// by one SplitMix64 round, so neighbouring seeds give unrelated streams (regression: the noise
    /// stream was keyed `seed + 1`, the jitter stream of the next seed).
    pub(super) fn new(seed: u64, ty: u32, rep: usize, purpose: Purpose) -> Self {
        let mut s = Stream(seed);
        let a = s.next();
        let mut s = Stream(a ^ (u64::from(ty) << 40) ^ ((rep as u64) << 8) ^ purpose as u64);
        Stream(s.next())
    }
    pub(super) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    pub(super) fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(super) fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The scenario of a type with this repetition's variation.
pub fn varied_scenario(ty: u32, rep: usize, seed: u64) -> Result<Scenario, CampaignError> {
    if !(1..=10).contains(&ty) {
        return Err(CampaignError::UnknownType(ty));
    }
    let mut sc = assets::embedded_scenario(&format!("panda_type{ty:02}"))?;
    let mut rng = Stream::new(seed, ty, rep, Purpose::Jitter);
    for q in sc.q0.iter_mut() {
        *q += Q_JITTER_RAD * (2.0 * rng.uniform() - 1.0);
    }
    let s = 1.0 + FORCE_JITTER * (2.0 * rng.uniform() - 1.0);
    match &mut sc.controller {
        ControllerSpec::VirtualForce { force, .. } => force.iter_mut().for_each(|f| *f *= s),
        ControllerSpec::JointTorque { torque, .. } => torque.iter_mut().for_each(|f| *f *= s),
        ControllerSpec::LineApproach { .. } => {}
    }
    Ok(sc)
}

/// The simulated world of a scenario under `world`: the plate's μ and the robot's `k_T` and `b_ρ`
/// changed (`b_θ = b_ρ / (1 + k_T)` follows, eq 5).
pub fn simulated_world(sc: &Scenario, world: &WorldVariation) -> Result<Scenario, CampaignError> {
    world.validate()?;
    let mut sim = sc.clone();
    if let Some(mu) = world.plate_mu {
        sim.environment.friction.mu = mu;
    }
    for j in &mut sim.robot.actuators.joints {
        if let Some(k) = world.torque_gain {
            j.torque_gain = k;
        }
        j.motor_inertia *= world.motor_inertia_factor;
        j.apparent_inertia = j.motor_inertia / (1.0 + j.torque_gain);
    }
    sim.robot.actuators = sim
        .robot
        .actuators
        .with_torque_gain_scaled(world.torque_gain_factor)
        .map_err(|_| CampaignError::BadVariation {
            parameter: "torque_gain_factor",
            value: world.torque_gain_factor,
            expected: "must be finite and > 0",
        })?;
    Ok(sim)
}

/// Simulate one repetition in the `world` and return the nominal scenario (what the analysis
/// assumes) with the noisy recording.
pub fn simulate_run(
    ty: u32,
    rep: usize,
    seed: u64,
    world: &WorldVariation,
) -> Result<(Scenario, JointRecording), CampaignError> {
    let sc = varied_scenario(ty, rep, seed)?;
    let mut rec = match world.model {
        SimulatedModel::Flexible => {
            let mut sim = simulated_world(&sc, world)?.simulator()?;
            sim.run(sc.duration)?;
            JointRecording::from_simulation(sim.recording())
        }
        SimulatedModel::Rigid => {
            let mut sim = simulated_world(&sc, world)?
                .rigid_simulator(crate::predictor::InertiaVariant::MotorTheta)?;
            sim.run(sc.duration)?;
            let samples = sim.samples();
            let n = sim.q().len();
            let t: Vec<f64> = samples.iter().map(|s| s.0).collect();
            let per_joint = |velocity: bool| -> Vec<Vec<f64>> {
                (0..n)
                    .map(|j| {
                        samples
                            .iter()
                            .map(|s| if velocity { s.2[j] } else { s.1[j] })
                            .collect()
                    })
                    .collect()
            };
            JointRecording {
                t,
                q: per_joint(false),
                qdot: Some(per_joint(true)),
                tau: None,
                extra: Vec::new(),
            }
        }
    };
    let mut rng = Stream::new(seed, ty, rep, Purpose::Noise);
    for col in rec.q.iter_mut() {
        col.iter_mut()
            .for_each(|v| *v += POSITION_NOISE_RAD * rng.gaussian());
    }
    if let Some(v) = rec.qdot.as_mut() {
        for col in v.iter_mut() {
            col.iter_mut()
                .for_each(|x| *x += VELOCITY_NOISE_RAD_S * rng.gaussian());
        }
    }
    Ok((sc, rec))
}

pub(super) fn run_one(ty: u32, rep: usize, seed: u64, world: &WorldVariation) -> RunResult {
    let r = simulate_run(ty, rep, seed, world).and_then(|(sc, rec)| {
        let normal =
            nalgebra::Unit::new_normalize(sc.environment.plate.pose.rotation * Vector3::z());
        Ok(analysis::analyze(
            &rec,
            &sc.robot,
            &normal,
            &MUS,
            &AnalysisSettings::default(),
        )?)
    });
    match r {
        Ok(a) => RunResult {
            experiment_type: ty,
            rep,
            analysis: Some(a),
            error: None,
        },
        Err(e) => RunResult {
            experiment_type: ty,
            rep,
            analysis: None,
            error: Some(e.to_string()),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: the noise stream was keyed `seed + 1`, which is the jitter stream of the next seed.
    #[test]
    fn noise_stream_differs_from_the_next_seeds_jitter_stream() {
        for seed in [0u64, 1, 41] {
            let mut noise = Stream::new(seed, 4, 2, Purpose::Noise);
            let mut next_jitter = Stream::new(seed + 1, 4, 2, Purpose::Jitter);
            let mut jitter = Stream::new(seed, 4, 2, Purpose::Jitter);
            let a: Vec<u64> = (0..4).map(|_| noise.next()).collect();
            let b: Vec<u64> = (0..4).map(|_| next_jitter.next()).collect();
            let c: Vec<u64> = (0..4).map(|_| jitter.next()).collect();
            assert_ne!(a, b);
            assert_ne!(a, c);
        }
    }
}
