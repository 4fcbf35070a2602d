//! Per-joint actuator parameters of the flexible-joint model, eqs (1)–(5).
//!
//! Joint `i` has a spring `τ = K(θ − q)` (eq 1) of stiffness `k` with damping `d` (the `D K⁻¹ τ̇`
//! term of eqs 2–3), a motor of inertia `b_ρ` (reflected through the gear), and a low-level torque loop
//! (eq 4b) `τ_act = u + K_T(u − τ_m) − K_S τ̇_m` with `K_S = K_T D K⁻¹`. With that loop the motor side
//! behaves as `B_θ θ̈ + τ + D K⁻¹ τ̇ = u` (eq 5), `B_θ = B_ρ (I + K_T)⁻¹`, so the motor appears with the
//! smaller inertia `b_θ = b_ρ / (1 + k_T)`.

use super::InertiaVariant;
use nalgebra::DVector;

/// Default torque-sensor low-pass cut-off \[Hz\] (the paper's Sec. III: 300 Hz).
pub const DEFAULT_SENSOR_CUTOFF_HZ: f64 = 300.0;
/// Default low-level torque-loop rate \[Hz\] (the paper's Sec. III: 4 kHz).
pub const DEFAULT_TORQUE_LOOP_HZ: f64 = 4000.0;

/// Parameters of one series-elastic, torque-controlled joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointActuator {
    /// Joint name (as in the URDF).
    pub joint: String,
    /// Spring stiffness `k` [N·m/rad], eq (1).
    pub stiffness: f64,
    /// Spring damping `d` [N·m·s/rad], eqs (2)–(3).
    pub damping: f64,
    /// Motor inertia `b_ρ` reflected through the gear [kg·m²], eq (3).
    pub motor_inertia: f64,
    /// Torque-loop proportional gain `k_T` [-], eq (4b): `k_T = b_ρ / b_θ − 1`.
    pub torque_gain: f64,
    /// Apparent motor inertia `b_θ = b_ρ / (1 + k_T)` [kg·m²], eq (5).
    pub apparent_inertia: f64,
    /// First-order low-pass cut-off of the torque measurement \[Hz\]; default 300.
    pub sensor_cutoff_hz: f64,
    /// Rate of the low-level torque loop \[Hz\] (zero-order hold between updates); default 4000.
    pub torque_loop_hz: f64,
}

impl JointActuator {
    /// Spring torque `τ = k (θ − q)` [N·m], eq (1).
    #[inline]
    pub fn spring_torque(&self, theta: f64, q: f64) -> f64 {
        self.stiffness * (theta - q)
    }

    /// Rate of the measured torque through the first-order sensor low-pass,
    /// `τ̇_m = 2π f_c (τ − τ_m)` [N·m/s].
    #[inline]
    pub fn sensor_rate(&self, tau: f64, tau_measured: f64) -> f64 {
        2.0 * std::f64::consts::PI * self.sensor_cutoff_hz * (tau - tau_measured)
    }

    /// The motor inertia that variant `v` adds to `M` on this joint [kg·m²]: 0, `b_ρ` or `b_θ`.
    pub fn inertia_of(&self, v: InertiaVariant) -> f64 {
        match v {
            InertiaVariant::Link => 0.0,
            InertiaVariant::MotorRho => self.motor_inertia,
            InertiaVariant::MotorTheta => self.apparent_inertia,
        }
    }

    /// Derivative torque gain `k_S = k_T d / k` \[s\], eq (4).
    pub fn derivative_gain(&self) -> f64 {
        self.torque_gain * self.damping / self.stiffness
    }
}

/// An actuator operation with an argument out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ActuatorError {
    /// A torque-gain factor that is negative or not finite.
    #[error("torque-gain factor {0}: must be finite and >= 0")]
    TorqueGainFactor(f64),
    /// A gain vector of the wrong length ([`ActuatorParams::with_gains`]).
    #[error("{gain}: {got} values for {expected} joints")]
    GainCount {
        /// `stiffness`, `damping` or `torque_gain`.
        gain: &'static str,
        /// Joints of the robot.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A gain out of range ([`ActuatorParams::with_gains`]).
    #[error("{gain}[{joint}] ('{name}') = {value}: {expected}")]
    Gain {
        /// `stiffness`, `damping` or `torque_gain`.
        gain: &'static str,
        /// Joint index.
        joint: usize,
        /// Joint name.
        name: String,
        /// The value.
        value: f64,
        /// The range.
        expected: &'static str,
    },
}

/// The actuators of all joints, in the model's joint order.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorParams {
    /// One entry per joint.
    pub joints: Vec<JointActuator>,
}

impl ActuatorParams {
    /// Diagonal of `B_ρ` [kg·m²].
    pub fn b_rho(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.joints.len(),
            self.joints.iter().map(|j| j.motor_inertia),
        )
    }
    /// Diagonal of `B_θ` [kg·m²].
    pub fn b_theta(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.joints.len(),
            self.joints.iter().map(|j| j.apparent_inertia),
        )
    }
    /// Diagonal of the motor inertia that variant `v` adds to `M` (zero, `B_ρ` or `B_θ`) [kg·m²].
    pub fn motor_inertia(&self, v: InertiaVariant) -> DVector<f64> {
        DVector::from_iterator(
            self.joints.len(),
            self.joints.iter().map(|j| j.inertia_of(v)),
        )
    }
    /// Diagonal of `K` [N·m/rad].
    pub fn stiffness(&self) -> DVector<f64> {
        DVector::from_iterator(self.joints.len(), self.joints.iter().map(|j| j.stiffness))
    }
    /// Diagonal of `D` [N·m·s/rad].
    pub fn damping(&self) -> DVector<f64> {
        DVector::from_iterator(self.joints.len(), self.joints.iter().map(|j| j.damping))
    }
    /// Diagonal of `K_T` [-].
    pub fn torque_gain(&self) -> DVector<f64> {
        DVector::from_iterator(self.joints.len(), self.joints.iter().map(|j| j.torque_gain))
    }

    /// The same actuators with the given spring stiffnesses `k` [N·m/rad] (finite, > 0), spring
    /// dampings `d` [N·m·s/rad] (finite, ≥ 0) and torque-loop gains `k_T` [-] (finite, ≥ 0), one per
    /// joint, and the apparent inertias of eq (5), `b_θ = b_ρ / (1 + k_T)`.
    pub fn with_gains(
        &self,
        stiffness: &[f64],
        damping: &[f64],
        torque_gain: &[f64],
    ) -> Result<ActuatorParams, ActuatorError> {
        let n = self.joints.len();
        for (gain, v) in [
            ("stiffness", stiffness),
            ("damping", damping),
            ("torque_gain", torque_gain),
        ] {
            if v.len() != n {
                return Err(ActuatorError::GainCount {
                    gain,
                    expected: n,
                    got: v.len(),
                });
            }
            let positive = gain == "stiffness";
            if let Some(j) = v
                .iter()
                .position(|x| !x.is_finite() || *x < 0.0 || (positive && *x == 0.0))
            {
                return Err(ActuatorError::Gain {
                    gain,
                    joint: j,
                    name: self.joints[j].joint.clone(),
                    value: v[j],
                    expected: if positive {
                        "must be finite and > 0"
                    } else {
                        "must be finite and >= 0"
                    },
                });
            }
        }
        let mut out = self.clone();
        for (i, j) in out.joints.iter_mut().enumerate() {
            j.stiffness = stiffness[i];
            j.damping = damping[i];
            j.torque_gain = torque_gain[i];
            j.apparent_inertia = j.motor_inertia / (1.0 + j.torque_gain);
        }
        Ok(out)
    }

    /// The same actuators with every torque-loop gain scaled, `k_T ← factor · k_T`, and the apparent
    /// inertia that follows from eq (5), `b_θ = b_ρ / (1 + k_T)`. `factor = 0` switches the torque loop
    /// off (`b_θ = b_ρ`); `K_S = K_T D K⁻¹` follows `k_T`. Errors on a negative or non-finite factor.
    pub fn with_torque_gain_scaled(&self, factor: f64) -> Result<ActuatorParams, ActuatorError> {
        if !(factor.is_finite() && factor >= 0.0) {
            return Err(ActuatorError::TorqueGainFactor(factor));
        }
        let mut out = self.clone();
        for j in &mut out.joints {
            j.torque_gain *= factor;
            j.apparent_inertia = j.motor_inertia / (1.0 + j.torque_gain);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(kt: f64) -> ActuatorParams {
        ActuatorParams {
            joints: vec![JointActuator {
                joint: "j".into(),
                stiffness: 1.0e4,
                damping: 10.0,
                motor_inertia: 0.6,
                torque_gain: kt,
                apparent_inertia: 0.6 / (1.0 + kt),
                sensor_cutoff_hz: DEFAULT_SENSOR_CUTOFF_HZ,
                torque_loop_hz: DEFAULT_TORQUE_LOOP_HZ,
            }],
        }
    }

    #[test]
    fn new_gains_keep_eq5_and_bad_ones_name_the_joint() {
        let a = one(3.0).with_gains(&[2.0e4], &[5.0], &[1.0]).unwrap();
        let j = &a.joints[0];
        assert_eq!((j.stiffness, j.damping, j.torque_gain), (2.0e4, 5.0, 1.0));
        assert_eq!(j.apparent_inertia, 0.3);
        for (k, d, kt, needle) in [
            (0.0, 1.0, 1.0, "stiffness[0] ('j') = 0"),
            (1.0, -1.0, 1.0, "damping[0]"),
            (1.0, 1.0, f64::NAN, "torque_gain[0]"),
        ] {
            let e = one(3.0)
                .with_gains(&[k], &[d], &[kt])
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        }
        let e = one(3.0)
            .with_gains(&[1.0, 2.0], &[1.0], &[1.0])
            .unwrap_err();
        assert!(e.to_string().contains("2 values for 1 joints"), "{e}");
    }

    #[test]
    fn scaled_torque_gain_keeps_eq5() {
        let a = one(3.0);
        let off = a.with_torque_gain_scaled(0.0).unwrap();
        assert_eq!(
            off.joints[0].apparent_inertia, 0.6,
            "no loop: b_theta = b_rho"
        );
        let half = a.with_torque_gain_scaled(0.5).unwrap();
        assert!((half.joints[0].torque_gain - 1.5).abs() < 1e-15);
        assert!((half.joints[0].apparent_inertia - 0.6 / 2.5).abs() < 1e-15);
        assert!((half.joints[0].derivative_gain() - 1.5 * 10.0 / 1.0e4).abs() < 1e-15);
        assert!(a.with_torque_gain_scaled(-1.0).is_err());
        assert!(a.with_torque_gain_scaled(f64::NAN).is_err());
    }
}
