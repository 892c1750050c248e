//! Objects the hands interact with: procedural shapes and loaded meshes, with exact
//! nearest-point and signed-distance queries in the object's frame.
//!
//! Fitting (touch and collision terms), the synthetic capture and the metrics (contact
//! within 5 mm, penetration deeper than 5 mm) all go through [`SurfaceQuery`], so they agree
//! on what "touching" means.

mod body;
pub mod load;
mod query;
pub mod shapes;
mod surface;

pub use body::{DEFAULT_OBJECT_RADIUS_M, Object, ObjectError, ROUND_SEGMENTS};
pub use load::{LoadError, LoadOptions, load_mesh};
pub use query::{
    SurfaceFeature, SurfaceProjection, SurfaceQuery, TrianglePoint, closest_point_on_triangle,
};
pub use surface::Surface;
