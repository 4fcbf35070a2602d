//! `impact_map.Robot`: the rigid model, its actuators (eqs 1–5), its dynamics and the refined impact
//! map (eqs 9–16), single states or batches.

use crate::convert::{Floats, mat_to_py, not_found, value_error, vec_to_py, vector3};
use impact_map::Robot;
use impact_map::contact::sphere_centre_at;
use impact_map::dynamics::{self, Data};
use impact_map::predictor::{
    self, Contact, ContactObject, FrictionLaw, ImpactPrediction, InertiaVariant, Outcome,
    PredictorData, PredictorSettings,
};
use nalgebra::{DMatrix, DVector, Unit, Vector3};
use numpy::PyArray1;
use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::types::PyList;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;

/// Batches at least this long are split over threads (below it the thread start costs more).
const PARALLEL_BATCH: usize = 64;

/// Rows per work item of a batch (each item clones the predictor workspace once).
const BATCH_CHUNK: usize = 256;

/// A robot: the URDF's rigid model, the series-elastic torque-controlled actuators of eqs (1)–(5),
/// and the end-effector contact sphere.
#[pyclass(name = "Robot", module = "impact_map", frozen)]
pub struct PyRobot {
    pub(crate) robot: Robot,
    dynamics: Mutex<Data>,
    predictor: Mutex<PredictorData>,
}

impl PyRobot {
    pub(crate) fn new(robot: Robot) -> PyResult<Self> {
        let predictor = PredictorData::new(&robot).map_err(value_error)?;
        Ok(Self {
            dynamics: Mutex::new(Data::new(&robot.model)),
            predictor: Mutex::new(predictor),
            robot,
        })
    }

    fn nv(&self) -> usize {
        self.robot.model.nv()
    }

    /// A joint vector named `name`, checked by the library (length and finite values).
    fn joint_vector(&self, obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<DVector<f64>> {
        let v = Floats::vector(obj, name)?;
        dynamics::check_vector(&self.robot.model, name, &v).map_err(value_error)?;
        Ok(v)
    }

    fn actuator_values(
        &self,
        f: impl Fn(&impact_map::actuation::JointActuator) -> f64,
    ) -> Vec<f64> {
        self.robot.actuators.joints.iter().map(f).collect()
    }
}

/// The settings of one `predict` call, parsed once.
fn predictor_settings(
    inertia: &str,
    mu: f64,
    restitution: f64,
    friction_law: &str,
) -> PyResult<PredictorSettings> {
    let inertia = InertiaVariant::parse(inertia).ok_or_else(|| {
        value_error(format!(
            "inertia {inertia:?}: expected 'link' (M), 'rho' (M + B_rho) or 'theta' (M + B_theta)"
        ))
    })?;
    let friction_law = match friction_law {
        "paper" => FrictionLaw::PaperSliding,
        "coulomb" => FrictionLaw::Coulomb,
        other => {
            return Err(value_error(format!(
                "friction_law {other:?}: expected 'paper' (eq 16, sliding) or 'coulomb'"
            )));
        }
    };
    Ok(PredictorSettings {
        inertia,
        mu,
        restitution,
        friction_law,
        ..Default::default()
    })
}

fn normal_of(normal: Option<&Bound<'_, PyAny>>) -> PyResult<Vector3<f64>> {
    match normal {
        None => Ok(Vector3::z()),
        Some(n) => Ok(Vector3::from(vector3(n, "normal")?)),
    }
}

/// A contact at the end-effector sphere; the library checks the normal (finite, non-zero).
fn contact_of(robot: &Robot, n: Vector3<f64>) -> PyResult<Contact> {
    if !(n.iter().all(|x| x.is_finite()) && n.norm() > 0.0 && n.norm().is_finite()) {
        return Err(value_error(format!(
            "contact normal {:?} is not a finite non-zero vector",
            [n.x, n.y, n.z]
        )));
    }
    Ok(Contact::end_effector(robot, Unit::new_normalize(n)))
}

/// The `object` argument of `predict`: a dict with "mass" [kg], "inertia" (3 x 3 about the centre of
/// mass, world axes, kg m^2), "com" [m], and optional "linear_velocity" [m/s] and
/// "angular_velocity" [rad/s]; or "kinematic": True with "com" and the velocities. World frame.
fn object_of(object: &Bound<'_, PyAny>) -> PyResult<ContactObject> {
    if !object.is_instance_of::<PyDict>() {
        return Err(value_error(
            "object must be a dict (mass, inertia, com, linear_velocity, angular_velocity)",
        ));
    }
    // the CLI's parser of the same form, on the dict as JSON (numpy arrays as lists)
    let v = crate::convert::py_to_json(object, "object")?;
    impact_map::predictor::contact_object_from_json(&v).map_err(value_error)
}

#[pymethods]
impl PyRobot {
    /// The Franka Emika Panda (Gaz et al. 2019 dynamics, the paper's Table I actuators), embedded.
    #[staticmethod]
    fn panda() -> PyResult<Self> {
        Self::new(impact_map::assets::panda().map_err(value_error)?)
    }

    /// The planar RRR arm of the paper's Section III, embedded.
    #[staticmethod]
    fn planar_rrr() -> PyResult<Self> {
        Self::new(impact_map::assets::planar_rrr().map_err(value_error)?)
    }

    /// A robot file (TOML naming its URDF, resolved relative to the file).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        if !path.exists() {
            return Err(not_found(format!(
                "{}: cannot read: No such file or directory",
                path.display()
            )));
        }
        Self::new(Robot::from_file(&path).map_err(value_error)?)
    }

    /// What the URDF loader ignored (unknown elements, once per kind) or accepted with a caveat (mimic
    /// joints, inertias under inertia_check = "warn"), one line each.
    #[getter]
    fn load_warnings(&self) -> Vec<String> {
        self.robot.model.load_warnings().to_vec()
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> &str {
        &self.robot.name
    }

    /// Number of joints (degrees of freedom).
    #[getter(nv)]
    fn py_nv(&self) -> usize {
        self.nv()
    }

    /// Joint names, in the model's order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot
            .model
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// Lower position limits [rad].
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .robot
            .model
            .joints()
            .iter()
            .map(|j| j.limits.lower)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Upper position limits [rad].
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .robot
            .model
            .joints()
            .iter()
            .map(|j| j.limits.upper)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Velocity limits [rad/s].
    #[getter]
    fn velocity_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .robot
            .model
            .joints()
            .iter()
            .map(|j| j.limits.velocity)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Effort limits [N m].
    #[getter]
    fn effort_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .robot
            .model
            .joints()
            .iter()
            .map(|j| j.limits.effort)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Motor inertias b_rho reflected through the gears [kg m^2], eq (3).
    #[getter]
    fn b_rho<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.actuator_values(|a| a.motor_inertia))
    }

    /// Apparent motor inertias b_theta = b_rho / (1 + K_T) [kg m^2], eq (5).
    #[getter]
    fn b_theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.actuator_values(|a| a.apparent_inertia))
    }

    /// Joint spring stiffnesses K [N m/rad], eq (1).
    #[getter(K)]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.actuator_values(|a| a.stiffness))
    }

    /// Joint spring dampings D [N m s/rad], eqs (2)-(3).
    #[getter(D)]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.actuator_values(|a| a.damping))
    }

    /// Torque-loop gains K_T [-], eq (4b).
    #[getter(K_T)]
    fn torque_gain<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.actuator_values(|a| a.torque_gain))
    }

    /// Torque-loop rates [Hz] (zero-order hold between updates).
    #[getter]
    fn torque_loop_hz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.actuator_values(|a| a.torque_loop_hz))
    }

    /// Name of the frame at the tip of the end-effector sphere.
    #[getter]
    fn contact_frame(&self) -> &str {
        &self.robot.contact.frame_name
    }

    /// Radius of the end-effector sphere [m].
    #[getter]
    fn contact_radius(&self) -> f64 {
        self.robot.contact.radius
    }

    /// The joint-space mass matrix M(q) [kg m^2] (CRBA), shape (nv, nv).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.joint_vector(q, "q")?;
        let mut d = self.dynamics.lock().expect("not poisoned");
        let m = dynamics::crba(&self.robot.model, &mut d, &q).map_err(value_error)?;
        Ok(mat_to_py(py, m))
    }

    /// Gravity torques g(q) [N m] (RNEA with zero velocity and acceleration), shape (nv,).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.joint_vector(q, "q")?;
        let mut d = self.dynamics.lock().expect("not poisoned");
        let g = dynamics::gravity_torques(&self.robot.model, &mut d, &q).map_err(value_error)?;
        Ok(vec_to_py(py, g))
    }

    /// Bias forces h(q, qdot) = C(q, qdot) qdot + g(q) [N m] (RNEA with zero acceleration).
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.joint_vector(q, "q")?;
        let qdot = self.joint_vector(qdot, "qdot")?;
        let mut d = self.dynamics.lock().expect("not poisoned");
        let h = dynamics::bias_forces(&self.robot.model, &mut d, &q, &qdot).map_err(value_error)?;
        Ok(vec_to_py(py, h))
    }

    /// Joint accelerations qddot = M(q)^-1 (tau - h(q, qdot)) [rad/s^2] of the rigid link side.
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.joint_vector(q, "q")?;
        let qdot = self.joint_vector(qdot, "qdot")?;
        let tau = self.joint_vector(tau, "tau")?;
        let mut d = self.dynamics.lock().expect("not poisoned");
        let a = dynamics::forward_dynamics(&self.robot.model, &mut d, &q, &qdot, &tau)
            .map_err(value_error)?;
        if let Some(j) = a.iter().position(|x| !x.is_finite()) {
            return Err(value_error(format!(
                "qddot[{j}] is not finite: M(q) is not numerically positive definite or tau is too large"
            )));
        }
        Ok(vec_to_py(py, a))
    }

    /// The linear Jacobian J (3, nv) [m] of the contact point on the end-effector sphere, the
    /// sphere's point `centre - radius * n` nearest a surface of normal n (world frame). Its rows
    /// along n and the tangents give eq (9)'s J_N = n^T J and J_T.
    #[pyo3(signature = (q, normal = None))]
    fn contact_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        normal: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.joint_vector(q, "q")?;
        let contact = contact_of(&self.robot, normal_of(normal)?)?;
        let n = contact.normal.into_inner();
        let model = &self.robot.model;
        let mut d = self.dynamics.lock().expect("not poisoned");
        dynamics::forward_kinematics(model, &mut d, &q).map_err(value_error)?;
        let frame = self.robot.contact.frame;
        let r = self.robot.contact.radius;
        let p = sphere_centre_at(model, &d, frame, r) - r * n;
        let mut jac = DMatrix::zeros(6, model.nv());
        dynamics::point_jacobian(model, &d, model.frames()[frame].body, &p, &mut jac);
        Ok(mat_to_py(py, &jac.rows(0, 3).into_owned()))
    }

    /// The refined impact map, eqs (9)-(16): the post-impact velocity for an impact of the
    /// end-effector sphere on a surface of unit normal `normal` (world frame, default +z).
    ///
    /// `q` and `qdot_minus` of shape (nv,) give one `Prediction`; of shape (N, nv) a
    /// `BatchPrediction`, computed in parallel with the GIL released (bit-for-bit the same as a
    /// loop). `inertia`: 'theta' (M + B_theta, the paper's), 'rho' (M + B_rho) or 'link' (M).
    /// `mu`: Coulomb coefficient (the paper identifies 0.3). `restitution`: Newton's e in [0, 1]
    /// (eq 14 is e = 0). `friction_law`: 'paper' (eq 16, sliding) or 'coulomb' (sticking when
    /// sliding would reverse the slip). `object`: the body struck, for the two-body map (a dict:
    /// "mass" kg, "inertia" 3 x 3 kg m^2 about its centre of mass in world axes, "com" m,
    /// optional "linear_velocity" m/s and "angular_velocity" rad/s; or "kinematic": True with
    /// "com" and the velocities); its twist after the impact is in the result.
    #[pyo3(signature = (q, qdot_minus, inertia = "theta", mu = 0.3, restitution = 0.0, friction_law = "paper", normal = None, object = None))]
    #[allow(clippy::too_many_arguments)]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot_minus: &Bound<'py, PyAny>,
        inertia: &str,
        mu: f64,
        restitution: f64,
        friction_law: &str,
        normal: Option<&Bound<'py, PyAny>>,
        object: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        let settings = predictor_settings(inertia, mu, restitution, friction_law)?;
        let contact = contact_of(&self.robot, normal_of(normal)?)?;
        let object = object.map(object_of).transpose()?;
        let one = |data: &mut PredictorData, q: &DVector<f64>, qd: &DVector<f64>| {
            let model = &self.robot.model;
            match &object {
                None => predictor::predict(model, data, q, qd, &contact, &settings).cloned(),
                Some(o) => {
                    predictor::predict_two_body(model, data, q, qd, &contact, o, &settings).cloned()
                }
            }
        };
        let q = Floats::extract(q, "q")?;
        let qd = Floats::extract(qdot_minus, "qdot_minus")?;
        if q.shape != qd.shape {
            return Err(value_error(format!(
                "q has shape {:?} but qdot_minus has shape {:?}",
                q.shape, qd.shape
            )));
        }
        if q.shape.len() == 1 {
            let q = DVector::from_vec(q.data);
            let qd = DVector::from_vec(qd.data);
            let mut data = self.predictor.lock().expect("not poisoned");
            let p = one(&mut data, &q, &qd).map_err(value_error)?;
            check_finite(&p)?;
            return Ok(Py::new(py, PyPrediction { p })?.into_any());
        }
        let (rows, cols) = (q.shape[0], q.shape[1]);
        if cols != self.nv() {
            return Err(value_error(format!(
                "q has {cols} columns, robot '{}' has {} joints",
                self.robot.name,
                self.nv()
            )));
        }
        let template = self.predictor.lock().expect("not poisoned").clone();
        let n = cols;
        // one workspace and one pair of state buffers per chunk of rows: no allocation per row
        let chunk = |c: usize| -> Result<Chunk, String> {
            let start = c * BATCH_CHUNK;
            let end = (start + BATCH_CHUNK).min(rows);
            let mut data = template.clone();
            let (mut qb, mut qdb) = (DVector::zeros(n), DVector::zeros(n));
            let mut out = Chunk::with_capacity(end - start, n);
            for i in start..end {
                qb.copy_from_slice(&q.data[i * n..(i + 1) * n]);
                qdb.copy_from_slice(&qd.data[i * n..(i + 1) * n]);
                let p = one(&mut data, &qb, &qdb).map_err(|e| format!("row {i}: {e}"))?;
                check_finite(&p).map_err(|e| format!("row {i}: {e}"))?;
                if let Some(o) = &p.object {
                    out.object_linear
                        .extend_from_slice(o.linear_velocity_plus.as_slice());
                    out.object_angular
                        .extend_from_slice(o.angular_velocity_plus.as_slice());
                }
                out.qdot_plus.extend_from_slice(p.qdot_plus.as_slice());
                out.impulse_normal.push(p.impulse_normal);
                out.impulse_tangential
                    .extend_from_slice(p.impulse_tangential.as_slice());
                out.delassus.push(p.delassus);
                out.friction_mode.push(p.friction_mode.name());
                out.impact.push(p.outcome == Outcome::Impact);
            }
            Ok(out)
        };
        let chunks = rows.div_ceil(BATCH_CHUNK);
        let results: Vec<Result<Chunk, String>> = py.detach(|| {
            if rows < PARALLEL_BATCH {
                (0..chunks).map(chunk).collect()
            } else {
                (0..chunks).into_par_iter().map(chunk).collect()
            }
        });
        let mut all = Chunk::with_capacity(rows, n);
        for r in results {
            all.append(r.map_err(value_error)?);
        }
        let to2 = |v: Vec<f64>, c: usize| -> PyResult<Py<PyAny>> {
            let a = Array2::from_shape_vec((rows, c), v)
                .map_err(|e| value_error(format!("internal error: batch shape: {e}")))?;
            Ok(PyArray2::from_owned_array(py, a).into_any().unbind())
        };
        let outcome: Vec<&str> = all
            .impact
            .iter()
            .map(|&h| if h { "impact" } else { "no_impact" })
            .collect();
        let batch = PyBatchPrediction {
            impulse_normal: PyArray1::from_vec(py, all.impulse_normal)
                .into_any()
                .unbind(),
            delassus: PyArray1::from_vec(py, all.delassus).into_any().unbind(),
            impact: PyArray1::from_vec(py, all.impact).into_any().unbind(),
            friction_mode: PyList::new(py, all.friction_mode)?.into_any().unbind(),
            outcome: PyList::new(py, outcome)?.into_any().unbind(),
            qdot_plus: to2(all.qdot_plus, n)?,
            impulse_tangential: to2(all.impulse_tangential, 3)?,
            object_linear_velocity_plus: match object {
                Some(_) => to2(all.object_linear, 3)?,
                None => py.None(),
            },
            object_angular_velocity_plus: match object {
                Some(_) => to2(all.object_angular, 3)?,
                None => py.None(),
            },
        };
        Ok(Py::new(py, batch)?.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, nv={}, contact_frame={:?}, contact_radius={})",
            self.robot.name,
            self.nv(),
            self.robot.contact.frame_name,
            self.robot.contact.radius
        )
    }
}

/// The results of a run of consecutive rows of a batch (row-major).
struct Chunk {
    qdot_plus: Vec<f64>,
    impulse_normal: Vec<f64>,
    impulse_tangential: Vec<f64>,
    delassus: Vec<f64>,
    friction_mode: Vec<&'static str>,
    impact: Vec<bool>,
    /// The struck object's linear and angular velocities after (empty without an object).
    object_linear: Vec<f64>,
    object_angular: Vec<f64>,
}

impl Chunk {
    fn with_capacity(rows: usize, n: usize) -> Self {
        Self {
            qdot_plus: Vec::with_capacity(rows * n),
            impulse_normal: Vec::with_capacity(rows),
            impulse_tangential: Vec::with_capacity(rows * 3),
            delassus: Vec::with_capacity(rows),
            friction_mode: Vec::with_capacity(rows),
            impact: Vec::with_capacity(rows),
            object_linear: Vec::new(),
            object_angular: Vec::new(),
        }
    }

    fn append(&mut self, mut other: Chunk) {
        self.qdot_plus.append(&mut other.qdot_plus);
        self.impulse_normal.append(&mut other.impulse_normal);
        self.impulse_tangential
            .append(&mut other.impulse_tangential);
        self.delassus.append(&mut other.delassus);
        self.friction_mode.append(&mut other.friction_mode);
        self.impact.append(&mut other.impact);
        self.object_linear.append(&mut other.object_linear);
        self.object_angular.append(&mut other.object_angular);
    }
}

/// Non-finite results are errors naming the quantity, never returned.
fn check_finite(p: &ImpactPrediction) -> PyResult<()> {
    if let Some(j) = p.qdot_plus.iter().position(|x| !x.is_finite()) {
        return Err(value_error(format!("qdot_plus[{j}] is not finite")));
    }
    if !p.impulse_normal.is_finite() {
        return Err(value_error("impulse_normal is not finite"));
    }
    Ok(())
}

/// The result of one impact prediction (eqs 9-16).
#[pyclass(name = "Prediction", module = "impact_map", frozen)]
pub struct PyPrediction {
    p: ImpactPrediction,
}

#[pymethods]
impl PyPrediction {
    /// 'impact' (the map was applied) or 'no_impact' (J_N qdot- >= 0: qdot+ = qdot-).
    #[getter]
    fn outcome(&self) -> &'static str {
        match self.p.outcome {
            Outcome::Impact => "impact",
            Outcome::NoImpact => "no_impact",
        }
    }

    /// Post-impact joint velocity qdot+ [rad/s], eq (16).
    #[getter]
    fn qdot_plus<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.p.qdot_plus)
    }

    /// Normal impulse Lambda_N >= 0 [N s], eq (15).
    #[getter]
    fn impulse_normal(&self) -> f64 {
        self.p.impulse_normal
    }

    /// Tangential impulse, world frame [N s] (eq 10: -mu u_T Lambda_N when sliding).
    #[getter]
    fn impulse_tangential<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.p.impulse_tangential.as_slice())
    }

    /// Which tangential law applied: 'frictionless', 'sliding', 'sticking', 'sliding_redirected'
    /// or 'no_tangential_motion'.
    #[getter]
    fn friction_mode(&self) -> &'static str {
        self.p.friction_mode.name()
    }

    /// Contact point, world frame [m].
    #[getter]
    fn contact_point<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.p.contact_point.as_slice())
    }

    /// Contact-point velocity before the impact, world frame [m/s].
    #[getter]
    fn contact_velocity_minus<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.p.contact_velocity_minus.as_slice())
    }

    /// Contact-point velocity after the impact, world frame [m/s].
    #[getter]
    fn contact_velocity_plus<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.p.contact_velocity_plus.as_slice())
    }

    /// u_T of eq (11), world frame (zero when undefined or unused).
    #[getter]
    fn u_t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.p.u_t.as_slice())
    }

    /// M_theta used [kg m^2], shape (nv, nv): M, M + B_rho or M + B_theta.
    #[getter]
    fn mass_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py(py, &self.p.mass_matrix)
    }

    /// J_N = n^T J, shape (1, nv) [m].
    #[getter]
    fn jacobian_normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py(py, &self.p.jacobian_normal)
    }

    /// J_T, shape (2, nv) [m], rows along the tangent basis (t1, t2).
    #[getter]
    fn jacobian_tangential<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py(py, &self.p.jacobian_tangential)
    }

    /// J~_mu = J_N - mu u_T^T J_T, shape (1, nv) [m], eq (13).
    #[getter]
    fn jacobian_tilde<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py(py, &self.p.jacobian_tilde)
    }

    /// The Delassus term J_N M_theta^-1 J~_mu^T [1/kg] of eq (15) (against an object, with its
    /// share n^T W_o (n - mu u_T)).
    #[getter]
    fn delassus(&self) -> f64 {
        self.p.delassus
    }

    /// The struck object's centre-of-mass velocity after the impact, world frame [m/s]; None
    /// without an object.
    #[getter]
    fn object_linear_velocity_plus<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<Bound<'py, PyArray1<f64>>> {
        self.p
            .object
            .map(|o| PyArray1::from_slice(py, o.linear_velocity_plus.as_slice()))
    }

    /// The struck object's angular velocity after the impact, world frame [rad/s]; None without
    /// an object.
    #[getter]
    fn object_angular_velocity_plus<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<Bound<'py, PyArray1<f64>>> {
        self.p
            .object
            .map(|o| PyArray1::from_slice(py, o.angular_velocity_plus.as_slice()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Prediction(outcome={:?}, friction_mode={:?}, impulse_normal={:.6}, qdot_plus={:?})",
            self.outcome(),
            self.friction_mode(),
            self.p.impulse_normal,
            self.p.qdot_plus.as_slice()
        )
    }
}

/// The results of a batch of impact predictions, one row per state.
#[pyclass(name = "BatchPrediction", module = "impact_map", frozen)]
pub struct PyBatchPrediction {
    /// Post-impact joint velocities [rad/s], shape (N, nv), eq (16).
    #[pyo3(get)]
    qdot_plus: Py<PyAny>,
    /// Normal impulses [N s], shape (N,), eq (15).
    #[pyo3(get)]
    impulse_normal: Py<PyAny>,
    /// Tangential impulses, world frame [N s], shape (N, 3), eq (10).
    #[pyo3(get)]
    impulse_tangential: Py<PyAny>,
    /// Delassus terms [1/kg], shape (N,).
    #[pyo3(get)]
    delassus: Py<PyAny>,
    /// Whether the map was applied (J_N qdot- < 0), shape (N,), bool.
    #[pyo3(get)]
    impact: Py<PyAny>,
    /// Tangential law per row.
    #[pyo3(get)]
    friction_mode: Py<PyAny>,
    /// 'impact' or 'no_impact' per row.
    #[pyo3(get)]
    outcome: Py<PyAny>,
    /// The struck object's velocity after, world frame [m/s], shape (N, 3); None without an object.
    #[pyo3(get)]
    object_linear_velocity_plus: Py<PyAny>,
    /// The struck object's angular velocity after, world frame [rad/s], shape (N, 3); None without
    /// an object.
    #[pyo3(get)]
    object_angular_velocity_plus: Py<PyAny>,
}

#[pymethods]
impl PyBatchPrediction {
    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        self.impulse_normal.bind(py).len()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("BatchPrediction(rows={})", self.__len__(py)?))
    }
}

/// Used by tests: a panic inside the extension (PyO3 turns it into `PanicException`; the
/// interpreter survives).
#[pyfunction]
pub fn _internal_panic_for_tests() {
    panic!("deliberate panic for the test that a panic cannot take Python down");
}

/// Used by tests: a panic inside a rayon worker of a batch, with the GIL released.
#[pyfunction]
pub fn _internal_panic_in_thread_for_tests(py: Python<'_>) -> usize {
    py.detach(|| {
        (0..256usize)
            .into_par_iter()
            .map(|i| {
                if i == 200 {
                    panic!("deliberate panic in a worker thread");
                }
                i
            })
            .sum()
    })
}

/// The text of a robot file for a URDF, as `impact-map robot init` writes it: every moving joint with
/// placeholder actuator values (marked PLACEHOLDER: the paper's Table I), the contact frame (default:
/// the deepest leaf link) and the URDF named by its file name (save the text beside the URDF).
#[pyfunction]
#[pyo3(signature = (urdf, contact_frame = None))]
pub fn robot_init(urdf: PathBuf, contact_frame: Option<String>) -> PyResult<String> {
    if !urdf.exists() {
        return Err(not_found(format!(
            "{}: cannot read: No such file or directory",
            urdf.display()
        )));
    }
    let model = impact_map::model::from_urdf_file(&urdf).map_err(value_error)?;
    let name = urdf
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    impact_map::robot::robot_file_text(&model, &name, contact_frame.as_deref(), &urdf)
        .map_err(value_error)
}
