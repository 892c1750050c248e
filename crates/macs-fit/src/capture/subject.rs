//! The simulated performers: each has a hand shape and the physical limits that make mass
//! matter (force budgets, speeds, effort aversion, friction, fingertip force capacity).

use macs_core::hand::{HandShape, Side};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use macs_core::seed::derive_seed;

/// One performer. Ranges follow `../shared/notes/capture-physics.md` and the sources cited in
/// `docs/dataset.md`; each subject is drawn once from its seed and stays fixed for all takes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Subject {
    /// Index in the roster.
    pub id: u32,
    /// A label for files and plots.
    pub name: String,
    /// Hand proportions (both hands share them).
    pub hand_shape: HandShape,
    /// Comfortable force both hands together apply to an object, N (about a third of an adult's
    /// maximum two-arm dynamic force).
    pub two_hand_budget_n: f64,
    /// Comfortable force one hand applies, N.
    pub one_hand_budget_n: f64,
    /// Preferred peak speed of deliberate moves, m/s.
    pub speed_m_s: f64,
    /// Release speed of a comfortable toss when the load does not limit it, m/s.
    pub toss_speed_m_s: f64,
    /// Duration of the push that releases a throw, s.
    pub release_time_s: f64,
    /// Weight `w` of dynamic effort against time (see `timing`), s.
    pub effort_weight_s: f64,
    /// Mechanical work a subject is willing to put into one stroke against gravity, J: it
    /// shortens the strokes of heavy objects.
    pub stroke_work_j: f64,
    /// Preferred stroke amplitude for a light object, m.
    pub reach_m: f64,
    /// Friction coefficient of skin on the object.
    pub friction: f64,
    /// Comfortable sustained normal force of one fingertip, N.
    pub fingertip_force_n: f64,
    /// Amplitude of the physiological tremor force, N (8–12 Hz).
    pub tremor_force_n: f64,
    /// Tremor frequency, Hz.
    pub tremor_hz: f64,
    /// Height at which the object is held in front of the chest, m.
    pub hold_height_m: f64,
    /// The hand that starts a pass.
    pub handedness: Side,
}

impl Subject {
    /// A performer drawn from `seed`. Different ids give independent subjects.
    pub fn draw(id: u32, seed: u64) -> Subject {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[0x5b, u64::from(id)]));
        let mut around =
            |centre: f64, spread: f64| centre * (1.0 + rng.random_range(-spread..spread));
        let size = around(1.0, 0.08);
        let palm_width = around(1.0, 0.05);
        let finger_length = around(1.0, 0.05);
        let finger_thickness = around(1.0, 0.06);
        let two_hand_budget_n = around(100.0, 0.15);
        let one_hand_fraction = around(0.66, 0.05);
        Subject {
            id,
            name: format!("subject{id}"),
            hand_shape: HandShape::new(size, palm_width, finger_length, finger_thickness)
                .unwrap_or(HandShape::CANONICAL),
            two_hand_budget_n,
            one_hand_budget_n: two_hand_budget_n * one_hand_fraction,
            speed_m_s: around(1.5, 0.2),
            toss_speed_m_s: around(2.7, 0.15),
            release_time_s: around(0.22, 0.25),
            effort_weight_s: around(100.0, 0.4),
            stroke_work_j: around(6.5, 0.2),
            reach_m: around(0.3, 0.15),
            friction: around(0.65, 0.12),
            fingertip_force_n: around(6.0, 0.15),
            tremor_force_n: around(0.05, 0.4),
            tremor_hz: around(10.0, 0.2),
            hold_height_m: around(1.08, 0.05),
            handedness: if rng.random_bool(0.85) {
                Side::Right
            } else {
                Side::Left
            },
        }
    }

    /// The first `count` subjects of the roster of `seed`.
    pub fn roster(count: u32, seed: u64) -> Vec<Subject> {
        (0..count).map(|id| Subject::draw(id, seed)).collect()
    }

    /// The comfortable force budget when `hands` hands (1 or 2) carry the load, N.
    pub fn force_budget_n(&self, hands: usize) -> f64 {
        if hands >= 2 {
            self.two_hand_budget_n
        } else {
            self.one_hand_budget_n
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn rosters_are_reproducible_and_varied() {
        let a = Subject::roster(5, 7);
        assert_eq!(a, Subject::roster(5, 7));
        assert_ne!(a, Subject::roster(5, 8));
        assert_ne!(a[0].hand_shape, a[1].hand_shape);
        for s in &a {
            // Every subject can hold the heaviest training sphere with either one or two hands.
            assert!(s.one_hand_budget_n > 4.9 * 9.81 * 1.05, "{s:?}");
            assert!(s.two_hand_budget_n > s.one_hand_budget_n);
            assert!((0.92..=1.08).contains(&s.hand_shape.size()));
        }
    }
}
