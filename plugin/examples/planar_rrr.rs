//! The paper's Fig. 2/3 scene (Sec. III): the planar RRR robot of Table I (series-elastic joints, a
//! tracking controller built on `M + B_θ`) approaches a steel plate along a line 30° below the horizontal
//! at 0.1 m/s and hits it. The contact is the Hunt–Crossley law (6) with the paper's Table I parameters,
//! as in the paper's simulation; μ = 0. The HUD is the Fig. 3 comparison: the joint velocities, the
//! fitted gross post-impact velocity and the three predictions. Expected: `M + B_θ` within about 1 % of
//! the jump, `M` and `M + B_ρ` tens of per cent off.
//!
//! Keys: R restart · I inertia variant shown · K torque-loop gain K_T · Space pause · . single step ·
//! drag/wheel/arrows camera.
//!
//! Run: `cargo run --release --example planar_rrr [-- --screenshot OUT.png]`

use bevy::prelude::*;
use bevy_impact_map::render::harness::SceneArgs;
use bevy_impact_map::render::{
    HudSettings, ImpactMapRenderPlugins, OrbitCamera, TeachingControlsPlugin, scene_window,
    spawn_camera_and_lights,
};
use bevy_impact_map::{ImpactMapPlugin, PluginError};
use impact_map::rapier::{ContactMode, RapierSettings};

fn main() -> AppExit {
    let args = match SceneArgs::parse(std::env::args().skip(1), 0) {
        Ok(a) => a,
        Err(e) => {
            eprintln!(
                "planar_rrr: {e}\nusage: planar_rrr [--screenshot OUT.png] [--measure SECONDS] [--state-log PATH]"
            );
            return AppExit::error();
        }
    };
    // the compliant contact of the paper's simulation instead of Rapier's rigid one
    let settings = RapierSettings {
        contact: ContactMode::HuntCrossley,
        ..default()
    };
    let physics = match impact_map::assets::embedded_scenario("planar_rrr_30deg")
        .map_err(PluginError::from)
        .and_then(|sc| ImpactMapPlugin::new(sc, settings))
    {
        Ok(p) => p.looping_after(3.0), // restart 3 s after each first impact

        Err(e) => {
            eprintln!("planar_rrr: {e}");
            return AppExit::error();
        }
    };
    // the scene has one experiment and no friction: a shorter key legend, a 1 s plot
    let legend = [
        ("R", "restart"),
        ("I", "cycle the inertia variant shown"),
        ("K", "change K_T (torque-loop gain)"),
        ("Space", "pause"),
        (".", "single step (paused)"),
        ("drag / wheel / arrows", "orbit / zoom the camera"),
    ];
    let hud = HudSettings {
        plot_window_s: 1.0,
        legend: legend
            .iter()
            .map(|(k, a)| (k.to_string(), a.to_string()))
            .collect(),
        ..default()
    };
    let mut app = App::new();
    app.add_plugins(scene_window("impact-map: planar RRR, the paper's Fig. 2/3"))
        .add_plugins(physics)
        .insert_resource(hud)
        .add_plugins(ImpactMapRenderPlugins)
        .add_plugins(TeachingControlsPlugin {
            types: Vec::new(),
            cap_frame_time: true,
        })
        .add_systems(Startup, setup);
    args.add_to(&mut app); // --screenshot, --measure
    app.run()
}

fn setup(mut commands: Commands) {
    // the robot moves in the x–z plane: look at it from −y
    spawn_camera_and_lights(
        &mut commands,
        OrbitCamera {
            target: Vec3::new(0.55, 0.0, -0.2),
            radius: 1.6,
            yaw: -std::f32::consts::FRAC_PI_2,
            pitch: 0.12,
        },
    );
}
