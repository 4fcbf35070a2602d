//! Validation of `impact-map identify` on simulated truth (issue 17): campaigns whose simulated Panda
//! has `K_T` ∈ {1, 3, 6} (the robot file's 3 scaled by 1/3, 1, 2) and whose plate has μ ∈ {0.2, 0.3,
//! 0.45}, each repeated with independent jitter and sensor noise (seeds 1..=S); the identification
//! starts from `K_T = 0` (`M + B_ρ`), μ = 0.1 and knows neither the truth nor the robot file's values.
//!
//! Prints the recovery table (truth → mean estimate ± standard deviation over the seeds, the mean
//! 95 % bootstrap interval, how often the interval contains the truth) and the identifiability report
//! of a one-direction campaign (types 1–4 only).
//!
//! Three tables: data from the rigid model (8) with `M + B_θ` (the map's own assumptions: a check of the
//! estimator and of its intervals), and data from the flexible-joint Model A (the paper's physics) with
//! `K_T`, μ identified and with `K_T`, μ, `e` identified.
//!
//! With `calibrated` as the first argument, the same tables for the simulation-calibrated
//! identification (`analysis::identify_calibrated`, indirect inference): the map's fit of every run is
//! calibrated by simulating the campaign's experiments in the same model (`campaign::
//! calibration_simulator`, seeds independent of the data's), starting from the map's estimate; data
//! from Model A with `K_T`, μ and `e` fitted (`e` a nuisance), and from the rigid model with `K_T`, μ.
//!
//! Run: `cargo run --release --example identify_validation -- [calibrated] [SEEDS] [REPS]` (default 10
//! seeds, 3 repetitions of each of the ten types per campaign).

use impact_map::analysis::{self, CalibrationSettings, Estimate, IdentifySettings, ParameterSet};
use impact_map::assets;
use impact_map::campaign::{self, CampaignSettings, SimulatedModel, WorldVariation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let calibrated = args.first().is_some_and(|a| a == "calibrated");
    if calibrated {
        args.remove(0);
    }
    let seeds: u64 = args.first().map_or(Ok(10), |s| s.parse())?;
    let reps: usize = args.get(1).map_or(Ok(3), |s| s.parse())?;
    let robot = assets::panda()?;
    let start = std::time::Instant::now();
    use ParameterSet::{Mu, Restitution, TorqueGain};
    if calibrated {
        for (model, params) in [
            (SimulatedModel::Flexible, vec![TorqueGain, Mu, Restitution]),
            (SimulatedModel::Rigid, vec![TorqueGain, Mu]),
        ] {
            table(&robot, model, &params, seeds, reps, true)?;
        }
    } else {
        for (model, params) in [
            (SimulatedModel::Rigid, vec![TorqueGain, Mu]),
            (SimulatedModel::Flexible, vec![TorqueGain, Mu]),
            (SimulatedModel::Flexible, vec![TorqueGain, Mu, Restitution]),
        ] {
            table(&robot, model, &params, seeds, reps, false)?;
        }
        one_direction(&robot)?;
    }
    println!("\n({:.1} s)", start.elapsed().as_secs_f64());
    Ok(())
}

fn table(
    robot: &impact_map::Robot,
    model: SimulatedModel,
    params: &[ParameterSet],
    seeds: u64,
    reps: usize,
    calibrated: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    let id_settings = IdentifySettings {
        parameters: params.to_vec(),
        ..Default::default()
    };
    let what = if calibrated {
        "calibrated by simulation, map parameters"
    } else {
        "parameters identified"
    };
    println!("\nsimulated by {model:?}, {what} {params:?}:\n");
    println!(
        "| true K_T | true mu | K_T: mean ± sd | mean 95 % interval | covered | mu: mean ± sd | mean 95 % interval | covered | rms [deg/s] | corr(mu, K_T) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for kt_factor in [1.0 / 3.0, 1.0, 2.0] {
        for mu in [0.2, 0.3, 0.45] {
            let kt_true = 3.0 * kt_factor;
            let mut rows = Vec::new();
            for seed in 1..=seeds {
                let settings = CampaignSettings {
                    types: (1..=10).collect(),
                    reps,
                    seed,
                    world: WorldVariation {
                        plate_mu: Some(mu),
                        torque_gain: None,
                        torque_gain_factor: kt_factor,
                        motor_inertia_factor: 1.0,
                        model,
                    },
                };
                let result = campaign::run_shard(&settings, 1, 1, &|| {});
                let samples = campaign::impact_samples(&result)?;
                let id = analysis::identify(robot, &samples, &id_settings)?;
                let calibrated_estimates = if calibrated {
                    // the experiments' simulator: the same types and repetitions in the same model,
                    // nothing of the truth (K_T, mu come from the calibration)
                    let world = WorldVariation {
                        model,
                        ..Default::default()
                    };
                    // simulation seeds independent across the repeated runs (a rule fixed before
                    // the runs: CALIBRATION_SEED + 1000 × the data's seed), so that the runs are
                    // repetitions of the whole procedure, binding-function noise included
                    let sim = campaign::calibration_simulator(
                        settings.types.clone(),
                        reps,
                        world,
                        campaign::CALIBRATION_SEED + 1000 * seed,
                    );
                    let c = analysis::identify_calibrated(
                        robot,
                        &samples,
                        &id_settings,
                        &CalibrationSettings::default(),
                        &sim,
                    )?;
                    Some(c.estimates)
                } else {
                    None
                };
                rows.push((id, calibrated_estimates));
            }
            let estimate = |r: &(analysis::Identification, Option<Vec<Estimate>>), k: usize| {
                r.1.as_ref()
                    .map_or(r.0.estimates[k].clone(), |c| c[k].clone())
            };
            let stat = |k: usize, truth: f64| {
                let v: Vec<f64> = rows.iter().map(|r| estimate(r, k).value).collect();
                let m = v.iter().sum::<f64>() / v.len() as f64;
                let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>()
                    / (v.len() - 1).max(1) as f64)
                    .sqrt();
                let iv: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|r| estimate(r, k).interval_95)
                    .collect();
                let lo = iv.iter().map(|i| i.0).sum::<f64>() / iv.len().max(1) as f64;
                let hi = iv.iter().map(|i| i.1).sum::<f64>() / iv.len().max(1) as f64;
                let covered = iv.iter().filter(|i| i.0 <= truth && truth <= i.1).count();
                (m, sd, lo, hi, covered)
            };
            let (km, ks, klo, khi, kc) = stat(0, kt_true);
            let (mm, ms, mlo, mhi, mc) = stat(1, mu);
            let rms = rows.iter().map(|r| r.0.residual_rms_deg_s).sum::<f64>() / rows.len() as f64;
            let corr = rows
                .iter()
                .filter_map(|r| r.0.identifiability.mu_torque_gain_correlation)
                .sum::<f64>()
                / rows.len() as f64;
            println!(
                "| {kt_true:.0} | {mu} | {km:.3} ± {ks:.3} | [{klo:.3}, {khi:.3}] | {kc}/{n} | {mm:.4} ± {ms:.4} | [{mlo:.4}, {mhi:.4}] | {mc}/{n} | {rms:.3} | {corr:.2} |",
                n = rows.len()
            );
        }
    }
    Ok(())
}

/// The identifiability report of a one-direction campaign (types 1-4 only).
fn one_direction(robot: &impact_map::Robot) -> Result<(), Box<dyn std::error::Error>> {
    let settings = CampaignSettings {
        types: vec![1, 2, 3, 4],
        reps: 5,
        seed: 1,
        world: WorldVariation::default(),
    };
    let samples = campaign::impact_samples(&campaign::run_shard(&settings, 1, 1, &|| {}))?;
    for params in [
        vec![ParameterSet::TorqueGain, ParameterSet::Mu],
        vec![ParameterSet::MotorInertiaPerJoint, ParameterSet::Mu],
    ] {
        let id = analysis::identify(
            robot,
            &samples,
            &IdentifySettings {
                parameters: params.clone(),
                ..Default::default()
            },
        )?;
        println!(
            "\ntypes 1-4 only ({} impacts), parameters {params:?}:",
            samples.len()
        );
        for e in &id.estimates {
            println!(
                "  {:<12} {:>9.4}  interval {:?}  determined {}",
                e.name, e.value, e.interval_95, e.determined
            );
        }
        println!(
            "  relative singular values {:?}",
            id.identifiability
                .relative_singular_values
                .iter()
                .map(|x| format!("{x:.1e}"))
                .collect::<Vec<_>>()
        );
        println!("  {}", id.identifiability.verdict);
    }
    Ok(())
}
