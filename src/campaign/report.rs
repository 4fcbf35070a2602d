//! The campaign's report: Tables III/IV analogs (markdown and JSON), the headline findings, the
//! friction identification, the comparison with the paper's Tables III/IV (`paper_comparison.md`, key
//! `types` of `summary.json`), figures and `summary.json`, written atomically.

use super::{
    CampaignError, FORCE_JITTER, MUS, POSITION_NOISE_RAD, Q_JITTER_RAD, ShardResult,
    VELOCITY_NOISE_RAD_S, simulate_run,
};
use crate::actuation::InertiaVariant;
use crate::analysis::{self, ComparisonTable, ExperimentType, ImpactAnalysis};
use crate::assets;
use nalgebra::Vector3;
use serde::Serialize;
use std::path::Path;

/// Group successful analyses by experiment type.
pub fn experiment_types(result: &ShardResult) -> Vec<ExperimentType> {
    result
        .settings
        .types
        .iter()
        .map(|&t| ExperimentType {
            name: format!("type {t}"),
            number: Some(t),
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
    /// Why the identification failed, if it did.
    pub friction_error: Option<String>,
    /// μ identified with `M + B_ρ` instead (the paper identified with both).
    pub friction_rho: Option<analysis::FrictionIdentification>,
    /// Files written.
    pub files: Vec<String>,
    /// Runs that failed, with the reason.
    pub failed_runs: Vec<String>,
    /// Per type, ours beside the paper's (`summary.json`, key `types`).
    pub types: Vec<super::TypeSummary>,
    /// The paper's highlighted findings, and whether the campaign reproduces them.
    pub paper_findings: Vec<super::PaperFinding>,
    /// The side-by-side table (markdown, also `paper_comparison.md`).
    pub paper_comparison: String,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The headline numbers from Table III (`t3`: `B_θ` first, `B_ρ` second) and Table IV (`t4`: μ first,
/// μ = 0 second).
fn findings(t3: &ComparisonTable, t4: &ComparisonTable) -> Findings {
    fn column(t: &ComparisonTable, first: bool) -> Vec<&Vec<f64>> {
        t.rows
            .iter()
            .map(|r| if first { &r.first } else { &r.second })
            .collect()
    }
    let joint6 = |t: &ComparisonTable, first: bool| {
        mean(
            &column(t, first)
                .iter()
                .filter_map(|v| v.get(5).copied())
                .collect::<Vec<_>>(),
        )
    };
    let overall = |t: &ComparisonTable, first: bool| {
        mean(
            &column(t, first)
                .iter()
                .flat_map(|v| v.iter().copied())
                .collect::<Vec<_>>(),
        )
    };
    Findings {
        joint6_theta_vs_rho_deg_s: (joint6(t3, true), joint6(t3, false)),
        table_iii_highlights: t3.highlight_counts(),
        overall_mu03_vs_mu0_deg_s: (overall(t4, true), overall(t4, false)),
        table_iv_highlights: t4.highlight_counts(),
    }
}

/// μ identified on type 4 (all types if type 4 is absent) with the inertia `variant` on the embedded
/// (nominal) Panda, as the paper did with `B_θ` and `B_ρ`.
fn identify(
    types: &[ExperimentType],
    variant: InertiaVariant,
) -> Result<analysis::FrictionIdentification, CampaignError> {
    let robot = assets::panda()?;
    let group: Vec<ImpactAnalysis> = match types.iter().find(|t| t.number == Some(4)) {
        Some(t) => t.analyses.clone(),
        None => types.iter().flat_map(|t| t.analyses.clone()).collect(),
    };
    analysis::identify_friction(&robot, &group, &Vector3::z_axis(), variant, (0.0, 1.0), 21)
        .map_err(|e| CampaignError::Analysis(e.into()))
}

/// The figures (PNG and SVG): velocities of the first repetition of the first type (re-simulated,
/// deterministic), and the per-joint means of the first type (`B_θ` vs `B_ρ`) and of type 4 (μ 0.3 vs
/// 0). Returns the files written.
fn write_figures(
    dir: &Path,
    result: &ShardResult,
    types: &[ExperimentType],
) -> Result<Vec<String>, CampaignError> {
    let first = &types[0];
    let ty: u32 = first.number.unwrap_or(1);
    let rep0 = result
        .runs
        .iter()
        .find(|r| r.experiment_type == ty && r.analysis.is_some())
        .ok_or(CampaignError::NothingAnalysed)?;
    let a0 = rep0
        .analysis
        .as_ref()
        .ok_or(CampaignError::NothingAnalysed)?;
    let (_, rec) = simulate_run(ty, rep0.rep, result.settings.seed, &result.settings.world)?;
    let variant = |inertia, mu| analysis::Variant { inertia, mu };
    let theta = variant(InertiaVariant::MotorTheta, MUS[0]);
    let rho = variant(InertiaVariant::MotorRho, MUS[0]);
    let theta0 = variant(InertiaVariant::MotorTheta, 0.0);
    let mut files = Vec::new();
    let mut done = |p: std::path::PathBuf| files.push(p.display().to_string());
    for ext in ["png", "svg"] {
        for (joints, what, name) in [
            (&[1, 3, 5][..], "joints 2, 4, 6", "velocities"),
            (&[5][..], "joint 6", "joint6"),
        ] {
            let p = dir.join(format!("fig_type{ty:02}_{name}.{ext}"));
            let title = format!("type {ty}, repetition {}: {what}", rep0.rep + 1);
            analysis::plot_impact(&rec, a0, joints, MUS[0], 0.1, &title, &p)?;
            done(p);
        }
        let p = dir.join(format!("fig_type{ty:02}_means_theta_rho.{ext}"));
        analysis::plot_type_means(first, theta, rho, ["M + B_theta", "M + B_rho"], &p)?;
        done(p);
        if let Some(t4) = types.iter().find(|t| t.number == Some(4)) {
            let p = dir.join(format!("fig_type04_means_friction.{ext}"));
            analysis::plot_type_means(t4, theta, theta0, ["mu = 0.3", "mu = 0"], &p)?;
            done(p);
        }
    }
    Ok(files)
}

/// Write `table_iii.md`, `table_iv.md`, `summary.json` and the figures (PNG and SVG) into `dir`.
pub fn write_report(dir: &Path, result: &ShardResult) -> Result<Report, CampaignError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| CampaignError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let types = experiment_types(result);
    if types.is_empty() {
        return Err(CampaignError::NothingAnalysed);
    }
    let t3 = analysis::table_iii(&types, MUS[0]);
    let t4 = analysis::table_iv(&types, MUS[0]);
    let mut files = Vec::new();
    for (name, text) in [
        ("table_iii.md", t3.to_markdown(true)),
        ("table_iv.md", t4.to_markdown(false)),
    ] {
        let p = dir.join(name);
        crate::util::write_atomic(&p, text.as_bytes()).map_err(io(&p))?;
        files.push(p.display().to_string());
    }
    let findings = findings(&t3, &t4);
    let type_summaries = super::type_summaries(&types, &super::paper::tables());
    let paper_findings = super::paper_findings(&type_summaries);
    let paper_comparison = super::side_by_side_markdown(&type_summaries);
    let p = dir.join("paper_comparison.md");
    crate::util::write_atomic(&p, paper_comparison.as_bytes()).map_err(io(&p))?;
    files.push(p.display().to_string());
    let (friction, friction_error) = match identify(&types, InertiaVariant::MotorTheta) {
        Ok(f) => (Some(f), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let friction_rho = identify(&types, InertiaVariant::MotorRho).ok();
    files.extend(write_figures(dir, result, &types)?);
    let failed_runs = result.failed_runs();
    let summary = serde_json::json!({
        "settings": result.settings,
        "noise": { "position_rad": POSITION_NOISE_RAD, "velocity_rad_s": VELOCITY_NOISE_RAD_S, "q_jitter_rad": Q_JITTER_RAD, "force_jitter": FORCE_JITTER },
        "findings": findings,
        "friction_identification": friction,
        "friction_identification_error": friction_error,
        "friction_identification_rho": friction_rho,
        "table_iii": t3,
        "table_iv": t4,
        "types": type_summaries,
        "paper_findings": paper_findings,
        "paper_source": super::paper::tables().source,
        "failed_runs": failed_runs,
        "runs": result.runs,
    });
    let p = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary)?;
    crate::util::write_atomic(&p, json.as_bytes()).map_err(io(&p))?;
    files.push(p.display().to_string());
    Ok(Report {
        findings,
        friction,
        friction_error,
        friction_rho,
        files,
        failed_runs,
        types: type_summaries,
        paper_findings,
        paper_comparison,
    })
}
