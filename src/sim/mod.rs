//! The flexible-joint simulator (the paper's Model A extended to a manipulator, Sec. II-A/B): link
//! dynamics (2), series-elastic joints (1)–(3) with the low-level torque loop (4b) at its rate and the
//! torque-sensor low-pass, the high-level controller at its rate (zero-order holds), and the
//! exponentially-extended Hunt–Crossley contact (6) plus regularised Coulomb friction between the
//! end-effector sphere and the plate.
//!
//! ## Integration
//! On `y = (q, q̇, θ, θ̇, τ_m)`, in base steps of `dt` (default 2.5e-4 s: one per torque-loop period, so
//! the loop's zero-order hold changes `τ_act` only on step boundaries). Free flight: one RK4 step per
//! base step. In or about to be in contact: error-controlled embedded Runge–Kutta steps
//! ([`ContactMethod`], default Bogacki–Shampine 3(2); `contact_tolerance` 1e-7), the step in which the
//! contact starts halved until it is at most `dt / contact_substeps` (12.5 µs), so the contact start
//! (and `q̇⁻`) is located to 12.5 µs. The link accelerations ([`ForwardDynamics`]): by default the
//! multirate scheme, `M(q)`, the bias and the contact kinematics once per window of
//! [`SimSettings::frozen_steps`] base steps (default 4: 1 ms) at its predicted midpoint and everything
//! fast (springs, motors, sensor, friction, contact) at every stage; or ABA or
//! CRBA + Cholesky at every stage ([`SimSettings::exact_stages`], [`SimSettings::classic`]: 50 µs RK4
//! with 4 fixed sub-steps in contact). The convergence test (`tests/simulator.rs`) checks every scheme
//! against fixed RK4 steps 4× finer with exact stages: the gross post-impact velocity within 0.5 % of the
//! jump and the contact start within 0.1 ms (measured: ≤ 0.05 % for the default). Holds (torque loop,
//! controller, recorder) fall on base-step boundaries, so runs are deterministic (bit-identical).
//!
//! Stepping reports why it stopped ([`Stop`]): the end time was reached, or a contact started or ended.
//! The rate schedule, the divergence guard ([`schedule`]), the recording ([`Recording::push`]) and the
//! end-effector contact geometry ([`crate::contact::end_effector_contact`]) are shared with the Rapier
//! world, which speaks the same [`Stop`] contract.

mod joint_friction;
mod recording;
mod rigid;
mod scenario;
pub mod schedule;
mod settings;
mod simulator;
mod summary;
mod sweep;

pub use recording::{Recording, Sample};
pub use rigid::{RigidImpact, RigidSimulator};
pub use scenario::{ControllerSpec, PlateSpec, Scenario, ScenarioError, SimulationSpec};
pub use settings::{
    ContactMethod, DEFAULT_MAX_STEPS, Environment, ForwardDynamics, JointFriction,
    JointFrictionError, MAX_CONTACT_SUBSTEPS, MAX_FROZEN_STEPS, MAX_MAX_STEPS, SigmoidFriction,
    SimError, SimSettings, Stop,
};
pub use simulator::Simulator;
#[cfg(feature = "rapier")]
pub(crate) use simulator::check_robot;
pub use summary::{ImpactSummary, SummaryError, summarize};
pub use sweep::{
    MAX_APPROACH_SPEED, SweepError, SweepRow, planar_sweep, planar_sweep_with_progress,
};
