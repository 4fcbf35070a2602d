//! Regularised Coulomb friction for the continuous contact: `f_t = −μ f_N v_t / √(|v_t|² + v_s²)`.
//!
//! The slip-velocity scale `v_s` smooths the discontinuity of Coulomb's law at zero slip: below `v_s` the
//! force grows linearly with slip (viscous-like, slope `μ f_N / v_s`), above it the magnitude tends to
//! `μ f_N` (at `|v_t| = 10 v_s` it is 99.5 % of it). The default 1 mm/s is a hundredth of the paper's
//! impact speeds (≈ 0.1 m/s), so sliding impacts see full Coulomb friction.

use nalgebra::Vector3;

/// Regularised Coulomb friction. `Default`: μ = 0 (the paper's simulations use no tangential force),
/// `v_s` = 1e-3 m/s.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegularizedCoulomb {
    /// Friction coefficient μ ≥ 0 [-]; default 0.
    pub mu: f64,
    /// Slip-velocity scale `v_s` > 0 [m/s]; default 1e-3.
    pub slip_velocity: f64,
}

impl Default for RegularizedCoulomb {
    fn default() -> Self {
        Self {
            mu: 0.0,
            slip_velocity: 1e-3,
        }
    }
}

impl RegularizedCoulomb {
    /// Tangential force \[N\] (world frame) for normal force `f_n` ≥ 0 \[N\] and tangential slip velocity
    /// `v_t` [m/s] (the contact point's velocity relative to the surface, projected on the tangent plane).
    #[inline]
    pub fn force(&self, f_n: f64, v_t: &Vector3<f64>) -> Vector3<f64> {
        if self.mu == 0.0 || f_n <= 0.0 {
            return Vector3::zeros();
        }
        let s = (v_t.norm_squared() + self.slip_velocity * self.slip_velocity).sqrt();
        -v_t * (self.mu * f_n / s)
    }
}
