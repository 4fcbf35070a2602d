//! Analysis of recorded (or simulated) motion around an impact, the paper's Section IV.

mod polyfit;

pub use polyfit::{FitError, PolynomialFit, fit_polynomial};
