//! Keyboard and mouse controls of the teaching scenes: restart, experiment type, inertia variant, plate
//! friction, height and tilt (keys or a mouse drag), torque-loop gain, pause and single step.

use super::hud::HudSettings;
use super::{RobotView, focused};
use crate::{ImpactMapControl, ImpactPlate, RestartWorld};
use bevy::prelude::*;
use impact_map::sim::Scenario;

/// Factors the `K` key cycles the robot file's torque-loop gains `K_T` through (eq 4b; `b_θ` follows
/// from eq 5): nominal, half, off (`b_θ = b_ρ`), double.
pub const KT_FACTORS: [f64; 4] = [1.0, 0.5, 0.0, 2.0];

/// The μ values the `M` key cycles the plate through.
pub const MU_STEPS: [f64; 5] = [0.0, 0.15, 0.3, 0.45, 0.6];

/// The physics clock speeds the `S` key cycles through ([`ImpactMapClock`](crate::ImpactMapClock)):
/// real time, then ×0.1 and ×0.01 slow motion to watch the milliseconds of an impact.
pub const SPEED_STEPS: [f64; 3] = [1.0, 0.1, 0.01];

/// Plate height step of `PageUp`/`PageDown` \[m\].
pub const PLATE_HEIGHT_STEP_M: f32 = 0.002;

/// Plate tilt step of `[`/`]` (about the plate's y axis) \[rad\]: 2°.
pub const PLATE_TILT_STEP_RAD: f32 = 2.0 * std::f32::consts::PI / 180.0;

/// Keys: `R` restart, `1`–`9`, `0` the embedded scenarios in [`TeachingState::types`] (1–10), `I` cycle
/// the inertia variant shown, `F` plate friction off / as in the scenario, `M` next μ of [`MU_STEPS`],
/// `PageUp`/`PageDown` raise/lower the plate, `[`/`]` tilt it, `K` next factor of [`KT_FACTORS`],
/// `S` next clock speed of [`SPEED_STEPS`] (slow motion), `Space` pause, `.` single fixed step (pauses). The mouse: left-drag on a plate moves it up and down,
/// right-drag (or Shift + left-drag) tilts it ([`PlateDrag`](super::PlateDrag)). Plate and μ changes
/// edit the focused robot's
/// [`ImpactPlate`](crate::ImpactPlate): the next contact and the HUD's live prediction use them at
/// once, and the experiment loop keeps them. It changes nothing app-wide unless asked:
/// [`TeachingControlsPlugin::cap_frame_time`] caps the host's `Time<Virtual>` per frame at
/// [`MAX_FRAME_TIME_S`], so that on a slow machine (software rendering) the scene runs in slow motion
/// instead of skipping physics.
#[derive(Default)]
pub struct TeachingControlsPlugin {
    /// Embedded scenario names for the digit keys (`1` → first, …, `0` → tenth); may be empty.
    pub types: Vec<String>,
    /// Set the app's `Time<Virtual>` maximum delta to [`MAX_FRAME_TIME_S`] (default false: the host's
    /// virtual clock is left alone).
    pub cap_frame_time: bool,
}

/// State of the teaching controls.
#[derive(Resource, Clone, Debug)]
pub struct TeachingState {
    /// Embedded scenario names for the digit keys.
    pub types: Vec<String>,
    /// The scenario as loaded, before the `K_T` change.
    pub base: Option<Scenario>,
    /// Index into [`KT_FACTORS`].
    pub kt_index: usize,
}

/// Why the teaching state has no scenario to run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TeachingError {
    /// No base scenario is loaded.
    #[error("no scenario loaded")]
    NoScenario,
    /// The `K_T` factor does not apply.
    #[error(transparent)]
    Actuator(#[from] impact_map::actuation::ActuatorError),
}

impl TeachingState {
    /// The base scenario with the current `K_T` choice applied.
    pub fn scenario(&self) -> Result<Scenario, TeachingError> {
        let mut sc = self.base.clone().ok_or(TeachingError::NoScenario)?;
        sc.robot.actuators = sc
            .robot
            .actuators
            .with_torque_gain_scaled(KT_FACTORS[self.kt_index % KT_FACTORS.len()])?;
        Ok(sc)
    }
    /// One line for the HUD.
    pub fn note(&self) -> String {
        format!(
            "K_T x{} of the robot file (B_theta = B_rho/(1+K_T))",
            KT_FACTORS[self.kt_index % KT_FACTORS.len()]
        )
    }
}

/// Simulated time advanced per frame at most \[s\]: 0.1 (Bevy's default is 0.25).
pub const MAX_FRAME_TIME_S: f64 = 0.1;

impl Plugin for TeachingControlsPlugin {
    fn build(&self, app: &mut App) {
        if self.cap_frame_time {
            app.insert_resource(Time::<Virtual>::from_max_delta(
                std::time::Duration::from_secs_f64(MAX_FRAME_TIME_S),
            ));
        }
        app.insert_resource(TeachingState {
            types: self.types.clone(),
            base: None,
            kt_index: 0,
        })
        .init_resource::<super::PlateDrag>()
        .add_systems(Update, (remember_base, keys).chain())
        .add_systems(
            Update,
            super::plate_drag::drag_plate.before(super::camera::orbit),
        );
    }
}

fn remember_base(
    robots: Query<RobotView>,
    mut state: ResMut<TeachingState>,
    hud: Option<ResMut<HudSettings>>,
) {
    if state.base.is_some() {
        return;
    }
    let Some(robot) = focused(&robots) else {
        return;
    };
    state.base = Some(robot.world.scenario().clone());
    if let Some(mut h) = hud {
        h.note = state.note();
    }
}

const DIGITS: [KeyCode; 10] = [
    KeyCode::Digit1,
    KeyCode::Digit2,
    KeyCode::Digit3,
    KeyCode::Digit4,
    KeyCode::Digit5,
    KeyCode::Digit6,
    KeyCode::Digit7,
    KeyCode::Digit8,
    KeyCode::Digit9,
    KeyCode::Digit0,
];

#[allow(clippy::too_many_arguments)]
fn keys(
    keys: Res<ButtonInput<KeyCode>>,
    mut state: ResMut<TeachingState>,
    mut control: ResMut<ImpactMapControl>,
    mut hud: Option<ResMut<HudSettings>>,
    mut restart: MessageWriter<RestartWorld>,
    robots: Query<RobotView>,
    mut plates: Query<(&mut ImpactPlate, &mut Transform)>,
    mut clock: ResMut<crate::ImpactMapClock>,
) {
    let mut rebuild = keys.just_pressed(KeyCode::KeyR);
    if keys.just_pressed(KeyCode::KeyS) {
        let next = SPEED_STEPS
            .iter()
            .position(|v| *v < clock.speed() - 1e-12)
            .unwrap_or(0);
        if let Err(e) = clock.set_speed(SPEED_STEPS[next]) {
            warn!("slow motion: {e}");
        }
    }
    for (i, k) in DIGITS.iter().enumerate() {
        if keys.just_pressed(*k)
            && let Some(name) = state.types.get(i).cloned()
        {
            match impact_map::assets::embedded_scenario(&name) {
                Ok(sc) => {
                    state.base = Some(sc);
                    rebuild = true;
                }
                Err(e) => warn!("{name}: {e}"),
            }
        }
    }
    // plate edits go to the focused robot's plate entity
    if let Some(robot) = focused(&robots)
        && let Ok((mut plate, mut pose)) = plates.get_mut(robot.world.plate())
    {
        let scenario_mu = robot.world.scenario().environment.friction.mu;
        if keys.just_pressed(KeyCode::KeyF) {
            plate.mu = if plate.mu == 0.0 { scenario_mu } else { 0.0 };
        }
        if keys.just_pressed(KeyCode::KeyM) {
            let next = MU_STEPS
                .iter()
                .position(|m| *m > plate.mu + 1e-9)
                .unwrap_or(0);
            plate.mu = MU_STEPS[next];
        }
        if keys.just_pressed(KeyCode::PageUp) {
            pose.translation.z += PLATE_HEIGHT_STEP_M;
        }
        if keys.just_pressed(KeyCode::PageDown) {
            pose.translation.z -= PLATE_HEIGHT_STEP_M;
        }
        if keys.just_pressed(KeyCode::BracketRight) {
            pose.rotation *= Quat::from_rotation_y(PLATE_TILT_STEP_RAD);
        }
        if keys.just_pressed(KeyCode::BracketLeft) {
            pose.rotation *= Quat::from_rotation_y(-PLATE_TILT_STEP_RAD);
        }
    }
    if keys.just_pressed(KeyCode::KeyK) {
        state.kt_index = (state.kt_index + 1) % KT_FACTORS.len();
        rebuild = true;
    }
    if let Some(h) = hud.as_mut() {
        if keys.just_pressed(KeyCode::KeyI) {
            h.shown = h.shown.next();
        }
        let note = state.note();
        if h.note != note {
            h.note = note;
        }
    }
    if keys.just_pressed(KeyCode::Space) {
        control.paused = !control.paused;
    }
    if keys.just_pressed(KeyCode::Period) {
        control.paused = true;
        control.single_step = true;
    }
    if rebuild {
        match state.scenario() {
            Ok(sc) => {
                restart.write(RestartWorld {
                    scenario: Some(sc),
                    ..Default::default()
                });
            }
            Err(e) => warn!("restart: {e}"),
        }
    }
}
