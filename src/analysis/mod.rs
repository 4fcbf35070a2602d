//! Analysis of recorded (or simulated) motion around an impact, the paper's Section IV.

mod gross_velocity;
mod polyfit;

pub use gross_velocity::{DEFAULT_FIT_DEGREE, DEFAULT_FIT_WINDOW, gross_velocity};
pub use polyfit::{FitError, PolynomialFit, fit_polynomial};
