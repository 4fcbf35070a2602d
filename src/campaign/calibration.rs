//! The campaign as the experiment simulator of a calibrated identification
//! ([`crate::analysis::identify_calibrated`]): the same experiment types and repetitions, simulated in
//! a world whose robot has the calibration's `K_T` on every joint and whose plate has its μ.

use super::{CampaignSettings, WorldVariation, impact_samples, run_shard};
use crate::analysis::{ImpactSample, WorldParameters};

/// The default first seed of a calibration's simulated campaigns: simulation `s` has seed
/// `CALIBRATION_SEED + s`, fixed (so the binding function is deterministic in the world parameters)
/// and far from the small seeds a campaign uses by default, so the simulations share no noise with
/// the data.
pub const CALIBRATION_SEED: u64 = 1_000_001;

/// A simulator of the campaign of `types` × `reps` in `world` (its model, its other variations), for
/// [`crate::analysis::identify_calibrated`]: simulation `s` is that campaign with seed `seed + s`
/// (e.g. [`CALIBRATION_SEED`]; never the data's), the world's `K_T` and plate μ set to the
/// calibration's values. The runs go in parallel (rayon); a run without an impact gives no sample.
pub fn calibration_simulator(
    types: Vec<u32>,
    reps: usize,
    world: WorldVariation,
    seed: u64,
) -> impl Fn(&WorldParameters, usize) -> Result<Vec<ImpactSample>, String> + Sync {
    move |p: &WorldParameters, s: usize| {
        let mut w = world;
        if let Some(k) = p.torque_gain {
            w.torque_gain = Some(k);
            w.torque_gain_factor = 1.0;
        }
        if let Some(mu) = p.mu {
            w.plate_mu = Some(mu);
        }
        let settings = CampaignSettings {
            types: types.clone(),
            reps,
            seed: seed.wrapping_add(s as u64),
            world: w,
        };
        settings.validate().map_err(|e| e.to_string())?;
        impact_samples(&run_shard(&settings, 1, 1, &|| {})).map_err(|e| e.to_string())
    }
}
