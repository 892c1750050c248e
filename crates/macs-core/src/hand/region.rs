//! Which part of the hand a vertex belongs to: palm, finger or fingertip. Grasp statistics
//! (palm versus fingertip contact shares) and the contact metrics read this.

use super::skeleton::Joint;
use super::skin::SkinWeights;

/// A coarse region of the hand surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HandRegion {
    /// The palm, including the thenar eminence at the thumb's metacarpal.
    Palm,
    /// Proximal and middle phalanges.
    Finger,
    /// Distal phalanges: the pads.
    Fingertip,
}

impl HandRegion {
    /// The region of flesh carried by `joint`'s bone.
    pub fn of_joint(joint: Joint) -> HandRegion {
        use Joint::*;
        match joint {
            Wrist
            | ThumbMetacarpal
            | IndexFingerMetacarpal
            | MiddleFingerMetacarpal
            | RingFingerMetacarpal
            | PinkyFingerMetacarpal => HandRegion::Palm,
            ThumbPhalanxDistal
            | ThumbTip
            | IndexFingerPhalanxDistal
            | IndexFingerTip
            | MiddleFingerPhalanxDistal
            | MiddleFingerTip
            | RingFingerPhalanxDistal
            | RingFingerTip
            | PinkyFingerPhalanxDistal
            | PinkyFingerTip => HandRegion::Fingertip,
            _ => HandRegion::Finger,
        }
    }

    /// The region of every vertex: that of the bone with the largest skinning weight.
    pub fn of_vertices(weights: &SkinWeights) -> Vec<HandRegion> {
        weights
            .iter()
            .map(|influences| {
                influences
                    .iter()
                    .max_by(|a, b| a.weight.total_cmp(&b.weight))
                    .map_or(HandRegion::Palm, |i| HandRegion::of_joint(i.joint))
            })
            .collect()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::hand::{HandModel, HandParams, Joint};

    #[test]
    fn regions_follow_the_bones() {
        let [_, right] = HandModel::procedural_pair().unwrap();
        let regions = HandRegion::of_vertices(right.template().weights());
        assert_eq!(regions.len(), right.vertex_count());
        let skeleton = right.pose(&HandParams::default());
        let joints = *skeleton.skeleton().joint_positions();
        let tip = joints[Joint::IndexFingerTip.index()];
        let wrist = joints[Joint::Wrist.index()];
        let nearest = |p: glam::DVec3| {
            (0..right.vertex_count())
                .min_by(|a, b| {
                    right.rest_vertices()[*a]
                        .distance(p)
                        .total_cmp(&right.rest_vertices()[*b].distance(p))
                })
                .unwrap()
        };
        assert_eq!(regions[nearest(tip)], HandRegion::Fingertip);
        assert_eq!(
            regions
                [nearest(wrist * 0.5 + joints[Joint::MiddleFingerPhalanxProximal.index()] * 0.5)],
            HandRegion::Palm
        );
        for region in [HandRegion::Palm, HandRegion::Finger, HandRegion::Fingertip] {
            let share =
                regions.iter().filter(|r| **r == region).count() as f64 / regions.len() as f64;
            assert!(share > 0.1, "{region:?}: {share}");
        }
    }
}
