//! The articulated hand: the WebXR skeleton, anatomical degrees of freedom with limits, shape
//! parameters, a procedural skinned mesh, forward kinematics and analytic Jacobians, and rigged
//! glTF hands as alternative skins.

pub mod anatomy;
pub mod dof;
pub mod kinematics;
pub mod mesh_gen;
pub mod model;
pub mod region;
pub mod rig_import;
pub mod shape;
pub mod side;
pub mod skeleton;
pub mod skin;
pub mod skin_weights;

pub use anatomy::Anatomy;
pub use dof::{DOF_COUNT, DOFS, Dof, DofKind, HandPose, PoseError};
pub use kinematics::{FIRST_ANGLE, HandParams, PARAM_COUNT, PointJacobian, PosedSkeleton, Rig};
pub use model::{HandModel, HandTemplate, PosedHand, TemplateError};
pub use region::HandRegion;
pub use rig_import::{
    RigImportError, joint_from_rig_name, load_rigged_hand, load_rigged_hand_from_slice,
};
pub use shape::{HandShape, SHAPE_COUNT, ShapeError};
pub use side::Side;
pub use skeleton::{Finger, JOINT_COUNT, Joint, KEYPOINT_COUNT, KEYPOINTS};
pub use skin::{Influence, MAX_INFLUENCES, SkinWeights};
