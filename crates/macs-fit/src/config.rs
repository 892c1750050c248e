//! Weights and solver settings of the fit (paper Eq. 15, defaults from its supplementary).

use crate::error::FitError;

/// Weights of the terms of Eq. 15.
///
/// Distances enter the cost in **millimetres**: with the paper's weights, metres would let the
/// pose prior (radians², weight 0.001) outweigh a centimetre of keypoint error, while
/// millimetres leave it the weak tie-breaker it is meant to be — it only decides the angles
/// that keypoints and contacts cannot see (such as the thumb's roll when the thumb is straight).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct FitWeights {
    /// λ_data: squared keypoint error (mm²).
    pub data: f64,
    /// λ_touch: squared distance of contact vertices to the surface (mm²) plus the normal term.
    pub touch: f64,
    /// Weight of the normal part of L_touch relative to its distance part. The normal residual
    /// is `1 + cos(n_hand, n_object)`: zero when the hand's outward normal points straight into
    /// the object, which is how a palm or finger pad lies flat on a surface.
    pub touch_normal: f64,
    /// λ_col: squared penetration depth of vertices inside the object (mm²).
    pub collision: f64,
    /// λ_prior: squared joint angles (rad²).
    pub prior: f64,
    /// Temporal smoothness: squared change of the parameters from the previous frame's solution
    /// (translation in mm, rotation and angles in rad). Zero (off) by default, as in the paper.
    pub smoothness: f64,
}

impl Default for FitWeights {
    fn default() -> Self {
        Self {
            data: 1.0,
            touch: 0.7,
            touch_normal: 1.0,
            collision: 0.8,
            prior: 0.001,
            smoothness: 0.0,
        }
    }
}

/// Everything that controls a fit.
///
/// Read from a file, a setting this version does not know is refused rather than ignored:
/// `smoothing_sigma_frames` left the config on 2026-12-22 (the pipeline smooths hands and
/// object together, `smooth_fitted`), and a saved config that still sets it would otherwise
/// fit unsmoothed hands without a word.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitConfig {
    /// Term weights.
    pub weights: FitWeights,
    /// A vertex is a requested contact when its contact probability exceeds this (paper: 0.5).
    pub contact_threshold: f32,
    /// Most Levenberg–Marquardt iterations per frame and hand when warm-started from the
    /// previous frame.
    pub max_iterations: usize,
    /// Most iterations from a fresh start (the first frame, or a restart): the rest pose is far
    /// from most targets, so it needs many more than a warm start.
    pub max_fresh_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub relative_tolerance: f64,
    /// Initial Marquardt damping.
    pub initial_damping: f64,
    /// Deepest penetration (mm) a hand may keep after the fit of Eq. 15. A squared penalty
    /// leaves a vertex where the keypoints' pull balances it, often millimetres deep; a hand
    /// deeper than this is solved again from its solution with λ_col ten times larger and a
    /// collision margin of at least [`PUSH_OUT_MARGIN_MM`], up to three times, and the
    /// shallower result kept. `None` (the default): the paper's fit alone. Off by default
    /// because after the paper's fit most frames of generated keypoints penetrate a little,
    /// and each round is another full solve; after [`FitConfig::non_penetrating`]'s stiffer,
    /// offset L_col few do (docs/fitting.md has the figures).
    pub penetration_tolerance_mm: Option<f64>,
    /// Clearance L_col asks of every vertex, in mm: vertices inside the object or closer to
    /// its surface than this are pulled to the surface moved this far out. 0 (the default) is
    /// the paper's Eq. 18. The push-out's rounds use at least [`PUSH_OUT_MARGIN_MM`].
    pub collision_margin_mm: f64,
}

/// The collision margin of the push-out's rounds ([`FitConfig::penetration_tolerance_mm`]).
///
/// A squared penalty balances the keypoints' pull instead of overruling it, so with the surface
/// itself as the aim a hand ends a little inside it however stiff the term (0.084 mm after
/// three rounds on the 6 mm sunk palm of `tests/fitting.rs`; 0.036 mm with a 0.5 mm margin,
/// 0.000 mm with 1 mm). Aiming a millimetre out puts that balance outside the object;
/// requested contacts still pull to the surface itself, and settle between the two.
pub const PUSH_OUT_MARGIN_MM: f64 = 1.0;

/// The deepest penetration (mm) that [`FitConfig::pushed_out`] and
/// [`FitConfig::non_penetrating`] let a hand keep: the paper's m_dist of 0.041 mm rounded up.
pub const PUSH_OUT_TOLERANCE_MM: f64 = 0.05;

impl Default for FitConfig {
    /// The fit as the paper describes it: Eq. 15 with its weights.
    fn default() -> Self {
        Self {
            weights: FitWeights::default(),
            contact_threshold: 0.5,
            max_iterations: 12,
            max_fresh_iterations: 40,
            relative_tolerance: 1e-4,
            initial_damping: 1e-3,
            penetration_tolerance_mm: None,
            collision_margin_mm: 0.0,
        }
    }
}

impl FitConfig {
    /// The fit for generated keypoints, which the pipeline runs: Eq. 15 with L_col twenty
    /// times as stiff (λ_col 16) and aimed at the surface moved 2 mm out
    /// ([`FitConfig::collision_margin_mm`]), and the push-out's extra rounds
    /// ([`FitConfig::penetration_tolerance_mm`]) for the few hands that one solve leaves
    /// deeper than [`PUSH_OUT_TOLERANCE_MM`].
    ///
    /// HandDiff's keypoints sink a hand a few millimetres into the object, and with the
    /// paper's weights in our millimetre units the squared penalty leaves it where the
    /// keypoints' pull balances it: on the shipped cascade, a mean deepest penetration of
    /// 2.6 mm a frame (the paper reports 0.041 mm). Aimed past the surface, the stiffer
    /// penalty's balance lies just outside it, with requested contacts about 1.8 mm farther
    /// from the surface (still well inside the 5 mm that counts as touching). One solve
    /// leaves a few hands of fast, light clips still inside, where the frame's budget of cost
    /// evaluations runs out first (0.18 mm a frame at 0.175 kg); the rounds, each with a fresh
    /// budget, take those out at no fitting time that shows above the noise, where the
    /// paper's fit pushed out ([`FitConfig::pushed_out`]) takes several times its own
    /// (generated clips, docs/fitting.md). A wider margin moves every contact farther off and
    /// still leaves some hands inside. The synthetic capture keeps the paper's fit: its
    /// choreographed keypoints lie on the surface.
    pub fn non_penetrating() -> Self {
        let paper = Self::default();
        Self {
            weights: FitWeights {
                collision: 20.0 * paper.weights.collision,
                ..paper.weights
            },
            collision_margin_mm: 2.0,
            penetration_tolerance_mm: Some(PUSH_OUT_TOLERANCE_MM),
            ..paper
        }
    }

    /// The paper's fit, then pushed out of the object to within [`PUSH_OUT_TOLERANCE_MM`]
    /// ([`FitConfig::penetration_tolerance_mm`]).
    pub fn pushed_out() -> Self {
        Self {
            penetration_tolerance_mm: Some(PUSH_OUT_TOLERANCE_MM),
            ..Self::default()
        }
    }

    /// Whether every setting is one the solver can work with: weights, tolerances and margins
    /// finite and not negative, a damping above 0, a contact threshold
    /// in 0–1 and at least one iteration from a fresh start. A NaN weight would make the
    /// cost NaN, which stops the solver before its first step and returns the hands unfitted
    /// with no error; a configuration read from a file can hold one.
    ///
    /// # Errors
    ///
    /// [`FitError::InvalidConfig`] naming the first setting that is not.
    pub fn check(&self) -> Result<(), FitError> {
        let invalid = |setting, value: f64, needs| FitError::InvalidConfig {
            setting,
            value,
            needs,
        };
        let w = &self.weights;
        let not_negative = [
            ("weights.data", w.data),
            ("weights.touch", w.touch),
            ("weights.touch_normal", w.touch_normal),
            ("weights.collision", w.collision),
            ("weights.prior", w.prior),
            ("weights.smoothness", w.smoothness),
            ("relative_tolerance", self.relative_tolerance),
            ("collision_margin_mm", self.collision_margin_mm),
            (
                "penetration_tolerance_mm",
                self.penetration_tolerance_mm.unwrap_or(0.0),
            ),
        ];
        if let Some((setting, value)) = not_negative
            .into_iter()
            .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
        {
            return Err(invalid(setting, value, "a finite value of at least 0"));
        }
        let positive = [("initial_damping", self.initial_damping)];
        if let Some((setting, value)) = positive
            .into_iter()
            .find(|(_, v)| !(v.is_finite() && *v > 0.0))
        {
            return Err(invalid(setting, value, "a finite value above 0"));
        }
        let threshold = f64::from(self.contact_threshold);
        if !(0.0..=1.0).contains(&threshold) {
            return Err(invalid(
                "contact_threshold",
                threshold,
                "a probability in 0–1",
            ));
        }
        if self.max_fresh_iterations == 0 {
            return Err(invalid("max_fresh_iterations", 0.0, "at least 1"));
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_config_round_trips_and_a_setting_this_version_lacks_is_refused() {
        let config = FitConfig::non_penetrating();
        let json = serde_json::to_value(config).unwrap();
        assert_eq!(
            serde_json::from_value::<FitConfig>(json.clone()).unwrap(),
            config
        );
        let mut old = json;
        old["smoothing_sigma_frames"] = serde_json::json!(3.0);
        let error = serde_json::from_value::<FitConfig>(old).unwrap_err();
        assert!(
            error.to_string().contains("smoothing_sigma_frames"),
            "{error}"
        );
    }

    #[test]
    fn the_presets_pass_and_each_unusable_setting_is_named() {
        for config in [
            FitConfig::default(),
            FitConfig::non_penetrating(),
            FitConfig::pushed_out(),
        ] {
            config.check().unwrap();
        }
        let paper = FitConfig::default();
        let refused = |config: FitConfig, setting: &str| {
            let error = config.check().unwrap_err();
            assert!(
                matches!(error, FitError::InvalidConfig { setting: s, .. } if s == setting),
                "{error}"
            );
        };
        let weights = |weights: FitWeights| FitConfig { weights, ..paper };
        refused(
            weights(FitWeights {
                data: f64::NAN,
                ..paper.weights
            }),
            "weights.data",
        );
        refused(
            weights(FitWeights {
                collision: -0.8,
                ..paper.weights
            }),
            "weights.collision",
        );
        refused(
            FitConfig {
                contact_threshold: 1.5,
                ..paper
            },
            "contact_threshold",
        );
        refused(
            FitConfig {
                max_fresh_iterations: 0,
                ..paper
            },
            "max_fresh_iterations",
        );
        refused(
            FitConfig {
                penetration_tolerance_mm: Some(f64::INFINITY),
                ..paper
            },
            "penetration_tolerance_mm",
        );
        refused(
            FitConfig {
                initial_damping: 0.0,
                ..paper
            },
            "initial_damping",
        );
        // Zero weights are ablations (the paper's fit without L_touch or L_col), not errors.
        weights(FitWeights {
            touch: 0.0,
            collision: 0.0,
            ..paper.weights
        })
        .check()
        .unwrap();
    }
}
