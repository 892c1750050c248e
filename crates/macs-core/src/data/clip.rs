//! [`Clip`]: one captured take, validated on construction so that every clip in memory obeys
//! the file format, whether it was generated, converted from a real capture, or read from disk.

use ndarray::{Array, Array1, Array2, Array3, ArrayView1, ArrayView2, ArrayView3, Dimension, s};

use super::check;
use super::contacts::{ContactMap, hand_index};
use super::error::DataError;
use crate::action::Action;
use crate::hand::{DOF_COUNT, KEYPOINT_COUNT, SHAPE_COUNT, Side};

/// Keypoints of both hands per frame: the left hand's 21 (MediaPipe order), then the right's.
pub const TWO_HAND_KEYPOINTS: usize = 2 * KEYPOINT_COUNT;

/// The scalars that describe a take: what was done, with what, by whom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipInfo {
    /// Frames per second (> 0).
    pub fps: f64,
    /// Mass of the object in kilograms (finite, > 0): the conditioning variable of MACS.
    pub mass_kg: f64,
    /// What the hands do with the object.
    pub action: Action,
    /// Subject (performer) id, as listed in the manifest.
    pub subject: u32,
    /// Take number among the subject's takes of the same mass and action.
    pub take: u32,
    /// Seed of the generator run that made the take (0 or any id for a real capture).
    pub seed: u64,
    /// Radius of the object in metres (finite, > 0): its size, and the distance of the
    /// reference vertices from its centre.
    pub object_radius_m: f64,
}

/// The members of a clip as plain arrays, before validation. Build one, then call
/// [`Clip::new`]; [`Clip::into_parts`] gives it back.
///
/// `N` is the frame count, taken from `keypoints`. Hand axes are left (0), right (1).
/// Positions are metres, world frame with Y up; see `docs/dataset.md` for the conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipParts {
    /// The take's scalars.
    pub info: ClipInfo,
    /// `[N, 42, 3]`: world keypoints minus the object centre of the same frame.
    pub keypoints: Array3<f32>,
    /// `[N, 2, 3]`: wrist position relative to the object centre.
    pub hand_translation: Array3<f32>,
    /// `[N, 2, 6]`: world-frame wrist rotation, column 0 then column 1 of its matrix.
    pub hand_rotation_6d: Array3<f32>,
    /// `[N, 2, 23]`: joint angles in radians, in the order of [`crate::hand::DOFS`], within
    /// their limits.
    pub hand_pose: Array3<f32>,
    /// `[2, 4]`: shape factors of each hand (see [`crate::hand::HandShape`]), constant over
    /// the take.
    pub hand_shape: Array2<f32>,
    /// `[N, 3]`: object centre in the world frame.
    pub object_translation: Array2<f32>,
    /// `[N, 6]`: world-frame object rotation, column 0 then column 1 of its matrix.
    pub object_rotation_6d: Array2<f32>,
    /// `[N, 6, 3]`: see [`object_reference_vertices`](super::object_reference_vertices).
    pub object_reference_vertices: Array3<f32>,
    /// Which hand vertices touch the object; its frame count must be `N`.
    pub contacts: ContactMap,
    /// `[N]`: the object is airborne, touched by no hand.
    pub in_flight: Array1<bool>,
    /// `[N]`: grasp support in [0, 1]: 0 held from the sides by fingertips, 1 resting on palms.
    pub support: Array1<f32>,
}

/// One captured take: `N` frames of two hands and an object, with per-vertex contacts.
///
/// A `Clip` always satisfies the format: consistent shapes, finite values, orthonormal 6D
/// rotations, reference vertices that match the object rotation, support in [0, 1]. Arrays are
/// kept in standard (C) layout so that equal clips write identical bytes.
///
/// # Example
/// ```
/// # fn main() -> Result<(), macs_core::data::DataError> {
/// # let clip = macs_core::data::Clip::example(4, 10)?;
/// let bytes = clip.to_npz_bytes()?;
/// let back = macs_core::data::Clip::from_npz_bytes(&bytes)?;
/// assert_eq!(back, clip);
/// println!("{} frames, {:.0}% of the right hand touching in frame 0", back.frames(),
///     100.0 * back.contact_fraction(0, macs_core::hand::Side::Right));
/// # Ok(()) }
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    parts: ClipParts,
}

impl Clip {
    /// Validates `parts` and makes a clip of them.
    ///
    /// The error names the offending member as it is called in the NPZ file.
    pub fn new(parts: ClipParts) -> Result<Clip, DataError> {
        check_scalars(&parts.info)?;
        let frames = check_shapes(&parts)?;
        check_values(&parts)?;
        for frame in 0..frames {
            check_frame(&parts, frame)?;
        }
        Ok(Clip {
            parts: ClipParts {
                keypoints: standard(parts.keypoints),
                hand_translation: standard(parts.hand_translation),
                hand_rotation_6d: standard(parts.hand_rotation_6d),
                hand_pose: standard(parts.hand_pose),
                hand_shape: standard(parts.hand_shape),
                object_translation: standard(parts.object_translation),
                object_rotation_6d: standard(parts.object_rotation_6d),
                object_reference_vertices: standard(parts.object_reference_vertices),
                in_flight: standard(parts.in_flight),
                support: standard(parts.support),
                ..parts
            },
        })
    }

    /// Gives the arrays back, e.g. to edit a clip and validate it again with [`Clip::new`].
    pub fn into_parts(self) -> ClipParts {
        self.parts
    }

    /// The take's scalars.
    pub fn info(&self) -> &ClipInfo {
        &self.parts.info
    }

    /// Number of frames, N.
    pub fn frames(&self) -> usize {
        self.parts.keypoints.dim().0
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.parts.info.fps
    }

    /// Length of the take in seconds, `frames / fps`.
    pub fn duration_s(&self) -> f64 {
        self.frames() as f64 / self.parts.info.fps
    }

    /// Object mass in kilograms.
    pub fn mass_kg(&self) -> f64 {
        self.parts.info.mass_kg
    }

    /// What the hands do.
    pub fn action(&self) -> Action {
        self.parts.info.action
    }

    /// Object radius in metres.
    pub fn object_radius_m(&self) -> f64 {
        self.parts.info.object_radius_m
    }

    /// Number of vertices per hand mesh, V.
    pub fn vertex_count(&self) -> usize {
        self.parts.contacts.vertex_count()
    }

    /// `[frame, keypoint, xyz]`: keypoints relative to the object centre, left hand first.
    pub fn keypoints(&self) -> ArrayView3<'_, f32> {
        self.parts.keypoints.view()
    }

    /// The 42 keypoints of `frame`, relative to the object centre, left hand first.
    ///
    /// # Panics
    /// If `frame >= self.frames()`, like slice indexing.
    pub fn frame_keypoints(&self, frame: usize) -> [[f32; 3]; TWO_HAND_KEYPOINTS] {
        std::array::from_fn(|k| row(self.parts.keypoints.slice(s![frame, k, ..])))
    }

    /// `[frame, hand, xyz]`: wrist position relative to the object centre.
    pub fn hand_translation(&self) -> ArrayView3<'_, f32> {
        self.parts.hand_translation.view()
    }

    /// `[frame, hand, 6]`: world-frame wrist rotation (column 0, then column 1).
    pub fn hand_rotation_6d(&self) -> ArrayView3<'_, f32> {
        self.parts.hand_rotation_6d.view()
    }

    /// `[frame, hand, dof]`: joint angles in radians.
    pub fn hand_pose(&self) -> ArrayView3<'_, f32> {
        self.parts.hand_pose.view()
    }

    /// `[hand, shape]`: shape parameters of each hand.
    pub fn hand_shape(&self) -> ArrayView2<'_, f32> {
        self.parts.hand_shape.view()
    }

    /// `[frame, xyz]`: object centre, world frame, metres.
    pub fn object_translation(&self) -> ArrayView2<'_, f32> {
        self.parts.object_translation.view()
    }

    /// `[frame, 6]`: world-frame object rotation (column 0, then column 1).
    pub fn object_rotation_6d(&self) -> ArrayView2<'_, f32> {
        self.parts.object_rotation_6d.view()
    }

    /// `[frame, vertex, xyz]`: the six rotated template vertices, relative to the centre.
    pub fn object_reference_vertices(&self) -> ArrayView3<'_, f32> {
        self.parts.object_reference_vertices.view()
    }

    /// Per-vertex contacts of both hands.
    pub fn contacts(&self) -> &ContactMap {
        &self.parts.contacts
    }

    /// Whether `vertex` of the `side` hand touches the object in `frame`.
    ///
    /// # Panics
    /// If `frame` or `vertex` is out of range.
    pub fn contact(&self, frame: usize, side: Side, vertex: usize) -> bool {
        self.parts.contacts.get(frame, side, vertex)
    }

    /// Fraction of the `side` hand's vertices touching the object in `frame`.
    ///
    /// # Panics
    /// If `frame` is out of range.
    pub fn contact_fraction(&self, frame: usize, side: Side) -> f64 {
        self.parts.contacts.fraction(frame, side)
    }

    /// `[frame]`: whether the object is airborne (touched by no hand).
    pub fn in_flight(&self) -> ArrayView1<'_, bool> {
        self.parts.in_flight.view()
    }

    /// `[frame]`: grasp support, 0 fingertips from the sides … 1 resting on the palms.
    pub fn support(&self) -> ArrayView1<'_, f32> {
        self.parts.support.view()
    }

    /// The hand shape of one side.
    pub fn shape_of(&self, side: Side) -> [f32; SHAPE_COUNT] {
        row(self.parts.hand_shape.slice(s![hand_index(side), ..]))
    }

    /// A small valid clip with made-up motion, for examples and tests of code that consumes
    /// clips. Deterministic.
    pub fn example(frames: usize, vertex_count: usize) -> Result<Clip, DataError> {
        Clip::new(super::example::example_parts(frames, vertex_count))
    }
}

/// The frame rate, mass and radius are finite and positive.
fn check_scalars(info: &ClipInfo) -> Result<(), DataError> {
    check::positive("fps", info.fps)?;
    check::positive("mass_kg", info.mass_kg)?;
    check::positive("object_radius_m", info.object_radius_m)
}

/// Every member has its shape, with the frame count N of `keypoints`; returns N.
fn check_shapes(parts: &ClipParts) -> Result<usize, DataError> {
    let n = parts.keypoints.dim().0;
    if n == 0 {
        let reason = "a clip needs at least one frame";
        return Err(DataError::bad_value("keypoints", reason));
    }
    check::shape("keypoints", &parts.keypoints, &[n, TWO_HAND_KEYPOINTS, 3])?;
    check::shape("hand_translation", &parts.hand_translation, &[n, 2, 3])?;
    check::shape("hand_rotation_6d", &parts.hand_rotation_6d, &[n, 2, 6])?;
    check::shape("hand_pose", &parts.hand_pose, &[n, 2, DOF_COUNT])?;
    check::shape("hand_shape", &parts.hand_shape, &[2, SHAPE_COUNT])?;
    check::shape("object_translation", &parts.object_translation, &[n, 3])?;
    check::shape("object_rotation_6d", &parts.object_rotation_6d, &[n, 6])?;
    let reference = &parts.object_reference_vertices;
    check::shape("object_reference_vertices", reference, &[n, 6, 3])?;
    check::shape("in_flight", &parts.in_flight, &[n])?;
    check::shape("support", &parts.support, &[n])?;
    // The contact map fixes its own hand axis and byte width; only its frame count can differ.
    let contacts = parts.contacts.packed();
    check::shape("contacts", &contacts, &[n, 2, contacts.dim().2])?;
    let vertex_count = parts.contacts.vertex_count();
    if vertex_count == 0 || u32::try_from(vertex_count).is_err() {
        let reason = format!("{vertex_count}: a hand needs 1 to 2^32 - 1 vertices");
        return Err(DataError::bad_value("vertex_count", reason));
    }
    Ok(n)
}

/// Every float is finite, support lies in [0, 1], hand shapes in their ranges.
fn check_values(parts: &ClipParts) -> Result<(), DataError> {
    check::finite("keypoints", &parts.keypoints)?;
    check::finite("hand_translation", &parts.hand_translation)?;
    check::finite("hand_rotation_6d", &parts.hand_rotation_6d)?;
    check::finite("hand_pose", &parts.hand_pose)?;
    check::finite("hand_shape", &parts.hand_shape)?;
    check::finite("object_translation", &parts.object_translation)?;
    check::finite("object_rotation_6d", &parts.object_rotation_6d)?;
    check::finite(
        "object_reference_vertices",
        &parts.object_reference_vertices,
    )?;
    check::finite("support", &parts.support)?;
    check::unit_interval("support", parts.support.view())?;
    for hand in 0..2 {
        check::hand_shape(hand, row(parts.hand_shape.slice(s![hand, ..])))?;
    }
    Ok(())
}

/// The rotations of `frame` are orthonormal, its joint angles within limits, and its
/// reference vertices those of its object rotation.
fn check_frame(parts: &ClipParts, frame: usize) -> Result<(), DataError> {
    for hand in 0..2 {
        let six = row(parts.hand_rotation_6d.slice(s![frame, hand, ..]));
        let at = || format!("frame {frame}, hand {hand}");
        check::orthonormal_6d("hand_rotation_6d", at, six)?;
        check::hand_pose(frame, hand, row(parts.hand_pose.slice(s![frame, hand, ..])))?;
    }
    let six = row(parts.object_rotation_6d.slice(s![frame, ..]));
    check::orthonormal_6d("object_rotation_6d", || format!("frame {frame}"), six)?;
    let stored =
        std::array::from_fn(|k| row(parts.object_reference_vertices.slice(s![frame, k, ..])));
    let radius_m = parts.info.object_radius_m;
    check::reference_vertices("object_reference_vertices", frame, stored, six, radius_m)
}

/// Copies a 1-D view of known length into an array; shorter views leave zeros (never, after
/// the shape checks).
fn row<const LEN: usize>(view: ArrayView1<'_, f32>) -> [f32; LEN] {
    std::array::from_fn(|i| view.get(i).copied().unwrap_or(0.0))
}

/// `array` in standard (C) layout, copied only if it is not already.
fn standard<A: Clone, D: Dimension>(array: Array<A, D>) -> Array<A, D> {
    if array.is_standard_layout() {
        array
    } else {
        array.as_standard_layout().into_owned()
    }
}
