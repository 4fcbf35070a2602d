//! # bevy_impact_map
//!
//! A thin Bevy adapter over [`impact_map::rapier::RapierWorld`]: the f64 Rapier world of a scenario
//! (a torque-controlled flexible-joint robot hitting a plate) held as a resource and stepped in Bevy's
//! fixed schedule, one entity per robot link whose `Transform` follows the simulation, the plate as an
//! entity, and every [`ImpactReport`] delivered as a Bevy message and kept in [`ImpactHistory`].
//!
//! Systems run in a schedule of your choice (default `FixedUpdate`, [`ImpactMapPlugin::in_schedule`])
//! in the public, chained sets [`ImpactMapSystems`]: `Prepare` (read [`ImpactMapControl`]: pause,
//! single step; and [`RestartWorld`] messages), `Step` (advance the world on the plugin's own physics
//! clock, [`ImpactMapClock`]; a world that diverges pauses and sets [`ImpactMapStatus::error`]) and
//! `Writeback` (link transforms, messages, history, trace). The plugin leaves the app's `Time<Fixed>`
//! alone: each run of its schedule advances the clock by `speed ×` that schedule's delta time and runs
//! the physics periods (1/physics_hz) that fit, with the remainder carried to the next run.
//!
//! Without features the crate is headless (Bevy's `std` + `multi_threaded` only: no window, no GPU).
//! The cargo feature `render` adds [`render`]: URDF-primitive meshes for the links and the plate,
//! contact gizmos, the HUD comparing each velocity jump with the refined predictor, an orbit camera,
//! the teaching-scene keys and a screenshot helper (examples `panda_plate` and `planar_rrr`).
//! [`RestartWorld`] rebuilds the world with another scenario or settings at run time.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_impact_map::{ImpactMapPlugin, ImpactReportMessage};
//!
//! fn print_reports(mut reports: MessageReader<ImpactReportMessage>) {
//!     for r in reports.read() {
//!         println!("impact at {:.4} s: M + B_theta error {:?} deg/s", r.0.time, r.0.abs_error_deg_s.theta);
//!     }
//! }
//!
//! let plugin = ImpactMapPlugin::embedded("panda_type01").expect("the embedded scenario loads");
//! App::new()
//!     .add_plugins(MinimalPlugins)
//!     .add_plugins(plugin)
//!     .add_systems(Update, print_reports)
//!     .run();
//! ```
#![warn(missing_docs)]

mod clock;
#[cfg(feature = "render")]
pub mod render;
mod systems;

pub use clock::ImpactMapClock;

use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::prelude::*;
use impact_map::dynamics::Data;
use impact_map::rapier::{RapierError, RapierSettings, RapierWorld};
use impact_map::sim::{Scenario, ScenarioError};

pub use impact_map::rapier::ImpactReport;

/// The plugin: holds the Rapier world of a scenario (built, and checked, when the plugin is made) and
/// steps it in its schedule (default `FixedUpdate`) on its own physics clock.
pub struct ImpactMapPlugin {
    scenario: Scenario,
    world: std::sync::Mutex<Option<RapierWorld>>,
    clock: ImpactMapClock,
    schedule: InternedScheduleLabel,
    looping: ImpactMapLoop,
}

impl std::fmt::Debug for ImpactMapPlugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImpactMapPlugin")
            .field("scenario", &self.scenario.name)
            .field("clock", &self.clock)
            .field("schedule", &self.schedule)
            .field("looping", &self.looping)
            .finish()
    }
}

/// Why the plugin could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PluginError {
    /// The scenario file or embedded scenario does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The Rapier world of the scenario does not build (bad settings or rates).
    #[error("{scenario}: {source}")]
    World {
        /// Scenario name.
        scenario: String,
        /// The world's error.
        source: RapierError,
    },
    /// A clock setting out of range.
    #[error("physics clock: {setting} = {value} {expected}")]
    Clock {
        /// `speed` or `max_steps_per_run`.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
}

impl ImpactMapPlugin {
    /// The plugin for `scenario` with the given Rapier settings; errors (bad settings) are returned here,
    /// so adding the plugin cannot fail.
    pub fn new(scenario: Scenario, settings: RapierSettings) -> Result<Self, PluginError> {
        let mut world = RapierWorld::from_scenario(&scenario, settings).map_err(|source| {
            PluginError::World {
                scenario: scenario.name.clone(),
                source,
            }
        })?;
        // an interactive world runs for hours: keep no recording (the trace keeps a window)
        world.set_recording(false);
        Ok(Self {
            scenario,
            world: std::sync::Mutex::new(Some(world)),
            clock: ImpactMapClock::default(),
            schedule: FixedUpdate.intern(),
            looping: ImpactMapLoop::default(),
        })
    }

    /// The plugin for an embedded scenario (e.g. `panda_type01`) with default settings.
    pub fn embedded(name: &str) -> Result<Self, PluginError> {
        let scenario = impact_map::assets::embedded_scenario(name)?;
        Self::new(scenario, RapierSettings::default())
    }

    /// The plugin for a scenario file with default settings.
    pub fn from_file(path: &std::path::Path) -> Result<Self, PluginError> {
        let scenario = Scenario::from_file(path)?;
        Self::new(scenario, RapierSettings::default())
    }

    /// The same plugin running its systems in `schedule` (default `FixedUpdate`; e.g. `Update` to step
    /// once per frame, or `FixedPostUpdate`).
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }

    /// The same plugin with another physics clock.
    pub fn with_clock(mut self, clock: ImpactMapClock) -> Self {
        self.clock = clock;
        self
    }

    /// The same plugin restarting the experiment `seconds` of simulated time after the first impact of
    /// each run ([`ImpactMapLoop`]; the teaching scenes use 3 s), so that a display keeps showing
    /// impacts. Not finite or negative: never (the default).
    pub fn looping_after(mut self, seconds: f64) -> Self {
        self.looping.restart_after = (seconds.is_finite() && seconds >= 0.0).then_some(seconds);
        self
    }

    /// The schedule the systems run in.
    pub fn schedule(&self) -> InternedScheduleLabel {
        self.schedule
    }

    /// The physics clock the plugin starts with.
    pub fn clock(&self) -> &ImpactMapClock {
        &self.clock
    }
}

/// The experiment loop, read in `Prepare`: `restart_after` seconds of simulated time after the first
/// impact of a run, the world is rebuilt as by a [`RestartWorld`] with the current scenario and
/// settings (history and trace cleared, [`ImpactMapStatus::restarts`] counts it). Default: `None`,
/// never; [`ImpactMapPlugin::looping_after`] sets it, and it can be changed at run time.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct ImpactMapLoop {
    /// Simulated seconds after the first impact of a run before the restart \[s\]; `None`: never.
    pub restart_after: Option<f64>,
}

/// Run control read in `Prepare`.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct ImpactMapControl {
    /// Do not advance the world.
    pub paused: bool,
    /// Advance one fixed step while paused, then clear.
    pub single_step: bool,
}

/// The Rapier world and its scenario (read-only outside the plugin: change them with [`RestartWorld`]).
#[derive(Resource)]
pub struct ImpactMapWorld {
    world: RapierWorld,
    scenario: Scenario,
    /// Reports of the last `Step`, delivered in `Writeback`.
    pending: Vec<ImpactReport>,
    /// Whether `Step` may advance in this fixed step.
    run_this_step: bool,
    /// `Step` paused the app because the world diverged; a successful restart resumes it.
    paused_by_divergence: bool,
    data: Data,
}

impl ImpactMapWorld {
    /// The world.
    pub fn world(&self) -> &RapierWorld {
        &self.world
    }
    /// The scenario it was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The settings it was built with.
    pub fn settings(&self) -> &RapierSettings {
        self.world.settings()
    }
}

/// An impact report, as a Bevy message.
#[derive(Message, Clone, Debug)]
pub struct ImpactReportMessage(pub ImpactReport);

/// Every report since the world was (re)built.
#[derive(Resource, Clone, Debug, Default)]
pub struct ImpactHistory(pub Vec<ImpactReport>);

/// Rebuild the world (read in `Prepare`): another scenario and/or other settings, or the same again
/// (`None` keeps the current one). The link and plate entities are respawned and the history and the
/// trace cleared; if the old world had diverged (and paused the app), the new one runs. A scenario or
/// settings that do not build leave the running world as it is and set [`ImpactMapStatus::error`].
#[derive(Message, Clone, Debug, Default)]
pub struct RestartWorld {
    /// The new scenario, or `None` for the current one.
    pub scenario: Option<Scenario>,
    /// The new settings, or `None` for the current ones.
    pub settings: Option<RapierSettings>,
}

/// What the plugin has done: physics steps run, restarts (by [`RestartWorld`] or the
/// [`ImpactMapLoop`]), the last error.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ImpactMapStatus {
    /// Physics periods advanced since the app started (over all restarts).
    pub physics_steps: u64,
    /// Worlds rebuilt, by [`RestartWorld`] or by the [`ImpactMapLoop`].
    pub restarts: u32,
    /// The last error (a world that diverged, a restart that failed), or `None`.
    pub error: Option<String>,
}

/// Joint velocities sampled at every fixed step, for plots: a window of the last `capacity` samples.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct ImpactMapTrace {
    /// Sample times \[s\].
    pub t: std::collections::VecDeque<f64>,
    /// Joint velocities `q̇` per sample, model joint order [rad/s].
    pub qdot: std::collections::VecDeque<Vec<f64>>,
    /// Samples kept, one per run of the plugin's schedule; default 500 (7.8 s at Bevy's default 64 Hz
    /// fixed rate).
    pub capacity: usize,
}

impl Default for ImpactMapTrace {
    fn default() -> Self {
        Self {
            t: Default::default(),
            qdot: Default::default(),
            capacity: 500,
        }
    }
}

impl ImpactMapTrace {
    fn clear(&mut self) {
        self.t.clear();
        self.qdot.clear();
    }
    fn push(&mut self, t: f64, qdot: &[f64]) {
        let cap = self.capacity.max(1);
        while self.t.len() > cap {
            self.t.pop_front();
            self.qdot.pop_front();
        }
        // once the window is full, reuse the oldest buffer: no allocation per sample
        let mut v = if self.t.len() == cap {
            self.t.pop_front();
            self.qdot.pop_front().unwrap_or_default()
        } else {
            Vec::with_capacity(qdot.len())
        };
        v.clear();
        v.extend_from_slice(qdot);
        self.t.push_back(t);
        self.qdot.push_back(v);
    }
}

/// A robot link (one per URDF link frame); its `Transform` follows the simulation.
#[derive(Component, Clone, Debug)]
pub struct RobotLink {
    /// Frame index in the model.
    pub frame: usize,
    /// Frame (link) name.
    pub name: String,
}

/// The plate; its `Transform` is the plate's pose, `half_extents` its half side lengths \[m\].
#[derive(Component, Clone, Copy, Debug)]
pub struct PlateEntity {
    /// Half side lengths \[m\].
    pub half_extents: Vec3,
}

/// The plugin's system sets, chained in the plugin's schedule (default `FixedUpdate`).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum ImpactMapSystems {
    /// Read inputs and settings.
    Prepare,
    /// Advance the Rapier world.
    Step,
    /// Link transforms, report messages and history.
    Writeback,
}

impl Plugin for ImpactMapPlugin {
    fn build(&self, app: &mut App) {
        // the plugin is unique, so build runs once and the world is there
        let world = self
            .world
            .lock()
            .ok()
            .and_then(|mut w| w.take())
            .expect("ImpactMapPlugin is built once");
        let scenario = self.scenario.clone();
        let data = Data::new(&scenario.robot.model);
        let schedule = self.schedule;
        app.insert_resource(ImpactMapWorld {
            world,
            scenario,
            pending: Vec::new(),
            run_this_step: true,
            paused_by_divergence: false,
            data,
        })
        .insert_resource(self.clock)
        .insert_resource(self.looping)
        .init_resource::<ImpactMapControl>()
        .init_resource::<ImpactHistory>()
        .init_resource::<ImpactMapStatus>()
        .init_resource::<ImpactMapTrace>()
        .add_message::<ImpactReportMessage>()
        .add_message::<RestartWorld>()
        .configure_sets(
            schedule,
            (
                ImpactMapSystems::Prepare,
                ImpactMapSystems::Step,
                ImpactMapSystems::Writeback,
            )
                .chain(),
        )
        .add_systems(Startup, systems::spawn_entities)
        .add_systems(schedule, systems::prepare.in_set(ImpactMapSystems::Prepare))
        .add_systems(schedule, systems::step.in_set(ImpactMapSystems::Step))
        .add_systems(
            schedule,
            systems::writeback.in_set(ImpactMapSystems::Writeback),
        );
    }
}

/// nalgebra f64 isometry → Bevy `Transform` (f32, component-wise: bevy's glam differs from rapier's).
pub fn to_transform(iso: &nalgebra::IsometryMatrix3<f64>) -> Transform {
    let t = iso.translation.vector;
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&iso.rotation);
    Transform::from_translation(Vec3::new(t.x as f32, t.y as f32, t.z as f32)).with_rotation(
        Quat::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}
