//! What a view draws at a moment of a motion, as flat vertex lists for the GPU.
//!
//! [`ClipGeometry`] is built once per synthesized motion (the hand normals of every frame, the
//! object's render mesh); [`ClipGeometry::at`] then interpolates one instant in well under a
//! millisecond, so playback and scrubbing never wait.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use macs::Motion;
use macs::core::glam::{DVec3, Mat4, Vec3};
use macs::core::hand::KEYPOINT_COUNT;
use macs::core::mesh::TriMesh;
use macs::core::metrics::keypoint_parents;
use macs::core::shading::ShadingMesh;
use macs::fit::FrameDiagnostics;

/// One vertex as the shaders read it: position and normal in world metres, linear RGBA.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// World position, metres.
    pub position: [f32; 3],
    /// Unit normal (unused by lines).
    pub normal: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

impl Vertex {
    fn new(position: Vec3, normal: Vec3, color: [f32; 4]) -> Self {
        Self {
            position: position.to_array(),
            normal: normal.to_array(),
            color,
        }
    }

    fn point(position: Vec3, color: [f32; 4]) -> Self {
        Self::new(position, Vec3::Y, color)
    }
}

/// Everything one view draws in one frame.
#[derive(Debug, Clone, Default)]
pub struct Geometry {
    /// Shaded, depth-tested triangles (the hands), indexed by `indices`.
    pub vertices: Vec<Vertex>,
    /// Triangle list into `vertices`.
    pub indices: Vec<u32>,
    /// The object, drawn from its own frame.
    pub object: Option<PlacedObject>,
    /// Depth-tested line segments, two vertices each (the object's path).
    pub lines: Vec<Vertex>,
    /// Line segments drawn over everything (skeleton, a path being drawn).
    pub overlay: Vec<Vertex>,
}

/// The object's render mesh and where it is this frame.
///
/// The mesh stays in the object's frame and is shared by every frame of a motion, so the
/// renderer uploads it once per motion and moves it with `model`: a scanned object can have a
/// million triangles, which as world-space vertices would be 120 MB to build and upload per
/// frame and view.
#[derive(Debug, Clone)]
pub struct PlacedObject {
    /// Un-indexed triangles in the object's frame, metres.
    pub mesh: Arc<[Vertex]>,
    /// Object frame to world: a rotation and a translation, so it also turns the normals.
    pub model: Mat4,
}

/// Which overlays to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Overlays {
    /// Colour the hands by ConNet's contact probability instead of skin.
    pub contacts: bool,
    /// HandDiff's 42 keypoints as a stick figure.
    pub skeleton: bool,
    /// The object's path over the whole clip.
    pub path: bool,
}

impl Default for Overlays {
    fn default() -> Self {
        Self {
            contacts: false,
            skeleton: false,
            path: true,
        }
    }
}

/// Skin and object colours (sRGB), chosen to separate from each other and from the grey grid.
pub const SKIN_SRGB: [u8; 3] = [222, 170, 135];
/// The object's colour.
pub const OBJECT_SRGB: [u8; 3] = [70, 125, 205];
const PATH_SRGB: [u8; 3] = [90, 220, 230];
const DRAWN_SRGB: [u8; 3] = [255, 214, 60];
const SKELETON_SRGB: [[u8; 3]; 2] = [[120, 235, 120], [250, 140, 70]];
const CONTACT_SRGB: [u8; 3] = [235, 40, 30];

/// An 8-bit sRGB colour as linear RGBA.
pub fn linear(srgb: [u8; 3]) -> [f32; 4] {
    let channel = |c: u8| {
        let c = f32::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    [channel(srgb[0]), channel(srgb[1]), channel(srgb[2]), 1.0]
}

fn mix(a: [f32; 4], b: [f32; 4], w: f32) -> [f32; 4] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * w)
}

fn to_f32(v: DVec3) -> Vec3 {
    v.as_vec3()
}

/// One hand in one frame: world positions and normals.
struct HandFrame {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

/// A synthesized motion prepared for drawing.
pub struct ClipGeometry {
    motion: Arc<Motion>,
    hand_triangles: [Vec<[u32; 3]>; 2],
    /// `[frame][hand]`.
    hands: Vec<[HandFrame; 2]>,
    /// The object's render mesh in its own frame: un-indexed triangles, with hard edges kept
    /// hard (a box should look like a box) and round surfaces smooth.
    object_mesh: Arc<[Vertex]>,
    skin: [f32; 4],
    /// See [`ClipGeometry::bounds`]; computed once, since every frame asks.
    bounds: (Vec3, f32),
}

/// The most object triangles the viewer draws. Un-indexed at 40 bytes a corner, a million fill
/// 120 MB of vertices, inside the 256 MiB that wgpu's default limits allow one buffer; a larger
/// scan would crash the renderer.
pub const MAX_DRAWN_TRIANGLES: usize = 1_000_000;

fn check_drawable(triangles: usize) -> Result<(), String> {
    if triangles > MAX_DRAWN_TRIANGLES {
        return Err(format!(
            "the object has {triangles} triangles, and the viewer draws at most \
             {MAX_DRAWN_TRIANGLES}: decimate the mesh, or use `macs generate`, which has no such \
             limit"
        ));
    }
    Ok(())
}

impl ClipGeometry {
    /// Prepares `motion`, whose hands are the meshes with `hand_triangles` (left, right).
    ///
    /// # Errors
    ///
    /// A message for an object of more than [`MAX_DRAWN_TRIANGLES`] triangles.
    pub fn new(motion: Arc<Motion>, hand_triangles: [&[[u32; 3]]; 2]) -> Result<Self, String> {
        check_drawable(motion.object.mesh().triangles().len())?;
        let hands = motion
            .hands
            .iter()
            .map(|frame| {
                std::array::from_fn(|h| {
                    let vertices = &frame.vertices[h];
                    let normals = TriMesh::new(vertices.clone(), hand_triangles[h].to_vec())
                        .map(|mesh| mesh.vertex_normals())
                        .unwrap_or_else(|_| vec![DVec3::Y; vertices.len()]);
                    HandFrame {
                        positions: vertices.iter().copied().map(to_f32).collect(),
                        normals: normals.into_iter().map(to_f32).collect(),
                    }
                })
            })
            .collect();
        let object_mesh = render_mesh(motion.object.mesh(), linear(OBJECT_SRGB)).into();
        Ok(Self {
            hands,
            hand_triangles: hand_triangles.map(<[_]>::to_vec),
            object_mesh,
            skin: linear(SKIN_SRGB),
            bounds: motion_bounds(&motion),
            motion,
        })
    }

    /// The motion drawn.
    pub fn motion(&self) -> &Arc<Motion> {
        &self.motion
    }

    /// The fit's diagnostics at `frame` (clamped), left and right.
    pub fn diagnostics(&self, frame: usize) -> &[FrameDiagnostics; 2] {
        let frame = frame.min(self.motion.hands.len().saturating_sub(1));
        &self.motion.hands[frame].diagnostics
    }

    /// Centre and radius of a sphere holding the object along its whole path (its centre's
    /// path widened by its size) and the hands' keypoints, for framing the camera and the grid.
    pub fn bounds(&self) -> (Vec3, f32) {
        self.bounds
    }

    /// The scene at `time_s` seconds.
    pub fn at(&self, time_s: f64, overlays: Overlays) -> Geometry {
        let mut geometry = Geometry::default();
        let frames = self.hands.len();
        if frames == 0 {
            return geometry;
        }
        let position = (time_s * self.motion.fps).clamp(0.0, (frames - 1) as f64);
        let before = position.floor() as usize;
        let after = (before + 1).min(frames - 1);
        let w = (position - before as f64) as f32;
        let nearest = if w < 0.5 { before } else { after };

        for hand in 0..2 {
            let (a, b) = (&self.hands[before][hand], &self.hands[after][hand]);
            let contacts = overlays
                .contacts
                .then(|| self.motion.contacts.get(nearest).map(|c| &c[hand]))
                .flatten();
            let base = geometry.vertices.len() as u32;
            for v in 0..a.positions.len() {
                let color = match contacts.and_then(|c| c.get(v)) {
                    Some(&p) => mix(self.skin, linear(CONTACT_SRGB), p.clamp(0.0, 1.0)),
                    None => self.skin,
                };
                geometry.vertices.push(Vertex::new(
                    a.positions[v].lerp(b.positions[v], w),
                    a.normals[v].lerp(b.normals[v], w).normalize_or(Vec3::Y),
                    color,
                ));
            }
            geometry.indices.extend(
                self.hand_triangles[hand]
                    .iter()
                    .flatten()
                    .map(|&i| base + i),
            );
        }

        let pose = self.motion.sample_at(time_s).object_pose;
        geometry.object = Some(PlacedObject {
            mesh: Arc::clone(&self.object_mesh),
            model: Mat4::from_rotation_translation(
                pose.rotation.normalize().as_quat(),
                to_f32(pose.translation),
            ),
        });

        if overlays.path {
            let path: Vec<Vec3> = self
                .motion
                .object_poses
                .iter()
                .map(|p| to_f32(p.translation))
                .collect();
            polyline(&mut geometry.lines, &path, linear(PATH_SRGB));
        }
        if overlays.skeleton
            && let Some(frame) = self.motion.keypoints.get(nearest)
        {
            let parents = keypoint_parents();
            for (hand, keypoints) in frame.iter().enumerate() {
                let color = linear(SKELETON_SRGB[hand]);
                for child in 0..KEYPOINT_COUNT {
                    if let Some(parent) = parents[child] {
                        geometry
                            .overlay
                            .push(Vertex::point(to_f32(keypoints[parent]), color));
                        geometry
                            .overlay
                            .push(Vertex::point(to_f32(keypoints[child]), color));
                    }
                }
            }
        }
        geometry
    }
}

fn motion_bounds(motion: &Motion) -> (Vec3, f32) {
    let points: Vec<Vec3> = motion
        .object_poses
        .iter()
        .map(|p| to_f32(p.translation))
        .chain(
            motion
                .keypoints
                .iter()
                .flat_map(|frame| frame.iter().flatten().copied().map(to_f32)),
        )
        .collect();
    let centre = points.iter().copied().sum::<Vec3>() / points.len().max(1) as f32;
    let radius = points
        .iter()
        .map(|p| p.distance(centre))
        .fold(0.0, f32::max);
    (centre, radius + motion.object.size_m() as f32)
}

/// A drawn path's segments, for the overlay of draw mode.
pub fn drawn_path(points: &[Vec3]) -> Vec<Vertex> {
    let mut lines = Vec::new();
    polyline(&mut lines, points, linear(DRAWN_SRGB));
    lines
}

fn polyline(lines: &mut Vec<Vertex>, points: &[Vec3], color: [f32; 4]) {
    for pair in points.windows(2) {
        lines.push(Vertex::point(pair[0], color));
        lines.push(Vertex::point(pair[1], color));
    }
}

/// Un-indexes `mesh` in `color` with one normal per corner: the smooth vertex normal where the
/// surface is smooth, the face normal across creases ([`ShadingMesh`]).
fn render_mesh(mesh: &TriMesh, color: [f32; 4]) -> Vec<Vertex> {
    let shading = ShadingMesh::of(mesh);
    let corners = shading.triangles.iter().flatten().map(|&v| v as usize);
    corners
        .map(|v| {
            Vertex::new(
                to_f32(shading.positions[v]),
                to_f32(shading.normals[v]),
                color,
            )
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use macs::core::action::Action;
    use macs::core::glam::DQuat;
    use macs::core::hand::HandParams;
    use macs::core::object::Object;
    use macs::core::rotation::RigidTransform;
    use macs::fit::FittedFrame;

    use super::*;

    /// Three frames of a box that turns and travels far from the origin (a game's world), with
    /// empty hands.
    fn travelling_box() -> Motion {
        let object_poses: Vec<RigidTransform> = (0..3)
            .map(|f| {
                let f = f as f64;
                RigidTransform::new(
                    DQuat::from_rotation_y(0.7 * f) * DQuat::from_rotation_x(0.3 * f),
                    DVec3::new(20.0 + 0.1 * f, 1.0, -3.0 - 0.2 * f),
                )
            })
            .collect();
        // Each frame's fit error is its number, so a lookup shows which frame it read.
        let fitted = |f: usize| FittedFrame {
            params: [HandParams::default(); 2],
            vertices: [Vec::new(), Vec::new()],
            diagnostics: [FrameDiagnostics {
                keypoint_error_mm: f as f64,
                max_penetration_mm: 0.1 * f as f64,
                contact_distance_mm: 1.0,
                iterations: 2,
                converged: f > 0,
                cost: 0.5,
            }; 2],
        };
        Motion {
            request: macs::Request::new(1.0, Action::Move),
            fps: 30.0,
            object: Object::cuboid(DVec3::new(0.1, 0.2, 0.3), 1.0).unwrap(),
            keypoints: object_poses
                .iter()
                .map(|p| [[p.translation; KEYPOINT_COUNT]; 2])
                .collect(),
            contacts: vec![[Vec::new(), Vec::new()]; 3],
            hands: (0..3).map(fitted).collect(),
            object_poses,
            warnings: Vec::new(),
            timings: Default::default(),
        }
    }

    #[test]
    fn the_diagnostics_of_a_frame_past_the_end_are_the_last_frames() {
        let clip = ClipGeometry::new(Arc::new(travelling_box()), [&[], &[]]).unwrap();
        assert_eq!(clip.diagnostics(1)[0].keypoint_error_mm, 1.0);
        assert_eq!(clip.diagnostics(99)[1].keypoint_error_mm, 2.0);
    }

    #[test]
    fn the_object_is_placed_by_its_interpolated_pose_and_uploaded_once_per_motion() {
        let clip = ClipGeometry::new(Arc::new(travelling_box()), [&[], &[]]).unwrap();
        let first = clip.at(0.0, Overlays::default()).object.unwrap();
        // Between frames 1 and 2, where the pose is interpolated.
        let time_s = 1.4 / 30.0;
        let placed = clip.at(time_s, Overlays::default()).object.unwrap();
        assert!(Arc::ptr_eq(&first.mesh, &placed.mesh));
        assert_ne!(first.model, placed.model);
        let pose = clip.motion().sample_at(time_s).object_pose;
        for corner in placed.mesh.iter() {
            let (p, n) = (Vec3::from(corner.position), Vec3::from(corner.normal));
            let world = pose.transform_point(p.as_dvec3()).as_vec3();
            let normal = pose.transform_vector(n.as_dvec3()).as_vec3();
            // f32 at 20 m resolves about 2 µm.
            assert!(placed.model.transform_point3(p).distance(world) < 1e-5);
            assert!(placed.model.transform_vector3(n).distance(normal) < 1e-5);
        }
    }

    #[test]
    fn an_object_too_large_for_one_vertex_buffer_is_refused_with_its_size() {
        assert!(check_drawable(MAX_DRAWN_TRIANGLES).is_ok());
        let error = check_drawable(MAX_DRAWN_TRIANGLES + 1).unwrap_err();
        assert!(error.contains("1000001 triangles"), "{error}");
        // The cap's vertices stay inside wgpu's default buffer limit.
        let bytes = (MAX_DRAWN_TRIANGLES * 3 * std::mem::size_of::<Vertex>()) as u64;
        assert!(bytes <= egui_wgpu::wgpu::Limits::default().max_buffer_size);
    }

    #[test]
    fn linear_colour_matches_the_srgb_transfer_function() {
        assert_eq!(linear([0, 0, 0]), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(linear([255, 255, 255]), [1.0, 1.0, 1.0, 1.0]);
        // sRGB 188 is linear 0.5 (to 3 decimals).
        assert!((linear([188, 0, 0])[0] - 0.5).abs() < 3e-3);
    }

    #[test]
    fn a_box_keeps_hard_edges_and_a_sphere_stays_smooth() {
        let colour = linear(OBJECT_SRGB);
        let cube = Object::cuboid(DVec3::splat(0.1), 1.0).unwrap();
        let corners = render_mesh(cube.mesh(), colour);
        assert_eq!(corners.len(), cube.mesh().triangles().len() * 3);
        // Every corner of a box gets an axis-aligned normal.
        for corner in &corners {
            let largest = Vec3::from(corner.normal).abs().max_element();
            assert!((largest - 1.0).abs() < 1e-5, "{corner:?}");
        }
        let sphere = Object::sphere(0.1, 1.0).unwrap();
        // On a sphere the smooth normal is the radial direction.
        for corner in render_mesh(sphere.mesh(), colour) {
            let (p, n) = (Vec3::from(corner.position), Vec3::from(corner.normal));
            assert!(p.normalize().dot(n) > 0.999, "{p} {n}");
        }
    }
}
