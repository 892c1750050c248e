//! Linear blend skinning weights: which bones move each vertex of the hand mesh, and how much.

use super::skeleton::Joint;

/// Most bones that influence one vertex (the glTF `JOINTS_0`/`WEIGHTS_0` limit).
pub const MAX_INFLUENCES: usize = 4;

/// One bone's share of a vertex. The bone is the one that starts at `joint`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Influence {
    /// The joint whose bone moves the vertex (never a tip: tips carry no bone).
    pub joint: Joint,
    /// The share, in `[0, 1]`; the shares of one vertex sum to 1.
    pub weight: f64,
}

/// Per-vertex bone influences, in the mesh's vertex order.
#[derive(Debug, Clone, PartialEq)]
pub struct SkinWeights {
    influences: Vec<Vec<Influence>>,
}

/// Why a set of skinning weights was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SkinError {
    /// A vertex has no influence, too many, a tip joint, or weights that are negative,
    /// non-finite or do not sum to one.
    #[error("vertex {vertex}: {reason}")]
    InvalidVertex {
        /// The offending vertex.
        vertex: usize,
        /// What is wrong with it.
        reason: String,
    },
}

impl SkinWeights {
    /// Checks and stores per-vertex influences (at most [`MAX_INFLUENCES`] each, weights
    /// summing to 1 within 1e-6, bones only — no tip joints).
    pub fn new(influences: Vec<Vec<Influence>>) -> Result<Self, SkinError> {
        for (vertex, list) in influences.iter().enumerate() {
            let invalid = |reason: String| SkinError::InvalidVertex { vertex, reason };
            if list.is_empty() || list.len() > MAX_INFLUENCES {
                return Err(invalid(format!("{} influences", list.len())));
            }
            if let Some(i) = list.iter().find(|i| i.joint.is_tip()) {
                return Err(invalid(format!("{:?} carries no bone", i.joint)));
            }
            if list.iter().any(|i| !i.weight.is_finite() || i.weight < 0.0) {
                return Err(invalid("negative or non-finite weight".into()));
            }
            let sum: f64 = list.iter().map(|i| i.weight).sum();
            if (sum - 1.0).abs() > 1e-6 {
                return Err(invalid(format!("weights sum to {sum}")));
            }
        }
        Ok(Self { influences })
    }

    /// Number of vertices covered.
    pub fn len(&self) -> usize {
        self.influences.len()
    }

    /// Whether no vertex is covered.
    pub fn is_empty(&self) -> bool {
        self.influences.is_empty()
    }

    /// The influences of vertex `v`.
    pub fn of(&self, v: usize) -> &[Influence] {
        &self.influences[v]
    }

    /// All vertices' influences, in vertex order.
    pub fn iter(&self) -> impl Iterator<Item = &[Influence]> {
        self.influences.iter().map(Vec::as_slice)
    }
}
