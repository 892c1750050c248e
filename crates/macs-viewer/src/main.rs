//! `macs-viewer`: drag the mass, watch the hands change how they hold and move the object.
//!
//! With `--screenshot OUT.png` it renders one frame of the same window and exits (for docs and
//! the CI test); with `--benchmark` it measures its own frame rate while motions regenerate.

mod app;
mod automation;
mod background;
mod camera;
mod draw_path;
mod jobs;
mod mass_scale;
mod render;
mod scene;
mod settings;
mod timeline;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::{Arc, Mutex, PoisonError};

use anyhow::{Context as _, anyhow, bail};
use clap::{Parser, ValueEnum};
use macs::core::action::Action;
use macs::{ObjectShape, Pipeline, SamplerChoice, read_drawn_path};

use crate::app::ViewerApp;
use crate::automation::{BenchmarkPlan, Outcome, ScreenshotPlan, Script};
use crate::render::{DEPTH_BITS, SceneRenderer, default_msaa_samples};
use crate::scene::Overlays;
use crate::settings::Settings;

/// The MACS viewer: synthesize and play two hands manipulating an object of a given mass.
#[derive(Debug, Parser)]
#[command(name = "macs-viewer", version, about, allow_negative_numbers = true)]
struct Args {
    /// Object mass in kg (the slider spans 0.05–10).
    #[arg(long, default_value_t = 0.2)]
    mass: f64,
    /// throw, pass, lift, move, circle or hold.
    #[arg(long, default_value = "lift")]
    action: Action,
    /// Seed of the synthesis.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// sphere, box, cone, cylinder, or the path of an OBJ/glTF mesh in metres.
    #[arg(long, default_value = "sphere")]
    object: String,
    /// Sampler: fast (strided DDIM) or ddpm (every step).
    #[arg(long, value_enum, default_value_t = SamplerArg::Fast)]
    sampler: SamplerArg,
    /// Time this drawn path for the mass (CSV of x,y,z lines, or a JSON array), as if drawn in
    /// draw mode.
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Overlays to start with, comma-separated: contacts, skeleton, path (default: path).
    #[arg(long, value_delimiter = ',', value_enum)]
    overlays: Option<Vec<OverlayArg>>,
    /// Multisampling: 1 (off) or 4 samples per pixel, the counts WebGPU guarantees for the
    /// window's formats. Default: 4 on a GPU, 1 on a software renderer (Mesa's lavapipe or
    /// llvmpipe), which draws about twice as fast without it.
    #[arg(long, value_parser = parse_msaa)]
    msaa: Option<u16>,
    /// Start in compare mode with this second mass, kg.
    #[arg(long)]
    compare: Option<f64>,
    /// Render the window to this PNG and exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// The frame the screenshot shows (0 to the clip's last).
    #[arg(long, default_value_t = 45, requires = "screenshot")]
    frame: usize,
    /// Window size in logical pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    size: (f32, f32),
    /// Change the mass through 5, 0.2, 2, 0.5 kg with playback running; print frame rates and
    /// regeneration latencies as JSON, and exit.
    #[arg(long, conflicts_with = "screenshot")]
    benchmark: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OverlayArg {
    Contacts,
    Skeleton,
    Path,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SamplerArg {
    Fast,
    Ddpm,
}

fn parse_msaa(text: &str) -> Result<u16, String> {
    match text.trim().parse::<u16>() {
        Ok(samples @ (1 | 4)) => Ok(samples),
        // 2 and 8 are adapter-specific: on lavapipe wgpu refuses them with a panic.
        _ => Err(format!("{text}: expected 1 or 4")),
    }
}

fn parse_size(text: &str) -> Result<(f32, f32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{text}: expected WIDTHxHEIGHT"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<f32>()
            .ok()
            .filter(|v| (200.0..=8192.0).contains(v))
            .ok_or_else(|| format!("{text}: each side must be 200–8192 pixels"))
    };
    Ok((parse(w)?, parse(h)?))
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(message) => {
            if !message.is_empty() {
                println!("{message}");
            }
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("macs-viewer: {}", macs::describe(error.as_ref()));
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<String> {
    let settings = settings(&args)?;
    let overlays = args.overlays.as_ref().map(|chosen| Overlays {
        contacts: chosen.contains(&OverlayArg::Contacts),
        skeleton: chosen.contains(&OverlayArg::Skeleton),
        path: chosen.contains(&OverlayArg::Path),
    });
    let pipeline = Arc::new(Pipeline::load_default().context("loading the shipped networks")?);
    let outcome: Outcome = Arc::new(Mutex::new(None));
    let script = if let Some(path) = &args.screenshot {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty())
            && !parent.is_dir()
        {
            bail!(
                "--screenshot {}: no directory {}",
                path.display(),
                parent.display()
            );
        }
        if path.is_dir() {
            bail!("--screenshot {}: is a directory", path.display());
        }
        let last = pipeline.frames() - 1;
        if args.frame > last {
            bail!("--frame {}: the clip's frames are 0–{last}", args.frame);
        }
        Some(Script::Screenshot(ScreenshotPlan::new(
            path.clone(),
            args.frame,
            Arc::clone(&outcome),
        )))
    } else if args.benchmark {
        Some(Script::Benchmark(BenchmarkPlan::new(
            vec![5.0, 0.2, 2.0, 0.5],
            Arc::clone(&outcome),
        )))
    } else {
        None
    };
    let scripted = script.is_some();
    let msaa = args.msaa.unwrap_or_else(default_msaa_samples);
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("MACS viewer")
            .with_inner_size([args.size.0, args.size.1]),
        depth_buffer: DEPTH_BITS,
        multisampling: msaa,
        ..Default::default()
    };
    eframe::run_native(
        "macs-viewer",
        options,
        Box::new(move |cc| {
            let mut script = script;
            let render_state = cc
                .wgpu_render_state
                .as_ref()
                .ok_or("eframe started without wgpu")?;
            SceneRenderer::install(render_state, msaa);
            if let Some(Script::Benchmark(plan)) = &mut script {
                plan.record_renderer(&render_state.adapter.get_info(), msaa);
            }
            let ctx = cc.egui_ctx.clone();
            let mut app = ViewerApp::new(
                pipeline,
                settings,
                script,
                Box::new(move || ctx.request_repaint()),
            )?;
            if let Some(overlays) = overlays {
                app.overlays = overlays;
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow!("cannot open the viewer window: {e}"))?;
    if !scripted {
        return Ok(String::new());
    }
    let result = outcome
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .take()
        .unwrap_or_else(|| {
            Err("the window closed before the run finished (is a display available?)".into())
        });
    result.map_err(|e| anyhow!(e))
}

fn settings(args: &Args) -> anyhow::Result<Settings> {
    for (flag, mass) in [("--mass", Some(args.mass)), ("--compare", args.compare)] {
        if let Some(mass) = mass {
            macs::check_mass(mass).with_context(|| format!("{flag} {mass}"))?;
        }
    }
    let object = ObjectShape::named(&args.object).context("--object")?;
    Ok(Settings {
        mass_kg: args.mass,
        compare_mass_kg: args.compare,
        action: args.action,
        seed: args.seed,
        sampler: match args.sampler {
            SamplerArg::Fast => SamplerChoice::Fast,
            SamplerArg::Ddpm => SamplerChoice::Ddpm,
        },
        object,
        trajectory: args
            .trajectory
            .as_deref()
            .map(read_drawn_path)
            .transpose()?,
    })
}
