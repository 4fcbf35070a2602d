//! The teaching controls, headless: the slow-motion key and a host's virtual clock.
#![cfg(feature = "render")]

use bevy::prelude::*;
use bevy_impact_map::render::{SPEED_STEPS, TeachingControlsPlugin};
use bevy_impact_map::{ImpactMapClock, ImpactMapPlugin};

fn app(cap_frame_time: bool) -> App {
    let mut app = App::new();
    // the key state without InputPlugin, whose PreUpdate would clear a press made by the test
    app.add_plugins(MinimalPlugins)
        .init_resource::<ButtonInput<KeyCode>>()
        .add_plugins(ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario"))
        .add_plugins(TeachingControlsPlugin {
            types: Vec::new(),
            cap_frame_time,
        });
    app.update();
    app
}

/// `S` cycles the physics clock through ×1, ×0.1 and ×0.01 (to watch the milliseconds of an impact),
/// then back to real time.
#[test]
fn the_slow_motion_key_cycles_the_clock() {
    let mut app = app(false);
    let mut seen = Vec::new();
    for _ in 0..SPEED_STEPS.len() {
        app.world_mut()
            .resource_mut::<ButtonInput<KeyCode>>()
            .press(KeyCode::KeyS);
        app.update();
        let mut keys = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
        keys.release(KeyCode::KeyS);
        keys.clear();
        app.update();
        seen.push(app.world().resource::<ImpactMapClock>().speed());
    }
    assert_eq!(seen, [0.1, 0.01, 1.0]);
}

/// Regression (issue 36): the teaching controls changed the host app's `Time<Virtual>` maximum
/// delta. They leave it alone unless asked.
#[test]
fn the_host_virtual_clock_is_left_alone_unless_asked() {
    let default = Time::<Virtual>::default().max_delta();
    assert_eq!(
        app(false).world().resource::<Time<Virtual>>().max_delta(),
        default
    );
    assert_eq!(
        app(true).world().resource::<Time<Virtual>>().max_delta(),
        std::time::Duration::from_secs_f64(bevy_impact_map::render::MAX_FRAME_TIME_S)
    );
}
