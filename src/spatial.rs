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
    /// built by columns padded to four lanes, its lower triangle mirrored (the kinematics' per-body world
    /// inertia).
    #[inline(always)]
    pub fn from_com_at_pose(
        mass: f64,
        com: &Vector3<f64>,
        i_com: &Matrix3<f64>,
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
    ) -> Self {
        // by columns padded to four lanes (the AVX2 copies run each column operation as one
        // instruction; the lanes are independent, so the baseline copies give the same bits)
        let col = |k: usize| [r[(0, k)], r[(1, k)], r[(2, k)], 0.0];
        let rc = [col(0), col(1), col(2)];
        // a = R I_c (column k: Σ_m R_m I_mk), then R I_c Rᵀ (column j: Σ_k a_k R_jk)
        let lin = |v: [f64; 3], cols: &[[f64; 4]; 3]| -> [f64; 4] {
            std::array::from_fn(|l| cols[0][l] * v[0] + cols[1][l] * v[1] + cols[2][l] * v[2])
        };
        let a = [
            lin([i_com[(0, 0)], i_com[(1, 0)], i_com[(2, 0)]], &rc),
            lin([i_com[(0, 1)], i_com[(1, 1)], i_com[(2, 1)]], &rc),
            lin([i_com[(0, 2)], i_com[(1, 2)], i_com[(2, 2)]], &rc),
        ];
        let rot = [
            lin([r[(0, 0)], r[(0, 1)], r[(0, 2)]], &a),
            lin([r[(1, 0)], r[(1, 1)], r[(1, 2)]], &a),
            lin([r[(2, 0)], r[(2, 1)], r[(2, 2)]], &a),
        ];
        let c0 = lin([com.x, com.y, com.z], &rc);
        let c = [c0[0] + p.x, c0[1] + p.y, c0[2] + p.z, 0.0];
        let h: [f64; 4] = std::array::from_fn(|l| c[l] * mass);
        let s = h[0] * c[0] + h[1] * c[1] + h[2] * c[2];
        // I_O = R I_c Rᵀ + (h·c) 1 − h cᵀ (parallel axes: m (|c|² 1 − c cᵀ))
        let i_o: [[f64; 4]; 3] = std::array::from_fn(|j| {
            std::array::from_fn(|l| rot[j][l] - h[l] * c[j] + if l == j { s } else { 0.0 })
        });
        Self {
            mass,
            h: Vector3::new(h[0], h[1], h[2]),
            // symmetric by construction: the lower triangle (column j, lanes l ≥ j) mirrored
            i_o: Matrix3::new(
                i_o[0][0], i_o[0][1], i_o[0][2], i_o[0][1], i_o[1][1], i_o[1][2], i_o[0][2],
                i_o[1][2], i_o[2][2],
            ),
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
