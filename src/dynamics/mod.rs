//! Rigid-body dynamics of the link side (f64, nalgebra), as free functions on an immutable
//! [`Model`] and a preallocated [`Data`] workspace; no allocation per call.
//!
//! All algorithms work in world ("absolute") coordinates at the world origin (Featherstone 2008,
//! §2.9 and the base-coordinate forms of ch. 5–6): joint motion subspaces, velocities, accelerations,
//! inertias and forces are world-frame spatial vectors, which makes the recursions short.
//!
//! | file | algorithm |
//! |---|---|
//! | [`kinematics`] | forward kinematics of all bodies and frames (full, or placements only) |
//! | [`jacobian`] | frame and point Jacobians (world-aligned axes at the point) |
//! | [`crba`](crba()) | composite-rigid-body mass matrix `M(q)` (Featherstone ch. 6) |
//! | [`rnea`](rnea()) | recursive Newton–Euler inverse dynamics, bias `h(q, q̇)` (ch. 5) |
//! | `gravity` | [`gravity_torques`] `g(q)`: RNEA's gravity terms alone (weights at the centres of mass) |
//! | [`forward_dynamics`](forward_dynamics()) | `q̈ = M⁻¹(τ − h)` by Cholesky |
//! | [`aba`](aba()) | `q̈` by the articulated-body algorithm, O(n) (ch. 7) |
//! | `energy` | [`kinetic_energy`], [`potential_energy`] |
//!
//! The hot kernels (the kinematics passes, CRBA, RNEA, the gravity torques, ABA, the Cholesky factor
//! and [`cholesky::solve_slice_in_place`]) and the impact map's `predict` are compiled twice on x86-64, for the
//! baseline and for AVX2, and the CPU's best is chosen at run time (the `multiversion` crate: one atomic
//! load and an indirect call per call; other targets get the baseline). No FMA is enabled and Rust never
//! contracts a multiply and an add on its own, so both copies do the same IEEE operations in the same order
//! and give the same bits.

pub(crate) mod aba;
pub mod cholesky;
pub(crate) mod crba;
mod data;
mod energy;
mod forward_dynamics;
mod gravity;
pub mod jacobian;
pub mod kinematics;
pub(crate) mod rnea;
pub use crate::spatial;

pub use aba::aba;
pub use crba::crba;
pub use data::Data;
pub use energy::{kinetic_energy, potential_energy};
pub use forward_dynamics::forward_dynamics;
pub use gravity::gravity_torques;
pub use jacobian::{
    frame_bias_acceleration, frame_jacobian, point_jacobian, point_linear_jacobian,
};
pub use kinematics::{forward_kinematics, forward_kinematics_placements, frame_point, frame_pose};
pub use rnea::{bias_forces, rnea};

use crate::model::Model;
use nalgebra::DVector;

/// A vector argument of the wrong length, or with a non-finite entry, or inputs for which `M(q)` is
/// not numerically positive definite.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// `M(q)` could not be factored: masses or inertias so extreme (e.g. 1e308 kg) that the matrix is
    /// not numerically positive definite.
    #[error("M(q) is not numerically positive definite (extreme masses or inertias in the model)")]
    MassMatrixNotPositiveDefinite,
    /// The result overflowed (inputs or model values so large that `M`, `h` or `q̈` are not finite).
    #[error("{what} is not finite: the inputs or the model's masses are too large for f64")]
    NonFiniteResult {
        /// The quantity, e.g. `qddot`.
        what: &'static str,
    },
    /// Wrong length.
    #[error("{what} has {got} entries, the model has {expected} joints")]
    Length {
        /// Which argument (`q`, `qdot`, …).
        what: &'static str,
        /// The model's joint count.
        expected: usize,
        /// The argument's length.
        got: usize,
    },
    /// NaN or infinite entry.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// 0-based index.
        index: usize,
        /// The value.
        value: f64,
    },
}

/// Check that `v` has one finite entry per joint of `model`.
pub fn check_vector(model: &Model, what: &'static str, v: &DVector<f64>) -> Result<(), InputError> {
    if v.len() != model.nv() {
        return Err(InputError::Length {
            what,
            expected: model.nv(),
            got: v.len(),
        });
    }
    match v.as_slice().iter().position(|x| !x.is_finite()) {
        Some(index) => Err(InputError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}
