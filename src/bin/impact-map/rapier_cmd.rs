//! `impact-map rapier`: a scenario in the Rapier world, with impact reports.

use crate::simulate_cmd::load_scenario;
use impact_map::rapier::{ContactMode, RapierSettings, RapierWorld};
use impact_map::sim::Stop;
use impact_map::sim::schedule::{self, BaseStepper};
use impact_map::util::Num;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `impact-map rapier`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct RapierArgs {
    /// Scenario file or embedded scenario name; default the embedded panda_type01.
    #[arg(default_value = "panda_type01")]
    scenario: String,
    /// Contact law between the sphere and the plate.
    #[arg(long, default_value = "rapier", value_parser = ["rapier", "hunt-crossley"])]
    contact: String,
    /// Simulated duration \[s\]; default the scenario's.
    #[arg(long)]
    duration: Option<f64>,
    /// Print {"duration": s, "reports": [...]} as JSON.
    #[arg(long)]
    json: bool,
    /// Write the recording as CSV (the simulator's format).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(a: &RapierArgs) -> Result<ExitCode, String> {
    let sc = load_scenario(&a.scenario)?;
    let contact = if a.contact == "hunt-crossley" {
        ContactMode::HuntCrossley
    } else {
        ContactMode::Rapier
    };
    let duration = a.duration.unwrap_or(sc.duration);
    if !(duration.is_finite() && duration > 0.0) {
        return Err(format!(
            "--duration {}: must be a positive number of seconds",
            Num(duration)
        ));
    }
    let mut world = RapierWorld::from_scenario(
        &sc,
        RapierSettings {
            contact,
            ..Default::default()
        },
    )
    .map_err(|e| format!("{}: {e}", sc.source.display()))?;
    let start = std::time::Instant::now();
    // refused up front when over the step bound; then in 1000 chunks with a progress bar (shown on a
    // terminal after 1 s), the last `run` recording the final sample
    let physics_hz = world.settings().physics_hz;
    if duration * physics_hz < 1.0 {
        return Err(format!(
            "--duration {}: shorter than one physics step of {} s",
            Num(duration),
            Num(1.0 / physics_hz)
        ));
    }
    let steps = (duration * physics_hz).ceil();
    if steps > world.max_steps() as f64 {
        return Err(format!(
            "{}: a run to t = {} s takes {steps:.3e} physics steps, more than max_steps = {} ([simulation] max_steps raises the bound)",
            sc.source.display(),
            Num(duration),
            world.max_steps()
        ));
    }
    let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ({elapsed})")
            .expect("valid template"),
    );
    bar.set_message(format!("rapier {} s", Num(duration)));
    for k in 1..1000u64 {
        let t = duration * k as f64 / 1000.0;
        while !matches!(
            schedule::advance(&mut world, t)
                .map_err(|e| format!("{}: {e}", sc.source.display()))?,
            Stop::Reached
        ) {}
        if bar.is_hidden() && start.elapsed() > std::time::Duration::from_secs(1) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position(k);
    }
    world
        .run(duration)
        .map_err(|e| format!("{}: {e}", sc.source.display()))?;
    bar.finish_and_clear();
    let reports = world.take_reports();
    for f in world.monitor_failures() {
        eprintln!("{}: {f}", sc.source.display());
    }
    let wall = start.elapsed().as_secs_f64();
    if let Some(out) = &a.out {
        impact_map::util::write_atomic(out, world.recording().to_csv().as_bytes())
            .map_err(|e| format!("--out {}: {e}", out.display()))?;
    }
    if a.json {
        out!(
            "{}",
            serde_json::to_string_pretty(
                &json!({ "duration": duration, "contact": a.contact, "reports": reports })
            )
            .expect("finite")
        );
    } else {
        out!(
            "scenario {} in Rapier ({} contact), {} s simulated in {wall:.2} s; {} contact starts, {} impact reports",
            sc.name,
            a.contact,
            Num(duration),
            world.contact_starts(),
            reports.len()
        );
        let deg = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:8.2}", x.to_degrees()))
                .collect::<String>()
        };
        let err = |v: &[f64]| v.iter().map(|x| format!("{x:8.2}")).collect::<String>();
        for r in &reports {
            out!(
                "impact at {:.5} s, contact point {:.4?} m, normal {:.3?}",
                r.time,
                r.contact_point,
                r.normal
            );
            out!("  qdot-              [deg/s] {}", deg(&r.qdot_minus));
            out!(
                "  Rapier gross qdot+ [deg/s] {}",
                deg(&r.simulated_qdot_plus)
            );
            out!(
                "  M           |error| [deg/s] {}",
                err(&r.abs_error_deg_s.link)
            );
            out!(
                "  M + B_rho   |error| [deg/s] {}",
                err(&r.abs_error_deg_s.rho)
            );
            out!(
                "  M + B_theta |error| [deg/s] {}",
                err(&r.abs_error_deg_s.theta)
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
