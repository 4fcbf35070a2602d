//! The per-type means figure (the paper's Fig. 6/7): per joint, the mean ante-impact velocity, the
//! mean fitted post-impact velocity and the mean predictions of two variants.

use super::{Drawn, Figure, PlotError, render};
use crate::analysis::{ExperimentType, ImpactAnalysis, Variant};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Per joint: mean ante-impact velocity (black), mean fitted post-impact velocity (blue), mean predictions
/// of `first` (green) and `second` (red) over the repetitions of `group` [°/s] (Fig. 6/7).
pub fn plot_type_means(
    group: &ExperimentType,
    first: Variant,
    second: Variant,
    labels: [&str; 2],
    path: &Path,
) -> Result<(), PlotError> {
    let n = group.analyses.first().map_or(0, |a| a.q.len());
    let k = group.analyses.len().max(1) as f64;
    let mean = |f: &dyn Fn(&ImpactAnalysis) -> Option<Vec<f64>>| -> Vec<f64> {
        let mut m = vec![0.0; n];
        for a in &group.analyses {
            if let Some(v) = f(a) {
                for j in 0..n {
                    m[j] += v[j].to_degrees() / k;
                }
            }
        }
        m
    };
    let ante = mean(&|a| Some(a.qdot_minus.clone()));
    let post = mean(&|a| Some(a.fitted_qdot_plus.clone()));
    let p1 = mean(&|a| {
        a.variant(first.inertia, first.mu)
            .map(|p| p.qdot_plus.clone())
    });
    let p2 = mean(&|a| {
        a.variant(second.inertia, second.mu)
            .map(|p| p.qdot_plus.clone())
    });
    let all: Vec<f64> = ante
        .iter()
        .chain(&post)
        .chain(&p1)
        .chain(&p2)
        .copied()
        .collect();
    let (ymin, ymax) = all
        .iter()
        .fold((0.0f64, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    let pad = 0.1 * (ymax - ymin).max(1.0);
    let title = format!(
        "{}: mean over {} repetitions",
        group.name,
        group.analyses.len()
    );
    let fig = MeansFigure {
        n,
        title,
        labels,
        lines: [ante, post, p1, p2],
        y: (ymin - pad, ymax + pad),
    };
    render(path, &fig)
}

struct MeansFigure<'a> {
    n: usize,
    title: String,
    labels: [&'a str; 2],
    lines: [Vec<f64>; 4],
    y: (f64, f64),
}

impl Figure for MeansFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Drawn<DB> {
        let Self {
            n,
            title,
            labels,
            lines,
            y,
        } = self;
        let n = *n;
        let [ante, post, p1, p2] = lines;
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(0.5f64..(n as f64 + 0.5), y.0..y.1)?;
        chart
            .configure_mesh()
            .x_desc("joint")
            .y_desc("velocity [deg/s]")
            .x_labels(n)
            .label_style(("sans-serif", 16))
            .draw()?;
        let line = |v: &[f64]| (0..n).map(|j| ((j + 1) as f64, v[j])).collect::<Vec<_>>();
        let green = RGBColor(0, 150, 0);
        for (v, c, name) in [
            (ante, BLACK, "ante-impact qdot-".to_string()),
            (post, BLUE, "fitted qdot+".to_string()),
            (p1, green, format!("predicted, {}", labels[0])),
            (p2, RED, format!("predicted, {}", labels[1])),
        ] {
            chart
                .draw_series(LineSeries::new(line(v), c.stroke_width(2)))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            chart.draw_series(line(v).into_iter().map(|p| Circle::new(p, 5, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 16))
            .draw()?;
        root.present()
    }
}
