//! Figures (plotters; PNG or SVG by the file extension, written atomically):
//! * [`plot_impact`]: joint velocities around the impact with the fitted gross post-impact velocity and
//!   the predictions at the impact time (the paper's Fig. 3/4/5);
//! * [`plot_type_means`]: per joint, the mean ante-impact velocity, the mean fitted post-impact velocity
//!   and the mean predictions of two variants over the repetitions of an experiment type (Fig. 6/7).
//!
//! Text is drawn with the embedded DejaVu Sans (`assets/fonts`, Bitstream Vera licence), so no system
//! font library is needed.

use super::{ExperimentType, ImpactAnalysis, JointRecording, Variant, fit_polynomial};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const SIZE: (u32, u32) = (1100, 650);

/// A figure that could not be drawn or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PlotError {
    /// The output path.
    pub path: String,
    /// What failed.
    pub message: String,
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Something that draws itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Render `fig` into `path` (`.png` or `.svg`), atomically.
fn render(path: &Path, fig: &impl Figure) -> Result<(), PlotError> {
    register_font();
    let err = |message: String| PlotError {
        path: path.display().to_string(),
        message,
    };
    let bytes = match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
                fig.draw(root).map_err(err)?;
            }
            s.into_bytes()
        }
        Some("png") => {
            let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
                fig.draw(root).map_err(err)?;
            }
            let img = image::RgbImage::from_raw(SIZE.0, SIZE.1, buf)
                .ok_or_else(|| err("image buffer size".into()))?;
            let mut out = std::io::Cursor::new(Vec::new());
            img.write_to(&mut out, image::ImageOutputFormat::Png)
                .map_err(|e| err(e.to_string()))?;
            out.into_inner()
        }
        _ => return Err(err("the file name must end in .png or .svg".into())),
    };
    crate::util::write_atomic(path, &bytes).map_err(|e| err(e.to_string()))
}

fn velocity(rec: &JointRecording, j: usize) -> Vec<f64> {
    match &rec.qdot {
        Some(v) => v[j].clone(),
        None => {
            let dt = rec.dt();
            let q = &rec.q[j];
            (0..q.len())
                .map(|i| {
                    if i == 0 || i + 1 == q.len() {
                        f64::NAN
                    } else {
                        (q[i + 1] - q[i - 1]) / (2.0 * dt)
                    }
                })
                .collect()
        }
    }
}

/// The colour of joint `j` (0-based) in every figure, sRGB bytes (matplotlib's tab10 order).
pub fn joint_color(j: usize) -> [u8; 3] {
    let RGBColor(r, g, b) = JOINT_COLORS[j % JOINT_COLORS.len()];
    [r, g, b]
}

const JOINT_COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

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
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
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
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (upper, lower) = root.split_vertically(SIZE.1 - 30);
        let mut chart = ChartBuilder::on(&upper)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("time from impact [ms]")
            .y_desc("joint velocity [deg/s]")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(|e| e.to_string())?;
        for (j, s) in series {
            let c = JOINT_COLORS[j % 7];
            chart
                .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(format!("joint {}", j + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        for (j, f) in fits {
            let c = JOINT_COLORS[j % 7];
            chart
                .draw_series(DashedLineSeries::new(
                    f.iter().copied(),
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (0.0, a.fitted_qdot_plus[*j].to_degrees()),
                    5,
                    BLACK.filled(),
                )))
                .map_err(|e| e.to_string())?;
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
                }
                .map_err(|e| e.to_string())?;
            }
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(|e| e.to_string())?;
        lower.draw(&Text::new(
            format!("dashed: fitted gross velocity (cubic, {} ms); black dot: fitted qdot+; o M, ^ M+B_rho, x M+B_theta (mu = {mu})", window * 1e3),
            (80, 6),
            ("sans-serif", 15),
        ))
        .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    }
}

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
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        let Self {
            n,
            title,
            labels,
            lines,
            y,
        } = self;
        let n = *n;
        let [ante, post, p1, p2] = lines;
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(0.5f64..(n as f64 + 0.5), y.0..y.1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("joint")
            .y_desc("velocity [deg/s]")
            .x_labels(n)
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(|e| e.to_string())?;
        let line = |v: &[f64]| (0..n).map(|j| ((j + 1) as f64, v[j])).collect::<Vec<_>>();
        let green = RGBColor(0, 150, 0);
        for (v, c, name) in [
            (ante, BLACK, "ante-impact qdot-".to_string()),
            (post, BLUE, "fitted qdot+".to_string()),
            (p1, green, format!("predicted, {}", labels[0])),
            (p2, RED, format!("predicted, {}", labels[1])),
        ] {
            chart
                .draw_series(LineSeries::new(line(v), c.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            chart
                .draw_series(line(v).into_iter().map(|p| Circle::new(p, 5, c.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    }
}

/// An impact marked on the live velocity plot ([`draw_live_velocities`]).
#[derive(Clone, Copy, Debug)]
pub struct LiveImpact<'a> {
    /// Impact time [s].
    pub time: f64,
    /// Fitted gross post-impact velocity per joint [rad/s], drawn dashed over the fit window.
    pub gross: &'a [f64],
    /// A prediction per joint [rad/s], drawn as crosses at the impact time.
    pub predicted: &'a [f64],
    /// Fit window [s] (the paper's 100 ms).
    pub fit_window: f64,
}

/// Draw a scrolling plot of joint velocities into an RGB buffer (`size.0 × size.1 × 3` bytes, row major):
/// the samples `(t[i], qdot[i][j])` [s, rad/s] of the last `window_s` seconds in °/s, one colour per joint,
/// and for each impact in view the fitted gross velocity (dashed, over its fit window) and the predicted
/// post-impact velocity (crosses). Dark background, for on-screen overlays (the Bevy HUD).
pub fn draw_live_velocities(
    buf: &mut [u8],
    size: (u32, u32),
    t: &[f64],
    qdot: &[&[f64]],
    window_s: f64,
    impacts: &[LiveImpact<'_>],
) -> Result<(), String> {
    register_font();
    if buf.len() != (size.0 as usize) * (size.1 as usize) * 3 {
        return Err(format!(
            "buffer of {} bytes for a {}x{} RGB plot",
            buf.len(),
            size.0,
            size.1
        ));
    }
    if t.len() != qdot.len() {
        return Err(format!("{} times but {} samples", t.len(), qdot.len()));
    }
    let t_end = t.last().copied().unwrap_or(0.0);
    // the last window_s seconds, or all samples while there are fewer
    let t_start = (t_end - window_s.max(1e-3)).max(t.first().copied().unwrap_or(0.0));
    let in_view = |x: f64| x >= t_start;
    let nj = qdot.first().map_or(0, |v| v.len());
    let mut ymin = f64::INFINITY;
    let mut ymax = f64::NEG_INFINITY;
    for (ti, v) in t.iter().zip(qdot) {
        if in_view(*ti) {
            for x in v.iter().filter(|x| x.is_finite()) {
                ymin = ymin.min(x.to_degrees());
                ymax = ymax.max(x.to_degrees());
            }
        }
    }
    for im in impacts.iter().filter(|im| in_view(im.time)) {
        for x in im
            .gross
            .iter()
            .chain(im.predicted)
            .filter(|x| x.is_finite())
        {
            ymin = ymin.min(x.to_degrees());
            ymax = ymax.max(x.to_degrees());
        }
    }
    if !(ymin.is_finite() && ymax.is_finite()) {
        (ymin, ymax) = (-10.0, 10.0);
    }
    let pad = 0.08 * (ymax - ymin).max(5.0);
    let bg = RGBColor(18, 20, 26);
    let fg = RGBColor(210, 214, 222);
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    root.fill(&bg).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .margin(6)
        .x_label_area_size(24)
        .y_label_area_size(44)
        .build_cartesian_2d(
            t_start..t_end.max(t_start + 1e-3),
            (ymin - pad)..(ymax + pad),
        )
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .bold_line_style(RGBColor(60, 64, 74))
        .light_line_style(RGBColor(32, 35, 43))
        .axis_style(fg)
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|x| format!("{x:.1} s"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style(("sans-serif", 13).into_font().color(&fg))
        .draw()
        .map_err(|e| e.to_string())?;
    for j in 0..nj {
        let c = JOINT_COLORS[j % 7];
        let pts = t
            .iter()
            .zip(qdot)
            .filter(|(ti, v)| in_view(**ti) && v.get(j).is_some_and(|x| x.is_finite()))
            .map(|(ti, v)| (*ti, v[j].to_degrees()));
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .map_err(|e| e.to_string())?;
    }
    for im in impacts.iter().filter(|im| in_view(im.time)) {
        let t1 = (im.time + im.fit_window).min(t_end.max(im.time));
        for (j, g) in im.gross.iter().enumerate().filter(|(_, g)| g.is_finite()) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(im.time, g.to_degrees()), (t1, g.to_degrees())],
                    5,
                    3,
                    WHITE.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?;
            if let Some(p) = im.predicted.get(j).filter(|p| p.is_finite()) {
                chart
                    .draw_series(std::iter::once(Cross::new(
                        (im.time, p.to_degrees()),
                        5,
                        JOINT_COLORS[j % 7].stroke_width(2),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(im.time, ymin - pad), (im.time, ymax + pad)],
                RGBColor(255, 220, 90).stroke_width(1),
            )))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}
