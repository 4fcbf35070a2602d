//! An orbit camera around a target point, world z up (the robot's frame): left-drag (off the plate:
//! a drag that starts on the plate moves the plate, [`PlateDrag`](super::PlateDrag)) or arrow keys
//! orbit, the wheel or `+`/`-` zoom.

use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;

/// Orbit camera state; put it on the `Camera3d` entity. Angles in radians, distances in metres.
#[derive(Component, Clone, Copy, Debug)]
pub struct OrbitCamera {
    /// The point looked at, world frame \[m\].
    pub target: Vec3,
    /// Distance from the target \[m\].
    pub radius: f32,
    /// Azimuth about world z from the +x axis \[rad\].
    pub yaw: f32,
    /// Elevation above the x–y plane \[rad\].
    pub pitch: f32,
}

impl Default for OrbitCamera {
    /// In front of and to the right of a robot at the origin, looking at (0.4, 0, 0.3) m from 2 m.
    fn default() -> Self {
        Self {
            target: Vec3::new(0.4, 0.0, 0.3),
            radius: 2.0,
            yaw: -1.2,
            pitch: 0.3,
        }
    }
}

impl OrbitCamera {
    /// The camera's transform: on the sphere around `target`, looking at it, z up.
    pub fn transform(&self) -> Transform {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.cos(),
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
        );
        Transform::from_translation(self.target + dir * self.radius)
            .looking_at(self.target, Vec3::Z)
    }
}

/// Moves every [`OrbitCamera`] from mouse and keyboard input.
pub struct OrbitCameraPlugin;

impl Plugin for OrbitCameraPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Update, orbit);
    }
}

pub(crate) fn orbit(
    mut cams: Query<(&mut OrbitCamera, &mut Transform)>,
    buttons: Option<Res<ButtonInput<MouseButton>>>,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    motion: Option<Res<AccumulatedMouseMotion>>,
    scroll: Option<Res<AccumulatedMouseScroll>>,
    time: Res<Time<Real>>,
    drag: Option<Res<super::PlateDrag>>,
) {
    // a left-drag that holds a plate moves the plate, not the camera
    let holding_plate = drag.is_some_and(|d| d.grab.is_some());
    let dt = time.delta_secs().min(0.1);
    let mut d_yaw = 0.0;
    let mut d_pitch = 0.0;
    let mut zoom = 0.0;
    if let (Some(b), Some(m)) = (&buttons, &motion)
        && b.pressed(MouseButton::Left)
        && !holding_plate
    {
        d_yaw -= m.delta.x * 0.005;
        d_pitch += m.delta.y * 0.005;
    }
    if let Some(s) = &scroll {
        zoom -= s.delta.y * 0.1;
    }
    if let Some(k) = &keys {
        let rate = 1.2 * dt;
        if k.pressed(KeyCode::ArrowLeft) {
            d_yaw -= rate;
        }
        if k.pressed(KeyCode::ArrowRight) {
            d_yaw += rate;
        }
        if k.pressed(KeyCode::ArrowUp) {
            d_pitch += rate;
        }
        if k.pressed(KeyCode::ArrowDown) {
            d_pitch -= rate;
        }
        if k.pressed(KeyCode::Equal) || k.pressed(KeyCode::NumpadAdd) {
            zoom -= dt;
        }
        if k.pressed(KeyCode::Minus) || k.pressed(KeyCode::NumpadSubtract) {
            zoom += dt;
        }
    }
    for (mut cam, mut t) in &mut cams {
        if d_yaw != 0.0 || d_pitch != 0.0 || zoom != 0.0 {
            cam.yaw += d_yaw;
            cam.pitch = (cam.pitch + d_pitch).clamp(-1.45, 1.45);
            cam.radius = (cam.radius * (1.0 + zoom)).clamp(0.2, 20.0);
        }
        let want = cam.transform();
        if *t != want {
            *t = want;
        }
    }
}
