//! The load-time check that a model's joint-space mass matrix is positive definite, for models with a
//! massless body or a body whose inertia tensor is singular (a point mass, a slender rod).
//!
//! The mass matrix is built here from body Jacobians, independently of [`crate::dynamics`]'s CRBA:
//!
//! `M(q) = Σ_b J_v,bᵀ m_b J_v,b + J_ω,bᵀ I_b J_ω,b`,
//!
//! where, for each joint `j` supporting body `b`, column `j` of the centre-of-mass Jacobian is
//! `ω_j × (c_b − p_j)` for a revolute joint (axis `ω_j` through `p_j`, world frame) or the axis for a
//! prismatic one, and column `j` of the angular Jacobian is `ω_j` (0 for prismatic); `I_b` is the body's
//! barycentric tensor in world axes. It is the kinetic energy `½ q̇ᵀ M q̇ = Σ_b ½ m_b |v_b|² + ½ ω_bᵀ I_b ω_b`
//! written in joint velocities (the paper's `M(q)` of eq (1)). A joint `k` is singular at `q` when the
//! `k`-th pivot of the Cholesky factorisation, `M_kk − Σ_{j<k} L_kj²`, is below `1e-12 · max_i M_ii`:
//! its motion moves no mass that the joints before it do not already move.

use super::{JointKind, Model};
use nalgebra::{DMatrix, IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

/// Pivot threshold relative to the largest diagonal entry of `M`.
const PIVOT_TOLERANCE: f64 = 1e-12;

/// The joint-space mass matrix at `q` \[kg·m², kg·m, kg\] by body Jacobians.
pub(crate) fn mass_matrix_by_jacobians(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let n = model.nv();
    // world pose of each joint frame after its motion, axis in world, point on the axis
    let mut poses: Vec<IsometryMatrix3<f64>> = Vec::with_capacity(n);
    let mut axes: Vec<Vector3<f64>> = Vec::with_capacity(n);
    for (i, j) in model.joints().iter().enumerate() {
        let parent = j.parent.map_or(IsometryMatrix3::identity(), |p| poses[p]);
        let before = parent * j.origin;
        let axis = before.rotation * j.axis.into_inner();
        let motion = match j.kind {
            JointKind::Prismatic => IsometryMatrix3::from_parts(
                Translation3::from(j.axis.into_inner() * q[i]),
                Rotation3::identity(),
            ),
            _ => IsometryMatrix3::from_parts(
                Translation3::identity(),
                Rotation3::from_axis_angle(&j.axis, q[i]),
            ),
        };
        poses.push(before * motion);
        axes.push(axis);
    }
    let mut m = DMatrix::zeros(n, n);
    let mut jv = vec![Vector3::zeros(); n];
    let mut jw = vec![Vector3::zeros(); n];
    for (b, body) in model.bodies().iter().enumerate() {
        let c = poses[b] * nalgebra::Point3::from(body.com);
        let r = poses[b].rotation.matrix();
        let inertia: Matrix3<f64> = r * body.inertia * r.transpose();
        let mut support = Vec::new();
        let mut k = Some(b);
        while let Some(j) = k {
            support.push(j);
            let (v, w) = match model.joints()[j].kind {
                JointKind::Prismatic => (axes[j], Vector3::zeros()),
                _ => (
                    axes[j].cross(&(c.coords - poses[j].translation.vector)),
                    axes[j],
                ),
            };
            jv[j] = v;
            jw[j] = w;
            k = model.joints()[j].parent;
        }
        for &j in &support {
            for &k in &support {
                m[(j, k)] += body.mass * jv[j].dot(&jv[k]) + jw[j].dot(&(inertia * jw[k]));
            }
        }
    }
    m
}

/// The first joint whose Cholesky pivot of `m` is below the tolerance, if any.
fn first_zero_pivot(m: &DMatrix<f64>) -> Option<usize> {
    let n = m.nrows();
    let scale = (0..n).map(|i| m[(i, i)].abs()).fold(0.0, f64::max);
    let tol = PIVOT_TOLERANCE * scale;
    let mut l = DMatrix::<f64>::zeros(n, n);
    for k in 0..n {
        let d = m[(k, k)] - (0..k).map(|j| l[(k, j)] * l[(k, j)]).sum::<f64>();
        if d.is_nan() || d <= tol {
            return Some(k);
        }
        let d = d.sqrt();
        l[(k, k)] = d;
        for i in k + 1..n {
            let s = m[(i, k)] - (0..k).map(|j| l[(i, j)] * l[(k, j)]).sum::<f64>();
            l[(i, k)] = s / d;
        }
    }
    None
}

/// A configuration for sample `s`: each joint at a quasi-random fraction of its range (finite
/// limits), of `[−π, π]` (revolute without limits) or of `[−1, 1]` m (prismatic without limits).
fn sample(model: &Model, s: usize) -> Vec<f64> {
    model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            // golden-ratio and √2 sequences: well spread, the same on every run
            let u =
                ((s + 1) as f64 * 0.618_033_988_749_895 + i as f64 * 0.414_213_562_373_095).fract();
            let (lo, hi) = if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                (j.limits.lower, j.limits.upper)
            } else if j.kind == JointKind::Prismatic {
                (-1.0, 1.0)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            lo + u * (hi - lo)
        })
        .collect()
}

/// The first joint at which `M(q)` is singular over `samples` configurations, with that
/// configuration; `None` when `M` is positive definite at all of them.
pub(crate) fn first_singular_joint(model: &Model, samples: usize) -> Option<(usize, Vec<f64>)> {
    (0..samples).find_map(|s| {
        let q = sample(model, s);
        first_zero_pivot(&mass_matrix_by_jacobians(model, &q)).map(|j| (j, q))
    })
}
