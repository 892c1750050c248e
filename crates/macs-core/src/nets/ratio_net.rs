//! [`RatioNet`]: how far along a given path the object is in each frame, for a given mass
//! (Sec. 3.3.2, Eq. 23; supplementary B: "three-layer MLP with ELU and a sigmoid, output
//! dimensions 1024, 512 and N").
//!
//! ```text
//! [residual 3·N_fix | log₁₀ mass | d_user] → Linear 1024, ELU → Linear 512, ELU → Linear N, sigmoid
//! ```
//!
//! The output r holds one ratio update per frame; their running sums place the object on the
//! resampled path ([`assemble_ntt`], Eq. 24), so the network decides only the timing: where a
//! heavy object starts and stops slowly and a light one is whisked along. [`RatioNet::ntt`]
//! runs the whole user-trajectory stage, path in, NTT out.
//!
//! The output layer's bias starts at −ln(N − 1), so every rᵗ starts at σ = 1/N: an untrained
//! net already sums to 1 and moves at constant speed (Table 5's "Interpolation" baseline),
//! instead of starting from Σr = N/2, which L_one would spend its first steps undoing.

use burn::config::Config;
use burn::module::{Module, Param};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor, TensorData};

use super::activation::elu;
use super::readback::floats;
use super::seeded::SeededInit;
use super::weights::{NetworkConfig, check_size};
use super::weights::{load_weights, parse_config};
use super::{NetError, RatioInput, assemble_ntt, ratio_input_width};

/// Everything that defines a RatioNet besides its weights. No data statistics: its inputs are
/// scale-free by construction (see [`RatioInput`]).
#[derive(Config, Debug)]
pub struct RatioNetConfig {
    /// Frames N of the NTT (the length of r); 120, the clips' four seconds at 30 fps.
    #[config(default = 120)]
    pub frames: usize,
    /// Points N_fix a path is resampled to ([`N_FIX`](super::N_FIX)).
    #[config(default = 720)]
    pub path_points: usize,
    /// Width of the first hidden layer.
    #[config(default = 1024)]
    pub first_hidden: usize,
    /// Width of the second hidden layer.
    #[config(default = 512)]
    pub second_hidden: usize,
    /// Seed of the initial weights: one config gives one network.
    #[config(default = 0)]
    pub seed: u64,
}

/// RatioNet R(Φ̄_fix, m, d_user) of Eq. 23.
#[derive(Module, Debug)]
pub struct RatioNet {
    /// N_fix of the inputs, to resample a user path for [`RatioNet::ntt`].
    path_points: usize,
    /// `3 N_fix + 2 → first_hidden`.
    input: Linear,
    /// `first_hidden → second_hidden`.
    hidden: Linear,
    /// `second_hidden → N`.
    output: Linear,
}

impl RatioNetConfig {
    /// Builds the network on `device` (an autodiff device to train it) with seeded weights and
    /// the uniform-timing output bias of the module docs.
    ///
    /// # Example
    ///
    /// ```
    /// use burn::tensor::Device;
    /// use macs_core::nets::RatioNetConfig;
    ///
    /// let device = Device::flex();
    /// let model = RatioNetConfig::new().with_first_hidden(64).with_second_hidden(32).init(&device);
    /// let s_curve: Vec<[f64; 3]> = (0..50)
    ///     .map(|i| { let t = i as f64 / 49.0; [t, 1.0, 0.2 * (6.0 * t).sin()] })
    ///     .collect();
    /// let ntt = model.ntt(&s_curve, 3.6, &device)?;
    /// assert_eq!(ntt.len(), 120);
    /// # Ok::<(), macs_core::nets::NetError>(())
    /// ```
    pub fn init(&self, device: &Device) -> RatioNet {
        let mut init = SeededInit::new(self.seed);
        let width = ratio_input_width(self.path_points);
        let mut output = init.linear(&LinearConfig::new(self.second_hidden, self.frames), device);
        let uniform = -((self.frames.max(2) - 1) as f32).ln();
        let bias = TensorData::new(vec![uniform; self.frames], [self.frames]);
        output.bias = Some(Param::from_tensor(Tensor::from_data(bias, device)));
        RatioNet {
            path_points: self.path_points,
            input: init.linear(&LinearConfig::new(width, self.first_hidden), device),
            hidden: init.linear(
                &LinearConfig::new(self.first_hidden, self.second_hidden),
                device,
            ),
            output,
        }
    }
}

impl RatioNet {
    /// Loads a trained RatioNet from the `config.json` and `weights.bpk` bytes that `macs train
    /// ratio` writes, onto `device`.
    ///
    /// # Errors
    ///
    /// [`NetError::Config`] for a malformed config, [`NetError::Weights`] for weights that do
    /// not fit it.
    pub fn load(config_json: &[u8], weights: &[u8], device: &Device) -> Result<Self, NetError> {
        let config: RatioNetConfig = parse_config(config_json, "ratio")?;
        load_weights(config.init(device), weights, "ratio")
    }

    /// The ratio updates r `[batch, N]`, each in (0, 1), for inputs `[batch, 3 N_fix + 2]` laid
    /// out as [`RatioInput::features`].
    pub fn forward(&self, input: Tensor<2>) -> Tensor<2> {
        let h = elu(self.input.forward(input)); // [batch, first_hidden]
        let h = elu(self.hidden.forward(h)); // [batch, second_hidden]
        sigmoid(self.output.forward(h)) // [batch, N]
    }

    /// Points N_fix the network expects a path resampled to.
    pub fn path_points(&self) -> usize {
        self.path_points
    }

    /// Frames N of the timing it outputs (the width of its last layer, `[hidden, N]`).
    pub fn frames(&self) -> usize {
        self.output.weight.dims()[1]
    }

    /// The NTT of Sec. 3.3.2 for a user path `points` (metres, any number ≥ 2) and an object of
    /// `mass_kg`: the path resampled to N_fix points, RatioNet's timing on it, one point per
    /// frame (Eq. 24).
    ///
    /// # Errors
    ///
    /// As [`RatioInput::new`] for the path and mass, [`NetError::TensorData`] when the ratios
    /// cannot be read back, [`NetError::NonFinite`] for a diverged network.
    pub fn ntt(
        &self,
        points: &[[f64; 3]],
        mass_kg: f64,
        device: &Device,
    ) -> Result<Vec<[f64; 3]>, NetError> {
        let input = RatioInput::new(points, mass_kg, self.path_points)?;
        let features = input.features();
        let width = features.len();
        let x = Tensor::from_data(TensorData::new(features, [1, width]), device); // [1, 3 N_fix + 2]
        let ratios: Vec<f64> = floats(self.forward(x))?
            .into_iter()
            .map(f64::from)
            .collect();
        assemble_ntt(input.path_fix(), &ratios)
    }
}

impl NetworkConfig for RatioNetConfig {
    fn check(&self) -> Result<(), String> {
        check_size("frames", self.frames, 2000)?;
        check_size("path_points", self.path_points, 2000)?;
        check_size("first_hidden", self.first_hidden, 2048)?;
        check_size("second_hidden", self.second_hidden, 2048)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::store::ModuleRecord;

    use super::super::N_FIX;
    use super::*;
    use crate::diffusion::NoiseSource;

    fn config() -> RatioNetConfig {
        RatioNetConfig::new()
            .with_frames(16)
            .with_path_points(30)
            .with_first_hidden(32)
            .with_second_hidden(16)
    }

    fn input(device: &Device) -> Tensor<2> {
        NoiseSource::new(5).gaussian([3, ratio_input_width(30)], device)
    }

    #[test]
    fn shapes_seeds_and_the_uniform_start() {
        let device = Device::flex();
        let model = config().init(&device);
        let r = model.forward(input(&device));
        assert_eq!(r.dims(), [3, 16]);
        let a = r.into_data();
        assert_eq!(
            a,
            config().init(&device).forward(input(&device)).into_data()
        );
        let other = config().with_seed(1).init(&device);
        assert_ne!(a, other.forward(input(&device)).into_data());
        // The output bias starts every ratio near 1/N, so an untrained net sums to about 1
        // (a zero bias would give N/2 = 8).
        let r = floats(model.forward(input(&device))).unwrap();
        for item in r.chunks(16) {
            assert!(
                item.iter().all(|&v| v > 0.5 / 16.0 && v < 2.0 / 16.0),
                "{item:?}"
            );
            assert!((item.iter().sum::<f32>() - 1.0).abs() < 0.25);
        }
        let paper = RatioNetConfig::new();
        assert_eq!((paper.path_points, paper.frames), (N_FIX, 120));
        assert_eq!(
            paper.init(&device).num_params(),
            2163 * 1024 + 1025 * 512 + 513 * 120
        );
    }

    #[test]
    fn weights_round_trip_bit_exactly_through_burnpack_bytes() {
        let device = Device::flex();
        let model = config().init(&device);
        let bytes = model.clone().into_record().into_bytes().unwrap();
        let loaded = config()
            .with_seed(9)
            .init(&device)
            .load_record(ModuleRecord::from_bytes(bytes).unwrap());
        assert_eq!(
            model.forward(input(&device)).into_data(),
            loaded.forward(input(&device)).into_data()
        );
        assert_eq!(loaded.path_points(), 30);
    }

    #[test]
    fn the_ntt_starts_on_the_path_and_stays_on_it() {
        let device = Device::flex();
        let model = config().init(&device);
        let user = [[0.0, 1.0, 0.0], [0.5, 1.0, 0.0], [0.5, 1.0, 0.5]];
        let ntt = model.ntt(&user, 2.0, &device).unwrap();
        assert_eq!(ntt.len(), 16);
        let on_path = |p: &[f64; 3]| (p[1] - 1.0).abs() < 1e-12 && (p[0] == 0.5 || p[2] == 0.0);
        assert!(ntt.iter().all(on_path));
        assert!(matches!(
            model.ntt(&user[..1], 2.0, &device),
            Err(NetError::TooFewPathPoints { got: 1 })
        ));
        assert!(matches!(
            model.ntt(&user, -1.0, &device),
            Err(NetError::Diffusion(_))
        ));
    }
}
