//! Scenarios, the flexible-joint simulator (Model A: eqs 1–6), the rigid model (8) and the Rapier
//! world, from Python.

use crate::convert::{not_found, py_to_json, rows_to_py, slice_to_py, to_py, value_error};
use crate::robot::PyRobot;
use impact_map::assets;
use impact_map::sim::schedule::{self, BaseStepper};
use impact_map::sim::{Recording, Scenario, SimError, SimSettings, Stop, summarize};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// Chunks a long run is cut into, so that Ctrl-C (`KeyboardInterrupt`) stops it between chunks.
const CHUNKS: usize = 100;

/// A scenario: robot, plate, controller, initial state, duration and simulator settings.
#[pyclass(name = "Scenario", module = "impact_map", frozen)]
pub struct PyScenario {
    pub(crate) scenario: Scenario,
}

/// A scenario file (TOML), or the name of an embedded one, as the CLI's `SCENARIO` argument.
pub fn load_scenario(arg: &str) -> PyResult<Scenario> {
    let path = std::path::Path::new(arg);
    if path.exists() {
        return Scenario::from_file(path).map_err(value_error);
    }
    if assets::scenario_names().contains(&arg) {
        return assets::embedded_scenario(arg).map_err(value_error);
    }
    Err(not_found(format!(
        "{arg}: no such scenario file, and not an embedded scenario ({})",
        assets::scenario_names().join(", ")
    )))
}

/// A `Scenario`, a path (str or os.PathLike) or an embedded scenario's name.
pub fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().scenario.clone());
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return load_scenario(s.to_str()?);
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "scenario: expected an impact_map.Scenario, a path or an embedded scenario name",
        )
    })?;
    load_scenario(&path.to_string_lossy())
}

#[pymethods]
impl PyScenario {
    /// Load a scenario file (TOML), or an embedded scenario by name (see `scenario_names()`).
    #[staticmethod]
    fn load(path_or_name: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            scenario: scenario_arg(path_or_name)?,
        })
    }

    /// Scenario name.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// Description.
    #[getter]
    fn description(&self) -> &str {
        &self.scenario.description
    }

    /// Simulated duration [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration
    }

    /// The scenario's robot.
    #[getter]
    fn robot(&self) -> PyResult<PyRobot> {
        PyRobot::new(self.scenario.robot.clone())
    }

    /// The plate's Coulomb friction coefficient mu [-].
    #[getter]
    fn mu(&self) -> f64 {
        self.scenario.environment.friction.mu
    }

    /// The simulator settings (dt, contact_substeps, control_hz, record_hz, max_speed,
    /// contact_tolerance, max_steps, contact_method, forward_dynamics, frozen_steps), as
    /// `simulate(**settings)` takes them.
    #[getter]
    fn settings(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.scenario.settings)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, robot={:?}, duration={})",
            self.scenario.name, self.scenario.robot.name, self.scenario.duration
        )
    }
}

/// The embedded scenarios' names.
#[pyfunction]
pub fn scenario_names() -> Vec<&'static str> {
    assets::scenario_names()
}

/// `settings` overlaid on `base` (unknown keys and wrong types are errors naming the key).
fn overlay_settings(
    base: &SimSettings,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<SimSettings> {
    let Some(kwargs) = kwargs else {
        return Ok(*base);
    };
    let mut value = serde_json::to_value(base).map_err(value_error)?;
    let map = value
        .as_object_mut()
        .ok_or_else(|| value_error("internal error: settings are not an object"))?;
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        if !map.contains_key(&key) {
            let known: Vec<&str> = map.keys().map(String::as_str).collect();
            return Err(value_error(format!(
                "unknown setting {key:?} (settings: {})",
                known.join(", ")
            )));
        }
        map.insert(key.clone(), py_to_json(&v, &key)?);
    }
    let s: SimSettings =
        serde_json::from_value(value).map_err(|e| value_error(format!("settings: {e}")))?;
    s.validate().map_err(value_error)?;
    Ok(s)
}

fn checked_duration(duration: Option<f64>, scenario: &Scenario) -> PyResult<f64> {
    let d = duration.unwrap_or(scenario.duration);
    if !(d.is_finite() && d > 0.0) {
        return Err(value_error(format!(
            "duration {d}: must be a positive number of seconds"
        )));
    }
    Ok(d)
}

/// Run `sim` to `t_end` in chunks with the GIL released, checking for Ctrl-C between chunks; a run
/// over the step limit is refused before it starts.
fn run_chunked<S>(py: Python<'_>, sim: &mut S, t_end: f64, label: &str) -> PyResult<()>
where
    S: BaseStepper + Send,
    S::Error: std::fmt::Display + Send,
{
    let steps = (t_end / sim.base_period()).ceil();
    if steps > sim.max_steps() as f64 {
        let e = SimError::TooManySteps {
            t_end,
            steps,
            step_s: sim.base_period(),
            max_steps: sim.max_steps(),
        };
        return Err(value_error(format!("{label}: {e}")));
    }
    // `advance` to the chunk ends (it records nothing extra), then `run` to the end, which records
    // the final sample: the same samples as one `run(t_end)` (and as the CLI's chunked loop)
    let err = |e: S::Error| value_error(format!("{label}: {e}"));
    for k in 1..CHUNKS {
        let t = t_end * k as f64 / CHUNKS as f64;
        py.detach(|| {
            loop {
                match schedule::advance(sim, t) {
                    Ok(Stop::Reached) => return Ok(()),
                    Ok(_) => {}
                    Err(e) => return Err(e),
                }
            }
        })
        .map_err(err)?;
        py.check_signals()?;
    }
    py.detach(|| schedule::run(sim, t_end)).map_err(err)?;
    Ok(())
}

/// The recording's channels as numpy arrays (samples along axis 0).
fn recording_dict<'py>(py: Python<'py>, r: &Recording, d: &Bound<'py, PyDict>) -> PyResult<()> {
    let n = r.n;
    d.set_item("t", slice_to_py(py, &r.t))?;
    for (name, channel) in [
        ("q", &r.q),
        ("qdot", &r.qdot),
        ("theta", &r.theta),
        ("theta_dot", &r.theta_dot),
        ("tau", &r.tau),
        ("tau_act", &r.tau_act),
        ("u", &r.u),
    ] {
        d.set_item(name, rows_to_py(py, channel, n)?)?;
    }
    d.set_item("fn", slice_to_py(py, &r.normal_force))?;
    d.set_item("penetration", slice_to_py(py, &r.penetration))?;
    Ok(())
}

/// Simulate a scenario with the flexible-joint simulator (Model A: link side, motor side and torque
/// loop of eqs 1-5, Hunt-Crossley contact of eq 6), or with `rigid` = 'link' | 'rho' | 'theta' the
/// rigid-joint model (8) with that inertia and the impact map.
///
/// Returns a dict: `t` (N,) [s]; `q`, `qdot`, `theta`, `theta_dot`, `tau`, `tau_act`, `u` (N, nv);
/// `fn` (N,) [N]; `penetration` (N,) [m]; `contact_time` [s] or None; `summary` (the impact summary:
/// qdot_minus, the predictions of every variant, the fitted gross qdot_plus and the eq (17) errors)
/// or None without contact. `settings` override the scenario's simulator settings by name.
/// Memory: the whole recording is returned, so it grows with the duration (about 420 bytes per 1 kHz
/// sample for the Panda, 0.42 MB per simulated second, plus numpy's copy); for long runs use the CLI's
/// `simulate --out`, which streams its CSV with flat memory.
#[pyfunction]
#[pyo3(signature = (scenario, duration = None, rigid = None, **settings))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    duration: Option<f64>,
    rigid: Option<&str>,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut sc = scenario_arg(scenario)?;
    sc.settings = overlay_settings(&sc.settings, settings)?;
    let duration = checked_duration(duration, &sc)?;
    let label = sc.source.display().to_string();
    let d = PyDict::new(py);
    d.set_item("scenario", &sc.name)?;
    d.set_item("robot", &sc.robot.name)?;
    if let Some(variant) = rigid {
        let inertia = impact_map::predictor::InertiaVariant::parse(variant).ok_or_else(|| {
            value_error(format!(
                "rigid {variant:?}: expected 'link', 'rho' or 'theta'"
            ))
        })?;
        let mut sim = sc
            .rigid_simulator(inertia)
            .map_err(|e| value_error(format!("{label}: {e}")))?;
        let steps = (duration / sc.settings.dt).ceil();
        if steps > sc.settings.max_steps as f64 {
            let e = SimError::TooManySteps {
                t_end: duration,
                steps,
                step_s: sc.settings.dt,
                max_steps: sc.settings.max_steps,
            };
            return Err(value_error(format!("{label}: {e}")));
        }
        py.detach(|| sim.run(duration))
            .map_err(|e| value_error(format!("{label}: {e}")))?;
        let samples = sim.samples();
        let n = sim.q().len();
        let t: Vec<f64> = samples.iter().map(|s| s.0).collect();
        let q: Vec<f64> = samples.iter().flat_map(|s| s.1.iter().copied()).collect();
        let qd: Vec<f64> = samples.iter().flat_map(|s| s.2.iter().copied()).collect();
        d.set_item("model", "rigid (8)")?;
        d.set_item("inertia", inertia.name())?;
        d.set_item("t", slice_to_py(py, &t))?;
        d.set_item("q", rows_to_py(py, &q, n)?)?;
        d.set_item("qdot", rows_to_py(py, &qd, n)?)?;
        match sim.impact() {
            Some(i) => {
                let imp = PyDict::new(py);
                imp.set_item("time", i.time)?;
                imp.set_item("q", slice_to_py(py, i.q.as_slice()))?;
                imp.set_item("qdot_minus", slice_to_py(py, i.qdot_minus.as_slice()))?;
                imp.set_item("qdot_plus", slice_to_py(py, i.qdot_plus.as_slice()))?;
                imp.set_item("normal_velocity_plus", i.normal_velocity_plus)?;
                imp.set_item("impulse_normal", i.impulse_normal)?;
                d.set_item("contact_time", i.time)?;
                d.set_item("impact", imp)?;
            }
            None => {
                d.set_item("contact_time", py.None())?;
                d.set_item("impact", py.None())?;
            }
        }
        return Ok(d);
    }
    let mut sim = sc
        .simulator()
        .map_err(|e| value_error(format!("{label}: {e}")))?;
    run_chunked(py, &mut sim, duration, &label)?;
    d.set_item("model", "flexible (Model A)")?;
    recording_dict(py, sim.recording(), &d)?;
    let summary = summarize(&sim, sc.environment.friction.mu);
    match (summary, sim.impact_time()) {
        (Ok(s), _) => {
            d.set_item("contact_time", s.contact_time)?;
            d.set_item("summary", to_py(py, &s)?)?;
        }
        // a contact without a summary is an error, as in the CLI
        (Err(e), Some(_)) => return Err(value_error(format!("{label}: {e}"))),
        (Err(_), None) => {
            d.set_item("contact_time", py.None())?;
            d.set_item("summary", py.None())?;
        }
    }
    Ok(d)
}

/// Run a scenario in the Rapier world (the robot as a Rapier multibody with the torque loop
/// coupled in, the plate as a collider) and return its impact reports.
///
/// `contact`: 'rapier' (Rapier's rigid solver) or 'hunt-crossley' (eq 6 as a force). Returns a dict:
/// `reports` (one dict per detected impact: time, contact_point, normal, q, qdot_minus,
/// predicted_qdot_plus per variant, simulated_qdot_plus, abs_error_deg_s, relative_error, ...),
/// `contact_starts`, `failures` (monitor messages) and the recording (`t`, `q`, `qdot`, ...).
#[pyfunction]
#[pyo3(signature = (scenario, duration = None, contact = "rapier"))]
pub fn rapier<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    duration: Option<f64>,
    contact: &str,
) -> PyResult<Bound<'py, PyDict>> {
    use impact_map::rapier::{ContactMode, RapierSettings, RapierWorld};
    let sc = scenario_arg(scenario)?;
    let mode = match contact {
        "rapier" => ContactMode::Rapier,
        "hunt-crossley" | "hunt_crossley" => ContactMode::HuntCrossley,
        other => {
            return Err(value_error(format!(
                "contact {other:?}: expected 'rapier' or 'hunt-crossley'"
            )));
        }
    };
    let duration = checked_duration(duration, &sc)?;
    let label = sc.source.display().to_string();
    let mut world = RapierWorld::from_scenario(
        &sc,
        RapierSettings {
            contact: mode,
            ..Default::default()
        },
    )
    .map_err(|e| value_error(format!("{label}: {e}")))?;
    run_chunked(py, &mut world, duration, &label)?;
    let reports = world.take_reports();
    let d = PyDict::new(py);
    d.set_item("scenario", &sc.name)?;
    d.set_item("contact", contact)?;
    d.set_item("duration", duration)?;
    d.set_item("reports", to_py(py, &reports)?)?;
    d.set_item("contact_starts", world.contact_starts())?;
    let failures: Vec<String> = world
        .monitor_failures()
        .iter()
        .map(|f| format!("{label}: {f}"))
        .collect();
    d.set_item("failures", failures)?;
    recording_dict(py, world.recording(), &d)?;
    Ok(d)
}
