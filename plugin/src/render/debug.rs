//! [`ImpactMapDebugRenderPlugin`]: gizmos in their own group ([`ImpactMapGizmos`], toggled and styled
//! through Bevy's `GizmoConfigStore`) for the impact physics of the scene's bodies: every
//! [`ImpactBody`]'s collider outline, and at each link–body contact start its point, its normal and
//! the struck body's velocity after the impact, predicted (`M + B_θ`, two-body map) beside simulated
//! (at separation), each kept on screen for [`DebugRenderSettings::linger_s`].

use crate::{
    ImpactBody, ImpactBodyKind, ImpactContactEnded, ImpactContactMessage, ImpactContactStarted,
    ImpactShape,
};
use bevy::prelude::*;

/// The plugin's gizmo group: `GizmoConfigStore::config_mut::<ImpactMapGizmos>()` turns it off or
/// styles it.
#[derive(Default, Reflect, GizmoConfigGroup)]
pub struct ImpactMapGizmos;

/// What the debug render draws. `Default`: outlines on, contacts kept 2 s, velocity arrows 1 m per
/// m/s.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Resource, Debug, PartialEq, Clone)]
pub struct DebugRenderSettings {
    /// Draw the colliders of every [`ImpactBody`].
    pub colliders: bool,
    /// Seconds of app time a contact stays drawn \[s\].
    pub linger_s: f32,
    /// Length of a velocity arrow per unit of velocity [m/(m/s)].
    pub velocity_scale: f32,
}

impl Default for DebugRenderSettings {
    fn default() -> Self {
        Self {
            colliders: true,
            linger_s: 2.0,
            velocity_scale: 1.0,
        }
    }
}

/// Gizmos for bodies and contacts (module doc). Add it beside the [`crate::ImpactMapPlugin`].
pub struct ImpactMapDebugRenderPlugin;

impl Plugin for ImpactMapDebugRenderPlugin {
    fn build(&self, app: &mut App) {
        app.init_gizmo_group::<ImpactMapGizmos>()
            .init_resource::<DebugRenderSettings>()
            .init_resource::<RecentContacts>()
            .register_type::<DebugRenderSettings>()
            .add_systems(
                Update,
                (collect_contacts, draw_bodies, draw_contacts).chain(),
            );
    }
}

/// A contact being drawn.
struct Shown {
    start: ImpactContactStarted,
    /// The body's simulated velocity at separation, once it ended (world, m/s).
    after: Option<Vec3>,
    /// App time it arrived \[s\].
    at: f32,
}

#[derive(Resource, Default)]
struct RecentContacts(Vec<Shown>);

fn collect_contacts(
    mut messages: MessageReader<ImpactContactMessage>,
    mut recent: ResMut<RecentContacts>,
    settings: Res<DebugRenderSettings>,
    time: Res<Time<Real>>,
) {
    let now = time.elapsed_secs();
    for m in messages.read() {
        match m {
            ImpactContactMessage::Started(s) => recent.0.push(Shown {
                start: (**s).clone(),
                after: None,
                at: now,
            }),
            ImpactContactMessage::Ended(ImpactContactEnded {
                body,
                link,
                body_velocity,
                ..
            }) => {
                if let Some(shown) = recent
                    .0
                    .iter_mut()
                    .rev()
                    .find(|c| c.start.body == *body && c.start.link == *link)
                {
                    shown.after = body_velocity.map(|v| v.linear.as_vec3());
                }
            }
        }
    }
    recent.0.retain(|c| now - c.at <= settings.linger_s);
}

fn draw_bodies(
    mut gizmos: Gizmos<ImpactMapGizmos>,
    bodies: Query<(&ImpactBody, &GlobalTransform)>,
    settings: Res<DebugRenderSettings>,
) {
    if !settings.colliders {
        return;
    }
    for (b, g) in &bodies {
        let color = match b.kind {
            ImpactBodyKind::Fixed => Color::srgb(0.6, 0.6, 0.6),
            ImpactBodyKind::Kinematic => Color::srgb(0.3, 0.6, 1.0),
            _ => Color::srgb(1.0, 0.8, 0.2),
        };
        let (_, rotation, translation) = g.to_scale_rotation_translation();
        let iso = Isometry3d::new(translation, rotation);
        match b.shape {
            ImpactShape::Cuboid(c) => {
                gizmos.cube(
                    Transform::from_translation(translation)
                        .with_rotation(rotation)
                        .with_scale(c.half_size * 2.0),
                    color,
                );
            }
            ImpactShape::Sphere(s) => {
                gizmos.sphere(iso, s.radius, color);
            }
            ImpactShape::Capsule(c) => {
                gizmos.primitive_3d(&c, iso, color);
            }
            ImpactShape::Cylinder(c) => {
                gizmos.primitive_3d(&c, iso, color);
            }
            ImpactShape::HalfSpace(p) => {
                let n = rotation * p.normal.as_vec3();
                let rot = Quat::from_rotation_arc(Vec3::Z, n);
                gizmos.grid(
                    Isometry3d::new(translation, rot),
                    UVec2::splat(10),
                    Vec2::splat(0.2),
                    color,
                );
            }
        }
    }
}

fn draw_contacts(
    mut gizmos: Gizmos<ImpactMapGizmos>,
    recent: Res<RecentContacts>,
    settings: Res<DebugRenderSettings>,
) {
    for c in &recent.0 {
        let p = c.start.point.as_vec3();
        let n = c.start.normal.as_vec3();
        gizmos.sphere(
            Isometry3d::from_translation(p),
            0.01,
            Color::srgb(1.0, 0.2, 0.2),
        );
        gizmos.arrow(p, p + n * 0.1, Color::srgb(1.0, 0.5, 0.1));
        // the struck body's velocity after: predicted (M + B_θ) in green, simulated in magenta
        if let Some(v) = c
            .start
            .predicted_body_velocity
            .map(|v| v.theta.linear.as_vec3())
        {
            gizmos.arrow(
                p,
                p + v * settings.velocity_scale,
                Color::srgb(0.2, 1.0, 0.3),
            );
        }
        if let Some(v) = c.after {
            gizmos.arrow(
                p,
                p + v * settings.velocity_scale,
                Color::srgb(1.0, 0.2, 1.0),
            );
        }
    }
}
