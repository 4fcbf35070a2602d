//! One impact without a window: the Bevy plugin in a headless app (MinimalPlugins, time stepped by
//! hand) runs `panda_type01` and prints the impact report as JSON.
//! Run: `cargo run --release -p bevy_impact_map --example headless_report`

use bevy::prelude::*;
use bevy_impact_map::{ImpactHistory, ImpactMapPlugin, ImpactMapTimestep};

fn main() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        // every app.update() runs exactly one fixed step (16 physics periods of 250 µs)
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1));
    app.update(); // the first update has zero delta
    let fixed_hz = app.world().resource::<ImpactMapTimestep>().fixed_hz;
    for _ in 0..(0.8 * fixed_hz) as usize {
        app.update();
        if let Some(report) = app.world().resource::<ImpactHistory>().0.first() {
            println!("{}", serde_json_string(report));
            return;
        }
    }
    eprintln!("no impact in 0.8 s");
    std::process::exit(1);
}

fn serde_json_string(r: &impact_map::rapier::ImpactReport) -> String {
    serde_json::to_string_pretty(r).expect("finite numbers")
}
