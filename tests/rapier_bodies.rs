//! User bodies in the Rapier world (`src/rapier/bodies.rs`): a fixed box in the plate's place gives
//! the plate's prediction through the general link–body path, a floating ball struck head-on moves
//! off as the two-body map predicts, contacts end with an event, and bad bodies are refused.
#![cfg(feature = "rapier")]

use impact_map::assets;
use impact_map::rapier::{
    BodyContact, BodyContactEvent, BodyDesc, BodyKind, BodyMass, BodyShape, RapierError,
    RapierSettings, RapierWorld,
};
use nalgebra::{IsometryMatrix3, Matrix3, Point3, Translation3, Vector3};

/// `panda_type01`'s world with its plate moved 2 m down, out of the arm's reach.
fn world_without_plate() -> (impact_map::sim::Scenario, RapierWorld) {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    w.set_recording(false);
    let mut plate = sc.environment.plate.clone();
    plate.pose.translation.vector.z -= 2.0;
    w.set_plate(&plate).unwrap();
    (sc, w)
}

fn first_start(w: &mut RapierWorld, t_end: f64) -> BodyContact {
    let dt = 1.0 / w.settings().physics_hz;
    while w.time() < t_end {
        w.step().unwrap();
        for e in w.take_body_contacts() {
            if let BodyContactEvent::Started(c) = e {
                return *c;
            }
        }
    }
    panic!("no body contact before {t_end} s (dt {dt})");
}

/// The first plate report of `sc` in the Rapier world alone (its impact instant, ante-impact state
/// and predictions).
fn plate_report(sc: &impact_map::sim::Scenario) -> impact_map::rapier::ImpactReport {
    let mut w = RapierWorld::from_scenario(sc, RapierSettings::default()).unwrap();
    w.set_recording(false);
    w.run(0.45).unwrap();
    w.reports().first().cloned().expect("a plate report")
}

/// A fixed box with the plate's pose and size, the plate moved away: the link–body path finds the
/// same impact as the sphere–plate monitor (same period, link, normal) and predicts the same q̇⁺
/// for every variant, though the contact point is taken another way (Rapier's manifold point
/// on the sphere at the period's end, against the sphere's lowest point at its start).
#[test]
fn a_fixed_box_in_the_plates_place_gives_the_plates_prediction() {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let r = plate_report(&sc);

    let (_, mut w) = world_without_plate();
    let plate = sc.environment.plate.clone();
    let id = w
        .add_body(BodyDesc::new(
            "table",
            BodyKind::Fixed,
            BodyShape::Cuboid {
                half_extents: plate.half_extents,
            },
            plate.pose,
        ))
        .unwrap();
    let c = first_start(&mut w, 0.45);
    assert_eq!(c.body, id);
    let sphere_link = sc.robot.model.frames()[sc.robot.contact.frame]
        .body
        .unwrap();
    assert_eq!(c.link, sphere_link);
    assert!((c.time - r.time).abs() < 1e-12, "{} vs {}", c.time, r.time);
    assert!((c.normal - Vector3::from(r.normal)).norm() < 1e-12);
    assert_eq!(c.qdot_minus, r.qdot_minus);
    let pred = c.predicted_qdot_plus.expect("an impact");
    let mut worst = 0.0f64;
    for (v, p) in pred.iter() {
        let plate_p = &r.predicted_qdot_plus[v];
        let jump: f64 = plate_p
            .iter()
            .zip(&r.qdot_minus)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let d: f64 = p
            .iter()
            .zip(plate_p)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        worst = worst.max(d / jump);
    }
    eprintln!("fixed box vs plate: largest relative difference of the jump {worst:e}");
    // measured 1.7e-15: the same impact to rounding (the contact point is found another way);
    // bound about 3×
    assert!(worst < 5e-15, "{worst:e}");
    assert!(c.predicted_object.is_none() && c.simulated_object_velocity_plus.is_none());
    // and the fitted report (100 ms later) is the plate's, naming the box
    w.run(0.45).unwrap();
    let reports = w.take_reports();
    assert_eq!(reports.len(), 1, "{reports:?}");
    let b = &reports[0];
    assert_eq!((b.body, b.link), (Some(id), sphere_link));
    assert_eq!((r.body, r.link), (None, sphere_link));
    let gross: f64 = b
        .simulated_qdot_plus
        .iter()
        .zip(&r.simulated_qdot_plus)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // measured: 0 (the same contact in Rapier against a body as against the plate, bit for bit)
    assert_eq!(gross, 0.0, "gross q-dot+ box vs plate");
    assert!(b.predicted_object_linear_velocity_plus.is_none());
}

/// A floating ball (gravity scale 0) placed head-on in the sphere's path, the plate moved away. The
/// ball's velocity is compared with the two-body map's twice, each against the variant that the
/// physics of that instant calls for (chosen before measuring):
/// * after the contact's first period, with `M`: within a period Rapier's links respond through
///   their own inertia, the motors sitting behind the joint springs. Rapier's soft contact spreads
///   the impulse over two periods, so the first period's velocity falls a little short;
/// * at separation (the contact lasts about 3 ms), with `M + B_θ`: by then the springs have passed
///   the motors' momentum on, as the paper's refined map assumes.
#[test]
fn a_struck_free_ball_moves_off_as_the_two_body_map_predicts() {
    // where and how fast the sphere meets the plate in the unmodified scenario
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let r = plate_report(&sc);
    let robot = &sc.robot;
    let model = &robot.model;
    let mut d = impact_map::dynamics::Data::new(model);
    let q = nalgebra::DVector::from_vec(r.q.clone());
    let qd = nalgebra::DVector::from_vec(r.qdot_minus.clone());
    impact_map::dynamics::forward_kinematics(model, &mut d, &q).unwrap();
    let rs = robot.contact.radius;
    let centre = impact_map::contact::sphere_centre_at(model, &d, robot.contact.frame, rs);
    let body = model.frames()[robot.contact.frame].body;
    let mut jac = nalgebra::DMatrix::zeros(6, model.nv());
    impact_map::dynamics::point_jacobian(model, &d, body, &centre, &mut jac);
    let v = jac.rows(0, 3) * &qd;
    let v = Vector3::new(v[0], v[1], v[2]);
    let dir = v.normalize();
    // the ball 5 mm further along the path than touching: struck a little before the plate instant
    let (mass, radius) = (0.3, 0.03);
    let ball_centre = centre + dir * (rs + radius - 0.005);

    let (_, mut w) = world_without_plate();
    let mut desc = BodyDesc::new(
        "ball",
        BodyKind::Dynamic(BodyMass::Given {
            mass,
            com: Vector3::zeros(),
            inertia: Matrix3::identity() * (0.4 * mass * radius * radius),
        }),
        BodyShape::Ball { radius },
        IsometryMatrix3::from_parts(Translation3::from(ball_centre), Default::default()),
    );
    desc.gravity_scale = 0.0;
    let id = w.add_body(desc).unwrap();
    let c = first_start(&mut w, 0.45);
    assert_eq!(c.body, id);
    let predicted = c.predicted_object.expect("a two-body prediction");
    let (first_v, _) = c.simulated_object_velocity_plus.unwrap();
    let rel = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() / b.norm();
    let first = rel(first_v, predicted.link.linear_velocity_plus);
    // pushed away from the sphere, along minus the normal out of the ball (Coulomb's law sticks:
    // the slip at a head-on contact is small)
    let away = -c.normal;
    assert!(predicted.theta.linear_velocity_plus.normalize().dot(&away) > 0.999);
    assert!(first_v.normalize().dot(&away) > 0.999);
    let mut ended = None;
    while w.time() < 0.6 && ended.is_none() {
        w.step().unwrap();
        for e in w.take_body_contacts() {
            if let BodyContactEvent::Ended {
                body,
                object_velocity,
                ..
            } = e
            {
                assert_eq!(body, id);
                ended = object_velocity;
            }
        }
    }
    let (v_end, _) = ended.expect("the contact ends");
    // the report, once its fit window has passed, carries the same velocities
    w.run(0.5).unwrap();
    let report = w
        .take_reports()
        .into_iter()
        .find(|r| r.body == Some(id))
        .expect("a report on the ball");
    assert_eq!(
        report.simulated_object_linear_velocity_plus,
        Some([v_end.x, v_end.y, v_end.z])
    );
    let pv = predicted.theta.linear_velocity_plus;
    assert_eq!(
        report.predicted_object_linear_velocity_plus.unwrap().theta,
        [pv.x, pv.y, pv.z]
    );
    let at_separation = predicted.map(|_, p| rel(v_end, p.linear_velocity_plus));
    eprintln!(
        "ball: first period against M {first:e}; at separation (t = {} s) against M {:e}, M + B_rho {:e}, M + B_theta {:e}",
        w.time(),
        at_separation.link,
        at_separation.rho,
        at_separation.theta
    );
    // measured: 1.8e-2 and 6.0e-3 (M + B_theta; M is off by 2.7e-2); bounds about 3× those
    assert!(first < 5.5e-2, "first period against M: {first:e}");
    assert!(
        at_separation.theta < 1.8e-2,
        "separation: {at_separation:?}"
    );
    let state = w.body_state(id).unwrap();
    assert!(state.pose.translation.vector.iter().all(|x| x.is_finite()));
}

/// Bad bodies are refused with the body's name and the field, and leave the world unchanged.
#[test]
fn bad_bodies_are_refused_naming_the_field() {
    let (_, mut w) = world_without_plate();
    let at = IsometryMatrix3::identity();
    let ball = |r| BodyShape::Ball { radius: r };
    let cases: Vec<(BodyDesc, &str)> = vec![
        (BodyDesc::new("a", BodyKind::Fixed, ball(0.0), at), "shape"),
        (
            BodyDesc::new("b", BodyKind::Fixed, ball(f64::NAN), at),
            "shape",
        ),
        (
            BodyDesc::new(
                "c",
                BodyKind::Dynamic(BodyMass::Density(-1.0)),
                ball(0.1),
                at,
            ),
            "mass",
        ),
        (
            BodyDesc::new(
                "d",
                BodyKind::Dynamic(BodyMass::Given {
                    mass: 1.0,
                    com: Vector3::zeros(),
                    inertia: -Matrix3::identity(),
                }),
                ball(0.1),
                at,
            ),
            "mass",
        ),
        (
            BodyDesc::new(
                "e",
                BodyKind::Dynamic(BodyMass::Density(1000.0)),
                BodyShape::HalfSpace {
                    normal: Vector3::z(),
                },
                at,
            ),
            "kind",
        ),
        (
            BodyDesc::new(
                "f",
                BodyKind::Fixed,
                BodyShape::TriMesh {
                    vertices: vec![Point3::origin(); 2],
                    indices: vec![[0, 1, 2]],
                },
                at,
            ),
            "shape",
        ),
        (
            BodyDesc {
                friction: -0.1,
                ..BodyDesc::new("g", BodyKind::Fixed, ball(0.1), at)
            },
            "friction",
        ),
        (
            BodyDesc::new(
                "h",
                BodyKind::Fixed,
                ball(0.1),
                IsometryMatrix3::from_parts(
                    Translation3::new(f64::INFINITY, 0.0, 0.0),
                    Default::default(),
                ),
            ),
            "pose",
        ),
    ];
    for (desc, field) in cases {
        let name = desc.name.clone();
        match w.add_body(desc) {
            Err(RapierError::Body { body, field: f, .. }) => {
                assert_eq!((body.as_str(), f), (name.as_str(), field));
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    assert_eq!(w.body_count(), 0);
    // a good one after the bad ones
    let id = w
        .add_body(BodyDesc::new("ok", BodyKind::Fixed, ball(0.1), at))
        .unwrap();
    assert_eq!(id.0, 0);
    let msg = w
        .add_body(BodyDesc::new("zero", BodyKind::Fixed, ball(0.0), at))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("'zero'") && msg.contains("radius"), "{msg}");
    // removal keeps the other ids
    let second = w
        .add_body(BodyDesc::new("second", BodyKind::Fixed, ball(0.1), at))
        .unwrap();
    w.remove_body(id).unwrap();
    assert_eq!(w.body_count(), 1);
    assert!(w.body_state(id).is_none() && w.body_state(second).is_some());
    assert!(matches!(
        w.remove_body(id),
        Err(RapierError::UnknownBody(0))
    ));
    w.step().unwrap();
}
