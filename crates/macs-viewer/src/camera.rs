//! [`OrbitCamera`]: orbit, pan and zoom around a target, as in every 3D tool.

use macs::core::glam::camera::rh::{proj::directx, view::look_at_mat4};
use macs::core::glam::{Mat4, Vec2, Vec3};

/// Vertical field of view.
const FOV_Y_RAD: f32 = 0.75;
/// Pitch stays short of the poles so "up" stays defined.
const MAX_PITCH_RAD: f32 = 1.5;
const DISTANCE_RANGE_M: (f32, f32) = (0.15, 8.0);
/// Radians of orbit per pixel dragged.
const ORBIT_RAD_PER_PX: f32 = 0.008;

/// A camera on a sphere around `target`: `yaw` about +Y (0 looks from +Z toward −Z, the
/// performer's back), `pitch` above the horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at, world metres.
    pub target: Vec3,
    /// From the target to the eye, metres.
    pub distance_m: f32,
    /// Radians about +Y.
    pub yaw_rad: f32,
    /// Radians above the horizontal.
    pub pitch_rad: f32,
}

impl OrbitCamera {
    /// A view of a sphere of `radius_m` around `center` from the performer's front-right and a
    /// little above: the performer faces −Z, so the camera stands on the −Z side, where the
    /// palms and the object are visible rather than the backs of the hands.
    pub fn framing(center: Vec3, radius_m: f32) -> Self {
        let radius_m = radius_m.max(0.05);
        Self {
            target: center,
            distance_m: (radius_m / (FOV_Y_RAD / 2.0).tan() * 1.25)
                .clamp(DISTANCE_RANGE_M.0, DISTANCE_RANGE_M.1),
            yaw_rad: std::f32::consts::PI - 0.55,
            pitch_rad: 0.3,
        }
    }

    /// Where the camera is.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        self.target + self.distance_m * Vec3::new(cp * sy, sp, cp * cy)
    }

    /// World → camera.
    pub fn view(&self) -> Mat4 {
        look_at_mat4(self.eye(), self.target, Vec3::Y)
    }

    /// Camera → clip space, with WebGPU's depth range 0 … 1 (glam's `directx` convention).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let near = (self.distance_m * 0.02).max(0.005);
        directx::perspective(FOV_Y_RAD, aspect.max(1e-3), near, 50.0)
    }

    /// World → clip space.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Turns the camera by a mouse drag of `delta_px` (right drags orbit to the right).
    pub fn orbit(&mut self, delta_px: Vec2) {
        self.yaw_rad -= delta_px.x * ORBIT_RAD_PER_PX;
        self.pitch_rad =
            (self.pitch_rad + delta_px.y * ORBIT_RAD_PER_PX).clamp(-MAX_PITCH_RAD, MAX_PITCH_RAD);
    }

    /// Slides the target in the view plane so that the scene follows a drag of `delta_px` in
    /// a view `viewport_height_px` tall.
    pub fn pan(&mut self, delta_px: Vec2, viewport_height_px: f32) {
        let metres_per_px =
            2.0 * self.distance_m * (FOV_Y_RAD / 2.0).tan() / viewport_height_px.max(1.0);
        let view = self.view();
        let right = view.row(0).truncate();
        let up = view.row(1).truncate();
        self.target += (-delta_px.x * right + delta_px.y * up) * metres_per_px;
    }

    /// Moves toward (positive `steps`) or away from the target; one step is 10 %.
    pub fn zoom(&mut self, steps: f32) {
        self.distance_m =
            (self.distance_m * 0.9f32.powf(steps)).clamp(DISTANCE_RANGE_M.0, DISTANCE_RANGE_M.1);
    }

    /// The ray from the eye through `ndc` (−1 … 1, y up) of a view with `aspect`:
    /// origin and unit direction.
    pub fn ray(&self, ndc: Vec2, aspect: f32) -> (Vec3, Vec3) {
        let inverse = self.view_projection(aspect).inverse();
        let near = inverse.project_point3(ndc.extend(0.0));
        let far = inverse.project_point3(ndc.extend(1.0));
        (self.eye(), (far - near).normalize())
    }

    /// Where `point` lands in normalised device coordinates (y up), or `None` behind the eye.
    #[cfg(test)]
    pub fn project(&self, point: Vec3, aspect: f32) -> Option<Vec2> {
        let clip = self.view_projection(aspect) * point.extend(1.0);
        (clip.w > 1e-6).then(|| Vec2::new(clip.x / clip.w, clip.y / clip.w))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn camera() -> OrbitCamera {
        OrbitCamera::framing(Vec3::new(0.0, 1.2, -0.4), 0.3)
    }

    #[test]
    fn the_eye_is_at_the_distance_and_the_target_at_the_centre_of_the_view() {
        let c = camera();
        assert!(((c.eye() - c.target).length() - c.distance_m).abs() < 1e-5);
        let centre = c.project(c.target, 1.5).unwrap();
        assert!(centre.length() < 1e-5, "{centre}");
        assert!(
            c.eye().z < c.target.z,
            "the default view is from the performer's front (−Z)"
        );
        assert!(c.eye().y > c.target.y, "and from a little above");
    }

    #[test]
    fn the_framing_fits_the_sphere_in_the_view() {
        let c = camera();
        // A point on the sphere's rim, perpendicular to the view direction, stays inside the
        // vertical extent of the view.
        let up = c.view().row(1).truncate();
        let rim = c.project(c.target + 0.3 * up, 1.0).unwrap();
        assert!(rim.y > 0.5 && rim.y < 1.0, "{rim}");
    }

    #[test]
    fn a_ray_through_a_projected_point_passes_through_it() {
        let c = camera();
        let point = Vec3::new(0.1, 1.1, -0.5);
        let ndc = c.project(point, 1.6).unwrap();
        let (origin, direction) = c.ray(ndc, 1.6);
        let along = (point - origin).dot(direction);
        let miss = (origin + along * direction - point).length();
        assert!(miss < 1e-4, "{miss}");
        assert!((direction.length() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn orbiting_keeps_the_distance_and_clamps_the_pitch() {
        let mut c = camera();
        c.orbit(Vec2::new(120.0, 10_000.0));
        assert!(((c.eye() - c.target).length() - c.distance_m).abs() < 1e-5);
        assert_eq!(c.pitch_rad, MAX_PITCH_RAD);
        c.orbit(Vec2::new(0.0, -20_000.0));
        assert_eq!(c.pitch_rad, -MAX_PITCH_RAD);
    }

    #[test]
    fn panning_moves_the_target_across_the_view_and_zoom_is_bounded() {
        let mut c = camera();
        let before = c;
        let forward = (c.target - c.eye()).normalize();
        c.pan(Vec2::new(50.0, -20.0), 600.0);
        let moved = c.target - before.target;
        assert!(moved.length() > 1e-3);
        assert!(
            moved.dot(forward).abs() < 1e-5,
            "pan stays in the view plane"
        );
        // The point that was at the centre moves with the drag: right and up on screen.
        let old_centre = c.project(before.target, 1.0).unwrap();
        assert!(old_centre.x > 0.0 && old_centre.y > 0.0, "{old_centre}");

        c.zoom(1.0);
        assert!((c.distance_m - before.distance_m * 0.9).abs() < 1e-5);
        c.zoom(1000.0);
        assert_eq!(c.distance_m, DISTANCE_RANGE_M.0);
        c.zoom(-1000.0);
        assert_eq!(c.distance_m, DISTANCE_RANGE_M.1);
    }
}
