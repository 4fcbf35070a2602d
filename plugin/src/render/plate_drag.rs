//! Dragging the plate with the mouse: left-drag on the plate moves it up and down, right-drag (or
//! Shift + left-drag) tilts it about its own y axis. The edits go to the plate's `Transform` like the
//! `PageUp`/`PageDown` and `[`/`]` keys ([`TeachingControlsPlugin`](super::TeachingControlsPlugin)), so
//! the next contact, the HUD's live prediction and its change line follow them.
//!
//! Picking: the cursor's ray (`Camera::viewport_to_world`) is tested against each plate's box, an
//! oriented box of half extents [`ImpactPlate::half_extents`] placed by the plate's `GlobalTransform`
//! (slab test in the box's own frame, [`ray_box_distance`]). The nearest hit is grabbed.
//!
//! Height: the grabbed point stays under the cursor in the vertical plane through it that faces the
//! camera ([`vertical_drag`]): the plate moves by the world-z change of the cursor ray's crossing with
//! that plane, so a drag follows the cursor at any zoom. Added to the plate's local z (the scenes put
//! the robot frame at the world's, z up). Tilt: [`TILT_RAD_PER_PX`] per pixel of horizontal motion.

use crate::ImpactPlate;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

use super::OrbitCamera;

/// Tilt of a right-drag (or Shift + left-drag) per pixel of horizontal cursor motion \[rad/px\]: 0.2°.
pub const TILT_RAD_PER_PX: f32 = 0.2 * std::f32::consts::PI / 180.0;

/// What a drag changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DragMode {
    /// Left-drag: the plate's height.
    Height,
    /// Right-drag or Shift + left-drag: the plate's tilt about its own y axis.
    Tilt,
}

/// A drag in progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grab {
    /// The plate entity (an [`ImpactPlate`]).
    pub plate: Entity,
    /// What the drag changes.
    pub mode: DragMode,
    /// The button that holds the drag.
    pub button: MouseButton,
    /// The grabbed point on the plate, world frame \[m\].
    pub point: Vec3,
    /// Unit normal of the vertical drag plane through `point`, world frame (horizontal, towards the
    /// camera).
    pub plane_normal: Vec3,
    /// The cursor where the drag began, window logical pixels.
    pub cursor: Vec2,
    /// The plate's local transform when the drag began.
    pub start: Transform,
}

/// The plate drag state; [`Grab`] while a button holds a plate. The orbit camera does not turn while
/// a plate is held.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct PlateDrag {
    /// The drag in progress, if any.
    pub grab: Option<Grab>,
}

/// Distance along the ray `origin + t · dir` (t ≥ 0, in units of `dir`'s length) to where it enters
/// the box of `half_extents` placed by `to_world` (rotation and translation; no shear), or `None` when
/// it misses. The slab test in the box's frame.
pub fn ray_box_distance(
    origin: Vec3,
    dir: Vec3,
    to_world: &GlobalTransform,
    half_extents: Vec3,
) -> Option<f32> {
    let inv = to_world.affine().inverse();
    let o = inv.transform_point3(origin);
    let d = inv.transform_vector3(dir);
    let (mut t_in, mut t_out) = (0.0_f32, f32::INFINITY);
    for k in 0..3 {
        let (ok, dk, hk) = (o[k], d[k], half_extents[k]);
        if dk.abs() < 1e-12 {
            if ok.abs() > hk {
                return None;
            }
            continue;
        }
        let (a, b) = ((-hk - ok) / dk, (hk - ok) / dk);
        t_in = t_in.max(a.min(b));
        t_out = t_out.min(a.max(b));
        if t_in > t_out {
            return None;
        }
    }
    t_in.is_finite().then_some(t_in)
}

/// The normal of the vertical plane through a grabbed point that faces a camera looking along
/// `camera_forward`: its horizontal part, reversed (towards the camera). `None` when the camera looks
/// straight down or up (no vertical plane faces it).
pub fn drag_plane_normal(camera_forward: Vec3) -> Option<Vec3> {
    let h = Vec3::new(-camera_forward.x, -camera_forward.y, 0.0);
    (h.length() > 1e-3).then(|| h.normalize())
}

/// How far up (world z, m) the cursor ray `origin + t · dir` crosses the vertical plane through
/// `point` with normal `plane_normal`, relative to `point`: the height change that keeps the grabbed
/// point under the cursor. `None` when the ray is parallel to the plane or crosses it behind the camera.
pub fn vertical_drag(point: Vec3, plane_normal: Vec3, origin: Vec3, dir: Vec3) -> Option<f32> {
    let den = plane_normal.dot(dir);
    if den.abs() < 1e-6 {
        return None;
    }
    let t = plane_normal.dot(point - origin) / den;
    (t > 0.0).then(|| (origin + t * dir).z - point.z)
}

#[allow(clippy::type_complexity)]
pub(crate) fn drag_plate(
    mut drag: ResMut<PlateDrag>,
    buttons: Option<Res<ButtonInput<MouseButton>>>,
    keys: Option<Res<ButtonInput<KeyCode>>>,
    windows: Query<&Window, With<PrimaryWindow>>,
    cams: Query<(&Camera, &GlobalTransform), With<OrbitCamera>>,
    mut plates: ParamSet<(
        Query<(Entity, &ImpactPlate, &GlobalTransform, &Transform)>,
        Query<&mut Transform, With<ImpactPlate>>,
    )>,
) {
    let Some(buttons) = buttons else {
        return;
    };
    let cursor = windows.single().ok().and_then(|w| w.cursor_position());
    let cam = cams.single().ok();
    if let Some(g) = drag.grab
        && !buttons.pressed(g.button)
    {
        drag.grab = None;
    }
    let (Some(cursor), Some((camera, cam_t))) = (cursor, cam) else {
        return;
    };
    let Ok(ray) = camera.viewport_to_world(cam_t, cursor) else {
        return;
    };
    let (origin, dir) = (ray.origin, *ray.direction);
    if drag.grab.is_none() {
        let shift =
            keys.is_some_and(|k| k.pressed(KeyCode::ShiftLeft) || k.pressed(KeyCode::ShiftRight));
        let (button, mode) = if buttons.just_pressed(MouseButton::Left) {
            (
                MouseButton::Left,
                if shift {
                    DragMode::Tilt
                } else {
                    DragMode::Height
                },
            )
        } else if buttons.just_pressed(MouseButton::Right) {
            (MouseButton::Right, DragMode::Tilt)
        } else {
            return;
        };
        let Some(plane_normal) = drag_plane_normal(*cam_t.forward()) else {
            return;
        };
        let nearest = plates
            .p0()
            .iter()
            .filter_map(|(e, p, gt, t)| {
                ray_box_distance(origin, dir, gt, p.half_extents).map(|d| (d, e, *t))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((d, plate, start)) = nearest {
            drag.grab = Some(Grab {
                plate,
                mode,
                button,
                point: origin + d * dir,
                plane_normal,
                cursor,
                start,
            });
        }
        return;
    }
    let Some(g) = drag.grab else {
        return;
    };
    let mut q = plates.p1();
    let Ok(mut t) = q.get_mut(g.plate) else {
        drag.grab = None; // the plate is gone
        return;
    };
    let want = match g.mode {
        DragMode::Height => {
            let Some(dz) = vertical_drag(g.point, g.plane_normal, origin, dir) else {
                return;
            };
            let mut w = g.start;
            w.translation.z += dz;
            w
        }
        DragMode::Tilt => {
            let mut w = g.start;
            w.rotation =
                g.start.rotation * Quat::from_rotation_y((cursor.x - g.cursor.x) * TILT_RAD_PER_PX);
            w
        }
    };
    if *t != want {
        *t = want;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_down_onto_a_box_enters_at_its_top_face() {
        let gt = GlobalTransform::from(Transform::from_xyz(0.5, 0.0, 0.1));
        let half = Vec3::new(0.25, 0.25, 0.01);
        let d = ray_box_distance(Vec3::new(0.6, 0.1, 1.0), -Vec3::Z, &gt, half).unwrap();
        assert!((d - (1.0 - 0.11)).abs() < 1e-6, "{d}");
        // just outside the footprint: a miss; a ray pointing away: a miss
        assert!(ray_box_distance(Vec3::new(0.76, 0.0, 1.0), -Vec3::Z, &gt, half).is_none());
        assert!(ray_box_distance(Vec3::new(0.5, 0.0, 1.0), Vec3::Z, &gt, half).is_none());
    }

    #[test]
    fn a_tilted_box_is_hit_where_its_rotated_face_is() {
        // a thin box tilted 30° about y: a vertical ray from above enters through the top face,
        // checked by the entry point lying on that face in the box's own frame
        let gt = GlobalTransform::from(Transform::from_rotation(Quat::from_rotation_y(
            30f32.to_radians(),
        )));
        let half = Vec3::new(0.3, 0.3, 0.02);
        let o = Vec3::new(0.15, 0.0, 2.0);
        let d = ray_box_distance(o, -Vec3::Z, &gt, half).unwrap();
        let local = gt.affine().inverse().transform_point3(o - d * Vec3::Z);
        assert!((local.z - 0.02).abs() < 1e-5, "{local}");
        assert!(local.x.abs() <= 0.3 && local.y.abs() <= 0.3);
    }

    #[test]
    fn a_vertical_drag_keeps_the_grabbed_point_under_the_cursor() {
        // camera at (2, 0, 1) looking at the origin; grabbed point at the origin
        let cam = Vec3::new(2.0, 0.0, 1.0);
        let n = drag_plane_normal(-cam.normalize()).unwrap();
        assert!((n - Vec3::X).length() < 1e-6);
        // a ray through (0, 0.3, 0.05): the drag is 0.05 m up, whatever the sideways offset
        let target = Vec3::new(0.0, 0.3, 0.05);
        let dz = vertical_drag(Vec3::ZERO, n, cam, target - cam).unwrap();
        assert!((dz - 0.05).abs() < 1e-6, "{dz}");
        // straight down: no vertical plane faces the camera
        assert!(drag_plane_normal(-Vec3::Z).is_none());
        // a ray away from the plane: none
        assert!(vertical_drag(Vec3::ZERO, n, cam, Vec3::X).is_none());
    }
}
