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
use crate::train::{NO_MASS_SUFFIX, Network, WITHOUT_SUFFIXES};

/// The network a folder of that name holds, or `None` for a name `macs train` never writes.
fn network_of(folder: &str) -> Option<Network> {
    let suffixes = std::iter::once(NO_MASS_SUFFIX).chain(WITHOUT_SUFFIXES.map(|(_, s)| s));
    Network::ALL.into_iter().find(|network| {
        let Some(mut rest) = folder.strip_prefix(network.folder()) else {
            return false;
        };
        for suffix in suffixes.clone() {
            rest = rest.strip_prefix(suffix).unwrap_or(rest);
        }
        rest.is_empty()
    })
}

/// One network, checked and halved, not yet written.
struct Packed {
    folder: String,
    config: Vec<u8>,
    f32_bytes: usize,
    half: Vec<u8>,
    run_json: Option<Vec<u8>>,
}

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
    // Every network is checked and encoded before anything is written: a folder that fails
    // must not leave --out with some networks new and the rest old.
    let packed = folders(&args.from)?
        .into_iter()
        .filter_map(|folder| pack(&args.from, folder, &device).transpose())
        .collect::<anyhow::Result<Vec<_>>>()?;
    if packed.is_empty() {
        bail!("{} holds no trained network folders", args.from.display());
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    for network in &packed {
        install(&args.out, network)?;
        println!(
            "{}: {:.1} MB → {:.1} MB",
            network.folder,
            network.f32_bytes as f64 / 1e6,
            network.half.len() as f64 / 1e6
        );
    }
    Ok(())
}

/// The sub-folders of `from`, by name.
fn folders(from: &Path) -> anyhow::Result<Vec<String>> {
    let entries = std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", from.display()))?;
        if entry.path().is_dir() {
            names.push(entry.file_name().to_string_lossy().into_owned());
        }
    }
    names.sort();
    Ok(names)
}

/// The network in `from/folder`, halved, or `None` (with a note where the user may have
/// expected it) for a folder that holds no finished network.
fn pack(from: &Path, folder: String, device: &Device) -> anyhow::Result<Option<Packed>> {
    let dir = from.join(&folder);
    let has_weights = dir.join("weights.bpk").is_file();
    let Some(network) = network_of(&folder) else {
        if has_weights {
            eprintln!("note: {folder} is not a folder `macs train` writes; left out");
        }
        return Ok(None);
    };
    if !has_weights {
        if dir.join("checkpoint").exists() {
            eprintln!(
                "note: {folder} is an unfinished training run (a checkpoint, no weights.bpk yet); \
                 left out"
            );
        }
        return Ok(None);
    }
    let read = |file: &str| {
        std::fs::read(dir.join(file)).with_context(|| format!("reading {folder}/{file}"))
    };
    let (config, weights) = (read("config.json")?, read("weights.bpk")?);
    let half = match network {
        Network::Traj => half::<TrajDiffConfig, _>(&config, &weights, "traj", |c| c.init(device)),
        Network::Hand => half::<HandDiffConfig, _>(&config, &weights, "hand", |c| c.init(device)),
        Network::Contact => {
            half::<ConNetConfig, _>(&config, &weights, "contact", |c| c.init(device))
        }
        Network::Ratio => half::<RatioNetConfig, _>(&config, &weights, "ratio", |c| c.init(device)),
        Network::Recognizer(_) => {
            half::<RecognizerConfig, _>(&config, &weights, "recognizer", |c| c.init(device))
        }
        Network::Baseline(..) => {
            half::<BaselineConfig, _>(&config, &weights, "baseline", |c| c.init(device))
        }
    }
    .with_context(|| format!("packing {folder}"))?;
    let run_json = std::fs::read(dir.join("run.json")).ok();
    Ok(Some(Packed {
        folder,
        config,
        f32_bytes: weights.len(),
        half,
        run_json,
    }))
}

/// Writes a network into a hidden folder beside its place and swaps it in whole, so that no
/// reader ever finds one run's config.json beside another's weights.bpk, nor a run.json left
/// from an earlier pack. A kill between the two renames leaves the network missing (which
/// every reader reports), never mixed.
fn install(out: &Path, network: &Packed) -> anyhow::Result<()> {
    let target = out.join(&network.folder);
    let hidden =
        |what: &str| out.join(format!(".{}.{what}-{}", network.folder, std::process::id()));
    let (staging, old) = (hidden("packing"), hidden("replaced"));
    let context = || format!("writing {}", target.display());
    if staging.exists() {
        std::fs::remove_dir_all(&staging).with_context(context)?;
    }
    std::fs::create_dir_all(&staging).with_context(context)?;
    write_atomic(&staging.join("config.json"), &network.config, true)?;
    write_atomic(&staging.join("weights.bpk"), &network.half, true)?;
    if let Some(run_json) = &network.run_json {
        write_atomic(&staging.join("run.json"), run_json, true)?;
    }
    if target.exists() {
        std::fs::rename(&target, &old).with_context(context)?;
        std::fs::rename(&staging, &target).with_context(context)?;
        std::fs::remove_dir_all(&old).with_context(context)?;
    } else {
        std::fs::rename(&staging, &target).with_context(context)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_folder_train_writes_is_recognised_and_no_other() {
        use macs::core::nets::BaselineKind::{Vae, VaeGan};
        use macs::core::nets::BaselineTarget::{Hands, Trajectory};
        use macs::core::nets::RecognizerInput;
        for (folder, network) in [
            ("traj", Network::Traj),
            ("traj_no_vel_no_acc", Network::Traj),
            ("hand_no_mass_no_vel", Network::Hand),
            ("vae_traj_no_mass", Network::Baseline(Vae, Trajectory)),
            ("vaegan_hand", Network::Baseline(VaeGan, Hands)),
            (
                "recognizer_motion",
                Network::Recognizer(RecognizerInput::Both),
            ),
            ("ratio", Network::Ratio),
        ] {
            assert_eq!(network_of(folder), Some(network), "{folder}");
        }
        for folder in [
            "trajectory",
            "traj_no_acc_no_vel",
            "hand_copy",
            "vae",
            "checkpoint",
        ] {
            assert_eq!(network_of(folder), None, "{folder}");
        }
    }
}
