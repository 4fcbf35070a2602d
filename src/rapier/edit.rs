//! Changing the plate and its contact while the world runs: pose and size, Coulomb μ, the contact law
//! (Rapier's rigid solver or the Hunt–Crossley law of eq (6) with its parameters) and the restitution.
//! Each setter checks its value, changes Rapier's plate body and colliders and the world's
//! [`Environment`](crate::sim::Environment), and takes effect at the next physics period: the next
//! contact is resolved, and predicted by the monitor (eqs (9)–(16) with the new μ and e), with the new
//! values. A contact already under way goes on under the new values from the next period.

use super::{ContactMode, RapierError, RapierWorld};
use crate::contact::{HuntCrossley, Plate};
use crate::convert::to_glam_pose;
use rapier3d_f64::prelude::{ActiveHooks, SharedShape};

fn bad(setting: &'static str, value: f64, expected: &'static str) -> RapierError {
    RapierError::BadSetting {
        setting,
        value,
        expected,
    }
}

impl RapierWorld {
    /// Move and/or resize the plate: `plate.pose` (world, \[m\]) finite, `plate.half_extents` \[m\]
    /// finite and > 0.
    pub fn set_plate(&mut self, plate: &Plate) -> Result<(), RapierError> {
        for (setting, v) in [
            ("plate.half_extents.x", plate.half_extents.x),
            ("plate.half_extents.y", plate.half_extents.y),
            ("plate.half_extents.z", plate.half_extents.z),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(setting, v, "must be finite and > 0 m"));
            }
        }
        let t = plate.pose.translation.vector;
        for (setting, v) in [
            ("plate.centre.x", t.x),
            ("plate.centre.y", t.y),
            ("plate.centre.z", t.z),
        ] {
            if !v.is_finite() {
                return Err(bad(setting, v, "must be finite (m)"));
            }
        }
        if let Some(v) = plate.pose.rotation.matrix().iter().find(|v| !v.is_finite()) {
            return Err(bad("plate.rotation", *v, "must be finite"));
        }
        let h = plate.half_extents;
        let collider = self.physics.hooks.plate;
        let body = self.physics.colliders[collider]
            .parent()
            .expect("the plate collider has the plate body as parent");
        self.physics.bodies[body].set_position(to_glam_pose(&plate.pose), false);
        self.physics.colliders[collider].set_shape(SharedShape::cuboid(h.x, h.y, h.z));
        self.env.plate = plate.clone();
        Ok(())
    }

    /// Change the Coulomb friction coefficient μ (in [0, [`crate::contact::MAX_MU`]] [-]) of the sphere–plate pair: Rapier's
    /// colliders, the Hunt–Crossley tangential law and the monitor's prediction.
    pub fn set_friction(&mut self, mu: f64) -> Result<(), RapierError> {
        if !(mu.is_finite() && (0.0..=crate::contact::MAX_MU).contains(&mu)) {
            return Err(bad("plate.mu", mu, "must be in [0, contact::MAX_MU = 10]"));
        }
        let h = self.physics.hooks;
        self.physics.colliders[h.plate].set_friction(mu);
        self.physics.colliders[h.sphere].set_friction(mu);
        self.env.friction.mu = mu;
        Ok(())
    }

    /// Change the contact law: [`ContactMode::Rapier`] (rigid; `law` is kept for a later switch) or
    /// [`ContactMode::HuntCrossley`] with `law` (eq (6); checked by [`HuntCrossley::validate`]).
    pub fn set_contact_law(
        &mut self,
        mode: ContactMode,
        law: &HuntCrossley,
    ) -> Result<(), RapierError> {
        law.validate()?;
        let hooks = match mode {
            ContactMode::Rapier => ActiveHooks::empty(),
            ContactMode::HuntCrossley => ActiveHooks::FILTER_CONTACT_PAIRS,
        };
        let plate = self.physics.hooks.plate;
        self.physics.colliders[plate].set_active_hooks(hooks);
        self.settings.contact = mode;
        self.env.contact_law = *law;
        Ok(())
    }

    /// Change the restitution `e` ∈ [0, 1] [-] of Rapier's sphere–plate contact and of the monitor's
    /// prediction (eq (14) with `e`; 0 is the paper's inelastic impact). The Hunt–Crossley law has no
    /// restitution of its own: its damping sets the energy lost.
    pub fn set_restitution(&mut self, e: f64) -> Result<(), RapierError> {
        if !(0.0..=1.0).contains(&e) {
            return Err(bad("restitution", e, "must lie in [0, 1]"));
        }
        let h = self.physics.hooks;
        self.physics.colliders[h.plate].set_restitution(e);
        self.physics.colliders[h.sphere].set_restitution(e);
        self.settings.restitution = e;
        Ok(())
    }
}
