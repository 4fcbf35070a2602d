//! Several simultaneous contacts (the paper's stated future work), as a linear complementarity problem.
//!
//! For contacts `k = 1..m` with normal rows `J_N,k` and (paper-style sliding friction, eq 10, per
//! contact) `J̃_k = J_N,k − μ u_T,kᵀ J_T,k`, the impulses `Λ ∈ ℝᵐ` give `q̇⁺ = q̇⁻ + M_θ⁻¹ J̃ᵀ Λ` (eq 13
//! stacked). With `A = J_N M_θ⁻¹ J̃ᵀ` (the m × m Delassus matrix) and `b_k = (1 + e) J_N,k q̇⁻` for an
//! approaching contact (`J_N,k q̇⁻ < 0`), `b_k = J_N,k q̇⁻` otherwise, each contact satisfies
//! `Λ_k ≥ 0`, `w_k = (A Λ + b)_k ≥ 0`, `Λ_k w_k = 0`: a contact that would have to pull is released
//! (`Λ_k = 0`, separating), an active one obeys the restitution law `J_N,k q̇⁺ = −e J_N,k q̇⁻`. The LCP is
//! solved exactly by enumerating active sets in order of size (unique for the frictionless, symmetric
//! positive definite `A`); with one contact the answer is the single-contact map of [`predict`](super::predict)
//! computed the same way. Allocates (small m × m systems).

use super::impact_map::{
    add_motor_inertia, checked_normal, friction_mode, resolve_point, slip_direction,
    validate_settings,
};
use super::two_body::{ContactObject, ObjectImpact, Partner};
use super::{
    Contact, DELASSUS_RELATIVE_TOLERANCE, FrictionLaw, FrictionMode, Outcome, PredictError,
    PredictorData, PredictorSettings, SINGULAR_INVERSE_MASS,
};
use crate::dynamics::{
    check_vector, crba::crba_after_kinematics, kinematics::forward_kinematics_unchecked,
    point_jacobian,
};
use crate::model::Model;
use nalgebra::{DMatrix, DVector, Vector3};

/// Largest number of simultaneous contacts (2¹² active sets).
pub const MAX_CONTACTS: usize = 12;

/// Result of [`predict_multi`].
#[derive(Clone, Debug, PartialEq)]
pub struct MultiContactPrediction {
    /// Impact (some impulse) or not.
    pub outcome: Outcome,
    /// Post-impact joint velocity [rad/s].
    pub qdot_plus: DVector<f64>,
    /// Normal impulse per contact [N·s] (0 for released contacts).
    pub impulses_normal: Vec<f64>,
    /// Tangential impulse per contact, world frame [N·s].
    pub impulses_tangential: Vec<Vector3<f64>>,
    /// Whether each contact carries an impulse.
    pub active: Vec<bool>,
    /// Contact points, world frame \[m\].
    pub contact_points: Vec<Vector3<f64>>,
    /// Contact-point velocities before, world frame [m/s] (relative to the struck object's point).
    pub contact_velocities_minus: Vec<Vector3<f64>>,
    /// Contact-point velocities after, world frame [m/s] (relative, as before).
    pub contact_velocities_plus: Vec<Vector3<f64>>,
    /// Tangential law per contact.
    pub friction_modes: Vec<FrictionMode>,
    /// Each struck object's twist after the impact, in the order given (empty without objects);
    /// `point_velocity_*` hold its centre-of-mass velocity here.
    pub objects: Vec<ObjectImpact>,
}

/// Predict the post-impact velocity for several simultaneous contacts (same `μ`, `e`, inertia variant
/// for all; friction per contact as in eq (10); [`FrictionLaw::PaperSliding`] only).
pub fn predict_multi(
    model: &Model,
    data: &mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contacts: &[Contact],
    settings: &PredictorSettings,
) -> Result<MultiContactPrediction, PredictError> {
    predict_multi_with_objects(model, data, q, qdot_minus, contacts, &[], &[], settings)
}

/// [`predict_multi`] where contacts may touch free or kinematic objects (the two-body map of
/// [`two_body`](super::two_body), stacked): `struck[k]` is the index into `objects` of the body that
/// contact `k` touches, or `None` for a fixed surface (`struck` empty: every contact is on a fixed
/// surface). Contacts on the same object couple through it: the Delassus matrix gains
/// `n_kᵀ (m⁻¹ 𝟙₃ − [r_k]× I_c⁻¹ [r_l]×) (n_l − μ u_T,l)` for contacts `k`, `l` on one object, with
/// `r_k` the lever from its centre of mass; the normal velocities are relative. Each object's twist
/// after is in [`MultiContactPrediction::objects`].
#[allow(clippy::too_many_arguments)]
pub fn predict_multi_with_objects(
    model: &Model,
    data: &mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contacts: &[Contact],
    objects: &[ContactObject],
    struck: &[Option<usize>],
    settings: &PredictorSettings,
) -> Result<MultiContactPrediction, PredictError> {
    validate_settings(settings)?;
    if !struck.is_empty() && struck.len() != contacts.len() {
        return Err(PredictError::Unsupported(
            "multi-contact: give one struck-object entry per contact (or none)",
        ));
    }
    if let Some(k) = struck
        .iter()
        .position(|o| o.is_some_and(|o| o >= objects.len()))
    {
        return Err(PredictError::BadObject {
            field: "index",
            problem: format!(
                "contact {k} names object {:?}, but {} objects are given",
                struck[k],
                objects.len()
            ),
        });
    }
    let object_of = |k: usize| struck.get(k).copied().flatten();
    if settings.friction_law == FrictionLaw::Coulomb && settings.mu > 0.0 {
        return Err(PredictError::Unsupported(
            "the Coulomb friction law with several contacts (use the paper's sliding law)",
        ));
    }
    if contacts.len() > MAX_CONTACTS {
        return Err(PredictError::TooManyContacts {
            got: contacts.len(),
            max: MAX_CONTACTS,
        });
    }
    check_vector(model, "q", q)?;
    check_vector(model, "qdot", qdot_minus)?;
    let nv = model.nv();
    let m = contacts.len();
    forward_kinematics_unchecked(model, &mut data.dynamics, q);
    crba_after_kinematics(model, &mut data.dynamics);
    let mut mass = data.dynamics.mass_matrix.clone();
    add_motor_inertia(&mut mass, settings.inertia, &data.b_rho, &data.b_theta);
    let chol = nalgebra::Cholesky::new(mass).ok_or(PredictError::NotPositiveDefinite)?;

    let mut jn = DMatrix::zeros(m, nv);
    let mut jtilde = DMatrix::zeros(m, nv);
    let mut jacs = Vec::with_capacity(m);
    let mut points = Vec::with_capacity(m);
    let mut v_minus = Vec::with_capacity(m);
    let mut modes = Vec::with_capacity(m);
    let mut u_ts = Vec::with_capacity(m);
    let mut partners = Vec::with_capacity(m);
    let mut normals = Vec::with_capacity(m);
    for (k, c) in contacts.iter().enumerate() {
        let n = checked_normal(c)?;
        let (body, p) = resolve_point(model, data, c)?;
        let mut jac = DMatrix::zeros(6, nv);
        point_jacobian(model, &data.dynamics, Some(body), &p, &mut jac);
        let jl = jac.rows(0, 3).into_owned();
        let v = &jl * qdot_minus;
        let partner = match object_of(k) {
            Some(o) => Some(Partner::new(&objects[o], &p)?),
            None => None,
        };
        // relative velocity: the robot's point less the object's
        let v = Vector3::new(v[0], v[1], v[2])
            - partner.map_or(Vector3::zeros(), |o| o.point_velocity());
        let v_t = v - n * n.dot(&v);
        let u_t = slip_direction(&v_t, settings);
        let (t1, t2) = c.tangent_basis();
        let (u1, u2) = (u_t.dot(&t1), u_t.dot(&t2));
        for j in 0..nv {
            let col = Vector3::new(jl[(0, j)], jl[(1, j)], jl[(2, j)]);
            jn[(k, j)] = n.dot(&col);
            jtilde[(k, j)] = jn[(k, j)] - settings.mu * (u1 * t1.dot(&col) + u2 * t2.dot(&col));
        }
        modes.push(friction_mode(settings, u_t != Vector3::zeros()));
        u_ts.push(u_t);
        jacs.push(jl);
        points.push(p);
        v_minus.push(v);
        partners.push(partner);
        normals.push(n);
    }
    // the friction-modified direction of each contact's impulse, d_l = n_l − μ u_T,l (world)
    let dirs: Vec<Vector3<f64>> = (0..m).map(|l| normals[l] - u_ts[l] * settings.mu).collect();
    // the objects' share of the Delassus matrix: n_kᵀ J_o,k M_o⁻¹ J_o,lᵀ d for contacts on one object
    let coupling = |k: usize, l: usize, d: &Vector3<f64>| -> f64 {
        match (object_of(k), object_of(l), &partners[k], &partners[l]) {
            (Some(a), Some(b), Some(pk), Some(pl)) if a == b => {
                normals[k].dot(&pk.cross_inverse_inertia(pl, d))
            }
            _ => 0.0,
        }
    };
    // Y = M⁻¹ J̃ᵀ (nv × m), A = J_N Y, b
    let mut y = jtilde.transpose();
    chol.solve_mut(&mut y);
    let mut y0 = jn.transpose();
    chol.solve_mut(&mut y0);
    let mut a = DMatrix::zeros(m, m);
    let mut b = DVector::zeros(m);
    for k in 0..m {
        let vn = normals[k].dot(&v_minus[k]);
        b[k] = if vn < 0.0 {
            (1.0 + settings.restitution) * vn
        } else {
            vn
        };
        for l in 0..m {
            a[(k, l)] =
                (0..nv).map(|j| jn[(k, j)] * y[(j, l)]).sum::<f64>() + coupling(k, l, &dirs[l]);
        }
        let d0: f64 =
            (0..nv).map(|j| jn[(k, j)] * y0[(j, k)]).sum::<f64>() + coupling(k, k, &normals[k]);
        if vn < 0.0 && d0 < SINGULAR_INVERSE_MASS {
            return Err(PredictError::SingularContact {
                value: d0,
                threshold: SINGULAR_INVERSE_MASS,
            });
        }
        if vn < 0.0 && a[(k, k)] < DELASSUS_RELATIVE_TOLERANCE * d0 {
            return Err(PredictError::FrictionFlipsDelassus {
                value: a[(k, k)],
                frictionless: d0,
                mu: settings.mu,
            });
        }
    }
    let lambda = solve_lcp(&a, &b).ok_or(PredictError::NoComplementarySolution { contacts: m })?;
    let qdot_plus = qdot_minus + &y * &lambda;
    // each object takes minus the impulses of its contacts, at their points
    let mut objects_plus: Vec<ObjectImpact> = Vec::with_capacity(objects.len());
    for (o, obj) in objects.iter().enumerate() {
        let mut v = obj.linear_velocity;
        let mut w = obj.angular_velocity;
        for k in (0..m).filter(|&k| object_of(k) == Some(o)) {
            let pk = partners[k].as_ref().expect("a partner per struck contact");
            let (dv, dw) = pk.twist_change(&(dirs[k] * lambda[k]));
            v += dv;
            w += dw;
        }
        objects_plus.push(ObjectImpact {
            linear_velocity_plus: v,
            angular_velocity_plus: w,
            point_velocity_minus: obj.linear_velocity,
            point_velocity_plus: v,
        });
    }
    let mut v_plus = Vec::with_capacity(m);
    for (k, jl) in jacs.iter().enumerate() {
        let v = jl * &qdot_plus;
        let obj = object_of(k).map_or(Vector3::zeros(), |o| {
            let r = points[k] - objects[o].com;
            objects_plus[o].linear_velocity_plus + objects_plus[o].angular_velocity_plus.cross(&r)
        });
        v_plus.push(Vector3::new(v[0], v[1], v[2]) - obj);
    }
    let active: Vec<bool> = lambda.iter().map(|&l| l > 0.0).collect();
    Ok(MultiContactPrediction {
        outcome: if active.iter().any(|&x| x) {
            Outcome::Impact
        } else {
            Outcome::NoImpact
        },
        qdot_plus,
        impulses_tangential: (0..m)
            .map(|k| -u_ts[k] * (settings.mu * lambda[k]))
            .collect(),
        impulses_normal: lambda.iter().copied().collect(),
        active,
        contact_points: points,
        contact_velocities_minus: v_minus,
        contact_velocities_plus: v_plus,
        friction_modes: modes,
        objects: objects_plus,
    })
}

/// Solve `w = A Λ + b, Λ ≥ 0, w ≥ 0, Λᵀ w = 0` by enumerating active sets, smallest first.
fn solve_lcp(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let m = b.len();
    let scale = a.abs().max().max(f64::MIN_POSITIVE);
    let bscale = b.abs().max().max(f64::MIN_POSITIVE);
    let tol = 1e-12;
    let mut sets: Vec<u32> = (0..(1u32 << m)).collect();
    sets.sort_by_key(|s| (s.count_ones(), *s));
    for set in sets {
        let idx: Vec<usize> = (0..m).filter(|&k| set & (1 << k) != 0).collect();
        let mut lambda = DVector::zeros(m);
        if idx.len() == 1 {
            // the single-contact formula, computed exactly as in `predict`
            let k = idx[0];
            lambda[k] = -b[k] / a[(k, k)];
        } else if !idx.is_empty() {
            let s = idx.len();
            let sub = DMatrix::from_fn(s, s, |r, c| a[(idx[r], idx[c])]);
            let rhs = DVector::from_fn(s, |r, _| -b[idx[r]]);
            let Some(sol) = sub.lu().solve(&rhs) else {
                continue;
            };
            for (r, &k) in idx.iter().enumerate() {
                lambda[k] = sol[r];
            }
        }
        if lambda
            .iter()
            .any(|l| !l.is_finite() || *l < -tol * bscale / scale)
        {
            continue;
        }
        let w = a * &lambda + b;
        if (0..m).all(|k| set & (1 << k) != 0 || w[k] >= -tol * bscale) {
            lambda.iter_mut().for_each(|l| *l = l.max(0.0));
            return Some(lambda);
        }
    }
    None
}
