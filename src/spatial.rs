//! Spatial vectors (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, ch. 2), all expressed in
//! world coordinates at the world origin ("absolute coordinates", Featherstone §2.9/§5.3).
//!
//! A motion vector is `(ω, v_O)`: angular velocity and the linear velocity of the body point that is
//! momentarily at the world origin, so a point `p` moves with `v_O + ω × p`. A force vector is
//! `(n_O, f)`: moment about the world origin and resultant force.

use nalgebra::{Matrix3, Vector3};

/// Spatial motion vector `(ω, v_O)` [rad/s, m/s] (or accelerations), world frame, reference point the
/// world origin.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Angular part ω.
    pub ang: Vector3<f64>,
    /// Linear part v_O (velocity of the body-fixed point at the world origin).
    pub lin: Vector3<f64>,
}

/// Spatial force vector `(n_O, f)` [N·m, N], world frame, moment about the world origin.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// Moment about the world origin.
    pub ang: Vector3<f64>,
    /// Resultant force.
    pub lin: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Self {
        Self::default()
    }
    /// `self + other * s`.
    #[inline]
    pub fn add_scaled(&self, other: &Motion, s: f64) -> Motion {
        Motion {
            ang: self.ang + other.ang * s,
            lin: self.lin + other.lin * s,
        }
    }
    /// Motion cross product `self ×ₘ m` (Featherstone eq 2.31).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }
    /// Force cross product `self ×* f` (Featherstone eq 2.32).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }
    /// Power pairing `m · f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
    /// Linear velocity of the body point at world position `p`: `v_O + ω × p`.
    #[inline]
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.lin + self.ang.cross(p)
    }
}

impl std::ops::AddAssign for Force {
    fn add_assign(&mut self, rhs: Force) {
        self.ang += rhs.ang;
        self.lin += rhs.lin;
    }
}

/// Spatial inertia of a rigid body in world coordinates about the world origin: mass `m` \[kg\], first
/// moment `h = m c` [kg·m] (c the centre of mass), rotational inertia `I_O` about the origin [kg·m²].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia {
    /// Mass \[kg\].
    pub mass: f64,
    /// First moment of mass `m c` [kg·m].
    pub h: Vector3<f64>,
    /// Rotational inertia about the reference point [kg·m²].
    pub i_o: Matrix3<f64>,
}

impl Default for SpatialInertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl SpatialInertia {
    /// The zero inertia.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            i_o: Matrix3::zeros(),
        }
    }

    /// A body of mass `m` with centre of mass `c` and barycentric inertia `i_com` (same axes), both in
    /// the frame in which the result is expressed. `I_O = I_c + m (|c|² 1 − c cᵀ)` (parallel axes).
    #[inline]
    pub fn from_com(mass: f64, c: &Vector3<f64>, i_com: &Matrix3<f64>) -> Self {
        let i_o = i_com + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * mass;
        Self {
            mass,
            h: c * mass,
            i_o,
        }
    }

    /// A body of mass `m` with centre of mass `com` and barycentric inertia `i_com` (symmetric) given in
    /// a frame at pose `(r, p)`: the result is [`SpatialInertia::from_com`] of the centre
    /// `c = r com + p` and the rotated inertia `r i_com rᵀ`, i.e. `I_O = r I_c rᵀ + m (|c|² 1 − c cᵀ)`,
    /// built on the six distinct entries in one pass (the kinematics' per-body world inertia).
    #[inline(always)]
    pub fn from_com_at_pose(
        mass: f64,
        com: &Vector3<f64>,
        i_com: &Matrix3<f64>,
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
    ) -> Self {
        let c = r * com + p;
        let h = c * mass;
        let a = r * i_com;
        let e = |i: usize, j: usize| {
            a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)] - h[i] * c[j]
        };
        let s = h.dot(&c);
        let (xx, yy, zz) = (e(0, 0) + s, e(1, 1) + s, e(2, 2) + s);
        let (xy, xz, yz) = (e(0, 1), e(0, 2), e(1, 2));
        Self {
            mass,
            h,
            i_o: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// Apply to a motion: momentum `(H_O, L) = (I_O ω + h × v_O, m v_O + ω × h)`
    /// (Featherstone eq 2.63 with the world origin as reference point).
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            ang: self.i_o * m.ang + self.h.cross(&m.lin),
            lin: m.lin * self.mass - self.h.cross(&m.ang),
        }
    }

    /// Sum of two inertias expressed about the same point in the same axes.
    #[inline]
    pub fn add(&mut self, other: &SpatialInertia) {
        self.mass += other.mass;
        self.h += other.h;
        self.i_o += other.i_o;
    }

    /// Centre of mass `h / m` (the origin for a massless inertia).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vector3::zeros()
        }
    }
}
