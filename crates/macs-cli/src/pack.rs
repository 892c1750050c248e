//! `macs pack`: turn the f32 weights `macs train` wrote into the f16 files the project ships
//! (see `macs_core::nets::half_precision_weights` for why), checking each against its config.

use std::path::Path;

use anyhow::{Context, bail};
use macs::core::burn::module::Module;
use macs::core::burn::tensor::Device;
use macs::core::export::write_atomic;
use macs::core::nets::{
    BaselineConfig, ConNetConfig, HandDiffConfig, NetworkConfig, RatioNetConfig, RecognizerConfig,
    TrajDiffConfig, half_precision_weights, load_weights, parse_config,
};

use crate::args::PackArgs;

/// The network folders `macs train` writes, by the network they hold.
const FOLDERS: [(&str, &str); 17] = [
    ("traj", "traj"),
    ("traj_no_mass", "traj"),
    ("traj_no_vel", "traj"),
    ("traj_no_acc", "traj"),
    ("hand", "hand"),
    ("hand_no_mass", "hand"),
    ("hand_no_vel", "hand"),
    ("hand_no_acc", "hand"),
    ("contact", "contact"),
    ("ratio", "ratio"),
    ("recognizer_hands", "recognizer"),
    ("recognizer_trajectory", "recognizer"),
    ("recognizer_motion", "recognizer"),
    ("vae_traj", "baseline"),
    ("vae_hand", "baseline"),
    ("vaegan_traj", "baseline"),
    ("vaegan_hand", "baseline"),
];

pub fn run(args: &PackArgs) -> anyhow::Result<()> {
    // Packing in place would replace the f32 weights, the only copy a later fine-tune or a
    // second pack could start from, with their f16 rounding.
    if let (Ok(from), Ok(out)) = (args.from.canonicalize(), args.out.canonicalize())
        && from == out
    {
        bail!(
            "--out is the --from folder; pack into another folder to keep the f32 weights {} holds",
            args.from.display()
        );
    }
    let device = Device::flex();
    let mut packed = 0;
    for (folder, network) in FOLDERS {
        let from = args.from.join(folder);
        if !from.join("weights.bpk").exists() {
            continue;
        }
        let read = |file: &str| {
            std::fs::read(from.join(file)).with_context(|| format!("reading {folder}/{file}"))
        };
        let (config, weights) = (read("config.json")?, read("weights.bpk")?);
        let half = match network {
            "traj" => half::<TrajDiffConfig, _>(&config, &weights, "traj", |c| c.init(&device))?,
            "hand" => half::<HandDiffConfig, _>(&config, &weights, "hand", |c| c.init(&device))?,
            "contact" => {
                half::<ConNetConfig, _>(&config, &weights, "contact", |c| c.init(&device))?
            }
            "ratio" => half::<RatioNetConfig, _>(&config, &weights, "ratio", |c| c.init(&device))?,
            "recognizer" => {
                half::<RecognizerConfig, _>(&config, &weights, "recognizer", |c| c.init(&device))?
            }
            "baseline" => {
                half::<BaselineConfig, _>(&config, &weights, "baseline", |c| c.init(&device))?
            }
            other => bail!("no packer for the {other} network"),
        };
        let to = args.out.join(folder);
        std::fs::create_dir_all(&to).with_context(|| format!("creating {}", to.display()))?;
        write_atomic(&to.join("config.json"), &config, true)?;
        write_atomic(&to.join("weights.bpk"), &half, true)?;
        copy_if_present(&from, &to, "run.json")?;
        println!(
            "{folder}: {:.1} MB → {:.1} MB",
            weights.len() as f64 / 1e6,
            half.len() as f64 / 1e6
        );
        packed += 1;
    }
    if packed == 0 {
        bail!("{} holds no trained network folders", args.from.display());
    }
    Ok(())
}

/// Loads `weights` into the model `config` describes (so a mismatch fails here, not in a
/// user's game) and re-encodes it at half precision.
fn half<C: NetworkConfig, M: Module>(
    config: &[u8],
    weights: &[u8],
    name: &'static str,
    init: impl Fn(&C) -> M,
) -> anyhow::Result<Vec<u8>> {
    let config: C = parse_config(config, name)?;
    let model = load_weights(init(&config), weights, name)?;
    Ok(half_precision_weights(model, name)?)
}

fn copy_if_present(from: &Path, to: &Path, file: &str) -> anyhow::Result<()> {
    if let Ok(bytes) = std::fs::read(from.join(file)) {
        write_atomic(&to.join(file), &bytes, true)?;
    }
    Ok(())
}
