//! The plugin headless: `MinimalPlugins` + `ImpactMapPlugin`, time stepped by hand. Exactly one
//! `ImpactReport` arrives for `panda_type01`, equal to what the Rapier integration reports alone.

use bevy::prelude::*;
use bevy_impact_map::{
    ImpactHistory, ImpactMapPlugin, ImpactMapStatus, ImpactMapSystems, ImpactMapTrace,
    ImpactReportMessage, ImpactRobot, ImpactWorld, RobotLink,
};

/// The app's fixed rate in these tests (the plugin leaves `Time<Fixed>` alone): 4 ms per fixed step,
/// i.e. exactly 16 physics periods of 250 µs on the plugin's clock.
const FIXED_HZ: f64 = 250.0;
use impact_map::rapier::{RapierSettings, RapierWorld};

#[derive(Resource, Default)]
struct Received(Vec<impact_map::rapier::ImpactReport>);

fn collect(mut reader: MessageReader<ImpactReportMessage>, mut got: ResMut<Received>) {
    got.0.extend(reader.read().map(|m| m.report.clone()));
}

/// The one robot of an app.
fn robot(app: &mut App) -> Entity {
    let mut q = app
        .world_mut()
        .query_filtered::<Entity, With<ImpactRobot>>();
    q.single(app.world()).expect("one robot")
}

/// The one robot's world.
fn world(app: &mut App) -> &ImpactWorld {
    let e = robot(app);
    app.world()
        .get::<ImpactWorld>(e)
        .expect("the world is built")
}

fn history(app: &mut App) -> &ImpactHistory {
    let e = robot(app);
    app.world().get::<ImpactHistory>(e).unwrap()
}

fn status(app: &mut App) -> ImpactMapStatus {
    let e = robot(app);
    app.world().get::<ImpactMapStatus>(e).unwrap().clone()
}

fn trace(app: &mut App) -> &ImpactMapTrace {
    let e = robot(app);
    app.world().get::<ImpactMapTrace>(e).unwrap()
}

#[test]
fn one_report_for_panda_type01_equal_to_the_rapier_integration() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ))
        .init_resource::<Received>()
        .add_systems(FixedUpdate, collect.after(ImpactMapSystems::Writeback));
    app.update(); // the first update has zero delta: no fixed step
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    let fixed_steps = (sc.duration * FIXED_HZ).round() as usize;
    for _ in 0..fixed_steps {
        app.update();
    }
    let got = app.world().resource::<Received>().0.clone();
    assert_eq!(got.len(), 1, "exactly one impact report");
    assert_eq!(history(&mut app).0.len(), 1);
    // the same scenario in the Rapier integration alone
    let mut alone_world = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    alone_world.run(sc.duration).unwrap();
    let alone = alone_world.take_reports();
    assert_eq!(alone.len(), 1);
    assert_eq!(
        got[0], alone[0],
        "the plugin reports what the Rapier integration reports"
    );
    // every link entity's Transform is the forward kinematics of the world's joint positions
    let qw = world(&mut app).world().q().clone();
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
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
    app.update();
    app.world_mut()
        .resource_mut::<bevy_impact_map::ImpactMapControl>()
        .paused = true;
    app.update();
    let t0 = world(&mut app).world().time();
    app.update();
    assert_eq!(world(&mut app).world().time(), t0, "paused");
    app.world_mut()
        .resource_mut::<bevy_impact_map::ImpactMapControl>()
        .single_step = true;
    app.update();
    let t1 = world(&mut app).world().time();
    assert!(
        (t1 - t0 - 16.0 / 4000.0).abs() < 1e-12,
        "one fixed step = 16 physics periods ({t0} -> {t1})"
    );
}

/// The plugin's schedule has no sync point and no system that leaves commands behind, whether the
/// worlds are idle, restarted or rebuilt: its systems that spawn or despawn entities (building and
/// restarting worlds) are exclusive and conditioned. Regression: two `ApplyDeferred` systems ran in
/// every run of `FixedUpdate` (after building worlds and after restarts), each two hand-offs between
/// threads under Bevy's multi-threaded executor, about a quarter of the app's per-update hand-offs.
#[test]
fn the_plugin_schedule_has_no_sync_point() {
    use bevy::ecs::schedule::{ApplyDeferred, Schedules};
    let mut app = app_for("panda_type01");
    app.update();
    let schedules = app.world().resource::<Schedules>();
    let fixed = schedules.get(FixedUpdate).expect("FixedUpdate ran");
    let mut names = Vec::new();
    for (_, system) in fixed.systems().expect("initialized") {
        assert_ne!(
            system.system_type(),
            std::any::TypeId::of::<ApplyDeferred>(),
            "a sync point in FixedUpdate"
        );
        assert!(!system.has_deferred(), "{} leaves commands", system.name());
        names.push(system.name().to_string());
    }
    assert!(names.len() >= 5, "the plugin's systems: {names:?}");
    // and a restart still respawns the links within its run
    let links = link_count(&mut app);
    app.world_mut()
        .write_message(bevy_impact_map::RestartWorld::default());
    app.update();
    assert_eq!(status(&mut app).restarts, 1, "restarted once");
    assert_eq!(
        link_count(&mut app),
        links,
        "the old links despawned, new ones spawned"
    );
}

#[test]
fn a_bad_scenario_is_an_error_not_a_panic() {
    assert!(ImpactMapPlugin::embedded("no_such_scenario").is_err());
    assert!(
        ImpactMapPlugin::from_file(std::path::Path::new("/nope/scenario.toml"))
            .unwrap_err()
            .to_string()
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
            .to_string()
            .contains("not a whole number of base steps")
    );
}

fn app_for(name: &str) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded(name).expect("embedded scenario"))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
    app.update();
    app
}

fn link_count(app: &mut App) -> usize {
    let mut q = app.world_mut().query::<&RobotLink>();
    q.iter(app.world()).count()
}

/// `RestartWorld` rebuilds the world with another scenario: time back to zero, history and trace cleared,
/// the link entities respawned once (not duplicated); a scenario that does not build leaves the running
/// world alone and sets the status error.
#[test]
fn restart_world_switches_scenarios_and_respawns_entities() {
    use bevy_impact_map::RestartWorld;
    let mut app = app_for("panda_type01");
    for _ in 0..250 {
        app.update();
    }
    let frames = link_count(&mut app);
    assert!(
        !history(&mut app).0.is_empty(),
        "an impact in the first second"
    );
    let tr = trace(&mut app);
    assert_eq!(tr.t.len(), 250, "one trace sample per fixed step");
    assert!((tr.t[249] - 1.0).abs() < 1e-9);
    let sc = impact_map::assets::embedded_scenario("panda_type04").unwrap();
    app.world_mut().write_message(RestartWorld {
        scenario: Some(sc),
        ..Default::default()
    });
    app.update();
    {
        let w = world(&mut app);
        assert_eq!(w.scenario().name, "panda_type04");
        assert!(
            (w.world().time() - 16.0 / 4000.0).abs() < 1e-12,
            "restarted, then one fixed step"
        );
    }
    assert!(history(&mut app).0.is_empty());
    assert_eq!(trace(&mut app).t.len(), 1);
    assert_eq!(
        link_count(&mut app),
        frames,
        "entities respawned, not duplicated"
    );
    assert_eq!(status(&mut app).restarts, 1);
    // a controller rate that does not divide the physics rate: refused, the world keeps running
    let bad = RapierSettings {
        physics_hz: 3000.0,
        ..Default::default()
    };
    app.world_mut().write_message(RestartWorld {
        settings: Some(bad),
        ..Default::default()
    });
    app.update();
    let st = status(&mut app);
    assert!(
        st.error
            .as_deref()
            .is_some_and(|e| e.contains("not a whole number of base steps")),
        "{st:?}"
    );
    assert_eq!(st.restarts, 1);
    let w = world(&mut app);
    assert_eq!(w.scenario().name, "panda_type04");
    assert!(
        (w.world().time() - 2.0 * 16.0 / 4000.0).abs() < 1e-12,
        "still running"
    );
}

/// The trace keeps a window of `capacity` samples, oldest first.
#[test]
fn trace_keeps_the_last_capacity_samples() {
    let mut app = app_for("panda_type01");
    let e = robot(&mut app);
    app.world_mut()
        .get_mut::<ImpactMapTrace>(e)
        .unwrap()
        .capacity = 10;
    for _ in 0..25 {
        app.update();
    }
    let tr = trace(&mut app).clone();
    assert_eq!((tr.t.len(), tr.qdot.len()), (10, 10));
    assert!((tr.t[9] - 25.0 * 16.0 / 4000.0).abs() < 1e-12);
    assert!(tr.t.iter().zip(tr.t.iter().skip(1)).all(|(a, b)| b > a));
    assert_eq!(
        tr.qdot[9].as_slice(),
        world(&mut app).world().qdot().as_slice()
    );
}

/// Every torque-loop gain the teaching scenes' `K` key offers runs the type-1 impact in Rapier without
/// divergence. With the loop off (×0) `B_θ = B_ρ`, so both predictions are the same; at the nominal and
/// the doubled gain `M + B_θ` is the best predictor (error norms with the implicit coupling, 2026-12-21:
/// ×1 0.12 against `M + B_ρ` 1.98 °/s, ×2 0.08 against 3.29). At half the gain it is ahead too (0.50
/// against 1.14), but the flexible-joint simulator once put `M + B_ρ` ahead at half the gain on another
/// type: no claim is made there.
#[test]
fn every_teaching_torque_gain_runs_and_b_theta_follows_the_loop() {
    for factor in [1.0, 0.5, 0.0, 2.0] {
        let mut sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
        sc.robot.actuators = sc.robot.actuators.with_torque_gain_scaled(factor).unwrap();
        let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
        w.run(sc.duration).unwrap();
        let r = w.take_reports();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (l, rho, th) = (
            norm(&r[0].abs_error_deg_s.link),
            norm(&r[0].abs_error_deg_s.rho),
            norm(&r[0].abs_error_deg_s.theta),
        );
        println!("K_T x{factor}: error norms M {l:.2}, M+B_rho {rho:.2}, M+B_theta {th:.2} deg/s");
        assert!([l, rho, th].iter().all(|x| x.is_finite()));
        if factor == 0.0 {
            assert_eq!(r[0].predicted_qdot_plus.rho, r[0].predicted_qdot_plus.theta);
        } else if factor >= 1.0 {
            assert!(th < rho && th < l, "K_T x{factor}");
        }
    }
}

/// A world that diverges stops with its error (the app and other robots run on); a restart into a good
/// scenario clears the error and runs again (regression: the divergence stop used to survive the
/// restart).
#[test]
fn divergence_stops_the_world_and_a_restart_resumes() {
    use bevy_impact_map::{ImpactMapControl, RestartWorld};
    let mut bad = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    bad.qdot0[1] = 500.0; // rad/s: beyond the world's 100 rad/s divergence bound
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::new(bad, RapierSettings::default()).unwrap())
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
    app.update();
    app.update();
    let st = status(&mut app);
    assert!(
        st.error.as_deref().is_some_and(|e| e.contains("qdot")),
        "{st:?}"
    );
    assert!(!app.world().resource::<ImpactMapControl>().paused);
    let t = world(&mut app).world().time();
    app.update();
    assert_eq!(world(&mut app).world().time(), t, "stopped");
    let good = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    app.world_mut().write_message(RestartWorld {
        scenario: Some(good),
        ..Default::default()
    });
    app.update();
    assert!(status(&mut app).error.is_none());
    let w = world(&mut app);
    assert!(
        (w.world().time() - 16.0 / 4000.0).abs() < 1e-12,
        "running again"
    );
}

/// The plugin keeps its own physics clock: it does not touch the app's `Time<Fixed>`, and in `Update`
/// it steps the world by the frame's delta (regression: the plugin used to overwrite `Time<Fixed>`).
#[test]
fn the_plugin_leaves_time_fixed_alone_and_runs_in_a_chosen_schedule() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins).add_plugins(
        ImpactMapPlugin::embedded("panda_type01")
            .unwrap()
            .in_schedule(Update),
    );
    let before = app.world().resource::<Time<Fixed>>().timestep();
    app.insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
        std::time::Duration::from_millis(10),
    ));
    app.update();
    app.update();
    app.update();
    assert_eq!(app.world().resource::<Time<Fixed>>().timestep(), before);
    let w = world(&mut app);
    // the first update has zero delta; two updates of 10 ms = 80 periods of 250 µs
    assert!(
        (w.world().time() - 0.02).abs() < 1e-12,
        "{} s after two 10 ms frames",
        w.world().time()
    );
    assert!(bevy_impact_map::ImpactMapClock::new(f64::NAN, 10).is_err());
    assert!(bevy_impact_map::ImpactMapClock::new(1.0, 0).is_err());
}

/// The experiment loop (issue 16, 3b): with `looping_after(0.5)`, 0.5 s of simulated time after the
/// first impact the world restarts by itself (time back near zero, history cleared, entities respawned
/// once), and the next run's first impact is the same report again: a display keeps showing the
/// teaching impact, not a later stray contact. Without it (the default) nothing restarts.
#[test]
fn the_loop_restarts_after_the_first_impact_and_repeats_it() {
    use bevy_impact_map::ImpactMapLoop;
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(
            ImpactMapPlugin::embedded("panda_type01")
                .expect("embedded scenario")
                .looping_after(0.5),
        )
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ))
        .init_resource::<Received>()
        .add_systems(FixedUpdate, collect.after(ImpactMapSystems::Writeback));
    app.update();
    let links = link_count(&mut app);
    let mut first_runs = Vec::new();
    let mut restarts_seen = 0;
    // three runs: impact at ≈ 0.2 s, restart 0.5 s later, each ≈ 0.7 s = 175 fixed steps
    for _ in 0..600 {
        app.update();
        let st = status(&mut app);
        if st.restarts > restarts_seen {
            restarts_seen = st.restarts;
            let t = world(&mut app).world().time();
            assert!(t < 0.01, "the world restarted at t = {t}");
            assert!(history(&mut app).0.is_empty());
            assert_eq!(link_count(&mut app), links, "entities respawned once");
        }
        if let Some(r) = history(&mut app).0.first().cloned()
            && first_runs.len() == restarts_seen as usize
        {
            first_runs.push(r);
        }
    }
    assert!(restarts_seen >= 2, "{restarts_seen} restarts in 2.4 s");
    assert!(
        first_runs.len() >= 3,
        "{} runs with an impact",
        first_runs.len()
    );
    for r in &first_runs[1..] {
        assert_eq!(r, &first_runs[0], "every run repeats the teaching impact");
    }
    // the loop is a resource: switched off at run time, the world runs on
    app.world_mut()
        .resource_mut::<ImpactMapLoop>()
        .restart_after = None;
    let before = status(&mut app).restarts;
    for _ in 0..300 {
        app.update();
    }
    assert_eq!(status(&mut app).restarts, before);
    // and by default there is none
    let mut plain = app_for("panda_type01");
    for _ in 0..300 {
        plain.update();
    }
    assert_eq!(status(&mut plain).restarts, 0);
}

/// The workspace's `assets/` folder, as the asset root.
fn asset_root() -> String {
    format!("{}/../assets", env!("CARGO_MANIFEST_DIR"))
}

/// A headless app with the plugin and no robot of its own, assets from `root`.
fn asset_app(root: String) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(AssetPlugin {
            file_path: root,
            ..Default::default()
        })
        .add_plugins(ImpactMapPlugin::empty())
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
    app
}

/// Update until `done` holds (asset loads run on Bevy's IO task pool), at most `max` updates.
fn update_until(app: &mut App, max: usize, mut done: impl FnMut(&mut App) -> bool) -> bool {
    for _ in 0..max {
        app.update();
        if done(app) {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    false
}

fn built(app: &mut App) -> bool {
    let mut q = app.world_mut().query::<&ImpactWorld>();
    q.iter(app.world()).count() > 0
}

/// The first report of a robot after `steps` fixed steps of its world.
fn run_first_report(app: &mut App, e: Entity, steps: usize) -> impact_map::rapier::ImpactReport {
    for _ in 0..steps {
        app.update();
    }
    app.world().get::<ImpactHistory>(e).unwrap().0[0].clone()
}

/// A robot spawned from asset handles (the robot file and the scenario file read from disk by the
/// loaders, through Bevy's `AssetServer`) reports exactly what the one-line scenario path reports.
#[test]
fn a_robot_from_asset_handles_reports_what_the_scenario_path_reports() {
    let mut app = asset_app(asset_root());
    let server = app.world().resource::<AssetServer>().clone();
    let e = app
        .world_mut()
        .spawn(ImpactRobot {
            robot: server.load("panda.toml"),
            scenario: server.load("scenarios/panda_type01.toml"),
            ..Default::default()
        })
        .id();
    assert!(update_until(&mut app, 2000, built), "the assets load");
    let links = link_count(&mut app);
    let from_assets = run_first_report(&mut app, e, 150);
    let mut one_line = app_for("panda_type01");
    let e1 = robot(&mut one_line);
    let from_scenario = run_first_report(&mut one_line, e1, 150);
    assert_eq!(from_assets, from_scenario);
    assert_eq!(links, link_count(&mut one_line));
    // the robot file's asset is the robot the world runs
    let handle: Handle<bevy_impact_map::RobotAsset> = server.load("panda.toml");
    let robots = app
        .world()
        .resource::<Assets<bevy_impact_map::RobotAsset>>();
    let w = app.world().get::<ImpactWorld>(e).unwrap();
    assert_eq!(robots.get(&handle).unwrap().0.name, w.scenario().robot.name);
}

/// Two robots in one app, each hitting its own plate, give two independent report streams: every
/// message names its robot, and each robot's reports are those of its scenario run alone.
#[test]
fn two_robots_give_two_independent_report_streams() {
    #[derive(Resource, Default)]
    struct ByRobot(Vec<(Entity, impact_map::rapier::ImpactReport)>);
    let mut app = asset_app(asset_root());
    app.init_resource::<ByRobot>().add_systems(
        FixedUpdate,
        (|mut r: MessageReader<ImpactReportMessage>, mut got: ResMut<ByRobot>| {
            got.0.extend(r.read().map(|m| (m.robot, m.report.clone())));
        })
        .after(ImpactMapSystems::Writeback),
    );
    let names = ["panda_type01", "panda_type04"];
    let mut entities = Vec::new();
    for name in names {
        let sc = impact_map::assets::embedded_scenario(name).unwrap();
        let h = app
            .world_mut()
            .resource_mut::<Assets<bevy_impact_map::ScenarioAsset>>()
            .add(bevy_impact_map::ScenarioAsset(sc));
        entities.push(app.world_mut().spawn(ImpactRobot::from_scenario(h)).id());
    }
    app.update();
    for _ in 0..150 {
        app.update();
    }
    let got = &app.world().resource::<ByRobot>().0;
    for (name, e) in names.iter().zip(&entities) {
        let mine: Vec<_> = got
            .iter()
            .filter(|(r, _)| r == e)
            .map(|(_, r)| r.clone())
            .collect();
        assert!(!mine.is_empty(), "{name}: a report");
        // the same 0.6 s (150 fixed steps of 16 periods) of the scenario alone
        let sc = impact_map::assets::embedded_scenario(name).unwrap();
        let mut alone = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
        alone.run(0.6).unwrap();
        assert_eq!(mine, alone.take_reports(), "{name}");
        assert_eq!(app.world().get::<ImpactHistory>(*e).unwrap().0, mine);
    }
    // each robot has its own plate and its own links
    let w0 = app.world().get::<ImpactWorld>(entities[0]).unwrap();
    let w1 = app.world().get::<ImpactWorld>(entities[1]).unwrap();
    assert_ne!(w0.plate(), w1.plate());
    assert_eq!(w0.links().len(), w1.links().len());
    assert!(w0.links().iter().all(|l| !w1.links().contains(l)));
}

/// Changing the plate's μ component while the scene runs changes the next report's prediction (the
/// refined map with the new μ), and the status says so.
#[test]
fn changing_the_plate_mu_changes_the_next_prediction() {
    use bevy_impact_map::ImpactPlate;
    let mut app = app_for("panda_type01");
    let e = robot(&mut app);
    let plate = world(&mut app).plate();
    assert_eq!(app.world().get::<ImpactPlate>(plate).unwrap().mu, 0.3);
    app.world_mut().get_mut::<ImpactPlate>(plate).unwrap().mu = 0.0;
    let r = run_first_report(&mut app, e, 150);
    assert_eq!(r.mu, 0.0);
    let notice = status(&mut app).notice.unwrap_or_default();
    assert!(notice.contains("mu 0.30 -> 0.00"), "{notice}");
    let mut plain = app_for("panda_type01");
    let e0 = robot(&mut plain);
    let r0 = run_first_report(&mut plain, e0, 150);
    assert_eq!(r0.mu, 0.3);
    assert_eq!(r.qdot_minus, r0.qdot_minus, "the same approach");
    assert_ne!(r.predicted_qdot_plus.theta, r0.predicted_qdot_plus.theta);
    // the plate's pose is a component too: lowered 3 mm, it is hit later
    let mut low = app_for("panda_type01");
    let el = robot(&mut low);
    let pl = world(&mut low).plate();
    low.world_mut()
        .get_mut::<Transform>(pl)
        .unwrap()
        .translation
        .z -= 0.003;
    let rl = run_first_report(&mut low, el, 200);
    assert!(rl.time > r0.time + 0.005, "{} vs {}", rl.time, r0.time);
    // a bad value is refused by name, and the world runs on
    low.world_mut().get_mut::<ImpactPlate>(pl).unwrap().mu = -1.0;
    low.update();
    let st = status(&mut low);
    assert!(
        st.error.as_deref().is_some_and(|e| e.contains("plate.mu")),
        "{st:?}"
    );
}

/// A fresh asset folder `impact_map_<tag>_<pid>` in the temp dir with the Panda's URDF, and the text of
/// the Panda's robot file (not written: each test writes its own files).
fn robot_dir(tag: &str) -> (std::path::PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("impact_map_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string(format!("{}/panda.toml", asset_root())).unwrap();
    std::fs::copy(
        format!("{}/panda.urdf", asset_root()),
        dir.join("panda.urdf"),
    )
    .unwrap();
    (dir, good)
}

/// A robot file that does not parse is a Bevy load failure with our message (file and field), set
/// on the robot's status; no panic, no world.
#[test]
fn a_bad_robot_file_is_a_load_failure_not_a_panic() {
    let (dir, good) = robot_dir("bad_robot");
    let bad = good.replace("end_effector_radius = ", "end_effector_radius = -");
    assert_ne!(bad, good, "the robot file has an end_effector_radius line");
    std::fs::write(dir.join("bad.toml"), bad).unwrap();
    std::fs::write(dir.join("garbage.toml"), "urdf = [1, 2").unwrap();
    let mut app = asset_app(dir.to_string_lossy().into_owned());
    let server = app.world().resource::<AssetServer>().clone();
    let mut spawned = Vec::new();
    for (file, expected) in [
        ("bad.toml", "end_effector_radius"),
        ("garbage.toml", "garbage.toml"),
    ] {
        let handle = server.load(file);
        let e = app
            .world_mut()
            .spawn(ImpactRobot {
                robot: handle.clone(),
                ..Default::default()
            })
            .id();
        spawned.push((e, handle, expected));
    }
    let failed = |app: &mut App| {
        spawned.iter().all(|(e, _, _)| {
            app.world()
                .get::<ImpactMapStatus>(*e)
                .is_some_and(|s| s.error.is_some())
        })
    };
    assert!(update_until(&mut app, 2000, failed), "both loads fail");
    for (e, handle, expected) in &spawned {
        let st = app.world().get::<ImpactMapStatus>(*e).unwrap();
        let msg = st.error.clone().unwrap();
        assert!(msg.contains(expected), "{msg}");
        assert!(
            matches!(
                server.get_load_state(handle.id()),
                Some(bevy::asset::LoadState::Failed(_))
            ),
            "a Bevy load failure"
        );
        assert!(app.world().get::<ImpactWorld>(*e).is_none());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A robot file edited on disk and reloaded (`AssetServer::reload`: what Bevy's file watcher calls on a
/// change, with the plugin's `file_watcher` feature) rebuilds the robot that uses it with the new
/// values; the robot's entity stays, its world starts again.
#[test]
fn a_reloaded_robot_file_rebuilds_the_robot_with_its_new_values() {
    let (dir, good) = robot_dir("reload");
    std::fs::write(dir.join("panda.toml"), &good).unwrap();
    let mut app = asset_app(dir.to_string_lossy().into_owned());
    let server = app.world().resource::<AssetServer>().clone();
    let e = app
        .world_mut()
        .spawn(ImpactRobot {
            robot: server.load("panda.toml"),
            ..Default::default()
        })
        .id();
    assert!(update_until(&mut app, 2000, built), "the robot loads");
    let kt = |app: &mut App| {
        app.world()
            .get::<ImpactWorld>(e)
            .unwrap()
            .world()
            .robot()
            .actuators
            .torque_gain()[0]
    };
    assert_eq!(kt(&mut app), 3.0, "K_T of the robot file");
    for _ in 0..20 {
        app.update();
    }
    let t_before = app.world().get::<ImpactWorld>(e).unwrap().world().time();
    assert!(t_before > 0.0);
    let edited = good.replace("torque_gain = 3.0", "torque_gain = 1.5");
    assert_ne!(edited, good);
    std::fs::write(dir.join("panda.toml"), edited).unwrap();
    let restarts_before = status(&mut app).restarts;
    server.reload("panda.toml");
    assert!(
        update_until(&mut app, 2000, |app| kt(app) == 1.5),
        "the robot is rebuilt with the edited K_T"
    );
    for _ in 0..5 {
        app.update();
    }
    // regression: the build system's two instances (`PreUpdate`, `Prepare`) each read the asset event,
    // and one reload rebuilt the world twice
    let st = status(&mut app);
    assert_eq!(st.restarts, restarts_before + 1, "one reload, one rebuild");
    assert!(st.error.is_none());
    let w = app.world().get::<ImpactWorld>(e).unwrap();
    assert!(w.world().time() < t_before, "its world started again");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Replacing a robot's scenario handle rebuilds its world from the new asset (the "built from other
/// assets" case of the plugin's build rule, which `build_worlds`' run condition must see: regression
/// guard for the run condition added on 2026-12-21), and a world with nothing to build is left alone.
#[test]
fn a_replaced_scenario_handle_rebuilds_the_world() {
    let mut app = app_for("panda_type01");
    let e = robot(&mut app);
    for _ in 0..5 {
        app.update();
    }
    assert_eq!(world(&mut app).scenario().name, "panda_type01");
    // nothing to build: no rebuild (each build counts in `restarts`), the world keeps stepping
    let before = status(&mut app);
    app.update();
    let after = status(&mut app);
    assert_eq!(after.restarts, before.restarts);
    assert!(after.physics_steps > before.physics_steps);
    let sc = impact_map::assets::embedded_scenario("panda_type05").unwrap();
    let handle = app
        .world_mut()
        .resource_mut::<Assets<bevy_impact_map::ScenarioAsset>>()
        .add(bevy_impact_map::ScenarioAsset(sc));
    app.world_mut().get_mut::<ImpactRobot>(e).unwrap().scenario = handle;
    app.update();
    assert_eq!(world(&mut app).scenario().name, "panda_type05");
    assert_eq!(status(&mut app).restarts, after.restarts + 1);
}
