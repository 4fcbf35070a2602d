//! Section IV from Python: the analysis of a recorded impact (detector, ante-impact velocity, the
//! fitted gross post-impact velocity, the eq (17) errors) and the simulated campaign of Tables III/IV.

use crate::convert::{Floats, not_found, to_py, value_error, vector3};
use crate::robot::PyRobot;
use impact_map::Robot;
use impact_map::analysis::{self, AnalysisSettings, ImpactAnalysis, JointRecording};
use impact_map::campaign::{
    self as core_campaign, CampaignSettings, SimulatedModel, TypeSummary, WorldVariation,
};
use nalgebra::{Unit, Vector3};
use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

fn robot_or_panda(robot: Option<&Bound<'_, PyRobot>>) -> PyResult<Robot> {
    match robot {
        Some(r) => Ok(r.get().robot.clone()),
        None => impact_map::assets::panda().map_err(value_error),
    }
}

fn unit_normal(normal: Option<&Bound<'_, PyAny>>) -> PyResult<Unit<Vector3<f64>>> {
    let n = match normal {
        None => Vector3::z(),
        Some(n) => Vector3::from(vector3(n, "normal")?),
    };
    if !(n.iter().all(|x| x.is_finite()) && n.norm() > 1e-12 && n.norm().is_finite()) {
        return Err(value_error("normal: give three numbers, not all zero"));
    }
    Ok(Unit::new_normalize(n))
}

fn mus_of(mu: Vec<f64>) -> PyResult<Vec<f64>> {
    if mu.is_empty() {
        return Err(value_error("mu: give at least one friction coefficient"));
    }
    Ok(mu)
}

/// A (N, nv) channel as per-joint columns.
fn columns(obj: &Bound<'_, PyAny>, name: &str, samples: usize) -> PyResult<Vec<Vec<f64>>> {
    let f = Floats::extract(obj, name)?;
    if f.shape.len() != 2 || f.shape[0] != samples {
        return Err(value_error(format!(
            "{name}: expected shape (N, nv) with N = {samples} samples (as many as t), got {:?}",
            f.shape
        )));
    }
    let n = f.shape[1];
    Ok((0..n)
        .map(|j| (0..samples).map(|i| f.data[i * n + j]).collect())
        .collect())
}

fn analysis_dict<'py>(py: Python<'py>, a: &ImpactAnalysis) -> PyResult<Bound<'py, PyDict>> {
    let d = to_py(py, a)?.into_bound(py).cast_into::<PyDict>()?;
    // the per-variant errors also as one (variants, nv) array, rows in `variants` order
    let variants: Vec<String> = a
        .predictions
        .iter()
        .map(|p| format!("{} mu={}", p.inertia.name(), p.mu))
        .collect();
    let n = a.qdot_minus.len();
    let errors = Array2::from_shape_fn((a.predictions.len(), n), |(i, j)| {
        a.predictions[i].abs_error_deg_s[j]
    });
    d.set_item("variants", variants)?;
    d.set_item("abs_error_deg_s", PyArray2::from_owned_array(py, errors))?;
    Ok(d)
}

fn run_analysis<'py>(
    py: Python<'py>,
    rec: JointRecording,
    robot: Option<&Bound<'py, PyRobot>>,
    normal: Option<&Bound<'py, PyAny>>,
    mu: Vec<f64>,
    label: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let robot = robot_or_panda(robot)?;
    let normal = unit_normal(normal)?;
    let mus = mus_of(mu)?;
    let a = py
        .detach(|| analysis::analyze(&rec, &robot, &normal, &mus, &AnalysisSettings::default()))
        .map_err(|e| value_error(format!("{label}: {e}")))?;
    analysis_dict(py, &a)
}

/// Analyse one recorded impact as in Sec. IV: detect the impact, take the ante-impact velocity,
/// fit the gross (virtual rigid-body) post-impact velocity, and predict it with every inertia
/// variant for each friction coefficient in `mu`, with the per-joint errors of eq (17) [deg/s].
///
/// `t` (N,) [s], uniform; `q` (N, nv) [rad]; optional measured `qdot` (N, nv) [rad/s] and `tau`
/// (N, nv) [N m]. `robot` defaults to the Panda, `normal` to +z. Returns a dict: impact_index,
/// impact_time, q, qdot_minus, ante_method, fitted_qdot_plus, nls_qdot_plus, nls_note,
/// predictions (one dict per variant), variants and abs_error_deg_s (variants, nv).
#[pyfunction]
#[pyo3(signature = (t, q, qdot = None, tau = None, robot = None, normal = None, mu = vec![0.3, 0.0]))]
#[allow(clippy::too_many_arguments)]
pub fn analyze<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    qdot: Option<&Bound<'py, PyAny>>,
    tau: Option<&Bound<'py, PyAny>>,
    robot: Option<&Bound<'py, PyRobot>>,
    normal: Option<&Bound<'py, PyAny>>,
    mu: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = Floats::vector(t, "t")?;
    let samples = t.len();
    let q = columns(q, "q", samples)?;
    let qdot = qdot.map(|x| columns(x, "qdot", samples)).transpose()?;
    let tau = tau.map(|x| columns(x, "tau", samples)).transpose()?;
    let label = "<arrays>";
    let rec = JointRecording::from_arrays(t.as_slice().to_vec(), q, qdot, tau, Path::new(label))
        .map_err(value_error)?;
    run_analysis(py, rec, robot, normal, mu, label)
}

/// `analyze` on a recording file (CSV with columns t, q1..qn, optional dq1..dqn, tau1..taun), as
/// `impact-map analyze FILE`.
#[pyfunction]
#[pyo3(signature = (path, robot = None, normal = None, mu = vec![0.3, 0.0]))]
pub fn analyze_csv<'py>(
    py: Python<'py>,
    path: PathBuf,
    robot: Option<&Bound<'py, PyRobot>>,
    normal: Option<&Bound<'py, PyAny>>,
    mu: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    if !path.exists() {
        return Err(not_found(format!(
            "{}: cannot read: No such file or directory",
            path.display()
        )));
    }
    let rec = JointRecording::from_csv_file(&path).map_err(value_error)?;
    run_analysis(py, rec, robot, normal, mu, &path.display().to_string())
}

/// Stack one per-type vector field into a (types, nv) array.
fn stack<'py>(py: Python<'py>, rows: &[&Vec<f64>]) -> Bound<'py, PyArray2<f64>> {
    let n = rows.first().map_or(0, |r| r.len());
    PyArray2::from_owned_array(
        py,
        Array2::from_shape_fn((rows.len(), n), |(i, j)| rows[i][j]),
    )
}

/// Run the simulated campaign of Sec. IV (the paper's ten experiment types of Table II, `reps`
/// repetitions each, per-repetition variations and sensor noise from `seed`) and return its tables
/// beside the paper's Tables III/IV.
///
/// Returns a dict: `types` (T,); `repetitions` (T,); `qdot_minus_deg_s`, `gross_qdot_plus_deg_s`
/// (T, 7) [deg/s]; `error_deg_s` {'theta_mu03', 'rho_mu03', 'theta_mu0'} -> (T, 7) mean |error| of
/// eq (17); `paper` the same fields from the paper (NaN where it prints none); `summaries` (the
/// per-type dicts of `summary.json`); `failed_runs`.
/// `plate_mu`, `kt_factor` and `b_rho_factor` change the simulated world only (the predictions keep
/// mu = 0.3 / 0 and the robot file's K_T and b_rho); `model` = 'flexible' (Model A) or 'rigid'
/// (model 8 with M + B_theta and the impact map).
#[pyfunction]
#[pyo3(signature = (types = None, reps = 5, seed = 1, plate_mu = None, kt_factor = 1.0, b_rho_factor = 1.0, model = "flexible"))]
#[allow(clippy::too_many_arguments)]
pub fn campaign<'py>(
    py: Python<'py>,
    types: Option<Vec<u32>>,
    reps: usize,
    seed: u64,
    plate_mu: Option<f64>,
    kt_factor: f64,
    b_rho_factor: f64,
    model: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let settings = CampaignSettings {
        types: types.unwrap_or_else(|| (1..=10).collect()),
        reps,
        seed,
        world: WorldVariation {
            plate_mu,
            torque_gain: None,
            torque_gain_factor: kt_factor,
            motor_inertia_factor: b_rho_factor,
            model: match model {
                "flexible" => SimulatedModel::Flexible,
                "rigid" => SimulatedModel::Rigid,
                other => {
                    return Err(value_error(format!(
                        "model {other:?}: expected 'flexible' (Model A) or 'rigid' (model 8)"
                    )));
                }
            },
        },
    };
    settings
        .validate()
        .map_err(|e| value_error(format!("types/reps/world: {e}")))?;
    let result = py.detach(|| core_campaign::run_shard(&settings, 1, 1, &|| {}));
    let types = core_campaign::experiment_types(&result);
    let summaries: Vec<TypeSummary> =
        core_campaign::type_summaries(&types, &impact_map::assets::paper_tables());
    let failed = result.failed_runs();
    let d = PyDict::new(py);
    d.set_item(
        "types",
        summaries
            .iter()
            .map(|s| s.experiment_type)
            .collect::<Vec<u32>>(),
    )?;
    d.set_item(
        "repetitions",
        summaries
            .iter()
            .map(|s| s.repetitions)
            .collect::<Vec<usize>>(),
    )?;
    let ours = |f: &dyn Fn(&TypeSummary) -> &Vec<f64>| -> Vec<&Vec<f64>> {
        summaries.iter().map(f).collect()
    };
    d.set_item("q_impact_rad", stack(py, &ours(&|s| &s.q_impact_rad)))?;
    d.set_item(
        "qdot_minus_deg_s",
        stack(py, &ours(&|s| &s.qdot_minus_deg_s)),
    )?;
    d.set_item(
        "gross_qdot_plus_deg_s",
        stack(py, &ours(&|s| &s.gross_qdot_plus_deg_s)),
    )?;
    let errors = PyDict::new(py);
    errors.set_item(
        "theta_mu03",
        stack(py, &ours(&|s| &s.error_deg_s.theta_mu03)),
    )?;
    errors.set_item("rho_mu03", stack(py, &ours(&|s| &s.error_deg_s.rho_mu03)))?;
    errors.set_item("theta_mu0", stack(py, &ours(&|s| &s.error_deg_s.theta_mu0)))?;
    d.set_item("error_deg_s", errors)?;
    // the paper's numbers in the same layout (NaN rows for types it does not print)
    let nan = vec![f64::NAN; 7];
    let paper = |f: &dyn Fn(&core_campaign::PaperType) -> &Vec<f64>| -> Vec<&Vec<f64>> {
        summaries
            .iter()
            .map(|s| s.paper.as_ref().map_or(&nan, f))
            .collect()
    };
    let p = PyDict::new(py);
    p.set_item(
        "qdot_minus_deg_s",
        stack(py, &paper(&|t| &t.qdot_minus_deg_s)),
    )?;
    p.set_item(
        "gross_qdot_plus_deg_s",
        stack(py, &paper(&|t| &t.gross_qdot_plus_deg_s)),
    )?;
    let pe = PyDict::new(py);
    pe.set_item(
        "theta_mu03",
        stack(py, &paper(&|t| &t.error_deg_s.theta_mu03)),
    )?;
    pe.set_item("rho_mu03", stack(py, &paper(&|t| &t.error_deg_s.rho_mu03)))?;
    pe.set_item(
        "theta_mu0",
        stack(py, &paper(&|t| &t.error_deg_s.theta_mu0)),
    )?;
    p.set_item("error_deg_s", pe)?;
    d.set_item("paper", p)?;
    d.set_item("summaries", to_py(py, &summaries)?)?;
    d.set_item(
        "paper_findings",
        to_py(py, &core_campaign::paper_findings(&summaries))?,
    )?;
    // the analysed impacts, one per row, for `identify(**c["impacts"])`
    let samples = core_campaign::impact_samples(&result).map_err(value_error)?;
    let impacts = PyDict::new(py);
    let rows = |f: &dyn Fn(&impact_map::analysis::ImpactSample) -> &Vec<f64>| -> Vec<&Vec<f64>> {
        samples.iter().map(f).collect()
    };
    impacts.set_item("q", stack(py, &rows(&|s| &s.q)))?;
    impacts.set_item("qdot_minus", stack(py, &rows(&|s| &s.qdot_minus)))?;
    impacts.set_item("qdot_plus", stack(py, &rows(&|s| &s.qdot_plus)))?;
    impacts.set_item(
        "groups",
        samples.iter().map(|s| s.group.clone()).collect::<Vec<_>>(),
    )?;
    d.set_item("impacts", impacts)?;
    d.set_item(
        "impact_labels",
        samples.iter().map(|s| s.label.clone()).collect::<Vec<_>>(),
    )?;
    d.set_item("failed_runs", failed)?;
    d.set_item("seed", seed)?;
    Ok(d)
}

/// Identify the refined map's parameters from recorded impacts (least squares on the eq (17)
/// errors, analytic sensitivities, bootstrap 95 % intervals, identifiability report).
///
/// `q`, `qdot_minus`, `qdot_plus`: (K, nv) arrays, one impact per row (the state at the impact and
/// the measured gross post-impact velocity, e.g. `analyze(...)["fitted_qdot_plus"]`, or a campaign's
/// `impacts`). `params`: any of 'kt' (one K_T, b_theta = b_rho / (1 + K_T), eq 5),
/// 'btheta-per-joint', 'mu', 'restitution'. `groups`: one label per impact; the bootstrap resamples
/// whole groups (impacts that share a configuration and direction, e.g. an experiment type, share
/// their systematic errors). Returns the report as a dict: estimates (name, value,
/// std_error, interval_95, determined), residuals, identifiability (singular values, undetermined
/// directions, correlation, verdict).
///
/// `calibrate='flexible'` (Model A) or `'rigid'` (model 8): calibrate by simulation (indirect
/// inference, `analysis::identify_calibrated`): the campaign's experiments `types` × `reps` are
/// simulated with candidate world K_T and mu (`simulations` campaigns per evaluation) until the map's
/// fit of them matches the data's; `types` and `reps` default to the groups named 'type N' (a
/// campaign's impacts). The dict then has `calibration`: the world's estimates, the bias removed, the
/// binding Jacobian, iterations, simulated campaigns, converged. Simulation `s` has seed
/// `calibration_seed + s` (default `campaign::CALIBRATION_SEED`).
#[pyfunction]
#[pyo3(signature = (q, qdot_minus, qdot_plus, robot = None, params = vec!["kt".to_string(), "mu".to_string()], normal = None, bootstrap = 200, seed = 1, groups = None, calibrate = None, types = None, reps = None, simulations = 3, calibration_seed = impact_map::campaign::CALIBRATION_SEED))]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    qdot_minus: &Bound<'py, PyAny>,
    qdot_plus: &Bound<'py, PyAny>,
    robot: Option<&Bound<'py, PyRobot>>,
    params: Vec<String>,
    normal: Option<&Bound<'py, PyAny>>,
    bootstrap: usize,
    seed: u64,
    groups: Option<Vec<String>>,
    calibrate: Option<String>,
    types: Option<Vec<u32>>,
    reps: Option<usize>,
    simulations: usize,
    calibration_seed: u64,
) -> PyResult<Py<PyAny>> {
    use impact_map::analysis::{IdentifySettings, ImpactSample, ParameterSet};
    let robot = robot_or_panda(robot)?;
    let normal = unit_normal(normal)?;
    let rows = |obj: &Bound<'py, PyAny>, name: &str| -> PyResult<(usize, usize, Vec<f64>)> {
        let f = Floats::extract(obj, name)?;
        if f.shape.len() != 2 {
            return Err(value_error(format!(
                "{name}: expected shape (K, nv), one impact per row, got {:?}",
                f.shape
            )));
        }
        Ok((f.shape[0], f.shape[1], f.data))
    };
    let (k, n, qa) = rows(q, "q")?;
    let (k2, n2, qm) = rows(qdot_minus, "qdot_minus")?;
    let (k3, n3, qp) = rows(qdot_plus, "qdot_plus")?;
    if (k, n) != (k2, n2) || (k, n) != (k3, n3) {
        return Err(value_error(format!(
            "q, qdot_minus and qdot_plus must have one shape, got ({k}, {n}), ({k2}, {n2}), ({k3}, {n3})"
        )));
    }
    if let Some(g) = &groups
        && g.len() != k
    {
        return Err(value_error(format!(
            "groups: {} labels for {k} impacts",
            g.len()
        )));
    }
    let mut parameters = Vec::new();
    for p in &params {
        parameters.push(ParameterSet::parse(p).ok_or_else(|| {
            value_error(format!(
                "params: {p:?} is not one of kt, btheta-per-joint, mu, restitution"
            ))
        })?);
    }
    let samples: Vec<ImpactSample> = (0..k)
        .map(|i| ImpactSample {
            label: format!("row {i}"),
            group: groups.as_ref().map_or(String::new(), |g| g[i].clone()),
            q: qa[i * n..(i + 1) * n].to_vec(),
            qdot_minus: qm[i * n..(i + 1) * n].to_vec(),
            qdot_plus: qp[i * n..(i + 1) * n].to_vec(),
            normal: [normal.x, normal.y, normal.z],
        })
        .collect();
    let settings = IdentifySettings {
        parameters,
        bootstrap,
        seed,
        ..Default::default()
    };
    let Some(model) = calibrate else {
        let id = py
            .detach(|| impact_map::analysis::identify(&robot, &samples, &settings))
            .map_err(value_error)?;
        return to_py(py, &id);
    };
    let model = match model.as_str() {
        "flexible" => SimulatedModel::Flexible,
        "rigid" => SimulatedModel::Rigid,
        other => {
            return Err(value_error(format!(
                "calibrate: {other:?} is not 'flexible' or 'rigid'"
            )));
        }
    };
    // the experiments: given, or the campaign's groups 'type N'
    let mut counts: Vec<(u32, usize)> = Vec::new();
    for s in &samples {
        if let Some(t) = s.group.strip_prefix("type ").and_then(|t| t.parse().ok()) {
            match counts.iter_mut().find(|(x, _)| *x == t) {
                Some((_, c)) => *c += 1,
                None => counts.push((t, 1)),
            }
        }
    }
    counts.sort();
    let types = match types {
        Some(t) => t,
        None if !counts.is_empty() => counts.iter().map(|c| c.0).collect(),
        None => {
            return Err(value_error(
                "calibrate: give types (the experiment types to simulate) or groups named 'type N'",
            ));
        }
    };
    let reps = reps.unwrap_or_else(|| counts.iter().map(|c| c.1).max().unwrap_or(1));
    let world = WorldVariation {
        model,
        ..Default::default()
    };
    let probe = impact_map::campaign::CampaignSettings {
        types: types.clone(),
        reps,
        seed: 1,
        world,
    };
    probe.validate().map_err(value_error)?;
    let sim = impact_map::campaign::calibration_simulator(types, reps, world, calibration_seed);
    let c = py
        .detach(|| {
            impact_map::analysis::identify_calibrated(
                &robot,
                &samples,
                &settings,
                &impact_map::analysis::CalibrationSettings {
                    simulations,
                    ..Default::default()
                },
                &sim,
            )
        })
        .map_err(value_error)?;
    // the identification's dict with the calibration beside it
    let mut v = serde_json::to_value(&c.uncalibrated)
        .map_err(|e| value_error(format!("result not representable: {e}")))?;
    v["calibration"] = serde_json::to_value(&c)
        .map_err(|e| value_error(format!("result not representable: {e}")))?;
    to_py(py, &v)
}
