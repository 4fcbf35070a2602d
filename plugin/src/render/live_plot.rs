//! The HUD's live velocity plot (plotters into an RGB buffer copied into a Bevy `Image`), drawn with
//! the core's figure font and joint colours.

use impact_map::analysis::{joint_color, register_font};

/// Tick labels per axis. On wasm32 plotters cannot draw text into a bitmap (its text goes through the
/// browser's canvas, and its bitmap backend panics on it: found by scripts/web_check.sh), so the web
/// page's plot has none.
const TICK_LABELS: usize = if cfg!(target_arch = "wasm32") { 0 } else { 6 };
use plotters::prelude::*;

/// Why the live plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LivePlotError {
    /// The RGB buffer does not match the size.
    #[error("buffer of {got} bytes for a {width}x{height} RGB plot")]
    BufferSize {
        /// Bytes given.
        got: usize,
        /// Width \[px\].
        width: u32,
        /// Height \[px\].
        height: u32,
    },
    /// Times and samples of different lengths.
    #[error("{times} times but {samples} samples")]
    Lengths {
        /// Times.
        times: usize,
        /// Samples.
        samples: usize,
    },
    /// plotters failed.
    #[error("drawing: {0}")]
    Draw(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for LivePlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        LivePlotError::Draw(e.to_string())
    }
}

fn joint_rgb(j: usize) -> RGBColor {
    let [r, g, b] = joint_color(j);
    RGBColor(r, g, b)
}

/// An impact marked on the live velocity plot ([`draw_live_velocities`]).
#[derive(Clone, Copy, Debug)]
pub struct LiveImpact<'a> {
    /// Impact time \[s\].
    pub time: f64,
    /// Fitted gross post-impact velocity per joint [rad/s], drawn dashed over the fit window.
    pub gross: &'a [f64],
    /// A prediction per joint [rad/s], drawn as crosses at the impact time.
    pub predicted: &'a [f64],
    /// Fit window \[s\] (the paper's 100 ms).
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
) -> Result<(), LivePlotError> {
    register_font();
    if buf.len() != (size.0 as usize) * (size.1 as usize) * 3 {
        return Err(LivePlotError::BufferSize {
            got: buf.len(),
            width: size.0,
            height: size.1,
        });
    }
    if t.len() != qdot.len() {
        return Err(LivePlotError::Lengths {
            times: t.len(),
            samples: qdot.len(),
        });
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
    root.fill(&bg)?;
    let mut chart = ChartBuilder::on(&root)
        .margin(6)
        .x_label_area_size(24)
        .y_label_area_size(44)
        .build_cartesian_2d(
            t_start..t_end.max(t_start + 1e-3),
            (ymin - pad)..(ymax + pad),
        )?;
    chart
        .configure_mesh()
        .bold_line_style(RGBColor(60, 64, 74))
        .light_line_style(RGBColor(32, 35, 43))
        .axis_style(fg)
        .x_labels(TICK_LABELS)
        .y_labels(TICK_LABELS)
        .x_label_formatter(&|x| format!("{x:.1} s"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style(("sans-serif", 13).into_font().color(&fg))
        .draw()?;
    for j in 0..nj {
        let c = joint_rgb(j);
        let pts = t
            .iter()
            .zip(qdot)
            .filter(|(ti, v)| in_view(**ti) && v.get(j).is_some_and(|x| x.is_finite()))
            .map(|(ti, v)| (*ti, v[j].to_degrees()));
        chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
    }
    for im in impacts.iter().filter(|im| in_view(im.time)) {
        let t1 = (im.time + im.fit_window).min(t_end.max(im.time));
        for (j, g) in im.gross.iter().enumerate().filter(|(_, g)| g.is_finite()) {
            chart.draw_series(DashedLineSeries::new(
                [(im.time, g.to_degrees()), (t1, g.to_degrees())],
                5,
                3,
                WHITE.stroke_width(2),
            ))?;
            if let Some(p) = im.predicted.get(j).filter(|p| p.is_finite()) {
                chart.draw_series(std::iter::once(Cross::new(
                    (im.time, p.to_degrees()),
                    5,
                    joint_rgb(j).stroke_width(2),
                )))?;
            }
        }
        chart.draw_series(std::iter::once(PathElement::new(
            [(im.time, ymin - pad), (im.time, ymax + pad)],
            RGBColor(255, 220, 90).stroke_width(1),
        )))?;
    }
    root.present()?;
    Ok(())
}
