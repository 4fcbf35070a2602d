//! `impact-map analyze` and `impact-map campaign`: Section IV on recordings and simulated campaigns.

use crate::common::load_robot;
use impact_map::analysis::{self, AnalysisSettings, JointRecording};
use impact_map::campaign::{self, CampaignSettings, ShardResult, SimulatedModel, WorldVariation};
use impact_map::util::StagedDir;
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::{Unit, Vector3};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `impact-map analyze`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct AnalyzeArgs {
    /// Recording (CSV with columns t, q1..qn, optional dq1..dqn, tau1..taun).
    recording: PathBuf,
    /// Robot file (TOML); default: the embedded Panda.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Surface normal (world), comma-separated.
    #[arg(long, default_value = "0,0,1", allow_hyphen_values = true)]
    normal: String,
    /// Friction coefficients to predict with, comma-separated.
    #[arg(long, default_value = "0.3,0")]
    mu: String,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Write the Fig. 4/5-style velocity plots (PNG and SVG) into this directory.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Arguments of `impact-map campaign`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct CampaignArgs {
    /// Experiment types of Table II, e.g. 1-10 or 1,4,9.
    #[arg(long, default_value = "1-10", conflicts_with = "merge")]
    types: String,
    /// Repetitions per type.
    #[arg(long, default_value_t = 5, conflicts_with = "merge")]
    reps: usize,
    /// Output directory (tables, figures, JSON; or the shard's partial result).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Seed of the per-repetition variations and sensor noise.
    #[arg(long, default_value_t = 1, conflicts_with = "merge")]
    seed: u64,
    /// Run only slice I of N (e.g. 2/8, for a cluster job array) and write its partial result.
    #[arg(long, conflicts_with = "merge")]
    shard: Option<String>,
    /// Combine the partial results found in these directories into the tables (no simulation; the
    /// shards carry the campaign's settings, so the options that set them cannot be given with it).
    #[arg(long, num_args = 1..)]
    merge: Vec<PathBuf>,
    /// Friction coefficient of the simulated plate (the predictions keep mu = 0.3 and 0).
    #[arg(long, conflicts_with = "merge")]
    plate_mu: Option<f64>,
    /// Factor on the simulated robot's torque-loop gains K_T (the predictions keep panda.toml's).
    #[arg(long, default_value_t = 1.0, conflicts_with = "merge")]
    kt_factor: f64,
    /// Factor on the simulated robot's motor inertias b_rho (the predictions keep panda.toml's).
    #[arg(long, default_value_t = 1.0, conflicts_with = "merge")]
    b_rho_factor: f64,
    /// The model that simulates the world: flexible (Model A, eqs 1-6) or rigid (model 8 with M + B_theta
    /// and the impact map: the map's own assumptions, to check an estimator).
    #[arg(long, default_value = "flexible", value_parser = ["flexible", "rigid"], conflicts_with = "merge")]
    model: String,
    /// Also write each repetition's noisy recording as CSV (typeNN_repR.csv) into this directory, for
    /// `impact-map analyze` or `impact-map identify`.
    #[arg(long, conflicts_with = "merge")]
    recordings: Option<PathBuf>,
}

fn parse_types(s: &str) -> Result<Vec<u32>, String> {
    let mut out = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        let range: Vec<&str> = part.split('-').collect();
        let num = |x: &str| {
            x.trim()
                .parse::<u32>()
                .map_err(|_| format!("--types: {x:?} is not a type number"))
        };
        let (a, b) = match range.as_slice() {
            [x] => (num(x)?, num(x)?),
            [x, y] => (num(x)?, num(y)?),
            _ => return Err(format!("--types: {part:?} is not N or N-M")),
        };
        if a < 1 || b > 10 || a > b {
            return Err(format!("--types: {part:?} must lie in 1-10"));
        }
        // a type given twice would run each repetition twice and double its count (--merge refuses
        // the same duplicates)
        if let Some(t) = (a..=b).find(|t| out.contains(t)) {
            return Err(format!("--types: type {t} is given twice"));
        }
        out.extend(a..=b);
    }
    Ok(out)
}

pub fn run_analyze(a: &AnalyzeArgs) -> Result<ExitCode, String> {
    let robot = load_robot(&a.robot)?;
    let rec = JointRecording::from_csv_file(&a.recording).map_err(|e| e.to_string())?;
    let n = impact_map::util::parse_list(&a.normal).map_err(|e| format!("--normal: {e}"))?;
    if n.len() != 3 || Vector3::new(n[0], n[1], n[2]).norm() < 1e-12 {
        return Err("--normal: give three numbers, not all zero".into());
    }
    let normal = Unit::new_normalize(Vector3::new(n[0], n[1], n[2]));
    let mus = impact_map::util::parse_list(&a.mu).map_err(|e| format!("--mu: {e}"))?;
    let res = analysis::analyze(&rec, &robot, &normal, &mus, &AnalysisSettings::default())
        .map_err(|e| format!("{}: {e}", a.recording.display()))?;
    if let Some(dir) = &a.plot {
        std::fs::create_dir_all(dir).map_err(|e| format!("--plot {}: {e}", dir.display()))?;
        let joints: Vec<usize> = (0..rec.joints()).collect();
        for ext in ["png", "svg"] {
            analysis::plot_impact(
                &rec,
                &res,
                &joints,
                mus[0],
                0.1,
                "joint velocities around the impact",
                &dir.join(format!("velocities.{ext}")),
            )
            .map_err(|e| e.to_string())?;
        }
    }
    if a.json {
        let v = json!({
            "impact_index": res.impact_index,
            "impact_time": res.impact_time,
            "qdot_minus": res.qdot_minus,
            "ante_method": res.ante_method,
            "fitted_qdot_plus": res.fitted_qdot_plus,
            "nls_qdot_plus": res.nls_qdot_plus,
            "nls_note": res.nls_note,
            "predictions": res.predictions,
        });
        out!("{}", serde_json::to_string_pretty(&v).expect("finite"));
    } else {
        let deg = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:8.2}", x.to_degrees()))
                .collect::<String>()
        };
        out!(
            "impact at sample {} (t = {:.4} s); velocities in deg/s per joint",
            res.impact_index,
            res.impact_time
        );
        out!("qdot- ({:?})  {}", res.ante_method, deg(&res.qdot_minus));
        out!("fitted qdot+       {}", deg(&res.fitted_qdot_plus));
        match &res.nls_qdot_plus {
            Some(v) => out!("nonlinear fit [1]  {}", deg(v)),
            None => out!(
                "nonlinear fit [1]  no answer: {}",
                res.nls_note.as_deref().unwrap_or("")
            ),
        }
        for p in &res.predictions {
            out!(
                "{:<5} mu {:<4} qdot+ {}   |err| {}",
                p.inertia.name(),
                p.mu,
                deg(&p.qdot_plus),
                p.abs_error_deg_s
                    .iter()
                    .map(|e| format!("{e:6.2}"))
                    .collect::<String>()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The manifest `campaign --recordings DIR` writes beside the recordings (the campaign's settings and
/// each file's FNV-1a checksum); `identify` checks the recordings it is given against it.
pub const RECORDINGS_MANIFEST: &str = "manifest.json";

/// The largest shard file `--merge` reads: 1 GiB, above the 64 MiB of other inputs (a 25 000-run shard
/// is about 70 MB; a whole campaign of 10 types × `campaign::MAX_REPS` about 280 MB).
const MAX_SHARD_BYTES: u64 = 1 << 30;

pub fn run_campaign(a: &CampaignArgs) -> Result<ExitCode, String> {
    // the outputs' paths are checked before any simulation; --out (tables, figures, summary) and
    // --recordings are each written whole into a temporary sibling and renamed into place
    let absolute = |p: &std::path::Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    if let Some(r) = &a.recordings
        && absolute(r).starts_with(absolute(&a.out))
    {
        return Err(format!(
            "--recordings {}: give a directory outside --out {} (each is replaced whole)",
            r.display(),
            a.out.display()
        ));
    }
    let staged_out = if a.shard.is_none() {
        Some(StagedDir::new(&a.out).map_err(|e| format!("--out {}: {e}", a.out.display()))?)
    } else {
        // shards of one campaign share --out, one file each
        std::fs::create_dir_all(&a.out).map_err(|e| format!("--out {}: {e}", a.out.display()))?;
        None
    };
    let staged_recordings = match &a.recordings {
        Some(d) if a.merge.is_empty() => {
            Some(StagedDir::new(d).map_err(|e| format!("--recordings {}: {e}", d.display()))?)
        }
        _ => None,
    };
    let result: ShardResult = if !a.merge.is_empty() {
        let mut shards = Vec::new();
        for dir in &a.merge {
            let entries =
                std::fs::read_dir(dir).map_err(|e| format!("--merge {}: {e}", dir.display()))?;
            for e in entries.flatten() {
                let p = e.path();
                if p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("shard_") && n.ends_with(".json"))
                {
                    let text = impact_map::util::read_text_up_to(&p, MAX_SHARD_BYTES)
                        .map_err(|e| format!("{}: {e}", p.display()))?;
                    shards.push(
                        serde_json::from_str::<ShardResult>(&text)
                            .map_err(|e| format!("{}: {e}", p.display()))?,
                    );
                }
            }
        }
        campaign::merge(&shards).map_err(|e| e.to_string())?
    } else {
        let settings = CampaignSettings {
            types: parse_types(&a.types)?,
            reps: a.reps,
            seed: a.seed,
            world: WorldVariation {
                plate_mu: a.plate_mu,
                torque_gain: None,
                torque_gain_factor: a.kt_factor,
                motor_inertia_factor: a.b_rho_factor,
                model: match a.model.as_str() {
                    "rigid" => SimulatedModel::Rigid,
                    _ => SimulatedModel::Flexible,
                },
            },
        };
        settings
            .validate()
            .map_err(|e| format!("--types/--reps/world: {e}"))?;
        let (index, count) = match &a.shard {
            None => (1, 1),
            Some(s) => {
                let parts: Vec<&str> = s.split('/').collect();
                let p = |x: &str| {
                    x.parse::<usize>()
                        .map_err(|_| format!("--shard {s:?}: expected I/N"))
                };
                let (i, n) = match parts.as_slice() {
                    [i, n] => (p(i)?, p(n)?),
                    _ => return Err(format!("--shard {s:?}: expected I/N")),
                };
                if i < 1 || i > n {
                    return Err(format!("--shard {s:?}: need 1 <= I <= N"));
                }
                (i, n)
            }
        };
        let total = campaign::run_list(&settings)
            .iter()
            .enumerate()
            .filter(|(k, _)| k % count == index - 1)
            .count();
        let bar = ProgressBar::new(total as u64);
        bar.set_style(
            ProgressStyle::with_template("campaign [{bar:40}] {pos}/{len} runs ({elapsed})")
                .expect("valid template"),
        );
        let tick = || bar.inc(1);
        let r = campaign::run_shard(&settings, index, count, &tick);
        bar.finish_and_clear();
        if let Some(staged) = staged_recordings {
            // the same simulations again (deterministic), written one at a time: memory stays flat
            let dir = staged.path().to_path_buf();
            let mut files = std::collections::BTreeMap::new();
            for (k, (ty, rep)) in campaign::run_list(&settings).into_iter().enumerate() {
                if k % count != index - 1 {
                    continue;
                }
                let Ok((_, rec)) = campaign::simulate_run(ty, rep, settings.seed, &settings.world)
                else {
                    continue; // the run's failure is reported with the tables
                };
                let name = format!("type{ty:02}_rep{rep}.csv");
                let p = dir.join(&name);
                let csv = rec.to_csv();
                impact_map::util::write_atomic(&p, csv.as_bytes())
                    .map_err(|e| format!("{}: {e}", p.display()))?;
                files.insert(
                    name,
                    format!("{:016x}", impact_map::util::fnv1a64(csv.as_bytes())),
                );
            }
            // what `identify` checks: the campaign, and each file's checksum
            let manifest = serde_json::json!({ "settings": settings, "files": files });
            let p = dir.join(RECORDINGS_MANIFEST);
            impact_map::util::write_atomic(
                &p,
                serde_json::to_string_pretty(&manifest)
                    .expect("finite")
                    .as_bytes(),
            )
            .map_err(|e| format!("{}: {e}", p.display()))?;
            let d = a.recordings.as_deref().unwrap_or(&dir);
            staged
                .commit()
                .map_err(|e| format!("--recordings {}: {e}", d.display()))?;
        }
        if a.shard.is_some() {
            std::fs::create_dir_all(&a.out)
                .map_err(|e| format!("--out {}: {e}", a.out.display()))?;
            let p = a.out.join(format!("shard_{index}_of_{count}.json"));
            impact_map::util::write_atomic(
                &p,
                serde_json::to_string(&r).expect("finite").as_bytes(),
            )
            .map_err(|e| format!("{}: {e}", p.display()))?;
            out!(
                "wrote {} ({} runs); combine with: impact-map campaign --merge DIR... --out DIR",
                p.display(),
                r.runs.len()
            );
            return Ok(ExitCode::SUCCESS);
        }
        r
    };
    let staged_out = staged_out.expect("staged unless --shard");
    let report = campaign::write_report(staged_out.path(), &result).map_err(|e| e.to_string())?;
    staged_out
        .commit()
        .map_err(|e| format!("--out {}: {e}", a.out.display()))?;
    let f = &report.findings;
    out!(
        "{} runs analysed, {} failed",
        result.runs.len() - report.failed_runs.len(),
        report.failed_runs.len()
    );
    for e in &report.failed_runs {
        out!("  failed: {e}");
    }
    out!(
        "joint 6 mean |error| (mu 0.3): M + B_theta {:.2} deg/s, M + B_rho {:.2} deg/s; Table III cells better by >= 1 deg/s: B_theta {}, B_rho {}",
        f.joint6_theta_vs_rho_deg_s.0,
        f.joint6_theta_vs_rho_deg_s.1,
        f.table_iii_highlights.0,
        f.table_iii_highlights.1
    );
    out!(
        "overall mean |error| (B_theta): mu 0.3 {:.2} deg/s, mu 0 {:.2} deg/s; Table IV cells better by >= 1 deg/s: mu 0.3 {}, mu 0 {}",
        f.overall_mu03_vs_mu0_deg_s.0,
        f.overall_mu03_vs_mu0_deg_s.1,
        f.table_iv_highlights.0,
        f.table_iv_highlights.1
    );
    if let Some(fr) = &report.friction {
        out!(
            "identified friction coefficient (M + B_theta): mu = {:.3} (mean |error| {:.2} deg/s)",
            fr.mu,
            fr.mean_abs_error_deg_s
        );
    }
    if let Some(fr) = &report.friction_rho {
        out!(
            "identified friction coefficient (M + B_rho): mu = {:.3} (mean |error| {:.2} deg/s)",
            fr.mu,
            fr.mean_abs_error_deg_s
        );
    }
    out!("{}", report.paper_comparison.trim_end());
    if let Some(d) = campaign::mean_gross_difference_deg_s(&report.types) {
        out!("mean |gross qdot+ ours - paper| over types and joints: {d:.2} deg/s");
    }
    out!("the paper's highlighted findings (same 1 deg/s rule on both):");
    for f in &report.paper_findings {
        out!(
            "  {} {}: {} of the paper's cells, ours {:?}",
            if f.reproduced {
                "REPRODUCED    "
            } else {
                "NOT REPRODUCED"
            },
            f.finding,
            f.paper_cells.len(),
            f.our_cells
        );
    }
    let w = &result.settings.world;
    if !w.is_nominal() {
        out!(
            "simulated world: plate mu {}, K_T x{}, b_rho x{} (the predictions assume mu 0.3 / 0 and panda.toml)",
            w.plate_mu
                .map_or("as the scenario".into(), |m| m.to_string()),
            w.torque_gain_factor,
            w.motor_inertia_factor
        );
    }
    out!(
        "wrote {} files into {}",
        report.files.len(),
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
