//! Criterion benchmarks of the flexible-joint simulator on the Panda (`panda_type01`), four schemes side
//! by side: `multirate` (the default: RK4 at the 250 µs torque-loop period in free flight,
//! error-controlled Bogacki–Shampine steps in contact, the link dynamics frozen at the midpoint of each
//! window of 4 base steps), `multirate_1` (the same with one base step per window, the default until
//! 2026-12-21),
//! `torque_loop` (the same steps with ABA at every stage, `SimSettings::exact_stages`) and `classic`
//! (50 µs everywhere, 4 RK4 sub-steps of 12.5 µs in contact, CRBA + Cholesky at every stage).
//! Run: `cargo bench --bench simulator`.
//!
//! * `sim_step_panda/contact/SCHEME`: the base step after the one in which the impact starts (Hunt–Crossley
//!   contact).
//! * `sim_step_panda/free/SCHEME`: one base step without contact (250 or 50 µs, 4 derivative evaluations).
//! * `panda_impact_1s/SCHEME`: one simulated second of `panda_type01` (push, impact, 0.7 s resting on the plate).

use criterion::{Criterion, criterion_group, criterion_main};
use impact_map::assets;
use impact_map::sim::{SimSettings, Stop};

fn bench(c: &mut Criterion) {
    for (name, settings) in [
        ("multirate", SimSettings::default()),
        (
            "multirate_1",
            SimSettings {
                frozen_steps: 1,
                ..SimSettings::default()
            },
        ),
        ("torque_loop", SimSettings::exact_stages()),
        ("classic", SimSettings::classic()),
    ] {
        let mut sc = assets::embedded_scenario("panda_type01").unwrap();
        sc.settings = settings;
        let mut sim = sc.simulator().unwrap();
        let dt = sc.settings.dt;
        let mut free = sim.clone();
        free.advance(0.05).unwrap();
        while !matches!(sim.advance(sc.duration).unwrap(), Stop::ContactStarted(_)) {}
        let contact = sim.clone();
        c.bench_function(&format!("sim_step_panda/contact/{name}"), |b| {
            b.iter_batched(
                || contact.clone(),
                |mut s| {
                    let t = s.time();
                    s.advance(t + dt).unwrap()
                },
                criterion::BatchSize::SmallInput,
            )
        });
        c.bench_function(&format!("sim_step_panda/free/{name}"), |b| {
            b.iter_batched(
                || free.clone(),
                |mut s| {
                    let t = s.time();
                    s.advance(t + dt).unwrap()
                },
                criterion::BatchSize::SmallInput,
            )
        });
        let mut g = c.benchmark_group("panda_impact_1s");
        g.sample_size(10);
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut s = sc.simulator().unwrap();
                s.run(1.0).unwrap().len()
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
