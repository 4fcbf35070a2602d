//! The impact monitor: at a contact start it captures the ante-impact state and the three refined
//! predictions, then samples the joint positions at 1 kHz for 100 ms and fits the gross post-impact
//! velocity with the Sec. IV cubic ([`gross_velocity`](crate::analysis::gross_velocity)), and reports.
//!
//! One report per impact: a contact start while a report is being sampled, or within
//! [`DEBOUNCE_S`] of the end of the previous contact (contact chatter of a resting sphere), is not a new
//! impact.

use crate::analysis::{DEFAULT_FIT_DEGREE, DEFAULT_FIT_WINDOW, gross_velocity};
use crate::model::Robot;
use crate::predictor::{self, Contact, InertiaVariant, PredictorData, PredictorSettings};
use nalgebra::{DVector, Unit, Vector3};
use serde::Serialize;

/// Separation time [s] below which a new contact start counts as chatter of the previous contact.
pub const DEBOUNCE_S: f64 = 0.01;
/// Sampling period of the monitor [s] (the Franka's 1 kHz interface).
pub const SAMPLE_S: f64 = 1e-3;

/// One vector per inertia variant, `M`, `M + B_ρ`, `M + B_θ`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PerVariant {
    /// `M`.
    pub link: Vec<f64>,
    /// `M + B_ρ`.
    pub rho: Vec<f64>,
    /// `M + B_θ`.
    pub theta: Vec<f64>,
}

/// What the engine did at an impact and what the refined impact map predicted (velocities in rad/s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImpactReport {
    /// Contact start time [s].
    pub time: f64,
    /// Contact point, world [m].
    pub contact_point: [f64; 3],
    /// Contact normal out of the plate, world.
    pub normal: [f64; 3],
    /// Joint positions at the impact [rad].
    pub q: Vec<f64>,
    /// Ante-impact joint velocity [rad/s].
    pub qdot_minus: Vec<f64>,
    /// Predictions per variant [rad/s].
    pub predicted_qdot_plus: PerVariant,
    /// Gross post-impact velocity of the engine's response (cubic over 100 ms) [rad/s].
    pub simulated_qdot_plus: Vec<f64>,
    /// Per-joint absolute error of each prediction, eq (17) [°/s].
    pub abs_error_deg_s: PerVariant,
    /// Friction coefficient of the pair, used in the predictions.
    pub mu: f64,
    /// Predicted normal impulse `Λ_N` of the impact (eqs 12–13) per variant `[M, M + B_ρ, M + B_θ]` [N·s].
    pub predicted_normal_impulse: [f64; 3],
}

struct Pending {
    time: f64,
    q: DVector<f64>,
    qdot_minus: DVector<f64>,
    point: Vector3<f64>,
    normal: Vector3<f64>,
    predicted: Vec<DVector<f64>>,
    impulse: [f64; 3],
    mu: f64,
    t: Vec<f64>,
    samples: Vec<Vec<f64>>,
}

/// Watches contact starts and produces [`ImpactReport`]s.
pub struct ImpactMonitor {
    data: PredictorData,
    pending: Option<Pending>,
    last_contact_end: Option<f64>,
    in_contact: bool,
}

impl ImpactMonitor {
    /// A monitor for `robot`.
    pub fn new(robot: &Robot) -> Self {
        Self {
            data: PredictorData::new(robot),
            pending: None,
            last_contact_end: None,
            in_contact: false,
        }
    }

    /// Whether a report is being sampled.
    pub fn is_sampling(&self) -> bool {
        self.pending.is_some()
    }

    /// A contact started at time `t` [s] with the ante-impact state `(q, q̇⁻)`, the contact point and the
    /// plate normal (world). Returns whether it is a new impact.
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
    ) -> bool {
        let chatter = self.last_contact_end.is_some_and(|te| t - te < DEBOUNCE_S);
        self.in_contact = true;
        if self.pending.is_some() || chatter {
            return false;
        }
        let contact = Contact::end_effector(robot, Unit::new_normalize(normal));
        let mut predicted = Vec::with_capacity(3);
        let mut impulse = [f64::NAN; 3];
        for (k, inertia) in InertiaVariant::ALL.into_iter().enumerate() {
            let s = PredictorSettings {
                inertia,
                mu,
                ..Default::default()
            };
            match predictor::predict(&robot.model, &mut self.data, q, qdot_minus, &contact, &s) {
                Ok(p) => {
                    impulse[k] = p.impulse_normal;
                    predicted.push(p.qdot_plus.clone())
                }
                Err(_) => predicted.push(DVector::from_element(q.len(), f64::NAN)),
            }
        }
        self.pending = Some(Pending {
            time: t,
            q: q.clone(),
            qdot_minus: qdot_minus.clone(),
            point,
            normal,
            predicted,
            impulse,
            mu,
            t: vec![t],
            samples: q.iter().map(|&x| vec![x]).collect(),
        });
        true
    }

    /// The contact ended at time `t` [s].
    pub fn contact_ended(&mut self, t: f64) {
        if self.in_contact {
            self.last_contact_end = Some(t);
        }
        self.in_contact = false;
    }

    /// Give the monitor the joint positions at time `t` [s] (every physics step); returns the report once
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
        let gross = gross_velocity(
            &p.t,
            &p.samples,
            p.time,
            DEFAULT_FIT_WINDOW,
            DEFAULT_FIT_DEGREE,
        )
        .ok()?;
        let v = |x: &DVector<f64>| x.iter().copied().collect::<Vec<f64>>();
        let err = |x: &DVector<f64>| {
            (x - &gross)
                .iter()
                .map(|e| e.abs().to_degrees())
                .collect::<Vec<f64>>()
        };
        Some(ImpactReport {
            time: p.time,
            contact_point: [p.point.x, p.point.y, p.point.z],
            normal: [p.normal.x, p.normal.y, p.normal.z],
            q: v(&p.q),
            qdot_minus: v(&p.qdot_minus),
            predicted_qdot_plus: PerVariant {
                link: v(&p.predicted[0]),
                rho: v(&p.predicted[1]),
                theta: v(&p.predicted[2]),
            },
            simulated_qdot_plus: v(&gross),
            abs_error_deg_s: PerVariant {
                link: err(&p.predicted[0]),
                rho: err(&p.predicted[1]),
                theta: err(&p.predicted[2]),
            },
            mu: p.mu,
            predicted_normal_impulse: p.impulse,
        })
    }
}
