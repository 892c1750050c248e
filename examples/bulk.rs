//! Bulk training data from the library: many requests at once on all cores, each written as
//! NPZ. (`macs generate --count` does the same from the command line, with sharding.)
//!
//! `cargo run --release --example bulk -- out_dir 24`

use std::path::PathBuf;

use macs::core::action::Action;
use macs::export::MotionRecord;
use macs::{Pipeline, Request};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "bulk".into()));
    let count: usize = args.next().map_or(Ok(12), |c| c.parse())?;
    std::fs::create_dir_all(&out)?;
    let pipeline = Pipeline::load_default()?;
    // Masses spread log-uniformly over the capture's five (0.175–4.9 kg), actions in turn, one
    // seed each.
    let requests: Vec<Request> = (0..count)
        .map(|i| {
            let share = i as f64 / count.max(2).saturating_sub(1) as f64;
            let mass_kg = 0.175 * (4.9f64 / 0.175).powf(share);
            let action = Action::ALL[i % Action::ALL.len()];
            Request {
                seed: i as u64,
                ..Request::new(mass_kg, action)
            }
        })
        .collect();
    let started = std::time::Instant::now();
    for (i, motion) in pipeline.synthesize_all(&requests).into_iter().enumerate() {
        let motion = motion?;
        let path = out.join(format!("clip_{i:04}.npz"));
        MotionRecord::of(&motion).write_npz(&path, true)?;
    }
    let minutes = started.elapsed().as_secs_f64() / 60.0;
    println!(
        "{count} clips in {:.1} min ({:.1} clips per minute) into {}",
        minutes,
        count as f64 / minutes,
        out.display()
    );
    Ok(())
}
