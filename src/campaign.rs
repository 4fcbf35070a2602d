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

use crate::analysis::{self, AnalysisSettings, ExperimentType, ImpactAnalysis, JointRecording};
use crate::assets;
use crate::sim::{ControllerSpec, Scenario};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Uniform jitter of the initial joint positions per repetition [rad].
pub const Q_JITTER_RAD: f64 = 0.003;
/// Relative jitter of the push force per repetition.
pub const FORCE_JITTER: f64 = 0.05;
/// Standard deviation of the joint-position noise [rad].
pub const POSITION_NOISE_RAD: f64 = 3e-6;
/// Standard deviation of the joint-velocity noise [rad/s].
pub const VELOCITY_NOISE_RAD_S: f64 = 1e-3;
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
}

/// Deterministic random numbers (SplitMix64).
struct Stream(u64);

impl Stream {
    fn new(seed: u64, ty: u32, rep: usize) -> Self {
        Stream(seed ^ (u64::from(ty) << 32) ^ (rep as u64).wrapping_mul(0x9E3779B97F4A7C15))
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The scenario of a type with this repetition's variation.
pub fn varied_scenario(ty: u32, rep: usize, seed: u64) -> Result<Scenario, String> {
    let mut sc =
        assets::embedded_scenario(&format!("panda_type{ty:02}")).map_err(|e| e.to_string())?;
    let mut rng = Stream::new(seed, ty, rep);
    for q in sc.q0.iter_mut() {
        *q += Q_JITTER_RAD * (2.0 * rng.uniform() - 1.0);
    }
    if let ControllerSpec::VirtualForce { force, .. } = &mut sc.controller {
        let s = 1.0 + FORCE_JITTER * (2.0 * rng.uniform() - 1.0);
        force.iter_mut().for_each(|f| *f *= s);
    }
    Ok(sc)
}

/// Simulate one repetition and return its noisy recording.
pub fn simulate_run(ty: u32, rep: usize, seed: u64) -> Result<(Scenario, JointRecording), String> {
    let sc = varied_scenario(ty, rep, seed)?;
    let mut sim = sc.simulator().map_err(|e| e.to_string())?;
    sim.run(sc.duration).map_err(|e| e.to_string())?;
    let mut rec = JointRecording::from_simulation(sim.recording());
    let mut rng = Stream::new(seed.wrapping_add(1), ty, rep);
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

fn run_one(ty: u32, rep: usize, seed: u64) -> RunResult {
    let r = simulate_run(ty, rep, seed).and_then(|(sc, rec)| {
        let normal =
            nalgebra::Unit::new_normalize(sc.environment.plate.pose.rotation * Vector3::z());
        analysis::analyze(&rec, &sc.robot, &normal, &MUS, &AnalysisSettings::default())
            .map_err(|e| e.to_string())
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
            error: Some(e),
        },
    }
}

/// All (type, repetition) pairs of a campaign, in order.
pub fn run_list(s: &CampaignSettings) -> Vec<(u32, usize)> {
    s.types
        .iter()
        .flat_map(|&t| (0..s.reps).map(move |r| (t, r)))
        .collect()
}

/// Run shard `index` (1-based) of `count`: the runs whose position in [`run_list`] is `index − 1`
/// modulo `count`, in parallel; `progress` is called after each run.
pub fn run_shard(
    s: &CampaignSettings,
    index: usize,
    count: usize,
    progress: &(dyn Fn() + Sync),
) -> ShardResult {
    let runs: Vec<(u32, usize)> = run_list(s)
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % count == index - 1)
        .map(|(_, r)| r)
        .collect();
    let results = runs
        .par_iter()
        .map(|&(t, r)| {
            let out = run_one(t, r, s.seed);
            progress();
            out
        })
        .collect();
    ShardResult {
        settings: s.clone(),
        shard: (index, count),
        runs: results,
    }
}

/// Combine shard results of one campaign (checks that the settings agree and every run is present once).
pub fn merge(shards: &[ShardResult]) -> Result<ShardResult, String> {
    let first = shards.first().ok_or("no shard results to merge")?;
    let mut runs: Vec<RunResult> = Vec::new();
    for s in shards {
        if s.settings != first.settings {
            return Err(format!(
                "shard {}/{} belongs to another campaign ({:?} vs {:?})",
                s.shard.0, s.shard.1, s.settings, first.settings
            ));
        }
        for r in &s.runs {
            if runs
                .iter()
                .any(|x| x.experiment_type == r.experiment_type && x.rep == r.rep)
            {
                return Err(format!(
                    "type {} repetition {} appears in two shards",
                    r.experiment_type, r.rep
                ));
            }
            runs.push(r.clone());
        }
    }
    let missing: Vec<String> = run_list(&first.settings)
        .into_iter()
        .filter(|(t, r)| !runs.iter().any(|x| x.experiment_type == *t && x.rep == *r))
        .map(|(t, r)| format!("type {t} rep {r}"))
        .collect();
    if !missing.is_empty() {
        return Err(format!("missing runs: {}", missing.join(", ")));
    }
    let order = run_list(&first.settings);
    runs.sort_by_key(|r| {
        order
            .iter()
            .position(|&(t, p)| t == r.experiment_type && p == r.rep)
    });
    Ok(ShardResult {
        settings: first.settings.clone(),
        shard: (1, 1),
        runs,
    })
}

/// Group successful analyses by experiment type.
pub fn experiment_types(result: &ShardResult) -> Vec<ExperimentType> {
    result
        .settings
        .types
        .iter()
        .map(|&t| ExperimentType {
            name: format!("type {t}"),
            analyses: result
                .runs
                .iter()
                .filter(|r| r.experiment_type == t)
                .filter_map(|r| r.analysis.clone())
                .collect(),
        })
        .filter(|g| !g.analyses.is_empty())
        .collect()
}

/// Headline numbers of a campaign: does it show the paper's findings?
#[derive(Clone, Debug, Serialize)]
pub struct Findings {
    /// Mean over types of the joint-6 mean absolute error with `M + B_θ` and with `M + B_ρ` (μ = 0.3) [°/s].
    pub joint6_theta_vs_rho_deg_s: (f64, f64),
    /// Table III cells where `B_θ` / `B_ρ` is ≥ 1 °/s better.
    pub table_iii_highlights: (usize, usize),
    /// Mean absolute error over all joints and types with μ = 0.3 and μ = 0 (`M + B_θ`) [°/s].
    pub overall_mu03_vs_mu0_deg_s: (f64, f64),
    /// Table IV cells where μ = 0.3 / μ = 0 is ≥ 1 °/s better.
    pub table_iv_highlights: (usize, usize),
}

/// What [`write_report`] wrote.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Findings.
    pub findings: Findings,
    /// Identified friction coefficient (type 4 if present, else all types).
    pub friction: Option<analysis::FrictionIdentification>,
    /// Files written.
    pub files: Vec<String>,
    /// Runs that failed, with the reason.
    pub failed_runs: Vec<String>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Write `table_iii.md`, `table_iv.md`, `summary.json` and the figures (PNG and SVG) into `dir`.
pub fn write_report(dir: &std::path::Path, result: &ShardResult) -> Result<Report, String> {
    use crate::predictor::InertiaVariant;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let types = experiment_types(result);
    if types.is_empty() {
        return Err("no run of the campaign could be analysed".into());
    }
    let t3 = analysis::table_iii(&types, MUS[0]);
    let t4 = analysis::table_iv(&types, MUS[0]);
    let mut files = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> Result<(), String> {
        let p = dir.join(name);
        crate::util::write_atomic(&p, bytes).map_err(|e| format!("{}: {e}", p.display()))?;
        files.push(p.display().to_string());
        Ok(())
    };
    put("table_iii.md", t3.to_markdown(true).as_bytes())?;
    put("table_iv.md", t4.to_markdown(false).as_bytes())?;
    let joint6 = |t: &analysis::ComparisonTable, first: bool| {
        mean(
            &t.rows
                .iter()
                .filter_map(|r| {
                    if first {
                        r.first.get(5)
                    } else {
                        r.second.get(5)
                    }
                })
                .copied()
                .collect::<Vec<_>>(),
        )
    };
    let overall = |t: &analysis::ComparisonTable, first: bool| {
        mean(
            &t.rows
                .iter()
                .flat_map(|r| {
                    if first {
                        r.first.clone()
                    } else {
                        r.second.clone()
                    }
                })
                .collect::<Vec<_>>(),
        )
    };
    let findings = Findings {
        joint6_theta_vs_rho_deg_s: (joint6(&t3, true), joint6(&t3, false)),
        table_iii_highlights: t3.highlight_counts(),
        overall_mu03_vs_mu0_deg_s: (overall(&t4, true), overall(&t4, false)),
        table_iv_highlights: t4.highlight_counts(),
    };
    let robot = assets::panda().map_err(|e| e.to_string())?;
    let normal = Vector3::z_axis();
    let friction_group: Vec<ImpactAnalysis> = match types.iter().find(|t| t.name == "type 4") {
        Some(t) => t.analyses.clone(),
        None => types.iter().flat_map(|t| t.analyses.clone()).collect(),
    };
    let friction = analysis::identify_friction(
        &robot,
        &friction_group,
        &normal,
        InertiaVariant::MotorTheta,
        (0.0, 1.0),
        21,
    )
    .ok();
    // figures: velocities of the first repetition of the first type (re-simulated, deterministic), and
    // the per-joint means of the first type (B_θ vs B_ρ) and of type 4 (μ 0.3 vs 0)
    let first = &types[0];
    let ty: u32 = first.name.trim_start_matches("type ").parse().unwrap_or(1);
    let rep0 = result
        .runs
        .iter()
        .find(|r| r.experiment_type == ty && r.analysis.is_some())
        .ok_or("no analysed run")?;
    let (_, rec) = simulate_run(ty, rep0.rep, result.settings.seed)?;
    let a0 = rep0.analysis.as_ref().expect("filtered");
    let theta = analysis::Variant {
        inertia: InertiaVariant::MotorTheta,
        mu: MUS[0],
    };
    let rho = analysis::Variant {
        inertia: InertiaVariant::MotorRho,
        mu: MUS[0],
    };
    let theta0 = analysis::Variant {
        inertia: InertiaVariant::MotorTheta,
        mu: 0.0,
    };
    for ext in ["png", "svg"] {
        let p = dir.join(format!("fig_type{ty:02}_velocities.{ext}"));
        analysis::plot_impact(
            &rec,
            a0,
            &[1, 3, 5],
            MUS[0],
            0.1,
            &format!("type {ty}, repetition {}: joints 2, 4, 6", rep0.rep + 1),
            &p,
        )
        .map_err(|e| e.to_string())?;
        files.push(p.display().to_string());
        let p = dir.join(format!("fig_type{ty:02}_joint6.{ext}"));
        analysis::plot_impact(
            &rec,
            a0,
            &[5],
            MUS[0],
            0.1,
            &format!("type {ty}, repetition {}: joint 6", rep0.rep + 1),
            &p,
        )
        .map_err(|e| e.to_string())?;
        files.push(p.display().to_string());
        let p = dir.join(format!("fig_type{ty:02}_means_theta_rho.{ext}"));
        analysis::plot_type_means(first, theta, rho, ["M + B_theta", "M + B_rho"], &p)
            .map_err(|e| e.to_string())?;
        files.push(p.display().to_string());
        if let Some(t4) = types.iter().find(|t| t.name == "type 4") {
            let p = dir.join(format!("fig_type04_means_friction.{ext}"));
            analysis::plot_type_means(t4, theta, theta0, ["mu = 0.3", "mu = 0"], &p)
                .map_err(|e| e.to_string())?;
            files.push(p.display().to_string());
        }
    }
    let failed_runs: Vec<String> = result
        .runs
        .iter()
        .filter_map(|r| {
            r.error
                .as_ref()
                .map(|e| format!("type {} rep {}: {e}", r.experiment_type, r.rep))
        })
        .collect();
    let summary = serde_json::json!({
        "settings": result.settings,
        "noise": { "position_rad": POSITION_NOISE_RAD, "velocity_rad_s": VELOCITY_NOISE_RAD_S, "q_jitter_rad": Q_JITTER_RAD, "force_jitter": FORCE_JITTER },
        "findings": findings,
        "friction_identification": friction,
        "table_iii": t3,
        "table_iv": t4,
        "failed_runs": failed_runs,
        "runs": result.runs,
    });
    let p = dir.join("summary.json");
    crate::util::write_atomic(
        &p,
        serde_json::to_string_pretty(&summary)
            .map_err(|e| e.to_string())?
            .as_bytes(),
    )
    .map_err(|e| format!("{}: {e}", p.display()))?;
    files.push(p.display().to_string());
    Ok(Report {
        findings,
        friction,
        files,
        failed_runs,
    })
}
