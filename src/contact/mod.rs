//! Continuous contact laws for the simulator: the exponentially-extended Hunt–Crossley normal force of
//! eq (6), a regularised Coulomb tangential force, and the sphere–plate geometry (parry3d-f64).

mod friction;
mod hunt_crossley;
mod plate;

pub use friction::RegularizedCoulomb;
pub use hunt_crossley::HuntCrossley;
pub use plate::{Plate, PlateContact};
