//! Draw-a-trajectory mode: turn mouse strokes in the 3D view into a path on a plane, which the
//! pipeline then times for the mass (RatioNet, paper Sec. 3.3.2).

use macs::core::glam::Vec3;

/// Points closer than this to the previous one are dropped: a stroke sampled at the display's
/// rate would otherwise be mostly duplicates, and RatioNet resamples the path anyway.
pub const MIN_SPACING_M: f32 = 0.005;

/// The surface strokes land on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DrawPlane {
    /// The horizontal plane at this height: carries and circles on a table.
    Horizontal {
        /// Height above the floor, metres.
        height_m: f32,
    },
    /// The vertical plane facing the performer at this depth (z): lifts and throws.
    Frontal {
        /// The plane's z, metres (negative: in front of the performer).
        depth_m: f32,
    },
}

impl DrawPlane {
    /// Where the ray from `origin` along `direction` meets the plane, if it does in front of
    /// the origin.
    pub fn intersect(&self, origin: Vec3, direction: Vec3) -> Option<Vec3> {
        let (normal, offset) = match *self {
            DrawPlane::Horizontal { height_m } => (Vec3::Y, height_m),
            DrawPlane::Frontal { depth_m } => (Vec3::Z, depth_m),
        };
        let facing = direction.dot(normal);
        if facing.abs() < 1e-6 {
            return None;
        }
        let t = (offset - origin.dot(normal)) / facing;
        (t > 0.0).then(|| origin + t * direction)
    }
}

/// A path being drawn.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PathDrawing {
    points: Vec<Vec3>,
}

impl PathDrawing {
    /// Appends `point` unless it lies within [`MIN_SPACING_M`] of the last one.
    pub fn add(&mut self, point: Vec3) {
        if !point.is_finite() {
            return;
        }
        if self
            .points
            .last()
            .is_none_or(|last| last.distance(point) >= MIN_SPACING_M)
        {
            self.points.push(point);
        }
    }

    /// Starts over.
    pub fn clear(&mut self) {
        self.points.clear();
    }

    /// The points so far.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// Total length, metres.
    pub fn length_m(&self) -> f32 {
        self.points
            .windows(2)
            .fold(0.0, |length, w| length + w[0].distance(w[1]))
    }

    /// The path as a request's trajectory, or `None` while it has fewer than two points.
    pub fn trajectory(&self) -> Option<Vec<[f64; 3]>> {
        (self.points.len() >= 2).then(|| {
            self.points
                .iter()
                .map(|p| [f64::from(p.x), f64::from(p.y), f64::from(p.z)])
                .collect()
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_meets_the_horizontal_plane_at_its_height() {
        let plane = DrawPlane::Horizontal { height_m: 1.1 };
        let hit = plane
            .intersect(
                Vec3::new(0.0, 2.0, 1.0),
                Vec3::new(0.0, -1.0, -1.0).normalize(),
            )
            .unwrap();
        assert!((hit - Vec3::new(0.0, 1.1, 0.1)).length() < 1e-5, "{hit}");
    }

    #[test]
    fn a_ray_meets_the_frontal_plane_at_its_depth() {
        let plane = DrawPlane::Frontal { depth_m: -0.4 };
        let hit = plane
            .intersect(Vec3::new(0.3, 1.2, -2.0), Vec3::new(0.0, 0.0, 1.0))
            .unwrap();
        assert!((hit - Vec3::new(0.3, 1.2, -0.4)).length() < 1e-6);
    }

    #[test]
    fn parallel_rays_and_planes_behind_the_eye_are_missed() {
        let plane = DrawPlane::Horizontal { height_m: 1.0 };
        assert_eq!(plane.intersect(Vec3::new(0.0, 2.0, 0.0), Vec3::X), None);
        assert_eq!(plane.intersect(Vec3::new(0.0, 2.0, 0.0), Vec3::Y), None);
    }

    #[test]
    fn close_and_non_finite_points_are_dropped() {
        let mut path = PathDrawing::default();
        path.add(Vec3::ZERO);
        path.add(Vec3::new(0.001, 0.0, 0.0));
        path.add(Vec3::new(f32::NAN, 0.0, 0.0));
        assert_eq!(path.trajectory(), None, "one point is not a path");
        path.add(Vec3::new(0.01, 0.0, 0.0));
        path.add(Vec3::new(0.01, 0.02, 0.0));
        assert_eq!(path.points().len(), 3);
        assert!((path.length_m() - 0.03).abs() < 1e-6);
        let trajectory = path.trajectory().unwrap();
        assert_eq!(trajectory.len(), 3);
        assert!((trajectory[2][1] - 0.02).abs() < 1e-6);
        path.clear();
        assert!(path.points().is_empty());
    }
}
