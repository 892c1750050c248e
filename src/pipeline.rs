//! [`Pipeline`]: the cascade TrajDiff (or RatioNet on a drawn path) → HandDiff → ConNet → fit.

use std::ops::ControlFlow;
use std::time::Instant;

use macs_core::burn::tensor::Device;
use macs_core::diffusion::{DdimOptions, DdpmOptions, GuidanceScale, Sampler};
use macs_core::glam::DVec3;
use macs_core::hand::HandModel;
use macs_core::nets::{
    ContactPredictor, FrameContacts, FrameKeypoints, HandGenerator, MotionRequest, RatioNet,
    TrajGenerator, path_length,
};
use macs_core::object::Object;
use macs_core::rotation::RigidTransform;
use macs_core::seed::derive_seed;
use macs_fit::{FitConfig, SequenceTargets, fit_sequence};
use rayon::prelude::*;

use crate::{Motion, PipelineError, Request, SamplerChoice, Stage, StageTimings, weights};

/// Frame rate of every clip: the capture's, which all four networks were trained at.
pub const FPS: f64 = 30.0;

/// Masses outside this range (kg) get a warning: the shipped TrajDiff and HandDiff were trained
/// on [`weights::TRAINED_MASS_KG`], and `macs eval`'s mass sweep checks that the motion still
/// slows with mass up to 10 kg.
pub const TRUSTED_MASS_KG: std::ops::RangeInclusive<f64> = 0.05..=10.0;

/// Masses outside this range (kg) are refused: ten times beyond [`TRUSTED_MASS_KG`] on either
/// side, where the networks' mass input is far outside anything they saw and a motion would
/// mean nothing (and where a typo such as grams for kilograms usually lands).
pub const ACCEPTED_MASS_KG: std::ops::RangeInclusive<f64> = 0.005..=100.0;

/// Whether every synthesis would accept `mass_kg`: the check a front end (the viewer's
/// `--mass`) makes before it opens a window, with the words a synthesis would use.
///
/// # Errors
///
/// [`PipelineError::InvalidMass`] for a mass that is not finite and positive,
/// [`PipelineError::MassOutOfRange`] outside [`ACCEPTED_MASS_KG`].
pub fn check_mass(mass_kg: f64) -> Result<(), PipelineError> {
    if !(mass_kg.is_finite() && mass_kg > 0.0) {
        return Err(PipelineError::InvalidMass { mass_kg });
    }
    if !ACCEPTED_MASS_KG.contains(&mass_kg) {
        return Err(PipelineError::MassOutOfRange { mass_kg });
    }
    Ok(())
}

/// The strongest mass guidance a pipeline takes. Each step of a guided chain extrapolates
/// w times the difference between the two TrajDiffs, and beyond some w the trajectory leaves
/// anything hands were trained to follow. Measured with the fast sampler, one seed per
/// request, as the mean distance of the fitted hands from HandDiff's keypoints: a 2 kg lift
/// 2.2 mm at w = 1, 2.1 mm at 10, 20 mm at 30 (82 mm at 10³⁰); throws and circles of 0.2 and
/// 5 kg 2.4–4.2 mm at 10 and 5–8 mm at 20.
pub const MAX_MASS_GUIDANCE: f32 = 10.0;

/// Shortest drawn path (metres) worth timing: below it the object is simply held.
const MIN_PATH_M: f64 = 1e-3;

/// Standard deviation (frames) of the temporal smoothing of the hands and the object, for
/// objects other than the training sphere (paper Sec. 3.2).
const UNSEEN_OBJECT_SMOOTHING_FRAMES: f64 = 3.0;

/// The trained cascade, ready to synthesize.
///
/// Holds only immutable state, so one pipeline serves any number of threads (`Send + Sync`);
/// nothing is global, and every result depends on its [`Request`] alone, whatever the number of
/// threads. The work runs on the calling thread's rayon pool (rayon's global pool, one thread
/// per core, unless the caller is inside another): a game that wants to bound it calls from
/// within its own `rayon::ThreadPool::install`.
#[derive(Debug, Clone)]
pub struct Pipeline {
    device: Device,
    trajectories: TrajGenerator,
    hands: HandGenerator,
    contacts: ContactPredictor,
    timing: RatioNet,
    hand_models: [HandModel; 2],
    fit: FitConfig,
}

/// The seeds of the stages, derived from the request's.
const TRAJECTORY_STREAM: u64 = 1;
const HAND_STREAM: u64 = 2;

impl Pipeline {
    /// The shipped weights (embedded in the library) and the procedural hands, on the CPU.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Network`] if an embedded network does not load (a broken build).
    pub fn load_default() -> Result<Self, PipelineError> {
        let device = Device::flex();
        Self::new(
            weights::trajectory_generator(&device)?,
            weights::hand_generator(&device)?,
            weights::contact_predictor(&device)?,
            weights::ratio_net(&device)?,
            device,
        )
    }

    /// A pipeline from trained networks on `device`.
    ///
    /// # Errors
    ///
    /// [`PipelineError::HandModel`] if the procedural hands cannot be built.
    pub fn new(
        trajectories: TrajGenerator,
        hands: HandGenerator,
        contacts: ContactPredictor,
        timing: RatioNet,
        device: Device,
    ) -> Result<Self, PipelineError> {
        Ok(Self {
            device,
            trajectories,
            hands,
            contacts,
            timing,
            hand_models: HandModel::procedural_pair()?,
            fit: FitConfig::non_penetrating(),
        })
    }

    /// This pipeline with `fit` in place of the default fit settings
    /// ([`FitConfig::non_penetrating`]): for ablations such as a fit without L_touch or L_col,
    /// or the paper's weights as they are ([`FitConfig::default`]). The temporal smoothing is
    /// not part of it: the paper's σ = 3 frames applies to objects other than the training
    /// sphere, whatever the fit.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Fit`] for settings [`FitConfig::check`] refuses, here rather than
    /// after the networks of every synthesis have run.
    pub fn with_fit(self, fit: FitConfig) -> Result<Self, PipelineError> {
        fit.check()?;
        Ok(Self { fit, ..self })
    }

    /// This pipeline with the object trajectories guided towards the mass by `scale` (see
    /// [`TrajGenerator::with_guidance_scale`]; [`GuidanceScale::OFF`] samples the
    /// mass-conditioned TrajDiff alone).
    ///
    /// # Errors
    ///
    /// [`PipelineError::MassGuidanceTooStrong`] beyond [`MAX_MASS_GUIDANCE`];
    /// [`PipelineError::Network`] for a guiding weight when the trajectory generator has no
    /// mass-free model attached.
    pub fn with_mass_guidance(self, scale: GuidanceScale) -> Result<Self, PipelineError> {
        let weight = scale.weight();
        if weight > MAX_MASS_GUIDANCE {
            return Err(PipelineError::MassGuidanceTooStrong { weight });
        }
        let trajectories = self.trajectories.with_guidance_scale(scale)?;
        Ok(Self {
            trajectories,
            ..self
        })
    }

    /// The trajectory generator (TrajDiff, and its guidance).
    pub fn trajectory_generator(&self) -> &TrajGenerator {
        &self.trajectories
    }

    /// The hand generator (HandDiff).
    pub fn hand_generator(&self) -> &HandGenerator {
        &self.hands
    }

    /// The fit settings in use.
    pub fn fit_config(&self) -> &FitConfig {
        &self.fit
    }

    /// The two hand models the fit uses, `[left, right]`.
    pub fn hand_models(&self) -> &[HandModel; 2] {
        &self.hand_models
    }

    /// Frames per clip: the length RatioNet times a path into, which is also the capture's.
    pub fn frames(&self) -> usize {
        self.timing.frames()
    }

    /// Synthesizes one clip.
    ///
    /// # Errors
    ///
    /// Those of [`Request::check`] (the mass, the object, a drawn path), before any network
    /// runs, and the networks' and the fit's.
    pub fn synthesize(&self, request: &Request) -> Result<Motion, PipelineError> {
        self.synthesize_observed(request, &|_| ControlFlow::Continue(()))
    }

    /// [`Pipeline::synthesize`], telling `observer` as each [`Stage`] starts; when the
    /// observer answers [`ControlFlow::Break`] the synthesis stops there and returns
    /// [`PipelineError::Cancelled`]. An interactive caller cancels a synthesis it no longer
    /// wants this way, losing at most one stage's time.
    ///
    /// # Errors
    ///
    /// Those of [`Pipeline::synthesize`], and [`PipelineError::Cancelled`].
    pub fn synthesize_observed(
        &self,
        request: &Request,
        observer: &dyn Fn(Stage) -> ControlFlow<()>,
    ) -> Result<Motion, PipelineError> {
        let enter = |stage: Stage| match observer(stage) {
            ControlFlow::Continue(()) => Ok(()),
            ControlFlow::Break(()) => Err(PipelineError::Cancelled { stage }),
        };
        let (object, warnings) = request.check()?;
        let mass_kg = request.mass_kg;
        let condition = request.condition();
        let sampler = sampler(request.sampler);
        enter(Stage::Trajectory)?;
        let mut clock = Stopwatch::start();
        let object_poses = match &request.trajectory {
            Some(path) => self.timed_path(path, mass_kg)?,
            None => self.sampled_trajectory(condition, request.seed, &sampler)?,
        };
        let trajectory_s = clock.lap();
        let hand_seed = derive_seed(request.seed, &[HAND_STREAM]);
        // The networks see a drawn path moved into the capture's workspace (see `workspace_shift`);
        // the hands they place around it move back with it.
        let shift = match request.trajectory {
            Some(_) => self.workspace_shift(&object_poses),
            None => DVec3::ZERO,
        };
        let shifted: Vec<RigidTransform> = object_poses
            .iter()
            .map(|p| RigidTransform::new(p.rotation, p.translation + shift))
            .collect();
        let tracks = [shifted.as_slice()];
        enter(Stage::Hands)?;
        let shifted_keypoints = self
            .hands
            .sample(&tracks, &[condition], hand_seed, &sampler, &self.device)?
            .remove(0);
        let hands_s = clock.lap();
        enter(Stage::Contacts)?;
        let contacts = self
            .contacts
            .predict(&tracks, &[&shifted_keypoints], &[condition], &self.device)?
            .remove(0);
        let keypoints: Vec<FrameKeypoints> = shifted_keypoints
            .iter()
            .map(|frame| frame.map(|hand| hand.map(|p| p - shift)))
            .collect();
        let contacts_s = clock.lap();
        enter(Stage::Fit)?;
        // The paper's smoothing, for objects it was not trained on; not along a drawn path,
        // whose poses are the user's geometry (the one-sided kernel would pull its ends in).
        let smooth = !request.object.is_training_sphere() && request.trajectory.is_none();
        let (hands, object_poses) =
            self.fit(&object, smooth, object_poses, &keypoints, &contacts)?;
        let timings = StageTimings {
            trajectory_s,
            hands_s,
            contacts_s,
            fit_s: clock.lap(),
        };
        Ok(Motion {
            timings,
            request: request.clone(),
            fps: FPS,
            object,
            object_poses,
            keypoints,
            contacts,
            hands,
            warnings,
        })
    }

    /// The last two stages alone: ConNet's contacts and the fit for object poses and both
    /// hands' keypoints that came from elsewhere (a baseline generator, a capture, another
    /// model), with `request` giving the mass, action and object. The poses and keypoints are
    /// used as given (world frame, one entry per frame, anywhere: ConNet is shown a track far
    /// from the capture's workspace moved into it, see
    /// [`ContactPredictor::predict`](macs_core::nets::ContactPredictor::predict)), so the
    /// paper's temporal smoothing, which would move the poses, is not applied, whatever the
    /// object; the request's trajectory and seed are not used.
    ///
    /// # Errors
    ///
    /// [`PipelineError::InvalidTrajectory`] when the poses and keypoints differ in length or
    /// are empty, [`PipelineError::Fit`] for a non-finite keypoint or an object pose that is
    /// not rigid (checked before ConNet runs), the mass and object errors of
    /// [`Pipeline::synthesize`], and the networks' and the fit's.
    pub fn complete(
        &self,
        request: &Request,
        object_poses: Vec<RigidTransform>,
        keypoints: Vec<FrameKeypoints>,
    ) -> Result<Motion, PipelineError> {
        if object_poses.is_empty() || object_poses.len() != keypoints.len() {
            return Err(PipelineError::InvalidTrajectory {
                reason: format!(
                    "{} object poses for {} frames of keypoints",
                    object_poses.len(),
                    keypoints.len()
                ),
            });
        }
        macs_fit::check_keypoints(&keypoints)?;
        macs_fit::check_object_poses(&object_poses)?;
        let (object, warnings) = request.checked_object()?;
        let condition = request.condition();
        let mut clock = Stopwatch::start();
        let contacts = self
            .contacts
            .predict(&[&object_poses], &[&keypoints], &[condition], &self.device)?
            .remove(0);
        let contacts_s = clock.lap();
        let (hands, object_poses) =
            self.fit(&object, false, object_poses, &keypoints, &contacts)?;
        Ok(Motion {
            timings: StageTimings {
                contacts_s,
                fit_s: clock.lap(),
                ..StageTimings::default()
            },
            request: request.clone(),
            fps: FPS,
            object,
            object_poses,
            keypoints,
            contacts,
            hands,
            warnings,
        })
    }

    /// Synthesizes many clips on the calling rayon pool (all cores by default); each result is
    /// exactly what [`Pipeline::synthesize`] gives for its request, in the order of `requests`.
    pub fn synthesize_all(&self, requests: &[Request]) -> Vec<Result<Motion, PipelineError>> {
        requests.par_iter().map(|r| self.synthesize(r)).collect()
    }

    fn sampled_trajectory(
        &self,
        condition: MotionRequest,
        seed: u64,
        sampler: &Sampler,
    ) -> Result<Vec<RigidTransform>, PipelineError> {
        let seed = derive_seed(seed, &[TRAJECTORY_STREAM]);
        let sample =
            self.trajectories
                .sample(&[condition], self.frames(), seed, sampler, &self.device)?;
        Ok(self.trajectories.poses(sample)?.remove(0))
    }

    /// A drawn path (one that passed [`Request::check`]) timed by RatioNet for the mass
    /// (Sec. 3.3.2). The object keeps the orientation of the training data's rest pose
    /// (identity) along the whole path: a drawn line says where, not how the object turns, and
    /// a steady object is what a user drawing a carry expects.
    fn timed_path(
        &self,
        path: &[[f64; 3]],
        mass_kg: f64,
    ) -> Result<Vec<RigidTransform>, PipelineError> {
        let points = if path_length(path) < MIN_PATH_M {
            vec![path[0]; self.frames()]
        } else {
            self.timing.ntt(path, mass_kg, &self.device)?
        };
        Ok(points
            .into_iter()
            .map(|p| RigidTransform::new(Default::default(), p.into()))
            .collect())
    }

    /// The translation that puts the mean of a drawn path's poses on the mean object position
    /// of the capture. HandDiff and ConNet are conditioned on absolute positions, and the
    /// capture holds the object in a small region in front of the chest (a few centimetres of
    /// spread in depth); a path drawn elsewhere would be far outside what they were trained on,
    /// while the hands they place are relative to the object and move with it.
    fn workspace_shift(&self, poses: &[RigidTransform]) -> DVec3 {
        let mean = poses.iter().map(|p| p.translation).sum::<DVec3>() / poses.len().max(1) as f64;
        let training = self.hands.config().traj_stats.translation_mean_m;
        DVec3::new(training[0].into(), training[1].into(), training[2].into()) - mean
    }

    /// Fits both hands to `keypoints` and `contacts` against the object at `object_poses`.
    /// With `smooth`, hands and object are then smoothed together (paper Sec. 3.2), and the
    /// smoothed poses come back with the hands.
    fn fit(
        &self,
        object: &Object,
        smooth: bool,
        object_poses: Vec<RigidTransform>,
        keypoints: &[FrameKeypoints],
        contacts: &[FrameContacts],
    ) -> Result<(Vec<macs_fit::FittedFrame>, Vec<RigidTransform>), PipelineError> {
        let targets = SequenceTargets {
            keypoints: keypoints.to_vec(),
            contact_probabilities: contacts.to_vec(),
            object_poses,
        };
        let mut hands = fit_sequence(&self.hand_models, Some(object), &targets, &self.fit)?;
        if !smooth {
            return Ok((hands, targets.object_poses));
        }
        let smoothed = macs_fit::smooth_fitted(
            &self.hand_models,
            Some(object),
            &targets,
            &mut hands,
            UNSEEN_OBJECT_SMOOTHING_FRAMES,
            &self.fit,
        )?;
        Ok((hands, smoothed))
    }
}

/// Seconds between laps.
struct Stopwatch(Instant);

impl Stopwatch {
    fn start() -> Self {
        Self(Instant::now())
    }

    /// Seconds since the start or the last lap.
    fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let seconds = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        seconds
    }
}

fn sampler(choice: SamplerChoice) -> Sampler {
    match choice {
        SamplerChoice::Ddpm => Sampler::Ddpm(DdpmOptions::default()),
        SamplerChoice::Fast => Sampler::Ddim(DdimOptions::default()),
    }
}
