//! `impact-map simulate` and `impact-map sweep`: the flexible-joint simulator.

use impact_map::analysis::DEFAULT_FIT_WINDOW;
use impact_map::assets;
use impact_map::sim::{
    ImpactSummary, Scenario, Stop, SummaryError, planar_sweep_with_progress, summarize,
};
use impact_map::util::AtomicFile;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `impact-map simulate`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SimArgs {
    /// Scenario file (TOML), or the name of an embedded scenario (e.g. planar_rrr_30deg).
    scenario: String,
    /// Write the recording as CSV (atomically).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
    /// Simulate the rigid-joint model (8) instead, with this inertia in the dynamics and in the impact
    /// map: `link` (M), `rho` (M + B_rho) or `theta` (M + B_theta).
    #[arg(long, value_parser = ["link", "rho", "theta"])]
    rigid: Option<String>,
}

/// Arguments of `impact-map sweep`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// Study: `planar_rrr` (the embedded planar_rrr_30deg scenario re-aimed), or a line_approach scenario file.
    study: String,
    /// Approach angles below the horizontal \[deg\], comma-separated.
    #[arg(long, default_value = "15,30,45,60,75")]
    angles: String,
    /// Approach speeds [m/s], comma-separated.
    #[arg(long, default_value = "0.05,0.1,0.2,0.3,0.5")]
    speeds: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// A scenario file, or an embedded scenario by name.
pub fn load_scenario(arg: &str) -> Result<Scenario, String> {
    if Path::new(arg).exists() {
        return Scenario::from_file(Path::new(arg)).map_err(|e| e.to_string());
    }
    if assets::scenario_names().contains(&arg) {
        return assets::embedded_scenario(arg).map_err(|e| e.to_string());
    }
    Err(format!(
        "{arg}: no such scenario file, and not an embedded scenario ({})",
        assets::scenario_names().join(", ")
    ))
}

/// `simulate --rigid`: model (8) with the impact map, printed like the flexible summary.
fn run_rigid(a: &SimArgs, sc: &Scenario, variant: &str) -> Result<ExitCode, String> {
    let inertia = impact_map::predictor::InertiaVariant::parse(variant)
        .ok_or_else(|| format!("--rigid {variant}: expected link, rho or theta"))?;
    let mut sim = sc
        .rigid_simulator(inertia)
        .map_err(|e| format!("{}: {e}", sc.source.display()))?;
    let start = Instant::now();
    sim.run(sc.duration)
        .map_err(|e| format!("{}: {e}", sc.source.display()))?;
    if let Some(out) = &a.out {
        let mut csv = String::from("t");
        let n = sim.q().len();
        for j in 0..n {
            csv += &format!(",q{}", j + 1);
        }
        for j in 0..n {
            csv += &format!(",qdot{}", j + 1);
        }
        csv.push('\n');
        for (t, q, qd) in sim.samples() {
            csv += &format!("{t}");
            for x in q.iter().chain(qd.iter()) {
                csv += &format!(",{x}");
            }
            csv.push('\n');
        }
        impact_map::util::write_atomic(out, csv.as_bytes())
            .map_err(|e| format!("--out {}: {e}", out.display()))?;
    }
    let deg = |v: &nalgebra::DVector<f64>| v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>();
    if a.json {
        let v = match sim.impact() {
            Some(i) => json!({
                "model": "rigid (8)",
                "inertia": inertia.name(),
                "contact_time": i.time,
                "qdot_minus_deg_s": deg(&i.qdot_minus),
                "qdot_plus_deg_s": deg(&i.qdot_plus),
                "normal_velocity_plus": i.normal_velocity_plus,
                "impulse_normal": i.impulse_normal,
            }),
            None => {
                json!({ "model": "rigid (8)", "inertia": inertia.name(), "contact_time": null, "note": "no contact" })
            }
        };
        out!(
            "{}",
            serde_json::to_string_pretty(&v).expect("finite numbers")
        );
    } else {
        out!(
            "scenario {} ({}), rigid-joint model (8) with {}: {} s simulated in {:.2} s",
            sc.name,
            sc.robot.name,
            inertia.name(),
            sim.time(),
            start.elapsed().as_secs_f64()
        );
        match sim.impact() {
            Some(i) => {
                let row = |v: &nalgebra::DVector<f64>| {
                    deg(v)
                        .iter()
                        .map(|x| format!("{x:8.2}"))
                        .collect::<String>()
                };
                out!(
                    "impact at {:.5} s; normal impulse {:.4} N s; J_N qdot+ = {:.1e} m/s",
                    i.time,
                    i.impulse_normal,
                    i.normal_velocity_plus
                );
                out!("                 [deg/s per joint]");
                out!("qdot-         {}", row(&i.qdot_minus));
                out!("qdot+         {}", row(&i.qdot_plus));
            }
            None => out!("no contact in {} s", sc.duration),
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Samples kept on either side of what the impact summary needs \[s\].
const MARGIN_S: f64 = 0.05;

pub fn run_simulate(a: &SimArgs) -> Result<ExitCode, String> {
    let sc = load_scenario(&a.scenario)?;
    if let Some(v) = &a.rigid {
        return run_rigid(a, &sc, v);
    }
    let mut sim = sc
        .simulator()
        .map_err(|e| format!("{}: {e}", sc.source.display()))?;
    let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ({elapsed})")
            .expect("valid template"),
    );
    bar.set_message(format!("simulating {} s", sc.duration));
    let start = Instant::now();
    let chunk = sc.duration / 1000.0;
    let mu = sc.environment.friction.mu;
    // Memory stays flat in the run's duration: after each of the 1000 chunks the new samples are
    // written (--out, streamed into a temporary file renamed into place at the end) and dropped, but
    // for those the impact summary still needs (from 50 ms before the contact to 50 ms past its fit
    // window); once that window has passed the summary is made, and every written sample can go.
    let mut csv = match &a.out {
        Some(out) => {
            let mut f =
                AtomicFile::create(out).map_err(|e| format!("--out {}: {e}", out.display()))?;
            sim.recording()
                .write_csv_header(f.writer())
                .map_err(|e| format!("--out {}: {e}", out.display()))?;
            Some(f)
        }
        None => None,
    };
    let mut written = 0usize;
    let mut early_summary = None;
    let mut flush = |sim: &mut impact_map::sim::Simulator,
                     written: &mut usize,
                     early: &mut Option<Result<ImpactSummary, SummaryError>>|
     -> Result<(), String> {
        let rec = sim.recording();
        if let (Some(f), Some(out)) = (csv.as_mut(), &a.out) {
            rec.write_csv_rows(f.writer(), *written..rec.len())
                .map_err(|e| format!("--out {}: {e}", out.display()))?;
        }
        *written = rec.len();
        let keep_from = match sim.impact_time() {
            None => sim.time() - MARGIN_S,
            Some(ti) if early.is_none() && sim.time() < ti + DEFAULT_FIT_WINDOW + MARGIN_S => {
                ti - MARGIN_S
            }
            Some(_) => {
                if early.is_none() {
                    *early = Some(summarize(sim, mu));
                }
                f64::INFINITY
            }
        };
        let drop = rec.t[..*written].partition_point(|&t| t < keep_from);
        sim.recording_mut().drop_oldest(drop);
        *written -= drop;
        Ok(())
    };
    for k in 1..=1000 {
        loop {
            match sim
                .advance(k as f64 * chunk)
                .map_err(|e| format!("{}: {e}", sc.source.display()))?
            {
                Stop::Reached => break,
                Stop::ContactStarted(_) | Stop::ContactEnded(_) => {}
            }
        }
        if bar.is_hidden() && start.elapsed() > Duration::from_secs(1) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position(k);
        flush(&mut sim, &mut written, &mut early_summary)?;
    }
    sim.run(sc.duration).map_err(|e| e.to_string())?;
    flush(&mut sim, &mut written, &mut early_summary)?;
    bar.finish_and_clear();
    if let (Some(f), Some(out)) = (csv, &a.out) {
        f.commit()
            .map_err(|e| format!("--out {}: {e}", out.display()))?;
    }
    // a summary made once its window had passed, with the run's final duration and peaks
    let summary = match early_summary {
        Some(Ok(mut s)) => {
            s.duration = sim.time();
            s.peak_penetration = sim.peak_penetration();
            s.peak_normal_force = sim.peak_normal_force();
            Ok(s)
        }
        Some(Err(e)) => Err(e),
        None => summarize(&sim, mu),
    };
    // a contact without a summary (the fit window cut short, a failed prediction) is an error, not a
    // silent null (regression: "contact_time": null although the contact happened, exit 0)
    if let (Err(e), Some(_)) = (&summary, sim.impact_time()) {
        return Err(format!("{}: {e}", sc.source.display()));
    }
    if a.json {
        let v = match &summary {
            Ok(s) => serde_json::to_value(s).expect("finite numbers"),
            Err(e) => {
                json!({ "duration": sim.time(), "contact_time": null, "note": e.to_string() })
            }
        };
        out!(
            "{}",
            serde_json::to_string_pretty(&v).expect("finite numbers")
        );
    } else {
        out!(
            "scenario {} ({}), {} s simulated in {:.2} s",
            sc.name,
            sc.robot.name,
            sim.time(),
            start.elapsed().as_secs_f64()
        );
        match &summary {
            Ok(s) => {
                let deg = |v: &[f64]| {
                    v.iter()
                        .map(|x| format!("{:8.2}", x.to_degrees()))
                        .collect::<String>()
                };
                out!(
                    "first contact at {:.5} s; peak penetration {:.2} um, peak normal force {:.1} N",
                    s.contact_time,
                    s.peak_penetration * 1e6,
                    s.peak_normal_force
                );
                out!("                 [deg/s per joint]                      error / |jump|");
                out!("qdot-         {}", deg(&s.qdot_minus));
                out!("gross qdot+   {}", deg(&s.gross_qdot_plus));
                out!(
                    "M             {}   {:6.2} %",
                    deg(&s.predicted_qdot_plus.link),
                    100.0 * s.relative_error.link
                );
                out!(
                    "M + B_rho     {}   {:6.2} %",
                    deg(&s.predicted_qdot_plus.rho),
                    100.0 * s.relative_error.rho
                );
                out!(
                    "M + B_theta   {}   {:6.2} %",
                    deg(&s.predicted_qdot_plus.theta),
                    100.0 * s.relative_error.theta
                );
            }
            Err(e) => out!("no impact summary: {e}"),
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run_sweep(a: &SweepArgs) -> Result<ExitCode, String> {
    let base = if a.study == "planar_rrr" {
        load_scenario("planar_rrr_30deg")?
    } else {
        load_scenario(&a.study)?
    };
    let angles = impact_map::util::parse_list(&a.angles).map_err(|e| format!("--angles: {e}"))?;
    let speeds = impact_map::util::parse_list(&a.speeds).map_err(|e| format!("--speeds: {e}"))?;
    let bar = ProgressBar::new((angles.len() * speeds.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs ({elapsed})")
            .expect("valid template"),
    );
    let tick = || bar.inc(1);
    let rows = planar_sweep_with_progress(&base, &angles, &speeds, &tick)
        .map_err(|e| format!("sweep {}: {e}", a.study));
    bar.finish_and_clear();
    let rows = rows?;
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&rows).expect("finite numbers")
        );
    } else {
        out!(
            "| angle [deg] | speed [m/s] | contacts | M [% of jump] | M + B_rho [%] | M + B_theta [%] | max abs error M / B_rho / B_theta [deg/s] |"
        );
        out!("|---|---|---|---|---|---|---|");
        for r in &rows {
            match (&r.relative_error, &r.max_abs_error_deg_s) {
                (Some(e), Some(m)) => out!(
                    "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} / {:.2} / {:.2} |",
                    r.approach_angle_deg,
                    r.speed,
                    r.contact_starts,
                    100.0 * e.link,
                    100.0 * e.rho,
                    100.0 * e.theta,
                    m.link,
                    m.rho,
                    m.theta
                ),
                _ => out!(
                    "| {} | {} | {} | failed: {} | | | |",
                    r.approach_angle_deg,
                    r.speed,
                    r.contact_starts,
                    r.error.as_deref().unwrap_or("?")
                ),
            }
        }
    }
    // a failed run exits 2 with one line on stderr naming it (regression: exit 2, empty stderr)
    let failed: Vec<_> = rows.iter().filter(|r| r.error.is_some()).collect();
    if let Some(first) = failed.first() {
        return Err(format!(
            "sweep {}: {} of {} runs failed (first: angle {} deg, speed {} m/s: {})",
            a.study,
            failed.len(),
            rows.len(),
            first.approach_angle_deg,
            first.speed,
            first.error.as_deref().unwrap_or("?")
        ));
    }
    Ok(ExitCode::SUCCESS)
}
