//! The plugin's systems: building each robot's world once its assets are there (and again when they
//! change), `Prepare` (control, restarts, the loop), `Step` (every world on the plugin's clock) and
//! `Writeback` (link transforms, messages, history, trace).

use crate::bodies::{PendingTriggers, WrittenBodies, write_bodies};
use crate::plate::PlateSnapshot;
use crate::{
    DEFAULT_SCENARIO, ImpactContactMessage, ImpactHistory, ImpactMapClock, ImpactMapControl,
    ImpactMapLoop, ImpactMapStatus, ImpactMapTrace, ImpactPlate, ImpactReportMessage, ImpactRobot,
    ImpactWorld, RestartWorld, RobotAsset, RobotLink, SCENARIO_ROBOT, ScenarioAsset, clock,
    to_transform,
};
use bevy::asset::{LoadState, UntypedAssetId};
use bevy::ecs::system::RegisteredSystemError;
use bevy::prelude::*;
use impact_map::dynamics::{self, Data};
use impact_map::rapier::{RapierSettings, RapierWorld};
use impact_map::sim::Scenario;

/// Whether the worlds advance in this run of the schedule (pause and single step).
#[derive(Resource, Default)]
pub(crate) struct StepGate(pub(crate) bool);

/// A robot whose world could not be built from these assets: not retried until they change.
#[derive(Component)]
pub(crate) struct BuildFailed((AssetId<RobotAsset>, AssetId<ScenarioAsset>));

pub(crate) fn insert_default_assets(mut scenarios: ResMut<Assets<ScenarioAsset>>) {
    // the embedded scenarios are parsed by the core's tests: this cannot fail
    if let Ok(sc) = impact_map::assets::embedded_scenario("panda_type01") {
        let _ = scenarios.insert(&DEFAULT_SCENARIO, ScenarioAsset(sc));
    }
}

fn make_world(scenario: &Scenario, settings: RapierSettings) -> Result<RapierWorld, String> {
    let mut world = RapierWorld::from_scenario(scenario, settings)
        .map_err(|e| format!("{}: {e}", scenario.name))?;
    // an interactive world runs for hours: keep no recording (the trace keeps a window)
    world.set_recording(false);
    Ok(world)
}

/// One link entity per model frame, children of `robot`, posed by the world's configuration.
pub(crate) fn spawn_links(
    commands: &mut Commands,
    robot: Entity,
    scenario: &Scenario,
    world: &RapierWorld,
    data: &mut Data,
) -> Vec<Entity> {
    let model = &scenario.robot.model;
    let q = world.q().clone();
    let posed = dynamics::forward_kinematics(model, data, &q).is_ok();
    model
        .frames()
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let t = if posed {
                to_transform(&dynamics::frame_pose(model, data, i))
            } else {
                Transform::IDENTITY
            };
            commands
                .spawn((
                    RobotLink {
                        robot,
                        frame: i,
                        name: f.name.clone(),
                    },
                    t,
                    ChildOf(robot),
                ))
                .id()
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
/// Replace `w`'s world (a restart or a changed asset): new links, history and trace cleared, the plate
/// kept (its edits are pushed again by `sync_plates`).
fn install(
    commands: &mut Commands,
    robot: Entity,
    w: &mut ImpactWorld,
    world: RapierWorld,
    scenario: Scenario,
    history: &mut ImpactHistory,
    trace: &mut ImpactMapTrace,
    status: &mut ImpactMapStatus,
) {
    for &e in &w.links {
        commands.entity(e).despawn();
    }
    commands.entity(robot).insert((
        crate::command::state_of(&world),
        crate::ImpactGains::of(&world.robot().actuators),
    ));
    w.data = Data::new(&scenario.robot.model);
    w.links = spawn_links(commands, robot, &scenario, &world, &mut w.data);
    w.applied = Some(PlateSnapshot::of_world(&world));
    w.world = world;
    w.scenario = scenario;
    w.pending.clear();
    w.diverged = false;
    w.carry = 0.0;
    // the bodies join the new world at their current place (`sync_bodies`), and the command is
    // pushed again (`sync_commands`)
    w.bodies.clear();
    w.command_applied = false;
    w.gains_requested = None;
    // the robots that joined the old world join the new one (`join_worlds`)
    for g in w.guests.drain(..) {
        commands.entity(g).remove::<crate::SharedWorldRobot>();
    }
    history.0.clear();
    trace.clear();
    status.restarts += 1;
    status.error = None;
}

pub(crate) fn load_failure(server: &AssetServer, id: impl Into<UntypedAssetId>) -> Option<String> {
    match server.get_load_state(id) {
        Some(LoadState::Failed(e)) => Some(e.to_string()),
        _ => None,
    }
}

/// Whether a robot with assets `ids` needs its world built: it has none, or one built from other assets
/// (its handles replaced), or an asset of it changed (`changed`: a hot reload); not again after a build
/// that failed on these same assets unless they change. The one rule of [`build_worlds`] and of its run
/// condition [`worlds_need_building`].
fn needs_build(
    ids: (AssetId<RobotAsset>, AssetId<ScenarioAsset>),
    world: Option<&ImpactWorld>,
    failed: Option<&BuildFailed>,
    changed: bool,
) -> bool {
    let stale = world.is_some_and(|w| w.built_from != ids);
    (world.is_none() || changed || stale) && (changed || failed.is_none_or(|f| f.0 != ids))
}

/// Run condition of [`build_worlds`] without the asset events (`on_message` takes those): some robot
/// [`needs_build`]. It skips the (exclusive) system in the runs with nothing to build, two per frame
/// (`PreUpdate` and `Prepare`): a condition is evaluated by the executor itself, without handing the
/// system to another thread.
pub(crate) fn worlds_need_building(
    robots: Query<(&ImpactRobot, Option<&ImpactWorld>, Option<&BuildFailed>)>,
) -> bool {
    robots.iter().any(|(spec, world, failed)| {
        spec.world.is_none()
            && needs_build((spec.robot.id(), spec.scenario.id()), world, failed, false)
    })
}

/// Build the world of every [`ImpactRobot`] whose assets have arrived, or changed (hot reload, or the
/// component's handles replaced).
#[allow(clippy::type_complexity)]
pub(crate) fn build_worlds(
    mut commands: Commands,
    mut robots: Query<(
        Entity,
        &ImpactRobot,
        Option<&mut ImpactWorld>,
        Option<&BuildFailed>,
        &mut ImpactMapStatus,
        &mut ImpactHistory,
        &mut ImpactMapTrace,
    )>,
    robot_assets: Res<Assets<RobotAsset>>,
    scenario_assets: Res<Assets<ScenarioAsset>>,
    server: Res<AssetServer>,
    mut robot_events: MessageReader<AssetEvent<RobotAsset>>,
    mut scenario_events: MessageReader<AssetEvent<ScenarioAsset>>,
) {
    let mut modified_robots = Vec::new();
    for e in robot_events.read() {
        if let AssetEvent::Modified { id } = e {
            modified_robots.push(*id);
        }
    }
    let mut modified_scenarios = Vec::new();
    for e in scenario_events.read() {
        if let AssetEvent::Modified { id } = e {
            modified_scenarios.push(*id);
        }
    }
    for (entity, spec, world, failed, mut status, mut history, mut trace) in &mut robots {
        if spec.world.is_some() {
            continue; // it joins another robot's world (`join_worlds`)
        }
        let ids = (spec.robot.id(), spec.scenario.id());
        let changed = modified_robots.contains(&ids.0) || modified_scenarios.contains(&ids.1);
        if !needs_build(ids, world.as_deref(), failed, changed) {
            continue;
        }
        let Some(sc) = scenario_assets.get(ids.1) else {
            if let Some(e) = load_failure(&server, ids.1) {
                status.error = Some(e);
                commands.entity(entity).insert(BuildFailed(ids));
            }
            continue;
        };
        let mut scenario = sc.0.clone();
        if spec.robot != SCENARIO_ROBOT {
            match robot_assets.get(ids.0) {
                Some(r) => scenario.robot = r.0.clone(),
                None => {
                    if let Some(e) = load_failure(&server, ids.0) {
                        status.error = Some(e);
                        commands.entity(entity).insert(BuildFailed(ids));
                    }
                    continue;
                }
            }
        }
        let built = match make_world(&scenario, spec.settings) {
            Ok(w) => w,
            Err(e) => {
                status.error = Some(e);
                commands.entity(entity).insert(BuildFailed(ids));
                continue;
            }
        };
        commands.entity(entity).remove::<BuildFailed>();
        match world {
            Some(mut w) => {
                w.built_from = ids;
                install(
                    &mut commands,
                    entity,
                    &mut w,
                    built,
                    scenario,
                    &mut history,
                    &mut trace,
                    &mut status,
                );
            }
            None => {
                let plate = spec.plate.unwrap_or_else(|| {
                    let (p, t) = ImpactPlate::of_world(&built);
                    commands.spawn((p, t, ChildOf(entity))).id()
                });
                let mut data = Data::new(&scenario.robot.model);
                let links = spawn_links(&mut commands, entity, &scenario, &built, &mut data);
                history.0.clear();
                trace.clear();
                status.error = None;
                commands.entity(entity).insert((
                    crate::command::state_of(&built),
                    crate::ImpactGains::of(&built.robot().actuators),
                ));
                commands.entity(entity).insert(ImpactWorld {
                    applied: Some(PlateSnapshot::of_world(&built)),
                    world: built,
                    scenario,
                    pending: Vec::new(),
                    diverged: false,
                    carry: 0.0,
                    links,
                    plate,
                    built_from: ids,
                    data,
                    bodies: Vec::new(),
                    command_applied: false,
                    last_step: None,
                    gains_requested: None,
                    guests: Vec::new(),
                });
            }
        }
    }
}

/// Whether the [`ImpactMapLoop`] restarts `w` now: a while (`restart_after`) after the first impact of
/// its run. The one rule of [`restart_worlds`] and of its run condition [`loop_due`].
fn loop_restarts(looping: &ImpactMapLoop, w: &ImpactWorld, history: &ImpactHistory) -> bool {
    looping.restart_after.is_some_and(|after| {
        history
            .0
            .first()
            .is_some_and(|first| w.world.time() >= first.time + after)
    })
}

/// Run condition of [`restart_worlds`] without the [`RestartWorld`] messages (`on_message` takes
/// those): the loop restarts some world now ([`loop_restarts`]).
pub(crate) fn loop_due(
    looping: Res<ImpactMapLoop>,
    robots: Query<(&ImpactWorld, &ImpactHistory)>,
) -> bool {
    looping.restart_after.is_some()
        && robots
            .iter()
            .any(|(w, history)| loop_restarts(&looping, w, history))
}

/// Rebuild the worlds that a [`RestartWorld`] message names (the last one for each robot) or that the
/// [`ImpactMapLoop`] restarts.
#[allow(clippy::type_complexity)]
pub(crate) fn restart_worlds(
    mut commands: Commands,
    mut restarts: MessageReader<RestartWorld>,
    looping: Res<ImpactMapLoop>,
    mut robots: Query<(
        Entity,
        &mut ImpactWorld,
        &mut ImpactMapStatus,
        &mut ImpactHistory,
        &mut ImpactMapTrace,
    )>,
    mut plates: Query<(&mut ImpactPlate, &mut Transform)>,
) {
    let requests: Vec<RestartWorld> = restarts.read().cloned().collect();
    for (entity, mut w, mut status, mut history, mut trace) in &mut robots {
        // an explicit restart (the last one for this robot), or the loop's
        let explicit = requests
            .iter()
            .rev()
            .find(|r| r.robot.is_none_or(|e| e == entity))
            .cloned();
        let looped = loop_restarts(&looping, &w, &history).then(RestartWorld::default);
        let Some(r) = explicit.or(looped) else {
            continue;
        };
        let scenario = r.scenario.unwrap_or_else(|| w.scenario.clone());
        let settings = r.settings.unwrap_or(*w.world.settings());
        // a scenario with another plate or friction (another experiment) resets the plate entity to
        // it; otherwise (the loop, a new K_T) the plate keeps its edits
        let new_plate = scenario.environment.plate != w.scenario.environment.plate
            || scenario.environment.friction != w.scenario.environment.friction;
        match make_world(&scenario, settings) {
            Ok(world) => {
                if new_plate && let Ok((mut p, mut t)) = plates.get_mut(w.plate) {
                    (*p, *t) = ImpactPlate::of_world(&world);
                }
                install(
                    &mut commands,
                    entity,
                    &mut w,
                    world,
                    scenario,
                    &mut history,
                    &mut trace,
                    &mut status,
                );
            }
            Err(e) => status.error = Some(format!("restart with {e}")),
        }
    }
}

/// [`build_worlds`] as an exclusive system: the worlds it builds, their components and their link
/// entities are in the `World` when it returns (`World::run_system_cached` applies its commands).
/// With it, and [`restart_worlds_now`], no system of the plugin's schedule leaves commands behind, so
/// the schedule needs no sync point (`ApplyDeferred`): under Bevy's multi-threaded executor a sync
/// point runs on the schedule's own thread in every run, two hand-offs between threads each, where a
/// conditioned exclusive system is skipped without one. One cached instance serves both schedules
/// (`PreUpdate` and `Prepare`), so an asset event is read once.
pub(crate) fn build_worlds_now(world: &mut World) -> Result {
    run_cached(world, build_worlds)
}

/// [`restart_worlds`] as an exclusive system (see [`build_worlds_now`]).
pub(crate) fn restart_worlds_now(world: &mut World) -> Result {
    run_cached(world, restart_worlds)
}

/// Run `system` as a cached one-shot system; its errors go to Bevy's error handler, as a scheduled
/// system's would, and parameters that fail validation skip it, as they would skip a scheduled one.
pub(crate) fn run_cached<M, S: IntoSystem<(), (), M> + 'static>(
    world: &mut World,
    system: S,
) -> Result {
    match world.run_system_cached(system) {
        Ok(()) | Err(RegisteredSystemError::Skipped(_)) => Ok(()),
        Err(e) => Err(e.into()),
    }
}

/// Pause and single step ([`ImpactMapControl`]): whether the worlds advance in this run.
pub(crate) fn read_control(mut control: ResMut<ImpactMapControl>, mut gate: ResMut<StepGate>) {
    gate.0 = !control.paused || control.single_step;
    if control.single_step {
        control.single_step = false;
    }
}

pub(crate) fn step(
    gate: Res<StepGate>,
    mut clock: ResMut<ImpactMapClock>,
    time: Res<Time>,
    mut robots: Query<(&mut ImpactWorld, &mut ImpactMapStatus)>,
) {
    if !gate.0 {
        return;
    }
    let dt = clock.tick(time.delta_secs_f64());
    let max = clock.max_steps_per_run();
    // the worlds are independent: step them in parallel
    robots.par_iter_mut().for_each(|(mut w, mut status)| {
        if w.diverged {
            return;
        }
        let w = &mut *w;
        let steps = clock::periods_due(&mut w.carry, dt, 1.0 / w.world.settings().physics_hz, max);
        let (started, t0) = (bevy::platform::time::Instant::now(), w.world.time());
        for _ in 0..steps {
            match w.world.step() {
                Ok(_) => status.physics_steps += 1,
                Err(e) => {
                    // a diverged world stops, with its error kept (a restart clears it)
                    status.error = Some(e.to_string());
                    w.diverged = true;
                    break;
                }
            }
        }
        w.last_step = Some((started.elapsed().as_secs_f64(), w.world.time() - t0));
        let reports = w.world.take_reports();
        w.pending.extend(reports);
    });
}

#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub(crate) fn writeback(
    gate: Res<StepGate>,
    mut robots: Query<
        (
            Entity,
            &mut ImpactWorld,
            &mut ImpactHistory,
            &mut ImpactMapTrace,
            &GlobalTransform,
            Ref<Transform>,
            &mut crate::ImpactRobotState,
        ),
        With<ImpactRobot>,
    >,
    mut links: Query<&mut Transform, (With<RobotLink>, Without<ImpactRobot>)>,
    mut bodies: WrittenBodies,
    mut out: MessageWriter<ImpactReportMessage>,
    mut contacts: MessageWriter<ImpactContactMessage>,
    mut triggers: ResMut<PendingTriggers>,
) {
    for (robot, mut w, mut history, mut trace, rg, rt, mut state) in &mut robots {
        let w = &mut *w;
        if gate.0 {
            crate::command::write_state(w, &mut state);
        }
        if !w.bodies.is_empty() {
            let robot_pose = if rg == &GlobalTransform::IDENTITY {
                crate::from_transform(&rt)
            } else {
                crate::from_transform(&rg.compute_transform())
            };
            write_bodies(
                robot,
                &robot_pose,
                w,
                &mut bodies,
                &mut contacts,
                &mut triggers,
            );
        }
        for r in w.pending.drain(..) {
            history.0.push(r.clone());
            let other = r
                .body
                .and_then(|id| w.bodies.iter().find(|(_, b)| *b == id).map(|(e, _)| *e))
                .or_else(|| {
                    r.other_robot
                        .and_then(|(id, _)| w.guests.get(id.0.wrapping_sub(1)).copied())
                });
            out.write(ImpactReportMessage {
                robot,
                other,
                report: r,
            });
        }
        if gate.0 && !w.diverged {
            trace.push(w.world.time(), w.world.qdot().as_slice());
        }
        let model = &w.scenario.robot.model;
        if dynamics::forward_kinematics(model, &mut w.data, w.world.q()).is_err() {
            continue;
        }
        for (frame, &e) in w.links.iter().enumerate() {
            if let Ok(mut t) = links.get_mut(e) {
                *t = to_transform(&dynamics::frame_pose(model, &w.data, frame));
            }
        }
    }
}
