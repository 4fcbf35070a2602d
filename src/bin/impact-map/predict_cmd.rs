//! `impact-map predict`: the refined impact map (eq 16) for a batch of cases.

use crate::common::{load_robot, rows, vec_of};
use impact_map::Robot;
use impact_map::predictor::{
    self, Contact, FrictionLaw, InertiaVariant, Outcome, PredictorData, PredictorSettings,
};
use nalgebra::{DVector, Unit, Vector3};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `impact-map predict`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Robot file (TOML); default: the embedded Panda.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Inertia used in the map: link (M), rho (M + B_rho) or theta (M + B_theta, the paper's).
    #[arg(long, default_value = "theta", value_parser = ["link", "rho", "theta"])]
    inertia: String,
    /// Coulomb friction coefficient mu >= 0 (the paper's experiments: 0.3); a case's "mu" overrides.
    #[arg(long, default_value_t = 0.3)]
    mu: f64,
    /// Restitution coefficient e in [0, 1] (the paper: 0).
    #[arg(long, default_value_t = 0.0)]
    restitution: f64,
    /// Tangential law: paper (eq 16, sliding) or coulomb (sticking when sliding would reverse the slip).
    #[arg(long, default_value = "paper", value_parser = ["paper", "coulomb"])]
    friction_law: String,
    /// JSON file with an array of cases {"q": [...], "qdot": [...], "mu"?: x, "normal"?: [x, y, z]}, or - for stdin.
    #[arg(long)]
    cases: String,
}

pub fn run(a: &Args) -> Result<ExitCode, String> {
    let robot = load_robot(&a.robot)?;
    let text = if a.cases == "-" {
        impact_map::util::read_text_from(std::io::stdin().lock())
            .map_err(|e| format!("--cases -: cannot read stdin: {e}"))?
    } else {
        impact_map::util::read_text(std::path::Path::new(&a.cases))
            .map_err(|e| format!("--cases {}: {e}", a.cases))?
    };
    let cases: Vec<Value> = match serde_json::from_str(&text) {
        Ok(Value::Array(v)) => v,
        Ok(_) => {
            return Err(format!(
                "--cases {}: expected a JSON array of cases",
                a.cases
            ));
        }
        Err(e) => return Err(format!("--cases {}: invalid JSON: {e}", a.cases)),
    };
    let settings = PredictorSettings {
        inertia: InertiaVariant::parse(&a.inertia).expect("clap restricts the values"),
        mu: a.mu,
        restitution: a.restitution,
        friction_law: if a.friction_law == "coulomb" {
            FrictionLaw::Coulomb
        } else {
            FrictionLaw::PaperSliding
        },
        ..Default::default()
    };
    let mut data = PredictorData::new(&robot).map_err(|e| format!("{}: {e}", robot.name))?;
    let mut failed = 0;
    let out: Vec<Value> = cases
        .iter()
        .enumerate()
        .map(|(i, c)| match one_case(&robot, &mut data, c, &settings) {
            Ok(v) => v,
            Err(e) => {
                failed += 1;
                json!({ "error": format!("case {i}: {e}") })
            }
        })
        .collect();
    out!(
        "{}",
        serde_json::to_string_pretty(&out).expect("finite numbers")
    );
    if failed > 0 {
        eprintln!(
            "impact-map: error: {failed} of {} cases failed (see their \"error\" entries)",
            out.len()
        );
        return Ok(ExitCode::from(2));
    }
    Ok(ExitCode::SUCCESS)
}

fn numbers(case: &Value, key: &str, len: usize) -> Result<Option<Vec<f64>>, String> {
    let Some(v) = case.get(key) else {
        return Ok(None);
    };
    let arr = v
        .as_array()
        .ok_or_else(|| format!("\"{key}\" must be an array of numbers"))?;
    let vals: Vec<f64> = arr
        .iter()
        .enumerate()
        .map(|(k, x)| {
            x.as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("\"{key}\"[{k}] is not a finite number"))
        })
        .collect::<Result<_, _>>()?;
    if vals.len() != len {
        return Err(format!(
            "\"{key}\" has {} entries, expected {len}",
            vals.len()
        ));
    }
    Ok(Some(vals))
}

fn one_case(
    robot: &Robot,
    data: &mut PredictorData,
    case: &Value,
    base: &PredictorSettings,
) -> Result<Value, String> {
    let Some(obj) = case.as_object() else {
        return Err("a case must be an object".into());
    };
    // an unknown key (a typo such as "Mu") would otherwise be ignored and the default used
    const KEYS: [&str; 4] = ["q", "qdot", "mu", "normal"];
    if let Some(k) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(format!(
            "unknown key \"{k}\" (a case has \"q\", \"qdot\", \"mu\", \"normal\")"
        ));
    }
    let n = robot.model.nv();
    let q = numbers(case, "q", n)?.ok_or("missing \"q\"")?;
    let qd = numbers(case, "qdot", n)?.ok_or("missing \"qdot\"")?;
    let mut settings = *base;
    if let Some(mu) = case.get("mu") {
        settings.mu = mu.as_f64().ok_or("\"mu\" must be a number")?;
    }
    let normal = match numbers(case, "normal", 3)? {
        Some(v) => {
            let n = Vector3::new(v[0], v[1], v[2]);
            if n.norm() < 1e-12 {
                return Err("\"normal\" has zero length".into());
            }
            Unit::new_normalize(n)
        }
        None => Vector3::z_axis(),
    };
    let contact = Contact::end_effector(robot, normal);
    let (q, qd) = (DVector::from_vec(q), DVector::from_vec(qd));
    let p = predictor::predict(&robot.model, data, &q, &qd, &contact, &settings)
        .map_err(|e| e.to_string())?;
    let v3 = |v: &Vector3<f64>| vec![v.x, v.y, v.z];
    Ok(json!({
        "outcome": if p.outcome == Outcome::Impact { "impact" } else { "no_impact" },
        "qdot_plus": vec_of(&p.qdot_plus),
        "impulse_normal": p.impulse_normal,
        "impulse_tangential": v3(&p.impulse_tangential),
        "contact_point": v3(&p.contact_point),
        "contact_velocity_minus": v3(&p.contact_velocity_minus),
        "contact_velocity_plus": v3(&p.contact_velocity_plus),
        "friction_mode": p.friction_mode.name(),
        "u_t": v3(&p.u_t),
        "inertia": settings.inertia.name(),
        "mu": settings.mu,
        "restitution": settings.restitution,
        "mass_matrix_used": rows(&p.mass_matrix),
        "jacobian_normal": rows(&p.jacobian_normal),
        "jacobian_tangential": rows(&p.jacobian_tangential),
        "jacobian_tilde": rows(&p.jacobian_tilde),
        "delassus": p.delassus,
    }))
}
