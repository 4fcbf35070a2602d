//! The single-contact refined impact map, eqs (9)–(16), with the Coulomb-consistent tangential law.
//!
//! Steps (paper Sec. II-C): forward kinematics; the contact point `p` and its linear Jacobian `J`;
//! `J_N = nᵀ J`, `J_T = [t₁ t₂]ᵀ J`; `M_θ = M(q) + B` (B = 0, `B_ρ` or `B_θ`); `v⁻ = J q̇⁻`.
//! * `v_n⁻ = nᵀ v⁻ ≥ 0`: no impact, `q̇⁺ = q̇⁻`.
//! * `u_T = v_t⁻ / |v_t⁻|` (eq 11) if `μ > 0` and `|v_t⁻|` ≥ the threshold, else the friction term is
//!   dropped (`J̃_μ = J_N`).
//! * `y = M_θ⁻¹ J̃_μᵀ`, `δ = J_N y` (the Delassus term), `Λ_N = −(1 + e) v_n⁻ / δ` (eq 15),
//!   `q̇⁺ = q̇⁻ + y Λ_N` (eqs 13, 16), `Λ_T = −μ u_T Λ_N` (eq 10).
//!
//! [`FrictionLaw::Coulomb`]: if the sliding answer has `u_T · v_t⁺ < 0` (the friction impulse would have
//! reversed the slip, which sliding friction cannot do), solve the sticking case: the 3 × 3 Delassus
//! matrix `W = G M_θ⁻¹ Gᵀ`, `G = [n t₁ t₂]ᵀ J`, and `W Λ = (−(1 + e) v_n⁻, −v_t1⁻, −v_t2⁻)` (normal law,
//! zero tangential velocity). If `Λ_N > 0` and `|Λ_t| ≤ μ Λ_N` the answer is sticking; otherwise the
//! impulse lies on the cone and opposes the post-impact slip (`Λ_T = −μ Λ_N d`, `v_t⁺ = s d`, `s ≥ 0`),
//! found by a scan and bisection over the direction `d` (mode `SlidingRedirected`): never a
//! slip-reversing answer. With no ante-impact slip, the frictionless answer is checked the same way.

use super::two_body::{Partner, Struck};
use super::{
    BadContactPoint, Contact, ContactPoint, DELASSUS_RELATIVE_TOLERANCE, FrictionLaw, FrictionMode,
    ImpactPrediction, InertiaVariant, Outcome, PredictError, PredictorData, PredictorSettings,
    SINGULAR_INVERSE_MASS,
};
use crate::contact::sphere_centre_at;
use crate::dynamics::{
    InputError, check_vector, cholesky, crba::crba_after_kinematics, frame_point,
    kinematics::forward_kinematics_unchecked,
};
use crate::model::Model;
use multiversion::multiversion;
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Vector2, Vector3};

/// Predict the post-impact velocity at `(q, q̇⁻)` for one contact against a fixed surface,
/// eqs (9)–(16); the result is written into `data.prediction` and returned. Allocation-free.
#[multiversion(targets("x86_64+avx+avx2"))]
pub fn predict<'a>(
    model: &Model,
    data: &'a mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contact: &Contact,
    settings: &PredictorSettings,
) -> Result<&'a ImpactPrediction, PredictError> {
    predict_against(model, data, q, qdot_minus, contact, None, settings)
}

/// The single-contact map against a fixed surface (`object = None`) or against a free or kinematic
/// body (the two-body map of [`super::two_body`]). Inlined into its two callers, so that the fixed
/// surface's `None` folds the object's terms away (they cost [`predict`] 8 % when they were a
/// run-time branch).
#[inline(always)]
pub(crate) fn predict_against<'a>(
    model: &Model,
    data: &'a mut PredictorData,
    q: &DVector<f64>,
    qdot_minus: &DVector<f64>,
    contact: &Contact,
    object: Option<Struck<'_>>,
    settings: &PredictorSettings,
) -> Result<&'a ImpactPrediction, PredictError> {
    validate_settings(settings)?;
    check_vector(model, "q", q)?;
    check_vector(model, "qdot", qdot_minus)?;
    let n_vec = checked_normal(contact)?;
    let nv = model.nv();
    forward_kinematics_unchecked(model, &mut data.dynamics, q);
    let (body, p) = resolve_point(model, data, contact)?;
    let partner = match object {
        Some(o) => Some(Partner::of(o, &p)?),
        None => None,
    };
    crba_after_kinematics(model, &mut data.dynamics);

    let (t1, t2) = contact.tangent_basis();
    let out = &mut data.prediction;
    out.contact_point = p;
    // slice copies: nalgebra's element iterators cost several instructions per entry
    out.mass_matrix
        .as_mut_slice()
        .copy_from_slice(data.dynamics.mass_matrix.as_slice());
    add_motor_inertia(
        &mut out.mass_matrix,
        settings.inertia,
        &data.b_rho,
        &data.b_theta,
    );
    // the contact rows J_N = nᵀ J, J_T = [t₁ t₂]ᵀ J and v⁻ = J q̇⁻ from the point's linear Jacobian,
    // column j = S_j,lin + S_j,ang × p for the joints that support the body (zero for the others),
    // on the column-major slices; J itself is not stored
    let (jn, jt) = (
        out.jacobian_normal.as_mut_slice(),
        out.jacobian_tangential.as_mut_slice(),
    );
    jn.fill(0.0);
    jt.fill(0.0);
    let mut v = Vector3::zeros();
    // the supporting joints are `body`, its parent, …: a descending walk over 0..=body (parents
    // precede children) that skips the joints of other branches
    let mut support = Some(body);
    for (j, (((s, jn), jt), qd)) in data.dynamics.motion_subspace[..=body]
        .iter()
        .zip(jn.iter_mut())
        .zip(jt.chunks_exact_mut(2))
        .zip(qdot_minus.as_slice())
        .enumerate()
        .rev()
    {
        if support != Some(j) {
            continue;
        }
        let col = s.point_velocity(&p);
        *jn = n_vec.dot(&col);
        jt[0] = t1.dot(&col);
        jt[1] = t2.dot(&col);
        v += col * *qd;
        support = model.joints()[j].parent;
    }
    // the relative velocity: the robot's point against the object's
    if let Some(o) = &partner {
        v -= o.point_velocity();
    }
    out.contact_velocity_minus = v;
    let v_n = n_vec.dot(&v);
    let v_t = v - n_vec * v_n;

    // Cholesky M_θ = L Lᵀ into the reusable buffer (M_θ is SPD: M is, and B ≥ 0).
    data.chol
        .as_mut_slice()
        .copy_from_slice(out.mass_matrix.as_slice());
    if !cholesky::factor_in_place(&mut data.chol) {
        return Err(PredictError::NotPositiveDefinite);
    }
    // the solves multiply by the pivots' reciprocals: multiplications, not divisions, on their chains
    cholesky::diagonal_reciprocals(&data.chol, &mut data.chol_inv);

    // z₀ = L⁻¹ J_Nᵀ; the frictionless inverse effective mass J_N M⁻¹ J_Nᵀ = |z₀|² scales every
    // Delassus term.
    data.z
        .as_mut_slice()
        .copy_from_slice(out.jacobian_normal.as_slice());
    cholesky::forward_substitute_with_reciprocals(
        &data.chol,
        &data.chol_inv,
        data.z.as_mut_slice(),
    );
    // the object's share nᵀ W_o n of the frictionless Delassus term (zero against a fixed surface)
    let object_nn = partner.map_or(0.0, |o| n_vec.dot(&(o.w_o * n_vec)));
    let delassus0 = dot(data.z.as_slice(), data.z.as_slice()) + object_nn;

    if v_n >= 0.0 {
        out.outcome = Outcome::NoImpact;
        out.qdot_plus.copy_from(qdot_minus);
        out.impulse_normal = 0.0;
        out.impulse_tangential = Vector3::zeros();
        out.contact_velocity_plus = v;
        out.friction_mode = if settings.mu > 0.0 {
            FrictionMode::NoTangentialMotion
        } else {
            FrictionMode::Frictionless
        };
        out.u_t = Vector3::zeros();
        out.jacobian_tilde.copy_from(&out.jacobian_normal);
        out.delassus = delassus0;
        out.object = partner.map(|o| o.after(&Vector3::zeros()));
        return Ok(&data.prediction);
    }
    if delassus0 < SINGULAR_INVERSE_MASS {
        return Err(PredictError::SingularContact {
            value: delassus0,
            threshold: SINGULAR_INVERSE_MASS,
        });
    }

    let u_t = slip_direction(&v_t, settings);
    let sliding = u_t != Vector3::zeros();
    // J̃_μ = J_N − μ u_Tᵀ J_T, with u_T in tangent coordinates (u_T·t₁, u_T·t₂)
    let (u1, u2) = (u_t.dot(&t1), u_t.dot(&t2));
    for ((jtil, jn), jt) in out
        .jacobian_tilde
        .as_mut_slice()
        .iter_mut()
        .zip(out.jacobian_normal.as_slice())
        .zip(out.jacobian_tangential.as_slice().chunks_exact(2))
    {
        *jtil = jn - settings.mu * (u1 * jt[0] + u2 * jt[1]);
    }
    // y = M⁻¹ J̃ᵀ = L⁻ᵀ z̃ with z̃ = L⁻¹ J̃ᵀ; δ = J_N M⁻¹ J̃ᵀ = z₀ · z̃
    let delassus = if sliding {
        data.y
            .as_mut_slice()
            .copy_from_slice(out.jacobian_tilde.as_slice());
        cholesky::forward_substitute_with_reciprocals(
            &data.chol,
            &data.chol_inv,
            data.y.as_mut_slice(),
        );
        let object_share =
            partner.map_or(0.0, |o| n_vec.dot(&(o.w_o * (n_vec - u_t * settings.mu))));
        dot(data.z.as_slice(), data.y.as_slice()) + object_share
    } else {
        data.y.as_mut_slice().copy_from_slice(data.z.as_slice());
        delassus0
    };
    cholesky::backward_substitute_with_reciprocals(
        &data.chol,
        &data.chol_inv,
        data.y.as_mut_slice(),
    );
    if delassus < DELASSUS_RELATIVE_TOLERANCE * delassus0 {
        return Err(PredictError::FrictionFlipsDelassus {
            value: delassus,
            frictionless: delassus0,
            mu: settings.mu,
        });
    }
    // eq (15) with restitution, eq (13)
    let lambda_n = -(1.0 + settings.restitution) * v_n / delassus;
    out.outcome = Outcome::Impact;
    out.delassus = delassus;
    out.impulse_normal = lambda_n;
    out.impulse_tangential = -u_t * (settings.mu * lambda_n);
    out.u_t = u_t;
    out.friction_mode = friction_mode(settings, sliding);
    for ((qp, qm), y) in out
        .qdot_plus
        .as_mut_slice()
        .iter_mut()
        .zip(qdot_minus.as_slice())
        .zip(data.y.as_slice())
    {
        *qp = qm + y * lambda_n;
    }
    let impulse = n_vec * lambda_n + out.impulse_tangential;
    out.object = partner.map(|o| o.after(&impulse));
    out.contact_velocity_plus = contact_velocity(out, &n_vec, &t1, &t2);

    if settings.friction_law == FrictionLaw::Coulomb && settings.mu > 0.0 {
        let vt_plus = out.contact_velocity_plus - n_vec * n_vec.dot(&out.contact_velocity_plus);
        let reversed = if sliding {
            u_t.dot(&vt_plus) < 0.0
        } else {
            vt_plus.norm() >= settings.tangential_speed_threshold
        };
        if reversed {
            let w = contact_space(data, nv, partner.as_ref(), &[n_vec, t1, t2]);
            let ante = AnteContact {
                n: n_vec,
                t1,
                t2,
                v_n,
                v_t,
                partner,
            };
            if !try_sticking(data, &w, qdot_minus, &ante, settings) {
                let hint = if sliding { u_t } else { v_t };
                slide_against_post_impact_slip(data, &w, qdot_minus, &ante, hint, settings)?;
            }
        }
    }
    // an overflow (a huge q̇⁻ or model value) is an error naming the quantity, never NaN/inf
    let p = &data.prediction;
    let impulses = [
        p.impulse_normal,
        p.impulse_tangential.x,
        p.impulse_tangential.y,
        p.impulse_tangential.z,
    ];
    let object = p.object.map_or([0.0; 6], |o| {
        let (v, w) = (o.linear_velocity_plus, o.angular_velocity_plus);
        [v.x, v.y, v.z, w.x, w.y, w.z]
    });
    if !all_finite(p.qdot_plus.as_slice(), &impulses) || !all_finite(&object, &[]) {
        return Err(PredictError::Input(InputError::NonFiniteResult {
            what: "qdot_plus or the impulses",
        }));
    }
    Ok(&data.prediction)
}

/// Whether every value of `a` and `b` is finite, without a branch per value: `x · 0` is ±0 for a
/// finite `x` and NaN for ±∞ or NaN, and a sum of zeros is zero.
#[inline]
fn all_finite(a: &[f64], b: &[f64]) -> bool {
    let zeros = |s: &[f64]| s.iter().fold(0.0, |acc, x| acc + x * 0.0);
    zeros(a) + zeros(b) == 0.0
}

/// The contact point's velocity `J q̇⁺` [m/s, world frame] from the contact rows: `(n, t₁, t₂)` is an
/// orthonormal basis, so `J q̇ = n (J_N q̇) + t₁ (J_T1 q̇) + t₂ (J_T2 q̇)`; against an object, less
/// the object's point velocity after the impact (`out.object`, written before).
fn contact_velocity(
    out: &ImpactPrediction,
    n: &Vector3<f64>,
    t1: &Vector3<f64>,
    t2: &Vector3<f64>,
) -> Vector3<f64> {
    let (mut wn, mut w1, mut w2) = (0.0, 0.0, 0.0);
    for ((qd, jn), jt) in out
        .qdot_plus
        .as_slice()
        .iter()
        .zip(out.jacobian_normal.as_slice())
        .zip(out.jacobian_tangential.as_slice().chunks_exact(2))
    {
        wn += jn * qd;
        w1 += jt[0] * qd;
        w2 += jt[1] * qd;
    }
    let robot = n * wn + t1 * w1 + t2 * w2;
    match &out.object {
        Some(o) => robot - o.point_velocity_plus,
        None => robot,
    }
}

/// `a · b` of two slices of equal length.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The contact-space inverse inertia `W = G M_θ⁻¹ Gᵀ` (3 × 3, rows `n, t₁, t₂`) with `G = [J_N; J_T]`,
/// plus the object's `Bᵀ W_o B` (`B = [n t₁ t₂]`, `basis`) against an object, leaving
/// `Y₃ = M_θ⁻¹ Gᵀ` (n × 3) in `data.y3`; `data.chol` holds the factor of `M_θ`.
fn contact_space(
    data: &mut PredictorData,
    nv: usize,
    partner: Option<&Partner>,
    basis: &[Vector3<f64>; 3],
) -> Matrix3<f64> {
    let out = &data.prediction;
    for j in 0..nv {
        data.g3[(0, j)] = out.jacobian_normal[(0, j)];
        data.g3[(1, j)] = out.jacobian_tangential[(0, j)];
        data.g3[(2, j)] = out.jacobian_tangential[(1, j)];
    }
    data.y3.tr_copy_from(&data.g3);
    for c in 0..3 {
        // Y3 = M⁻¹ Gᵀ (n × 3), column by column
        let col = &mut data.y3.as_mut_slice()[c * nv..(c + 1) * nv];
        cholesky::forward_substitute_with_reciprocals(&data.chol, &data.chol_inv, col);
        cholesky::backward_substitute_with_reciprocals(&data.chol, &data.chol_inv, col);
    }
    let mut w = Matrix3::zeros();
    for r in 0..3 {
        for c in 0..3 {
            w[(r, c)] = (0..nv).map(|j| data.g3[(r, j)] * data.y3[(j, c)]).sum();
            if let Some(o) = partner {
                w[(r, c)] += basis[r].dot(&(o.w_o * basis[c]));
            }
        }
    }
    w
}

/// Write `q̇⁺ = q̇⁻ + Y₃ λ` for the contact impulse `λ = (Λ_N, Λ_t₁, Λ_t₂)` into the prediction.
fn apply_contact_impulse(
    data: &mut PredictorData,
    qdot_minus: &DVector<f64>,
    lambda: &Vector3<f64>,
    ante: &AnteContact,
) {
    let out = &mut data.prediction;
    for j in 0..qdot_minus.len() {
        out.qdot_plus[j] = qdot_minus[j]
            + data.y3[(j, 0)] * lambda[0]
            + data.y3[(j, 1)] * lambda[1]
            + data.y3[(j, 2)] * lambda[2];
    }
    out.impulse_normal = lambda[0];
    out.impulse_tangential = ante.t1 * lambda[1] + ante.t2 * lambda[2];
    let impulse = ante.n * lambda[0] + out.impulse_tangential;
    out.object = ante.partner.map(|o| o.after(&impulse));
    out.contact_velocity_plus = contact_velocity(out, &ante.n, &ante.t1, &ante.t2);
}

/// The ante-impact contact in its frame: normal `n`, tangent basis `(t₁, t₂)`, normal speed `v_n⁻` \[m/s\] and
/// tangential velocity `v_t⁻` (world frame, m/s).
#[derive(Clone, Copy, Debug)]
struct AnteContact {
    n: Vector3<f64>,
    t1: Vector3<f64>,
    t2: Vector3<f64>,
    v_n: f64,
    v_t: Vector3<f64>,
    /// The struck object (none against a fixed surface).
    partner: Option<Partner>,
}

/// Sticking solution of the Coulomb law (`v_t⁺ = 0`); replaces the prediction and returns `true` if its
/// impulse is inside the cone.
fn try_sticking(
    data: &mut PredictorData,
    w: &Matrix3<f64>,
    qdot_minus: &DVector<f64>,
    ante: &AnteContact,
    settings: &PredictorSettings,
) -> bool {
    let AnteContact {
        t1, t2, v_n, v_t, ..
    } = *ante;
    let rhs = Vector3::new(
        -(1.0 + settings.restitution) * v_n,
        -v_t.dot(&t1),
        -v_t.dot(&t2),
    );
    let Some(lambda) = w.lu().solve(&rhs) else {
        return false;
    };
    let (ln, lt) = (
        lambda[0],
        (lambda[1] * lambda[1] + lambda[2] * lambda[2]).sqrt(),
    );
    if !(ln > 0.0 && lt <= settings.mu * ln && lambda.iter().all(|x| x.is_finite())) {
        return false;
    }
    apply_contact_impulse(data, qdot_minus, &lambda, ante);
    let out = &mut data.prediction;
    out.friction_mode = FrictionMode::Sticking;
    out.u_t = Vector3::zeros();
    out.jacobian_tilde.copy_from(&out.jacobian_normal);
    out.delassus = w[(0, 0)];
    true
}

/// Directions scanned on the tangent circle by [`slide_against_post_impact_slip`] before bisection.
const SLIP_DIRECTION_SAMPLES: usize = 720;

/// The consistent sliding solution of the Coulomb law when neither the paper's sliding (it reverses
/// the slip) nor sticking (its impulse leaves the cone) is: the tangential impulse lies on the cone,
/// `Λ_T = −μ Λ_N d`, opposing the *post-impact* slip, `v_t⁺ = s d` with `s ≥ 0` (maximal dissipation).
/// In contact coordinates `w⁺ = w⁻ + W λ`, the normal row gives
/// `Λ_N(d) = −(1 + e) v_n / (W_nn − μ W_nt d)` and the tangential rows `v_t⁺(d)`; the unit direction
/// `d(φ)` is found by scanning `φ` and bisecting `v_t⁺ × d = 0` with `v_t⁺ · d ≥ 0`. Where several
/// directions qualify (strongly coupled contacts), the one nearest `hint` (the ante-impact slip) is
/// taken. The mode is [`FrictionMode::SlidingRedirected`].
fn slide_against_post_impact_slip(
    data: &mut PredictorData,
    w: &Matrix3<f64>,
    qdot_minus: &DVector<f64>,
    ante: &AnteContact,
    hint: Vector3<f64>,
    settings: &PredictorSettings,
) -> Result<(), PredictError> {
    let AnteContact {
        t1, t2, v_n, v_t, ..
    } = *ante;
    let mu = settings.mu;
    let wt_minus = Vector2::new(v_t.dot(&t1), v_t.dot(&t2));
    let w_tn = Vector2::new(w[(1, 0)], w[(2, 0)]);
    let w_nt = Vector2::new(w[(0, 1)], w[(0, 2)]);
    let w_tt = Matrix2::new(w[(1, 1)], w[(1, 2)], w[(2, 1)], w[(2, 2)]);
    let floor = DELASSUS_RELATIVE_TOLERANCE * w[(0, 0)];
    // Λ_N, v_t⁺ and d for the direction angle φ (None: no positive normal impulse)
    let at = |phi: f64| -> Option<(f64, Vector2<f64>, Vector2<f64>)> {
        let d = Vector2::new(phi.cos(), phi.sin());
        let denom = w[(0, 0)] - mu * w_nt.dot(&d);
        if denom <= floor || denom.is_nan() {
            return None;
        }
        let ln = -(1.0 + settings.restitution) * v_n / denom;
        if ln <= 0.0 || !ln.is_finite() {
            return None;
        }
        Some((ln, wt_minus + (w_tn - w_tt * d * mu) * ln, d))
    };
    let cross = |phi: f64| at(phi).map(|(_, wt, d)| wt.x * d.y - wt.y * d.x);
    let hint_t = Vector2::new(hint.dot(&t1), hint.dot(&t2));
    let step = std::f64::consts::TAU / SLIP_DIRECTION_SAMPLES as f64;
    let mut best: Option<(f64, f64)> = None; // (φ, −cos to the hint)
    for k in 0..SLIP_DIRECTION_SAMPLES {
        let (mut a, mut b) = (k as f64 * step, (k + 1) as f64 * step);
        let (Some(mut fa), Some(fb)) = (cross(a), cross(b)) else {
            continue;
        };
        if fa * fb > 0.0 {
            continue;
        }
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            let Some(fm) = cross(m) else { break };
            if fa * fm <= 0.0 {
                b = m;
            } else {
                a = m;
                fa = fm;
            }
        }
        let phi = 0.5 * (a + b);
        let Some((_, wt, d)) = at(phi) else { continue };
        if wt.dot(&d) < 0.0 {
            continue; // the slip would run along +Λ_T: not dissipative
        }
        let score = -d.dot(&hint_t);
        if best.is_none_or(|(_, s)| score < s) {
            best = Some((phi, score));
        }
    }
    let (phi, _) = best.ok_or(PredictError::NoConsistentFriction { mu })?;
    let (ln, _, d) = at(phi).ok_or(PredictError::NoConsistentFriction { mu })?;
    let lambda = Vector3::new(ln, -mu * ln * d.x, -mu * ln * d.y);
    apply_contact_impulse(data, qdot_minus, &lambda, ante);
    let out = &mut data.prediction;
    let nv = qdot_minus.len();
    for j in 0..nv {
        out.jacobian_tilde[(0, j)] = out.jacobian_normal[(0, j)]
            - mu * (d.x * out.jacobian_tangential[(0, j)] + d.y * out.jacobian_tangential[(1, j)]);
    }
    out.u_t = t1 * d.x + t2 * d.y;
    out.delassus = w[(0, 0)] - mu * w_nt.dot(&d);
    out.friction_mode = FrictionMode::SlidingRedirected;
    Ok(())
}

/// `u_T` of eq (11): the unit direction of the ante-impact tangential contact velocity `v_t`, or zero
/// when friction is off (`μ = 0`) or the slip is below the threshold (friction term dropped).
pub(crate) fn slip_direction(v_t: &Vector3<f64>, settings: &PredictorSettings) -> Vector3<f64> {
    let slip = v_t.norm();
    if settings.mu > 0.0 && slip >= settings.tangential_speed_threshold {
        v_t / slip
    } else {
        Vector3::zeros()
    }
}

/// The friction mode of an impact solved with the sliding law (`sliding`: `u_T` defined).
pub(crate) fn friction_mode(settings: &PredictorSettings, sliding: bool) -> FrictionMode {
    if settings.mu == 0.0 {
        FrictionMode::Frictionless
    } else if sliding {
        FrictionMode::Sliding
    } else {
        FrictionMode::NoTangentialMotion
    }
}

/// The contact normal, checked to be a finite unit vector.
pub(crate) fn checked_normal(contact: &Contact) -> Result<Vector3<f64>, PredictError> {
    let n = contact.normal.into_inner();
    if !n.iter().all(|x| x.is_finite()) || (n.norm() - 1.0).abs() > 1e-9 {
        return Err(PredictError::BadNormal {
            normal: [n.x, n.y, n.z],
        });
    }
    Ok(n)
}

/// `M_θ = M + B` for the chosen variant (B = 0, `B_ρ` or `B_θ`, diagonal), in place.
pub(crate) fn add_motor_inertia(
    m: &mut DMatrix<f64>,
    variant: InertiaVariant,
    b_rho: &DVector<f64>,
    b_theta: &DVector<f64>,
) {
    let added = match variant {
        InertiaVariant::Link => return,
        InertiaVariant::MotorRho => b_rho,
        InertiaVariant::MotorTheta => b_theta,
    };
    for i in 0..added.len() {
        m[(i, i)] += added[i];
    }
}

pub(crate) fn validate_settings(s: &PredictorSettings) -> Result<(), PredictError> {
    if !(s.mu.is_finite() && s.mu >= 0.0) {
        return Err(PredictError::BadSetting {
            setting: "mu",
            value: s.mu,
            expected: "must be finite and >= 0",
        });
    }
    if !(0.0..=1.0).contains(&s.restitution) {
        return Err(PredictError::BadSetting {
            setting: "restitution",
            value: s.restitution,
            expected: "must lie in [0, 1]",
        });
    }
    if !(s.tangential_speed_threshold.is_finite() && s.tangential_speed_threshold >= 0.0) {
        return Err(PredictError::BadSetting {
            setting: "tangential_speed_threshold",
            value: s.tangential_speed_threshold,
            expected: "must be finite and >= 0 (m/s)",
        });
    }
    Ok(())
}

/// World position of the contact point and the body carrying it (kinematics must be current).
pub(crate) fn resolve_point(
    model: &Model,
    data: &PredictorData,
    contact: &Contact,
) -> Result<(usize, Vector3<f64>), PredictError> {
    let frame_body = |f: usize| -> Result<usize, PredictError> {
        let fr = model.frames().get(f).ok_or(PredictError::BadContactPoint(
            BadContactPoint::FrameIndex {
                frame: f,
                frames: model.frames().len(),
            },
        ))?;
        fr.body.ok_or_else(|| {
            PredictError::BadContactPoint(BadContactPoint::FixedToBase {
                frame: fr.name.clone(),
            })
        })
    };
    match contact.point {
        ContactPoint::Frame(f) => {
            let b = frame_body(f)?;
            Ok((b, frame_point(model, &data.dynamics, f, &Vector3::zeros())))
        }
        ContactPoint::BodyPoint { body, point } => {
            if body >= model.nv() || !point.iter().all(|x| x.is_finite()) {
                return Err(PredictError::BadContactPoint(BadContactPoint::BodyPoint {
                    body,
                    bodies: model.nv(),
                    point: [point.x, point.y, point.z],
                }));
            }
            Ok((
                body,
                (data.dynamics.body_pose[body] * nalgebra::Point3::from(point)).coords,
            ))
        }
        ContactPoint::Sphere { frame, radius } => {
            if !(radius.is_finite() && radius >= 0.0) {
                return Err(PredictError::BadContactPoint(BadContactPoint::Radius(
                    radius,
                )));
            }
            let b = frame_body(frame)?;
            let centre = sphere_centre_at(model, &data.dynamics, frame, radius);
            Ok((b, centre - contact.normal.into_inner() * radius))
        }
    }
}
