//! The flexible-joint simulator (the paper's Model A extended to a manipulator, Sec. II-A/B): link
//! dynamics (2), series-elastic joints (1)–(3) with the low-level torque loop (4b) at its rate and the
//! torque-sensor low-pass, the high-level controller at its rate (zero-order holds), and the
//! exponentially-extended Hunt–Crossley contact (6) plus regularised Coulomb friction between the
//! end-effector sphere and the plate.
//!
//! ## Integration
//! Classical RK4 on `y = (q, q̇, θ, θ̇, τ_m)` with a fixed base step `dt` (default 5e-5 s, 5 per
//! torque-loop period) that is split into `contact_substeps` (default 4, i.e. 12.5 µs) while the
//! sphere is in contact or about to touch. The impact transient lasts ≈ 0.5 ms, so it is resolved by
//! ≈ 40 steps; the convergence test (`tests/simulator.rs`) halves both steps and checks that the gross
//! post-impact velocity changes by < 1.2e-4 of the jump (measured 4.1e-5). Holds (torque loop, controller, recorder) fall on base-step
//! boundaries, so runs are deterministic (bit-identical).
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
    JointFrictionError, MAX_CONTACT_SUBSTEPS, SigmoidFriction, SimError, SimSettings, Stop,
};
pub use simulator::Simulator;
#[cfg(feature = "rapier")]
pub(crate) use simulator::check_robot;
pub use summary::{ImpactSummary, SummaryError, summarize};
pub use sweep::{
    MAX_APPROACH_SPEED, SweepError, SweepRow, planar_sweep, planar_sweep_with_progress,
};
