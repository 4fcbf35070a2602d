//! Continuous contact laws for the simulator: the exponentially-extended Hunt–Crossley normal force of
//! eq (6) and a regularised Coulomb tangential force.

mod friction;
mod hunt_crossley;

pub use friction::RegularizedCoulomb;
pub use hunt_crossley::HuntCrossley;
