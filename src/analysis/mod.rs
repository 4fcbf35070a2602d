//! Analysis of recorded (or simulated) motion around an impact, the paper's Section IV: recordings and
//! their CSV reader, the impact-time detector, the ground truth (polynomial fit; the nonlinear velocity fit
//! of ref. \[1\] for comparison), the comparison procedure with the error of eq (17), Tables III/IV,
//! friction identification and plots.

mod calibrate;
mod compare;
mod detector;
mod friction_id;
mod ground_truth;
mod identify;
pub mod plots;
mod record;
mod tables;
mod velocity_fit;

pub use crate::fit::{
    DEFAULT_FIT_DEGREE, DEFAULT_FIT_WINDOW, FitError, PolynomialFit, fit_polynomial, gross_velocity,
};
pub use crate::predictor::abs_error_deg_s;
pub use calibrate::{
    Calibration, CalibrationSettings, ExperimentSimulator, WorldParameters, identify_calibrated,
};
pub use compare::{
    AnalysisError, AnalysisSettings, ImpactAnalysis, VariantResult, analyze, predict_variant,
};
pub use detector::{
    DetectError, DetectedImpact, DetectorSettings, central_accelerations, detect_impact,
};
pub use friction_id::{FrictionIdentification, identify_friction, mean_error_at};
pub use ground_truth::{
    AnteMethod, GroundTruth, GroundTruthError, GroundTruthSettings, ground_truth,
};
pub use identify::{
    Estimate, Identifiability, Identification, IdentifyError, IdentifySettings, ImpactSample,
    MAX_BOOTSTRAP, MIN_BOOTSTRAP_GROUPS, POORLY_DETERMINED, ParameterSet, Profile, UNDETERMINED,
    identify, profiles,
};
pub use plots::{
    PlotError, Trace, joint_color, plot_identify_profile, plot_impact, plot_rigid_comparison,
    plot_type_means, register_font,
};
pub use record::{
    JointRecording, MAX_ABS_POSITION_RAD, MAX_ABS_TORQUE_NM, MAX_ABS_VELOCITY_RAD_S, MIN_SAMPLES,
    RecordingError, TIME_STEP_TOLERANCE,
};
pub use tables::{
    Better, ComparisonTable, ExperimentType, HIGHLIGHT_DEG_S, TableRow, Variant, compare,
    mean_abs_error, table_iii, table_iv,
};
pub use velocity_fit::{VelocityFitError, nonlinear_velocity_fit};
