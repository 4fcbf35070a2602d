//! The offline impact-time detector of Sec. IV, with every number a parameter (paper values as defaults).
//!
//! 1. Joint accelerations by central differences, `a_j[i] = (q_j[i+1] − 2 q_j[i] + q_j[i−1]) / Δt²`.
//! 2. Rough impact sample `i_r`: the global maximum of `|a_j[i]|` over the searched joints (1–6: joint 7
//!    gave false positives in the paper) and all samples.
//! 3. Per joint, the mean ante-impact `|a_j|` over `ante_window` (10) samples starting `ante_offset` (15)
//!    samples before `i_r`.
//! 4. In a window of `search_window` (10) samples centred on `i_r`, the first sample at which some searched
//!    joint's `|a_j|` reaches `growth` (8) times its ante-impact mean is the impact sample, the same for
//!    all joints.

use super::JointRecording;

/// Detector parameters; `Default` = the paper's values.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectorSettings {
    /// How many samples before the rough time the ante-impact window starts; default 15.
    pub ante_offset: usize,
    /// Length of the ante-impact window \[samples\]; default 10.
    pub ante_window: usize,
    /// Length of the search window centred on the rough time \[samples\]; default 10.
    pub search_window: usize,
    /// Growth factor of |acceleration| over its ante-impact mean; default 8.
    pub growth: f64,
    /// Number of leading joints searched; default 6 (all joints if the robot has fewer).
    pub searched_joints: usize,
}

impl Default for DetectorSettings {
    fn default() -> Self {
        Self {
            ante_offset: 15,
            ante_window: 10,
            search_window: 10,
            growth: 8.0,
            searched_joints: 6,
        }
    }
}

/// A detected impact.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DetectedImpact {
    /// Impact sample index.
    pub index: usize,
    /// Its time \[s\].
    pub time: f64,
    /// The rough index (global acceleration maximum).
    pub rough_index: usize,
    /// The joint (0-based) whose acceleration crossed first.
    pub joint: usize,
}

/// No impact could be detected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DetectError {
    /// The acceleration maximum is too close to the start for the ante-impact window.
    #[error(
        "the acceleration peak at sample {rough} leaves no room for the ante-impact window ({need} samples before it)"
    )]
    TooEarly {
        /// Rough index.
        rough: usize,
        /// Samples needed before it.
        need: usize,
    },
    /// No sample in the search window grows by the factor: no impact.
    #[error(
        "no impact found: no joint's |acceleration| near sample {rough} reaches {growth} x its ante-impact mean"
    )]
    NoImpact {
        /// Rough index.
        rough: usize,
        /// Growth factor.
        growth: f64,
    },
    /// Too short a recording.
    #[error("{0} samples are too few to detect an impact")]
    TooShort(usize),
}

/// Central-difference accelerations of joint `j` (`a[0]` and `a[N−1]` are 0).
pub fn central_accelerations(rec: &JointRecording, j: usize) -> Vec<f64> {
    let q = &rec.q[j];
    let dt2 = rec.dt() * rec.dt();
    let mut a = vec![0.0; q.len()];
    for i in 1..q.len().saturating_sub(1) {
        a[i] = (q[i + 1] - 2.0 * q[i] + q[i - 1]) / dt2;
    }
    a
}

/// Detect the impact sample (Sec. IV).
pub fn detect_impact(
    rec: &JointRecording,
    s: &DetectorSettings,
) -> Result<DetectedImpact, DetectError> {
    let n = rec.len();
    if n < 3 {
        return Err(DetectError::TooShort(n));
    }
    let joints = s.searched_joints.min(rec.joints()).max(1);
    let acc: Vec<Vec<f64>> = (0..joints).map(|j| central_accelerations(rec, j)).collect();
    let (mut rough, mut peak) = (0, -1.0);
    for a in &acc {
        for (i, v) in a.iter().enumerate() {
            if v.abs() > peak {
                peak = v.abs();
                rough = i;
            }
        }
    }
    if rough < s.ante_offset.max(1) {
        return Err(DetectError::TooEarly {
            rough,
            need: s.ante_offset,
        });
    }
    let ante_start = rough - s.ante_offset;
    let ante_end = (ante_start + s.ante_window).min(n);
    let half = s.search_window / 2;
    let (lo, hi) = (
        rough.saturating_sub(half),
        (rough + s.search_window - half).min(n),
    );
    let means: Vec<f64> = acc
        .iter()
        .map(|a| {
            a[ante_start..ante_end].iter().map(|v| v.abs()).sum::<f64>()
                / (ante_end - ante_start).max(1) as f64
        })
        .collect();
    for i in lo..hi {
        for (j, a) in acc.iter().enumerate() {
            if a[i].abs() >= s.growth * means[j] && a[i].abs() > 0.0 && a[i].abs() > means[j] {
                return Ok(DetectedImpact {
                    index: i,
                    time: rec.t[i],
                    rough_index: rough,
                    joint: j,
                });
            }
        }
    }
    Err(DetectError::NoImpact {
        rough,
        growth: s.growth,
    })
}
