//! The sandbox: the Panda of `panda_type01` in a scene of your own bodies, under your commands. A
//! floating aluminium ball sits on the sphere's path, a fixed box stands beside the plate, and a
//! second Panda that joined the first's world stands to its left, held by a joint impedance; the
//! scenario's push strikes the ball, and the keys drive the first arm with a Cartesian force at the
//! sphere (steer it into the box or the second arm). The debug render (`ImpactMapDebugRenderPlugin`) outlines every body and, at each contact,
//! draws its normal, the ball's predicted velocity after (green, `M + B_θ`) and the simulated one at
//! separation (magenta).
//!
//! Keys: arrows push the sphere along ±x / ±y, PageUp/PageDown along ±z (20 N); H holds the arm where
//! it is (joint impedance); Backspace gives the arm back to the scenario; R restarts; drag/wheel camera.
//!
//! Run: `cargo run --release -p bevy_impact_map --example sandbox [-- --screenshot OUT.png]`.

use bevy::prelude::*;
use bevy_impact_map::prelude::*;
use bevy_impact_map::render::harness::SceneArgs;
use bevy_impact_map::render::{
    ImpactMapDebugRenderPlugin, ImpactMapRenderPlugins, OrbitCamera, scene_window,
    spawn_camera_and_lights,
};

/// The force the arrow keys apply at the sphere \[N\].
const PUSH_N: f32 = 20.0;

fn main() -> AppExit {
    let args = match SceneArgs::parse(std::env::args().skip(1), 0) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("sandbox: {e}\nusage: sandbox [--screenshot OUT.png] [--measure SECONDS]");
            return AppExit::error();
        }
    };
    let physics = match ImpactMapPlugin::embedded("panda_type01") {
        Ok(p) => p,
        Err(e) => {
            eprintln!("sandbox: {e}");
            return AppExit::error();
        }
    };
    let mut app = App::new();
    app.add_plugins(scene_window(
        "impact-map sandbox: your bodies, your commands",
    ))
    .add_plugins((physics, ImpactMapRenderPlugins, ImpactMapDebugRenderPlugin))
    .add_systems(PostStartup, setup)
    .add_systems(Update, (keys, log_contacts));
    args.add_to(&mut app);
    app.run()
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut scenarios: ResMut<Assets<bevy_impact_map::ScenarioAsset>>,
    robots: Query<Entity, With<ImpactRobot>>,
) {
    spawn_camera_and_lights(
        &mut commands,
        OrbitCamera {
            target: Vec3::new(0.6, 0.0, 0.45),
            radius: 1.6,
            yaw: -1.2,
            pitch: 0.35,
        },
    );
    // the ball: on the sphere's path, about 5 mm before the plate instant (see headless_sandbox)
    let radius = 0.03;
    let mut ball = ImpactBody::new(
        ImpactBodyKind::Dynamic { density: 2700.0 },
        ImpactShape::Sphere(Sphere::new(radius)),
    );
    ball.gravity_scale = 0.0;
    commands.spawn((
        Name::new("ball"),
        ball,
        Mesh3d(meshes.add(Sphere::new(radius))),
        MeshMaterial3d(materials.add(Color::srgb(0.85, 0.3, 0.2))),
        Transform::from_xyz(0.70, 0.0, 0.572),
    ));
    // a fixed box beside the plate, within the arm's reach
    let size = Vec3::new(0.12, 0.12, 0.2);
    commands.spawn((
        Name::new("box"),
        ImpactBody::new(
            ImpactBodyKind::Fixed,
            ImpactShape::Cuboid(Cuboid::from_size(size)),
        ),
        Mesh3d(meshes.add(Cuboid::from_size(size))),
        MeshMaterial3d(materials.add(Color::srgb(0.3, 0.5, 0.8))),
        Transform::from_xyz(0.45, 0.35, 0.45),
    ));
    // a second Panda in the first's world, 1.1 m to its left and facing it, held where it starts
    if let (Ok(first), Ok(sc)) = (
        robots.single(),
        impact_map::assets::embedded_scenario("panda_type01"),
    ) {
        let hold = ImpactCommand::hold(sc.q0.as_slice(), 300.0, 30.0);
        commands.spawn((
            Name::new("second"),
            ImpactRobot {
                world: Some(first),
                ..ImpactRobot::from_scenario(scenarios.add(bevy_impact_map::ScenarioAsset(sc)))
            },
            Transform::from_xyz(0.6, 1.1, 0.0)
                .with_rotation(Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2)),
            hold,
        ));
    }
}

/// Arrows, PageUp/PageDown: a Cartesian force at the sphere; H: hold; Backspace: the scenario; R:
/// restart.
fn keys(
    input: Res<ButtonInput<KeyCode>>,
    // the first robot only: the second holds still
    mut robots: Query<(Entity, &mut ImpactCommand, &ImpactRobotState), Without<SharedWorldRobot>>,
    mut restart: MessageWriter<RestartWorld>,
) {
    let axis = |plus: KeyCode, minus: KeyCode| {
        f32::from(u8::from(input.pressed(plus))) - f32::from(u8::from(input.pressed(minus)))
    };
    let force = Vec3::new(
        axis(KeyCode::ArrowUp, KeyCode::ArrowDown),
        axis(KeyCode::ArrowLeft, KeyCode::ArrowRight),
        axis(KeyCode::PageUp, KeyCode::PageDown),
    ) * PUSH_N;
    for (robot, mut command, state) in &mut robots {
        if input.just_pressed(KeyCode::KeyH) {
            *command = ImpactCommand::hold(&state.q, 300.0, 30.0);
        } else if input.just_pressed(KeyCode::Backspace) {
            *command = ImpactCommand::Scenario;
        } else if force != Vec3::ZERO {
            command.set_if_neq(ImpactCommand::CartesianForce(force));
        } else if matches!(*command, ImpactCommand::CartesianForce(_)) {
            // keys released: hold where the push left the arm
            *command = ImpactCommand::hold(&state.q, 300.0, 30.0);
        }
        if input.just_pressed(KeyCode::KeyR) {
            restart.write(RestartWorld {
                robot: Some(robot),
                ..default()
            });
        }
    }
}

/// One log line per contact start with a body.
fn log_contacts(mut contacts: MessageReader<ImpactContactMessage>, names: Query<&Name>) {
    for m in contacts.read() {
        if let ImpactContactMessage::Started(c) = m {
            let name = names
                .get(c.body)
                .map_or("a body".to_string(), |n| n.to_string());
            let v = c.predicted_body_velocity.map(|v| v.theta.linear);
            info!(
                "{} touched {name} at {:.4} s; predicted velocity {v:?}",
                c.link_name, c.time
            );
        }
    }
}
