//! The [`Data`] workspace: every buffer the algorithms write, allocated once per model.

use super::spatial::{Force, Motion, SpatialInertia};
use crate::model::Model;
use nalgebra::{DMatrix, DVector, IsometryMatrix3};

/// Preallocated buffers for one [`Model`]; results of the last call live here (Pinocchio's `Data`).
/// Create one per model (and per thread).
#[derive(Clone, Debug)]
pub struct Data {
    /// World pose of each body frame (after [`forward_kinematics`](super::forward_kinematics)).
    pub body_pose: Vec<IsometryMatrix3<f64>>,
    /// Motion subspace `S_i` of each joint in world coordinates at the world origin.
    pub motion_subspace: Vec<Motion>,
    /// Spatial inertia of each body, world frame about the world origin.
    pub inertia_world: Vec<SpatialInertia>,
    /// Composite inertia of each subtree (CRBA).
    pub composite: Vec<SpatialInertia>,
    /// Body spatial velocities (RNEA, energy).
    pub velocity: Vec<Motion>,
    /// Body spatial accelerations (RNEA).
    pub acceleration: Vec<Motion>,
    /// Body spatial forces (RNEA).
    pub force: Vec<Force>,
    /// Joint-space mass matrix `M(q)` [kg·m²] (CRBA), link side only.
    pub mass_matrix: DMatrix<f64>,
    /// Joint torques from [`rnea`](super::rnea) [N·m].
    pub tau: DVector<f64>,
    /// Joint accelerations from [`forward_dynamics`](super::forward_dynamics) [rad/s²].
    pub qddot: DVector<f64>,
    /// Jacobian buffer, 6 × n (rows: linear x, y, z, then angular x, y, z).
    pub jacobian: DMatrix<f64>,
    /// Cholesky factor workspace.
    pub(crate) chol: DMatrix<f64>,
    /// Articulated-body buffers.
    pub(crate) aba: super::aba::AbaBuffers,
}

impl Data {
    /// Allocate the workspace for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.nv();
        Self {
            body_pose: vec![IsometryMatrix3::identity(); n],
            motion_subspace: vec![Motion::zero(); n],
            inertia_world: vec![SpatialInertia::zero(); n],
            composite: vec![SpatialInertia::zero(); n],
            velocity: vec![Motion::zero(); n],
            acceleration: vec![Motion::zero(); n],
            force: vec![Force::default(); n],
            mass_matrix: DMatrix::zeros(n, n),
            tau: DVector::zeros(n),
            qddot: DVector::zeros(n),
            jacobian: DMatrix::zeros(6, n),
            chol: DMatrix::zeros(n, n),
            aba: super::aba::AbaBuffers::new(n),
        }
    }
}
