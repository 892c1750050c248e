//! A captured take in the dataset format: keypoints and hand translations relative to the
//! object centre, rotations in 6D, contacts bit-packed.

use macs_core::data::{
    Clip, ClipInfo, ClipParts, ContactMap, DataError, object_reference_vertices,
};
use macs_core::hand::{DOF_COUNT, HandModel, KEYPOINT_COUNT, Side};
use macs_core::rotation::Rotation6d;
use ndarray::{Array1, Array2, Array3};

use super::take::CapturedTake;

/// Converts `take` of subject `subject` (hand shapes from `hands`) into a [`Clip`].
pub fn to_clip(
    take: &CapturedTake,
    subject: u32,
    hands: &[HandModel; 2],
    radius_m: f64,
) -> Result<Clip, DataError> {
    let n = take.frames.len();
    let mut keypoints = Array3::<f32>::zeros((n, 2 * KEYPOINT_COUNT, 3));
    let mut hand_translation = Array3::<f32>::zeros((n, 2, 3));
    let mut hand_rotation_6d = Array3::<f32>::zeros((n, 2, 6));
    let mut hand_pose = Array3::<f32>::zeros((n, 2, DOF_COUNT));
    let mut object_translation = Array2::<f32>::zeros((n, 3));
    let mut object_rotation_6d = Array2::<f32>::zeros((n, 6));
    let mut object_reference = Array3::<f32>::zeros((n, 6, 3));
    let mut contacts = ContactMap::new(n, hands[0].vertex_count());
    for (i, (frame, pose)) in take.frames.iter().zip(&take.object_poses).enumerate() {
        let centre = pose.translation;
        for h in 0..2 {
            let params = &frame.params[h];
            let posed = hands[h].pose(params).skeleton().keypoints();
            for (k, p) in posed.iter().enumerate() {
                let relative = (*p - centre).to_array();
                for axis in 0..3 {
                    keypoints[[i, h * KEYPOINT_COUNT + k, axis]] = relative[axis] as f32;
                }
            }
            let relative = (params.translation - centre).to_array();
            let six = Rotation6d::from_quat(params.rotation).as_array();
            for axis in 0..3 {
                hand_translation[[i, h, axis]] = relative[axis] as f32;
            }
            for (c, value) in six.iter().enumerate() {
                hand_rotation_6d[[i, h, c]] = *value as f32;
            }
            for (k, angle) in params.pose.angles().iter().enumerate() {
                hand_pose[[i, h, k]] = *angle as f32;
            }
            let side = Side::BOTH[h];
            for (v, touching) in take.contacts[i][h].iter().enumerate() {
                if *touching {
                    contacts.set(i, side, v, true);
                }
            }
        }
        let centre = centre.to_array();
        let six = Rotation6d::from_quat(pose.rotation)
            .as_array()
            .map(|x| x as f32);
        for axis in 0..3 {
            object_translation[[i, axis]] = centre[axis] as f32;
        }
        for (c, value) in six.iter().enumerate() {
            object_rotation_6d[[i, c]] = *value;
        }
        for (k, vertex) in object_reference_vertices(six, radius_m).iter().enumerate() {
            for axis in 0..3 {
                object_reference[[i, k, axis]] = vertex[axis];
            }
        }
    }
    let mut hand_shape = Array2::<f32>::zeros((2, 4));
    for (h, hand) in hands.iter().enumerate() {
        for (k, factor) in hand.shape().to_array().iter().enumerate() {
            hand_shape[[h, k]] = *factor as f32;
        }
    }
    Clip::new(ClipParts {
        info: ClipInfo {
            fps: take.fps,
            mass_kg: take.spec.mass_kg,
            action: take.spec.action,
            subject,
            take: take.spec.take,
            seed: take.spec.seed,
            object_radius_m: radius_m,
        },
        keypoints,
        hand_translation,
        hand_rotation_6d,
        hand_pose,
        hand_shape,
        object_translation,
        object_rotation_6d,
        object_reference_vertices: object_reference,
        contacts,
        in_flight: Array1::from_vec(take.in_flight.clone()),
        support: Array1::from_elem(n, take.support as f32),
    })
}
