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
    // the same second with user bodies beside the robot: a fixed floor and 100 dynamic balls
    // resting on it 2-4 m away (Rapier puts resting bodies to sleep, as a user's scene would)
    let mut g = c.benchmark_group("rapier_panda_bodies_1s");
    g.sample_size(10);
    for bodies in [0usize, 100] {
        g.bench_function(format!("{bodies}"), |b| {
            b.iter(|| {
                let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
                w.set_recording(false);
                if bodies > 0 {
                    add_floor_and_balls(&mut w, bodies);
                }
                w.run(1.0).unwrap().len()
            })
        });
    }
    g.finish();
}

fn add_floor_and_balls(w: &mut RapierWorld, n: usize) {
    use impact_map::rapier::{BodyDesc, BodyKind, BodyMass, BodyShape};
    use nalgebra::{IsometryMatrix3, Translation3, Vector3};
    let at = |x: f64, y: f64, z: f64| {
        IsometryMatrix3::from_parts(Translation3::new(x, y, z), Default::default())
    };
    let floor = BodyShape::HalfSpace {
        normal: Vector3::z(),
    };
    w.add_body(BodyDesc::new(
        "floor",
        BodyKind::Fixed,
        floor,
        at(0.0, 0.0, 0.0),
    ))
    .unwrap();
    for k in 0..n {
        let (x, y) = (2.0 + 0.2 * (k % 10) as f64, -1.0 + 0.2 * (k / 10) as f64);
        let kind = BodyKind::Dynamic(BodyMass::Density(1000.0));
        let ball = BodyShape::Ball { radius: 0.05 };
        w.add_body(BodyDesc::new(
            format!("ball {k}"),
            kind,
            ball,
            at(x, y, 0.05),
        ))
        .unwrap();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(200)).measurement_time(std::time::Duration::from_secs(8));
    targets = bench
}
criterion_main!(benches);
