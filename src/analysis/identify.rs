//! Identification of the refined map's parameters from recorded impacts: the apparent motor inertia
//! (a shared torque-loop gain `K_T` with `B_θ = B_ρ (1 + K_T)⁻¹`, eq 5, or one `b_θ` per joint), the
//! friction coefficient μ and the restitution `e`, with 95 % intervals and an identifiability report.
//!
//! ## Method
//! Each impact `k` gives the state at the impact `(q_k, q̇⁻_k)` and the measured gross post-impact
//! velocity `q̇⁺_k` (Sec. IV: the detector and the cubic fit). The residuals are eq (17)'s signed errors
//! `r_kj = q̂̇⁺_kj(θ) − q̇⁺_kj` [°/s] of the refined map (eq 16, the paper's sliding law) for every joint of
//! every impact, and `θ` minimises `Σ r²` (Levenberg–Marquardt, bounded, from a start that does not
//! depend on the answer). The Jacobian `∂r/∂θ` comes from the map's analytic sensitivities
//! ([`crate::predictor::predict_with_sensitivity`]), tested against finite differences.
//!
//! * **Intervals**: a bootstrap over groups of impacts (resampled with replacement, refit from the
//!   estimate), the 2.5 and 97.5 percentiles; also the asymptotic standard error `σ̂ √((JᵀJ)⁻¹)ᵢᵢ`.
//!   A group is what shares systematic errors (a campaign's experiment type: one configuration and
//!   direction; [`ImpactSample::group`]); resampling single impacts would treat those errors as
//!   independent and give intervals too narrow for them.
//! * **Identifiability**: the singular values of the sensitivity matrix with each column scaled by
//!   its parameter's size, the directions of parameter space that the data do not determine (relative
//!   singular value below [`UNDETERMINED`]) or only poorly ([`POORLY_DETERMINED`]), and the parameter
//!   correlations (`corr(μ, K_T)` among them). A parameter with a component above 0.1 in an
//!   undetermined direction gets no interval: the report says it is not determined instead of
//!   answering.

use super::ImpactAnalysis;
use crate::predictor::{
    Contact, FrictionLaw, PredictError, PredictorData, PredictorSettings, predict_with_sensitivity,
};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Unit, Vector3};
use serde::Serialize;

/// Relative singular value below which a direction of parameter space is not determined by the data.
pub const UNDETERMINED: f64 = 1e-6;
/// Relative singular value below which a direction is only poorly determined.
pub const POORLY_DETERMINED: f64 = 1e-2;

/// One recorded impact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImpactSample {
    /// Where it came from (file, or campaign type and repetition).
    pub label: String,
    /// The group it belongs to for the bootstrap (e.g. its experiment type): impacts of one group share
    /// their configuration and direction, hence their systematic errors, so the bootstrap resamples
    /// whole groups. Every impact its own group: an empty string.
    pub group: String,
    /// Joint positions at the impact \[rad\].
    pub q: Vec<f64>,
    /// Ante-impact velocity [rad/s].
    pub qdot_minus: Vec<f64>,
    /// Measured gross post-impact velocity [rad/s] (Sec. IV's fit).
    pub qdot_plus: Vec<f64>,
    /// Unit surface normal, world frame.
    pub normal: [f64; 3],
}

impl ImpactSample {
    /// The sample of an analysed recording.
    pub fn from_analysis(label: impl Into<String>, a: &ImpactAnalysis, normal: [f64; 3]) -> Self {
        Self {
            label: label.into(),
            group: String::new(),
            q: a.q.clone(),
            qdot_minus: a.qdot_minus.clone(),
            qdot_plus: a.fitted_qdot_plus.clone(),
            normal,
        }
    }
}

/// What to identify.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParameterSet {
    /// One torque-loop gain `K_T` for every joint: `b_θ = b_ρ / (1 + K_T)` (eq 5).
    TorqueGain,
    /// One apparent motor inertia `b_θ` per joint.
    MotorInertiaPerJoint,
    /// The friction coefficient μ.
    Mu,
    /// Newton's restitution `e`.
    Restitution,
}

impl ParameterSet {
    /// Parse `kt`, `btheta-per-joint`, `mu` or `restitution`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "kt" => Some(Self::TorqueGain),
            "btheta-per-joint" | "btheta" => Some(Self::MotorInertiaPerJoint),
            "mu" => Some(Self::Mu),
            "restitution" | "e" => Some(Self::Restitution),
            _ => None,
        }
    }
}

/// Settings of an identification. `Default`: `K_T` and μ, from `K_T = 0` (`M + B_ρ`, the rigid-motor
/// hypothesis) and μ = 0.1, `e = 0`; μ = 0.3 and the robot file's `b_θ` when they are not identified;
/// 200 bootstrap resamples, seed 1. The starts are fixed, never taken from the robot file, so that a
/// recovery test cannot start at its answer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IdentifySettings {
    /// Parameters to identify.
    pub parameters: Vec<ParameterSet>,
    /// Start of `K_T` [-] (default 0: `B_θ = B_ρ`).
    pub start_torque_gain: f64,
    /// Start of each `b_θ` as a fraction of `b_ρ` (default 0.5).
    pub start_motor_inertia_fraction: f64,
    /// Start of μ (default 0.1).
    pub start_mu: f64,
    /// μ when it is not identified (default 0.3, the paper's).
    pub fixed_mu: f64,
    /// `e` when it is not identified, and its start (default 0, eq 14).
    pub fixed_restitution: f64,
    /// Bootstrap resamples (0: none).
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
}

impl Default for IdentifySettings {
    fn default() -> Self {
        Self {
            parameters: vec![ParameterSet::TorqueGain, ParameterSet::Mu],
            start_torque_gain: 0.0,
            start_motor_inertia_fraction: 0.5,
            start_mu: 0.1,
            fixed_mu: 0.3,
            fixed_restitution: 0.0,
            bootstrap: 200,
            seed: 1,
            max_iterations: 100,
        }
    }
}

/// One identified parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// Name: `K_T`, `b_theta[j]` (1-based joint), `mu` or `e`.
    pub name: String,
    /// The estimate.
    pub value: f64,
    /// The start of the fit.
    pub start: f64,
    /// Asymptotic standard error (`None` when not determined).
    pub std_error: Option<f64>,
    /// 95 % bootstrap interval (`None` when not determined or without bootstrap).
    pub interval_95: Option<(f64, f64)>,
    /// Whether the data determine it: no component above 0.1 in an undetermined direction, not at a
    /// bound, and the fit converged.
    pub determined: bool,
    /// Whether it ended at a bound of its range (`K_T ≥ 0`, `0 ≤ b_θ ≤ b_ρ`, `μ ≥ 0`, `0 ≤ e ≤ 1`).
    pub at_bound: bool,
}

/// What the data determine.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Identifiability {
    /// Singular values of the column-scaled sensitivity matrix, largest first [°/s].
    pub singular_values: Vec<f64>,
    /// Each divided by the largest.
    pub relative_singular_values: Vec<f64>,
    /// Directions not determined (relative singular value < [`UNDETERMINED`]): `(parameter, weight)`
    /// pairs of the unit direction in scaled parameters, weights above 0.1.
    pub undetermined: Vec<Vec<(String, f64)>>,
    /// Directions only poorly determined (relative singular value < [`POORLY_DETERMINED`]).
    pub poorly_determined: Vec<Vec<(String, f64)>>,
    /// Parameter correlation matrix (from `(JᵀJ)⁻¹`; NaN rows for undetermined parameters).
    pub correlation: Vec<Vec<f64>>,
    /// `corr(μ, K_T)` when both are identified.
    pub mu_torque_gain_correlation: Option<f64>,
    /// A sentence.
    pub verdict: String,
}

/// The result of an identification.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Identification {
    /// The parameters.
    pub estimates: Vec<Estimate>,
    /// Impacts used.
    pub impacts: usize,
    /// Root mean square of the residuals at the estimate [°/s].
    pub residual_rms_deg_s: f64,
    /// Per joint: root mean square over the impacts [°/s].
    pub residual_rms_per_joint_deg_s: Vec<f64>,
    /// Per joint: mean absolute error (eq 17) over the impacts [°/s].
    pub mean_abs_error_per_joint_deg_s: Vec<f64>,
    /// The same at the start [°/s] (how much the fit gained).
    pub start_residual_rms_deg_s: f64,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
    /// Identifiability report.
    pub identifiability: Identifiability,
    /// Bootstrap resamples that converged (of [`IdentifySettings::bootstrap`]).
    pub bootstrap_fits: usize,
    /// Groups of impacts the bootstrap resamples; below [`MIN_BOOTSTRAP_GROUPS`] it does not run.
    pub bootstrap_groups: usize,
    /// Whether the fit converged before [`IdentifySettings::max_iterations`].
    pub converged: bool,
    /// The estimate of each converged bootstrap resample (`bootstrap_fits` vectors, in the order of
    /// [`Identification::estimates`]); for intervals of functions of the parameters
    /// ([`super::identify_calibrated`]). Not serialised.
    #[serde(skip)]
    pub bootstrap_estimates: Vec<Vec<f64>>,
}

/// Errors of the identification.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// No impacts, or fewer residuals than parameters.
    #[error(
        "{impacts} impacts give {residuals} residuals for {parameters} parameters: record more impacts"
    )]
    TooFewImpacts {
        /// Impacts given.
        impacts: usize,
        /// Residuals.
        residuals: usize,
        /// Parameters.
        parameters: usize,
    },
    /// No parameter chosen, one twice, or `K_T` with per-joint `b_θ` (the same inertia twice).
    #[error("parameters: {0}")]
    BadParameters(String),
    /// An impact of the wrong size or with non-finite values.
    #[error("impact '{label}': {reason}")]
    BadImpact {
        /// Its label.
        label: String,
        /// What is wrong.
        reason: String,
    },
    /// A setting out of range.
    #[error("setting {setting} = {value}: {expected}")]
    BadSetting {
        /// The setting.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// A calibration failed ([`super::identify_calibrated`]): a simulated campaign, or a binding
    /// function that does not respond to the world parameters.
    #[error("calibration: {0}")]
    Calibration(String),
    /// The map failed at an impact.
    #[error("impact '{label}': {source}")]
    Predict {
        /// The impact.
        label: String,
        /// The map's error.
        source: PredictError,
    },
}

/// The scalar parameters of a [`ParameterSet`] list: names, lower and upper bounds, starts and scales.
struct Layout {
    names: Vec<String>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    start: Vec<f64>,
    scale: Vec<f64>,
    kt: Option<usize>,
    b: Option<usize>,
    mu: Option<usize>,
    e: Option<usize>,
}

fn layout(robot: &Robot, s: &IdentifySettings) -> Result<Layout, IdentifyError> {
    let mut l = Layout {
        names: Vec::new(),
        lower: Vec::new(),
        upper: Vec::new(),
        start: Vec::new(),
        scale: Vec::new(),
        kt: None,
        b: None,
        mu: None,
        e: None,
    };
    if s.parameters.is_empty() {
        return Err(IdentifyError::BadParameters("choose at least one".into()));
    }
    let b_rho = robot.actuators.b_rho();
    for (k, p) in s.parameters.iter().enumerate() {
        if s.parameters[..k].contains(p) {
            return Err(IdentifyError::BadParameters(format!("{p:?} given twice")));
        }
        let at = l.names.len();
        match p {
            ParameterSet::TorqueGain => {
                l.kt = Some(at);
                l.names.push("K_T".into());
                l.lower.push(-0.95);
                l.upper.push(1000.0);
                l.start.push(s.start_torque_gain);
                l.scale.push(1.0);
            }
            ParameterSet::MotorInertiaPerJoint => {
                l.b = Some(at);
                for (j, br) in b_rho.iter().enumerate() {
                    l.names.push(format!("b_theta[{}]", j + 1));
                    l.lower.push(0.0);
                    l.upper.push(100.0 * br.max(1e-6));
                    l.start.push(s.start_motor_inertia_fraction * br);
                    l.scale.push(br.max(1e-6));
                }
            }
            ParameterSet::Mu => {
                l.mu = Some(at);
                l.names.push("mu".into());
                l.lower.push(0.0);
                l.upper.push(2.0);
                l.start.push(s.start_mu);
                l.scale.push(0.1);
            }
            ParameterSet::Restitution => {
                l.e = Some(at);
                l.names.push("e".into());
                l.lower.push(0.0);
                l.upper.push(1.0);
                l.start.push(s.fixed_restitution);
                l.scale.push(0.1);
            }
        }
    }
    if l.kt.is_some() && l.b.is_some() {
        return Err(IdentifyError::BadParameters(
            "K_T and per-joint b_theta describe the same inertia: choose one".into(),
        ));
    }
    for (setting, value, ok) in [
        (
            "start_torque_gain",
            s.start_torque_gain,
            s.start_torque_gain > -0.95,
        ),
        ("start_mu", s.start_mu, s.start_mu >= 0.0),
        ("fixed_mu", s.fixed_mu, s.fixed_mu >= 0.0),
        (
            "fixed_restitution",
            s.fixed_restitution,
            (0.0..=1.0).contains(&s.fixed_restitution),
        ),
        (
            "start_motor_inertia_fraction",
            s.start_motor_inertia_fraction,
            s.start_motor_inertia_fraction >= 0.0,
        ),
    ] {
        if !(value.is_finite() && ok) {
            return Err(IdentifyError::BadSetting {
                setting,
                value,
                expected: "out of range (K_T > -0.95, mu >= 0, e in [0, 1], fractions >= 0)",
            });
        }
    }
    Ok(l)
}

/// The problem: robot, impacts, layout, fixed values.
struct Problem<'a> {
    robot: &'a Robot,
    impacts: &'a [ImpactSample],
    contacts: Vec<Contact>,
    layout: Layout,
    fixed_mu: f64,
    fixed_e: f64,
}

impl Problem<'_> {
    fn n(&self) -> usize {
        self.robot.model.nv()
    }

    /// Residuals [°/s] (impact-major, joint-minor) and their Jacobian at `theta`, over `which` impacts.
    fn evaluate(
        &self,
        data: &mut PredictorData,
        theta: &[f64],
        which: &[usize],
        with_jacobian: bool,
    ) -> Result<(DVector<f64>, DMatrix<f64>), IdentifyError> {
        let n = self.n();
        let l = &self.layout;
        let p = theta.len();
        let b_rho = self.robot.actuators.b_rho();
        let b = match (l.kt, l.b) {
            (Some(k), _) => b_rho.map(|br| br / (1.0 + theta[k])),
            (_, Some(k)) => DVector::from_column_slice(&theta[k..k + n]),
            _ => self.robot.actuators.b_theta(),
        };
        let settings = PredictorSettings {
            mu: l.mu.map_or(self.fixed_mu, |k| theta[k]),
            restitution: l.e.map_or(self.fixed_e, |k| theta[k]),
            friction_law: FrictionLaw::PaperSliding,
            ..Default::default()
        };
        let mut r = DVector::zeros(which.len() * n);
        let mut jac = DMatrix::zeros(if with_jacobian { which.len() * n } else { 0 }, p);
        for (row, &k) in which.iter().enumerate() {
            let imp = &self.impacts[k];
            let q = DVector::from_column_slice(&imp.q);
            let qd = DVector::from_column_slice(&imp.qdot_minus);
            let s = predict_with_sensitivity(
                &self.robot.model,
                data,
                &q,
                &qd,
                &self.contacts[k],
                &settings,
                &b,
            )
            .map_err(|source| IdentifyError::Predict {
                label: imp.label.clone(),
                source,
            })?;
            for j in 0..n {
                r[row * n + j] = (s.qdot_plus[j] - imp.qdot_plus[j]).to_degrees();
            }
            if !with_jacobian {
                continue;
            }
            for j in 0..n {
                let i = row * n + j;
                if let Some(c) = l.kt {
                    let d: f64 = (0..n)
                        .map(|m| s.d_motor_inertia[(j, m)] * (-b_rho[m] / (1.0 + theta[c]).powi(2)))
                        .sum();
                    jac[(i, c)] = d.to_degrees();
                }
                if let Some(c) = l.b {
                    for m in 0..n {
                        jac[(i, c + m)] = s.d_motor_inertia[(j, m)].to_degrees();
                    }
                }
                if let Some(c) = l.mu {
                    jac[(i, c)] = s.d_mu[j].to_degrees();
                }
                if let Some(c) = l.e {
                    jac[(i, c)] = s.d_restitution[j].to_degrees();
                }
            }
        }
        Ok((r, jac))
    }

    /// Bounded Levenberg–Marquardt from `start` over `which`: the estimate, the iterations taken and
    /// whether it converged (no step lowers the cost, or the last gained less than 1e-12 of it)
    /// rather than stopping at `max_iterations`.
    fn fit(
        &self,
        data: &mut PredictorData,
        start: &[f64],
        which: &[usize],
        max_iterations: usize,
    ) -> Result<(Vec<f64>, usize, bool), IdentifyError> {
        let l = &self.layout;
        let p = start.len();
        let mut theta = start.to_vec();
        let (mut r, mut jac) = self.evaluate(data, &theta, which, true)?;
        let mut cost = r.norm_squared();
        let mut lambda = 1e-3;
        let mut it = 0;
        let mut converged = false;
        while it < max_iterations {
            it += 1;
            let jtj = jac.transpose() * &jac;
            let g = jac.transpose() * &r;
            let mut improved = false;
            for _ in 0..30 {
                let mut a = jtj.clone();
                for i in 0..p {
                    a[(i, i)] += lambda * jtj[(i, i)].max(1e-12 * jtj.diagonal().max().max(1e-300));
                }
                let eps = 1e-12 * a.norm().max(1e-300);
                let Ok(step) = a.svd(true, true).solve(&(-&g), eps) else {
                    break;
                };
                let cand: Vec<f64> = (0..p)
                    .map(|i| (theta[i] + step[i]).clamp(l.lower[i], l.upper[i]))
                    .collect();
                match self.evaluate(data, &cand, which, false) {
                    Ok((rc, _)) if rc.norm_squared() < cost => {
                        theta = cand;
                        lambda = (lambda / 3.0).max(1e-12);
                        improved = true;
                        break;
                    }
                    _ => lambda *= 4.0,
                }
            }
            if !improved {
                converged = true;
                break;
            }
            let (rn, jn) = self.evaluate(data, &theta, which, true)?;
            let new_cost = rn.norm_squared();
            let gain = cost - new_cost;
            r = rn;
            jac = jn;
            cost = new_cost;
            if gain <= 1e-12 * cost.max(1e-300) {
                converged = true;
                break;
            }
        }
        Ok((theta, it, converged))
    }
}

/// Fewest groups of impacts from which the bootstrap gives an interval: with fewer the resamples
/// repeat a handful of data sets (one group gives one, and a zero-width "interval").
pub const MIN_BOOTSTRAP_GROUPS: usize = 5;

/// Most bootstrap resamples ([`IdentifySettings::bootstrap`]): each is a fit (about 1 ms to 1 s).
pub const MAX_BOOTSTRAP: usize = 100_000;

/// SplitMix64, for the bootstrap's resampling.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

pub(super) fn percentile(sorted: &[f64], p: f64) -> f64 {
    let x = p * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// Identify the chosen parameters of the refined map from `impacts` on `robot` (module docs).
pub fn identify(
    robot: &Robot,
    impacts: &[ImpactSample],
    settings: &IdentifySettings,
) -> Result<Identification, IdentifyError> {
    let n = robot.model.nv();
    if settings.bootstrap > MAX_BOOTSTRAP {
        return Err(IdentifyError::BadSetting {
            setting: "bootstrap",
            value: settings.bootstrap as f64,
            expected: "at most MAX_BOOTSTRAP = 100000 resamples",
        });
    }
    let layout = layout(robot, settings)?;
    let p = layout.names.len();
    if impacts.is_empty() || impacts.len() * n <= p {
        return Err(IdentifyError::TooFewImpacts {
            impacts: impacts.len(),
            residuals: impacts.len() * n,
            parameters: p,
        });
    }
    let mut contacts = Vec::with_capacity(impacts.len());
    for imp in impacts {
        let bad = |reason: String| IdentifyError::BadImpact {
            label: imp.label.clone(),
            reason,
        };
        for (what, v) in [
            ("q", &imp.q),
            ("qdot_minus", &imp.qdot_minus),
            ("qdot_plus", &imp.qdot_plus),
        ] {
            if v.len() != n {
                return Err(bad(format!(
                    "{what} has {} entries, the robot has {n} joints",
                    v.len()
                )));
            }
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(bad(format!("{what}[{j}] is not finite")));
            }
        }
        let nv = Vector3::from(imp.normal);
        if !(nv.iter().all(|x| x.is_finite()) && nv.norm() > 1e-12) {
            return Err(bad(format!(
                "normal {:?} is not a finite non-zero vector",
                imp.normal
            )));
        }
        contacts.push(Contact::end_effector(robot, Unit::new_normalize(nv)));
    }
    let problem = Problem {
        robot,
        impacts,
        contacts,
        fixed_mu: settings.fixed_mu,
        fixed_e: settings.fixed_restitution,
        layout,
    };
    let mut data = PredictorData::new(robot).map_err(|source| IdentifyError::Predict {
        label: robot.name.clone(),
        source,
    })?;
    let all: Vec<usize> = (0..impacts.len()).collect();
    let start = problem.layout.start.clone();
    let (r0, _) = problem.evaluate(&mut data, &start, &all, false)?;
    let (theta, iterations, converged) =
        problem.fit(&mut data, &start, &all, settings.max_iterations)?;
    let (r, jac) = problem.evaluate(&mut data, &theta, &all, true)?;
    let m = r.len();

    // identifiability: SVD of the column-scaled Jacobian
    let scale: Vec<f64> = (0..p)
        .map(|i| theta[i].abs().max(problem.layout.scale[i]))
        .collect();
    let mut js = jac.clone();
    for (i, s) in scale.iter().enumerate() {
        js.column_mut(i).scale_mut(*s);
    }
    let svd = js.clone().svd(false, true);
    let v_t = svd.v_t.clone().expect("requested");
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let smax = svd.singular_values.max().max(1e-300);
    let names = &problem.layout.names;
    let direction = |k: usize| -> Vec<(String, f64)> {
        let row = v_t.row(k);
        let sign = if row
            .iter()
            .fold(0.0f64, |a, x| if x.abs() > a.abs() { *x } else { a })
            < 0.0
        {
            -1.0
        } else {
            1.0
        };
        (0..p)
            .filter(|&i| row[i].abs() > 0.1)
            .map(|i| (names[i].clone(), sign * row[i]))
            .collect()
    };
    let mut undetermined = Vec::new();
    let mut poorly = Vec::new();
    let mut undetermined_param = vec![false; p];
    for &k in &order {
        let rel = svd.singular_values[k] / smax;
        if rel < UNDETERMINED {
            for i in 0..p {
                if v_t[(k, i)].abs() > 0.1 {
                    undetermined_param[i] = true;
                }
            }
            undetermined.push(direction(k));
        } else if rel < POORLY_DETERMINED {
            poorly.push(direction(k));
        }
    }
    // covariance on the determined subspace (pseudo-inverse of JᵀJ in scaled parameters)
    let dof = (m - p).max(1) as f64;
    let sigma2 = r.norm_squared() / dof;
    let mut cov_scaled = DMatrix::zeros(p, p);
    for k in 0..p {
        let s = svd.singular_values[k];
        if s / smax >= UNDETERMINED {
            let v = v_t.row(k).transpose();
            cov_scaled += (&v * v.transpose()) * (sigma2 / (s * s));
        }
    }
    let cov = DMatrix::from_fn(p, p, |i, j| cov_scaled[(i, j)] * scale[i] * scale[j]);
    let correlation: Vec<Vec<f64>> = (0..p)
        .map(|i| {
            (0..p)
                .map(|j| {
                    if undetermined_param[i] || undetermined_param[j] {
                        f64::NAN
                    } else {
                        cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt()
                    }
                })
                .collect()
        })
        .collect();
    let mu_kt = match (problem.layout.mu, problem.layout.kt) {
        (Some(a), Some(b)) if !undetermined_param[a] && !undetermined_param[b] => {
            Some(correlation[a][b])
        }
        _ => None,
    };

    // bootstrap over impacts
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); p];
    let mut replicates: Vec<Vec<f64>> = Vec::new();
    let mut rng = Rng(settings.seed ^ 0x5DEECE66D);
    let mut fits = 0;
    // groups: impacts with the same non-empty group name together, the others alone
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut names_seen: Vec<&str> = Vec::new();
    for (k, imp) in impacts.iter().enumerate() {
        match names_seen
            .iter()
            .position(|g| !imp.group.is_empty() && *g == imp.group)
        {
            Some(i) => groups[i].push(k),
            None => {
                names_seen.push(if imp.group.is_empty() { "" } else { &imp.group });
                groups.push(vec![k]);
            }
        }
    }
    // with fewer groups the resamples repeat a handful of data sets: no interval, and say so
    let resample = groups.len() >= MIN_BOOTSTRAP_GROUPS;
    for _ in 0..if resample { settings.bootstrap } else { 0 } {
        let which: Vec<usize> = (0..groups.len())
            .flat_map(|_| groups[rng.below(groups.len())].iter().copied())
            .collect();
        if which.len() * n <= p {
            continue;
        }
        if let Ok((t, _, _)) = problem.fit(&mut data, &theta, &which, 30) {
            fits += 1;
            for i in 0..p {
                samples[i].push(t[i]);
            }
            replicates.push(t);
        }
    }
    let l = &problem.layout;
    let at_bound: Vec<bool> = (0..p)
        .map(|i| {
            let tol = 1e-9 * l.scale[i].max(theta[i].abs());
            theta[i] - l.lower[i] <= tol || l.upper[i] - theta[i] <= tol
        })
        .collect();
    let estimates: Vec<Estimate> = (0..p)
        .map(|i| {
            // a value held by its bound, or by a fit that did not converge, is not what the data say
            let determined = !undetermined_param[i] && !at_bound[i] && converged;
            let interval = if determined && samples[i].len() >= 20 {
                let mut s = samples[i].clone();
                s.sort_by(f64::total_cmp);
                Some((percentile(&s, 0.025), percentile(&s, 0.975)))
            } else {
                None
            };
            Estimate {
                name: names[i].clone(),
                value: theta[i],
                start: start[i],
                std_error: determined.then(|| cov[(i, i)].sqrt()),
                interval_95: interval,
                determined,
                at_bound: at_bound[i],
            }
        })
        .collect();
    let count = impacts.len() as f64;
    let rms_joint: Vec<f64> = (0..n)
        .map(|j| {
            ((0..impacts.len())
                .map(|k| r[k * n + j].powi(2))
                .sum::<f64>()
                / count)
                .sqrt()
        })
        .collect();
    let mae_joint: Vec<f64> = (0..n)
        .map(|j| (0..impacts.len()).map(|k| r[k * n + j].abs()).sum::<f64>() / count)
        .collect();
    let bounded: Vec<String> = (0..p)
        .filter(|&i| at_bound[i])
        .map(|i| format!("{} = {}", names[i], theta[i]))
        .collect();
    let not_identifiable = (!undetermined.is_empty()).then(|| {
        format!(
            "NOT IDENTIFIABLE: {} direction(s) of the parameters are not determined by these impacts ({}); record impacts that move the joints and directions involved",
            undetermined.len(),
            undetermined
                .iter()
                .map(|d| d
                    .iter()
                    .map(|(n, w)| format!("{w:+.2} {n}"))
                    .collect::<Vec<_>>()
                    .join(" "))
                .collect::<Vec<_>>()
                .join("; ")
        )
    });
    let at_a_bound = (!bounded.is_empty()).then(|| {
        format!(
            "AT A BOUND: {} (the data push it past its physical range; it is not determined)",
            bounded.join(", ")
        )
    });
    let mut verdict = if !converged {
        format!(
            "NOT CONVERGED: the fit stopped at its iteration cap ({}); no parameter is reported as determined",
            settings.max_iterations
        )
    } else if let Some(v) = not_identifiable.clone().or(at_a_bound.clone()) {
        v
    } else if !poorly.is_empty() {
        format!(
            "POORLY SEPARATED: every parameter is determined, but {} combination(s) only weakly (relative singular value < {POORLY_DETERMINED}); the intervals show how weakly",
            poorly.len()
        )
    } else {
        "identifiable: every parameter is determined by these impacts".to_string()
    };
    // the other findings, after the first
    for extra in [not_identifiable, at_a_bound].into_iter().flatten() {
        if !verdict.starts_with(&extra) {
            verdict += "; ";
            verdict += &extra;
        }
    }
    if settings.bootstrap > 0 && !resample {
        verdict += &format!(
            "; no bootstrap interval: {} group(s) of impacts, at least {MIN_BOOTSTRAP_GROUPS} needed",
            groups.len()
        );
    }
    Ok(Identification {
        estimates,
        impacts: impacts.len(),
        residual_rms_deg_s: (r.norm_squared() / m as f64).sqrt(),
        residual_rms_per_joint_deg_s: rms_joint,
        mean_abs_error_per_joint_deg_s: mae_joint,
        start_residual_rms_deg_s: (r0.norm_squared() / m as f64).sqrt(),
        iterations,
        identifiability: Identifiability {
            singular_values: order.iter().map(|&k| svd.singular_values[k]).collect(),
            relative_singular_values: order
                .iter()
                .map(|&k| svd.singular_values[k] / smax)
                .collect(),
            undetermined,
            poorly_determined: poorly,
            correlation,
            mu_torque_gain_correlation: mu_kt,
            verdict,
        },
        bootstrap_fits: fits,
        bootstrap_groups: groups.len(),
        converged,
        bootstrap_estimates: replicates,
    })
}

/// A profile: `(parameter value, rms residual [°/s])` pairs.
pub type Profile = Vec<(f64, f64)>;

/// The root-mean-square residual [°/s] over a grid of `K_T` values with μ re-fitted at each (a
/// profile), and over a grid of μ with `K_T` re-fitted: `(value, rms)` pairs, for a profile plot.
pub fn profiles(
    robot: &Robot,
    impacts: &[ImpactSample],
    torque_gains: &[f64],
    mus: &[f64],
) -> Result<(Profile, Profile), IdentifyError> {
    let mut out = (Vec::new(), Vec::new());
    for (one, grid, other) in [
        (ParameterSet::TorqueGain, torque_gains, ParameterSet::Mu),
        (ParameterSet::Mu, mus, ParameterSet::TorqueGain),
    ] {
        for &x in grid {
            let mut s = IdentifySettings {
                parameters: vec![other],
                bootstrap: 0,
                ..Default::default()
            };
            // fix the profiled parameter at x through the settings of the other
            let fixed_robot;
            let robot_at: &Robot = if one == ParameterSet::TorqueGain {
                let mut r = robot.clone();
                for a in &mut r.actuators.joints {
                    a.torque_gain = x;
                    a.apparent_inertia = a.motor_inertia / (1.0 + x);
                }
                fixed_robot = r;
                &fixed_robot
            } else {
                s.fixed_mu = x;
                robot
            };
            if one == ParameterSet::TorqueGain {
                s.parameters = vec![ParameterSet::Mu];
            }
            let id = identify(robot_at, impacts, &s)?;
            let target = if one == ParameterSet::TorqueGain {
                &mut out.0
            } else {
                &mut out.1
            };
            target.push((x, id.residual_rms_deg_s));
        }
    }
    Ok(out)
}
