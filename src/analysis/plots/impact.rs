//! The impact figure (the paper's Fig. 3/4/5): joint velocities around the impact, the fitted gross
//! post-impact velocity and the predictions at the impact time.

use super::{Drawn, Figure, JOINT_COLORS, PlotError, SIZE, render, velocity};
use crate::analysis::{ImpactAnalysis, JointRecording, fit_polynomial};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Joint velocities [°/s] of `joints` (0-based) from 50 ms before to 150 ms after the impact, the fitted
/// gross post-impact velocity over the fit window (dashed), and the predictions of `variants` at the impact
/// time (markers: circle `M`, triangle `M + B_ρ`, cross `M + B_θ`).
pub fn plot_impact(
    rec: &JointRecording,
    a: &ImpactAnalysis,
    joints: &[usize],
    mu: f64,
    window: f64,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    let t0 = a.impact_time;
    let (lo, hi) = (t0 - 0.05, t0 + 0.15);
    let idx: Vec<usize> = (0..rec.len())
        .filter(|&i| rec.t[i] >= lo && rec.t[i] <= hi)
        .collect();
    let series: Vec<(usize, Vec<(f64, f64)>)> = joints
        .iter()
        .map(|&j| {
            let v = velocity(rec, j);
            (
                j,
                idx.iter()
                    .filter(|&&i| v[i].is_finite())
                    .map(|&i| ((rec.t[i] - t0) * 1e3, v[i].to_degrees()))
                    .collect(),
            )
        })
        .collect();
    let fits: Vec<(usize, Vec<(f64, f64)>)> = joints
        .iter()
        .filter_map(|&j| {
            let w: Vec<usize> = idx
                .iter()
                .copied()
                .filter(|&i| rec.t[i] >= t0 - 1e-12 && rec.t[i] <= t0 + window + 1e-12)
                .collect();
            let ts: Vec<f64> = w.iter().map(|&i| rec.t[i]).collect();
            let ys: Vec<f64> = w.iter().map(|&i| rec.q[j][i]).collect();
            let f = fit_polynomial(&ts, &ys, 3).ok()?;
            Some((
                j,
                (0..=50)
                    .map(|k| t0 + window * k as f64 / 50.0)
                    .map(|t| ((t - t0) * 1e3, f.derivative(t).to_degrees()))
                    .collect(),
            ))
        })
        .collect();
    let all: Vec<f64> = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1))
        .chain(
            a.predictions
                .iter()
                .flat_map(|p| joints.iter().map(|&j| p.qdot_plus[j].to_degrees())),
        )
        .collect();
    let (ymin, ymax) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let pad = 0.1 * (ymax - ymin).max(1.0);
    let fig = ImpactFigure {
        a,
        series,
        fits,
        mu,
        window,
        title,
        x: ((lo - t0) * 1e3, (hi - t0) * 1e3),
        y: (ymin - pad, ymax + pad),
    };
    render(path, &fig)
}

struct ImpactFigure<'a> {
    a: &'a ImpactAnalysis,
    series: Vec<(usize, Vec<(f64, f64)>)>,
    fits: Vec<(usize, Vec<(f64, f64)>)>,
    mu: f64,
    window: f64,
    title: &'a str,
    x: (f64, f64),
    y: (f64, f64),
}

impl Figure for ImpactFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Drawn<DB> {
        let Self {
            a,
            series,
            fits,
            mu,
            window,
            title,
            x,
            y,
        } = self;
        let (a, mu, window, title) = (*a, *mu, *window, *title);
        root.fill(&WHITE)?;
        let (upper, lower) = root.split_vertically(SIZE.1 - 30);
        let mut chart = ChartBuilder::on(&upper)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
        chart
            .configure_mesh()
            .x_desc("time from impact [ms]")
            .y_desc("joint velocity [deg/s]")
            .label_style(("sans-serif", 16))
            .draw()?;
        for (j, s) in series {
            let c = JOINT_COLORS[j % 7];
            chart
                .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))?
                .label(format!("joint {}", j + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        for (j, f) in fits {
            let c = JOINT_COLORS[j % 7];
            chart.draw_series(DashedLineSeries::new(
                f.iter().copied(),
                6,
                4,
                BLACK.stroke_width(2),
            ))?;
            chart.draw_series(std::iter::once(Circle::new(
                (0.0, a.fitted_qdot_plus[*j].to_degrees()),
                5,
                BLACK.filled(),
            )))?;
            for p in a.predictions.iter().filter(|p| (p.mu - mu).abs() < 1e-12) {
                let pt = (0.0, p.qdot_plus[*j].to_degrees());
                let style = c.stroke_width(2);
                match p.inertia {
                    crate::predictor::InertiaVariant::Link => {
                        chart.draw_series(std::iter::once(Circle::new(pt, 7, style)))
                    }
                    crate::predictor::InertiaVariant::MotorRho => {
                        chart.draw_series(std::iter::once(TriangleMarker::new(pt, 8, style)))
                    }
                    crate::predictor::InertiaVariant::MotorTheta => {
                        chart.draw_series(std::iter::once(Cross::new(pt, 7, style)))
                    }
                }?;
            }
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 16))
            .draw()?;
        lower.draw(&Text::new(
            format!("dashed: fitted gross velocity (cubic, {} ms); black dot: fitted qdot+; o M, ^ M+B_rho, x M+B_theta (mu = {mu})", window * 1e3),
            (80, 6),
            ("sans-serif", 15),
        ))
        ?;
        root.present()
    }
}
