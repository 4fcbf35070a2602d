//! The two-body refined impact map: the robot strikes a free rigid object (or a moving kinematic one).
//!
//! ## Derivation
//! The object is a rigid body of mass `m`, rotational inertia `I_c` about its centre of mass `c`
//! (world axes) and twist `ν = (v, ω)` (world frame, `v` the velocity of `c`). Stack the robot's
//! joint velocity and the object's twist as the generalised velocity `(q̇, ν)`. Its inertia is
//! block-diagonal, `M̄ = diag(M_θ, M_o)` with `M_o = diag(m 𝟙₃, I_c)` (and `M_θ` any of the three
//! variants `M`, `M + B_ρ`, `M + B_θ`). At the contact point `p`, with `r = p − c`, the object's
//! material point moves with `v + ω × r = J_o ν`, `J_o = [𝟙₃, −[r]×]`, so the *relative* velocity of
//! the robot's point against the object's is `J̄ (q̇, ν)` with `J̄ = [J, −J_o]`. The impact
//! equation (9) of the paper holds for the stacked system with `J̄` in place of `J`:
//! `M̄ Δ(q̇, ν) = J̄ᵀ Λ`, i.e. the robot receives `M_θ Δq̇ = Jᵀ Λ` and the object the opposite
//! impulse at `p`, `m Δv = −Λ`, `I_c Δω = −r × Λ` (momentum is exchanged, never created).
//!
//! Eliminating `Δν`, the relative contact velocity changes by `W Λ` with the 3 × 3 world-frame
//! Delassus matrix `W = J M_θ⁻¹ Jᵀ + W_o`, where the object adds
//! `W_o = J_o M_o⁻¹ J_oᵀ = m⁻¹ 𝟙₃ − [r]× I_c⁻¹ [r]×` (symmetric, positive semi-definite). Every step
//! of eqs (10)–(16) then goes through with `v⁻` the relative velocity and the normal and tangential
//! rows of `J̄`:
//! * eq (11): `u_T` is the direction of the *relative* tangential velocity;
//! * eq (15): `Λ_N = −(1 + e) v_n⁻ / δ` with `δ = J_N M_θ⁻¹ J̃_μᵀ + nᵀ W_o (n − μ u_T)`;
//! * eq (16): `q̇⁺ = q̇⁻ + M_θ⁻¹ J̃_μᵀ Λ_N`, and for the object `v⁺ = v⁻ − Λ / m`,
//!   `ω⁺ = ω⁻ − I_c⁻¹ (r × Λ)` with `Λ = Λ_N n + Λ_T`;
//! * the Coulomb law's sticking and cone cases use `G W Gᵀ` (rows `n, t₁, t₂`) as the contact-space
//!   inverse inertia.
//!
//! Limits: an infinitely heavy object (`m → ∞`, `I_c → ∞`) has `W_o → 0` and gives the one-body map
//! against a surface moving with the object's point velocity; at rest, the paper's map exactly. A
//! kinematic body ([`ContactObject::kinematic`]) is that limit: its motion is imposed, only its
//! velocity enters.
//!
//! The contact point is the one of the one-body map (for the end-effector sphere: its point furthest
//! along `−n`), and `n` points out of the object's surface towards the robot (world frame).

use super::{ImpactPrediction, PredictError, PredictorData, PredictorSettings};
use crate::model::Model;
use nalgebra::{DVector, Matrix3, Vector3};

/// A rigid object the robot strikes, as the two-body map sees it at the instant of contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactObject {
    /// Mass `m` \[kg\]: finite and > 0 for a free body, `f64::INFINITY` for a kinematic one (its
    /// motion is imposed).
    pub mass: f64,
    /// Rotational inertia `I_c` about the centre of mass, world axes [kg·m²]: symmetric positive
    /// definite for a free body; not read for a kinematic one.
    pub inertia: Matrix3<f64>,
    /// Centre of mass `c`, world frame \[m\].
    pub com: Vector3<f64>,
    /// Velocity of the centre of mass before the impact, world frame [m/s].
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity before the impact, world frame [rad/s].
    pub angular_velocity: Vector3<f64>,
}

impl ContactObject {
    /// A free rigid body at rest: mass \[kg\], inertia about its centre of mass (world axes, kg·m²),
    /// centre of mass (world, m).
    pub fn at_rest(mass: f64, inertia: Matrix3<f64>, com: Vector3<f64>) -> Self {
        Self {
            mass,
            inertia,
            com,
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }

    /// A solid ball of uniform density: mass \[kg\], radius \[m\] (`I_c = 2/5 m R² 𝟙₃`), centre
    /// (world, m), at rest.
    pub fn solid_ball(mass: f64, radius: f64, centre: Vector3<f64>) -> Self {
        Self::at_rest(
            mass,
            Matrix3::identity() * (0.4 * mass * radius * radius),
            centre,
        )
    }

    /// A kinematic body (infinite mass): a point `com` of it and its twist (world frame, m/s and
    /// rad/s) before the impact; the impact leaves its motion unchanged.
    pub fn kinematic(
        com: Vector3<f64>,
        linear_velocity: Vector3<f64>,
        angular_velocity: Vector3<f64>,
    ) -> Self {
        Self {
            mass: f64::INFINITY,
            inertia: Matrix3::zeros(),
            com,
            linear_velocity,
            angular_velocity,
        }
    }

    /// The same object with the given twist before the impact (world frame, m/s and rad/s).
    pub fn moving(mut self, linear_velocity: Vector3<f64>, angular_velocity: Vector3<f64>) -> Self {
        self.linear_velocity = linear_velocity;
        self.angular_velocity = angular_velocity;
        self
    }

    /// Whether the object is kinematic (infinite mass).
    pub fn is_kinematic(&self) -> bool {
        self.mass == f64::INFINITY
    }
}

/// Anything whose contact point answers an impulse linearly, seen at the contact: the inverse
/// inertia at the point `W` (3 × 3, world frame: an impulse `Λ` on it changes the point's velocity
/// by `W Λ`) and the point's velocity before the impact. For a second robot `b`,
/// `W = J_b M_b⁻¹ J_bᵀ` with `J_b` its point Jacobian (linear rows) and `M_b` its inertia of the
/// variant in use: the two-robot map, `W_o` of the module doc replaced by `W`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointPartner {
    /// `W` [1/kg], world frame: symmetric positive semi-definite.
    pub inverse_inertia: Matrix3<f64>,
    /// The partner's point velocity before the impact, world frame [m/s].
    pub point_velocity: Vector3<f64>,
}

/// What a contact point strikes, beyond a fixed surface.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Struck<'a> {
    /// A rigid object.
    Object(&'a ContactObject),
    /// A point partner (a second robot).
    Point(&'a PointPartner),
}

/// The two-robot map: the robot against a [`PointPartner`]; `data.prediction` holds the robot's
/// side and, in [`ImpactPrediction::object`], the partner point's velocity after the impact (in
/// `linear_velocity_plus` and `point_velocity_plus`; the angular velocity is zero). The impulse on
/// the partner is minus the robot's. Allocation-free.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
pub fn predict_against_point<'a>(
    model: &Model,
    data: &'a mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contact: &super::Contact,
    partner: &PointPartner,
    settings: &PredictorSettings,
) -> Result<&'a ImpactPrediction, PredictError> {
    super::impact_map::predict_against(
        model,
        data,
        q,
        qdot_minus,
        contact,
        Some(Struck::Point(partner)),
        settings,
    )
}

/// The object's side of a two-body prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectImpact {
    /// Velocity of the centre of mass after the impact, world frame [m/s].
    pub linear_velocity_plus: Vector3<f64>,
    /// Angular velocity after the impact, world frame [rad/s].
    pub angular_velocity_plus: Vector3<f64>,
    /// Velocity of the object's material point at the contact before the impact, world [m/s].
    pub point_velocity_minus: Vector3<f64>,
    /// The same after the impact, world [m/s].
    pub point_velocity_plus: Vector3<f64>,
}

/// Predict the post-impact velocities of the robot and of the object it strikes, for one contact
/// (the derivation is in this module's doc). `data.prediction` holds the robot's side (`q̇⁺`, the
/// impulse on the robot, and the *relative* contact velocities, robot point minus object point) and
/// [`ImpactPrediction::object`] the object's twist after the impact. Allocation-free.
///
/// With [`ContactObject::kinematic`] at rest the result equals [`predict`](super::predict)'s.
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
pub fn predict_two_body<'a>(
    model: &Model,
    data: &'a mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contact: &super::Contact,
    object: &ContactObject,
    settings: &PredictorSettings,
) -> Result<&'a ImpactPrediction, PredictError> {
    super::impact_map::predict_against(
        model,
        data,
        q,
        qdot_minus,
        contact,
        Some(Struck::Object(object)),
        settings,
    )
}

/// Check an object's values as [`predict_two_body`] does: a finite mass > 0 (or infinite for a
/// kinematic body), a finite symmetric positive-definite inertia, finite centre and twist.
pub fn check_object(object: &ContactObject) -> Result<(), PredictError> {
    Partner::new(object, &object.com).map(|_| ())
}

/// The object as the map uses it at a contact point: the lever `r = p − c`, the inverse inertias and
/// `W_o = m⁻¹ 𝟙₃ − [r]× I_c⁻¹ [r]×` (zero for a kinematic body).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Partner {
    r: Vector3<f64>,
    inv_mass: f64,
    inv_inertia: Matrix3<f64>,
    v: Vector3<f64>,
    w: Vector3<f64>,
    /// `W_o` [1/kg], world frame.
    pub(crate) w_o: Matrix3<f64>,
    /// A [`PointPartner`]: `v` is its point's velocity, `w_o` its `W`.
    point: bool,
}

impl Partner {
    /// Checks `struck` and prepares it for the contact point `p` (world frame).
    pub(crate) fn of(struck: Struck<'_>, p: &Vector3<f64>) -> Result<Self, PredictError> {
        match struck {
            Struck::Object(o) => Self::new(o, p),
            Struck::Point(pp) => {
                let w = pp.inverse_inertia;
                let scale = w.abs().max();
                if !(w
                    .iter()
                    .chain(pp.point_velocity.iter())
                    .all(|x| x.is_finite()))
                    || (w - w.transpose()).abs().max() > 1e-9 * scale
                {
                    return Err(PredictError::BadObject {
                        field: "inverse_inertia",
                        problem: format!(
                            "{:?} 1/kg with point velocity {:?} m/s: must be finite and symmetric",
                            w.as_slice(),
                            pp.point_velocity.as_slice()
                        ),
                    });
                }
                Ok(Self {
                    r: Vector3::zeros(),
                    inv_mass: 0.0,
                    inv_inertia: Matrix3::zeros(),
                    v: pp.point_velocity,
                    w: Vector3::zeros(),
                    w_o: (w + w.transpose()) * 0.5,
                    point: true,
                })
            }
        }
    }

    /// Checks `object` and prepares it for the contact point `p` (world frame).
    pub(crate) fn new(object: &ContactObject, p: &Vector3<f64>) -> Result<Self, PredictError> {
        let bad = |field: &'static str, problem: String| PredictError::BadObject { field, problem };
        let finite3 = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        for (field, v) in [
            ("com", &object.com),
            ("linear_velocity", &object.linear_velocity),
            ("angular_velocity", &object.angular_velocity),
        ] {
            if !finite3(v) {
                return Err(bad(field, format!("{:?} is not finite", v.as_slice())));
            }
        }
        let r = p - object.com;
        let (v, w) = (object.linear_velocity, object.angular_velocity);
        if object.is_kinematic() {
            return Ok(Self {
                r,
                inv_mass: 0.0,
                inv_inertia: Matrix3::zeros(),
                v,
                w,
                w_o: Matrix3::zeros(),
                point: false,
            });
        }
        if !(object.mass.is_finite() && object.mass > 0.0) {
            return Err(bad(
                "mass",
                format!(
                    "{} kg: must be finite and > 0 (a kinematic body has infinite mass)",
                    object.mass
                ),
            ));
        }
        let i = object.inertia;
        let scale = i.abs().max();
        if !(i.iter().all(|x| x.is_finite()) && scale > 0.0)
            || (i - i.transpose()).abs().max() > 1e-9 * scale
        {
            return Err(bad(
                "inertia",
                format!(
                    "{:?} kg m^2: must be finite, symmetric and non-zero",
                    i.as_slice()
                ),
            ));
        }
        let sym = (i + i.transpose()) * 0.5;
        let inv_inertia = sym
            .cholesky()
            .map(|c| c.inverse())
            .filter(|m| m.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                bad(
                    "inertia",
                    format!("{:?} kg m^2: not positive definite", i.as_slice()),
                )
            })?;
        let inv_mass = 1.0 / object.mass;
        let rx = r.cross_matrix();
        let w_o = Matrix3::identity() * inv_mass - rx * inv_inertia * rx;
        Ok(Self {
            r,
            inv_mass,
            inv_inertia,
            v,
            w,
            w_o,
            point: false,
        })
    }

    /// The object's material-point velocity at the contact before the impact, `v + ω × r` [m/s].
    pub(crate) fn point_velocity(&self) -> Vector3<f64> {
        self.v + self.w.cross(&self.r)
    }

    /// The change of the object's twist `(Δv, Δω)` when it receives `−impulse` at this contact
    /// (`impulse`: on the robot, world frame, N·s).
    pub(crate) fn twist_change(&self, impulse: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (
            -impulse * self.inv_mass,
            -(self.inv_inertia * self.r.cross(impulse)),
        )
    }

    /// `J_o,self M_o⁻¹ J_o,otherᵀ d = m⁻¹ d − [r_self]× I_c⁻¹ [r_other]× d` [1/kg · N·s]: the velocity
    /// change of this contact's material point when the object takes the impulse `d` at `other`'s
    /// point (both contacts on the same object), sign as seen from the robot.
    pub(crate) fn cross_inverse_inertia(&self, other: &Partner, d: &Vector3<f64>) -> Vector3<f64> {
        d * self.inv_mass - self.r.cross(&(self.inv_inertia * other.r.cross(d)))
    }

    /// The object after it receives `−impulse` at the contact (`impulse`: on the robot, world, N·s).
    pub(crate) fn after(&self, impulse: &Vector3<f64>) -> ObjectImpact {
        if self.point {
            // the partner takes −Λ at its point: its velocity changes by −W Λ
            let v = self.v - self.w_o * impulse;
            return ObjectImpact {
                linear_velocity_plus: v,
                angular_velocity_plus: Vector3::zeros(),
                point_velocity_minus: self.v,
                point_velocity_plus: v,
            };
        }
        let (dv, dw) = self.twist_change(impulse);
        let v = self.v + dv;
        let w = self.w + dw;
        ObjectImpact {
            linear_velocity_plus: v,
            angular_velocity_plus: w,
            point_velocity_minus: self.point_velocity(),
            point_velocity_plus: v + w.cross(&self.r),
        }
    }
}

/// A [`ContactObject`] from its JSON form, the CLI's `"object"` of a `predict` case and the Python
/// `object=` dict: `{"mass": kg, "inertia": [[3 × 3] kg·m² about the centre of mass, world axes],
/// "com": [m], "linear_velocity"?: [m/s], "angular_velocity"?: [rad/s]}` (velocities default to 0), or
/// `{"kinematic": true, "com": ..., "linear_velocity"?, "angular_velocity"?}` for a body whose motion
/// is imposed. World frame. The values' ranges are checked by the prediction ([`check_object`]).
pub fn contact_object_from_json(v: &serde_json::Value) -> Result<ContactObject, String> {
    let obj = v.as_object().ok_or("\"object\" must be an object")?;
    const KEYS: [&str; 6] = [
        "mass",
        "inertia",
        "com",
        "linear_velocity",
        "angular_velocity",
        "kinematic",
    ];
    if let Some(k) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(format!(
            "\"object\": unknown key \"{k}\" (it has \"mass\", \"inertia\", \"com\", \"linear_velocity\", \"angular_velocity\", \"kinematic\")"
        ));
    }
    let number = |x: &serde_json::Value, what: &dyn Fn() -> String| {
        x.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("\"object\": {} is not a finite number", what()))
    };
    let vec3 = |key: &str| -> Result<Option<Vector3<f64>>, String> {
        let Some(x) = obj.get(key) else {
            return Ok(None);
        };
        let a = x
            .as_array()
            .ok_or_else(|| format!("\"object\": \"{key}\" must be an array of numbers"))?;
        if a.len() != 3 {
            return Err(format!(
                "\"object\": \"{key}\" has {} entries, expected 3",
                a.len()
            ));
        }
        let mut out = Vector3::zeros();
        for (k, x) in a.iter().enumerate() {
            out[k] = number(x, &|| format!("\"{key}\"[{k}]"))?;
        }
        Ok(Some(out))
    };
    let com = vec3("com")?.ok_or("\"object\": missing \"com\"")?;
    let lin = vec3("linear_velocity")?.unwrap_or_else(Vector3::zeros);
    let ang = vec3("angular_velocity")?.unwrap_or_else(Vector3::zeros);
    let kinematic = match obj.get("kinematic") {
        None => false,
        Some(k) => k
            .as_bool()
            .ok_or("\"object\": \"kinematic\" must be true or false")?,
    };
    if kinematic {
        if obj.contains_key("mass") || obj.contains_key("inertia") {
            return Err(
                "\"object\": a kinematic body has no \"mass\" or \"inertia\" (its motion is imposed)"
                    .into(),
            );
        }
        return Ok(ContactObject::kinematic(com, lin, ang));
    }
    let mass = obj
        .get("mass")
        .ok_or("\"object\": missing \"mass\" (or \"kinematic\": true)")?
        .as_f64()
        .ok_or("\"object\": \"mass\" must be a number (kg)")?;
    let rows = obj
        .get("inertia")
        .ok_or("\"object\": missing \"inertia\"")?
        .as_array()
        .filter(|r| r.len() == 3)
        .ok_or("\"object\": \"inertia\" must be 3 rows of 3 numbers (kg m^2)")?;
    let mut inertia = Matrix3::zeros();
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .filter(|r| r.len() == 3)
            .ok_or_else(|| format!("\"object\": \"inertia\" row {i} must be 3 numbers"))?;
        for (j, x) in row.iter().enumerate() {
            inertia[(i, j)] = number(x, &|| format!("\"inertia\"[{i}][{j}]"))?;
        }
    }
    Ok(ContactObject::at_rest(mass, inertia, com).moving(lin, ang))
}
