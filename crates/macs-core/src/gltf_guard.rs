//! What the `gltf` crate's validation assumes about a document without checking it: every
//! reader of glTF files runs this on the parsed JSON before validating it.

use gltf::json::Root;
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

/// Why `root` would panic the `gltf` crate's validation, if it would: a primitive whose
/// POSITION names an accessor the file does not have. The validation indexes the accessor
/// list with it unchecked (found by the `gltf` fuzz target).
pub(crate) fn missing_position_accessor(root: &Root) -> Option<String> {
    let accessors = root.accessors.len();
    let positions = Checked::Valid(Semantic::Positions);
    root.meshes.iter().enumerate().find_map(|(m, mesh)| {
        mesh.primitives
            .iter()
            .enumerate()
            .find_map(|(p, primitive)| {
                let index = primitive.attributes.get(&positions)?.value();
                (index >= accessors).then(|| {
                    format!(
                        "mesh {m} primitive {p}: POSITION is accessor {index}, but the file has \
                     {accessors} accessors"
                    )
                })
            })
    })
}
