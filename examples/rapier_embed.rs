//! Embedding the Rapier world: run the Panda's type-1 impact and print each impact report.
//! Run: `cargo run --release --example rapier_embed`
use impact_map::assets;
use impact_map::rapier::{ContactMode, RapierSettings, RapierWorld};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // a scenario: robot file + plate + controller + initial state (or Scenario::from_file)
    let scenario = assets::embedded_scenario("panda_type01")?;
    // Rapier's rigid contact (or ContactMode::HuntCrossley, eq 6), 4 kHz physics
    let settings = RapierSettings {
        contact: ContactMode::Rapier,
        ..Default::default()
    };
    let mut world = RapierWorld::from_scenario(&scenario, settings)?;
    // step at the physics rate: each step says whether a contact started or ended (the simulator's
    // Stop contract); reports arrive 100 ms after each impact
    while world.time() < scenario.duration {
        if let Some(event) = world.step()? {
            println!("{event:?}");
        }
        for report in world.take_reports() {
            println!("impact at {:.4} s", report.time);
            println!(
                "  M + B_theta error [deg/s]: {:.2?}",
                report.abs_error_deg_s.theta
            );
            println!("  as JSON: {}", serde_json::to_string(&report)?);
        }
    }
    Ok(())
}
