//! The HUD's update systems: status text, per-joint markers and errors (eq 17), the live plot.

use super::*;
use impact_map::predictor::{Contact, PredictorData, PredictorSettings, predict};

pub(super) fn frame_stats(
    mut stats: ResMut<FrameStats>,
    time: Res<Time<Real>>,
    robots: Query<RobotView>,
) {
    let Some(robot) = focused(&robots) else {
        return;
    };
    let status = robot.status;
    let now = time.elapsed_secs_f64();
    stats.frames += 1;
    stats.window_frames += 1;
    let dt = now - stats.window_start;
    if dt >= 1.0 {
        stats.fps = stats.window_frames as f64 / dt;
        stats.physics_steps_per_s = (status.physics_steps - stats.window_steps) as f64 / dt;
        stats.window_start = now;
        stats.window_frames = 0;
        stats.window_steps = status.physics_steps;
    }
}

/// One value per joint, or one for all when they are equal.
fn per_joint(v: &[f64], digits: usize) -> String {
    if v.iter()
        .all(|k| (k - v[0]).abs() < 1e-12 * v[0].abs().max(1.0))
    {
        format!("{:.digits$} (every joint)", v[0])
    } else {
        let v: Vec<String> = v.iter().map(|k| format!("{k:.digits$}")).collect();
        format!("[{}]", v.join(", "))
    }
}

/// The parameters the impact depends on, as the world now has them: the torque-loop gain `K_T` (eq 4b),
/// the motor inertias `b_ρ` and `b_θ = b_ρ / (1 + K_T)` (eq 5), the plate's μ, contact law and `e`.
fn parameter_panel(w: &impact_map::rapier::RapierWorld) -> String {
    let a = &w.robot().actuators;
    let env = w.environment();
    let law = match w.settings().contact {
        impact_map::rapier::ContactMode::HuntCrossley => format!(
            "Hunt-Crossley (k_c {:.2e}, d_c {:.2e}, eta {:.2})",
            env.contact_law.stiffness, env.contact_law.damping, env.contact_law.exponent
        ),
        _ => "rigid (Rapier)".to_string(),
    };
    format!(
        "K_T = {}\nb_rho = {} kg m^2   b_theta = {} kg m^2\nplate: mu = {:.2}, {law}, e = {:.2}, top at z = {:.3} m\n",
        per_joint(a.torque_gain().as_slice(), 2),
        per_joint(a.b_rho().as_slice(), 3),
        per_joint(a.b_theta().as_slice(), 3),
        env.friction.mu,
        w.settings().restitution,
        env.plate.pose.translation.vector.z + env.plate.half_extents.z,
    )
}

/// Before the impact: the jump the refined map (eqs 9–16, `M + B_θ`, the plate's μ and e) predicts if the
/// sphere touched the plate now, from the live state; it follows every plate or μ change at once.
fn live_prediction(
    w: &impact_map::rapier::RapierWorld,
    data: &mut Option<PredictorData>,
) -> String {
    let robot = w.robot();
    if data.is_none() {
        *data = PredictorData::new(robot).ok();
    }
    let Some(data) = data.as_mut() else {
        return String::new();
    };
    let env = w.environment();
    let normal = nalgebra::Unit::new_normalize(env.plate.pose.rotation * nalgebra::Vector3::z());
    let contact = Contact::end_effector(robot, normal);
    let settings = PredictorSettings {
        mu: env.friction.mu,
        restitution: w.settings().restitution,
        ..Default::default()
    };
    match predict(&robot.model, data, w.q(), w.qdot(), &contact, &settings) {
        Ok(p) => {
            let jump: Vec<String> = p
                .qdot_plus
                .iter()
                .zip(w.qdot().iter())
                .map(|(a, b)| format!("{:.1}", (a - b).to_degrees()))
                .collect();
            format!(
                "if it hit now: M+B_theta jump [{}] deg/s, Lambda_N {:.3} N s\n",
                jump.join(", "),
                p.impulse_normal
            )
        }
        Err(e) => format!("live prediction: {e}\n"),
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn update_status(
    robots: Query<RobotView>,
    control: Res<ImpactMapControl>,
    settings: Res<HudSettings>,
    stats: Res<FrameStats>,
    looping: Res<crate::ImpactMapLoop>,
    mut texts: Query<(&HudText, &mut Text)>,
    mut predictor: Local<Option<PredictorData>>,
    mut shown: ResMut<HudStatus>,
    clock: Res<crate::ImpactMapClock>,
) {
    let Some(robot) = focused(&robots) else {
        return;
    };
    let (world, status, history) = (robot.world, robot.status, robot.history);
    let w = world.world();
    let sc = &world.scenario();
    let mut s = format!(
        "{}: {}\nt = {:.3} s   {}   contacts: {}\n",
        sc.name,
        sc.description,
        w.time(),
        if control.paused { "PAUSED" } else { "running" },
        w.contact_starts(),
    );
    s += &parameter_panel(w);
    s += &format!("showing: {}\n", settings.shown.label());
    if let Some(n) = &status.notice {
        s += &format!("changed: {n}\n");
    }
    if history.0.is_empty() {
        s += &live_prediction(w, &mut predictor);
    }
    if !settings.note.is_empty() {
        s += &settings.note;
        s.push('\n');
    }
    match (history.0.first(), w.contact()) {
        (Some(r), Some(c)) => {
            let p = r.predicted_normal_impulse;
            let duration = c.end_time.map_or(String::from("ongoing"), |e| {
                format!("{:.1} ms", (e - c.start_time) * 1e3)
            });
            s += &format!(
                "impact at t = {:.4} s; contact impulse {:.3} N s ({duration})\n  rigid map Lambda_N: M {:.3}, M+B_rho {:.3}, M+B_theta {:.3} N s\n",
                r.time, c.impulse, p.link, p.rho, p.theta
            );
            if let Some(after) = looping.restart_after {
                s += &format!(
                    "  run {}: restarts in {:.1} s\n",
                    status.restarts + 1,
                    (r.time + after - w.time()).max(0.0)
                );
            }
        }
        (None, Some(c)) if c.active => {
            s += "contact: sampling 100 ms for the gross post-impact velocity...\n";
        }
        _ => s += "approaching the plate...\n",
    }
    if let Some(e) = &status.error {
        s += &format!("error: {e}\n");
    }
    // paused, the physics rate is 0 by choice: say so rather than "0.00x real time"
    s += &if control.paused {
        format!("{:.1} frames/s   paused (Space resumes)", stats.fps)
    } else {
        format!(
            "{:.1} frames/s   {:.0} physics steps/s ({:.2}x real time){}",
            stats.fps,
            stats.physics_steps_per_s,
            stats.physics_steps_per_s / world.settings().physics_hz,
            if clock.speed() < 1.0 {
                format!("   slow motion x{} (S)", clock.speed())
            } else {
                String::new()
            }
        )
    };
    let l = settings
        .legend
        .iter()
        .map(|(k, a)| format!("{k:>6}  {a}"))
        .collect::<Vec<_>>()
        .join("\n");
    if shown.0 != s {
        shown.0.clone_from(&s);
    }
    for (kind, mut t) in &mut texts {
        match kind {
            HudText::Status => t.0.clone_from(&s),
            HudText::Legend if t.0 != l => t.0.clone_from(&l),
            _ => {}
        }
    }
}

pub(super) fn update_bars(
    robots: Query<RobotView>,
    settings: Res<HudSettings>,
    mut markers: Query<(&Marker, &mut Node, &mut Visibility)>,
    mut texts: Query<(&HudText, &mut Text)>,
) {
    let Some(robot) = focused(&robots) else {
        return;
    };
    let (world, history) = (robot.world, robot.history);
    let report = history.0.first();
    let live: Vec<f64> = world
        .world()
        .qdot()
        .iter()
        .map(|v| v.to_degrees())
        .collect();
    let deg = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<f64>>();
    // the values of a marker kind per joint in °/s (before any impact: the live velocity only)
    let values = |kind: MarkerKind| -> Option<Vec<f64>> {
        match (report, kind) {
            (Some(r), MarkerKind::AnteImpact) => Some(deg(&r.qdot_minus)),
            (Some(r), MarkerKind::Predicted(v)) => Some(deg(&r.predicted_qdot_plus[v])),
            (Some(r), MarkerKind::Simulated) => Some(deg(&r.simulated_qdot_plus)),
            (None, MarkerKind::AnteImpact) => Some(live.clone()),
            (None, _) => None,
        }
    };
    let values: Vec<(MarkerKind, Option<Vec<f64>>)> =
        MarkerKind::ALL.iter().map(|&k| (k, values(k))).collect();
    let vmax = values
        .iter()
        .filter_map(|(_, v)| v.as_ref())
        .flat_map(|v| v.iter())
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let scale_deg = ((vmax * 1.1 / 10.0).ceil() * 10.0).max(10.0);
    for (m, mut node, mut vis) in &mut markers {
        let shown = match m.kind {
            MarkerKind::Predicted(v) => settings.shown.shows(v),
            _ => true,
        };
        let value = values
            .iter()
            .find(|(k, _)| *k == m.kind)
            .and_then(|(_, v)| v.as_ref())
            .and_then(|v| v.get(m.joint));
        match value {
            Some(x) if x.is_finite() && shown => {
                let pct = (50.0 + 50.0 * x / scale_deg).clamp(0.0, 100.0) as f32;
                let px = pct / 100.0 * TRACK_PX - m.kind.width_px() / 2.0;
                // assign only on change: a write marks the UI for a new layout
                if node.left != Val::Px(px) {
                    node.left = Val::Px(px);
                }
                if *vis != Visibility::Inherited {
                    *vis = Visibility::Inherited;
                }
            }
            _ => {
                if *vis != Visibility::Hidden {
                    *vis = Visibility::Hidden;
                }
            }
        }
    }
    let cell = |joint: usize, variant: InertiaVariant| match report {
        Some(r) if settings.shown.shows(variant) => {
            format!("{:6.2}", r.abs_error_deg_s[variant][joint])
        }
        Some(_) => String::new(),
        None if variant == InertiaVariant::Link => "  --".to_string(),
        None => String::new(),
    };
    let scale_text = format!(
        "bars: -{scale_deg:.0} .. 0 .. +{scale_deg:.0} deg/s; |e| = |predicted - simulated q'+| (17)"
    );
    let norm_text = match report {
        Some(r) => {
            let n = r
                .abs_error_deg_s
                .map(|_, v| v.iter().map(|x| x * x).sum::<f64>().sqrt());
            format!(
                "norm of |e|: M {:.2}  M+B_rho {:.2}  M+B_theta {:.2} deg/s",
                n.link, n.rho, n.theta
            )
        }
        None => String::new(),
    };
    for (kind, mut t) in &mut texts {
        let s = match *kind {
            HudText::Error { joint, variant } => cell(joint, variant),
            HudText::Scale => scale_text.clone(),
            HudText::Norm => norm_text.clone(),
            _ => continue,
        };
        // assign only on change: a write marks the UI for a new layout
        if t.0 != s {
            t.0 = s;
        }
    }
}

pub(super) fn update_plot(
    plot: Option<ResMut<LivePlot>>,
    robots: Query<RobotView>,
    settings: Res<HudSettings>,
    time: Res<Time<Real>>,
    mut images: ResMut<Assets<Image>>,
) {
    let (Some(mut plot), Some(robot)) = (plot, focused(&robots)) else {
        return;
    };
    let (trace, history) = (robot.trace, robot.history);
    // redraw at most 10 times per second of real time, and only when there is something new
    let now = time.elapsed_secs_f64();
    let stamp = (trace.t.back().copied(), history.0.len());
    if now - plot.last_draw < 0.1 || stamp == plot.drawn {
        return;
    }
    plot.last_draw = now;
    plot.drawn = stamp;
    let plot = &mut *plot;
    plot.t.clear();
    plot.t.extend(trace.t.iter());
    plot.qdot.resize_with(trace.qdot.len(), Vec::new);
    for (dst, src) in plot.qdot.iter_mut().zip(trace.qdot.iter()) {
        dst.clone_from(src);
    }
    let rows: Vec<&[f64]> = plot.qdot.iter().map(|v| v.as_slice()).collect();
    let variant = settings.shown.plotted();
    let impacts: Vec<LiveImpact> = history
        .0
        .iter()
        .map(|r| LiveImpact {
            time: r.time,
            gross: &r.simulated_qdot_plus,
            predicted: &r.predicted_qdot_plus[variant],
            fit_window: DEFAULT_FIT_WINDOW,
        })
        .collect();
    if draw_live_velocities(
        &mut plot.rgb,
        PLOT_SIZE,
        &plot.t,
        &rows,
        settings.plot_window_s,
        &impacts,
    )
    .is_err()
    {
        return;
    }
    if let Some(mut img) = images.get_mut(&plot.image)
        && let Some(data) = img.data.as_mut()
    {
        for (px, src) in data.chunks_exact_mut(4).zip(plot.rgb.chunks_exact(3)) {
            px[..3].copy_from_slice(src);
            px[3] = 255;
        }
    }
}
