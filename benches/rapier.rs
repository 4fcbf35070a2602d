//! Criterion benchmark of the Rapier world: one simulated second of `panda_type01` at 4 kHz physics
//! (4 coupling sub-steps; with Hunt–Crossley, 20 sub-steps near contact and, in contact, as many as the
//! contact's stiffness needs, at most 20: `hunt_crossley`; or always 20: `hunt_crossley_fixed`, the scheme
//! until 2026-12-16).
//! Run: `cargo bench --bench rapier`.

use criterion::{Criterion, criterion_group, criterion_main};
use impact_map::assets;
use impact_map::rapier::{ContactMode, RapierSettings, RapierWorld};

fn bench(c: &mut Criterion) {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut g = c.benchmark_group("rapier_panda_1s");
    g.sample_size(10);
    for (name, mode, adaptive) in [
        ("rigid", ContactMode::Rapier, true),
        ("hunt_crossley", ContactMode::HuntCrossley, true),
        ("hunt_crossley_fixed", ContactMode::HuntCrossley, false),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut w = RapierWorld::from_scenario(
                    &sc,
                    RapierSettings {
                        contact: mode,
                        adaptive_contact_substeps: adaptive,
                        ..Default::default()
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
