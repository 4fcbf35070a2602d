//! The rigid-joint model (8) simulator: the impact map at contact and Fig. 3's comparison with the
//! flexible-joint robot.

use impact_map::analysis::{Trace, plot_rigid_comparison};
use impact_map::assets;
use impact_map::predictor::InertiaVariant;
use impact_map::sim::summarize;

/// At the impact the inelastic map leaves `J_N q̇⁺ = 0` (eq 14), for every variant, on the planar
/// scenario (μ = 0) and on a Panda type (μ = 0.3, Coulomb), and the impulse is compressive.
#[test]
fn rigid_simulator_conserves_j_n_qdot_plus_zero_at_impact() {
    for name in ["planar_rrr_30deg", "panda_type01", "panda_type05"] {
        let sc = assets::embedded_scenario(name).unwrap();
        for v in InertiaVariant::ALL {
            let mut sim = sc.rigid_simulator(v).unwrap();
            sim.run(sc.duration).unwrap();
            let i = sim
                .impact()
                .unwrap_or_else(|| panic!("{name} {v:?}: no impact"));
            println!(
                "{name} {}: impact {:.4} s, J_N qdot+ = {:.1e} m/s, Lambda_N = {:.4} N s",
                v.name(),
                i.time,
                i.normal_velocity_plus,
                i.impulse_normal
            );
            assert!(i.normal_velocity_plus.abs() < 1e-9, "{name} {v:?}");
            assert!(i.impulse_normal > 0.0);
            assert!(sim.qdot().iter().all(|x| x.is_finite()));
        }
    }
}

/// Sec. III / Fig. 3: the rigid-joint robot with `M + B_θ` lands on the flexible robot's gross
/// post-impact velocity; `M` and `M + B_ρ` do not. On `planar_rrr_30deg`, measured error norms (rigid
/// q̇⁺ vs the flexible gross q̇⁺): `M` 6.4, `M + B_ρ` 3.6, `M + B_θ` 0.052 °/s.
#[test]
fn rigid_theta_model_matches_the_flexible_gross_jump_on_the_planar_study() {
    let sc = assets::embedded_scenario("planar_rrr_30deg").unwrap();
    let mut flex = sc.simulator().unwrap();
    flex.run(sc.duration).unwrap();
    let s = summarize(&flex, sc.environment.friction.mu).unwrap();
    let mut norms = Vec::new();
    for v in InertiaVariant::ALL {
        let mut sim = sc.rigid_simulator(v).unwrap();
        sim.run(sc.duration).unwrap();
        let i = sim.impact().unwrap();
        let e = i
            .qdot_plus
            .iter()
            .zip(&s.gross_qdot_plus)
            .map(|(a, b)| (a - b).to_degrees().powi(2))
            .sum::<f64>()
            .sqrt();
        norms.push(e);
    }
    println!(
        "rigid qdot+ vs flexible gross qdot+ [deg/s]: M {:.3}, B_rho {:.3}, B_theta {:.3}",
        norms[0], norms[1], norms[2]
    );
    assert!(norms[2] < 0.16, "{norms:?}");
    assert!(
        norms[2] < norms[0] / 10.0 && norms[2] < norms[1] / 10.0,
        "{norms:?}"
    );
}

#[test]
fn fig3_renders_png_and_svg() {
    let sc = assets::embedded_scenario("planar_rrr_30deg").unwrap();
    let mut sim = sc.rigid_simulator(InertiaVariant::MotorTheta).unwrap();
    sim.run(sc.duration).unwrap();
    let t = sim.impact().unwrap().time;
    let trace = |label| Trace {
        label,
        samples: sim
            .samples()
            .iter()
            .map(|(t, _, qd)| (*t, qd.iter().copied().collect()))
            .collect(),
    };
    let dir = std::env::temp_dir().join(format!("impact_map_fig3_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ext in ["png", "svg"] {
        let p = dir.join(format!("fig3.{ext}"));
        plot_rigid_comparison(&trace("a"), &[trace("b")], (t - 0.02, t + 0.1), "fig3", &p).unwrap();
        assert!(std::fs::metadata(&p).unwrap().len() > 1000);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
