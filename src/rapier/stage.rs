//! The stage around a teaching experiment: a floor and a pedestal under the plate, and colliders for the
//! robot's links from their URDF `<visual>` primitives. With [`RapierSettings::stage_collisions`]
//! (default off) the Rapier world contains them, so an arm left running after its impact comes to rest on
//! the plate, the pedestal or the floor instead of passing through them; the teaching scenes turn it on.
//! The impact itself is unchanged: the links are clear of the plate when the sphere touches it
//! (`tests/rapier_stage.rs` compares the first report of every Panda experiment with and without).
//!
//! Geometry (world frame, z up): the floor is the half-space below `z = min(0, plate bottom)`; the
//! pedestal, when the plate's bottom is more than 1 mm above the floor, is a square column of
//! [`PEDESTAL_HALF_SIDE_M`] from the floor to the plate's bottom, under the plate's centre. The plugin's
//! visuals draw the same floor and pedestal from [`Stage::for_plate`].

use crate::contact::Plate;
use nalgebra::Vector3;

/// Half side of the pedestal's square column \[m\]: 6 cm (a 12 cm post under the plate's centre, clear
/// of the arm, which reaches over the plate from the robot's side).
pub const PEDESTAL_HALF_SIDE_M: f64 = 0.06;

/// Floor height and pedestal of the stage under a plate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage {
    /// Height of the floor's surface, world z \[m\].
    pub floor_z: f64,
    /// The pedestal: centre and half extents (world-axis aligned) \[m\], or `None` when the plate lies on
    /// the floor.
    pub pedestal: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl Stage {
    /// The stage under `plate` (its pose at build time).
    pub fn for_plate(plate: &Plate) -> Self {
        let c = plate.pose.translation.vector;
        let bottom = c.z - plate.half_extents.z;
        let floor_z = bottom.min(0.0);
        let h = bottom - floor_z;
        let pedestal = (h > 1e-3).then(|| {
            (
                Vector3::new(c.x, c.y, floor_z + h / 2.0),
                Vector3::new(PEDESTAL_HALF_SIDE_M, PEDESTAL_HALF_SIDE_M, h / 2.0),
            )
        });
        Self { floor_z, pedestal }
    }
}
