//! Figures (plotters; PNG or SVG by the file extension, written atomically):
//! * [`plot_impact`]: joint velocities around the impact with the fitted gross post-impact velocity and
//!   the predictions at the impact time (the paper's Fig. 3/4/5);
//! * [`plot_type_means`]: per joint, the mean ante-impact velocity, the mean fitted post-impact velocity
//!   and the mean predictions of two variants over the repetitions of an experiment type (Fig. 6/7).
//!
//! Text is drawn with the embedded DejaVu Sans (`assets/fonts`, Bitstream Vera licence), so no system
//! font library is needed. One file per figure (`impact.rs`, `type_means.rs`); the plugin's live HUD
//! plot draws with the same font ([`register_font`]) and joint colours ([`joint_color`]).

mod identify_profile;
mod impact;
mod rigid_comparison;
mod type_means;

pub use identify_profile::plot_identify_profile;
pub use impact::plot_impact;
pub use rigid_comparison::{Trace, plot_rigid_comparison};
pub use type_means::plot_type_means;

use super::JointRecording;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[cfg(not(target_arch = "wasm32"))]
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
pub(super) const SIZE: (u32, u32) = (1100, 650);

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The file name ends in neither `.png` nor `.svg`.
    #[error("{}: the file name must end in .png or .svg", path.display())]
    Format {
        /// The output path.
        path: PathBuf,
    },
    /// plotters could not draw the figure (its error types are generic over the backend, so the
    /// message is kept as text).
    #[error("{}: drawing: {message}", path.display())]
    Draw {
        /// The output path.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// The PNG could not be encoded.
    #[error("{}: PNG encoding: {source}", path.display())]
    Encode {
        /// The output path.
        path: PathBuf,
        /// The encoder's error.
        source: image::ImageError,
    },
    /// The file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Register the embedded DejaVu Sans as plotters' `sans-serif` (once per process). On wasm32 plotters
/// has no font registry (text goes through the browser's fonts): nothing to do.
pub fn register_font() {
    #[cfg(not(target_arch = "wasm32"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
        });
    }
}

/// What a plotters drawing call returns on backend `DB`.
type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something that draws itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Drawn<DB>;
}

/// Render `fig` into `path` (`.png` or `.svg`), atomically.
fn render(path: &Path, fig: &impl Figure) -> Result<(), PlotError> {
    register_font();
    let p = || path.to_path_buf();
    let draw = |message: String| PlotError::Draw { path: p(), message };
    let bytes = match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
                fig.draw(root).map_err(|e| draw(e.to_string()))?;
            }
            s.into_bytes()
        }
        Some("png") => {
            let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
                fig.draw(root).map_err(|e| draw(e.to_string()))?;
            }
            let img = image::RgbImage::from_raw(SIZE.0, SIZE.1, buf)
                .ok_or_else(|| draw("image buffer size".into()))?;
            let mut out = std::io::Cursor::new(Vec::new());
            img.write_to(&mut out, image::ImageOutputFormat::Png)
                .map_err(|source| PlotError::Encode { path: p(), source })?;
            out.into_inner()
        }
        _ => return Err(PlotError::Format { path: p() }),
    };
    crate::util::write_atomic(path, &bytes).map_err(|source| PlotError::Io { path: p(), source })
}

pub(super) fn velocity(rec: &JointRecording, j: usize) -> Vec<f64> {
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

pub(super) const JOINT_COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];
