//! [`train`]: the loop itself.

use std::fs;
use std::path::Path;
use std::time::Instant;

use burn::module::{Module, ModuleMapper, Param, ParamId};
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device, Tensor};
use serde::Serialize;

use super::checkpoint::CheckpointState;
use super::ema::ExponentialAverage;
use super::error::io_error;
use super::loss_log::LossRow;
use super::{BatchOrder, Checkpoint, LossLog, RunSettings, TrainError};
use crate::diffusion::NoiseSource;
use crate::export::write_atomic;
use crate::nets::{NetError, Trainable, check_config, config_json};
use crate::seed::derive_seed;

/// Tag that separates each step's noise draws from the data order.
const NOISE_STREAM: u64 = 0x5e7;

/// What the loop tells its caller after each step (for a progress bar).
#[derive(Debug, Clone, Copy)]
pub struct StepReport<'a> {
    /// Steps completed, this one included.
    pub done: usize,
    /// Steps of the whole run.
    pub steps: usize,
    /// This step's losses, labelled by `names`.
    pub losses: &'a [f64],
    /// The loss names.
    pub names: &'a [&'static str],
    /// The learning rate used.
    pub learning_rate: f64,
    /// Training seconds so far, over all calls.
    pub seconds: f64,
}

/// How a call to [`train`] ended.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The network's name.
    pub model: &'static str,
    /// Steps completed over all calls.
    pub steps_done: usize,
    /// Steps of the whole run.
    pub steps: usize,
    /// Whether the run is complete and `weights.bpk` written.
    pub finished: bool,
    /// The step this call resumed from, if it resumed.
    pub resumed_from: Option<usize>,
    /// Training seconds over all calls.
    pub seconds: f64,
    /// The run settings.
    pub settings: RunSettings,
    /// The losses of the last step, labelled.
    pub last_losses: Vec<(String, f64)>,
    /// The loss weights, for a network whose config does not hold them
    /// ([`Trainable::loss_weights`]); left out of `run.json` for the others.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss_weights: Option<serde_json::Value>,
}

/// Trains `task` with `settings` into `out_dir` on `device` (an autodiff device), calling
/// `on_step` after every step; see the [module docs](super) for the files and determinism.
///
/// Resumes from `out_dir/checkpoint` when there is one for the same model config and run
/// settings; `restart` discards it instead, with the weights and `run.json` of the run it
/// belonged to. Returns early, with a checkpoint, once `settings.stop_after_s` has passed or
/// `settings.stop_at_step` is reached; a later call without `restart` continues. A run that
/// has finished returns at once.
///
/// # Errors
///
/// [`TrainError::BadSettings`] / [`TrainError::NoExamples`], or a [`NetError::Config`] for a
/// config no network can be built with, before anything is written;
/// [`TrainError::Mismatch`] for a checkpoint of another model or run;
/// [`TrainError::WeightsWithoutCheckpoint`] when `weights.bpk` exists without a checkpoint
/// and `restart` is not given; [`TrainError::Step`] when a step fails or its loss is not finite (the last
/// checkpoint stays valid); I/O and record errors otherwise.
pub fn train<T: Trainable>(
    task: &T,
    settings: &RunSettings,
    out_dir: &Path,
    restart: bool,
    device: &Device,
    on_step: &mut dyn FnMut(&StepReport),
) -> Result<RunSummary, TrainError> {
    settings.check()?;
    if task.examples() == 0 {
        return Err(TrainError::NoExamples { model: task.name() });
    }
    check_config(task.config(), task.name())?;
    let config_json = config_json(task.config())?;
    fs::create_dir_all(out_dir).map_err(io_error(out_dir))?;
    let checkpoint_dir = Checkpoint::dir(out_dir);
    let log_path = out_dir.join("losses.csv");
    let weights_path = out_dir.join("weights.bpk");
    let summary_path = out_dir.join("run.json");
    if restart {
        // The old weights and summary go with the checkpoint: a restarted run that stops
        // early would otherwise leave them beside the new config.json, which `pack` and the
        // loaders would take for one network.
        if checkpoint_dir.exists() {
            fs::remove_dir_all(&checkpoint_dir).map_err(io_error(&checkpoint_dir))?;
        }
        for path in [&weights_path, &summary_path] {
            if path.exists() {
                fs::remove_file(path).map_err(io_error(path))?;
            }
        }
    }
    let (mut model, mut optimizer, mut average, start, mut log, seconds_before) =
        match Checkpoint::load(&checkpoint_dir)? {
            Some((checkpoint, state)) => {
                let mismatch = |what| TrainError::Mismatch {
                    dir: checkpoint_dir.clone(),
                    what,
                };
                if checkpoint.config_json != config_json {
                    return Err(mismatch("model config"));
                }
                if !checkpoint.settings.same_run(settings) {
                    return Err(mismatch("run settings"));
                }
                if checkpoint.examples.is_some_and(|n| n != task.examples()) {
                    return Err(mismatch("dataset (another number of examples)"));
                }
                if checkpoint.loss_weights.is_some()
                    && checkpoint.loss_weights != task.loss_weights()
                {
                    return Err(mismatch("loss weights"));
                }
                let (model, optimizer, average) = restore(task, state, settings, device)?;
                let mut log = LossLog::read(&log_path)?;
                log.truncate(checkpoint.step);
                if log.rows().len() != checkpoint.step {
                    return Err(TrainError::Corrupt {
                        path: log_path,
                        reason: format!("it has fewer than {} steps", checkpoint.step),
                    });
                }
                let step = checkpoint.step;
                (model, optimizer, average, step, log, checkpoint.seconds)
            }
            None if weights_path.exists() => {
                return Err(TrainError::WeightsWithoutCheckpoint { path: weights_path });
            }
            None => {
                let log = LossLog::new(task.loss_names());
                let model = numbered(task.init(device));
                let average = settings
                    .ema_decay
                    .map(|decay| ExponentialAverage::new(&model, decay));
                (model, AdamConfig::new().init(), average, 0, log, 0.0)
            }
        };
    write_atomic(&out_dir.join("config.json"), config_json.as_bytes(), true)?;

    let mut order = BatchOrder::new(task.examples(), settings.batch_size, settings.seed);
    let clock = Instant::now();
    let mut since_checkpoint = Instant::now();
    let mut step = start;
    let seconds = |clock: &Instant| seconds_before + clock.elapsed().as_secs_f64();
    let save = |step,
                seconds,
                model: &T::Model,
                optimizer: &ModuleOptimizer,
                average: &Option<ExponentialAverage<T::Model>>,
                log: &LossLog| {
        let state = CheckpointState {
            model: record_bytes(model.clone(), "model checkpoint")?,
            optimizer: optimizer
                .into_bytes()
                .map_err(record_error("optimizer checkpoint"))?
                .to_vec(),
            average: average
                .as_ref()
                .map(|a| record_bytes(a.model().clone(), "weight-average checkpoint"))
                .transpose()?,
        };
        write_atomic(&log_path, log.to_csv().as_bytes(), true)?;
        let checkpoint = Checkpoint::new(
            step,
            seconds,
            config_json.clone(),
            settings.clone(),
            task.examples(),
            task.loss_weights(),
        );
        checkpoint.save(&checkpoint_dir, &state)
    };
    while step < settings.steps {
        let out_of_time = settings
            .stop_after_s
            .is_some_and(|limit| clock.elapsed().as_secs_f64() >= limit);
        if out_of_time || settings.stop_at_step.is_some_and(|last| step >= last) {
            break;
        }
        let learning_rate = settings.learning_rate.at(step, settings.steps);
        let batch = order.batch(step);
        let mut noise = NoiseSource::new(derive_seed(settings.seed, &[NOISE_STREAM, step as u64]));
        let (next, losses) = task
            .step(
                model,
                &mut optimizer,
                &batch,
                &mut noise,
                learning_rate,
                device,
            )
            .map_err(|source| TrainError::Step { step, source })?;
        // Every labelled loss, not only the objective: the VAE-GAN's discriminator trains on
        // its own loss, which can diverge while the generator's total stays finite, and a
        // checkpoint would then keep the broken discriminator.
        let diverged = match losses.iter().position(|value| !value.is_finite()) {
            _ if losses.is_empty() => Some((0, f64::NAN)),
            found => found.map(|i| (i, losses[i])),
        };
        if let Some((i, value)) = diverged {
            let quantity = task
                .loss_names()
                .get(i)
                .copied()
                .unwrap_or("the training loss");
            let source = NetError::NonFinite { quantity, value };
            return Err(TrainError::Step { step, source });
        }
        model = next;
        if let Some(average) = &mut average {
            average.update(&model, step);
        }
        log.push(LossRow {
            step,
            learning_rate,
            seconds: seconds(&clock),
            losses: losses.clone(),
        });
        step += 1;
        on_step(&StepReport {
            done: step,
            steps: settings.steps,
            losses: &losses,
            names: task.loss_names(),
            learning_rate,
            seconds: seconds(&clock),
        });
        if since_checkpoint.elapsed().as_secs_f64() >= settings.checkpoint_every_s {
            save(step, seconds(&clock), &model, &optimizer, &average, &log)?;
            since_checkpoint = Instant::now();
        }
    }
    let seconds = seconds(&clock);
    if step > start || !checkpoint_dir.join("state.json").exists() {
        save(step, seconds, &model, &optimizer, &average, &log)?;
    }
    let finished = step == settings.steps;
    if finished {
        let trained = match &average {
            Some(average) => average.model().clone(),
            None => model.valid(),
        };
        let weights = record_bytes(trained, "weights")?;
        write_atomic(&weights_path, &weights, true)?;
    }
    let last_losses = log.rows().last().map_or_else(Vec::new, |row| {
        let names = log.names().iter().cloned();
        names.zip(row.losses.iter().copied()).collect()
    });
    let summary = RunSummary {
        model: task.name(),
        steps_done: step,
        steps: settings.steps,
        finished,
        resumed_from: (start > 0).then_some(start),
        seconds,
        settings: settings.clone(),
        last_losses,
        loss_weights: task.loss_weights(),
    };
    let json = serde_json::to_vec_pretty(&summary).map_err(|error| TrainError::Corrupt {
        path: summary_path.clone(),
        reason: error.to_string(),
    })?;
    write_atomic(&summary_path, &json, true)?;
    Ok(summary)
}

/// What a run resumes with: the model, the optimiser and the weight average.
type Restored<M> = (M, ModuleOptimizer, Option<ExponentialAverage<M>>);

/// The model, optimiser and weight average of a checkpoint, on `device`.
fn restore<T: Trainable>(
    task: &T,
    state: CheckpointState,
    settings: &RunSettings,
    device: &Device,
) -> Result<Restored<T::Model>, TrainError> {
    let load = |skeleton: T::Model, bytes: Vec<u8>, what| {
        let record =
            ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes)).map_err(record_error(what))?;
        skeleton.try_load_record(record).map_err(record_error(what))
    };
    let model = load(task.init(device), state.model, "model checkpoint")?;
    let optimizer = AdamConfig::new()
        .init()
        .from_bytes(Bytes::from_bytes_vec(state.optimizer))
        .map_err(record_error("optimizer checkpoint"))?;
    let average = match (settings.ema_decay, state.average) {
        (Some(decay), Some(bytes)) => {
            let averaged = load(model.valid(), bytes, "weight-average checkpoint")?;
            Some(ExponentialAverage::resume(averaged, decay))
        }
        _ => None,
    };
    Ok((model, optimizer, average))
}

/// `model` with its parameters numbered 0, 1, 2 … in module order.
///
/// Burn gives every new parameter a random id, and its records store the ids (so optimiser
/// state, keyed by id, survives a reload). Fixed ids make the checkpoints and the final
/// `weights.bpk` the same bytes for the same seed, as everything else in MACS is.
fn numbered<M: Module>(model: M) -> M {
    struct Numbering(u64);
    impl ModuleMapper for Numbering {
        fn map_float<const D: usize>(&mut self, mut param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            param.id = ParamId::from(self.0);
            self.0 += 1;
            param
        }
    }
    model.map(&mut Numbering(0))
}

/// The Burn record of `model` as bytes.
fn record_bytes<M: Module>(model: M, what: &'static str) -> Result<Vec<u8>, TrainError> {
    let bytes = model
        .into_record()
        .into_bytes()
        .map_err(record_error(what))?;
    Ok(bytes.to_vec())
}

fn record_error<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> TrainError {
    move |error| TrainError::Record {
        what,
        reason: format!("{error:?}"),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::nets::test_support::tiny_clips;
    use crate::nets::{TrajDataStats, TrajDiffConfig, TrajLossWeights, TrajTraining};

    fn task(seed: u64) -> TrajTraining {
        task_weighted(seed, TrajLossWeights::new())
    }

    fn task_weighted(seed: u64, weights: TrajLossWeights) -> TrajTraining {
        let config = TrajDiffConfig::new(TrajDataStats::IDENTITY)
            .with_base_channels(8)
            .with_diffusion_steps(20)
            .with_seed(seed);
        TrajTraining::new(config, weights, tiny_clips(5, 12)).unwrap()
    }

    /// TrajDiff's training with one part of its loss made NaN from `from_step` on: what a
    /// second network trained beside the generator (the VAE-GAN's discriminator) does when it
    /// diverges while the objective stays finite.
    struct DivergingPart {
        inner: TrajTraining,
        from_step: usize,
        calls: std::cell::Cell<usize>,
    }

    impl Trainable for DivergingPart {
        type Model = <TrajTraining as Trainable>::Model;
        type Config = <TrajTraining as Trainable>::Config;

        fn name(&self) -> &'static str {
            self.inner.name()
        }

        fn loss_names(&self) -> &'static [&'static str] {
            self.inner.loss_names()
        }

        fn examples(&self) -> usize {
            self.inner.examples()
        }

        fn config(&self) -> &Self::Config {
            self.inner.config()
        }

        fn init(&self, device: &Device) -> Self::Model {
            self.inner.init(device)
        }

        fn step(
            &self,
            model: Self::Model,
            optimizer: &mut ModuleOptimizer,
            batch: &[usize],
            noise: &mut NoiseSource,
            learning_rate: f64,
            device: &Device,
        ) -> Result<(Self::Model, Vec<f64>), NetError> {
            let (model, mut losses) =
                self.inner
                    .step(model, optimizer, batch, noise, learning_rate, device)?;
            let call = self.calls.get();
            self.calls.set(call + 1);
            if call >= self.from_step {
                losses[2] = f64::NAN;
            }
            Ok((model, losses))
        }
    }

    #[test]
    fn a_part_of_the_loss_that_diverges_stops_the_run_with_its_name() {
        let device = Device::flex().autodiff();
        let dir = tempfile::tempdir().unwrap();
        let task = DivergingPart {
            inner: task(0),
            from_step: 2,
            calls: std::cell::Cell::new(0),
        };
        let error = train(&task, &settings(), dir.path(), false, &device, &mut |_| {}).unwrap_err();
        let name = task.loss_names()[2];
        assert!(
            matches!(
                &error,
                TrainError::Step {
                    step: 2,
                    source: NetError::NonFinite { quantity, .. },
                } if *quantity == name
            ),
            "{error}"
        );
        assert!(!dir.path().join("weights.bpk").exists());
    }

    fn settings() -> RunSettings {
        let mut settings = RunSettings::new(6, 2, 11);
        settings.learning_rate.warmup_steps = 2;
        settings
    }

    fn losses(dir: &Path) -> Vec<Vec<f64>> {
        let log = LossLog::read(&dir.join("losses.csv")).unwrap();
        log.rows().iter().map(|row| row.losses.clone()).collect()
    }

    #[test]
    fn a_resumed_run_repeats_the_uninterrupted_one_bit_for_bit() {
        let device = Device::flex().autodiff();
        let root = tempfile::tempdir().unwrap();
        let (straight, resumed) = (root.path().join("a"), root.path().join("b"));
        let mut reports = 0;
        let whole = train(
            &task(0),
            &settings(),
            &straight,
            false,
            &device,
            &mut |_| reports += 1,
        )
        .unwrap();
        assert!(whole.finished && whole.resumed_from.is_none());
        assert_eq!(reports, 6);

        let first = RunSettings {
            stop_at_step: Some(3),
            ..settings()
        };
        let part = train(&task(0), &first, &resumed, false, &device, &mut |_| {}).unwrap();
        assert_eq!((part.steps_done, part.finished), (3, false));
        assert!(!resumed.join("weights.bpk").exists());
        // What a kill in the middle of a checkpoint's write leaves; the next save clears it.
        let leftover = Checkpoint::dir(&resumed).join(".model.bpk.999-0.tmp");
        fs::write(&leftover, b"half").unwrap();
        let rest = train(&task(0), &settings(), &resumed, false, &device, &mut |_| {}).unwrap();
        assert_eq!((rest.resumed_from, rest.finished), (Some(3), true));
        assert!(!leftover.exists());

        let curve = losses(&straight);
        assert_eq!(curve.len(), 6);
        assert_eq!(losses(&resumed), curve);
        let weights = |dir: &Path| fs::read(dir.join("weights.bpk")).unwrap();
        assert_eq!(weights(&resumed), weights(&straight));
        assert!(curve[0][0] > 0.0 && curve.iter().all(|row| row.len() == 7));

        // A finished run returns at once; another model or run is refused, not continued.
        let again = train(
            &task(0),
            &settings(),
            &straight,
            false,
            &device,
            &mut |_| panic!("no step expected"),
        )
        .unwrap();
        assert_eq!(again.steps_done, 6);
        let mismatch = |task: &TrajTraining, settings: &RunSettings| match train(
            task,
            settings,
            &straight,
            false,
            &device,
            &mut |_| {},
        ) {
            Err(TrainError::Mismatch { what, .. }) => what,
            other => panic!("{other:?}"),
        };
        assert_eq!(mismatch(&task(1), &settings()), "model config");
        let other_run = RunSettings {
            seed: 12,
            ..settings()
        };
        assert_eq!(mismatch(&task(0), &other_run), "run settings");
        // Other loss weights (the Table 3 ablation without L_vel) are another objective: the
        // config does not hold them, the checkpoint does, and run.json says which.
        let without_vel = TrajLossWeights {
            vel: 0.0,
            ..TrajLossWeights::new()
        };
        assert_eq!(
            mismatch(&task_weighted(0, without_vel), &settings()),
            "loss weights"
        );
        let summary = fs::read_to_string(straight.join("run.json")).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(summary["loss_weights"]["vel"], 5.0);
        // A checkpoint of another number of examples (as another dataset would give a
        // network whose config holds no data statistics) is refused; one written before the
        // count was recorded still resumes.
        let state = Checkpoint::dir(&straight).join("state.json");
        let recorded = fs::read_to_string(&state).unwrap();
        assert!(recorded.contains("\"examples\": 5"), "{recorded}");
        fs::write(
            &state,
            recorded.replace("\"examples\": 5", "\"examples\": 99"),
        )
        .unwrap();
        let again = || {
            train(
                &task(0),
                &settings(),
                &straight,
                false,
                &device,
                &mut |_| {},
            )
        };
        let refused = again().unwrap_err();
        assert!(
            refused.to_string().contains("different dataset"),
            "{refused}"
        );
        fs::write(&state, recorded.replace(",\n  \"examples\": 5", "")).unwrap();
        assert!(!fs::read_to_string(&state).unwrap().contains("examples"));
        again().unwrap();
    }

    /// Every network's constructor asserts what Burn asserts (`--baseline-width 30` used to
    /// panic in a GroupNorm of 8 groups); the loop refuses such a config with loading's words
    /// and writes nothing, whichever network it is.
    #[test]
    fn a_config_no_network_can_be_built_with_is_refused_before_anything_is_written() {
        use crate::nets::test_support::tiny_baseline;
        use crate::nets::{BaselineKind, BaselineTarget, BaselineTraining};

        fn refusal<T: Trainable>(task: &T) -> String {
            let out = tempfile::tempdir().unwrap().path().join("run");
            let device = Device::flex().autodiff();
            let error = train(task, &settings(), &out, false, &device, &mut |_| {}).unwrap_err();
            assert!(!out.exists(), "{error}");
            match error {
                TrainError::Net(NetError::Config { reason }) => reason,
                other => panic!("not a config error: {other}"),
            }
        }
        let traj = TrajDiffConfig::new(TrajDataStats::IDENTITY).with_base_channels(30);
        let traj = TrajTraining::new(traj, TrajLossWeights::new(), tiny_clips(2, 12)).unwrap();
        assert_eq!(
            refusal(&traj),
            "traj: 8 norm groups do not divide 30 channels"
        );
        let baseline = tiny_baseline(BaselineKind::VaeGan, BaselineTarget::Hands);
        let baseline = baseline.with_base_channels(30);
        let baseline = BaselineTraining::new(baseline, tiny_clips(2, 12)).unwrap();
        let reason = refusal(&baseline);
        assert!(reason.starts_with("vaegan_hand: "), "{reason}");
        let wide = tiny_baseline(BaselineKind::Vae, BaselineTarget::Trajectory);
        let wide = BaselineTraining::new(wide.with_base_channels(1 << 20), tiny_clips(2, 12));
        assert!(refusal(&wide.unwrap()).contains("base_channels"));
    }

    #[test]
    fn weights_without_a_checkpoint_are_not_overwritten_unless_restarting() {
        let device = Device::flex().autodiff();
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("weights.bpk"), b"earlier").unwrap();
        let short = RunSettings::new(1, 2, 0);
        let refused = train(&task(0), &short, dir.path(), false, &device, &mut |_| {});
        let refused = refused.unwrap_err();
        assert!(
            matches!(refused, TrainError::WeightsWithoutCheckpoint { .. }),
            "{refused}"
        );
        assert!(refused.to_string().contains("--restart"), "{refused}");
        train(&task(0), &short, dir.path(), true, &device, &mut |_| {}).unwrap();
        assert_ne!(
            fs::read(dir.path().join("weights.bpk")).unwrap(),
            b"earlier"
        );
        let bad = RunSettings::new(0, 2, 0);
        let error = train(&task(0), &bad, dir.path(), false, &device, &mut |_| {});
        assert!(matches!(error, Err(TrainError::BadSettings { .. })));
    }

    /// A restart that stops early must not leave the old run's weights beside the new run's
    /// config.json, where loading and `macs pack` would take them for one network.
    #[test]
    fn a_restart_that_stops_early_leaves_no_weights_of_the_old_run() {
        let device = Device::flex().autodiff();
        let dir = tempfile::tempdir().unwrap();
        let run = |task: &TrajTraining, settings: &RunSettings, restart: bool| {
            train(task, settings, dir.path(), restart, &device, &mut |_| {}).unwrap()
        };
        run(&task(0), &settings(), false);
        let (weights, summary) = (dir.path().join("weights.bpk"), dir.path().join("run.json"));
        assert!(weights.exists() && summary.exists());
        let interrupted = RunSettings {
            stop_at_step: Some(2),
            ..settings()
        };
        let part = run(&task(1), &interrupted, true);
        assert_eq!((part.steps_done, part.finished), (2, false));
        assert!(!weights.exists(), "the old run's weights are left");
        let config = fs::read_to_string(dir.path().join("config.json")).unwrap();
        assert_eq!(config, config_json(task(1).config()).unwrap());
        // The same command without restart then finishes the new run.
        let rest = run(&task(1), &settings(), false);
        assert_eq!((rest.resumed_from, rest.finished), (Some(2), true));
        assert!(weights.exists());
    }
}
