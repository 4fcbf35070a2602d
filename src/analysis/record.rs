//! Recorded joint motion (real robot logs or simulator output) and its CSV reader.
//!
//! Columns are found by name, in any order: `t` \[s\] and `q1..qn` \[rad\] are required, `dq1..dqn`
//! [rad/s] and `tau1..taun` [N·m] optional; every other column is kept in [`JointRecording::extra`].
//! Checks, each an error naming row and column: unparsable or non-finite numbers, a row with the wrong
//! number of fields, time not strictly increasing, time steps deviating from the median step by more than
//! [`TIME_STEP_TOLERANCE`] of it, missing joints, fewer than [`MIN_SAMPLES`] rows.

use crate::sim::Recording;
use std::path::{Path, PathBuf};

/// Largest relative deviation of a time step from the median step (5 %: 1 kHz logs jitter by a few µs).
pub const TIME_STEP_TOLERANCE: f64 = 0.05;
/// Fewest rows a recording may have (the detector needs 15 samples before and 100 ms after the impact).
pub const MIN_SAMPLES: usize = 30;
/// Largest joint position a recording may hold \[rad\] (1 600 turns: no robot joint gets there; beyond
/// it the fits' squares lose all meaning long before they overflow).
pub const MAX_ABS_POSITION_RAD: f64 = 1e4;
/// Largest measured joint velocity a recording may hold [rad/s].
pub const MAX_ABS_VELOCITY_RAD_S: f64 = 1e4;
/// Largest measured joint torque a recording may hold [N·m].
pub const MAX_ABS_TORQUE_NM: f64 = 1e6;

/// Joint-space samples at a uniform rate.
#[derive(Clone, Debug, PartialEq)]
pub struct JointRecording {
    /// Time stamps \[s\], strictly increasing, uniform.
    pub t: Vec<f64>,
    /// Joint positions per joint: `q[j][i]` \[rad\].
    pub q: Vec<Vec<f64>>,
    /// Measured joint velocities per joint [rad/s], if recorded.
    pub qdot: Option<Vec<Vec<f64>>>,
    /// Measured joint torques per joint [N·m], if recorded.
    pub tau: Option<Vec<Vec<f64>>>,
    /// Other columns, kept by name.
    pub extra: Vec<(String, Vec<f64>)>,
}

/// A recording that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// A column name appears twice in the header.
    #[error("{file}: header: column '{column}' appears twice (again as column {position})")]
    DuplicateColumn {
        /// The file.
        file: PathBuf,
        /// The repeated name.
        column: String,
        /// 1-based position of its second occurrence.
        position: usize,
    },
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The error.
        message: String,
    },
    /// A required column is absent.
    #[error("{file}: missing column '{column}' (need t, q1..qN; found {found})")]
    MissingColumn {
        /// The file.
        file: PathBuf,
        /// The column.
        column: String,
        /// The header found.
        found: String,
    },
    /// A field that is not a finite number.
    #[error("{file}: row {row}, column '{column}': {value:?} is not a finite number")]
    BadNumber {
        /// The file.
        file: PathBuf,
        /// 1-based data row (the header is row 0).
        row: usize,
        /// Column name.
        column: String,
        /// The text.
        value: String,
    },
    /// A row with too few or too many fields.
    #[error("{file}: row {row} has {got} fields, the header has {expected}")]
    RowLength {
        /// The file.
        file: PathBuf,
        /// 1-based data row.
        row: usize,
        /// Fields found.
        got: usize,
        /// Header fields.
        expected: usize,
    },
    /// Time not strictly increasing.
    #[error("{file}: row {row}, column 't': time {t} does not increase (previous {previous})")]
    TimeNotIncreasing {
        /// The file.
        file: PathBuf,
        /// 1-based data row.
        row: usize,
        /// Its time.
        t: f64,
        /// The previous time.
        previous: f64,
    },
    /// Non-uniform sampling.
    #[error(
        "{file}: row {row}, column 't': step {step:.6} s deviates from the median step {median:.6} s by more than {tolerance_percent} %"
    )]
    NonUniformTime {
        /// The file.
        file: PathBuf,
        /// 1-based data row.
        row: usize,
        /// The step ending at this row.
        step: f64,
        /// The median step.
        median: f64,
        /// The tolerance [%].
        tolerance_percent: f64,
    },
    /// A channel of the wrong size (arrays given to [`JointRecording::from_arrays`]).
    #[error("{file}: channel '{channel}' has {got} {what}, expected {expected}")]
    ChannelShape {
        /// The source.
        file: PathBuf,
        /// The channel (`q`, `dq`, `tau`, or one column such as `q3`).
        channel: String,
        /// Its size.
        got: usize,
        /// The size expected.
        expected: usize,
        /// What is counted.
        what: &'static str,
    },
    /// A value beyond what any robot records (see [`MAX_ABS_POSITION_RAD`] and its siblings).
    #[error(
        "{file}: row {row}, column '{column}': {value:e} is beyond the plausible bound {limit:e}"
    )]
    Implausible {
        /// The file.
        file: PathBuf,
        /// 1-based data row.
        row: usize,
        /// Column name.
        column: String,
        /// The value.
        value: f64,
        /// The bound.
        limit: f64,
    },
    /// Too few rows.
    #[error("{file}: {got} samples, at least {need} are needed")]
    TooFewSamples {
        /// The file.
        file: PathBuf,
        /// Rows.
        got: usize,
        /// Needed.
        need: usize,
    },
}

impl JointRecording {
    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.q.len()
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Sample period \[s\] (median step).
    pub fn dt(&self) -> f64 {
        let mut d: Vec<f64> = self.t.windows(2).map(|w| w[1] - w[0]).collect();
        d.sort_by(|a, b| a.total_cmp(b));
        d.get(d.len() / 2).copied().unwrap_or(0.0)
    }
    /// Joint positions at sample `i`.
    pub fn q_at(&self, i: usize) -> Vec<f64> {
        self.q.iter().map(|c| c[i]).collect()
    }

    /// The recording as CSV text that [`JointRecording::from_csv_str`] reads back exactly: columns `t`,
    /// `q1..qN`, then `dq1..dqN` and `tau1..tauN` when recorded, then the extra columns (floats in
    /// Rust's shortest round-trip form).
    pub fn to_csv(&self) -> String {
        let n = self.joints();
        let mut header = vec!["t".to_string()];
        header.extend((1..=n).map(|j| format!("q{j}")));
        if self.qdot.is_some() {
            header.extend((1..=n).map(|j| format!("dq{j}")));
        }
        if self.tau.is_some() {
            header.extend((1..=n).map(|j| format!("tau{j}")));
        }
        header.extend(self.extra.iter().map(|(name, _)| name.clone()));
        let mut out = header.join(",");
        out.push('\n');
        for i in 0..self.t.len() {
            out += &self.t[i].to_string();
            let groups = std::iter::once(&self.q)
                .chain(self.qdot.iter())
                .chain(self.tau.iter());
            for g in groups {
                for c in g {
                    out.push(',');
                    out += &c[i].to_string();
                }
            }
            for (_, c) in &self.extra {
                out.push(',');
                out += &c[i].to_string();
            }
            out.push('\n');
        }
        out
    }

    /// Read a CSV file.
    pub fn from_csv_file(path: &Path) -> Result<Self, RecordingError> {
        let text = crate::util::read_text(path).map_err(|e| RecordingError::Io {
            file: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_csv_str(&text, path)
    }

    /// Parse CSV text (a leading byte-order mark is dropped); `file` labels errors.
    pub fn from_csv_str(text: &str, file: &Path) -> Result<Self, RecordingError> {
        // a spreadsheet's byte-order mark (as `util::read_text` drops it for files)
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let f = || file.to_path_buf();
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<String> = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        // one index of the header: every lookup below is O(1), so parsing is linear in its width (a
        // 300 004-column header took over 60 s with a scan per lookup)
        let mut index: std::collections::HashMap<&str, usize> =
            std::collections::HashMap::with_capacity(header.len());
        for (k, h) in header.iter().enumerate() {
            // a repeated column (two `q1`) would silently shadow one of them
            if index.insert(h.as_str(), k).is_some() {
                return Err(RecordingError::DuplicateColumn {
                    file: f(),
                    column: h.clone(),
                    position: k + 1,
                });
            }
        }
        let col = |name: &str| index.get(name).copied();
        // the header as an error message shows it: at most 200 bytes of it, then its width
        let found = {
            let all = header.join(",");
            let mut cut = all.len().min(200);
            while !all.is_char_boundary(cut) {
                cut -= 1;
            }
            if cut < all.len() {
                format!("{}... ({} columns)", &all[..cut], header.len())
            } else {
                all
            }
        };
        let t_col = col("t").ok_or_else(|| RecordingError::MissingColumn {
            file: f(),
            column: "t".into(),
            found: found.clone(),
        })?;
        let n = (1..)
            .take_while(|j| col(&format!("q{j}")).is_some())
            .count();
        if n == 0 {
            return Err(RecordingError::MissingColumn {
                file: f(),
                column: "q1".into(),
                found,
            });
        }
        let group = |prefix: &str| -> Result<Option<Vec<usize>>, RecordingError> {
            let cols: Vec<Option<usize>> = (1..=n).map(|j| col(&format!("{prefix}{j}"))).collect();
            if cols.iter().all(Option::is_none) {
                return Ok(None);
            }
            match cols.iter().position(Option::is_none) {
                Some(j) => Err(RecordingError::MissingColumn {
                    file: f(),
                    column: format!("{prefix}{}", j + 1),
                    found: found.clone(),
                }),
                None => Ok(Some(
                    cols.into_iter().map(|c| c.expect("checked")).collect(),
                )),
            }
        };
        let q_cols: Vec<usize> = (1..=n)
            .map(|j| col(&format!("q{j}")).expect("counted"))
            .collect();
        let dq_cols = group("dq")?;
        let tau_cols = group("tau")?;
        // a (n+1)-th q column would have been counted; check that no q-index gap hides a joint
        let used: std::collections::HashSet<usize> = std::iter::once(t_col)
            .chain(q_cols.iter().copied())
            .chain(dq_cols.iter().flatten().copied())
            .chain(tau_cols.iter().flatten().copied())
            .collect();
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
        for (r, line) in lines.enumerate() {
            let row = r + 1;
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != header.len() {
                return Err(RecordingError::RowLength {
                    file: f(),
                    row,
                    got: fields.len(),
                    expected: header.len(),
                });
            }
            for (c, text) in fields.iter().enumerate() {
                let v: f64 = text
                    .trim()
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| RecordingError::BadNumber {
                        file: f(),
                        row,
                        column: header[c].clone(),
                        value: text.trim().to_string(),
                    })?;
                columns[c].push(v);
            }
        }
        let t = columns[t_col].clone();
        check_time_rows(&t, &f())?;
        let rec = JointRecording {
            q: q_cols.iter().map(|&c| columns[c].clone()).collect(),
            qdot: dq_cols.map(|cs| cs.iter().map(|&c| columns[c].clone()).collect()),
            tau: tau_cols.map(|cs| cs.iter().map(|&c| columns[c].clone()).collect()),
            extra: (0..header.len())
                .filter(|c| !used.contains(c))
                .map(|c| (header[c].clone(), columns[c].clone()))
                .collect(),
            t,
        };
        rec.check_uniform_time(file)?;
        rec.check_plausible(file)?;
        Ok(rec)
    }

    /// A recording from arrays (e.g. numpy, through the Python package): `t` \[s\], and per joint
    /// `q[j]` \[rad\], optional `qdot[j]` [rad/s] and `tau[j]` [N·m], each as long as `t`. The checks
    /// are those of [`JointRecording::from_csv_str`] (finite values, at least the minimum number of
    /// samples, strictly increasing and uniform time); rows in errors are 1-based samples and
    /// columns are named as in the CSV (`t`, `q1`, `dq1`, `tau1`). `label` names the source in errors.
    pub fn from_arrays(
        t: Vec<f64>,
        q: Vec<Vec<f64>>,
        qdot: Option<Vec<Vec<f64>>>,
        tau: Option<Vec<Vec<f64>>>,
        label: &Path,
    ) -> Result<Self, RecordingError> {
        let f = || label.to_path_buf();
        if q.is_empty() {
            return Err(RecordingError::MissingColumn {
                file: f(),
                column: "q1".into(),
                found: "t".into(),
            });
        }
        let n = q.len();
        let mut channels: Vec<(String, &Vec<f64>)> = vec![("t".to_string(), &t)];
        for (prefix, group) in [
            ("q", Some(&q)),
            ("dq", qdot.as_ref()),
            ("tau", tau.as_ref()),
        ] {
            let Some(group) = group else { continue };
            if group.len() != n {
                return Err(RecordingError::ChannelShape {
                    file: f(),
                    channel: prefix.to_string(),
                    got: group.len(),
                    expected: n,
                    what: "joints",
                });
            }
            for (j, c) in group.iter().enumerate() {
                channels.push((format!("{prefix}{}", j + 1), c));
            }
        }
        for (name, c) in &channels {
            if c.len() != t.len() {
                return Err(RecordingError::ChannelShape {
                    file: f(),
                    channel: name.clone(),
                    got: c.len(),
                    expected: t.len(),
                    what: "samples (as many as t)",
                });
            }
            if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                return Err(RecordingError::BadNumber {
                    file: f(),
                    row: i + 1,
                    column: name.clone(),
                    value: c[i].to_string(),
                });
            }
        }
        check_time_rows(&t, &f())?;
        let rec = JointRecording {
            t,
            q,
            qdot,
            tau,
            extra: Vec::new(),
        };
        rec.check_uniform_time(label)?;
        rec.check_plausible(label)?;
        Ok(rec)
    }

    /// Positions, velocities and torques within [`MAX_ABS_POSITION_RAD`], [`MAX_ABS_VELOCITY_RAD_S`]
    /// and [`MAX_ABS_TORQUE_NM`] (regression: a log of 1e300 rad printed a 5.7e301 deg/s "fitted
    /// velocity" with exit 0).
    fn check_plausible(&self, file: &Path) -> Result<(), RecordingError> {
        for (prefix, group, limit) in [
            ("q", Some(&self.q), MAX_ABS_POSITION_RAD),
            ("dq", self.qdot.as_ref(), MAX_ABS_VELOCITY_RAD_S),
            ("tau", self.tau.as_ref(), MAX_ABS_TORQUE_NM),
        ] {
            for (j, c) in group.into_iter().flatten().enumerate() {
                if let Some(i) = c.iter().position(|v| v.abs() > limit) {
                    return Err(RecordingError::Implausible {
                        file: file.to_path_buf(),
                        row: i + 1,
                        column: format!("{prefix}{}", j + 1),
                        value: c[i],
                        limit,
                    });
                }
            }
        }
        Ok(())
    }

    /// Every step within [`TIME_STEP_TOLERANCE`] of the median step.
    fn check_uniform_time(&self, file: &Path) -> Result<(), RecordingError> {
        let median = self.dt();
        for i in 1..self.t.len() {
            let step = self.t[i] - self.t[i - 1];
            if (step - median).abs() > TIME_STEP_TOLERANCE * median {
                return Err(RecordingError::NonUniformTime {
                    file: file.to_path_buf(),
                    row: i + 1,
                    step,
                    median,
                    tolerance_percent: TIME_STEP_TOLERANCE * 100.0,
                });
            }
        }
        Ok(())
    }

    /// The joint positions and velocities of a simulator [`Recording`].
    pub fn from_simulation(r: &Recording) -> Self {
        let n = r.n;
        JointRecording {
            t: r.t.clone(),
            q: (0..n).map(|j| r.column(&r.q, j)).collect(),
            qdot: Some((0..n).map(|j| r.column(&r.qdot, j)).collect()),
            tau: Some((0..n).map(|j| r.column(&r.tau, j)).collect()),
            extra: Vec::new(),
        }
    }

    /// A copy with only `t` and the positions, as a real robot's position log.
    pub fn positions_only(&self) -> Self {
        Self {
            t: self.t.clone(),
            q: self.q.clone(),
            qdot: None,
            tau: None,
            extra: Vec::new(),
        }
    }
}

/// At least [`MIN_SAMPLES`] time stamps, strictly increasing (the CSV reader's and `from_arrays`'
/// check; rows 1-based).
fn check_time_rows(t: &[f64], file: &Path) -> Result<(), RecordingError> {
    if t.len() < MIN_SAMPLES {
        return Err(RecordingError::TooFewSamples {
            file: file.to_path_buf(),
            got: t.len(),
            need: MIN_SAMPLES,
        });
    }
    match (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        Some(i) => Err(RecordingError::TimeNotIncreasing {
            file: file.to_path_buf(),
            row: i + 1,
            t: t[i],
            previous: t[i - 1],
        }),
        None => Ok(()),
    }
}
