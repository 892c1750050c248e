//! The WebXR / OpenXR hand skeleton: 25 named joints in a flat array with parent indices.
//!
//! Joint names are the ones of the WebXR Hand Input specification, so clips exported on this
//! skeleton drive any rig whose bones carry the same names. The learned stages of MACS see only
//! the 21 MediaPipe keypoints, which are a view of these joints ([`KEYPOINTS`]).

use std::ops::Range;

/// Number of joints of one hand.
pub const JOINT_COUNT: usize = 25;

/// Number of keypoints of one hand seen by the learned stages (MediaPipe order).
pub const KEYPOINT_COUNT: usize = 21;

/// Declares [`Joint`], [`Joint::ALL`] and the WebXR names from one list, so that a joint's
/// index, its place in `ALL` and its name cannot drift apart.
macro_rules! webxr_joints {
    ($($joint:ident => $name:literal,)+) => {
        /// A joint of the WebXR hand skeleton. The discriminant is the joint's index.
        ///
        /// A joint sits at the proximal end of the bone it is named after
        /// (`IndexFingerMetacarpal` is at the carpometacarpal joint,
        /// `IndexFingerPhalanxProximal` at the knuckle); `*Tip` joints end the chains and
        /// carry no bone.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u8)]
        pub enum Joint {
            $(#[doc = concat!("WebXR `", $name, "`.")] $joint,)+
        }

        impl Joint {
            /// All joints in index order (parents before children).
            pub const ALL: [Joint; JOINT_COUNT] = [$(Joint::$joint,)+];
        }

        const JOINT_NAMES: [&str; JOINT_COUNT] = [$($name,)+];
    };
}

webxr_joints! {
    Wrist => "wrist",
    ThumbMetacarpal => "thumb-metacarpal",
    ThumbPhalanxProximal => "thumb-phalanx-proximal",
    ThumbPhalanxDistal => "thumb-phalanx-distal",
    ThumbTip => "thumb-tip",
    IndexFingerMetacarpal => "index-finger-metacarpal",
    IndexFingerPhalanxProximal => "index-finger-phalanx-proximal",
    IndexFingerPhalanxIntermediate => "index-finger-phalanx-intermediate",
    IndexFingerPhalanxDistal => "index-finger-phalanx-distal",
    IndexFingerTip => "index-finger-tip",
    MiddleFingerMetacarpal => "middle-finger-metacarpal",
    MiddleFingerPhalanxProximal => "middle-finger-phalanx-proximal",
    MiddleFingerPhalanxIntermediate => "middle-finger-phalanx-intermediate",
    MiddleFingerPhalanxDistal => "middle-finger-phalanx-distal",
    MiddleFingerTip => "middle-finger-tip",
    RingFingerMetacarpal => "ring-finger-metacarpal",
    RingFingerPhalanxProximal => "ring-finger-phalanx-proximal",
    RingFingerPhalanxIntermediate => "ring-finger-phalanx-intermediate",
    RingFingerPhalanxDistal => "ring-finger-phalanx-distal",
    RingFingerTip => "ring-finger-tip",
    PinkyFingerMetacarpal => "pinky-finger-metacarpal",
    PinkyFingerPhalanxProximal => "pinky-finger-phalanx-proximal",
    PinkyFingerPhalanxIntermediate => "pinky-finger-phalanx-intermediate",
    PinkyFingerPhalanxDistal => "pinky-finger-phalanx-distal",
    PinkyFingerTip => "pinky-finger-tip",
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

    /// The indices of the digit's joints in [`Joint::ALL`]: each digit is one run, from its
    /// metacarpal to its tip.
    fn joint_range(self) -> Range<usize> {
        match self {
            Finger::Thumb => 1..5,
            Finger::Index => 5..10,
            Finger::Middle => 10..15,
            Finger::Ring => 15..20,
            Finger::Pinky => 20..25,
        }
    }

    /// The joints of this digit from proximal to tip (4 for the thumb, 5 for the others).
    pub fn joints(self) -> &'static [Joint] {
        &Joint::ALL[self.joint_range()]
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
        match self.finger() {
            None => None,
            // A digit's first joint (its metacarpal) hangs from the wrist; every other joint
            // follows its parent directly in index order.
            Some(finger) if finger.joints()[0] == self => Some(Joint::Wrist),
            Some(_) => Some(Joint::ALL[self.index() - 1]),
        }
    }

    /// The digit the joint belongs to, `None` for the wrist.
    pub fn finger(self) -> Option<Finger> {
        Finger::ALL
            .into_iter()
            .find(|finger| finger.joint_range().contains(&self.index()))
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

    /// The digits' index runs against the names: each joint but the wrist lies in the digit
    /// its WebXR name starts with, and each digit starts at its metacarpal and ends at its tip.
    #[test]
    fn each_digit_holds_the_joints_its_names_say() {
        assert_eq!(Joint::Wrist.finger(), None);
        let prefixes = ["thumb-", "index-", "middle-", "ring-", "pinky-"];
        for (finger, prefix) in Finger::ALL.into_iter().zip(prefixes) {
            let joints = finger.joints();
            assert!(joints[0].name().ends_with("-metacarpal"), "{finger:?}");
            assert!(finger.tip().name().ends_with("-tip"), "{finger:?}");
            assert_eq!(joints[0].parent(), Some(Joint::Wrist));
            for joint in joints {
                assert!(joint.name().starts_with(prefix), "{joint:?}");
                assert_eq!(joint.finger(), Some(finger));
            }
        }
        let lengths = Finger::ALL.map(|finger| finger.joints().len());
        assert_eq!(lengths, [4, 5, 5, 5, 5]);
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
