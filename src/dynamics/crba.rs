//! Composite-rigid-body algorithm (Featherstone 2008, ch. 6, Table 6.2), world-frame form.
//!
//! With all quantities in world coordinates the composite inertia of the subtree at body `i` is the plain
//! sum `Iᶜ_i = I_i + Σ_{children c} Iᶜ_c` (no transforms are needed), and the joint-space inertia matrix
//! is `M_ij = S_jᵀ Iᶜ_i S_i` for every `j` on the path from `i` to the base (`M_ji = M_ij`), zero for
//! joints in different branches. This is the link-side `M(q)` of eq (2), without motor inertia.

use super::{Data, InputError, check_vector, kinematics::forward_kinematics_unchecked};
use crate::model::Model;
use crate::spatial::SpatialInertia;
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
    if model.serial_chain {
        // Iᶜ_i = I_i + Iᶜ_(i+1), outward from the last body: no copy first
        let mut below: Option<SpatialInertia> = None;
        for (c, body) in data.composite.iter_mut().zip(&data.inertia_world).rev() {
            *c = *body;
            if let Some(b) = &below {
                c.add(b);
            }
            below = Some(*c);
        }
    } else {
        data.composite.copy_from_slice(&data.inertia_world);
        for i in (0..n).rev() {
            if let Some(p) = model.joints[i].parent {
                let c = data.composite[i];
                data.composite[p].add(&c);
            }
        }
    }
    if model.serial_chain {
        macro_rules! chain {
            ($($n:literal)*) => {
                match n {
                    $($n => return chain_entries::<$n>(data),)*
                    _ => {}
                }
            };
        }
        chain!(1 2 3 4 5 6 7 8);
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

/// The entries `M_ki = S_kᵀ F_i`, `F_i = Iᶜ_i S_i`, of a serial chain of `N` joints (joint `k`
/// supports body `i` for every `k ≤ i`), with every size known to the compiler: the forces `F_i` by
/// components (six rows of `N`), then column `k` of the lower triangle, `M_ik` for `i ≥ k`, as six
/// scaled rows summed in [`Motion::dot`]'s order (`(ω·n) + (v·f)`, each left to right), so the
/// entries have the general loop's bits; the upper triangle is its mirror.
///
/// [`Motion::dot`]: crate::spatial::Motion::dot
#[inline(always)]
fn chain_entries<const N: usize>(data: &mut Data) {
    let subspace: &[_; N] = data.motion_subspace[..].try_into().expect("N subspaces");
    let composite: &[_; N] = data.composite[..].try_into().expect("N composites");
    let mut f = [[0.0; N]; 6];
    for i in 0..N {
        let fi = composite[i].mul_motion(&subspace[i]);
        for r in 0..3 {
            f[r][i] = fi.ang[r];
            f[r + 3][i] = fi.lin[r];
        }
    }
    let (cols, _) = data.mass_matrix.as_mut_slice().as_chunks_mut::<N>();
    let m: &mut [[f64; N]; N] = cols.try_into().expect("an N × N matrix");
    for k in 0..N {
        let s = &subspace[k];
        for i in k..N {
            m[k][i] = (s.ang.x * f[0][i] + s.ang.y * f[1][i] + s.ang.z * f[2][i])
                + (s.lin.x * f[3][i] + s.lin.y * f[4][i] + s.lin.z * f[5][i]);
        }
    }
    #[allow(clippy::needless_range_loop)] // the mirror reads and writes one array at (k, i), (i, k)
    for k in 0..N {
        for i in k + 1..N {
            m[i][k] = m[k][i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::from_urdf_str;

    #[test]
    fn the_serial_chain_entries_have_the_general_loops_bits() {
        let panda = include_str!("../../assets/panda.urdf");
        let chain = from_urdf_str(panda, std::path::Path::new("panda.urdf")).unwrap();
        assert!(chain.serial_chain);
        let mut general = chain.clone();
        general.serial_chain = false;
        let (mut a, mut b) = (Data::new(&chain), Data::new(&general));
        for s in [0.0, 0.4, -1.3, 2.9] {
            let q = DVector::from_fn(chain.nv(), |i, _| s * (1.0 - 0.2 * i as f64));
            crba(&chain, &mut a, &q).unwrap();
            crba(&general, &mut b, &q).unwrap();
            for (x, y) in a.mass_matrix.iter().zip(b.mass_matrix.iter()) {
                assert_eq!(x.to_bits(), y.to_bits(), "q = {q}");
            }
        }
    }

    /// Cross-algorithm check: CRBA against the load-time check's `Σ Jᵀ diag(m, I) J`
    /// (`model::mass_check`), on the Panda and on a branched tree with prismatic joints. Measured
    /// difference 6.6e-16 relative to the largest entry at worst; the bound is 2e-15.
    #[test]
    fn crba_equals_the_sum_over_body_jacobians() {
        let panda = include_str!("../../assets/panda.urdf");
        let tree = r#"<robot name="tree"><link name="b"/>
          <link name="a"><inertial><origin xyz="0.1 0 0.2" rpy="0.3 0.1 0"/><mass value="2"/><inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>
          <link name="c"><inertial><origin xyz="0 0.1 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
          <link name="d"><inertial><origin xyz="0 0 0.1"/><mass value="0.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial></link>
          <joint name="ja" type="continuous"><parent link="b"/><child link="a"/><axis xyz="0 0 1"/></joint>
          <joint name="jc" type="prismatic"><parent link="a"/><child link="c"/><origin xyz="0 0 0.3" rpy="0.5 0 0"/><axis xyz="1 0 1"/><limit lower="-1" upper="1"/></joint>
          <joint name="jd" type="revolute"><parent link="a"/><child link="d"/><origin xyz="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
        </robot>"#;
        for text in [panda, tree] {
            let model = from_urdf_str(text, std::path::Path::new("m.urdf")).unwrap();
            let mut data = Data::new(&model);
            for s in [0.0, 0.4, -1.3] {
                let q = DVector::from_fn(model.nv(), |i, _| s * (1.0 - 0.2 * i as f64));
                crba(&model, &mut data, &q).unwrap();
                let other = crate::model::mass_matrix_by_jacobians(&model, q.as_slice());
                let scale = data.mass_matrix.amax();
                let diff = (&data.mass_matrix - &other).amax() / scale;
                eprintln!("{} at s = {s}: {diff:e}", model.name());
                assert!(diff < 2e-15, "{} at q = {q}: {diff:e}", model.name());
            }
        }
    }
}
