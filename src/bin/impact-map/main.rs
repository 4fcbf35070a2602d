//! `impact-map`: command-line front end of the impact-map library.
//!
//! Every command prints JSON (or a table) on stdout; on bad input it prints one line on stderr and
//! exits with code 2.

/// `println!` that never panics: a closed pipe (`impact-map ... | head`) ends the command quietly with
/// exit code 0 (the Unix convention); any other failed write (a full disk) is handed back to the command
/// as an error, which then ends with one line on stderr and exit code 2.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        match writeln!(std::io::stdout().lock(), $($arg)*) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                return Ok(std::process::ExitCode::SUCCESS)
            }
            Err(e) => return Err(format!("stdout: {e}")),
        }
    }};
}

mod analysis_cmd;
mod common;
mod identify_cmd;
mod model_cmd;
mod predict_cmd;
#[cfg(feature = "rapier")]
mod rapier_cmd;
mod robot_cmd;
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
    /// Identify the apparent motor inertia (a shared K_T, or b_theta per joint), mu and restitution from
    /// recorded impacts: least squares on the eq (17) errors, bootstrap intervals, identifiability report.
    Identify(identify_cmd::IdentifyArgs),
    /// Run a scenario in the Rapier world (the robot as a multibody with series-elastic joints) and
    /// print one impact report per impact: predictions vs the engine's velocity jump.
    #[cfg(feature = "rapier")]
    Rapier(rapier_cmd::RapierArgs),
    /// Robot files: `robot init ROBOT.urdf` writes one for a URDF, with placeholder actuator values.
    Robot(robot_cmd::Args),
}

/// Where to report an internal error.
const REPORT_URL: &str = "https://github.com/impact-map/impact-map/issues";

/// Exit code of an internal error (BSD `EX_SOFTWARE`).
const EXIT_INTERNAL: u8 = 70;

fn main() -> ExitCode {
    // an internal bug prints one line (a backtrace only when RUST_BACKTRACE asks) and exits with 70
    let wants_backtrace = std::env::var_os("RUST_BACKTRACE").is_some_and(|v| v != "0");
    if !wants_backtrace {
        std::panic::set_hook(Box::new(|info| {
            let msg = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            let at = info
                .location()
                .map(|l| format!(" at {}:{}", l.file(), l.line()))
                .unwrap_or_default();
            eprintln!(
                "impact-map: internal error: {msg}{at}; please report it with the command line at {REPORT_URL}"
            );
        }));
    }
    // SIGINT, SIGTERM, SIGHUP: outputs are only ever replaced whole (write_atomic), so nothing partial
    // is left; remove a temporary file being written and exit 128 + the signal (130, 143, 129: the
    // shell's convention)
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            std::thread::spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    impact_map::util::remove_pending_temp_files();
                    let name = match sig {
                        SIGTERM => "terminated (SIGTERM)",
                        SIGHUP => "hung up (SIGHUP)",
                        _ => "interrupted",
                    };
                    eprintln!("impact-map: {name}");
                    std::process::exit(128 + sig);
                }
            });
        }
    }
    #[cfg(windows)]
    let _ = ctrlc::set_handler(|| {
        impact_map::util::remove_pending_temp_files();
        eprintln!("impact-map: interrupted");
        std::process::exit(130);
    });
    match std::panic::catch_unwind(run) {
        Ok(code) => code,
        Err(_) => ExitCode::from(EXIT_INTERNAL),
    }
}

/// clap's errors as one line (regression, issue 14: `--inertia motor` printed four lines); help and
/// version as clap prints them.
fn clap_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return ExitCode::from(if e.exit_code() == 0 { 0 } else { 2 });
    }
    let text = e.render().to_string();
    let message: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:")
        })
        .map(|l| l.strip_prefix("error: ").unwrap_or(l))
        .collect();
    eprintln!("impact-map: error: {} (see --help)", message.join(" "));
    ExitCode::from(2)
}

/// Whether the process started with its standard output closed (`>&-`). Rust's runtime reopens a
/// closed standard descriptor on `/dev/null`, read-write, before `main`, so every write would succeed
/// and the results be lost with exit 0; a shell's `> /dev/null` opens it write-only.
#[cfg(unix)]
fn stdout_was_closed() -> bool {
    // SAFETY: fcntl(F_GETFL) and fstat only read the descriptor's flags and status into `st`
    unsafe {
        let flags = libc::fcntl(1, libc::F_GETFL);
        if flags == -1 {
            return true;
        }
        if flags & libc::O_ACCMODE != libc::O_RDWR {
            return false;
        }
        let mut st: libc::stat = std::mem::zeroed();
        if libc::fstat(1, &mut st) != 0 {
            return true;
        }
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata("/dev/null").is_ok_and(|null| {
            null.rdev() == st.st_rdev as u64 && (st.st_mode & libc::S_IFMT) == libc::S_IFCHR
        })
    }
}

#[cfg(not(unix))]
fn stdout_was_closed() -> bool {
    false
}

fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_error(e),
    };
    if stdout_was_closed() {
        eprintln!(
            "impact-map: error: standard output is closed, so the results could not be written"
        );
        return ExitCode::from(2);
    }
    if std::env::var_os("IMPACT_MAP_TEST_INTERNAL_ERROR").is_some() {
        // a deliberate internal error, for the test of the panic hook only
        panic!("deliberate internal error (IMPACT_MAP_TEST_INTERNAL_ERROR is set)");
    }
    let result = match cli.command {
        Command::Model(a) => model_cmd::run(&a),
        Command::Predict(a) => predict_cmd::run(&a),
        Command::Simulate(a) => simulate_cmd::run_simulate(&a),
        Command::Sweep(a) => simulate_cmd::run_sweep(&a),
        Command::Analyze(a) => analysis_cmd::run_analyze(&a),
        Command::Campaign(a) => analysis_cmd::run_campaign(&a),
        Command::Identify(a) => identify_cmd::run(&a),
        #[cfg(feature = "rapier")]
        Command::Rapier(a) => rapier_cmd::run(&a),
        Command::Robot(a) => robot_cmd::run(&a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("impact-map: error: {e}");
            ExitCode::from(2)
        }
    }
}
