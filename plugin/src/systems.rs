//! The plugin's systems: spawning the link and plate entities, `Prepare` (control, restarts), `Step`
//! (the world on the plugin's clock) and `Writeback` (transforms, messages, history, trace).

use crate::{
    ImpactHistory, ImpactMapClock, ImpactMapControl, ImpactMapLoop, ImpactMapStatus,
    ImpactMapTrace, ImpactMapWorld, ImpactReportMessage, PlateEntity, RestartWorld, RobotLink,
    to_transform,
};
use bevy::prelude::*;
use impact_map::dynamics::{self, Data};
use impact_map::rapier::RapierWorld;

pub(crate) fn spawn_entities(mut commands: Commands, mut w: ResMut<ImpactMapWorld>) {
    spawn_world_entities(&mut commands, &mut w);
}

fn spawn_world_entities(commands: &mut Commands, w: &mut ImpactMapWorld) {
    let model = &w.scenario.robot.model;
    let q = w.world.q().clone();
    if dynamics::forward_kinematics(model, &mut w.data, &q).is_err() {
        return;
    }
    for (i, f) in model.frames().iter().enumerate() {
        commands.spawn((
            RobotLink {
                frame: i,
                name: f.name.clone(),
            },
            to_transform(&dynamics::frame_pose(model, &w.data, i)),
        ));
    }
    let plate = &w.scenario.environment.plate;
    let h = plate.half_extents;
    commands.spawn((
        PlateEntity {
            half_extents: Vec3::new(h.x as f32, h.y as f32, h.z as f32),
        },
        to_transform(&plate.pose),
    ));
}

#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn prepare(
    mut commands: Commands,
    mut control: ResMut<ImpactMapControl>,
    mut w: ResMut<ImpactMapWorld>,
    mut restarts: MessageReader<RestartWorld>,
    mut status: ResMut<ImpactMapStatus>,
    mut history: ResMut<ImpactHistory>,
    mut trace: ResMut<ImpactMapTrace>,
    looping: Res<ImpactMapLoop>,
    entities: Query<Entity, Or<(With<RobotLink>, With<PlateEntity>)>>,
) {
    // an explicit restart, or the loop's: a while after the first impact of this run
    let looped = looping.restart_after.and_then(|after| {
        history
            .0
            .first()
            .filter(|first| w.world.time() >= first.time + after)
            .map(|_| RestartWorld::default())
    });
    if let Some(r) = restarts.read().last().cloned().or(looped) {
        let scenario = r.scenario.clone().unwrap_or_else(|| w.scenario.clone());
        let settings = r.settings.unwrap_or(*w.world.settings());
        match RapierWorld::from_scenario(&scenario, settings) {
            Ok(mut world) => {
                world.set_recording(false);
                for e in &entities {
                    commands.entity(e).despawn();
                }
                let w = &mut *w;
                w.data = Data::new(&scenario.robot.model);
                w.world = world;
                w.scenario = scenario;
                w.pending.clear();
                history.0.clear();
                trace.clear();
                status.restarts += 1;
                status.error = None;
                if w.paused_by_divergence {
                    control.paused = false;
                    w.paused_by_divergence = false;
                }
                spawn_world_entities(&mut commands, w);
            }
            Err(e) => status.error = Some(format!("restart with {}: {e}", scenario.name)),
        }
    }
    w.run_this_step = !control.paused || control.single_step;
    control.single_step = false;
}

pub(crate) fn step(
    mut w: ResMut<ImpactMapWorld>,
    mut clock: ResMut<ImpactMapClock>,
    time: Res<Time>,
    mut status: ResMut<ImpactMapStatus>,
    mut control: ResMut<ImpactMapControl>,
) {
    if !w.run_this_step {
        return;
    }
    let steps = clock.take_steps(time.delta_secs_f64(), 1.0 / w.world.settings().physics_hz);
    for _ in 0..steps {
        match w.world.step() {
            Ok(_) => status.physics_steps += 1,
            Err(e) => {
                // a diverged world stops: the error is kept and the app is paused (a restart clears it)
                status.error = Some(e.to_string());
                control.paused = true;
                w.paused_by_divergence = true;
                w.run_this_step = false;
                break;
            }
        }
    }
    let reports = w.world.take_reports();
    w.pending.extend(reports);
}

pub(crate) fn writeback(
    mut w: ResMut<ImpactMapWorld>,
    mut links: Query<(&RobotLink, &mut Transform)>,
    mut out: MessageWriter<ImpactReportMessage>,
    mut history: ResMut<ImpactHistory>,
    mut trace: ResMut<ImpactMapTrace>,
) {
    let w = &mut *w;
    for r in w.pending.drain(..) {
        history.0.push(r.clone());
        out.write(ImpactReportMessage(r));
    }
    if w.run_this_step {
        trace.push(w.world.time(), w.world.qdot().as_slice());
    }
    let model = &w.scenario.robot.model;
    let q = w.world.q().clone();
    if dynamics::forward_kinematics(model, &mut w.data, &q).is_err() {
        return;
    }
    for (link, mut t) in &mut links {
        *t = to_transform(&dynamics::frame_pose(model, &w.data, link.frame));
    }
}
