//! The progress bar every long-running command draws on stderr, so that capture, batch
//! generation and evaluation read alike.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `total` items named `unit` ("clips", "motions"), with elapsed time and ETA.
pub fn bar(total: usize, unit: &str) -> anyhow::Result<ProgressBar> {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, ETA {{eta}}"
        ))
        .context("progress bar template")?
        .progress_chars("=> "),
    );
    Ok(bar)
}
