//! The scenes' test and development harness: screenshot-and-exit for the window checks, measured
//! runs, state logs and the scenes' command-line arguments. Hidden from the docs: for this
//! repository's examples and scripts.

use super::{FrameStats, HudStatus, OrbitCamera, RobotView, focused};
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use std::path::PathBuf;

/// Run the scene until `after_report_s` of simulated time after the first impact report, then pause the
/// simulation and wait until at least `min_frames` frames have been drawn (early frames are black while
/// shaders compile under software rendering) and the HUD has caught up; save a PNG of the window
/// atomically, print the frame and physics rates, and exit. Exits with an error if no report arrives
/// within `timeout_s` of real time or the capture fails.
#[derive(Resource, Clone, Debug)]
pub struct ScreenshotPlugin {
    /// Output file (`.png`).
    pub path: PathBuf,
    /// Minimum frames before the capture; default 120.
    pub min_frames: u64,
    /// Simulated time after the first report before the capture \[s\]; default 0.25.
    pub after_report_s: f64,
    /// Real-time limit \[s\]; default 600.
    pub timeout_s: f64,
}

impl ScreenshotPlugin {
    /// Capture into `path` with the default timing.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            min_frames: 120,
            after_report_s: 0.25,
            timeout_s: 600.0,
        }
    }
}

#[derive(Resource, Default, Debug)]
struct ShotState {
    /// (frames, real seconds, physics steps) when warm (frame 30) and at the pause.
    warm: Option<(u64, f64, u64)>,
    at_pause: Option<(u64, f64, u64)>,
    paused_at_frame: Option<u64>,
    requested_frame: Option<u64>,
    done: Option<Result<(), String>>,
    exit_at_frame: Option<u64>,
}

impl Plugin for ScreenshotPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.clone())
            .init_resource::<ShotState>()
            .add_systems(Last, screenshot_when_ready);
    }
}

#[allow(clippy::too_many_arguments)]
fn screenshot_when_ready(
    mut commands: Commands,
    cfg: Res<ScreenshotPlugin>,
    mut state: ResMut<ShotState>,
    stats: Option<Res<FrameStats>>,
    robots: Query<RobotView>,
    mut control: ResMut<crate::ImpactMapControl>,
    time: Res<Time<Real>>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(robot) = focused(&robots) else {
        return;
    };
    let (history, world, status) = (robot.history, robot.world, robot.status);
    let frames = stats.as_ref().map_or(0, |s| s.frames);
    let now = (frames, time.elapsed_secs_f64(), status.physics_steps);
    if frames >= 30 && state.warm.is_none() {
        state.warm = Some(now);
    }
    let summary = |state: &ShotState| match (state.warm, state.at_pause) {
        (Some(a), Some(b)) if b.1 > a.1 => {
            let dt = b.1 - a.1;
            format!(
                "while running (frames {}..{}, {dt:.1} s): {:.2} frames/s, {:.0} physics steps/s ({:.2}x real time)",
                a.0,
                b.0,
                (b.0 - a.0) as f64 / dt,
                (b.2 - a.2) as f64 / dt,
                (b.2 - a.2) as f64 / dt / world.settings().physics_hz
            )
        }
        _ => format!("{} frames in {:.1} s", now.0, now.1),
    };
    if let Some(at) = state.exit_at_frame {
        if frames >= at {
            match state.done.take() {
                Some(Ok(())) => {
                    println!(
                        "screenshot {} written at frame {frames}",
                        cfg.path.display()
                    );
                    println!("{}", summary(&state));
                    exit.write(AppExit::Success);
                }
                Some(Err(e)) => {
                    error!("screenshot failed: {e}");
                    exit.write(AppExit::error());
                }
                None => {}
            }
        }
        return;
    }
    if state.done.is_some() {
        // captured: let a few frames pass so the log is flushed, then exit
        state.exit_at_frame = Some(frames + 3);
        return;
    }
    if time.elapsed_secs_f64() > cfg.timeout_s {
        error!(
            "no screenshot after {} s: {}",
            cfg.timeout_s,
            summary(&state)
        );
        exit.write(AppExit::error());
        return;
    }
    if state.requested_frame.is_some() {
        return;
    }
    let ready = history
        .0
        .first()
        .is_some_and(|r| world.world().time() >= r.time + 0.1 + cfg.after_report_s);
    if ready && state.paused_at_frame.is_none() {
        control.paused = true;
        state.paused_at_frame = Some(frames);
        state.at_pause = Some(now);
    }
    // a few frames after pausing, so the plot (redrawn at most every 0.1 s) shows the paused state
    if state
        .paused_at_frame
        .is_some_and(|p| frames >= cfg.min_frames.max(p + 5))
    {
        state.requested_frame = Some(frames);
        let path = cfg.path.clone();
        commands.spawn(Screenshot::primary_window()).observe(
            move |shot: On<ScreenshotCaptured>, mut state: ResMut<ShotState>| {
                let result = shot
                    .image
                    .clone()
                    .try_into_dynamic()
                    .map_err(|e| e.to_string())
                    .and_then(|img| {
                        let rgb = img.to_rgb8();
                        let (w, h) = (rgb.width(), rgb.height());
                        impact_map::util::write_png_rgb(&path, w, h, rgb.into_raw())
                            .map_err(|e| format!("{}: {e}", path.display()))
                    });
                state.done = Some(result);
            },
        );
    }
}

/// Measure the scene's frame rate and physics rate over `seconds` of real time after the first 30
/// frames (shader compilation), print them and exit.
#[derive(Resource, Clone, Copy, Debug)]
pub struct MeasurePlugin {
    /// Measuring time \[s\].
    pub seconds: f64,
}

#[derive(Resource, Default)]
struct MeasureState {
    start: Option<(u64, f64, u64)>,
}

impl Plugin for MeasurePlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(*self)
            .init_resource::<MeasureState>()
            .add_systems(Last, measure);
    }
}

fn measure(
    cfg: Res<MeasurePlugin>,
    mut state: ResMut<MeasureState>,
    stats: Option<Res<FrameStats>>,
    robots: Query<RobotView>,
    time: Res<Time<Real>>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(robot) = focused(&robots) else {
        return;
    };
    let (world, status) = (robot.world, robot.status);
    let frames = stats.map_or(0, |s| s.frames);
    let now = (frames, time.elapsed_secs_f64(), status.physics_steps);
    match state.start {
        None if frames >= 30 => state.start = Some(now),
        Some(a) if now.1 - a.1 >= cfg.seconds => {
            let dt = now.1 - a.1;
            let steps = (now.2 - a.2) as f64 / dt;
            println!(
                "{}: {:.2} frames/s, {steps:.0} physics steps/s ({:.2}x real time) over {dt:.1} s (frames {}..{}), simulated t = {:.3} s",
                world.scenario().name,
                (now.0 - a.0) as f64 / dt,
                steps / world.settings().physics_hz,
                a.0,
                now.0,
                world.world().time()
            );
            exit.write(AppExit::Success);
        }
        _ => {}
    }
}

/// Write the focused robot's state and the HUD's status text to `path` four times per second of real
/// time (atomically: a reader never sees half a file), for checks that drive a real window from outside
/// (`scripts/window_keys.sh` sends keys through the X server and reads this file). Lines `key=value`
/// (`frame`, `scenario`, `time`, `paused`, `restarts`, `kt` of joint 1, `mu`, `plate_z` top of the plate
/// \[m\], `plate_tilt_deg` angle of the plate's normal from z \[°\], `plate_screen` the window position
/// of the plate's top centre in logical pixels `x,y`, or `none` off screen), then `hud:` and the status
/// text.
#[derive(Resource, Clone, Debug)]
pub struct StateLogPlugin {
    /// Output file.
    pub path: PathBuf,
}

impl Plugin for StateLogPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.clone())
            .add_systems(Last, write_state_log);
    }
}

#[allow(clippy::too_many_arguments)]
fn write_state_log(
    cfg: Res<StateLogPlugin>,
    robots: Query<RobotView>,
    plates: Query<(&crate::ImpactPlate, &GlobalTransform)>,
    cams: Query<(&Camera, &GlobalTransform), With<OrbitCamera>>,
    control: Res<crate::ImpactMapControl>,
    hud: Option<Res<HudStatus>>,
    stats: Option<Res<FrameStats>>,
    time: Res<Time<Real>>,
    clock: Res<crate::ImpactMapClock>,
    mut last: Local<f64>,
) {
    let now = time.elapsed_secs_f64();
    if now - *last < 0.25 {
        return;
    }
    let Some(robot) = focused(&robots) else {
        return;
    };
    *last = now;
    let w = robot.world.world();
    let env = w.environment();
    let normal = env.plate.pose.rotation * nalgebra::Vector3::z();
    let screen = plates
        .get(robot.world.plate())
        .ok()
        .zip(cams.single().ok())
        .and_then(|((p, gt), (cam, cam_t))| {
            let top = gt.transform_point(Vec3::new(0.0, 0.0, p.half_extents.z));
            cam.world_to_viewport(cam_t, top).ok()
        })
        .map_or("none".to_string(), |v| format!("{:.1},{:.1}", v.x, v.y));
    let text = format!(
        "frame={}\nscenario={}\ntime={:.6}\npaused={}\nspeed={}\nrestarts={}\nkt={:.6}\nmu={:.6}\nplate_z={:.6}\nplate_tilt_deg={:.4}\nplate_screen={}\nhud:\n{}\n",
        stats.map_or(0, |s| s.frames),
        robot.world.scenario().name,
        w.time(),
        control.paused,
        clock.speed(),
        robot.status.restarts,
        w.robot().actuators.torque_gain()[0],
        env.friction.mu,
        env.plate.pose.translation.vector.z + env.plate.half_extents.z,
        normal.z.clamp(-1.0, 1.0).acos().to_degrees(),
        screen,
        hud.map_or(String::new(), |h| h.0.clone()),
    );
    if let Err(e) = impact_map::util::write_atomic(&cfg.path, text.as_bytes()) {
        warn!("{}: {e}", cfg.path.display());
    }
}

/// Command-line options shared by the scenes: `--screenshot OUT.png`, `--measure SECONDS`,
/// `--state-log PATH` and, for scenes with experiment types, `--type N`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneArgs {
    /// `--type N`: experiment type, 1-based.
    pub experiment: Option<usize>,
    /// `--screenshot PATH`: capture after the first impact and exit.
    pub screenshot: Option<PathBuf>,
    /// `--measure SECONDS`: print the frame and physics rates after that long and exit.
    pub measure: Option<f64>,
    /// `--state-log PATH`: write the state four times a second ([`StateLogPlugin`]).
    pub state_log: Option<PathBuf>,
}

/// A scene command-line argument that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneArgsError {
    /// An option without its value.
    #[error("{option} needs {expected}")]
    MissingValue {
        /// The option.
        option: &'static str,
        /// What it takes.
        expected: String,
    },
    /// An option with a value out of range.
    #[error("{option} {value}: expected {expected}")]
    BadValue {
        /// The option.
        option: &'static str,
        /// The value given.
        value: String,
        /// What it takes.
        expected: String,
    },
    /// An argument the scene does not know.
    #[error("unknown argument {0:?}")]
    Unknown(String),
}

impl SceneArgs {
    /// Parse `args` (without the program name); `types` is how many experiment types `--type` accepts
    /// (0: the option is refused).
    pub fn parse(
        mut args: impl Iterator<Item = String>,
        types: usize,
    ) -> Result<Self, SceneArgsError> {
        let mut out = SceneArgs::default();
        let missing = |option: &'static str, expected: &str| SceneArgsError::MissingValue {
            option,
            expected: expected.to_string(),
        };
        let bad = |option: &'static str, value: &str, expected: &str| SceneArgsError::BadValue {
            option,
            value: value.to_string(),
            expected: expected.to_string(),
        };
        while let Some(a) = args.next() {
            match a.as_str() {
                "--type" if types > 0 => {
                    let range = format!("1..{types}");
                    let v = args
                        .next()
                        .ok_or_else(|| missing("--type", &format!("a value {range}")))?;
                    out.experiment = Some(
                        v.parse()
                            .ok()
                            .filter(|k| (1..=types).contains(k))
                            .ok_or_else(|| bad("--type", &v, &range))?,
                    );
                }
                "--screenshot" => {
                    let p = args
                        .next()
                        .ok_or_else(|| missing("--screenshot", "a path"))?;
                    if !p.ends_with(".png") {
                        return Err(bad("--screenshot", &p, "a file name ending in .png"));
                    }
                    out.screenshot = Some(p.into());
                }
                "--state-log" => {
                    let p = args
                        .next()
                        .ok_or_else(|| missing("--state-log", "a path"))?;
                    out.state_log = Some(p.into());
                }
                "--measure" => {
                    let v = args.next().ok_or_else(|| missing("--measure", "seconds"))?;
                    out.measure = Some(
                        v.parse()
                            .ok()
                            .filter(|s: &f64| s.is_finite() && *s > 0.0)
                            .ok_or_else(|| bad("--measure", &v, "seconds > 0"))?,
                    );
                }
                other => return Err(SceneArgsError::Unknown(other.to_string())),
            }
        }
        Ok(out)
    }

    /// Add the plugins the options ask for ([`ScreenshotPlugin`], [`MeasurePlugin`]) to `app`.
    pub fn add_to(&self, app: &mut App) {
        if let Some(path) = &self.screenshot {
            app.add_plugins(ScreenshotPlugin::new(path.clone()));
        }
        if let Some(seconds) = self.measure {
            app.add_plugins(MeasurePlugin { seconds });
        }
        if let Some(path) = &self.state_log {
            app.add_plugins(StateLogPlugin { path: path.clone() });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{SceneArgs, SceneArgsError};

    fn parse(args: &[&str], types: usize) -> Result<SceneArgs, SceneArgsError> {
        SceneArgs::parse(args.iter().map(|s| s.to_string()), types)
    }

    #[test]
    fn scene_args_parse_and_name_what_is_wrong() {
        let a = parse(
            &["--type", "3", "--screenshot", "x.png", "--measure", "2.5"],
            10,
        )
        .unwrap();
        assert_eq!(a.experiment, Some(3));
        assert_eq!(a.screenshot.as_deref(), Some(std::path::Path::new("x.png")));
        assert_eq!(a.measure, Some(2.5));
        assert_eq!(parse(&[], 10).unwrap(), SceneArgs::default());
        for (args, types, needle) in [
            (&["--type", "11"][..], 10, "expected 1..10"),
            (&["--type"][..], 10, "needs a value"),
            (&["--type", "1"][..], 0, "unknown argument"),
            (&["--screenshot", "x.jpg"][..], 10, "ending in .png"),
            (&["--measure", "-1"][..], 10, "seconds > 0"),
            (&["--measure", "nan"][..], 10, "seconds > 0"),
            (&["--bogus"][..], 10, "unknown argument"),
        ] {
            let e = parse(args, types).unwrap_err().to_string();
            assert!(e.contains(needle), "{args:?}: {e}");
        }
    }
}
