//! A fingerprint of the dynamics kernels' and the predictor's output bits: an FNV-1a hash of `predict`'s
//! `q̇⁺`, `M_θ` and `Λ_N` (μ = 0.3, the three inertia variants), CRBA's `M`, RNEA's `τ`, ABA's `q̈`, the
//! Cholesky solves of `M x = τ` (by division and by the pivots' reciprocals), the gravity torques, the
//! body poses and the motion subspaces, over 20 000 Panda states spread through the joint ranges (a
//! fixed linear congruential sequence, no seed to choose).
//!
//! The kernels are compiled twice on x86-64, for the baseline and for AVX2 (src/dynamics/mod.rs); the
//! claim is that both copies give the same bits. `scripts/check_dispatch.sh` runs this example with the
//! runtime dispatch (the default feature `runtime-dispatch`: the AVX2 copies on a CPU that has AVX2) and
//! without it (`--no-default-features`: multiversion's static dispatch, the baseline copies), and
//! compares the two hashes.
//!
//! Run: `cargo run --example kernel_fingerprint`

use impact_map::assets;
use impact_map::dynamics::{self, Data, cholesky};
use impact_map::predictor::{self, Contact, InertiaVariant, PredictorData, PredictorSettings};
use nalgebra::DVector;

/// States hashed.
const STATES: usize = 20_000;

/// FNV-1a over the bits of each value.
struct Fnv(u64);

impl Fnv {
    fn add(&mut self, values: impl IntoIterator<Item = f64>) {
        for v in values {
            for b in v.to_bits().to_le_bytes() {
                self.0 ^= u64::from(b);
                self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = assets::panda()?;
    let model = &robot.model;
    let n = model.nv();
    let mut pdata = PredictorData::new(&robot)?;
    let mut data = Data::new(model);
    let contact = Contact::end_effector_on_horizontal(&robot);
    let mut lcg: u64 = 1;
    let mut uniform = move || {
        lcg = lcg
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (lcg >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let mut impacts = 0usize;
    for _ in 0..STATES {
        let q = DVector::from_fn(n, |i, _| {
            let l = &model.joints()[i].limits;
            let (lo, hi) = if l.lower.is_finite() && l.upper.is_finite() {
                (l.lower, l.upper)
            } else {
                (-3.0, 3.0)
            };
            lo + (hi - lo) * uniform()
        });
        let qd = DVector::from_fn(n, |_, _| 2.0 * uniform() - 1.0);
        let tau = DVector::from_fn(n, |_, _| 20.0 * uniform() - 10.0);
        for inertia in InertiaVariant::ALL {
            let settings = PredictorSettings {
                inertia,
                mu: 0.3,
                ..Default::default()
            };
            if let Ok(p) = predictor::predict(model, &mut pdata, &q, &qd, &contact, &settings) {
                h.add(p.qdot_plus.iter().copied());
                h.add(p.mass_matrix.iter().copied());
                h.add([p.impulse_normal]);
                impacts += usize::from(p.impulse_normal > 0.0);
            }
        }
        let m = dynamics::crba(model, &mut data, &q)?.clone();
        h.add(m.iter().copied());
        h.add(data.body_pose.iter().flat_map(|p| {
            p.rotation
                .matrix()
                .iter()
                .chain(p.translation.vector.iter())
                .copied()
        }));
        let mut l = m.clone();
        if cholesky::factor_in_place(&mut l) {
            let mut x = tau.clone();
            cholesky::solve_in_place(&l, &mut x);
            h.add(x.iter().copied());
            // the simulator's solve with the pivots' reciprocals
            let mut inv = vec![0.0; n];
            cholesky::diagonal_reciprocals(&l, &mut inv);
            let mut y = tau.clone();
            cholesky::solve_slice_with_reciprocals(&l, &inv, y.as_mut_slice());
            h.add(y.iter().copied());
        }
        // the gravity torques (their own kinematics pass: poses and motion subspaces)
        h.add(
            dynamics::gravity_torques(model, &mut data, &q)?
                .iter()
                .copied(),
        );
        h.add(
            data.motion_subspace
                .iter()
                .flat_map(|s| s.ang.iter().chain(s.lin.iter()).copied()),
        );
        // τ used as an acceleration too: any vector of the right size exercises RNEA
        h.add(
            dynamics::rnea(model, &mut data, &q, &qd, &tau)?
                .iter()
                .copied(),
        );
        h.add(
            dynamics::aba(model, &mut data, &q, &qd, &tau)?
                .iter()
                .copied(),
        );
    }
    println!(
        "{:016x} ({STATES} states, {impacts} impacts predicted, runtime dispatch {})",
        h.0,
        if cfg!(feature = "runtime-dispatch") {
            "on"
        } else {
            "off"
        }
    );
    Ok(())
}
