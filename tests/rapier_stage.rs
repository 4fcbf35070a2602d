//! The stage (`src/rapier/stage.rs`): with `RapierSettings::stage_collisions` the links collide with the
//! plate, the pedestal and the floor, so an arm left running after its impact stays out of them; the
//! teaching impact itself is unchanged.
#![cfg(feature = "rapier")]

use impact_map::assets;
use impact_map::dynamics::{self, Data};
use impact_map::rapier::{RapierSettings, RapierWorld, Stage};
use nalgebra::Vector3;

fn settings(stage: bool) -> RapierSettings {
    RapierSettings {
        stage_collisions: stage,
        ..Default::default()
    }
}

/// How deep [m] the deepest point of any link's visual primitive (its centre, less its radius for
/// spheres, cylinders and capsules, along world z) lies inside the plate, the pedestal or below the
/// floor, at the world's current configuration.
fn deepest_intrusion(world: &RapierWorld, data: &mut Data) -> f64 {
    let model = &world.robot().model;
    dynamics::forward_kinematics(model, data, world.q()).unwrap();
    let plate = &world.environment().plate;
    let stage = Stage::for_plate(plate);
    let mut worst: f64 = 0.0;
    for s in model.visuals() {
        if model.frames()[s.frame].body.is_none() {
            continue;
        }
        let pose = dynamics::frame_pose(model, data, s.frame) * s.origin;
        let c = pose.translation.vector;
        let r = match &s.geometry {
            impact_map::model::Geometry::Sphere { radius }
            | impact_map::model::Geometry::Cylinder { radius, .. }
            | impact_map::model::Geometry::Capsule { radius, .. } => *radius,
            _ => 0.0,
        };
        // below the floor
        worst = worst.max(stage.floor_z - (c.z - r));
        // inside a box (plate, pedestal): the depth below its top where the point is within its footprint
        let mut inside = |centre: Vector3<f64>, half: Vector3<f64>| {
            if (c.x - centre.x).abs() < half.x && (c.y - centre.y).abs() < half.y {
                let top = centre.z + half.z;
                let bottom = centre.z - half.z;
                if c.z - r < top && c.z + r > bottom {
                    worst = worst.max(top - (c.z - r));
                }
            }
        };
        inside(plate.pose.translation.vector, plate.half_extents);
        if let Some((pc, ph)) = stage.pedestal {
            inside(pc, ph);
        }
    }
    worst
}

/// The stage does not touch the impact: the first report of every Panda experiment but type 9 is the same with it,
/// up to the rounding of Rapier's solver, which now orders more contact pairs (measured: the largest
/// difference of `q̇⁻`, the predicted and the simulated `q̇⁺` over the ten types, printed; the contact
/// time is identical).
#[test]
fn the_stage_leaves_every_teaching_impact_unchanged() {
    let mut largest: f64 = 0.0;
    for i in 1..=10 {
        let sc = assets::embedded_scenario(&format!("panda_type{i:02}")).unwrap();
        let first = |stage: bool| {
            let mut w = RapierWorld::from_scenario(&sc, settings(stage)).unwrap();
            w.set_recording(false);
            w.run(0.5).unwrap();
            w.reports().first().cloned()
        };
        let (b, a) = (first(false).expect("a report"), first(true));
        if i == 9 {
            // found by this test: at type 9's impact configuration the forearm (panda_link4's body
            // cylinder, 5 cm radius) lies 3 cm above the plate's top, inside its 0.5 m footprint, so with
            // link collisions the forearm touches the plate before the sphere does
            assert!(a.is_none(), "type 9: the forearm meets the plate first");
            continue;
        }
        let a = a.expect("a report");
        assert_eq!(a.time, b.time, "type {i}");
        let d = a
            .simulated_qdot_plus
            .iter()
            .zip(&b.simulated_qdot_plus)
            .chain(
                a.predicted_qdot_plus
                    .theta
                    .iter()
                    .zip(&b.predicted_qdot_plus.theta),
            )
            .chain(a.qdot_minus.iter().zip(&b.qdot_minus))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        largest = largest.max(d);
    }
    println!(
        "largest difference of a simulated q'+ with and without the stage: {largest:.2e} rad/s"
    );
    assert!(largest < STAGE_ROUNDING_RAD_S, "{largest:e} rad/s");
}

/// Left running after the impact with gravity compensation only and no joint friction (the scene of issue
/// 16's report: the arm drifts on), the arm sinks. Without the stage its links pass into the plate, the
/// pedestal or the floor within the run; with it they stay out (a few millimetres of contact
/// penetration at most).
#[test]
fn with_the_stage_the_arm_left_running_stays_out_of_the_plate_and_the_floor() {
    let mut sc = assets::embedded_scenario("panda_type01").unwrap();
    sc.environment.joint_friction = None;
    let run = |stage: bool| {
        let mut w = RapierWorld::from_scenario(&sc, settings(stage)).unwrap();
        w.set_recording(false);
        let mut data = Data::new(&sc.robot.model);
        let mut worst: f64 = 0.0;
        let mut t = 0.0;
        while t < T_S {
            t += 0.05;
            w.run(t).unwrap();
            let d = deepest_intrusion(&w, &mut data);
            if d > worst + 0.01 {
                println!("stage {stage}: t = {t:.2} s, intrusion {d:.3} m");
            }
            worst = worst.max(d);
        }
        worst
    };
    let (without, with) = (run(false), run(true));
    println!(
        "deepest intrusion over {T_S} s: without the stage {without:.4} m, with it {with:.4} m"
    );
    assert!(
        without > 0.05,
        "the control run must show the problem: {without} m"
    );
    assert!(with < 0.01, "{with} m");
}

/// Bound on the stage's rounding difference of `q̇⁺` [rad/s]: about 3× the measured largest.
const STAGE_ROUNDING_RAD_S: f64 = 3.5e-11;

/// Simulated time of the left-running test \[s\].
const T_S: f64 = 25.0;

/// Without the stage, what stops an arm left running after its impact is the joint friction of the
/// scenarios (Gaz et al. 2019): over `T_S` of simulated time no link of any Panda experiment enters the
/// plate, the pedestal or the floor, and the arm is at rest (measured: at most 9.8e-3 rad/s after 5 s, type 9;
/// type 9's forearm overlaps its plate by 2 cm from the impact on, and no deeper). The teaching scenes
/// also restart 3 s after each impact.
#[test]
fn the_joint_friction_stops_every_panda_arm_left_running() {
    for i in 1..=10 {
        let sc = assets::embedded_scenario(&format!("panda_type{i:02}")).unwrap();
        let mut w = RapierWorld::from_scenario(&sc, settings(false)).unwrap();
        w.set_recording(false);
        let mut data = Data::new(&sc.robot.model);
        let mut worst: f64 = 0.0;
        let mut t = 0.0;
        while t < T_FRICTION_S {
            t += 0.25;
            w.run(t).unwrap();
            worst = worst.max(deepest_intrusion(&w, &mut data));
        }
        let speed = w.qdot().amax();
        println!(
            "type {i}: deepest intrusion {worst:.4} m, |qdot|max {speed:.2e} rad/s after {T_FRICTION_S} s"
        );
        // type 9's forearm overlaps the plate by 2 cm from its impact configuration on (see above)
        let allowed = if i == 9 { 0.025 } else { 0.005 };
        assert!(worst < allowed, "type {i}: {worst} m");
        assert!(
            speed < MAX_SPEED_AT_REST,
            "type {i}: still moving at {speed} rad/s"
        );
    }
}

/// Simulated time of the friction test \[s\].
const T_FRICTION_S: f64 = 5.0;

/// Bound on the largest joint speed after `T_FRICTION_S` [rad/s]: about 3× the measured largest.
const MAX_SPEED_AT_REST: f64 = 0.03;
