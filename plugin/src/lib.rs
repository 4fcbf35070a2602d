//! # bevy_impact_map
//!
//! A thin Bevy adapter over [`impact_map::rapier::RapierWorld`]: torque-controlled flexible-joint robots
//! hitting plates and the scene's bodies, each robot an entity with its own f64 Rapier world (or
//! sharing another robot's), stepped in a schedule of your
//! choice on the plugin's own physics clock; every [`ImpactReport`] is delivered as a Bevy message that
//! names its robot, and kept on the robot in [`ImpactHistory`].
//!
//! * **Assets.** Robot files (robot TOML + its URDF) and scenario files load through Bevy's
//!   `AssetServer` as [`RobotAsset`] and [`ScenarioAsset`] ([`RobotLoader`], [`ScenarioLoader`]; both
//!   read `.toml`, the handle's type picks the loader). With the cargo feature `file_watcher`, editing a
//!   loaded file on disk rebuilds the robots that use it. A file that does not load is a Bevy load
//!   failure with our message, set on the robot's [`ImpactMapStatus::error`]; never a panic.
//! * **Entities.** Spawn [`ImpactRobot`] (`commands.spawn(ImpactRobot { robot:
//!   asset_server.load("panda.toml"), ..default() })`): once its assets are loaded the plugin builds its
//!   world ([`ImpactWorld`]) and spawns one [`RobotLink`] child per link frame and, unless
//!   [`ImpactRobot::plate`] names one, an [`ImpactPlate`] child from the scenario. The plate's
//!   `Transform` (its pose in the robot's frame) and its [`ImpactPlate`] fields (size, μ, contact law,
//!   restitution) can be changed at run time: the next contact, and its prediction, use the new values
//!   ([`ImpactMapStatus::notice`] says so). The robot entity's `Transform` places the whole experiment
//!   in the scene (links and plate are its children); the physics happens in the robot's frame.
//! * **One line.** [`ImpactMapPlugin::embedded`]`("panda_type01")` spawns that scenario's robot at
//!   startup; [`ImpactMapPlugin::empty`] spawns none (spawn [`ImpactRobot`]s yourself).
//! * **The scene's bodies.** An entity with [`ImpactBody`] (fixed, kinematic or dynamic; Bevy's
//!   `Cuboid`, `Sphere`, `Capsule3d`, `Cylinder` or a half-space) joins the robots' worlds: fixed and
//!   kinematic bodies every robot's, a dynamic body one robot's ([`ImpactBody::world`], default the
//!   first). Every link collides with it; each contact start is an [`ImpactContactStarted`] event on
//!   the body's entity (for observers) and an [`ImpactContactMessage`], with the refined map's three
//!   predictions and, for a dynamic body, the two-body map's predicted velocity beside Rapier's. A
//!   dynamic body's `Transform` and [`ImpactBodyVelocity`] follow the simulation.
//! * **Robots sharing a world.** A robot with [`ImpactRobot::world`] set joins that robot's world:
//!   the two collide, and each contact between their links is an [`ImpactRobotContactMessage`] with
//!   both robots' predicted `q̇⁺` (the two-robot map). It keeps its own links, command, state and
//!   reports ([`SharedWorldRobot`] holds its id there).
//! * **Commands in, state out.** [`ImpactCommand`] on a robot replaces its scenario's controller
//!   (joint torques, a joint impedance or a Cartesian force, on top of gravity compensation, at the
//!   control rate); [`ImpactRobotState`] holds `q`, `q̇`, `θ`, `θ̇`, `τ_J` and the plate force after
//!   each `Writeback`. Every public component and resource derives and registers `Reflect`.
//!
//! Systems run in a schedule of your choice (default `FixedUpdate`, [`ImpactMapPlugin::in_schedule`])
//! in the public, chained sets [`ImpactMapSystems`]: `Prepare` (build worlds whose assets arrived or
//! changed; [`ImpactMapControl`]: pause, single step; [`RestartWorld`] messages and the
//! [`ImpactMapLoop`]; plate edits), `Step` (advance every world on the plugin's physics clock,
//! [`ImpactMapClock`]; a world that diverges stops and sets its [`ImpactMapStatus::error`]) and
//! `Writeback` (link transforms, messages, history, trace). The plugin leaves the app's `Time<Fixed>`
//! alone: each run of its schedule advances the clock by `speed ×` that schedule's delta time, and each
//! world runs the physics periods (1/physics_hz) that fit, carrying the remainder to the next run.
//! Link and body `Transform`s are written at that schedule's rate, without interpolation; for motion
//! smooth at the display rate, step once per frame (`.in_schedule(Update)`: each frame advances the
//! physics by the frame's time, the per-frame stepping mode).
//!
//! Without features the crate is headless (Bevy's `std`, `multi_threaded` and `bevy_asset` only: no
//! window, no GPU). An app that only simulates runs faster with every schedule on Bevy's
//! `SingleThreadedExecutor` (`Schedules::iter_mut`, `Schedule::set_executor`; the example
//! `headless_report` does it): on a 2-core virtual machine the multi-threaded executor's hand-offs to
//! worker threads cost time, mostly as work handed between the two CPUs (`headless_report` times both
//! executors side by side; benches/results/performance.md). The plugin hands over as few systems as it can: the systems it adds to
//! its schedule need no sync point (`ApplyDeferred`; building and restarting worlds are exclusive systems,
//! which apply their own commands; the `render` module's HUD chain in `Update` has one), and run
//! conditions, evaluated without a hand-off, skip building, restarts, the control and the plate sync in the
//! runs with nothing to do, so an update without input runs two of its systems (`Step` and `Writeback`).
//! The cargo feature `render` adds the module `render`: URDF-primitive meshes for the links and the plate,
//! contact gizmos, the HUD comparing each velocity jump with the refined predictor, an orbit camera, the
//! teaching-scene keys and a screenshot helper (examples `panda_plate` and `planar_rrr`).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_impact_map::{ImpactMapPlugin, ImpactReportMessage};
//!
//! fn print_reports(mut reports: MessageReader<ImpactReportMessage>) {
//!     for m in reports.read() {
//!         let r = &m.report;
//!         println!("{:?} hit at {:.4} s: M + B_theta error {:?} deg/s", m.robot, r.time, r.abs_error_deg_s.theta);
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

/// The plugin's everyday types: `use bevy_impact_map::prelude::*;`.
pub mod prelude {
    pub use crate::{
        BodyTwist, ImpactBody, ImpactBodyKind, ImpactBodyVelocity, ImpactCommand,
        ImpactContactEnded, ImpactContactMessage, ImpactContactStarted, ImpactGains, ImpactHistory,
        ImpactMapClock, ImpactMapControl, ImpactMapDiagnosticsPlugin, ImpactMapPlugin,
        ImpactMapStatus, ImpactMapSystems, ImpactPlate, ImpactReportMessage, ImpactRobot,
        ImpactRobotContactMessage, ImpactRobotState, ImpactShape, ImpactWorld, RestartWorld,
        RobotLink, SharedWorldRobot,
    };
}

mod assets;
mod bodies;
mod clock;
mod command;
mod diagnostics;
mod plate;
#[cfg(feature = "render")]
pub mod render;
mod shared;
mod systems;

pub use assets::{AssetLoadError, RobotAsset, RobotLoader, ScenarioAsset, ScenarioLoader};
pub use bodies::{
    BodyTwist, ImpactBody, ImpactBodyKind, ImpactBodyVelocity, ImpactContactEnded,
    ImpactContactMessage, ImpactContactStarted, ImpactShape,
};
pub use clock::ImpactMapClock;
pub use command::{ImpactCommand, ImpactGains, ImpactRobotState};
pub use diagnostics::ImpactMapDiagnosticsPlugin;
pub use plate::{ImpactPlate, PlateContact};
pub use shared::{ImpactRobotContactMessage, SharedWorldRobot};

use bevy::asset::uuid_handle;
use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleConfigs, ScheduleLabel};
use bevy::ecs::system::ScheduleSystem;
use bevy::prelude::*;
use impact_map::dynamics::Data;
use impact_map::rapier::{RapierError, RapierSettings, RapierWorld};
use impact_map::sim::{Scenario, ScenarioError};

pub use impact_map::rapier::ImpactReport;

/// The plugin: registers the assets and loaders, and steps every [`ImpactRobot`]'s world in its
/// schedule (default `FixedUpdate`) on its own physics clock. Made by [`ImpactMapPlugin::new`],
/// [`embedded`](ImpactMapPlugin::embedded) or [`from_file`](ImpactMapPlugin::from_file) it also spawns
/// that scenario's robot at startup; [`empty`](ImpactMapPlugin::empty) spawns none. Adds Bevy's
/// `AssetPlugin` if the app has none yet (add `DefaultPlugins` or `MinimalPlugins` first).
pub struct ImpactMapPlugin {
    startup: Option<(Scenario, RapierSettings)>,
    clock: ImpactMapClock,
    schedule: InternedScheduleLabel,
    looping: ImpactMapLoop,
}

impl std::fmt::Debug for ImpactMapPlugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImpactMapPlugin")
            .field("scenario", &self.startup.as_ref().map(|(s, _)| &s.name))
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
    /// The plugin spawning `scenario`'s robot with the given Rapier settings at startup. The scenario
    /// and settings are checked here (`RapierWorld::check_scenario`, without building the world):
    /// errors are returned here, so adding the plugin cannot fail.
    pub fn new(scenario: Scenario, settings: RapierSettings) -> Result<Self, PluginError> {
        RapierWorld::check_scenario(&scenario, &settings).map_err(|source| PluginError::World {
            scenario: scenario.name.clone(),
            source,
        })?;
        Ok(Self {
            startup: Some((scenario, settings)),
            ..Self::empty()
        })
    }

    /// The plugin with no robot of its own: spawn [`ImpactRobot`] entities.
    pub fn empty() -> Self {
        Self {
            startup: None,
            clock: ImpactMapClock::default(),
            schedule: FixedUpdate.intern(),
            looping: ImpactMapLoop::default(),
        }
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

/// The handle [`ImpactRobot::robot`] defaults to: "the scenario's own robot" (the robot file its
/// `robot` entry names).
pub const SCENARIO_ROBOT: Handle<RobotAsset> = uuid_handle!("6f1e0a64-3c55-4d0b-9a43-1d7c2f0b6a11");

/// The handle [`ImpactRobot::scenario`] defaults to: the embedded `panda_type01` experiment (Table II
/// type 1), inserted by the plugin.
pub const DEFAULT_SCENARIO: Handle<ScenarioAsset> =
    uuid_handle!("0c9d8b7e-52a1-4f3e-8d6c-7b2e9f4a3c21");

/// A robot in the scene: the robot file to use and the experiment it runs. The plugin builds its world
/// once both assets are loaded (and rebuilds it when either changes on disk, feature `file_watcher`),
/// then inserts [`ImpactWorld`] and spawns the link (and plate) children.
///
/// `Default`: [`SCENARIO_ROBOT`] on the [`DEFAULT_SCENARIO`] with default [`RapierSettings`] and a plate
/// from the scenario.
#[derive(Component, Clone, Debug, Reflect)]
#[reflect(Component, Default, Debug, Clone)]
#[require(
    Transform,
    ImpactMapStatus,
    ImpactHistory,
    ImpactMapTrace,
    ImpactCommand,
    ImpactRobotState,
    ImpactGains
)]
pub struct ImpactRobot {
    /// The robot file (robot TOML + URDF); [`SCENARIO_ROBOT`]: the scenario's own.
    pub robot: Handle<RobotAsset>,
    /// The experiment: initial state, controller, plate, contact law, friction, rates (a scenario
    /// file); its robot is replaced by [`robot`](Self::robot) unless that is [`SCENARIO_ROBOT`].
    pub scenario: Handle<ScenarioAsset>,
    /// Settings of the robot's Rapier world (not reflected: the core's type).
    #[reflect(ignore, clone)]
    pub settings: RapierSettings,
    /// An [`ImpactPlate`] entity to hit (its `Transform` is read as the plate's pose in this robot's
    /// frame; several robots may share one). `None`: a plate child is spawned from the scenario.
    pub plate: Option<Entity>,
    /// Another [`ImpactRobot`] whose world this robot joins (the two then collide, with the
    /// two-robot map at their contacts: [`ImpactRobotContactMessage`]); its base is its pose
    /// relative to that robot, a translation and a rotation about the vertical. `None` (the
    /// default): a world of its own, with its plate.
    pub world: Option<Entity>,
}

impl Default for ImpactRobot {
    fn default() -> Self {
        Self {
            robot: SCENARIO_ROBOT,
            scenario: DEFAULT_SCENARIO,
            settings: RapierSettings::default(),
            plate: None,
            world: None,
        }
    }
}

impl ImpactRobot {
    /// The scenario's own robot running the scenario, with default settings.
    pub fn from_scenario(scenario: Handle<ScenarioAsset>) -> Self {
        Self {
            scenario,
            ..Default::default()
        }
    }
}

/// The experiment loop, read in `Prepare`: `restart_after` seconds of simulated time after the first
/// impact of a run, each world is rebuilt as by a [`RestartWorld`] with its current scenario and
/// settings (history and trace cleared, [`ImpactMapStatus::restarts`] counts it; the plate keeps its
/// edits). Default: `None`, never; [`ImpactMapPlugin::looping_after`] sets it, and it can be changed at
/// run time.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Reflect)]
#[reflect(Resource, Default, Debug, PartialEq, Clone)]
pub struct ImpactMapLoop {
    /// Simulated seconds after the first impact of a run before the restart \[s\]; `None`: never.
    pub restart_after: Option<f64>,
}

/// Run control of every world, read in `Prepare`.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Reflect)]
#[reflect(Resource, Default, Debug, PartialEq, Clone)]
pub struct ImpactMapControl {
    /// Do not advance the worlds.
    pub paused: bool,
    /// Advance one run of the schedule while paused, then clear.
    pub single_step: bool,
}

/// A robot's Rapier world and its scenario (on the [`ImpactRobot`] entity, inserted once built;
/// read-only outside the plugin: change it with [`RestartWorld`] and the plate's components).
#[derive(Component)]
pub struct ImpactWorld {
    world: RapierWorld,
    scenario: Scenario,
    /// Reports of the last `Step`, delivered in `Writeback`.
    pending: Vec<ImpactReport>,
    /// The world diverged: it stays still until a restart.
    diverged: bool,
    /// Physics time owed to this world (under one period) \[s\].
    carry: f64,
    /// Link entities, model frame order.
    links: Vec<Entity>,
    /// The plate entity this world hits.
    plate: Entity,
    /// The plate values last applied to the world (f32, as the components hold them).
    applied: Option<plate::PlateSnapshot>,
    /// The assets it was built from.
    built_from: (AssetId<RobotAsset>, AssetId<ScenarioAsset>),
    data: Data,
    /// The [`ImpactBody`] entities in this world and their ids (cleared when the world is rebuilt:
    /// they join the new one at their current place).
    bodies: Vec<(Entity, impact_map::rapier::BodyId)>,
    /// Whether the robot's [`ImpactCommand`] was pushed into this world (false once rebuilt).
    command_applied: bool,
    /// The last `Step`: wall-clock seconds spent and simulated seconds advanced.
    last_step: Option<(f64, f64)>,
    /// The robots that joined this world ([`ImpactRobot::world`]), by their id there − 1.
    guests: Vec<Entity>,
    /// The [`ImpactGains`] last asked for (a refused set is not asked again).
    gains_requested: Option<ImpactGains>,
}

impl ImpactWorld {
    /// The world.
    pub fn world(&self) -> &RapierWorld {
        &self.world
    }
    /// The scenario it was built from, with the robot it runs. Plate edits are not written back here:
    /// the plate the world hits now is `world().environment().plate`.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The settings it runs with.
    pub fn settings(&self) -> &RapierSettings {
        self.world.settings()
    }
    /// The plate entity it hits.
    pub fn plate(&self) -> Entity {
        self.plate
    }
    /// Its link entities, in the model's frame order.
    pub fn links(&self) -> &[Entity] {
        &self.links
    }
    /// The robots that joined this world, in the order of their ids (`RobotId(1)`, …).
    pub fn guests(&self) -> &[Entity] {
        &self.guests
    }
    /// The [`ImpactBody`] entities in it, with their ids in [`world`](Self::world).
    pub fn bodies(&self) -> &[(Entity, impact_map::rapier::BodyId)] {
        &self.bodies
    }
}

/// An impact report of one robot, as a Bevy message, sent once the report's 100 ms fit window has
/// passed.
#[derive(Message, Clone, Debug)]
pub struct ImpactReportMessage {
    /// The [`ImpactRobot`] entity.
    pub robot: Entity,
    /// The [`ImpactBody`] entity struck, or the other [`ImpactRobot`] of a contact between two
    /// robots of one world; `None`: the robot's plate.
    pub other: Option<Entity>,
    /// The report (its velocities in the robot's frame).
    pub report: ImpactReport,
}

/// Every report of a robot since its world was (re)built (on the [`ImpactRobot`] entity).
#[derive(Component, Clone, Debug, Default)]
pub struct ImpactHistory(pub Vec<ImpactReport>);

/// Rebuild worlds (read in `Prepare`): another scenario and/or other settings, or the same again
/// (`None` keeps the current one). The link entities are respawned and the history and the trace
/// cleared; the plate keeps its entity and its edits, unless the new scenario has another plate or
/// friction (another experiment): then the plate entity takes the new scenario's. A world that had
/// diverged runs again. A scenario or
/// settings that do not build leave the running world as it is and set [`ImpactMapStatus::error`].
#[derive(Message, Clone, Debug, Default)]
pub struct RestartWorld {
    /// The robot to restart; `None`: every robot.
    pub robot: Option<Entity>,
    /// The new scenario, or `None` for the current one.
    pub scenario: Option<Scenario>,
    /// The new settings, or `None` for the current ones.
    pub settings: Option<RapierSettings>,
}

/// What the plugin has done with a robot (on the [`ImpactRobot`] entity): physics steps run,
/// restarts, the last error and the last notice.
#[derive(Component, Clone, Debug, Default, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
pub struct ImpactMapStatus {
    /// Physics periods advanced (over all restarts).
    pub physics_steps: u64,
    /// Worlds rebuilt, by [`RestartWorld`], the [`ImpactMapLoop`] or a changed asset.
    pub restarts: u32,
    /// The last error (an asset that failed to load, a world that does not build or diverged, a restart
    /// or plate edit refused), or `None`.
    pub error: Option<String>,
    /// The last change applied to the running world (a plate edit), e.g. `"t = 0.120 s: mu 0.30 -> 0.00;
    /// used from the next contact"`.
    pub notice: Option<String>,
}

/// Joint velocities sampled at every run of the schedule, for plots: a window of the last `capacity`
/// samples (on the [`ImpactRobot`] entity).
#[derive(Component, Clone, Debug, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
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

/// A robot link (one per URDF link frame, a child of its [`ImpactRobot`]); its `Transform` (in the
/// robot's frame) follows the simulation.
#[derive(Component, Clone, Debug, Reflect)]
#[reflect(Component, Debug, Clone)]
pub struct RobotLink {
    /// The [`ImpactRobot`] entity.
    pub robot: Entity,
    /// Frame index in the model.
    pub frame: usize,
    /// Frame (link) name.
    pub name: String,
}

/// The plugin's system sets, chained in the plugin's schedule (default `FixedUpdate`).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum ImpactMapSystems {
    /// Build worlds, read inputs, restarts and plate edits.
    Prepare,
    /// Advance the Rapier worlds.
    Step,
    /// Link transforms, report messages and history.
    Writeback,
}

impl Plugin for ImpactMapPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<AssetPlugin>() {
            app.add_plugins(AssetPlugin::default());
        }
        let schedule = self.schedule;
        app.init_asset::<RobotAsset>()
            .init_asset::<ScenarioAsset>()
            .register_asset_loader(RobotLoader)
            .register_asset_loader(ScenarioLoader)
            .insert_resource(self.clock)
            .insert_resource(self.looping)
            .init_resource::<ImpactMapControl>()
            .init_resource::<systems::StepGate>()
            .add_message::<ImpactReportMessage>()
            .add_message::<RestartWorld>()
            .add_message::<ImpactContactMessage>()
            .add_message::<ImpactRobotContactMessage>()
            .init_resource::<bodies::PendingTriggers>()
            .register_type::<ImpactBody>()
            .register_type::<ImpactBodyVelocity>()
            .register_type::<ImpactRobot>()
            .register_type::<ImpactPlate>()
            .register_type::<RobotLink>()
            .register_type::<ImpactMapStatus>()
            .register_type::<ImpactMapTrace>()
            .register_type::<ImpactMapControl>()
            .register_type::<ImpactMapLoop>()
            .register_type::<ImpactMapClock>()
            .register_type::<ImpactCommand>()
            .register_type::<ImpactRobotState>()
            .register_type::<ImpactGains>()
            .configure_sets(
                schedule,
                (
                    ImpactMapSystems::Prepare,
                    ImpactMapSystems::Step,
                    ImpactMapSystems::Writeback,
                )
                    .chain(),
            )
            .add_systems(Startup, systems::insert_default_assets)
            // worlds are built as soon as their assets are there, before the first run of the schedule
            // (and again in `Prepare`, for a schedule that runs before `PreUpdate`)
            .add_systems(
                PreUpdate,
                (
                    build_worlds(),
                    shared::join_worlds_now.run_if(shared::joins_pending),
                )
                    .chain(),
            )
            .add_systems(
                schedule,
                (
                    build_worlds(),
                    shared::join_worlds_now.run_if(shared::joins_pending),
                    command::sync_gains.run_if(command::gains_changed),
                    systems::restart_worlds_now
                        .run_if(on_message::<RestartWorld>.or_eager(systems::loop_due)),
                    systems::read_control.run_if(resource_changed::<ImpactMapControl>),
                    plate::sync_plates.run_if(plate::plates_edited),
                    bodies::sync_bodies.run_if(bodies::bodies_present),
                    command::sync_commands.run_if(command::commands_pending),
                    shared::sync_guest_commands.run_if(any_with_component::<SharedWorldRobot>),
                )
                    .chain()
                    .in_set(ImpactMapSystems::Prepare),
            )
            .add_systems(schedule, systems::step.in_set(ImpactMapSystems::Step))
            .add_systems(
                schedule,
                (
                    systems::writeback,
                    shared::write_guests.run_if(any_with_component::<SharedWorldRobot>),
                    bodies::trigger_contact_events.run_if(bodies::triggers_pending),
                )
                    .chain()
                    .in_set(ImpactMapSystems::Writeback),
            );
        if let Some((scenario, settings)) = &self.startup {
            let (scenario, settings) = (scenario.clone(), *settings);
            app.add_systems(
                Startup,
                move |mut commands: Commands, mut scenarios: ResMut<Assets<ScenarioAsset>>| {
                    commands.spawn(ImpactRobot {
                        scenario: scenarios.add(ScenarioAsset(scenario.clone())),
                        settings,
                        ..Default::default()
                    });
                },
            );
        }
    }
}

/// `systems::build_worlds` (as the exclusive `systems::build_worlds_now`), run only when there is
/// something to build: an asset event of either kind (a reload) or a robot that needs a world
/// (`systems::worlds_need_building`).
fn build_worlds() -> ScheduleConfigs<ScheduleSystem> {
    systems::build_worlds_now.run_if(
        // both readers consumed every run (eager), so an event makes one run, not two
        on_message::<AssetEvent<RobotAsset>>
            .or_eager(on_message::<AssetEvent<ScenarioAsset>>)
            .or_else(systems::worlds_need_building),
    )
}

/// Bevy `Transform` → nalgebra f64 isometry (scale ignored).
pub fn from_transform(t: &Transform) -> nalgebra::IsometryMatrix3<f64> {
    let c = t.translation.as_dvec3();
    let r = t.rotation.as_dquat();
    let q =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
    nalgebra::IsometryMatrix3::from_parts(
        nalgebra::Translation3::new(c.x, c.y, c.z),
        q.to_rotation_matrix(),
    )
}

/// nalgebra f64 isometry → Bevy `Transform` (f32, component-wise: bevy's glam differs from rapier's).
pub fn to_transform(iso: &nalgebra::IsometryMatrix3<f64>) -> Transform {
    let t = iso.translation.vector;
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&iso.rotation);
    Transform::from_translation(Vec3::new(t.x as f32, t.y as f32, t.z as f32)).with_rotation(
        Quat::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}
