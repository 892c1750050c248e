//! RatioNet's data: what it reads of a path ([`RatioInput`]), the training examples made from
//! clips ([`ratio_example`]) and their batching ([`ratio_batch`]).
//!
//! # Input layout: the path residual, the mass, the length
//!
//! Eq. 23 feeds RatioNet "the residual of Φ_fix", its mass and d_user. Here the residual is
//! (Φ_fix − Φ_fix⁰) / d_user: the resampled path relative to its start and scaled to unit
//! length, flattened point-major (3 · N_fix values), then the mass feature log₁₀(m / 1 kg) of
//! [`mass_feature`] and d_user in metres. Subtracting the start removes where in the room the
//! path is (timing does not depend on it); dividing by the length makes the shape scale-free,
//! so a 30 cm and a 3 m S-curve look alike, and their difference, which matters for the timing
//! (a long path is travelled faster, a heavy object accelerates for longer), reaches the
//! network once, as d_user, instead of as a scale on 2160 inputs. Every value is then within
//! [−1, 1] except d_user, which is metres of order 1 on hand-held paths.
//!
//! # Why clips that barely move are skipped
//!
//! The targets are shares of a clip's object path per frame. A hold moves only by tremor: 0.6
//! to 4.7 mm in total over the 360 holds of the procedural training split, where every other
//! action moves at least 23 cm (passes; 37 cm for lifts and moves, 42 cm for circles, 71 cm
//! for throws). The ratios of a hold describe the jitter, not a timing, so clips whose path is
//! shorter than [`MIN_RATIO_PATH_M`] = 5 cm, 10× the longest hold and 4.5× below the shortest
//! pass, are not training examples (1800 of the 2160 training clips remain).

use burn::tensor::{Device, Tensor, TensorData};

use super::{NetError, path_length, ratio_targets, resample_path};
use crate::data::Clip;
use crate::diffusion::mass_feature;

/// The shortest object path, in metres, that a clip must travel to be a RatioNet example (see
/// the module docs).
pub const MIN_RATIO_PATH_M: f64 = 0.05;

/// Inputs per example of a RatioNet over paths of `path_points` points: the residual (3 per
/// point), the mass feature and d_user.
pub fn ratio_input_width(path_points: usize) -> usize {
    3 * path_points + 2
}

/// RatioNet's view of one path: Φ_fix, d_user and the mass (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RatioInput {
    path_fix: Vec<[f64; 3]>,
    length_m: f64,
    mass_feature: f32,
}

impl RatioInput {
    /// Resamples `points` (metres, any number ≥ 2) to `path_points` points for an object of
    /// `mass_kg`.
    ///
    /// # Errors
    ///
    /// As [`resample_path`] for the points, [`NetError::Diffusion`] for a mass that is not
    /// finite and positive.
    pub fn new(points: &[[f64; 3]], mass_kg: f64, path_points: usize) -> Result<Self, NetError> {
        let mass_feature = mass_feature(mass_kg)?;
        let path_fix = resample_path(points, path_points)?;
        Ok(Self {
            length_m: path_length(points),
            path_fix,
            mass_feature,
        })
    }

    /// Φ_fix: the path resampled uniformly in arc length, metres.
    pub fn path_fix(&self) -> &[[f64; 3]] {
        &self.path_fix
    }

    /// d_user: the length of the given path, metres.
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// The network input: residual (Φ_fix − Φ_fix⁰)/d_user point-major, mass feature, d_user;
    /// [`ratio_input_width`] values.
    pub fn features(&self) -> Vec<f32> {
        let start = self.path_fix[0];
        let residual = self
            .path_fix
            .iter()
            .flat_map(|p| (0..3).map(move |c| ((p[c] - start[c]) / self.length_m) as f32));
        let scalars = [self.mass_feature, self.length_m as f32];
        residual.chain(scalars).collect()
    }
}

/// One training example: a clip's object path as a [`RatioInput`] and its ratios r̂ per frame
/// ([`ratio_targets`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RatioExample {
    /// What the network reads.
    pub input: RatioInput,
    /// r̂: r⁰ = 0, then the share of the path travelled in each frame; one per frame.
    pub targets: Vec<f32>,
}

/// The example of `clip`'s object-centre path resampled to `path_points` points, or `None` when
/// the object travels less than [`MIN_RATIO_PATH_M`].
///
/// # Errors
///
/// [`NetError::TooFewPathPoints`] for a clip of one frame or a `path_points` below 2,
/// [`NetError::Diffusion`] for a mass the feature cannot encode.
pub fn ratio_example(clip: &Clip, path_points: usize) -> Result<Option<RatioExample>, NetError> {
    let positions: Vec<[f64; 3]> = clip
        .object_translation()
        .rows()
        .into_iter()
        .map(|row| std::array::from_fn(|c| f64::from(row[c])))
        .collect();
    if positions.len() < 2 {
        let got = positions.len();
        return Err(NetError::TooFewPathPoints { got });
    }
    if path_length(&positions) < MIN_RATIO_PATH_M {
        return Ok(None);
    }
    let targets = ratio_targets(&positions)?
        .iter()
        .map(|&r| r as f32)
        .collect();
    let input = RatioInput::new(&positions, clip.mass_kg(), path_points)?;
    Ok(Some(RatioExample { input, targets }))
}

/// A RatioNet batch.
#[derive(Debug, Clone)]
pub struct RatioBatch {
    /// `[batch, 3 N_fix + 2]`: [`RatioInput::features`] per example.
    pub input: Tensor<2>,
    /// `[batch, frames]`: r̂ per example.
    pub targets: Tensor<2>,
}

/// Stacks `examples` (all of one frame count and path size) into a [`RatioBatch`].
///
/// # Errors
///
/// [`NetError::EmptyBatch`] for no examples, [`NetError::FrameMismatch`] when their frame counts
/// differ, [`NetError::ShapeMismatch`] when their paths have different point counts.
pub fn ratio_batch<'a>(
    examples: impl IntoIterator<Item = &'a RatioExample>,
    device: &Device,
) -> Result<RatioBatch, NetError> {
    let examples: Vec<&RatioExample> = examples.into_iter().collect();
    let first = examples.first().ok_or(NetError::EmptyBatch)?;
    let (frames, points) = (first.targets.len(), first.input.path_fix.len());
    let mut input: Vec<f32> = Vec::with_capacity(examples.len() * ratio_input_width(points));
    let mut targets: Vec<f32> = Vec::with_capacity(examples.len() * frames);
    for (index, example) in examples.iter().enumerate() {
        if example.targets.len() != frames {
            let got = example.targets.len();
            return Err(NetError::FrameMismatch {
                clip: index,
                expected: frames,
                got,
            });
        }
        if example.input.path_fix.len() != points {
            let got = vec![index, example.input.path_fix.len()];
            let expected = "one path point count for all examples of a batch";
            return Err(NetError::ShapeMismatch { expected, got });
        }
        input.extend(example.input.features());
        targets.extend(&example.targets);
    }
    let batch = examples.len();
    let input = TensorData::new(input, [batch, ratio_input_width(points)]);
    let targets = TensorData::new(targets, [batch, frames]);
    Ok(RatioBatch {
        input: Tensor::from_data(input, device), // [batch, 3 N_fix + 2]
        targets: Tensor::from_data(targets, device), // [batch, frames]
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::readback::floats;
    use super::super::test_support::{clip_along, tiny_clips};
    use super::*;
    use crate::action::Action;
    use glam::DVec3;

    #[test]
    fn the_residual_is_scale_free_and_the_length_is_separate() {
        let points = [[1.0, 1.0, 0.0], [1.3, 1.0, 0.0], [1.3, 1.4, 0.0]];
        let doubled = points.map(|p| p.map(|v| 2.0 * v));
        let (a, b) = (
            RatioInput::new(&points, 2.0, 50).unwrap(),
            RatioInput::new(&doubled, 2.0, 50).unwrap(),
        );
        let (fa, fb) = (a.features(), b.features());
        assert_eq!(fa.len(), ratio_input_width(50));
        assert_eq!(fa[..3], [0.0; 3]);
        for (x, y) in fa[..150].iter().zip(&fb[..150]) {
            assert!((x - y).abs() < 1e-6);
        }
        assert_eq!(fa[150], mass_feature(2.0).unwrap());
        assert!((fa[151] - 0.7).abs() < 1e-6 && (fb[151] - 1.4).abs() < 1e-6);
        // The end lies one length's worth of path from the start.
        assert!((fa[147] - 0.3 / 0.7).abs() < 1e-6 && (fa[148] - 0.4 / 0.7).abs() < 1e-6);
    }

    #[test]
    fn clips_become_examples_unless_they_barely_move() {
        let device = Device::flex();
        let clips = tiny_clips(3, 12);
        let examples: Vec<RatioExample> = clips
            .iter()
            .map(|c| ratio_example(c, 40).unwrap().unwrap())
            .collect();
        let batch = ratio_batch(&examples, &device).unwrap();
        assert_eq!(batch.input.dims(), [3, ratio_input_width(40)]);
        assert_eq!(batch.targets.dims(), [3, 12]);
        let targets = floats(batch.targets).unwrap();
        for item in targets.chunks(12) {
            assert_eq!(item[0], 0.0);
            assert!((item.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        }
        let shaking: Vec<DVec3> = (0..12)
            .map(|f| DVec3::new(0.002 * (f % 2) as f64, 1.0, 0.0))
            .collect();
        let hold = clip_along(3.6, Action::Hold, &shaking);
        assert_eq!(ratio_example(&hold, 40).unwrap(), None);
        assert_eq!(ratio_batch(&[], &device).unwrap_err(), NetError::EmptyBatch);
        let short = ratio_example(&tiny_clips(1, 8)[0], 40).unwrap().unwrap();
        let mixed = ratio_batch([&examples[0], &short], &device).unwrap_err();
        assert!(matches!(mixed, NetError::FrameMismatch { clip: 1, .. }));
    }
}
