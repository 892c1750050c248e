//! [`DiffusionError`]: everything that can be wrong with a schedule, a sampler setting, a batch
//! of timesteps or a conditioning input.

/// Why a noise schedule could not be built, a tensor could not be noised or denoised, a sampler
/// could not run, or a conditioning vector could not be made.
///
/// Every variant carries the offending value, so the message says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DiffusionError {
    /// A schedule needs at least one diffusion step.
    #[error("a noise schedule needs at least one diffusion step, got T = 0")]
    NoSteps,
    /// A variance β_t outside the open interval (0, 1): 0 adds no noise and makes x̂₀ undefined
    /// at that step, 1 destroys the signal in one step.
    #[error("beta at step {step} is {beta}, but must lie strictly between 0 and 1")]
    BetaOutOfRange {
        /// The 0-based step index.
        step: usize,
        /// The offending value.
        beta: f64,
    },
    /// A schedule quantity is NaN, infinite, or (for ᾱ_t) underflowed to zero.
    #[error("{quantity} at step {step} is {value}, which is not a usable finite value")]
    NonFinite {
        /// Which quantity (`"beta"`, `"alpha_bar"`, ...).
        quantity: &'static str,
        /// The 0-based step index.
        step: usize,
        /// The offending value.
        value: f64,
    },
    /// A parameter of a schedule family is outside its domain.
    #[error("schedule parameter {name} = {value} is invalid: {reason}")]
    InvalidScheduleParameter {
        /// The parameter's name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the domain is.
        reason: &'static str,
    },
    /// A timestep index not below the schedule's number of steps.
    #[error("timestep {t} is out of range for a schedule of {steps} steps (valid: 0..{steps})")]
    TimestepOutOfRange {
        /// The offending 0-based timestep.
        t: usize,
        /// The schedule's number of steps T.
        steps: usize,
    },
    /// The number of timesteps differs from the tensor's batch size (its first dimension).
    #[error("{got} timesteps given for a batch of {expected}")]
    BatchMismatch {
        /// The batch size of the tensor.
        expected: usize,
        /// The number of timesteps.
        got: usize,
    },
    /// Two tensors that must have the same shape do not (e.g. x₀ and ε, or a predictor's output
    /// and its input).
    #[error("tensor shape {got:?} does not match the expected {expected:?}")]
    ShapeMismatch {
        /// The shape that was required.
        expected: Vec<usize>,
        /// The shape that was given.
        got: Vec<usize>,
    },
    /// A DDIM step count of 0 or more than the schedule has.
    #[error("DDIM needs between 1 and {steps} sampling steps, got {sampling_steps}")]
    InvalidSamplingSteps {
        /// The requested number of sampling steps.
        sampling_steps: usize,
        /// The schedule's number of steps T.
        steps: usize,
    },
    /// A DDIM η outside [0, 1] (beyond 1 the deterministic part would need a negative variance).
    #[error("DDIM eta must lie in [0, 1], got {eta}")]
    InvalidEta {
        /// The offending value.
        eta: f64,
    },
    /// A clip range that is empty or not finite.
    #[error("clip range [{min}, {max}] is invalid: need finite min < max")]
    InvalidClipRange {
        /// The lower bound given.
        min: f32,
        /// The upper bound given.
        max: f32,
    },
    /// A guidance weight that is negative or not finite.
    #[error("guidance weight {weight} is invalid: need a finite w >= 0 (1 = no guidance)")]
    InvalidGuidance {
        /// The weight given.
        weight: f32,
    },
    /// A mass that is not a finite positive number of kilograms.
    #[error("mass must be finite and positive, got {mass_kg} kg")]
    InvalidMass {
        /// The offending value.
        mass_kg: f64,
    },
}
