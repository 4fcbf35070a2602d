//! The paper's Fig. 3: the post-impact joint velocities of the flexible-joint robot with the
//! continuous contact law, overlaid with three rigid-joint robots (model 8) whose impact map uses
//! `M`, `M + B_ρ` and `M + B_θ`.

use super::{Drawn, Figure, JOINT_COLORS, PlotError, render};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::Path;

/// One velocity trace: `(t [s], q̇ [rad/s] per joint)` samples and a label.
pub struct Trace<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Samples `(t, q̇)`.
    pub samples: Vec<(f64, Vec<f64>)>,
}

/// Fig. 3: `flexible` (solid) and the `rigid` traces (dashed, dotted, dash-dot) for every joint, over
/// `window` = `(t0, t1)` \[s\], velocities in °/s, colour per joint. PNG or SVG by `path`'s extension.
pub fn plot_rigid_comparison(
    flexible: &Trace,
    rigid: &[Trace],
    window: (f64, f64),
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    let inside = |t: &Trace| -> Vec<(f64, Vec<f64>)> {
        t.samples
            .iter()
            .filter(|(s, _)| *s >= window.0 && *s <= window.1)
            .map(|(s, v)| (*s, v.iter().map(|x| x.to_degrees()).collect()))
            .collect()
    };
    let flex = inside(flexible);
    let rig: Vec<_> = rigid.iter().map(|r| (r.label, inside(r))).collect();
    let all = flex
        .iter()
        .chain(rig.iter().flat_map(|(_, s)| s.iter()))
        .flat_map(|(_, v)| v.iter().copied());
    let (lo, hi) = all.fold((0.0f64, 0.0f64), |(l, h), v| (l.min(v), h.max(v)));
    let pad = 0.08 * (hi - lo).max(1.0);
    render(
        path,
        &RigidFigure {
            title,
            flexible: (flexible.label, flex),
            rigid: rig,
            x: window,
            y: (lo - pad, hi + pad),
        },
    )
}

type Series<'a> = (&'a str, Vec<(f64, Vec<f64>)>);

struct RigidFigure<'a> {
    title: &'a str,
    flexible: Series<'a>,
    rigid: Vec<Series<'a>>,
    x: (f64, f64),
    y: (f64, f64),
}

impl Figure for RigidFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Drawn<DB> {
        root.fill(&WHITE)?;
        let ms = |t: f64| t * 1e3;
        let mut chart = ChartBuilder::on(&root)
            .caption(self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(ms(self.x.0)..ms(self.x.1), self.y.0..self.y.1)?;
        chart
            .configure_mesh()
            .x_desc("time [ms]")
            .y_desc("joint velocity [deg/s]")
            .label_style(("sans-serif", 16))
            .draw()?;
        let n = self.flexible.1.first().map_or(0, |(_, v)| v.len());
        // flexible: solid, 2 px; rigid variants: dashes of decreasing length
        let dashes: [(u32, u32); 3] = [(14, 6), (6, 5), (2, 4)];
        for j in 0..n {
            let c = JOINT_COLORS[j % JOINT_COLORS.len()];
            let pts: Vec<(f64, f64)> = self
                .flexible
                .1
                .iter()
                .map(|(t, v)| (ms(*t), v[j]))
                .collect();
            let s = chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
            if j == 0 {
                let label = self.flexible.0.to_string();
                s.label(label).legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], BLACK.stroke_width(2))
                });
            }
            for (k, (label, samples)) in self.rigid.iter().enumerate() {
                let (on, off) = dashes[k % dashes.len()];
                let pts: Vec<(f64, f64)> = samples.iter().map(|(t, v)| (ms(*t), v[j])).collect();
                let s =
                    chart.draw_series(DashedLineSeries::new(pts, on, off, c.stroke_width(2)))?;
                if j == 0 {
                    let label = label.to_string();
                    s.label(label).legend(move |(x, y)| {
                        DashedPathElement::new(
                            vec![(x, y), (x + 22, y)],
                            on,
                            off,
                            BLACK.stroke_width(2),
                        )
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .label_font(("sans-serif", 15))
            .draw()?;
        root.present()
    }
}
