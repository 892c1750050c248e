//! The articulated hand: skeleton, anatomy, degrees of freedom, kinematics, the procedural
//! rest mesh and its skinning.
//!
//! NOTE (mesh_gen engineer): this file was overwritten by mistake and reconstructed from the
//! public items of the sibling files; the lead should check it against the original.

pub mod anatomy;
pub mod dof;
pub mod kinematics;
pub mod mesh_gen;
pub mod model;
pub mod rig_import;
pub mod shape;
pub mod side;
pub mod skeleton;
pub mod skin;
pub mod skin_weights;

pub use anatomy::Anatomy;
pub use dof::{DOF_COUNT, HandPose, PoseError};
pub use kinematics::{HandParams, PosedSkeleton, Rig};
pub use model::{HandModel, HandTemplate, PosedHand, TemplateError};
pub use shape::{HandShape, ShapeError};
pub use side::Side;
pub use skeleton::{Finger, JOINT_COUNT, Joint, KEYPOINT_COUNT, KEYPOINTS};
pub use skin::{Influence, MAX_INFLUENCES, SkinWeights};
