//! [`PipelineError`]: everything that can stop a synthesis, as a value.

use std::path::PathBuf;

use macs_core::data::DataError;
use macs_core::export::WriteError;
use macs_core::hand::TemplateError;
use macs_core::nets::NetError;
use macs_core::object::{LoadError, ObjectError};
use macs_fit::FitError;

/// Why a request could not be synthesized or a motion not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// The mass is zero, negative, NaN or infinite.
    #[error("mass must be finite and positive, got {mass_kg} kg")]
    InvalidMass {
        /// The requested mass.
        mass_kg: f64,
    },
    /// A mass far outside anything the networks can be asked about.
    #[error(
        "{} kg is outside the {}–{} kg that can be synthesized (the networks were trained on {}–{} kg; is the unit kilograms?)",
        Readable(*mass_kg),
        crate::ACCEPTED_MASS_KG.start(),
        crate::ACCEPTED_MASS_KG.end(),
        crate::weights::TRAINED_MASS_KG.start(),
        crate::weights::TRAINED_MASS_KG.end()
    )]
    MassOutOfRange {
        /// The requested mass.
        mass_kg: f64,
    },
    /// A mesh file that loads but cannot be held: open, non-manifold, inside out, or of a size
    /// no hand can hold.
    #[error("cannot use the object mesh {path}: {reason}")]
    UnusableMesh {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A mass guidance beyond [`MAX_MASS_GUIDANCE`](crate::MAX_MASS_GUIDANCE).
    #[error(
        "mass guidance {} is above {}, beyond which the trajectories leave what hands can follow (1 is the shipped setting)",
        Readable(*weight),
        crate::MAX_MASS_GUIDANCE
    )]
    MassGuidanceTooStrong {
        /// The guidance weight asked for.
        weight: f32,
    },
    /// A drawn trajectory that cannot be followed.
    #[error("invalid trajectory: {reason}")]
    InvalidTrajectory {
        /// What is wrong with it.
        reason: String,
    },
    /// An input file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An object name that is no built-in shape and no file.
    #[error("{name}: not sphere, box, cone or cylinder, and no such mesh file")]
    UnknownObject {
        /// The name given.
        name: String,
    },
    /// The object could not be built.
    #[error(transparent)]
    Object(#[from] ObjectError),
    /// A mesh file could not be read.
    #[error("cannot load the object mesh {path}: {source}")]
    Mesh {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: LoadError,
    },
    /// The hand model could not be built.
    #[error(transparent)]
    HandModel(#[from] TemplateError),
    /// A network failed to load or to run.
    #[error(transparent)]
    Network(#[from] NetError),
    /// The hand fit failed.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// An export could not be encoded.
    #[error(transparent)]
    Encode(#[from] DataError),
    /// An export could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A JSON export could not be encoded or parsed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A motion that cannot be exported as it is (no frames, mismatched lengths, non-finite
    /// values, hand models that do not fit it).
    #[error("cannot export the motion: {reason}")]
    Export {
        /// What is wrong.
        reason: String,
    },
    /// The caller's observer stopped the synthesis before `stage`.
    #[error("synthesis cancelled before the {stage} stage")]
    Cancelled {
        /// The stage that did not run.
        stage: crate::Stage,
    },
    /// A motion record (a file read, or one about to be written) is not one of this version.
    #[error("not a motion record of this version: {reason}")]
    Format {
        /// What does not match.
        reason: String,
    },
}

/// An error and its causes as one line, each said once. Our errors repeat their cause's text
/// in their own message, so that `to_string` alone tells a library user everything, and also
/// expose it as `source()`; printing the whole chain (anyhow's `{:#}`) would then say the
/// same reason two or three times. A cause whose text already ends the line is left out.
pub fn describe(error: &(dyn std::error::Error + 'static)) -> String {
    let mut line = String::new();
    for cause in std::iter::successors(Some(error), |e| e.source()) {
        let message = cause.to_string();
        if !line.ends_with(&message) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&message);
        }
    }
    line
}

/// A number in a message: as Rust writes it where that is short, in scientific notation where
/// it would spell out hundreds of digits (a mass of 1e300 kg, a path reaching 1e12 m).
/// Generic over the float type so an `f32` is written as the `f32` it is (1e30, not the
/// 1.0000000150474662e30 of its `f64` widening).
pub(crate) struct Readable<T>(pub T);

impl<T> std::fmt::Display for Readable<T>
where
    T: Copy + Into<f64> + std::fmt::Display + std::fmt::LowerExp,
{
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let magnitude = self.0.into().abs();
        if magnitude == 0.0 || !magnitude.is_finite() || (1e-4..1e6).contains(&magnitude) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_already_in_the_message_is_said_once() {
        let io = std::io::Error::other("disk full");
        let error = PipelineError::Read {
            path: "clip.npz".into(),
            source: io,
        };
        assert_eq!(error.to_string(), "cannot read clip.npz: disk full");
        assert_eq!(describe(&error), "cannot read clip.npz: disk full");
        // A context above it that does not repeat it is kept, and so is the rest.
        #[derive(Debug, thiserror::Error)]
        #[error("loading the motion")]
        struct Loading(#[source] PipelineError);
        assert_eq!(
            describe(&Loading(error)),
            "loading the motion: cannot read clip.npz: disk full"
        );
    }

    #[test]
    fn numbers_in_messages_stay_short() {
        let shown = |x: f64| Readable(x).to_string();
        assert_eq!(shown(12.0), "12");
        assert_eq!(shown(0.05), "0.05");
        assert_eq!(shown(-2.5), "-2.5");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(1e300), "1e300");
        assert_eq!(shown(1e-9), "1e-9");
        assert_eq!(shown(f64::INFINITY), "inf");
        assert_eq!(Readable(1e30_f32).to_string(), "1e30");
        let error = PipelineError::MassOutOfRange { mass_kg: 1e300 };
        assert!(
            error.to_string().starts_with("1e300 kg is outside"),
            "{error}"
        );
    }
}
