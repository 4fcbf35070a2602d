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
/// (README: "Identifying K_T and mu").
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
    assert!(
        id.identifiability.verdict.starts_with("NOT IDENTIFIABLE")
            || id.identifiability.verdict.starts_with("POORLY")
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
