//! The scene's own bodies in the robot's physics, headless (`MinimalPlugins`): a user-spawned fixed
//! box is struck and its observer hears it with the refined map's predictions; a floating ball is
//! struck, written back, and leaves at the two-body prediction; the public components and resources
//! edit through reflection as an inspector would.

use bevy::prelude::*;
use bevy::reflect::{PartialReflect, ReflectMut};
use bevy_impact_map::{
    ImpactBody, ImpactBodyKind, ImpactBodyVelocity, ImpactContactEnded, ImpactContactMessage,
    ImpactContactStarted, ImpactMapPlugin, ImpactMapStatus, ImpactPlate, ImpactRobot, ImpactShape,
    ImpactWorld, RobotLink,
};
use impact_map::rapier::{RapierSettings, RapierWorld};

/// 4 ms per fixed step: 16 physics periods of 250 µs.
const FIXED_HZ: f64 = 250.0;

#[derive(Resource, Default)]
struct Heard {
    started: Vec<ImpactContactStarted>,
    ended: Vec<ImpactContactEnded>,
    messages: usize,
}

fn app() -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ))
        .init_resource::<Heard>()
        .add_systems(
            FixedUpdate,
            (|mut r: MessageReader<ImpactContactMessage>, mut h: ResMut<Heard>| {
                h.messages += r.read().count();
            })
            .after(bevy_impact_map::ImpactMapSystems::Writeback),
        );
    app.update();
    app
}

fn robot(app: &mut App) -> Entity {
    let mut q = app
        .world_mut()
        .query_filtered::<Entity, With<ImpactRobot>>();
    q.single(app.world()).unwrap()
}

/// Move the robot's plate 2 m down, out of reach.
fn lower_the_plate(app: &mut App) {
    let r = robot(app);
    let plate = app.world().get::<ImpactWorld>(r).unwrap().plate();
    app.world_mut()
        .get_mut::<Transform>(plate)
        .unwrap()
        .translation
        .z -= 2.0;
}

fn observe(app: &mut App, e: Entity) {
    app.world_mut()
        .entity_mut(e)
        .observe(|hit: On<ImpactContactStarted>, mut h: ResMut<Heard>| {
            h.started.push(hit.event().clone())
        });
    app.world_mut()
        .entity_mut(e)
        .observe(|end: On<ImpactContactEnded>, mut h: ResMut<Heard>| {
            h.ended.push(end.event().clone())
        });
}

/// The first plate report of `sc` in the Rapier world alone (its impact instant, ante-impact state
/// and predictions).
fn plate_report(sc: &impact_map::sim::Scenario) -> impact_map::rapier::ImpactReport {
    let mut w = RapierWorld::from_scenario(sc, RapierSettings::default()).unwrap();
    w.set_recording(false);
    w.run(0.45).unwrap();
    w.reports().first().cloned().expect("a plate report")
}

/// A fixed 4 × 4 × 0.5 cm pad spawned by the user where the sphere lands, its top at the plate's
/// top, the plate moved away (the sphere starts low beside the landing point: a pad standing on the
/// plate is touched on its side at once). The sphere strikes it, its observer hears the contact
/// start naming the pad, the robot and the sphere's link, with the three predictions, and the pad's
/// prediction equals the one in the Rapier world alone.
#[test]
fn a_user_spawned_fixed_box_is_struck_and_its_observer_hears_it() {
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    let r = plate_report(&sc);
    let mut app = app();
    let plate = &sc.environment.plate;
    let n = plate.pose.rotation * nalgebra::Vector3::z();
    let h = nalgebra::Vector3::new(0.02, 0.02, 0.0025);
    let centre = nalgebra::Vector3::from(r.contact_point) - n * h.z;
    let pose = nalgebra::IsometryMatrix3::from_parts(centre.into(), plate.pose.rotation);
    lower_the_plate(&mut app);
    let mut t = bevy_impact_map::to_transform(&pose);
    t.scale = Vec3::ONE;
    let boxed = app
        .world_mut()
        .spawn((
            Name::new("box"),
            ImpactBody::new(
                ImpactBodyKind::Fixed,
                ImpactShape::Cuboid(Cuboid::new(0.04, 0.04, 0.005)),
            ),
            t,
        ))
        .id();
    observe(&mut app, boxed);
    for _ in 0..120 {
        app.update();
    }
    let robot_e = robot(&mut app);
    let heard = app.world().resource::<Heard>();
    // the first start is the impact, at the plate's instant; the sphere may chatter afterwards
    let hit = heard.started.first().expect("the pad is struck");
    assert!(
        (hit.time - r.time).abs() < 1e-12,
        "{} vs {}",
        hit.time,
        r.time
    );
    assert_eq!((hit.body, hit.robot), (boxed, robot_e));
    assert_eq!(app.world().get::<Name>(hit.body).unwrap().as_str(), "box");
    let sphere_frame = sc.robot.contact.frame;
    let sphere_body = sc.robot.model.frames()[sphere_frame].body;
    let link = app.world().get::<RobotLink>(hit.link).unwrap();
    assert_eq!(sc.robot.model.frames()[link.frame].body, sphere_body);
    assert_eq!(link.name, hit.link_name);
    // the pad's rotation went through an f32 Transform
    assert!(
        (hit.normal - bevy::math::DVec3::new(n.x, n.y, n.z)).length() < 1e-6,
        "{hit:?} vs {n:?}"
    );
    // the body's μ is f32 (0.3 is 1.2e-8 off), the robot's f64, and the pair takes their mean
    assert!((hit.mu - 0.3).abs() < 1e-8, "{}", hit.mu);
    assert!(heard.messages >= 1);
    let predicted = hit
        .predicted_qdot_plus
        .clone()
        .unwrap_or_else(|| panic!("no impact: {hit:?}"));
    // the same box in the Rapier world alone gives the same prediction
    let mut alone = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    let mut far = sc.environment.plate.clone();
    far.pose.translation.vector.z -= 2.0;
    alone.set_plate(&far).unwrap();
    let desc = impact_map::rapier::BodyDesc::new(
        "box",
        impact_map::rapier::BodyKind::Fixed,
        impact_map::rapier::BodyShape::Cuboid { half_extents: h },
        pose,
    );
    alone.add_body(desc).unwrap();
    let mut first = None;
    while first.is_none() && alone.time() < 0.48 {
        alone.step().unwrap();
        for e in alone.take_body_contacts() {
            if let impact_map::rapier::BodyContactEvent::Started(c) = e {
                first.get_or_insert(c);
            }
        }
    }
    let c = first.expect("the box is struck in the world alone");
    assert!((c.time - hit.time).abs() < 1e-12);
    // the plugin's box pose went through f32 (Transform): predictions agree to that precision
    let d = predicted
        .theta
        .iter()
        .zip(&c.predicted_qdot_plus.unwrap().theta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-5, "{d}");
}

/// A floating ball struck head-on (placed as in `tests/rapier_bodies.rs`): the start carries the
/// two-body prediction, the ball's `Transform` and velocity are written back, and at separation it
/// moves at the `M + B_θ` prediction within the core test's bound.
#[test]
fn a_struck_ball_is_written_back_and_leaves_at_the_two_body_prediction() {
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    let r = plate_report(&sc);
    let model = &sc.robot.model;
    let mut d = impact_map::dynamics::Data::new(model);
    let q = nalgebra::DVector::from_vec(r.q.clone());
    let qd = nalgebra::DVector::from_vec(r.qdot_minus.clone());
    impact_map::dynamics::forward_kinematics(model, &mut d, &q).unwrap();
    let rs = sc.robot.contact.radius;
    let centre = impact_map::contact::sphere_centre_at(model, &d, sc.robot.contact.frame, rs);
    let mut jac = nalgebra::DMatrix::zeros(6, model.nv());
    let body = model.frames()[sc.robot.contact.frame].body;
    impact_map::dynamics::point_jacobian(model, &d, body, &centre, &mut jac);
    let v = jac.rows(0, 3) * &qd;
    let dir = nalgebra::Vector3::new(v[0], v[1], v[2]).normalize();
    let (mass, radius) = (0.3f32, 0.03f32);
    let c = centre + dir * (rs + f64::from(radius) - 0.005);

    let mut app = app();
    lower_the_plate(&mut app);
    let start = Vec3::new(c.x as f32, c.y as f32, c.z as f32);
    let ball = app
        .world_mut()
        .spawn((
            Name::new("ball"),
            ImpactBody {
                gravity_scale: 0.0,
                ..ImpactBody::new(
                    ImpactBodyKind::DynamicWithMass {
                        mass,
                        principal_inertia: Vec3::splat(0.4 * mass * radius * radius),
                        center_of_mass: Vec3::ZERO,
                    },
                    ImpactShape::Sphere(Sphere::new(radius)),
                )
            },
            Transform::from_translation(start),
        ))
        .id();
    observe(&mut app, ball);
    for _ in 0..100 {
        app.update();
    }
    let heard = app.world().resource::<Heard>();
    let hit = heard.started.first().expect("the ball is struck").clone();
    let end = heard.ended.first().expect("the contact ends").clone();
    let predicted = hit.predicted_body_velocity.expect("a two-body prediction");
    let at_end = end.body_velocity.unwrap().linear;
    let rel = (at_end - predicted.theta.linear).length() / predicted.theta.linear.length();
    // the core test measures 6.0e-3 for the same strike (the ball's place here went through f32)
    assert!(rel < 1.8e-2, "separation against M + B_theta: {rel:e}");
    // written back: moved away from the sphere, velocity of the world's body
    let t = app.world().get::<Transform>(ball).unwrap().translation;
    let away = -hit.normal.as_vec3();
    assert!((t - start).dot(away) > 0.01, "moved {:?}", t - start);
    let v = app.world().get::<ImpactBodyVelocity>(ball).unwrap().linear;
    assert!(v.dot(away) > 0.1 && v.length() < 0.2, "{v:?}");
}

/// An inspector's edits through reflection: the plate's μ set by field name reaches the world (the
/// status notice says so), and a body and the plate clone through `Reflect` unchanged.
#[test]
fn the_plate_and_bodies_edit_through_reflection() {
    let mut app = app();
    let r = robot(&mut app);
    let plate = app.world().get::<ImpactWorld>(r).unwrap().plate();
    {
        let mut p = app.world_mut().get_mut::<ImpactPlate>(plate).unwrap();
        let ReflectMut::Struct(s) = p.reflect_mut() else {
            panic!("ImpactPlate reflects as a struct");
        };
        *s.field_mut("mu")
            .unwrap()
            .try_downcast_mut::<f64>()
            .unwrap() = 0.0;
    }
    app.update();
    let w = app.world().get::<ImpactWorld>(r).unwrap();
    assert_eq!(w.world().environment().friction.mu, 0.0);
    let notice = app
        .world()
        .get::<ImpactMapStatus>(r)
        .unwrap()
        .notice
        .clone();
    assert!(notice.is_some_and(|n| n.contains("mu")));
    let p = *app.world().get::<ImpactPlate>(plate).unwrap();
    let back = p.reflect_clone().unwrap().take::<ImpactPlate>().unwrap();
    assert_eq!(back, p);
    let body = ImpactBody::new(
        ImpactBodyKind::Dynamic { density: 700.0 },
        ImpactShape::Capsule(Capsule3d::new(0.02, 0.1)),
    );
    let back = body.reflect_clone().unwrap().take::<ImpactBody>().unwrap();
    assert_eq!(back, body);
    // the registry knows the components, as bevy-inspector-egui needs
    let registry = app.world().resource::<AppTypeRegistry>().read();
    for name in [
        "ImpactBody",
        "ImpactPlate",
        "ImpactRobot",
        "ImpactMapStatus",
    ] {
        assert!(
            registry.get_with_short_type_path(name).is_some(),
            "{name} registered"
        );
    }
}
