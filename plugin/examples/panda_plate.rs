//! The main teaching scene: a torque-controlled Franka Panda (series-elastic joints, 4 kHz torque loop)
//! is pushed by a virtual force onto a steel plate. At the impact the HUD shows, per joint, the
//! ante-impact velocity, the predictions of the rigid impact map with `M`, `M + B_ρ` and `M + B_θ`
//! (eqs 9–16 of Rey Arias et al.), the gross post-impact velocity the simulation produced (cubic fit over
//! 100 ms, as in the paper's Sec. IV) and the error (17) of each prediction; the plot scrolls the joint
//! velocities. Watch how `M + B_θ` lands on the simulated jump and `M` misses it.
//!
//! The experiment restarts 3 s (simulated) after each first impact, so the scene keeps showing impacts.
//!
//! Keys: R restart · 1–0 experiment type 1–10 (Table II) · I inertia variant shown · F plate friction
//! off/on · M next μ · PageUp/PageDown plate height · [ ] plate tilt · K torque-loop gain K_T · Space
//! pause · . single step · drag/wheel/arrows camera. Plate and μ changes apply to the next contact, and
//! the HUD's live prediction follows them at once.
//!
//! Run: `cargo run --release --example panda_plate [-- --type 1..10] [--screenshot OUT.png]`
//! (`--screenshot` captures the window after the first impact and exits; see scripts/screenshot.sh;
//! `--state-log PATH` writes the state for scripts/window_keys.sh, which drives the keys).

use bevy::prelude::*;
use bevy_impact_map::render::harness::SceneArgs;
use bevy_impact_map::render::{
    FrameStats, ImpactMapRenderPlugins, OrbitCamera, TeachingControlsPlugin, scene_window,
    spawn_camera_and_lights,
};
use bevy_impact_map::{ImpactMapPlugin, ImpactReportMessage};

fn main() -> AppExit {
    let args = match SceneArgs::parse(std::env::args().skip(1), 10) {
        Ok(a) => a,
        Err(e) => {
            eprintln!(
                "panda_plate: {e}\nusage: panda_plate [--type 1..10] [--screenshot OUT.png] [--measure SECONDS] [--state-log PATH]"
            );
            return AppExit::error();
        }
    };
    // the ten experiment types of the paper's Table II, as embedded scenarios
    let types: Vec<String> = (1..=10).map(|i| format!("panda_type{i:02}")).collect();
    let physics = match ImpactMapPlugin::embedded(&types[args.experiment.unwrap_or(1) - 1]) {
        // the experiment loops: 3 s of simulated time after each first impact, the arm starts again
        Ok(p) => p.looping_after(3.0),
        Err(e) => {
            eprintln!("panda_plate: {e}");
            return AppExit::error();
        }
    };
    let mut app = App::new();
    app.add_plugins(scene_window("impact-map: a Panda hits a steel plate"))
        .add_plugins(physics) // the f64 Rapier world, stepped in FixedUpdate
        .add_plugins(ImpactMapRenderPlugins) // meshes, contact gizmos, HUD, orbit camera
        .add_plugins(TeachingControlsPlugin {
            types,
            cap_frame_time: true,
        })
        .add_systems(Startup, setup)
        .add_systems(Update, log_reports_and_rates);
    args.add_to(&mut app); // --screenshot, --measure
    app.run()
}

fn setup(mut commands: Commands) {
    // the robot stands at the origin (world z up); the plate is 0.5 m in front of it
    spawn_camera_and_lights(
        &mut commands,
        OrbitCamera {
            target: Vec3::new(0.55, -0.35, 0.35),
            radius: 1.85,
            yaw: -1.15,
            pitch: 0.32,
        },
    );
}

/// One log line per impact report, and the frame rate every 10 s of real time (the web check reads
/// them from the browser's console).
fn log_reports_and_rates(
    mut reports: MessageReader<ImpactReportMessage>,
    stats: Res<FrameStats>,
    time: Res<Time<Real>>,
    mut last: Local<f64>,
) {
    for m in reports.read() {
        let n = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let e = &m.report.abs_error_deg_s;
        info!(
            "impact report at t = {:.4} s: error norms M {:.2}, M+B_rho {:.2}, M+B_theta {:.2} deg/s",
            m.report.time,
            n(&e.link),
            n(&e.rho),
            n(&e.theta)
        );
    }
    let now = time.elapsed_secs_f64();
    if now - *last >= 10.0 {
        *last = now;
        info!(
            "{:.2} frames/s, {:.0} physics steps/s",
            stats.fps, stats.physics_steps_per_s
        );
    }
}
