//! The evaluation metrics of the paper's Sec. 4.1 and supplementary D, with the exact
//! definitions and numbers used written on each item.
//!
//! - Physical plausibility (Table 2): [`measure_frame`] reduces a frame of hand vertices to its
//!   deepest penetration and smallest distance ([`FrameContact`]); a [`PlausibilityTally`]
//!   sums frames over clips into m_col, m_dist and m_touch ([`Plausibility`]), with the paper's
//!   5 mm thresholds ([`COLLISION_DEPTH_MM`], [`TOUCH_DISTANCE_MM`]).
//! - Acceleration distribution distance, "acc. dist." (Tables 3–5): second-difference
//!   accelerations pooled in an [`AccelerationPool`], compared by the exact 1-D
//!   [`wasserstein_1`].
//! - Bone lengths of keypoint sequences ([`BoneLengths`]) and their deviation from a reference
//!   set ([`BoneDeviation`], 5 mm tolerance).
//! - Diversity and multimodality (Table 1): [`variety`] of motion-feature vectors, Guo et al.'s
//!   definitions with repeated seeded draws ([`DiversityOptions`], [`Variety`]).
//! - Whether a throw lets go: [`wrist_opening_m`], how far the nearer wrist falls behind the
//!   object over a motion.
//! - The mass probe standing in for the user study: [`heavier_choice_percent`].
//! - Mass trends ([`mass_trends`]): per-mass peak speed, peak held acceleration and palm
//!   contact share, and whether they move with mass as physics says ([`TrendStatistic`]).
//!
//! Each submodule's documentation gives its definitions in full; everything is also
//! re-exported here. Everything is deterministic; inputs a metric cannot measure are a
//! [`MetricsError`].

pub mod acceleration;
pub mod bones;
pub mod contact;
pub mod diversity;
mod error;
pub mod mass_probe;
pub mod mass_trend;
pub mod motion;
pub mod plausibility;
pub mod release;
pub mod wasserstein;

pub use acceleration::{AccelerationPool, KeypointFrame, point_accelerations, track_accelerations};
pub use bones::{
    BONE_LENGTH_TOLERANCE_MM, BONES_PER_HAND, BoneDeviation, BoneLengths, BoneStats,
    TWO_HAND_BONES, keypoint_parents, two_hand_bones,
};
pub use contact::{
    COLLISION_DEPTH_MM, FrameContact, MM_PER_M, TOUCH_DISTANCE_MM, check_frame_counts,
    measure_frame, measure_frames,
};
pub use diversity::{ActionSpread, DiversityOptions, Spread, Variety, variety};
pub use error::MetricsError;
pub use mass_probe::heavier_choice_percent;
pub use mass_trend::{
    ClipTrend, MassTrendPoint, TREND_SLACK, TrendStatistic, group_by_mass, is_monotone, mass_trends,
};
pub use motion::{ObjectMotion, RegionContacts, object_centres};
pub use plausibility::{Plausibility, PlausibilityTally, counts_for_touch};
pub use release::wrist_opening_m;
pub use wasserstein::wasserstein_1;
