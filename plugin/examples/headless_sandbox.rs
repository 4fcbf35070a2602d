//! The sandbox scene without a window: `panda_type01`'s Panda, its plate moved out of reach, strikes
//! a floating ball on its path (the scenario's push), then is pushed down by a Cartesian force onto
//! a fixed box put under its sphere. Each impact report (100 ms after the contact) is printed:
//! with `--json` one JSON line each, with the keys `robot`, `link`, `other` (the body's `Name`),
//! `time`, `predicted_qdot_plus` and `simulated_qdot_plus` (per variant `link`, `rho`, `theta`;
//! rad/s), and for the ball `predicted_object_linear_velocity_plus` (per variant) and
//! `simulated_object_linear_velocity_plus` (m/s, world frame: the robot stands at the origin).
//!
//! Run: `cargo run --release -p bevy_impact_map --no-default-features --example headless_sandbox --
//! --json`. The ball's place (0.70, 0, 0.572) m lies on the sphere's path about 5 mm before the
//! scenario's plate instant; the box is placed from the sphere's position at 0.6 s.

use bevy::prelude::*;
use bevy_impact_map::prelude::*;
use serde_json::json;

/// The app's fixed rate: 4 ms per update, 16 physics periods.
const FIXED_HZ: f64 = 250.0;
/// When the downward push starts, and how long the scene runs \[s\].
const PUSH_AT: f64 = 0.6;
const END: f64 = 1.2;

fn main() -> AppExit {
    let json_out = std::env::args().any(|a| a == "--json");
    let plugin = ImpactMapPlugin::embedded("panda_type01").expect("the embedded scenario loads");
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, plugin))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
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
    let mut reports = Vec::new();
    let mut pushed = false;
    let steps = (END * FIXED_HZ).round() as usize;
    for k in 0..steps {
        app.update();
        if !pushed && k as f64 / FIXED_HZ >= PUSH_AT {
            pushed = true;
            push_onto_a_box(&mut app, robot);
        }
        let history = app.world().get::<ImpactHistory>(robot).expect("a robot");
        reports.extend(history.0.iter().skip(reports.len()).cloned());
    }
    let w = app.world().get::<ImpactWorld>(robot).expect("built");
    let model = &w.scenario().robot.model;
    for r in &reports {
        let other = r
            .body
            .and_then(|id| w.bodies().iter().find(|(_, b)| *b == id))
            .and_then(|(e, _)| app.world().get::<Name>(*e))
            .map_or("plate".to_string(), |n| n.to_string());
        let link = model
            .frames()
            .iter()
            .find(|f| f.body == Some(r.link))
            .map_or(String::new(), |f| f.name.clone());
        if json_out {
            let mut line = json!({
                "robot": "panda",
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
                "t = {:.4} s: {link} struck {other}; M + B_theta error {:?} deg/s",
                r.time, r.abs_error_deg_s.theta
            );
        }
    }
    if reports.len() < 2 {
        eprintln!(
            "expected the ball and the box struck, got {} reports",
            reports.len()
        );
        return AppExit::error();
    }
    AppExit::Success
}

/// Put a fixed 20 × 20 × 2 cm box 2 cm under the sphere's lowest point and push the sphere down.
fn push_onto_a_box(app: &mut App, robot: Entity) {
    let w = app.world().get::<ImpactWorld>(robot).expect("built");
    let robot_model = &w.scenario().robot;
    let mut data = impact_map::dynamics::Data::new(&robot_model.model);
    let q = w.world().q().clone();
    if impact_map::dynamics::forward_kinematics(&robot_model.model, &mut data, &q).is_err() {
        return;
    }
    let r = robot_model.contact.radius;
    let c = impact_map::contact::sphere_centre_at(
        &robot_model.model,
        &data,
        robot_model.contact.frame,
        r,
    );
    let top = c.z - r - 0.02;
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
