//! The articulated-body algorithm (Featherstone 2008, §7.3, Table 7.1), O(n) forward dynamics
//! `q̈ = M(q)⁻¹ (τ − h(q, q̇))` without forming `M`, in world coordinates at the world origin (the
//! base-coordinate form of §7.3, so no transforms between bodies):
//!
//! 1. outward: `v_i = v_λ(i) + S_i q̇_i`, `c_i = v_i ×ₘ S_i q̇_i` (`Ṡ_i = v_i × S_i` in world coordinates),
//!    `I^A_i = I_i`, `p^A_i = v_i ×* I_i v_i`;
//! 2. inward: `U_i = I^A_i S_i`, `D_i = S_iᵀ U_i`, `u_i = τ_i − S_iᵀ p^A_i`, then the parent gets
//!    `I^a = I^A_i − U_i U_iᵀ / D_i` and `p^a = p^A_i + I^a c_i + U_i u_i / D_i`;
//! 3. outward: `a'_i = a_λ(i) + c_i` (`a_0 = −g`: gravity as a base acceleration, as in the RNEA),
//!    `q̈_i = (u_i − U_iᵀ a'_i) / D_i`, `a_i = a'_i + S_i q̈_i`.
//!
//! Checked against CRBA + RNEA + Cholesky to 1e-10 in `tests/dynamics.rs`.

use super::{Data, InputError, check_vector, kinematics::forward_kinematics_unchecked};
use crate::model::Model;
use crate::spatial::{Force, Motion, SpatialInertia};
use multiversion::multiversion;
use nalgebra::{DVector, Matrix3, Matrix6, Vector3, Vector6};

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The 6 × 6 matrix of a spatial inertia, mapping `(ω, v_O)` to `(n_O, f)`:
/// `[[I_O, h×], [−h×, m 1]]` (the matrix of [`SpatialInertia::mul_motion`]).
fn matrix(i: &SpatialInertia) -> Matrix6<f64> {
    let hx = skew(&i.h);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&i.i_o);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-hx));
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * i.mass));
    m
}

fn m6(m: &Motion) -> Vector6<f64> {
    Vector6::new(m.ang.x, m.ang.y, m.ang.z, m.lin.x, m.lin.y, m.lin.z)
}

fn f6(f: &Force) -> Vector6<f64> {
    Vector6::new(f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z)
}

/// ABA workspace, one entry per body (in [`Data`]).
#[derive(Clone, Debug, Default)]
pub(crate) struct AbaBuffers {
    inertia: Vec<Matrix6<f64>>,
    bias: Vec<Vector6<f64>>,
    c: Vec<Vector6<f64>>,
    u_vec: Vec<Vector6<f64>>,
    d: Vec<f64>,
    u: Vec<f64>,
    a: Vec<Vector6<f64>>,
}

impl AbaBuffers {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            inertia: vec![Matrix6::zeros(); n],
            bias: vec![Vector6::zeros(); n],
            c: vec![Vector6::zeros(); n],
            u_vec: vec![Vector6::zeros(); n],
            d: vec![0.0; n],
            u: vec![0.0; n],
            a: vec![Vector6::zeros(); n],
        }
    }
}

/// Joint accelerations [rad/s²] into `data.qddot` by the articulated-body algorithm, for torques `tau`
/// \[N·m\] at `(q, q̇)` (gravity included). Allocation-free.
pub fn aba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qdot: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<&'a DVector<f64>, InputError> {
    check_vector(model, "q", q)?;
    check_vector(model, "qdot", qdot)?;
    check_vector(model, "tau", tau)?;
    forward_kinematics_unchecked(model, data, q);
    aba_after_kinematics(model, data, qdot, tau)?;
    Ok(&data.qddot)
}

/// ABA on the kinematics already in `data` (a forward-kinematics call at the same `q`).
#[multiversion(targets("x86_64+avx+avx2"))]
pub(crate) fn aba_after_kinematics(
    model: &Model,
    data: &mut Data,
    qdot: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<(), InputError> {
    let n = model.nv();
    let b = &mut data.aba;
    for i in 0..n {
        let s = data.motion_subspace[i];
        let vp = match model.joints[i].parent {
            Some(p) => data.velocity[p],
            None => Motion::zero(),
        };
        let sqd = Motion {
            ang: s.ang * qdot[i],
            lin: s.lin * qdot[i],
        };
        let v = Motion {
            ang: vp.ang + sqd.ang,
            lin: vp.lin + sqd.lin,
        };
        data.velocity[i] = v;
        b.c[i] = m6(&v.cross_motion(&sqd));
        let inertia = &data.inertia_world[i];
        b.inertia[i] = matrix(inertia);
        b.bias[i] = f6(&v.cross_force(&inertia.mul_motion(&v)));
    }
    for i in (0..n).rev() {
        let s = m6(&data.motion_subspace[i]);
        let u_vec = b.inertia[i] * s;
        let d = s.dot(&u_vec);
        if !(d.is_finite() && d > 0.0) {
            return Err(InputError::MassMatrixNotPositiveDefinite);
        }
        let u = tau[i] - s.dot(&b.bias[i]);
        b.u_vec[i] = u_vec;
        b.d[i] = d;
        b.u[i] = u;
        if let Some(p) = model.joints[i].parent {
            let ia = b.inertia[i] - u_vec * (u_vec.transpose() / d);
            let pa = b.bias[i] + ia * b.c[i] + u_vec * (u / d);
            b.inertia[p] += ia;
            b.bias[p] += pa;
        }
    }
    let g = model.gravity;
    let a0 = Vector6::new(0.0, 0.0, 0.0, -g.x, -g.y, -g.z);
    for i in 0..n {
        let ap = match model.joints[i].parent {
            Some(p) => b.a[p],
            None => a0,
        };
        let a1 = ap + b.c[i];
        let qdd = (b.u[i] - b.u_vec[i].dot(&a1)) / b.d[i];
        data.qddot[i] = qdd;
        b.a[i] = a1 + m6(&data.motion_subspace[i]) * qdd;
    }
    if !data.qddot.iter().all(|x| x.is_finite()) {
        return Err(InputError::NonFiniteResult { what: "qddot" });
    }
    Ok(())
}
