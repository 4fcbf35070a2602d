//! `impact-map identify`: the refined map's parameters (K_T or per-joint b_theta, mu, restitution) from
//! recorded impacts, with intervals and the identifiability report.

use crate::common::load_robot;
use impact_map::analysis::{
    self, AnalysisSettings, CalibrationSettings, IdentifySettings, ImpactSample, JointRecording,
    ParameterSet, WorldParameters,
};
use impact_map::campaign::{self, SimulatedModel, WorldVariation};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector3;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `impact-map identify`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct IdentifyArgs {
    /// Recordings (CSV as for `analyze`, one impact each; e.g. `campaign --recordings DIR` writes them).
    /// Files named NAME_repR.csv are grouped by NAME for the bootstrap (repetitions of one experiment
    /// share its systematic errors); other files are their own groups.
    #[arg(required = true, num_args = 1..)]
    recordings: Vec<PathBuf>,
    /// Robot file (TOML); default: the embedded Panda.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Surface normal (world), comma-separated.
    #[arg(long, default_value = "0,0,1", allow_hyphen_values = true)]
    normal: String,
    /// Parameters to identify, comma-separated: kt (one K_T, b_theta = b_rho / (1 + K_T)),
    /// btheta-per-joint, mu, restitution.
    #[arg(long, default_value = "kt,mu")]
    params: String,
    /// Bootstrap resamples for the 95 % intervals (0: none).
    #[arg(long, default_value_t = 200)]
    bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// List each recording skipped for having no detected impact (default: one summary line).
    #[arg(long)]
    verbose: bool,
    /// Write the profile plot (rms error against K_T and mu, PNG and SVG) into this directory.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Calibrate by simulation (indirect inference): simulate the recorded experiments in this model
    /// (flexible: Model A; rigid: model 8) with candidate K_T and mu until the map's fit of the
    /// simulations matches the data's, and report the world's K_T and mu. Needs a campaign's
    /// recordings (typeNN_repR.csv: the experiments to simulate) and the embedded Panda.
    #[arg(long, value_parser = ["flexible", "rigid"])]
    calibrate: Option<String>,
    /// Simulated campaigns averaged per evaluation of the calibration.
    #[arg(long, default_value_t = 3)]
    calibration_sims: usize,
    /// Seed of the calibration's first simulated campaign (simulation s has seed + s); keep it away
    /// from the data's campaign seed.
    #[arg(long, default_value_t = campaign::CALIBRATION_SEED)]
    calibration_seed: u64,
}

/// The experiments of a campaign's recordings (`typeNN_repR.csv`): the types, and the repetitions of
/// the most repeated one; an error naming the first file of another name.
fn campaign_experiments(paths: &[PathBuf]) -> Result<(Vec<u32>, usize), String> {
    let mut counts: Vec<(u32, usize)> = Vec::new();
    for path in paths {
        let ty = group_of(path)
            .strip_prefix("type")
            .and_then(|t| t.parse::<u32>().ok())
            .ok_or_else(|| {
                format!(
                    "--calibrate: {} is not named typeNN_repR.csv, so the experiment to simulate is unknown (use a campaign's recordings)",
                    path.display()
                )
            })?;
        match counts.iter_mut().find(|(t, _)| *t == ty) {
            Some((_, c)) => *c += 1,
            None => counts.push((ty, 1)),
        }
    }
    counts.sort();
    let reps = counts.iter().map(|c| c.1).max().unwrap_or(1);
    Ok((counts.into_iter().map(|c| c.0).collect(), reps))
}

/// The bootstrap group of a recording: its file stem up to `_rep` (`type03_rep2.csv` → `type03`, as
/// `campaign --recordings` names them: the repetitions of one type share its configuration and its
/// systematic errors); a name without `_rep` is its own group.
fn group_of(path: &std::path::Path) -> String {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    match stem.rfind("_rep") {
        Some(i) => stem[..i].to_string(),
        None => String::new(),
    }
}

/// Refuse a recording given twice, by path (`./x` and its absolute path are one file) or by contents
/// (a copy): each would count as one more independent impact and shrink the standard errors.
fn refuse_duplicates(paths: &[PathBuf]) -> Result<(), String> {
    use std::collections::HashMap;
    use std::hash::{Hash, Hasher};
    let mut by_path: HashMap<PathBuf, &PathBuf> = HashMap::new();
    let mut by_content: HashMap<(u64, u64), &PathBuf> = HashMap::new();
    for p in paths {
        let canonical = p
            .canonicalize()
            .map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
        if let Some(first) = by_path.insert(canonical, p) {
            return Err(format!(
                "{} and {} are the same file: give each recording once",
                first.display(),
                p.display()
            ));
        }
        let bytes = impact_map::util::read_text(p)
            .map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        bytes.hash(&mut h);
        if let Some(first) = by_content.insert((h.finish(), bytes.len() as u64), p) {
            return Err(format!(
                "{} and {} have the same contents: give each recording once",
                first.display(),
                p.display()
            ));
        }
    }
    Ok(())
}

/// Check recordings that `campaign --recordings` wrote against the manifest beside them: each file is
/// listed with its checksum (not edited, not from another run), and all come from one campaign.
/// Recordings without a manifest (from elsewhere) are taken as they are.
fn check_manifests(paths: &[PathBuf]) -> Result<(), String> {
    use std::collections::HashMap;
    let mut manifests: HashMap<PathBuf, Option<serde_json::Value>> = HashMap::new();
    let mut campaign: Option<(PathBuf, serde_json::Value)> = None;
    for p in paths {
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf();
        let manifest = manifests.entry(dir.clone()).or_insert_with(|| {
            let m = dir.join(crate::analysis_cmd::RECORDINGS_MANIFEST);
            impact_map::util::read_text(&m)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
        });
        let Some(m) = manifest else { continue };
        let shown = dir.join(crate::analysis_cmd::RECORDINGS_MANIFEST);
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let Some(expected) = m["files"][name].as_str() else {
            return Err(format!(
                "{} is not listed in {} (a file of another run?)",
                p.display(),
                shown.display()
            ));
        };
        let text = impact_map::util::read_text(p)
            .map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
        if format!("{:016x}", impact_map::util::fnv1a64(text.as_bytes())) != expected {
            return Err(format!(
                "{} does not match its checksum in {} (edited after the campaign wrote it?)",
                p.display(),
                shown.display()
            ));
        }
        match &campaign {
            None => campaign = Some((shown, m["settings"].clone())),
            Some((first, settings)) if *settings != m["settings"] => {
                return Err(format!(
                    "recordings of two campaigns ({} and {}): identify one campaign's at a time",
                    first.display(),
                    shown.display()
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// Most recordings one call reads (each is analysed in memory, one at a time).
const MAX_RECORDINGS: usize = 100_000;

pub fn run(a: &IdentifyArgs) -> Result<ExitCode, String> {
    let experiments = match &a.calibrate {
        Some(_) if a.robot.is_some() => {
            return Err(
                "--calibrate simulates the campaign's embedded Panda scenarios: --robot cannot be used with it"
                    .into(),
            );
        }
        Some(_) => Some(campaign_experiments(&a.recordings)?),
        None => None,
    };
    let robot = load_robot(&a.robot)?;
    let n = impact_map::util::parse_list(&a.normal).map_err(|e| format!("--normal: {e}"))?;
    let normal = Vector3::from_iterator(n.iter().copied().chain(std::iter::repeat(0.0)).take(3));
    if n.len() != 3 || !(normal.iter().all(|x| x.is_finite()) && normal.norm() > 1e-12) {
        return Err("--normal: give three finite numbers, not all zero".into());
    }
    let normal = nalgebra::Unit::new_normalize(normal);
    let mut parameters = Vec::new();
    for p in a.params.split(',').map(str::trim) {
        parameters.push(ParameterSet::parse(p).ok_or_else(|| {
            format!("--params: {p:?} is not one of kt, btheta-per-joint, mu, restitution")
        })?);
    }
    if a.bootstrap > analysis::MAX_BOOTSTRAP {
        return Err(format!(
            "--bootstrap {}: at most {} resamples",
            a.bootstrap,
            analysis::MAX_BOOTSTRAP
        ));
    }
    if a.recordings.len() > MAX_RECORDINGS {
        return Err(format!(
            "{} recordings given, at most {MAX_RECORDINGS}",
            a.recordings.len()
        ));
    }
    refuse_duplicates(&a.recordings)?;
    check_manifests(&a.recordings)?;
    let bar = ProgressBar::new(a.recordings.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("analysing [{bar:40}] {pos}/{len} recordings ({elapsed})")
            .expect("valid template"),
    );
    let mut samples = Vec::with_capacity(a.recordings.len());
    let mut skipped = Vec::new();
    for path in &a.recordings {
        let rec = JointRecording::from_csv_file(path).map_err(|e| e.to_string())?;
        let an =
            match analysis::analyze(&rec, &robot, &normal, &[0.3], &AnalysisSettings::default()) {
                Ok(an) => an,
                // a recording in which the detector finds no impact holds no sample: skipped, and said
                Err(e @ analysis::AnalysisError::Detect(_)) => {
                    if a.verbose {
                        bar.suspend(|| eprintln!("impact-map: skipped {}: {e}", path.display()));
                    }
                    skipped.push(path.display().to_string());
                    bar.inc(1);
                    continue;
                }
                Err(e) => return Err(format!("{}: {e}", path.display())),
            };
        let mut sample = ImpactSample::from_analysis(
            path.display().to_string(),
            &an,
            [normal.x, normal.y, normal.z],
        );
        sample.group = group_of(path);
        samples.push(sample);
        bar.inc(1);
    }
    bar.finish_and_clear();
    if !skipped.is_empty() && !a.verbose {
        eprintln!(
            "impact-map: skipped {} recording(s) in which no impact was detected (--verbose lists them)",
            skipped.len()
        );
    }
    let settings = IdentifySettings {
        parameters,
        bootstrap: a.bootstrap,
        seed: a.seed,
        ..Default::default()
    };
    let calibration = match (&a.calibrate, experiments) {
        (Some(model), Some((types, reps))) => {
            let world = WorldVariation {
                model: if model == "rigid" {
                    SimulatedModel::Rigid
                } else {
                    SimulatedModel::Flexible
                },
                ..Default::default()
            };
            let spinner = ProgressBar::new_spinner();
            spinner.set_style(
                ProgressStyle::with_template(
                    "calibrating {spinner} {pos} simulated campaigns ({elapsed})",
                )
                .expect("valid template"),
            );
            let sim = campaign::calibration_simulator(types, reps, world, a.calibration_seed);
            let counted = |p: &WorldParameters, s: usize| {
                let out = sim(p, s);
                spinner.inc(1);
                out
            };
            let c = analysis::identify_calibrated(
                &robot,
                &samples,
                &settings,
                &CalibrationSettings {
                    simulations: a.calibration_sims,
                    ..Default::default()
                },
                &counted,
            )
            .map_err(|e| e.to_string());
            spinner.finish_and_clear();
            Some(c?)
        }
        _ => None,
    };
    let id = match &calibration {
        Some(c) => c.uncalibrated.clone(),
        None => analysis::identify(&robot, &samples, &settings).map_err(|e| e.to_string())?,
    };
    if let Some(dir) = &a.plot {
        let value = |name: &str| {
            id.estimates
                .iter()
                .find(|e| e.name == name)
                .map_or(f64::NAN, |e| e.value)
        };
        let kts: Vec<f64> = (0..=24).map(|k| 0.5 * k as f64).collect();
        let mus: Vec<f64> = (0..=24).map(|k| 0.025 * k as f64).collect();
        let (pk, pm) =
            analysis::profiles(&robot, &samples, &kts, &mus).map_err(|e| e.to_string())?;
        std::fs::create_dir_all(dir).map_err(|e| format!("--plot {}: {e}", dir.display()))?;
        for ext in ["png", "svg"] {
            analysis::plot_identify_profile(
                &pk,
                &pm,
                (value("K_T"), value("mu")),
                &format!("profiles over {} impacts", samples.len()),
                &dir.join(format!("identify_profile.{ext}")),
            )
            .map_err(|e| e.to_string())?;
        }
    }
    if a.json {
        let v = match &calibration {
            Some(c) => {
                serde_json::json!({ "identification": id, "calibration": c, "skipped": skipped })
            }
            None => serde_json::json!({ "identification": id, "skipped": skipped }),
        };
        out!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| format!("JSON: {e}"))?
        );
        return Ok(ExitCode::SUCCESS);
    }
    if !skipped.is_empty() {
        out!("{} recordings skipped (no impact detected)", skipped.len());
    }
    out!(
        "{} impacts, {} residuals; rms error {:.3} deg/s at the estimate ({:.3} at the start), {} iterations",
        id.impacts,
        id.impacts * robot.model.nv(),
        id.residual_rms_deg_s,
        id.start_residual_rms_deg_s,
        id.iterations
    );
    out!(
        "{:<14} {:>12} {:>12} {:>26} {:>10}",
        "parameter",
        "estimate",
        "std error",
        "95 % bootstrap interval",
        "start"
    );
    for e in &id.estimates {
        let se = e.std_error.map_or("-".into(), |s| format!("{s:.4}"));
        let iv = match (e.determined, e.interval_95) {
            (false, _) if e.at_bound => "AT ITS BOUND".to_string(),
            (false, _) => "NOT DETERMINED".to_string(),
            (true, Some((lo, hi))) => format!("[{lo:.4}, {hi:.4}]"),
            (true, None) => "-".into(),
        };
        out!(
            "{:<14} {:>12.4} {:>12} {:>26} {:>10.4}",
            e.name,
            e.value,
            se,
            iv,
            e.start
        );
    }
    out!(
        "per-joint rms error [deg/s]: {}",
        id.residual_rms_per_joint_deg_s
            .iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let r = &id.identifiability;
    out!(
        "relative singular values: {}",
        r.relative_singular_values
            .iter()
            .map(|x| format!("{x:.2e}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    if let Some(c) = r.mu_torque_gain_correlation {
        out!("corr(mu, K_T) = {c:.3}");
    }
    out!("{}", r.verdict);
    if let Some(c) = &calibration {
        out!(
            "calibrated by simulation ({} simulated campaigns, {} iterations{}): the world's parameters",
            c.simulated_campaigns,
            c.iterations,
            if c.converged { "" } else { ", NOT CONVERGED" }
        );
        out!(
            "{:<14} {:>12} {:>12} {:>26} {:>10} {:>10}",
            "parameter",
            "estimate",
            "std error",
            "95 % interval",
            "map's",
            "bias"
        );
        for (e, b) in c.estimates.iter().zip(&c.bias) {
            let se = e.std_error.map_or("-".into(), |s| format!("{s:.4}"));
            let iv = e
                .interval_95
                .map_or("-".into(), |(lo, hi)| format!("[{lo:.4}, {hi:.4}]"));
            out!(
                "{:<14} {:>12.4} {:>12} {:>26} {:>10.4} {:>+10.4}",
                e.name,
                e.value,
                se,
                iv,
                e.start,
                b
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
