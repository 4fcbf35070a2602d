//! The Rapier world: the multibody's mass matrix equals CRBA, free motion matches the simulator, the
//! Hunt–Crossley contact matches the simulator's impact, Rapier's rigid contact gives jumps closest to
//! `M + B_θ`, one report per contact start, and the series-elastic couplings conserve energy.
#![cfg(feature = "rapier")]

mod common;

use common::Rng;
use impact_map::assets;
use impact_map::contact::Plate;
use impact_map::control::Controller;
use impact_map::dynamics::{self, Data};
use impact_map::rapier::{ContactMode, Coupling, RapierSettings, RapierWorld};
use impact_map::sim::{SimSettings, Simulator, summarize};
use nalgebra::{DVector, Vector3};

#[test]
fn multibody_mass_matrix_equals_crba() {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut world = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    let model = &sc.robot.model;
    let mut data = Data::new(model);
    let mut rng = Rng(21);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let q = rng.q(model);
        world.set_configuration(&q).unwrap();
        assert!((world.q() - &q).abs().max() < 1e-12);
        let m = dynamics::crba(model, &mut data, &q).unwrap();
        worst = worst.max((world.mass_matrix_from_jacobians() - m).abs().max());
    }
    println!("max |M_rapier - M_crba| = {worst:.3e} kg m^2");
    // measured 1.2e-14 kg m^2 (the book)
    assert!(worst < 4e-14, "{worst}");
}

/// The scenario's environment with the plate out of reach and no joint friction.
fn far_plate(sc: &impact_map::sim::Scenario) -> impact_map::sim::Environment {
    let mut env = sc.environment.clone();
    env.joint_friction = None;
    env.plate = Plate::new(
        Vector3::new(0.0, 0.0, -5.0),
        Vector3::new(1.0, 1.0, 0.1),
        Vector3::zeros(),
    );
    env
}

/// Free motion (no contact, the push of panda_type01, then gravity compensation) for 0.2 s: Rapier's
/// semi-implicit Euler against the simulator with exact stages (its own error is 3e-8 rad:
/// `tests/simulator.rs`). The default implicit coupling, one 250 µs pipeline step per period: 9.81e-5
/// rad, and halving the step halves it (4.90e-5: first order, Rapier's integrator). The explicit
/// couplings with 4 × 62.5 µs steps: leapfrog 1.63e-4 rad, halving divides by ≈ 3.8 (4.32e-5: second
/// order); classic 3.03e-4 rad, by ≈ 2.7 (1.13e-4). The bounds are about 3× the measured values, so
/// they bound the integration error of each scheme, not a model mismatch.
#[test]
fn free_motion_matches_the_simulator() {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let env = far_plate(&sc);
    let mut sim = Simulator::new(
        sc.robot.clone(),
        env.clone(),
        sc.build_controller().unwrap(),
        sc.q0.clone(),
        sc.qdot0.clone(),
        // the reference: the simulator with the link dynamics exact at every stage (ABA), RK4 at 250 µs
        SimSettings::exact_stages(),
    )
    .unwrap();
    sim.run(0.2).unwrap();
    let diff = |subs: usize, coupling: Coupling| {
        let s = RapierSettings {
            coupling_substeps: subs,
            coupling,
            ..Default::default()
        };
        let mut w = RapierWorld::new(
            sc.robot.clone(),
            env.clone(),
            sc.build_controller().unwrap(),
            &sc.q0,
            &sc.qdot0,
            &SimSettings::default(),
            s,
        )
        .unwrap();
        w.run(0.2).unwrap();
        (w.q() - sim.q()).abs().max()
    };
    let travel = (sim.q() - &sc.q0).abs().max();
    // (coupling, sub-steps, bound on the difference, bound on the halving ratio)
    for (coupling, subs, bound, ratio_bound) in [
        (Coupling::Implicit, 1, 3e-4, 0.6),
        (Coupling::Leapfrog, 4, 5e-4, 0.35),
        (Coupling::Classic, 4, 9e-4, 0.5),
    ] {
        let (d, d2) = (diff(subs, coupling), diff(2 * subs, coupling));
        println!(
            "{coupling:?}: free motion over 0.2 s (travel {travel:.4} rad): max |q_rapier - q_sim| = {d:.3e} rad ({subs} sub-steps), {d2:.3e} ({}), ratio {:.3}",
            2 * subs,
            d2 / d
        );
        assert!(d < bound, "{coupling:?}: {d}");
        assert!(
            d2 < ratio_bound * d,
            "{coupling:?}: convergence {d2} vs {d}"
        );
    }
    let default = RapierSettings::default();
    assert_eq!(
        (default.coupling, default.coupling_substeps),
        (Coupling::Implicit, 1)
    );
}

/// An undamped passive SEA arm (no torque loop, no command, no contact) in Rapier: link, motor, spring
/// and gravity energy stays close to its start over 1 s with both couplings, and the error is first
/// order in the step (Rapier's semi-implicit Euler; the implicit coupling's spring is Newmark's average
/// acceleration, which adds no damping of its own). Measured: explicit classic, 4 × 62.5 µs, 2.6e-4 of
/// the largest kinetic energy; implicit, one 250 µs step, 1.5e-3, and 7.5e-4 with two steps.
#[test]
fn sea_coupling_conserves_energy() {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut robot = sc.robot.clone();
    for a in &mut robot.actuators.joints {
        a.damping = 0.0;
        a.torque_gain = 0.0;
        a.apparent_inertia = a.motor_inertia;
    }
    let model = &robot.model;
    let run = |coupling: Coupling, subs: usize| {
        let mut w = RapierWorld::new(
            robot.clone(),
            far_plate(&sc),
            Controller::Passive,
            &sc.q0,
            &sc.qdot0,
            &SimSettings::default(),
            RapierSettings {
                coupling,
                coupling_substeps: subs,
                ..Default::default()
            },
        )
        .unwrap();
        let mut data = Data::new(model);
        let mut energy = |w: &RapierWorld| {
            let (q, qd, a) = (w.q().clone(), w.qdot().clone(), w.actuators());
            let mut e = dynamics::kinetic_energy(model, &mut data, &q, &qd).unwrap()
                + dynamics::potential_energy(model, &mut data, &q).unwrap();
            for (i, p) in robot.actuators.joints.iter().enumerate() {
                e += 0.5 * p.motor_inertia * a.theta_dot[i].powi(2)
                    + 0.5 * p.stiffness * (a.theta[i] - q[i]).powi(2);
            }
            e
        };
        let e0 = energy(&w);
        let mut data2 = Data::new(model);
        let (mut worst, mut kin): (f64, f64) = (0.0, 0.0);
        for _ in 0..100 {
            w.run(w.time() + 0.01).unwrap();
            worst = worst.max((energy(&w) - e0).abs());
            kin = kin.max(dynamics::kinetic_energy(model, &mut data2, w.q(), w.qdot()).unwrap());
        }
        println!(
            "passive SEA arm in Rapier, {coupling:?} x{subs}: max |dE| = {worst:.3e} J over 1 s, max kinetic {kin:.3} J, ratio {:.2e}",
            worst / kin
        );
        assert!(kin > 1.0, "the arm falls");
        worst / kin
    };
    let classic = run(Coupling::Classic, 4);
    assert!(classic < 7.5e-4, "{classic}");
    let (one, two) = (run(Coupling::Implicit, 1), run(Coupling::Implicit, 2));
    assert!(one < 4.5e-3, "{one}");
    assert!(two < 0.6 * one, "first order: {two} vs {one}");
}

/// `panda_type01` and its Rapier world with the contact law `mode`.
fn type01_world(mode: ContactMode) -> (impact_map::sim::Scenario, RapierWorld) {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let w = RapierWorld::from_scenario(
        &sc,
        RapierSettings {
            contact: mode,
            ..Default::default()
        },
    )
    .unwrap();
    (sc, w)
}

fn rapier_report(mode: ContactMode) -> (impact_map::rapier::ImpactReport, usize) {
    let (sc, mut w) = type01_world(mode);
    w.run(sc.duration).unwrap();
    let reports = w.take_reports();
    assert_eq!(
        reports.len(),
        1,
        "{mode:?}: one report per impact ({} contact starts)",
        w.contact_starts()
    );
    let r = reports.into_iter().next().unwrap();
    for v in [
        &r.qdot_minus,
        &r.simulated_qdot_plus,
        &r.predicted_qdot_plus.link,
        &r.predicted_qdot_plus.rho,
        &r.predicted_qdot_plus.theta,
        &r.abs_error_deg_s.theta,
    ] {
        assert!(v.iter().all(|x| x.is_finite()));
    }
    (r, w.contact_starts())
}

/// `panda_type01` run through the flexible-joint simulator (Hunt–Crossley contact), and its summary.
fn type01_simulator_summary() -> (impact_map::sim::Scenario, impact_map::sim::ImpactSummary) {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut sim = sc.simulator().unwrap();
    sim.run(sc.duration).unwrap();
    let s = summarize(&sim, sc.environment.friction.mu).unwrap();
    (sc, s)
}

/// `|a − b|` per joint [°/s] of two velocities [rad/s].
fn abs_diff_deg(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs().to_degrees())
        .collect()
}

/// The gross q̇⁺ of a Hunt–Crossley impact in Rapier against the simulator's (issue 13: within 0.4 °/s per
/// joint), with the default implicit coupling and with the explicit one. Measured: 0.043 °/s (implicit,
/// the contact force in its solve, one step per radian of the contact's fastest rate; contact start
/// 0.003 ms from the simulator's) and 0.021 °/s (explicit, 1.0 ms late); the bounds are about 3×, and the
/// start within two 250 µs periods for the implicit coupling.
#[test]
fn hunt_crossley_in_rapier_matches_the_simulator_per_joint() {
    let (sc, s) = type01_simulator_summary();
    for (base, bound, start_bound) in [
        (RapierSettings::default(), 0.13, 0.5e-3),
        // the explicit coupling's coarser free motion (test above) shifts the slow approach (3.3 cm/s
        // along the normal) by tens of µm, i.e. the contact by about a millisecond
        (RapierSettings::explicit(), 0.06, 3e-3),
    ] {
        let mut w = RapierWorld::from_scenario(
            &sc,
            RapierSettings {
                contact: ContactMode::HuntCrossley,
                ..base
            },
        )
        .unwrap();
        w.run(sc.duration).unwrap();
        let reports = w.take_reports();
        assert_eq!(reports.len(), 1, "{:?}", base.coupling);
        let r = &reports[0];
        let d = abs_diff_deg(&r.simulated_qdot_plus, &s.gross_qdot_plus);
        println!(
            "{:?}: HC gross qdot+ Rapier vs simulator [deg/s]: {d:.3?}; contact time {:.5} vs {:.5}",
            base.coupling, r.time, s.contact_time
        );
        assert!(d.iter().all(|&x| x < bound), "{:?}: {d:?}", base.coupling);
        assert!(
            (r.time - s.contact_time).abs() < start_bound,
            "{:?}: contact at {} vs {}",
            base.coupling,
            r.time,
            s.contact_time
        );
    }
}

/// Rapier's speculative contact stops the sphere in the step before it would pass the plate, while
/// the contact point is still apart. The contact start must be that step, so that the report's q̇⁻ is
/// the ante-impact velocity (regression: with one pipeline step per period it was found a period late,
/// after the impulse: q̇⁻ off by 1.7 °/s on joint 6 against the simulator's; now 0.04 °/s at most).
#[test]
fn rigid_contact_start_is_the_step_of_the_speculative_impulse() {
    let (r, _) = rapier_report(ContactMode::Rapier);
    let (_, s) = type01_simulator_summary();
    let d = abs_diff_deg(&r.qdot_minus, &s.qdot_minus);
    println!(
        "rigid contact: qdot- Rapier vs simulator [deg/s] {d:.3?}; start {:.5} vs {:.5}",
        r.time, s.contact_time
    );
    assert!(d.iter().all(|&x| x < 0.12), "{d:?}");
    assert!((r.time - s.contact_time).abs() < 0.5e-3);
}

#[test]
fn rigid_contact_jump_is_closest_to_m_plus_b_theta() {
    let (r, starts) = rapier_report(ContactMode::Rapier);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (l, rho, th) = (
        norm(&r.abs_error_deg_s.link),
        norm(&r.abs_error_deg_s.rho),
        norm(&r.abs_error_deg_s.theta),
    );
    println!(
        "Rapier rigid contact ({starts} contact starts): error norms [deg/s] M {l:.2}, M+B_rho {rho:.2}, M+B_theta {th:.2}"
    );
    println!(
        "per joint theta {:.2?}\n          rho {:.2?}\n         link {:.2?}",
        r.abs_error_deg_s.theta, r.abs_error_deg_s.rho, r.abs_error_deg_s.link
    );
    assert!(th < rho && th < l);
    let json = serde_json::to_value(&r).unwrap();
    for k in ["time", "qdot_minus", "simulated_qdot_plus"] {
        assert!(json.get(k).is_some());
    }
    for k in ["link", "rho", "theta"] {
        assert!(json["predicted_qdot_plus"][k].is_array() && json["abs_error_deg_s"][k].is_array());
    }
}

#[test]
fn contact_chatter_gives_no_duplicate_reports() {
    // a sphere resting on the plate after the impact touches it again and again; only the first start is an impact
    // type 3 with Rapier's rigid contact touches the plate twice within 1 s (measured: 2 starts)
    let sc = assets::embedded_scenario("panda_type03").unwrap();
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    w.run(1.0).unwrap();
    let reports = w.take_reports();
    println!(
        "type 3: {} contact starts, {} reports",
        w.contact_starts(),
        reports.len()
    );
    assert!(!reports.is_empty());
    assert!(
        w.contact_starts() > reports.len(),
        "chatter happened: more contact starts ({}) than reports ({})",
        w.contact_starts(),
        reports.len()
    );
    for pair in reports.windows(2) {
        assert!(
            pair[1].time - pair[0].time >= 0.1,
            "reports at least a fit window apart"
        );
    }
}

/// The monitor's debouncing, driven directly: starts while sampling and starts within 10 ms of the end
/// of the previous contact are chatter; a start after a longer separation is a new impact.
#[test]
fn monitor_reports_once_per_impact() {
    use impact_map::rapier::ImpactMonitor;
    let robot = assets::panda().unwrap();
    let mut m = ImpactMonitor::new(&robot).unwrap();
    let q = DVector::from_vec(vec![0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]);
    let qd = DVector::from_vec(vec![0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0]);
    let (p, n) = (Vector3::new(0.5, 0.0, 0.2), Vector3::z());
    assert!(m.contact_started(&robot, 0.100, &q, &qd, p, n, 0.3, 0.0));
    m.contact_ended(0.101);
    assert!(
        !m.contact_started(&robot, 0.102, &q, &qd, p, n, 0.3, 0.0),
        "while sampling"
    );
    let mut reports = 0;
    let mut t = 0.100;
    while t < 0.2005 {
        t += 2.5e-4;
        reports += usize::from(m.sample(t, &q).is_some());
    }
    assert_eq!(reports, 1);
    m.contact_ended(0.2010);
    assert!(
        !m.contact_started(&robot, 0.2050, &q, &qd, p, n, 0.3, 0.0),
        "4 ms after the end: chatter"
    );
    m.contact_ended(0.2060);
    assert!(
        m.contact_started(&robot, 0.2500, &q, &qd, p, n, 0.3, 0.0),
        "44 ms after: a new impact"
    );
}

/// The contact state's impulse `∫ f_n dt` of the first contact, with Rapier's rigid solver and with the
/// Hunt–Crossley force law (6): it never decreases, the contact has a start and an end, and the
/// impulse lies between the rigid map's `Λ_N` with the links alone (`M`: nothing behind the springs
/// takes part) and with the motors rigidly attached (`M + B_ρ`), within 5 %. On `panda_type01`:
/// rigid 0.116 N s over a 14.3 ms first contact (0.078 N s on 2026-12-15 with the explicit coupling and
/// the earlier contact-start test), Hunt–Crossley 0.122 N s over 5.5 ms (`Λ_N`: M 0.077, M + B_θ 0.104,
/// M + B_ρ 0.134): the springs add to the impulse while the contact lasts.
#[test]
fn first_contact_impulse_lies_between_the_link_and_rigid_motor_maps() {
    let mut totals = Vec::new();
    let mut bounds = Vec::new();
    for mode in [ContactMode::Rapier, ContactMode::HuntCrossley] {
        let (sc, mut w) = type01_world(mode);
        let mut reports = Vec::new();
        let mut last = 0.0;
        let mut history = Vec::new();
        let mut first = None;
        while w.time() < sc.duration && first.is_none() {
            assert!(
                w.contact_starts() > 0 || w.contact().is_none(),
                "no contact state before the first contact"
            );
            w.step().unwrap();
            reports.extend(w.take_reports());
            if let Some(c) = w.contact() {
                assert!(c.impulse >= last - 1e-12, "the impulse never decreases");
                last = c.impulse;
                let dt = w.time() - c.start_time;
                let marks = [0.5e-3, 1e-3, 2e-3, 3e-3];
                if history.len() < marks.len() && dt >= marks[history.len()] {
                    history.push(format!("{:.2} ms: {:.3}", dt * 1e3, c.impulse));
                }
                if let Some(end) = c.end_time {
                    assert!(end > c.start_time && end - c.start_time < 0.02);
                    first = Some(*c);
                }
            }
        }
        let c = first.expect("the first contact ends (the sphere bounces)");
        while reports.is_empty() {
            w.step().unwrap();
            reports.extend(w.take_reports());
        }
        let p = reports[0].predicted_normal_impulse;
        let pred = [p.link, p.rho, p.theta];
        assert!(pred.iter().all(|p| p.is_finite() && *p > 0.0));
        println!(
            "{mode:?}: first contact {:.2} ms, impulse {:.3} N s ({}); rigid map Lambda_N: M {:.3}, M+B_rho {:.3}, M+B_theta {:.3} N s",
            (c.end_time.unwrap() - c.start_time) * 1e3,
            c.impulse,
            history.join(", "),
            pred[0],
            pred[1],
            pred[2]
        );
        totals.push(c.impulse);
        bounds.push((pred[0], pred[1]));
    }
    for (t, (lo, hi)) in totals.iter().zip(&bounds) {
        assert!(
            *t > 0.95 * lo && *t < 1.05 * hi,
            "first-contact impulse {t} N s outside [M {lo}, M + B_rho {hi}]"
        );
    }
}

/// Regression: the Rapier world ignored the scenario's joint friction. With Gaz et al.'s Panda friction on both
/// simulators (free motion, 0.2 s), Rapier follows the simulator as closely as without friction, and
/// the friction moves both by much more than their difference.
#[test]
fn rapier_world_applies_the_scenario_joint_friction_like_the_simulator() {
    use impact_map::sim::JointFriction;
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut env = far_plate(&sc);
    let run_rapier = |env: &impact_map::sim::Environment| {
        let mut w = RapierWorld::new(
            sc.robot.clone(),
            env.clone(),
            sc.build_controller().unwrap(),
            &sc.q0,
            &sc.qdot0,
            &SimSettings::default(),
            RapierSettings::default(),
        )
        .unwrap();
        w.run(0.2).unwrap();
        w.q().clone()
    };
    let free = run_rapier(&env);
    env.joint_friction = Some(JointFriction::gaz2019_panda());
    let rapier = run_rapier(&env);
    let mut sim = Simulator::new(
        sc.robot.clone(),
        env.clone(),
        sc.build_controller().unwrap(),
        sc.q0.clone(),
        sc.qdot0.clone(),
        SimSettings::default(),
    )
    .unwrap();
    sim.run(0.2).unwrap();
    let d = (&rapier - sim.q()).abs().max();
    let effect = (&rapier - &free).abs().max();
    println!(
        "joint friction over 0.2 s: moves q by {effect:.3e} rad; Rapier vs simulator {d:.3e} rad"
    );
    assert!(d < 2e-3, "{d}");
    assert!(effect > 3.0 * d, "friction applied: {effect} vs {d}");
}

/// Regression (issue 14, class 9): the Rapier world recorded at 1 kHz without a limit (≈ 1.5 GB per
/// simulated hour). The recording is a ring of `max_record_samples`: it keeps the latest samples.
#[test]
fn the_recording_is_bounded() {
    use impact_map::rapier::{RapierSettings, RapierWorld};
    let sc = impact_map::assets::embedded_scenario("planar_rrr_30deg").unwrap();
    let mut world = RapierWorld::from_scenario(
        &sc,
        RapierSettings {
            max_record_samples: 100,
            ..Default::default()
        },
    )
    .unwrap();
    world.run(0.45).unwrap();
    let r = world.recording();
    assert!(r.len() <= 100 && r.len() >= 90, "{} samples", r.len());
    assert_eq!(r.q.len(), r.len() * r.n);
    // the latest samples are kept
    assert!(
        (r.t.last().unwrap() - 0.45).abs() < 2e-3,
        "{:?}",
        r.t.last()
    );
    assert!(r.t.windows(2).all(|w| w[1] > w[0]));
}

/// `RapierWorld::check_scenario` (the plugin's check before it spawns a robot, without a build)
/// accepts what `from_scenario` builds and refuses what it refuses, with the same message.
#[test]
fn check_scenario_agrees_with_a_build() {
    for name in impact_map::assets::scenario_names() {
        let sc = impact_map::assets::embedded_scenario(name).unwrap();
        RapierWorld::check_scenario(&sc, &RapierSettings::default()).unwrap();
    }
    let sc = impact_map::assets::embedded_scenario("panda_type01").unwrap();
    for bad in [
        RapierSettings {
            physics_hz: 0.0,
            ..Default::default()
        },
        RapierSettings {
            physics_hz: 3000.0,
            ..Default::default()
        },
        RapierSettings {
            restitution: 2.0,
            ..Default::default()
        },
    ] {
        let checked = RapierWorld::check_scenario(&sc, &bad)
            .unwrap_err()
            .to_string();
        let built = RapierWorld::from_scenario(&sc, bad)
            .err()
            .unwrap()
            .to_string();
        assert_eq!(checked, built);
    }
}
