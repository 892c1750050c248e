//! Per-clip statistics whose dependence on mass MACS has to reproduce: how fast the object
//! moves, how hard it is accelerated while held, and which part of the hands holds it.
//!
//! The synthetic capture reports the same numbers for its dataset
//! (`macs_fit::capture::stats`), through these functions, so generated clips and the data they
//! learned from are measured alike.

use std::ops::Add;

use glam::DVec3;

use super::error::{MetricsError, check_fps};
use crate::data::Clip;
use crate::hand::{HandRegion, Side};

/// The object's peak speed and peak held acceleration in one clip.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObjectMotion {
    /// Largest speed of the object centre by central differences, m/s:
    /// `max |x_{i+1} − x_{i−1}| · fps / 2` over `1 ≤ i ≤ N − 2`.
    pub peak_speed_m_s: f64,
    /// Largest acceleration of the object centre by second differences while held, m/s²:
    /// `max |x_{i+1} − 2 x_i + x_{i−1}| · fps²` over the frames `i` where none of `i − 1`, `i`,
    /// `i + 1` is in flight (as the capture's statistics always measured it). Flight frames
    /// accelerate at g whatever the mass, and a difference across a release or a catch joins
    /// two motions, so either would measure something other than the hands' effort.
    pub peak_held_acceleration_m_s2: f64,
}

impl ObjectMotion {
    /// The object motion of a clip (0 for both with fewer than three frames). A clip is valid
    /// by construction, so this cannot fail.
    pub fn of_clip(clip: &Clip) -> Self {
        let centres = object_centres(clip);
        let in_flight = clip.in_flight();
        motion_of(&centres, |i| in_flight[i], clip.fps())
    }

    /// The object motion of a track of centres (metres) with per-frame flight flags, e.g. a
    /// sampled trajectory that is not a clip (0 for both with fewer than three frames).
    ///
    /// # Errors
    /// [`MetricsError::InvalidFps`], [`MetricsError::SizeMismatch`] when the flags do not
    /// match the frames, [`MetricsError::NonFinite`] for a NaN or infinite centre.
    pub fn of_track(centres: &[DVec3], in_flight: &[bool], fps: f64) -> Result<Self, MetricsError> {
        check_fps(fps)?;
        if in_flight.len() != centres.len() {
            return Err(MetricsError::SizeMismatch {
                what: "in-flight flags (one per frame)",
                expected: centres.len(),
                got: in_flight.len(),
            });
        }
        if let Some(index) = centres.iter().position(|c| !c.is_finite()) {
            return Err(MetricsError::NonFinite {
                what: "object centres",
                index,
            });
        }
        Ok(motion_of(centres, |i| in_flight[i], fps))
    }
}

/// The object centre of every frame of a clip, world frame, metres.
pub fn object_centres(clip: &Clip) -> Vec<DVec3> {
    clip.object_translation()
        .rows()
        .into_iter()
        .map(|row| DVec3::new(row[0].into(), row[1].into(), row[2].into()))
        .collect()
}

fn motion_of(centres: &[DVec3], in_flight: impl Fn(usize) -> bool, fps: f64) -> ObjectMotion {
    let mut motion = ObjectMotion {
        peak_speed_m_s: 0.0,
        peak_held_acceleration_m_s2: 0.0,
    };
    for i in 1..centres.len().saturating_sub(1) {
        let (before, at, after) = (centres[i - 1], centres[i], centres[i + 1]);
        motion.peak_speed_m_s = motion
            .peak_speed_m_s
            .max((after - before).length() * 0.5 * fps);
        if !(in_flight(i - 1) || in_flight(i) || in_flight(i + 1)) {
            let acceleration = (after - 2.0 * at + before) * (fps * fps);
            motion.peak_held_acceleration_m_s2 = motion
                .peak_held_acceleration_m_s2
                .max(acceleration.length());
        }
    }
    motion
}

/// Touching hand vertices of a clip by hand region, summed over frames and both hands.
///
/// Counts add up ([`Add`], [`Sum`](std::iter::Sum)), so shares over a set of clips are shares
/// of the pooled counts: every touching vertex weighs the same, whichever clip it is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct RegionContacts {
    /// Touching palm vertices in frames where the object is held.
    pub palm: usize,
    /// Touching finger (proximal and middle phalanx) vertices in held frames.
    pub finger: usize,
    /// Touching fingertip vertices in held frames.
    pub fingertip: usize,
    /// Touching vertices in frames where the object flies (a plausible clip has none).
    pub in_flight: usize,
}

impl RegionContacts {
    /// Counts the contacts of `clip`; `regions` gives the region of every hand vertex, e.g.
    /// [`HandRegion::of_vertices`] of the template the clip's hands were made from (the same
    /// for both hands: the left hand is the mirrored right).
    ///
    /// # Errors
    /// [`MetricsError::SizeMismatch`] when `regions` has not one entry per vertex of the
    /// clip's hands.
    pub fn of_clip(clip: &Clip, regions: &[HandRegion]) -> Result<Self, MetricsError> {
        if regions.len() != clip.vertex_count() {
            return Err(MetricsError::SizeMismatch {
                what: "hand regions (one per hand vertex)",
                expected: clip.vertex_count(),
                got: regions.len(),
            });
        }
        let mut counts = Self::default();
        let flight = clip.in_flight();
        for frame in 0..clip.frames() {
            for side in Side::BOTH {
                if flight[frame] {
                    counts.in_flight += clip.contacts().count(frame, side);
                    continue;
                }
                for (v, region) in regions.iter().enumerate() {
                    if clip.contact(frame, side, v) {
                        match region {
                            HandRegion::Palm => counts.palm += 1,
                            HandRegion::Finger => counts.finger += 1,
                            HandRegion::Fingertip => counts.fingertip += 1,
                        }
                    }
                }
            }
        }
        Ok(counts)
    }

    /// Touching vertices in held frames, all regions.
    pub fn held(&self) -> usize {
        self.palm + self.finger + self.fingertip
    }

    /// The palm's share of the held contacts, in [0, 1]; 0 when nothing touches.
    pub fn palm_share(&self) -> f64 {
        share(self.palm, self.held())
    }

    /// The fingertips' share of the held contacts, in [0, 1]; 0 when nothing touches.
    pub fn fingertip_share(&self) -> f64 {
        share(self.fingertip, self.held())
    }
}

/// `part / whole`, 0 for an empty whole (no contacts have no palm share to speak of, and the
/// trends are then visibly broken rather than NaN).
fn share(part: usize, whole: usize) -> f64 {
    part as f64 / whole.max(1) as f64
}

impl Add for RegionContacts {
    type Output = Self;

    fn add(self, other: Self) -> Self {
        Self {
            palm: self.palm + other.palm,
            finger: self.finger + other.finger,
            fingertip: self.fingertip + other.fingertip,
            in_flight: self.in_flight + other.in_flight,
        }
    }
}

impl std::iter::Sum for RegionContacts {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::default(), Add::add)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
pub(crate) mod tests {
    use ndarray::{Array1, Array2};

    use super::*;
    use crate::data::{Clip, ContactMap};

    /// A copy of `clip` whose object follows `centre(t)` (metres, t in seconds), with the
    /// given flight flags and contacts set by `touching(frame, side, vertex)`.
    pub(crate) fn build_clip(
        clip: &Clip,
        mass_kg: f64,
        centre: impl Fn(f64) -> DVec3,
        in_flight: impl Fn(usize) -> bool,
        touching: impl Fn(usize, Side, usize) -> bool,
    ) -> Clip {
        let mut parts = clip.clone().into_parts();
        parts.info.mass_kg = mass_kg;
        let (frames, fps) = (clip.frames(), clip.fps());
        parts.object_translation =
            Array2::from_shape_fn((frames, 3), |(i, c)| centre(i as f64 / fps)[c] as f32);
        parts.in_flight = Array1::from_shape_fn(frames, in_flight);
        let vertices = clip.vertex_count();
        let mut contacts = ContactMap::new(frames, vertices);
        for i in 0..frames {
            for side in Side::BOTH {
                for v in 0..vertices {
                    contacts.set(i, side, v, touching(i, side, v));
                }
            }
        }
        parts.contacts = contacts;
        Clip::new(parts).unwrap()
    }

    #[test]
    fn motion_of_a_parabola_and_a_line() {
        let base = Clip::example(31, 6).unwrap();
        let (a, v) = (DVec3::new(0.0, -2.0, 0.0), DVec3::new(0.5, 0.0, 0.0));
        let clip = build_clip(
            &base,
            1.0,
            |t| v * t + 0.5 * a * t * t,
            |_| false,
            |_, _, _| false,
        );
        let motion = ObjectMotion::of_clip(&clip);
        // Centred speed of frame 29 at t = 29/30 s, exact for a parabola.
        let t = 29.0 / base.fps();
        let expected_speed = (v + a * t).length();
        assert!(
            (motion.peak_speed_m_s - expected_speed).abs() < 1e-4,
            "{motion:?}"
        );
        assert!(
            (motion.peak_held_acceleration_m_s2 - 2.0).abs() < 1e-2,
            "{motion:?}"
        );
        // Flying frames do not count towards the acceleration.
        let flying = build_clip(
            &base,
            1.0,
            |t| v * t + 0.5 * a * t * t,
            |_| true,
            |_, _, _| false,
        );
        assert_eq!(
            ObjectMotion::of_clip(&flying).peak_held_acceleration_m_s2,
            0.0
        );
        assert_eq!(
            ObjectMotion::of_clip(&flying).peak_speed_m_s,
            motion.peak_speed_m_s
        );
        let centres = object_centres(&clip);
        let flags = vec![false; centres.len()];
        assert_eq!(
            ObjectMotion::of_track(&centres, &flags, clip.fps()).unwrap(),
            motion
        );
        assert!(matches!(
            ObjectMotion::of_track(&centres, &flags[1..], 30.0),
            Err(MetricsError::SizeMismatch { .. })
        ));
        assert!(ObjectMotion::of_track(&centres, &flags, f64::NAN).is_err());
    }

    #[test]
    fn contacts_are_counted_by_region_and_flight() {
        let base = Clip::example(4, 6).unwrap();
        let regions = [
            HandRegion::Palm,
            HandRegion::Palm,
            HandRegion::Finger,
            HandRegion::Fingertip,
            HandRegion::Fingertip,
            HandRegion::Fingertip,
        ];
        // Frame 3 flies; every vertex touches in every frame.
        let clip = build_clip(&base, 1.0, |_| DVec3::ZERO, |i| i == 3, |_, _, _| true);
        let counts = RegionContacts::of_clip(&clip, &regions).unwrap();
        let held_frames_times_hands = 3 * 2;
        assert_eq!(
            counts,
            RegionContacts {
                palm: 2 * held_frames_times_hands,
                finger: held_frames_times_hands,
                fingertip: 3 * held_frames_times_hands,
                in_flight: 2 * 6,
            }
        );
        assert_eq!(counts.held(), 36);
        assert!((counts.palm_share() - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(counts.fingertip_share(), 0.5);
        assert_eq!(
            [counts, counts].into_iter().sum::<RegionContacts>().palm,
            24
        );
        assert_eq!(RegionContacts::default().palm_share(), 0.0);
        assert!(matches!(
            RegionContacts::of_clip(&clip, &regions[1..]),
            Err(MetricsError::SizeMismatch { .. })
        ));
    }
}
