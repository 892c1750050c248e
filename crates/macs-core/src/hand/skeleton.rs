//! The WebXR / OpenXR hand skeleton: 25 named joints in a flat array with parent indices.
//!
//! Joint names are the ones of the WebXR Hand Input specification, so clips exported on this
//! skeleton drive any rig whose bones carry the same names. The learned stages of MACS see only
//! the 21 MediaPipe keypoints, which are a view of these joints ([`KEYPOINTS`]).

/// Number of joints of one hand.
pub const JOINT_COUNT: usize = 25;

/// Number of keypoints of one hand seen by the learned stages (MediaPipe order).
pub const KEYPOINT_COUNT: usize = 21;

/// A joint of the WebXR hand skeleton. The discriminant is the joint's index.
///
/// A joint sits at the proximal end of the bone it is named after (`IndexFingerMetacarpal` is at
/// the carpometacarpal joint, `IndexFingerPhalanxProximal` at the knuckle); `*Tip` joints end
/// the chains and carry no bone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
#[allow(missing_docs)] // the names are the WebXR joint names, listed in `name()`
pub enum Joint {
    Wrist,
    ThumbMetacarpal,
    ThumbPhalanxProximal,
    ThumbPhalanxDistal,
    ThumbTip,
    IndexFingerMetacarpal,
    IndexFingerPhalanxProximal,
    IndexFingerPhalanxIntermediate,
    IndexFingerPhalanxDistal,
    IndexFingerTip,
    MiddleFingerMetacarpal,
    MiddleFingerPhalanxProximal,
    MiddleFingerPhalanxIntermediate,
    MiddleFingerPhalanxDistal,
    MiddleFingerTip,
    RingFingerMetacarpal,
    RingFingerPhalanxProximal,
    RingFingerPhalanxIntermediate,
    RingFingerPhalanxDistal,
    RingFingerTip,
    PinkyFingerMetacarpal,
    PinkyFingerPhalanxProximal,
    PinkyFingerPhalanxIntermediate,
    PinkyFingerPhalanxDistal,
    PinkyFingerTip,
}

/// The five digits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Finger {
    Thumb,
    Index,
    Middle,
    Ring,
    Pinky,
}

impl Finger {
    /// All digits, thumb first.
    pub const ALL: [Finger; 5] = [
        Finger::Thumb,
        Finger::Index,
        Finger::Middle,
        Finger::Ring,
        Finger::Pinky,
    ];

    /// The joints of this digit from proximal to tip (4 for the thumb, 5 for the others).
    pub fn joints(self) -> &'static [Joint] {
        use Joint::*;
        match self {
            Finger::Thumb => &[
                ThumbMetacarpal,
                ThumbPhalanxProximal,
                ThumbPhalanxDistal,
                ThumbTip,
            ],
            Finger::Index => &[
                IndexFingerMetacarpal,
                IndexFingerPhalanxProximal,
                IndexFingerPhalanxIntermediate,
                IndexFingerPhalanxDistal,
                IndexFingerTip,
            ],
            Finger::Middle => &[
                MiddleFingerMetacarpal,
                MiddleFingerPhalanxProximal,
                MiddleFingerPhalanxIntermediate,
                MiddleFingerPhalanxDistal,
                MiddleFingerTip,
            ],
            Finger::Ring => &[
                RingFingerMetacarpal,
                RingFingerPhalanxProximal,
                RingFingerPhalanxIntermediate,
                RingFingerPhalanxDistal,
                RingFingerTip,
            ],
            Finger::Pinky => &[
                PinkyFingerMetacarpal,
                PinkyFingerPhalanxProximal,
                PinkyFingerPhalanxIntermediate,
                PinkyFingerPhalanxDistal,
                PinkyFingerTip,
            ],
        }
    }

    /// The fingertip joint of this digit.
    pub fn tip(self) -> Joint {
        let joints = self.joints();
        joints[joints.len() - 1]
    }
}

/// The 21 MediaPipe hand keypoints as WebXR joints: wrist, then CMC, MCP, IP, tip of the thumb,
/// then MCP, PIP, DIP, tip of each finger. The finger metacarpal joints have no keypoint.
pub const KEYPOINTS: [Joint; KEYPOINT_COUNT] = {
    use Joint::*;
    [
        Wrist,
        ThumbMetacarpal,
        ThumbPhalanxProximal,
        ThumbPhalanxDistal,
        ThumbTip,
        IndexFingerPhalanxProximal,
        IndexFingerPhalanxIntermediate,
        IndexFingerPhalanxDistal,
        IndexFingerTip,
        MiddleFingerPhalanxProximal,
        MiddleFingerPhalanxIntermediate,
        MiddleFingerPhalanxDistal,
        MiddleFingerTip,
        RingFingerPhalanxProximal,
        RingFingerPhalanxIntermediate,
        RingFingerPhalanxDistal,
        RingFingerTip,
        PinkyFingerPhalanxProximal,
        PinkyFingerPhalanxIntermediate,
        PinkyFingerPhalanxDistal,
        PinkyFingerTip,
    ]
};

impl Joint {
    /// All joints in index order (parents before children).
    pub const ALL: [Joint; JOINT_COUNT] = {
        use Joint::*;
        [
            Wrist,
            ThumbMetacarpal,
            ThumbPhalanxProximal,
            ThumbPhalanxDistal,
            ThumbTip,
            IndexFingerMetacarpal,
            IndexFingerPhalanxProximal,
            IndexFingerPhalanxIntermediate,
            IndexFingerPhalanxDistal,
            IndexFingerTip,
            MiddleFingerMetacarpal,
            MiddleFingerPhalanxProximal,
            MiddleFingerPhalanxIntermediate,
            MiddleFingerPhalanxDistal,
            MiddleFingerTip,
            RingFingerMetacarpal,
            RingFingerPhalanxProximal,
            RingFingerPhalanxIntermediate,
            RingFingerPhalanxDistal,
            RingFingerTip,
            PinkyFingerMetacarpal,
            PinkyFingerPhalanxProximal,
            PinkyFingerPhalanxIntermediate,
            PinkyFingerPhalanxDistal,
            PinkyFingerTip,
        ]
    };

    /// Index of the joint in [`Joint::ALL`] and in every per-joint array.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The WebXR Hand Input name of the joint.
    pub fn name(self) -> &'static str {
        JOINT_NAMES[self.index()]
    }

    /// Looks a joint up by its WebXR name (as used by glTF rigs for hand tracking).
    pub fn from_name(name: &str) -> Option<Joint> {
        JOINT_NAMES
            .iter()
            .position(|&n| n == name)
            .map(|i| Joint::ALL[i])
    }

    /// The parent joint, `None` for the wrist (the root).
    pub fn parent(self) -> Option<Joint> {
        use Joint::*;
        match self {
            Wrist => None,
            ThumbMetacarpal
            | IndexFingerMetacarpal
            | MiddleFingerMetacarpal
            | RingFingerMetacarpal
            | PinkyFingerMetacarpal => Some(Wrist),
            // Every other joint follows its parent directly in index order.
            other => Some(Joint::ALL[other.index() - 1]),
        }
    }

    /// The digit the joint belongs to, `None` for the wrist.
    pub fn finger(self) -> Option<Finger> {
        match self.index() {
            0 => None,
            1..=4 => Some(Finger::Thumb),
            5..=9 => Some(Finger::Index),
            10..=14 => Some(Finger::Middle),
            15..=19 => Some(Finger::Ring),
            _ => Some(Finger::Pinky),
        }
    }

    /// Whether the joint ends a chain (a fingertip), and so carries no bone.
    pub fn is_tip(self) -> bool {
        self.finger().is_some_and(|f| f.tip() == self)
    }

    /// The joint at the distal end of this joint's bone, `None` for tips and the wrist
    /// (whose bone, the palm, has several children).
    pub fn child(self) -> Option<Joint> {
        if self == Joint::Wrist || self.is_tip() {
            None
        } else {
            Some(Joint::ALL[self.index() + 1])
        }
    }

    /// Whether `self` is `ancestor` or lies below it in the tree.
    pub fn is_descendant_of(self, ancestor: Joint) -> bool {
        let mut joint = Some(self);
        while let Some(j) = joint {
            if j == ancestor {
                return true;
            }
            joint = j.parent();
        }
        false
    }
}

const JOINT_NAMES: [&str; JOINT_COUNT] = [
    "wrist",
    "thumb-metacarpal",
    "thumb-phalanx-proximal",
    "thumb-phalanx-distal",
    "thumb-tip",
    "index-finger-metacarpal",
    "index-finger-phalanx-proximal",
    "index-finger-phalanx-intermediate",
    "index-finger-phalanx-distal",
    "index-finger-tip",
    "middle-finger-metacarpal",
    "middle-finger-phalanx-proximal",
    "middle-finger-phalanx-intermediate",
    "middle-finger-phalanx-distal",
    "middle-finger-tip",
    "ring-finger-metacarpal",
    "ring-finger-phalanx-proximal",
    "ring-finger-phalanx-intermediate",
    "ring-finger-phalanx-distal",
    "ring-finger-tip",
    "pinky-finger-metacarpal",
    "pinky-finger-phalanx-proximal",
    "pinky-finger-phalanx-intermediate",
    "pinky-finger-phalanx-distal",
    "pinky-finger-tip",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for joint in Joint::ALL {
            assert_eq!(Joint::from_name(joint.name()), Some(joint));
        }
        assert_eq!(Joint::from_name("elbow"), None);
    }

    #[test]
    fn parents_come_before_children() {
        for joint in Joint::ALL {
            if let Some(parent) = joint.parent() {
                assert!(parent.index() < joint.index(), "{joint:?}");
                assert!(joint.is_descendant_of(parent));
                assert!(!parent.is_descendant_of(joint));
            }
        }
        assert_eq!(
            Joint::IndexFingerPhalanxProximal.parent(),
            Some(Joint::IndexFingerMetacarpal)
        );
        assert_eq!(Joint::RingFingerMetacarpal.parent(), Some(Joint::Wrist));
    }

    #[test]
    fn keypoints_follow_mediapipe_order() {
        // MediaPipe: 0 wrist, 1-4 thumb, 5-8 index, 9-12 middle, 13-16 ring, 17-20 pinky.
        assert_eq!(KEYPOINTS[0], Joint::Wrist);
        for (finger, first) in Finger::ALL.iter().zip([1, 5, 9, 13, 17]) {
            assert_eq!(KEYPOINTS[first + 3], finger.tip());
            for k in &KEYPOINTS[first..first + 4] {
                assert_eq!(k.finger(), Some(*finger));
            }
        }
        assert_eq!(Joint::ALL.iter().filter(|j| j.is_tip()).count(), 5);
    }
}
