//! The refined rigid impact map of the paper, eqs (9)–(16), and its extensions.
//!
//! ## Derivation (paper Sec. II-C)
//! For the rigid-joint model (8) with `M_θ = M(q) + B_θ`, an impulsive contact at a point with unit
//! normal `n` gives the impact equation (9):
//! `M_θ (q̇⁺ − q̇⁻) = J_Nᵀ Λ_N + J_Tᵀ Λ_T`, with `J_N = nᵀ J` (1 × n) and `J_T` (2 × n) the rows of the
//! contact point's linear Jacobian `J` along `n` and along an orthonormal tangent basis `(t₁, t₂)`.
//! Sliding friction (10) `Λ_T = −μ u_T Λ_N`, with `u_T` the unit direction of the ante-impact tangential
//! contact velocity (11), turns (9) into (12)–(13): `q̇⁺ = q̇⁻ + M_θ⁻¹ J̃_μᵀ Λ_N` with
//! `J̃_μ = J_N − μ u_Tᵀ J_T`. The inelastic impact law (14) `J_N q̇⁺ = 0`, generalised here to Newton's
//! restitution `J_N q̇⁺ = −e J_N q̇⁻`, gives (15) `Λ_N = −(1 + e)(J_N M_θ⁻¹ J̃_μᵀ)⁻¹ J_N q̇⁻` and the
//! predictor (16) `q̇⁺ = [I − (1 + e) M_θ⁻¹ J̃_μᵀ (J_N M_θ⁻¹ J̃_μᵀ)⁻¹ J_N] q̇⁻` (the paper's for `e = 0`).
//!
//! Variants ([`InertiaVariant`]): `M` alone (the earlier rigid predictor of ref. \[1\]), `M + B_ρ` and
//! `M + B_θ` (the paper's). `μ = 0` gives the frictionless map of ref. \[1\].
//!
//! ## Beyond the paper
//! * [`FrictionLaw::Coulomb`]: when the paper's sliding solution reverses the tangential velocity
//!   (`u_T · v_t⁺ < 0`), the sticking solution (`v_t⁺ = 0`) is used if its impulse lies in the friction
//!   cone, and otherwise the sliding solution on the cone that opposes the post-impact slip (see
//!   [`predict`]); the answer is always consistent with Coulomb's law at the impulse level.
//! * [`predict_multi`]: several simultaneous contacts as a small linear complementarity problem.
//! * [`predict_two_body`]: the robot against a free rigid object (its spatial inertia joins `M_θ`,
//!   the contact Jacobian becomes `[J, −J_o]`) or a moving kinematic body; derived in [`two_body`].
//!
//! All functions are allocation-free except [`predict_multi`].

mod compare;
mod impact_map;
mod multi_contact;
mod sensitivity;
pub mod two_body;

pub use compare::{
    JumpComparison, VariantPredictions, abs_error_deg_s, compare_jump, predict_variants,
    predict_variants_against,
};
pub use impact_map::predict;
pub use multi_contact::{MultiContactPrediction, predict_multi, predict_multi_with_objects};
pub use sensitivity::{MapSensitivity, predict_with_sensitivity};
pub use two_body::{
    ContactObject, ObjectImpact, PointPartner, contact_object_from_json, predict_against_point,
    predict_two_body,
};

pub use crate::actuation::{InertiaVariant, PerVariant};
use crate::dynamics::{Data, InputError};
use crate::model::Model;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// Ante-impact tangential speed [m/s] below which `u_T` (eq 11) is undefined and the friction term is
/// dropped (mode [`FrictionMode::NoTangentialMotion`]). 1 mm/s: well below the ≈ 0.1 m/s impacts of the
/// paper, well above numerical noise.
pub const DEFAULT_TANGENTIAL_SPEED_THRESHOLD: f64 = 1e-3;

/// Relative size of the Delassus term `J_N M_θ⁻¹ J̃_μᵀ` against its frictionless value
/// `J_N M_θ⁻¹ J_Nᵀ` below which the friction term is said to flip it (the problem is ill-posed).
pub const DELASSUS_RELATIVE_TOLERANCE: f64 = 1e-6;

/// Frictionless inverse effective mass `J_N M_θ⁻¹ J_Nᵀ` [1/kg] below which the contact is singular
/// (the normal direction cannot be moved: effective mass above 10⁹ kg).
pub const SINGULAR_INVERSE_MASS: f64 = 1e-9;

/// Tangential impulse law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLaw {
    /// Eq (16) exactly: sliding along `−u_T` throughout the impact (the default, matches the paper).
    #[default]
    #[serde(rename = "paper")]
    PaperSliding,
    /// Coulomb: sliding as in the paper unless that reverses the tangential velocity; then sticking if
    /// the sticking impulse lies inside the friction cone, else sliding on the cone against the
    /// post-impact slip ([`FrictionMode::SlidingRedirected`]). Never a slip-reversing answer.
    Coulomb,
}

/// Which tangential law applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum FrictionMode {
    /// `μ = 0`: frictionless.
    Frictionless,
    /// Sliding friction along `−u_T` (eq 10).
    Sliding,
    /// Tangential contact velocity brought to zero, impulse inside the cone (Coulomb law).
    Sticking,
    /// Coulomb law where the paper's sliding would reverse the slip and sticking would leave the cone
    /// (coupled contacts): sliding on the cone against the post-impact slip direction `u_t`, which
    /// differs from the ante-impact one.
    SlidingRedirected,
    /// Ante-impact tangential speed below the threshold: `u_T` undefined, friction term dropped.
    NoTangentialMotion,
}

impl FrictionMode {
    /// snake_case name as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            FrictionMode::Frictionless => "frictionless",
            FrictionMode::Sliding => "sliding",
            FrictionMode::Sticking => "sticking",
            FrictionMode::SlidingRedirected => "sliding_redirected",
            FrictionMode::NoTangentialMotion => "no_tangential_motion",
        }
    }
}

/// Whether an impact happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The contact point approached the surface (`J_N q̇⁻ < 0`): the map was applied.
    Impact,
    /// The contact is not approaching (`J_N q̇⁻ ≥ 0`): `q̇⁺ = q̇⁻`, zero impulse.
    NoImpact,
}

/// Settings of the impact map. `Default`: `M + B_θ`, `μ = 0`, `e = 0`, paper sliding law, 1 mm/s
/// threshold.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PredictorSettings {
    /// Inertia used as `M_θ`; default `M + B_θ`.
    pub inertia: InertiaVariant,
    /// Coulomb friction coefficient μ ≥ 0 [-]; default 0 (the paper's experiments identify 0.3).
    pub mu: f64,
    /// Newton restitution coefficient e ∈ [0, 1] [-]; default 0 (eq 14, fully inelastic).
    pub restitution: f64,
    /// Tangential law; default the paper's sliding (eq 16).
    pub friction_law: FrictionLaw,
    /// Tangential speed [m/s] below which `u_T` is undefined; default 1e-3.
    pub tangential_speed_threshold: f64,
}

impl Default for PredictorSettings {
    fn default() -> Self {
        Self {
            inertia: InertiaVariant::MotorTheta,
            mu: 0.0,
            restitution: 0.0,
            friction_law: FrictionLaw::PaperSliding,
            tangential_speed_threshold: DEFAULT_TANGENTIAL_SPEED_THRESHOLD,
        }
    }
}

/// Where the contact is on the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactPoint {
    /// The origin of a frame (URDF link).
    Frame(usize),
    /// A point given in a body's frame \[m\].
    BodyPoint {
        /// Body index.
        body: usize,
        /// Point in the body frame \[m\].
        point: Vector3<f64>,
    },
    /// The end-effector sphere of a [`Robot`]: its tip is the origin of `frame` and its centre lies
    /// `radius` behind along the frame's −z; the contact point is `centre − radius · n`.
    Sphere {
        /// Frame at the sphere's tip.
        frame: usize,
        /// Radius \[m\].
        radius: f64,
    },
}

/// A contact: a point on the robot and the surface's unit normal `n` (pointing out of the surface,
/// towards the robot; world frame). The tangent plane is ⟂ `n`, spanned by [`Contact::tangent_basis`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The contact point.
    pub point: ContactPoint,
    /// Unit surface normal, world frame; default +z (a horizontal plate).
    pub normal: Unit<Vector3<f64>>,
}

impl Contact {
    /// The end-effector sphere of `robot` against a surface with normal `normal` (world frame).
    pub fn end_effector(robot: &Robot, normal: Unit<Vector3<f64>>) -> Self {
        Self {
            point: ContactPoint::Sphere {
                frame: robot.contact.frame,
                radius: robot.contact.radius,
            },
            normal,
        }
    }

    /// The end-effector sphere of `robot` on a horizontal surface (normal +z).
    pub fn end_effector_on_horizontal(robot: &Robot) -> Self {
        Self::end_effector(robot, Vector3::z_axis())
    }

    /// Orthonormal tangent basis `(t₁, t₂)` with `t₁ × t₂ = n`; for `n = +z` it is `(x, y)`. Frisvad's
    /// construction as revised by Duff et al. (JCGT 6(1), 2017, "Building an Orthonormal Basis,
    /// Revisited", listing 3): one division, no square root. The basis jumps where `n_z` changes sign;
    /// it is a free choice, and no physical output (`q̇⁺`, the impulses, the contact velocities in the
    /// world frame) depends on it, only the rows of `J_T`.
    pub fn tangent_basis(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.normal.into_inner();
        let sign = 1.0_f64.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let t1 = Vector3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t2 = Vector3::new(b, sign + n.y * n.y * a, -n.y);
        (t1, t2)
    }
}

/// Errors of the predictor.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PredictError {
    /// `q` or `q̇⁻` of the wrong length or not finite.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The normal is not finite or has zero length.
    #[error("contact normal {normal:?} is not a finite non-zero vector")]
    BadNormal {
        /// The normal given.
        normal: [f64; 3],
    },
    /// A setting is out of range.
    #[error("setting {setting} = {value} {expected}")]
    BadSetting {
        /// The setting.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// A frame, body or sphere that the model does not have or that is fixed to the base.
    #[error("contact point: {0}")]
    BadContactPoint(BadContactPoint),
    /// `J_N M_θ⁻¹ J_Nᵀ` vanishes: the configuration is singular along the normal.
    #[error(
        "singular contact: J_N M_theta^-1 J_N^T = {value:.3e} 1/kg (below {threshold:.0e}); the configuration cannot move the contact point along the normal"
    )]
    SingularContact {
        /// `J_N M_θ⁻¹ J_Nᵀ` [1/kg].
        value: f64,
        /// The threshold.
        threshold: f64,
    },
    /// `J_N M_θ⁻¹ J̃_μᵀ` is not safely positive: μ is large enough to flip (or nearly cancel) it.
    #[error(
        "ill-conditioned Delassus term: J_N M_theta^-1 J~_mu^T = {value:.3e} 1/kg against {frictionless:.3e} without friction (mu = {mu}); friction this large makes the sliding impact ill-posed"
    )]
    FrictionFlipsDelassus {
        /// `J_N M_θ⁻¹ J̃_μᵀ` [1/kg].
        value: f64,
        /// Its frictionless value [1/kg].
        frictionless: f64,
        /// The friction coefficient.
        mu: f64,
    },
    /// The multi-contact complementarity problem has no solution that the enumeration found.
    #[error("multi-contact: no complementary solution found for {contacts} contacts")]
    NoComplementarySolution {
        /// Number of contacts.
        contacts: usize,
    },
    /// The Coulomb law found no consistent tangential impulse (neither sticking inside the cone nor
    /// sliding on it against the post-impact slip).
    #[error("Coulomb friction (mu = {mu}): no consistent sticking or sliding impulse found")]
    NoConsistentFriction {
        /// The friction coefficient.
        mu: f64,
    },
    /// A struck object ([`ContactObject`]) with a field out of range.
    #[error("object {field}: {problem}")]
    BadObject {
        /// The field: `mass`, `inertia`, `com`, `linear_velocity` or `angular_velocity`.
        field: &'static str,
        /// What is wrong, with the value.
        problem: String,
    },
    /// A combination of settings that is not supported.
    #[error("unsupported: {0}")]
    Unsupported(&'static str),
    /// A motor-inertia entry below zero.
    #[error("{name}[{joint}] = {value} kg m^2: a motor inertia must be >= 0")]
    NegativeMotorInertia {
        /// `b_rho` or `b_theta`.
        name: &'static str,
        /// Joint index.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// `M_θ` could not be factored (values so large or small that it is not numerically positive
    /// definite, e.g. a link mass of 1e308 kg).
    #[error(
        "M_theta is not numerically positive definite at this configuration (check the masses and motor inertias)"
    )]
    NotPositiveDefinite,
    /// Too many simultaneous contacts for the exact enumeration.
    #[error("multi-contact: {got} contacts given, at most {max} supported")]
    TooManyContacts {
        /// Given.
        got: usize,
        /// Limit.
        max: usize,
    },
}

/// What is wrong with a [`ContactPoint`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BadContactPoint {
    /// A frame index the model does not have.
    #[error("frame index {frame} out of range (the model has {frames} frames)")]
    FrameIndex {
        /// The index given.
        frame: usize,
        /// Frames of the model.
        frames: usize,
    },
    /// A frame fixed to the base: it cannot move into contact.
    #[error("frame '{frame}' is fixed to the base")]
    FixedToBase {
        /// The frame's name.
        frame: String,
    },
    /// A body index out of range, or a point that is not finite.
    #[error("body {body} (the model has {bodies}), point {point:?} m")]
    BodyPoint {
        /// The body index.
        body: usize,
        /// Bodies of the model.
        bodies: usize,
        /// The point in the body frame \[m\].
        point: [f64; 3],
    },
    /// A sphere radius that is negative or not finite.
    #[error("sphere radius {0} m must be finite and >= 0")]
    Radius(f64),
}

/// Result of one impact prediction (lives in [`PredictorData`]; copy what you keep).
#[derive(Clone, Debug)]
pub struct ImpactPrediction {
    /// Impact or not.
    pub outcome: Outcome,
    /// Post-impact joint velocity `q̇⁺` [rad/s], eq (16).
    pub qdot_plus: DVector<f64>,
    /// Normal impulse `Λ_N` ≥ 0 [N·s], eq (15).
    pub impulse_normal: f64,
    /// Tangential impulse in the world frame [N·s] (eq 10: `−μ u_T Λ_N` when sliding).
    pub impulse_tangential: Vector3<f64>,
    /// Contact point in the world frame \[m\].
    pub contact_point: Vector3<f64>,
    /// Contact-point velocity before the impact, world frame [m/s]; against an object
    /// ([`predict_two_body`]), relative: the robot's point less the object's.
    pub contact_velocity_minus: Vector3<f64>,
    /// Contact-point velocity after the impact, world frame [m/s]; relative against an object.
    pub contact_velocity_plus: Vector3<f64>,
    /// Tangential law that applied.
    pub friction_mode: FrictionMode,
    /// `u_T` of eq (11) in the world frame (zero when undefined or unused; with
    /// [`FrictionMode::SlidingRedirected`] the post-impact slip direction the friction opposes).
    pub u_t: Vector3<f64>,
    /// `M_θ` used [kg·m²] (n × n).
    pub mass_matrix: DMatrix<f64>,
    /// `J_N` (1 × n) \[m\].
    pub jacobian_normal: DMatrix<f64>,
    /// `J_T` (2 × n) \[m\], rows along `t₁`, `t₂` of [`Contact::tangent_basis`].
    pub jacobian_tangential: DMatrix<f64>,
    /// `J̃_μ = J_N − μ u_Tᵀ J_T` (1 × n) \[m\] (equal to `J_N` unless sliding).
    pub jacobian_tilde: DMatrix<f64>,
    /// The Delassus term `J_N M_θ⁻¹ J̃_μᵀ` [1/kg] used in eq (15) (sticking: `J_N M_θ⁻¹ J_Nᵀ`);
    /// against an object, plus its share `nᵀ W_o (n − μ u_T)` ([`two_body`]).
    pub delassus: f64,
    /// The struck object's twist after the impact ([`predict_two_body`]); `None` against a fixed
    /// surface ([`predict`]).
    pub object: Option<ObjectImpact>,
}

/// Workspace of the predictor: the dynamics [`Data`], the motor inertias `B_ρ`, `B_θ` and preallocated
/// result buffers.
#[derive(Clone, Debug)]
pub struct PredictorData {
    /// Rigid-body workspace.
    pub dynamics: Data,
    /// Diagonal of `B_ρ` [kg·m²].
    pub b_rho: DVector<f64>,
    /// Diagonal of `B_θ` [kg·m²].
    pub b_theta: DVector<f64>,
    /// The last prediction.
    pub prediction: ImpactPrediction,
    pub(crate) chol: DMatrix<f64>,
    /// `1 / L_ii` of the factor in `chol`.
    pub(crate) chol_inv: Vec<f64>,
    pub(crate) y: DVector<f64>,
    pub(crate) z: DVector<f64>,
    pub(crate) y3: DMatrix<f64>,
    pub(crate) g3: DMatrix<f64>,
}

impl PredictorData {
    /// Workspace for a robot (takes `B_ρ`, `B_θ` from its actuators). Errors when the actuators do
    /// not match the model (a hand-built [`Robot`]).
    pub fn new(robot: &Robot) -> Result<Self, PredictError> {
        Self::with_motor_inertias(
            &robot.model,
            robot.actuators.b_rho(),
            robot.actuators.b_theta(),
        )
    }

    /// Workspace for a bare model with given motor-inertia diagonals [kg·m²] (zeros for a rigid
    /// robot). Each entry must be finite and ≥ 0 (`M + B` must stay positive definite).
    pub fn with_motor_inertias(
        model: &Model,
        b_rho: DVector<f64>,
        b_theta: DVector<f64>,
    ) -> Result<Self, PredictError> {
        let n = model.nv();
        for (name, b) in [("b_rho", &b_rho), ("b_theta", &b_theta)] {
            crate::dynamics::check_vector(model, name, b)?;
            if let Some(j) = b.iter().position(|x| *x < 0.0) {
                return Err(PredictError::NegativeMotorInertia {
                    name,
                    joint: j,
                    value: b[j],
                });
            }
        }
        Ok(Self {
            dynamics: Data::new(model),
            b_rho,
            b_theta,
            prediction: ImpactPrediction {
                outcome: Outcome::NoImpact,
                qdot_plus: DVector::zeros(n),
                impulse_normal: 0.0,
                impulse_tangential: Vector3::zeros(),
                contact_point: Vector3::zeros(),
                contact_velocity_minus: Vector3::zeros(),
                contact_velocity_plus: Vector3::zeros(),
                friction_mode: FrictionMode::Frictionless,
                u_t: Vector3::zeros(),
                mass_matrix: DMatrix::zeros(n, n),
                jacobian_normal: DMatrix::zeros(1, n),
                jacobian_tangential: DMatrix::zeros(2, n),
                jacobian_tilde: DMatrix::zeros(1, n),
                delassus: 0.0,
                object: None,
            },
            chol: DMatrix::zeros(n, n),
            chol_inv: vec![1.0; n],
            y: DVector::zeros(n),
            z: DVector::zeros(n),
            y3: DMatrix::zeros(n, 3),
            g3: DMatrix::zeros(3, n),
        })
    }
}
