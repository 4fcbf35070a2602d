//! Criterion benchmark of a full simulated campaign: 10 Panda experiment types × 5 repetitions
//! simulated, recorded with noise and analysed (rayon over the available cores).
//! Run: `cargo bench --bench campaign`.

use criterion::{Criterion, criterion_group, criterion_main};
use impact_map::campaign::{self, CampaignSettings};

fn bench(c: &mut Criterion) {
    let s = CampaignSettings {
        types: (1..=10).collect(),
        reps: 5,
        world: Default::default(),
        seed: 1,
    };
    let mut g = c.benchmark_group("campaign_50");
    g.sample_size(10);
    g.bench_function("10_types_x_5_reps", |b| {
        b.iter(|| campaign::run_shard(&s, 1, 1, &|| {}).runs.len())
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(100)).measurement_time(std::time::Duration::from_secs(20));
    targets = bench
}
criterion_main!(benches);
