//! The canonical right hand: rest joint positions and flesh radii of an average adult hand.
//!
//! Hand frame (right hand): origin at the wrist joint, +Y distal (towards the middle finger),
//! +Z dorsal (out of the back of the hand), so the palm faces −Z and the thumb lies towards −X.
//! The left hand is the mirror image through the YZ plane ([`crate::hand::Side`]).
//!
//! The rest (bind) pose is a flat hand with the fingers slightly spread, as a hand lies on a
//! table: it keeps the fingers apart so that the procedural mesh resolves the gaps between them,
//! and it is the zero of every joint angle. Lengths are those of a hand about 18 cm long (wrist
//! crease to middle fingertip) and 8 cm across the knuckles, in line with anthropometric
//! averages and with the WebXR generic hand (17.8 cm).

use glam::DVec3;

use super::skeleton::{Finger, JOINT_COUNT, Joint};

/// Rest positions and flesh radii of the 25 joints of a right hand, in the hand frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Anatomy {
    /// Rest position of each joint in metres, indexed by [`Joint::index`].
    pub joints: [DVec3; JOINT_COUNT],
    /// Radius of the flesh around each joint in metres. A bone is a capsule tapering from its
    /// joint's radius to its child's. For the wrist and the finger metacarpals it is the half
    /// thickness of the palm at that point.
    pub radii: [f64; JOINT_COUNT],
    /// Extra flesh on the palmar side of the palm (the pads over the metacarpals), in metres.
    pub palm_pad_m: f64,
}

impl Anatomy {
    /// The canonical right hand.
    pub fn canonical() -> Self {
        let mut joints = [DVec3::ZERO; JOINT_COUNT];
        let mut radii = [0.0; JOINT_COUNT];
        radii[Joint::Wrist.index()] = 0.017;

        // Four fingers: carpometacarpal base, knuckle, spread angle towards the thumb (+ = −X),
        // phalanx lengths (proximal, intermediate, distal to the tip), radii at the base of each
        // bone and at the tip.
        struct Digit {
            finger: Finger,
            base: DVec3,
            knuckle: DVec3,
            spread_deg: f64,
            lengths: [f64; 3],
            radii: [f64; 5],
        }
        let digits = [
            Digit {
                finger: Finger::Index,
                base: DVec3::new(-0.013, 0.016, 0.0),
                knuckle: DVec3::new(-0.024, 0.082, 0.0),
                spread_deg: 9.0,
                lengths: [0.040, 0.025, 0.022],
                radii: [0.012, 0.0095, 0.0085, 0.0076, 0.0068],
            },
            Digit {
                finger: Finger::Middle,
                base: DVec3::new(-0.003, 0.017, 0.0),
                knuckle: DVec3::new(-0.003, 0.085, 0.0),
                spread_deg: 0.0,
                lengths: [0.045, 0.028, 0.024],
                radii: [0.012, 0.0098, 0.0088, 0.0078, 0.0070],
            },
            Digit {
                finger: Finger::Ring,
                base: DVec3::new(0.008, 0.016, 0.0),
                knuckle: DVec3::new(0.017, 0.080, 0.0),
                spread_deg: -9.0,
                lengths: [0.042, 0.027, 0.023],
                radii: [0.0115, 0.0092, 0.0083, 0.0074, 0.0066],
            },
            Digit {
                finger: Finger::Pinky,
                base: DVec3::new(0.017, 0.014, 0.0),
                knuckle: DVec3::new(0.035, 0.070, 0.0),
                spread_deg: -19.0,
                lengths: [0.033, 0.020, 0.021],
                radii: [0.011, 0.0082, 0.0074, 0.0067, 0.0061],
            },
        ];
        for digit in &digits {
            let chain = digit.finger.joints();
            let angle = digit.spread_deg.to_radians();
            let direction = DVec3::new(-angle.sin(), angle.cos(), 0.0);
            joints[chain[0].index()] = digit.base;
            joints[chain[1].index()] = digit.knuckle;
            let mut at = digit.knuckle;
            for (k, length) in digit.lengths.iter().enumerate() {
                at += direction * *length;
                joints[chain[k + 2].index()] = at;
            }
            for (joint, radius) in chain.iter().zip(digit.radii) {
                radii[joint.index()] = radius;
            }
        }

        // The thumb leaves the palm on its radial, palmar side and bends gently away from it.
        let thumb = Finger::Thumb.joints();
        let cmc = DVec3::new(-0.021, 0.021, -0.009);
        let bones = [
            (DVec3::new(-0.62, 0.75, -0.24), 0.046),
            (DVec3::new(-0.47, 0.86, -0.20), 0.033),
            (DVec3::new(-0.36, 0.92, -0.15), 0.029),
        ];
        joints[thumb[0].index()] = cmc;
        let mut at = cmc;
        for (k, (direction, length)) in bones.iter().enumerate() {
            at += direction.normalize() * *length;
            joints[thumb[k + 1].index()] = at;
        }
        for (joint, radius) in thumb.iter().zip([0.0150, 0.0112, 0.0098, 0.0088]) {
            radii[joint.index()] = radius;
        }

        Self {
            joints,
            radii,
            palm_pad_m: 0.005,
        }
    }

    /// Rest position of `joint`.
    pub fn joint(&self, joint: Joint) -> DVec3 {
        self.joints[joint.index()]
    }

    /// Unit direction of the bone that starts at `joint`, `None` for the wrist and tips.
    pub fn bone_direction(&self, joint: Joint) -> Option<DVec3> {
        joint
            .child()
            .map(|child| (self.joint(child) - self.joint(joint)).normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportions_are_those_of_an_adult_hand() {
        let hand = Anatomy::canonical();
        let length = hand.joint(Joint::MiddleFingerTip).y;
        assert!((0.17..0.19).contains(&length), "hand length {length}");
        let breadth = hand.joint(Joint::PinkyFingerPhalanxProximal).x
            - hand.joint(Joint::IndexFingerPhalanxProximal).x
            + hand.radii[Joint::PinkyFingerPhalanxProximal.index()]
            + hand.radii[Joint::IndexFingerPhalanxProximal.index()];
        assert!((0.07..0.09).contains(&breadth), "knuckle breadth {breadth}");
        // The thumb tip reaches past the index knuckle but not the index tip, on the thumb side.
        let thumb_tip = hand.joint(Joint::ThumbTip);
        assert!(thumb_tip.x < hand.joint(Joint::IndexFingerTip).x);
        assert!(thumb_tip.y > hand.joint(Joint::IndexFingerPhalanxProximal).y);
        assert!(thumb_tip.y < hand.joint(Joint::IndexFingerTip).y);
    }

    #[test]
    fn neighbouring_fingers_do_not_overlap_at_rest() {
        let hand = Anatomy::canonical();
        let fingers = [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky];
        for pair in fingers.windows(2) {
            for k in 2..5 {
                let a = pair[0].joints()[k];
                let b = pair[1].joints()[k];
                let gap = hand.joint(a).distance(hand.joint(b))
                    - hand.radii[a.index()]
                    - hand.radii[b.index()];
                assert!(gap > 0.004, "{a:?}/{b:?} gap {gap}");
            }
        }
    }
}
