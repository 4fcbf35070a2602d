//! Cross-algorithm and physical-invariant tests of the rigid-body dynamics on the Panda and the planar
//! RRR robot.

mod common;

use common::Rng;
use impact_map::assets;
use impact_map::dynamics::{self, Data};
use nalgebra::{DMatrix, DVector, Vector3};

fn robots() -> Vec<impact_map::Robot> {
    vec![assets::panda().unwrap(), assets::planar_rrr().unwrap()]
}

#[test]
fn crba_equals_rnea_columns() {
    let mut rng = Rng(1);
    for robot in robots() {
        let model = &robot.model;
        let n = model.nv();
        let mut data = Data::new(model);
        for _ in 0..20 {
            let q = rng.q(model);
            let m = dynamics::crba(model, &mut data, &q).unwrap().clone();
            let zero = DVector::zeros(n);
            let g = dynamics::gravity_torques(model, &mut data, &q)
                .unwrap()
                .clone();
            for j in 0..n {
                let mut e = DVector::zeros(n);
                e[j] = 1.0;
                let col = dynamics::rnea(model, &mut data, &q, &zero, &e).unwrap() - &g;
                for i in 0..n {
                    assert!(
                        (col[i] - m[(i, j)]).abs() < 1e-10,
                        "{}: M[{i},{j}] = {} vs RNEA {}",
                        robot.name,
                        m[(i, j)],
                        col[i]
                    );
                }
            }
        }
    }
}

/// The kinematics' world inertia, `SpatialInertia::from_com_at_pose` (by columns padded to four
/// lanes), against `from_com` of the rotated barycentric inertia `R I Rᵀ` (full matrix products) for
/// every Panda body at random poses: the same `m`, `h` and `I_O` to rounding, and a symmetric `I_O`.
#[test]
fn world_inertia_in_one_pass_equals_from_com_of_the_rotated_inertia() {
    use impact_map::spatial::SpatialInertia;
    let mut rng = Rng(11);
    let robot = assets::panda().unwrap();
    for b in robot.model.bodies() {
        for _ in 0..20 {
            let axis = nalgebra::Unit::new_normalize(Vector3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0) + 0.1,
            ));
            let r = *nalgebra::Rotation3::from_axis_angle(&axis, rng.range(-3.0, 3.0)).matrix();
            let p = Vector3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(0.0, 1.0),
            );
            let fast = SpatialInertia::from_com_at_pose(b.mass, &b.com, &b.inertia, &r, &p);
            let reference = SpatialInertia::from_com(
                b.mass,
                &(r * b.com + p),
                &(r * b.inertia * r.transpose()),
            );
            assert_eq!(fast.mass, reference.mass);
            assert!((fast.h - reference.h).norm() < 1e-15);
            let scale = reference.i_o.norm();
            assert!(
                (fast.i_o - reference.i_o).norm() < 1e-14 * scale,
                "{}",
                b.mass
            );
            assert_eq!(fast.i_o, fast.i_o.transpose());
        }
    }
}

/// The placements-only pass gives the same body poses as the full forward kinematics.
#[test]
fn placements_only_kinematics_equals_the_full_pass() {
    let mut rng = Rng(3);
    for robot in robots() {
        let model = &robot.model;
        let (mut a, mut b) = (Data::new(model), Data::new(model));
        for _ in 0..20 {
            let q = rng.q(model);
            dynamics::forward_kinematics(model, &mut a, &q).unwrap();
            dynamics::forward_kinematics_placements(model, &mut b, &q).unwrap();
            assert_eq!(a.body_pose, b.body_pose);
        }
    }
}

/// `gravity_torques` (the weights at the centres of mass, no inertia tensors) against RNEA with
/// `q̇ = q̈ = 0`: the same operations on the terms that remain, so the same values (`==`, which lets a
/// zero's sign differ); and it leaves the poses and motion subspaces of the full pass.
#[test]
fn gravity_torques_equal_rnea_at_rest() {
    let mut rng = Rng(11);
    for robot in robots() {
        let model = &robot.model;
        let (mut a, mut b) = (Data::new(model), Data::new(model));
        let zero = DVector::zeros(model.nv());
        for _ in 0..50 {
            let q = rng.q(model);
            let want = dynamics::rnea(model, &mut a, &q, &zero, &zero)
                .unwrap()
                .clone();
            let got = dynamics::gravity_torques(model, &mut b, &q).unwrap();
            for j in 0..model.nv() {
                assert!(
                    got[j] == want[j],
                    "joint {j}: {} against {}",
                    got[j],
                    want[j]
                );
            }
            assert_eq!(a.body_pose, b.body_pose);
            assert_eq!(a.motion_subspace, b.motion_subspace);
        }
    }
}

/// ABA (O(n), no mass matrix) against CRBA + RNEA + Cholesky, at random states and torques.
#[test]
fn aba_equals_crba_cholesky_forward_dynamics() {
    let mut rng = Rng(7);
    let mut worst: f64 = 0.0;
    for robot in robots() {
        let model = &robot.model;
        let n = model.nv();
        let mut d1 = Data::new(model);
        let mut d2 = Data::new(model);
        for _ in 0..50 {
            let q = rng.q(model);
            let qd = DVector::from_fn(n, |_, _| 4.0 * rng.uniform() - 2.0);
            let tau = DVector::from_fn(n, |_, _| 40.0 * rng.uniform() - 20.0);
            let a = dynamics::forward_dynamics(model, &mut d1, &q, &qd, &tau)
                .unwrap()
                .clone();
            let b = dynamics::aba(model, &mut d2, &q, &qd, &tau).unwrap();
            let e = (&a - b).amax() / a.amax().max(1.0);
            worst = worst.max(e);
            assert!(e < 1e-10, "{}: ABA {b} vs CRBA {a}", robot.name);
        }
    }
    println!("ABA vs CRBA + Cholesky: largest relative difference {worst:.1e}");
}

#[test]
fn mass_matrix_symmetric_positive_definite() {
    let mut rng = Rng(2);
    for robot in robots() {
        let model = &robot.model;
        let mut data = Data::new(model);
        for _ in 0..200 {
            let q = rng.q(model);
            let m = dynamics::crba(model, &mut data, &q).unwrap().clone();
            assert!((&m - m.transpose()).abs().max() < 1e-14);
            let eig = m.clone().symmetric_eigen();
            assert!(
                eig.eigenvalues.min() > 0.0,
                "{}: M not PD at q = {q}",
                robot.name
            );
        }
    }
}

/// Central finite differences of forward kinematics of the contact frame: position (linear rows) and
/// orientation (angular rows, from R(q+h) R(q-h)ᵀ).
#[test]
fn jacobian_equals_finite_differences() {
    let mut rng = Rng(3);
    let h = 1e-6;
    for robot in robots() {
        let model = &robot.model;
        let n = model.nv();
        let mut data = Data::new(model);
        for frame in [
            robot.contact.frame,
            model
                .frame_index(&model.joints()[n / 2].child_link)
                .unwrap(),
        ] {
            for _ in 0..10 {
                let q = rng.q(model);
                dynamics::forward_kinematics(model, &mut data, &q).unwrap();
                let jac = dynamics::frame_jacobian(model, &mut data, frame).clone();
                for j in 0..n {
                    let mut qp = q.clone();
                    qp[j] += h;
                    let mut qm = q.clone();
                    qm[j] -= h;
                    dynamics::forward_kinematics(model, &mut data, &qp).unwrap();
                    let tp = dynamics::frame_pose(model, &data, frame);
                    dynamics::forward_kinematics(model, &mut data, &qm).unwrap();
                    let tm = dynamics::frame_pose(model, &data, frame);
                    let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                    // Ṙ = [ω]× R  =>  [ω]× = (R(q+h) − R(q−h)) / 2h · R(q)ᵀ
                    let r0 = dynamics::frame_pose(
                        model,
                        &{
                            dynamics::forward_kinematics(model, &mut data, &q).unwrap();
                            data.clone()
                        },
                        frame,
                    )
                    .rotation;
                    let w = (tp.rotation.matrix() - tm.rotation.matrix()) / (2.0 * h)
                        * r0.matrix().transpose();
                    let dr = Vector3::new(
                        w[(2, 1)] - w[(1, 2)],
                        w[(0, 2)] - w[(2, 0)],
                        w[(1, 0)] - w[(0, 1)],
                    ) * 0.5;
                    for r in 0..3 {
                        assert!(
                            (dp[r] - jac[(r, j)]).abs() < 1e-6,
                            "{}: linear J[{r},{j}] {} vs FD {}",
                            robot.name,
                            jac[(r, j)],
                            dp[r]
                        );
                        assert!(
                            (dr[r] - jac[(r + 3, j)]).abs() < 1e-6,
                            "{}: angular J[{r},{j}] {} vs FD {}",
                            robot.name,
                            jac[(r + 3, j)],
                            dr[r]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn panda_flange_at_published_position_for_q_zero() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    dynamics::forward_kinematics(model, &mut data, &DVector::zeros(7)).unwrap();
    let flange = dynamics::frame_pose(model, &data, model.frame_index("panda_link8").unwrap());
    assert!(
        (flange.translation.vector - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-12,
        "{}",
        flange.translation.vector
    );
    // flange z axis points down at q = 0
    assert!((flange.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
    // the contact point is the sphere tip, 2 r below the flange
    let tip = dynamics::frame_pose(model, &data, robot.contact.frame);
    assert!((tip.translation.vector - Vector3::new(0.088, 0.0, 0.926 - 0.06)).norm() < 1e-12);
}

#[test]
fn panda_total_mass_is_gaz_sum_plus_end_effector() {
    let robot = assets::panda().unwrap();
    let gaz = 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522;
    assert!((gaz - 16.062132_f64).abs() < 1e-9);
    let ee = 4.0 / 3.0 * std::f64::consts::PI * 0.03_f64.powi(3) * 2700.0;
    assert!(
        (robot.model.total_mass() - (gaz + ee)).abs() < 1e-5,
        "total {} vs {}",
        robot.model.total_mass(),
        gaz + ee
    );
}

#[test]
fn planar_rrr_matches_table_one() {
    let robot = assets::planar_rrr().unwrap();
    let masses: Vec<f64> = robot.model.bodies().iter().map(|b| b.mass).collect();
    assert_eq!(masses, vec![3.8755, 4.8138, 2.7481]);
    let bt = robot.actuators.b_theta();
    assert_eq!(bt.as_slice(), &[0.15, 0.1125, 0.05]);
    for a in &robot.actuators.joints {
        assert!((a.torque_gain - 3.0).abs() < 1e-12);
        assert!((a.derivative_gain() - 0.003).abs() < 1e-12);
    }
    // tip at l1 + l2 + l3 along x for q = 0
    let model = &robot.model;
    let mut data = Data::new(model);
    dynamics::forward_kinematics(model, &mut data, &DVector::zeros(3)).unwrap();
    let tip = dynamics::frame_pose(model, &data, robot.contact.frame)
        .translation
        .vector;
    assert!(
        (tip - Vector3::new(0.327 + 0.393 + 0.167, 0.0, 0.0)).norm() < 1e-12,
        "{tip}"
    );
    // positive q1 lifts the arm (counter-clockwise in x-z seen from -y)
    dynamics::forward_kinematics(model, &mut data, &DVector::from_vec(vec![0.1, 0.0, 0.0]))
        .unwrap();
    assert!(
        dynamics::frame_pose(model, &data, robot.contact.frame)
            .translation
            .z
            > 0.0
    );
}

#[test]
fn kinetic_energy_equals_quadratic_form() {
    let mut rng = Rng(4);
    for robot in robots() {
        let model = &robot.model;
        let mut data = Data::new(model);
        for _ in 0..20 {
            let q = rng.q(model);
            let qd = rng.vec(model.nv(), 2.0);
            let m = dynamics::crba(model, &mut data, &q).unwrap().clone();
            let t = dynamics::kinetic_energy(model, &mut data, &q, &qd).unwrap();
            assert!((t - 0.5 * qd.dot(&(&m * &qd))).abs() < 1e-12 * (1.0 + t));
        }
    }
}

#[test]
fn gravity_torque_is_gradient_of_potential() {
    let mut rng = Rng(5);
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    for _ in 0..10 {
        let q = rng.q(model);
        let g = dynamics::gravity_torques(model, &mut data, &q)
            .unwrap()
            .clone();
        for j in 0..7 {
            let h = 1e-6;
            let mut qp = q.clone();
            qp[j] += h;
            let mut qm = q.clone();
            qm[j] -= h;
            let dv = (dynamics::potential_energy(model, &mut data, &qp).unwrap()
                - dynamics::potential_energy(model, &mut data, &qm).unwrap())
                / (2.0 * h);
            assert!(
                (dv - g[j]).abs() < 1e-6,
                "joint {j}: dV/dq {dv} vs g {}",
                g[j]
            );
        }
    }
}

fn rk4_step(
    robot: &impact_map::Robot,
    data: &mut Data,
    q: &mut DVector<f64>,
    qd: &mut DVector<f64>,
    dt: f64,
) {
    let model = &robot.model;
    let tau = DVector::zeros(model.nv());
    let mut f = |q: &DVector<f64>, qd: &DVector<f64>| {
        dynamics::forward_dynamics(model, data, q, qd, &tau)
            .unwrap()
            .clone()
    };
    let a1 = f(q, qd);
    let (q2, v2) = (&*q + &*qd * (dt / 2.0), &*qd + &a1 * (dt / 2.0));
    let a2 = f(&q2, &v2);
    let (q3, v3) = (&*q + &v2 * (dt / 2.0), &*qd + &a2 * (dt / 2.0));
    let a3 = f(&q3, &v3);
    let (q4, v4) = (&*q + &v3 * dt, &*qd + &a3 * dt);
    let a4 = f(&q4, &v4);
    *q += (&*qd + &v2 * 2.0 + &v3 * 2.0 + &v4) * (dt / 6.0);
    *qd += (&a1 + &a2 * 2.0 + &a3 * 2.0 + &a4) * (dt / 6.0);
}

/// A free-swinging Panda under gravity (no torque) conserves T + V: RK4 at 1e-4 s for 1 s.
#[test]
fn free_swinging_panda_conserves_energy() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut q = DVector::from_vec(vec![0.3, 0.4, -0.2, -1.8, 0.3, 1.6, 0.5]);
    let mut qd = DVector::from_vec(vec![0.5, -0.3, 0.4, 0.2, -0.6, 0.8, 1.0]);
    let energy = |data: &mut Data, q: &DVector<f64>, qd: &DVector<f64>| {
        dynamics::kinetic_energy(model, data, q, qd).unwrap()
            + dynamics::potential_energy(model, data, q).unwrap()
    };
    let e0 = energy(&mut data, &q, &qd);
    let mut max_kinetic: f64 = 0.0;
    let mut max_drift: f64 = 0.0;
    for _ in 0..10_000 {
        rk4_step(&robot, &mut data, &mut q, &mut qd, 1e-4);
        max_drift = max_drift.max((energy(&mut data, &q, &qd) - e0).abs());
        max_kinetic = max_kinetic.max(dynamics::kinetic_energy(model, &mut data, &q, &qd).unwrap());
    }
    assert!(
        max_kinetic > 1.0,
        "the arm must actually swing (max T = {max_kinetic} J)"
    );
    assert!(
        max_drift / e0.abs() < 1e-6,
        "relative drift {} (|E0| = {e0} J)",
        max_drift / e0.abs()
    );
    // also small against the kinetic energy exchanged
    assert!(
        max_drift / max_kinetic < 1e-6,
        "drift {max_drift} J vs max kinetic {max_kinetic} J"
    );
}

#[test]
fn forward_dynamics_inverts_rnea() {
    let mut rng = Rng(6);
    for robot in robots() {
        let model = &robot.model;
        let mut data = Data::new(model);
        for _ in 0..20 {
            let q = rng.q(model);
            let qd = rng.vec(model.nv(), 1.0);
            let qdd = rng.vec(model.nv(), 5.0);
            let tau = dynamics::rnea(model, &mut data, &q, &qd, &qdd)
                .unwrap()
                .clone();
            let back = dynamics::forward_dynamics(model, &mut data, &q, &qd, &tau)
                .unwrap()
                .clone();
            assert!((back - &qdd).abs().max() < 1e-9);
        }
    }
}

#[test]
fn wrong_lengths_and_nan_are_errors() {
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    assert!(matches!(
        dynamics::crba(model, &mut data, &DVector::zeros(6)),
        Err(dynamics::InputError::Length {
            expected: 7,
            got: 6,
            ..
        })
    ));
    let mut q = DVector::zeros(7);
    q[3] = f64::NAN;
    assert!(matches!(
        dynamics::crba(model, &mut data, &q),
        Err(dynamics::InputError::NonFinite { index: 3, .. })
    ));
}

/// The unrolled factor checks the pivots' sign per column and their finiteness once, at the end
/// (one classification instead of one per column): an infinite or NaN entry anywhere in the lower
/// triangle, the part the factor reads, must still be refused, at every size (unrolled n ≤ 8 and
/// dynamic n > 8) and every position.
#[test]
fn cholesky_refuses_a_non_finite_entry_anywhere_in_the_lower_triangle() {
    use impact_map::dynamics::cholesky;
    for n in 1..=10 {
        let a = DMatrix::<f64>::identity(n, n) * 2.0 + DMatrix::from_element(n, n, 0.1);
        let mut ok = a.clone();
        assert!(cholesky::factor_in_place(&mut ok), "n = {n}");
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1e300] {
            for c in 0..n {
                for r in c..n {
                    let mut m = a.clone();
                    m[(r, c)] = bad;
                    m[(c, r)] = bad;
                    let accepted = cholesky::factor_in_place(&mut m);
                    // 1e300 on the diagonal keeps the matrix positive definite; off it, a pivot's sign
                    // refuses it
                    if !(bad == 1e300 && r == c) {
                        assert!(!accepted, "n = {n}, ({r}, {c}) = {bad}");
                    }
                }
            }
        }
        // huge but finite pivots are accepted (their sum would overflow; the square roots' does not)
        let mut huge = DMatrix::<f64>::identity(n, n) * 1e308;
        assert!(cholesky::factor_in_place(&mut huge), "n = {n}: diag(1e308)");
    }
}

#[test]
fn hand_written_cholesky_matches_nalgebra() {
    use impact_map::dynamics::cholesky;
    let mut rng = Rng(7);
    let robot = assets::panda().unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    for _ in 0..50 {
        let q = rng.q(model);
        let m = dynamics::crba(model, &mut data, &q).unwrap().clone();
        let b = rng.vec(7, 3.0);
        let mut l = m.clone();
        assert!(cholesky::factor_in_place(&mut l));
        let mut x = b.clone();
        cholesky::solve_in_place(&l, &mut x);
        let reference = m.clone().cholesky().unwrap().solve(&b);
        assert!((&x - &reference).abs().max() < 1e-12 * (1.0 + reference.abs().max()));
        assert!((&m * &x - &b).abs().max() < 1e-10);
    }
    let mut not_pd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    assert!(!cholesky::factor_in_place(&mut not_pd));
    // every size: the unrolled copies (n <= 8) and the dynamic loops (n > 8), on A = G Gᵀ + n·1
    for n in 1..=14 {
        let g = DMatrix::from_fn(n, n, |_, _| rng.range(-1.0, 1.0));
        let a = &g * g.transpose() + DMatrix::identity(n, n) * n as f64;
        let b = rng.vec(n, 3.0);
        let mut l = a.clone();
        assert!(cholesky::factor_in_place(&mut l), "n = {n}");
        let mut x = b.clone();
        cholesky::solve_in_place(&l, &mut x);
        let reference = a.clone().cholesky().unwrap().solve(&b);
        let err = (&x - &reference).abs().max();
        assert!(
            err < 1e-12 * (1.0 + reference.abs().max()),
            "n = {n}: {err:e}"
        );
        // the simulator's solve with the pivots' reciprocals: the same solution to rounding
        let mut inv = vec![0.0; n];
        cholesky::diagonal_reciprocals(&l, &mut inv);
        let mut y = b.clone();
        cholesky::solve_slice_with_reciprocals(&l, &inv, y.as_mut_slice());
        let err = (&y - &reference).abs().max();
        assert!(
            err < 1e-12 * (1.0 + reference.abs().max()),
            "reciprocals, n = {n}: {err:e}"
        );
        // the predictor's separate passes with the reciprocals: the same bits as the joint solve
        let mut z = b.clone();
        cholesky::forward_substitute_with_reciprocals(&l, &inv, z.as_mut_slice());
        cholesky::backward_substitute_with_reciprocals(&l, &inv, z.as_mut_slice());
        assert!(
            z.iter()
                .zip(y.iter())
                .all(|(z, y)| z.to_bits() == y.to_bits()),
            "separate passes, n = {n}"
        );
        // a matrix with a negative pivot at the last position is refused at every size
        let mut bad = DMatrix::<f64>::identity(n, n);
        bad[(n - 1, n - 1)] = -1.0;
        assert!(!cholesky::factor_in_place(&mut bad), "n = {n}");
    }
}
