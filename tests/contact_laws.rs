//! The contact laws: every branch of eq (6), continuity, no sticking force at separation, and the
//! regularised Coulomb force.

use impact_map::contact::{HuntCrossley, RegularizedCoulomb};
use nalgebra::Vector3;

#[test]
fn defaults_are_table_one() {
    let hc = HuntCrossley::default();
    assert_eq!(
        (hc.stiffness, hc.damping, hc.exponent),
        (3.2e9, 3.2e12, 1.5)
    );
    assert!(hc.validate().is_ok());
    assert!(
        HuntCrossley {
            stiffness: -1.0,
            ..hc
        }
        .validate()
        .is_err()
    );
}

#[test]
fn no_force_without_penetration() {
    let hc = HuntCrossley::default();
    for dd in [-1.0, 0.0, 1.0] {
        assert_eq!(hc.normal_force(-1e-6, dd), 0.0);
    }
}

#[test]
fn compression_branch() {
    let hc = HuntCrossley::default();
    let (d, dd) = (4e-6_f64, 0.05);
    let expect = 3.2e9 * d.powf(1.5) + 3.2e12 * d.powf(1.5) * dd;
    assert!((hc.normal_force(d, dd) - expect).abs() < 1e-12 * expect);
    // 4 µm at 0.05 m/s: k δ^1.5 = 25.6 N, damping 1280 N
    assert!((3.2e9 * d.powf(1.5) - 25.6).abs() < 1e-9);
}

#[test]
fn restitution_branch_and_no_sticking_at_separation() {
    let hc = HuntCrossley::default();
    let d = 4e-6_f64;
    for dd in [-1e-4, -1e-3, -0.01, -1.0, -10.0] {
        let f = hc.normal_force(d, dd);
        let expect = 3.2e9 * (3.2e12 / 3.2e9 * dd).exp() * d.powf(1.5);
        assert!((f - expect).abs() <= 1e-12 * expect.max(1e-300));
        assert!(f >= 0.0, "no pulling force at separation speed {dd}");
        // the classical Hunt–Crossley law would pull here (δ̇ < −k/d = −1e-3 m/s)
        let classical = 3.2e9 * d.powf(1.5) + 3.2e12 * d.powf(1.5) * dd;
        if dd < -1e-3 {
            assert!(classical < 0.0);
        }
    }
}

#[test]
fn continuous_at_zero_rate_and_zero_penetration() {
    let hc = HuntCrossley::default();
    let d = 1e-5;
    let (a, b) = (hc.normal_force(d, 1e-12), hc.normal_force(d, -1e-12));
    assert!((a - b).abs() < 1e-6 * a);
    assert!(hc.normal_force(1e-15, 0.1) < 1e-6);
}

#[test]
fn regularized_coulomb_opposes_slip_and_saturates() {
    let f = RegularizedCoulomb {
        mu: 0.3,
        slip_velocity: 1e-3,
    };
    let v = Vector3::new(0.1, -0.05, 0.0);
    let ft = f.force(100.0, &v);
    assert!(ft.dot(&v) < 0.0);
    assert!(
        (ft.norm() - 30.0).abs() < 30.0 * 1e-3,
        "|f_t| = {}",
        ft.norm()
    );
    assert_eq!(f.force(100.0, &Vector3::zeros()), Vector3::zeros());
    assert_eq!(f.force(0.0, &v), Vector3::zeros());
    assert_eq!(
        RegularizedCoulomb::default().force(100.0, &v),
        Vector3::zeros()
    );
    // linear below the slip scale
    let small = f.force(100.0, &Vector3::new(1e-6, 0.0, 0.0));
    assert!((small.x + 30.0 * 1e-3).abs() < 1e-6);
}

/// Regression (issue 14, class 14): `exponent = 1e308` passed the check (finite, ≥ 1), made `δ^η` underflow
/// to 0 N and let the sphere pass through the plate; the exponent must lie in [1, 3].
#[test]
fn contact_exponent_of_1e308_is_refused() {
    let law = HuntCrossley {
        exponent: 1e308,
        ..HuntCrossley::default()
    };
    let e = law.validate().unwrap_err();
    assert!(e.to_string().contains("exponent"), "{e}");
    for ok in [1.0, 1.5, 3.0] {
        assert!(
            HuntCrossley {
                exponent: ok,
                ..HuntCrossley::default()
            }
            .validate()
            .is_ok()
        );
    }
    let text = impact_map::assets::embedded("scenarios/planar_rrr_30deg.toml")
        .unwrap()
        .replace(
            "[controller]",
            "[contact]\nexponent = 1e308\n\n[controller]",
        );
    let err =
        impact_map::sim::Scenario::from_toml_str(&text, std::path::Path::new("s.toml"), |_| {
            impact_map::assets::planar_rrr()
        })
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("s.toml") && err.contains("exponent"),
        "{err}"
    );
}

/// `force_and_derivatives` (the implicit Rapier coupling's linearisation) against eq (6) and its central
/// differences, on both branches, and zeros out of contact.
#[test]
fn hunt_crossley_derivatives_match_central_differences() {
    let law = HuntCrossley::default();
    assert_eq!(law.force_and_derivatives(-1e-6, 0.1), (0.0, 0.0, 0.0));
    assert_eq!(law.force_and_derivatives(0.0, 0.1), (0.0, 0.0, 0.0));
    for delta in [1e-7, 2e-6, 3e-5] {
        for rate in [-0.02, -1e-4, 1e-4, 0.03] {
            let (f, k, c) = law.force_and_derivatives(delta, rate);
            assert_eq!(f, law.normal_force(delta, rate));
            let (ed, er) = (delta * 1e-6, rate.abs() * 1e-6);
            let k_fd = (law.normal_force(delta + ed, rate) - law.normal_force(delta - ed, rate))
                / (2.0 * ed);
            let c_fd = (law.normal_force(delta, rate + er) - law.normal_force(delta, rate - er))
                / (2.0 * er);
            assert!(
                (k - k_fd).abs() < 1e-6 * k.abs(),
                "{delta} {rate}: {k} vs {k_fd}"
            );
            assert!(
                (c - c_fd).abs() < 1e-6 * c.abs(),
                "{delta} {rate}: {c} vs {c_fd}"
            );
            assert!(k >= 0.0 && c >= 0.0);
        }
    }
}
