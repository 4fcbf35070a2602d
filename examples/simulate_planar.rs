//! Simulate the paper's planar RRR impact (Sec. III, Fig. 2/3) and compare the gross post-impact
//! velocity of the flexible-joint response with the three rigid predictions.
//!
//! Run: `cargo run --release --example simulate_planar`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = impact_map::assets::embedded_scenario("planar_rrr_30deg")?;
    let mut sim = scenario.simulator()?;
    let events = sim.run(scenario.duration)?;
    println!("events: {events:?}");
    let s = impact_map::sim::summarize(&sim, scenario.environment.friction.mu)?;
    let deg = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{:8.3}", x.to_degrees()))
            .collect::<String>()
    };
    println!(
        "contact at {:.5} s, peak penetration {:.2} um, peak force {:.1} N",
        s.contact_time,
        s.peak_penetration * 1e6,
        s.peak_normal_force
    );
    println!("qdot-          {}", deg(&s.qdot_minus));
    println!("gross qdot+    {}", deg(&s.gross_qdot_plus));
    println!(
        "M              {}   rel. error {:.2} %",
        deg(&s.predicted_qdot_plus.link),
        100.0 * s.relative_error.link
    );
    println!(
        "M + B_rho      {}   rel. error {:.2} %",
        deg(&s.predicted_qdot_plus.rho),
        100.0 * s.relative_error.rho
    );
    println!(
        "M + B_theta    {}   rel. error {:.2} %",
        deg(&s.predicted_qdot_plus.theta),
        100.0 * s.relative_error.theta
    );
    Ok(())
}
