//! What the hands do with the object: the six actions of the capture protocol.

use std::fmt;
use std::str::FromStr;

/// One of the manipulations MACS is trained on (paper Sec. A), plus `Hold`, a static grasp
/// that stands in for the paper's action-free grasp synthesis (Fig. 4).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Action {
    /// Toss the object up and catch it.
    Throw,
    /// Hand it from one hand to the other.
    Pass,
    /// Raise it and put it back down.
    Lift,
    /// Carry it sideways.
    Move,
    /// Draw a circle with it.
    Circle,
    /// Hold it still.
    Hold,
}

/// How many actions there are: the length of the one-hot conditioning vector.
pub const ACTION_COUNT: usize = 6;

impl Action {
    /// Every action, in one-hot order.
    pub const ALL: [Action; ACTION_COUNT] = [
        Action::Throw,
        Action::Pass,
        Action::Lift,
        Action::Move,
        Action::Circle,
        Action::Hold,
    ];

    /// Position in [`Action::ALL`], which is also the hot index of [`Action::one_hot`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The action at `index` of [`Action::ALL`].
    pub fn from_index(index: usize) -> Option<Action> {
        Action::ALL.get(index).copied()
    }

    /// The lowercase name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Action::Throw => "throw",
            Action::Pass => "pass",
            Action::Lift => "lift",
            Action::Move => "move",
            Action::Circle => "circle",
            Action::Hold => "hold",
        }
    }

    /// The conditioning vector the networks read.
    pub fn one_hot(self) -> [f32; ACTION_COUNT] {
        std::array::from_fn(|k| if k == self.index() { 1.0 } else { 0.0 })
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An action name that is not one of [`Action::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown action {given:?}: expected one of throw, pass, lift, move, circle, hold")]
pub struct UnknownAction {
    /// What was given.
    pub given: String,
}

impl FromStr for Action {
    type Err = UnknownAction;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.trim().to_ascii_lowercase();
        Action::ALL
            .into_iter()
            .find(|a| a.name() == wanted)
            .ok_or_else(|| UnknownAction {
                given: s.to_owned(),
            })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_indices_match_the_one_hot() {
        for action in Action::ALL {
            assert_eq!(action.name().parse::<Action>(), Ok(action));
            assert_eq!(Action::from_index(action.index()), Some(action));
            let hot = action.one_hot();
            assert_eq!(hot.iter().sum::<f32>(), 1.0);
            assert_eq!(hot[action.index()], 1.0);
        }
        assert_eq!(" Throw ".parse::<Action>(), Ok(Action::Throw));
        let error = "juggle".parse::<Action>().unwrap_err();
        assert!(error.to_string().contains("juggle"));
        assert_eq!(Action::from_index(ACTION_COUNT), None);
    }
}
