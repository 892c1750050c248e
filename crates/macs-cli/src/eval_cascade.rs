//! `macs eval --cascade`: the whole pipeline per training mass against held-out ground truth:
//! the hands' keypoints (bone lengths, accelerations), the fitted meshes' contacts (palm share,
//! the paper's m_col, m_dist, m_touch) and the object's peak acceleration.

use std::fmt::Write as _;

use macs::Motion;
use macs::core::action::Action;
use macs::core::data::Clip;
use macs::core::glam::DVec3;
use macs::core::hand::HandRegion;
use macs::core::metrics::{
    AccelerationPool, BoneLengths, KeypointFrame, PlausibilityTally, RegionContacts,
    counts_for_touch, object_centres,
};
use ndarray::Array3;
use serde::{Deserialize, Serialize};

use crate::eval_hand_terms::object_relative;
use crate::eval_motions::OurMotions;
use crate::eval_traj::mean_peaks;

/// One training mass of the cascade table.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CascadeRow {
    mass_kg: f64,
    samples: usize,
    /// Largest deviation of a bone's mean length from the dataset's, mm.
    bone_mean_deviation_mm: f64,
    /// Largest deviation of any bone in any frame from the dataset's range, mm.
    bone_frame_deviation_mm: f64,
    /// W1 between the pooled keypoint accelerations (object-relative), m/s².
    hand_acc_dist_m_s2: f64,
    truth_palm_share: f64,
    generated_palm_share: f64,
    truth_peak_acceleration_m_s2: f64,
    generated_peak_acceleration_m_s2: f64,
    m_col_percent: f64,
    m_dist_mm: f64,
    /// `None` when every clip was a throw.
    m_touch_percent: Option<f64>,
}

/// What the cascade evaluation measured, and what the plots draw from it.
pub struct Cascade<'a> {
    /// One row per training mass.
    pub rows: Vec<CascadeRow>,
    /// Per training mass, ConNet's mean contact probability of each right-hand vertex over
    /// every frame of every motion.
    pub contact_maps: Vec<(f64, Vec<f32>)>,
    /// One motion per action (the first seed) at the heaviest mass, for the frame plots.
    pub examples: Vec<&'a Motion>,
    /// The right hand's rest vertices and normals, for the contact-map plots.
    pub right_hand: (Vec<DVec3>, Vec<DVec3>),
}

/// The cascade table of `ours` for every mass of `truth`, with what the plots draw.
pub fn evaluate<'a>(
    truth: &[Clip],
    masses: &[f64],
    ours: &'a OurMotions,
) -> anyhow::Result<Cascade<'a>> {
    let models = ours.pipeline.hand_models();
    let right = &models[1];
    let right_hand = (
        right.rest_vertices().to_vec(),
        right.rest_normals().to_vec(),
    );
    let regions = HandRegion::of_vertices(models[0].template().weights());
    let (mut rows, mut contact_maps, mut examples) = (Vec::new(), Vec::new(), Vec::new());
    let heaviest = masses.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for &mass in masses {
        let motions: Vec<&Motion> = ours.of_mass(mass).collect();
        let clips: Vec<&Clip> = truth.iter().filter(|c| c.mass_kg() == mass).collect();
        rows.push(row(mass, &clips, &motions, &regions)?);
        contact_maps.push((mass, mean_right_contacts(&motions, right_hand.0.len())));
        if mass == heaviest {
            // The first seed of each action.
            for action in Action::ALL {
                examples.extend(motions.iter().find(|m| m.request.action == action));
            }
        }
    }
    Ok(Cascade {
        rows,
        contact_maps,
        examples,
        right_hand,
    })
}

/// ConNet's contact probability of each right-hand vertex, averaged over every frame of
/// `motions`.
fn mean_right_contacts(motions: &[&Motion], vertices: usize) -> Vec<f32> {
    let mut sum = vec![0.0f64; vertices];
    let mut frames = 0usize;
    for frame in motions.iter().flat_map(|m| &m.contacts) {
        for (total, &p) in sum.iter_mut().zip(&frame[1]) {
            *total += f64::from(p);
        }
        frames += 1;
    }
    sum.into_iter()
        .map(|total| (total / frames.max(1) as f64) as f32)
        .collect()
}

fn row(
    mass_kg: f64,
    truth: &[&Clip],
    motions: &[&Motion],
    regions: &[HandRegion],
) -> anyhow::Result<CascadeRow> {
    let (mut truth_bones, mut our_bones) = (BoneLengths::new(), BoneLengths::new());
    let (mut truth_acc, mut our_acc) = (AccelerationPool::new(), AccelerationPool::new());
    let (mut truth_regions, mut our_regions) =
        (RegionContacts::default(), RegionContacts::default());
    let mut our_peak = 0.0;
    for clip in truth {
        truth_bones.add_sequence(clip.keypoints())?;
        truth_acc.add_clip(clip, KeypointFrame::ObjectRelative);
        truth_regions = truth_regions + RegionContacts::of_clip(clip, regions)?;
    }
    // Over all frames, flight included, as Table 4 measures both: a motion has no flight flags.
    let truth_tracks: Vec<Vec<DVec3>> = truth.iter().map(|clip| object_centres(clip)).collect();
    let fps = truth.first().map_or(macs::FPS, |clip| clip.fps());
    let truth_peak = mean_peaks(&truth_tracks, fps)?.peak_held_acceleration_m_s2;
    let mut tally = PlausibilityTally::new();
    for motion in motions {
        let relative = object_relative_keypoints(motion);
        our_bones.add_sequence(relative.view())?;
        our_acc.add_keypoint_tracks(relative.view(), motion.fps)?;
        our_regions = our_regions + motion.region_contacts(regions)?;
        our_peak += motion.object_motion()?.peak_held_acceleration_m_s2;
        tally.add_clip(
            &motion.measured_contacts()?,
            counts_for_touch(motion.request.action),
        );
    }
    let deviation = our_bones.deviation_from(&truth_bones)?;
    let plausibility = tally.report()?;
    Ok(CascadeRow {
        mass_kg,
        samples: motions.len(),
        bone_mean_deviation_mm: deviation.max_mean_mm,
        bone_frame_deviation_mm: deviation.max_frame_mm,
        hand_acc_dist_m_s2: our_acc.hand_distance(&truth_acc)?,
        truth_palm_share: truth_regions.palm_share(),
        generated_palm_share: our_regions.palm_share(),
        truth_peak_acceleration_m_s2: truth_peak,
        generated_peak_acceleration_m_s2: our_peak / motions.len().max(1) as f64,
        m_col_percent: plausibility.m_col_percent,
        m_dist_mm: plausibility.m_dist_mm,
        m_touch_percent: plausibility.m_touch_percent,
    })
}

/// HandDiff's keypoints of `motion` relative to the object centre, `[frame, 42, xyz]`: the
/// frame clips store them in.
fn object_relative_keypoints(motion: &Motion) -> Array3<f32> {
    object_relative(&motion.object_poses, &motion.keypoints)
}

/// The cascade table in Markdown.
pub fn markdown(rows: &[CascadeRow], sources: &[String]) -> String {
    let mut text = String::from("\n## The whole cascade per training mass\n\n");
    let _ = writeln!(text, "Networks: {}.\n", sources.join(", "));
    text.push_str(
        "| mass (kg) | clips | bone dev. mean / any frame (mm) | hand acc. dist (m/s²) \
         | palm share GT | palm share ours | peak obj. acc. GT | ours (m/s²) | m_col % | m_dist mm \
         | m_touch % |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let touch = r
            .m_touch_percent
            .map_or_else(|| "–".to_owned(), |t| format!("{t:.1}"));
        let _ = writeln!(
            text,
            "| {} | {} | {:.1} / {:.1} | {:.2} | {:.3} | {:.3} | {:.2} | {:.2} | {:.1} | {:.2} | {touch} |",
            r.mass_kg,
            r.samples,
            r.bone_mean_deviation_mm,
            r.bone_frame_deviation_mm,
            r.hand_acc_dist_m_s2,
            r.truth_palm_share,
            r.generated_palm_share,
            r.truth_peak_acceleration_m_s2,
            r.generated_peak_acceleration_m_s2,
            r.m_col_percent,
            r.m_dist_mm,
        );
    }
    text
}
