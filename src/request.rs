//! [`Request`]: everything that determines one synthesized clip.

use std::path::PathBuf;

use macs_core::action::Action;
use macs_core::glam::DVec3;
use macs_core::mesh::TriMesh;
use macs_core::nets::MotionRequest;
use macs_core::object::{DEFAULT_OBJECT_RADIUS_M, LoadOptions, Object, load_mesh};
use serde::{Deserialize, Serialize};

use crate::error::PipelineError;
use crate::path_checks::check_drawn_path;
use crate::pipeline::{TRUSTED_MASS_KG, check_mass};
use crate::weights::TRAINED_MASS_KG;

/// What to synthesize. The same request gives the same [`Motion`](crate::Motion), bit for bit,
/// on the same machine and backend (all but its wall-clock `timings`). A mesh file is read when
/// the request is synthesized: the same path with other contents is another object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// Object mass in kilograms: finite and positive. TrajDiff and HandDiff were trained on
    /// 0.05–5.5 kg and the motion is checked up to 10 kg; outside 0.05–10 kg it is an untested
    /// extrapolation (see [`Motion::warnings`](crate::Motion::warnings)).
    pub mass_kg: f64,
    /// What the hands do with the object.
    pub action: Action,
    /// Seed of every random draw of the cascade.
    pub seed: u64,
    /// The object in the hands.
    pub object: ObjectShape,
    /// A drawn path (metres, world frame, any number of points ≥ 2) that the object should
    /// follow with the timing its mass implies, instead of a synthesized trajectory.
    pub trajectory: Option<Vec<[f64; 3]>>,
    /// How to sample the diffusion models.
    pub sampler: SamplerChoice,
}

impl Request {
    /// A request for `mass_kg` and `action` on the default sphere, seed 0, fast sampler.
    pub fn new(mass_kg: f64, action: Action) -> Self {
        Self {
            mass_kg,
            action,
            seed: 0,
            object: ObjectShape::Sphere,
            trajectory: None,
            sampler: SamplerChoice::Fast,
        }
    }

    /// Every check a synthesis makes of this request before its networks run: the mass
    /// ([`check_mass`]), the object (built, so a mesh file is read and checked), and a drawn
    /// path's points and reach. Returns the object and the warnings the motion will carry
    /// (a mass or a path beyond what was checked to work). A batch front end calls it once
    /// before it creates any folder or file.
    ///
    /// # Errors
    ///
    /// [`PipelineError::InvalidMass`], [`PipelineError::MassOutOfRange`], the object's errors
    /// ([`PipelineError::Object`], [`PipelineError::Mesh`], [`PipelineError::UnusableMesh`]),
    /// and [`PipelineError::InvalidTrajectory`].
    pub fn check(&self) -> Result<(Object, Vec<String>), PipelineError> {
        let (object, mut warnings) = self.checked_object()?;
        if let Some(path) = &self.trajectory {
            warnings.extend(check_drawn_path(path)?);
        }
        Ok((object, warnings))
    }

    /// [`Request::check`] without the drawn path, for [`Pipeline::complete`], which takes the
    /// object's poses from elsewhere.
    ///
    /// [`Pipeline::complete`]: crate::Pipeline::complete
    pub(crate) fn checked_object(&self) -> Result<(Object, Vec<String>), PipelineError> {
        let mut warnings = Vec::new();
        let mass_kg = self.mass_kg;
        check_mass(mass_kg)?;
        if !TRUSTED_MASS_KG.contains(&mass_kg) {
            warnings.push(format!(
                "{mass_kg} kg is outside {}–{} kg, where the motion is checked to follow the mass (the networks were trained on {}–{} kg): it is an untested extrapolation",
                TRUSTED_MASS_KG.start(),
                TRUSTED_MASS_KG.end(),
                TRAINED_MASS_KG.start(),
                TRAINED_MASS_KG.end()
            ));
        }
        Ok((self.object.build(mass_kg)?, warnings))
    }

    /// What the networks are conditioned on: the mass and the action.
    pub fn condition(&self) -> MotionRequest {
        MotionRequest {
            mass_kg: self.mass_kg,
            action: Some(self.action),
        }
    }
}

/// The objects a request can name. The built-in shapes are sized like the capture's 0.1 m
/// sphere (about a hand span across), so the networks' grasps fit them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectShape {
    /// The capture's object: a sphere of radius 0.1 m.
    Sphere,
    /// A cube of edge 0.16 m.
    Box,
    /// A cone of base radius 0.08 m and height 0.2 m.
    Cone,
    /// A cylinder of radius 0.07 m and height 0.2 m.
    Cylinder,
    /// A closed triangle mesh from an OBJ or glTF/GLB file, in metres, used as it is.
    Mesh(PathBuf),
}

impl ObjectShape {
    /// The shape a user names: `sphere`, `box` (or `cube`), `cone`, `cylinder` (any case), or
    /// else the path of an existing mesh file (read later, by [`ObjectShape::build`]).
    ///
    /// # Errors
    ///
    /// [`PipelineError::UnknownObject`] for a name that is neither a shape nor a file.
    pub fn named(name: &str) -> Result<Self, PipelineError> {
        Ok(match name.trim().to_ascii_lowercase().as_str() {
            "sphere" => ObjectShape::Sphere,
            "box" | "cube" => ObjectShape::Box,
            "cone" => ObjectShape::Cone,
            "cylinder" => ObjectShape::Cylinder,
            _ => {
                let path = PathBuf::from(name.trim());
                if !path.is_file() {
                    return Err(PipelineError::UnknownObject {
                        name: name.to_owned(),
                    });
                }
                ObjectShape::Mesh(path)
            }
        })
    }

    /// The object this shape describes at `mass_kg`.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Object`] for an invalid mass, [`PipelineError::Mesh`] for a mesh file
    /// that cannot be read, [`PipelineError::UnusableMesh`] for one that is open, inside out
    /// or not sized for hands (usually another unit).
    pub fn build(&self, mass_kg: f64) -> Result<Object, PipelineError> {
        let built = match self {
            ObjectShape::Sphere => Object::sphere(DEFAULT_OBJECT_RADIUS_M, mass_kg),
            ObjectShape::Box => Object::cuboid(DVec3::splat(0.08), mass_kg),
            ObjectShape::Cone => Object::cone(0.08, 0.2, mass_kg),
            ObjectShape::Cylinder => Object::cylinder(0.07, 0.2, mass_kg),
            ObjectShape::Mesh(path) => {
                let mesh = load_mesh(path, &LoadOptions::default()).map_err(|source| {
                    PipelineError::Mesh {
                        path: path.clone(),
                        source,
                    }
                })?;
                check_closed(path, &mesh)?;
                let name = path
                    .file_stem()
                    .map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
                let object = Object::from_mesh(name, mesh, mass_kg)?;
                check_hand_sized(path, &object)?;
                return Ok(object);
            }
        };
        Ok(built?)
    }

    /// Whether this is the object the networks were trained on; every other shape gets the
    /// paper's temporal smoothing after the fit (unless it follows a drawn path).
    pub fn is_training_sphere(&self) -> bool {
        matches!(self, ObjectShape::Sphere)
    }
}

/// The radii (metres, centroid to farthest vertex) of objects two hands can hold: from a
/// marble to an armful. A mesh outside them is usually in other units (millimetres).
const HOLDABLE_RADIUS_M: std::ops::RangeInclusive<f64> = 0.01..=1.0;

fn unusable(path: &std::path::Path, reason: String) -> PipelineError {
    PipelineError::UnusableMesh {
        path: path.to_path_buf(),
        reason,
    }
}

/// Refuses a user's mesh that the fit cannot work with: signed distances (inside or outside
/// the object) need a closed, manifold, consistently wound surface. Degenerate triangles are
/// tolerated (the queries skip them).
fn check_closed(path: &std::path::Path, mesh: &TriMesh) -> Result<(), PipelineError> {
    let topology = mesh.topology();
    if topology.boundary_edges > 0 {
        return Err(unusable(
            path,
            format!(
                "it is open ({} edges border a hole); the fit needs a closed surface",
                topology.boundary_edges
            ),
        ));
    }
    if topology.non_manifold_edges > 0 || topology.non_manifold_vertices > 0 {
        return Err(unusable(
            path,
            format!(
                "it is not manifold ({} edges shared by more than two triangles, {} pinched vertices)",
                topology.non_manifold_edges, topology.non_manifold_vertices
            ),
        ));
    }
    if topology.inconsistent_orientation_edges > 0 {
        return Err(unusable(
            path,
            format!(
                "its triangles are not consistently wound ({} edges), so inside and outside are undefined",
                topology.inconsistent_orientation_edges
            ),
        ));
    }
    if mesh.signed_volume() <= 0.0 {
        return Err(unusable(
            path,
            "it is inside out (its triangles wind clockwise seen from outside)".into(),
        ));
    }
    Ok(())
}

/// Refuses an object no pair of hands can hold ([`HOLDABLE_RADIUS_M`]).
fn check_hand_sized(path: &std::path::Path, object: &Object) -> Result<(), PipelineError> {
    let radius_m = object.size_m();
    if HOLDABLE_RADIUS_M.contains(&radius_m) {
        return Ok(());
    }
    Err(unusable(
        path,
        format!(
            "it is {:.3} m from its centre to its farthest point; hands hold {}–{} m (is it in metres?)",
            radius_m,
            HOLDABLE_RADIUS_M.start(),
            HOLDABLE_RADIUS_M.end()
        ),
    ))
}

/// How the two diffusion models are sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplerChoice {
    /// All T ancestral steps (the paper's; 300 for trajectories, 150 for hands).
    Ddpm,
    /// The strided DDIM sampler with its default number of steps: for interactive use.
    #[default]
    Fast,
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_request_is_checked_as_a_synthesis_would_check_it_without_the_networks() {
        let mut request = Request::new(20.0, Action::Lift);
        let (object, warnings) = request.check().unwrap();
        assert_eq!(object.mass_kg(), 20.0);
        assert!(
            warnings[0].contains("untested extrapolation"),
            "{warnings:?}"
        );
        request.trajectory = Some(vec![[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
        let error = request.check().unwrap_err();
        assert!(
            matches!(error, PipelineError::InvalidTrajectory { .. }),
            "{error}"
        );
        // The drawn path is not the object's: completing given poses checks the rest alone.
        assert!(request.checked_object().is_ok());
        request.mass_kg = 0.0;
        let error = request.check().unwrap_err();
        assert!(
            matches!(error, PipelineError::InvalidMass { .. }),
            "{error}"
        );
    }

    #[test]
    fn shapes_are_named_in_any_case_and_files_must_exist() {
        assert_eq!(ObjectShape::named(" Sphere ").unwrap(), ObjectShape::Sphere);
        assert_eq!(ObjectShape::named("cube").unwrap(), ObjectShape::Box);
        assert_eq!(ObjectShape::named("CONE").unwrap(), ObjectShape::Cone);
        assert_eq!(
            ObjectShape::named("cylinder").unwrap(),
            ObjectShape::Cylinder
        );
        let dir = tempfile::tempdir().unwrap();
        let mesh = dir.path().join("cup.obj");
        std::fs::write(&mesh, "v 0 0 0\n").unwrap();
        let named = ObjectShape::named(mesh.to_str().unwrap()).unwrap();
        assert_eq!(named, ObjectShape::Mesh(mesh));
        let missing = ObjectShape::named("teapot").unwrap_err().to_string();
        assert!(missing.contains("teapot: not sphere"), "{missing}");
    }
}
