//! The time series a simulation records at its record rate (default 1 kHz, like the Franka interface).

use crate::actuation::ActuatorParams;
use std::fmt::Write;

/// One record instant, as both simulators push it ([`Recording::push`]); slices of n values.
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// Time \[s\].
    pub t: f64,
    /// Link positions \[rad\].
    pub q: &'a [f64],
    /// Link velocities [rad/s].
    pub qdot: &'a [f64],
    /// Motor positions \[rad\].
    pub theta: &'a [f64],
    /// Motor velocities [rad/s].
    pub theta_dot: &'a [f64],
    /// Held actuation torque [N·m].
    pub tau_act: &'a [f64],
    /// Held command [N·m].
    pub u: &'a [f64],
    /// Contact normal force \[N\].
    pub normal_force: f64,
    /// Penetration \[m\] (negative: the gap).
    pub penetration: f64,
}

/// Samples of a simulation, one row per record instant; vector channels are stored flat (n per row).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Number of joints.
    pub n: usize,
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Link positions q \[rad\].
    pub q: Vec<f64>,
    /// Link velocities q̇ [rad/s].
    pub qdot: Vec<f64>,
    /// Motor positions θ \[rad\].
    pub theta: Vec<f64>,
    /// Motor velocities θ̇ [rad/s].
    pub theta_dot: Vec<f64>,
    /// Spring torque τ = K(θ − q) [N·m].
    pub tau: Vec<f64>,
    /// Actuation torque τ_act (held) [N·m].
    pub tau_act: Vec<f64>,
    /// Commanded link torque u (held) [N·m].
    pub u: Vec<f64>,
    /// Contact normal force \[N\].
    pub normal_force: Vec<f64>,
    /// Penetration δ \[m\] (negative: the gap).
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

    /// Append a sample; the spring torque `τ = k (θ − q)` (eq 1) comes from `actuators`. A sample at
    /// or before the last recorded time is ignored (the final sample of a run can coincide with a
    /// periodic one).
    pub fn push(&mut self, s: Sample<'_>, actuators: &ActuatorParams) {
        if self.t.last().is_some_and(|&t| t >= s.t) {
            return;
        }
        self.t.push(s.t);
        self.q.extend_from_slice(s.q);
        self.qdot.extend_from_slice(s.qdot);
        self.theta.extend_from_slice(s.theta);
        self.theta_dot.extend_from_slice(s.theta_dot);
        for ((a, th), q) in actuators.joints.iter().zip(s.theta).zip(s.q) {
            self.tau.push(a.spring_torque(*th, *q));
        }
        self.tau_act.extend_from_slice(s.tau_act);
        self.u.extend_from_slice(s.u);
        self.normal_force.push(s.normal_force);
        self.penetration.push(s.penetration);
    }

    /// Drop the `k` oldest samples (all of them when `k` ≥ the length).
    pub fn drop_oldest(&mut self, k: usize) {
        let k = k.min(self.len());
        let n = self.n;
        self.t.drain(..k);
        for c in [
            &mut self.q,
            &mut self.qdot,
            &mut self.theta,
            &mut self.theta_dot,
            &mut self.tau,
            &mut self.tau_act,
            &mut self.u,
        ] {
            c.drain(..k * n);
        }
        self.normal_force.drain(..k);
        self.penetration.drain(..k);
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
        let mut out = Vec::new();
        self.write_csv_header(&mut out).expect("writing to memory");
        self.write_csv_rows(&mut out, 0..self.len())
            .expect("writing to memory");
        String::from_utf8(out).expect("ASCII")
    }

    /// The CSV header line of [`Recording::to_csv`].
    pub fn write_csv_header(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        let mut s = String::from("t");
        for prefix in ["q", "dq", "theta", "dtheta", "tau", "tau_act", "u"] {
            for j in 1..=self.n {
                let _ = write!(s, ",{prefix}{j}");
            }
        }
        s.push_str(",fn,delta\n");
        w.write_all(s.as_bytes())
    }

    /// The CSV lines of samples `rows` (as [`Recording::to_csv`] writes them), one line buffered at a
    /// time: a caller streaming a long run to a file holds no more than one line of text.
    pub fn write_csv_rows(
        &self,
        w: &mut impl std::io::Write,
        rows: std::ops::Range<usize>,
    ) -> std::io::Result<()> {
        let mut s = String::new();
        for i in rows {
            s.clear();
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
            w.write_all(s.as_bytes())?;
        }
        Ok(())
    }
}
