//! Robots sharing a world: an [`ImpactRobot`] with [`ImpactRobot::world`] set joins that robot's
//! Rapier world (`RapierWorld::add_robot`) instead of building its own, so that the two collide and
//! their contacts get the two-robot impact map ([`ImpactRobotContactMessage`]). The joined robot keeps
//! its own entity, links, [`ImpactCommand`], [`ImpactRobotState`], reports and body contacts; its
//! base is its pose relative to the host robot (a translation and a rotation about the vertical).

use crate::bodies::{ImpactContactMessage, PendingTriggers};
use crate::command::{ImpactCommand, ImpactRobotState};
use crate::{
    ImpactHistory, ImpactMapStatus, ImpactReportMessage, ImpactRobot, ImpactWorld, RobotAsset,
    RobotLink, SCENARIO_ROBOT, ScenarioAsset, from_transform, to_transform,
};
use bevy::prelude::*;
use impact_map::dynamics::{self, Data};
use impact_map::rapier::{RobotContactEvent, RobotId};
use impact_map::sim::Scenario;

/// On a robot that joined another robot's world: the host and its id there (`None` until joined,
/// or after a refused join: see [`ImpactMapStatus::error`]).
#[derive(Component, Clone, Debug)]
pub struct SharedWorldRobot {
    /// The host [`ImpactRobot`] entity (the one with the [`ImpactWorld`]).
    pub host: Entity,
    /// Its id in the host's world.
    pub id: Option<RobotId>,
    /// The scenario it runs (its robot, controller and initial state).
    pub scenario: Option<Scenario>,
    /// Its link entities, in the model's frame order.
    pub links: Vec<Entity>,
    /// A join was refused for these assets: not retried until the host's world is rebuilt.
    failed: bool,
    data: Option<Data>,
}

/// Two robots' links started touching, with both robots' predictions (the two-robot map): a
/// message for every contact start.
#[derive(Message, Clone, Debug)]
pub struct ImpactRobotContactMessage {
    /// The two [`ImpactRobot`] entities (the first is the one with the lower id in the world).
    pub robots: [Entity; 2],
    /// Their link entities in contact.
    pub links: [Entity; 2],
    /// The core's contact (robot frame of the host: the host robot's entity frame).
    pub contact: impact_map::rapier::RobotContact,
}

/// Run condition of [`join_worlds`]: a robot waits to join a built world.
pub(crate) fn joins_pending(
    robots: Query<(&ImpactRobot, Option<&SharedWorldRobot>)>,
    hosts: Query<(), With<ImpactWorld>>,
) -> bool {
    robots.iter().any(|(r, s)| {
        r.world.is_some_and(|h| hosts.contains(h)) && s.is_none_or(|s| s.id.is_none() && !s.failed)
    })
}

/// Add each waiting robot to its host's world, with its link entities.
#[allow(clippy::type_complexity)]
pub(crate) fn join_worlds(
    mut commands: Commands,
    robots: Query<(
        Entity,
        &ImpactRobot,
        &Transform,
        Option<&SharedWorldRobot>,
        &mut ImpactMapStatus,
    )>,
    mut hosts: Query<(&mut ImpactWorld, &Transform)>,
    old_links: Query<(Entity, &RobotLink)>,
    robot_assets: Res<Assets<RobotAsset>>,
    scenario_assets: Res<Assets<ScenarioAsset>>,
) {
    let mut robots = robots;
    for (e, spec, t, shared, mut status) in &mut robots {
        let Some(host) = spec.world else { continue };
        if shared.is_some_and(|s| s.id.is_some() || s.failed) {
            continue;
        }
        let Ok((mut hw, host_t)) = hosts.get_mut(host) else {
            continue;
        };
        let Some(sc) = scenario_assets.get(spec.scenario.id()) else {
            continue;
        };
        let mut scenario = sc.0.clone();
        if spec.robot != SCENARIO_ROBOT {
            match robot_assets.get(spec.robot.id()) {
                Some(r) => scenario.robot = r.0.clone(),
                None => continue,
            }
        }
        for (l, link) in &old_links {
            if link.robot == e {
                commands.entity(l).despawn();
            }
        }
        let base = from_transform(host_t).inverse() * from_transform(t);
        let joined = scenario
            .build_controller()
            .map_err(|e| e.to_string())
            .and_then(|c| {
                hw.world
                    .add_robot(
                        scenario.robot.clone(),
                        c,
                        &scenario.q0,
                        &scenario.qdot0,
                        &base,
                    )
                    .map_err(|e| e.to_string())
            });
        match joined {
            Ok(id) => {
                let mut data = Data::new(&scenario.robot.model);
                let guest = hw.world.robot_at(id).expect("just added");
                let links =
                    crate::systems::spawn_links(&mut commands, e, &scenario, guest, &mut data);
                commands.entity(e).insert((
                    SharedWorldRobot {
                        host,
                        id: Some(id),
                        scenario: Some(scenario),
                        links,
                        failed: false,
                        data: Some(data),
                    },
                    crate::command::state_of(guest),
                ));
                hw.guests.push(e);
                status.error = None;
            }
            Err(err) => {
                status.error = Some(format!("joining the world of {host}: {err}"));
                commands.entity(e).insert(SharedWorldRobot {
                    host,
                    id: None,
                    scenario: Some(scenario),
                    links: Vec::new(),
                    failed: true,
                    data: None,
                });
            }
        }
    }
}

/// [`join_worlds`] as an exclusive system (it spawns link entities; see `build_worlds_now`).
pub(crate) fn join_worlds_now(world: &mut World) -> Result {
    crate::systems::run_cached(world, join_worlds)
}

/// `Prepare`: a joined robot's changed [`ImpactCommand`] into the host's world.
pub(crate) fn sync_guest_commands(
    mut robots: Query<(
        &SharedWorldRobot,
        Ref<ImpactCommand>,
        &GlobalTransform,
        &mut ImpactMapStatus,
    )>,
    mut hosts: Query<&mut ImpactWorld>,
) {
    for (shared, command, g, mut status) in &mut robots {
        if !command.is_changed() && !command.is_added() {
            continue;
        }
        let (Some(id), Ok(mut hw)) = (shared.id, hosts.get_mut(shared.host)) else {
            continue;
        };
        let c = crate::command::to_core(&command, g.rotation());
        if let Some(w) = hw.world.robot_at_mut(id)
            && let Err(e) = w.set_command(c)
        {
            status.error = Some(format!("command refused: {e}"));
        }
    }
}

/// `Writeback`: joined robots' links, state, reports and body contacts, and the robot–robot
/// contacts of every world.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub(crate) fn write_guests(
    mut guests: Query<
        (
            Entity,
            &mut SharedWorldRobot,
            &mut ImpactHistory,
            &mut ImpactRobotState,
        ),
        Without<ImpactWorld>,
    >,
    mut hosts: Query<(Entity, &mut ImpactWorld, &GlobalTransform)>,
    mut links: Query<&mut Transform, With<RobotLink>>,
    mut reports: MessageWriter<ImpactReportMessage>,
    mut contacts: MessageWriter<ImpactContactMessage>,
    mut robot_contacts: MessageWriter<ImpactRobotContactMessage>,
    mut triggers: ResMut<PendingTriggers>,
) {
    for (e, mut shared, mut history, mut state) in &mut guests {
        let Some(id) = shared.id else { continue };
        let host_entity = shared.host;
        let Ok((_, mut hw, hg)) = hosts.get_mut(shared.host) else {
            continue;
        };
        let host_pose = from_transform(&hg.compute_transform());
        // disjoint fields of the host's world: its bodies and robots, and the guest's own world
        let hw = &mut *hw;
        let (bodies, guests_of_host) = (&hw.bodies, &hw.guests);
        let Some(w) = hw.world.robot_at_mut(id) else {
            continue;
        };
        crate::command::write_state_of_world(w, &mut state);
        for r in w.take_reports() {
            history.0.push(r.clone());
            let other = r
                .body
                .and_then(|b| bodies.iter().find(|(_, x)| *x == b).map(|(e, _)| *e))
                .or_else(|| {
                    r.other_robot.and_then(|(id, _)| {
                        if id == RobotId::FIRST {
                            Some(host_entity)
                        } else {
                            guests_of_host.get(id.0 - 1).copied()
                        }
                    })
                });
            reports.write(ImpactReportMessage {
                robot: e,
                other,
                report: r,
            });
        }
        let shared = &mut *shared;
        let (Some(sc), Some(data)) = (&shared.scenario, shared.data.as_mut()) else {
            continue;
        };
        let model = &sc.robot.model;
        for ev in w.take_body_contacts() {
            if let Some(m) =
                crate::bodies::contact_message(e, &host_pose, ev, bodies, model, &shared.links)
            {
                contacts.write(m.clone());
                triggers.push(m);
            }
        }
        // link transforms: the guest's base frame within its own entity's frame
        if dynamics::forward_kinematics(model, data, w.q()).is_ok() {
            for (frame, &l) in shared.links.iter().enumerate() {
                if let Ok(mut t) = links.get_mut(l) {
                    *t = to_transform(&dynamics::frame_pose(model, data, frame));
                }
            }
        }
    }
    // robot–robot contacts: name both robots and links
    for (host, mut hw, _) in &mut hosts {
        if hw.guests.is_empty() {
            continue;
        }
        let events = hw.world.take_robot_contacts();
        if events.is_empty() {
            continue;
        }
        let robot_entity = |id: RobotId| -> Entity {
            if id == RobotId::FIRST {
                host
            } else {
                hw.guests
                    .get(id.0 - 1)
                    .copied()
                    .unwrap_or(Entity::PLACEHOLDER)
            }
        };
        for ev in events {
            if let RobotContactEvent::Started(c) = ev {
                let robots = c.robots.map(robot_entity);
                let link_entity = |k: usize| -> Entity {
                    let e = robots[k];
                    let links: &[Entity] = if e == host {
                        hw.links()
                    } else {
                        guests
                            .get(e)
                            .map(|(_, s, _, _)| s.links.as_slice())
                            .unwrap_or(&[])
                    };
                    let model = &hw
                        .world
                        .robot_at(c.robots[k])
                        .expect("a robot")
                        .robot()
                        .model;
                    crate::bodies::link_of(model, links, c.links[k]).0
                };
                let links = [link_entity(0), link_entity(1)];
                robot_contacts.write(ImpactRobotContactMessage {
                    robots,
                    links,
                    contact: *c,
                });
            }
        }
    }
}
