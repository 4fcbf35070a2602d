//! Criterion benchmark of the Rapier world: one simulated second of `panda_type01` at 4 kHz physics.
//! `rigid`, `hunt_crossley`: the default implicit coupling, one pipeline step per period (with
//! Hunt–Crossley, 20 sub-steps near contact and, in contact, as many as the contact's stiffness needs,
//! at most 20); `…_explicit`: the explicit coupling with 4 sub-steps per period (the default until
//! 2026-12-21, `RapierSettings::explicit`).
//! Run: `cargo bench --bench rapier`.

use criterion::{Criterion, criterion_group, criterion_main};
use impact_map::assets;
use impact_map::rapier::{ContactMode, RapierSettings, RapierWorld};

fn bench(c: &mut Criterion) {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut g = c.benchmark_group("rapier_panda_1s");
    g.sample_size(10);
    for (name, mode, base) in [
        ("rigid", ContactMode::Rapier, RapierSettings::default()),
        (
            "hunt_crossley",
            ContactMode::HuntCrossley,
            RapierSettings::default(),
        ),
        (
            "rigid_explicit",
            ContactMode::Rapier,
            RapierSettings::explicit(),
        ),
        (
            "hunt_crossley_explicit",
            ContactMode::HuntCrossley,
            RapierSettings::explicit(),
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut w = RapierWorld::from_scenario(
                    &sc,
                    RapierSettings {
                        contact: mode,
                        ..base
                    },
                )
                .unwrap();
                w.run(1.0).unwrap().len()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(200)).measurement_time(std::time::Duration::from_secs(8));
    targets = bench
}
criterion_main!(benches);
