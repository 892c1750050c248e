//! MACS: mass-conditioned 3D hand and object motion synthesis.
//!
//! This is the facade a game or tool depends on. It re-exports the model crate
//! ([`core`]: the hand, the objects, diffusion, the networks and the metrics) and the fitting
//! crate ([`fit`]), and chains them: [`Pipeline`] runs the cascade TrajDiff (or RatioNet on a
//! drawn path) → HandDiff → ConNet → fit for a [`Request`] and returns a [`Motion`];
//! [`export`] writes it for other tools; [`weights`] holds the trained networks it ships with.
//!
//! ```no_run
//! use macs::core::action::Action;
//! use macs::{Pipeline, Request};
//!
//! let pipeline = Pipeline::load_default()?;
//! let motion = pipeline.synthesize(&Request::new(2.0, Action::Lift))?;
//! let now = motion.sample_at(0.5); // the hands and object half a second in
//! println!("{} frames, right wrist at {:?}", motion.frame_count(), now.hands[1].translation);
//! # Ok::<(), macs::PipelineError>(())
//! ```
//!
//! # Example
//!
//! Pose both procedural hands into a fist and ask how far the right index tip is from the
//! default object, a 0.1 m sphere held in front of the chest:
//!
//! ```
//! use macs::core::glam::DVec3;
//! use macs::core::hand::{HandModel, HandParams, HandPose, Joint};
//! use macs::core::object::{Object, SurfaceQuery};
//! use macs::core::rotation::RigidTransform;
//!
//! let [_left, right] = HandModel::procedural_pair()?;
//! let params = HandParams { pose: HandPose::fist(), ..HandParams::default() };
//! let posed = right.pose(&params);
//! let tip = posed.skeleton().joint_positions()[Joint::IndexFingerTip.index()];
//!
//! let ball = Object::sphere(0.1, 2.0)?; // 0.1 m radius, 2 kg
//! let pose = RigidTransform { translation: DVec3::new(0.0, 0.0, -0.2), ..RigidTransform::IDENTITY };
//! let gap_m = ball.surface().signed_distance(&pose, tip);
//! assert!(gap_m > 0.0, "the fist is outside the ball");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

mod drawn_path;
mod error;
pub mod export;
mod motion;
mod path_checks;
mod pipeline;
mod playback;
mod request;
mod stage;
#[cfg(test)]
mod test_support;
pub mod weights;

pub use drawn_path::{PathFormat, parse_drawn_path, read_drawn_path};
pub use error::{PipelineError, describe};
pub use motion::{Motion, MotionSample, StageTimings};
pub use path_checks::{ACCEPTED_PATH_REACH_M, TRUSTED_PATH_REACH_M, drawn_path_reach_m};
pub use pipeline::{
    ACCEPTED_MASS_KG, FPS, MAX_MASS_GUIDANCE, Pipeline, TRUSTED_MASS_KG, check_mass,
};
pub use playback::Playback;
pub use request::{ObjectShape, Request, SamplerChoice};
pub use stage::Stage;

pub use macs_core as core;
pub use macs_fit as fit;
