//! The exponentially-extended Hunt–Crossley normal force, eq (6) of the paper (Carvalho & Martins 2019,
//! ref. [23]):
//!
//! ```text
//!        ⎧ 0                              δ < 0            (no contact)
//! f_N =  ⎨ k_c δ^η + d_c δ^η δ̇            δ ≥ 0, δ̇ ≥ 0     (compression)
//!        ⎩ k_c exp((d_c / k_c) δ̇) δ^η     δ ≥ 0, δ̇ < 0     (restitution)
//! ```
//!
//! with penetration δ \[m\] and its rate δ̇ [m/s] (positive while penetrating deeper). Unlike the classical
//! Hunt–Crossley law `k_c δ^η + d_c δ^η δ̇`, the force never turns negative (no sticky pull) when the
//! bodies separate fast (`δ̇ < −k_c/d_c`), and it is continuous at `δ̇ = 0` and at `δ = 0`.

/// Parameters of eq (6). `Default`: the steel-plate values of the paper's Table I.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HuntCrossley {
    /// Nonlinear stiffness `k_c` [N/m^η]; default 3.2e9 (Table I).
    pub stiffness: f64,
    /// Damping factor `d_c` [N·s/m^(η+1)]; default 3.2e12 (Table I).
    pub damping: f64,
    /// Hertz exponent `η` [-] in [1, 3]; default 1.5 (Table I; 3/2 for a sphere on a plane).
    pub exponent: f64,
}

impl Default for HuntCrossley {
    fn default() -> Self {
        Self {
            stiffness: 3.2e9,
            damping: 3.2e12,
            exponent: 1.5,
        }
    }
}

impl HuntCrossley {
    /// Normal force `f_N ≥ 0` \[N\] for penetration `delta` \[m\] and penetration rate `delta_dot` [m/s],
    /// eq (6).
    #[inline]
    pub fn normal_force(&self, delta: f64, delta_dot: f64) -> f64 {
        if delta < 0.0 || delta.is_nan() {
            return 0.0;
        }
        let power = delta.powf(self.exponent);
        let elastic = self.stiffness * power;
        if delta_dot >= 0.0 {
            elastic + self.damping * power * delta_dot
        } else {
            elastic * (self.damping / self.stiffness * delta_dot).exp()
        }
    }

    /// `(f_N, ∂f_N/∂δ, ∂f_N/∂δ̇)` at `(delta, delta_dot)` [N, N/m, N·s/m] (eq 6 and its partial
    /// derivatives, both ≥ 0; zeros out of contact): the linearisation of the Rapier world's implicit
    /// coupling.
    pub fn force_and_derivatives(&self, delta: f64, delta_dot: f64) -> (f64, f64, f64) {
        if delta.is_nan() || delta <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let power = delta.powf(self.exponent);
        let d_power = self.exponent * power / delta;
        let elastic = self.stiffness * power;
        if delta_dot >= 0.0 {
            (
                elastic + self.damping * power * delta_dot,
                (self.stiffness + self.damping * delta_dot) * d_power,
                self.damping * power,
            )
        } else {
            let e = (self.damping / self.stiffness * delta_dot).exp();
            (
                elastic * e,
                self.stiffness * e * d_power,
                self.damping * e * power,
            )
        }
    }

    /// Whether the parameters are physical (finite, `k_c > 0`, `d_c ≥ 0`, `η ≥ 1`).
    pub fn validate(&self) -> Result<(), ContactLawError> {
        let bad = |parameter: &'static str, value: f64, expected: &'static str| {
            Err(ContactLawError {
                parameter,
                value,
                expected,
            })
        };
        // bounded (regression: a stiffness of 1e308 overflowed the contact force at the impact)
        if !(self.stiffness.is_finite() && self.stiffness > 0.0 && self.stiffness <= 1e15) {
            return bad(
                "stiffness k_c",
                self.stiffness,
                "must be finite, > 0 and at most 1e15 [N/m^eta] (Table I: 3.2e9)",
            );
        }
        if !(self.damping.is_finite() && self.damping >= 0.0 && self.damping <= 1e18) {
            return bad(
                "damping d_c",
                self.damping,
                "must be finite, >= 0 and at most 1e18 [N s/m^(eta+1)] (Table I: 3.2e12)",
            );
        }
        // η beyond 3 has no physical use and makes δ^η underflow to 0 N for micrometre penetrations
        // (regression: η = 1e308 let the sphere pass through the plate)
        if !(self.exponent.is_finite() && (1.0..=3.0).contains(&self.exponent)) {
            return bad(
                "exponent eta",
                self.exponent,
                "must be in [1, 3] (1.5: Hertz, a sphere on a plane)",
            );
        }
        Ok(())
    }
}

/// A contact-law parameter out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("contact {parameter} = {} {expected}", crate::util::Num(*.value))]
pub struct ContactLawError {
    /// The parameter, e.g. `stiffness k_c`.
    pub parameter: &'static str,
    /// Its value.
    pub value: f64,
    /// The valid range.
    pub expected: &'static str,
}
