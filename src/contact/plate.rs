//! The impacted plate: a fixed finite cuboid, and its contact with the end-effector sphere through
//! a closed form checked against parry3d-f64 (penetration δ, outward normal, contact point).

use crate::convert::{from_glam_vec, to_glam_pose, to_glam_vec};

/// The largest Coulomb friction coefficient μ the scenarios and worlds accept: ten times that of
/// rubber on dry concrete (≈ 1). Beyond it the error-controlled contact step stalls (μ = 1e9 hung the
/// planar world just before contact).
pub const MAX_MU: f64 = 10.0;
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use parry3d_f64::shape::{Ball, Cuboid};

/// A fixed cuboid plate.
#[derive(Clone, Debug, PartialEq)]
pub struct Plate {
    /// Pose of the plate's centre in the world \[m\].
    pub pose: IsometryMatrix3<f64>,
    /// Half side lengths along the plate's axes \[m\] (all > 0).
    pub half_extents: Vector3<f64>,
}

/// Geometry of a sphere–plate contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateContact {
    /// Signed penetration δ \[m\] (> 0 in contact, < 0 the gap).
    pub penetration: f64,
    /// Unit normal out of the plate, towards the sphere (world).
    pub normal: Vector3<f64>,
    /// Deepest point of the sphere (world) \[m\]: where the force is applied.
    pub point: Vector3<f64>,
}

impl Plate {
    /// A plate centred at `centre` with full side lengths `size`, oriented by roll-pitch-yaw `rpy` \[rad\].
    pub fn new(centre: Vector3<f64>, size: Vector3<f64>, rpy: Vector3<f64>) -> Self {
        Self {
            pose: IsometryMatrix3::from_parts(
                Translation3::from(centre),
                Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z),
            ),
            half_extents: size * 0.5,
        }
    }

    /// World position of the top face's centre (its +z face).
    pub fn top_centre(&self) -> Vector3<f64> {
        (self.pose * nalgebra::Point3::new(0.0, 0.0, self.half_extents.z)).coords
    }

    /// Contact of a sphere (centre `centre` in the world, radius `radius`) with the plate, if their gap is
    /// below `prediction` \[m\] (0: touching or penetrating only).
    ///
    /// Closed form (the closest point of a box, Ericson 2005, §5.1.3): with the centre `c` in the plate's
    /// frame and `b = clamp(c, −h, h)` its closest point on the box, outside the box the normal is
    /// `(c − b)/|c − b|` and the gap `|c − b| − r`; inside, the face of least depth gives the normal and
    /// the penetration `r + depth`. The deepest point of the sphere is `c − r n`. Agrees with parry3d's
    /// `query::contact` (test `closed_form_agrees_with_parry`: bound 1e-12 m, measured 3.6e-16 m over
    /// 18 290 contacts), at a fraction of its cost: the
    /// simulator queries it at every derivative evaluation in contact.
    pub fn sphere_contact(
        &self,
        centre: &Vector3<f64>,
        radius: f64,
        prediction: f64,
    ) -> Option<PlateContact> {
        let rot = self.pose.rotation.matrix();
        let local = rot.transpose() * (centre - self.pose.translation.vector);
        let h = &self.half_extents;
        let closest = Vector3::new(
            local.x.clamp(-h.x, h.x),
            local.y.clamp(-h.y, h.y),
            local.z.clamp(-h.z, h.z),
        );
        let d = local - closest;
        let dist2 = d.norm_squared();
        let (normal_local, dist) = if dist2 > 0.0 {
            let dist = dist2.sqrt();
            (d / dist, dist - radius)
        } else {
            // the centre inside the box: leave through the face of least depth
            let mut best = (h.x - local.x.abs(), 0usize);
            for (axis, depth) in [(1, h.y - local.y.abs()), (2, h.z - local.z.abs())] {
                if depth < best.0 {
                    best = (depth, axis);
                }
            }
            let mut n = Vector3::zeros();
            n[best.1] = if local[best.1] < 0.0 { -1.0 } else { 1.0 };
            (n, -best.0 - radius)
        };
        if dist.is_nan() || dist > prediction {
            return None;
        }
        let normal = rot * normal_local;
        Some(PlateContact {
            penetration: -dist,
            normal,
            point: centre - normal * radius,
        })
    }

    /// The same contact through parry3d-f64's `query::contact` (the reference of the closed form in
    /// [`Plate::sphere_contact`]).
    pub fn sphere_contact_parry(
        &self,
        centre: &Vector3<f64>,
        radius: f64,
        prediction: f64,
    ) -> Option<PlateContact> {
        let plate_pose = to_glam_pose(&self.pose);
        let ball_pose = parry3d_f64::math::Pose::from_translation(to_glam_vec(centre));
        let c = parry3d_f64::query::contact(
            &plate_pose,
            &Cuboid::new(to_glam_vec(&self.half_extents)),
            &ball_pose,
            &Ball::new(radius),
            prediction,
        )
        .ok()
        .flatten()?;
        Some(PlateContact {
            penetration: -c.dist,
            normal: from_glam_vec(c.normal1),
            point: from_glam_vec(c.point2),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cross-algorithm check: the closed form against parry over centres around, above, beside, below
    /// and inside a tilted plate (corners, edges and faces), for both the gap and the normal.
    #[test]
    fn closed_form_agrees_with_parry() {
        let plate = Plate::new(
            Vector3::new(0.6, -0.1, 0.5),
            Vector3::new(0.5, 0.3, 0.02),
            Vector3::new(0.2, -0.3, 0.7),
        );
        let r = 0.03;
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut compared, mut inside) = (0, 0);
        let (mut worst, mut worst_normal): (f64, f64) = (0.0, 0.0);
        for _ in 0..20_000 {
            let local = Vector3::new(0.35 * next(), 0.22 * next(), 0.06 * next());
            let centre = (plate.pose * nalgebra::Point3::from(local)).coords;
            let ours = plate.sphere_contact(&centre, r, 0.05);
            let theirs = plate.sphere_contact_parry(&centre, r, 0.05);
            match (ours, theirs) {
                (Some(a), Some(b)) => {
                    compared += 1;
                    if a.penetration > r {
                        inside += 1;
                    }
                    worst = worst
                        .max((a.penetration - b.penetration).abs())
                        .max((a.point - b.point).norm());
                    worst_normal = worst_normal.max((a.normal - b.normal).norm());
                }
                (None, None) => {}
                (a, b) => panic!("at {local:?}: closed form {a:?}, parry {b:?}"),
            }
        }
        println!(
            "{compared} contacts compared ({inside} with the centre inside), worst {worst:.2e} m, normal {worst_normal:.2e}"
        );
        assert!(compared > 5_000 && inside > 100, "{compared}, {inside}");
        assert!(worst < 1e-12, "worst difference {worst} m");
        assert!(
            worst_normal < 1e-9,
            "worst normal difference {worst_normal}"
        );
    }
}
