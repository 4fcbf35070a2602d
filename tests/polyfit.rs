//! The ground-truth polynomial fit (Sec. IV): exact on cubics, robust to a decaying oscillation.

use impact_map::analysis::{FitError, fit_polynomial};

#[test]
fn recovers_a_cubic_and_its_derivative_exactly() {
    let t: Vec<f64> = (0..101).map(|k| 12.3 + k as f64 * 1e-3).collect();
    let f = |t: f64| 0.4 + 0.3 * (t - 12.3) - 2.0 * (t - 12.3).powi(2) + 5.0 * (t - 12.3).powi(3);
    let y: Vec<f64> = t.iter().map(|&t| f(t)).collect();
    let fit = fit_polynomial(&t, &y, 3).unwrap();
    assert!(
        (fit.derivative(12.3) - 0.3).abs() < 1e-9,
        "{}",
        fit.derivative(12.3)
    );
    assert!((fit.value(12.35) - f(12.35)).abs() < 1e-12);
    assert!(fit.rms_residual < 1e-12);
}

/// A post-impact position: gross motion (velocity 0.4 rad/s) plus a 40 Hz oscillation decaying with
/// 15 ms time constant, sampled at 1 kHz over 100 ms. The fitted velocity at impact stays within 0.05
/// rad/s of the gross velocity: the oscillation's velocity amplitude is 2π·40·1e-3 = 0.25 rad/s.
#[test]
fn filters_a_decaying_oscillation() {
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 1e-3).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            0.4 * t - 0.5 * t * t
                + 1e-3 * (-t / 0.015).exp() * (2.0 * std::f64::consts::PI * 40.0 * t).sin()
        })
        .collect();
    let fit = fit_polynomial(&t, &y, 3).unwrap();
    assert!(
        (fit.derivative(0.0) - 0.4).abs() < 0.05,
        "fitted {}",
        fit.derivative(0.0)
    );
}

#[test]
fn bad_samples_are_errors() {
    assert!(matches!(
        fit_polynomial(&[0.0, 1.0], &[0.0, 1.0], 3),
        Err(FitError::TooFewSamples { .. })
    ));
    assert!(matches!(
        fit_polynomial(&[0.0, 1.0, 2.0, f64::NAN], &[0.0; 4], 3),
        Err(FitError::BadSamples)
    ));
    assert!(matches!(
        fit_polynomial(&[1.0; 5], &[0.0; 5], 3),
        Err(FitError::BadSamples)
    ));
    assert!(matches!(
        fit_polynomial(&[0.0, 0.0, 1.0, 1.0, 1.0], &[0.0; 5], 3),
        Err(FitError::RankDeficient)
    ));
}
