//! Criterion benchmark of the plugin's physics in a headless app: `panda_type01` robots (each its
//! own world, stepped in parallel by the plugin), 1, 4 and 16 of them, and one robot beside 100
//! dynamic balls resting on a fixed floor. One iteration runs 0.25 s of simulated time (62 fixed
//! updates of 4 ms, 0.248 s); the real-time factor per robot is 0.248 s × robots over the
//! iteration's time.
//! Run: `cargo bench -p bevy_impact_map --no-default-features --bench worlds`.

use bevy::prelude::*;
use bevy_impact_map::prelude::*;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

const FIXED_HZ: f64 = 250.0;
const UPDATES: usize = 62;

fn app(robots: usize, balls: usize) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, ImpactMapPlugin::empty()))
        .insert_resource(bevy::time::TimeUpdateStrategy::FixedTimesteps(1))
        .insert_resource(Time::<Fixed>::from_hz(FIXED_HZ));
    let sc = impact_map::assets::embedded_scenario("panda_type01").expect("embedded");
    let handle = app
        .world_mut()
        .resource_mut::<Assets<bevy_impact_map::ScenarioAsset>>()
        .add(bevy_impact_map::ScenarioAsset(sc));
    for k in 0..robots {
        app.world_mut().spawn((
            ImpactRobot::from_scenario(handle.clone()),
            Transform::from_xyz(0.0, 2.0 * k as f32, 0.0),
        ));
    }
    if balls > 0 {
        app.world_mut().spawn((
            ImpactBody::new(
                ImpactBodyKind::Fixed,
                ImpactShape::HalfSpace(InfinitePlane3d::new(Vec3::Z)),
            ),
            Transform::default(),
        ));
        for k in 0..balls {
            let (x, y) = (2.0 + 0.2 * (k % 10) as f32, -1.0 + 0.2 * (k / 10) as f32);
            app.world_mut().spawn((
                ImpactBody::new(
                    ImpactBodyKind::Dynamic { density: 1000.0 },
                    ImpactShape::Sphere(Sphere::new(0.05)),
                ),
                Transform::from_xyz(x, y, 0.05),
            ));
        }
    }
    app.update();
    app
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plugin_quarter_second");
    g.sample_size(10);
    for (name, robots, balls) in [
        ("1_robot", 1, 0),
        ("4_robots", 4, 0),
        ("16_robots", 16, 0),
        ("1_robot_100_bodies", 1, 100),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || app(robots, balls),
                |mut app| {
                    for _ in 0..UPDATES {
                        app.update();
                    }
                    app
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(8));
    targets = bench
}
criterion_main!(benches);
