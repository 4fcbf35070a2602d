//! The plugin headless: `MinimalPlugins` + `ImpactMapPlugin`, time stepped by hand. Exactly one
//! `ImpactReport` arrives for `panda_type01`, equal to what the Rapier integration reports alone.

use bevy::prelude::*;
use bevy_impact_map::{
    ImpactHistory, ImpactMapPlugin, ImpactMapSystems, ImpactMapTimestep, ImpactReportMessage,
    RobotLink,
};
use impact_map::rapier::{RapierSettings, RapierWorld};

#[derive(Resource, Default)]
struct Received(Vec<impact_map::rapier::ImpactReport>);

fn collect(mut reader: MessageReader<ImpactReportMessage>, mut got: ResMut<Received>) {
    got.0.extend(reader.read().map(|m| m.0.clone()));
}

#[test]
fn one_report_for_panda_type01_equal_to_the_rapier_integration() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .init_resource::<Received>()
        .add_systems(FixedUpdate, collect.after(ImpactMapSystems::Writeback));
    app.update(); // the first update has zero delta: no fixed step
    let ts = *app.world().resource::<ImpactMapTimestep>();
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    let fixed_steps = (sc.duration * ts.fixed_hz).round() as usize;
    for _ in 0..fixed_steps {
        app.update();
    }
    let got = &app.world().resource::<Received>().0;
    assert_eq!(got.len(), 1, "exactly one impact report");
    assert_eq!(app.world().resource::<ImpactHistory>().0.len(), 1);
    // the same scenario in the Rapier integration alone
    let mut world = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    let alone = world.run(sc.duration).unwrap();
    assert_eq!(alone.len(), 1);
    assert_eq!(
        got[0], alone[0],
        "the plugin reports what the Rapier integration reports"
    );
    // every link entity's Transform is the forward kinematics of the world's joint positions
    let qw = app
        .world()
        .resource::<bevy_impact_map::ImpactMapWorld>()
        .world
        .q()
        .clone();
    assert!((&qw - &sc.q0).norm() > 0.05, "the robot moved");
    let model = &sc.robot.model;
    let mut data = impact_map::dynamics::Data::new(model);
    impact_map::dynamics::forward_kinematics(model, &mut data, &qw).unwrap();
    let mut query = app.world_mut().query::<(&RobotLink, &Transform)>();
    let mut n = 0;
    for (link, t) in query.iter(app.world()) {
        let p = impact_map::dynamics::frame_pose(model, &data, link.frame)
            .translation
            .vector;
        let d = ((t.translation.x as f64 - p.x).powi(2)
            + (t.translation.y as f64 - p.y).powi(2)
            + (t.translation.z as f64 - p.z).powi(2))
        .sqrt();
        assert!(d < 1e-6, "{}: {d}", link.name);
        n += 1;
    }
    assert_eq!(n, model.frames().len(), "one entity per link");
}

#[test]
fn pause_and_single_step() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1));
    app.update();
    app.world_mut()
        .resource_mut::<bevy_impact_map::ImpactMapControl>()
        .paused = true;
    app.update();
    let t0 = app
        .world()
        .resource::<bevy_impact_map::ImpactMapWorld>()
        .world
        .time();
    app.update();
    assert_eq!(
        app.world()
            .resource::<bevy_impact_map::ImpactMapWorld>()
            .world
            .time(),
        t0,
        "paused"
    );
    app.world_mut()
        .resource_mut::<bevy_impact_map::ImpactMapControl>()
        .single_step = true;
    app.update();
    let t1 = app
        .world()
        .resource::<bevy_impact_map::ImpactMapWorld>()
        .world
        .time();
    assert!(
        (t1 - t0 - 16.0 / 4000.0).abs() < 1e-12,
        "one fixed step = 16 physics periods ({t0} -> {t1})"
    );
}

#[test]
fn a_bad_scenario_is_an_error_not_a_panic() {
    assert!(ImpactMapPlugin::embedded("no_such_scenario").is_err());
    assert!(
        ImpactMapPlugin::from_file(std::path::Path::new("/nope/scenario.toml"))
            .unwrap_err()
            .contains("/nope/scenario.toml")
    );
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    let bad = RapierSettings {
        physics_hz: 3000.0,
        ..Default::default()
    };
    assert!(
        ImpactMapPlugin::new(sc, bad)
            .unwrap_err()
            .contains("does not divide")
    );
}
