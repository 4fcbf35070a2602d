//! The torque-controlled series-elastic joint, eqs (1)–(5): the torque loop reaches a constant command,
//! the motor responds with the apparent inertia `b_θ = b_ρ / (1 + k_T)`, and a link driven through the
//! joint accelerates as the rigid model (8) with `M + B_θ` predicts.

use impact_map::actuation::{
    ActuatorParams, ActuatorState, JointActuator, joint_stage, link_torque, motor_derivatives,
    torque_loop_update,
};
use nalgebra::DVector;

fn joint(loop_hz: f64, cutoff_hz: f64) -> ActuatorParams {
    ActuatorParams {
        joints: vec![JointActuator {
            joint: "j".into(),
            stiffness: 15e3,
            damping: 15.0,
            motor_inertia: 0.6,
            torque_gain: 3.0,
            apparent_inertia: 0.15,
            sensor_cutoff_hz: cutoff_hz,
            torque_loop_hz: loop_hz,
        }],
    }
}

/// One joint driving a link of inertia `link_inertia` (None: link clamped at q = 0), no gravity.
/// RK4 on (q, q̇, θ, θ̇, τ_m) with `substeps` steps per torque-loop period; returns samples (t, q, θ, τ_m).
fn simulate(
    p: &ActuatorParams,
    link_inertia: Option<f64>,
    u: f64,
    t_end: f64,
    substeps: usize,
) -> Vec<(f64, f64, f64, f64)> {
    let one = |x: f64| DVector::from_element(1, x);
    let mut s = ActuatorState::at_equilibrium(p, &one(0.0), &one(0.0), &one(0.0));
    let (mut q, mut qd) = (0.0, 0.0);
    let period = 1.0 / p.joints[0].torque_loop_hz;
    let dt = period / substeps as f64;
    let uv = one(u);
    let mut out = Vec::new();
    let mut t = 0.0;
    let (mut thdd, mut taumd, mut tj) = (one(0.0), one(0.0), one(0.0));
    let mut deriv = |y: [f64; 5], s: &ActuatorState| -> [f64; 5] {
        let mut st = s.clone();
        st.theta[0] = y[2];
        st.theta_dot[0] = y[3];
        st.tau_measured[0] = y[4];
        let (qv, qdv) = (one(y[0]), one(y[1]));
        motor_derivatives(p, &qv, &qdv, &st, &mut thdd, &mut taumd);
        link_torque(p, &qv, &qdv, &st, &mut tj);
        let qdd = link_inertia.map_or(0.0, |i| tj[0] / i);
        [y[1], qdd, y[3], thdd[0], taumd[0]]
    };
    while t < t_end {
        torque_loop_update(p, &one(q), &uv, &mut s);
        for _ in 0..substeps {
            let y = [q, qd, s.theta[0], s.theta_dot[0], s.tau_measured[0]];
            let add = |a: [f64; 5], b: [f64; 5], h: f64| {
                std::array::from_fn::<f64, 5, _>(|k| a[k] + b[k] * h)
            };
            let k1 = deriv(y, &s);
            let k2 = deriv(add(y, k1, dt / 2.0), &s);
            let k3 = deriv(add(y, k2, dt / 2.0), &s);
            let k4 = deriv(add(y, k3, dt), &s);
            let y = std::array::from_fn::<f64, 5, _>(|k| {
                y[k] + dt / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k])
            });
            q = y[0];
            qd = y[1];
            s.theta[0] = y[2];
            s.theta_dot[0] = y[3];
            s.tau_measured[0] = y[4];
            t += dt;
            out.push((t, q, s.theta[0], s.tau_measured[0]));
        }
    }
    out
}

#[test]
fn torque_loop_drives_measured_torque_to_the_command() {
    let p = joint(4000.0, 300.0);
    let r = simulate(&p, None, 10.0, 1.0, 10);
    let (_, _, theta, tau_m) = *r.last().unwrap();
    assert!((tau_m - 10.0).abs() < 1e-6, "tau_m = {tau_m}");
    assert!((15e3 * theta - 10.0).abs() < 1e-6);
}

/// Analytic step response of eq (5), `b θ̈ + d θ̇ + k θ = u` from rest (underdamped).
fn analytic(b: f64, t: f64, u: f64) -> f64 {
    let (k, d) = (15e3, 15.0);
    let wn = (k / b).sqrt();
    let z = d / (2.0 * (k * b).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    u / k
        * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin()))
}

fn rms_error(r: &[(f64, f64, f64, f64)], b: f64, u: f64, t_end: f64) -> f64 {
    let pts: Vec<f64> = r
        .iter()
        .filter(|x| x.0 <= t_end)
        .map(|x| x.2 - analytic(b, x.0, u))
        .collect();
    (pts.iter().map(|e| e * e).sum::<f64>() / pts.len() as f64).sqrt() / (u / 15e3)
}

#[test]
fn motor_responds_with_apparent_inertia_b_theta() {
    // a fast loop with a transparent sensor: eq (5) holds with b_θ = b_ρ / (1 + k_T) = 0.15
    let ideal = simulate(&joint(200_000.0, 20_000.0), None, 10.0, 0.04, 2);
    let e_theta = rms_error(&ideal, 0.15, 10.0, 0.04);
    let e_rho = rms_error(&ideal, 0.6, 10.0, 0.04);
    assert!(
        e_theta < 0.006, // measured 0.0019 (the book: 0.2 %)
        "ideal loop: rms error against the b_theta response {e_theta}"
    );
    assert!(e_rho > 0.5, "and far from the b_rho response ({e_rho})");
    // the real loop (4 kHz, 300 Hz sensor) still follows b_θ far better than b_ρ
    let real = simulate(&joint(4000.0, 300.0), None, 10.0, 0.04, 10);
    let (rt, rr) = (
        rms_error(&real, 0.15, 10.0, 0.04),
        rms_error(&real, 0.6, 10.0, 0.04),
    );
    println!(
        "rms error vs analytic: ideal loop b_theta {e_theta:.4}, b_rho {e_rho:.4}; 4 kHz/300 Hz loop b_theta {rt:.4}, b_rho {rr:.4}"
    );
    assert!(rt < 0.5 * rr, "4 kHz loop: b_theta {rt} vs b_rho {rr}");
}

/// A free link driven through the flexible joint accelerates on average as `(I_L + b_θ) q̈ = u`, the
/// rigid-joint model (8) with the apparent motor inertia.
#[test]
fn driven_link_accelerates_with_link_plus_apparent_inertia() {
    let (il, u, t) = (0.3, 2.0, 0.5);
    let r = simulate(&joint(4000.0, 300.0), Some(il), u, t, 10);
    let q = r.last().unwrap().1;
    let t_end = r.last().unwrap().0;
    let a = 2.0 * q / (t_end * t_end);
    let (a_theta, a_rho) = (u / (il + 0.15), u / (il + 0.6));
    println!(
        "mean acceleration {a:.4} rad/s^2; (I_L + b_theta): {a_theta:.4}, (I_L + b_rho): {a_rho:.4}"
    );
    assert!(
        (a - a_theta).abs() < 0.004 * a_theta, // measured 4.450 vs 4.444 (0.13 %)
        "a = {a}, expected {a_theta} (b_rho would give {a_rho})"
    );
}

/// The simulator's fused stage kernel gives the bits of the two reference functions it replaces, on
/// the Panda's seven actuators at scattered states.
#[test]
fn joint_stage_equals_link_torque_and_motor_derivatives_bit_for_bit() {
    let robot = impact_map::assets::embedded_robot("panda.toml").unwrap();
    let p = &robot.actuators;
    let n = p.joints.len();
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut draw = |scale: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        scale * ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    };
    for _ in 0..200 {
        let mut v = |s: f64| DVector::from_fn(n, |_, _| draw(s));
        let (q, qd) = (v(2.0), v(3.0));
        let st = ActuatorState {
            theta: v(2.0),
            theta_dot: v(3.0),
            tau_measured: v(50.0),
            tau_act: v(50.0),
        };
        let (mut thdd, mut tmd, mut tj) = (v(0.0), v(0.0), v(0.0));
        motor_derivatives(p, &q, &qd, &st, &mut thdd, &mut tmd);
        link_torque(p, &q, &qd, &st, &mut tj);
        let (mut tj2, mut thdd2, mut tmd2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        joint_stage(
            p,
            q.as_slice(),
            qd.as_slice(),
            st.theta.as_slice(),
            st.theta_dot.as_slice(),
            st.tau_measured.as_slice(),
            st.tau_act.as_slice(),
            &mut tj2,
            &mut thdd2,
            &mut tmd2,
        );
        for i in 0..n {
            assert_eq!(tj[i].to_bits(), tj2[i].to_bits(), "tau_J, joint {i}");
            assert_eq!(
                thdd[i].to_bits(),
                thdd2[i].to_bits(),
                "theta_ddot, joint {i}"
            );
            assert_eq!(tmd[i].to_bits(), tmd2[i].to_bits(), "tau_m_dot, joint {i}");
        }
    }
}
