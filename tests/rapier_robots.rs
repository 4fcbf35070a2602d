//! Several robots in one Rapier world (`RapierWorld::add_robot`): a second Panda far from the first
//! moves exactly as it would alone, one turned about the vertical strikes a user body with the
//! predictions in the world frame, and two arms that meet touch.
#![cfg(feature = "rapier")]

use impact_map::assets;
use impact_map::rapier::{
    BodyContactEvent, BodyDesc, BodyKind, BodyMass, BodyShape, RapierSettings, RapierWorld, RobotId,
};
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

fn world(name: &str) -> (impact_map::sim::Scenario, RapierWorld) {
    let sc = assets::embedded_scenario(name).unwrap();
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    w.set_recording(false);
    (sc, w)
}

/// A second `panda_type01` 3 m to the side runs its scenario's push exactly as a robot alone (its
/// own island of the same world): joint positions equal to rounding until the first robot's plate
/// instant (the guest has no plate).
#[test]
fn a_far_second_robot_moves_as_it_would_alone() {
    let (sc, mut w) = world("panda_type01");
    let base = IsometryMatrix3::from_parts(Translation3::new(0.0, 3.0, 0.0), Default::default());
    let id = w
        .add_robot(
            sc.robot.clone(),
            sc.build_controller().unwrap(),
            &sc.q0,
            &sc.qdot0,
            &base,
        )
        .unwrap();
    assert_eq!((id, w.robot_count()), (RobotId(1), 2));
    let (_, mut alone) = world("panda_type01");
    let mut worst = 0.0f64;
    while w.time() < 0.25 {
        w.step().unwrap();
        alone.step().unwrap();
        let g = w.robot_at(id).unwrap();
        assert_eq!(g.time(), w.time());
        worst = worst.max((g.q() - alone.q()).amax());
        // the first robot is unaffected by its neighbour
        worst = worst.max((w.q() - alone.q()).amax());
    }
    // measured 7.0e-17 rad (the guest's torques go through its base rotation, here the identity)
    assert!(worst < 2.5e-16, "{worst:e} rad");
    assert!((w.q() - &sc.q0).amax() > 0.01, "the robots moved");
}

/// A second Panda turned by 90° about the vertical, its sphere's path blocked by a floating ball:
/// it strikes the ball, and its event's two-body prediction is in the world frame (the ball is
/// pushed along minus the event's normal, and at separation moves at the `M + B_θ` prediction).
#[test]
fn a_turned_second_robot_strikes_a_ball_in_the_world_frame() {
    let (sc, mut w) = world("panda_type01");
    // the first robot's plate away: only the guest acts
    let mut far = sc.environment.plate.clone();
    far.pose.translation.vector.z -= 2.0;
    w.set_plate(&far).unwrap();
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let base = IsometryMatrix3::from_parts(Translation3::new(0.0, 3.0, 0.0), turn);
    let id = w
        .add_robot(
            sc.robot.clone(),
            sc.build_controller().unwrap(),
            &sc.q0,
            &sc.qdot0,
            &base,
        )
        .unwrap();
    // the ball where the lone robot's sphere passes (the headless sandbox's place), turned with
    // the guest's base
    let c = base * nalgebra::Point3::new(0.70, 0.0, 0.572);
    let (mass, radius) = (0.3, 0.03);
    let mut desc = BodyDesc::new(
        "ball",
        BodyKind::Dynamic(BodyMass::Given {
            mass,
            com: Vector3::zeros(),
            inertia: Matrix3::identity() * (0.4 * mass * radius * radius),
        }),
        BodyShape::Ball { radius },
        IsometryMatrix3::from_parts(Translation3::from(c.coords), Default::default()),
    );
    desc.gravity_scale = 0.0;
    let ball = w.add_body(desc).unwrap();
    let mut start = None;
    let mut end = None;
    while w.time() < 0.45 && end.is_none() {
        w.step().unwrap();
        assert!(
            w.take_body_contacts().is_empty(),
            "the first robot touches nothing"
        );
        for e in w.robot_at_mut(id).unwrap().take_body_contacts() {
            match e {
                BodyContactEvent::Started(c) => {
                    start.get_or_insert(*c);
                }
                BodyContactEvent::Ended {
                    object_velocity, ..
                } => end = object_velocity,
            }
        }
    }
    let c = start.expect("the guest strikes the ball");
    assert_eq!(c.body, ball);
    let p = c.predicted_object.expect("a two-body prediction").theta;
    let away = -c.normal;
    assert!(p.linear_velocity_plus.normalize().dot(&away) > 0.999);
    let (v_end, _) = end.expect("the contact ends");
    let rel = (v_end - p.linear_velocity_plus).norm() / p.linear_velocity_plus.norm();
    // measured 5.95e-3 (the unturned robot of tests/rapier_bodies.rs: 6.0e-3); bound about 3×
    assert!(rel < 1.8e-2, "{rel:e}");
    // the ball moves along the guest's forward direction, +y in the world
    assert!(v_end.y > 0.1 && v_end.x.abs() < 0.02, "{v_end:?}");
}

/// Two Pandas meet: the second, turned to face the first and held by a joint impedance, has its
/// sphere where the first's sphere passes. The contact start carries both robots' predictions (the
/// two-robot map), the second robot's simulated velocity jump, two periods later, points the way
/// its predicted jump does, and 100 ms later each robot reports the impact naming the other.
#[test]
fn two_robots_touch_and_both_get_predictions() {
    use impact_map::control::{Command, Controller};
    use impact_map::rapier::RobotContactEvent;
    let (sc, mut w) = world("panda_type01");
    let mut far = sc.environment.plate.clone();
    far.pose.translation.vector.z -= 2.0;
    w.set_plate(&far).unwrap();
    let model = &sc.robot.model;
    let r = sc.robot.contact.radius;
    let mut d = impact_map::dynamics::Data::new(model);
    impact_map::dynamics::forward_kinematics(model, &mut d, &sc.q0).unwrap();
    let c0 = impact_map::contact::sphere_centre_at(model, &d, sc.robot.contact.frame, r);
    // the second sphere where the ball of the test above was
    let target = Vector3::new(0.70, 0.0, 0.572);
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
    let base = IsometryMatrix3::from_parts(Translation3::from(target - turn * c0), turn);
    // gravity compensation from the start (a zero push), then a joint impedance holding q0
    let hold = Controller::JointTorque(impact_map::control::JointTorque::new(
        &sc.robot,
        nalgebra::DVector::zeros(sc.q0.len()),
        0.0,
    ));
    let id = w
        .add_robot(sc.robot.clone(), hold, &sc.q0, &sc.qdot0, &base)
        .unwrap();
    let n = sc.q0.len();
    w.robot_at_mut(id)
        .unwrap()
        .set_command(Some(Command::Impedance {
            q: sc.q0.clone(),
            qdot: nalgebra::DVector::zeros(n),
            stiffness: nalgebra::DVector::from_element(n, 300.0),
            damping: nalgebra::DVector::from_element(n, 30.0),
        }))
        .unwrap();
    let mut start = None;
    while w.time() < 0.45 && start.is_none() {
        w.step().unwrap();
        for e in w.take_robot_contacts() {
            if let RobotContactEvent::Started(c) = e {
                start.get_or_insert(*c);
            }
        }
    }
    let c = start.expect("the robots touch");
    let sphere_link = model.frames()[sc.robot.contact.frame].body.unwrap();
    assert_eq!(c.robots, [RobotId::FIRST, id]);
    assert_eq!(c.links, [sphere_link, sphere_link]);
    // head-on: the normal is along the first sphere's path (+x, 15° down), out of the second
    assert!(c.normal.x < -0.9, "{:?}", c.normal);
    let [pa, pb] = c.predicted_qdot_plus.clone().expect("an impact");
    for _ in 0..2 {
        w.step().unwrap();
    }
    let jump = |a: &[f64], b: &[f64]| {
        nalgebra::DVector::from_iterator(n, a.iter().zip(b).map(|(x, y)| x - y))
    };
    let qb0 = &c.qdot_minus[1];
    let simulated = jump(w.robot_at(id).unwrap().qdot().as_slice(), qb0);
    let predicted = jump(&pb.theta, qb0);
    let cos = simulated.dot(&predicted) / (simulated.norm() * predicted.norm());
    // measured cos = 0.971; bound about 3× its distance from 1
    assert!(cos > 0.91, "{cos}");
    // the first robot slows along its path
    let qa0 = &c.qdot_minus[0];
    assert!(jump(&pa.theta, qa0).norm() > 0.0);
    // 100 ms later both robots report the impact, each naming the other
    w.run(c.time + 0.12).unwrap();
    let first = w.take_reports();
    let second = w.robot_at_mut(id).unwrap().take_reports();
    let (a, b) = (
        first.first().expect("a report"),
        second.first().expect("a report"),
    );
    assert_eq!(a.other_robot, Some((id, sphere_link)));
    assert_eq!(b.other_robot, Some((RobotId::FIRST, sphere_link)));
    assert_eq!((a.time, b.time), (c.time, c.time));
    assert_eq!(b.predicted_qdot_plus.theta, pb.theta);
}

/// A base that tilts the vertical (the robot's gravity would not be the world's) or is not finite
/// is refused, naming the robot, and the world keeps one robot.
#[test]
fn a_tilted_or_non_finite_base_is_refused() {
    let (sc, mut w) = world("panda_type01");
    let tilt = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1);
    for base in [
        IsometryMatrix3::from_parts(Translation3::new(0.0, 2.0, 0.0), tilt),
        IsometryMatrix3::from_parts(Translation3::new(f64::NAN, 2.0, 0.0), Default::default()),
    ] {
        let e = w
            .add_robot(
                sc.robot.clone(),
                sc.build_controller().unwrap(),
                &sc.q0,
                &sc.qdot0,
                &base,
            )
            .unwrap_err();
        assert!(
            matches!(e, impact_map::rapier::RapierError::RobotBase(_)),
            "{e}"
        );
        assert!(e.to_string().contains(&sc.robot.name), "{e}");
    }
    assert_eq!(w.robot_count(), 1);
}
