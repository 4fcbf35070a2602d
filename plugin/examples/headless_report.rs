//! One impact without a window: the Bevy plugin in a headless app (MinimalPlugins, time stepped by
//! hand) runs `panda_type01` for the scenario's duration and prints the first impact report as JSON.
//! It then times the app with physics alone (frames = app updates; each runs one fixed step, Bevy's
//! default 64 Hz, which the plugin's clock turns into 62.5 physics periods on average) and prints the
//! rates to stderr: `ROUNDS` rounds, each one pass (a `RestartWorld`, then the scenario's duration) of
//! the app with Bevy's multi-threaded executor (the default), one of the same app with every schedule on
//! the single-threaded executor, and one of the bare `RapierWorld` with the plugin's settings, in an
//! order that rotates from round to round, so that the three see the same machine state; medians and
//! ranges of the simulated time per second. The restart's own update also steps one frame of physics,
//! untimed, so the bare world too steps one frame's periods untimed before its timed window. After
//! each app's pass, the same app paused for 2000 updates: the wall-clock time of an update without
//! physics (the executor, Bevy's systems and the plugin's), median and range.
//! Run: `cargo run --release -p bevy_impact_map --no-default-features --example headless_report`
//! (the headless configuration: no window, no GPU; a few minutes to build in release instead of 18)
//!
//! The single-threaded executor is the configuration for an app that only simulates: on this project's
//! 2-core virtual machine the multi-threaded executor's hand-offs to worker threads (`futex` wake-ups)
//! cost more than all of the app's systems but the physics step, mostly as hand-offs between the two
//! CPUs (`taskset -c 0 <this example>` brings the two executors within 0.83–1.03 of each other;
//! benches/results/performance.md).

use bevy::ecs::schedule::{Schedules, SingleThreadedExecutor};
use bevy::prelude::*;
use bevy_impact_map::{
    ImpactHistory, ImpactMapControl, ImpactMapPlugin, ImpactMapStatus, ImpactRobot, ImpactWorld,
};
use impact_map::rapier::RapierWorld;

/// Timed rounds (each: one pass of each configuration).
const ROUNDS: usize = 5;

fn main() -> AppExit {
    let mut multi = headless_app();
    let robot = robot_entity(&mut multi);
    let (scenario, settings) = {
        let w = multi.world().get::<ImpactWorld>(robot).expect("built");
        (w.scenario().clone(), *w.world().settings())
    };
    let fixed_hz = 1.0
        / multi
            .world()
            .resource::<Time<Fixed>>()
            .timestep()
            .as_secs_f64();
    let frames = (scenario.duration * fixed_hz).round() as usize;
    let period = 1.0 / settings.physics_hz;
    for _ in 0..frames {
        multi.update();
    }
    let first = multi
        .world()
        .get::<ImpactHistory>(robot)
        .and_then(|h| h.0.first().cloned());
    let Some(report) = first else {
        eprintln!("no impact in {} s", scenario.duration);
        return AppExit::error();
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&report).expect("finite numbers")
    );

    let mut single = headless_app();
    single_threaded(&mut single);
    let single_robot = robot_entity(&mut single);
    let (mut rate_multi, mut rate_single, mut rate_bare) = (vec![], vec![], vec![]);
    let (mut idle_multi, mut idle_single) = (vec![], vec![]);
    // the periods of one app frame, and of the timed frames
    let frame_steps = (1.0 / (fixed_hz * period)).round() as usize;
    let steps = frames * frame_steps;
    for round in 0..ROUNDS {
        for k in 0..3 {
            match (round + k) % 3 {
                0 => {
                    rate_multi.push(timed_pass(&mut multi, robot, frames, period));
                    idle_multi.push(paused_pass(&mut multi));
                }
                1 => {
                    rate_single.push(timed_pass(&mut single, single_robot, frames, period));
                    idle_single.push(paused_pass(&mut single));
                }
                _ => {
                    let mut bare = RapierWorld::from_scenario(&scenario, settings)
                        .expect("the plugin built it");
                    bare.set_recording(false); // as the plugin's worlds
                    for _ in 0..frame_steps {
                        bare.step().expect("the plugin ran it");
                    }
                    let start = std::time::Instant::now();
                    for _ in 0..steps {
                        bare.step().expect("the plugin ran it");
                    }
                    rate_bare.push(steps as f64 * period / start.elapsed().as_secs_f64());
                }
            }
        }
    }
    eprintln!(
        "simulated time per second over {ROUNDS} rounds of {} s of {} (median, min–max):",
        scenario.duration, scenario.name
    );
    for (label, rates) in [
        ("app, multi-threaded executor (Bevy's default)", rate_multi),
        ("app, single-threaded executor", rate_single),
        ("bare RapierWorld, same settings", rate_bare),
    ] {
        let (median, lo, hi) = summary(rates);
        eprintln!("  {label}: {median:.2}x real time ({lo:.2}–{hi:.2})");
    }
    eprintln!(
        "the app paused ({PAUSED_UPDATES} updates: the executor and the plugin's systems, no physics), \
         per update (median, min–max):"
    );
    for (label, us) in [
        ("multi-threaded executor", idle_multi),
        ("single-threaded executor", idle_single),
    ] {
        let (median, lo, hi) = summary(us);
        eprintln!("  {label}: {median:.1} µs ({lo:.1}–{hi:.1})");
    }
    AppExit::Success
}

/// Paused updates per round (`paused_pass`).
const PAUSED_UPDATES: usize = 2000;

/// Pause the app ([`ImpactMapControl::paused`]), run `PAUSED_UPDATES` updates and return the wall-clock
/// time per update \[µs\]: what the app costs without its physics (the executor, Bevy's systems and
/// the plugin's that run while paused: `Writeback`'s forward kinematics and link transforms); then
/// unpause.
fn paused_pass(app: &mut App) -> f64 {
    app.world_mut().resource_mut::<ImpactMapControl>().paused = true;
    app.update();
    let start = std::time::Instant::now();
    for _ in 0..PAUSED_UPDATES {
        app.update();
    }
    let us = start.elapsed().as_secs_f64() * 1e6 / PAUSED_UPDATES as f64;
    app.world_mut().resource_mut::<ImpactMapControl>().paused = false;
    us
}

/// `MinimalPlugins` and the plugin on `panda_type01`, one fixed step per `update`, after the first
/// update (zero delta: the robot is spawned and its world built).
fn headless_app() -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        // every app.update() runs exactly one fixed step of the app's Time<Fixed>
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1));
    app.update();
    app
}

/// Put every schedule of `app` on Bevy's single-threaded executor (systems run one after another
/// on the thread that calls `update`).
fn single_threaded(app: &mut App) {
    let mut schedules = app.world_mut().resource_mut::<Schedules>();
    for (_, schedule) in schedules.iter_mut() {
        schedule.set_executor(SingleThreadedExecutor::new());
    }
}

fn robot_entity(app: &mut App) -> Entity {
    app.world_mut()
        .query_filtered::<Entity, With<ImpactRobot>>()
        .single(app.world())
        .expect("one robot")
}

/// Restart the world, run `frames` app updates and return the simulated time per wall-clock second
/// (`period`: the physics period [s]).
fn timed_pass(app: &mut App, robot: Entity, frames: usize, period: f64) -> f64 {
    app.world_mut()
        .write_message(bevy_impact_map::RestartWorld::default());
    app.update();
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
    (steps(app) - before) as f64 * period / secs
}

/// Median, minimum and maximum.
fn summary(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}
