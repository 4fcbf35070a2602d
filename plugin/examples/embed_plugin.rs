//! Embedding `bevy_impact_map` in your own Bevy app: the book's snippet, compiled by `cargo test`.
//! Run: `cargo run --release --example embed_plugin`
use bevy::prelude::*;
use bevy_impact_map::render::{ImpactMapRenderPlugins, OrbitCamera, spawn_camera_and_lights};
use bevy_impact_map::{ImpactMapPlugin, ImpactReportMessage};

fn main() -> AppExit {
    // the physics: a scenario's robot, plate and controller in an f64 Rapier world (or ::from_file)
    let physics = ImpactMapPlugin::embedded("panda_type03").expect("an embedded scenario");
    App::new()
        .add_plugins((DefaultPlugins, physics, ImpactMapRenderPlugins))
        .add_systems(Startup, |mut commands: Commands| {
            spawn_camera_and_lights(&mut commands, OrbitCamera::default())
        })
        .add_systems(Update, |mut reports: MessageReader<ImpactReportMessage>| {
            for m in reports.read() {
                let e = &m.report.abs_error_deg_s.theta;
                println!("impact; M + B_theta error {e:.2?} deg/s");
            }
        })
        .run()
}
