//! The refined impact map: physical invariants over random Panda states, reductions, hand-worked closed
//! forms (point mass, 2-DoF arm), the Coulomb sticking case, multi-contact, and the error outcomes.

mod common;

use common::Rng;
use impact_map::model::from_urdf_str;
use impact_map::predictor::{
    self, Contact, ContactPoint, FrictionLaw, FrictionMode, InertiaVariant, Outcome, PredictError,
    PredictorData, PredictorSettings,
};
use impact_map::{Model, assets, dynamics};
use nalgebra::{DMatrix, DVector, Unit, Vector3};
use std::path::Path;

/// Random approaching Panda states (the sphere's velocity has a downward component).
fn approaching_states(n: usize, seed: u64) -> Vec<(DVector<f64>, DVector<f64>)> {
    common::approaching_panda_states(n, seed, 1e-3)
}

#[test]
fn invariants_over_random_panda_states() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    let mut checked = 0;
    for (q, qd) in approaching_states(300, 11) {
        for &(mu, e) in &[(0.0, 0.0), (0.3, 0.0), (0.3, 0.5), (0.0, 1.0), (0.8, 0.2)] {
            for variant in InertiaVariant::ALL {
                let s = PredictorSettings {
                    inertia: variant,
                    mu,
                    restitution: e,
                    ..Default::default()
                };
                let p = match predictor::predict(model, &mut data, &q, &qd, &contact, &s) {
                    Ok(p) => p.clone(),
                    Err(PredictError::FrictionFlipsDelassus { .. }) if mu > 0.0 => continue,
                    Err(err) => panic!("{err}"),
                };
                assert_eq!(p.outcome, Outcome::Impact);
                let jn = &p.jacobian_normal;
                let vn_minus = (jn * &qd)[0];
                let vn_plus = (jn * &p.qdot_plus)[0];
                // J_N q̇⁺ = −e J_N q̇⁻
                assert!(
                    (vn_plus + e * vn_minus).abs() <= 1e-12 * vn_minus.abs(),
                    "vn+ {vn_plus} vs -e vn- {}",
                    -e * vn_minus
                );
                // M_θ (q̇⁺ − q̇⁻) = J̃ᵀ Λ_N
                let lhs = &p.mass_matrix * (&p.qdot_plus - &qd);
                let rhs = p.jacobian_tilde.transpose() * p.impulse_normal;
                assert!(
                    (&lhs - &rhs).abs().max() <= 1e-10 * (1.0 + rhs.abs().max()),
                    "impact equation residual {}",
                    (&lhs - &rhs).abs().max()
                );
                assert!(p.impulse_normal > 0.0);
                // the tangential impulse opposes u_T
                if p.friction_mode == FrictionMode::Sliding {
                    assert!(p.impulse_tangential.dot(&p.u_t) < 0.0);
                    assert!(
                        (p.impulse_tangential.norm() - mu * p.impulse_normal).abs()
                            < 1e-12 * p.impulse_normal
                    );
                    assert!((p.u_t.norm() - 1.0).abs() < 1e-12 && p.u_t.z.abs() < 1e-12);
                }
                // μ = 0, e ≤ 1: kinetic energy in the metric M_θ does not increase
                if mu == 0.0 {
                    let t = |v: &DVector<f64>| 0.5 * v.dot(&(&p.mass_matrix * v));
                    assert!(
                        t(&p.qdot_plus) <= t(&qd) * (1.0 + 1e-12),
                        "energy grew: {} -> {}",
                        t(&qd),
                        t(&p.qdot_plus)
                    );
                    if e == 1.0 {
                        assert!(
                            (t(&p.qdot_plus) - t(&qd)).abs() <= 1e-10 * t(&qd),
                            "e = 1 conserves energy"
                        );
                    }
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 4000, "only {checked} cases checked");
}

/// μ = 0 is the frictionless map of ref. [1], written out with an explicit inverse.
#[test]
fn zero_friction_is_the_frictionless_map() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    for (q, qd) in approaching_states(50, 12) {
        for variant in InertiaVariant::ALL {
            let s = PredictorSettings {
                inertia: variant,
                mu: 0.0,
                ..Default::default()
            };
            let p = predictor::predict(model, &mut data, &q, &qd, &contact, &s)
                .unwrap()
                .clone();
            let minv = p.mass_matrix.clone().try_inverse().unwrap();
            let jn = &p.jacobian_normal;
            let d = (jn * &minv * jn.transpose())[0];
            let expect = (DMatrix::identity(7, 7) - &minv * jn.transpose() * jn / d) * &qd;
            assert!((&expect - &p.qdot_plus).abs().max() < 1e-10);
            assert_eq!(p.friction_mode, FrictionMode::Frictionless);
        }
    }
}

/// With B_θ = 0 the `M + B_θ` variant equals the `M` variant.
#[test]
fn zero_b_theta_gives_the_link_variant() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data =
        PredictorData::with_motor_inertias(model, robot.actuators.b_rho(), DVector::zeros(7))
            .unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    for (q, qd) in approaching_states(30, 13) {
        let theta = PredictorSettings {
            inertia: InertiaVariant::MotorTheta,
            mu: 0.3,
            ..Default::default()
        };
        let link = PredictorSettings {
            inertia: InertiaVariant::Link,
            ..theta
        };
        let a = predictor::predict(model, &mut data, &q, &qd, &contact, &theta)
            .unwrap()
            .qdot_plus
            .clone();
        let b = predictor::predict(model, &mut data, &q, &qd, &contact, &link)
            .unwrap()
            .qdot_plus
            .clone();
        assert_eq!(a, b);
    }
}

/// Three prismatic joints x, y, z carrying masses: M = diag(m1+m2+m3, m2+m3, m3).
const POINT_MASS: &str = r#"<robot name="point_mass">
  <link name="world"/>
  <link name="cx"><inertial><mass value="1.0"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <link name="cy"><inertial><mass value="0.5"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <link name="ball"><inertial><mass value="2.0"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <joint name="x" type="prismatic"><parent link="world"/><child link="cx"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="y" type="prismatic"><parent link="cx"/><child link="cy"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="z" type="prismatic"><parent link="cy"/><child link="ball"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;

/// Point-mass inertias along x and z: M = diag(1 + 0.5 + 2, 0.5 + 2, 2).
const MX: f64 = 3.5;
const MZ: f64 = 2.0;

fn point_mass() -> (Model, PredictorData, Contact) {
    let model = from_urdf_str(POINT_MASS, Path::new("point_mass.urdf")).unwrap();
    let data =
        PredictorData::with_motor_inertias(&model, DVector::zeros(3), DVector::zeros(3)).unwrap();
    let contact = Contact {
        point: ContactPoint::Frame(model.frame_index("ball").unwrap()),
        normal: Vector3::z_axis(),
    };
    (model, data, contact)
}

#[test]
fn point_mass_oblique_sliding_closed_form() {
    let (model, mut data, contact) = point_mass();
    let (mx, mz) = (MX, MZ);
    let (vx, vz, mu) = (1.0, -0.8, 0.3);
    let q = DVector::zeros(3);
    let qd = DVector::from_vec(vec![vx, 0.0, vz]);
    let s = PredictorSettings {
        inertia: InertiaVariant::Link,
        mu,
        ..Default::default()
    };
    let p = predictor::predict(&model, &mut data, &q, &qd, &contact, &s).unwrap();
    // Λ_N = −m_z v_z; v_x⁺ = v_x − μ Λ_N / m_x; v_z⁺ = 0
    assert!((p.impulse_normal - (-mz * vz)).abs() < 1e-14);
    assert!((p.qdot_plus[0] - (vx + mu * vz * mz / mx)).abs() < 1e-14);
    assert!(p.qdot_plus[1].abs() < 1e-15 && p.qdot_plus[2].abs() < 1e-15);
    assert_eq!(p.friction_mode, FrictionMode::Sliding);
    assert!((p.impulse_tangential - Vector3::new(-mu * p.impulse_normal, 0.0, 0.0)).norm() < 1e-14);
}

#[test]
fn coulomb_returns_sticking_where_paper_sliding_reverses_the_slip() {
    let (model, mut data, contact) = point_mass();
    let (mx, mz) = (MX, MZ);
    // μ |v_z| m_z / m_x = 0.8 · 1.0 · 2 / 3.5 = 0.457 > v_x = 0.2: sliding would reverse the slip
    let (vx, vz, mu) = (0.2, -1.0, 0.8);
    let q = DVector::zeros(3);
    let qd = DVector::from_vec(vec![vx, 0.0, vz]);
    let paper = PredictorSettings {
        inertia: InertiaVariant::Link,
        mu,
        ..Default::default()
    };
    let p = predictor::predict(&model, &mut data, &q, &qd, &contact, &paper)
        .unwrap()
        .clone();
    assert_eq!(p.friction_mode, FrictionMode::Sliding);
    assert!(
        p.qdot_plus[0] < 0.0,
        "the paper's law reverses the slip: {}",
        p.qdot_plus[0]
    );
    assert!((p.qdot_plus[0] - (vx + mu * vz * mz / mx)).abs() < 1e-14);
    let coulomb = PredictorSettings {
        friction_law: FrictionLaw::Coulomb,
        ..paper
    };
    let c = predictor::predict(&model, &mut data, &q, &qd, &contact, &coulomb)
        .unwrap()
        .clone();
    assert_eq!(c.friction_mode, FrictionMode::Sticking);
    // sticking: v⁺ = 0, Λ_N = −m_z v_z, Λ_t = −m_x v_x inside the cone
    assert!(c.qdot_plus.abs().max() < 1e-14, "{}", c.qdot_plus);
    assert!((c.impulse_normal + mz * vz).abs() < 1e-13);
    assert!((c.impulse_tangential.x + mx * vx).abs() < 1e-13);
    // when sliding does not reverse, Coulomb equals the paper
    let qd2 = DVector::from_vec(vec![1.0, 0.0, -0.3]);
    let a = predictor::predict(&model, &mut data, &q, &qd2, &contact, &paper)
        .unwrap()
        .qdot_plus
        .clone();
    let b = predictor::predict(&model, &mut data, &q, &qd2, &contact, &coulomb)
        .unwrap()
        .clone();
    assert_eq!(b.friction_mode, FrictionMode::Sliding);
    assert_eq!(a, b.qdot_plus);
}

#[test]
fn slow_tangential_motion_drops_friction() {
    let (model, mut data, contact) = point_mass();
    let q = DVector::zeros(3);
    let qd = DVector::from_vec(vec![1e-5, 0.0, -0.5]);
    let s = PredictorSettings {
        inertia: InertiaVariant::Link,
        mu: 0.3,
        ..Default::default()
    };
    let p = predictor::predict(&model, &mut data, &q, &qd, &contact, &s).unwrap();
    assert_eq!(p.friction_mode, FrictionMode::NoTangentialMotion);
    assert_eq!(p.qdot_plus[0], 1e-5);
    assert_eq!(p.impulse_tangential, Vector3::zeros());
}

/// Planar 2R arm in the x-z plane (axes −y), link masses as point-like bodies with small inertia.
const TWO_R: &str = r#"<robot name="two_r">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.4 0 0"/><mass value="2.0"/><inertia ixx="1e-2" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="1e-2"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.3 0 0"/><mass value="1.5"/><inertia ixx="1e-2" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="1e-2"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 -1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 -1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.6 0 0"/></joint>
</robot>"#;

#[test]
fn two_dof_arm_closed_form() {
    let model = from_urdf_str(TWO_R, Path::new("two_r.urdf")).unwrap();
    let mut data = PredictorData::with_motor_inertias(
        &model,
        DVector::zeros(2),
        DVector::from_vec(vec![0.1, 0.05]),
    )
    .unwrap();
    let contact = Contact {
        point: ContactPoint::Frame(model.frame_index("tip").unwrap()),
        normal: Vector3::z_axis(),
    };
    let (m1, c1, i1, l1, m2, c2, i2, l2) = (2.0, 0.4, 0.02, 0.5, 1.5, 0.3, 0.01, 0.6);
    let (q1, q2) = (0.4_f64, -1.1_f64);
    let qd = DVector::from_vec(vec![-0.7, 0.3]);
    // M (Spong, Hutchinson & Vidyasagar, planar elbow manipulator) + B_θ
    let cos2 = q2.cos();
    let m11 = m1 * c1 * c1 + i1 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * cos2) + i2 + 0.1;
    let m12 = m2 * (c2 * c2 + l1 * c2 * cos2) + i2;
    let m22 = m2 * c2 * c2 + i2 + 0.05;
    // tip height z = l1 sin q1 + l2 sin(q1 + q2): J_N = (l1 cos q1 + l2 cos(q1+q2), l2 cos(q1+q2))
    let (a, b) = (l1 * q1.cos() + l2 * (q1 + q2).cos(), l2 * (q1 + q2).cos());
    let det = m11 * m22 - m12 * m12;
    let (y1, y2) = ((m22 * a - m12 * b) / det, (m11 * b - m12 * a) / det); // M⁻¹ J_Nᵀ
    let delta = a * y1 + b * y2;
    let vn = a * qd[0] + b * qd[1];
    assert!(vn < 0.0);
    let lam = -vn / delta;
    let expect = [qd[0] + y1 * lam, qd[1] + y2 * lam];
    let s = PredictorSettings {
        inertia: InertiaVariant::MotorTheta,
        ..Default::default()
    };
    let p = predictor::predict(
        &model,
        &mut data,
        &DVector::from_vec(vec![q1, q2]),
        &qd,
        &contact,
        &s,
    )
    .unwrap();
    assert!(
        (p.mass_matrix[(0, 0)] - m11).abs() < 1e-12
            && (p.mass_matrix[(0, 1)] - m12).abs() < 1e-12
            && (p.mass_matrix[(1, 1)] - m22).abs() < 1e-12
    );
    assert!(
        (p.qdot_plus[0] - expect[0]).abs() < 1e-12 && (p.qdot_plus[1] - expect[1]).abs() < 1e-12,
        "{} vs {expect:?}",
        p.qdot_plus
    );
    assert!((p.impulse_normal - lam).abs() < 1e-12);
}

#[test]
fn not_approaching_is_no_impact() {
    let robot = assets::panda().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    for (q, qd) in approaching_states(10, 14) {
        let up = -qd;
        let p = predictor::predict(
            &robot.model,
            &mut data,
            &q,
            &up,
            &contact,
            &PredictorSettings::default(),
        )
        .unwrap();
        assert_eq!(p.outcome, Outcome::NoImpact);
        assert_eq!(p.qdot_plus, up);
        assert_eq!(p.impulse_normal, 0.0);
    }
}

#[test]
fn singular_configuration_is_an_error_naming_the_value() {
    let robot = assets::planar_rrr().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    // stretched along x, a wall with normal −x: the tip cannot move along x
    let contact = Contact {
        point: ContactPoint::Frame(robot.contact.frame),
        normal: -Vector3::x_axis(),
    };
    let q = DVector::from_vec(vec![1e-7, 0.0, 0.0]);
    let qd = DVector::from_vec(vec![-1.0, 0.0, 0.0]);
    match predictor::predict(
        &robot.model,
        &mut data,
        &q,
        &qd,
        &contact,
        &PredictorSettings::default(),
    ) {
        Err(e @ PredictError::SingularContact { value, .. }) => {
            assert!(value < 1e-9);
            assert!(e.to_string().contains("singular"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn huge_friction_flipping_the_delassus_term_is_an_error() {
    let model = from_urdf_str(TWO_R, Path::new("two_r.urdf")).unwrap();
    let mut data =
        PredictorData::with_motor_inertias(&model, DVector::zeros(2), DVector::zeros(2)).unwrap();
    let contact = Contact {
        point: ContactPoint::Frame(model.frame_index("tip").unwrap()),
        normal: Vector3::z_axis(),
    };
    let q = DVector::from_vec(vec![0.6, -1.4]);
    let s = PredictorSettings {
        inertia: InertiaVariant::Link,
        mu: 50.0,
        ..Default::default()
    };
    let mut flipped = 0;
    for k in 0..16 {
        let ang = k as f64 * std::f64::consts::PI / 8.0;
        let qd = DVector::from_vec(vec![ang.cos(), ang.sin()]);
        match predictor::predict(&model, &mut data, &q, &qd, &contact, &s) {
            Err(PredictError::FrictionFlipsDelassus { mu, .. }) => {
                assert_eq!(mu, 50.0);
                flipped += 1
            }
            Ok(_) => {}
            Err(e) => panic!("{e}"),
        }
    }
    assert!(
        flipped > 0,
        "some slip direction makes J_N M^-1 J~^T negative at mu = 50"
    );
}

#[test]
fn bad_inputs_are_errors() {
    let robot = assets::panda().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    let q = DVector::zeros(7);
    let mut qd = DVector::zeros(7);
    qd[2] = f64::NAN;
    let s = PredictorSettings::default();
    assert!(matches!(
        predictor::predict(&robot.model, &mut data, &q, &qd, &contact, &s),
        Err(PredictError::Input(_))
    ));
    assert!(matches!(
        predictor::predict(
            &robot.model,
            &mut data,
            &DVector::zeros(6),
            &q,
            &contact,
            &s
        ),
        Err(PredictError::Input(_))
    ));
    let bad = Contact {
        normal: Unit::new_unchecked(Vector3::new(f64::NAN, 0.0, 1.0)),
        ..contact
    };
    assert!(matches!(
        predictor::predict(&robot.model, &mut data, &q, &q, &bad, &s),
        Err(PredictError::BadNormal { .. })
    ));
    for s in [
        PredictorSettings { mu: -0.1, ..s },
        PredictorSettings {
            restitution: 1.5,
            ..s
        },
        PredictorSettings { mu: f64::NAN, ..s },
    ] {
        assert!(matches!(
            predictor::predict(&robot.model, &mut data, &q, &q, &contact, &s),
            Err(PredictError::BadSetting { .. })
        ));
    }
}

#[test]
fn one_contact_in_the_multi_contact_solver_is_the_single_contact_answer() {
    let robot = assets::panda().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    for (q, qd) in approaching_states(30, 15) {
        for mu in [0.0, 0.3] {
            let s = PredictorSettings {
                mu,
                restitution: 0.2,
                ..Default::default()
            };
            let single = predictor::predict(&robot.model, &mut data, &q, &qd, &contact, &s)
                .unwrap()
                .clone();
            let multi =
                predictor::predict_multi(&robot.model, &mut data, &q, &qd, &[contact], &s).unwrap();
            assert!(
                (&multi.qdot_plus - &single.qdot_plus).abs().max()
                    <= 1e-12 * (1.0 + single.qdot_plus.abs().max())
            );
            assert!(
                (multi.impulses_normal[0] - single.impulse_normal).abs()
                    <= 1e-12 * single.impulse_normal
            );
            assert_eq!(multi.friction_modes[0], single.friction_mode);
        }
    }
}

#[test]
fn separating_second_contact_is_released() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let ee = Contact::end_effector_on_horizontal(&robot);
    let elbow_body = model.joint_index("panda_joint4").unwrap();
    let mut checked = 0;
    for (q, qd) in approaching_states(20, 16) {
        let s = PredictorSettings::default();
        let single = predictor::predict(model, &mut data, &q, &qd, &ee, &s)
            .unwrap()
            .clone();
        // a second contact at the elbow whose normal is the elbow's post-impact velocity: it separates
        dynamics::forward_kinematics(model, &mut data.dynamics, &q).unwrap();
        let elbow = ContactPoint::BodyPoint {
            body: elbow_body,
            point: Vector3::zeros(),
        };
        let p = data.dynamics.body_pose[elbow_body].translation.vector;
        let mut jac = DMatrix::zeros(6, 7);
        dynamics::point_jacobian(model, &data.dynamics, Some(elbow_body), &p, &mut jac);
        let v_plus = jac.rows(0, 3) * &single.qdot_plus;
        let v_minus = jac.rows(0, 3) * &qd;
        let v_plus = Vector3::new(v_plus[0], v_plus[1], v_plus[2]);
        if v_plus.norm() < 1e-6
            || Vector3::new(v_minus[0], v_minus[1], v_minus[2]).dot(&v_plus) <= 0.0
        {
            continue;
        }
        let second = Contact {
            point: elbow,
            normal: Unit::new_normalize(v_plus),
        };
        let multi = predictor::predict_multi(model, &mut data, &q, &qd, &[ee, second], &s).unwrap();
        assert_eq!(multi.active, vec![true, false]);
        assert_eq!(multi.impulses_normal[1], 0.0);
        assert!(
            (&multi.qdot_plus - &single.qdot_plus).abs().max()
                <= 1e-12 * (1.0 + single.qdot_plus.abs().max())
        );
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} states had a separating elbow");
}

#[test]
fn two_symmetric_contacts_give_a_symmetric_answer() {
    let (model, mut data, contact) = point_mass();
    let a = 0.4_f64;
    let c1 = Contact {
        normal: Unit::new_normalize(Vector3::new(a.sin(), 0.0, a.cos())),
        ..contact
    };
    let c2 = Contact {
        normal: Unit::new_normalize(Vector3::new(-a.sin(), 0.0, a.cos())),
        ..contact
    };
    let q = DVector::zeros(3);
    let qd = DVector::from_vec(vec![0.0, 0.0, -1.0]);
    let s = PredictorSettings {
        inertia: InertiaVariant::Link,
        ..Default::default()
    };
    let m = predictor::predict_multi(&model, &mut data, &q, &qd, &[c1, c2], &s).unwrap();
    assert_eq!(m.active, vec![true, true]);
    assert!((m.impulses_normal[0] - m.impulses_normal[1]).abs() < 1e-14);
    assert!(
        m.qdot_plus.abs().max() < 1e-14,
        "both faces of the V-groove stop the ball: {}",
        m.qdot_plus
    );
    // a contact that would have to pull is released: the V-groove with the ball moving along +x hits only one face
    let qd = DVector::from_vec(vec![1.0, 0.0, -0.2]);
    let m = predictor::predict_multi(&model, &mut data, &q, &qd, &[c1, c2], &s).unwrap();
    assert_eq!(m.active.iter().filter(|&&x| x).count(), 1);
    for (k, v) in m.contact_velocities_plus.iter().enumerate() {
        let n = if k == 0 { c1.normal } else { c2.normal };
        assert!(
            n.dot(v) >= -1e-12,
            "contact {k} penetrates after the impact"
        );
    }
}

/// The Coulomb law never reports a slip-reversing answer (regression: when the paper's sliding
/// reversed the slip and the sticking impulse left the cone, the reversed sliding answer was kept).
/// Over random Panda configurations, velocities and μ, every answer satisfies its mode: sticking stops
/// the slip inside the cone, sliding keeps the slip's sense, and redirected sliding lies on the cone
/// and opposes the post-impact slip; the normal law `J_N q̇⁺ = 0` holds throughout. Each of the three
/// modes occurs.
#[test]
fn coulomb_law_is_consistent_in_every_mode() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    let mut rng = Rng(2027);
    let mut counts = [0usize; 3];
    for _ in 0..3000 {
        let q = rng.q(model);
        let qd = rng.vec(7, 1.5);
        let s = PredictorSettings {
            inertia: InertiaVariant::MotorTheta,
            mu: rng.range(0.2, 1.5),
            friction_law: FrictionLaw::Coulomb,
            ..Default::default()
        };
        let Ok(p) = predictor::predict(model, &mut data, &q, &qd, &contact, &s) else {
            continue;
        };
        if p.outcome != impact_map::predictor::Outcome::Impact {
            continue;
        }
        let n = Vector3::z();
        let v = p.contact_velocity_plus;
        let vt = v - n * n.dot(&v);
        let scale = p.contact_velocity_minus.norm().max(1e-3);
        assert!(n.dot(&v).abs() < 1e-9 * scale, "J_N qdot+ = {}", n.dot(&v));
        let (ln, lt) = (p.impulse_normal, p.impulse_tangential);
        assert!(ln > 0.0);
        match p.friction_mode {
            FrictionMode::Sticking => {
                counts[0] += 1;
                assert!(vt.norm() < 1e-9 * scale, "sticking slips: {vt}");
                assert!(lt.norm() <= s.mu * ln * (1.0 + 1e-9));
            }
            FrictionMode::Sliding => {
                counts[1] += 1;
                assert!(
                    p.u_t.dot(&vt) >= -1e-12 * scale,
                    "sliding reversed the slip"
                );
                assert!((lt.norm() - s.mu * ln).abs() < 1e-9 * ln);
            }
            FrictionMode::SlidingRedirected => {
                counts[2] += 1;
                assert!((lt.norm() - s.mu * ln).abs() < 1e-9 * ln, "on the cone");
                assert!(
                    lt.dot(&vt) <= 1e-12 * scale * ln,
                    "friction opposes the slip"
                );
                assert!(
                    lt.cross(&vt).norm() < 1e-6 * ln * scale,
                    "and is parallel to it: {lt} vs {vt}"
                );
            }
            m => panic!("unexpected mode {m:?}"),
        }
    }
    println!(
        "Coulomb modes over 3000 random impacts: sticking {}, sliding {}, redirected {}",
        counts[0], counts[1], counts[2]
    );
    assert!(
        counts.iter().all(|&c| c > 0),
        "every mode occurs: {counts:?}"
    );
}

#[test]
fn the_tangent_basis_is_orthonormal_and_right_handed_for_every_normal() {
    let robot = assets::panda().unwrap();
    let mut rng = Rng(3);
    let mut normals: Vec<Vector3<f64>> = (0..2000)
        .map(|_| Vector3::from_fn(|_, _| 2.0 * rng.uniform() - 1.0))
        .collect();
    normals.extend([
        Vector3::z(),
        -Vector3::z(),
        Vector3::x(),
        -Vector3::y(),
        Vector3::new(1.0, 1.0, -0.0),
        Vector3::new(0.0, 0.0, 1e-300) + Vector3::x(),
    ]);
    for n in normals {
        let contact = Contact::end_effector(&robot, Unit::new_normalize(n));
        let n = contact.normal.into_inner();
        let (t1, t2) = contact.tangent_basis();
        let tol = 4.0 * f64::EPSILON;
        assert!(
            (t1.norm() - 1.0).abs() < tol && (t2.norm() - 1.0).abs() < tol,
            "n = {n}"
        );
        assert!(
            t1.dot(&t2).abs() < tol && t1.dot(&n).abs() < tol && t2.dot(&n).abs() < tol,
            "n = {n}"
        );
        assert!((t1.cross(&t2) - n).norm() < tol, "t1 × t2 = n, n = {n}");
    }
    let up = Contact::end_effector_on_horizontal(&robot);
    assert_eq!(up.tangent_basis(), (Vector3::x(), Vector3::y()));
}

/// The contact rows and velocities the map builds column by column from the motion subspaces (and `v⁺`
/// from the rows in the contact basis), against the point Jacobian of `dynamics` at the predicted
/// contact point, for tilted normals (where the tangent basis is not `(x, y)`) and every friction mode:
/// `J_N = nᵀ J`, `J_T = [t₁ t₂]ᵀ J`, `v⁻ = J q̇⁻`, `v⁺ = J q̇⁺` (measured: the rows equal, the velocities
/// within 3.3e-16 of `|J| (|q̇⁻| + |q̇⁺|)`; bound 1e-15).
#[test]
fn contact_rows_and_velocities_match_the_point_jacobian_for_tilted_normals() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = PredictorData::new(&robot).unwrap();
    let mut fk = dynamics::Data::new(model);
    let mut jac = DMatrix::zeros(6, model.nv());
    let body = model.frames()[robot.contact.frame].body.unwrap();
    let mut rng = Rng(41);
    let mut impacts = 0;
    for k in 0..400 {
        let q = rng.q(model);
        let qd = rng.vec(7, 1.5);
        let normal = Unit::new_normalize(Vector3::new(
            rng.range(-0.6, 0.6),
            rng.range(-0.6, 0.6),
            rng.range(0.3, 1.0) * if k % 5 == 0 { -1.0 } else { 1.0 },
        ));
        let contact = Contact::end_effector(&robot, normal);
        let s = PredictorSettings {
            inertia: InertiaVariant::MotorTheta,
            mu: rng.range(0.0, 1.2),
            friction_law: if k % 2 == 0 {
                FrictionLaw::Coulomb
            } else {
                FrictionLaw::PaperSliding
            },
            ..Default::default()
        };
        let Ok(p) = predictor::predict(model, &mut data, &q, &qd, &contact, &s) else {
            continue;
        };
        impacts += usize::from(p.outcome == Outcome::Impact);
        dynamics::forward_kinematics(model, &mut fk, &q).unwrap();
        dynamics::point_jacobian(model, &fk, Some(body), &p.contact_point, &mut jac);
        let j = jac.rows(0, 3).into_owned();
        let (n, (t1, t2)) = (normal.into_inner(), contact.tangent_basis());
        let scale = j.abs().max();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * scale;
        for c in 0..model.nv() {
            let col = j.column(c);
            assert!(
                close(p.jacobian_normal[(0, c)], n.dot(&col)),
                "J_N, column {c}"
            );
            assert!(
                close(p.jacobian_tangential[(0, c)], t1.dot(&col)),
                "J_T1, column {c}"
            );
            assert!(
                close(p.jacobian_tangential[(1, c)], t2.dot(&col)),
                "J_T2, column {c}"
            );
        }
        let vscale = scale * (qd.abs().max() + p.qdot_plus.abs().max());
        assert!(
            (p.contact_velocity_minus - &j * &qd).norm() <= 1e-15 * vscale,
            "v⁻"
        );
        assert!(
            (p.contact_velocity_plus - &j * &p.qdot_plus).norm() <= 1e-15 * vscale,
            "v⁺"
        );
    }
    assert!(impacts > 100, "{impacts} impacts");
}
