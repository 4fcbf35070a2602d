//! The Rapier integration (feature `rapier`): the robot of a scenario as a Rapier multibody (rapier3d-f64,
//! the f64 build) with series-elastic joints driven by the same torque loop as the simulator, hitting
//! the scenario's plate, and an impact monitor that compares every simulated velocity jump with the refined
//! predictor.
//!
//! * The multibody is built from our [`Model`](crate::Model), not from a second URDF parse: one link per
//!   moving joint, joint frames at the URDF origins, exact link mass properties from the model (colliders
//!   carry no density), colliders from the URDF collision geometry, a fixed base, no contact between
//!   links of the robot (`build.rs`). The plate is a fixed cuboid with the scenario's friction μ and the
//!   settings' restitution (default 0).
//! * Joints: the link side is driven by the spring-damper `τ_J = K(θ − q) + D(θ̇ − q̇)` applied as a
//!   joint torque (equal and opposite torques about the joint axis on child and parent link), the motor
//!   side `(θ, θ̇, τ_m)` is integrated by our actuation code with the eq (4b) torque loop at its rate and
//!   the 300 Hz sensor low-pass — exactly the functions the simulator uses. Rapier's default joint
//!   damping (0.1) is removed. Why torques and not Rapier's force-based motors retargeted to `(θ, θ̇)`:
//!   the motor is an implicit PD whose force is not observable before the solve, while eq (3) needs the
//!   joint torque the link feels. The default coupling computes those torques implicitly itself
//!   (Newmark spring, trapezoidal damping, links and motors in one solve: one pipeline step per 250 µs
//!   period); the explicit couplings apply the torques of the step's start, 4 times per period
//!   (`coupling.rs`; the energy test in `tests/rapier.rs` checks both).
//! * Contact: Rapier's own solver (rigid, inelastic, Coulomb μ) or the exponentially-extended
//!   Hunt–Crossley law (6) applied as a force with Rapier's contact for that pair dropped by a
//!   [`PhysicsHooks`](rapier3d_f64::pipeline::PhysicsHooks) filter; the latter is stepped in sub-steps of
//!   12.5 µs in the period before contact and, in contact, in as many sub-steps as the contact's
//!   linearised stiffness and damping need, at most 20 per period: for explicit stability with an 8×
//!   margin with the explicit couplings, one radian of the fastest rate per step with the implicit one,
//!   whose solve holds the normal force (`contact.rs`).
//! * Rates: the torque loop, the controller (the scenario's `control_hz`) and the recorder (`record_hz`)
//!   fall on physics periods by the simulator's [`RateSchedule`](crate::sim::schedule::RateSchedule);
//!   the divergence bound is the scenario's `max_speed`. [`RapierWorld::step`] returns the same
//!   [`Stop`](crate::sim::Stop) events as the simulator.
//! * [`ImpactMonitor`]: at each contact start, capture `q`, `q̇⁻`, contact point and normal, predict with
//!   `M`, `M + B_ρ`, `M + B_θ` (μ of the pair), sample 100 ms, fit the gross post-impact velocity with
//!   the analysis module's cubic and emit an [`ImpactReport`].
//!
//! All conversions between nalgebra and glam go through [`crate::convert`].

mod bodies;
mod build;
mod contact;
mod coupling;
mod edit;
mod monitor;
mod robot_contacts;
mod stage;
mod world;

pub use bodies::{
    BodyContact, BodyContactEvent, BodyDesc, BodyId, BodyKind, BodyMass, BodyShape, BodyState,
    MAX_BODIES, MAX_PENDING_EVENTS, MAX_TRIANGLES,
};
pub use contact::ContactState;
pub use robot_contacts::{RobotContact, RobotContactEvent};
pub use stage::Stage;

thread_local! {
    static IN_RAPIER: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether this thread is inside a call into Rapier made by [`RapierWorld::step`]: its
/// `PhysicsPipeline::step`, or the mutable body access of the coupling forces (Rapier's
/// `RigidBodySet::index_mut` records the body in a list of modified bodies, which the pipeline empties
/// and which then regrows). For the allocation test (`tests/rapier_alloc.rs`), which tells Rapier's own
/// per-step allocations from ours. Reading it neither allocates nor locks.
#[doc(hidden)]
pub fn in_rapier_call() -> bool {
    IN_RAPIER.with(|f| f.get())
}

/// Mark the span of a call into Rapier (see [`in_rapier_call`]).
fn set_in_rapier_call(on: bool) {
    IN_RAPIER.with(|f| f.set(on));
}
pub use monitor::{DEBOUNCE_S, ImpactMonitor, ImpactReport, MAX_FAILURES, MonitorError, SAMPLE_S};
pub use world::{
    ContactMode, Coupling, DEFAULT_MAX_RECORD_SAMPLES, RapierError, RapierSettings, RapierWorld,
    RobotId,
};
