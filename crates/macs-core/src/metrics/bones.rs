//! Bone lengths of keypoint sequences: per-bone statistics of a set of 42-keypoint frames, and
//! how far a generated set strays from a reference set's lengths.
//!
//! A rigid skeleton keeps its bone lengths whatever it does, so sampled keypoints whose bones
//! stretch are a defect of the sampler, invisible in a single frame's plausibility. The models
//! issue asks HandDiff's samples to keep every bone within 5 mm
//! ([`BONE_LENGTH_TOLERANCE_MM`]) of the dataset's.
//!
//! # Bones
//!
//! A bone joins a MediaPipe keypoint to its parent keypoint: the nearest ancestor in the WebXR
//! skeleton that is itself a keypoint ([`keypoint_parents`]). So 20 bones per hand: four per
//! digit, the first of each finger running from the wrist to the knuckle across the
//! metacarpal, which has no keypoint. Two-hand frames have 40, left hand first, in the order of
//! their child keypoints.
//!
//! Eighteen of a hand's twenty bones are rigid in our hand model. The wrist–ring and
//! wrist–pinky knuckle bones cross the cupping joints of those metacarpals, so their lengths
//! change with the pose, by under 1 mm for the canonical hand (0.3 mm and 0.9 mm at the
//! cupping limits): real and generated data both show this spread, well inside the 5 mm
//! tolerance.

use glam::DVec3;
use ndarray::ArrayView3;

use super::contact::MM_PER_M;
use super::error::MetricsError;
use crate::data::TWO_HAND_KEYPOINTS;
use crate::hand::{KEYPOINT_COUNT, KEYPOINTS};

/// Bones of one hand between keypoints: one per keypoint but the wrist.
pub const BONES_PER_HAND: usize = KEYPOINT_COUNT - 1;

/// Bones of a two-hand, 42-keypoint frame.
pub const TWO_HAND_BONES: usize = 2 * BONES_PER_HAND;

/// How far a sampled bone may be from the dataset's length of the same bone, in mm.
pub const BONE_LENGTH_TOLERANCE_MM: f64 = 5.0;

/// The parent keypoint of each of the 21 MediaPipe keypoints, `None` for the wrist (index 0).
///
/// Derived from the skeleton rather than written out: walk up [`crate::hand::Joint::parent`]
/// from the keypoint's joint until a joint that is a keypoint. This gives MediaPipe's
/// `[·, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19]`.
pub fn keypoint_parents() -> [Option<usize>; KEYPOINT_COUNT] {
    KEYPOINTS.map(|joint| {
        std::iter::successors(joint.parent(), |j| j.parent())
            .find_map(|ancestor| KEYPOINTS.iter().position(|&k| k == ancestor))
    })
}

/// The 40 bones of a two-hand frame as `(parent, child)` indices into its 42 keypoints (left
/// hand 0–20, right hand 21–41), in the order of their child keypoints.
pub fn two_hand_bones() -> [(usize, usize); TWO_HAND_BONES] {
    let parents = keypoint_parents();
    let one_hand: Vec<(usize, usize)> = parents
        .iter()
        .enumerate()
        .filter_map(|(child, parent)| parent.map(|p| (p, child)))
        .collect();
    std::array::from_fn(|b| {
        let hand = b / BONES_PER_HAND;
        let (parent, child) = one_hand[b % BONES_PER_HAND];
        (
            parent + hand * KEYPOINT_COUNT,
            child + hand * KEYPOINT_COUNT,
        )
    })
}

/// The frame count of a `[frame, 42, xyz]` keypoint sequence.
///
/// # Errors
/// [`MetricsError::ShapeMismatch`] for any other shape.
pub(crate) fn two_hand_frames(keypoints: ArrayView3<'_, f32>) -> Result<usize, MetricsError> {
    let (frames, count, axes) = keypoints.dim();
    if (count, axes) == (TWO_HAND_KEYPOINTS, 3) {
        Ok(frames)
    } else {
        Err(MetricsError::ShapeMismatch {
            what: "keypoints [frame, keypoint, xyz]",
            expected: vec![frames, TWO_HAND_KEYPOINTS, 3],
            got: keypoints.shape().to_vec(),
        })
    }
}

/// The length statistics of one bone over a set of frames, in metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoneStats {
    /// The bone's parent keypoint (of 42).
    pub parent: usize,
    /// The bone's child keypoint (of 42).
    pub child: usize,
    /// Mean length, m.
    pub mean_m: f64,
    /// Standard deviation of the length (population, divided by the frame count), m.
    pub std_m: f64,
    /// Shortest length seen, m.
    pub min_m: f64,
    /// Longest length seen, m.
    pub max_m: f64,
}

/// How far a set's bone lengths are from a reference set's mean lengths, the worst bone of
/// each kind.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoneDeviation {
    /// The largest `|length − reference mean|` of any bone in any frame of the set, mm: what
    /// the 5 mm requirement bounds.
    pub max_frame_mm: f64,
    /// The bone (index into [`two_hand_bones`]) where it occurs.
    pub max_frame_bone: usize,
    /// The largest `|mean length − reference mean|` of any bone, mm: a systematic stretch,
    /// free of the frame-to-frame spread (and of the reference's own spread of hand sizes).
    pub max_mean_mm: f64,
    /// The bone where it occurs.
    pub max_mean_bone: usize,
}

impl BoneDeviation {
    /// Whether every bone of every frame is within [`BONE_LENGTH_TOLERANCE_MM`].
    pub fn within_tolerance(&self) -> bool {
        self.max_frame_mm <= BONE_LENGTH_TOLERANCE_MM
    }
}

/// Running bone-length statistics of a set of two-hand keypoint frames.
///
/// # Example
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// use macs_core::data::Clip;
/// use macs_core::metrics::BoneLengths;
///
/// let clip = Clip::example(10, 8)?;
/// let (mut generated, mut dataset) = (BoneLengths::new(), BoneLengths::new());
/// generated.add_sequence(clip.keypoints())?;
/// dataset.add_sequence(clip.keypoints())?;
/// let deviation = generated.deviation_from(&dataset)?;
/// println!("worst bone off by {:.1} mm", deviation.max_frame_mm);
/// # Ok(()) }
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BoneLengths {
    bones: [(usize, usize); TWO_HAND_BONES],
    frames: usize,
    sum_m: [f64; TWO_HAND_BONES],
    sum_squares_m2: [f64; TWO_HAND_BONES],
    min_m: [f64; TWO_HAND_BONES],
    max_m: [f64; TWO_HAND_BONES],
}

impl Default for BoneLengths {
    fn default() -> Self {
        Self {
            bones: two_hand_bones(),
            frames: 0,
            sum_m: [0.0; TWO_HAND_BONES],
            sum_squares_m2: [0.0; TWO_HAND_BONES],
            min_m: [f64::INFINITY; TWO_HAND_BONES],
            max_m: [f64::NEG_INFINITY; TWO_HAND_BONES],
        }
    }
}

impl BoneLengths {
    /// No frames yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Frames added so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Adds one frame of 42 keypoints (metres, left hand first, MediaPipe order).
    ///
    /// # Errors
    /// [`MetricsError::SizeMismatch`] unless there are 42 keypoints,
    /// [`MetricsError::NonFinite`] for a NaN or infinite one; nothing is added on error.
    pub fn add_frame(&mut self, keypoints: &[DVec3]) -> Result<(), MetricsError> {
        if keypoints.len() != TWO_HAND_KEYPOINTS {
            return Err(MetricsError::SizeMismatch {
                what: "keypoints of a frame",
                expected: TWO_HAND_KEYPOINTS,
                got: keypoints.len(),
            });
        }
        if let Some(index) = keypoints.iter().position(|k| !k.is_finite()) {
            return Err(MetricsError::NonFinite {
                what: "keypoints",
                index,
            });
        }
        self.add_checked(keypoints);
        Ok(())
    }

    /// Adds every frame of `keypoints[frame, keypoint, xyz]` (a clip's
    /// [`keypoints`](crate::data::Clip::keypoints) or a HandDiff sample, metres).
    ///
    /// # Errors
    /// [`MetricsError::ShapeMismatch`] unless the shape is `[N, 42, 3]`,
    /// [`MetricsError::NonFinite`] for a NaN or infinite coordinate; nothing is added on error.
    pub fn add_sequence(&mut self, keypoints: ArrayView3<'_, f32>) -> Result<(), MetricsError> {
        let frames = two_hand_frames(keypoints)?;
        if let Some(index) = keypoints.iter().position(|x| !x.is_finite()) {
            return Err(MetricsError::NonFinite {
                what: "keypoints",
                index,
            });
        }
        for i in 0..frames {
            let frame: Vec<DVec3> = (0..TWO_HAND_KEYPOINTS)
                .map(|k| {
                    let at = |c| f64::from(keypoints[[i, k, c]]);
                    DVec3::new(at(0), at(1), at(2))
                })
                .collect();
            self.add_checked(&frame);
        }
        Ok(())
    }

    fn add_checked(&mut self, keypoints: &[DVec3]) {
        self.frames += 1;
        for (b, &(parent, child)) in self.bones.iter().enumerate() {
            let length = keypoints[parent].distance(keypoints[child]);
            self.sum_m[b] += length;
            self.sum_squares_m2[b] += length * length;
            self.min_m[b] = self.min_m[b].min(length);
            self.max_m[b] = self.max_m[b].max(length);
        }
    }

    /// Adds every frame of `other`.
    pub fn merge(&mut self, other: &Self) {
        self.frames += other.frames;
        for b in 0..TWO_HAND_BONES {
            self.sum_m[b] += other.sum_m[b];
            self.sum_squares_m2[b] += other.sum_squares_m2[b];
            self.min_m[b] = self.min_m[b].min(other.min_m[b]);
            self.max_m[b] = self.max_m[b].max(other.max_m[b]);
        }
    }

    /// The statistics of every bone, in the order of [`two_hand_bones`].
    ///
    /// # Errors
    /// [`MetricsError::Empty`] when no frame was added.
    pub fn stats(&self) -> Result<[BoneStats; TWO_HAND_BONES], MetricsError> {
        if self.frames == 0 {
            return Err(MetricsError::Empty {
                what: "bone lengths",
            });
        }
        let n = self.frames as f64;
        Ok(std::array::from_fn(|b| {
            let mean_m = self.sum_m[b] / n;
            // Rounding can leave a tiny negative variance for constant lengths.
            let variance = (self.sum_squares_m2[b] / n - mean_m * mean_m).max(0.0);
            BoneStats {
                parent: self.bones[b].0,
                child: self.bones[b].1,
                mean_m,
                std_m: variance.sqrt(),
                min_m: self.min_m[b],
                max_m: self.max_m[b],
            }
        }))
    }

    /// How far this set's bones are from `reference`'s mean lengths (see [`BoneDeviation`]);
    /// ties go to the first bone.
    ///
    /// # Errors
    /// [`MetricsError::Empty`] when either set has no frames.
    pub fn deviation_from(&self, reference: &Self) -> Result<BoneDeviation, MetricsError> {
        let ours = self.stats()?;
        let theirs = reference.stats()?;
        let mut deviation = BoneDeviation {
            max_frame_mm: f64::NEG_INFINITY,
            max_frame_bone: 0,
            max_mean_mm: f64::NEG_INFINITY,
            max_mean_bone: 0,
        };
        for (b, (ours, theirs)) in ours.iter().zip(&theirs).enumerate() {
            // The farthest frame of a bone is its shortest or its longest.
            let frame_mm = MM_PER_M
                * (ours.max_m - theirs.mean_m)
                    .abs()
                    .max((ours.min_m - theirs.mean_m).abs());
            if frame_mm > deviation.max_frame_mm {
                (deviation.max_frame_mm, deviation.max_frame_bone) = (frame_mm, b);
            }
            let mean_mm = MM_PER_M * (ours.mean_m - theirs.mean_m).abs();
            if mean_mm > deviation.max_mean_mm {
                (deviation.max_mean_mm, deviation.max_mean_bone) = (mean_mm, b);
            }
        }
        Ok(deviation)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use std::sync::Arc;

    use glam::DQuat;
    use ndarray::Array3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::hand::{
        DOF_COUNT, DOFS, HandModel, HandParams, HandPose, HandShape, HandTemplate, KEYPOINTS, Side,
    };

    #[test]
    fn parents_are_mediapipes() {
        let mediapipe = [
            0, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19,
        ];
        let parents = keypoint_parents();
        assert_eq!(parents[0], None);
        for k in 1..KEYPOINT_COUNT {
            assert_eq!(parents[k], Some(mediapipe[k]), "keypoint {k}");
        }
        let bones = two_hand_bones();
        assert_eq!(bones[0], (0, 1));
        assert_eq!(bones[4], (0, 5));
        assert_eq!(bones[BONES_PER_HAND], (21, 22));
        assert_eq!(bones[TWO_HAND_BONES - 1], (40, 41));
    }

    /// Both canonical hands, posed with the given parameters; keypoints left first.
    fn build_frame(hands: &[HandModel; 2], params: &[HandParams; 2]) -> Vec<DVec3> {
        hands
            .iter()
            .zip(params)
            .flat_map(|(hand, p)| hand.pose(p).skeleton().keypoints())
            .collect()
    }

    fn build_hands(shape: HandShape) -> [HandModel; 2] {
        let template = Arc::new(HandTemplate::procedural());
        Side::BOTH.map(|side| HandModel::new(template.clone(), side, shape).unwrap())
    }

    /// The model's bone between two keypoints: the distance of their rest joints.
    fn model_length(hand: &HandModel, parent: usize, child: usize) -> f64 {
        let rest = &hand.rig().rest_joints;
        rest[KEYPOINTS[parent].index()].distance(rest[KEYPOINTS[child].index()])
    }

    /// Whether a bone crosses a joint with a degree of freedom that has no keypoint (the ring
    /// and pinky metacarpals' cupping), so that its keypoint-to-keypoint length can change.
    fn crosses_hidden_joint(parent: usize, child: usize) -> bool {
        std::iter::successors(KEYPOINTS[child].parent(), |j| j.parent())
            .take_while(|&j| j != KEYPOINTS[parent])
            .any(|j| DOFS.iter().any(|dof| dof.joint == j))
    }

    /// Most that cupping within its limits changes the wrist–ring and wrist–pinky knuckle
    /// distances of the canonical hand, mm: measured at the limits, 0.27 mm (ring) and
    /// 0.89 mm (pinky).
    const CUPPING_CHANGE_MM: f64 = 1.5;

    /// Rest-pose hands, and hands moved, turned and articulated at random, have the model's
    /// bone lengths: joints rotate, bones do not stretch. The two bones per hand that cross
    /// a cupping metacarpal change a little, within [`CUPPING_CHANGE_MM`].
    #[test]
    fn bone_lengths_of_posed_hands_are_the_models() {
        let hands = build_hands(HandShape::CANONICAL);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut rest = BoneLengths::new();
        rest.add_frame(&build_frame(&hands, &[HandParams::default(); 2]))
            .unwrap();
        let mut posed = BoneLengths::new();
        for k in 0..40 {
            let params = std::array::from_fn(|_| HandParams {
                translation: DVec3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(0.8..1.5),
                    rng.random_range(-0.5..0.0),
                ),
                rotation: DQuat::from_euler(
                    glam::EulerRot::XYZ,
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                ),
                // Every other frame at a corner of the limits, where cupping is extreme.
                pose: HandPose::clamped(std::array::from_fn::<f64, DOF_COUNT, _>(|d| {
                    if k % 2 == 0 {
                        if rng.random_bool(0.5) {
                            DOFS[d].min_rad
                        } else {
                            DOFS[d].max_rad
                        }
                    } else {
                        rng.random_range(DOFS[d].min_rad..DOFS[d].max_rad)
                    }
                })),
            });
            posed.add_frame(&build_frame(&hands, &params)).unwrap();
        }
        assert_eq!((rest.frames(), posed.frames()), (1, 40));
        let (rest, posed) = (rest.stats().unwrap(), posed.stats().unwrap());
        let mut hidden = 0;
        for (b, (rest, posed)) in rest.iter().zip(&posed).enumerate() {
            let hand = &hands[b / BONES_PER_HAND];
            let (parent, child) = (rest.parent % KEYPOINT_COUNT, rest.child % KEYPOINT_COUNT);
            let expected = model_length(hand, parent, child);
            assert!(expected > 0.01, "bone {b}: {expected}");
            assert!((rest.mean_m - expected).abs() < 1e-12, "bone {b}");
            let change_mm = MM_PER_M
                * (posed.max_m - expected)
                    .abs()
                    .max((posed.min_m - expected).abs());
            if crosses_hidden_joint(parent, child) {
                hidden += 1;
                assert!(change_mm < CUPPING_CHANGE_MM, "bone {b}: {change_mm} mm");
            } else {
                assert!(change_mm < 1e-9, "bone {b}: {change_mm} mm");
            }
        }
        assert_eq!(hidden, 4, "wrist to ring and pinky knuckles, both hands");
    }

    /// Stretching one bone by 7 mm in one frame is found, and breaks the 5 mm tolerance; a
    /// larger hand's systematic stretch shows in the mean deviation too.
    #[test]
    fn deviations_find_the_stretched_bone() {
        let hands = build_hands(HandShape::CANONICAL);
        let rest = build_frame(&hands, &[HandParams::default(); 2]);
        let mut reference = BoneLengths::new();
        reference.add_frame(&rest).unwrap();
        // Move the right index fingertip (keypoint 21 + 8) 7 mm along its bone.
        let mut stretched = rest.clone();
        let (tip, dip) = (KEYPOINT_COUNT + 8, KEYPOINT_COUNT + 7);
        stretched[tip] += (rest[tip] - rest[dip]).normalize() * 0.007;
        let mut generated = BoneLengths::new();
        generated.add_frame(&rest).unwrap();
        generated.add_frame(&stretched).unwrap();
        let deviation = generated.deviation_from(&reference).unwrap();
        assert_eq!(two_hand_bones()[deviation.max_frame_bone], (dip, tip));
        assert!((deviation.max_frame_mm - 7.0).abs() < 1e-9, "{deviation:?}");
        assert!((deviation.max_mean_mm - 3.5).abs() < 1e-9, "{deviation:?}");
        assert!(!deviation.within_tolerance());

        let big = build_hands(HandShape::from_array([1.1, 1.0, 1.0, 1.0]).unwrap());
        let mut larger = BoneLengths::new();
        larger
            .add_frame(&build_frame(&big, &[HandParams::default(); 2]))
            .unwrap();
        let deviation = larger.deviation_from(&reference).unwrap();
        assert!(deviation.max_mean_mm > 1.0, "{deviation:?}");
        assert_eq!(deviation.max_mean_mm, deviation.max_frame_mm);
    }

    #[test]
    fn sequences_match_frames_and_merging_matches_adding() {
        let clip = crate::data::Clip::example(6, 8).unwrap();
        let mut from_sequence = BoneLengths::new();
        from_sequence.add_sequence(clip.keypoints()).unwrap();
        let mut from_frames = BoneLengths::new();
        for i in 0..clip.frames() {
            let frame: Vec<DVec3> = clip
                .frame_keypoints(i)
                .iter()
                .map(|k| DVec3::new(k[0].into(), k[1].into(), k[2].into()))
                .collect();
            from_frames.add_frame(&frame).unwrap();
        }
        assert_eq!(from_sequence, from_frames);
        let mut merged = BoneLengths::new();
        merged.merge(&from_frames);
        merged.merge(&from_frames);
        let (once, twice) = (from_frames.stats().unwrap(), merged.stats().unwrap());
        for (a, b) in once.iter().zip(&twice) {
            assert!((a.mean_m - b.mean_m).abs() < 1e-15 && a.min_m == b.min_m);
        }
    }

    #[test]
    fn bad_input_is_rejected() {
        let mut lengths = BoneLengths::new();
        assert!(matches!(lengths.stats(), Err(MetricsError::Empty { .. })));
        assert!(matches!(
            lengths.add_frame(&[DVec3::ZERO; 21]),
            Err(MetricsError::SizeMismatch {
                expected: 42,
                got: 21,
                ..
            })
        ));
        let mut bad = vec![DVec3::ZERO; 42];
        bad[3].y = f64::NAN;
        assert!(matches!(
            lengths.add_frame(&bad),
            Err(MetricsError::NonFinite { index: 3, .. })
        ));
        let wrong = Array3::<f32>::zeros((2, 21, 3));
        assert!(matches!(
            lengths.add_sequence(wrong.view()),
            Err(MetricsError::ShapeMismatch { .. })
        ));
        assert_eq!(lengths.frames(), 0);
    }
}
