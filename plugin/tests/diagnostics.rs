//! `ImpactMapDiagnosticsPlugin`: each world's step time and real-time factor in `DiagnosticsStore`,
//! under the robot's `Name`, consistent with the physics it advanced.

use bevy::diagnostic::DiagnosticsStore;
use bevy::prelude::*;
use bevy_impact_map::{ImpactMapDiagnosticsPlugin, ImpactMapPlugin, ImpactRobot};

#[test]
fn each_world_reports_its_step_time_and_real_time_factor() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        .add_plugins(ImpactMapDiagnosticsPlugin::default())
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(250.0));
    app.update();
    let mut q = app
        .world_mut()
        .query_filtered::<Entity, With<ImpactRobot>>();
    let robot = q.single(app.world()).unwrap();
    app.world_mut().entity_mut(robot).insert(Name::new("panda"));
    for _ in 0..10 {
        app.update();
    }
    let store = app.world().resource::<DiagnosticsStore>();
    let step = store
        .get(&ImpactMapDiagnosticsPlugin::step_ms("panda"))
        .expect("the step time is registered");
    let rtf = store
        .get(&ImpactMapDiagnosticsPlugin::real_time_factor("panda"))
        .expect("the real-time factor is registered");
    let (ms, factor) = (step.value().unwrap(), rtf.value().unwrap());
    assert!(ms > 0.0 && factor > 0.0, "{ms} ms, {factor}x");
    // each run advanced 4 ms of simulated time: the factor is that over the step's wall time
    let expected = 4.0 / ms;
    assert!(
        (factor / expected - 1.0).abs() < 1e-6,
        "{factor} vs {expected}"
    );
    assert_eq!(step.history_len(), 10);
}
