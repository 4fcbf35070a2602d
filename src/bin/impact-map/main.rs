//! `impact-map`: command-line front end of the impact-map library.
//!
//! Every command prints JSON (or a table) on stdout; on bad input it prints one line on stderr and
//! exits with code 2.

/// `println!` that hands a failed write (a closed pipe, a full disk) back to the command as an error
/// instead of panicking: the command then ends with one line on stderr and exit code 2.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err(|e| format!("stdout: {e}"))?
    }};
}

mod analysis_cmd;
mod common;
mod model_cmd;
mod predict_cmd;
#[cfg(feature = "rapier")]
mod rapier_cmd;
mod simulate_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "impact-map",
    version,
    about = "Post-impact velocity prediction for torque-controlled flexible-joint robots (Rey Arias et al., RA-L)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the model quantities at a configuration as JSON: mass matrix, gravity torques, motor
    /// inertias, contact-point position and Jacobian.
    Model(model_cmd::Args),
    /// Predict post-impact joint velocities with the refined impact map (eq 16) for a JSON array of
    /// cases; prints a JSON array, one object (or {"error": ...}) per case.
    Predict(predict_cmd::Args),
    /// Simulate a scenario with the flexible-joint model (eqs 1-6); print the impact summary (or JSON) and
    /// optionally write the recording as CSV.
    Simulate(simulate_cmd::SimArgs),
    /// The planar study over approach angles x speeds: errors of the three predictions (parallel).
    Sweep(simulate_cmd::SweepArgs),
    /// Analyse a recorded impact (Sec. IV): detect the impact, fit the gross post-impact velocity and
    /// compare every predictor variant (error of eq 17).
    Analyze(analysis_cmd::AnalyzeArgs),
    /// Simulate the Panda experiment types of Table II with repetitions, analyse them and write the
    /// Table III/IV analogs, figures and a JSON summary.
    Campaign(analysis_cmd::CampaignArgs),
    /// Run a scenario in the Rapier world (the robot as a multibody with series-elastic joints) and
    /// print one impact report per impact: predictions vs the engine's velocity jump.
    #[cfg(feature = "rapier")]
    Rapier(rapier_cmd::RapierArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(a) => model_cmd::run(&a),
        Command::Predict(a) => predict_cmd::run(&a),
        Command::Simulate(a) => simulate_cmd::run_simulate(&a),
        Command::Sweep(a) => simulate_cmd::run_sweep(&a),
        Command::Analyze(a) => analysis_cmd::run_analyze(&a),
        Command::Campaign(a) => analysis_cmd::run_campaign(&a),
        #[cfg(feature = "rapier")]
        Command::Rapier(a) => rapier_cmd::run(&a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("impact-map: error: {e}");
            ExitCode::from(2)
        }
    }
}
