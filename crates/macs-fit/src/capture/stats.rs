//! Statistics of a captured dataset per mass: how fast, how far and how high the object moves,
//! how the hands hold it, and how deep they penetrate. `macs capture --stats` prints them, and
//! the mass trends they show are what the networks have to learn.

use std::sync::Arc;

use glam::{DQuat, DVec3};
use macs_core::action::Action;
use macs_core::data::Clip;
use macs_core::hand::{HandModel, HandParams, HandPose, HandRegion, HandShape, HandTemplate, Side};
use macs_core::metrics::{
    ObjectMotion, RegionContacts, TREND_SLACK, group_by_mass, is_monotone, object_centres,
};
use macs_core::rotation::Rotation6d;

/// What one clip shows.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ClipStats {
    /// The clip's mass, kg.
    pub mass_kg: f64,
    /// The clip's action.
    pub action: Action,
    /// Largest object speed (central differences), m/s.
    pub peak_speed_m_s: f64,
    /// Largest object acceleration while held (second differences), m/s².
    pub peak_acceleration_m_s2: f64,
    /// Largest distance of the object from where it started, m.
    pub range_m: f64,
    /// Highest rise above the release point during a flight, m (throws only).
    pub apex_m: Option<f64>,
    /// Touching vertices on the palm, summed over held frames and both hands.
    pub palm_contacts: usize,
    /// Touching vertices on the fingertips.
    pub fingertip_contacts: usize,
    /// All touching vertices.
    pub contacts: usize,
    /// Touching vertices in frames where the object flies (should be none).
    pub flight_contacts: usize,
    /// Deepest penetration of a hand vertex, mm.
    pub max_penetration_mm: f64,
    /// Frames where some vertex is more than 5 mm inside.
    pub deep_frames: usize,
    /// Frames in the clip.
    pub frames: usize,
}

/// What the clips of one mass show together.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MassStats {
    /// The mass, kg.
    pub mass_kg: f64,
    /// How many clips.
    pub clips: usize,
    /// Mean of the per-clip peak speed, m/s.
    pub peak_speed_m_s: f64,
    /// Mean of the per-clip peak acceleration, m/s².
    pub peak_acceleration_m_s2: f64,
    /// Mean range of motion, m.
    pub range_m: f64,
    /// Mean throw apex, m (0 without throws).
    pub throw_apex_m: f64,
    /// Share of contacts on the palm.
    pub palm_share: f64,
    /// Share of contacts on the fingertips.
    pub fingertip_share: f64,
    /// Mean per-clip deepest penetration, mm.
    pub mean_max_penetration_mm: f64,
    /// Share of frames with a penetration deeper than 5 mm.
    pub deep_frame_share: f64,
    /// Touching vertices summed over all flight frames (should be 0).
    pub flight_contacts: usize,
}

/// Computes the statistics of `clip`; `template` supplies the hand mesh its shapes apply to.
///
/// Peak speed, peak held acceleration and the contact counts are those of the evaluation
/// metrics ([`macs_core::metrics::ObjectMotion`], [`macs_core::metrics::RegionContacts`]), so
/// the dataset and generated clips are measured alike.
pub fn clip_stats(clip: &Clip, template: &Arc<HandTemplate>) -> ClipStats {
    let n = clip.frames();
    let centres = object_centres(clip);
    let flight = clip.in_flight();
    let motion = ObjectMotion::of_clip(clip);
    let regions = HandRegion::of_vertices(template.weights());
    // A template of another vertex count cannot label this clip's vertices: count no contacts
    // rather than misattribute them.
    let contacts = RegionContacts::of_clip(clip, &regions).unwrap_or_default();
    let mut stats = ClipStats {
        mass_kg: clip.mass_kg(),
        action: clip.action(),
        peak_speed_m_s: motion.peak_speed_m_s,
        peak_acceleration_m_s2: motion.peak_held_acceleration_m_s2,
        range_m: 0.0,
        apex_m: None,
        palm_contacts: contacts.palm,
        fingertip_contacts: contacts.fingertip,
        contacts: contacts.held(),
        flight_contacts: contacts.in_flight,
        max_penetration_mm: 0.0,
        deep_frames: 0,
        frames: n,
    };
    for i in 0..n {
        stats.range_m = stats.range_m.max(centres[i].distance(centres[0]));
        if flight[i] {
            let release = (0..i).rev().find(|&j| !flight[j]).unwrap_or(0);
            let rise = centres[i].y - centres[release].y;
            stats.apex_m = Some(stats.apex_m.unwrap_or(0.0).max(rise));
        }
    }
    let radius = clip.object_radius_m();
    for side in Side::BOTH {
        let h = side as usize;
        let Some(model) = hand_of(clip, template, side) else {
            continue;
        };
        for (i, &centre) in centres.iter().enumerate() {
            let params = params_of(clip, i, h, centre);
            let depth = model
                .pose(&params)
                .vertices()
                .iter()
                .map(|x| radius - x.distance(centre))
                .fold(0.0, f64::max);
            stats.max_penetration_mm = stats.max_penetration_mm.max(1e3 * depth);
            if depth > 0.005 {
                stats.deep_frames += 1;
            }
        }
    }
    stats
}

fn hand_of(clip: &Clip, template: &Arc<HandTemplate>, side: Side) -> Option<HandModel> {
    let shape = HandShape::from_array(clip.shape_of(side).map(f64::from)).ok()?;
    HandModel::new(template.clone(), side, shape).ok()
}

fn params_of(clip: &Clip, frame: usize, hand: usize, centre: DVec3) -> HandParams {
    let t = clip.hand_translation();
    let r = clip.hand_rotation_6d();
    let p = clip.hand_pose();
    let six: [f64; 6] = std::array::from_fn(|c| r[[frame, hand, c]].into());
    HandParams {
        translation: centre
            + DVec3::new(
                t[[frame, hand, 0]].into(),
                t[[frame, hand, 1]].into(),
                t[[frame, hand, 2]].into(),
            ),
        rotation: Rotation6d::from_array(six)
            .to_quat()
            .unwrap_or(DQuat::IDENTITY),
        pose: HandPose::clamped(std::array::from_fn(|k| p[[frame, hand, k]].into())),
    }
}

/// Groups clip statistics by mass, lightest first.
pub fn by_mass(clips: &[ClipStats]) -> Vec<MassStats> {
    group_by_mass(clips, |c| c.mass_kg)
        .into_iter()
        .map(|(mass_kg, of)| {
            let mean = |f: &dyn Fn(&ClipStats) -> f64| {
                of.iter().map(|c| f(c)).sum::<f64>() / of.len().max(1) as f64
            };
            let apexes: Vec<f64> = of.iter().filter_map(|c| c.apex_m).collect();
            let contacts: usize = of.iter().map(|c| c.contacts).sum();
            let frames: usize = of.iter().map(|c| 2 * c.frames).sum();
            MassStats {
                mass_kg,
                clips: of.len(),
                peak_speed_m_s: mean(&|c| c.peak_speed_m_s),
                peak_acceleration_m_s2: mean(&|c| c.peak_acceleration_m_s2),
                range_m: mean(&|c| c.range_m),
                throw_apex_m: apexes.iter().sum::<f64>() / apexes.len().max(1) as f64,
                palm_share: of.iter().map(|c| c.palm_contacts).sum::<usize>() as f64
                    / contacts.max(1) as f64,
                fingertip_share: of.iter().map(|c| c.fingertip_contacts).sum::<usize>() as f64
                    / contacts.max(1) as f64,
                mean_max_penetration_mm: mean(&|c| c.max_penetration_mm),
                deep_frame_share: of.iter().map(|c| c.deep_frames).sum::<usize>() as f64
                    / frames.max(1) as f64,
                flight_contacts: of.iter().map(|c| c.flight_contacts).sum(),
            }
        })
        .collect()
}

/// A statistic that should change monotonically with mass, and in which direction.
#[derive(Debug, Clone, Copy)]
pub struct Trend {
    /// Its name in tables and plots.
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Reads it.
    pub value: fn(&MassStats) -> f64,
    /// True when it should grow with mass.
    pub increasing: bool,
}

/// The trends the capture must show (issue: monotone in mass).
pub const TRENDS: [Trend; 6] = [
    Trend {
        name: "peak speed",
        unit: "m/s",
        value: |m| m.peak_speed_m_s,
        increasing: false,
    },
    Trend {
        name: "peak acceleration",
        unit: "m/s²",
        value: |m| m.peak_acceleration_m_s2,
        increasing: false,
    },
    Trend {
        name: "range of motion",
        unit: "m",
        value: |m| m.range_m,
        increasing: false,
    },
    Trend {
        name: "throw apex",
        unit: "m",
        value: |m| m.throw_apex_m,
        increasing: false,
    },
    Trend {
        name: "palm contact share",
        unit: "",
        value: |m| m.palm_share,
        increasing: true,
    },
    Trend {
        name: "fingertip contact share",
        unit: "",
        value: |m| m.fingertip_share,
        increasing: false,
    },
];

impl Trend {
    /// Whether the trend holds over `stats`, lightest first: never reversed by more than
    /// [`TREND_SLACK`] (0.5 %; light masses share speed- and reach-bound strokes, and differ
    /// only by tremor).
    pub fn holds(&self, stats: &[MassStats]) -> bool {
        let values: Vec<f64> = stats.iter().map(self.value).collect();
        is_monotone(&values, self.increasing, TREND_SLACK)
    }
}
