//! The identification's profile plot: the root-mean-square prediction error (eq 17 residuals) against
//! `K_T` with μ re-fitted at each value, and against μ with `K_T` re-fitted, with the estimates marked.

use super::{Drawn, Figure, PlotError, render};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Two panels: rms error [°/s] against `K_T` (left) and against μ (right); `estimate` = (K_T, μ) is
/// marked by a vertical line on each.
pub fn plot_identify_profile(
    torque_gain: &[(f64, f64)],
    mu: &[(f64, f64)],
    estimate: (f64, f64),
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    render(
        path,
        &ProfileFigure {
            panels: [
                Panel {
                    points: torque_gain.to_vec(),
                    label: "K_T (shared torque-loop gain)",
                    at: estimate.0,
                },
                Panel {
                    points: mu.to_vec(),
                    label: "mu (Coulomb friction)",
                    at: estimate.1,
                },
            ],
            title: title.to_string(),
        },
    )
}

struct Panel {
    points: Vec<(f64, f64)>,
    label: &'static str,
    at: f64,
}

struct ProfileFigure {
    panels: [Panel; 2],
    title: String,
}

impl Figure for ProfileFigure {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Drawn<DB> {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 24))?;
        let areas = root.split_evenly((1, 2));
        for (area, Panel { points, label, at }) in areas.iter().zip(&self.panels) {
            let finite: Vec<(f64, f64)> = points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let (x0, x1) = finite.iter().fold((f64::MAX, f64::MIN), |(l, h), (x, _)| {
                (l.min(*x), h.max(*x))
            });
            let y1 = finite.iter().fold(0.0f64, |h, (_, y)| h.max(*y));
            let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
            let mut chart = ChartBuilder::on(area)
                .margin(14)
                .x_label_area_size(45)
                .y_label_area_size(65)
                .build_cartesian_2d(x0..x1, 0.0..(1.1 * y1).max(1e-3))?;
            chart
                .configure_mesh()
                .x_desc(*label)
                .y_desc("rms error, other parameter re-fitted [deg/s]")
                .label_style(("sans-serif", 15))
                .draw()?;
            chart.draw_series(LineSeries::new(finite.clone(), BLUE.stroke_width(2)))?;
            chart.draw_series(finite.iter().map(|p| Circle::new(*p, 4, BLUE.filled())))?;
            if at.is_finite() {
                chart.draw_series(LineSeries::new(
                    vec![(*at, 0.0), (*at, 1.1 * y1)],
                    RED.stroke_width(2),
                ))?;
            }
        }
        root.present()
    }
}
