//! Continuous contact laws for the simulator: the exponentially-extended Hunt–Crossley normal force of
//! eq (6), a regularised Coulomb tangential force, the sphere–plate geometry (a closed form, checked
//! against parry3d-f64) and the
//! end-effector sphere of a robot against the plate.

mod end_effector;
mod friction;
mod hunt_crossley;
mod plate;

pub use end_effector::{
    EndEffectorContact, end_effector_contact, point_velocity, sphere_centre, sphere_centre_at,
    sphere_centre_in_frame,
};
pub use friction::RegularizedCoulomb;
pub use hunt_crossley::{ContactLawError, HuntCrossley};
pub use plate::{MAX_MU, Plate, PlateContact};
