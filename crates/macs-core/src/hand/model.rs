//! The skinned hand model: a template (rest mesh, weights, anatomy) turned into a left or right
//! hand of a given shape, posed by forward kinematics.

use std::sync::Arc;

use glam::DVec3;

use super::anatomy::Anatomy;
use super::dof::{DOF_COUNT, rest_axes};
use super::kinematics::{HandParams, PointJacobian, PosedSkeleton, Rig};
use super::mesh_gen::build_rest_mesh;
use super::shape::HandShape;
use super::side::Side;
use super::skeleton::{JOINT_COUNT, Joint};
use super::skin::{SkinError, SkinWeights};
use super::skin_weights::compute_skin_weights;
use crate::mesh::TriMesh;

/// Why a hand template was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TemplateError {
    /// The weights cover a different number of vertices than the mesh has.
    #[error("skin weights cover {weights} vertices, the mesh has {vertices}")]
    WeightCount {
        /// Vertices in the mesh.
        vertices: usize,
        /// Vertices covered by the weights.
        weights: usize,
    },
    /// The weights themselves are invalid.
    #[error(transparent)]
    Skin(#[from] SkinError),
    /// The shaped mesh is not a valid mesh (only possible with a broken template).
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
}

/// What a hand is made of before it is sided and shaped: a right hand's anatomy, its rest mesh
/// in the hand frame and the mesh's skinning weights.
///
/// Building the procedural template takes a fraction of a second, so build it once and share it
/// (it is immutable): every [`HandModel`] keeps an `Arc` to its template.
#[derive(Debug, Clone, PartialEq)]
pub struct HandTemplate {
    anatomy: Anatomy,
    mesh: TriMesh,
    weights: SkinWeights,
}

impl HandTemplate {
    /// The project's own procedural hand.
    pub fn procedural() -> Self {
        let anatomy = Anatomy::canonical();
        let mesh = build_rest_mesh(&anatomy);
        let weights = compute_skin_weights(&anatomy, &mesh);
        Self {
            anatomy,
            mesh,
            weights,
        }
    }

    /// A template from its parts (for example a rigged glTF hand), checked for consistency.
    pub fn from_parts(
        anatomy: Anatomy,
        mesh: TriMesh,
        weights: SkinWeights,
    ) -> Result<Self, TemplateError> {
        if weights.len() != mesh.positions().len() {
            return Err(TemplateError::WeightCount {
                vertices: mesh.positions().len(),
                weights: weights.len(),
            });
        }
        Ok(Self {
            anatomy,
            mesh,
            weights,
        })
    }

    /// The right hand's rest joints and radii.
    pub fn anatomy(&self) -> &Anatomy {
        &self.anatomy
    }

    /// The right hand's rest mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The skinning weights of the mesh's vertices.
    pub fn weights(&self) -> &SkinWeights {
        &self.weights
    }
}

/// One hand (a side and a shape) ready to be posed.
#[derive(Debug, Clone)]
pub struct HandModel {
    template: Arc<HandTemplate>,
    side: Side,
    shape: HandShape,
    rig: Rig,
    rest_mesh: TriMesh,
    rest_normals: Vec<DVec3>,
}

impl HandModel {
    /// A hand of `side` and `shape` made from `template`.
    pub fn new(
        template: Arc<HandTemplate>,
        side: Side,
        shape: HandShape,
    ) -> Result<Self, TemplateError> {
        let anatomy = template.anatomy();
        let shaped_joints = shape.shape_joints(anatomy);
        let bone_maps: Vec<_> = Joint::ALL
            .iter()
            .map(|&j| shape.bone_map(anatomy, &shaped_joints, j))
            .collect();
        let rest_vertices = template
            .mesh()
            .positions()
            .iter()
            .zip(template.weights().iter())
            .map(|(&v, influences)| {
                let shaped: DVec3 = influences
                    .iter()
                    .map(|i| {
                        let (linear, offset) = bone_maps[i.joint.index()];
                        i.weight * (linear * v + offset)
                    })
                    .sum();
                side.mirror_point(shaped)
            })
            .collect();
        let triangles = template
            .mesh()
            .triangles()
            .iter()
            .map(|&[a, b, c]| {
                if side.flips_winding() {
                    [a, c, b]
                } else {
                    [a, b, c]
                }
            })
            .collect();
        let mut rest_joints = [DVec3::ZERO; JOINT_COUNT];
        for (out, joint) in rest_joints.iter_mut().zip(shaped_joints) {
            *out = side.mirror_point(joint);
        }
        let axes: [DVec3; DOF_COUNT] = rest_axes(anatomy).map(|a| side.mirror_axis(a));
        let rest_mesh = TriMesh::new(rest_vertices, triangles)?;
        let rest_normals = rest_mesh.vertex_normals();
        Ok(Self {
            template,
            side,
            shape,
            rig: Rig {
                rest_joints,
                rest_axes: axes,
            },
            rest_mesh,
            rest_normals,
        })
    }

    /// Both hands of the canonical shape on a freshly built procedural template, left first.
    pub fn procedural_pair() -> Result<[HandModel; 2], TemplateError> {
        let template = Arc::new(HandTemplate::procedural());
        let left = HandModel::new(template.clone(), Side::Left, HandShape::CANONICAL)?;
        let right = HandModel::new(template, Side::Right, HandShape::CANONICAL)?;
        Ok([left, right])
    }

    /// Which hand this is.
    pub fn side(&self) -> Side {
        self.side
    }

    /// The hand's shape.
    pub fn shape(&self) -> HandShape {
        self.shape
    }

    /// The shared template.
    pub fn template(&self) -> &Arc<HandTemplate> {
        &self.template
    }

    /// Rest joints and axes of this hand.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// Number of mesh vertices (the same for every side and shape of one template).
    pub fn vertex_count(&self) -> usize {
        self.rest_mesh.positions().len()
    }

    /// Rest-pose vertices in the hand frame (shaped and sided).
    pub fn rest_vertices(&self) -> &[DVec3] {
        self.rest_mesh.positions()
    }

    /// Area-weighted rest-pose vertex normals (outward).
    pub fn rest_normals(&self) -> &[DVec3] {
        &self.rest_normals
    }

    /// Triangles, wound outwards for this side.
    pub fn triangles(&self) -> &[[u32; 3]] {
        self.rest_mesh.triangles()
    }

    /// Poses the hand.
    pub fn pose(&self, params: &HandParams) -> PosedHand<'_> {
        PosedHand {
            model: self,
            skeleton: PosedSkeleton::new(&self.rig, params),
        }
    }
}

/// A hand model in one pose: joints, skinned vertices and their Jacobians.
#[derive(Debug, Clone)]
pub struct PosedHand<'a> {
    model: &'a HandModel,
    skeleton: PosedSkeleton,
}

impl PosedHand<'_> {
    /// The posed skeleton (joints, keypoints and their Jacobians).
    pub fn skeleton(&self) -> &PosedSkeleton {
        &self.skeleton
    }

    /// World position of vertex `v`.
    pub fn vertex(&self, v: usize) -> DVec3 {
        let weights = self.model.template.weights();
        self.skeleton
            .skin_point(self.model.rest_vertices()[v], weights.of(v))
    }

    /// Outward unit normal at vertex `v`: the rest normal turned by the vertex's blended bone
    /// rotations (see [`PosedSkeleton::skin_direction`]).
    pub fn vertex_normal(&self, v: usize) -> DVec3 {
        let weights = self.model.template.weights();
        self.skeleton
            .skin_direction(self.model.rest_normals[v], weights.of(v))
    }

    /// Jacobian of [`Self::vertex_normal`].
    pub fn vertex_normal_jacobian(&self, v: usize) -> PointJacobian {
        let weights = self.model.template.weights();
        self.skeleton
            .skin_direction_jacobian(self.model.rest_normals[v], weights.of(v))
    }

    /// World positions of all vertices.
    pub fn vertices(&self) -> Vec<DVec3> {
        (0..self.model.vertex_count())
            .map(|v| self.vertex(v))
            .collect()
    }

    /// Jacobian of vertex `v` with respect to every hand parameter.
    pub fn vertex_jacobian(&self, v: usize) -> PointJacobian {
        let weights = self.model.template.weights();
        self.skeleton
            .skin_jacobian(self.model.rest_vertices()[v], weights.of(v))
    }

    /// The posed surface as a mesh (for rendering, queries and export).
    pub fn mesh(&self) -> Result<TriMesh, crate::mesh::MeshError> {
        TriMesh::new(self.vertices(), self.model.triangles().to_vec())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::hand::HandPose;
    use crate::hand::kinematics::tests::{assert_jacobians_agree, numeric_jacobian, random_params};

    fn template() -> Arc<HandTemplate> {
        Arc::new(HandTemplate::procedural())
    }

    #[test]
    fn vertex_jacobians_match_finite_differences() {
        let template = template();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for side in Side::BOTH {
            let shape = HandShape::new(1.05, 0.95, 1.1, 0.9).unwrap();
            let model = HandModel::new(template.clone(), side, shape).unwrap();
            for _ in 0..5 {
                let params = random_params(&mut rng, 1e-3);
                let posed = model.pose(&params);
                for v in (0..model.vertex_count()).step_by(7) {
                    let numeric = numeric_jacobian(&params, |p| model.pose(p).vertex(v));
                    assert_jacobians_agree(&posed.vertex_jacobian(v), &numeric, "vertex");
                }
            }
        }
    }

    #[test]
    fn rest_parameters_reproduce_the_rest_mesh() {
        let template = template();
        let model = HandModel::new(template.clone(), Side::Right, HandShape::CANONICAL).unwrap();
        let posed = model.pose(&HandParams::default());
        for (p, r) in posed.vertices().iter().zip(template.mesh().positions()) {
            assert!(p.distance(*r) < 1e-12);
        }
    }

    #[test]
    fn left_mesh_is_the_mirror_of_the_right_mesh_in_any_pose() {
        let template = template();
        let left = HandModel::new(template.clone(), Side::Left, HandShape::CANONICAL).unwrap();
        let right = HandModel::new(template, Side::Right, HandShape::CANONICAL).unwrap();
        let pose = HandParams {
            pose: HandPose::pinch(),
            ..HandParams::default()
        };
        let (l, r) = (left.pose(&pose).vertices(), right.pose(&pose).vertices());
        for (pl, pr) in l.iter().zip(&r) {
            assert!(pl.distance(Side::Left.mirror_point(*pr)) < 1e-12);
        }
        // Both stay outward-wound: a closed mesh's signed volume keeps its sign after mirroring.
        let volume = |model: &HandModel, vertices: &[DVec3]| -> f64 {
            model
                .triangles()
                .iter()
                .map(|&[a, b, c]| {
                    let (a, b, c) = (
                        vertices[a as usize],
                        vertices[b as usize],
                        vertices[c as usize],
                    );
                    a.dot(b.cross(c)) / 6.0
                })
                .sum()
        };
        let (vl, vr) = (volume(&left, &l), volume(&right, &r));
        assert!(vl > 0.0 && (vl - vr).abs() < 1e-12 * vr.abs().max(1.0));
    }

    #[test]
    fn shape_scales_the_hand_without_changing_its_topology() {
        let template = template();
        let canonical =
            HandModel::new(template.clone(), Side::Right, HandShape::CANONICAL).unwrap();
        let big = HandModel::new(
            template,
            Side::Right,
            HandShape::new(1.2, 1.0, 1.0, 1.0).unwrap(),
        )
        .unwrap();
        assert_eq!(canonical.vertex_count(), big.vertex_count());
        assert_eq!(canonical.triangles(), big.triangles());
        for (a, b) in canonical.rest_vertices().iter().zip(big.rest_vertices()) {
            assert!((*a * 1.2).distance(*b) < 1e-12);
        }
    }

    #[test]
    fn a_fist_keeps_the_mesh_free_of_nan_and_near_its_bones() {
        let [_, right] = HandModel::procedural_pair().unwrap();
        let posed = right.pose(&HandParams {
            pose: HandPose::fist(),
            ..HandParams::default()
        });
        let vertices = posed.vertices();
        assert!(vertices.iter().all(|v| v.is_finite()));
        // Skinning must not fling vertices away: every vertex stays within 4 cm of some joint.
        let joints = posed.skeleton().joint_positions();
        for v in &vertices {
            let nearest = joints
                .iter()
                .map(|j| j.distance(*v))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 0.04,
                "vertex {v:?} is {nearest} m from every joint"
            );
        }
    }
}
