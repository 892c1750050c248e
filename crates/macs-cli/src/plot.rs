//! PNG plots drawn with plotters into a buffer and encoded by `image`, then written atomically.

use std::path::Path;

use anyhow::{Context, anyhow};
use macs::core::training::LossLog;
use macs::fit::capture::stats::{MassStats, TRENDS};
use plotters::prelude::*;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

pub fn register_font() -> anyhow::Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow!("the embedded font does not load"))
}

/// One panel per trend of [`TRENDS`], value against mass.
pub fn plot_trends(masses: &[MassStats], path: &Path, overwrite: bool) -> anyhow::Result<()> {
    register_font()?;
    let (width, height) = (1200u32, 720u32);
    let mut pixels = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        let panels = root.split_evenly((2, 3));
        let max_mass = masses.iter().map(|m| m.mass_kg).fold(0.0, f64::max) * 1.05;
        for (panel, trend) in panels.iter().zip(TRENDS) {
            let values: Vec<(f64, f64)> = masses
                .iter()
                .map(|m| (m.mass_kg, (trend.value)(m)))
                .collect();
            let top = values.iter().map(|v| v.1).fold(0.0, f64::max).max(1e-6) * 1.15;
            let caption = if trend.unit.is_empty() {
                trend.name.to_owned()
            } else {
                format!("{} ({})", trend.name, trend.unit)
            };
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(0.0..max_mass, 0.0..top)
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .configure_mesh()
                .x_desc("mass (kg)")
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .draw_series(LineSeries::new(values.clone(), BLUE.stroke_width(2)))
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .draw_series(values.iter().map(|&p| Circle::new(p, 4, BLUE.filled())))
                .map_err(|e| anyhow!("{e}"))?;
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    write_png(width, height, pixels, path, overwrite)
}

/// The objective of a training run against the step (log scale), raw and smoothed.
pub fn plot_losses(log: &LossLog, model: &str, path: &Path) -> anyhow::Result<()> {
    register_font()?;
    let points: Vec<(f64, f64)> = log
        .rows()
        .iter()
        .filter_map(|row| {
            let loss = *row.losses.first()?;
            (loss > 0.0).then_some((row.step as f64, loss))
        })
        .collect();
    let Some(&(last_step, _)) = points.last() else {
        return Ok(()); // nothing trained yet
    };
    let mut smoothed = Vec::with_capacity(points.len());
    let mut mean = points[0].1;
    for &(step, loss) in &points {
        mean = 0.98 * mean + 0.02 * loss;
        smoothed.push((step, mean));
    }
    let low = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let high = points.iter().map(|p| p.1).fold(0.0, f64::max);
    let (width, height) = (900u32, 540u32);
    let mut pixels = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        let name = log.names().first().map_or("loss", String::as_str);
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{model}: {name} loss"), ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..last_step.max(1.0), (low * 0.9..high * 1.1).log_scale())
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("step")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        let faint = RGBColor(160, 190, 230);
        chart
            .draw_series(LineSeries::new(points, faint.stroke_width(1)))
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .draw_series(LineSeries::new(smoothed, BLUE.stroke_width(2)))
            .map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    write_png(width, height, pixels, path, true)
}

/// Encodes an RGB buffer as PNG and writes it atomically.
pub fn write_png(
    width: u32,
    height: u32,
    pixels: Vec<u8>,
    path: &Path,
    overwrite: bool,
) -> anyhow::Result<()> {
    let image = image::RgbImage::from_raw(width, height, pixels).context("image buffer size")?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .context("encoding the PNG")?;
    macs::core::export::write_atomic(path, &png, overwrite)?;
    Ok(())
}
