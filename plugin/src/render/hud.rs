//! The on-screen comparison (Bevy UI): per joint, markers for the ante-impact velocity, the three refined
//! predictions and the simulated gross post-impact velocity; per-joint errors (17) in °/s; a scrolling
//! plot of the joint velocities with the fitted gross velocity after each impact; status and key legend.

use crate::{ImpactHistory, ImpactMapControl, ImpactMapStatus, ImpactMapTrace, ImpactMapWorld};
use bevy::asset::RenderAssetUsages;
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use impact_map::analysis::{DEFAULT_FIT_WINDOW, LiveImpact, draw_live_velocities, joint_color};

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
    /// Whether variant `k` (0 `M`, 1 `M + B_ρ`, 2 `M + B_θ`) is shown.
    pub fn shows(self, k: usize) -> bool {
        matches!(
            (self, k),
            (Self::All, _) | (Self::Link, 0) | (Self::Rho, 1) | (Self::Theta, 2)
        )
    }
}

/// HUD settings. `Default`: all variants, 2 s plot, the full key legend of the Panda scene.
#[derive(Resource, Clone, Debug)]
pub struct HudSettings {
    /// The variant(s) shown.
    pub shown: VariantShown,
    /// Time span of the velocity plot [s]; default 2.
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
            ("F", "friction on/off"),
            ("K", "change K_T (torque-loop gain)"),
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

impl Plugin for ImpactMapHudPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<HudSettings>()
            .init_resource::<FrameStats>()
            .add_systems(Startup, spawn_hud)
            .add_systems(
                Update,
                (frame_stats, update_status, update_bars, update_plot).chain(),
            );
    }
}

/// Colours of the markers: ante-impact, `M`, `M + B_ρ`, `M + B_θ`, simulated gross.
const MARKER_COLORS: [(f32, f32, f32); 5] = [
    (0.62, 0.62, 0.66),
    (0.92, 0.28, 0.28),
    (0.96, 0.70, 0.16),
    (0.32, 0.88, 0.48),
    (0.25, 0.80, 1.00),
];
const MARKER_NAMES: [&str; 5] = ["ante q'-", "M", "M+B_rho", "M+B_theta", "simulated q'+"];
const MARKER_WIDTH_PX: [f32; 5] = [3.0, 4.0, 4.0, 4.0, 7.0];
const TRACK_PX: f32 = 200.0;
const ERR_PX: f32 = 62.0;
const PLOT_SIZE: (u32, u32) = (500, 210);
const PANEL: Color = Color::srgba(0.05, 0.06, 0.08, 0.78);

fn rgb(c: (f32, f32, f32)) -> Color {
    Color::srgb(c.0, c.1, c.2)
}

#[derive(Component)]
struct StatusText;
#[derive(Component)]
struct ScaleText;
#[derive(Component)]
struct NormText;
#[derive(Component)]
struct LegendText;
#[derive(Component)]
struct Marker {
    joint: usize,
    kind: usize,
}
#[derive(Component)]
struct ErrorCell {
    joint: usize,
    variant: usize,
}

/// The velocity plot's image and its RGB drawing buffer.
#[derive(Resource)]
struct LivePlot {
    image: Handle<Image>,
    rgb: Vec<u8>,
    last_draw: f64,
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

fn spawn_hud(
    mut commands: Commands,
    mut images: ResMut<Assets<Image>>,
    world: Res<ImpactMapWorld>,
) {
    let n = world.scenario.robot.model.nv();
    let white = Color::srgb(0.92, 0.93, 0.95);
    let dim = Color::srgb(0.65, 0.67, 0.72);
    // status, top left
    commands.spawn((
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(8.0),
            left: Val::Px(8.0),
            padding: UiRect::all(Val::Px(8.0)),
            max_width: Val::Px(750.0),
            ..default()
        },
        BackgroundColor(PANEL),
        children![(
            Text::new(""),
            TextFont::from_font_size(15.0),
            TextColor(white),
            StatusText
        )],
    ));
    // key legend, bottom left
    commands.spawn((
        Node {
            position_type: PositionType::Absolute,
            bottom: Val::Px(8.0),
            left: Val::Px(8.0),
            padding: UiRect::all(Val::Px(8.0)),
            ..default()
        },
        BackgroundColor(PANEL),
        children![(text("", 13.0, dim), LegendText)],
    ));
    // per-joint comparison, top right
    let panel = commands
        .spawn((
            Node {
                position_type: PositionType::Absolute,
                top: Val::Px(8.0),
                right: Val::Px(8.0),
                padding: UiRect::all(Val::Px(8.0)),
                flex_direction: FlexDirection::Column,
                row_gap: Val::Px(4.0),
                ..default()
            },
            BackgroundColor(PANEL),
        ))
        .id();
    commands.entity(panel).with_children(|p| {
        p.spawn(text("Velocity jump per joint [deg/s]", 15.0, white));
        // colour key of the markers
        p.spawn(Node {
            flex_direction: FlexDirection::Row,
            column_gap: Val::Px(8.0),
            ..default()
        })
        .with_children(|row| {
            for (k, name) in MARKER_NAMES.iter().enumerate() {
                row.spawn(text(format!("| {name}"), 12.0, rgb(MARKER_COLORS[k])));
            }
        });
        // column heads of the error (17) cells
        p.spawn(Node {
            flex_direction: FlexDirection::Row,
            column_gap: Val::Px(8.0),
            ..default()
        })
        .with_children(|row| {
            row.spawn(cell("", 12.0, dim, 24.0 + TRACK_PX));
            for (v, name) in ["|e| M", "M+B_rho", "M+B_theta"].iter().enumerate() {
                row.spawn(cell(*name, 12.0, rgb(MARKER_COLORS[v + 1]), ERR_PX));
            }
        });
        for j in 0..n {
            p.spawn((Node {
                flex_direction: FlexDirection::Row,
                align_items: AlignItems::Center,
                column_gap: Val::Px(8.0),
                ..default()
            },))
                .with_children(|row| {
                    let [r, g, b] = joint_color(j);
                    row.spawn((
                        text(format!("J{}", j + 1), 14.0, Color::srgb_u8(r, g, b)),
                        Node {
                            width: Val::Px(24.0),
                            ..default()
                        },
                    ));
                    row.spawn((
                        Node {
                            width: Val::Px(TRACK_PX),
                            height: Val::Px(16.0),
                            ..default()
                        },
                        BackgroundColor(Color::srgb(0.16, 0.17, 0.21)),
                    ))
                    .with_children(|track| {
                        // the zero line
                        track.spawn((
                            Node {
                                position_type: PositionType::Absolute,
                                left: Val::Percent(50.0),
                                width: Val::Px(1.0),
                                height: Val::Percent(100.0),
                                ..default()
                            },
                            BackgroundColor(Color::srgb(0.45, 0.46, 0.5)),
                        ));
                        for kind in 0..5 {
                            track.spawn((
                                Node {
                                    position_type: PositionType::Absolute,
                                    left: Val::Percent(50.0),
                                    width: Val::Px(MARKER_WIDTH_PX[kind]),
                                    height: Val::Percent(if kind == 4 { 100.0 } else { 70.0 }),
                                    top: Val::Percent(if kind == 4 { 0.0 } else { 15.0 }),
                                    ..default()
                                },
                                BackgroundColor(rgb(MARKER_COLORS[kind])),
                                Visibility::Hidden,
                                Marker { joint: j, kind },
                            ));
                        }
                    });
                    for v in 0..3 {
                        row.spawn((
                            cell("", 13.0, rgb(MARKER_COLORS[v + 1]), ERR_PX),
                            ErrorCell {
                                joint: j,
                                variant: v,
                            },
                        ));
                    }
                });
        }
        p.spawn((text("", 12.0, dim), ScaleText));
        p.spawn((text("", 13.0, white), NormText));
    });
    // velocity plot, bottom right
    let size = Extent3d {
        width: PLOT_SIZE.0,
        height: PLOT_SIZE.1,
        depth_or_array_layers: 1,
    };
    let image = images.add(Image::new_fill(
        size,
        TextureDimension::D2,
        &[18, 20, 26, 255],
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::default(),
    ));
    commands
        .spawn((
            Node {
                position_type: PositionType::Absolute,
                bottom: Val::Px(8.0),
                right: Val::Px(8.0),
                padding: UiRect::all(Val::Px(6.0)),
                flex_direction: FlexDirection::Column,
                row_gap: Val::Px(4.0),
                max_width: Val::Px(PLOT_SIZE.0 as f32 + 12.0),
                ..default()
            },
            BackgroundColor(PANEL),
        ))
        .with_children(|p| {
            p.spawn(text(
                "Joint velocities [deg/s]; dashed: fitted gross q'+ (cubic, 100 ms)",
                12.0,
                dim,
            ));
            p.spawn(Node {
                flex_direction: FlexDirection::Row,
                column_gap: Val::Px(8.0),
                ..default()
            })
            .with_children(|row| {
                for j in 0..n {
                    let [r, g, b] = joint_color(j);
                    row.spawn(text(format!("J{}", j + 1), 12.0, Color::srgb_u8(r, g, b)));
                }
                row.spawn(text("x prediction  | impact", 12.0, dim));
            });
            p.spawn((
                ImageNode::new(image.clone()),
                Node {
                    width: Val::Px(PLOT_SIZE.0 as f32),
                    height: Val::Px(PLOT_SIZE.1 as f32),
                    ..default()
                },
            ));
        });
    commands.insert_resource(LivePlot {
        image,
        rgb: vec![0; (PLOT_SIZE.0 * PLOT_SIZE.1 * 3) as usize],
        last_draw: f64::NEG_INFINITY,
        t: Vec::new(),
        qdot: Vec::new(),
    });
}

fn frame_stats(mut stats: ResMut<FrameStats>, time: Res<Time<Real>>, status: Res<ImpactMapStatus>) {
    let now = time.elapsed_secs_f64();
    stats.frames += 1;
    stats.window_frames += 1;
    let dt = now - stats.window_start;
    if dt >= 1.0 {
        stats.fps = stats.window_frames as f64 / dt;
        stats.physics_steps_per_s = (status.physics_steps - stats.window_steps) as f64 / dt;
        stats.window_start = now;
        stats.window_frames = 0;
        stats.window_steps = status.physics_steps;
    }
}

#[allow(clippy::too_many_arguments)]
fn update_status(
    world: Res<ImpactMapWorld>,
    control: Res<ImpactMapControl>,
    status: Res<ImpactMapStatus>,
    history: Res<ImpactHistory>,
    settings: Res<HudSettings>,
    stats: Res<FrameStats>,
    mut texts: Query<&mut Text, (With<StatusText>, Without<LegendText>)>,
    mut legend: Query<&mut Text, (With<LegendText>, Without<StatusText>)>,
) {
    let w = &world.world;
    let sc = &world.scenario;
    let mut s = format!(
        "{}: {}\nt = {:.3} s   {}   contacts: {}   mu = {:.2}\n",
        sc.name,
        sc.description,
        w.time(),
        if control.paused { "PAUSED" } else { "running" },
        w.contact_starts(),
        sc.environment.friction.mu,
    );
    let kt = sc.robot.actuators.torque_gain();
    let kt_text = if kt.iter().all(|k| (k - kt[0]).abs() < 1e-12) {
        format!("{:.2} (every joint)", kt[0])
    } else {
        let v: Vec<String> = kt.iter().map(|k| format!("{k:.2}")).collect();
        format!("[{}]", v.join(", "))
    };
    s += &format!("K_T = {kt_text}   showing: {}\n", settings.shown.label());
    if !settings.note.is_empty() {
        s += &settings.note;
        s.push('\n');
    }
    match (history.0.last(), w.contact()) {
        (Some(r), Some(c)) => {
            let p = r.predicted_normal_impulse;
            let duration = c.end_time.map_or(String::from("ongoing"), |e| {
                format!("{:.1} ms", (e - c.start_time) * 1e3)
            });
            s += &format!(
                "impact at t = {:.4} s; contact impulse {:.3} N s ({duration})\n  rigid map Lambda_N: M {:.3}, M+B_rho {:.3}, M+B_theta {:.3} N s\n",
                r.time, c.impulse, p[0], p[1], p[2]
            );
        }
        (None, Some(c)) if c.active => {
            s += "contact: sampling 100 ms for the gross post-impact velocity...\n";
        }
        _ => s += "approaching the plate...\n",
    }
    if let Some(e) = &status.error {
        s += &format!("error: {e}\n");
    }
    s += &format!(
        "{:.1} frames/s   {:.0} physics steps/s ({:.2}x real time)",
        stats.fps,
        stats.physics_steps_per_s,
        stats.physics_steps_per_s / world.settings.physics_hz
    );
    for mut t in &mut texts {
        t.0.clone_from(&s);
    }
    let l = settings
        .legend
        .iter()
        .map(|(k, a)| format!("{k:>6}  {a}"))
        .collect::<Vec<_>>()
        .join("\n");
    for mut t in &mut legend {
        if t.0 != l {
            t.0.clone_from(&l);
        }
    }
}

#[allow(clippy::type_complexity)]
fn update_bars(
    world: Res<ImpactMapWorld>,
    history: Res<ImpactHistory>,
    settings: Res<HudSettings>,
    mut markers: Query<(&Marker, &mut Node, &mut Visibility)>,
    mut cells: Query<(&ErrorCell, &mut Text), (Without<ScaleText>, Without<NormText>)>,
    mut scale: Query<&mut Text, (With<ScaleText>, Without<NormText>, Without<ErrorCell>)>,
    mut norm: Query<&mut Text, (With<NormText>, Without<ScaleText>, Without<ErrorCell>)>,
) {
    let report = history.0.last();
    let live: Vec<f64> = world.world.qdot().iter().map(|v| v.to_degrees()).collect();
    let deg = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<f64>>();
    // values[kind][joint] in °/s
    let values: [Option<Vec<f64>>; 5] = match report {
        Some(r) => [
            Some(deg(&r.qdot_minus)),
            Some(deg(&r.predicted_qdot_plus.link)),
            Some(deg(&r.predicted_qdot_plus.rho)),
            Some(deg(&r.predicted_qdot_plus.theta)),
            Some(deg(&r.simulated_qdot_plus)),
        ],
        None => [Some(live), None, None, None, None],
    };
    let vmax = values
        .iter()
        .flatten()
        .flat_map(|v| v.iter())
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let scale_deg = ((vmax * 1.1 / 10.0).ceil() * 10.0).max(10.0);
    for (m, mut node, mut vis) in &mut markers {
        let shown = m.kind == 0 || m.kind == 4 || settings.shown.shows(m.kind - 1);
        match values[m.kind].as_ref().and_then(|v| v.get(m.joint)) {
            Some(x) if x.is_finite() && shown => {
                let pct = (50.0 + 50.0 * x / scale_deg).clamp(0.0, 100.0) as f32;
                let px = pct / 100.0 * TRACK_PX - MARKER_WIDTH_PX[m.kind] / 2.0;
                // assign only on change: a write marks the UI for a new layout
                if node.left != Val::Px(px) {
                    node.left = Val::Px(px);
                }
                if *vis != Visibility::Inherited {
                    *vis = Visibility::Inherited;
                }
            }
            _ => {
                if *vis != Visibility::Hidden {
                    *vis = Visibility::Hidden;
                }
            }
        }
    }
    for (e, mut t) in &mut cells {
        let s = match report {
            Some(r) if settings.shown.shows(e.variant) => {
                let errs = [
                    &r.abs_error_deg_s.link,
                    &r.abs_error_deg_s.rho,
                    &r.abs_error_deg_s.theta,
                ][e.variant];
                format!("{:6.2}", errs[e.joint])
            }
            Some(_) => String::new(),
            None if e.variant == 0 => "  --".to_string(),
            None => String::new(),
        };
        if t.0 != s {
            t.0 = s;
        }
    }
    let scale_text = format!(
        "bars: -{scale_deg:.0} .. 0 .. +{scale_deg:.0} deg/s; |e| = |predicted - simulated q'+| (17)"
    );
    for mut t in &mut scale {
        if t.0 != scale_text {
            t.0.clone_from(&scale_text);
        }
    }
    let norm_text = match report {
        Some(r) => {
            let n = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            format!(
                "norm of |e|: M {:.2}  M+B_rho {:.2}  M+B_theta {:.2} deg/s",
                n(&r.abs_error_deg_s.link),
                n(&r.abs_error_deg_s.rho),
                n(&r.abs_error_deg_s.theta)
            )
        }
        None => String::new(),
    };
    for mut t in &mut norm {
        if t.0 != norm_text {
            t.0.clone_from(&norm_text);
        }
    }
}

fn update_plot(
    mut plot: ResMut<LivePlot>,
    trace: Res<ImpactMapTrace>,
    history: Res<ImpactHistory>,
    settings: Res<HudSettings>,
    time: Res<Time<Real>>,
    mut images: ResMut<Assets<Image>>,
) {
    // redraw at most 10 times per second of real time, and only when there is something new
    let now = time.elapsed_secs_f64();
    if now - plot.last_draw < 0.1 || !(trace.is_changed() || history.is_changed()) {
        return;
    }
    plot.last_draw = now;
    let plot = &mut *plot;
    plot.t.clear();
    plot.t.extend(trace.t.iter());
    plot.qdot.resize_with(trace.qdot.len(), Vec::new);
    for (dst, src) in plot.qdot.iter_mut().zip(trace.qdot.iter()) {
        dst.clone_from(src);
    }
    let rows: Vec<&[f64]> = plot.qdot.iter().map(|v| v.as_slice()).collect();
    let variant = match settings.shown {
        VariantShown::Link => 0,
        VariantShown::Rho => 1,
        _ => 2,
    };
    let impacts: Vec<LiveImpact> = history
        .0
        .iter()
        .map(|r| LiveImpact {
            time: r.time,
            gross: &r.simulated_qdot_plus,
            predicted: [
                &r.predicted_qdot_plus.link,
                &r.predicted_qdot_plus.rho,
                &r.predicted_qdot_plus.theta,
            ][variant],
            fit_window: DEFAULT_FIT_WINDOW,
        })
        .collect();
    if draw_live_velocities(
        &mut plot.rgb,
        PLOT_SIZE,
        &plot.t,
        &rows,
        settings.plot_window_s,
        &impacts,
    )
    .is_err()
    {
        return;
    }
    if let Some(mut img) = images.get_mut(&plot.image)
        && let Some(data) = img.data.as_mut()
    {
        for (px, src) in data.chunks_exact_mut(4).zip(plot.rgb.chunks_exact(3)) {
            px[..3].copy_from_slice(src);
            px[3] = 255;
        }
    }
}
