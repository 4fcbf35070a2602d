//! The Panda scenarios against the paper's real experiments (Sec. IV, Tables II and III): the motion
//! direction and tool tilt of Table II, and the measured ante-impact velocities of Table III.
//! How the scenarios were chosen (from inertia-free information only) is in
//! `examples/design_panda_scenarios.rs`.

use impact_map::assets;
use impact_map::contact::sphere_centre;
use impact_map::dynamics::{self, Data};
use impact_map::sim::{ControllerSpec, Scenario, Stop};
use nalgebra::{DMatrix, DVector, Rotation3, Unit, Vector3};

/// (motion axis, tilt axis, tilt angle [deg]) of Table II's type `k`.
fn table_ii(k: u32) -> (Vector3<f64>, Vector3<f64>, f64) {
    let row = impact_map::assets::paper_table_ii()[k as usize - 1];
    (
        Vector3::from(row.motion),
        Vector3::from(row.tilt_axis),
        row.tilt_deg,
    )
}

/// The scenario of type `k` run to its first contact: `(scenario, q, q̇⁻, contact time)`.
fn to_contact(k: u32) -> (Scenario, DVector<f64>, DVector<f64>, f64) {
    let sc = assets::embedded_scenario(&format!("panda_type{k:02}")).unwrap();
    let mut sim = sc.simulator().unwrap();
    let stop = sim.advance(sc.duration).unwrap();
    let Stop::ContactStarted(t) = stop else {
        panic!("type {k}: no contact ({stop:?})")
    };
    let (q, qd) = sim.pre_impact_state().unwrap().clone();
    (sc, q, qd, t)
}

#[test]
fn scenario_qdot_minus_matches_table_iii_within_1_5_deg_s() {
    let paper = assets::paper_tables();
    let mut worst: f64 = 0.0;
    for k in 1..=10 {
        let (_, _, qd, _) = to_contact(k);
        let row = paper.iii(k).unwrap();
        for (j, (ours, theirs)) in qd.iter().zip(&row.qdot_minus).enumerate() {
            let d = (ours.to_degrees() - theirs).abs();
            worst = worst.max(d);
            assert!(
                d < 1.5,
                "type {k} joint {}: q̇⁻ {:.2} vs Table III {theirs} deg/s",
                j + 1,
                ours.to_degrees()
            );
        }
    }
    // measured 0.002 deg/s (the ante-impact state is taken at the start of the contact sub-step)
    println!("largest |q̇⁻ - Table III| = {worst:.3} deg/s");
}

#[test]
fn scenario_direction_and_tilt_follow_table_ii() {
    for k in 1..=10 {
        let (sc, q, qd, t) = to_contact(k);
        let (motion, axis, angle) = table_ii(k);
        let robot = &sc.robot;
        let mut data = Data::new(&robot.model);
        dynamics::forward_kinematics(&robot.model, &mut data, &q).unwrap();
        // tool tilt: the contact frame's z from "aligned with gravity" (-z) by Table II's rotation
        let pose = dynamics::frame_pose(&robot.model, &data, robot.contact.frame);
        let tool = pose.rotation * Vector3::z();
        let want = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle.to_radians())
            * -Vector3::z();
        let tilt_err = tool.angle(&want).to_degrees();
        assert!(
            tilt_err < 0.1,
            "type {k}: tool axis {tool:?} vs {want:?} ({tilt_err} deg)"
        );
        // motion: the sphere-centre velocity within 30 deg of Table II's axis, towards the plate
        let (c, body) = sphere_centre(robot, &data).unwrap();
        let mut jac = DMatrix::zeros(6, 7);
        dynamics::point_jacobian(&robot.model, &data, Some(body), &c, &mut jac);
        let v: Vector3<f64> = (jac.rows(0, 3) * &qd).fixed_rows::<3>(0).into_owned();
        let dir = v.angle(&motion).to_degrees();
        assert!(
            dir < 30.0,
            "type {k}: velocity {v:?} is {dir} deg from {motion:?}"
        );
        assert!(
            v.z < 0.0,
            "type {k}: the sphere approaches the plate ({v:?})"
        );
        // the push ended before the contact (Sec. IV) and every joint is inside its limits
        let ControllerSpec::JointTorque { duration, .. } = sc.controller else {
            panic!("type {k}: the Panda scenarios push with joint torques")
        };
        assert!(
            t > duration + 0.02,
            "type {k}: contact {t} s, push until {duration} s"
        );
        for (i, j) in robot.model.joints().iter().enumerate() {
            assert!(
                q[i] > j.limits.lower && q[i] < j.limits.upper,
                "type {k} joint {}",
                i + 1
            );
        }
        // joint friction of Gaz et al. (2019) is on
        assert!(
            sc.environment
                .joint_friction
                .as_ref()
                .is_some_and(|f| f.sigmoid.is_some()),
            "type {k}: Gaz 2019 joint friction"
        );
        println!(
            "type {k}: direction {dir:.1} deg from the axis, tilt error {tilt_err:.1e} deg, v {v:.3?}"
        );
    }
}
