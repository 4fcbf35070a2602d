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
    /// JSON file with an array of cases {"q": [...], "qdot": [...], "mu"?: x, "normal"?: [x, y, z],
    /// "object"?: {...}}, or - for stdin. An "object" is the body struck (the two-body map):
    /// {"mass": kg, "inertia": [[3x3] kg m^2 about its centre of mass, world axes], "com": [x, y, z] m,
    /// "linear_velocity"?: [m/s], "angular_velocity"?: [rad/s]}, or {"kinematic": true, "com": ...,
    /// velocities} for a body whose motion is imposed; world frame, velocities default to zero.
    #[arg(long)]
    cases: String,
    /// JSON Lines in and out: one case per input line, one result per output line. Without it the
    /// results are a JSON array; either way each case is read, predicted and written before the next
    /// (memory stays flat in the number of cases).
    #[arg(long)]
    jsonl: bool,
}

/// Where the cases come from: a file, or stdin for `-`.
fn input(a: &Args) -> Result<Box<dyn std::io::BufRead>, String> {
    use impact_map::util::LimitedReader;
    if a.cases == "-" {
        return Ok(Box::new(std::io::BufReader::new(LimitedReader::new(
            std::io::stdin(),
        ))));
    }
    let f = std::fs::File::open(&a.cases).map_err(|e| format!("--cases {}: {e}", a.cases))?;
    Ok(Box::new(std::io::BufReader::new(LimitedReader::new(f))))
}

/// Writes the results as they come: a pretty JSON array, or JSON Lines.
struct Writer {
    out: std::io::BufWriter<std::io::Stdout>,
    jsonl: bool,
    written: usize,
}

impl Writer {
    fn case(&mut self, v: &Value) -> std::io::Result<()> {
        use std::io::Write;
        if self.jsonl {
            serde_json::to_writer(&mut self.out, v)?;
            writeln!(self.out)?;
        } else {
            let text = serde_json::to_string_pretty(v).map_err(std::io::Error::other)?;
            let sep = if self.written == 0 { "[\n" } else { ",\n" };
            write!(self.out, "{sep}")?;
            for (k, line) in text.lines().enumerate() {
                if k > 0 {
                    writeln!(self.out)?;
                }
                write!(self.out, "  {line}")?;
            }
        }
        self.written += 1;
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        use std::io::Write;
        if !self.jsonl {
            if self.written == 0 {
                writeln!(self.out, "[]")?;
            } else {
                writeln!(self.out, "\n]")?;
            }
        }
        self.out.flush()
    }
}

/// Visits the elements of a JSON array one at a time (memory flat in the number of cases).
struct EachCase<'a, F: FnMut(Value) -> Result<(), std::io::Error>>(
    &'a mut F,
    &'a mut Option<std::io::Error>,
);

impl<'de, F: FnMut(Value) -> Result<(), std::io::Error>> serde::de::Visitor<'de>
    for EachCase<'_, F>
{
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON array of cases")
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while let Some(v) = seq.next_element::<Value>()? {
            if let Err(e) = (self.0)(v) {
                *self.1 = Some(e);
                return Err(serde::de::Error::custom("output failed"));
            }
        }
        Ok(())
    }
}

pub fn run(a: &Args) -> Result<ExitCode, String> {
    let robot = load_robot(&a.robot)?;
    for (flag, v, ok) in [
        ("--mu", a.mu, a.mu >= 0.0),
        (
            "--restitution",
            a.restitution,
            (0.0..=1.0).contains(&a.restitution),
        ),
    ] {
        if !(v.is_finite() && ok) {
            return Err(format!(
                "{flag} {v}: must be finite{}",
                if flag == "--mu" {
                    " and >= 0"
                } else {
                    " and in [0, 1]"
                }
            ));
        }
    }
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
    let mut reader = input(a)?;
    let mut w = Writer {
        out: std::io::BufWriter::new(std::io::stdout()),
        jsonl: a.jsonl,
        written: 0,
    };
    let (mut total, mut failed) = (0usize, 0usize);
    let mut each = |c: Value| -> std::io::Result<()> {
        let v = match one_case(&robot, &mut data, &c, &settings) {
            Ok(v) => v,
            Err(e) => {
                failed += 1;
                json!({ "error": format!("case {total}: {e}") })
            }
        };
        total += 1;
        w.case(&v)
    };
    let mut write_error = None;
    let parsed: Result<(), String> = if a.jsonl {
        let mut line = String::new();
        let mut number = 0;
        loop {
            line.clear();
            match std::io::BufRead::read_line(&mut reader, &mut line) {
                Ok(0) => break Ok(()),
                Ok(_) => {}
                Err(e) => break Err(format!("--cases {}: {e}", a.cases)),
            }
            number += 1;
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<Value>(&line) {
                Ok(v) => {
                    if let Err(e) = each(v) {
                        write_error = Some(e);
                        break Ok(());
                    }
                }
                Err(e) => {
                    break Err(format!(
                        "--cases {}: line {number}: invalid JSON: {e}",
                        a.cases
                    ));
                }
            }
        }
    } else {
        let mut de = serde_json::Deserializer::from_reader(&mut reader);
        match serde::Deserializer::deserialize_seq(&mut de, EachCase(&mut each, &mut write_error)) {
            Ok(()) => de
                .end()
                .map_err(|e| format!("--cases {}: invalid JSON after the array: {e}", a.cases)),
            Err(_) if write_error.is_some() => Ok(()),
            Err(e) if e.is_data() && total == 0 => Err(format!(
                "--cases {}: expected a JSON array of cases (or --jsonl: one case per line)",
                a.cases
            )),
            Err(e) => Err(format!("--cases {}: invalid JSON: {e}", a.cases)),
        }
    };
    if let Some(e) = write_error {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            return Ok(ExitCode::SUCCESS);
        }
        return Err(format!("stdout: {e}"));
    }
    // what was streamed stays valid JSON even when the input broke off
    if let Err(e) = w.finish() {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            return Ok(ExitCode::SUCCESS);
        }
        return Err(format!("stdout: {e}"));
    }
    parsed?;
    if failed > 0 {
        eprintln!(
            "impact-map: error: {failed} of {total} cases failed (see their \"error\" entries)"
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
    const KEYS: [&str; 5] = ["q", "qdot", "mu", "normal", "object"];
    if let Some(k) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(format!(
            "unknown key \"{k}\" (a case has \"q\", \"qdot\", \"mu\", \"normal\", \"object\")"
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
    let object = case
        .get("object")
        .map(predictor::contact_object_from_json)
        .transpose()?;
    let p = match &object {
        None => predictor::predict(&robot.model, data, &q, &qd, &contact, &settings),
        Some(o) => predictor::predict_two_body(&robot.model, data, &q, &qd, &contact, o, &settings),
    }
    .map_err(|e| e.to_string())?;
    let v3 = |v: &Vector3<f64>| vec![v.x, v.y, v.z];
    let mut out = json!({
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
    });
    if let Some(o) = &p.object {
        out["object_linear_velocity_plus"] = json!(v3(&o.linear_velocity_plus));
        out["object_angular_velocity_plus"] = json!(v3(&o.angular_velocity_plus));
    }
    Ok(out)
}
