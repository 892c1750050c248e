//! The baselines' training: [`BaselineTraining`], the [`Trainable`] of a [`Baseline`].
//!
//! # Objectives
//!
//! - **Reconstruction**: the diffusion model's own loss (Eq. 20 for trajectories, Eq. 9 for
//!   hands) with the decoded x̂ in place of x̂₀ and of the x₀-prediction, at step 0 of a
//!   `reference_steps` schedule: L_simple on x̂ plus λ_geo(0) ≈ 10 times the velocity,
//!   acceleration and reference-vertex or bone-length terms. It is what the diffusion model's
//!   prediction is held to nearest the data, so the comparison is between generators and not
//!   between losses.
//! - **KL**: ½ (μ² + σ² − log σ² − 1), a mean over the latent's elements, times `kl_weight`.
//! - **VAE-GAN**, each step: first the discriminator, on the batch against decodings of z ~
//!   N(0, I) (what sampling produces), with the logistic loss softplus(−D(real)) +
//!   softplus(D(fake)); then the generator, on reconstruction + KL + `adversarial_weight` ·
//!   softplus(−D(fake)) (the non-saturating form). One Adam serves both: each update carries
//!   gradients for one network's parameters only.
//!
//! Every draw (the reparameterisation's ε, the prior z) comes from the loop's noise source, so
//! a resumed run repeats the uninterrupted one.

use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};

use super::readback::scalars;
use super::{
    Baseline, BaselineConfig, BaselineTarget, HandDataStats, HandLossWeights, NetError, Posterior,
    Trainable, TrajDataStats, TrajLossWeights, hand_batch, hand_loss, traj_loss, trajectory_batch,
};
use crate::data::Clip;
use crate::diffusion::NoiseSource;

/// A baseline batch: normalised data, the side input (hands only) and the conditions.
struct Batch {
    x0: Tensor<3>,
    side: Option<Tensor<3>>,
    condition: Tensor<2>,
}

/// A [`Baseline`]'s [`Trainable`]: the training clips and the config, whose statistics come
/// from those clips.
#[derive(Debug, Clone)]
pub struct BaselineTraining {
    config: BaselineConfig,
    clips: Vec<Clip>,
}

impl BaselineTraining {
    /// Training on `clips` with `config`, its statistics replaced by the clips' own.
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips.
    pub fn new(config: BaselineConfig, clips: Vec<Clip>) -> Result<Self, NetError> {
        let config = BaselineConfig {
            traj_stats: TrajDataStats::from_clips(&clips)?,
            hand_stats: HandDataStats::from_clips(&clips)?,
            ..config
        };
        Ok(Self { config, clips })
    }

    fn batch(&self, indices: &[usize], device: &Device) -> Result<Batch, NetError> {
        let clips = indices.iter().map(|&i| &self.clips[i]);
        let c = &self.config;
        Ok(match c.target {
            BaselineTarget::Trajectory => {
                let batch = trajectory_batch(clips, &c.traj_stats, device)?;
                Batch {
                    x0: batch.x0,
                    side: None,
                    condition: batch.condition,
                }
            }
            BaselineTarget::Hands => {
                let batch = hand_batch(clips, &c.hand_stats, &c.traj_stats, device)?;
                Batch {
                    x0: batch.x0,
                    side: Some(batch.trajectory),
                    condition: batch.condition,
                }
            }
        })
    }

    /// The diffusion model's loss of `x_hat` against `x0` at step 0 (see the module docs).
    fn reconstruction(&self, x_hat: Tensor<3>, x0: Tensor<3>) -> Result<Tensor<1>, NetError> {
        let t = vec![0; x0.dims()[0]];
        let steps = self.config.reference_steps;
        Ok(match self.config.target {
            BaselineTarget::Trajectory => {
                let weights = TrajLossWeights::new();
                traj_loss(x_hat.clone(), x0.clone(), x_hat, x0, &t, steps, &weights)?.total
            }
            BaselineTarget::Hands => {
                let weights = HandLossWeights::new();
                hand_loss(x_hat.clone(), x0.clone(), x_hat, x0, &t, steps, &weights)?.total
            }
        })
    }
}

/// ½ (μ² + σ² − log σ² − 1), averaged over the latent's elements.
pub fn kl_divergence(posterior: &Posterior) -> Tensor<1> {
    let Posterior { mean, log_variance } = posterior.clone();
    ((mean.square() + log_variance.clone().exp() - log_variance - 1.0) * 0.5).mean() // [1]
}

/// log(1 + eˣ), computed as max(x, 0) + log(1 + e^−|x|) so that it never overflows.
fn softplus(x: Tensor<1>) -> Tensor<1> {
    x.clone().clamp_min(0.0) + x.abs().neg().exp().log1p() // [batch]
}

impl Trainable for BaselineTraining {
    type Model = Baseline;
    type Config = BaselineConfig;

    fn name(&self) -> &'static str {
        super::baseline::baseline_network_name(self.config.kind, self.config.target)
    }

    fn loss_names(&self) -> &'static [&'static str] {
        &[
            "total",
            "reconstruction",
            "kl",
            "adversarial",
            "discriminator",
        ]
    }

    fn examples(&self) -> usize {
        self.clips.len()
    }

    /// The config the model is trained with, statistics included.
    fn config(&self) -> &BaselineConfig {
        &self.config
    }

    fn init(&self, device: &Device) -> Baseline {
        self.config.init(device)
    }

    fn step(
        &self,
        model: Baseline,
        optimizer: &mut ModuleOptimizer,
        batch: &[usize],
        noise: &mut NoiseSource,
        learning_rate: f64,
        device: &Device,
    ) -> Result<(Baseline, Vec<f64>), NetError> {
        let Batch {
            x0,
            side,
            condition,
        } = self.batch(batch, device)?;
        let frames = x0.dims()[2];
        let condition = model.condition(condition);
        let c = &self.config;
        let mut model = model;
        let mut discriminator_loss = 0.0;
        if let Some(judge) = &model.discriminator {
            let z = noise.gaussian(model.generator.latent_shape(batch.len(), frames), device);
            let fake = model
                .generator
                .decode(z, frames, side.clone(), condition.clone())
                .detach();
            let real = judge.forward(x0.clone(), side.clone(), condition.clone());
            let fake = judge.forward(fake, side.clone(), condition.clone());
            let loss = softplus(real.neg()).mean() + softplus(fake).mean(); // [1]
            discriminator_loss = scalars(&[&loss])?[0];
            let mut grads = loss.backward();
            let grads = GradientsParams::from_module(&mut grads, judge);
            model = optimizer.step(learning_rate, model, grads);
        }

        let posterior = model
            .generator
            .encode(x0.clone(), side.clone(), condition.clone());
        let eps = noise.gaussian(posterior.mean.dims(), device);
        let sigma = (posterior.log_variance.clone() * 0.5).exp();
        let z = posterior.mean.clone() + sigma * eps;
        let x_hat = model
            .generator
            .decode(z, frames, side.clone(), condition.clone());
        let reconstruction = self.reconstruction(x_hat, x0)?;
        let kl = kl_divergence(&posterior);
        let mut total = reconstruction.clone() + kl.clone() * c.kl_weight;
        let mut adversarial = Tensor::<1>::zeros([1], device);
        if let Some(judge) = &model.discriminator {
            let z = noise.gaussian(model.generator.latent_shape(batch.len(), frames), device);
            let fake = model
                .generator
                .decode(z, frames, side.clone(), condition.clone());
            adversarial = softplus(judge.forward(fake, side, condition).neg()).mean();
            total = total + adversarial.clone() * c.adversarial_weight;
        }
        let values = scalars(&[&total, &reconstruction, &kl, &adversarial])?;
        let mut grads = total.backward();
        let grads = GradientsParams::from_module(&mut grads, &model.generator);
        let model = optimizer.step(learning_rate, model, grads);
        let mut losses = values;
        losses.push(discriminator_loss);
        Ok((model, losses))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::optim::AdamConfig;

    use super::super::BaselineKind;
    use super::super::test_support::tiny_hand_clips;
    use super::*;

    use super::super::test_support::tiny_baseline as tiny;

    #[test]
    fn kl_is_zero_at_the_prior_and_matches_the_closed_form() {
        let device = Device::flex();
        let prior = Posterior {
            mean: Tensor::zeros([2, 3, 4], &device),
            log_variance: Tensor::zeros([2, 3, 4], &device),
        };
        assert!(scalars(&[&kl_divergence(&prior)]).unwrap()[0].abs() < 1e-7);
        // μ = 1, σ² = e: ½ (1 + e − 1 − 1) per element.
        let shifted = Posterior {
            mean: Tensor::ones([1, 2, 2], &device),
            log_variance: Tensor::ones([1, 2, 2], &device),
        };
        let expected = 0.5 * (std::f64::consts::E - 1.0);
        let got = scalars(&[&kl_divergence(&shifted)]).unwrap()[0];
        assert!((got - expected).abs() < 1e-5, "{got} vs {expected}");
    }

    #[test]
    fn softplus_is_stable_for_large_arguments() {
        let device = Device::flex();
        let x = Tensor::<1>::from_floats([-200.0, -1.0, 0.0, 1.0, 200.0], &device);
        let got = softplus(x).into_data().try_to_vec::<f32>().unwrap();
        let expected = [0.0, 0.31326, std::f32::consts::LN_2, 1.31326, 200.0];
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).abs() < 1e-4, "{got:?}");
        }
    }

    /// The shipped `vaegan_traj` was trained across resumes, and the weights README still
    /// promises that its command gives the same bytes. The VAE-GAN is the one trainer whose
    /// checkpoint carries two networks' moments in one Adam, so it is checked here rather than
    /// trusted to the loop's own test on TrajDiff.
    #[test]
    fn a_resumed_vae_gan_repeats_the_uninterrupted_run_bit_for_bit() {
        use crate::training::{LossLog, RunSettings, train};

        let device = Device::flex().autodiff();
        let root = tempfile::tempdir().unwrap();
        let (straight, resumed) = (root.path().join("a"), root.path().join("b"));
        let training = BaselineTraining::new(
            tiny(BaselineKind::VaeGan, BaselineTarget::Trajectory),
            tiny_hand_clips(4, 16),
        )
        .unwrap();
        let mut settings = RunSettings::new(6, 2, 5);
        settings.learning_rate.warmup_steps = 2;
        train(&training, &settings, &straight, false, &device, &mut |_| {}).unwrap();
        let first = RunSettings {
            stop_at_step: Some(3),
            ..settings.clone()
        };
        let part = train(&training, &first, &resumed, false, &device, &mut |_| {}).unwrap();
        assert!(!part.finished);
        let rest = train(&training, &settings, &resumed, false, &device, &mut |_| {}).unwrap();
        assert_eq!((rest.resumed_from, rest.finished), (Some(3), true));
        // The log's losses, not its bytes: each row also records the wall-clock seconds.
        let losses = |dir: &std::path::Path| {
            let log = LossLog::read(&dir.join("losses.csv")).unwrap();
            log.rows()
                .iter()
                .map(|row| row.losses.clone())
                .collect::<Vec<_>>()
        };
        let curve = losses(&straight);
        assert_eq!(curve.len(), 6);
        assert!(
            curve.iter().all(|row| row[4] != 0.0),
            "the discriminator trained: {curve:?}"
        );
        assert_eq!(losses(&resumed), curve);
        let weights = |dir: &std::path::Path| std::fs::read(dir.join("weights.bpk")).unwrap();
        assert!(weights(&resumed) == weights(&straight));
    }

    #[test]
    fn the_vae_and_the_vae_gan_learn_their_batch() {
        let device = Device::flex().autodiff();
        let clips = tiny_hand_clips(4, 16);
        for (kind, target) in [
            (BaselineKind::Vae, BaselineTarget::Trajectory),
            (BaselineKind::VaeGan, BaselineTarget::Hands),
        ] {
            let training = BaselineTraining::new(tiny(kind, target), clips.clone()).unwrap();
            let (mut model, mut optimizer) = (training.init(&device), AdamConfig::new().init());
            let mut noise = NoiseSource::new(0);
            let mut log = Vec::new();
            for _ in 0..60 {
                let losses;
                (model, losses) = training
                    .step(
                        model,
                        &mut optimizer,
                        &[0, 1, 2, 3],
                        &mut noise,
                        2e-3,
                        &device,
                    )
                    .unwrap();
                log.push(losses);
            }
            let (first, last) = (&log[0], &log[log.len() - 1]);
            assert!(
                last[1] < 0.5 * first[1],
                "{kind:?} {target:?}: reconstruction {first:?} -> {last:?}"
            );
            // Only the VAE-GAN has a discriminator, and its own update must teach it to
            // tell the four clips from decoded noise.
            assert_eq!(last[4] != 0.0, kind == BaselineKind::VaeGan, "{last:?}");
            assert!(
                kind == BaselineKind::Vae || last[4] < first[4],
                "{first:?} -> {last:?}"
            );
        }
    }
}
