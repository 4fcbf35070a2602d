//! Simulated campaigns: 2 types × 2 repetitions end to end, determinism, shards + merge.

use impact_map::campaign::{self, CampaignSettings};

#[test]
fn small_campaign_runs_and_shards_merge_to_the_same_tables() {
    let s = CampaignSettings {
        types: vec![1, 4],
        reps: 2,
        world: Default::default(),
        seed: 7,
    };
    let whole = campaign::run_shard(&s, 1, 1, &|| {});
    assert_eq!(whole.runs.len(), 4);
    for r in &whole.runs {
        assert!(
            r.analysis.is_some(),
            "type {} rep {}: {:?}",
            r.experiment_type,
            r.rep,
            r.error
        );
    }
    let parts = [
        campaign::run_shard(&s, 1, 3, &|| {}),
        campaign::run_shard(&s, 2, 3, &|| {}),
        campaign::run_shard(&s, 3, 3, &|| {}),
    ];
    assert_eq!(parts.iter().map(|p| p.runs.len()).sum::<usize>(), 4);
    let merged = campaign::merge(&parts).unwrap();
    assert_eq!(
        serde_json::to_string(&merged.runs).unwrap(),
        serde_json::to_string(&whole.runs).unwrap(),
        "deterministic for a seed, whatever the sharding"
    );
    assert!(
        campaign::merge(&parts[..2])
            .unwrap_err()
            .to_string()
            .contains("missing")
    );
    let other = campaign::run_shard(
        &CampaignSettings {
            world: Default::default(),
            seed: 8,
            ..s.clone()
        },
        3,
        3,
        &|| {},
    );
    assert!(campaign::merge(&[parts[0].clone(), parts[1].clone(), other]).is_err());

    // Regressions (issue 34): a shard with one number changed, with a 300-digit mean, or with a run
    // outside its campaign merged without a word
    let tampered = |edit: &dyn Fn(&mut serde_json::Value), reseal: bool| {
        let mut v = serde_json::to_value(&parts[0]).unwrap();
        edit(&mut v);
        let mut shard: campaign::ShardResult = serde_json::from_value(v).unwrap();
        if reseal {
            shard = shard.sealed();
        }
        campaign::merge(&[shard, parts[1].clone(), parts[2].clone()])
            .unwrap_err()
            .to_string()
    };
    let analysed = |v: &mut serde_json::Value| -> usize {
        v["runs"]
            .as_array()
            .unwrap()
            .iter()
            .position(|r| !r["analysis"].is_null())
            .expect("an analysed run")
    };
    let set_first_number = |v: &mut serde_json::Value, x: f64| {
        fn walk(v: &mut serde_json::Value, x: f64) -> bool {
            match v {
                serde_json::Value::Number(_) => {
                    *v = serde_json::json!(x);
                    true
                }
                serde_json::Value::Array(a) => a.iter_mut().any(|y| walk(y, x)),
                serde_json::Value::Object(o) => o.values_mut().any(|y| walk(y, x)),
                _ => false,
            }
        }
        let k = analysed(v);
        assert!(walk(&mut v["runs"][k]["analysis"], x));
    };
    let e = tampered(&|v| set_first_number(v, 0.123), false);
    assert!(e.contains("checksum does not match"), "{e}");
    let e = tampered(&|v| set_first_number(v, 1e300), true);
    assert!(e.contains("is out of range"), "{e}");
    let e = tampered(&|v| v["runs"][0]["rep"] = serde_json::json!(99), true);
    assert!(
        e.contains("repetition 99 is not a run of its campaign"),
        "{e}"
    );

    let dir = std::env::temp_dir().join(format!("impact_map_campaign_{}", std::process::id()));
    let report = campaign::write_report(&dir, &merged).unwrap();
    for f in [
        "table_iii.md",
        "table_iv.md",
        "summary.json",
        "fig_type01_velocities.png",
        "fig_type01_velocities.svg",
        "fig_type04_means_friction.png",
    ] {
        let p = dir.join(f);
        assert!(
            std::fs::metadata(&p)
                .map(|m| m.len() > 300)
                .unwrap_or(false),
            "{f} written"
        );
    }
    let t3 = std::fs::read_to_string(dir.join("table_iii.md")).unwrap();
    assert!(t3.contains("| type 1 |") && t3.contains("| type 4 |"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs"].as_array().unwrap().len(), 4);
    let fr = report.friction.unwrap();
    assert!(
        (fr.mu - 0.3).abs() < 0.1,
        "the simulated plate has mu = 0.3; identified {}",
        fr.mu
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A campaign can simulate a world that differs from what the predictor assumes, so that its tables do
/// not only show what they were built with: the simulated plate μ, `k_T` and `b_ρ` change the recording,
/// while the scenario the analysis predicts with stays nominal.
#[test]
fn a_varied_world_changes_the_simulation_not_the_predictor() {
    use impact_map::campaign::WorldVariation;
    let world = WorldVariation {
        plate_mu: Some(0.2),
        torque_gain_factor: 0.5,
        motor_inertia_factor: 1.5,
        ..Default::default()
    };
    let (nominal, rec_nominal) =
        campaign::simulate_run(4, 0, 3, &WorldVariation::default()).unwrap();
    let (sc, rec) = campaign::simulate_run(4, 0, 3, &world).unwrap();
    assert_eq!(
        sc.robot.actuators, nominal.robot.actuators,
        "the analysis sees the nominal robot"
    );
    assert_eq!(sc.environment.friction.mu, 0.3);
    let sim = campaign::simulated_world(&sc, &world).unwrap();
    assert_eq!(sim.environment.friction.mu, 0.2);
    for (j, n) in sim
        .robot
        .actuators
        .joints
        .iter()
        .zip(&sc.robot.actuators.joints)
    {
        assert!((j.motor_inertia - 1.5 * n.motor_inertia).abs() < 1e-12);
        assert!((j.torque_gain - 0.5 * n.torque_gain).abs() < 1e-12);
        assert!(
            (j.apparent_inertia - j.motor_inertia / (1.0 + j.torque_gain)).abs() < 1e-12,
            "eq 5"
        );
    }
    let diff = rec
        .q
        .iter()
        .zip(&rec_nominal.q)
        .map(|(a, b)| (a.last().unwrap() - b.last().unwrap()).abs())
        .fold(0.0, f64::max);
    assert!(
        diff > 1e-3,
        "the varied world moves differently ({diff} rad)"
    );
    for bad in [
        WorldVariation {
            torque_gain_factor: 0.0,
            ..Default::default()
        },
        WorldVariation {
            plate_mu: Some(f64::NAN),
            ..Default::default()
        },
    ] {
        assert!(bad.validate().is_err());
    }
}
