//! Predict the velocity jump of the embedded Panda hitting a horizontal plate with the refined impact
//! map (eq 16 of Rey Arias et al.), for the three inertia variants.
//!
//! Run: `cargo run --example predict`

use impact_map::assets;
use impact_map::predictor::{self, Contact, InertiaVariant, PredictorData, PredictorSettings};
use nalgebra::DVector;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The robot: link-side model (URDF) + actuators (B_rho, B_theta) + end-effector sphere.
    let robot = assets::panda()?;
    // Preallocated workspace: reuse it in a control loop, nothing is allocated per call.
    let mut data = PredictorData::new(&robot).unwrap();
    // The sphere against a horizontal plate (normal +z).
    let contact = Contact::end_effector_on_horizontal(&robot);

    // Ante-impact state: the sphere moves forward and down.
    let q = DVector::from_vec(vec![0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]);
    let qdot_minus = DVector::from_vec(vec![0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0]);

    println!("qdot-   [deg/s] {}", fmt(&qdot_minus));
    for inertia in InertiaVariant::ALL {
        // mu = 0.3: the friction coefficient the paper identified for aluminium on steel.
        let settings = PredictorSettings {
            inertia,
            mu: 0.3,
            ..Default::default()
        };
        let p = predictor::predict(
            &robot.model,
            &mut data,
            &q,
            &qdot_minus,
            &contact,
            &settings,
        )?;
        println!(
            "{:<6}  [deg/s] {}   impulse {:.4} N s, {}",
            inertia.name(),
            fmt(&p.qdot_plus),
            p.impulse_normal,
            p.friction_mode.name()
        );
    }
    Ok(())
}

fn fmt(v: &DVector<f64>) -> String {
    v.iter()
        .map(|x| format!("{:7.2}", x.to_degrees()))
        .collect::<Vec<_>>()
        .join(" ")
}
