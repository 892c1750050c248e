//! PNG plots drawn with plotters into a buffer and encoded by `image`, then written atomically.

use std::path::Path;

use anyhow::{Context, anyhow};
use macs::fit::capture::stats::{MassStats, TRENDS};
use plotters::prelude::*;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() -> anyhow::Result<()> {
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
    let image = image::RgbImage::from_raw(width, height, pixels).context("image buffer size")?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .context("encoding the PNG")?;
    macs::core::export::write_atomic(path, &png, overwrite)?;
    Ok(())
}
