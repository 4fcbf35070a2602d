//! Section IV analysis: detector, ground truth, nonlinear fit, comparison, tables, friction id, the CSV reader.

mod common;

use common::Rng;
use impact_map::analysis::{
    self, AnteMethod, DetectError, DetectorSettings, ExperimentType, GroundTruthError,
    GroundTruthSettings, JointRecording, RecordingError,
};
use impact_map::assets;
use impact_map::predictor::InertiaVariant;
use nalgebra::Vector3;
use std::path::Path;

const DT: f64 = 1e-3;

/// One joint: constant velocity -0.1 rad/s before sample `k0`; after it the cubic
/// `0.3 τ − 0.5 τ² + 2 τ³` plus a 40 Hz oscillation decaying with 20 ms, plus N(0, σ) noise.
fn synthetic(k0: usize, n: usize, sigma: f64, seed: u64) -> (JointRecording, f64) {
    let mut rng = Rng(seed);
    let t: Vec<f64> = (0..n).map(|i| i as f64 * DT).collect();
    let t0 = t[k0];
    let w = 2.0 * std::f64::consts::PI * 40.0;
    let amp = 2e-4;
    let q: Vec<f64> = t
        .iter()
        .map(|&ti| {
            let base = -0.1 * (ti - t0);
            let tau = ti - t0;
            let post = if tau > 0.0 {
                0.4 * tau - 0.5 * tau * tau
                    + 2.0 * tau.powi(3)
                    + amp * (-tau / 0.02).exp() * (w * tau).sin()
            } else {
                0.0
            };
            // Box–Muller noise
            let (u1, u2) = (rng.uniform().max(1e-300), rng.uniform());
            base + post + sigma * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        })
        .collect();
    // gross post-impact velocity at t0: d/dτ(−0.1 τ + 0.4 τ − 0.5 τ² + 2 τ³) = 0.3
    (
        JointRecording {
            t,
            q: vec![q],
            qdot: None,
            tau: None,
            extra: Vec::new(),
        },
        0.3,
    )
}

#[test]
fn detector_finds_a_synthetic_impact_within_one_sample_and_the_fit_recovers_the_cubic() {
    for seed in 0..20 {
        let k0 = 200 + seed as usize * 3;
        let (rec, truth) = synthetic(k0, 500, 1e-6, seed);
        let d = analysis::detect_impact(&rec, &DetectorSettings::default()).unwrap();
        assert!(
            (d.index as i64 - k0 as i64).abs() <= 1,
            "seed {seed}: detected {} vs {k0}",
            d.index
        );
        let gt = analysis::ground_truth(&rec, &d, &GroundTruthSettings::default()).unwrap();
        // The least-squares fit is linear in the data, so the fitted velocity is the cubic's derivative
        // plus the fit of the oscillation alone (its bias b, computed here over the same window) plus the
        // fit of the noise. b is a few mrad/s (the cubic cannot follow 40 Hz; velocity amplitude
        // 2π·40·2e-4 = 0.05 rad/s); σ = 1e-6 rad of noise moves the estimate by < 1e-4 rad/s; a
        // one-sample shift of the detected time by ≈ 1e-3 rad/s (the cubic's curvature and the kink).
        let t0 = rec.t[d.index];
        let idx: Vec<usize> = (d.index..rec.len())
            .filter(|&i| rec.t[i] <= t0 + 0.1 + 1e-12)
            .collect();
        let k_true = rec.t[k0];
        let osc: Vec<f64> = idx
            .iter()
            .map(|&i| {
                let tau = rec.t[i] - k_true;
                if tau > 0.0 {
                    2e-4 * (-tau / 0.02).exp() * (2.0 * std::f64::consts::PI * 40.0 * tau).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let ts: Vec<f64> = idx.iter().map(|&i| rec.t[i]).collect();
        let bias = analysis::fit_polynomial(&ts, &osc, 3)
            .unwrap()
            .derivative(t0);
        assert!(bias.abs() < 0.2 * 0.05, "bias {bias}");
        let tol = if d.index == k0 { 2e-4 } else { 3e-3 };
        assert!(
            (gt.qdot_plus[0] - (truth + bias)).abs() < tol,
            "seed {seed}: fitted {} vs {truth} + bias {bias}",
            gt.qdot_plus[0]
        );
        assert_eq!(gt.ante_method, AnteMethod::PositionFit);
        assert!(
            (gt.qdot_minus[0] + 0.1).abs() < 5e-3,
            "ante {}",
            gt.qdot_minus[0]
        );
    }
}

/// A hand-made acceleration profile: baseline |a| = 1, a peak of 100 at sample 300.
fn from_acceleration(a: &[f64]) -> JointRecording {
    let mut q = vec![0.0, 0.0];
    for i in 1..a.len() - 1 {
        let next = 2.0 * q[i] - q[i - 1] + a[i] * DT * DT;
        q.push(next);
    }
    JointRecording {
        t: (0..q.len()).map(|i| i as f64 * DT).collect(),
        q: vec![q],
        qdot: None,
        tau: None,
        extra: Vec::new(),
    }
}

#[test]
fn detector_uses_the_papers_windows_and_growth_factor() {
    let mut a = vec![1.0; 500];
    a[300] = 100.0;
    a[297] = 9.0; // inside the 10-sample window centred on 300 (295..304), first to reach 8 x mean
    a[299] = 20.0;
    let d = analysis::detect_impact(&from_acceleration(&a), &DetectorSettings::default()).unwrap();
    assert_eq!((d.rough_index, d.index), (300, 297));
    a[297] = 7.9; // below 8 x: the next qualifying sample wins
    let d = analysis::detect_impact(&from_acceleration(&a), &DetectorSettings::default()).unwrap();
    assert_eq!(d.index, 299);
    a[305] = 50.0; // after the search window (295..=304): ignored
    let d = analysis::detect_impact(&from_acceleration(&a), &DetectorSettings::default()).unwrap();
    assert_eq!(d.index, 299);
    // a larger ante-impact level (the window 285..=294, starting 15 samples before the peak) raises the threshold
    a[288] = 50.0;
    a[290] = 40.0;
    let d = analysis::detect_impact(&from_acceleration(&a), &DetectorSettings::default()).unwrap();
    assert_eq!(
        d.index, 300,
        "mean (8*1 + 50 + 40)/10 = 9.8: only the peak reaches 78.4"
    );
    // parameters are parameters: growth 30 over a baseline of 1 skips the 9 and the 20
    let mut b = vec![1.0; 500];
    (b[297], b[299], b[300]) = (9.0, 20.0, 100.0);
    let s = DetectorSettings {
        growth: 30.0,
        ..Default::default()
    };
    assert_eq!(
        analysis::detect_impact(&from_acceleration(&b), &s)
            .unwrap()
            .index,
        300
    );
    // and with the higher ante level no sample reaches 30 x: no impact
    assert!(matches!(
        analysis::detect_impact(&from_acceleration(&a), &s),
        Err(DetectError::NoImpact { .. })
    ));
}

#[test]
fn no_impact_and_short_recordings_are_errors() {
    // smooth cubic: constant growth of |acc| never reaches 8 x
    let t: Vec<f64> = (0..300).map(|i| i as f64 * DT).collect();
    let q: Vec<f64> = t.iter().map(|&x| 0.2 * x + 0.1 * x * x).collect();
    let rec = JointRecording {
        t,
        q: vec![q],
        qdot: None,
        tau: None,
        extra: Vec::new(),
    };
    assert!(matches!(
        analysis::detect_impact(&rec, &DetectorSettings::default()),
        Err(DetectError::NoImpact { .. })
    ));
    // impact 50 ms before the end: the 100 ms fit window does not fit
    let (rec, _) = synthetic(450, 500, 1e-6, 3);
    let d = analysis::detect_impact(&rec, &DetectorSettings::default()).unwrap();
    assert!(matches!(
        analysis::ground_truth(&rec, &d, &GroundTruthSettings::default()),
        Err(GroundTruthError::TooShortAfterImpact { .. })
    ));
}

fn csv_of(rec: &JointRecording) -> String {
    let mut s = String::from("t,q1,extra_col\n");
    for i in 0..rec.len() {
        s.push_str(&format!("{},{},{}\n", rec.t[i], rec.q[0][i], i));
    }
    s
}

#[test]
fn csv_reader_checks_rows_and_columns() {
    let (rec, _) = synthetic(200, 400, 1e-6, 1);
    let text = csv_of(&rec);
    let back = JointRecording::from_csv_str(&text, Path::new("r.csv")).unwrap();
    assert_eq!(back.q, rec.q);
    assert_eq!(back.extra[0].0, "extra_col");
    // header order is free
    let swapped: String = text
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{},{},{}\n", f[2], f[1], f[0])
        })
        .collect();
    assert_eq!(
        JointRecording::from_csv_str(&swapped, Path::new("r.csv"))
            .unwrap()
            .q,
        rec.q
    );
    let nan = text.replace(&format!(",{},", rec.q[0][9]), ",NaN,");
    match JointRecording::from_csv_str(&nan, Path::new("r.csv")) {
        Err(RecordingError::BadNumber { row, column, .. }) => {
            assert_eq!((row, column.as_str()), (10, "q1"))
        }
        other => panic!("{other:?}"),
    }
    let back_in_time = text.replace(&format!("\n{},", rec.t[20]), &format!("\n{},", rec.t[18]));
    assert!(matches!(
        JointRecording::from_csv_str(&back_in_time, Path::new("r.csv")),
        Err(RecordingError::TimeNotIncreasing { row: 21, .. })
    ));
    let jitter = text.replace(
        &format!("\n{},", rec.t[20]),
        &format!("\n{},", rec.t[20] + 3e-4),
    );
    assert!(matches!(
        JointRecording::from_csv_str(&jitter, Path::new("r.csv")),
        Err(RecordingError::NonUniformTime { .. })
    ));
    assert!(matches!(
        JointRecording::from_csv_str("t,x\n0,1\n", Path::new("r.csv")),
        Err(RecordingError::MissingColumn { .. })
    ));
    assert!(
        matches!(JointRecording::from_csv_str("t,q1,q2,dq1\n", Path::new("r.csv")), Err(RecordingError::MissingColumn { column, .. }) if column == "dq2")
    );
    let short: String = text.lines().take(10).map(|l| format!("{l}\n")).collect();
    assert!(matches!(
        JointRecording::from_csv_str(&short, Path::new("r.csv")),
        Err(RecordingError::TooFewSamples { .. })
    ));
    let e = JointRecording::from_csv_str(&nan, Path::new("r.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 10") && e.contains("'q1'"), "{e}");
    // regression (issue 14, class 13): a duplicate `q1` column was accepted and one of them shadowed
    let dup = "t,q1,q1\n0,1,2\n";
    match JointRecording::from_csv_str(dup, Path::new("r.csv")) {
        Err(RecordingError::DuplicateColumn {
            column, position, ..
        }) => assert_eq!((column.as_str(), position), ("q1", 3)),
        other => panic!("{other:?}"),
    }
}

/// Simulate planar_rrr_30deg, analyse its recording as a robot log: `M + B_θ` has the smallest error.
#[test]
fn simulated_planar_impact_analysed_end_to_end() {
    let sc = assets::embedded_scenario("planar_rrr_30deg").unwrap();
    let mut sim = sc.simulator().unwrap();
    sim.run(sc.duration).unwrap();
    let rec = JointRecording::from_simulation(sim.recording());
    let normal = Vector3::z_axis();
    for log in [rec.clone(), rec.positions_only()] {
        let a = analysis::analyze(&log, &sc.robot, &normal, &[0.0], &Default::default()).unwrap();
        assert!(
            (a.impact_time - sim.impact_time().unwrap()).abs() <= 2e-3,
            "detected {} vs contact {}",
            a.impact_time,
            sim.impact_time().unwrap()
        );
        let err = |v: InertiaVariant| {
            a.variant(v, 0.0)
                .unwrap()
                .abs_error_deg_s
                .iter()
                .map(|e| e * e)
                .sum::<f64>()
                .sqrt()
        };
        let (l, r, t) = (
            err(InertiaVariant::Link),
            err(InertiaVariant::MotorRho),
            err(InertiaVariant::MotorTheta),
        );
        println!(
            "{:?}: error norms [deg/s] M {l:.3}, B_rho {r:.3}, B_theta {t:.3}; nls {:?} {:?}",
            a.ante_method, a.nls_qdot_plus, a.nls_note
        );
        assert!(t < l && t < r);
        assert!(t < 0.2, "{t}"); // measured 0.044-0.064 deg/s (the book)
        if let Some(nls) = &a.nls_qdot_plus {
            let d: f64 = nls
                .iter()
                .zip(&a.fitted_qdot_plus)
                .map(|(x, y)| (x - y).abs().to_degrees())
                .fold(0.0, f64::max);
            assert!(
                d < 2.0,
                "the two fits agree when the nonlinear one converges ({d} deg/s)"
            );
        }
    }
}

#[test]
fn tables_highlight_and_friction_identification_recover_mu() {
    // Panda type 4 simulated with mu = 0.3 on the plate: the identified mu is close to 0.3
    let sc = assets::embedded_scenario("panda_type04").unwrap();
    let mut sim = sc.simulator().unwrap();
    sim.run(sc.duration).unwrap();
    let rec = JointRecording::from_simulation(sim.recording());
    let normal = Vector3::z_axis();
    let a = analysis::analyze(&rec, &sc.robot, &normal, &[0.3, 0.0], &Default::default()).unwrap();
    let id = analysis::identify_friction(
        &sc.robot,
        std::slice::from_ref(&a),
        &normal,
        InertiaVariant::MotorTheta,
        (0.0, 1.0),
        11,
    )
    .unwrap();
    println!(
        "identified mu = {:.3} (error {:.3} deg/s); curve {:?}",
        id.mu, id.mean_abs_error_deg_s, id.curve
    );
    assert!((id.mu - 0.3).abs() < 0.03, "mu {}", id.mu); // measured 0.291
    assert!(
        id.curve
            .iter()
            .all(|&(_, e)| e >= id.mean_abs_error_deg_s - 1e-9)
    );
    let types = vec![ExperimentType {
        name: "type 4".into(),
        number: Some(4),
        analyses: vec![a.clone(), a],
    }];
    let t3 = analysis::table_iii(&types, 0.3);
    let t4 = analysis::table_iv(&types, 0.3);
    assert_eq!(t3.rows[0].repetitions, 2);
    let md = t4.to_markdown(false);
    assert!(md.contains("| type 4 |") && md.contains("J7 mu 0"));
    for (j, h) in t4.rows[0].highlight.iter().enumerate() {
        let (x, y) = (t4.rows[0].first[j], t4.rows[0].second[j]);
        assert_eq!(h.is_some(), (x - y).abs() >= 1.0, "joint {j}: {x} vs {y}");
    }
    let json = serde_json::to_value(&t3).unwrap();
    assert!(
        json["rows"][0]["mean_fitted_qdot_plus_deg_s"]
            .as_array()
            .unwrap()
            .len()
            == 7
    );
}

/// `from_arrays` (the Python package's `analyze(t, q, ...)`) is the CSV reader's twin: the same data
/// give the same recording, and each of the CSV reader's checks has its counterpart, with the same
/// rows and column names.
#[test]
fn from_arrays_matches_the_csv_reader() {
    let (rec, _) = synthetic(200, 400, 1e-6, 1);
    let label = Path::new("<arrays>");
    let back =
        JointRecording::from_arrays(rec.t.clone(), rec.q.clone(), None, None, label).unwrap();
    assert_eq!(
        (back.t.clone(), back.q.clone()),
        (rec.t.clone(), rec.q.clone())
    );
    let mut nan = rec.q.clone();
    nan[0][9] = f64::NAN;
    match JointRecording::from_arrays(rec.t.clone(), nan, None, None, label) {
        Err(RecordingError::BadNumber { row, column, .. }) => {
            assert_eq!((row, column.as_str()), (10, "q1"))
        }
        other => panic!("{other:?}"),
    }
    let mut back_in_time = rec.t.clone();
    back_in_time[20] = rec.t[18];
    assert!(matches!(
        JointRecording::from_arrays(back_in_time, rec.q.clone(), None, None, label),
        Err(RecordingError::TimeNotIncreasing { row: 21, .. })
    ));
    let mut jitter = rec.t.clone();
    jitter[20] += 3e-4;
    assert!(matches!(
        JointRecording::from_arrays(jitter, rec.q.clone(), None, None, label),
        Err(RecordingError::NonUniformTime { row: 21, .. })
    ));
    let short_q: Vec<Vec<f64>> = rec.q.iter().map(|c| c[..10].to_vec()).collect();
    assert!(matches!(
        JointRecording::from_arrays(rec.t[..10].to_vec(), short_q, None, None, label),
        Err(RecordingError::TooFewSamples { got: 10, .. })
    ));
    let mut one_short = rec.q.clone();
    one_short[0].pop();
    assert!(matches!(
        JointRecording::from_arrays(rec.t.clone(), one_short, None, None, label),
        Err(RecordingError::ChannelShape { channel, .. }) if channel == "q1"
    ));
    let two_joint_qdot = Some(vec![rec.t.clone(), rec.t.clone()]);
    assert!(matches!(
        JointRecording::from_arrays(rec.t.clone(), rec.q.clone(), two_joint_qdot, None, label),
        Err(RecordingError::ChannelShape { channel, got: 2, expected: 1, .. }) if channel == "dq"
    ));
    assert!(matches!(
        JointRecording::from_arrays(rec.t.clone(), Vec::new(), None, None, label),
        Err(RecordingError::MissingColumn { column, .. }) if column == "q1"
    ));
}

/// `to_csv` writes what `from_csv_str` reads back bit for bit (the campaign's `--recordings` files).
#[test]
fn to_csv_round_trips() {
    let (rec, _) = synthetic(200, 400, 1e-6, 1);
    let back = JointRecording::from_csv_str(&rec.to_csv(), Path::new("r.csv")).unwrap();
    assert_eq!(back, rec);
}
