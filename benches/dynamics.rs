//! Criterion benchmarks of the rigid-body algorithms on the embedded Panda (7 DoF).
//! Run: `cargo bench --bench dynamics`.

use criterion::{Criterion, criterion_group, criterion_main};
use impact_map::{assets, dynamics};
use nalgebra::DVector;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = dynamics::Data::new(model);
    let q = DVector::from_vec(vec![0.1, -0.3, 0.2, -2.0, 0.1, 1.7, 0.6]);
    let qd = DVector::from_vec(vec![0.2, 0.4, -0.1, 0.5, -0.3, 0.6, 0.1]);
    let qdd = DVector::from_vec(vec![1.0, -0.5, 0.3, 0.8, -1.2, 0.4, 0.9]);
    let tau = DVector::from_vec(vec![0.0, -20.0, 0.5, 15.0, 0.2, 1.0, 0.1]);
    c.bench_function("forward_kinematics", |b| {
        b.iter(|| dynamics::forward_kinematics(model, &mut data, black_box(&q)).unwrap())
    });
    c.bench_function("crba", |b| {
        b.iter(|| dynamics::crba(model, &mut data, black_box(&q)).unwrap()[(0, 0)])
    });
    c.bench_function("rnea", |b| {
        b.iter(|| dynamics::rnea(model, &mut data, black_box(&q), &qd, &qdd).unwrap()[0])
    });
    c.bench_function("jacobian", |b| {
        b.iter(|| {
            dynamics::forward_kinematics(model, &mut data, black_box(&q)).unwrap();
            dynamics::frame_jacobian(model, &mut data, robot.contact.frame)[(0, 0)]
        })
    });
    c.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            dynamics::forward_dynamics(model, &mut data, black_box(&q), &qd, &tau).unwrap()[0]
        })
    });
    c.bench_function("forward_kinematics_placements", |b| {
        b.iter(|| {
            dynamics::forward_kinematics_placements(model, &mut data, black_box(&q)).unwrap();
            data.body_pose[6].translation.x
        })
    });
    c.bench_function("aba", |b| {
        b.iter(|| dynamics::aba(model, &mut data, black_box(&q), &qd, &tau).unwrap()[0])
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
