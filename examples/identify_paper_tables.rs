//! Can the paper's published tables identify `K_T`? (issue 17's study)
//!
//! The paper prints, per experiment type, the measured mean ante-impact velocity `q̇⁻` and the fitted
//! mean post-impact velocity `q̂̇⁺` (Table III), and the motion direction and tool tilt (Table II); it
//! does not print the configurations at impact. Here the configuration `q_t` of each type is free,
//! constrained only by Table II: the tool axis tilted as the table says, the sphere-centre velocity
//! `J(q_t) q̇⁻` within 30° of the motion axis and descending, the joints 0.1 rad inside their limits.
//! For each `K_T` on a grid (`b_θ = b_ρ / (1 + K_T)`, eq 5; `K_T = 0` is `M + B_ρ`, a huge `K_T` is
//! `M` alone) and each μ, every `q_t` is fitted (Levenberg–Marquardt, penalties for the constraints,
//! from the constraint-only configuration nearest the ready pose and 24 random starts around it) so
//! that the refined map (eq 16) sends Table III's `q̇⁻` to its `q̂̇⁺`; the table
//! printed is the remaining rms error over the 70 joint values [°/s].
//!
//! If the profile over `K_T` is flat, the tables cannot identify `K_T`: a free configuration absorbs
//! the inertia. Nothing here is tuned to an answer: the grid, the constraints (Table II's, with the
//! 30° cone and 0.1 rad margin of `design_panda_scenarios`) and the starts are fixed up front.
//!
//! Run: `cargo run --release --example identify_paper_tables`.

use impact_map::Robot;
use impact_map::assets::{self, PaperTableIiRow};
use impact_map::dynamics::{self, Data};
use impact_map::predictor::{self, Contact, PredictorData, PredictorSettings};
use nalgebra::{DMatrix, DVector, Vector3};
use std::f64::consts::PI;

/// Weight of the constraint penalties (°/s per unit of violation).
const PENALTY: f64 = 1e3;
/// The motion-direction cone of Table II's axis \[deg\].
const CONE_DEG: f64 = 30.0;
/// Distance kept from every joint limit \[rad\].
const LIMIT_MARGIN_RAD: f64 = 0.1;
/// Random starts per type and grid point, around the constraint-only configuration.
const STARTS: usize = 24;
/// Their spread: uniform in ± this per joint \[rad\].
const SPREAD_RAD: f64 = 0.5;

struct Fit<'a> {
    robot: &'a Robot,
    /// Weight of the prediction errors (0: the constraints alone, for the first stage).
    weight: f64,
    row: PaperTableIiRow,
    qdm: DVector<f64>,
    qdp_deg: DVector<f64>,
    settings: PredictorSettings,
}

impl Fit<'_> {
    /// Residuals: the 7 prediction errors [°/s], then the penalties.
    fn residuals(&self, data: &mut PredictorData, q: &DVector<f64>) -> DVector<f64> {
        let model = &self.robot.model;
        let mut r = Vec::with_capacity(7 + 3 + 2 + 14);
        let contact = Contact::end_effector_on_horizontal(self.robot);
        match predictor::predict(model, data, q, &self.qdm, &contact, &self.settings) {
            Ok(p) => r.extend(
                (0..7).map(|j| self.weight * (p.qdot_plus[j].to_degrees() - self.qdp_deg[j])),
            ),
            Err(_) => r.extend([1e6 * self.weight.max(1e-3); 7]),
        }
        let mut d = Data::new(model);
        dynamics::forward_kinematics(model, &mut d, q).expect("finite q");
        let pose = dynamics::frame_pose(model, &d, self.robot.contact.frame);
        let z = pose.rotation * Vector3::z();
        r.extend((z - self.row.tool_axis()).iter().map(|e| PENALTY * e));
        let (c, body) = impact_map::contact::sphere_centre(self.robot, &d).expect("sphere");
        let mut jac = DMatrix::zeros(6, 7);
        dynamics::point_jacobian(model, &d, Some(body), &c, &mut jac);
        let v: Vector3<f64> = (jac.rows(0, 3) * &self.qdm).fixed_rows::<3>(0).into_owned();
        let angle = v.angle(&Vector3::from(self.row.motion));
        r.push(PENALTY * (angle - CONE_DEG.to_radians()).max(0.0));
        r.push(PENALTY * (v.z / v.norm().max(1e-12)).max(0.0));
        for (i, j) in model.joints().iter().enumerate() {
            r.push(PENALTY * (q[i] - (j.limits.upper - LIMIT_MARGIN_RAD)).max(0.0));
            r.push(PENALTY * ((j.limits.lower + LIMIT_MARGIN_RAD) - q[i]).max(0.0));
        }
        DVector::from_vec(r)
    }

    /// Levenberg–Marquardt from `q0` (finite-difference Jacobian); the fitted q and its residuals.
    fn solve(&self, data: &mut PredictorData, q0: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let mut q = q0.clone();
        let mut r = self.residuals(data, &q);
        let mut lambda = 1e-3;
        for _ in 0..200 {
            let h = 1e-7;
            let mut jac = DMatrix::zeros(r.len(), 7);
            for i in 0..7 {
                let mut qp = q.clone();
                qp[i] += h;
                jac.set_column(i, &((self.residuals(data, &qp) - &r) / h));
            }
            let jtj = jac.transpose() * &jac;
            let g = jac.transpose() * &r;
            let mut improved = false;
            for _ in 0..20 {
                let mut a = jtj.clone();
                for i in 0..7 {
                    a[(i, i)] += lambda * (jtj[(i, i)] + 1e-9);
                }
                let Some(ch) = a.cholesky() else {
                    lambda *= 4.0;
                    continue;
                };
                let cand = &q + ch.solve(&(-&g));
                let rc = self.residuals(data, &cand);
                if rc.norm_squared() < r.norm_squared() {
                    let gain = r.norm_squared() - rc.norm_squared();
                    q = cand;
                    r = rc;
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = gain > 1e-14 * r.norm_squared().max(1e-300);
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        (q, r)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base = assets::panda()?;
    let paper = assets::paper_tables();
    let q_ready = DVector::from_vec(vec![
        0.0,
        -PI / 4.0,
        0.0,
        -3.0 * PI / 4.0,
        0.0,
        PI / 2.0,
        PI / 4.0,
    ]);
    let kts = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 10.0, 30.0, 1e6];
    let mus = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
    let start = std::time::Instant::now();
    println!(
        "rms error of eq (16) against Table III over the 70 joint values [deg/s], configurations free (Table II constraints):\n"
    );
    print!("| K_T |");
    for mu in mus {
        print!(" mu {mu} |");
    }
    println!(" worst constraint violation |");
    println!("|---|{}---|", "---|".repeat(mus.len()));
    let mut best = (f64::MAX, 0.0, 0.0);
    let mut at3 = 0.0;
    let mut at0 = 0.0;
    for kt in kts {
        let mut robot = base.clone();
        for a in &mut robot.actuators.joints {
            a.torque_gain = kt;
            a.apparent_inertia = a.motor_inertia / (1.0 + kt);
        }
        let mut data = PredictorData::new(&robot)?;
        let label = match kt {
            0.0 => "0 (M + B_rho)".to_string(),
            k if k >= 1e5 => "1e6 (M alone)".to_string(),
            k => format!("{k}"),
        };
        print!("| {label} |");
        let mut worst_violation = 0.0f64;
        for mu in mus {
            let settings = PredictorSettings {
                mu,
                ..Default::default()
            };
            let mut sum = 0.0;
            for row in assets::paper_table_ii() {
                let t3 = paper.iii(row.number).ok_or("no Table III row")?;
                let mut fit = Fit {
                    robot: &robot,
                    weight: 0.0,
                    row,
                    qdm: DVector::from_iterator(7, t3.qdot_minus.iter().map(|v| v.to_radians())),
                    qdp_deg: DVector::from_column_slice(&t3.gross_qdot_plus),
                    settings,
                };
                // stage 1: the constraints alone, from the ready pose (the scenarios' rule without
                // its 15 deg descent); stage 2: the fit, from there and from STARTS perturbations
                let (qc, _) = fit.solve(&mut data, &q_ready);
                fit.weight = 1.0;
                let mut rng = 0x9E3779B97F4A7C15u64 ^ u64::from(row.number);
                let mut uniform = || {
                    rng ^= rng << 13;
                    rng ^= rng >> 7;
                    rng ^= rng << 17;
                    (rng >> 11) as f64 / (1u64 << 53) as f64
                };
                let starts: Vec<DVector<f64>> = std::iter::once(qc.clone())
                    .chain((0..STARTS).map(|_| {
                        &qc + DVector::from_iterator(
                            7,
                            (0..7).map(|_| SPREAD_RAD * (2.0 * uniform() - 1.0)),
                        )
                    }))
                    .collect();
                let (_, r) = starts
                    .iter()
                    .map(|q0| fit.solve(&mut data, q0))
                    .min_by(|a, b| a.1.norm_squared().total_cmp(&b.1.norm_squared()))
                    .expect("starts");
                sum += r.rows(0, 7).norm_squared();
                worst_violation = worst_violation.max(r.rows(7, r.len() - 7).amax() / PENALTY);
            }
            let rms = (sum / 70.0).sqrt();
            if rms < best.0 {
                best = (rms, kt, mu);
            }
            if mu == 0.3 && kt == 3.0 {
                at3 = rms;
            }
            if mu == 0.3 && kt == 0.0 {
                at0 = rms;
            }
            print!(" {rms:.3} |");
        }
        println!(" {worst_violation:.1e} |");
    }
    println!(
        "\nbest: rms {:.3} deg/s at K_T = {}, mu = {}; at mu = 0.3: K_T = 3 (the paper's B_theta) {at3:.3}, K_T = 0 (B_rho) {at0:.3} deg/s",
        best.0, best.1, best.2
    );
    println!("({:.1} s)", start.elapsed().as_secs_f64());
    Ok(())
}
