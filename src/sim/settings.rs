//! What a simulation runs with: the integration and sampling settings (`[simulation]` of a scenario),
//! the environment (plate, contact law, friction, joint friction), and the errors and stop reasons
//! both simulators share.

use crate::contact::{HuntCrossley, Plate, RegularizedCoulomb};
use crate::control::ControlError;
use crate::dynamics::InputError;

pub use super::joint_friction::{JointFriction, JointFrictionError, SigmoidFriction};

/// Integration and sampling settings. `Default`: the torque-loop scheme, RK4 at the torque-loop period
/// (dt 2.5e-4 s, one step per eq (4b) update) in free flight and error-controlled Bogacki–Shampine
/// 3(2) steps while in or about to be in contact (the contact start located to 12.5 µs), with the
/// multirate link dynamics ([`ForwardDynamics::FrozenMidpoint`], the slow terms once per 4 base
/// steps); 1 kHz control and recording, divergence bound
/// 100 rad/s. [`SimSettings::exact_stages`] is the same with ABA at every stage,
/// [`SimSettings::classic`] the first scheme (dt 5e-5 s, 4 RK4 sub-steps of 12.5 µs in
/// contact, CRBA + Cholesky at every stage); both are kept for comparison.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimSettings {
    /// Base RK4 step \[s\]; must divide the torque-loop, control and record periods. Default 2.5e-4
    /// (the 4 kHz torque-loop period; classic: 5e-5).
    pub dt: f64,
    /// With `contact_tolerance`: the contact start is located to `dt / contact_substeps`; without it
    /// (classic), the fixed RK4 sub-steps per base step while in or about to be in contact. Default 20
    /// (12.5 µs; classic: 4).
    pub contact_substeps: usize,
    /// High-level control rate \[Hz\]; default 1000.
    pub control_hz: f64,
    /// Recording rate \[Hz\]; default 1000.
    pub record_hz: f64,
    /// A link or motor speed above this [rad/s] is a divergence; default 100.
    pub max_speed: f64,
    /// In contact: `Some(tol)` steps by the embedded pair `contact_method` with error control (relative tolerance
    /// `tol`, absolute `tol` × (1e-3 rad, 1 rad/s, 1e-3 rad, 1 rad/s, 10 N·m) on `(q, q̇, θ, θ̇, τ_m)`),
    /// steps of at most the base step, the contact start located to `dt / contact_substeps`; `None`
    /// takes `contact_substeps` fixed RK4 sub-steps. Default
    /// `Some(1e-7)` (classic: `None`).
    pub contact_tolerance: Option<f64>,
    /// The most base steps one `run`/`advance` call may take \[-\]; a longer run is refused up front
    /// (a duration of 1e12 s or a step of 1e-12 s would otherwise run for days). Default 10 000 000
    /// (2 500 s simulated at the default step, about 70 s of compute in free flight).
    pub max_steps: u64,
    /// The error-controlled integrator in contact (with `contact_tolerance`); default Bogacki–Shampine
    /// 3(2) (exact stages: Dormand–Prince 5(4)).
    pub contact_method: ContactMethod,
    /// How the link accelerations are computed; default the multirate scheme
    /// ([`ForwardDynamics::FrozenMidpoint`]; [`SimSettings::exact_stages`]: ABA at every stage; classic:
    /// CRBA + RNEA + Cholesky at every stage). ABA and CRBA give the same `q̈` to 1e-10
    /// (`tests/dynamics.rs`).
    pub forward_dynamics: ForwardDynamics,
    /// Base steps per evaluation of the multirate scheme's slow terms ([`ForwardDynamics::FrozenMidpoint`]:
    /// `M`, its factor, the bias and the sphere centre's Jacobian, at the predicted midpoint of a window
    /// of this many base steps) \[-\], 1..=64 ([`MAX_FROZEN_STEPS`]). Default 4 (1 ms; 1: the slow terms at every
    /// base step).
    pub frozen_steps: usize,
}

/// The embedded Runge–Kutta pair of the error-controlled contact steps ([`SimSettings::contact_tolerance`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactMethod {
    /// Dormand & Prince (1980) 5(4): 7 derivative evaluations per step, order 5 (the exact-stage and
    /// earlier schemes).
    DormandPrince54,
    /// Bogacki & Shampine (1989) 3(2): 4 derivative evaluations per step, order 3 (the default).
    #[default]
    BogackiShampine32,
}

impl ContactMethod {
    pub(crate) fn pair(self) -> &'static super::simulator::EmbeddedPair {
        match self {
            Self::DormandPrince54 => &super::simulator::DORMAND_PRINCE_54,
            Self::BogackiShampine32 => &super::simulator::BOGACKI_SHAMPINE_32,
        }
    }
}

/// How the flexible-joint simulator computes the link accelerations `q̈ = M(q)⁻¹ (τ_J + τ_ext − h(q, q̇))`
/// (eq 2's link side).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForwardDynamics {
    /// The multirate scheme (the default): the slow terms once per window of
    /// [`SimSettings::frozen_steps`] base steps (`T = frozen_steps · dt`; default 4, i.e. 1 ms), the fast
    /// ones at every stage. At the start of each window the configuration-dependent terms are evaluated
    /// at its predicted midpoint `q_m = q + q̇ T/2 + a T²/8`, `q̇_m = q̇ + a T/2` (`a`: the mean link
    /// acceleration over the previous window): `M(q_m)` by CRBA and its Cholesky factor, the bias
    /// `h(q_m, q̇_m)` (Coriolis, centrifugal and gravity) by RNEA, and the sphere centre `c_m` with its
    /// 6 × n Jacobian `J_m`. Every stage of the step then evaluates the joint springs and motors (eqs
    /// 1–4) and the joint friction exactly at its own state, and the contact (eq 6) at the linearised
    /// sphere centre `c = c_m + J_m,lin (q − q_m)` (velocity and force mapped by `J_m`), and solves
    /// with the frozen factor. The recorded penetration and normal force and the contact events use
    /// the same linearisation, about the midpoint of the current window. The embedded error estimate in
    /// contact does not see the freezing error: the convergence test bounds it. Freezing the slow terms at the
    /// midpoint errs by O(T³) per window, so the scheme is second order in `T` for the link dynamics
    /// (`tests/simulator.rs` checks it against 4× finer steps of the exact scheme, with windows of 4
    /// and of 1 base step); the stiff parts (springs, sensor filter, contact) keep the order of the
    /// integrator. One CRBA + RNEA + Cholesky per window instead of one ABA per stage.
    #[default]
    FrozenMidpoint,
    /// The articulated-body algorithm at every stage, O(n) (Featherstone 2008, ch. 7).
    Aba,
    /// CRBA for `M(q)`, RNEA for the bias and a Cholesky solve at every stage (ch. 5–6).
    CrbaCholesky,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            dt: 2.5e-4,
            contact_substeps: 20,
            control_hz: 1000.0,
            record_hz: 1000.0,
            max_speed: 100.0,
            contact_tolerance: Some(1e-7),
            max_steps: DEFAULT_MAX_STEPS,
            contact_method: ContactMethod::BogackiShampine32,
            forward_dynamics: ForwardDynamics::FrozenMidpoint,
            frozen_steps: 4,
        }
    }
}

impl SimSettings {
    /// The torque-loop scheme with the link dynamics exact at every stage (ABA per derivative
    /// evaluation), benched and tested beside the
    /// multirate default ([`ForwardDynamics::FrozenMidpoint`]).
    pub fn exact_stages() -> Self {
        Self {
            forward_dynamics: ForwardDynamics::Aba,
            contact_method: ContactMethod::DormandPrince54,
            ..Self::default()
        }
    }

    /// The classic scheme (the default until 2026-12): RK4 at 50 µs everywhere, 4 sub-steps of 12.5 µs
    /// in contact, CRBA + Cholesky forward dynamics. Five times the free-flight steps of the default; kept so that both are benched and
    /// tested side by side.
    pub fn classic() -> Self {
        Self {
            dt: 5e-5,
            contact_substeps: 4,
            forward_dynamics: ForwardDynamics::CrbaCholesky,
            contact_tolerance: None,
            ..Self::default()
        }
    }
}

/// Default [`SimSettings::max_steps`].
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000;
/// The largest [`SimSettings::max_steps`] [`SimSettings::validate`] accepts: 10× the default (a
/// recording grows by about 20 MB per simulated second of the Panda).
pub const MAX_MAX_STEPS: u64 = 100_000_000;
/// The largest [`SimSettings::frozen_steps`] [`SimSettings::validate`] accepts.
pub const MAX_FROZEN_STEPS: usize = 64;
/// The most contact sub-steps per base step [`SimSettings::validate`] accepts.
pub const MAX_CONTACT_SUBSTEPS: usize = 10_000;

/// What the robot hits.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// The plate.
    pub plate: Plate,
    /// Normal contact law, eq (6).
    pub contact_law: HuntCrossley,
    /// Tangential friction.
    pub friction: RegularizedCoulomb,
    /// Joint friction (None: off).
    pub joint_friction: Option<JointFriction>,
}

/// Why a step or an advance of either simulator returned ([`Simulator::advance`](super::Simulator::advance),
/// `RapierWorld::advance`): the event contract both simulators speak.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// The requested end time was reached.
    Reached,
    /// The sphere touched the plate during the last step (time: end of that step) \[s\].
    ContactStarted(f64),
    /// The sphere left the plate during the last step \[s\].
    ContactEnded(f64),
}

/// A simulation that cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// NaN or infinity in the state.
    #[error("t = {time:.6} s: {quantity} is not finite")]
    NonFinite {
        /// Simulated time \[s\].
        time: f64,
        /// The quantity, e.g. `qdot[3]`.
        quantity: String,
    },
    /// A speed above the divergence bound (energy blow-up: the step is too large for the contact).
    #[error(
        "t = {time:.6} s: {quantity} = {value:.3e} exceeds max_speed = {bound} (energy blow-up: the step is too large for the contact or the joint springs)"
    )]
    Diverged {
        /// Simulated time \[s\].
        time: f64,
        /// The quantity.
        quantity: String,
        /// Its value.
        value: f64,
        /// The bound.
        bound: f64,
    },
    /// The error-controlled contact step fell below its floor: the contact is too stiff for the
    /// tolerance.
    #[error(
        "t = {time:.6} s: the contact step fell to {step:.3e} s, below its floor of {floor:.3e} s (the contact is too stiff for contact_tolerance: lower the plate's mu or the contact stiffness, or raise contact_tolerance)"
    )]
    ContactStepTooSmall {
        /// Simulated time \[s\].
        time: f64,
        /// The step the error control asked for \[s\].
        step: f64,
        /// The floor \[s\].
        floor: f64,
    },
    /// A rate that is not a whole number of base steps.
    #[error(
        "simulation settings: {what} period 1/{rate_hz} s is not a whole number of base steps of {step_s} s"
    )]
    RateMismatch {
        /// `torque-loop`, `control` or `record`.
        what: &'static str,
        /// The rate \[Hz\].
        rate_hz: f64,
        /// The base step \[s\].
        step_s: f64,
    },
    /// Joints with different torque-loop rates (one loop runs all joints).
    #[error(
        "simulation settings: joint '{joint}' has torque_loop_hz = {rate_hz}, joint '{first_joint}' {first_hz}; all joints share one torque loop"
    )]
    TorqueLoopRates {
        /// The joint that differs.
        joint: String,
        /// Its rate \[Hz\].
        rate_hz: f64,
        /// The first joint.
        first_joint: String,
        /// Its rate \[Hz\].
        first_hz: f64,
    },
    /// A run longer than [`SimSettings::max_steps`] base steps, refused before it starts.
    #[error(
        "a run to t = {t_end:.3e} s takes {steps:.3e} base steps of {step_s} s, more than max_steps = {max_steps} ([simulation] max_steps raises the bound)"
    )]
    TooManySteps {
        /// The requested end time \[s\].
        t_end: f64,
        /// Base steps it would take.
        steps: f64,
        /// The base step \[s\].
        step_s: f64,
        /// The bound.
        max_steps: u64,
    },
    /// A setting out of range.
    #[error("simulation settings: {setting} = {value} {expected}")]
    BadSetting {
        /// The setting, e.g. `dt`.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
    /// Joint-friction parameters that do not fit the robot.
    #[error(transparent)]
    JointFriction(#[from] JointFrictionError),
    /// The robot has no joint.
    #[error("the robot has no moving joint")]
    NoJoints,
    /// The contact frame does not exist or is fixed to the base (a hand-built robot), so it cannot
    /// make contact.
    #[error("the contact frame {0} is not a frame of the model that moves with a body")]
    ContactFrameFixed(usize),
    /// A robot with another number of actuators than joints (a hand-built robot).
    #[error("the robot has {got} actuators for {expected} joints")]
    ActuatorCount {
        /// Joints of the model.
        expected: usize,
        /// Actuators given.
        got: usize,
    },
    /// `M(q)` could not be factored (e.g. a link mass of 1e308 kg, or a state far out of range).
    #[error(
        "t = {time:.6} s: M(q) is not numerically positive definite: the state left the range the dynamics can represent (a torque-loop gain, stiffness or contact stiffness too large for the step, or extreme masses)"
    )]
    MassMatrix {
        /// Simulated time \[s\].
        time: f64,
    },
    /// The impact map of the rigid simulator failed.
    #[error("t = {time:.6} s: impact map: {message}")]
    ImpactMap {
        /// Simulated time \[s\].
        time: f64,
        /// The predictor's message.
        message: String,
    },
    /// A state-vector input error.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The controller cannot produce a command.
    #[error(transparent)]
    Control(#[from] ControlError),
}

impl SimSettings {
    /// Check the ranges: `dt` finite and > 0, `contact_substeps` in 1..=10 000, rates finite and > 0,
    /// `max_speed` finite and > 0, `contact_tolerance` in (0, 1), `frozen_steps` in 1..=64, `max_steps`
    /// ≥ 1.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = |setting: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(SimError::BadSetting {
                    setting,
                    value,
                    expected: "must be finite and > 0",
                })
            }
        };
        positive("dt", self.dt)?;
        positive("control_hz", self.control_hz)?;
        positive("record_hz", self.record_hz)?;
        positive("max_speed", self.max_speed)?;
        if let Some(tol) = self.contact_tolerance
            && !(tol.is_finite() && tol > 0.0 && tol < 1.0)
        {
            return Err(SimError::BadSetting {
                setting: "contact_tolerance",
                value: tol,
                expected: "must be finite and in (0, 1)",
            });
        }
        if self.contact_substeps == 0 || self.contact_substeps > MAX_CONTACT_SUBSTEPS {
            return Err(SimError::BadSetting {
                setting: "contact_substeps",
                value: self.contact_substeps as f64,
                expected: "must be in 1..=10000",
            });
        }
        if !(1..=MAX_FROZEN_STEPS).contains(&self.frozen_steps) {
            return Err(SimError::BadSetting {
                setting: "frozen_steps",
                value: self.frozen_steps as f64,
                expected: "must be in 1..=64",
            });
        }
        if self.max_steps == 0 || self.max_steps > MAX_MAX_STEPS {
            return Err(SimError::BadSetting {
                setting: "max_steps",
                value: self.max_steps as f64,
                expected: "must be in 1..=100000000 (sim::MAX_MAX_STEPS)",
            });
        }
        Ok(())
    }
}
