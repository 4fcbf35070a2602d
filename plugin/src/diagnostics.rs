//! [`ImpactMapDiagnosticsPlugin`]: each robot world's physics cost in Bevy's `DiagnosticsStore`, as
//! Bevy's own diagnostics plugins do for frame time: per world (`impact_map/<robot>/…`, `<robot>` the
//! robot's `Name` or its entity) the wall-clock time of its last `Step` and the real-time factor of that
//! step, the simulated time it advanced over that wall-clock time.

use crate::{ImpactMapSystems, ImpactRobot, ImpactWorld};
use bevy::diagnostic::{Diagnostic, DiagnosticMeasurement, DiagnosticPath, DiagnosticsStore};
use bevy::ecs::schedule::ScheduleLabel;
use bevy::platform::time::Instant;
use bevy::prelude::*;

/// Adds the per-world diagnostics (with Bevy's `DiagnosticsPlugin`, added here if missing). Add it
/// after [`ImpactMapPlugin`](crate::ImpactMapPlugin), in the same schedule: it runs after `Step`.
#[derive(Default)]
pub struct ImpactMapDiagnosticsPlugin {
    schedule: Option<bevy::ecs::schedule::InternedScheduleLabel>,
}

impl ImpactMapDiagnosticsPlugin {
    /// Measure in `schedule` (the one given to [`ImpactMapPlugin::in_schedule`](crate::ImpactMapPlugin::in_schedule); default `FixedUpdate`).
    pub fn in_schedule(schedule: impl ScheduleLabel) -> Self {
        Self {
            schedule: Some(schedule.intern()),
        }
    }

    /// The path of a world's step time \[ms\]: `impact_map/<robot>/step_ms`.
    pub fn step_ms(robot: &str) -> DiagnosticPath {
        DiagnosticPath::new(format!("impact_map/{robot}/step_ms"))
    }

    /// The path of a world's real-time factor [-]: `impact_map/<robot>/real_time_factor`.
    pub fn real_time_factor(robot: &str) -> DiagnosticPath {
        DiagnosticPath::new(format!("impact_map/{robot}/real_time_factor"))
    }
}

impl Plugin for ImpactMapDiagnosticsPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<bevy::diagnostic::DiagnosticsPlugin>() {
            app.add_plugins(bevy::diagnostic::DiagnosticsPlugin);
        }
        let schedule = self.schedule.unwrap_or_else(|| FixedUpdate.intern());
        app.add_systems(
            schedule,
            record
                .after(ImpactMapSystems::Step)
                .before(ImpactMapSystems::Writeback),
        );
    }
}

/// The last `Step` of each world into the store (its diagnostics registered on first use).
fn record(
    robots: Query<(Entity, &ImpactWorld, Option<&Name>), With<ImpactRobot>>,
    mut store: ResMut<DiagnosticsStore>,
) {
    let now = Instant::now();
    for (e, w, name) in &robots {
        let Some((wall, sim)) = w.last_step else {
            continue;
        };
        let label = name.map_or_else(|| e.to_string(), |n| n.to_string());
        for (path, value, suffix) in [
            (
                ImpactMapDiagnosticsPlugin::step_ms(&label),
                wall * 1e3,
                " ms",
            ),
            (
                ImpactMapDiagnosticsPlugin::real_time_factor(&label),
                if wall > 0.0 { sim / wall } else { 0.0 },
                "x",
            ),
        ] {
            if store.get(&path).is_none() {
                store.add(Diagnostic::new(path.clone()).with_suffix(suffix));
            }
            if let Some(d) = store.get_mut(&path) {
                d.add_measurement(DiagnosticMeasurement { time: now, value });
            }
        }
    }
}
