//! One impact without a window: the Bevy plugin in a headless app (MinimalPlugins, time stepped by
//! hand) runs `panda_type01` for the scenario's duration, prints the first impact report as JSON, and
//! prints the app's rate with physics alone (frames = app updates; each runs one fixed step, Bevy's
//! default 64 Hz, which the plugin's clock turns into 62.5 physics periods on average) to stderr.
//! Run: `cargo run --release -p bevy_impact_map --no-default-features --example headless_report`
//! (the headless configuration: no window, no GPU; a few minutes to build in release instead of 18)

use bevy::prelude::*;
use bevy_impact_map::{ImpactHistory, ImpactMapPlugin, ImpactMapStatus, ImpactRobot};

fn main() -> AppExit {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        // every app.update() runs exactly one fixed step of the app's Time<Fixed>
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1));
    app.update(); // the first update has zero delta (the robot is spawned and its world built)
    let robot = app
        .world_mut()
        .query_filtered::<Entity, With<ImpactRobot>>()
        .single(app.world())
        .expect("one robot");
    let fixed_hz = 1.0
        / app
            .world()
            .resource::<Time<Fixed>>()
            .timestep()
            .as_secs_f64();
    let duration = app
        .world()
        .get::<bevy_impact_map::ImpactWorld>(robot)
        .expect("built")
        .scenario()
        .duration;
    let frames = (duration * fixed_hz).round() as usize;
    let period = 1.0
        / app
            .world()
            .get::<bevy_impact_map::ImpactWorld>(robot)
            .expect("built")
            .world()
            .settings()
            .physics_hz;
    timed_pass(&mut app, robot, frames, period, "physics alone");
    let first = app
        .world()
        .get::<ImpactHistory>(robot)
        .and_then(|h| h.0.first().cloned());
    // the same run again after a restart, as in a scene that keeps running
    app.world_mut()
        .write_message(bevy_impact_map::RestartWorld::default());
    app.update();
    timed_pass(&mut app, robot, frames, period, "again after a restart");
    match first {
        Some(report) => {
            println!(
                "{}",
                serde_json::to_string_pretty(&report).expect("finite numbers")
            );
            AppExit::Success
        }
        None => {
            eprintln!("no impact in {duration} s");
            AppExit::error()
        }
    }
}

/// Run `frames` app updates and print their rate, the physics steps they ran and the simulated time
/// per wall-clock second (`period` is the physics period [s]) to stderr.
fn timed_pass(app: &mut App, robot: Entity, frames: usize, period: f64, label: &str) {
    let steps = |app: &App| {
        app.world()
            .get::<ImpactMapStatus>(robot)
            .expect("status")
            .physics_steps
    };
    let before = steps(app);
    let start = std::time::Instant::now();
    for _ in 0..frames {
        app.update();
    }
    let secs = start.elapsed().as_secs_f64();
    let ran = steps(app) - before;
    eprintln!(
        "{label}: {frames} frames in {secs:.3} s = {:.0} frames/s, {:.0} physics steps/s ({:.2}x real time)",
        frames as f64 / secs,
        ran as f64 / secs,
        ran as f64 * period / secs
    );
}
