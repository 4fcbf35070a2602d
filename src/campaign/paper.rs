//! The campaign against the paper: per experiment type, our simulated means beside the paper's
//! measured Tables III/IV ([`assets::paper_tables`]), the per-cell differences, and which of the
//! paper's highlighted findings (Sec. IV) the simulation reproduces.
//!
//! Highlight rule (the paper's, Tables III/IV): a cell counts for a variant when its mean absolute error
//! (eq 17) is at least [`HIGHLIGHT_DEG_S`] = 1 °/s smaller than the other variant's.

use crate::actuation::InertiaVariant;
use crate::analysis::{ExperimentType, HIGHLIGHT_DEG_S, Variant, mean_abs_error};
use crate::assets::{self, PaperTables};
use serde::Serialize;
use std::fmt::Write;

/// Mean absolute errors of eq (17) per joint for the three predictors of Tables III/IV \[°/s\].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TypeErrors {
    /// `M + B_θ`, μ = 0.3.
    pub theta_mu03: Vec<f64>,
    /// `M + B_ρ`, μ = 0.3.
    pub rho_mu03: Vec<f64>,
    /// `M + B_θ`, μ = 0.
    pub theta_mu0: Vec<f64>,
}

/// The paper's numbers for one type (Table III and IV), in the same fields as ours.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperType {
    /// Not printed in the paper: always `None`.
    pub q_impact_rad: Option<Vec<f64>>,
    /// Table III's bracketed measured mean ante-impact velocity \[°/s\].
    pub qdot_minus_deg_s: Vec<f64>,
    /// Table III's virtual rigid-body post-impact velocity \[°/s\].
    pub gross_qdot_plus_deg_s: Vec<f64>,
    /// Tables III and IV's mean absolute errors \[°/s\].
    pub error_deg_s: TypeErrors,
}

/// One experiment type of the campaign, ours beside the paper's (`summary.json`, key `types`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TypeSummary {
    /// Experiment type, 1–10 (Table II).
    #[serde(rename = "type")]
    pub experiment_type: u32,
    /// Repetitions analysed.
    pub repetitions: usize,
    /// Mean configuration at the detected impact \[rad\] (7).
    pub q_impact_rad: Vec<f64>,
    /// Mean ante-impact velocity over the repetitions \[°/s\] (7).
    pub qdot_minus_deg_s: Vec<f64>,
    /// Mean gross (fitted, virtual rigid-body) post-impact velocity \[°/s\] (7).
    pub gross_qdot_plus_deg_s: Vec<f64>,
    /// Mean absolute errors of the three predictors \[°/s\].
    pub error_deg_s: TypeErrors,
    /// The paper's numbers for this type, where it prints them.
    pub paper: Option<PaperType>,
}

/// One of the paper's highlighted findings, and whether the simulation shows it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperFinding {
    /// The finding, as the paper states it.
    pub finding: String,
    /// The cells that count, by the highlight rule: `(type, joint)`, joints 1-based.
    pub paper_cells: Vec<(u32, usize)>,
    /// The same cells in our campaign.
    pub our_cells: Vec<(u32, usize)>,
    /// Whether the finding's criterion holds on the paper's own numbers (a check of the rule).
    pub holds_in_paper: bool,
    /// Whether it holds on ours.
    pub reproduced: bool,
    /// The criterion, in words.
    pub criterion: String,
}

fn mean_columns(rows: &[Vec<f64>]) -> Vec<f64> {
    let n = rows.first().map_or(0, Vec::len);
    (0..n)
        .map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / rows.len() as f64)
        .collect()
}

/// Per-type summaries of the campaign's analyses, with the paper's numbers beside them.
pub fn type_summaries(types: &[ExperimentType], paper: &PaperTables) -> Vec<TypeSummary> {
    let variant = |inertia, mu| Variant { inertia, mu };
    types
        .iter()
        .filter_map(|t| {
            let ty = t.number?;
            let a = &t.analyses;
            if a.is_empty() {
                return None;
            }
            let deg = |v: &Vec<f64>| v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>();
            let paper = paper.iii(ty).zip(paper.iv(ty)).map(|(iii, iv)| PaperType {
                q_impact_rad: None,
                qdot_minus_deg_s: iii.qdot_minus.clone(),
                gross_qdot_plus_deg_s: iii.gross_qdot_plus.clone(),
                error_deg_s: TypeErrors {
                    theta_mu03: iii.abs_error_b_theta_mu03.clone(),
                    rho_mu03: iii.abs_error_b_rho_mu03.clone(),
                    theta_mu0: iv.abs_error_b_theta_mu0.clone(),
                },
            });
            Some(TypeSummary {
                experiment_type: ty,
                repetitions: a.len(),
                q_impact_rad: mean_columns(&a.iter().map(|x| x.q.clone()).collect::<Vec<_>>()),
                qdot_minus_deg_s: mean_columns(
                    &a.iter().map(|x| deg(&x.qdot_minus)).collect::<Vec<_>>(),
                ),
                gross_qdot_plus_deg_s: mean_columns(
                    &a.iter()
                        .map(|x| deg(&x.fitted_qdot_plus))
                        .collect::<Vec<_>>(),
                ),
                error_deg_s: TypeErrors {
                    theta_mu03: mean_abs_error(a, variant(InertiaVariant::MotorTheta, 0.3)),
                    rho_mu03: mean_abs_error(a, variant(InertiaVariant::MotorRho, 0.3)),
                    theta_mu0: mean_abs_error(a, variant(InertiaVariant::MotorTheta, 0.0)),
                },
                paper,
            })
        })
        .collect()
}

/// Cells `(type, joint)` among `types` × `joints` where `better` beats `worse` by ≥ 1 °/s.
fn cells(
    rows: &[(u32, &TypeErrors)],
    types: &[u32],
    joints: &[usize],
    pick: fn(&TypeErrors) -> (&Vec<f64>, &Vec<f64>),
) -> Vec<(u32, usize)> {
    let mut out = Vec::new();
    for (ty, e) in rows {
        if !types.contains(ty) {
            continue;
        }
        let (better, worse) = pick(e);
        for &j in joints {
            if let (Some(b), Some(w)) = (better.get(j - 1), worse.get(j - 1))
                && w - b >= HIGHLIGHT_DEG_S
            {
                out.push((*ty, j));
            }
        }
    }
    out
}

/// The paper's three highlighted findings (Sec. IV, Tables III/IV), each checked on the paper's
/// numbers and on ours by the same rule:
/// 1. joint 6 is better with `B_θ` in types 1, 2, 3, 5 and 8 (the paper's green cells): reproduced when
///    our joint-6 cell is green in at least 4 of those 5 types;
/// 2. joint 5 is better with `B_ρ` in several of types 5–9 (red cells): reproduced when it is red in
///    at least 3 of the 5;
/// 3. μ = 0.3 is better on joints 2 and 4 in most types (Table IV): reproduced when more than half of
///    the 20 (type, joint 2 or 4) cells favour μ = 0.3.
pub fn paper_findings(summaries: &[TypeSummary]) -> Vec<PaperFinding> {
    let ours: Vec<(u32, &TypeErrors)> = summaries
        .iter()
        .map(|s| (s.experiment_type, &s.error_deg_s))
        .collect();
    let theirs: Vec<(u32, &TypeErrors)> = summaries
        .iter()
        .filter_map(|s| Some((s.experiment_type, &s.paper.as_ref()?.error_deg_s)))
        .collect();
    let theta_over_rho: fn(&TypeErrors) -> (&Vec<f64>, &Vec<f64>) =
        |e| (&e.theta_mu03, &e.rho_mu03);
    let rho_over_theta: fn(&TypeErrors) -> (&Vec<f64>, &Vec<f64>) =
        |e| (&e.rho_mu03, &e.theta_mu03);
    let mu_over_none: fn(&TypeErrors) -> (&Vec<f64>, &Vec<f64>) = |e| (&e.theta_mu03, &e.theta_mu0);
    let mut out = Vec::new();
    let j6_types = [1, 2, 3, 5, 8];
    let mut push = |finding: &str,
                    criterion: &str,
                    types: &[u32],
                    joints: &[usize],
                    pick: fn(&TypeErrors) -> (&Vec<f64>, &Vec<f64>),
                    needed: usize| {
        let paper_cells = cells(&theirs, types, joints, pick);
        let our_cells = cells(&ours, types, joints, pick);
        out.push(PaperFinding {
            finding: finding.into(),
            holds_in_paper: paper_cells.len() >= needed,
            reproduced: our_cells.len() >= needed,
            paper_cells,
            our_cells,
            criterion: criterion.into(),
        });
    };
    push(
        "joint 6 is predicted better with M + B_theta in types 1, 2, 3, 5 and 8",
        "joint 6 favours B_theta by >= 1 deg/s in at least 4 of types 1, 2, 3, 5, 8",
        &j6_types,
        &[6],
        theta_over_rho,
        4,
    );
    push(
        "joint 5 is predicted better with M + B_rho in several of types 5-9",
        "joint 5 favours B_rho by >= 1 deg/s in at least 3 of types 5-9",
        &[5, 6, 7, 8, 9],
        &[5],
        rho_over_theta,
        3,
    );
    push(
        "mu = 0.3 predicts joints 2 and 4 better than mu = 0 in most types",
        "mu = 0.3 better by >= 1 deg/s in more than 10 of the 20 (type, joint 2 or 4) cells",
        &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10],
        &[2, 4],
        mu_over_none,
        11,
    );
    out
}

/// Markdown: per type, ours beside the paper's, with the difference (ours − paper), for q̇⁻, q̂̇⁺ and the
/// three errors.
pub fn side_by_side_markdown(summaries: &[TypeSummary]) -> String {
    let mut s = String::from(
        "# Simulated campaign beside the paper's Tables III/IV\n\n\
         Per type: ours / paper (ours - paper) [deg/s]. q̇⁻: mean ante-impact velocity; q̂̇⁺: gross \
         post-impact velocity (cubic fit); e θ / e ρ: mean |error| (eq 17) of M + B_θ / M + B_ρ at μ = 0.3; \
         e μ0: M + B_θ at μ = 0.\n\n",
    );
    for t in summaries {
        let Some(p) = &t.paper else { continue };
        let _ = writeln!(
            s,
            "## Type {} ({} repetitions)\n\n| | J1 | J2 | J3 | J4 | J5 | J6 | J7 |\n|---|---|---|---|---|---|---|---|",
            t.experiment_type, t.repetitions
        );
        let rows: [(&str, &Vec<f64>, &Vec<f64>); 5] = [
            ("q̇⁻", &t.qdot_minus_deg_s, &p.qdot_minus_deg_s),
            ("q̂̇⁺", &t.gross_qdot_plus_deg_s, &p.gross_qdot_plus_deg_s),
            ("e θ", &t.error_deg_s.theta_mu03, &p.error_deg_s.theta_mu03),
            ("e ρ", &t.error_deg_s.rho_mu03, &p.error_deg_s.rho_mu03),
            ("e μ0", &t.error_deg_s.theta_mu0, &p.error_deg_s.theta_mu0),
        ];
        for (name, ours, theirs) in rows {
            let _ = write!(s, "| {name} |");
            for (o, p) in ours.iter().zip(theirs.iter()) {
                let _ = write!(s, " {o:.2} / {p:.2} ({:+.2}) |", o - p);
            }
            s.push('\n');
        }
        s.push('\n');
    }
    s
}

/// Mean over types and joints of |ours − paper| for the gross post-impact velocity \[°/s\].
pub fn mean_gross_difference_deg_s(summaries: &[TypeSummary]) -> Option<f64> {
    let d: Vec<f64> = summaries
        .iter()
        .filter_map(|t| {
            let p = t.paper.as_ref()?;
            Some(
                t.gross_qdot_plus_deg_s
                    .iter()
                    .zip(&p.gross_qdot_plus_deg_s)
                    .map(|(a, b)| (a - b).abs())
                    .collect::<Vec<_>>(),
            )
        })
        .flatten()
        .collect();
    (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
}

/// The paper's tables as type summaries of their own (our fields filled with the paper's numbers), to
/// check the findings' rules on the paper itself.
pub fn paper_as_summaries(paper: &PaperTables) -> Vec<TypeSummary> {
    (1..=10)
        .filter_map(|ty| {
            let iii = paper.iii(ty)?;
            let iv = paper.iv(ty)?;
            let errors = TypeErrors {
                theta_mu03: iii.abs_error_b_theta_mu03.clone(),
                rho_mu03: iii.abs_error_b_rho_mu03.clone(),
                theta_mu0: iv.abs_error_b_theta_mu0.clone(),
            };
            Some(TypeSummary {
                experiment_type: ty,
                repetitions: 5,
                q_impact_rad: vec![],
                qdot_minus_deg_s: iii.qdot_minus.clone(),
                gross_qdot_plus_deg_s: iii.gross_qdot_plus.clone(),
                error_deg_s: errors.clone(),
                paper: Some(PaperType {
                    q_impact_rad: None,
                    qdot_minus_deg_s: iii.qdot_minus.clone(),
                    gross_qdot_plus_deg_s: iii.gross_qdot_plus.clone(),
                    error_deg_s: errors,
                }),
            })
        })
        .collect()
}

/// The embedded paper tables (re-exported for the report).
pub(super) fn tables() -> PaperTables {
    assets::paper_tables()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The findings' rules, applied to the paper's own numbers, find the paper's findings.
    #[test]
    fn the_finding_rules_hold_on_the_papers_own_tables() {
        let s = paper_as_summaries(&assets::paper_tables());
        assert_eq!(s.len(), 10);
        let f = paper_findings(&s);
        for x in &f {
            assert!(x.holds_in_paper && x.reproduced, "{x:?}");
        }
        // joint 6, B_theta green in the paper's types 1, 2, 3, 5, 8
        assert_eq!(
            f[0].paper_cells,
            vec![(1, 6), (2, 6), (3, 6), (5, 6), (8, 6)]
        );
        // joint 5, B_rho red in types 5-9
        assert_eq!(f[1].paper_cells.len(), 5);
        // joints 2 and 4 with mu = 0.3: 13 of the 20 cells
        assert_eq!(f[2].paper_cells.len(), 13);
        assert_eq!(mean_gross_difference_deg_s(&s), Some(0.0));
    }
}
