//! The sphere–plate contact as the Rapier world tracks it: the geometry from our kinematics (shared
//! with the simulator: [`end_effector_contact`]), Rapier's contact pair, and the [`ContactState`]
//! shown to callers (point, normal, force, the impulse since the contact started).

use super::RapierWorld;
use crate::contact::{EndEffectorContact, end_effector_contact};
use crate::dynamics;
use nalgebra::Vector3;

/// The sphere–plate contact as the engine sees it, for display and for callers that react to contact:
/// the current contact or, once it has ended, the last one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactState {
    /// Whether the sphere touches the plate now.
    pub active: bool,
    /// Time of the contact start \[s\].
    pub start_time: f64,
    /// Contact point on the plate surface, world frame \[m\].
    pub point: Vector3<f64>,
    /// Unit normal out of the plate, world frame.
    pub normal: Vector3<f64>,
    /// Penetration depth of the sphere into the plate \[m\] (positive in contact).
    pub penetration: f64,
    /// Normal contact force of the last pipeline step \[N\]: Hunt–Crossley (6), or Rapier's normal impulse
    /// divided by the step.
    pub normal_force: f64,
    /// Normal impulse accumulated since the contact start [N·s] (`∫ f_n dt`). Beware comparing it with
    /// the rigid map's `Λ_N` (eqs 12–13): on the Panda the contact first takes an impulse close to `Λ_N`
    /// of `M + B_θ` within 0.5 ms, then the joint springs keep pushing the links onto the plate for a few
    /// ms more (`tests/rapier.rs` prints the history).
    pub impulse: f64,
    /// End time of the contact \[s\], `None` while it lasts.
    pub end_time: Option<f64>,
}

impl RapierWorld {
    /// Sphere–plate contact from our kinematics at the current `q` (within 5 cm).
    pub(super) fn contact_geometry(&mut self) -> Option<EndEffectorContact> {
        let model = &self.robot.model;
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut self.ws.data, &self.q);
        end_effector_contact(
            &self.robot,
            &self.env.plate,
            &self.ws.data,
            &self.qd,
            0.05,
            &mut self.ws.jac,
        )
    }

    /// Normal impulse Rapier's solver applied between the sphere and the plate in the last pipeline step [N·s].
    pub(super) fn rapier_impulse(&self) -> f64 {
        self.physics
            .narrow_phase
            .contact_pair(self.physics.hooks.sphere, self.physics.hooks.plate)
            .map_or(0.0, |p| p.total_impulse_magnitude())
    }

    /// Update the contact state after a pipeline step of length `h`.
    /// `t` is the start of the pipeline step \[s\].
    pub(super) fn update_contact_state(
        &mut self,
        t: f64,
        now: bool,
        hc: bool,
        h: f64,
        geom: Option<EndEffectorContact>,
    ) {
        let impulse = if hc {
            // the force of apply_forces acted over the whole step
            self.last_force * h
        } else {
            self.rapier_impulse()
        };
        if now {
            let start = !self.touching_sub;
            let st = self.contact_state.get_or_insert(ContactState {
                active: true,
                start_time: t,
                point: Vector3::zeros(),
                normal: Vector3::z(),
                penetration: 0.0,
                normal_force: 0.0,
                impulse: 0.0,
                end_time: None,
            });
            if start {
                st.start_time = t;
                st.impulse = 0.0;
            }
            st.active = true;
            st.end_time = None;
            st.impulse += impulse;
            st.normal_force = impulse / h;
            if let Some(g) = geom {
                st.point = g.point;
                st.normal = g.normal;
                st.penetration = g.penetration;
            }
        } else if let Some(st) = self.contact_state.as_mut() {
            if st.active {
                st.end_time = Some(t);
            }
            st.active = false;
            st.normal_force = 0.0;
            if let Some(g) = geom {
                st.penetration = g.penetration;
            }
        }
        self.touching_sub = now;
    }

    pub(super) fn rapier_touching(&self) -> bool {
        self.physics
            .narrow_phase
            .contact_pair(self.physics.hooks.sphere, self.physics.hooks.plate)
            .is_some_and(|p| {
                p.manifolds()
                    .iter()
                    .any(|m| m.points.iter().any(|c| c.dist <= 0.0))
            })
    }
}
