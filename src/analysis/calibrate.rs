//! Simulation-calibrated identification (indirect inference): the world's `K_T` and μ from recorded
//! impacts, with the bias of the map and of the Sec. IV pipeline removed by simulating the same
//! experiments.
//!
//! ## Why
//! [`identify`] fits the refined map (eq 16) to the gross post-impact velocities that the Sec. IV
//! pipeline (detector, `q̇⁻` window, 100 ms cubic fit) extracts. Even on data whose physics *is* the
//! map's, that pipeline biases `K_T` by a few per cent; on flexible-joint data (Model A, eqs 1–6) the
//! compliant impact does not slide throughout, so a plate μ of 0.45 looks like 0.38 to the map, and the
//! joints' rebound looks like a restitution of ≈ 0.12. The bias is shared by every impact, so a
//! bootstrap over impacts cannot see it: the intervals miss the truth.
//!
//! ## Method (indirect inference: Gouriéroux, Monfort & Renault 1993, J. Appl. Econometrics 8)
//! Let `θ` be the world's parameters (a shared torque-loop gain `K_T` of the simulated robot, eq 5,
//! and the plate's μ; [`WorldParameters`]), and `θ̂` the map's estimate of them from the data
//! (the *auxiliary* estimate: [`identify`] with the caller's parameters, e.g. `K_T`, μ and `e`, the
//! last a nuisance). The binding function `b(θ)` is the mean map estimate over `S` simulated
//! campaigns of the same experiments in a world with parameters `θ` (fixed simulation seeds, so `b`
//! is a deterministic function of `θ`, smooth on the scale of the intervals). The calibrated estimate
//! `θ̃` solves `b(θ̃) = θ̂` by the chord method from `θ̂`: steps `−B⁻¹ (b(θ) − θ̂)` with `B = ∂b/∂θ`
//! from central differences over ±20 % of `θ̂`, fixed.
//!
//! * **Intervals**: each bootstrap resample `θ̂*` of the data's fit ([`Identification::
//!   bootstrap_estimates`]) maps to `θ̃ + √(1 + 1/S) B⁻¹ (θ̂* − θ̂)`; the 2.5 and 97.5 percentiles.
//!   `√(1 + 1/S)` accounts for the simulation noise in `b` (indirect inference's variance factor).
//!   The standard error is `√(1 + 1/S) √diag(B⁻¹ Σ B⁻ᵀ)` with `Σ` the auxiliary estimate's asymptotic
//!   covariance.
//! * **Assumption**: the simulator is the physics of the data. The calibration removes the
//!   difference between the map and *that simulator*, nothing else; on a real robot it is only as good
//!   as the simulator is faithful to it (our Model A and the paper's Table III differ by 3.6 °/s on
//!   average, the book). The truth of a validation run is never given to the calibration: it starts
//!   from the data's own fit and simulates with seeds independent of the data's.

use super::identify::{
    Estimate, Identification, IdentifyError, IdentifySettings, ImpactSample, ParameterSet, identify,
};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The simulated world's parameters that a calibration sets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WorldParameters {
    /// Every joint's torque-loop gain `K_T` \[-\] of the simulated robot (`b_θ = b_ρ / (1 + K_T)`,
    /// eq 5); `None`: the simulator's own.
    pub torque_gain: Option<f64>,
    /// The simulated plate's friction coefficient μ \[-\]; `None`: the simulator's own.
    pub mu: Option<f64>,
}

/// A simulator of the recorded experiments for [`identify_calibrated`]: the impacts of one simulated
/// campaign in a world with the given parameters, for simulation index `s` ∈ `0..S` (each index its
/// own fixed seeds, independent of the data's), or a message.
pub type ExperimentSimulator<'a> =
    dyn Fn(&WorldParameters, usize) -> Result<Vec<ImpactSample>, String> + Sync + 'a;

/// Settings of a calibration. `Default`: 3 simulated campaigns per evaluation of `b`, at most 6 chord
/// iterations, stop when every component of `b(θ) − θ̂` is below 0.25 of its standard error (the
/// pipeline's roughness leaves `b` no exact root on finer scales).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationSettings {
    /// Simulated campaigns averaged per evaluation of the binding function (`S` ≥ 1).
    pub simulations: usize,
    /// Chord (Newton with a fixed Jacobian) iterations at most.
    pub max_iterations: usize,
    /// Stop when `|b(θ) − θ̂|` is below this fraction of the auxiliary standard error, per component.
    pub tolerance: f64,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            simulations: 3,
            max_iterations: 6,
            tolerance: 0.25,
        }
    }
}

/// The result of a calibrated identification.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Calibration {
    /// The world's parameters (`K_T`, `mu`): calibrated estimate, its start (the map's estimate),
    /// standard error and 95 % interval.
    pub estimates: Vec<Estimate>,
    /// The map's fit to the data (the auxiliary estimate, with its nuisance parameters). Not
    /// serialised with the calibration: callers print it as the identification beside it.
    #[serde(skip)]
    pub uncalibrated: Identification,
    /// At the calibrated estimate: the map's estimate on simulated data minus the world's value, per
    /// world parameter (the bias that was removed).
    pub bias: Vec<f64>,
    /// `B = ∂b/∂θ` at the end (rows: map estimates, columns: world parameters).
    pub binding_jacobian: Vec<Vec<f64>>,
    /// `b(θ̃) − θ̂` in auxiliary standard errors, per world parameter.
    pub mismatch: Vec<f64>,
    /// Chord iterations taken.
    pub iterations: usize,
    /// Simulated campaigns run.
    pub simulated_campaigns: usize,
    /// Whether the mismatch came below the tolerance.
    pub converged: bool,
}

/// One world parameter: its index among the auxiliary estimates, its name, bounds and difference
/// step.
struct WorldParameter {
    kind: ParameterSet,
    aux: usize,
    lower: f64,
    upper: f64,
    scale: f64,
}

fn to_world(params: &[WorldParameter], theta: &[f64]) -> WorldParameters {
    let mut w = WorldParameters::default();
    for (p, v) in params.iter().zip(theta) {
        match p.kind {
            ParameterSet::TorqueGain => w.torque_gain = Some(*v),
            _ => w.mu = Some(*v),
        }
    }
    w
}

/// Identify the world's `K_T` and μ from `impacts`, calibrated by simulating the experiments
/// (module docs). `settings.parameters` are the map's parameters fitted to the data and to every
/// simulated campaign; they must include `kt` or `mu` (the world parameters; `restitution` may be
/// added as a nuisance) and not `btheta-per-joint`.
pub fn identify_calibrated(
    robot: &Robot,
    impacts: &[ImpactSample],
    settings: &IdentifySettings,
    calibration: &CalibrationSettings,
    simulate: &ExperimentSimulator<'_>,
) -> Result<Calibration, IdentifyError> {
    if calibration.simulations == 0 || calibration.simulations > 1000 {
        return Err(IdentifyError::BadSetting {
            setting: "simulations",
            value: calibration.simulations as f64,
            expected: "between 1 and 1000",
        });
    }
    if !(calibration.tolerance.is_finite() && calibration.tolerance > 0.0) {
        return Err(IdentifyError::BadSetting {
            setting: "tolerance",
            value: calibration.tolerance,
            expected: "finite and > 0",
        });
    }
    let mut params = Vec::new();
    for (i, p) in settings.parameters.iter().enumerate() {
        match p {
            ParameterSet::TorqueGain => params.push(WorldParameter {
                kind: *p,
                aux: i,
                lower: 0.0,
                upper: 1000.0,
                scale: 1.0,
            }),
            ParameterSet::Mu => params.push(WorldParameter {
                kind: *p,
                aux: i,
                lower: 0.0,
                upper: 2.0,
                scale: 0.1,
            }),
            ParameterSet::Restitution => {}
            ParameterSet::MotorInertiaPerJoint => {
                return Err(IdentifyError::BadParameters(
                    "a calibration varies the world's K_T and mu; per-joint b_theta has no world parameter to simulate"
                        .into(),
                ));
            }
        }
    }
    if params.is_empty() {
        return Err(IdentifyError::BadParameters(
            "a calibration needs kt or mu among the parameters".into(),
        ));
    }
    let k = params.len();
    let data_fit = identify(robot, impacts, settings)?;
    if let Some(e) = params
        .iter()
        .map(|p| &data_fit.estimates[p.aux])
        .find(|e| !e.determined)
    {
        return Err(IdentifyError::BadParameters(format!(
            "{} is not determined by these impacts, so there is nothing to calibrate ({})",
            e.name, data_fit.identifiability.verdict
        )));
    }
    let theta_hat: Vec<f64> = params
        .iter()
        .map(|p| data_fit.estimates[p.aux].value)
        .collect();
    let se_hat: Vec<f64> = params
        .iter()
        .map(|p| {
            data_fit.estimates[p.aux]
                .std_error
                .unwrap_or(0.0)
                .max(1e-9 * p.scale)
        })
        .collect();
    let sim_settings = IdentifySettings {
        bootstrap: 0,
        ..settings.clone()
    };
    let mut campaigns = 0;
    // b(θ) − θ̂
    let mut gap = |theta: &[f64]| -> Result<Vec<f64>, IdentifyError> {
        let world = to_world(&params, theta);
        let mut mean = vec![0.0; k];
        for s in 0..calibration.simulations {
            let samples = simulate(&world, s).map_err(|e| {
                IdentifyError::Calibration(format!("simulated campaign {s} at {world:?}: {e}"))
            })?;
            campaigns += 1;
            let fit = identify(robot, &samples, &sim_settings)?;
            for (m, p) in mean.iter_mut().zip(&params) {
                *m += fit.estimates[p.aux].value / calibration.simulations as f64;
            }
        }
        Ok(mean.iter().zip(&theta_hat).map(|(b, t)| b - t).collect())
    };
    let clamp = |theta: &mut [f64]| {
        for (t, p) in theta.iter_mut().zip(&params) {
            *t = t.clamp(p.lower, p.upper);
        }
    };
    let mut theta = theta_hat.clone();
    clamp(&mut theta);
    let mut g = gap(&theta)?;
    // B by central differences over ±20 % at the start: a secant wide enough that the pipeline's
    // roughness (the detector's sample grid makes b piecewise smooth) does not dominate it
    let mut jac = DMatrix::zeros(k, k);
    for i in 0..k {
        let h = 0.2 * theta[i].abs().max(params[i].scale);
        let (mut up, mut down) = (theta.clone(), theta.clone());
        up[i] = (theta[i] + h).min(params[i].upper);
        down[i] = (theta[i] - h).max(params[i].lower);
        let (gu, gd) = (gap(&up)?, gap(&down)?);
        for r in 0..k {
            jac[(r, i)] = (gu[r] - gd[r]) / (up[i] - down[i]);
        }
    }
    let inv = jac
        .clone()
        .try_inverse()
        .filter(|m| m.iter().all(|x| x.is_finite()))
        .ok_or_else(|| {
            IdentifyError::Calibration(format!(
                "the simulated campaigns' fits do not respond to the world parameters (dB/dtheta = {jac:?} is singular)"
            ))
        })?;
    let small = |g: &[f64]| {
        g.iter()
            .zip(&se_hat)
            .all(|(g, s)| g.abs() <= calibration.tolerance * s)
    };
    // the chord method: Newton's steps with the fixed B (no Broyden update: b is rough on small
    // scales, and an update from a short step would carry that roughness into B and the intervals)
    let mut iterations = 0;
    while iterations < calibration.max_iterations && !small(&g) {
        iterations += 1;
        let step = &inv * DVector::from_column_slice(&g);
        let mut next: Vec<f64> = theta.iter().zip(step.iter()).map(|(t, s)| t - s).collect();
        clamp(&mut next);
        if next == theta {
            break; // at a bound, pushing outwards
        }
        theta = next;
        g = gap(&theta)?;
    }
    let converged = small(&g);
    let inflate = (1.0 + 1.0 / calibration.simulations as f64).sqrt();
    // covariance of the auxiliary world components, from the data fit's standard errors and
    // correlations
    let corr = &data_fit.identifiability.correlation;
    let sigma = DMatrix::from_fn(k, k, |a, b| {
        let (i, j) = (params[a].aux, params[b].aux);
        let c = if i == j { 1.0 } else { corr[i][j] };
        c * se_hat[a] * se_hat[b]
    });
    let cov = &inv * sigma * inv.transpose() * (inflate * inflate);
    let replicates: Vec<DVector<f64>> = data_fit
        .bootstrap_estimates
        .iter()
        .map(|r| {
            let d =
                DVector::from_iterator(k, params.iter().zip(&theta_hat).map(|(p, t)| r[p.aux] - t));
            DVector::from_column_slice(&theta) + &inv * d * inflate
        })
        .collect();
    let estimates = params
        .iter()
        .enumerate()
        .map(|(a, p)| {
            let interval = (replicates.len() >= 20).then(|| {
                let mut v: Vec<f64> = replicates.iter().map(|r| r[a]).collect();
                v.sort_by(f64::total_cmp);
                (
                    super::identify::percentile(&v, 0.025),
                    super::identify::percentile(&v, 0.975),
                )
            });
            Estimate {
                name: data_fit.estimates[p.aux].name.clone(),
                value: theta[a],
                start: theta_hat[a],
                std_error: Some(cov[(a, a)].sqrt()),
                interval_95: interval,
                determined: true,
                at_bound: false,
            }
        })
        .collect();
    Ok(Calibration {
        estimates,
        bias: (0..k).map(|a| theta_hat[a] + g[a] - theta[a]).collect(),
        binding_jacobian: (0..k)
            .map(|r| (0..k).map(|c| jac[(r, c)]).collect())
            .collect(),
        mismatch: g.iter().zip(&se_hat).map(|(g, s)| g / s).collect(),
        iterations,
        simulated_campaigns: campaigns,
        converged,
        uncalibrated: data_fit,
    })
}
