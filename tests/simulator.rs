//! The flexible-joint simulator: the paper's Section III reproduced, convergence, determinism, the
//! stiff-spring limit (8), energy conservation of the undamped passive SEA arm.

use impact_map::actuation::ActuatorParams;
use impact_map::assets;
use impact_map::contact::{HuntCrossley, Plate, RegularizedCoulomb};
use impact_map::control::{AfterImpact, Controller};
use impact_map::dynamics::{self, Data};
use impact_map::sim::{
    ControllerSpec, Environment, Scenario, SimSettings, Simulator, Stop, summarize,
};
use nalgebra::{DVector, Vector3};

fn planar(after: AfterImpact) -> Scenario {
    let mut s = assets::embedded_scenario("planar_rrr_30deg").unwrap();
    if let ControllerSpec::LineApproach { after_impact, .. } = &mut s.controller {
        *after_impact = after;
    }
    s
}

/// Sec. III: with the tracking controller the gross post-impact velocity of the flexible-joint robot is
/// predicted by the rigid map with `M + B_θ`, not `M` or `M + B_ρ`.
#[test]
fn planar_rrr_30deg_reproduces_section_three() {
    let sc = planar(AfterImpact::Track);
    let mut sim = sc.simulator().unwrap();
    let events = sim.run(sc.duration).unwrap();
    assert_eq!(
        events.len(),
        1,
        "the tip stays on the plate through the window: {events:?}"
    );
    let s = summarize(&sim, 0.0).unwrap();
    let (e_link, e_rho, e_theta) = (
        s.relative_error.link,
        s.relative_error.rho,
        s.relative_error.theta,
    );
    println!(
        "30 deg, 0.1 m/s: relative errors M {e_link:.4}, M+B_rho {e_rho:.4}, M+B_theta {e_theta:.4}; peak penetration {:.2} um",
        s.peak_penetration * 1e6
    );
    println!(
        "abs errors [deg/s]: M {:?}, rho {:?}, theta {:?}",
        s.abs_error_deg_s.link, s.abs_error_deg_s.rho, s.abs_error_deg_s.theta
    );
    assert!(e_theta < e_link && e_theta < e_rho);
    // the book quotes 0.42 %; the bound is about 3x
    assert!(e_theta < 0.013, "M + B_theta error {e_theta} of the jump");
    assert!(
        e_link > 0.3 && e_rho > 0.2,
        "the other variants are far off ({e_link}, {e_rho})"
    );
    assert!(
        s.peak_penetration > 3e-6 && s.peak_penetration < 3e-5,
        "peak penetration {} m",
        s.peak_penetration
    );
}

/// The experiments' controller after the impact (gravity only): the tip bounces off and the rigid map
/// fits less well, but M + B_θ remains the best of the three.
#[test]
fn planar_rrr_with_gravity_only_after_impact_bounces() {
    let sc = planar(AfterImpact::Gravity);
    let mut sim = sc.simulator().unwrap();
    let events = sim.run(sc.duration).unwrap();
    let Some(Stop::ContactEnded(t_off)) = events.get(1).copied() else {
        panic!("no bounce: {events:?}")
    };
    let t_on = sim.impact_time().unwrap();
    let s = summarize(&sim, 0.0).unwrap();
    println!(
        "gravity after impact: contact {:.2} ms, relative errors {:?}",
        (t_off - t_on) * 1e3,
        s.relative_error
    );
    assert!(
        t_off - t_on < 0.01,
        "bounces off within a few ms ({} s)",
        t_off - t_on
    );
    let e = s.relative_error;
    assert!(e.theta < e.link && e.theta < e.rho);
    assert!(e.theta < 0.15);
}

fn gross_theta_error(settings: SimSettings) -> (DVector<f64>, f64) {
    let mut sc = planar(AfterImpact::Track);
    sc.settings = settings;
    let mut sim = sc.simulator().unwrap();
    sim.run(sc.duration).unwrap();
    let s = summarize(&sim, 0.0).unwrap();
    (
        DVector::from_vec(s.gross_qdot_plus.clone()),
        (DVector::from_vec(s.gross_qdot_plus) - DVector::from_vec(s.qdot_minus)).norm(),
    )
}

#[test]
fn halving_the_step_changes_the_gross_velocity_by_a_few_millionths_of_the_jump() {
    // measured on planar_rrr_30deg: 8.1e-8 (classic), 1.4e-5 (torque loop with exact stages, adaptive
    // in contact; halving dt also halves the contact-start resolution), 2.74e-5 (the multirate
    // default, the slow terms once per 4 base steps) and 6.2e-6 (multirate, once per base step) of the
    // jump (the book); before the contact start was located to the sub-step it was 4.1e-5 (classic)
    for (base, bound) in [
        (SimSettings::classic(), 3e-7),
        (SimSettings::exact_stages(), 4.5e-5),
        (SimSettings::default(), 8e-5),
        (
            SimSettings {
                frozen_steps: 1,
                ..SimSettings::default()
            },
            2e-5,
        ),
    ] {
        let half = SimSettings {
            dt: base.dt / 2.0,
            ..base
        };
        let (g1, jump) = gross_theta_error(base);
        let (g2, _) = gross_theta_error(half);
        let change = (&g1 - &g2).norm() / jump;
        println!(
            "dt {} s, {:?}, frozen_steps {}: step halving changes the gross velocity by {change:.2e} of the jump",
            base.dt, base.forward_dynamics, base.frozen_steps
        );
        assert!(change < bound, "{change}");
    }
}

/// `(gross q̇⁺, q̇⁻, contact time)` of an embedded scenario run with `settings`.
fn gross_with(name: &str, settings: SimSettings) -> (DVector<f64>, DVector<f64>, f64) {
    let mut sc = assets::embedded_scenario(name).unwrap();
    sc.settings = settings;
    let mut sim = sc.simulator().unwrap();
    sim.run(sc.duration).unwrap();
    let s = summarize(&sim, sc.environment.friction.mu).unwrap();
    (
        DVector::from_vec(s.gross_qdot_plus),
        DVector::from_vec(s.qdot_minus),
        s.contact_time,
    )
}

/// The torque-loop schemes are converged: against fixed RK4 steps 4× finer with the link dynamics exact
/// at every stage (62.5 µs, 3.1 µs in contact, ABA) the gross q̇⁺ moves by less than 0.5 % of the jump
/// and the contact start by less than 0.1 ms, for the multirate default (the link dynamics frozen at
/// the midpoint of each window of 4 base steps, Bogacki–Shampine in contact), for the same with one
/// base step per window (the default until 2026-12-21) and for the exact-stage scheme (ABA at every
/// stage, Dormand–Prince in contact); and all agree with the classic scheme (50 µs, RK4 sub-steps of
/// 12.5 µs) as closely. Measured (the book): multirate 0.0028 %, 0.0481 %, 0.0047 % of the jump (one
/// step per window 0.0003 %, 0.0028 %, 0.0008 %); exact stages 0.113 %, 0.008 %, 0.002 %
/// (panda_type01, panda_type05, planar_rrr_30deg); the contact start within 2.1 µs.
#[test]
fn torque_loop_scheme_converges_against_four_times_finer_steps() {
    for name in ["panda_type01", "panda_type05", "planar_rrr_30deg"] {
        let exact = SimSettings::exact_stages();
        // the reference: fixed RK4 steps, 4x finer everywhere (62.5 us, 3.1 us in contact), ABA at every
        // stage
        let fine = SimSettings {
            dt: exact.dt / 4.0,
            contact_tolerance: None,
            ..exact
        };
        let (g_ref, qm_ref, t_ref) = gross_with(name, fine);
        let (g_classic, _, t_classic) = gross_with(name, SimSettings::classic());
        let jump = (&g_ref - &qm_ref).norm();
        for (scheme, settings) in [
            ("multirate", SimSettings::default()),
            (
                "multirate, 1 step per freeze",
                SimSettings {
                    frozen_steps: 1,
                    ..SimSettings::default()
                },
            ),
            ("exact stages", exact),
        ] {
            let (g, _, t) = gross_with(name, settings);
            let change = (&g - &g_ref).norm() / jump;
            let vs_classic = (&g - &g_classic).norm() / jump;
            println!(
                "{name}, {scheme}: vs 4x finer {:.4} % of the jump, contact {:.1} us; vs classic {:.4} %, contact {:.1} us",
                100.0 * change,
                (t - t_ref).abs() * 1e6,
                100.0 * vs_classic,
                (t - t_classic).abs() * 1e6
            );
            assert!(change < 0.005, "{name}, {scheme}: {change}");
            assert!(
                (t - t_ref).abs() < 1e-4,
                "{name}, {scheme}: contact {t} vs {t_ref}"
            );
            assert!(vs_classic < 0.005, "{name}, {scheme}: {vs_classic}");
        }
    }
}

/// The multirate scheme converges at least at second order in free flight (its link dynamics are
/// frozen at the midpoint of each window of `frozen_steps` base steps, O(window³) per window):
/// `panda_type01`'s push and coast for 0.28 s against a plate far away, at 250 µs and 125 µs, against
/// the exact-stage scheme at 62.5 µs (RK4 with ABA at every stage). Measured: the default (windows of 4
/// base steps) 1.53e-7 rad at 250 µs, 3.69e-8 at 125 µs, a ratio of 0.240 (second order: 0.25); one
/// base step per window (the default until 2026-12-21) 3.4e-8 rad, 2.8e-9, 0.082 (the RK4 part of the
/// error still shows); the exact-stage scheme 2.8e-8.
#[test]
fn multirate_scheme_converges_at_second_order_at_least_in_free_flight() {
    let mut sc = assets::embedded_scenario("panda_type01").unwrap();
    sc.environment = far_plate();
    let q_after = |settings: SimSettings| {
        let mut run = sc.clone();
        run.settings = settings;
        let mut sim = run.simulator().unwrap();
        sim.run(0.28).unwrap();
        sim.q()
    };
    let exact = SimSettings::exact_stages();
    let reference = q_after(SimSettings {
        dt: exact.dt / 4.0,
        ..exact
    });
    let e_exact = (q_after(exact) - &reference).abs().max();
    // (frozen steps, bound at 250 us: about 3x the measured error, bound on the halving ratio)
    for (frozen_steps, bound, ratio_bound) in [(4, 4.5e-7, 0.3), (1, 1e-7, 0.3)] {
        let base = SimSettings {
            frozen_steps,
            ..SimSettings::default()
        };
        let e1 = (q_after(base) - &reference).abs().max();
        let e2 = (q_after(SimSettings {
            dt: base.dt / 2.0,
            ..base
        }) - &reference)
            .abs()
            .max();
        println!(
            "free flight 0.28 s, frozen_steps {frozen_steps}: multirate error {e1:.3e} rad (250 us), {e2:.3e} (125 us), ratio {:.3}; exact stages {e_exact:.3e}",
            e2 / e1
        );
        assert!(
            e1 > 0.0 && e2 / e1 < ratio_bound,
            "frozen_steps {frozen_steps}: ratio {}",
            e2 / e1
        );
        assert!(e1 < bound, "frozen_steps {frozen_steps}: {e1}");
    }
}

#[test]
fn same_scenario_twice_gives_bit_identical_recordings() {
    let sc = planar(AfterImpact::Track);
    let run = || {
        let mut sim = sc.simulator().unwrap();
        sim.run(sc.duration).unwrap();
        sim.into_recording()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    assert_eq!(a.to_csv(), b.to_csv());
}

/// A plate far below the workspace: no contact.
fn far_plate() -> Environment {
    Environment {
        plate: Plate::new(
            Vector3::new(0.0, 0.0, -10.0),
            Vector3::new(1.0, 1.0, 0.1),
            Vector3::zeros(),
        ),
        contact_law: HuntCrossley::default(),
        friction: RegularizedCoulomb::default(),
        joint_friction: None,
    }
}

/// With K × 1000 the flexible-joint model follows the rigid model (8) `(M + B_θ) q̈ + h = u` closely.
/// The limit (8) assumes the torque loop reduces (3) to (5); a 4 kHz loop on a 300 Hz-filtered torque
/// cannot hold a 1000× stiffer joint (the motor speed diverges within 11 ms), so this test runs the
/// loop at 100 kHz with a 10 kHz sensor for both stiffnesses, and scales D by √1000 with K so that the
/// joint mode keeps its damping ratio (with D fixed it is undamped in the limit, and any sensor lag makes
/// the torque loop unstable).
#[test]
fn stiff_spring_limit_approaches_the_rigid_model() {
    let sc = planar(AfterImpact::Track);
    let t_end = 0.25; // before the impact
    let flexible = |scale: f64| {
        let mut robot = sc.robot.clone();
        for a in &mut robot.actuators.joints {
            a.stiffness *= scale;
            a.damping *= scale.sqrt(); // same damping ratio of the joint mode
            a.torque_loop_hz = 100_000.0;
            a.sensor_cutoff_hz = 10_000.0;
        }
        let settings = SimSettings {
            dt: 1e-5,
            ..SimSettings::default()
        };
        let mut sim = Simulator::new(
            robot,
            far_plate(),
            sc.build_controller().unwrap(),
            sc.q0.clone(),
            sc.qdot0.clone(),
            settings,
        )
        .unwrap();
        sim.run(t_end).unwrap();
        sim.q()
    };
    // rigid model (8), same controller at 1 kHz, RK4 at 1e-5 s
    let robot = &sc.robot;
    let model = &robot.model;
    let mut ctl: Controller = sc.build_controller().unwrap();
    let mut data = Data::new(model);
    let (mut q, mut qd) = (sc.q0.clone(), sc.qdot0.clone());
    let mut u = DVector::zeros(3);
    let bt = robot.actuators.b_theta();
    let mut acc = |q: &DVector<f64>, qd: &DVector<f64>, u: &DVector<f64>| {
        let mut m = dynamics::crba(model, &mut data, q).unwrap().clone();
        for i in 0..3 {
            m[(i, i)] += bt[i];
        }
        let h = dynamics::bias_forces(model, &mut data, q, qd)
            .unwrap()
            .clone();
        m.cholesky().unwrap().solve(&(u - h))
    };
    let dt = 1e-5;
    for k in 0..(t_end / dt).round() as usize {
        if k % 100 == 0 {
            ctl.torque(robot, k as f64 * dt, &q, &qd, None, &mut u)
                .unwrap();
        }
        let a1 = acc(&q, &qd, &u);
        let (q2, v2) = (&q + &qd * (dt / 2.0), &qd + &a1 * (dt / 2.0));
        let a2 = acc(&q2, &v2, &u);
        let (q3, v3) = (&q + &v2 * (dt / 2.0), &qd + &a2 * (dt / 2.0));
        let a3 = acc(&q3, &v3, &u);
        let (q4, v4) = (&q + &v3 * dt, &qd + &a3 * dt);
        let a4 = acc(&q4, &v4, &u);
        q += (&qd + &v2 * 2.0 + &v3 * 2.0 + &v4) * (dt / 6.0);
        qd += (&a1 + &a2 * 2.0 + &a3 * 2.0 + &a4) * (dt / 6.0);
    }
    let travel = (&q - &sc.q0).norm();
    let e1 = (flexible(1.0) - &q).norm() / travel;
    let e1000 = (flexible(1000.0) - &q).norm() / travel;
    println!(
        "|q_flex - q_rigid| / |q travel| at t = {t_end} s: K x1 {e1:.3e}, K x1000 {e1000:.3e}"
    );
    // measured 3.2e-6 (the book)
    assert!(e1000 < 1e-5, "K x1000: {e1000}");
    assert!(
        e1000 < e1,
        "stiffer springs approach the rigid model ({e1000} vs {e1})"
    );
}

/// Undamped series-elastic arm, no contact, no torque loop (k_T = 0) and no command: link kinetic +
/// motor kinetic + spring + gravity energy is conserved, with every scheme (RK4's drift grows as dt⁴:
/// 50 µs classic, 250 µs exact stages; the multirate scheme's frozen link dynamics make it second
/// order, so its drift is larger).
#[test]
fn undamped_passive_sea_arm_conserves_energy() {
    // measured 6.0e-12 J (classic), 1.5e-8 J (exact stages), 1.92e-4 J (multirate, the default: the
    // slow terms once per 4 base steps; 3.5e-5 of |E0|) and 1.26e-5 J (multirate, once per base step)
    // over 1 s (the book)
    for (settings, bound) in [
        (SimSettings::classic(), 2e-11),
        (SimSettings::exact_stages(), 4.5e-8),
        (SimSettings::default(), 6e-4),
        (
            SimSettings {
                frozen_steps: 1,
                ..SimSettings::default()
            },
            4e-5,
        ),
    ] {
        passive_sea_energy_drift(settings, bound);
    }
}

fn passive_sea_energy_drift(settings: SimSettings, bound: f64) {
    let mut robot = assets::planar_rrr().unwrap();
    for a in &mut robot.actuators.joints {
        a.damping = 0.0;
        a.torque_gain = 0.0;
        a.apparent_inertia = a.motor_inertia;
    }
    let params: ActuatorParams = robot.actuators.clone();
    let q0 = DVector::from_vec(vec![0.3, -1.2, -0.8]);
    let mut sim = Simulator::new(
        robot.clone(),
        far_plate(),
        Controller::Passive,
        q0.clone(),
        DVector::zeros(3),
        settings,
    )
    .unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut energy = |sim: &Simulator| {
        let (q, qd, th, thd) = (sim.q(), sim.qdot(), sim.theta(), sim.theta_dot());
        let mut e = dynamics::kinetic_energy(model, &mut data, &q, &qd).unwrap()
            + dynamics::potential_energy(model, &mut data, &q).unwrap();
        for (i, a) in params.joints.iter().enumerate() {
            e += 0.5 * a.motor_inertia * thd[i] * thd[i]
                + 0.5 * a.stiffness * (th[i] - q[i]).powi(2);
        }
        e
    };
    let e0 = energy(&sim);
    let mut max_drift: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for k in 1..=100 {
        sim.run(k as f64 * 0.01).unwrap();
        max_drift = max_drift.max((energy(&sim) - e0).abs());
        swing = swing.max((sim.q() - &q0).norm());
    }
    println!(
        "undamped SEA arm, dt {} s, {:?}, frozen_steps {}: max |dE| = {max_drift:.3e} J over 1 s (E0 = {e0:.3} J), swing {swing:.3} rad",
        settings.dt, settings.forward_dynamics, settings.frozen_steps
    );
    assert!(swing > 0.5, "the arm falls and swings");
    assert!(max_drift < bound, "drift {max_drift} J");
}

#[test]
fn every_embedded_panda_scenario_hits_the_plate_after_the_push() {
    for k in 1..=10 {
        let sc = assets::embedded_scenario(&format!("panda_type{k:02}")).unwrap();
        let mut sim = sc.simulator().unwrap();
        sim.run(sc.duration).unwrap();
        let s = summarize(&sim, sc.environment.friction.mu).unwrap();
        let ControllerSpec::JointTorque { duration, .. } = sc.controller else {
            panic!()
        };
        assert!(
            s.contact_time > duration + 0.02,
            "type {k}: the push ends before the impact ({} s)",
            s.contact_time
        );
        let big = s
            .qdot_minus
            .iter()
            .map(|v| v.abs().to_degrees())
            .fold(0.0, f64::max);
        assert!(
            big > 5.0 && big < 100.0,
            "type {k}: ante-impact speeds of Table III's order, 9.6-37.9 deg/s ({big})"
        );
        assert!(
            s.abs_error_deg_s
                .theta
                .iter()
                .chain(&s.abs_error_deg_s.rho)
                .all(|e| e.is_finite())
        );
    }
}

#[test]
fn viscous_joint_friction_dissipates() {
    let robot = assets::planar_rrr().unwrap();
    let mut env = far_plate();
    env.joint_friction = Some(impact_map::sim::JointFriction {
        viscous: vec![2.0; 3],
        coulomb: vec![0.0; 3],
        coulomb_speed: 0.01,
        sigmoid: None,
    });
    let q0 = DVector::from_vec(vec![0.3, -1.2, -0.8]);
    // gravity-compensating virtual force of zero: the arm is held; give it an initial spin instead
    let ctl = Controller::VirtualForce(impact_map::control::VirtualForce::new(
        &robot,
        Vector3::zeros(),
        0.0,
    ));
    let mut sim = Simulator::new(
        robot,
        env,
        ctl,
        q0,
        DVector::from_vec(vec![1.0, -1.0, 0.5]),
        SimSettings::default(),
    )
    .unwrap();
    let v0 = sim.qdot().norm();
    sim.run(0.5).unwrap();
    assert!(
        sim.qdot().norm() < 0.5 * v0,
        "friction slows the arm: {} -> {}",
        v0,
        sim.qdot().norm()
    );
}

#[test]
fn a_blow_up_is_an_error_with_time_and_quantity() {
    let mut sc = planar(AfterImpact::Track);
    // a 100x stiffer and more damped contact than Table I, stepped at 250 us without sub-steps and
    // without error control (the adaptive default steps through it: see the next test)
    sc.environment.contact_law.stiffness *= 100.0;
    sc.environment.contact_law.damping *= 100.0;
    sc.settings = SimSettings {
        dt: 2.5e-4,
        contact_substeps: 1,
        contact_tolerance: None,
        ..SimSettings::default()
    };
    let mut sim = sc.simulator().unwrap();
    match sim.run(sc.duration) {
        Err(e @ impact_map::sim::SimError::Diverged { .. })
        | Err(e @ impact_map::sim::SimError::NonFinite { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with("t = ") && (msg.contains("qdot[") || msg.contains("theta")),
                "{msg}"
            );
        }
        other => panic!("a 250 us step through the stiff contact must blow up: {other:?}"),
    }
    // the same stiff contact with the default error-controlled contact steps runs through
    let mut sc = planar(AfterImpact::Track);
    sc.environment.contact_law.stiffness *= 100.0;
    sc.environment.contact_law.damping *= 100.0;
    let mut sim = sc.simulator().unwrap();
    sim.run(sc.duration).unwrap();
    assert!(sim.impact_time().is_some());
}

#[test]
fn scenario_errors_are_clear() {
    let base = assets::embedded("scenarios/planar_rrr_30deg.toml").unwrap();
    let load = |text: &str| {
        Scenario::from_toml_str(text, std::path::Path::new("s.toml"), |r| {
            assert_eq!(r, "../planar_rrr.toml");
            assets::planar_rrr()
        })
    };
    assert!(load(base).is_ok());
    let e = load(&base.replace("duration = 0.45", "duration = 0.45\nbogus = 1"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bogus") && e.starts_with("s.toml"), "{e}");
    let e = load(&base.replace("centre = [0.6, 0.0, -0.399]", "centre = [0.6, 0.0, -0.3]"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not below the end effector"), "{e}");
    let e = load(&base.replace("centre = [0.6, 0.0, -0.399]", "centre = [3.0, 0.0, -0.399]"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not below the end effector"), "{e}");
    let missing = Scenario::from_toml_str(base, std::path::Path::new("s.toml"), |_| {
        impact_map::Robot::from_file(std::path::Path::new("/nope/robot.toml"))
    });
    assert!(matches!(
        missing,
        Err(impact_map::sim::ScenarioError::Robot { .. })
    ));
    let e = load(&base.replace("q = [0.3, -1.2, -0.8]", "q = [0.3, -1.2]"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("initial.q"), "{e}");
}

/// The controller's internal model matters (control/mod.rs): built on `M + B_ρ` the tracking controller
/// reacts to the impact inside the fit window and shifts the fitted gross velocity.
#[test]
fn controller_on_b_rho_shifts_the_fitted_gross_velocity() {
    let sc = planar(AfterImpact::Track);
    let gross = |variant: impact_map::predictor::InertiaVariant| {
        let mut ctl = sc.build_controller().unwrap();
        if let Controller::LineApproach(c) = &mut ctl {
            c.model_inertia = variant;
        }
        let mut sim = Simulator::new(
            sc.robot.clone(),
            sc.environment.clone(),
            ctl,
            sc.q0.clone(),
            sc.qdot0.clone(),
            sc.settings,
        )
        .unwrap();
        sim.run(sc.duration).unwrap();
        let s = summarize(&sim, 0.0).unwrap();
        (
            DVector::from_vec(s.gross_qdot_plus),
            DVector::from_vec(s.qdot_minus),
        )
    };
    let (g_theta, qm) = gross(impact_map::predictor::InertiaVariant::MotorTheta);
    let (g_rho, _) = gross(impact_map::predictor::InertiaVariant::MotorRho);
    let shift = (&g_rho - &g_theta).norm() / (&g_theta - &qm).norm();
    println!(
        "controller on M + B_rho shifts the gross post-impact velocity by {:.1} % of the jump",
        100.0 * shift
    );
    assert!(shift > 0.1, "{shift}");
}

/// `frozen_steps` outside 1..=64 is refused before a run, naming the setting.
#[test]
fn frozen_steps_out_of_range_is_a_bad_setting() {
    for bad in [0, 65, usize::MAX] {
        let mut sc = assets::embedded_scenario("panda_type01").unwrap();
        sc.settings.frozen_steps = bad;
        let e = sc.simulator().err().expect("refused").to_string();
        assert!(e.contains("frozen_steps"), "{bad}: {e}");
    }
    let mut sc = assets::embedded_scenario("panda_type01").unwrap();
    sc.settings.frozen_steps = impact_map::sim::MAX_FROZEN_STEPS;
    assert!(sc.simulator().is_ok());
}
