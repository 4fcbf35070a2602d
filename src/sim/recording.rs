//! The time series a simulation records at its record rate (default 1 kHz, like the Franka interface).

use std::fmt::Write;

/// Samples of a simulation, one row per record instant; vector channels are stored flat (n per row).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Number of joints.
    pub n: usize,
    /// Time [s].
    pub t: Vec<f64>,
    /// Link positions q [rad].
    pub q: Vec<f64>,
    /// Link velocities q̇ [rad/s].
    pub qdot: Vec<f64>,
    /// Motor positions θ [rad].
    pub theta: Vec<f64>,
    /// Motor velocities θ̇ [rad/s].
    pub theta_dot: Vec<f64>,
    /// Spring torque τ = K(θ − q) [N·m].
    pub tau: Vec<f64>,
    /// Actuation torque τ_act (held) [N·m].
    pub tau_act: Vec<f64>,
    /// Commanded link torque u (held) [N·m].
    pub u: Vec<f64>,
    /// Contact normal force [N].
    pub normal_force: Vec<f64>,
    /// Penetration δ [m] (negative: the gap).
    pub penetration: Vec<f64>,
}

impl Recording {
    /// An empty recording for `n` joints.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            ..Default::default()
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Row `i` of a flat channel.
    pub fn row<'a>(&self, channel: &'a [f64], i: usize) -> &'a [f64] {
        &channel[i * self.n..(i + 1) * self.n]
    }

    /// Joint `j`'s samples of a flat channel.
    pub fn column(&self, channel: &[f64], j: usize) -> Vec<f64> {
        (0..self.len()).map(|i| channel[i * self.n + j]).collect()
    }

    /// CSV text: header `t,q1..qn,dq1..dqn,theta1..,dtheta1..,tau1..,tau_act1..,u1..,fn,delta`.
    pub fn to_csv(&self) -> String {
        let n = self.n;
        let mut s = String::from("t");
        for prefix in ["q", "dq", "theta", "dtheta", "tau", "tau_act", "u"] {
            for j in 1..=n {
                let _ = write!(s, ",{prefix}{j}");
            }
        }
        s.push_str(",fn,delta\n");
        for i in 0..self.len() {
            let _ = write!(s, "{}", self.t[i]);
            for ch in [
                &self.q,
                &self.qdot,
                &self.theta,
                &self.theta_dot,
                &self.tau,
                &self.tau_act,
                &self.u,
            ] {
                for v in self.row(ch, i) {
                    let _ = write!(s, ",{v}");
                }
            }
            let _ = writeln!(s, ",{},{}", self.normal_force[i], self.penetration[i]);
        }
        s
    }
}
