//! `macs eval --timing`: the paper's Table 5, RatioNet against uniform interpolation on drawn
//! paths.
//!
//! Each held-out clip's object path stands in for a path a user drew: its points say where the
//! object went, its own timing is the ground truth. RatioNet times the path for the clip's mass
//! (the NTT, Eq. 22–24); "Interpolation" places the frames at equal arc length, the timing a
//! path has without RatioNet. acc. dist is the Wasserstein-1 distance between the pooled
//! object-acceleration magnitudes of each against those of the clips themselves.

use std::fmt::Write as _;
use std::path::Path;

use macs::core::burn::tensor::Device;
use macs::core::data::Clip;
use macs::core::metrics::{track_accelerations, wasserstein_1};
use macs::core::nets::{MIN_RATIO_PATH_M, RatioNet, path_length, resample_path};
use ndarray::Array2;
use serde::{Deserialize, Serialize};

use crate::network_files::read_network;

/// Table 5 for one mass, or for all of them (`mass_kg` = `None`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TimingRow {
    pub mass_kg: Option<f64>,
    /// Clips whose path is long enough to time.
    pub clips: usize,
    /// acc. dist of RatioNet's timing, m/s².
    pub ratio_net_m_s2: f64,
    /// acc. dist of equal-arc-length timing, m/s².
    pub interpolation_m_s2: f64,
}

/// The paper's Table 5: (ours, interpolation).
const PAPER_TABLE_5: (f64, f64) = (0.379, 0.447);

/// Accelerations of three timings of one path: the clip's own, RatioNet's, uniform.
#[derive(Default)]
struct Pools {
    truth: Vec<f64>,
    ratio_net: Vec<f64>,
    interpolation: Vec<f64>,
}

/// Table 5 per training mass and pooled, with RatioNet from `weights/ratio` or the shipped one.
pub fn evaluate(truth: &[Clip], masses: &[f64], weights: &Path) -> anyhow::Result<Vec<TimingRow>> {
    let device = Device::flex();
    let ratio = match read_network(weights, "ratio")? {
        Some((config, bytes)) => RatioNet::load(&config, &bytes, &device)?,
        None => macs::weights::ratio_net(&device)?,
    };
    let mut per_mass: Vec<(f64, Pools, usize)> =
        masses.iter().map(|&m| (m, Pools::default(), 0)).collect();
    for clip in truth {
        let Some(entry) = per_mass.iter_mut().find(|(m, _, _)| *m == clip.mass_kg()) else {
            continue;
        };
        let points: Vec<[f64; 3]> = clip
            .object_translation()
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1], r[2]].map(f64::from))
            .collect();
        if path_length(&points) < MIN_RATIO_PATH_M {
            continue;
        }
        let fps = clip.fps();
        let timed = ratio.ntt(&points, clip.mass_kg(), &device)?;
        let uniform = resample_path(&points, points.len())?;
        entry.1.truth.extend(accelerations(&points, fps)?);
        entry.1.ratio_net.extend(accelerations(&timed, fps)?);
        entry.1.interpolation.extend(accelerations(&uniform, fps)?);
        entry.2 += 1;
    }
    let mut rows = Vec::new();
    let mut all = Pools::default();
    let mut clips = 0;
    for (mass, pools, count) in per_mass {
        if count == 0 {
            continue;
        }
        rows.push(row(Some(mass), &pools, count)?);
        all.truth.extend(pools.truth);
        all.ratio_net.extend(pools.ratio_net);
        all.interpolation.extend(pools.interpolation);
        clips += count;
    }
    if clips > 0 {
        rows.push(row(None, &all, clips)?);
    }
    Ok(rows)
}

fn row(mass_kg: Option<f64>, pools: &Pools, clips: usize) -> anyhow::Result<TimingRow> {
    Ok(TimingRow {
        mass_kg,
        clips,
        ratio_net_m_s2: wasserstein_1(&pools.ratio_net, &pools.truth)?,
        interpolation_m_s2: wasserstein_1(&pools.interpolation, &pools.truth)?,
    })
}

fn accelerations(points: &[[f64; 3]], fps: f64) -> anyhow::Result<Vec<f64>> {
    let track = Array2::from_shape_fn((points.len(), 3), |(f, c)| points[f][c] as f32);
    Ok(track_accelerations(track.view(), fps)?)
}

/// Table 5 in Markdown.
pub fn markdown(rows: &[TimingRow]) -> String {
    let mut text = String::from("\n## Table 5: RatioNet against uniform timing of drawn paths\n\n");
    text.push_str(
        "Each held-out clip's object path, timed by RatioNet for its mass or at equal arc \
         length; acc. dist against the clips' own timing (m/s²).\n\n\
         | mass (kg) | paths | acc. dist RatioNet ↓ | acc. dist interpolation |\n|---|---|---|---|\n",
    );
    for row in rows {
        let mass = row
            .mass_kg
            .map_or_else(|| "all".to_owned(), |m| m.to_string());
        let (paper, paper_interpolation) = match row.mass_kg {
            None => (
                format!(" [{}]", PAPER_TABLE_5.0),
                format!(" [{}]", PAPER_TABLE_5.1),
            ),
            Some(_) => (String::new(), String::new()),
        };
        let _ = writeln!(
            text,
            "| {mass} | {} | {:.3}{paper} | {:.3}{paper_interpolation} |",
            row.clips, row.ratio_net_m_s2, row.interpolation_m_s2,
        );
    }
    text
}
