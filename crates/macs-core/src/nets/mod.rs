//! The networks of the cascade, each with its data layout and normalisation, its loss and its
//! [`Trainable`] for the training loop ([`crate::training`]):
//!
//! - TrajDiff (Sec. 3.3.1): object trajectories from mass and action, a 1D UNet
//!   ([`TrajDiff`], [`TrajGenerator`] to sample a trained one);
//! - HandDiff (Sec. 3.2): both hands' keypoints from the trajectory, mass and action, the
//!   paper's 2D UNet or a temporal 1D UNet ([`HandDiff`], [`HandArchitecture`],
//!   [`HandGenerator`] to sample a trained one);
//! - ConNet (Sec. 3.2): per-vertex contact probabilities ([`ConNet`], [`ContactPredictor`]);
//! - RatioNet and the NTT (Sec. 3.3.2): the mass-dependent timing of a drawn path
//!   ([`RatioNet`], [`assemble_ntt`]);
//! - the evaluation's recogniser: action and mass of a whole motion, trained on ground truth,
//!   whose features measure diversity ([`Recognizer`]);
//! - the paper's VAE and VAE-GAN baselines in place of TrajDiff or HandDiff ([`Baseline`]).
//!
//! Burn 0.22 modules without a backend parameter: build on `Device::flex()` to sample and on
//! `Device::flex().autodiff()` to train. Weights are initialised from the config's seed, not
//! Burn's process-wide generator, so one config gives one network. A trained network is its
//! config (JSON) and its Burn record; [`load_weights`] checks one against the other.

mod activation;
mod backward_parts;
mod baseline;
mod baseline_generate;
mod baseline_train;
mod batch_parts;
mod contact_data;
mod contact_loss;
mod contact_net;
mod contact_predict;
mod contact_scores;
mod contact_train;
mod conv_matmul;
mod embedding;
mod error;
mod hand_data;
mod hand_diff;
mod hand_generate;
mod hand_loss;
mod hand_train;
mod loss_parts;
mod motion_terms;
mod ntt;
mod ratio_data;
mod ratio_loss;
mod ratio_net;
mod ratio_train;
mod readback;
mod recognizer;
mod recognizer_train;
mod residual1d;
mod residual2d;
mod seeded;
#[cfg(test)]
pub(crate) mod test_support;
mod trainable;
mod traj_data;
mod traj_diff;
mod traj_generate;
mod traj_loss;
mod traj_sample;
mod traj_train;
mod unet1d;
mod unet2d;
mod upsample;
mod vae1d;
mod weights;

pub use backward_parts::TRAINING_PARTS;
pub use baseline::{
    Baseline, BaselineConfig, BaselineKind, BaselineTarget, Discriminator, baseline_network_name,
};
pub use baseline_generate::BaselineGenerator;
pub use baseline_train::{BaselineTraining, kl_divergence};
pub use contact_data::{
    CONTACT_INPUT_CHANNELS, ContactBatch, ContactDataStats, KEYPOINT_CHANNELS, contact_batch,
    positive_fraction,
};
pub use contact_loss::{MAX_POSITIVE_WEIGHT, contact_bce, contact_positive_weight};
pub use contact_net::{ConNet, ConNetConfig, frame_probabilities};
pub use contact_predict::{ContactPredictor, FrameContacts, WORKSPACE_SIGMAS};
pub use contact_scores::{ContactScores, contact_scores};
pub use contact_train::{ContactStepValues, ContactTraining, contact_train_step};
pub use embedding::StepConditionEmbedding;
pub use error::NetError;
pub use hand_data::{HAND_CHANNELS, HandBatch, HandDataStats, hand_batch};
pub use hand_diff::{HandArchitecture, HandDiff, HandDiffConfig};
pub use hand_generate::{FrameKeypoints, HandGenerator};
pub use hand_loss::{
    BONES_PER_HAND, HandLoss, HandLossValues, HandLossWeights, hand_bones, hand_loss,
};
pub use hand_train::{HandTraining, hand_train_step};
pub use ntt::{N_FIX, assemble_ntt, cumulative_ratios, path_length, ratio_targets, resample_path};
pub use ratio_data::{
    MIN_RATIO_PATH_M, RatioBatch, RatioExample, RatioInput, ratio_batch, ratio_example,
    ratio_input_width,
};
pub use ratio_loss::{RatioLoss, RatioLossValues, ratio_loss};
pub use ratio_net::{RatioNet, RatioNetConfig};
pub use ratio_train::{RatioTraining, ratio_train_step};
pub use recognizer::{Recognition, Recognizer, RecognizerConfig, RecognizerInput};
pub use recognizer_train::{
    RecognizerBatch, RecognizerLoss, RecognizerTraining, action_accuracy, recognizer_batch,
    recognizer_loss,
};
pub use residual1d::{BlockConditioning, FramePadding, ResidualBlock1d};
pub use residual2d::ResidualBlock2d;
pub use trainable::Trainable;
pub use traj_data::{MIN_SCALE_M, TRAJ_CHANNELS, TrajBatch, TrajDataStats, trajectory_batch};
pub use traj_diff::{TrajDiff, TrajDiffConfig};
pub use traj_generate::{MotionRequest, TrajGenerator};
pub use traj_loss::{TrajLoss, TrajLossValues, TrajLossWeights, geo_weight, traj_loss};
pub use traj_sample::{traj_from_sample, trajectory_from_poses};
pub use traj_train::{TrajTraining, train_step};
pub use unet1d::{UNet1d, UNet1dConfig};
pub use unet2d::{UNet2d, UNet2dConfig};
pub use vae1d::{Posterior, Vae1d, Vae1dConfig};
pub use weights::{
    MAX_CONV2D_WIDTH, MAX_DIFFUSION_STEPS, MAX_DIFFUSION_WIDTH, MAX_PARAMETERS, NetworkConfig,
    half_precision_weights, load_weights, parse_config,
};
pub(crate) use weights::{check_config, config_json};
