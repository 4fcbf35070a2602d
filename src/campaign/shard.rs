//! Splitting a campaign into shards (run in parallel, or on several machines) and merging their
//! results into one.

use super::{CampaignError, CampaignSettings, RunResult, ShardResult};
use rayon::prelude::*;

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
            let out = super::run::run_one(t, r, s.seed, &s.world);
            progress();
            out
        })
        .collect();
    ShardResult {
        settings: s.clone(),
        shard: (index, count),
        runs: results,
        checksum: None,
    }
    .sealed()
}

/// Combine shard results of one campaign: checks each shard's checksum, that its runs belong to its
/// campaign and its numbers are finite and within [`super::MAX_SHARD_VALUE`], that the settings agree
/// and that every run is present once.
pub fn merge(shards: &[ShardResult]) -> Result<ShardResult, CampaignError> {
    let first = shards.first().ok_or(CampaignError::NoShards)?;
    let mut runs: Vec<RunResult> = Vec::new();
    for s in shards {
        if s.checksum.as_deref() != Some(s.contents_checksum().as_str()) {
            return Err(CampaignError::Checksum { shard: s.shard });
        }
        let campaign = run_list(&s.settings);
        for r in &s.runs {
            if !campaign.contains(&(r.experiment_type, r.rep)) {
                return Err(CampaignError::RunOutsideCampaign {
                    shard: s.shard,
                    experiment_type: r.experiment_type,
                    rep: r.rep,
                });
            }
            if let Some(a) = &r.analysis
                && let Some((field, value)) = out_of_range(
                    &serde_json::to_value(a).expect("an analysis serialises"),
                    "analysis",
                )
            {
                return Err(CampaignError::ShardValue {
                    shard: s.shard,
                    experiment_type: r.experiment_type,
                    rep: r.rep,
                    field,
                    value,
                });
            }
        }
        if s.settings != first.settings {
            return Err(CampaignError::OtherCampaign {
                shard: s.shard,
                settings: Box::new(s.settings.clone()),
                expected: Box::new(first.settings.clone()),
            });
        }
        for r in &s.runs {
            if runs
                .iter()
                .any(|x| x.experiment_type == r.experiment_type && x.rep == r.rep)
            {
                return Err(CampaignError::DuplicateRun {
                    experiment_type: r.experiment_type,
                    rep: r.rep,
                });
            }
            runs.push(r.clone());
        }
    }
    let missing: Vec<(u32, usize)> = run_list(&first.settings)
        .into_iter()
        .filter(|(t, r)| !runs.iter().any(|x| x.experiment_type == *t && x.rep == *r))
        .collect();
    if !missing.is_empty() {
        return Err(CampaignError::MissingRuns(missing));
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
        checksum: None,
    })
}

/// The first number of `v` (a JSON value) beyond [`MAX_SHARD_VALUE`], with its path.
fn out_of_range(v: &serde_json::Value, path: &str) -> Option<(String, f64)> {
    use serde_json::Value;
    match v {
        Value::Number(n) => n
            .as_f64()
            .filter(|x| !(x.is_finite() && x.abs() <= super::MAX_SHARD_VALUE))
            .map(|x| (path.to_string(), x)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| out_of_range(x, &format!("{path}[{i}]"))),
        Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| out_of_range(x, &format!("{path}.{k}"))),
        _ => None,
    }
}

/// The analysed impacts of a campaign as samples for [`crate::analysis::identify`], labelled
/// `type N rep R` and grouped by type (for the bootstrap), with each type's plate normal (the nominal
/// scenario's plate).
pub fn impact_samples(
    result: &ShardResult,
) -> Result<Vec<crate::analysis::ImpactSample>, CampaignError> {
    let mut out = Vec::new();
    for r in &result.runs {
        let Some(a) = &r.analysis else { continue };
        let sc = crate::assets::embedded_scenario(&format!("panda_type{:02}", r.experiment_type))?;
        let n = sc.environment.plate.pose.rotation * nalgebra::Vector3::z();
        let mut sample = crate::analysis::ImpactSample::from_analysis(
            format!("type {} rep {}", r.experiment_type, r.rep),
            a,
            [n.x, n.y, n.z],
        );
        sample.group = format!("type {}", r.experiment_type);
        out.push(sample);
    }
    Ok(out)
}
