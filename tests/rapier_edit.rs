//! Changing the plate and its contact in a running Rapier world (`src/rapier/edit.rs`): the next
//! contact uses the new values, and a bad value is refused with the world unchanged.
#![cfg(feature = "rapier")]

use impact_map::assets;
use impact_map::contact::HuntCrossley;
use impact_map::predictor::{self, Contact, PredictorData, PredictorSettings};
use impact_map::rapier::{ContactMode, ImpactReport, RapierError, RapierSettings, RapierWorld};
use nalgebra::{DVector, Unit, Vector3};

fn world() -> (impact_map::sim::Scenario, RapierWorld) {
    let sc = assets::embedded_scenario("panda_type01").unwrap();
    let mut w = RapierWorld::from_scenario(&sc, RapierSettings::default()).unwrap();
    w.set_recording(false);
    (sc, w)
}

fn first_report(w: &mut RapierWorld) -> ImpactReport {
    w.run(0.6).unwrap();
    w.reports().first().cloned().expect("one report")
}

/// μ changed before the impact: the report predicts with the new μ, and its prediction is the refined
/// map's at the report's own ante-impact state (so the monitor did not keep the scenario's 0.3).
#[test]
fn a_new_mu_is_used_by_the_next_prediction() {
    let (sc, mut w) = world();
    w.run(0.1).unwrap();
    w.set_friction(0.0).unwrap();
    let r = first_report(&mut w);
    assert_eq!(r.mu, 0.0);
    let mut data = PredictorData::new(&sc.robot).unwrap();
    let contact = Contact::end_effector(&sc.robot, Unit::new_normalize(Vector3::from(r.normal)));
    let p = predictor::predict(
        &sc.robot.model,
        &mut data,
        &DVector::from_vec(r.q.clone()),
        &DVector::from_vec(r.qdot_minus.clone()),
        &contact,
        &PredictorSettings::default(),
    )
    .unwrap();
    for (a, b) in p.qdot_plus.iter().zip(&r.predicted_qdot_plus.theta) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // the scenario's μ = 0.3 gives another prediction for the same impact
    let (_, mut w0) = world();
    let r0 = first_report(&mut w0);
    assert_eq!(r0.mu, 0.3);
    let d: f64 = r0
        .predicted_qdot_plus
        .theta
        .iter()
        .zip(&r.predicted_qdot_plus.theta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d > 1e-4, "mu 0.3 vs 0: largest difference {d} rad/s");
}

/// The plate lowered by 3 mm before the impact: the contact starts later, at the new height.
#[test]
fn a_moved_plate_is_hit_where_it_now_is() {
    let (sc, mut w) = world();
    let (_, mut w0) = world();
    let t0 = first_report(&mut w0).time;
    w.run(0.1).unwrap();
    let mut plate = sc.environment.plate.clone();
    plate.pose.translation.vector.z -= 0.003;
    w.set_plate(&plate).unwrap();
    let r = first_report(&mut w);
    assert!(
        r.time > t0 + 0.005,
        "contact at {} s, before {t0} s",
        r.time
    );
    let top = plate.pose.translation.vector.z + plate.half_extents.z;
    assert!(
        (r.contact_point[2] - top).abs() < 2e-3,
        "contact point z {} vs plate top {top}",
        r.contact_point[2]
    );
}

/// Switching to Hunt–Crossley at run time gives the same impact as a world built with it.
#[test]
fn switching_the_contact_law_equals_building_with_it() {
    let (sc, mut w) = world();
    w.run(0.1).unwrap();
    w.set_contact_law(ContactMode::HuntCrossley, &sc.environment.contact_law)
        .unwrap();
    let r = first_report(&mut w);
    let settings = RapierSettings {
        contact: ContactMode::HuntCrossley,
        ..Default::default()
    };
    let mut built = RapierWorld::from_scenario(&sc, settings).unwrap();
    let rb = first_report(&mut built);
    assert_eq!(r.time, rb.time);
    for (a, b) in r.simulated_qdot_plus.iter().zip(&rb.simulated_qdot_plus) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

/// A restitution set at run time goes into the prediction (eq (14) with e).
#[test]
fn a_new_restitution_is_used_by_the_next_prediction() {
    let (_, mut w0) = world();
    let r0 = first_report(&mut w0);
    let (_, mut w) = world();
    w.set_restitution(0.5).unwrap();
    let r = first_report(&mut w);
    // same ante-impact state (the plate is untouched until the contact), other prediction
    assert_eq!(r.qdot_minus, r0.qdot_minus);
    let dn = r.predicted_normal_impulse.theta / r0.predicted_normal_impulse.theta;
    assert!(
        (dn - 1.5).abs() < 1e-9,
        "impulse ratio {dn}, expected 1 + e"
    );
}

/// Bad values are refused by name and change nothing.
#[test]
fn bad_plate_values_are_refused_and_change_nothing() {
    let (sc, mut w) = world();
    let mut plate = sc.environment.plate.clone();
    plate.half_extents.y = 0.0;
    let e = w.set_plate(&plate).unwrap_err();
    assert!(matches!(
        e,
        RapierError::BadSetting {
            setting: "plate.half_extents.y",
            ..
        }
    ));
    plate.half_extents.y = 0.25;
    plate.pose.translation.vector.x = f64::NAN;
    assert!(w.set_plate(&plate).is_err());
    assert!(w.set_friction(-0.1).is_err());
    assert!(w.set_friction(f64::INFINITY).is_err());
    assert!(w.set_restitution(1.5).is_err());
    let law = HuntCrossley {
        exponent: 7.0,
        ..Default::default()
    };
    let msg = w
        .set_contact_law(ContactMode::HuntCrossley, &law)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("contact law"), "{msg}");
    assert_eq!(w.environment().plate, sc.environment.plate);
    assert_eq!(w.environment().friction.mu, 0.3);
    assert_eq!(w.settings().contact, ContactMode::Rapier);
    let (_, mut w0) = world();
    assert_eq!(first_report(&mut w), first_report(&mut w0));
}
