//! Fitting articulated hands to keypoints and contacts against an object (paper Sec. 3.2,
//! Eq. 15–19): per frame and hand, Levenberg–Marquardt on analytic Jacobians minimises
//! λ_data·L_data + λ_touch·L_touch + λ_col·L_col + λ_prior·L_prior, with nearest points
//! re-queried through the object's BVH at every iteration.
//!
//! The synthetic capture ([`capture`]), which produces the training data by fitting hands to
//! choreographed targets, lives beside it.
#![warn(missing_docs)]

pub mod capture;
mod config;
mod error;
mod frame;
mod normal_equations;
mod sequence;
mod smoothing;

pub use config::{FitConfig, FitWeights, PUSH_OUT_MARGIN_MM, PUSH_OUT_TOLERANCE_MM};
pub use error::FitError;
pub use frame::{FrameDiagnostics, FrameProblem, PlacedObject, initial_params};
pub use normal_equations::{NormalEquations, ParamMatrix, ParamVector};
pub use sequence::{
    FittedFrame, SequenceTargets, check_keypoints, check_object_poses, fit_sequence, smooth_fitted,
};
pub use smoothing::{smooth_params, smooth_poses};

pub use macs_core as core;
