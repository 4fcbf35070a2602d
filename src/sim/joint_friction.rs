//! Joint friction on the link side of the series-elastic joint (off unless a scenario sets it):
//!
//! `τ_f,j(q̇_j) = f_v,j q̇_j + f_c,j tanh(q̇_j / ω_s)
//!             + φ1_j / (1 + exp(−φ2_j (q̇_j + φ3_j))) − φ1_j / (1 + exp(−φ2_j φ3_j))`,
//!
//! subtracted from the joint torque that drives the link (eq 2 becomes `τ_J − τ_f`). The last two
//! terms are the sigmoid model Gaz et al. (2019) identified on the Panda (supplementary Table I;
//! `τ_f(0) = 0`; [`SigmoidFriction::gaz2019_panda`]); the viscous and regularised Coulomb terms are a
//! generic alternative.
//!
//! **Which side of the spring.** Gaz et al. identified the friction from the link-side torque sensors
//! (`τ_J`) against the link velocity `q̇`: what they measured is the friction between the torque
//! sensor and the link output, so it acts on the link side, with `q̇`. Gear and motor friction before
//! the sensor is inside the torque loop (eq 4b), which rejects it; the paper's "stopped by its own
//! joint friction" is the link-side part. Both simulators apply it in the same place.

use serde::{Deserialize, Serialize};

/// The sigmoid friction of Gaz et al. (2019): `φ1 / (1 + exp(−φ2 (q̇ + φ3))) − φ1 / (1 + exp(−φ2 φ3))`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SigmoidFriction {
    /// `φ1` per joint \[N·m\].
    pub phi1: Vec<f64>,
    /// `φ2` per joint \[s/rad\] (≥ 0).
    pub phi2: Vec<f64>,
    /// `φ3` per joint \[rad/s\].
    pub phi3: Vec<f64>,
}

impl SigmoidFriction {
    /// The Panda's parameters identified by Gaz et al. (2019), supplementary Table I "Estimated joint
    /// friction parameters" (the same numbers are in their `get_FrictionTorque.m`; transcribed in
    /// `shared/reference/panda_dynamics_gaz2019.json`, key `friction`).
    pub fn gaz2019_panda() -> Self {
        Self {
            phi1: vec![0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489],
            phi2: vec![5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336],
            phi3: vec![
                0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526,
            ],
        }
    }

    /// The friction torque of joint `j` at link velocity `qdot` \[N·m\].
    pub fn torque(&self, j: usize, qdot: f64) -> f64 {
        self.torque_with_offset(j, qdot, self.offset(j))
    }

    /// The constant term `φ1 σ(φ2 φ3)` of joint `j` [N·m] (the torque at rest is zero).
    pub fn offset(&self, j: usize) -> f64 {
        self.phi1[j] * sigmoid(self.phi2[j] * self.phi3[j])
    }

    /// [`SigmoidFriction::torque`] with its constant term `offset` ([`SigmoidFriction::offset`])
    /// computed once by the caller: the same value, one `exp` instead of two.
    pub fn torque_with_offset(&self, j: usize, qdot: f64, offset: f64) -> f64 {
        sigmoid_term(self.phi1[j], self.phi2[j], self.phi3[j], offset, qdot)
    }

    /// `∂τ/∂q̇` of joint `j` at `qdot`: `φ1 φ2 σ (1 − σ)` with `σ = σ(φ2 (q̇ + φ3))` [N·m·s/rad].
    pub fn slope(&self, j: usize, qdot: f64) -> f64 {
        let s = sigmoid(self.phi2[j] * (qdot + self.phi3[j]));
        self.phi1[j] * self.phi2[j] * s * (1.0 - s)
    }
}

/// `φ1 σ(φ2 (q̇ + φ3)) − offset` [N·m]: the sigmoid model's torque with its constant part given.
#[inline(always)]
fn sigmoid_term(phi1: f64, phi2: f64, phi3: f64, offset: f64, qdot: f64) -> f64 {
    phi1 * sigmoid(phi2 * (qdot + phi3)) - offset
}

/// The logistic function `1 / (1 + e^(−x))`.
fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Joint friction of every joint (the terms left empty are off).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFriction {
    /// Viscous coefficients `f_v` per joint \[N·m·s/rad\]; empty: none.
    #[serde(default)]
    pub viscous: Vec<f64>,
    /// Coulomb levels `f_c` per joint \[N·m\]; empty: none.
    #[serde(default)]
    pub coulomb: Vec<f64>,
    /// Regularisation speed `ω_s` of the Coulomb term \[rad/s\] (> 0); default 0.01.
    #[serde(default = "default_coulomb_speed")]
    pub coulomb_speed: f64,
    /// The sigmoid model of Gaz et al. (2019); `None`: off.
    #[serde(default)]
    pub sigmoid: Option<SigmoidFriction>,
}

fn default_coulomb_speed() -> f64 {
    0.01
}

/// A joint-friction parameter that does not fit the robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum JointFrictionError {
    /// A vector with another length than the robot's joints.
    #[error("joint_friction.{parameter}: {got} values for {expected} joints")]
    Length {
        /// The parameter.
        parameter: &'static str,
        /// Joints of the robot.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A value out of range.
    #[error("joint_friction.{parameter}[{joint}] = {value} {expected}")]
    Value {
        /// The parameter.
        parameter: &'static str,
        /// The joint (0-based).
        joint: usize,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
}

impl JointFriction {
    /// Only the sigmoid model of Gaz et al. (2019) for the Panda.
    pub fn gaz2019_panda() -> Self {
        Self {
            viscous: Vec::new(),
            coulomb: Vec::new(),
            coulomb_speed: default_coulomb_speed(),
            sigmoid: Some(SigmoidFriction::gaz2019_panda()),
        }
    }

    /// Check the parameters against a robot of `n` joints: every given vector has `n` finite values,
    /// `f_v ≥ 0`, `f_c ≥ 0`, `ω_s > 0`, `φ2 ≥ 0`.
    pub fn validate(&self, n: usize) -> Result<(), JointFrictionError> {
        let check = |parameter: &'static str,
                     v: &[f64],
                     optional: bool,
                     ok: fn(f64) -> bool,
                     expected: &'static str| {
            if optional && v.is_empty() {
                return Ok(());
            }
            if v.len() != n {
                return Err(JointFrictionError::Length {
                    parameter,
                    expected: n,
                    got: v.len(),
                });
            }
            match v.iter().position(|x| !ok(*x)) {
                Some(joint) => Err(JointFrictionError::Value {
                    parameter,
                    joint,
                    value: v[joint],
                    expected,
                }),
                None => Ok(()),
            }
        };
        let nonneg = |x: f64| x.is_finite() && x >= 0.0;
        check(
            "viscous",
            &self.viscous,
            true,
            nonneg,
            "must be finite and >= 0",
        )?;
        check(
            "coulomb",
            &self.coulomb,
            true,
            nonneg,
            "must be finite and >= 0",
        )?;
        if !(self.coulomb_speed.is_finite() && self.coulomb_speed > 0.0) {
            return Err(JointFrictionError::Value {
                parameter: "coulomb_speed",
                joint: 0,
                value: self.coulomb_speed,
                expected: "must be finite and > 0 (rad/s)",
            });
        }
        if let Some(s) = &self.sigmoid {
            check(
                "sigmoid.phi1",
                &s.phi1,
                false,
                f64::is_finite,
                "must be finite",
            )?;
            check(
                "sigmoid.phi2",
                &s.phi2,
                false,
                nonneg,
                "must be finite and >= 0",
            )?;
            check(
                "sigmoid.phi3",
                &s.phi3,
                false,
                f64::is_finite,
                "must be finite",
            )?;
        }
        Ok(())
    }

    /// The friction torque of joint `j` at link velocity `qdot` \[N·m\], opposing the motion in the
    /// sense of the identified model; a validated friction has every index.
    pub fn torque(&self, j: usize, qdot: f64) -> f64 {
        self.torque_with_offset(j, qdot, self.sigmoid_offset(j))
    }

    /// The sigmoid term's constant part of joint `j` [N·m] (0 without a sigmoid term), for
    /// [`JointFriction::torque_with_offset`].
    pub fn sigmoid_offset(&self, j: usize) -> f64 {
        self.sigmoid.as_ref().map_or(0.0, |s| s.offset(j))
    }

    /// [`JointFriction::torque`] with the sigmoid's constant part ([`JointFriction::sigmoid_offset`])
    /// computed once by the caller (the simulator's stages): the same value, one `exp` fewer.
    pub fn torque_with_offset(&self, j: usize, qdot: f64, sigmoid_offset: f64) -> f64 {
        self.row(j, sigmoid_offset).torque(qdot, self.coulomb_speed)
    }

    /// Joint `j`'s terms as one row, the sigmoid's constant part given ([`FrictionTable`]'s rows).
    fn row(&self, j: usize, sigmoid_offset: f64) -> FrictionRow {
        FrictionRow {
            viscous: self.viscous.get(j).copied(),
            coulomb: self.coulomb.get(j).copied(),
            sigmoid: self
                .sigmoid
                .as_ref()
                .map(|s| (s.phi1[j], s.phi2[j], s.phi3[j], sigmoid_offset)),
        }
    }

    /// `∂τ_f,j/∂q̇_j` at `qdot` [N·m·s/rad]: `f_v + (f_c/ω_s) sech²(q̇/ω_s) + φ1 φ2 σ (1 − σ)` (the
    /// linearisation of the Rapier world's implicit coupling).
    pub fn slope(&self, j: usize, qdot: f64) -> f64 {
        let mut d = 0.0;
        if let Some(fv) = self.viscous.get(j) {
            d += fv;
        }
        if let Some(fc) = self.coulomb.get(j) {
            let th = (qdot / self.coulomb_speed).tanh();
            d += fc / self.coulomb_speed * (1.0 - th * th);
        }
        if let Some(s) = &self.sigmoid {
            d += s.slope(j, qdot);
        }
        d
    }
}

/// A validated [`JointFriction`] laid out joint by joint for the simulator's stages: each joint's
/// terms and the sigmoid's constant part in one row, so a stage reads one row per joint without index
/// checks and with the sigmoid's constant part computed once. [`JointFriction::torque_with_offset`]
/// evaluates the same rows, so the two give the same bits.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FrictionTable {
    rows: Vec<FrictionRow>,
    /// `ω_s` \[rad/s\].
    coulomb_speed: f64,
}

/// One joint's friction terms (`None`: the term is off), the one place their sum is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FrictionRow {
    /// `Some(f_v)` \[N·m·s/rad\].
    viscous: Option<f64>,
    /// `Some(f_c)` \[N·m\].
    coulomb: Option<f64>,
    /// `Some((φ1, φ2, φ3, φ1 σ(φ2 φ3)))`.
    sigmoid: Option<(f64, f64, f64, f64)>,
}

impl FrictionTable {
    /// The table of `f` for `n` joints (`f` validated for `n`: [`JointFriction::validate`]).
    pub(crate) fn new(f: &JointFriction, n: usize) -> Self {
        let rows = (0..n).map(|j| f.row(j, f.sigmoid_offset(j))).collect();
        Self {
            rows,
            coulomb_speed: f.coulomb_speed,
        }
    }

    /// Subtract each joint's friction at `qdot` [rad/s] from `tau` [N·m] (eq 2's `τ_J − τ_f`).
    #[inline]
    pub(crate) fn subtract(&self, qdot: &[f64], tau: &mut [f64]) {
        for ((t, qd), row) in tau.iter_mut().zip(qdot).zip(&self.rows) {
            *t -= row.torque(*qd, self.coulomb_speed);
        }
    }
}

impl FrictionRow {
    #[inline]
    fn torque(&self, qdot: f64, coulomb_speed: f64) -> f64 {
        let mut t = 0.0;
        if let Some(fv) = self.viscous {
            t += fv * qdot;
        }
        if let Some(fc) = self.coulomb {
            t += fc * (qdot / coulomb_speed).tanh();
        }
        if let Some((phi1, phi2, phi3, offset)) = self.sigmoid {
            t += sigmoid_term(phi1, phi2, phi3, offset, qdot);
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The simulator's table gives the bits of `torque`, with every combination of terms (its rows and
    /// their precomputed offsets in the joints' order).
    #[test]
    fn friction_table_equals_torque_bit_for_bit() {
        let full = JointFriction {
            viscous: vec![0.3, 0.0, 1.5, 0.02, 0.1, 0.7, 0.05],
            coulomb: vec![0.8, 0.1, 0.0, 2.0, 0.4, 0.3, 0.9],
            coulomb_speed: 0.02,
            sigmoid: Some(SigmoidFriction::gaz2019_panda()),
        };
        let mut cases = vec![full.clone()];
        for mask in 0..7u8 {
            let mut f = full.clone();
            if mask & 1 == 0 {
                f.viscous.clear();
            }
            if mask & 2 == 0 {
                f.coulomb.clear();
            }
            if mask & 4 == 0 {
                f.sigmoid = None;
            }
            cases.push(f);
        }
        for f in &cases {
            let table = FrictionTable::new(f, 7);
            for k in 0..400 {
                let qd: Vec<f64> = (0..7)
                    .map(|j| (k as f64 - 200.0) * 0.013 + j as f64 * 1e-3)
                    .collect();
                let mut tau = vec![1.25; 7];
                table.subtract(&qd, &mut tau);
                for j in 0..7 {
                    let want = 1.25 - f.torque(j, qd[j]);
                    assert_eq!(tau[j].to_bits(), want.to_bits(), "joint {j}, q̇ {}", qd[j]);
                }
            }
        }
    }

    /// `slope` against a central difference of `torque`, every term on.
    #[test]
    fn slope_matches_a_central_difference() {
        let f = JointFriction {
            viscous: vec![0.3; 7],
            coulomb: vec![0.8; 7],
            coulomb_speed: 0.05,
            sigmoid: Some(SigmoidFriction::gaz2019_panda()),
        };
        for j in 0..7 {
            for qd in [-1.0, -0.04, 0.0, 0.02, 0.5] {
                let e = 1e-6;
                let fd = (f.torque(j, qd + e) - f.torque(j, qd - e)) / (2.0 * e);
                let d = f.slope(j, qd);
                assert!(
                    (d - fd).abs() < 1e-6 * (1.0 + d.abs()),
                    "joint {j} at {qd}: {d} vs {fd}"
                );
            }
        }
    }

    /// The sigmoid against its formula, written out independently, and `τ_f(0) = 0`.
    #[test]
    fn gaz_sigmoid_matches_its_formula() {
        let f = SigmoidFriction::gaz2019_panda();
        for j in 0..7 {
            assert_eq!(f.torque(j, 0.0), 0.0);
            for qd in [-2.0, -0.3, -0.01, 0.01, 0.3, 2.0] {
                let (p1, p2, p3): (f64, f64, f64) = (f.phi1[j], f.phi2[j], f.phi3[j]);
                let want = p1 / (1.0 + (-p2 * (qd + p3)).exp()) - p1 / (1.0 + (-p2 * p3).exp());
                assert!((f.torque(j, qd) - want).abs() < 1e-15, "joint {j}, {qd}");
                assert!(
                    f.torque(j, qd) * qd > 0.0,
                    "dissipative: opposes the motion"
                );
            }
        }
        // joint 4 at 1 rad/s: 1.2794 (1/(1 + e^(-5.5903 * 1.036194)) - 1/(1 + e^(-5.5903 * 0.036194)))
        // = 0.571313 N m (evaluated separately in Python)
        assert!(
            (f.torque(3, 1.0) - 0.571313).abs() < 1e-6,
            "{}",
            f.torque(3, 1.0)
        );
    }

    #[test]
    fn validation_names_the_parameter_and_joint() {
        let mut f = JointFriction::gaz2019_panda();
        assert!(f.validate(7).is_ok());
        assert!(matches!(
            f.validate(3),
            Err(JointFrictionError::Length {
                parameter: "sigmoid.phi1",
                ..
            })
        ));
        f.viscous = vec![0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        assert!(matches!(
            f.validate(7),
            Err(JointFrictionError::Value {
                parameter: "viscous",
                joint: 2,
                ..
            })
        ));
    }
}
