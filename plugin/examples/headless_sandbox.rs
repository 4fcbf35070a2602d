//! The sandbox scene without a window: `panda_type01`'s Panda, its plate moved out of reach, strikes
//! a floating ball on its path (the scenario's push), is then pushed down by a Cartesian force onto
//! a fixed box put under its sphere, and at last forward onto the sphere of a second Panda that
//! joins its world facing it, held by a joint impedance. Each impact report (100 ms after the
//! contact; both robots report their contact) is printed: with `--json` one JSON line each, with the
//! keys `robot` and `other` (the entities' `Name`s), `link`, `time`, `predicted_qdot_plus` and
//! `simulated_qdot_plus` (per variant `link`, `rho`, `theta`; rad/s), and for the ball
//! `predicted_object_linear_velocity_plus` (per variant) and `simulated_object_linear_velocity_plus`
//! (m/s, world frame: the first robot stands at the origin).
//!
//! Run: `cargo run --release -p bevy_impact_map --no-default-features --example headless_sandbox --
//! --json`. The ball's place (0.70, 0, 0.572) m lies on the sphere's path about 5 mm before the
//! scenario's plate instant; the box is placed from the sphere's position at 0.6 s, the second robot
//! from it at 1.0 s.

use bevy::prelude::*;
use bevy_impact_map::prelude::*;
use serde_json::json;

/// The app's fixed rate: 4 ms per update, 16 physics periods.
const FIXED_HZ: f64 = 250.0;
/// When the downward push starts, when the second robot comes, and how long the scene runs \[s\].
const PUSH_AT: f64 = 0.6;
const MEET_AT: f64 = 1.0;
const END: f64 = 1.5;

/// Every report, in order.
#[derive(Resource, Default)]
struct Reports(Vec<ImpactReportMessage>);

fn main() -> AppExit {
    let json_out = std::env::args().any(|a| a == "--json");
    let plugin = ImpactMapPlugin::embedded("panda_type01").expect("the embedded scenario loads");
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, plugin))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ))
        .init_resource::<Reports>()
        .add_systems(
            FixedUpdate,
            (|mut r: MessageReader<ImpactReportMessage>, mut all: ResMut<Reports>| {
                all.0.extend(r.read().cloned());
            })
            .after(ImpactMapSystems::Writeback),
        );
    app.update();
    let mut robots = app
        .world_mut()
        .query_filtered::<Entity, With<ImpactRobot>>();
    let robot = robots.single(app.world()).expect("one robot");
    app.world_mut().entity_mut(robot).insert(Name::new("panda"));
    // the plate out of reach
    let plate = app
        .world()
        .get::<ImpactWorld>(robot)
        .expect("built")
        .plate();
    if let Some(mut t) = app.world_mut().get_mut::<Transform>(plate) {
        t.translation.z -= 2.0;
    }
    let kind = ImpactBodyKind::Dynamic { density: 2700.0 };
    let mut ball = ImpactBody::new(kind, ImpactShape::Sphere(Sphere::new(0.03)));
    ball.gravity_scale = 0.0;
    app.world_mut().spawn((
        Name::new("ball"),
        ball,
        Transform::from_xyz(0.70, 0.0, 0.572),
    ));
    let (mut pushed, mut met) = (false, false);
    let steps = (END * FIXED_HZ).round() as usize;
    for k in 0..steps {
        app.update();
        let t = k as f64 / FIXED_HZ;
        if !pushed && t >= PUSH_AT {
            pushed = true;
            push_onto_a_box(&mut app, robot);
        }
        if !met && t >= MEET_AT {
            met = true;
            meet_a_second_robot(&mut app, robot);
        }
    }
    let reports = std::mem::take(&mut app.world_mut().resource_mut::<Reports>().0);
    let w = app.world().get::<ImpactWorld>(robot).expect("built");
    let model = &w.scenario().robot.model;
    let name = |e: Option<Entity>| {
        e.and_then(|e| app.world().get::<Name>(e))
            .map_or("plate".to_string(), |n| n.to_string())
    };
    for m in &reports {
        let r = &m.report;
        let link = model
            .frames()
            .iter()
            .find(|f| f.body == Some(r.link))
            .map_or(String::new(), |f| f.name.clone());
        let (who, other) = (name(Some(m.robot)), name(m.other));
        if json_out {
            let mut line = json!({
                "robot": who,
                "link": link,
                "other": other,
                "time": r.time,
                "predicted_qdot_plus": r.predicted_qdot_plus,
                "simulated_qdot_plus": r.simulated_qdot_plus,
            });
            if let Some(p) = &r.predicted_object_linear_velocity_plus {
                line["predicted_object_linear_velocity_plus"] = json!(p);
                line["simulated_object_linear_velocity_plus"] =
                    json!(r.simulated_object_linear_velocity_plus);
            }
            println!("{line}");
        } else {
            println!(
                "t = {:.4} s: {who}'s {link} struck {other}; M + B_theta error {:?} deg/s",
                r.time, r.abs_error_deg_s.theta
            );
        }
    }
    let others: Vec<String> = reports.iter().map(|m| name(m.other)).collect();
    for expected in ["ball", "box", "second"] {
        if !others.iter().any(|o| o == expected) {
            eprintln!("expected a report on the {expected}, got {others:?}");
            return AppExit::error();
        }
    }
    AppExit::Success
}

/// The first robot's sphere centre in its base frame (the world: it stands at the origin) \[m\].
fn sphere_centre(app: &App, robot: Entity) -> Option<nalgebra::Vector3<f64>> {
    let w = app.world().get::<ImpactWorld>(robot)?;
    let r = &w.scenario().robot;
    let mut data = impact_map::dynamics::Data::new(&r.model);
    impact_map::dynamics::forward_kinematics(&r.model, &mut data, w.world().q()).ok()?;
    let radius = r.contact.radius;
    Some(impact_map::contact::sphere_centre_at(
        &r.model,
        &data,
        r.contact.frame,
        radius,
    ))
}

/// Put a fixed 20 × 20 × 2 cm box 2 cm under the sphere's lowest point and push the sphere down.
fn push_onto_a_box(app: &mut App, robot: Entity) {
    let Some(c) = sphere_centre(app, robot) else {
        return;
    };
    let top = c.z - 0.03 - 0.02;
    app.world_mut().spawn((
        Name::new("box"),
        ImpactBody::new(
            ImpactBodyKind::Fixed,
            ImpactShape::Cuboid(Cuboid::new(0.2, 0.2, 0.02)),
        ),
        Transform::from_xyz(c.x as f32, c.y as f32, (top - 0.01) as f32),
    ));
    app.world_mut()
        .entity_mut(robot)
        .insert(ImpactCommand::CartesianForce(Vec3::new(0.0, 0.0, -10.0)));
}

/// A second Panda joins the first's world facing it, its sphere 7 cm in front of the first's and
/// held there by a joint impedance; the first is pushed forward onto it.
fn meet_a_second_robot(app: &mut App, robot: Entity) {
    let Some(c) = sphere_centre(app, robot) else {
        return;
    };
    let sc = impact_map::assets::embedded_scenario("panda_type01").expect("embedded");
    let model = &sc.robot.model;
    let mut d = impact_map::dynamics::Data::new(model);
    if impact_map::dynamics::forward_kinematics(model, &mut d, &sc.q0).is_err() {
        return;
    }
    let c0 = impact_map::contact::sphere_centre_at(
        model,
        &d,
        sc.robot.contact.frame,
        sc.robot.contact.radius,
    );
    // turned by π about the vertical: base · c0 = target
    let target = c + nalgebra::Vector3::new(0.07, 0.0, 0.0);
    let at = target + nalgebra::Vector3::new(c0.x, c0.y, -c0.z);
    let scenario = app
        .world_mut()
        .resource_mut::<Assets<bevy_impact_map::ScenarioAsset>>()
        .add(bevy_impact_map::ScenarioAsset(sc.clone()));
    app.world_mut().spawn((
        Name::new("second"),
        ImpactRobot {
            world: Some(robot),
            ..ImpactRobot::from_scenario(scenario)
        },
        Transform::from_xyz(at.x as f32, at.y as f32, at.z as f32)
            .with_rotation(Quat::from_rotation_z(std::f32::consts::PI)),
        ImpactCommand::hold(sc.q0.as_slice(), 300.0, 30.0),
    ));
    app.world_mut()
        .entity_mut(robot)
        .insert(ImpactCommand::CartesianForce(Vec3::new(15.0, 0.0, 0.0)));
}
