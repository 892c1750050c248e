//! [`ContactMap`]: which hand vertices touch the object, one bit per vertex.
//!
//! A clip of 120 frames × 2 hands × 1336 vertices is 320 640 flags; as bytes they would be the
//! largest member of the file, as bits they are 40 kB. The packing is NumPy's
//! `packbits(..., axis=-1, bitorder='little')`: vertex `v` is bit `v % 8` of byte `v / 8`, and
//! the unused high bits of the last byte are zero.

use ndarray::{Array3, ArrayView3};

use super::error::DataError;
use crate::hand::Side;

/// The NPZ member the packed bits are stored in.
const MEMBER: &str = "contacts";

/// Bytes per (frame, hand) row for `vertex_count` vertices: `ceil(vertex_count / 8)`.
pub fn packed_width(vertex_count: usize) -> usize {
    vertex_count.div_ceil(8)
}

/// Position of a hand along the hand axis of every two-hand array: left 0, right 1.
pub(crate) fn hand_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// Per frame, per hand, per hand vertex: is the vertex within 5 mm of the object surface?
///
/// Stored bit-packed, exactly as in the NPZ member `contacts.npy` (shape `[frames, 2,
/// ceil(V/8)]`, `u8`), so writing a clip copies no bits around.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ContactMap {
    vertex_count: usize,
    packed: Array3<u8>, // [frame, hand, byte]
}

impl ContactMap {
    /// A map in which no vertex touches anything.
    pub fn new(frames: usize, vertex_count: usize) -> ContactMap {
        ContactMap {
            vertex_count,
            packed: Array3::zeros((frames, 2, packed_width(vertex_count))),
        }
    }

    /// Packs `contacts[[frame, hand, vertex]]`; the hand axis must have length 2 (left, right).
    pub fn from_bools(contacts: ArrayView3<'_, bool>) -> Result<ContactMap, DataError> {
        let (frames, hands, vertex_count) = contacts.dim();
        if hands != 2 {
            return Err(DataError::ShapeMismatch {
                member: MEMBER,
                expected: vec![frames, 2, vertex_count],
                got: contacts.shape().to_vec(),
            });
        }
        let mut map = ContactMap::new(frames, vertex_count);
        for ((frame, hand, vertex), &touching) in contacts.indexed_iter() {
            if touching {
                map.packed[[frame, hand, vertex / 8]] |= 1 << (vertex % 8);
            }
        }
        Ok(map)
    }

    /// Takes bits packed as in `contacts.npy` (`[frames, 2, ceil(V/8)]`).
    ///
    /// The padding bits past `vertex_count` must be zero, so that one set of contacts has
    /// exactly one encoding and files compare equal byte for byte.
    pub fn from_packed(packed: Array3<u8>, vertex_count: usize) -> Result<ContactMap, DataError> {
        let (frames, hands, width) = packed.dim();
        if hands != 2 || width != packed_width(vertex_count) {
            return Err(DataError::ShapeMismatch {
                member: MEMBER,
                expected: vec![frames, 2, packed_width(vertex_count)],
                got: packed.shape().to_vec(),
            });
        }
        let used_bits = vertex_count % 8;
        if used_bits != 0 {
            let padding_mask = !((1u8 << used_bits) - 1);
            let last = width - 1;
            for frame in 0..frames {
                for hand in 0..2 {
                    if packed[[frame, hand, last]] & padding_mask != 0 {
                        return Err(DataError::bad_value(
                            MEMBER,
                            format!(
                                "frame {frame}, hand {hand}: padding bits past vertex \
                                 {vertex_count} are set; they must be zero"
                            ),
                        ));
                    }
                }
            }
        }
        let packed = if packed.is_standard_layout() {
            packed
        } else {
            packed.as_standard_layout().into_owned()
        };
        Ok(ContactMap {
            vertex_count,
            packed,
        })
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.packed.dim().0
    }

    /// Number of vertices per hand (V).
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// The packed bits, `[frame, hand, byte]`, as stored in `contacts.npy`.
    pub fn packed(&self) -> ArrayView3<'_, u8> {
        self.packed.view()
    }

    /// Whether `vertex` of the `side` hand touches the object in `frame`.
    ///
    /// # Panics
    /// If `frame` or `vertex` is out of range, like slice indexing.
    pub fn get(&self, frame: usize, side: Side, vertex: usize) -> bool {
        assert!(vertex < self.vertex_count, "vertex {vertex} out of range");
        self.packed[[frame, hand_index(side), vertex / 8]] & (1 << (vertex % 8)) != 0
    }

    /// Marks `vertex` of the `side` hand as touching (or not) in `frame`.
    ///
    /// # Panics
    /// If `frame` or `vertex` is out of range, like slice indexing.
    pub fn set(&mut self, frame: usize, side: Side, vertex: usize, touching: bool) {
        assert!(vertex < self.vertex_count, "vertex {vertex} out of range");
        let byte = &mut self.packed[[frame, hand_index(side), vertex / 8]];
        let bit = 1 << (vertex % 8);
        if touching {
            *byte |= bit;
        } else {
            *byte &= !bit;
        }
    }

    /// How many vertices of the `side` hand touch the object in `frame`.
    ///
    /// # Panics
    /// If `frame` is out of range.
    pub fn count(&self, frame: usize, side: Side) -> usize {
        let row = self.packed.slice(ndarray::s![frame, hand_index(side), ..]);
        row.iter().map(|byte| byte.count_ones() as usize).sum()
    }

    /// The fraction of the `side` hand's vertices that touch the object in `frame`, in [0, 1].
    ///
    /// # Panics
    /// If `frame` is out of range.
    pub fn fraction(&self, frame: usize, side: Side) -> f64 {
        if self.vertex_count == 0 {
            return 0.0;
        }
        self.count(frame, side) as f64 / self.vertex_count as f64
    }

    /// Unpacks to one bool per `[frame, hand, vertex]`.
    pub fn to_bools(&self) -> Array3<bool> {
        Array3::from_shape_fn((self.frames(), 2, self.vertex_count), |(f, h, v)| {
            self.packed[[f, h, v / 8]] & (1 << (v % 8)) != 0
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_bools(frames: usize, vertex_count: usize, seed: u64) -> Array3<bool> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        Array3::from_shape_fn((frames, 2, vertex_count), |_| rng.random_bool(0.3))
    }

    #[test]
    fn packing_agrees_with_a_plain_bool_array() {
        // 1336 is a multiple of 8; the others leave a partial last byte.
        for vertex_count in [1, 7, 9, 13, 1336, 1339] {
            let bools = random_bools(5, vertex_count, vertex_count as u64);
            let mut map = ContactMap::from_bools(bools.view()).unwrap();
            assert_eq!(map.packed().dim(), (5, 2, vertex_count.div_ceil(8)));
            assert_eq!(map.to_bools(), bools);
            for ((frame, hand, vertex), &touching) in bools.indexed_iter() {
                let side = Side::BOTH[hand];
                assert_eq!(map.get(frame, side, vertex), touching);
                // NumPy's bitorder='little': vertex v is bit v % 8 of byte v / 8.
                let bit = map.packed()[[frame, hand, vertex / 8]] >> (vertex % 8) & 1;
                assert_eq!(bit == 1, touching);
            }
            for frame in 0..5 {
                for side in Side::BOTH {
                    let expected = bools
                        .slice(ndarray::s![frame, hand_index(side), ..])
                        .iter()
                        .filter(|&&b| b)
                        .count();
                    assert_eq!(map.count(frame, side), expected);
                    let fraction = expected as f64 / vertex_count as f64;
                    assert_eq!(map.fraction(frame, side), fraction);
                }
            }
            // Setting and clearing round-trips, and from_packed accepts its own output.
            map.set(4, Side::Right, vertex_count - 1, true);
            assert!(map.get(4, Side::Right, vertex_count - 1));
            map.set(4, Side::Right, vertex_count - 1, false);
            assert!(!map.get(4, Side::Right, vertex_count - 1));
            let again = ContactMap::from_packed(map.packed().to_owned(), vertex_count).unwrap();
            assert_eq!(again, map);
        }
    }

    #[test]
    fn padding_bits_and_wrong_widths_are_rejected() {
        let mut packed = Array3::<u8>::zeros((3, 2, 2));
        assert!(ContactMap::from_packed(packed.clone(), 13).is_ok());
        assert!(matches!(
            ContactMap::from_packed(packed.clone(), 17),
            Err(DataError::ShapeMismatch { .. })
        ));
        packed[[1, 0, 1]] = 0b0010_0000; // bit 13: past the last of 13 vertices
        assert!(matches!(
            ContactMap::from_packed(packed, 13),
            Err(DataError::BadValue { .. })
        ));
        let three_hands = Array3::from_elem((1, 3, 4), false);
        assert!(ContactMap::from_bools(three_hands.view()).is_err());
    }
}
