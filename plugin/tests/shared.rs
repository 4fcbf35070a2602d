//! Two robots in one world, headless: a second Panda joins the first's world
//! (`ImpactRobot::world`), is held by an impedance command, and is struck by the first's sphere:
//! an `ImpactRobotContactMessage` names both robots and their links and carries both robots'
//! predictions; the joined robot's state and links follow its world.

use bevy::prelude::*;
use bevy_impact_map::ScenarioAsset;
use bevy_impact_map::prelude::*;

#[derive(Resource, Default)]
struct Heard(Vec<ImpactRobotContactMessage>, Vec<ImpactReportMessage>);

#[test]
fn two_robots_in_one_world_touch_and_both_are_named() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, ImpactMapPlugin::empty()))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(250.0))
        .init_resource::<Heard>()
        .add_systems(
            FixedUpdate,
            (|mut r: MessageReader<ImpactRobotContactMessage>,
              mut reports: MessageReader<ImpactReportMessage>,
              mut h: ResMut<Heard>| {
                h.0.extend(r.read().cloned());
                h.1.extend(reports.read().cloned());
            })
            .after(ImpactMapSystems::Writeback),
        );
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    let handle = app
        .world_mut()
        .resource_mut::<Assets<ScenarioAsset>>()
        .add(ScenarioAsset(sc.clone()));
    let host = app
        .world_mut()
        .spawn((
            Name::new("first"),
            ImpactRobot::from_scenario(handle.clone()),
        ))
        .id();
    // the second sphere on the first's path, the second robot facing the first
    let model = &sc.robot.model;
    let mut d = impact_map::dynamics::Data::new(model);
    impact_map::dynamics::forward_kinematics(model, &mut d, &sc.q0).unwrap();
    let r = sc.robot.contact.radius;
    let c0 = impact_map::contact::sphere_centre_at(model, &d, sc.robot.contact.frame, r);
    let turn =
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::PI);
    let at = nalgebra::Vector3::new(0.70, 0.0, 0.572) - turn * c0;
    let guest = app
        .world_mut()
        .spawn((
            Name::new("second"),
            ImpactRobot {
                world: Some(host),
                ..ImpactRobot::from_scenario(handle)
            },
            Transform::from_xyz(at.x as f32, at.y as f32, at.z as f32)
                .with_rotation(Quat::from_rotation_z(std::f32::consts::PI)),
            ImpactCommand::hold(sc.q0.as_slice(), 300.0, 30.0),
        ))
        .id();
    app.update();
    // the first robot's plate out of reach
    let plate = app.world().get::<ImpactWorld>(host).unwrap().plate();
    app.world_mut()
        .get_mut::<Transform>(plate)
        .unwrap()
        .translation
        .z -= 2.0;
    let shared = app
        .world()
        .get::<SharedWorldRobot>(guest)
        .expect("joined")
        .clone();
    assert_eq!(shared.host, host);
    assert_eq!(
        app.world().get::<ImpactWorld>(host).unwrap().guests(),
        &[guest]
    );
    assert!(
        app.world().get::<ImpactWorld>(guest).is_none(),
        "no world of its own"
    );
    for _ in 0..140 {
        app.update();
    }
    let heard = &app.world().resource::<Heard>().0;
    let m = heard.first().expect("the robots touch");
    assert_eq!(m.robots, [host, guest]);
    let sphere = model.frames()[sc.robot.contact.frame].body.unwrap();
    for (k, e) in m.links.iter().enumerate() {
        let link = app.world().get::<RobotLink>(*e).expect("a link entity");
        assert_eq!(link.robot, m.robots[k]);
        assert_eq!(model.frames()[link.frame].body, Some(sphere));
    }
    assert!(m.contact.predicted_qdot_plus.is_some(), "{:?}", m.contact);
    // 100 ms later both robots report the impact, each naming the other
    let reports = &app.world().resource::<Heard>().1;
    let of = |e: Entity| reports.iter().find(|r| r.robot == e).expect("a report");
    assert_eq!(of(host).other, Some(guest));
    assert_eq!(of(guest).other, Some(host));
    // the second robot's state is its world's
    let state = app.world().get::<ImpactRobotState>(guest).unwrap();
    let host_world = app.world().get::<ImpactWorld>(host).unwrap();
    let g = host_world.world().robot_at(shared.id.unwrap()).unwrap();
    assert_eq!(state.q, g.q().as_slice());
    assert!((state.time - g.time()).abs() < 1e-12);
    // its links are posed by its world's q, in its own entity's frame
    let mut d = impact_map::dynamics::Data::new(model);
    impact_map::dynamics::forward_kinematics(model, &mut d, g.q()).unwrap();
    let frame = sc.robot.contact.frame;
    let p = impact_map::dynamics::frame_pose(model, &d, frame)
        .translation
        .vector;
    let t = app
        .world()
        .get::<Transform>(shared.links[frame])
        .unwrap()
        .translation;
    let err = (Vec3::new(p.x as f32, p.y as f32, p.z as f32) - t).length();
    assert!(err < 1e-6, "{err}");
}
