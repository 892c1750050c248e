//! `macs eval --plots DIR`: the figures beside the tables.
//!
//! - `accelerations.png`: per training mass, the histogram of object-acceleration magnitudes of
//!   the held-out clips and of TrajDiff's samples (what acc. dist compares);
//! - `contacts.png`: ConNet's mean contact probability on the right hand's palm side, lightest
//!   against heaviest mass (the paper's Fig. 7, left);
//! - `frames.png`: one frame per action at the heaviest mass, seen from the front: the object,
//!   its path and both hands' keypoint skeletons.

use std::path::Path;

use anyhow::anyhow;
use macs::Motion;
use macs::core::action::Action;
use macs::core::glam::DVec3;
use macs::core::hand::KEYPOINT_COUNT;
use macs::core::metrics::keypoint_parents;
use plotters::prelude::*;

use crate::eval_traj::AccelerationPools;
use crate::plot::{register_font, write_png};

/// Histograms of object-acceleration magnitudes, one panel per mass.
pub fn plot_accelerations(pools: &[AccelerationPools], path: &Path) -> anyhow::Result<()> {
    register_font()?;
    let (width, height) = (300 * pools.len().max(1) as u32, 360u32);
    let mut pixels = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        let panels = root.split_evenly((1, pools.len().max(1)));
        for (panel, pool) in panels.iter().zip(pools) {
            let top = percentile(&pool.truth_m_s2, 0.99)
                .max(percentile(&pool.ours_m_s2, 0.99))
                .max(1e-3);
            let (truth, ours) = (
                histogram(&pool.truth_m_s2, top),
                histogram(&pool.ours_m_s2, top),
            );
            let peak = truth.iter().chain(&ours).map(|b| b.1).fold(0.0, f64::max) * 1.1;
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{} kg", pool.mass_kg), ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(34)
                .y_label_area_size(44)
                .build_cartesian_2d(0.0..top, 0.0..peak.max(1e-6))
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .configure_mesh()
                .x_desc("|a| (m/s²)")
                .x_labels(5)
                .y_desc("share")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(|e| anyhow!("{e}"))?;
            for (bins, colour, label) in [(truth, BLACK, "ground truth"), (ours, RED, "TrajDiff")] {
                chart
                    .draw_series(LineSeries::new(bins, colour.stroke_width(2)))
                    .map_err(|e| anyhow!("{e}"))?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(|e| anyhow!("{e}"))?;
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    write_png(width, height, pixels, path, true)
}

/// Share of `values` per bin of 40 over [0, `top`], as (bin centre, share) for a line plot.
fn histogram(values: &[f64], top: f64) -> Vec<(f64, f64)> {
    const BINS: usize = 40;
    let mut counts = [0usize; BINS];
    for &v in values {
        let bin = ((v / top) * BINS as f64).floor();
        if (0.0..BINS as f64).contains(&bin) {
            counts[bin as usize] += 1;
        }
    }
    let total = values.len().max(1) as f64;
    (0..BINS)
        .map(|b| {
            (
                (b as f64 + 0.5) * top / BINS as f64,
                counts[b] as f64 / total,
            )
        })
        .collect()
}

/// The `q`-quantile of `values` (0 for none).
fn percentile(values: &[f64], q: f64) -> f64 {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    sorted
        .get(((sorted.len() as f64 - 1.0) * q).round().max(0.0) as usize)
        .copied()
        .unwrap_or(0.0)
}

/// The right hand's palm-side rest vertices coloured by contact probability, lightest and
/// heaviest mass side by side.
pub fn plot_contact_maps(
    maps: &[(f64, Vec<f32>)],
    (vertices, normals): &(Vec<DVec3>, Vec<DVec3>),
    path: &Path,
) -> anyhow::Result<()> {
    register_font()?;
    let (Some(light), Some(heavy)) = (maps.first(), maps.last()) else {
        return Ok(());
    };
    let (width, height) = (800u32, 560u32);
    let mut pixels = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        let panels = root.split_evenly((1, 2));
        let (x_range, y_range) = bounds(vertices.iter().map(|v| (v.x, v.y)));
        for (panel, (mass, probabilities)) in panels.iter().zip([light, heavy]) {
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("{mass} kg: ConNet contact probability"),
                    ("sans-serif", 18),
                )
                .margin(10)
                .build_cartesian_2d(x_range.clone(), y_range.clone())
                .map_err(|e| anyhow!("{e}"))?;
            // The palm faces −Z in the hand frame: draw the palmar vertices, back to front.
            let mut palmar: Vec<usize> = (0..vertices.len())
                .filter(|&v| normals[v].z < 0.0)
                .collect();
            palmar.sort_by(|&a, &b| vertices[b].z.total_cmp(&vertices[a].z));
            chart
                .draw_series(palmar.into_iter().map(|v| {
                    let p = f64::from(probabilities.get(v).copied().unwrap_or(0.0)).clamp(0.0, 1.0);
                    let colour = RGBColor(
                        (200.0 + 55.0 * p) as u8,
                        (200.0 * (1.0 - p)) as u8,
                        (200.0 * (1.0 - p)) as u8,
                    );
                    Circle::new((vertices[v].x, vertices[v].y), 3, colour.filled())
                }))
                .map_err(|e| anyhow!("{e}"))?;
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    write_png(width, height, pixels, path, true)
}

/// One frame per action seen from the front (x across, height y up): the object's outline at
/// its size, its whole path as a line, and both hands' keypoint skeletons.
pub fn plot_frames(examples: &[&Motion], path: &Path) -> anyhow::Result<()> {
    register_font()?;
    let (width, height) = (1200u32, 760u32);
    let mut pixels = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        let panels = root.split_evenly((2, 3));
        let parents = keypoint_parents();
        for (panel, action) in panels.iter().zip(Action::ALL) {
            let Some(motion) = examples.iter().find(|m| m.request.action == action) else {
                continue;
            };
            let frame = motion.frame_count() / 2;
            let front_view = |p: DVec3| (p.x, p.y);
            let path_points: Vec<(f64, f64)> = motion
                .object_poses
                .iter()
                .map(|pose| front_view(pose.translation))
                .collect();
            let hands = motion.keypoints[frame];
            let centre = motion.object_poses[frame].translation;
            let outline: Vec<(f64, f64)> = (0..48)
                .map(|k| {
                    let angle = std::f64::consts::TAU * f64::from(k) / 48.0;
                    let offset = DVec3::new(angle.cos(), angle.sin(), 0.0) * motion.object.size_m();
                    front_view(centre + offset)
                })
                .collect();
            let (x_range, y_range) = bounds(
                path_points
                    .iter()
                    .copied()
                    .chain(outline.iter().copied())
                    .chain(hands.iter().flatten().map(|&p| front_view(p))),
            );
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!(
                        "{} at {} kg, frame {frame}",
                        action.name(),
                        motion.request.mass_kg
                    ),
                    ("sans-serif", 18),
                )
                .margin(10)
                .build_cartesian_2d(x_range, y_range)
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .draw_series(LineSeries::new(path_points, RGBColor(150, 150, 150)))
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .draw_series([Polygon::new(outline, BLUE.mix(0.25).filled())])
                .map_err(|e| anyhow!("{e}"))?;
            for (hand, colour) in hands
                .iter()
                .zip([RGBColor(200, 90, 30), RGBColor(30, 140, 60)])
            {
                let bones = (1..KEYPOINT_COUNT).filter_map(|j| {
                    parents[j].map(|parent| {
                        PathElement::new(
                            [front_view(hand[parent]), front_view(hand[j])],
                            colour.stroke_width(2),
                        )
                    })
                });
                chart.draw_series(bones).map_err(|e| anyhow!("{e}"))?;
            }
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    write_png(width, height, pixels, path, true)
}

/// Square ranges around `points` with a 10 % margin, so distances look the same along both axes.
fn bounds(
    points: impl Iterator<Item = (f64, f64)>,
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (mut low, mut high) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for (x, y) in points {
        low = (low.0.min(x), low.1.min(y));
        high = (high.0.max(x), high.1.max(y));
    }
    if !low.0.is_finite() {
        return (-1.0..1.0, -1.0..1.0);
    }
    let half = ((high.0 - low.0).max(high.1 - low.1) / 2.0).max(0.05) * 1.1;
    let centre = ((low.0 + high.0) / 2.0, (low.1 + high.1) / 2.0);
    (
        centre.0 - half..centre.0 + half,
        centre.1 - half..centre.1 + half,
    )
}
