//! Diversity and multimodality of a set of motions (the paper's Table 1), as Guo et al. define
//! them for Action2Motion, computed on feature vectors of a motion-recognition network.
//!
//! # Definitions
//!
//! Let v₁ … v_n be the feature vectors of n motions and a_i the action of motion i.
//!
//! - **Diversity**: draw two index sets of S_d = [`DiversityOptions::diversity_pairs`] motions
//!   each, independently and without replacement within a set, pair them in draw order, and
//!   average the Euclidean distances ‖v_i − v'_i‖ over the S_d pairs. It measures how much the
//!   motions vary over the whole set.
//! - **Multimodality**: for every action c, draw two sets of S_l =
//!   [`DiversityOptions::multimodality_pairs`] motions of that action the same way and average
//!   ‖v_{c,i} − v'_{c,i}‖ over all C · S_l pairs. It measures how much the motions of one action
//!   vary, i.e. whether a condition produces more than one mode. Each action's own mean over
//!   the repeats is kept too ([`Variety::multimodality_by_action`]).
//!
//! (The paper's text describes the two the other way round; the formulas above are Guo et al.'s,
//! which the paper cites and whose numbers it reports: its multimodality is below its diversity.)
//!
//! Both are repeated [`DiversityOptions::repeats`] times with independent draws; the result is
//! the mean and the half-width of its 95 % confidence interval (1.96 σ / √R), the "±" of
//! Action2Motion's tables. When a set or an action has fewer motions than the draw asks for,
//! the draw takes all of them (so S is the smaller of the two); an action with fewer than two
//! motions is left out of multimodality, and there must be at least two motions in all.
//!
//! The values are in the units of the features, so they compare generated motions with ground
//! truth through the same network, never with the paper's numbers from another network.

use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::MetricsError;
use crate::action::Action;
use crate::seed::derive_seed;

/// The sizes of the draws; the defaults are Action2Motion's (S_d = 200, S_l = 20, 20 repeats).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiversityOptions {
    /// S_d, the pairs of one diversity draw.
    pub diversity_pairs: usize,
    /// S_l, the pairs per action of one multimodality draw.
    pub multimodality_pairs: usize,
    /// R, how many independent draws are averaged.
    pub repeats: usize,
    /// Seed of the draws.
    pub seed: u64,
}

impl Default for DiversityOptions {
    fn default() -> Self {
        Self {
            diversity_pairs: 200,
            multimodality_pairs: 20,
            repeats: 20,
            seed: 0,
        }
    }
}

/// A mean over repeated draws and the half-width of its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// The mean over the draws.
    pub mean: f64,
    /// 1.96 σ / √R over the R draws (0 for one draw).
    pub confidence_95: f64,
}

impl Spread {
    /// The mean and 95 % half-width of `values` (at least one).
    fn of(values: &[f64]) -> Spread {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        Spread {
            mean,
            confidence_95: 1.96 * variance.sqrt() / n.sqrt(),
        }
    }
}

/// Diversity and multimodality of one set of motions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variety {
    /// Diversity: variation over the whole set.
    pub diversity: Spread,
    /// Multimodality: variation within each action, averaged over the actions.
    pub multimodality: Spread,
    /// The same per action, from the same draws, in [`Action::ALL`]'s order (actions with
    /// fewer than two motions left out): the average can hide one action that has a single
    /// mode behind another that overshoots. Empty in reports from before it was measured.
    #[serde(default)]
    pub multimodality_by_action: Vec<ActionSpread>,
}

/// One action's multimodality.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActionSpread {
    /// The action whose motions were drawn.
    pub action: Action,
    /// Their mean pair distance over the repeats.
    pub multimodality: Spread,
}

/// Diversity and multimodality (see the module docs) of the motions with feature vectors
/// `features` and actions `actions`.
///
/// # Errors
///
/// [`MetricsError::SizeMismatch`] when `actions` does not have one entry per feature vector
/// or the vectors differ in length, [`MetricsError::Empty`] for fewer than two motions, empty
/// vectors or no repeats, and [`MetricsError::NonFinite`] for a NaN or infinite feature.
pub fn variety(
    features: &[Vec<f32>],
    actions: &[Action],
    options: &DiversityOptions,
) -> Result<Variety, MetricsError> {
    check_features(features, actions)?;
    if options.repeats == 0 {
        return Err(MetricsError::Empty {
            what: "the repeats of a diversity draw",
        });
    }
    let by_action: Vec<(Action, Vec<usize>)> = Action::ALL
        .iter()
        .map(|&action| {
            let members = (0..actions.len())
                .filter(|&i| actions[i] == action)
                .collect();
            (action, members)
        })
        .filter(|(_, members): &(Action, Vec<usize>)| members.len() >= 2)
        .collect();
    let everyone: Vec<usize> = (0..features.len()).collect();
    let (mut diversity, mut multimodality) = (Vec::new(), Vec::new());
    // One row of draws per action, one column per repeat.
    let mut per_action_draws = vec![Vec::with_capacity(options.repeats); by_action.len()];
    for repeat in 0..options.repeats as u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(options.seed, &[repeat]));
        diversity.push(mean_pair_distance(
            features,
            &everyone,
            options.diversity_pairs,
            &mut rng,
        ));
        let per_action: Vec<f64> = by_action
            .iter()
            .map(|(_, members)| {
                mean_pair_distance(features, members, options.multimodality_pairs, &mut rng)
            })
            .collect();
        for (draws, &value) in per_action_draws.iter_mut().zip(&per_action) {
            draws.push(value);
        }
        if !per_action.is_empty() {
            multimodality.push(per_action.iter().sum::<f64>() / per_action.len() as f64);
        }
    }
    Ok(Variety {
        diversity: Spread::of(&diversity),
        multimodality: if multimodality.is_empty() {
            Spread {
                mean: 0.0,
                confidence_95: 0.0,
            }
        } else {
            Spread::of(&multimodality)
        },
        multimodality_by_action: by_action
            .iter()
            .zip(&per_action_draws)
            .map(|(&(action, _), draws)| ActionSpread {
                action,
                multimodality: Spread::of(draws),
            })
            .collect(),
    })
}

/// Mean ‖v_i − v'_i‖ over the pairs of two independent draws of `pairs` members (without
/// replacement within a draw; all members when there are fewer).
fn mean_pair_distance(
    features: &[Vec<f32>],
    members: &[usize],
    pairs: usize,
    rng: &mut ChaCha8Rng,
) -> f64 {
    let size = pairs.min(members.len()).max(1);
    let first = sample(rng, members.len(), size);
    let second = sample(rng, members.len(), size);
    let total: f64 = first
        .iter()
        .zip(second.iter())
        .map(|(a, b)| distance(&features[members[a]], &features[members[b]]))
        .sum();
    total / size as f64
}

fn distance(a: &[f32], b: &[f32]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn check_features(features: &[Vec<f32>], actions: &[Action]) -> Result<(), MetricsError> {
    if actions.len() != features.len() {
        return Err(MetricsError::SizeMismatch {
            what: "actions per motion",
            expected: features.len(),
            got: actions.len(),
        });
    }
    if features.len() < 2 {
        return Err(MetricsError::Empty {
            what: "a set of fewer than two motions",
        });
    }
    let width = features[0].len();
    if width == 0 {
        return Err(MetricsError::Empty {
            what: "a feature vector",
        });
    }
    for (index, vector) in features.iter().enumerate() {
        if vector.len() != width {
            return Err(MetricsError::SizeMismatch {
                what: "feature vector length",
                expected: width,
                got: vector.len(),
            });
        }
        if !vector.iter().all(|v| v.is_finite()) {
            return Err(MetricsError::NonFinite {
                what: "feature vectors",
                index,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn options(repeats: usize) -> DiversityOptions {
        DiversityOptions {
            repeats,
            ..DiversityOptions::default()
        }
    }

    #[test]
    fn identical_motions_have_no_variety() {
        let features = vec![vec![0.3, -1.0, 2.0]; 60];
        let actions: Vec<Action> = (0..60).map(|i| Action::ALL[i % 6]).collect();
        let v = variety(&features, &actions, &options(5)).unwrap();
        assert_eq!(v.diversity.mean, 0.0);
        assert_eq!(v.multimodality.mean, 0.0);
        assert_eq!(v.diversity.confidence_95, 0.0);
    }

    #[test]
    fn one_point_per_action_is_diverse_but_not_multimodal() {
        // Action k's motions all sit at k · 3 on one axis: within an action nothing varies;
        // across the set a random pair is |k − k'| · 3 apart, whose mean over independent
        // uniform k, k' in 0..6 is 3 · 35/18.
        let features: Vec<Vec<f32>> = (0..600).map(|i| vec![3.0 * (i % 6) as f32, 0.0]).collect();
        let actions: Vec<Action> = (0..600).map(|i| Action::ALL[i % 6]).collect();
        let v = variety(&features, &actions, &options(40)).unwrap();
        assert_eq!(v.multimodality.mean, 0.0);
        let expected = 3.0 * 35.0 / 18.0;
        assert!(
            (v.diversity.mean - expected).abs() < 3.0 * v.diversity.confidence_95 + 0.05,
            "{:?} vs {expected}",
            v.diversity
        );
        assert!(v.diversity.confidence_95 > 0.0);
    }

    #[test]
    fn each_action_has_its_own_multimodality_and_the_average_is_theirs() {
        // Lift's motions alternate between two points 2 apart, so a random pair of them is
        // 0 or 2 apart with equal odds: mean 1. Hold's sit on one point, and throw has a
        // single motion, too few to pair: left out.
        let mut features: Vec<Vec<f32>> = (0..400).map(|i| vec![2.0 * (i % 2) as f32]).collect();
        let mut actions = vec![Action::Lift; 400];
        features.extend(std::iter::repeat_n(vec![5.0], 50));
        actions.extend(std::iter::repeat_n(Action::Hold, 50));
        features.push(vec![-3.0]);
        actions.push(Action::Throw);
        let v = variety(&features, &actions, &options(200)).unwrap();
        let by_action: Vec<Action> = v.multimodality_by_action.iter().map(|a| a.action).collect();
        assert_eq!(by_action, [Action::Lift, Action::Hold]);
        let lift = v.multimodality_by_action[0].multimodality;
        assert!(
            (lift.mean - 1.0).abs() < 3.0 * lift.confidence_95 + 0.01,
            "lift {lift:?}"
        );
        assert_eq!(v.multimodality_by_action[1].multimodality.mean, 0.0);
        let average = (lift.mean + 0.0) / 2.0;
        assert!((v.multimodality.mean - average).abs() < 1e-12, "{v:?}");
    }

    #[test]
    fn full_draws_match_the_brute_force_mean_distance() {
        // With S as large as the set, each draw is a random permutation pairing: averaged over
        // many draws it tends to the mean over all ordered pairs (i, j), i = j included.
        let features: Vec<Vec<f32>> = (0..12)
            .map(|i| {
                vec![
                    (i as f32 * 0.7).sin(),
                    (i as f32 * 1.3).cos(),
                    i as f32 * 0.1,
                ]
            })
            .collect();
        let actions = vec![Action::Lift; 12];
        let mut brute = 0.0;
        for a in &features {
            for b in &features {
                brute += distance(a, b);
            }
        }
        brute /= 144.0;
        let draws = DiversityOptions {
            diversity_pairs: 12,
            multimodality_pairs: 12,
            repeats: 4000,
            seed: 3,
        };
        let v = variety(&features, &actions, &draws).unwrap();
        assert!((v.diversity.mean - brute).abs() < 0.01, "{v:?} vs {brute}");
        // One action holds every motion, so both measures draw from the same set.
        assert!(
            (v.multimodality.mean - brute).abs() < 0.01,
            "{v:?} vs {brute}"
        );
    }

    #[test]
    fn same_seed_same_numbers_and_bad_input_is_refused() {
        let features: Vec<Vec<f32>> = (0..30).map(|i| vec![i as f32, 1.0]).collect();
        let actions: Vec<Action> = (0..30).map(|i| Action::ALL[i % 6]).collect();
        let a = variety(&features, &actions, &options(3)).unwrap();
        assert_eq!(a, variety(&features, &actions, &options(3)).unwrap());
        let other = DiversityOptions {
            seed: 9,
            ..options(3)
        };
        assert_ne!(a, variety(&features, &actions, &other).unwrap());

        assert!(matches!(
            variety(&features[..1], &actions[..1], &options(3)),
            Err(MetricsError::Empty { .. })
        ));
        assert!(matches!(
            variety(&features, &actions[..5], &options(3)),
            Err(MetricsError::SizeMismatch { .. })
        ));
        let mut ragged = features.clone();
        ragged[4] = vec![1.0];
        assert!(matches!(
            variety(&ragged, &actions, &options(3)),
            Err(MetricsError::SizeMismatch { .. })
        ));
        let mut nan = features;
        nan[7][0] = f32::NAN;
        assert_eq!(
            variety(&nan, &actions, &options(3)),
            Err(MetricsError::NonFinite {
                what: "feature vectors",
                index: 7
            })
        );
    }
}
