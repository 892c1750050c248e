//! Mass trends of a set of clips, generated or captured: the per-mass means of the
//! [`motion`](super::motion) statistics, and whether they move with mass the way physics says
//! ("heavier → slower, gentler, more palm").

use super::error::MetricsError;
use super::motion::{ObjectMotion, RegionContacts};
use crate::data::Clip;
use crate::hand::HandRegion;

/// How far a trend may go the wrong way between neighbouring masses and still hold, as a
/// fraction of the larger of the two values: 0.5 %. Light masses share strokes bounded by speed
/// and reach rather than by force and differ only by tremor, so their statistics tie up to noise.
pub const TREND_SLACK: f64 = 0.005;

/// The trend statistics of one clip.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ClipTrend {
    /// The clip's (conditioning) mass, kg.
    pub mass_kg: f64,
    /// Peak speed and peak held acceleration of the object.
    pub motion: ObjectMotion,
    /// Touching vertices by region.
    pub contacts: RegionContacts,
}

impl ClipTrend {
    /// Measures `clip`; `regions` labels its hand vertices (see [`RegionContacts::of_clip`]).
    ///
    /// # Errors
    /// As [`RegionContacts::of_clip`].
    pub fn of_clip(clip: &Clip, regions: &[HandRegion]) -> Result<Self, MetricsError> {
        Ok(Self {
            mass_kg: clip.mass_kg(),
            motion: ObjectMotion::of_clip(clip),
            contacts: RegionContacts::of_clip(clip, regions)?,
        })
    }
}

/// What the clips of one mass show together.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MassTrendPoint {
    /// The mass, kg.
    pub mass_kg: f64,
    /// How many clips have it.
    pub clips: usize,
    /// Mean over the clips of the peak object speed, m/s.
    pub peak_speed_m_s: f64,
    /// Mean over the clips of the peak held object acceleration, m/s².
    pub peak_acceleration_m_s2: f64,
    /// Palm share of all the clips' held contacts pooled, in [0, 1].
    pub palm_share: f64,
    /// Fingertip share of the pooled held contacts, in [0, 1].
    pub fingertip_share: f64,
}

/// Groups `items` by their exact mass, lightest first, keeping each group in input order.
///
/// Exact equality is right for masses that label clips: a capture or a generation request sets
/// each mass once, so clips of one mass carry bit-identical values. Masses are compared by
/// [`f64::total_cmp`], so even NaN cannot break the grouping.
pub fn group_by_mass<T>(items: &[T], mass_kg: impl Fn(&T) -> f64) -> Vec<(f64, Vec<&T>)> {
    let mut masses: Vec<f64> = items.iter().map(&mass_kg).collect();
    masses.sort_by(f64::total_cmp);
    masses.dedup_by(|a, b| a.total_cmp(b).is_eq());
    masses
        .into_iter()
        .map(|mass| {
            let group = items
                .iter()
                .filter(|item| mass_kg(item).total_cmp(&mass).is_eq())
                .collect();
            (mass, group)
        })
        .collect()
}

/// The per-mass trend points of a set of clips, lightest first.
///
/// # Errors
/// [`MetricsError::Empty`] for no clips.
pub fn mass_trends(clips: &[ClipTrend]) -> Result<Vec<MassTrendPoint>, MetricsError> {
    if clips.is_empty() {
        return Err(MetricsError::Empty { what: "clips" });
    }
    Ok(group_by_mass(clips, |c| c.mass_kg)
        .into_iter()
        .map(|(mass_kg, group)| {
            let n = group.len() as f64;
            let mean = |f: fn(&ClipTrend) -> f64| group.iter().map(|c| f(c)).sum::<f64>() / n;
            let contacts: RegionContacts = group.iter().map(|c| c.contacts).sum();
            MassTrendPoint {
                mass_kg,
                clips: group.len(),
                peak_speed_m_s: mean(|c| c.motion.peak_speed_m_s),
                peak_acceleration_m_s2: mean(|c| c.motion.peak_held_acceleration_m_s2),
                palm_share: contacts.palm_share(),
                fingertip_share: contacts.fingertip_share(),
            }
        })
        .collect())
}

/// A statistic that physics says moves monotonically with mass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrendStatistic {
    /// Peak object speed: falls with mass (the force budget bounds acceleration, and so speed).
    PeakSpeed,
    /// Peak held acceleration: falls with mass.
    PeakAcceleration,
    /// Palm contact share: grows with mass (fingertip friction stops holding the load).
    PalmShare,
    /// Fingertip contact share: falls with mass.
    FingertipShare,
}

impl TrendStatistic {
    /// Every statistic.
    pub const ALL: [TrendStatistic; 4] = [
        TrendStatistic::PeakSpeed,
        TrendStatistic::PeakAcceleration,
        TrendStatistic::PalmShare,
        TrendStatistic::FingertipShare,
    ];

    /// Its name in tables.
    pub fn name(self) -> &'static str {
        match self {
            TrendStatistic::PeakSpeed => "peak speed",
            TrendStatistic::PeakAcceleration => "peak acceleration",
            TrendStatistic::PalmShare => "palm contact share",
            TrendStatistic::FingertipShare => "fingertip contact share",
        }
    }

    /// Its unit ("" for shares).
    pub fn unit(self) -> &'static str {
        match self {
            TrendStatistic::PeakSpeed => "m/s",
            TrendStatistic::PeakAcceleration => "m/s²",
            TrendStatistic::PalmShare | TrendStatistic::FingertipShare => "",
        }
    }

    /// Reads it from a trend point.
    pub fn value(self, point: &MassTrendPoint) -> f64 {
        match self {
            TrendStatistic::PeakSpeed => point.peak_speed_m_s,
            TrendStatistic::PeakAcceleration => point.peak_acceleration_m_s2,
            TrendStatistic::PalmShare => point.palm_share,
            TrendStatistic::FingertipShare => point.fingertip_share,
        }
    }

    /// Whether it should grow with mass.
    pub fn grows_with_mass(self) -> bool {
        matches!(self, TrendStatistic::PalmShare)
    }

    /// Whether it moves the right way over `points` (lightest first, as [`mass_trends`] gives
    /// them), within [`TREND_SLACK`].
    pub fn holds(self, points: &[MassTrendPoint]) -> bool {
        let values: Vec<f64> = points.iter().map(|p| self.value(p)).collect();
        is_monotone(&values, self.grows_with_mass(), TREND_SLACK)
    }
}

/// Whether `values` never go against `increasing` between neighbours by more than
/// `relative_slack` times the larger magnitude of the two. True for fewer than two values;
/// false if a value is NaN.
pub fn is_monotone(values: &[f64], increasing: bool, relative_slack: f64) -> bool {
    values.windows(2).all(|w| {
        let (a, b) = (w[0], w[1]);
        let slack = relative_slack * a.abs().max(b.abs());
        if increasing {
            b >= a - slack
        } else {
            b <= a + slack
        }
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::hand::Side;
    use crate::metrics::motion::tests::build_clip;

    /// Six vertices: two palm, one finger, three fingertip.
    const REGIONS: [HandRegion; 6] = [
        HandRegion::Palm,
        HandRegion::Palm,
        HandRegion::Finger,
        HandRegion::Fingertip,
        HandRegion::Fingertip,
        HandRegion::Fingertip,
    ];

    /// A light clip swung fast and held by the fingertips, and a heavy one moved slowly and
    /// resting on the palms.
    fn build_pair() -> [Clip; 2] {
        let base = Clip::example(30, REGIONS.len()).unwrap();
        let swing = |amplitude_m: f64, rate: f64| {
            move |t: f64| DVec3::new(amplitude_m * (rate * t).sin(), 1.0, -0.4)
        };
        let light = build_clip(
            &base,
            0.175,
            swing(0.2, 6.0),
            |_| false,
            |_, _, v| REGIONS[v] == HandRegion::Fingertip,
        );
        let heavy = build_clip(
            &base,
            4.9,
            swing(0.1, 3.0),
            |_| false,
            |_, side, v| REGIONS[v] == HandRegion::Palm || (side == Side::Right && v == 3),
        );
        [light, heavy]
    }

    #[test]
    fn heavier_is_slower_and_more_palm_on_a_hand_built_pair() {
        let [light, heavy] = build_pair();
        let clips = [heavy, light].map(|c| ClipTrend::of_clip(&c, &REGIONS).unwrap());
        let points = mass_trends(&clips).unwrap();
        assert_eq!(points.len(), 2);
        assert_eq!((points[0].mass_kg, points[1].mass_kg), (0.175, 4.9));
        // Peak speed of A sin(ωt) is A ω (the central difference is a little below it).
        assert!((points[0].peak_speed_m_s - 1.2).abs() < 0.05, "{points:?}");
        assert!((points[1].peak_speed_m_s - 0.3).abs() < 0.01, "{points:?}");
        // Peak acceleration A ω²: 7.2 and 0.9 m/s².
        assert!(
            (points[0].peak_acceleration_m_s2 - 7.2).abs() < 0.3,
            "{points:?}"
        );
        assert!(
            (points[1].peak_acceleration_m_s2 - 0.9).abs() < 0.05,
            "{points:?}"
        );
        assert_eq!(
            (points[0].palm_share, points[0].fingertip_share),
            (0.0, 1.0)
        );
        // Heavy: 2 palm vertices on each hand, one fingertip on the right: 4 of 5.
        assert!((points[1].palm_share - 0.8).abs() < 1e-15);
        for statistic in TrendStatistic::ALL {
            assert!(statistic.holds(&points), "{}", statistic.name());
            let reversed = [points[1], points[0]];
            assert!(!statistic.holds(&reversed), "{}", statistic.name());
        }
    }

    #[test]
    fn clips_of_one_mass_are_averaged_and_contacts_pooled() {
        let [light, heavy] = build_pair();
        let a = ClipTrend::of_clip(&light, &REGIONS).unwrap();
        let mut b = ClipTrend::of_clip(&heavy, &REGIONS).unwrap();
        b.mass_kg = a.mass_kg;
        let points = mass_trends(&[a, b]).unwrap();
        assert_eq!(points.len(), 1);
        assert_eq!(points[0].clips, 2);
        let mean = 0.5 * (a.motion.peak_speed_m_s + b.motion.peak_speed_m_s);
        assert!((points[0].peak_speed_m_s - mean).abs() < 1e-15);
        assert_eq!(points[0].palm_share, (a.contacts + b.contacts).palm_share());
        assert!(mass_trends(&[]).is_err());
        assert!(matches!(
            ClipTrend::of_clip(&light, &REGIONS[..5]),
            Err(MetricsError::SizeMismatch { .. })
        ));
    }

    #[test]
    fn monotone_within_slack() {
        assert!(is_monotone(&[3.0, 2.0, 2.0, 1.0], false, 0.0));
        assert!(is_monotone(&[1.0, 1.004, 0.0], false, TREND_SLACK));
        assert!(!is_monotone(&[1.0, 1.01, 0.0], false, TREND_SLACK));
        assert!(is_monotone(&[0.1, 0.0995, 0.3], true, TREND_SLACK));
        assert!(!is_monotone(&[0.1, f64::NAN], true, TREND_SLACK));
        assert!(is_monotone(&[], true, 0.0) && is_monotone(&[5.0], false, 0.0));
        let groups = group_by_mass(&[2.0, 0.5, 2.0, 1.0], |m| *m);
        let masses: Vec<(f64, usize)> = groups.iter().map(|(m, g)| (*m, g.len())).collect();
        assert_eq!(masses, [(0.5, 1), (1.0, 1), (2.0, 2)]);
    }
}
