//! Mean absolute errors over repetitions per experiment type, laid out as the paper's Table III
//! (`M + B_θ` vs `M + B_ρ`, with the mean virtual rigid-body post-impact and ante-impact velocities) and
//! Table IV (μ = 0.3 vs μ = 0, with `M + B_θ`), as markdown and JSON. A cell is highlighted where one
//! variant beats the other by at least [`HIGHLIGHT_DEG_S`] (the paper's green/red cells): in markdown the
//! better value is bold.

use super::ImpactAnalysis;
use crate::actuation::InertiaVariant;
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// The paper's significance threshold [°/s].
pub const HIGHLIGHT_DEG_S: f64 = 1.0;

/// The analyses of the repetitions of one experiment type.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ExperimentType {
    /// Name, e.g. `type 1`.
    pub name: String,
    /// The experiment type's number in Table II, when it has one.
    #[serde(default)]
    pub number: Option<u32>,
    /// One analysis per repetition.
    pub analyses: Vec<ImpactAnalysis>,
}

/// One predictor variant of a comparison.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// Inertia.
    pub inertia: InertiaVariant,
    /// Friction coefficient.
    pub mu: f64,
}

/// Which side of a comparison is significantly better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Better {
    /// The first variant (green in the paper).
    First,
    /// The second variant (red in the paper).
    Second,
}

/// One row (experiment type) of a comparison table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TableRow {
    /// Experiment type.
    pub name: String,
    /// Repetitions averaged.
    pub repetitions: usize,
    /// Mean absolute error per joint, first variant [°/s].
    pub first: Vec<f64>,
    /// Mean absolute error per joint, second variant [°/s].
    pub second: Vec<f64>,
    /// Per joint, the significantly better variant (difference ≥ 1 °/s).
    pub highlight: Vec<Option<Better>>,
    /// Mean virtual rigid-body post-impact velocity per joint [°/s].
    pub mean_fitted_qdot_plus_deg_s: Vec<f64>,
    /// Mean ante-impact velocity per joint [°/s].
    pub mean_qdot_minus_deg_s: Vec<f64>,
}

/// A comparison of two variants over experiment types.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ComparisonTable {
    /// Title.
    pub title: String,
    /// First variant.
    pub first: Variant,
    /// Second variant.
    pub second: Variant,
    /// Labels of the two columns per joint.
    pub labels: [String; 2],
    /// Rows.
    pub rows: Vec<TableRow>,
}

fn mean_columns(rows: impl Iterator<Item = Vec<f64>>) -> Vec<f64> {
    let mut sum: Vec<f64> = Vec::new();
    let mut k = 0usize;
    for r in rows {
        if sum.is_empty() {
            sum = vec![0.0; r.len()];
        }
        for (s, v) in sum.iter_mut().zip(&r) {
            *s += v;
        }
        k += 1;
    }
    sum.iter().map(|s| s / k.max(1) as f64).collect()
}

/// Mean absolute error per joint of `variant` over the analyses [°/s] (analyses without it are skipped).
pub fn mean_abs_error(analyses: &[ImpactAnalysis], variant: Variant) -> Vec<f64> {
    mean_columns(
        analyses
            .iter()
            .filter_map(|a| a.variant(variant.inertia, variant.mu))
            .map(|p| p.abs_error_deg_s.clone()),
    )
}

/// Compare `first` and `second` over the experiment types.
pub fn compare(
    title: &str,
    types: &[ExperimentType],
    first: Variant,
    second: Variant,
    labels: [&str; 2],
) -> ComparisonTable {
    let deg = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>();
    let rows = types
        .iter()
        .map(|t| {
            let (a, b) = (
                mean_abs_error(&t.analyses, first),
                mean_abs_error(&t.analyses, second),
            );
            let highlight = a
                .iter()
                .zip(&b)
                .map(|(x, y)| {
                    if y - x >= HIGHLIGHT_DEG_S {
                        Some(Better::First)
                    } else if x - y >= HIGHLIGHT_DEG_S {
                        Some(Better::Second)
                    } else {
                        None
                    }
                })
                .collect();
            TableRow {
                name: t.name.clone(),
                repetitions: t.analyses.len(),
                first: a,
                second: b,
                highlight,
                mean_fitted_qdot_plus_deg_s: mean_columns(
                    t.analyses.iter().map(|a| deg(&a.fitted_qdot_plus)),
                ),
                mean_qdot_minus_deg_s: mean_columns(t.analyses.iter().map(|a| deg(&a.qdot_minus))),
            }
        })
        .collect();
    ComparisonTable {
        title: title.to_string(),
        first,
        second,
        labels: [labels[0].to_string(), labels[1].to_string()],
        rows,
    }
}

/// Table III: `M + B_θ` vs `M + B_ρ` at friction `mu`.
pub fn table_iii(types: &[ExperimentType], mu: f64) -> ComparisonTable {
    compare(
        &format!(
            "Mean absolute prediction error [deg/s], B_theta vs B_rho (mu = {mu}); second line: mean fitted qdot+ (qdot-) [deg/s]"
        ),
        types,
        Variant {
            inertia: InertiaVariant::MotorTheta,
            mu,
        },
        Variant {
            inertia: InertiaVariant::MotorRho,
            mu,
        },
        ["B_theta", "B_rho"],
    )
}

/// Table IV: friction `mu` vs frictionless, both with `M + B_θ`.
pub fn table_iv(types: &[ExperimentType], mu: f64) -> ComparisonTable {
    compare(
        &format!("Mean absolute prediction error [deg/s], mu = {mu} vs mu = 0 (B_theta)"),
        types,
        Variant {
            inertia: InertiaVariant::MotorTheta,
            mu,
        },
        Variant {
            inertia: InertiaVariant::MotorTheta,
            mu: 0.0,
        },
        [&format!("mu {mu}"), "mu 0"],
    )
}

impl ComparisonTable {
    /// Markdown, one column pair per joint; the significantly better value in bold; with
    /// `with_velocities` a second line per type gives the mean fitted `q̇⁺` and (`q̇⁻`).
    pub fn to_markdown(&self, with_velocities: bool) -> String {
        let n = self.rows.first().map_or(0, |r| r.first.len());
        let mut s = format!("**{}**\n\n| Exp. type |", self.title);
        for j in 1..=n {
            let _ = write!(s, " J{j} {} | J{j} {} |", self.labels[0], self.labels[1]);
        }
        s.push_str("\n|---|");
        s.push_str(&"---|---|".repeat(n));
        s.push('\n');
        for r in &self.rows {
            let _ = write!(s, "| {} |", r.name);
            for j in 0..n {
                let (a, b) = (format!("{:.2}", r.first[j]), format!("{:.2}", r.second[j]));
                match r.highlight[j] {
                    Some(Better::First) => {
                        let _ = write!(s, " **{a}** | {b} |");
                    }
                    Some(Better::Second) => {
                        let _ = write!(s, " {a} | **{b}** |");
                    }
                    None => {
                        let _ = write!(s, " {a} | {b} |");
                    }
                }
            }
            s.push('\n');
            if with_velocities {
                s.push_str("| |");
                for j in 0..n {
                    let _ = write!(
                        s,
                        " {:.2} | ({:.2}) |",
                        r.mean_fitted_qdot_plus_deg_s[j], r.mean_qdot_minus_deg_s[j]
                    );
                }
                s.push('\n');
            }
        }
        s.push_str(&format!(
            "\nBold: at least {HIGHLIGHT_DEG_S} deg/s better than the other variant (the paper's green/red cells).\n"
        ));
        s
    }

    /// Cells where each variant is significantly better: (first, second).
    pub fn highlight_counts(&self) -> (usize, usize) {
        let all = self.rows.iter().flat_map(|r| r.highlight.iter());
        let (mut a, mut b) = (0, 0);
        for h in all {
            match h {
                Some(Better::First) => a += 1,
                Some(Better::Second) => b += 1,
                None => {}
            }
        }
        (a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: `table_iv` printed "mu 0.3" whatever μ was passed.
    #[test]
    fn table_iv_labels_follow_mu() {
        let t = table_iv(&[], 0.25);
        assert_eq!(t.labels, ["mu 0.25".to_string(), "mu 0".to_string()]);
        assert_eq!(t.first.mu, 0.25);
        assert!(t.title.contains("mu = 0.25"));
    }
}
