//! Shared test helpers: a deterministic random generator and random states within joint limits.
#![allow(dead_code)]

use impact_map::Model;
use nalgebra::DVector;

/// SplitMix64: deterministic, dependency-free random numbers for tests.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Random joint positions within the model's limits (±π for unlimited joints).
    pub fn q(&mut self, model: &Model) -> DVector<f64> {
        DVector::from_iterator(
            model.nv(),
            model.joints().iter().map(|j| {
                let lo = j.limits.lower.max(-std::f64::consts::PI);
                let hi = j.limits.upper.min(std::f64::consts::PI);
                self.range(lo, hi)
            }),
        )
    }
    /// Random vector with entries in [-s, s).
    pub fn vec(&mut self, n: usize, s: f64) -> DVector<f64> {
        DVector::from_iterator(n, (0..n).map(|_| self.range(-s, s)))
    }
}

/// Apply byte edits `(position, byte, op)` to `text`: op 0 replaces, 1 deletes, 2 inserts (garbled
/// inputs for the loaders' property tests).
pub fn garble(text: &str, edits: &[(usize, u8, u8)]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(pos, b, op) in edits {
        if bytes.is_empty() {
            break;
        }
        let p = pos % bytes.len();
        match op {
            0 => bytes[p] = b,
            1 => {
                bytes.remove(p);
            }
            _ => bytes.insert(p, b),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// `n` random Panda states (seeded) whose end-effector sphere moves down onto a horizontal surface
/// faster than `min_speed` [m/s]: joint positions within the limits, velocities in [-1, 1) rad/s,
/// negated when the sphere would rise.
pub fn approaching_panda_states(
    n: usize,
    seed: u64,
    min_speed: f64,
) -> Vec<(DVector<f64>, DVector<f64>)> {
    use impact_map::predictor::{self, Contact, PredictorData, PredictorSettings};
    let robot = impact_map::assets::panda().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    let mut rng = Rng(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let q = rng.q(&robot.model);
        let mut qd = rng.vec(7, 1.0);
        let s = PredictorSettings::default();
        let p = predictor::predict(&robot.model, &mut data, &q, &qd, &contact, &s).unwrap();
        let vn = p.contact_velocity_minus.z;
        if vn.abs() < min_speed {
            continue;
        }
        if vn > 0.0 {
            qd = -qd;
        }
        out.push((q, qd));
    }
    out
}
