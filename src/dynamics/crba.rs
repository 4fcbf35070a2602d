//! Composite-rigid-body algorithm (Featherstone 2008, ch. 6, Table 6.2), world-frame form.
//!
//! With all quantities in world coordinates the composite inertia of the subtree at body `i` is the plain
//! sum `Iᶜ_i = I_i + Σ_{children c} Iᶜ_c` (no transforms are needed), and the joint-space inertia matrix
//! is `M_ij = S_jᵀ Iᶜ_i S_i` for every `j` on the path from `i` to the base (`M_ji = M_ij`), zero for
//! joints in different branches. This is the link-side `M(q)` of eq (2), without motor inertia.

use super::{Data, InputError, check_vector, kinematics::forward_kinematics_unchecked};
use crate::model::Model;
use multiversion::multiversion;
use nalgebra::{DMatrix, DVector};

/// Compute `M(q)` [kg·m², symmetric positive definite] into `data.mass_matrix` (runs forward
/// kinematics first) and return it.
pub fn crba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
) -> Result<&'a DMatrix<f64>, InputError> {
    check_vector(model, "q", q)?;
    forward_kinematics_unchecked(model, data, q);
    crba_after_kinematics(model, data);
    Ok(&data.mass_matrix)
}

/// CRBA on the body poses already in `data` (from a forward-kinematics call at the same `q`).
#[multiversion(targets("x86_64+avx+avx2"))]
pub(crate) fn crba_after_kinematics(model: &Model, data: &mut Data) {
    let n = model.nv();
    data.composite.copy_from_slice(&data.inertia_world);
    for i in (0..n).rev() {
        if let Some(p) = model.joints[i].parent {
            let c = data.composite[i];
            data.composite[p].add(&c);
        }
    }
    let m = data.mass_matrix.as_mut_slice(); // column-major: (r, c) at c * n + r
    m.fill(0.0);
    for i in 0..n {
        let s_i = &data.motion_subspace[i];
        let f = data.composite[i].mul_motion(s_i);
        m[i * n + i] = s_i.dot(&f);
        let mut j = model.joints[i].parent;
        while let Some(k) = j {
            let v = data.motion_subspace[k].dot(&f);
            m[k * n + i] = v;
            m[i * n + k] = v;
            j = model.joints[k].parent;
        }
    }
}
