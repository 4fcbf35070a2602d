//! The plate as an entity: its `Transform` (pose in the robot's frame) and [`ImpactPlate`] (size, μ,
//! contact law, restitution) are pushed into every world that hits it whenever they change
//! (`RapierWorld::set_plate`, `set_friction`, `set_contact_law`, `set_restitution`, which the next
//! contact and its prediction use); the robot's [`ImpactMapStatus::notice`] says what changed.

use crate::{ImpactMapStatus, ImpactWorld};
use bevy::prelude::*;
use impact_map::contact::{HuntCrossley, Plate};
use impact_map::rapier::{ContactMode, RapierWorld};

/// The contact law between the end-effector sphere and a plate (reflected as an opaque value: its
/// Hunt–Crossley parameters are the core's type).
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(opaque, Debug, PartialEq, Clone)]
pub enum PlateContact {
    /// Rapier's rigid contact solver (inelastic unless [`ImpactPlate::restitution`] > 0).
    Rigid,
    /// The exponentially-extended Hunt–Crossley law, eq (6), with these parameters.
    HuntCrossley(HuntCrossley),
}

/// A plate the robots hit. Its `Transform` is its pose (centre and orientation, in the frame of the
/// robot that hits it \[m\]); scale is ignored. Change any field, or the `Transform`, at run time: the
/// next contact uses the new values.
#[derive(Component, Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Component, Debug, PartialEq, Clone)]
#[require(Transform)]
pub struct ImpactPlate {
    /// Half side lengths along the plate's axes \[m\], each finite and > 0.
    pub half_extents: Vec3,
    /// Coulomb friction coefficient μ of the sphere–plate pair [-], finite and ≥ 0 (the paper's
    /// experiments identify 0.3).
    pub mu: f64,
    /// Contact law.
    pub contact: PlateContact,
    /// Restitution `e` ∈ [0, 1] [-] of the rigid contact and of the prediction (eq 14; 0: the paper's
    /// inelastic impact).
    pub restitution: f64,
}

impl ImpactPlate {
    /// The plate a world currently hits, and its `Transform`.
    pub fn of_world(world: &RapierWorld) -> (Self, Transform) {
        let env = world.environment();
        let h = env.plate.half_extents;
        let plate = Self {
            half_extents: Vec3::new(h.x as f32, h.y as f32, h.z as f32),
            mu: env.friction.mu,
            contact: match world.settings().contact {
                ContactMode::HuntCrossley => PlateContact::HuntCrossley(env.contact_law),
                _ => PlateContact::Rigid,
            },
            restitution: world.settings().restitution,
        };
        (plate, crate::to_transform(&env.plate.pose))
    }
}

/// The plate values last pushed into a world, as the components hold them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlateSnapshot {
    pub(crate) plate: ImpactPlate,
    pub(crate) transform: Transform,
}

impl PlateSnapshot {
    pub(crate) fn of_world(world: &RapierWorld) -> Self {
        let (plate, transform) = ImpactPlate::of_world(world);
        Self { plate, transform }
    }
}

impl ImpactPlate {
    /// The core's plate for this component at pose `t` (f32 → f64; scale ignored).
    pub fn to_plate(&self, t: &Transform) -> Plate {
        let c = t.translation.as_dvec3();
        let r = t.rotation.as_dquat();
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            r.w, r.x, r.y, r.z,
        ));
        let h = self.half_extents.as_dvec3();
        Plate {
            pose: nalgebra::IsometryMatrix3::from_parts(
                nalgebra::Translation3::new(c.x, c.y, c.z),
                q.to_rotation_matrix(),
            ),
            half_extents: nalgebra::Vector3::new(h.x, h.y, h.z),
        }
    }
}

/// The values last pushed into `w` and its plate entity's values now, if they differ: an edit to
/// push. None if the plate entity is gone (the world keeps its last plate). The one rule of
/// [`sync_plates`] and of its run condition [`plates_edited`].
fn pending_edit(
    w: &ImpactWorld,
    plates: &Query<(&ImpactPlate, &Transform)>,
) -> Option<(PlateSnapshot, PlateSnapshot)> {
    let (p, t) = plates.get(w.plate).ok()?;
    let now = PlateSnapshot {
        plate: *p,
        transform: *t,
    };
    w.applied
        .filter(|before| *before != now)
        .map(|before| (before, now))
}

/// Run condition of [`sync_plates`]: some world's plate entity was edited ([`pending_edit`]). It
/// skips the system, and the executor's hand-off of it to a worker thread, in the runs without an
/// edit.
pub(crate) fn plates_edited(
    worlds: Query<&ImpactWorld>,
    plates: Query<(&ImpactPlate, &Transform)>,
) -> bool {
    worlds.iter().any(|w| pending_edit(w, &plates).is_some())
}

/// Push what changed on each world's plate entity into the world (`Prepare`).
pub(crate) fn sync_plates(
    mut worlds: Query<(&mut ImpactWorld, &mut ImpactMapStatus)>,
    plates: Query<(&ImpactPlate, &Transform)>,
) {
    for (mut w, mut status) in &mut worlds {
        let Some((before, now)) = pending_edit(&w, &plates) else {
            continue;
        };
        let (p, t) = (&now.plate, &now.transform);
        w.applied = Some(now);
        let world = &mut w.world;
        let mut changes = Vec::new();
        let mut errors = Vec::new();
        if before.transform != now.transform || before.plate.half_extents != p.half_extents {
            match world.set_plate(&p.to_plate(t)) {
                Ok(()) => changes.push(format!(
                    "plate centre ({:.3}, {:.3}, {:.3}) m",
                    t.translation.x, t.translation.y, t.translation.z
                )),
                Err(e) => errors.push(e.to_string()),
            }
        }
        if before.plate.mu != p.mu {
            match world.set_friction(p.mu) {
                Ok(()) => changes.push(format!("mu {:.2} -> {:.2}", before.plate.mu, p.mu)),
                Err(e) => errors.push(e.to_string()),
            }
        }
        if before.plate.contact != p.contact {
            let (mode, law, name) = match p.contact {
                PlateContact::Rigid => (
                    ContactMode::Rapier,
                    world.environment().contact_law,
                    "rigid".to_string(),
                ),
                PlateContact::HuntCrossley(law) => (
                    ContactMode::HuntCrossley,
                    law,
                    format!("Hunt-Crossley k_c {:.2e}", law.stiffness),
                ),
            };
            match world.set_contact_law(mode, &law) {
                Ok(()) => changes.push(format!("contact {name}")),
                Err(e) => errors.push(e.to_string()),
            }
        }
        if before.plate.restitution != p.restitution {
            match world.set_restitution(p.restitution) {
                Ok(()) => changes.push(format!("e {:.2}", p.restitution)),
                Err(e) => errors.push(e.to_string()),
            }
        }
        let t_now = world.time();
        if !changes.is_empty() {
            status.notice = Some(format!(
                "t = {t_now:.3} s: {}; used from the next contact",
                changes.join(", ")
            ));
        }
        if !errors.is_empty() {
            status.error = Some(format!("plate edit refused: {}", errors.join("; ")));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tilted plate survives the trip through its components (f64 → `Transform` → f64) to f32
    /// precision: the quaternion's component order is right both ways.
    #[test]
    fn a_tilted_plate_round_trips_through_its_transform() {
        let plate = Plate::new(
            nalgebra::Vector3::new(0.6, -0.1, 0.5),
            nalgebra::Vector3::new(0.5, 0.3, 0.02),
            nalgebra::Vector3::new(0.1, -0.2, 0.3),
        );
        let h = plate.half_extents;
        let component = ImpactPlate {
            half_extents: Vec3::new(h.x as f32, h.y as f32, h.z as f32),
            mu: 0.3,
            contact: PlateContact::Rigid,
            restitution: 0.0,
        };
        let back = component.to_plate(&crate::to_transform(&plate.pose));
        let dr = (back.pose.rotation.matrix() - plate.pose.rotation.matrix()).amax();
        let dt = (back.pose.translation.vector - plate.pose.translation.vector).amax();
        let dh = (back.half_extents - plate.half_extents).amax();
        assert!(dr < 1e-6 && dt < 1e-6 && dh < 1e-6, "{dr} {dt} {dh}");
    }
}
