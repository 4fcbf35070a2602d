//! How the flexible-joint simulator's cost grows (issue 13, item 6), default scheme (multirate, 1 ms
//! windows):
//!
//! * `duration/panda_type01/D`: `panda_type01` run for D = 0.25, 1 and 4 s simulated (push, impact, then
//!   on the plate): linear in D once the impact is past.
//! * `dof_free_1s/ROBOT`: 1 s of free flight (a 0.2 s joint-torque push of 0.5 N·m per joint, then gravity
//!   compensation, no contact) of the planar RRR (3 DoF), the Panda (7) and `chain14` (14: two Pandas in
//!   series, `benches/assets/`, authored by `scripts/make_chain14.py` for this bench only).
//! * `dof_aba/ROBOT`: one articulated-body forward dynamics (with forward kinematics), O(n).
//!
//! Run: `cargo bench --bench scaling`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use impact_map::contact::{HuntCrossley, Plate, RegularizedCoulomb};
use impact_map::control::{Controller, JointTorque};
use impact_map::sim::{Environment, SimSettings, Simulator};
use impact_map::{Robot, assets, dynamics};
use nalgebra::{DVector, Vector3};
use std::hint::black_box;
use std::path::Path;

fn robots() -> Vec<(&'static str, Robot, DVector<f64>)> {
    let panda_q = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.785];
    let chain = Robot::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/assets/chain14.toml"),
    )
    .expect("benches/assets/chain14.toml loads");
    vec![
        (
            "planar_rrr_3",
            assets::planar_rrr().unwrap(),
            DVector::from_vec(vec![0.35, -1.3, -0.9]),
        ),
        (
            "panda_7",
            assets::panda().unwrap(),
            DVector::from_column_slice(&panda_q),
        ),
        (
            "chain14_14",
            chain,
            DVector::from_iterator(14, panda_q.iter().chain(panda_q.iter()).copied()),
        ),
    ]
}

fn free_flight(robot: &Robot, q0: &DVector<f64>) -> Simulator {
    let n = robot.model.nv();
    let env = Environment {
        plate: Plate::new(
            Vector3::new(0.0, 0.0, -10.0),
            Vector3::new(1.0, 1.0, 0.1),
            Vector3::zeros(),
        ),
        contact_law: HuntCrossley::default(),
        friction: RegularizedCoulomb::default(),
        joint_friction: None,
    };
    let push = Controller::JointTorque(JointTorque::new(robot, DVector::from_element(n, 0.5), 0.2));
    Simulator::new(
        robot.clone(),
        env,
        push,
        q0.clone(),
        DVector::zeros(n),
        SimSettings::default(),
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut g = c.benchmark_group("duration/panda_type01");
    g.sample_size(10);
    for d in [0.25, 1.0, 4.0] {
        g.bench_with_input(BenchmarkId::from_parameter(d), &d, |b, &d| {
            b.iter(|| {
                let mut s = sc.simulator().unwrap();
                s.run(d).unwrap().len()
            })
        });
    }
    g.finish();
    let robots = robots();
    let mut g = c.benchmark_group("dof_free_1s");
    g.sample_size(10);
    for (name, robot, q0) in &robots {
        g.bench_function(*name, |b| {
            b.iter(|| {
                let mut s = free_flight(robot, q0);
                s.run(1.0).unwrap().len()
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("dof_aba");
    for (name, robot, q0) in &robots {
        let model = &robot.model;
        let n = model.nv();
        let mut data = dynamics::Data::new(model);
        let qd = DVector::from_element(n, 0.3);
        let tau = DVector::from_element(n, 1.0);
        g.bench_function(*name, |b| {
            b.iter(|| dynamics::aba(model, &mut data, black_box(q0), &qd, &tau).unwrap()[0])
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
