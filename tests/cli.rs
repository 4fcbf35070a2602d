//! The command-line tool: JSON keys, exit codes, atomic output.

use std::process::Command;

fn cli(args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_impact-map"));
    cmd.args(args).current_dir(std::env::temp_dir());
    let out = if let Some(input) = stdin {
        use std::io::Write;
        let mut child = cmd
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // the command may stop reading early (an input limit): a broken pipe here is its answer
        let _ = child.stdin.take().unwrap().write_all(input.as_bytes());
        child.wait_with_output().unwrap()
    } else {
        cmd.output().unwrap()
    };
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn model_prints_the_documented_keys_from_any_directory() {
    let (code, out, _) = cli(&["model", "--q", "0,0,0,-1.571,0,1.571,0.785"], None);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "joints",
        "q",
        "mass_matrix",
        "gravity_torque",
        "motor_inertia_rho",
        "motor_inertia_theta",
        "contact",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["mass_matrix"].as_array().unwrap().len(), 7);
    assert_eq!(v["contact"]["jacobian_linear"].as_array().unwrap().len(), 3);
    assert_eq!(v["motor_inertia_theta"][0].as_f64().unwrap(), 0.15);
}

#[test]
fn bad_input_exits_with_two_and_one_line() {
    for args in [
        vec!["model", "--q", "0,0,0"],
        vec!["model", "--q", "0,0,0,nan,0,0,0"],
        vec!["model", "--robot", "/nope.toml", "--q", "0"],
    ] {
        let (code, out, err) = cli(&args, None);
        assert_eq!(code, 2, "{args:?}");
        assert!(out.is_empty());
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

#[test]
fn predict_reports_each_case_and_fails_only_the_bad_one() {
    let cases = r#"[{"q":[0.0,0.2,0.0,-2.0,0.0,2.2,0.785],"qdot":[0.0,0.5,0.0,0.3,0.0,-0.3,0.0]},{"q":[1,2],"qdot":[0]}]"#;
    let (code, out, _) = cli(&["predict", "--cases", "-"], Some(cases));
    assert_eq!(code, 2);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ok = &v[0];
    for k in [
        "qdot_plus",
        "impulse_normal",
        "impulse_tangential",
        "contact_velocity_minus",
        "contact_velocity_plus",
        "friction_mode",
        "inertia",
        "mass_matrix_used",
        "jacobian_normal",
        "jacobian_tangential",
    ] {
        assert!(ok.get(k).is_some(), "missing {k}");
    }
    assert_eq!(ok["inertia"], "theta");
    assert_eq!(ok["friction_mode"], "sliding");
    assert!(v[1]["error"].as_str().unwrap().contains("\"q\""));
}

#[test]
fn simulate_writes_csv_atomically_and_prints_json() {
    let out_path = std::env::temp_dir().join(format!("impact_map_cli_{}.csv", std::process::id()));
    let (code, out, err) = cli(
        &[
            "simulate",
            "planar_rrr_30deg",
            "--json",
            "--out",
            out_path.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["duration", "contact_time", "qdot_minus", "gross_qdot_plus"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    for k in ["link", "rho", "theta"] {
        assert_eq!(v["predicted_qdot_plus"][k].as_array().unwrap().len(), 3);
    }
    let csv = std::fs::read_to_string(&out_path).unwrap();
    assert!(csv.starts_with("t,q1,q2,q3,dq1,dq2,dq3,theta1"));
    assert_eq!(csv.lines().count(), 1 + 451);
    std::fs::remove_file(&out_path).unwrap();
    let (code, _, err) = cli(&["simulate", "no_such_scenario"], None);
    assert_eq!(code, 2);
    assert!(err.contains("no_such_scenario"));
}

#[test]
fn analyze_reads_a_recording_and_prints_json() {
    let dir = std::env::temp_dir().join(format!("impact_map_cli_an_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("rec.csv");
    let (code, _, err) = cli(
        &[
            "simulate",
            "planar_rrr_30deg",
            "--out",
            csv.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/planar_rrr.toml");
    let (code, out, err) = cli(
        &[
            "analyze",
            csv.to_str().unwrap(),
            "--robot",
            robot,
            "--mu",
            "0",
            "--json",
            "--plot",
            dir.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "impact_index",
        "impact_time",
        "qdot_minus",
        "fitted_qdot_plus",
        "predictions",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let preds = v["predictions"].as_array().unwrap();
    assert_eq!(preds.len(), 3);
    assert!(preds.iter().all(|p| p.get("inertia").is_some()
        && p.get("mu").is_some()
        && p.get("qdot_plus").is_some()
        && p.get("abs_error_deg_s").is_some()));
    assert!(dir.join("velocities.png").exists() && dir.join("velocities.svg").exists());
    let (code, _, err) = cli(&["analyze", "/nope.csv"], None);
    assert_eq!(code, 2);
    assert!(err.contains("/nope.csv"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Writing to stdout failed with a panic and exit 101 (`> /dev/full`, or a pipe closed by the reader).
/// Now: one line on stderr naming stdout, exit 2.
#[test]
fn a_failed_stdout_write_is_an_error_not_a_panic() {
    let full = std::path::Path::new("/dev/full");
    if !full.exists() {
        return; // not Linux: nothing to check here
    }
    let out = Command::new(env!("CARGO_BIN_EXE_impact-map"))
        .args(["model", "--q", "0,0,0,-1.571,0,1.571,0.785"])
        .stdout(std::fs::File::create(full).unwrap())
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("stdout"), "{err}");
    // a reader that closes the pipe at once
    let mut child = Command::new(env!("CARGO_BIN_EXE_impact-map"))
        .args(["simulate", "planar_rrr_30deg", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // a closed pipe is the reader's choice (`| head`): quiet, exit 0 (issue 14, class 1)
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
}

/// Regression (issue 14, class 13): a case key "Mu" was ignored and the default μ used; an unknown key
/// now fails that case, naming the key.
#[test]
fn a_case_with_an_unknown_key_fails_naming_it() {
    let (code, out, err) = cli(
        &["predict", "--cases", "-"],
        Some(
            r#"[{"q": [0, 0, 0, -1.571, 0, 1.571, 0.785], "qdot": [0, 0.3, 0, 0.3, 0, 0, 0], "Mu": 0.5}]"#,
        ),
    );
    assert!(code == 0 || code == 2, "{err}");
    assert!(
        out.contains("unknown key") && out.contains("Mu"),
        "{out} {err}"
    );
}

/// Regression (issue 14, class 12): `--mu -0.5` was a clap error ("unexpected argument '-0'"); negative
/// numbers now parse and the value is then checked, with one line naming it.
#[test]
fn negative_numbers_parse_and_are_then_checked() {
    let (code, out, err) = cli(
        &[
            "campaign",
            "--types",
            "1",
            "--reps",
            "1",
            "--plate-mu",
            "-0.5",
        ],
        None,
    );
    assert_eq!(code, 2, "{out} {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("plate_mu") && err.contains("-0.5"), "{err}");
    assert!(!err.contains("unexpected argument"), "{err}");
}

/// Issue 14: an internal error (a panic) prints one line with "internal error" and where to report it,
/// exits with 70, and shows no backtrace unless RUST_BACKTRACE asks.
#[test]
fn an_internal_error_is_one_line_and_exit_70() {
    let out = Command::new(env!("CARGO_BIN_EXE_impact-map"))
        .args(["model", "--q", "0,0,0,-1.571,0,1.571,0.785"])
        .env("IMPACT_MAP_TEST_INTERNAL_ERROR", "1")
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(70), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("internal error") && err.contains("report"),
        "{err}"
    );
}

/// Regression (issue 14, class 10): `--out` replaced whatever was at the path (a FIFO became a regular
/// file). Now only a regular file or a new path is written.
#[test]
fn out_refuses_a_directory_or_a_fifo() {
    let dir = std::env::temp_dir().join(format!("impact_map_out_dir_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_string_lossy().into_owned();
    let (code, _, err) = cli(&["simulate", "planar_rrr_30deg", "--out", &d], None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    assert!(dir.is_dir(), "the directory is still there");
    let fifo = dir.join("fifo");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let f = fifo.to_string_lossy().into_owned();
        let (code, _, err) = cli(&["simulate", "planar_rrr_30deg", "--out", &f], None);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("not a regular file"), "{err}");
        let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(!ft.is_file(), "the FIFO was not replaced by a regular file");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regression (issue 14, class 4): runs that would take days hung with no output. A run longer than
/// `[simulation] max_steps` base steps (default 1e7) is refused up front, with one line naming the bound.
#[test]
fn runs_longer_than_max_steps_are_refused_up_front() {
    let base = impact_map::assets::embedded("scenarios/planar_rrr_30deg.toml").unwrap();
    let dir = std::env::temp_dir().join(format!("impact_map_long_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("planar_rrr.toml"),
        impact_map::assets::PLANAR_RRR_TOML,
    )
    .unwrap();
    std::fs::write(
        dir.join("planar_rrr.urdf"),
        impact_map::assets::PLANAR_RRR_URDF,
    )
    .unwrap();
    let cases = [
        (
            "duration",
            base.replace("duration = 0.45", "duration = 1e12"),
        ),
        ("dt", format!("{base}\n[simulation]\ndt = 1e-12\n")),
        (
            "contact_substeps",
            format!("{base}\n[simulation]\ncontact_substeps = 100000000\n"),
        ),
    ];
    for (what, text) in cases {
        assert_ne!(text, base, "{what}: the edit applied");
        std::fs::create_dir_all(dir.join("scenarios")).unwrap();
        let path = dir.join("scenarios").join(format!("long_{what}.toml"));
        std::fs::write(&path, text).unwrap();
        let t0 = std::time::Instant::now();
        let (code, _, err) = cli(&["simulate", &path.to_string_lossy()], None);
        assert_eq!(code, 2, "{what}: {err}");
        assert_eq!(err.lines().count(), 1, "{what}: {err}");
        assert!(
            err.contains("max_steps") || err.contains("contact_substeps"),
            "{what}: {err}"
        );
        assert!(t0.elapsed().as_secs() < 5, "{what}: refused up front");
    }
    std::fs::remove_dir_all(&dir).unwrap();
    // the Rapier world (feature `rapier`): --duration 1e12
    #[cfg(feature = "rapier")]
    {
        let (code, _, err) = cli(&["rapier", "planar_rrr_30deg", "--duration", "1e12"], None);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("max_steps"), "{err}");
    }
    // the sweep: a speed of 1e-300 is refused before any run (it gave a failed row; now the case
    // checks come first, see sweep_checks_every_case_before_running)
    let (code, out, err) = cli(
        &[
            "sweep",
            "planar_rrr",
            "--angles",
            "30",
            "--speeds",
            "1e-300",
            "--json",
        ],
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty() && err.contains("max_steps"), "{out} {err}");
}

/// Regression (issue 14, class 11): a scenario ending 3 ms after the contact fitted the "100 ms" gross
/// velocity over 3 ms and reported 28.8 % with exit 0. The window cut short is now one line and exit 2.
#[test]
fn a_fit_window_cut_short_is_an_error() {
    let base = impact_map::assets::embedded("scenarios/planar_rrr_30deg.toml").unwrap();
    let dir = std::env::temp_dir().join(format!("impact_map_short_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    std::fs::write(
        dir.join("planar_rrr.toml"),
        impact_map::assets::PLANAR_RRR_TOML,
    )
    .unwrap();
    std::fs::write(
        dir.join("planar_rrr.urdf"),
        impact_map::assets::PLANAR_RRR_URDF,
    )
    .unwrap();
    // the contact starts at 0.292 s
    let path = dir.join("scenarios").join("short.toml");
    std::fs::write(&path, base.replace("duration = 0.45", "duration = 0.295")).unwrap();
    for json in [false, true] {
        let mut args = vec!["simulate", path.to_str().unwrap()];
        if json {
            args.push("--json");
        }
        let (code, out, err) = cli(&args, None);
        assert_eq!(code, 2, "{out} {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("fit window") && err.contains("ms after the impact"),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regression (issue 14, class 6): `model --qdot 1e308,...` printed JSON nulls with exit 0. A quantity
/// that overflows is one line naming it, exit 2; the predictor refuses a non-finite q̇⁺ the same way.
#[test]
fn overflowing_results_are_errors_not_nulls() {
    let (code, out, err) = cli(
        &[
            "model",
            "--q",
            "0,0,0,-1.571,0,1.571,0.785",
            "--qdot",
            "1e308,0,0,0,0,0,0",
        ],
        None,
    );
    assert_eq!(code, 2, "{out} {err}");
    assert!(!out.contains("null"), "{out}");
    assert!(err.contains("bias_torque is not finite"), "{err}");
    let (_, out, err) = cli(
        &["predict", "--cases", "-"],
        Some(
            r#"[{"q": [0, 0, 0, -1.571, 0, 1.571, 0.785], "qdot": [1e308, 1e308, 0, 1e308, 0, 1e308, 0]}]"#,
        ),
    );
    assert!(!out.contains("null"), "{out} {err}");
}

/// Regression (issue 14, class 9): `urdf = "/dev/zero"` read 12 GB. Every input file is read up to
/// `util::MAX_INPUT_BYTES` (64 MiB), then refused with one line.
#[test]
fn an_endless_input_file_is_refused_after_the_input_limit() {
    if !std::path::Path::new("/dev/zero").exists() {
        return;
    }
    // the cases are parsed as they stream in: /dev/zero stops at its first byte, and an endless
    // valid prefix at the input limit
    let (code, _, err) = cli(&["predict", "--cases", "/dev/zero"], None);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("invalid JSON"), "{err}");
    let endless = format!("[{}", " ".repeat(65 * 1024 * 1024));
    let (code, _, err) = cli(&["predict", "--cases", "-"], Some(&endless));
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("64 MiB input limit"), "{err}");
    let dir = std::env::temp_dir().join(format!("impact_map_zero_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let robot =
        impact_map::assets::PANDA_TOML.replace("urdf = \"panda.urdf\"", "urdf = \"/dev/zero\"");
    std::fs::write(dir.join("zero.toml"), robot).unwrap();
    let (code, _, err) = cli(
        &[
            "predict",
            "--robot",
            dir.join("zero.toml").to_str().unwrap(),
            "--cases",
            "-",
        ],
        Some("[]"),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("input limit"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Regression (issue 14, class 9): `campaign --reps 1000000000` aborted on a 16 GB allocation; the
/// repetitions are bounded by `campaign::MAX_REPS` (10 000) with one line, and so is a model's joint count
/// (`model::MAX_JOINTS`, 512; `tests/model_errors.rs`).
#[test]
fn campaign_repetitions_are_bounded() {
    let (code, _, err) = cli(&["campaign", "--reps", "1000000000", "--out", "x"], None);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("MAX_REPS"), "{err}");
    let (code, _, err) = cli(&["campaign", "--reps", "0", "--out", "x"], None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("1..=10000"), "{err}");
}

/// `campaign --recordings` writes one CSV per repetition and `identify` reads them back: JSON with the
/// estimates and the identifiability report; bad parameters exit 2 with one line.
#[test]
fn identify_reads_a_campaigns_recordings() {
    let dir = std::env::temp_dir().join(format!("impact_map_identify_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (out, rec) = (dir.join("out"), dir.join("rec"));
    let (code, _, err) = cli(
        &[
            "campaign",
            "--types",
            "1,5,9",
            "--reps",
            "2",
            "--out",
            out.to_str().unwrap(),
            "--recordings",
            rec.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let mut files: Vec<String> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .filter(|p| p.ends_with(".csv"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 6);
    assert!(rec.join("manifest.json").is_file());
    assert!(files[0].ends_with("type01_rep0.csv"), "{}", files[0]);
    let mut args = vec!["identify", "--json", "--bootstrap", "20"];
    args.extend(files.iter().map(String::as_str));
    let (code, stdout, err) = cli(&args, None);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let est = &v["identification"]["estimates"];
    assert_eq!(est[0]["name"], "K_T");
    assert_eq!(est[1]["name"], "mu");
    assert!(v["identification"]["identifiability"]["verdict"].is_string());
    let mut bad = vec!["identify", "--params", "stiffness"];
    bad.push(&files[0]);
    let (code, _, err) = cli(&bad, None);
    assert_eq!(code, 2);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--params"), "{err}");
    // calibrated by simulating the recordings' experiments (types 1, 5, 9 x 2 repetitions, named in
    // the files) in Model A: the world's K_T and mu, started from the map's fit
    let mut cal = vec![
        "identify",
        "--json",
        "--bootstrap",
        "20",
        "--calibrate",
        "flexible",
        "--calibration-sims",
        "1",
    ];
    cal.extend(files.iter().map(String::as_str));
    let (code, stdout, err) = cli(&cal, None);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let c = &v["calibration"];
    assert_eq!(c["estimates"][0]["name"], "K_T");
    assert_eq!(
        c["estimates"][0]["start"],
        v["identification"]["estimates"][0]["value"]
    );
    assert!(c["simulated_campaigns"].as_u64().unwrap() >= 5, "{c}");
    // a file that does not name its experiment cannot be calibrated: one line naming it
    let other = dir.join("mine.csv");
    std::fs::copy(&files[0], &other).unwrap();
    let (code, _, err) = cli(
        &[
            "identify",
            "--calibrate",
            "flexible",
            other.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 2);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("mine.csv") && err.contains("typeNN"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regression (issue 14, class 5): `sweep --speeds 1e308` ran and failed inside the table, and
/// `--speeds 1e-300` (an approach of 1e298 s) did too, both with exit 2 and an empty stderr. Now both
/// are refused before any run with one line naming the bound.
#[test]
fn sweep_checks_every_case_before_running() {
    let (code, out, err) = cli(
        &["sweep", "planar_rrr", "--angles", "30", "--speeds", "1e308"],
        None,
    );
    assert_eq!(code, 2);
    assert!(out.is_empty(), "{out}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("at most 10 m/s"), "{err}");
    let (code, out, err) = cli(
        &[
            "sweep",
            "planar_rrr",
            "--angles",
            "30",
            "--speeds",
            "1e-300",
        ],
        None,
    );
    assert_eq!(code, 2);
    assert!(out.is_empty(), "{out}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("max_steps"), "{err}");
}

/// Regression (issue 14, class 6): a recording of 1e300 rad printed a 5.7e301 deg/s "fitted velocity"
/// with exit 0; values beyond any robot's are refused naming the row and column.
#[test]
fn analyze_refuses_implausible_recordings() {
    let mut csv = String::from("t,q1,q2,q3,q4,q5,q6,q7\n");
    for i in 0..400 {
        let t = i as f64 * 1e-3;
        let v = if i > 100 { 1e300 * (t - 0.1) } else { 0.0 };
        csv += &format!("{t},{v},{v},{v},{v},{v},{v},{v}\n");
    }
    let path = std::env::temp_dir().join(format!("impact_map_huge_{}.csv", std::process::id()));
    std::fs::write(&path, csv).unwrap();
    let (code, out, err) = cli(&["analyze", path.to_str().unwrap()], None);
    let _ = std::fs::remove_file(&path);
    assert_eq!(code, 2, "{out}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("column 'q1'") && err.contains("plausible"),
        "{err}"
    );
}

/// `predict` with an "object": the two-body map's twist keys, the library's numbers, the kinematic
/// body at rest equal to the plain case, and a bad object failing that case alone, naming the field.
#[test]
fn predict_with_an_object_gives_its_twist_and_names_bad_fields() {
    use impact_map::predictor::{self, Contact, ContactObject, PredictorData, PredictorSettings};
    use nalgebra::{DVector, Matrix3, Vector3};
    let q = "[0,0,0,-1.571,0,1.571,0.785]";
    let qd = "[0,0.3,0,0.3,0,-0.2,0]";
    let ball = r#"{"mass":0.5,"inertia":[[2e-4,0,0],[0,2e-4,0],[0,0,2e-4]],"com":[0.55,0.01,0.3],"linear_velocity":[0,0,0.05]}"#;
    let cases = format!(
        r#"[{{"q":{q},"qdot":{qd}}},
            {{"q":{q},"qdot":{qd},"object":{ball}}},
            {{"q":{q},"qdot":{qd},"object":{{"kinematic":true,"com":[0.5,0,0.3]}}}},
            {{"q":{q},"qdot":{qd},"object":{{"mass":0,"inertia":[[1,0,0],[0,1,0],[0,0,1]],"com":[0,0,0]}}}},
            {{"q":{q},"qdot":{qd},"object":{{"mass":1,"com":[0,0,0]}}}},
            {{"q":{q},"qdot":{qd},"object":{{"mass":1,"inertia":[[1,0,0],[0,1,0],[0,0,1]],"com":[0,0,0],"spin":1}}}}]"#
    );
    let (code, out, _) = cli(&["predict", "--cases", "-", "--mu", "0.3"], Some(&cases));
    assert_eq!(code, 2);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v[0].get("object_linear_velocity_plus").is_none());
    let robot = impact_map::assets::panda().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    let object = ContactObject::at_rest(
        0.5,
        Matrix3::identity() * 2e-4,
        Vector3::new(0.55, 0.01, 0.3),
    )
    .moving(Vector3::new(0.0, 0.0, 0.05), Vector3::zeros());
    let p = predictor::predict_two_body(
        &robot.model,
        &mut data,
        &DVector::from_vec(vec![0.0, 0.0, 0.0, -1.571, 0.0, 1.571, 0.785]),
        &DVector::from_vec(vec![0.0, 0.3, 0.0, 0.3, 0.0, -0.2, 0.0]),
        &Contact::end_effector_on_horizontal(&robot),
        &object,
        &PredictorSettings {
            mu: 0.3,
            ..Default::default()
        },
    )
    .unwrap();
    let o = p.object.unwrap();
    let nums = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    // serde_json's default float parsing is within an ulp or so, not correctly rounded
    let close = |a: Vec<f64>, b: &[f64]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= 1e-15 * y.abs())
    };
    assert!(close(nums(&v[1]["qdot_plus"]), p.qdot_plus.as_slice()));
    assert!(close(
        nums(&v[1]["object_linear_velocity_plus"]),
        o.linear_velocity_plus.as_slice()
    ));
    assert!(close(
        nums(&v[1]["object_angular_velocity_plus"]),
        o.angular_velocity_plus.as_slice()
    ));
    assert!(o.linear_velocity_plus.norm() > 0.01, "the ball is struck");
    assert_eq!(v[2]["qdot_plus"], v[0]["qdot_plus"]);
    assert_eq!(nums(&v[2]["object_linear_velocity_plus"]), [0.0; 3]);
    for (k, needle) in [(3, "mass"), (4, "inertia"), (5, "\"spin\"")] {
        let e = v[k]["error"].as_str().unwrap();
        assert!(e.contains(needle), "case {k}: {e}");
    }
}

/// `robot init`: a file with several problems exits 2 with one line each; `--out` writes a robot file
/// that `model` accepts, and is not replaced without `--force`.
#[test]
fn robot_init_writes_reports_and_keeps_files() {
    let dir = std::env::temp_dir().join(format!("impact-map-robot-init-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(
        &bad,
        "<robot name=\"b\">\n<link name=\"a\"/>\n<link name=\"b\"><inertial><mass value=\"x\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"y\"/></inertial></link>\n<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>\n",
    )
    .unwrap();
    let (code, out, err) = cli(&["robot", "init", bad.to_str().unwrap()], None);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    let lines: Vec<&str> = err.trim().lines().collect();
    assert_eq!(lines.len(), 3, "{err}");
    assert!(lines[0].ends_with("bad.urdf: 2 problems"), "{err}");
    assert!(lines[1].contains("line 3: <mass value=\"x\">"), "{err}");
    assert!(lines[2].contains("line 3: <inertia izz=\"y\">"), "{err}");

    let urdf = dir.join("panda.urdf");
    std::fs::write(&urdf, impact_map::assets::PANDA_URDF).unwrap();
    let out_file = dir.join("robot.toml");
    let _ = std::fs::remove_file(&out_file);
    let args = [
        "robot",
        "init",
        urdf.to_str().unwrap(),
        "--out",
        out_file.to_str().unwrap(),
    ];
    let (code, _, err) = cli(&args, None);
    assert_eq!(code, 0, "{err}");
    let q = "0,0,0,-1.571,0,1.571,0.785";
    let (code, out, err) = cli(
        &["model", "--robot", out_file.to_str().unwrap(), "--q", q],
        None,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("mass_matrix"));
    let (code, _, err) = cli(&args, None);
    assert_eq!(code, 2);
    assert!(err.contains("exists; pass --force"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regressions (issue 34): a closed stdout (`>&-`) exited 0 with the output lost; `identify` counted
/// a file given twice (as `./x` beside `x`) as two impacts; `campaign --types 1,1` ran each repetition
/// twice.
#[test]
fn lost_output_and_duplicate_inputs_are_refused() {
    let bin = env!("CARGO_BIN_EXE_impact-map");
    let out = Command::new("sh")
        .args([
            "-c",
            "exec \"$0\" model --q 0,0,0,-1.571,0,1.571,0.785 >&-",
            bin,
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("standard output is closed"));

    let dir = std::env::temp_dir().join(format!("impact-map-dups-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rec = dir.join("a.csv");
    std::fs::write(&rec, "t,q1\n0,0\n0.001,0\n").unwrap();
    std::fs::write(dir.join("copy.csv"), "t,q1\n0,0\n0.001,0\n").unwrap();
    let p = rec.to_str().unwrap();
    let dotted = format!("{}/./a.csv", dir.display());
    let (code, _, err) = cli(&["identify", p, &dotted], None);
    assert_eq!(code, 2);
    assert!(err.contains("are the same file"), "{err}");
    let copy = dir.join("copy.csv");
    let (code, _, err) = cli(&["identify", p, copy.to_str().unwrap()], None);
    assert_eq!(code, 2);
    assert!(err.contains("have the same contents"), "{err}");
    let out_dir = dir.join("out");
    let (code, _, err) = cli(
        &[
            "campaign",
            "--types",
            "1,1",
            "--out",
            out_dir.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 2);
    assert!(err.contains("type 1 is given twice"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regression (issue 34): `simulate --out` built the whole CSV in memory (3.0 GB, then an abort, for a
/// legal 2500 s Panda run). It now streams the rows and drops them: the file is the same bytes as the
/// whole recording's CSV, and the summary is the same.
#[test]
fn a_streamed_recording_equals_the_whole_one() {
    let dir = std::env::temp_dir().join(format!("impact-map-stream-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("rec.csv");
    let (code, streamed_json, err) = cli(
        &[
            "simulate",
            "planar_rrr_30deg",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let sc = impact_map::assets::embedded_scenario("planar_rrr_30deg").unwrap();
    let mut sim = sc.simulator().unwrap();
    sim.run(sc.duration).unwrap();
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        sim.recording().to_csv()
    );
    let (_, whole_json, _) = cli(&["simulate", "planar_rrr_30deg", "--json"], None);
    assert_eq!(streamed_json, whole_json);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regressions (issue 34): `--recordings` into a folder of another run kept its repetitions, and
/// `identify DIR/*.csv` mixed them without a word; `--merge` ignored `--types`. The recordings now
/// come with a manifest of checksums that `identify` checks, and `--merge` refuses the options that
/// the shards already fix.
#[test]
fn recordings_carry_a_manifest_that_identify_checks() {
    let dir = std::env::temp_dir().join(format!("impact-map-manifest-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (out, recs) = (dir.join("out"), dir.join("recs"));
    let (code, _, err) = cli(
        &[
            "campaign",
            "--types",
            "1",
            "--reps",
            "2",
            "--out",
            out.to_str().unwrap(),
            "--recordings",
            recs.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(recs.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["files"].as_object().unwrap().len(), 2);
    let files = [recs.join("type01_rep0.csv"), recs.join("type01_rep1.csv")];
    let args = |f: &[std::path::PathBuf]| {
        let mut v = vec!["identify".to_string(), "--bootstrap".into(), "0".into()];
        v.extend(f.iter().map(|p| p.display().to_string()));
        v
    };
    let run = |v: Vec<String>| {
        let refs: Vec<&str> = v.iter().map(String::as_str).collect();
        cli(&refs, None)
    };
    let (code, _, err) = run(args(&files));
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&files[1]).unwrap();
    std::fs::write(&files[1], text.replacen("0.", "1.", 1)).unwrap();
    let (code, _, err) = run(args(&files));
    assert_eq!(code, 2);
    assert!(err.contains("does not match its checksum"), "{err}");
    let (code, _, err) = cli(
        &["campaign", "--merge", out.to_str().unwrap(), "--types", "1"],
        None,
    );
    assert_eq!(code, 2);
    assert!(err.contains("cannot be used with"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
