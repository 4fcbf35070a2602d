use bevy::prelude::*;
use bevy_impact_map::prelude::*;

fn main() {
    let plugin = ImpactMapPlugin::embedded("panda_type01").expect("embedded scenario");
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, plugin))
        .add_systems(Startup, spawn_ball);
    app.run();
}

/// A floating 3 cm aluminium ball on the sphere's path.
fn spawn_ball(mut commands: Commands) {
    let kind = ImpactBodyKind::Dynamic { density: 2700.0 };
    let mut ball = ImpactBody::new(kind, ImpactShape::Sphere(Sphere::new(0.03)));
    ball.gravity_scale = 0.0;
    let at = Transform::from_xyz(0.70, 0.0, 0.572);
    commands.spawn((ball, at)).observe(on_hit);
}

/// When struck: print the prediction, and hold the arm still where it is.
fn on_hit(hit: On<ImpactContactStarted>, states: Query<&ImpactRobotState>, mut commands: Commands) {
    let v = hit.predicted_body_velocity.map(|v| v.theta.linear);
    println!("hit at {:.4} s: ball to {v:?} m/s", hit.time);
    if let Ok(s) = states.get(hit.robot) {
        commands
            .entity(hit.robot)
            .insert(ImpactCommand::hold(&s.q, 300.0, 30.0));
    }
}
