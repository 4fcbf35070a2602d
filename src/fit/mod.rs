//! Least-squares fits of sampled joint motion used on both sides of the comparison (Sec. IV): the
//! centred and scaled polynomial fit, and the gross post-impact velocity (3rd-order polynomial over the
//! 100 ms after the impact, differentiated at the impact time). A base layer: the simulators' impact
//! summaries and monitors, and the analysis of recorded logs, all fit the same way.

mod gross_velocity;
mod polyfit;

pub use gross_velocity::{DEFAULT_FIT_DEGREE, DEFAULT_FIT_WINDOW, gross_velocity};
pub use polyfit::{FitError, PolynomialFit, fit_polynomial};
