//! The impacted plate: a fixed finite cuboid, and its contact with the end-effector sphere through
//! parry3d-f64 (penetration δ, outward normal, contact point).

use crate::convert::{from_glam_vec, to_glam_pose, to_glam_vec};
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
    pub fn sphere_contact(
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
