//! The paper's Fig. 3 on the planar scenario of Sec. III (`planar_rrr_30deg`): the flexible-joint robot
//! with the continuous contact law (the Model A simulator) against three rigid-joint robots (model 8)
//! whose dynamics and impact map use `M`, `M + B_ρ` and `M + B_θ`.
//!
//! Run: `cargo run --release --example fig3 -- docs` (writes `fig3_planar.png` and `.svg`).

use impact_map::analysis::{Trace, plot_rigid_comparison};
use impact_map::assets;
use impact_map::predictor::InertiaVariant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "docs".into());
    let sc = assets::embedded_scenario("planar_rrr_30deg")?;
    let mut flex = sc.simulator()?;
    flex.run(sc.duration)?;
    let impact = flex.impact_time().ok_or("no contact in the flexible run")?;
    let rec = flex.recording();
    let flexible = Trace {
        label: "flexible joints, contact law (6)",
        samples: (0..rec.t.len())
            .map(|i| (rec.t[i], rec.row(&rec.qdot, i).to_vec()))
            .collect(),
    };
    let mut rigid = Vec::new();
    for (v, label) in [
        (InertiaVariant::Link, "rigid (8), M"),
        (InertiaVariant::MotorRho, "rigid (8), M + B_rho"),
        (InertiaVariant::MotorTheta, "rigid (8), M + B_theta"),
    ] {
        let mut sim = sc.rigid_simulator(v)?;
        sim.run(sc.duration)?;
        let i = sim.impact().ok_or("no contact in a rigid run")?;
        println!(
            "{label}: impact at {:.4} s, qdot+ = {:.2?} deg/s",
            i.time,
            i.qdot_plus
                .iter()
                .map(|x| x.to_degrees())
                .collect::<Vec<_>>()
        );
        rigid.push(Trace {
            label,
            samples: sim
                .samples()
                .iter()
                .map(|(t, _, qd)| (*t, qd.iter().copied().collect()))
                .collect(),
        });
    }
    for ext in ["png", "svg"] {
        let path = std::path::Path::new(&dir).join(format!("fig3_planar.{ext}"));
        plot_rigid_comparison(
            &flexible,
            &rigid,
            (impact - 0.02, impact + 0.1),
            "planar_rrr_30deg: flexible vs rigid-joint responses (Fig. 3)",
            &path,
        )?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
