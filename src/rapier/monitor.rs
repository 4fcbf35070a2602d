//! The impact monitor: at a contact start it captures the ante-impact state and the three refined
//! predictions, then samples the joint positions at 1 kHz for 100 ms and fits the gross post-impact
//! velocity with the Sec. IV cubic ([`gross_velocity`]), and compares them
//! ([`compare_jump`], eq 17).
//!
//! An impact whose prediction fails (the three variants are predicted together, so one failing
//! variant drops the report) or whose fit fails gives no report; its [`MonitorError`] is kept
//! ([`ImpactMonitor::failures`]).
//!
//! One report per impact: a contact start while a report is being sampled, or within
//! [`DEBOUNCE_S`] of the end of the previous contact (contact chatter of a resting sphere), is not a new
//! impact.

use super::{BodyContact, BodyId, RobotContact, RobotId};
use crate::fit::{DEFAULT_FIT_DEGREE, DEFAULT_FIT_WINDOW, FitError, gross_velocity};
use crate::predictor::{
    Contact, PerVariant, PredictError, PredictorData, PredictorSettings, compare_jump,
    predict_variants,
};
use crate::robot::Robot;
use nalgebra::{DVector, Unit, Vector3};
use serde::Serialize;

/// Separation time \[s\] below which a new contact start counts as chatter of the previous contact.
pub const DEBOUNCE_S: f64 = 0.01;
/// Sampling period of the monitor \[s\] (the Franka's 1 kHz interface).
pub const SAMPLE_S: f64 = 1e-3;
/// Samples in one fit window (100 ms at 1 kHz, both ends).
const FIT_SAMPLES: usize = 101;
/// Failures kept by the monitor (the oldest are dropped beyond this).
pub const MAX_FAILURES: usize = 64;

/// What the engine did at an impact and what the refined impact map predicted (velocities in rad/s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImpactReport {
    /// Contact start time \[s\].
    pub time: f64,
    /// Contact point, world \[m\].
    pub contact_point: [f64; 3],
    /// Contact normal out of the plate, world.
    pub normal: [f64; 3],
    /// Joint positions at the impact \[rad\].
    pub q: Vec<f64>,
    /// Ante-impact joint velocity [rad/s].
    pub qdot_minus: Vec<f64>,
    /// Predictions per variant [rad/s].
    pub predicted_qdot_plus: PerVariant<Vec<f64>>,
    /// Gross post-impact velocity of the engine's response (cubic over 100 ms) [rad/s].
    pub simulated_qdot_plus: Vec<f64>,
    /// Per-joint absolute error of each prediction, eq (17) [°/s].
    pub abs_error_deg_s: PerVariant<Vec<f64>>,
    /// `|q̇⁺_pred − q̇⁺_sim| / |q̇⁺_sim − q̇⁻|` per variant [-].
    pub relative_error: PerVariant<f64>,
    /// Friction coefficient of the pair, used in the predictions.
    pub mu: f64,
    /// Predicted normal impulse `Λ_N` of the impact (eqs 12–13) per variant [N·s].
    pub predicted_normal_impulse: PerVariant<f64>,
    /// The robot's model body (link) that struck.
    pub link: usize,
    /// The user body struck ([`RapierWorld::add_body`](super::RapierWorld::add_body)); `None`: the
    /// scenario's plate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body: Option<BodyId>,
    /// The other robot and its link, for a contact between two robots of one world
    /// ([`RapierWorld::add_robot`](super::RapierWorld::add_robot); the two-robot map).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub other_robot: Option<(RobotId, usize)>,
    /// A dynamic body's predicted velocity after the impact per variant (two-body map), world
    /// frame [m/s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub predicted_object_linear_velocity_plus: Option<PerVariant<[f64; 3]>>,
    /// A dynamic body's simulated velocity after the impact, world frame [m/s]: at the separation,
    /// or at the end of the fit window if the contact lasts longer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated_object_linear_velocity_plus: Option<[f64; 3]>,
}

/// Why an impact produced no report (kept by the monitor, never dropped silently).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MonitorError {
    /// The refined map failed at the ante-impact state (e.g. a singular contact).
    #[error("impact at t = {time:.6} s: prediction failed: {source}")]
    Predict {
        /// Contact start \[s\].
        time: f64,
        /// The predictor's error.
        source: PredictError,
    },
    /// The gross post-impact velocity could not be fitted.
    #[error("impact at t = {time:.6} s: fit of the gross velocity failed: {source}")]
    Fit {
        /// Contact start \[s\].
        time: f64,
        /// The fit's error.
        source: FitError,
    },
}

struct Pending {
    time: f64,
    q: DVector<f64>,
    qdot_minus: DVector<f64>,
    point: Vector3<f64>,
    normal: Vector3<f64>,
    predicted: PerVariant<DVector<f64>>,
    impulse: PerVariant<f64>,
    mu: f64,
    t: Vec<f64>,
    samples: Vec<Vec<f64>>,
    link: usize,
    body: Option<BodyId>,
    other_robot: Option<(RobotId, usize)>,
    predicted_object: Option<PerVariant<[f64; 3]>>,
    /// The struck body's velocity: followed while the contact lasts, frozen at its end.
    simulated_object: Option<[f64; 3]>,
    object_frozen: bool,
}

impl Pending {
    /// A report being sampled, from the ante-impact state and the predictions.
    #[allow(clippy::too_many_arguments)]
    fn new(
        time: f64,
        q: &DVector<f64>,
        qdot_minus: &DVector<f64>,
        point: Vector3<f64>,
        normal: Vector3<f64>,
        predicted: PerVariant<DVector<f64>>,
        impulse: PerVariant<f64>,
        mu: f64,
        link: usize,
    ) -> Self {
        Self {
            time,
            q: q.clone(),
            qdot_minus: qdot_minus.clone(),
            point,
            normal,
            predicted,
            impulse,
            mu,
            // the first fit sample is the positions at the contact time itself, taken by `sample`
            // (regression: the ante-impact positions were paired with the contact time)
            t: Vec::with_capacity(FIT_SAMPLES),
            // one buffer per joint, each with its capacity (regression: `vec![v; n]` clones `v`, and a
            // cloned Vec has no spare capacity, so every sample reallocated; tests/rapier_alloc.rs)
            samples: (0..q.len())
                .map(|_| Vec::with_capacity(FIT_SAMPLES))
                .collect(),
            link,
            body: None,
            other_robot: None,
            predicted_object: None,
            simulated_object: None,
            object_frozen: false,
        }
    }
}

/// Watches contact starts and produces [`ImpactReport`]s.
pub struct ImpactMonitor {
    data: PredictorData,
    pending: Option<Pending>,
    last_contact_end: Option<f64>,
    in_contact: bool,
    failures: Vec<MonitorError>,
}

impl ImpactMonitor {
    /// A monitor for `robot`.
    pub fn new(robot: &Robot) -> Result<Self, PredictError> {
        Ok(Self {
            data: PredictorData::new(robot)?,
            pending: None,
            last_contact_end: None,
            in_contact: false,
            failures: Vec::new(),
        })
    }

    /// Impacts that gave no report, and why (at most the last [`MAX_FAILURES`]).
    pub fn failures(&self) -> &[MonitorError] {
        &self.failures
    }

    fn fail(&mut self, e: MonitorError) {
        if self.failures.len() == MAX_FAILURES {
            self.failures.remove(0);
        }
        self.failures.push(e);
    }

    /// Whether a report is being sampled.
    pub fn is_sampling(&self) -> bool {
        self.pending.is_some()
    }

    /// A contact started at time `t` \[s\] with the ante-impact state `(q, q̇⁻)`, the contact point and the
    /// plate normal (world), the pair's Coulomb μ and restitution `e` for the prediction. Returns whether
    /// it is a new impact.
    #[allow(clippy::too_many_arguments)]
    pub fn contact_started(
        &mut self,
        robot: &Robot,
        t: f64,
        q: &DVector<f64>,
        qdot_minus: &DVector<f64>,
        point: Vector3<f64>,
        normal: Vector3<f64>,
        mu: f64,
        restitution: f64,
    ) -> bool {
        if !self.admit(t) {
            return false;
        }
        let contact = Contact::end_effector(robot, Unit::new_normalize(normal));
        let settings = PredictorSettings {
            mu,
            restitution,
            ..Default::default()
        };
        let p = match predict_variants(
            &robot.model,
            &mut self.data,
            q,
            qdot_minus,
            &contact,
            &settings,
        ) {
            Ok(p) => p,
            Err(source) => {
                self.fail(MonitorError::Predict { time: t, source });
                return true;
            }
        };
        let link = robot.model.frames()[robot.contact.frame].body.unwrap_or(0);
        self.pending = Some(Pending::new(
            t,
            q,
            qdot_minus,
            point,
            normal,
            p.qdot_plus,
            p.impulse_normal,
            mu,
            link,
        ));
        true
    }

    /// A contact starts at `t` \[s\]: whether it is a new impact to report (no report being sampled,
    /// not chatter within [`DEBOUNCE_S`] of the last contact's end). The one rule of every kind of
    /// contact.
    fn admit(&mut self, t: f64) -> bool {
        let chatter = self.last_contact_end.is_some_and(|te| t - te < DEBOUNCE_S);
        self.in_contact = true;
        self.pending.is_none() && !chatter
    }

    /// A contact whose predictions the world's scan already made: a failed prediction is kept as a
    /// failure, one without an impact (`pending` gives `None`) starts nothing. Returns whether it is
    /// a new impact.
    fn start_predicted(
        &mut self,
        t: f64,
        error: Option<&PredictError>,
        pending: impl FnOnce() -> Option<Pending>,
    ) -> bool {
        if !self.admit(t) {
            return false;
        }
        if let Some(source) = error {
            self.fail(MonitorError::Predict {
                time: t,
                source: source.clone(),
            });
            return true;
        }
        self.pending = pending();
        self.pending.is_some()
    }

    /// A link–body contact started with its predictions already made (`c`, from the world's scan)
    /// at the ante-impact positions `q`; the same rules as [`ImpactMonitor::contact_started`] (one
    /// report at a time, chatter within [`DEBOUNCE_S`] of the last end ignored). Returns whether
    /// it is a new impact. A contact without a prediction (not approaching, or failed) is none.
    pub fn body_contact_started(&mut self, c: &BodyContact, q: &DVector<f64>) -> bool {
        self.start_predicted(c.time, c.error.as_ref(), || {
            let (predicted, impulse) = (c.predicted_qdot_plus.as_ref()?, c.predicted_impulse?);
            let mut p = Pending::new(
                c.time,
                q,
                &DVector::from_column_slice(&c.qdot_minus),
                c.point,
                c.normal,
                predicted.map(|_, v| DVector::from_column_slice(v)),
                impulse,
                c.mu,
                c.link,
            );
            p.body = Some(c.body);
            p.predicted_object = c.predicted_object.map(|o| {
                o.map(|_, x| {
                    let v = x.linear_velocity_plus;
                    [v.x, v.y, v.z]
                })
            });
            p.simulated_object = c
                .simulated_object_velocity_plus
                .map(|(v, _)| [v.x, v.y, v.z]);
            Some(p)
        })
    }

    /// Robot `k` (0 or 1) of a robot–robot contact started with its predictions made (`c`, from
    /// the world's scan) at its ante-impact positions `q`; the rules of
    /// [`ImpactMonitor::body_contact_started`]. The report names the other robot and its link.
    pub fn robot_contact_started(&mut self, c: &RobotContact, k: usize, q: &DVector<f64>) -> bool {
        self.start_predicted(c.time, c.error.as_ref(), || {
            let (predicted, impulse) = (c.predicted_qdot_plus.as_ref()?, c.predicted_impulse?);
            // robot 1 takes the opposite impulse, along the opposite normal
            let normal = if k == 0 { c.normal } else { -c.normal };
            let mut p = Pending::new(
                c.time,
                q,
                &DVector::from_column_slice(&c.qdot_minus[k]),
                c.point,
                normal,
                predicted[k].map(|_, v| DVector::from_column_slice(v)),
                impulse,
                c.mu,
                c.links[k],
            );
            p.other_robot = Some((c.robots[1 - k], c.links[1 - k]));
            Some(p)
        })
    }

    /// The body whose velocity the pending report follows (a dynamic body in contact), if any.
    pub fn followed_body(&self) -> Option<BodyId> {
        let p = self.pending.as_ref()?;
        (p.predicted_object.is_some() && !p.object_frozen).then_some(p.body?)
    }

    /// The followed body's velocity now [m/s, world]; `end`: the contact of the report's link and
    /// body ended, so this is the velocity at separation (kept from now on).
    pub fn body_velocity(&mut self, v: Vector3<f64>, end: bool) {
        if let Some(p) = self.pending.as_mut()
            && p.predicted_object.is_some()
            && !p.object_frozen
        {
            p.simulated_object = Some([v.x, v.y, v.z]);
            p.object_frozen = end;
        }
    }

    /// The link and body of the report being sampled.
    pub fn pending_pair(&self) -> Option<(usize, Option<BodyId>)> {
        self.pending.as_ref().map(|p| (p.link, p.body))
    }

    /// The contact ended at time `t` \[s\].
    pub fn contact_ended(&mut self, t: f64) {
        if self.in_contact {
            self.last_contact_end = Some(t);
        }
        self.in_contact = false;
    }

    /// Give the monitor the joint positions at time `t` \[s\] (every physics step); returns the report once
    /// 100 ms after the impact have been sampled.
    pub fn sample(&mut self, t: f64, q: &DVector<f64>) -> Option<ImpactReport> {
        let p = self.pending.as_mut()?;
        let next = p.time + p.t.len() as f64 * SAMPLE_S;
        if t + 1e-12 >= next {
            p.t.push(t);
            for (s, &x) in p.samples.iter_mut().zip(q.iter()) {
                s.push(x);
            }
        }
        if t + 1e-12 < p.time + DEFAULT_FIT_WINDOW {
            return None;
        }
        let p = self.pending.take()?;
        let gross = match gross_velocity(
            &p.t,
            &p.samples,
            p.time,
            DEFAULT_FIT_WINDOW,
            DEFAULT_FIT_DEGREE,
        ) {
            Ok(g) => g,
            Err(source) => {
                self.fail(MonitorError::Fit {
                    time: p.time,
                    source,
                });
                return None;
            }
        };
        let cmp = compare_jump(&p.qdot_minus, &p.predicted, &gross);
        let v = |x: &DVector<f64>| x.iter().copied().collect::<Vec<f64>>();
        Some(ImpactReport {
            time: p.time,
            contact_point: [p.point.x, p.point.y, p.point.z],
            normal: [p.normal.x, p.normal.y, p.normal.z],
            q: v(&p.q),
            qdot_minus: v(&p.qdot_minus),
            predicted_qdot_plus: p.predicted.map(|_, x| v(x)),
            simulated_qdot_plus: v(&gross),
            abs_error_deg_s: cmp.abs_error_deg_s,
            relative_error: cmp.relative_error,
            mu: p.mu,
            predicted_normal_impulse: p.impulse,
            link: p.link,
            body: p.body,
            other_robot: p.other_robot,
            predicted_object_linear_velocity_plus: p.predicted_object,
            simulated_object_linear_velocity_plus: p.simulated_object,
        })
    }
}
