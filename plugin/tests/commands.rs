//! Commands in, state out, headless: an impedance command holds the arm where the scenario's push
//! would have struck the plate, a joint torque turns the base the way it pushes, a Cartesian force
//! lifts the sphere, a bad command is refused with the previous one kept, and the state component
//! follows the world.

use bevy::prelude::*;
use bevy_impact_map::{
    ImpactCommand, ImpactHistory, ImpactMapPlugin, ImpactMapStatus, ImpactRobot, ImpactRobotState,
    ImpactWorld,
};

fn new_app() -> (App, Entity) {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(250.0));
    app.update();
    let mut q = app
        .world_mut()
        .query_filtered::<Entity, With<ImpactRobot>>();
    let e = q.single(app.world()).unwrap();
    (app, e)
}

fn state(app: &App, e: Entity) -> ImpactRobotState {
    app.world().get::<ImpactRobotState>(e).unwrap().clone()
}

fn run(app: &mut App, updates: usize) {
    for _ in 0..updates {
        app.update();
    }
}

/// The sphere's world position from the state's `q`.
fn sphere_tip(app: &App, e: Entity) -> nalgebra::Vector3<f64> {
    let w = app.world().get::<ImpactWorld>(e).unwrap();
    let robot = &w.scenario().robot;
    let mut d = impact_map::dynamics::Data::new(&robot.model);
    let q = nalgebra::DVector::from_vec(state(app, e).q);
    impact_map::dynamics::forward_kinematics(&robot.model, &mut d, &q).unwrap();
    impact_map::dynamics::frame_pose(&robot.model, &d, robot.contact.frame)
        .translation
        .vector
}

#[test]
fn an_impedance_command_holds_the_arm_off_the_plate() {
    let (mut app, e) = new_app();
    let q0 = state(&app, e).q;
    assert_eq!(q0.len(), 7, "the state is written from the first update");
    let n = q0.len();
    app.world_mut()
        .entity_mut(e)
        .insert(ImpactCommand::Impedance {
            q: q0.clone(),
            qdot: vec![0.0; n],
            stiffness: vec![600.0; n],
            damping: vec![40.0; n],
        });
    // 0.6 s: the scenario's push strikes the plate at 0.3 s
    run(&mut app, 150);
    assert!(
        app.world().get::<ImpactHistory>(e).unwrap().0.is_empty(),
        "no impact"
    );
    let s = state(&app, e);
    let drift =
        s.q.iter()
            .zip(&q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
    // measured 3.1e-7 rad (the springs' deflection settling); bound about 3×
    assert!(drift < 1e-6, "held within {drift} rad");
    assert!((s.time - 0.6).abs() < 1e-9);
    // the state is the world's
    let w = app.world().get::<ImpactWorld>(e).unwrap();
    assert_eq!(s.q, w.world().q().as_slice());
    assert_eq!(s.tau_j, w.world().joint_torque().as_slice());
    // back to the scenario's controller: it pushes again (its push lasts from t = 0, so it is over)
    app.world_mut()
        .entity_mut(e)
        .insert(ImpactCommand::Scenario);
    app.update();
    assert!(
        app.world()
            .get::<ImpactWorld>(e)
            .unwrap()
            .world()
            .command()
            .is_none()
    );
}

#[test]
fn a_joint_torque_turns_the_base_and_a_force_lifts_the_sphere() {
    let (mut app, e) = new_app();
    let q0 = state(&app, e).q;
    let mut tau = vec![0.0; 7];
    tau[0] = 3.0;
    app.world_mut()
        .entity_mut(e)
        .insert(ImpactCommand::Torque(tau));
    run(&mut app, 25);
    let q = state(&app, e).q;
    // against the rigid model with the motors' apparent inertia, q̈ = (M + B_θ)⁻¹ τ held 0.1 s
    let expected = {
        let w = app.world().get::<ImpactWorld>(e).unwrap();
        let robot = &w.scenario().robot;
        let mut d = impact_map::dynamics::Data::new(&robot.model);
        let qv = nalgebra::DVector::from_vec(q0.clone());
        let mut m = impact_map::dynamics::crba(&robot.model, &mut d, &qv)
            .unwrap()
            .clone();
        for (i, b) in robot.actuators.b_theta().iter().enumerate() {
            m[(i, i)] += b;
        }
        let mut t = nalgebra::DVector::zeros(7);
        t[0] = 3.0;
        let qdd = m.cholesky().unwrap().solve(&t);
        0.5 * qdd[0] * 0.1 * 0.1
    };
    let turn = q[0] - q0[0];
    // measured 0.90 of the rigid estimate (the torque loop and the springs take a few ms to pass
    // the command on); bound about 3× that shortfall
    assert!(
        (turn / expected - 1.0).abs() < 0.3,
        "joint 1 turned by {turn}, rigid {expected}"
    );

    let (mut app, e) = new_app();
    let z0 = sphere_tip(&app, e).z;
    // the rigid estimate: the tip's acceleration J (M + B_θ)⁻¹ Jᵀ F held 0.1 s
    let expected = {
        let w = app.world().get::<ImpactWorld>(e).unwrap();
        let robot = &w.scenario().robot;
        let mut d = impact_map::dynamics::Data::new(&robot.model);
        let qv = nalgebra::DVector::from_vec(state(&app, e).q);
        let mut m = impact_map::dynamics::crba(&robot.model, &mut d, &qv)
            .unwrap()
            .clone();
        for (i, b) in robot.actuators.b_theta().iter().enumerate() {
            m[(i, i)] += b;
        }
        let jac = impact_map::dynamics::frame_jacobian(&robot.model, &mut d, robot.contact.frame);
        let jl = jac.rows(0, 3).into_owned();
        let tau = jl.transpose() * nalgebra::Vector3::new(0.0, 0.0, 20.0);
        let acc = &jl * m.cholesky().unwrap().solve(&tau);
        0.5 * acc[2] * 0.1 * 0.1
    };
    app.world_mut()
        .entity_mut(e)
        .insert(ImpactCommand::CartesianForce(Vec3::new(0.0, 0.0, 20.0)));
    run(&mut app, 25);
    let z = sphere_tip(&app, e).z;
    let rise = z - z0;
    // measured 1.003 of the rigid estimate; bound about 3× the difference
    assert!(
        (rise / expected - 1.0).abs() < 0.01,
        "the sphere rose by {rise} m, rigid {expected}"
    );
}

#[test]
fn a_bad_command_is_refused_and_the_previous_kept() {
    let (mut app, e) = new_app();
    app.world_mut()
        .entity_mut(e)
        .insert(ImpactCommand::Torque(vec![0.0; 7]));
    app.update();
    app.world_mut()
        .entity_mut(e)
        .insert(ImpactCommand::Torque(vec![1.0; 3]));
    app.update();
    let err = app.world().get::<ImpactMapStatus>(e).unwrap().error.clone();
    assert!(
        err.as_deref().is_some_and(|m| m.contains("torque")),
        "{err:?}"
    );
    let w = app.world().get::<ImpactWorld>(e).unwrap();
    assert_eq!(
        w.world().command(),
        Some(&impact_map::control::Command::Torque(
            nalgebra::DVector::zeros(7)
        ))
    );
    app.world_mut()
        .entity_mut(e)
        .insert(ImpactCommand::Impedance {
            q: vec![0.0; 7],
            qdot: vec![0.0; 7],
            stiffness: vec![-1.0; 7],
            damping: vec![0.0; 7],
        });
    app.update();
    let err = app.world().get::<ImpactMapStatus>(e).unwrap().error.clone();
    assert!(
        err.as_deref().is_some_and(|m| m.contains("stiffness")),
        "{err:?}"
    );
}

/// The gains edit through reflection, as an inspector would: the torque-loop gains set to zero by
/// field name restart the experiment with them (`b_θ = b_ρ`, eq 5); a negative stiffness is refused
/// once, naming the joint, with the running world kept.
#[test]
fn the_gains_edit_through_reflection_and_bad_ones_are_refused() {
    use bevy::reflect::ReflectMut;
    let (mut app, e) = new_app();
    let before = app
        .world()
        .get::<bevy_impact_map::ImpactGains>(e)
        .unwrap()
        .clone();
    assert_eq!(before.torque_gain.len(), 7);
    assert!(before.torque_gain.iter().all(|k| *k > 0.0));
    {
        let mut g = app
            .world_mut()
            .get_mut::<bevy_impact_map::ImpactGains>(e)
            .unwrap();
        let ReflectMut::Struct(s) = g.reflect_mut() else {
            panic!("ImpactGains reflects as a struct");
        };
        *s.field_mut("torque_gain")
            .unwrap()
            .try_downcast_mut::<Vec<f64>>()
            .unwrap() = vec![0.0; 7];
    }
    run(&mut app, 2);
    let status = app.world().get::<ImpactMapStatus>(e).unwrap().clone();
    assert_eq!(status.restarts, 1, "{status:?}");
    let w = app.world().get::<ImpactWorld>(e).unwrap();
    let a = &w.world().robot().actuators;
    assert_eq!(
        a.b_theta(),
        a.b_rho(),
        "K_T = 0: the motors' apparent inertia is their own"
    );
    // a negative stiffness: refused once, the world kept
    app.world_mut()
        .get_mut::<bevy_impact_map::ImpactGains>(e)
        .unwrap()
        .stiffness[2] = -1.0;
    run(&mut app, 3);
    let status = app.world().get::<ImpactMapStatus>(e).unwrap().clone();
    assert_eq!(status.restarts, 1);
    let err = status.error.unwrap_or_default();
    assert!(err.contains("stiffness[2]"), "{err}");
    let w = app.world().get::<ImpactWorld>(e).unwrap();
    assert!(w.world().robot().actuators.joints[2].stiffness > 0.0);
}
