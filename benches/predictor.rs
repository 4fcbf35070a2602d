//! Criterion benchmark of the refined impact map on the embedded Panda: FK + contact Jacobian + CRBA +
//! Cholesky solve, paper friction law (mu = 0.3). Run: `cargo bench --bench predictor`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use impact_map::assets;
use impact_map::predictor::{self, Contact, PredictorData, PredictorSettings};
use nalgebra::DVector;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = assets::panda().unwrap();
    let mut data = PredictorData::new(&robot).unwrap();
    let contact = Contact::end_effector_on_horizontal(&robot);
    let q = DVector::from_vec(vec![0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]);
    let qd = DVector::from_vec(vec![0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0]);
    let s = PredictorSettings {
        mu: 0.3,
        ..Default::default()
    };
    c.bench_function("predict_panda", |b| {
        b.iter(|| {
            predictor::predict(
                &robot.model,
                &mut data,
                black_box(&q),
                black_box(&qd),
                &contact,
                &s,
            )
            .unwrap()
            .impulse_normal
        })
    });
    // batch throughput: 1000 different states per iteration
    let states: Vec<(DVector<f64>, DVector<f64>)> = (0..1000)
        .map(|k| {
            let mut q = q.clone();
            q[1] += 1e-4 * k as f64;
            (q, qd.clone())
        })
        .collect();
    let mut g = c.benchmark_group("predict_panda_batch");
    g.throughput(Throughput::Elements(states.len() as u64));
    g.bench_function("1000", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (q, qd) in &states {
                acc += predictor::predict(&robot.model, &mut data, q, qd, &contact, &s)
                    .unwrap()
                    .impulse_normal;
            }
            acc
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
