//! MACS: mass-conditioned 3D hand and object motion synthesis.
//!
//! This is the facade a game or tool depends on. It re-exports the model crate
//! ([`core`]: rotations, the articulated hand, object geometry and queries) and the fitting
//! crate ([`fit`]). The synthesis pipeline (TrajDiff → HandDiff → ConNet → fit) will be the one
//! orchestration type here.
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

pub mod weights;

pub use macs_core as core;
pub use macs_fit as fit;
