//! The one boundary between our nalgebra `f64` core and the glam types that parry3d-f64 and
//! rapier3d-f64 speak in their public API (glam through glamx). Component-wise, no precision loss.

use nalgebra::{IsometryMatrix3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Rotation, Vector};

/// nalgebra vector → glam `DVec3`.
#[inline]
pub fn to_glam_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// glam `DVec3` → nalgebra vector.
#[inline]
pub fn from_glam_vec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra unit quaternion → glam `DQuat`.
#[inline]
pub fn to_glam_rot(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// nalgebra isometry (rotation matrix + translation) → glam pose.
pub fn to_glam_pose(iso: &IsometryMatrix3<f64>) -> Pose {
    let q = UnitQuaternion::from_rotation_matrix(&iso.rotation);
    Pose::from_parts(to_glam_vec(&iso.translation.vector), to_glam_rot(&q))
}

/// glam quaternion → nalgebra unit quaternion.
#[inline]
pub fn from_glam_rot(q: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

/// glam pose → nalgebra isometry (rotation matrix + translation).
pub fn from_glam_pose(p: &Pose) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        nalgebra::Translation3::from(from_glam_vec(p.translation)),
        from_glam_rot(p.rotation).to_rotation_matrix(),
    )
}

/// nalgebra 3 × 3 matrix → glam `DMat3`.
pub fn to_glam_mat(m: &nalgebra::Matrix3<f64>) -> parry3d_f64::math::Matrix {
    parry3d_f64::math::Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}
