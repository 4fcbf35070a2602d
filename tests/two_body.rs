//! The two-body impact map (`predictor::two_body`): momentum exchange against independent Jacobians,
//! the impact law on the relative velocity, the heavy-object and kinematic limits, a free–free
//! sphere pair against the textbook closed form, and bad objects.

mod common;

use impact_map::model::from_urdf_str;
use impact_map::predictor::{
    self, Contact, ContactObject, ContactPoint, FrictionLaw, InertiaVariant, Outcome, PredictError,
    PredictorData, PredictorSettings,
};
use impact_map::{Model, assets, dynamics};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Unit, Vector3};
use std::path::Path;

/// A free box of 2 kg, 0.2 × 0.1 × 0.3 m, turned about an oblique axis, whose centre lies 0.12 m
/// below and 0.03 m beside the contact point (so the lever has a tangential part).
fn free_box(p: &Vector3<f64>) -> ContactObject {
    let (m, a, b, c) = (2.0, 0.2, 0.1, 0.3);
    let body = Matrix3::from_diagonal(&Vector3::new(
        m * (b * b + c * c) / 12.0,
        m * (a * a + c * c) / 12.0,
        m * (a * a + b * b) / 12.0,
    ));
    let r = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 2.0, 0.5)), 0.7);
    let inertia = r.matrix() * body * r.matrix().transpose();
    ContactObject::at_rest(m, inertia, p + Vector3::new(0.03, -0.01, -0.12))
        .moving(Vector3::new(0.05, -0.02, 0.1), Vector3::new(0.3, -0.2, 0.4))
}

/// Random Panda states whose sphere moves down faster than 5 cm/s.
fn panda_states(n: usize, seed: u64) -> Vec<(DVector<f64>, DVector<f64>)> {
    common::approaching_panda_states(n, seed, 0.05)
}

/// The robot's generalised impulse `M_θ Δq̇` equals `Jᵀ Λ` with `J` from `dynamics::point_jacobian`,
/// the object receives `−Λ` at the contact point (`m Δv = −Λ`, `I Δω = −r × Λ`), and the relative
/// normal velocity obeys the restitution law; frictionless, the paper's sliding and Coulomb's law.
#[test]
fn momentum_is_exchanged_and_the_impact_law_holds_on_the_relative_velocity() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let normal = Unit::new_normalize(Vector3::new(0.2, -0.1, 1.0));
    let contact = Contact::end_effector(&robot, normal);
    let mut worst = [0.0f64; 4];
    let mut checked = 0;
    for (k, (q, qd)) in panda_states(200, 11).into_iter().enumerate() {
        let settings = PredictorSettings {
            inertia: [
                InertiaVariant::Link,
                InertiaVariant::MotorRho,
                InertiaVariant::MotorTheta,
            ][k % 3],
            mu: [0.0, 0.3, 0.8][k % 3],
            restitution: [0.0, 0.5][k % 2],
            friction_law: [FrictionLaw::PaperSliding, FrictionLaw::Coulomb][(k / 3) % 2],
            ..Default::default()
        };
        // where the sphere touches, for the object's place
        let p0 = predictor::predict(model, &mut data, &q, &qd, &contact, &settings)
            .unwrap()
            .contact_point;
        let object = free_box(&p0);
        let p = match predictor::predict_two_body(
            model, &mut data, &q, &qd, &contact, &object, &settings,
        ) {
            Ok(p) => p.clone(),
            Err(PredictError::FrictionFlipsDelassus { .. }) => continue,
            Err(e) => panic!("state {k}: {e}"),
        };
        if p.outcome != Outcome::Impact {
            continue;
        }
        checked += 1;
        let lambda = normal.into_inner() * p.impulse_normal + p.impulse_tangential;
        // the robot: M_θ Δq̇ = Jᵀ Λ with an independent Jacobian and mass matrix
        let mut d = dynamics::Data::new(model);
        dynamics::forward_kinematics(model, &mut d, &q).unwrap();
        let mut jac = DMatrix::zeros(6, 7);
        let body = model.frames()[robot.contact.frame].body;
        dynamics::point_jacobian(model, &d, body, &p.contact_point, &mut jac);
        let jl = jac.rows(0, 3).into_owned();
        let mut m = dynamics::crba(model, &mut d, &q).unwrap().clone();
        let b = match settings.inertia {
            InertiaVariant::Link => DVector::zeros(7),
            InertiaVariant::MotorRho => robot.actuators.b_rho(),
            InertiaVariant::MotorTheta => robot.actuators.b_theta(),
        };
        for i in 0..7 {
            m[(i, i)] += b[i];
        }
        let generalised = &m * (&p.qdot_plus - &qd);
        let jt_lambda = jl.transpose() * lambda;
        worst[0] = worst[0].max((&generalised - &jt_lambda).norm() / jt_lambda.norm());
        // the object: m Δv = −Λ, I Δω = −r × Λ
        let o = p.object.expect("an object's twist");
        let r = p.contact_point - object.com;
        let dv = object.mass * (o.linear_velocity_plus - object.linear_velocity) + lambda;
        let dw =
            object.inertia * (o.angular_velocity_plus - object.angular_velocity) + r.cross(&lambda);
        worst[1] = worst[1].max(dv.norm().max(dw.norm()) / lambda.norm());
        // relative velocity after, from the independent Jacobian and the object's twist
        let v_robot = &jl * &p.qdot_plus;
        let v_obj = o.linear_velocity_plus + o.angular_velocity_plus.cross(&r);
        let rel = Vector3::new(v_robot[0], v_robot[1], v_robot[2]) - v_obj;
        worst[2] = worst[2].max((rel - p.contact_velocity_plus).norm());
        let vn_minus = normal.dot(&p.contact_velocity_minus);
        worst[3] = worst[3]
            .max((normal.dot(&rel) + settings.restitution * vn_minus).abs() / vn_minus.abs());
    }
    assert!(checked > 150, "only {checked} impacts checked");
    // measured: 4.2e-15, 1.5e-16, 4.6e-16 m/s, 8.6e-16; bounds about 3× those
    assert!(
        worst[0] < 1.3e-14,
        "robot impulse vs J^T Lambda: {:e}",
        worst[0]
    );
    assert!(worst[1] < 5e-16, "object impulse: {:e}", worst[1]);
    assert!(
        worst[2] < 1.5e-15,
        "relative contact velocity: {:e}",
        worst[2]
    );
    assert!(
        worst[3] < 3e-15,
        "impact law on the relative velocity: {:e}",
        worst[3]
    );
}

/// Frictionless and with e ≤ 1, the stacked system's kinetic energy never rises.
#[test]
fn frictionless_two_body_impacts_do_not_create_energy() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    for (k, (q, qd)) in panda_states(100, 5).into_iter().enumerate() {
        let s = PredictorSettings {
            restitution: [0.0, 0.3, 1.0][k % 3],
            ..Default::default()
        };
        let p0 = predictor::predict(model, &mut data, &q, &qd, &contact, &s)
            .unwrap()
            .contact_point;
        let object = free_box(&p0);
        let p = predictor::predict_two_body(model, &mut data, &q, &qd, &contact, &object, &s)
            .unwrap()
            .clone();
        let o = p.object.unwrap();
        let energy = |qd: &DVector<f64>, v: &Vector3<f64>, w: &Vector3<f64>| {
            0.5 * (qd.transpose() * &p.mass_matrix * qd)[0]
                + 0.5 * object.mass * v.norm_squared()
                + 0.5 * w.dot(&(object.inertia * w))
        };
        let before = energy(&qd, &object.linear_velocity, &object.angular_velocity);
        let after = energy(
            &p.qdot_plus,
            &o.linear_velocity_plus,
            &o.angular_velocity_plus,
        );
        assert!(
            after <= before * (1.0 + 1e-12),
            "state {k}: {before} -> {after} J"
        );
        if s.restitution == 1.0 {
            assert!(
                (after - before).abs() <= 1e-12 * before,
                "elastic: {before} -> {after}"
            );
        }
    }
}

/// A kinematic body at rest gives the one-body map's bits; a free object a million million times
/// heavier than the arm gives it to 1e-11 (the limit `W_o → 0`).
#[test]
fn an_infinitely_heavy_object_is_the_fixed_surface_map() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector(&robot, Unit::new_normalize(Vector3::new(0.1, 0.2, 1.0)));
    let mut worst = 0.0f64;
    for (k, (q, qd)) in panda_states(60, 3).into_iter().enumerate() {
        let s = PredictorSettings {
            mu: [0.0, 0.3][k % 2],
            friction_law: [FrictionLaw::PaperSliding, FrictionLaw::Coulomb][(k / 2) % 2],
            ..Default::default()
        };
        let fixed = predictor::predict(model, &mut data, &q, &qd, &contact, &s)
            .unwrap()
            .clone();
        let c = fixed.contact_point - Vector3::new(0.0, 0.0, 0.1);
        let still = ContactObject::kinematic(c, Vector3::zeros(), Vector3::zeros());
        let k_at_rest =
            predictor::predict_two_body(model, &mut data, &q, &qd, &contact, &still, &s)
                .unwrap()
                .clone();
        assert_eq!(k_at_rest.qdot_plus, fixed.qdot_plus, "state {k}");
        assert_eq!(k_at_rest.impulse_normal, fixed.impulse_normal);
        let o = k_at_rest.object.unwrap();
        assert_eq!(o.linear_velocity_plus, Vector3::zeros());
        let heavy = ContactObject::at_rest(1e12, Matrix3::identity() * 1e12, c);
        let h =
            predictor::predict_two_body(model, &mut data, &q, &qd, &contact, &heavy, &s).unwrap();
        worst = worst.max((&h.qdot_plus - &fixed.qdot_plus).norm() / fixed.qdot_plus.norm());
    }
    // measured 1.1e-11: the arm's effective mass (a few kg) over the object's 1e12 kg
    assert!(worst < 3.5e-11, "heavy-object limit: {worst:e}");
}

/// A kinematic surface moving with velocity `w` gives the one-body map in the surface's frame:
/// the robot's velocity relative to `w`, mapped, plus `w`, for a translating robot (the point mass).
#[test]
fn a_moving_kinematic_body_is_the_map_in_its_frame() {
    let (model, mut data, contact) = free_sphere_robot(1.5);
    let s = PredictorSettings {
        inertia: ISOTROPIC,
        mu: 0.4,
        restitution: 0.3,
        ..Default::default()
    };
    let q = DVector::zeros(3);
    let w = Vector3::new(0.2, -0.1, 0.3);
    let qd = DVector::from_vec(vec![0.5, 0.1, -0.6]);
    let moving = ContactObject::kinematic(Vector3::new(0.0, 0.0, -1.0), w, Vector3::zeros());
    let a = predictor::predict_two_body(&model, &mut data, &q, &qd, &contact, &moving, &s)
        .unwrap()
        .qdot_plus
        .clone();
    let rel = DVector::from_vec(vec![qd[0] - w.x, qd[1] - w.y, qd[2] - w.z]);
    let b = predictor::predict(&model, &mut data, &q, &rel, &contact, &s)
        .unwrap()
        .qdot_plus
        .clone();
    let b = b + DVector::from_vec(vec![w.x, w.y, w.z]);
    assert!((a - b).norm() < 1e-15);
}

/// Three prismatic joints x → y → z carrying 0.1, 0.1 and `mass − 0.2` kg: `M = diag(mass,
/// mass − 0.1, mass − 0.2)`, and with `B_ρ = (0, 0.1, 0.2)` kg the variant `M + B_ρ` is `mass · 𝟙₃`: a
/// translating ball (the loader refuses massless links, so the isotropy comes from `B_ρ`).
fn free_sphere_robot(mass: f64) -> (Model, PredictorData, Contact) {
    let urdf = format!(
        r#"<robot name="ball">
  <link name="world"/>
  <link name="cx"><inertial><mass value="0.1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <link name="cy"><inertial><mass value="0.1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <link name="ball"><inertial><mass value="{}"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <joint name="x" type="prismatic"><parent link="world"/><child link="cx"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="y" type="prismatic"><parent link="cx"/><child link="cy"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="z" type="prismatic"><parent link="cy"/><child link="ball"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#,
        mass - 0.2
    );
    let model = from_urdf_str(&urdf, Path::new("ball.urdf")).unwrap();
    let b_rho = DVector::from_vec(vec![0.0, 0.1, 0.2]);
    let data = PredictorData::with_motor_inertias(&model, b_rho, DVector::zeros(3)).unwrap();
    let contact = Contact {
        point: ContactPoint::Frame(model.frame_index("ball").unwrap()),
        normal: Vector3::z_axis(),
    };
    (model, data, contact)
}

/// `M + B_ρ` of [`free_sphere_robot`]: the isotropic variant.
const ISOTROPIC: InertiaVariant = InertiaVariant::MotorRho;

/// Two free spheres, textbook closed form (e.g. Brach, *Mechanical Impact Dynamics*, ch. 3): a
/// translating ball of mass m₁ (the robot) strikes a free solid ball of mass m₂ and radius R₂ whose
/// centre lies `R₂` behind the contact along `−n`. The normal impulse is
/// `Λ_N = −(1 + e) m₁m₂/(m₁ + m₂) v_n`, friction-independent for spheres (the lever is along `n`);
/// sliding friction `Λ_T = −μ Λ_N u` spins the struck ball by `Δω = −(5 / (2 m₂ R₂)) n × Λ_T`.
#[test]
fn a_free_sphere_pair_matches_the_textbook_closed_form() {
    let (m1, m2, r2) = (1.5, 0.4, 0.05);
    let (model, mut data, mut contact) = free_sphere_robot(m1);
    let q = DVector::zeros(3);
    for (k, (normal, v1, v2, w2, mu, e)) in [
        (
            Vector3::z(),
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 0.0],
            [0.0; 3],
            0.0,
            0.0,
        ),
        (
            Vector3::z(),
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 0.0],
            [0.0; 3],
            0.0,
            1.0,
        ),
        (
            Vector3::new(0.3, 0.4, 1.0),
            [0.4, -0.2, -0.9],
            [0.1, 0.0, 0.2],
            [0.0; 3],
            0.0,
            0.6,
        ),
        (
            Vector3::new(-0.2, 0.1, 1.0),
            [0.8, 0.3, -0.7],
            [0.0, 0.1, 0.0],
            [1.0, -2.0, 0.5],
            0.2,
            0.0,
        ),
        (
            Vector3::new(0.0, 1.0, 0.3),
            [0.2, -1.0, 0.1],
            [0.0; 3],
            [0.0, 0.0, 3.0],
            0.3,
            0.4,
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let n = Unit::new_normalize(normal);
        contact.normal = n;
        let (v1, v2, w2) = (Vector3::from(v1), Vector3::from(v2), Vector3::from(w2));
        let ball = ContactObject::solid_ball(m2, r2, -n.into_inner() * r2).moving(v2, w2);
        let s = PredictorSettings {
            inertia: ISOTROPIC,
            mu,
            restitution: e,
            tangential_speed_threshold: 0.0,
            ..Default::default()
        };
        let qd = DVector::from_vec(vec![v1.x, v1.y, v1.z]);
        let p = predictor::predict_two_body(&model, &mut data, &q, &qd, &contact, &ball, &s)
            .unwrap()
            .clone();
        // closed form
        let rarm = n.into_inner() * r2;
        let rel = v1 - (v2 + w2.cross(&rarm));
        let vn = n.dot(&rel);
        let vt = rel - n.into_inner() * vn;
        let u = if mu > 0.0 {
            vt / vt.norm()
        } else {
            Vector3::zeros()
        };
        let ln = -(1.0 + e) * m1 * m2 / (m1 + m2) * vn;
        let lambda = n.into_inner() * ln - u * (mu * ln);
        let v1p = v1 + lambda / m1;
        let v2p = v2 - lambda / m2;
        let w2p = w2 - rarm.cross(&lambda) * (5.0 / (2.0 * m2 * r2 * r2));
        let o = p.object.unwrap();
        let err = [
            (p.impulse_normal - ln).abs() / ln,
            (Vector3::new(p.qdot_plus[0], p.qdot_plus[1], p.qdot_plus[2]) - v1p).norm(),
            (o.linear_velocity_plus - v2p).norm(),
            (o.angular_velocity_plus - w2p).norm() * r2,
        ];
        let e_max = err.iter().cloned().fold(0.0, f64::max);
        // measured at most 2.7e-16 over the cases
        assert!(e_max < 1e-15, "case {k}: {err:?}");
    }
}

/// Objects with an impossible field are errors naming the field.
#[test]
fn bad_objects_are_errors_naming_the_field() {
    let (model, mut data, contact) = free_sphere_robot(1.0);
    let q = DVector::zeros(3);
    let qd = DVector::from_vec(vec![0.0, 0.0, -1.0]);
    let s = PredictorSettings {
        inertia: ISOTROPIC,
        ..Default::default()
    };
    let ok = ContactObject::solid_ball(1.0, 0.1, Vector3::new(0.0, 0.0, -0.1));
    let mut not_pd = ok;
    not_pd.inertia[(2, 2)] = -1.0;
    let mut asym = ok;
    asym.inertia[(0, 1)] = 0.01;
    for (obj, field) in [
        (ContactObject { mass: 0.0, ..ok }, "mass"),
        (
            ContactObject {
                mass: f64::NAN,
                ..ok
            },
            "mass",
        ),
        (ContactObject { mass: -1.0, ..ok }, "mass"),
        (not_pd, "inertia"),
        (asym, "inertia"),
        (
            ContactObject {
                inertia: Matrix3::zeros(),
                ..ok
            },
            "inertia",
        ),
        (
            ContactObject {
                com: Vector3::new(f64::INFINITY, 0.0, 0.0),
                ..ok
            },
            "com",
        ),
        (
            ok.moving(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros()),
            "linear_velocity",
        ),
        (
            ok.moving(Vector3::zeros(), Vector3::new(0.0, 1e308, f64::NAN)),
            "angular_velocity",
        ),
    ] {
        match predictor::predict_two_body(&model, &mut data, &q, &qd, &contact, &obj, &s) {
            Err(PredictError::BadObject { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    // extreme but finite objects give finite answers or an error, never inf or NaN
    for (mass, speed, spin) in [
        (1e-300, 1e308, 0.0),
        (1e300, -1e308, 1e308),
        (1e-300, 1.0, 1e300),
    ] {
        let o = ok.moving(
            Vector3::new(0.0, speed, speed),
            Vector3::new(spin, 0.0, 0.0),
        );
        let o = ContactObject {
            mass,
            inertia: ok.inertia * mass,
            ..o
        };
        if let Ok(p) = predictor::predict_two_body(&model, &mut data, &q, &qd, &contact, &o, &s) {
            let t = p.object.unwrap();
            assert!(p.qdot_plus.iter().all(|x| x.is_finite()), "{mass} {speed}");
            assert!(t.linear_velocity_plus.iter().all(|x| x.is_finite()));
            assert!(t.angular_velocity_plus.iter().all(|x| x.is_finite()));
            assert!(p.contact_velocity_plus.iter().all(|x| x.is_finite()));
        }
    }
}

/// The multi-contact map with objects: one contact on an object gives `predict_two_body`'s answer;
/// two contacts on one free object (the sphere and a point of the forearm) exchange momentum with it
/// and every active contact meets the restitution law on its relative velocity, a released one
/// separates.
#[test]
fn multi_contact_on_one_object_conserves_momentum_and_meets_complementarity() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let sphere = Contact::end_effector(&robot, Unit::new_normalize(Vector3::new(0.1, 0.0, 1.0)));
    let forearm = Contact {
        point: ContactPoint::BodyPoint {
            body: 4,
            point: Vector3::new(0.0, 0.05, 0.1),
        },
        normal: Unit::new_normalize(Vector3::new(0.0, 0.3, 1.0)),
    };
    let (mut single, mut worst, mut both_active) = (0.0f64, [0.0f64; 3], 0);
    for (k, (q, qd)) in panda_states(80, 21).into_iter().enumerate() {
        let s = PredictorSettings {
            mu: [0.0, 0.3][k % 2],
            restitution: [0.0, 0.4][(k / 2) % 2],
            ..Default::default()
        };
        let p0 = predictor::predict(model, &mut data, &q, &qd, &sphere, &s)
            .unwrap()
            .contact_point;
        let object = free_box(&p0);
        let one = predictor::predict_two_body(model, &mut data, &q, &qd, &sphere, &object, &s)
            .unwrap()
            .clone();
        let multi = predictor::predict_multi_with_objects(
            model,
            &mut data,
            &q,
            &qd,
            &[sphere],
            &[object],
            &[Some(0)],
            &s,
        )
        .unwrap();
        single = single.max((&multi.qdot_plus - &one.qdot_plus).norm() / one.qdot_plus.norm());
        let o = one.object.unwrap();
        single = single.max(
            (multi.objects[0].linear_velocity_plus - o.linear_velocity_plus).norm()
                / o.linear_velocity_plus.norm(),
        );
        // two contacts on the same object
        let contacts = [sphere, forearm];
        let p = match predictor::predict_multi_with_objects(
            model,
            &mut data,
            &q,
            &qd,
            &contacts,
            &[object],
            &[Some(0), Some(0)],
            &s,
        ) {
            Ok(p) => p,
            Err(PredictError::FrictionFlipsDelassus { .. }) => continue,
            Err(e) => panic!("state {k}: {e}"),
        };
        let mut d = dynamics::Data::new(model);
        dynamics::forward_kinematics(model, &mut d, &q).unwrap();
        let mut m = dynamics::crba(model, &mut d, &q).unwrap().clone();
        let b = robot.actuators.b_theta();
        for i in 0..7 {
            m[(i, i)] += b[i];
        }
        let mut jt_lambda = DVector::zeros(7);
        let (mut total, mut moment) = (Vector3::zeros(), Vector3::zeros());
        for (c, contact) in contacts.iter().enumerate() {
            let body = match contact.point {
                ContactPoint::BodyPoint { body, .. } => body,
                _ => model.frames()[robot.contact.frame].body.unwrap(),
            };
            let mut jac = DMatrix::zeros(6, 7);
            dynamics::point_jacobian(model, &d, Some(body), &p.contact_points[c], &mut jac);
            let lambda =
                contact.normal.into_inner() * p.impulses_normal[c] + p.impulses_tangential[c];
            jt_lambda += jac.rows(0, 3).transpose() * lambda;
            total += lambda;
            moment += (p.contact_points[c] - object.com).cross(&lambda);
            let vn_minus = contact.normal.dot(&p.contact_velocities_minus[c]);
            let vn_plus = contact.normal.dot(&p.contact_velocities_plus[c]);
            if p.active[c] {
                worst[2] = worst[2].max((vn_plus + s.restitution * vn_minus).abs());
            } else {
                assert!(
                    vn_plus >= -1e-12,
                    "state {k}: released contact {c} approaches: {vn_plus}"
                );
            }
        }
        both_active += usize::from(p.active.iter().all(|&a| a));
        let scale = total.norm().max(1e-12);
        worst[0] = worst[0].max((&m * (&p.qdot_plus - &qd) - &jt_lambda).norm() / scale);
        let ob = &p.objects[0];
        let dv = object.mass * (ob.linear_velocity_plus - object.linear_velocity) + total;
        let dw = object.inertia * (ob.angular_velocity_plus - object.angular_velocity) + moment;
        worst[1] = worst[1].max(dv.norm().max(dw.norm()) / scale);
    }
    // measured: 8.3e-16 (one contact); 9.6e-16, 2.1e-16, 3.3e-16 m/s (two); both active in 39 of
    // 80 states; bounds about 3× those
    assert!(single < 2.5e-15, "one contact: {single:e}");
    assert!(
        worst[0] < 3e-15,
        "robot impulse vs sum J^T Lambda: {:e}",
        worst[0]
    );
    assert!(worst[1] < 6.5e-16, "object impulse: {:e}", worst[1]);
    assert!(worst[2] < 1e-15, "restitution law: {:e}", worst[2]);
    assert!(
        both_active > 20,
        "both contacts active in only {both_active} states"
    );
}

/// A point partner with a free object's inverse inertia at the contact, `W_o = m⁻¹ 𝟙₃ − [r]× I⁻¹
/// [r]×`, and its point velocity gives `predict_two_body`'s answer (the two-robot map's partner is
/// the same algebra), with the partner point's velocity after the object's.
#[test]
fn a_point_partner_with_an_objects_inverse_inertia_is_the_two_body_map() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector(&robot, Unit::new_normalize(Vector3::new(0.1, -0.2, 1.0)));
    let mut worst = 0.0f64;
    for (k, (q, qd)) in panda_states(60, 8).into_iter().enumerate() {
        let s = PredictorSettings {
            mu: [0.0, 0.4][k % 2],
            friction_law: [FrictionLaw::PaperSliding, FrictionLaw::Coulomb][(k / 2) % 2],
            ..Default::default()
        };
        let p0 = predictor::predict(model, &mut data, &q, &qd, &contact, &s)
            .unwrap()
            .contact_point;
        let object = free_box(&p0);
        let two = predictor::predict_two_body(model, &mut data, &q, &qd, &contact, &object, &s)
            .unwrap()
            .clone();
        let r = two.contact_point - object.com;
        let rx = r.cross_matrix();
        let w_o =
            Matrix3::identity() / object.mass - rx * object.inertia.try_inverse().unwrap() * rx;
        let partner = predictor::PointPartner {
            inverse_inertia: w_o,
            point_velocity: object.linear_velocity + object.angular_velocity.cross(&r),
        };
        let pt =
            predictor::predict_against_point(model, &mut data, &q, &qd, &contact, &partner, &s)
                .unwrap();
        let scale = two.qdot_plus.norm();
        worst = worst.max((&pt.qdot_plus - &two.qdot_plus).norm() / scale);
        let (a, b) = (pt.object.unwrap(), two.object.unwrap());
        worst = worst.max((a.point_velocity_plus - b.point_velocity_plus).norm());
    }
    // measured 1.9e-16 (W_o rounded another way); bound about 3×
    assert!(worst < 6e-16, "{worst:e}");
}
