//! The synthetic capture: physics-grounded, mass-labelled two-hand manipulations of spheres,
//! with hands fitted to choreographed targets and contacts measured on the fitted meshes.
//!
//! Mass enters only through the subjects' limits (see [`timing`] and [`grasp`]): heavier objects
//! move more slowly and less far because the force, effort and work they cost are bounded, are
//! tossed lower because the push is, and rest on the palms because the fingertips' friction no
//! longer holds them.

pub mod choreography;
pub mod grasp;
pub mod hands;
pub mod protocol;
mod record;
pub mod stats;
pub mod subject;
pub mod take;
pub mod timing;
pub mod trajectory;

pub use choreography::{Choreography, Flight, TakeStyle, choreograph};
pub use grasp::{GraspRequest, HandGrasp, plan_grasp, support_from_load};
pub use macs_core::seed::derive_seed;
pub use protocol::{
    CaptureConfig, DatasetError, GAP_MASSES_KG, TRAINING_MASSES_KG, capture_dataset,
    remove_stale_clips,
};
pub use record::to_clip;
pub use subject::Subject;
pub use take::{
    CONTACT_DISTANCE_M, CaptureError, CapturedTake, ClipSettings, TakePlan, TakeSpec, capture_take,
    plan_take, take_seed, touching,
};
pub use timing::{Bound, GRAVITY_M_S2, PathShape, StrokeLimits, TimingError};
pub use trajectory::{ObjectState, ObjectTrajectory, Phase, PhaseMotion, Support};
