//! The plugin headless: `MinimalPlugins` + `ImpactMapPlugin`, time stepped by hand. Exactly one
//! `ImpactReport` arrives for `panda_type01`, equal to what the Rapier integration reports alone.

use bevy::prelude::*;
use bevy_impact_map::{
    ImpactHistory, ImpactMapPlugin, ImpactMapSystems, ImpactReportMessage, RobotLink,
};

/// The app's fixed rate in these tests (the plugin leaves `Time<Fixed>` alone): 4 ms per fixed step,
/// i.e. exactly 16 physics periods of 250 µs on the plugin's clock.
const FIXED_HZ: f64 = 250.0;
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
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ))
        .init_resource::<Received>()
        .add_systems(FixedUpdate, collect.after(ImpactMapSystems::Writeback));
    app.update(); // the first update has zero delta: no fixed step
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    let fixed_steps = (sc.duration * FIXED_HZ).round() as usize;
    for _ in 0..fixed_steps {
        app.update();
    }
    let got = &app.world().resource::<Received>().0;
    assert_eq!(got.len(), 1, "exactly one impact report");
    assert_eq!(app.world().resource::<ImpactHistory>().0.len(), 1);
    // the same scenario in the Rapier integration alone
    let mut world = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    world.run(sc.duration).unwrap();
    let alone = world.take_reports();
    assert_eq!(alone.len(), 1);
    assert_eq!(
        got[0], alone[0],
        "the plugin reports what the Rapier integration reports"
    );
    // every link entity's Transform is the forward kinematics of the world's joint positions
    let qw = app
        .world()
        .resource::<bevy_impact_map::ImpactMapWorld>()
        .world()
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
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
    app.update();
    app.world_mut()
        .resource_mut::<bevy_impact_map::ImpactMapControl>()
        .paused = true;
    app.update();
    let t0 = app
        .world()
        .resource::<bevy_impact_map::ImpactMapWorld>()
        .world()
        .time();
    app.update();
    assert_eq!(
        app.world()
            .resource::<bevy_impact_map::ImpactMapWorld>()
            .world()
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
        .world()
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
    use bevy_impact_map::{ImpactMapStatus, ImpactMapTrace, ImpactMapWorld, RestartWorld};
    let mut app = app_for("panda_type01");
    for _ in 0..250 {
        app.update();
    }
    let frames = link_count(&mut app);
    assert!(
        !app.world().resource::<ImpactHistory>().0.is_empty(),
        "an impact in the first second"
    );
    let trace = app.world().resource::<ImpactMapTrace>();
    assert_eq!(trace.t.len(), 250, "one trace sample per fixed step");
    assert!((trace.t[249] - 1.0).abs() < 1e-9);
    let sc = impact_map::assets::embedded_scenario("panda_type04").unwrap();
    app.world_mut().write_message(RestartWorld {
        scenario: Some(sc),
        settings: None,
    });
    app.update();
    {
        let w = app.world().resource::<ImpactMapWorld>();
        assert_eq!(w.scenario().name, "panda_type04");
        assert!(
            (w.world().time() - 16.0 / 4000.0).abs() < 1e-12,
            "restarted, then one fixed step"
        );
    }
    assert!(app.world().resource::<ImpactHistory>().0.is_empty());
    assert_eq!(app.world().resource::<ImpactMapTrace>().t.len(), 1);
    assert_eq!(
        link_count(&mut app),
        frames,
        "entities respawned, not duplicated"
    );
    assert_eq!(app.world().resource::<ImpactMapStatus>().restarts, 1);
    // a controller rate that does not divide the physics rate: refused, the world keeps running
    let bad = RapierSettings {
        physics_hz: 3000.0,
        ..Default::default()
    };
    app.world_mut().write_message(RestartWorld {
        scenario: None,
        settings: Some(bad),
    });
    app.update();
    let status = app.world().resource::<ImpactMapStatus>().clone();
    assert!(
        status
            .error
            .as_deref()
            .is_some_and(|e| e.contains("not a whole number of base steps")),
        "{status:?}"
    );
    assert_eq!(status.restarts, 1);
    let w = app.world().resource::<ImpactMapWorld>();
    assert_eq!(w.scenario().name, "panda_type04");
    assert!(
        (w.world().time() - 2.0 * 16.0 / 4000.0).abs() < 1e-12,
        "still running"
    );
}

/// The trace keeps a window of `capacity` samples, oldest first.
#[test]
fn trace_keeps_the_last_capacity_samples() {
    use bevy_impact_map::ImpactMapTrace;
    let mut app = app_for("panda_type01");
    app.world_mut().resource_mut::<ImpactMapTrace>().capacity = 10;
    for _ in 0..25 {
        app.update();
    }
    let tr = app.world().resource::<ImpactMapTrace>();
    assert_eq!((tr.t.len(), tr.qdot.len()), (10, 10));
    assert!((tr.t[9] - 25.0 * 16.0 / 4000.0).abs() < 1e-12);
    assert!(tr.t.iter().zip(tr.t.iter().skip(1)).all(|(a, b)| b > a));
    let w = app.world().resource::<bevy_impact_map::ImpactMapWorld>();
    assert_eq!(tr.qdot[9].as_slice(), w.world().qdot().as_slice());
}

/// Every torque-loop gain the teaching scenes' `K` key offers runs the type-1 impact in Rapier without
/// divergence. With the loop off (×0) `B_θ = B_ρ`, so both predictions are the same; at the nominal and
/// the doubled gain `M + B_θ` is the best predictor. At half the gain Rapier's rigid contact puts
/// `M + B_ρ` ahead (`M + B_θ` 19.7, `M + B_ρ` 16.2 °/s), while the flexible-joint simulator puts `M + B_θ` ahead on
/// type 1 (6.3 vs 11.6) but not on type 4 (1.14 vs 0.97): no claim is made there.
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

/// A world that diverges pauses the app and reports the error; a restart into a good scenario clears
/// the error and runs again (regression: the divergence pause used to survive the restart).
#[test]
fn divergence_pauses_and_a_restart_resumes() {
    use bevy_impact_map::{ImpactMapControl, ImpactMapStatus, ImpactMapWorld, RestartWorld};
    let mut bad = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    bad.qdot0[1] = 500.0; // rad/s: beyond the world's 100 rad/s divergence bound
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::new(bad, RapierSettings::default()).unwrap())
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
    app.update();
    app.update();
    let status = app.world().resource::<ImpactMapStatus>().clone();
    assert!(
        status.error.as_deref().is_some_and(|e| e.contains("qdot")),
        "{status:?}"
    );
    assert!(app.world().resource::<ImpactMapControl>().paused);
    let t = app.world().resource::<ImpactMapWorld>().world().time();
    app.update();
    assert_eq!(
        app.world().resource::<ImpactMapWorld>().world().time(),
        t,
        "paused"
    );
    let good = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    app.world_mut().write_message(RestartWorld {
        scenario: Some(good),
        settings: None,
    });
    app.update();
    assert!(app.world().resource::<ImpactMapStatus>().error.is_none());
    assert!(!app.world().resource::<ImpactMapControl>().paused);
    let w = app.world().resource::<ImpactMapWorld>();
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
    let w = app.world().resource::<bevy_impact_map::ImpactMapWorld>();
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
    use bevy_impact_map::{ImpactMapLoop, ImpactMapStatus, ImpactMapWorld};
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
        let status = app.world().resource::<ImpactMapStatus>();
        if status.restarts > restarts_seen {
            restarts_seen = status.restarts;
            let t = app.world().resource::<ImpactMapWorld>().world().time();
            assert!(t < 0.01, "the world restarted at t = {t}");
            assert!(app.world().resource::<ImpactHistory>().0.is_empty());
            assert_eq!(link_count(&mut app), links, "entities respawned once");
        }
        if let Some(r) = app.world().resource::<ImpactHistory>().0.first()
            && first_runs.len() == restarts_seen as usize
        {
            first_runs.push(r.clone());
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
    let before = app.world().resource::<ImpactMapStatus>().restarts;
    for _ in 0..300 {
        app.update();
    }
    assert_eq!(app.world().resource::<ImpactMapStatus>().restarts, before);
    // and by default there is none
    let mut plain = app_for("panda_type01");
    for _ in 0..300 {
        plain.update();
    }
    assert_eq!(plain.world().resource::<ImpactMapStatus>().restarts, 0);
}
