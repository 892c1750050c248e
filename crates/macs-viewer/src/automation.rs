//! Unattended runs of the real window: `--screenshot` (renders, saves a PNG, exits) and
//! `--benchmark` (measures frame rate and regeneration latency while slider changes run).
//!
//! Both drive the same [`ViewerApp`] a user sees, so a screenshot shows exactly the UI, and the
//! benchmark times exactly its code paths.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use egui::{ColorImage, Context, ViewportCommand};
use macs::core::export::write_atomic;

use crate::app::ViewerApp;
use crate::jobs::{Progress, Slot};

/// Longest a script waits for its motions before giving up.
const TIMEOUT: Duration = Duration::from_secs(300);

/// How long a requested screenshot may take to arrive. egui drops the request without a word
/// for a zero-sized window or a surface format it cannot read back, and the run must not wait
/// for it for ever.
const CAPTURE_TIMEOUT: Duration = Duration::from_secs(30);

/// What a script reports when the window closes: a message, or why it failed.
pub type Outcome = Arc<Mutex<Option<Result<String, String>>>>;

/// A scripted run.
pub enum Script {
    /// Save one PNG.
    Screenshot(ScreenshotPlan),
    /// Measure and print a JSON report.
    Benchmark(BenchmarkPlan),
}

impl Script {
    /// One UI frame of the script.
    pub fn step(&mut self, app: &mut ViewerApp, ctx: &Context) {
        match self {
            Script::Screenshot(plan) => plan.step(app, ctx),
            Script::Benchmark(plan) => plan.step(app, ctx),
        }
    }
}

fn finish(outcome: &Outcome, ctx: &Context, result: Result<String, String>) {
    let mut slot = outcome.lock().unwrap_or_else(PoisonError::into_inner);
    if slot.is_none() {
        *slot = Some(result);
    }
    ctx.send_viewport_cmd(ViewportCommand::Close);
}

/// The slots a run of `app` shows.
fn wanted_slots(app: &ViewerApp) -> Vec<Slot> {
    [Slot::Main, Slot::Compare]
        .into_iter()
        .filter(|&slot| app.settings.request(slot).is_some())
        .collect()
}

/// Why the shown motions are not (yet) those asked for: `Err` for a failed synthesis,
/// `Ok(false)` while one is still running.
fn motions_ready(app: &ViewerApp) -> Result<bool, String> {
    let mut ready = true;
    for slot in wanted_slots(app) {
        if let Some(error) = &app.errors[slot as usize] {
            return Err(error.clone());
        }
        ready &= app.shown[slot as usize].is_some() && app.progress(slot) == Progress::Idle;
    }
    Ok(ready)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Waiting,
    /// Frames left to draw before capturing, so the view has settled on the frame.
    Settling(u32),
    /// The screenshot was asked for at this instant.
    Requested(Instant),
}

/// `--screenshot`: wait for the motions, put the playhead on `frame`, capture the window.
pub struct ScreenshotPlan {
    path: PathBuf,
    frame: usize,
    phase: Phase,
    started: Instant,
    outcome: Outcome,
}

impl ScreenshotPlan {
    /// A plan to save frame `frame` to `path`; the result lands in `outcome`.
    pub fn new(path: PathBuf, frame: usize, outcome: Outcome) -> Self {
        Self {
            path,
            frame,
            phase: Phase::Waiting,
            started: Instant::now(),
            outcome,
        }
    }

    fn step(&mut self, app: &mut ViewerApp, ctx: &Context) {
        let timed_out = match self.phase {
            Phase::Requested(at) => (at.elapsed() > CAPTURE_TIMEOUT)
                .then_some("the window never delivered the screenshot it was asked for"),
            _ => (self.started.elapsed() > TIMEOUT).then_some("timed out waiting for the motion"),
        };
        if let Some(message) = timed_out {
            return finish(&self.outcome, ctx, Err(message.into()));
        }
        match self.phase {
            Phase::Waiting => match motions_ready(app) {
                Err(error) => finish(&self.outcome, ctx, Err(error)),
                Ok(false) => {}
                Ok(true) => {
                    app.timeline.pause();
                    app.timeline.seek_frame(self.frame);
                    self.phase = Phase::Settling(3);
                }
            },
            Phase::Settling(0) => {
                let (path, outcome, ctx2) =
                    (self.path.clone(), Arc::clone(&self.outcome), ctx.clone());
                let callback = egui::ScreenshotCallback::new(move |image: Arc<ColorImage>| {
                    let result =
                        save_png(&image, &path).map(|()| format!("wrote {}", path.display()));
                    finish(&outcome, &ctx2, result);
                    ctx2.request_repaint();
                });
                ctx.send_viewport_cmd(ViewportCommand::Screenshot(callback));
                self.phase = Phase::Requested(Instant::now());
            }
            Phase::Settling(n) => self.phase = Phase::Settling(n - 1),
            Phase::Requested(_) => {}
        }
    }
}

/// Encodes `image` as PNG and writes it atomically (a temporary file, then a rename).
fn save_png(image: &ColorImage, path: &std::path::Path) -> Result<(), String> {
    let [width, height] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let buffer = image::RgbaImage::from_raw(width as u32, height as u32, rgba)
        .ok_or("the screenshot has the wrong number of pixels")?;
    let mut png = Vec::new();
    buffer
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| format!("cannot encode the screenshot: {e}"))?;
    write_atomic(path, &png, true).map_err(|e| e.to_string())
}

/// `--benchmark`: with playback running, changes the mass a few times and measures how long
/// each new motion takes to appear and how fast the UI draws meanwhile.
pub struct BenchmarkPlan {
    masses_kg: Vec<f64>,
    next: usize,
    /// When the current mass was set, and when the previous frame ran.
    changed_at: Option<Instant>,
    last_frame: Option<Instant>,
    busy_intervals_s: Vec<f64>,
    idle_intervals_s: Vec<f64>,
    idle_until: Option<Instant>,
    latencies: Vec<Latency>,
    /// The adapter and multisampling the frames were drawn with, for the report.
    renderer: serde_json::Value,
    started: Instant,
    outcome: Outcome,
}

#[derive(Debug, Clone, serde::Serialize)]
struct Latency {
    mass_kg: f64,
    /// From the setting change to the first frame that draws the new motion.
    shown_s: f64,
    /// The synthesis alone (submission to result).
    synthesis_s: f64,
}

impl BenchmarkPlan {
    /// Changes the mass to each of `masses_kg` in turn.
    pub fn new(masses_kg: Vec<f64>, outcome: Outcome) -> Self {
        Self {
            masses_kg,
            next: 0,
            changed_at: None,
            last_frame: None,
            busy_intervals_s: Vec::new(),
            idle_intervals_s: Vec::new(),
            idle_until: None,
            latencies: Vec::new(),
            renderer: serde_json::Value::Null,
            started: Instant::now(),
            outcome,
        }
    }

    /// Names the adapter and sample count in the report, so that figures from a GPU and a
    /// software renderer, or with and without MSAA, are not mixed up.
    pub fn record_renderer(&mut self, adapter: &egui_wgpu::wgpu::AdapterInfo, msaa_samples: u16) {
        self.renderer = serde_json::json!({
            "adapter": egui_wgpu::adapter_info_summary(adapter),
            "device_type": format!("{:?}", adapter.device_type),
            "msaa_samples": msaa_samples,
        });
    }

    fn step(&mut self, app: &mut ViewerApp, ctx: &Context) {
        let now = Instant::now();
        let interval = self.last_frame.map(|t| (now - t).as_secs_f64());
        self.last_frame = Some(now);
        if self.started.elapsed() > TIMEOUT {
            return finish(&self.outcome, ctx, Err("benchmark timed out".into()));
        }
        let ready = match motions_ready(app) {
            Err(error) => return finish(&self.outcome, ctx, Err(error)),
            Ok(ready) => ready,
        };
        app.timeline.play();
        match self.changed_at {
            Some(changed) => {
                if let Some(dt) = interval {
                    self.busy_intervals_s.push(dt);
                }
                let shown = app.shown[0]
                    .as_ref()
                    .filter(|s| s.clip.motion().request.mass_kg == self.masses_kg[self.next - 1]);
                if let Some(shown) = shown {
                    self.latencies.push(Latency {
                        mass_kg: self.masses_kg[self.next - 1],
                        shown_s: (now - changed).as_secs_f64(),
                        synthesis_s: shown.latency_s,
                    });
                    self.changed_at = None;
                    self.idle_until = Some(now + Duration::from_secs(1));
                }
            }
            None if !ready => {}
            None => {
                if let (Some(until), Some(dt)) = (self.idle_until, interval)
                    && now < until
                {
                    self.idle_intervals_s.push(dt);
                    return;
                }
                if self.next == self.masses_kg.len() {
                    return finish(&self.outcome, ctx, Ok(self.report()));
                }
                app.settings.mass_kg = self.masses_kg[self.next];
                self.next += 1;
                self.changed_at = Some(now);
            }
        }
    }

    fn report(&self) -> String {
        let fps = |intervals: &[f64]| {
            let mut sorted = intervals.to_vec();
            sorted.sort_by(f64::total_cmp);
            let pick = |q: f64| {
                sorted
                    .get(((sorted.len() as f64 - 1.0) * q) as usize)
                    .copied()
            };
            serde_json::json!({
                "frames": sorted.len(),
                "mean_fps": sorted.len() as f64 / sorted.iter().sum::<f64>().max(1e-9),
                "median_fps": pick(0.5).map(|s| 1.0 / s),
                "p95_frame_ms": pick(0.95).map(|s| s * 1000.0),
            })
        };
        serde_json::to_string_pretty(&serde_json::json!({
            "renderer": self.renderer,
            "while_synthesizing": fps(&self.busy_intervals_s),
            "idle_playback": fps(&self.idle_intervals_s),
            "regenerations": self.latencies,
        }))
        .unwrap_or_default()
    }
}
