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
    /// Sphere–plate contact from our kinematics at the current `q` (within 5 cm), with Rapier's link
    /// velocity.
    pub(super) fn contact_geometry(&mut self) -> Option<EndEffectorContact> {
        self.contact_geometry_with(false)
    }

    /// [`RapierWorld::contact_geometry`], with the coupling's velocity `coupling.qd_sync` if `sync`.
    pub(super) fn contact_geometry_with(&mut self, sync: bool) -> Option<EndEffectorContact> {
        let model = &self.robot.model;
        dynamics::kinematics::forward_kinematics_unchecked(model, &mut self.ws.data, &self.q);
        self.contact_geometry_after_kinematics(sync)
    }

    /// [`RapierWorld::contact_geometry_with`] on the kinematics already in `ws.data` (current at `q`).
    pub(super) fn contact_geometry_after_kinematics(
        &mut self,
        sync: bool,
    ) -> Option<EndEffectorContact> {
        end_effector_contact(
            &self.robot,
            &self.env.plate,
            &self.ws.data,
            if sync {
                &self.coupling.qd_sync
            } else {
                &self.qd
            },
            0.05,
            &mut self.ws.jac,
        )
    }

    /// Pipeline steps for the next physics period `T` in Hunt–Crossley contact
    /// ([`RapierSettings::adaptive_contact_substeps`](super::RapierSettings::adaptive_contact_substeps)).
    /// With the explicit couplings the contact force is explicit in each step `h`, so `h` must stay well
    /// inside the explicit stability limits of the contact's linearisation, `ω h < 2` and `γ h < 2`
    /// (steps: `⌈max(ω, γ) T / 0.25⌉`, 8× inside). The implicit coupling takes the force into its solve
    /// by backward Euler, stable at any step, and resolves the contact's fastest rate to one radian per
    /// step (`⌈max(ω, γ, γ_t) T⌉` with the explicit friction's rate `γ_t = μ f_N / (v_s m)`: the
    /// Hunt–Crossley gross q̇⁺ of `panda_type01` is within 0.043 °/s of the simulator's; 0.079 with half
    /// as many steps, 0.138 with a quarter). Here `ω = √(k/m)`,
    /// `γ = c/m`. From eq (6) at the deepest penetration the period can reach,
    /// `δ* = δ + max(δ̇, 0) T`: the stiffness `k = η k_c δ*^(η−1) (1 + (d_c/k_c) max(δ̇, 0))`, the damping
    /// `c = d_c δ*^η`, and the link-side mass the contact sees along its normal,
    /// `m = 1 / (nᵀ J M(q)⁻¹ Jᵀ n)` (CRBA, Cholesky; the motors are behind the springs on this time
    /// scale). Steps at least `coupling_substeps` and at most `contact_substeps`. At the impact the
    /// approach speed makes `δ*` deep and the count is the most (20 on `panda_type01` with the explicit
    /// coupling); resting on the plate it falls toward `coupling_substeps`.
    pub(super) fn contact_substeps_for_period(&mut self) -> usize {
        let (lo, hi) = (
            self.settings.coupling_substeps,
            self.settings
                .contact_substeps
                .max(self.settings.coupling_substeps),
        );
        let Some(c) = self.contact_geometry() else {
            return hi;
        };
        let implicit = self.settings.coupling == super::Coupling::Implicit;
        let period = 1.0 / self.settings.physics_hz;
        let rate = (-c.normal_velocity()).max(0.0);
        let depth = c.penetration.max(0.0) + rate * period;
        // m = 1 / (nᵀ J M⁻¹ Jᵀ n) at the current q (kinematics current from contact_geometry)
        let model = &self.robot.model;
        let data = &mut self.ws.data;
        crate::dynamics::crba::crba_after_kinematics(model, data);
        data.chol.copy_from(&data.mass_matrix);
        if !crate::dynamics::cholesky::factor_in_place(&mut data.chol) {
            return hi;
        }
        let jac = &self.ws.jac;
        // nᵀ J M⁻¹ Jᵀ n = |L⁻¹ Jᵀ n|² with M = L Lᵀ (data.qddot as scratch: no allocation)
        let w = &mut data.qddot;
        normal_row(jac, &c.normal, w.as_mut_slice());
        crate::dynamics::cholesky::forward_substitute(&data.chol, w.as_mut_slice());
        let inv_mass = w.norm_squared();
        if !(inv_mass.is_finite() && inv_mass > 0.0) || depth <= 0.0 {
            return if depth <= 0.0 { lo } else { hi };
        }
        let law = &self.env.contact_law;
        let eta = law.exponent;
        let k = eta
            * law.stiffness
            * depth.powf(eta - 1.0)
            * (1.0 + law.damping / law.stiffness * rate);
        let c_damp = law.damping * depth.powf(eta);
        let mut fastest = (k * inv_mass).sqrt().max(c_damp * inv_mass);
        if implicit {
            // the tangential Coulomb force stays explicit: its rate μ f_N / (v_s m), at the force of
            // the deepest penetration
            let fr = &self.env.friction;
            let f_n = law.normal_force(depth, rate);
            fastest = fastest.max(fr.mu * f_n * inv_mass / fr.slip_velocity);
        }
        // explicit force: 8× inside the stability limits; implicit: one radian of the fastest rate
        let limit = if implicit { 1.0 } else { 0.25 };
        let steps = (fastest * period / limit).ceil();
        if steps.is_finite() {
            (steps as usize).clamp(lo, hi)
        } else {
            hi
        }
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

    /// Whether Rapier's contact acted in the step just taken: a contact point at or below zero
    /// distance, or one that took an impulse. The second catches Rapier's speculative contact, which
    /// stops the sphere in the step before it would pass the plate, while the point is still apart
    /// (regression: with one pipeline step per period the contact start was found a period late, after
    /// the impulse, so the report's q̇⁻ was the post-impact velocity in part: 1.7 °/s on joint 6 of
    /// `panda_type01`).
    pub(super) fn rapier_touching(&self) -> bool {
        self.physics
            .narrow_phase
            .contact_pair(self.physics.hooks.sphere, self.physics.hooks.plate)
            .is_some_and(|p| {
                p.manifolds().iter().any(|m| {
                    m.points
                        .iter()
                        .any(|c| c.dist <= 0.0 || c.data.impulse > 0.0)
                })
            })
    }
}

/// The contact normal's joint row `Jᵀ n` [m] into `out`, from the point Jacobian `jac` (6 × n, linear
/// rows first, as `end_effector_contact` writes it).
pub(super) fn normal_row(jac: &nalgebra::DMatrix<f64>, normal: &Vector3<f64>, out: &mut [f64]) {
    for (j, o) in out.iter_mut().enumerate() {
        *o = jac[(0, j)] * normal.x + jac[(1, j)] * normal.y + jac[(2, j)] * normal.z;
    }
}
