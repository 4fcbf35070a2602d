//! `impact-map robot init`: a robot file generated from a URDF.

use impact_map::model::from_urdf_file;
use impact_map::robot::robot_file_text;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `impact-map robot`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: RobotCommand,
}

#[derive(clap::Subcommand)]
enum RobotCommand {
    /// Write a robot file for a URDF: every moving joint with placeholder actuator values (marked
    /// PLACEHOLDER: the paper's Table I), the contact frame (default: the deepest leaf link), and a
    /// comment naming each choice.
    Init(InitArgs),
}

/// Arguments of `impact-map robot init`.
#[derive(clap::Args)]
struct InitArgs {
    /// The URDF.
    urdf: PathBuf,
    /// The link whose origin is the contact point; default: the deepest leaf link.
    #[arg(long)]
    contact_frame: Option<String>,
    /// Where to write the robot file (default: standard output). The `urdf` entry is written relative
    /// to it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace `--out` if it exists.
    #[arg(long)]
    force: bool,
}

pub fn run(a: &Args) -> Result<ExitCode, String> {
    let RobotCommand::Init(a) = &a.command;
    let model = from_urdf_file(&a.urdf).map_err(|e| e.to_string())?;
    for w in model.load_warnings() {
        eprintln!("warning: {}: {w}", a.urdf.display());
    }
    let urdf_ref = urdf_reference(&a.urdf, a.out.as_deref())?;
    let text = robot_file_text(&model, &urdf_ref, a.contact_frame.as_deref(), &a.urdf)
        .map_err(|e| e.to_string())?;
    match &a.out {
        None => print!("{text}"),
        Some(out) => {
            if out.exists() && !a.force {
                return Err(format!(
                    "{}: exists; pass --force to replace it",
                    out.display()
                ));
            }
            impact_map::util::write_atomic(out, text.as_bytes())
                .map_err(|e| format!("{}: cannot write: {e}", out.display()))?;
            eprintln!(
                "wrote {} ({} joints, placeholder actuator values)",
                out.display(),
                model.nv()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The URDF's path as the robot file names it: its file name when both are in one directory (or no
/// `--out`: the file is printed for the URDF's directory), else its absolute path.
fn urdf_reference(urdf: &Path, out: Option<&Path>) -> Result<String, String> {
    let name = urdf
        .file_name()
        .ok_or_else(|| format!("{}: not a file name", urdf.display()))?
        .to_string_lossy()
        .into_owned();
    let dir_of = |p: &Path| {
        let d = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        d.canonicalize().ok()
    };
    match out {
        None => Ok(name),
        Some(out) if dir_of(out).is_some() && dir_of(out) == dir_of(urdf) => Ok(name),
        Some(_) => urdf
            .canonicalize()
            .map(|p| p.to_string_lossy().into_owned())
            .map_err(|e| format!("{}: {e}", urdf.display())),
    }
}
