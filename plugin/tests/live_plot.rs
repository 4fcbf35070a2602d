//! The HUD's live velocity plot (moved from the core with the plot itself: it is Bevy-only).
#![cfg(feature = "render")]

/// The HUD's live plot: draws the curves (each joint's colour appears), marks impacts, and refuses a
/// buffer of the wrong size instead of panicking.
#[test]
fn live_velocity_plot_draws_every_joint_and_checks_its_buffer() {
    use bevy_impact_map::render::{LiveImpact, draw_live_velocities};
    use impact_map::analysis::joint_color;
    let size = (400u32, 200u32);
    let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
    let t: Vec<f64> = (0..300).map(|i| i as f64 * 4e-3).collect();
    let rows: Vec<Vec<f64>> = t
        .iter()
        .map(|&ti| {
            (0..3)
                .map(|j| (j as f64 + 1.0) * (3.0 * ti).sin())
                .collect()
        })
        .collect();
    let views: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
    let gross = [0.5, -0.2, 0.1];
    let impacts = [LiveImpact {
        time: 0.6,
        gross: &gross,
        predicted: &gross,
        fit_window: 0.1,
    }];
    draw_live_velocities(&mut buf, size, &t, &views, 2.0, &impacts).unwrap();
    for j in 0..3 {
        let c = joint_color(j);
        let n = buf.chunks_exact(3).filter(|p| *p == c).count();
        assert!(n > 50, "joint {j}: {n} pixels of its colour");
    }
    let mut small = vec![0u8; 10];
    assert!(draw_live_velocities(&mut small, size, &t, &views, 2.0, &[]).is_err());
    assert!(draw_live_velocities(&mut buf, size, &t[..5], &views, 2.0, &[]).is_err());
    // no samples at all: an empty chart, no panic
    draw_live_velocities(&mut buf, size, &[], &[], 2.0, &[]).unwrap();
}
