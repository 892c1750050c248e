//! An object the hands manipulate: a named surface with a mass.

use crate::bvh::Aabb;
use glam::{DVec3, DVec4};

use super::query::{SurfaceProjection, SurfaceQuery};
use super::shapes::{self, DEFAULT_SPHERE_SUBDIVISIONS, ShapeError};
use super::surface::Surface;
use crate::mesh::TriMesh;

/// Radius of the default object: the paper's weighted spheres are about this size.
pub const DEFAULT_OBJECT_RADIUS_M: f64 = 0.1;

/// Segments around the procedural cylinder and cone: at 64 the polygon stays within
/// `r · (1 − cos(π/64))` ≈ 0.12 % of the radius of the true circle.
pub const ROUND_SEGMENTS: u32 = 64;

/// Why an object could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ObjectError {
    /// The mass is zero, negative, NaN or infinite.
    #[error("mass must be finite and positive, got {mass_kg} kg")]
    InvalidMass {
        /// The rejected mass.
        mass_kg: f64,
    },
    /// The procedural shape's dimensions were rejected.
    #[error(transparent)]
    Shape(#[from] ShapeError),
}

/// A rigid object: its surface in its own frame (origin at the centre of mass for the
/// procedural shapes) and its mass, the quantity MACS conditions motion on.
#[derive(Debug, Clone)]
pub struct Object {
    name: String,
    surface: Surface,
    mass_kg: f64,
    /// Cached: fitting asks for both at every iteration.
    centroid_m: DVec3,
    size_m: f64,
    bounds_m: Aabb,
}

impl Object {
    /// A sphere of `radius_m` (icosphere, [`DEFAULT_SPHERE_SUBDIVISIONS`] levels); with
    /// [`DEFAULT_OBJECT_RADIUS_M`] this is the default object.
    ///
    /// # Example
    /// ```
    /// use macs_core::object::{DEFAULT_OBJECT_RADIUS_M, Object};
    /// let ball = Object::sphere(DEFAULT_OBJECT_RADIUS_M, 0.5)?;
    /// assert!((ball.size_m() - 0.1).abs() < 1e-9);
    /// # Ok::<(), macs_core::object::ObjectError>(())
    /// ```
    pub fn sphere(radius_m: f64, mass_kg: f64) -> Result<Self, ObjectError> {
        let mesh = shapes::sphere(radius_m, DEFAULT_SPHERE_SUBDIVISIONS)?;
        Self::from_mesh("sphere", mesh, mass_kg)
    }

    /// A box with the given half extents.
    pub fn cuboid(half_extents_m: DVec3, mass_kg: f64) -> Result<Self, ObjectError> {
        Self::from_mesh("cuboid", shapes::cuboid(half_extents_m)?, mass_kg)
    }

    /// An upright cylinder ([`ROUND_SEGMENTS`]-sided prism) centred on the origin.
    pub fn cylinder(radius_m: f64, height_m: f64, mass_kg: f64) -> Result<Self, ObjectError> {
        let mesh = shapes::cylinder(radius_m, height_m, ROUND_SEGMENTS)?;
        Self::from_mesh("cylinder", mesh, mass_kg)
    }

    /// An upright cone ([`ROUND_SEGMENTS`]-sided pyramid) with its centroid at the origin.
    pub fn cone(radius_m: f64, height_m: f64, mass_kg: f64) -> Result<Self, ObjectError> {
        let mesh = shapes::cone(radius_m, height_m, ROUND_SEGMENTS)?;
        Self::from_mesh("cone", mesh, mass_kg)
    }

    /// An object from any mesh in metres, e.g. one from [`crate::object::load`].
    ///
    /// The mesh is used as given, in its own frame: recentre it first if the physics should
    /// rotate it about its centre of mass. Signed distances need a closed mesh wound outward:
    /// when the source is untrusted, check [`TriMesh::topology`] and a positive
    /// [`TriMesh::signed_volume`] (a mesh wound inside out passes the first and answers every
    /// inside-or-outside question the wrong way round; `macs::Request` checks both).
    pub fn from_mesh(
        name: impl Into<String>,
        mesh: TriMesh,
        mass_kg: f64,
    ) -> Result<Self, ObjectError> {
        check_mass(mass_kg)?;
        let centroid_m = centroid(&mesh);
        let size_m = mesh
            .positions()
            .iter()
            .map(|p| p.distance(centroid_m))
            .fold(0.0, f64::max);
        let bounds_m = mesh.bounds();
        Ok(Self {
            name: name.into(),
            surface: Surface::new(mesh),
            mass_kg,
            centroid_m,
            size_m,
            bounds_m,
        })
    }

    /// The object's name (the shape, or what the caller called it).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The queryable surface.
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    /// The mesh, in the object's frame.
    pub fn mesh(&self) -> &TriMesh {
        self.surface.mesh()
    }

    /// Mass in kilograms.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Changes the mass, rejecting values that are not finite and positive.
    pub fn set_mass_kg(&mut self, mass_kg: f64) -> Result<(), ObjectError> {
        check_mass(mass_kg)?;
        self.mass_kg = mass_kg;
        Ok(())
    }

    /// A radius-like size in metres: the radius of the smallest sphere about the centroid
    /// that holds every vertex (the radius for a sphere). The networks are conditioned on
    /// mass, and this lets a grasp scale to objects that are not spheres.
    pub fn size_m(&self) -> f64 {
        self.size_m
    }

    /// The centroid of the object's mesh (see [`Object::size_m`]): the centre of mass of the
    /// enclosed solid at uniform density when the mesh encloses a volume, else the centroid
    /// of its surface.
    pub fn centroid_m(&self) -> DVec3 {
        self.centroid_m
    }

    /// The axis-aligned box of the mesh in the object's frame: a point outside it cannot be
    /// inside the object, which spares most collision queries.
    pub fn bounds_m(&self) -> Aabb {
        self.bounds_m
    }
}

impl SurfaceQuery for Object {
    fn project_local_point(&self, point: DVec3) -> SurfaceProjection {
        self.surface.project_local_point(point)
    }
}

fn check_mass(mass_kg: f64) -> Result<(), ObjectError> {
    if mass_kg.is_finite() && mass_kg > 0.0 {
        Ok(())
    } else {
        Err(ObjectError::InvalidMass { mass_kg })
    }
}

/// Volume centroid from a fan of tetrahedra to the origin; falls back to the area centroid
/// when the signed volume is negligible (open or flat meshes).
fn centroid(mesh: &TriMesh) -> DVec3 {
    let mut volume = DVec4::ZERO;
    let mut area = DVec4::ZERO;
    for t in 0..mesh.triangles().len() {
        let [a, b, c] = mesh.triangle_corners(t);
        let v = a.dot(b.cross(c)) / 6.0;
        volume += ((a + b + c) / 4.0 * v).extend(v);
        let s = mesh.triangle_area(t);
        area += ((a + b + c) / 3.0 * s).extend(s);
    }
    let extent = mesh.bounds().size().max_element();
    if volume.w > 1e-9 * extent.powi(3) {
        volume.truncate() / volume.w
    } else if area.w > 0.0 {
        area.truncate() / area.w
    } else {
        mesh.bounds().center()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn default_sphere_has_radius_sized_size() {
        let ball = Object::sphere(DEFAULT_OBJECT_RADIUS_M, 0.3).unwrap();
        assert_eq!(ball.name(), "sphere");
        assert_eq!(ball.mass_kg(), 0.3);
        assert!(ball.centroid_m().length() < 1e-12);
        assert!((ball.size_m() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn other_shapes_have_bounding_sphere_sizes() {
        let h = DVec3::new(0.03, 0.04, 0.12);
        let cuboid = Object::cuboid(h, 1.0).unwrap();
        assert!((cuboid.size_m() - h.length()).abs() < 1e-12);
        let cylinder = Object::cylinder(0.03, 0.08, 1.0).unwrap();
        assert!((cylinder.size_m() - 0.05).abs() < 1e-12);
        let cone = Object::cone(0.03, 0.08, 1.0).unwrap();
        assert!((cone.size_m() - 0.06).abs() < 1e-12, "{}", cone.size_m());
    }

    #[test]
    fn mass_is_validated() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Object::sphere(0.1, bad),
                Err(ObjectError::InvalidMass { .. })
            ));
        }
        let mut ball = Object::sphere(0.1, 1.0).unwrap();
        assert!(ball.set_mass_kg(-2.0).is_err());
        assert_eq!(ball.mass_kg(), 1.0);
        ball.set_mass_kg(2.0).unwrap();
        assert_eq!(ball.mass_kg(), 2.0);
        assert!(matches!(
            Object::sphere(-0.1, 1.0),
            Err(ObjectError::Shape(ShapeError::InvalidDimension { .. }))
        ));
    }
}
