//! The rest hand as a signed distance function (negative inside), built from the anatomy.
//!
//! The flesh is a handful of round cones (tapered capsules) blended with a polynomial smooth
//! minimum. Blending is deliberately uneven: the palm's pieces melt into one slab, the thumb's
//! metacarpal melts into the palm as the thenar eminence, and every digit melts into the palm
//! at its knuckle — but different digits are joined with a *hard* minimum, so that the gaps
//! between neighbouring fingers stay open wherever the capsules themselves do not touch.
//!
//! The function is not an exact distance away from its primitives (the blends and the
//! squashed palm pieces only bound it), but it is 1-Lipschitz and exact to first order at the
//! surface, which is all the mesher (sign changes, Newton projection) needs.

use glam::DVec3;

use crate::hand::anatomy::Anatomy;
use crate::hand::skeleton::{Finger, Joint};

/// Palm pieces blend over this fraction of the hand length: wide enough to fill the valleys
/// between neighbouring metacarpals into one smooth slab.
const PALM_BLEND: f64 = 0.06;
/// The thumb's metacarpal blends into the palm over this fraction: the fleshy thenar.
const THENAR_BLEND: f64 = 0.05;
/// Each digit blends into the palm over this fraction: the webbing between the knuckles.
const KNUCKLE_BLEND: f64 = 0.035;
/// Phalanges of one digit blend over this fraction, which only softens the creases that a
/// bent pose would show; in the straight rest pose consecutive cones already meet smoothly.
const DIGIT_BLEND: f64 = 0.01;
/// The palm is this many times wider (across the hand) than it is thick at each metacarpal.
const PALM_WIDTH_RATIO: f64 = 1.3;
/// The hypothenar's radius as a fraction of the little finger's metacarpal flesh radius.
const HYPOTHENAR_RADIUS: f64 = 0.9;
/// How far along the little finger's metacarpal the hypothenar reaches.
const HYPOTHENAR_REACH: f64 = 0.55;
/// Semi-axes of the rounded wrist end as multiples of the wrist's flesh radius: half the
/// wrist's width, how far the cap reaches proximally, and the half thickness.
const WRIST_SEMI_AXES: DVec3 = DVec3::new(1.6, 0.9, 1.0);

/// A round cone: the convex hull of two spheres, the tapered capsule of one bone's flesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RoundCone {
    /// Centre of the first sphere.
    pub a: DVec3,
    /// Centre of the second sphere.
    pub b: DVec3,
    /// Radius of the first sphere.
    pub radius_a: f64,
    /// Radius of the second sphere.
    pub radius_b: f64,
}

impl RoundCone {
    /// Signed distance from `p` to the surface.
    ///
    /// In the plane through the axis the shape is two discs joined by their common outer
    /// tangent; the side of the tangent a point projects onto decides which of the three
    /// pieces (either disc or the straight flank) is nearest.
    pub fn distance(&self, p: DVec3) -> f64 {
        let axis = self.b - self.a;
        let length = axis.length();
        let (ra, rb) = (self.radius_a, self.radius_b);
        if length <= (ra - rb).abs() {
            // One sphere swallows the other.
            return if ra >= rb {
                p.distance(self.a) - ra
            } else {
                p.distance(self.b) - rb
            };
        }
        let u = axis / length;
        let along = (p - self.a).dot(u);
        let across = (p - self.a - u * along).length();
        // Outward unit normal of the flank in (along, across) coordinates.
        let sin = (ra - rb) / length;
        let cos = (1.0 - sin * sin).sqrt();
        // Position along the flank's tangent, from the first sphere's tangent point.
        let tangent = along * cos - across * sin;
        if tangent < 0.0 {
            p.distance(self.a) - ra
        } else if tangent > length * cos {
            p.distance(self.b) - rb
        } else {
            along * sin + across * cos - ra
        }
    }

    /// A box that contains the cone.
    fn bounds(&self) -> (DVec3, DVec3) {
        let lo = (self.a - DVec3::splat(self.radius_a)).min(self.b - DVec3::splat(self.radius_b));
        let hi = (self.a + DVec3::splat(self.radius_a)).max(self.b + DVec3::splat(self.radius_b));
        (lo, hi)
    }
}

/// A round cone stretched non-uniformly about `centre`: the cone lives in a space where
/// hand coordinates are multiplied by `scale`, so a scale above 1 flattens the shape along
/// that axis. Dividing by the largest scale keeps the result a lower bound of the distance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Squashed {
    cone: RoundCone,
    centre: DVec3,
    scale: DVec3,
}

impl Squashed {
    fn distance(&self, p: DVec3) -> f64 {
        let q = self.centre + (p - self.centre) * self.scale;
        self.cone.distance(q) / self.scale.max_element()
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        let (lo, hi) = self.cone.bounds();
        let back = |q: DVec3| self.centre + (q - self.centre) / self.scale;
        (back(lo).min(back(hi)), back(lo).max(back(hi)))
    }
}

/// Polynomial (quadratic) smooth minimum: equals `min(a, b)` when the two differ by more
/// than `k`, and rounds the crease where they are close. `k = 0` is the hard minimum.
pub(crate) fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// The signed distance function of a rest hand.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct HandSdf {
    /// The wrist end, the four finger metacarpals flattened into a slab, and the hypothenar.
    palm: Vec<Squashed>,
    /// The thumb's metacarpal.
    thenar: RoundCone,
    /// The free phalanges of each digit, indexed like [`Finger::ALL`].
    digits: [Vec<RoundCone>; 5],
    palm_blend_m: f64,
    thenar_blend_m: f64,
    knuckle_blend_m: f64,
    digit_blend_m: f64,
}

impl HandSdf {
    /// Builds the hand's flesh from the anatomy's joints and radii.
    pub fn new(anatomy: &Anatomy) -> Self {
        let joint = |j: Joint| anatomy.joint(j);
        let radius = |j: Joint| anatomy.radii[j.index()];
        let length = hand_length_m(anatomy);
        let pad = anatomy.palm_pad_m;

        // The palm pad lowers the palmar surface without raising the dorsal one: shift each
        // palm piece palmwards by half the pad and thicken it by the same amount.
        let pad_shift = DVec3::new(0.0, 0.0, -0.5 * pad);
        let mut palm = Vec::with_capacity(6);
        let wrist = joint(Joint::Wrist);
        let wrist_radius = radius(Joint::Wrist);
        let bases: Vec<DVec3> = Finger::ALL[1..]
            .iter()
            .map(|f| joint(f.joints()[0]))
            .collect();
        let base_mid_x = bases.iter().map(|b| b.x).sum::<f64>() / bases.len() as f64;
        // The wrist end: an ellipsoid (a squashed sphere) under the metacarpal bases, whose
        // proximal half closes the mesh with a rounded cap.
        let semi = WRIST_SEMI_AXES * wrist_radius;
        let big = semi.max_element();
        let wrist_centre = DVec3::new(base_mid_x, wrist.y, wrist.z);
        palm.push(Squashed {
            cone: RoundCone {
                a: wrist_centre,
                b: wrist_centre,
                radius_a: big,
                radius_b: big,
            },
            centre: wrist_centre,
            scale: DVec3::splat(big) / semi,
        });
        for finger in &Finger::ALL[1..] {
            let chain = finger.joints();
            let (base, knuckle) = (chain[0], chain[1]);
            let a = joint(base) + pad_shift;
            let b = joint(knuckle) + pad_shift;
            let thick_a = radius(base) + 0.5 * pad;
            let thick_b = radius(knuckle) + 0.5 * pad;
            let scale = DVec3::new(1.0, 1.0, PALM_WIDTH_RATIO);
            palm.push(Squashed {
                cone: RoundCone {
                    a,
                    b: a + (b - a) * scale,
                    radius_a: thick_a * PALM_WIDTH_RATIO,
                    radius_b: thick_b * PALM_WIDTH_RATIO,
                },
                centre: a,
                scale,
            });
        }

        // The hypothenar eminence: the fleshy heel of the palm on the little finger's side,
        // under the proximal half of its metacarpal.
        let pinky = Finger::Pinky.joints();
        let (base, knuckle) = (joint(pinky[0]), joint(pinky[1]));
        let heel_radius = HYPOTHENAR_RADIUS * radius(pinky[0]);
        let palmwards = DVec3::new(0.0, 0.0, -(radius(pinky[0]) + pad - heel_radius));
        let ulnar = (knuckle - base).normalize_or_zero().cross(DVec3::Z) * (0.3 * heel_radius);
        palm.push(Squashed {
            cone: RoundCone {
                a: base + palmwards + ulnar,
                b: base.lerp(knuckle, HYPOTHENAR_REACH) + palmwards + ulnar,
                radius_a: heel_radius,
                radius_b: 0.8 * heel_radius,
            },
            centre: base,
            scale: DVec3::ONE,
        });

        let thumb = Finger::Thumb.joints();
        let thenar = RoundCone {
            a: joint(thumb[0]),
            b: joint(thumb[1]),
            radius_a: radius(thumb[0]),
            radius_b: radius(thumb[1]),
        };

        let digits = Finger::ALL.map(|finger| {
            let chain = finger.joints();
            // The thumb's first bone is the thenar; each finger's first bone is in the palm.
            let free = &chain[1..];
            let tip = free[free.len() - 1];
            free.windows(2)
                .map(|pair| {
                    let (from, to) = (pair[0], pair[1]);
                    let mut b = joint(to);
                    // The tip joint is on the fingertip's surface: end the last cone one
                    // tip radius short of it, along the bone.
                    if to == tip {
                        let direction = (joint(to) - joint(from)).normalize_or_zero();
                        b -= direction * radius(to);
                    }
                    RoundCone {
                        a: joint(from),
                        b,
                        radius_a: radius(from),
                        radius_b: radius(to),
                    }
                })
                .collect()
        });

        Self {
            palm,
            thenar,
            digits,
            palm_blend_m: PALM_BLEND * length,
            thenar_blend_m: THENAR_BLEND * length,
            knuckle_blend_m: KNUCKLE_BLEND * length,
            digit_blend_m: DIGIT_BLEND * length,
        }
    }

    /// Signed distance (an under-estimate away from the surface), negative inside the hand.
    pub fn distance(&self, p: DVec3) -> f64 {
        let mut palm = f64::INFINITY;
        for piece in &self.palm {
            palm = smooth_min(palm, piece.distance(p), self.palm_blend_m);
        }
        let body = smooth_min(palm, self.thenar.distance(p), self.thenar_blend_m);
        let digits = Finger::ALL
            .iter()
            .map(|&f| self.digit_distance(f, p))
            .fold(f64::INFINITY, f64::min);
        smooth_min(body, digits, self.knuckle_blend_m)
    }

    /// Signed distance to the free part of one digit alone (its phalanges, without the palm
    /// or the thenar).
    pub fn digit_distance(&self, finger: Finger, p: DVec3) -> f64 {
        let index = Finger::ALL.iter().position(|&f| f == finger).unwrap_or(0);
        self.digits[index].iter().fold(f64::INFINITY, |d, cone| {
            smooth_min(d, cone.distance(p), self.digit_blend_m)
        })
    }

    /// The end sphere of each digit's last cone — the fingertip's dome — as its centre and
    /// radius, with the unit direction in which it points, in [`Finger::ALL`] order.
    pub fn fingertips(&self) -> [(DVec3, f64, DVec3); 5] {
        std::array::from_fn(|n| {
            let last = self.digits[n].last().copied().unwrap_or(self.thenar);
            (last.b, last.radius_b, (last.b - last.a).normalize_or_zero())
        })
    }

    /// Central-difference gradient; `step_m` should be well below the features' size.
    pub fn gradient(&self, p: DVec3, step_m: f64) -> DVec3 {
        let dx = DVec3::X * step_m;
        let dy = DVec3::Y * step_m;
        let dz = DVec3::Z * step_m;
        DVec3::new(
            self.distance(p + dx) - self.distance(p - dx),
            self.distance(p + dy) - self.distance(p - dy),
            self.distance(p + dz) - self.distance(p - dz),
        ) / (2.0 * step_m)
    }

    /// A box containing the whole zero level set (blends only remove material outside the
    /// primitives' own boxes by at most a quarter of their width, which the caller's margin
    /// covers).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut grow = |(a, b): (DVec3, DVec3)| {
            lo = lo.min(a);
            hi = hi.max(b);
        };
        self.palm.iter().for_each(|piece| grow(piece.bounds()));
        grow(self.thenar.bounds());
        self.digits
            .iter()
            .flatten()
            .for_each(|cone| grow(cone.bounds()));
        let pad = DVec3::splat(0.25 * self.palm_blend_m.max(self.thenar_blend_m));
        (lo - pad, hi + pad)
    }
}

/// The length that sets the mesher's scale: wrist to middle fingertip.
pub(crate) fn hand_length_m(anatomy: &Anatomy) -> f64 {
    anatomy
        .joint(Joint::MiddleFingerTip)
        .distance(anatomy.joint(Joint::Wrist))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn round_cone_is_exact_on_its_pieces() {
        let cone = RoundCone {
            a: DVec3::ZERO,
            b: DVec3::new(0.0, 0.1, 0.0),
            radius_a: 0.02,
            radius_b: 0.01,
        };
        // Behind the big sphere, beyond the small one, and beside the flank.
        assert!((cone.distance(DVec3::new(0.0, -0.05, 0.0)) - 0.03).abs() < 1e-12);
        assert!((cone.distance(DVec3::new(0.0, 0.15, 0.0)) - 0.04).abs() < 1e-12);
        // The flank at mid length: the surface point along the flank normal.
        let sin: f64 = (0.02 - 0.01) / 0.1;
        let cos = (1.0 - sin * sin).sqrt();
        let on_flank = DVec3::new(cos * 0.02, sin * 0.02, 0.0) + DVec3::new(-sin, cos, 0.0) * 0.05;
        assert!(cone.distance(on_flank).abs() < 1e-12);
        assert!(cone.distance(on_flank + DVec3::new(cos, sin, 0.0) * 0.003) - 0.003 < 1e-12);
        assert!(cone.distance(DVec3::new(0.0, 0.05, 0.0)) < -0.01);
    }

    #[test]
    fn smooth_min_only_rounds_close_values() {
        assert_eq!(smooth_min(1.0, 3.0, 1.0), 1.0);
        assert_eq!(smooth_min(1.0, 3.0, 0.0), 1.0);
        assert!(smooth_min(1.0, 1.0, 1.0) < 1.0);
    }

    #[test]
    fn joints_are_inside_and_tips_on_the_surface() {
        let anatomy = Anatomy::canonical();
        let sdf = HandSdf::new(&anatomy);
        for joint in Joint::ALL {
            let d = sdf.distance(anatomy.joint(joint));
            if joint.is_tip() {
                assert!(d.abs() < 1e-3, "{joint:?} at {d}");
            } else {
                assert!(d < -0.005, "{joint:?} at {d}");
            }
        }
    }
}
