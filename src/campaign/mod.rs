//! Simulated experiment campaigns (the paper's Sec. IV and Tables II–IV): the Panda experiment types of
//! Table II (`panda_typeNN` scenarios), each repeated with small variations, recorded with joint-sensor
//! noise, analysed like a real log, and summarised as the Table III/IV analogs, figures and JSON.
//!
//! Per repetition (deterministic for a seed, from SplitMix64 streams keyed by seed, type and repetition):
//! the initial joint positions are perturbed uniformly by ±[`Q_JITTER_RAD`] and the push force scaled by
//! 1 ± [`FORCE_JITTER`]; the recorded positions get Gaussian noise of σ = [`POSITION_NOISE_RAD`] and the
//! velocities σ = [`VELOCITY_NOISE_RAD_S`] (the order of the Panda's link-side encoder resolution and of
//! its filtered velocity signal; assumptions, not datasheet values). The runs of a campaign can be split
//! into shards ([`run_shard`]) whose partial results [`merge`] combines into the same tables.

mod calibration;
mod paper;
mod report;
mod run;
mod shard;

pub use calibration::{CALIBRATION_SEED, calibration_simulator};
pub use paper::{
    PaperFinding, PaperType, TypeErrors, TypeSummary, mean_gross_difference_deg_s,
    paper_as_summaries, paper_findings, side_by_side_markdown, type_summaries,
};
pub use report::{Findings, Report, experiment_types, write_report};
pub use run::{simulate_run, simulated_world, varied_scenario};

pub use shard::{impact_samples, merge, run_list, run_shard};

use crate::analysis::{AnalysisError, ImpactAnalysis, PlotError};
use crate::robot::RobotFileError;
use crate::sim::{ScenarioError, SimError};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Why a campaign step failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// A world variation out of range.
    #[error("world variation: {parameter} = {value} {expected}")]
    BadVariation {
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// No experiment type to run.
    #[error("the campaign has no experiment type")]
    NoTypes,
    /// A repetition count outside `1..=MAX_REPS`.
    #[error("{reps} repetitions per type: must be in 1..={max} (campaign::MAX_REPS)")]
    Repetitions {
        /// Repetitions asked for.
        reps: usize,
        /// The limit.
        max: usize,
    },
    /// An experiment type outside Table II's 1–10.
    #[error("experiment type {0}: the paper's Table II has types 1-10")]
    UnknownType(u32),
    /// The embedded scenario of a type does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The embedded Panda does not load.
    #[error(transparent)]
    Robot(#[from] RobotFileError),
    /// The simulation of a repetition failed.
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// The analysis of a repetition failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// No shard result was given to merge.
    #[error("no shard results to merge")]
    NoShards,
    /// A shard of another campaign.
    #[error("shard {}/{} belongs to another campaign ({settings:?} vs {expected:?})", shard.0, shard.1)]
    OtherCampaign {
        /// Shard index and count.
        shard: (usize, usize),
        /// Its settings.
        settings: Box<CampaignSettings>,
        /// The first shard's settings.
        expected: Box<CampaignSettings>,
    },
    /// A run present in two shards.
    #[error("type {experiment_type} repetition {rep} appears in two shards")]
    DuplicateRun {
        /// Experiment type.
        experiment_type: u32,
        /// Repetition.
        rep: usize,
    },
    /// A run that is not part of the shard's campaign (a type outside its types, a repetition beyond
    /// its count).
    #[error("shard {}/{}: type {experiment_type} repetition {rep} is not a run of its campaign", shard.0, shard.1)]
    RunOutsideCampaign {
        /// Shard index and count.
        shard: (usize, usize),
        /// Experiment type.
        experiment_type: u32,
        /// Repetition.
        rep: usize,
    },
    /// A number of a shard that is not finite or beyond [`MAX_SHARD_VALUE`].
    #[error("shard {}/{}: type {experiment_type} repetition {rep}: {field} = {value:e} is out of range (|x| <= {MAX_SHARD_VALUE:e})", shard.0, shard.1)]
    ShardValue {
        /// Shard index and count.
        shard: (usize, usize),
        /// Experiment type.
        experiment_type: u32,
        /// Repetition.
        rep: usize,
        /// The field, as a JSON path.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A shard whose contents do not match its checksum (edited, or cut and pasted).
    #[error("shard {}/{}: its checksum does not match its contents (edited after it was written?)", shard.0, shard.1)]
    Checksum {
        /// Shard index and count.
        shard: (usize, usize),
    },
    /// Runs that no shard has: `(type, repetition)`.
    #[error("missing runs (type, repetition): {0:?}")]
    MissingRuns(Vec<(u32, usize)>),
    /// No repetition could be analysed.
    #[error("no run of the campaign could be analysed")]
    NothingAnalysed,
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The summary could not be serialised.
    #[error("summary.json: {0}")]
    Json(#[from] serde_json::Error),
}

/// Uniform jitter of the initial joint positions per repetition \[rad\].
pub const Q_JITTER_RAD: f64 = 0.003;
/// Relative jitter of the push force per repetition.
pub const FORCE_JITTER: f64 = 0.05;
/// Standard deviation of the joint-position noise \[rad\].
pub const POSITION_NOISE_RAD: f64 = 3e-6;
/// Standard deviation of the joint-velocity noise [rad/s].
pub const VELOCITY_NOISE_RAD_S: f64 = 1e-3;
/// The most repetitions per type a campaign runs: every run's analysis is kept for the tables and
/// `summary.json`, so memory grows with the run count (`--reps 1000000000` aborted on a 16 GB allocation).
pub const MAX_REPS: usize = 10_000;

/// Friction coefficients analysed (the paper's Table IV).
pub const MUS: [f64; 2] = [0.3, 0.0];

/// What to run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignSettings {
    /// Experiment types (1–10, Table II).
    pub types: Vec<u32>,
    /// Repetitions per type.
    pub reps: usize,
    /// Seed of the variations and noise.
    pub seed: u64,
    /// How the simulated world departs from what the predictor assumes; default: not at all.
    #[serde(default)]
    pub world: WorldVariation,
}

impl CampaignSettings {
    /// Check what a campaign can run: types in Table II's 1–10, at least one, none twice;
    /// repetitions in `1..=MAX_REPS`; the world variation's ranges.
    pub fn validate(&self) -> Result<(), CampaignError> {
        if self.types.is_empty() {
            return Err(CampaignError::NoTypes);
        }
        if let Some(&t) = self.types.iter().find(|t| !(1..=10).contains(*t)) {
            return Err(CampaignError::UnknownType(t));
        }
        if !(1..=MAX_REPS).contains(&self.reps) {
            return Err(CampaignError::Repetitions {
                reps: self.reps,
                max: MAX_REPS,
            });
        }
        self.world.validate()
    }
}

/// A simulated world that differs from the predictor's assumptions, so that a campaign does not show
/// only what it was built with. The analysis always predicts with the nominal robot file and μ of
/// [`MUS`]; only the *simulated* plate and robot change. `Default`: the nominal world (plate μ of the
/// scenario, 0.3; robot as in `panda.toml`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldVariation {
    /// Friction coefficient of the simulated plate \[-\] (`None`: the scenario's).
    pub plate_mu: Option<f64>,
    /// Every joint's torque-loop gain `k_T` \[-\] of the simulated robot, before
    /// [`WorldVariation::torque_gain_factor`] (`None`: the robot file's; `b_θ` follows, eq 5).
    pub torque_gain: Option<f64>,
    /// Factor on the simulated robot's torque-loop gains `k_T` \[-\] (`b_θ` follows, eq 5); default 1.
    pub torque_gain_factor: f64,
    /// Factor on the simulated robot's motor inertias `b_ρ` \[-\] (`b_θ` follows, eq 5); default 1.
    pub motor_inertia_factor: f64,
    /// Which model simulates the world; default the flexible-joint Model A.
    pub model: SimulatedModel,
}

/// The model that simulates a campaign's world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimulatedModel {
    /// The flexible-joint simulator (Model A, eqs 1–6): the paper's physics, not its map's.
    #[default]
    Flexible,
    /// The rigid-joint model (8) with `M + B_θ` and the impact map at the contact: the map's own
    /// assumptions, for checking an estimator on data its model explains exactly.
    Rigid,
}

impl Default for WorldVariation {
    fn default() -> Self {
        Self {
            plate_mu: None,
            torque_gain: None,
            torque_gain_factor: 1.0,
            motor_inertia_factor: 1.0,
            model: SimulatedModel::Flexible,
        }
    }
}

impl WorldVariation {
    /// Check the ranges: μ finite and ≥ 0; the factors finite and > 0.
    pub fn validate(&self) -> Result<(), CampaignError> {
        let bad = |parameter: &'static str, value: f64, expected: &'static str| {
            Err(CampaignError::BadVariation {
                parameter,
                value,
                expected,
            })
        };
        if let Some(mu) = self.plate_mu
            && !(mu.is_finite() && (0.0..=crate::contact::MAX_MU).contains(&mu))
        {
            return bad("plate_mu", mu, "must be in [0, contact::MAX_MU = 10]");
        }
        if let Some(k) = self.torque_gain
            && !(k.is_finite() && (0.0..=crate::robot::MAX_ACTUATOR_VALUE).contains(&k))
        {
            return bad("torque_gain", k, "must be finite, >= 0 and <= 1e9");
        }
        for (p, v) in [
            ("torque_gain_factor", self.torque_gain_factor),
            ("motor_inertia_factor", self.motor_inertia_factor),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(p, v, "must be finite and > 0");
            }
        }
        Ok(())
    }

    /// Whether the world is the nominal one.
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }
}

/// One simulated and analysed repetition.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// Experiment type.
    pub experiment_type: u32,
    /// Repetition (0-based).
    pub rep: usize,
    /// The analysis, if it succeeded.
    pub analysis: Option<ImpactAnalysis>,
    /// Why it failed, if it did.
    pub error: Option<String>,
}

/// Results of one shard (or of a whole campaign).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShardResult {
    /// The campaign.
    pub settings: CampaignSettings,
    /// Shard index (1-based) and count.
    pub shard: (usize, usize),
    /// Runs of this shard.
    pub runs: Vec<RunResult>,
    /// FNV-1a (64-bit, hex) of the JSON of `settings`, `shard` and `runs`, written with a shard file
    /// ([`ShardResult::sealed`]) and checked by [`merge`]: it catches an edited or damaged shard, not a
    /// forged one.
    #[serde(default)]
    pub checksum: Option<String>,
}

/// The largest magnitude of a number in a shard's analyses: far beyond any velocity [rad/s], time
/// \[s\] or error [°/s] a run can have.
pub const MAX_SHARD_VALUE: f64 = 1e6;

impl ShardResult {
    /// The checksum of the contents (see [`ShardResult::checksum`]).
    pub fn contents_checksum(&self) -> String {
        let json = serde_json::to_string(&(&self.settings, self.shard, &self.runs))
            .expect("a shard serialises");
        format!("{:016x}", crate::util::fnv1a64(json.as_bytes()))
    }

    /// This shard with its checksum set, as a shard file holds it.
    pub fn sealed(mut self) -> Self {
        self.checksum = Some(self.contents_checksum());
        self
    }

    /// One line per failed run: `type N rep R: why`.
    pub fn failed_runs(&self) -> Vec<String> {
        self.runs
            .iter()
            .filter_map(|r| {
                r.error
                    .as_ref()
                    .map(|e| format!("type {} rep {}: {e}", r.experiment_type, r.rep))
            })
            .collect()
    }
}
