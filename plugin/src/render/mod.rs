//! Rendering (cargo feature `render`): link and plate meshes, contact gizmos, the HUD with the
//! predictor comparison, an orbit camera, the teaching-scene keys and a screenshot-and-exit helper.
//!
//! [`ImpactMapRenderPlugins`] adds the visuals, the HUD and the orbit camera; add
//! [`TeachingControlsPlugin`] for the keys.

mod camera;
mod controls;
mod debug;
/// The test and development harness of the scenes (screenshot-and-exit, measuring runs, state logs,
/// scene arguments): for this repository's examples and checks, not a stable API.
#[doc(hidden)]
pub mod harness;
mod hud;
mod live_plot;
mod plate_drag;
mod stl;
mod visuals;

pub use camera::{OrbitCamera, OrbitCameraPlugin};
pub use controls::{
    KT_FACTORS, MAX_FRAME_TIME_S, MU_STEPS, PLATE_HEIGHT_STEP_M, PLATE_TILT_STEP_RAD, SPEED_STEPS,
    TeachingControlsPlugin, TeachingError, TeachingState,
};
pub use debug::{DebugRenderSettings, ImpactMapDebugRenderPlugin, ImpactMapGizmos};
pub use hud::{FrameStats, HudSettings, HudStatus, ImpactMapHudPlugin, VariantShown};
pub use live_plot::{LiveImpact, LivePlotError, draw_live_velocities};
pub use plate_drag::{
    DragMode, Grab, PlateDrag, TILT_RAD_PER_PX, drag_plane_normal, ray_box_distance, vertical_drag,
};
pub use stl::{StlError, StlLoader, UrdfPackages, flat_mesh, is_stl};
pub use visuals::{ImpactMapVisualsPlugin, VisualSettings};

use crate::{ImpactHistory, ImpactMapStatus, ImpactMapTrace, ImpactWorld};
use bevy::app::PluginGroupBuilder;
use bevy::ecs::query::QueryData;
use bevy::prelude::*;

/// The robots as the HUD, keys and screenshot helper read them.
#[derive(QueryData)]
pub struct RobotView {
    /// The robot entity.
    pub entity: Entity,
    /// Its world.
    pub world: &'static ImpactWorld,
    /// Its reports.
    pub history: &'static ImpactHistory,
    /// Its status.
    pub status: &'static ImpactMapStatus,
    /// Its velocity trace.
    pub trace: &'static ImpactMapTrace,
}

/// The robot the HUD, the keys and the screenshot helper follow: the first built robot (lowest entity).
pub fn focused<'a>(robots: &'a Query<RobotView>) -> Option<RobotViewItem<'a, 'a>> {
    robots.iter().min_by_key(|r| r.entity)
}

/// Visuals + HUD + orbit camera (add `ImpactMapPlugin` and Bevy's `DefaultPlugins` yourself).
pub struct ImpactMapRenderPlugins;

impl PluginGroup for ImpactMapRenderPlugins {
    fn build(self) -> PluginGroupBuilder {
        PluginGroupBuilder::start::<Self>()
            .add(ImpactMapVisualsPlugin)
            .add(ImpactMapHudPlugin)
            .add(OrbitCameraPlugin)
    }
}

/// Bevy's `DefaultPlugins` with a 1280×720 window titled `title`: the scenes' window.
pub fn scene_window(title: &str) -> PluginGroupBuilder {
    DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: title.into(),
            resolution: (1280u32, 720u32).into(),
            // in a web page: the canvas of scripts/web.sh's index.html
            #[cfg(target_arch = "wasm32")]
            canvas: Some("#impact-map".into()),
            #[cfg(target_arch = "wasm32")]
            fit_canvas_to_parent: true,
            ..default()
        }),
        ..default()
    })
}

/// Spawn the orbit camera `cam` and the scene lights: a shadow-casting sun from the camera's side, a
/// fill light and ambient light (world z up).
pub fn spawn_camera_and_lights(commands: &mut Commands, cam: OrbitCamera) {
    // no MSAA: 4x multisampling quadruples the fragment work of a software renderer (2.2 -> 2.9
    // frames/s under lavapipe); the scene is lines and cylinders, and the HUD is unaffected
    commands.spawn((
        Camera3d::default(),
        bevy::render::view::Msaa::Off,
        cam,
        cam.transform(),
    ));
    // one shadow cascade over the 4 m around the robot (Bevy's default is 4 cascades of 2048²): the
    // shadow passes are what a software renderer spends most on
    commands.spawn((
        DirectionalLight {
            illuminance: 9_000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        bevy::light::CascadeShadowConfigBuilder {
            num_cascades: 1,
            maximum_distance: 4.0,
            ..default()
        }
        .build(),
        Transform::from_xyz(2.0, 1.0, 3.0).looking_at(cam.target, Vec3::Z),
    ));
    commands.insert_resource(bevy::light::DirectionalLightShadowMap { size: 1024 });
    commands.spawn((
        PointLight {
            intensity: 400_000.0,
            range: 12.0,
            ..default()
        },
        Transform::from_xyz(-1.5, -1.5, 2.0),
    ));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 250.0,
        ..default()
    });
    commands.insert_resource(ClearColor(Color::srgb(0.11, 0.12, 0.15)));
}
