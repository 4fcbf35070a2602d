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
    let start = std::time::Instant::now();
    for _ in 0..frames {
        app.update();
    }
    let secs = start.elapsed().as_secs_f64();
    let steps = app
        .world()
        .get::<ImpactMapStatus>(robot)
        .expect("status")
        .physics_steps;
    eprintln!(
        "physics alone: {frames} frames in {secs:.3} s = {:.0} frames/s, {:.0} physics steps/s ({:.2}x real time)",
        frames as f64 / secs,
        steps as f64 / secs,
        duration / secs
    );
    let first = app
        .world()
        .get::<ImpactHistory>(robot)
        .and_then(|h| h.0.first().cloned());
    // the same run again after a restart: the memory the first run touched is the allocator's now, as
    // in a scene that keeps running (the first run pays the page faults of its fresh memory)
    app.world_mut()
        .write_message(bevy_impact_map::RestartWorld::default());
    app.update();
    let before = app
        .world()
        .get::<ImpactMapStatus>(robot)
        .expect("status")
        .physics_steps;
    let start = std::time::Instant::now();
    for _ in 0..frames {
        app.update();
    }
    let secs = start.elapsed().as_secs_f64();
    let steps = app
        .world()
        .get::<ImpactMapStatus>(robot)
        .expect("status")
        .physics_steps
        - before;
    eprintln!(
        "again after a restart: {frames} frames in {secs:.3} s = {:.0} frames/s, {:.0} physics steps/s ({:.2}x real time)",
        frames as f64 / secs,
        steps as f64 / secs,
        steps as f64 * period / secs
    );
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
