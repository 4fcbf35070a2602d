//! The on-screen comparison (Bevy UI): per joint, markers for the ante-impact velocity, the three refined
//! predictions and the simulated gross post-impact velocity; per-joint errors (17) in °/s; a scrolling
//! plot of the joint velocities with the fitted gross velocity after each impact; status and key legend.

use super::live_plot::{LiveImpact, draw_live_velocities};
use super::{RobotView, focused};
use crate::ImpactMapControl;
use bevy::asset::RenderAssetUsages;
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use impact_map::analysis::{DEFAULT_FIT_WINDOW, joint_color};
use impact_map::predictor::InertiaVariant;

/// The HUD: status (top left), per-joint comparison (top right), velocity plot (bottom right), key
/// legend (bottom left). Reads [`HudSettings`]; keeps [`FrameStats`].
pub struct ImpactMapHudPlugin;

/// Which inertia variant of the refined map the HUD shows (key `I` in the teaching scenes cycles it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VariantShown {
    /// All three: `M`, `M + B_ρ`, `M + B_θ`.
    #[default]
    All,
    /// `M` (the earlier rigid predictor).
    Link,
    /// `M + B_ρ` (physical motor inertia).
    Rho,
    /// `M + B_θ` (the paper's refined map, eq 16).
    Theta,
}

impl VariantShown {
    /// The next one in the cycle All → M → M + B_ρ → M + B_θ → All.
    pub fn next(self) -> Self {
        match self {
            Self::All => Self::Link,
            Self::Link => Self::Rho,
            Self::Rho => Self::Theta,
            Self::Theta => Self::All,
        }
    }
    /// Display name.
    pub fn label(self) -> &'static str {
        match self {
            Self::All => "all",
            Self::Link => "M",
            Self::Rho => "M + B_rho",
            Self::Theta => "M + B_theta",
        }
    }
    /// Whether variant `v` is shown.
    pub fn shows(self, v: InertiaVariant) -> bool {
        matches!(
            (self, v),
            (Self::All, _)
                | (Self::Link, InertiaVariant::Link)
                | (Self::Rho, InertiaVariant::MotorRho)
                | (Self::Theta, InertiaVariant::MotorTheta)
        )
    }
    /// The variant whose predictions the plot marks (`M + B_θ` when all are shown).
    pub fn plotted(self) -> InertiaVariant {
        match self {
            Self::Link => InertiaVariant::Link,
            Self::Rho => InertiaVariant::MotorRho,
            _ => InertiaVariant::MotorTheta,
        }
    }
}

/// HUD settings. `Default`: all variants, 2 s plot, the full key legend of the Panda scene.
#[derive(Resource, Clone, Debug)]
pub struct HudSettings {
    /// The variant(s) shown.
    pub shown: VariantShown,
    /// Time span of the velocity plot \[s\]; default 2.
    pub plot_window_s: f64,
    /// Key legend lines (`key`, `action`).
    pub legend: Vec<(String, String)>,
    /// Extra status line (the teaching scenes put μ and `K_T` settings here).
    pub note: String,
}

impl Default for HudSettings {
    fn default() -> Self {
        let keys = [
            ("R", "restart"),
            ("1-0", "experiment type 1-10"),
            ("I", "cycle the inertia variant shown"),
            ("F / M", "plate friction off-on / next mu"),
            ("PgUp/PgDn [ ]", "plate height / tilt"),
            ("K", "change K_T (torque-loop gain)"),
            ("S", "slow motion: x1 / x0.1 / x0.01"),
            ("Space", "pause"),
            (".", "single step (paused)"),
            ("drag / wheel / arrows", "orbit / zoom the camera"),
        ];
        Self {
            shown: VariantShown::All,
            plot_window_s: 2.0,
            legend: keys
                .iter()
                .map(|(k, a)| (k.to_string(), a.to_string()))
                .collect(),
            note: String::new(),
        }
    }
}

/// The status panel's text as last drawn (for checks of a real window: `StateLogPlugin`).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct HudStatus(pub String);

/// Frame rate and physics rate, averaged over the last second of real time.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Frames rendered since the app started.
    pub frames: u64,
    /// Frames per second (last second).
    pub fps: f64,
    /// Physics periods per second of real time (last second).
    pub physics_steps_per_s: f64,
    window_start: f64,
    window_frames: u64,
    window_steps: u64,
}

mod layout;
mod update;

impl Plugin for ImpactMapHudPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<HudSettings>()
            .init_resource::<FrameStats>()
            .init_resource::<HudStatus>()
            .add_systems(
                Update,
                (
                    layout::spawn_hud,
                    update::frame_stats,
                    update::update_status,
                    update::update_bars,
                    update::update_plot,
                )
                    .chain(),
            );
    }
}

/// What a per-joint marker on a velocity track shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MarkerKind {
    /// The ante-impact velocity `q̇⁻` (before any impact: the live velocity).
    AnteImpact,
    /// The prediction of one variant.
    Predicted(InertiaVariant),
    /// The simulated gross post-impact velocity.
    Simulated,
}

impl MarkerKind {
    /// All kinds, in drawing order.
    const ALL: [MarkerKind; 5] = [
        MarkerKind::AnteImpact,
        MarkerKind::Predicted(InertiaVariant::Link),
        MarkerKind::Predicted(InertiaVariant::MotorRho),
        MarkerKind::Predicted(InertiaVariant::MotorTheta),
        MarkerKind::Simulated,
    ];
    fn color(self) -> Color {
        match self {
            MarkerKind::AnteImpact => Color::srgb(0.62, 0.62, 0.66),
            MarkerKind::Predicted(v) => variant_color(v),
            MarkerKind::Simulated => Color::srgb(0.25, 0.80, 1.00),
        }
    }
    fn name(self) -> &'static str {
        match self {
            MarkerKind::AnteImpact => "ante q'-",
            MarkerKind::Predicted(v) => variant_label(v),
            MarkerKind::Simulated => "simulated q'+",
        }
    }
    fn width_px(self) -> f32 {
        match self {
            MarkerKind::AnteImpact => 3.0,
            MarkerKind::Predicted(_) => 4.0,
            MarkerKind::Simulated => 7.0,
        }
    }
}

/// The colour of a variant's markers and error column.
fn variant_color(v: InertiaVariant) -> Color {
    match v {
        InertiaVariant::Link => Color::srgb(0.92, 0.28, 0.28),
        InertiaVariant::MotorRho => Color::srgb(0.96, 0.70, 0.16),
        InertiaVariant::MotorTheta => Color::srgb(0.32, 0.88, 0.48),
    }
}

/// Short label of a variant.
fn variant_label(v: InertiaVariant) -> &'static str {
    match v {
        InertiaVariant::Link => "M",
        InertiaVariant::MotorRho => "M+B_rho",
        InertiaVariant::MotorTheta => "M+B_theta",
    }
}
const TRACK_PX: f32 = 200.0;
const ERR_PX: f32 = 62.0;
const PLOT_SIZE: (u32, u32) = (500, 210);
const PANEL: Color = Color::srgba(0.05, 0.06, 0.08, 0.78);

/// What a HUD text node shows (one component for all, so each update system needs one query).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
enum HudText {
    /// The status panel.
    Status,
    /// The key legend.
    Legend,
    /// The bars' scale line.
    Scale,
    /// The error norms per variant.
    Norm,
    /// The eq (17) error of one variant on one joint.
    Error {
        joint: usize,
        variant: InertiaVariant,
    },
}

/// A per-joint marker on a velocity track.
#[derive(Component)]
struct Marker {
    joint: usize,
    kind: MarkerKind,
}

/// The velocity plot's image and its RGB drawing buffer.
#[derive(Resource)]
struct LivePlot {
    image: Handle<Image>,
    rgb: Vec<u8>,
    last_draw: f64,
    /// Last trace time and report count drawn.
    drawn: (Option<f64>, usize),
    t: Vec<f64>,
    qdot: Vec<Vec<f64>>,
}

fn text(s: impl Into<String>, size: f32, color: Color) -> impl Bundle {
    (
        Text::new(s),
        TextFont::from_font_size(size),
        TextColor(color),
        TextLayout::no_wrap(),
    )
}

/// A fixed-width, non-wrapping text cell.
fn cell(s: impl Into<String>, size: f32, color: Color, width: f32) -> impl Bundle {
    (
        text(s, size, color),
        Node {
            width: Val::Px(width),
            ..default()
        },
    )
}
