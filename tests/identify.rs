//! Identification of K_T / b_theta and mu from recorded impacts (issue 17): the map's sensitivities
//! against finite differences, recovery of known parameters from simulated campaigns, intervals that
//! contain the truth, and a rank-deficient case that is reported rather than answered.

use impact_map::analysis::{self, IdentifySettings, ImpactSample, ParameterSet};
use impact_map::assets;
use impact_map::campaign::{self, CampaignSettings, SimulatedModel, WorldVariation};
use impact_map::predictor::{Contact, PredictorData, PredictorSettings, predict_with_sensitivity};
use nalgebra::DVector;

/// Central differences of q̇⁺ against the analytic sensitivities, for every parameter, over states
/// that slide and states with little slip, μ = 0 (right derivative) and μ > 0, e = 0 and e > 0.
#[test]
fn sensitivities_match_central_differences() {
    let robot = assets::panda().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    let b0 = robot.actuators.b_theta();
    let mut checked = 0;
    let states = [
        (
            [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785],
            [0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0],
        ),
        (
            [0.1, -0.3, 0.2, -1.9, 0.1, 1.7, 0.6],
            [0.2, 0.4, -0.3, 0.4, 0.1, -0.2, 0.1],
        ),
        (
            [0.0, 0.0, 0.0, -1.571, 0.0, 1.571, 0.785],
            [0.0, 0.3, 0.0, 0.3, 0.0, -0.2, 0.0],
        ),
        (
            [-0.4, 0.5, 0.3, -1.2, -0.2, 1.9, 0.2],
            [0.3, 0.6, 0.1, 0.5, -0.2, 0.1, 0.3],
        ),
    ];
    let mut worst = 0.0f64;
    for (q, qd) in states {
        let q = DVector::from_column_slice(&q);
        let qd = DVector::from_column_slice(&qd);
        for (mu, e) in [(0.0, 0.0), (0.3, 0.0), (0.45, 0.2)] {
            let s = PredictorSettings {
                mu,
                restitution: e,
                ..Default::default()
            };
            let Ok(sens) =
                predict_with_sensitivity(&robot.model, &mut data, &q, &qd, &contact, &s, &b0)
            else {
                continue;
            };
            if !sens.impact {
                continue;
            }
            let at = |data: &mut PredictorData, s: &PredictorSettings, b: &DVector<f64>| {
                predict_with_sensitivity(&robot.model, data, &q, &qd, &contact, s, b)
                    .unwrap()
                    .qdot_plus
            };
            let scale = sens.qdot_plus.amax().max(1e-3);
            let mut check = |fd: DVector<f64>, an: DVector<f64>, what: &str| {
                let err = (&fd - &an).amax() / scale;
                worst = worst.max(err);
                assert!(
                    err < 1e-6,
                    "{what}: fd {fd:?} vs analytic {an:?} (mu {mu}, e {e})"
                );
            };
            for j in 0..7 {
                let h = 1e-6 * b0[j];
                let (mut bp, mut bm) = (b0.clone(), b0.clone());
                bp[j] += h;
                bm[j] -= h;
                let fd = (at(&mut data, &s, &bp) - at(&mut data, &s, &bm)) / (2.0 * h);
                check(
                    fd,
                    sens.d_motor_inertia.column(j).into_owned(),
                    &format!("b[{j}]"),
                );
            }
            let h = 1e-7;
            // at mu = 0 the right-hand difference (friction turns on along -u_T)
            let (sp, sm) = (
                PredictorSettings { mu: mu + h, ..s },
                PredictorSettings {
                    mu: if mu == 0.0 { mu } else { mu - h },
                    ..s
                },
            );
            let denom = if mu == 0.0 { h } else { 2.0 * h };
            let fd = (at(&mut data, &sp, &b0) - at(&mut data, &sm, &b0)) / denom;
            let tol_scale = if mu == 0.0 { 1e3 } else { 1.0 }; // one-sided: O(h) error
            let err = (&fd - &sens.d_mu).amax() / scale;
            assert!(err < 1e-6 * tol_scale, "mu: fd {fd:?} vs {:?}", sens.d_mu);
            let (ep, em) = (
                PredictorSettings {
                    restitution: e + h,
                    ..s
                },
                PredictorSettings {
                    restitution: if e == 0.0 { e } else { e - h },
                    ..s
                },
            );
            let denom = if e == 0.0 { h } else { 2.0 * h };
            let fd = (at(&mut data, &ep, &b0) - at(&mut data, &em, &b0)) / denom;
            check(fd, sens.d_restitution.clone(), "e");
            checked += 1;
        }
    }
    assert!(checked >= 8, "only {checked} impacting cases checked");
    eprintln!("worst relative sensitivity error {worst:.2e} over {checked} cases");
}

/// The samples of a simulated campaign (all ten types, `reps` repetitions) in a world whose robot
/// has K_T × `kt_factor` and whose plate has `mu`.
fn campaign_samples(
    model: SimulatedModel,
    types: Vec<u32>,
    reps: usize,
    seed: u64,
    kt_factor: f64,
    mu: f64,
) -> Vec<ImpactSample> {
    let settings = CampaignSettings {
        types,
        reps,
        seed,
        world: WorldVariation {
            plate_mu: Some(mu),
            torque_gain: None,
            torque_gain_factor: kt_factor,
            motor_inertia_factor: 1.0,
            model,
        },
    };
    let result = campaign::run_shard(&settings, 1, 1, &|| {});
    campaign::impact_samples(&result).unwrap()
}

/// Known K_T and mu come back from recordings of simulated campaigns, from a start (K_T = 0, mu = 0.1)
/// that does not know them. Data from the rigid model (8) with M + B_theta (the map's own physics,
/// through the Sec. IV pipeline: detector, q̇⁻, 100 ms cubic fit, sensor noise): K_T within 10 %
/// (measured -0.9 ... -3.9 %, the pipeline's bias: on exact impacts the estimator is exact, test above),
/// mu within 0.03 (measured 0.002) and inside its interval. The K_T interval does not cover that bias
/// (the book, "Identifying K_T and μ").
#[test]
fn recovers_known_torque_gain_and_friction_from_rigid_model_recordings() {
    let robot = assets::panda().unwrap();
    for (kt_factor, mu) in [(1.0 / 3.0, 0.45), (2.0, 0.2)] {
        let samples = campaign_samples(
            SimulatedModel::Rigid,
            (1..=10).collect(),
            3,
            1,
            kt_factor,
            mu,
        );
        assert!(samples.len() >= 25, "{} impacts", samples.len());
        let id = analysis::identify(&robot, &samples, &IdentifySettings::default()).unwrap();
        let kt_true = 3.0 * kt_factor;
        let (kt, m) = (&id.estimates[0], &id.estimates[1]);
        eprintln!(
            "rigid data, truth K_T {kt_true}, mu {mu}: K_T {:.3} {:?}, mu {:.4} {:?}, rms {:.3} deg/s",
            kt.value, kt.interval_95, m.value, m.interval_95, id.residual_rms_deg_s
        );
        assert!(
            (kt.value - kt_true).abs() < 0.1 * kt_true,
            "K_T {} vs {kt_true}",
            kt.value
        );
        assert!((m.value - mu).abs() < 0.03, "mu {} vs {mu}", m.value);
        let (lo, hi) = m.interval_95.unwrap();
        assert!(lo <= mu && mu <= hi, "mu interval {lo}..{hi} misses {mu}");
    }
}

/// From Model A recordings (the flexible-joint physics) the map with e = 0 mistakes the simulated
/// impacts' small apparent restitution for a lighter motor: K_T comes out 14-38 % high. With e
/// identified too, K_T comes back within 15 % (measured -2 ... -10 %) and mu within 0.03 for
/// mu <= 0.3 (measured 0.009), with e ≈ 0.12-0.13.
#[test]
fn model_a_recordings_need_restitution_for_the_torque_gain() {
    let robot = assets::panda().unwrap();
    let samples = campaign_samples(SimulatedModel::Flexible, (1..=10).collect(), 3, 1, 2.0, 0.2);
    let e_fixed = analysis::identify(
        &robot,
        &samples,
        &IdentifySettings {
            bootstrap: 0,
            ..Default::default()
        },
    )
    .unwrap();
    let with_e = analysis::identify(
        &robot,
        &samples,
        &IdentifySettings {
            parameters: vec![
                ParameterSet::TorqueGain,
                ParameterSet::Mu,
                ParameterSet::Restitution,
            ],
            bootstrap: 0,
            ..Default::default()
        },
    )
    .unwrap();
    let (k0, k1, m1, e1) = (
        e_fixed.estimates[0].value,
        with_e.estimates[0].value,
        with_e.estimates[1].value,
        with_e.estimates[2].value,
    );
    eprintln!(
        "Model A, truth K_T 6, mu 0.2: e = 0 gives K_T {k0:.3}; e free gives K_T {k1:.3}, mu {m1:.4}, e {e1:.3}"
    );
    assert!(k0 > 6.0 * 1.1, "the e = 0 bias is gone? K_T {k0}");
    assert!((k1 - 6.0).abs() < 0.15 * 6.0, "K_T {k1}");
    assert!((m1 - 0.2).abs() < 0.03, "mu {m1}");
    assert!((0.02..0.3).contains(&e1), "e {e1}");
    assert!(with_e.residual_rms_deg_s < e_fixed.residual_rms_deg_s);
}

/// Impacts of one direction only (types 1-4, the forward motions of Table II) move joints 2, 4 and 6
/// and barely the others: per-joint b_theta of the still joints is not determined, and the report
/// says so (no interval) instead of answering.
#[test]
fn one_direction_leaves_per_joint_inertias_undetermined_and_says_so() {
    let robot = assets::panda().unwrap();
    let samples = campaign_samples(SimulatedModel::Flexible, vec![1, 2, 3, 4], 2, 1, 1.0, 0.3);
    let s = IdentifySettings {
        parameters: vec![ParameterSet::MotorInertiaPerJoint, ParameterSet::Mu],
        bootstrap: 40,
        ..Default::default()
    };
    let id = analysis::identify(&robot, &samples, &s).unwrap();
    eprintln!("{}", id.identifiability.verdict);
    eprintln!(
        "relative singular values {:?}",
        id.identifiability.relative_singular_values
    );
    assert!(
        !id.identifiability.undetermined.is_empty()
            || !id.identifiability.poorly_determined.is_empty(),
        "a one-direction campaign must leave a combination undetermined or poorly determined"
    );
    // measured: the fit stops at its iteration cap with b_theta[3] at 0, which the verdict says
    let v = &id.identifiability.verdict;
    assert!(
        ["NOT IDENTIFIABLE", "POORLY", "NOT CONVERGED", "AT A BOUND"]
            .iter()
            .any(|p| v.starts_with(p)),
        "{v}"
    );
    for e in &id.estimates {
        if !e.determined {
            assert!(
                e.interval_95.is_none() && e.std_error.is_none(),
                "{} answered",
                e.name
            );
        }
    }
}

#[test]
fn bad_identifications_are_refused() {
    let robot = assets::panda().unwrap();
    let s = IdentifySettings {
        parameters: vec![ParameterSet::TorqueGain, ParameterSet::MotorInertiaPerJoint],
        ..Default::default()
    };
    let one = ImpactSample {
        label: "x".into(),
        group: String::new(),
        q: vec![0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785],
        qdot_minus: vec![0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0],
        qdot_plus: vec![0.0; 7],
        normal: [0.0, 0.0, 1.0],
    };
    let e = analysis::identify(&robot, std::slice::from_ref(&one), &s)
        .unwrap_err()
        .to_string();
    assert!(e.contains("same inertia"), "{e}");
    let e = analysis::identify(&robot, &[], &IdentifySettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("0 impacts"), "{e}");
    let mut nan = one.clone();
    nan.qdot_plus[3] = f64::NAN;
    let e = analysis::identify(&robot, &[nan], &IdentifySettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("qdot_plus[3]") && e.contains("'x'"), "{e}");
}

/// On exact data (the rigid model (8)'s own impacts: q, q̇⁻ and q̇⁺ at the impact of each type, no
/// detector, no fit, no noise) the estimator returns the simulated K_T and μ to solver precision: a
/// check of the estimator alone (the data satisfy its model by construction). K_T = 6, μ = 0.45,
/// started from K_T = 0, μ = 0.1.
#[test]
fn exact_rigid_impacts_give_the_parameters_back_to_solver_precision() {
    use impact_map::predictor::InertiaVariant;
    let robot = assets::panda().unwrap();
    let world = WorldVariation {
        plate_mu: Some(0.45),
        torque_gain_factor: 2.0,
        ..Default::default()
    };
    let mut samples = Vec::new();
    for ty in 1..=10u32 {
        let sc = campaign::varied_scenario(ty, 0, 1).unwrap();
        let sim_world = campaign::simulated_world(&sc, &world).unwrap();
        let mut sim = sim_world
            .rigid_simulator(InertiaVariant::MotorTheta)
            .unwrap();
        sim.run(sc.duration).unwrap();
        let i = sim.impact().expect("every type hits the plate");
        let n = sc.environment.plate.pose.rotation * nalgebra::Vector3::z();
        samples.push(ImpactSample {
            label: format!("type {ty}"),
            group: String::new(),
            q: i.q.as_slice().to_vec(),
            qdot_minus: i.qdot_minus.as_slice().to_vec(),
            qdot_plus: i.qdot_plus.as_slice().to_vec(),
            normal: [n.x, n.y, n.z],
        });
    }
    let id = analysis::identify(
        &robot,
        &samples,
        &IdentifySettings {
            bootstrap: 0,
            ..Default::default()
        },
    )
    .unwrap();
    let (kt, mu) = (id.estimates[0].value, id.estimates[1].value);
    eprintln!(
        "exact data: K_T {kt}, mu {mu}, rms {:.2e} deg/s",
        id.residual_rms_deg_s
    );
    assert!((kt - 6.0).abs() < 1e-6, "K_T {kt}");
    assert!((mu - 0.45).abs() < 1e-8, "mu {mu}");
    assert!(id.residual_rms_deg_s < 1e-8);
}

/// The exact impacts (q, q̇⁻, normal) of the ten types at the rigid model's impact, with q̇⁺ from the map
/// at `K_T` = `kt` on every joint and μ = `mu`: data the map explains exactly.
fn exact_map_impacts(kt: f64, mu: f64) -> Vec<ImpactSample> {
    use impact_map::predictor::{InertiaVariant, predict};
    let mut robot = assets::panda().unwrap();
    for a in &mut robot.actuators.joints {
        a.torque_gain = kt;
        a.apparent_inertia = a.motor_inertia / (1.0 + kt);
    }
    let mut data = PredictorData::new(&robot).unwrap();
    let mut out = Vec::new();
    for ty in 1..=10u32 {
        let sc = campaign::varied_scenario(ty, 0, 1).unwrap();
        let mut sim = sc.rigid_simulator(InertiaVariant::MotorTheta).unwrap();
        sim.run(sc.duration).unwrap();
        let i = sim.impact().expect("every type hits the plate");
        let n = sc.environment.plate.pose.rotation * nalgebra::Vector3::z();
        let contact = Contact::end_effector(&robot, nalgebra::Unit::new_normalize(n));
        let settings = PredictorSettings {
            mu,
            ..Default::default()
        };
        let p = predict(
            &robot.model,
            &mut data,
            &i.q,
            &i.qdot_minus,
            &contact,
            &settings,
        )
        .unwrap();
        out.push(ImpactSample {
            label: format!("type {ty}"),
            group: format!("type {ty}"),
            q: i.q.as_slice().to_vec(),
            qdot_minus: i.qdot_minus.as_slice().to_vec(),
            qdot_plus: p.qdot_plus.as_slice().to_vec(),
            normal: [n.x, n.y, n.z],
        });
    }
    out
}

/// Cross-check of the calibration's machinery on a binding function known in closed form: a
/// "simulator" whose world with (K_T, μ) produces exact map impacts at (0.8 K_T, 0.9 μ), so the map's
/// fit of it is exactly b(K_T, μ) = (0.8 K_T, 0.9 μ). Data from the world (6, 0.45) are exact impacts
/// at (4.8, 0.405); the calibration must return (6, 0.45) and the bias (−1.2, −0.045).
#[test]
fn calibration_inverts_a_known_binding_function() {
    let robot = assets::panda().unwrap();
    let data = exact_map_impacts(0.8 * 6.0, 0.9 * 0.45);
    let sim = |w: &analysis::WorldParameters, _s: usize| -> Result<Vec<ImpactSample>, String> {
        Ok(exact_map_impacts(
            0.8 * w.torque_gain.unwrap(),
            0.9 * w.mu.unwrap(),
        ))
    };
    let c = analysis::identify_calibrated(
        &robot,
        &data,
        &IdentifySettings {
            bootstrap: 0,
            ..Default::default()
        },
        &analysis::CalibrationSettings {
            simulations: 1,
            ..Default::default()
        },
        &sim,
    )
    .unwrap();
    let (kt, mu) = (c.estimates[0].value, c.estimates[1].value);
    eprintln!(
        "known binding: K_T {kt}, mu {mu}, bias {:?}, B {:?}, {} iterations",
        c.bias, c.binding_jacobian, c.iterations
    );
    assert!(c.converged);
    assert!((kt - 6.0).abs() < 1e-5, "K_T {kt}");
    assert!((mu - 0.45).abs() < 1e-6, "mu {mu}");
    assert!((c.bias[0] + 1.2).abs() < 1e-5 && (c.bias[1] + 0.045).abs() < 1e-6);
    assert!((c.binding_jacobian[0][0] - 0.8).abs() < 1e-5);
    assert!((c.binding_jacobian[1][1] - 0.9).abs() < 1e-5);
}

/// Model A data (the flexible-joint physics), K_T = 6 and plate μ = 0.45: the map's own fit (K_T, μ
/// and e) puts μ at ≈ 0.38 (the compliant impact does not slide throughout); calibrated by simulating
/// the same experiments in Model A (seeds independent of the data's, started from the map's fit),
/// K_T comes back within 10 % and μ within 0.03, each inside its interval. Measured: the book,
/// "Calibrated by simulation".
#[test]
fn calibration_recovers_model_a_friction_and_torque_gain() {
    let robot = assets::panda().unwrap();
    let types: Vec<u32> = (1..=10).collect();
    let samples = campaign_samples(SimulatedModel::Flexible, types.clone(), 2, 1, 2.0, 0.45);
    let settings = IdentifySettings {
        parameters: vec![
            ParameterSet::TorqueGain,
            ParameterSet::Mu,
            ParameterSet::Restitution,
        ],
        bootstrap: 100,
        ..Default::default()
    };
    let sim = campaign::calibration_simulator(
        types,
        2,
        WorldVariation::default(),
        campaign::CALIBRATION_SEED,
    );
    let c = analysis::identify_calibrated(
        &robot,
        &samples,
        &settings,
        &analysis::CalibrationSettings {
            simulations: 2,
            ..Default::default()
        },
        &sim,
    )
    .unwrap();
    let (kt, mu) = (&c.estimates[0], &c.estimates[1]);
    let map_mu = c.uncalibrated.estimates[1].value;
    eprintln!(
        "Model A, truth K_T 6, mu 0.45: map K_T {:.3} mu {map_mu:.4}; calibrated K_T {:.3} {:?}, mu {:.4} {:?}; {} campaigns",
        kt.start, kt.value, kt.interval_95, mu.value, mu.interval_95, c.simulated_campaigns
    );
    assert!(map_mu < 0.45 - 0.03, "the map's mu bias is gone? {map_mu}");
    assert!((kt.value - 6.0).abs() < 0.6, "K_T {}", kt.value);
    assert!((mu.value - 0.45).abs() < 0.03, "mu {}", mu.value);
    for (e, truth) in [(kt, 6.0), (mu, 0.45)] {
        let (lo, hi) = e.interval_95.unwrap();
        assert!(lo <= truth && truth <= hi, "{} interval {lo}..{hi}", e.name);
    }
}

/// A simulator that ignores the world parameters gives a binding function with no slope: refused,
/// naming it, rather than answered; per-joint b_theta has no world parameter.
#[test]
fn calibration_refuses_what_it_cannot_invert() {
    let robot = assets::panda().unwrap();
    let data = exact_map_impacts(3.0, 0.3);
    let deaf = |_: &analysis::WorldParameters, _: usize| Ok(data.clone());
    let s = IdentifySettings {
        bootstrap: 0,
        ..Default::default()
    };
    let e = analysis::identify_calibrated(
        &robot,
        &data,
        &s,
        &analysis::CalibrationSettings::default(),
        &deaf,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("do not respond"), "{e}");
    let e = analysis::identify_calibrated(
        &robot,
        &data,
        &IdentifySettings {
            parameters: vec![ParameterSet::MotorInertiaPerJoint],
            ..s
        },
        &analysis::CalibrationSettings::default(),
        &deaf,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("per-joint b_theta"), "{e}");
}

/// Regression (issue 34): one recording gave a zero-width "95 % interval" beside a standard error of
/// 0.38 and "identifiable". Fewer than `MIN_BOOTSTRAP_GROUPS` groups give no interval, and the verdict
/// says why; ten groups give one.
#[test]
fn too_few_groups_give_no_interval_and_say_so() {
    let robot = assets::panda().unwrap();
    let mut data = exact_map_impacts(3.0, 0.3);
    let settings = IdentifySettings::default();
    let id = analysis::identify(&robot, &data, &settings).unwrap();
    assert!(
        id.estimates.iter().all(|e| e.interval_95.is_some()),
        "{id:?}"
    );
    assert_eq!(id.bootstrap_groups, 10);
    for (k, s) in data.iter_mut().enumerate() {
        s.group = format!("g{}", k % (analysis::MIN_BOOTSTRAP_GROUPS - 1));
    }
    let id = analysis::identify(&robot, &data, &settings).unwrap();
    assert!(
        id.estimates.iter().all(|e| e.interval_95.is_none()),
        "{id:?}"
    );
    assert_eq!(id.bootstrap_fits, 0);
    assert!(
        id.identifiability
            .verdict
            .contains("no bootstrap interval: 4 group(s) of impacts, at least 5 needed"),
        "{}",
        id.identifiability.verdict
    );
}

/// Regression (issue 34): a fit that stopped at its iteration cap, or a parameter held by its bound,
/// was still called "determined". Data made with B_θ = 33 B_ρ (K_T = −0.97, beyond the bound −0.95)
/// push K_T to its bound; one iteration does not converge.
#[test]
fn a_bound_or_the_iteration_cap_is_never_determined() {
    let robot = assets::panda().unwrap();
    let data = exact_map_impacts(-0.97, 0.3);
    let id = analysis::identify(&robot, &data, &IdentifySettings::default()).unwrap();
    let kt = &id.estimates[0];
    assert!(kt.at_bound && !kt.determined && kt.value == -0.95, "{kt:?}");
    assert!(
        id.identifiability
            .verdict
            .starts_with("AT A BOUND: K_T = -0.95"),
        "{}",
        id.identifiability.verdict
    );
    let capped = IdentifySettings {
        max_iterations: 1,
        bootstrap: 0,
        ..Default::default()
    };
    let id = analysis::identify(&robot, &exact_map_impacts(3.0, 0.3), &capped).unwrap();
    assert!(
        !id.converged && id.estimates.iter().all(|e| !e.determined),
        "{id:?}"
    );
    assert!(
        id.identifiability.verdict.starts_with("NOT CONVERGED"),
        "{}",
        id.identifiability.verdict
    );
    let huge = IdentifySettings {
        bootstrap: analysis::MAX_BOOTSTRAP + 1,
        ..Default::default()
    };
    let e = analysis::identify(&robot, &data, &huge)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bootstrap") && e.contains("100000"), "{e}");
}
