//! Object meshes from OBJ and glTF files.
//!
//! Only geometry is read: positions and triangles. Every loader merges all the meshes in the
//! file into one [`TriMesh`] (glTF node transforms applied), converts to metres with
//! [`LoadOptions::scale`], and by default welds vertices split at UV or normal seams, so the
//! result has the connectivity the signed-distance queries need.
//!
//! Files are untrusted input: every failure is a typed [`LoadError`], and the loaders check
//! what the parsing libraries would otherwise trust (index ranges, chunk lengths, accessor
//! bounds), so no input bytes can make them panic.

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::mesh::{MeshError, TriMesh};

/// How to turn a file's coordinates into an object mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadOptions {
    /// Metres per file unit: 1 for files in metres (glTF's convention), 0.01 for centimetres,
    /// 0.001 for millimetres. Must be finite and positive.
    pub scale: f64,
    /// Merge vertices at bit-identical positions ([`TriMesh::welded`]). On by default,
    /// because exporters split vertices at seams and a split mesh looks open to the queries.
    pub weld: bool,
    /// Most vertices and triangles the file may make, each, before welding: a few kilobytes
    /// of glTF can instance one mesh a million times. 2²⁴ by default (400 MB of positions),
    /// far beyond any object two hands hold.
    pub max_elements: usize,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            weld: true,
            max_elements: 1 << 24,
        }
    }
}

/// File formats the loaders read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ.
    Obj,
    /// glTF 2.0, JSON (`.gltf`) or binary (`.glb`).
    Gltf,
}

impl std::fmt::Display for MeshFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Obj => "OBJ",
            Self::Gltf => "glTF",
        })
    }
}

/// Why a mesh file could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The file name has no extension the loaders recognise.
    #[error("cannot tell the format of {} (expected .obj, .gltf or .glb)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The contents are not valid in the format.
    #[error("invalid {format} file: {message}")]
    Parse {
        /// The format being read.
        format: MeshFormat,
        /// What was wrong, as reported by the parser or found by our checks.
        message: String,
    },
    /// The file is valid but holds no triangles to make a mesh from.
    #[error("the {format} file contains no mesh")]
    NoMesh {
        /// The format read.
        format: MeshFormat,
    },
    /// The file's meshes are made only of points or lines, which have no surface.
    #[error("the {format} file has only non-triangle primitives ({modes})")]
    NonTriangles {
        /// The format read.
        format: MeshFormat,
        /// The primitive modes found, e.g. `"Lines, Points"`.
        modes: String,
    },
    /// A binary glTF is shorter than its header or chunk headers say.
    #[error("truncated GLB: {declared} bytes declared, {actual} present")]
    TruncatedGlb {
        /// Bytes the header or chunk header declares.
        declared: u64,
        /// Bytes actually present.
        actual: u64,
    },
    /// A buffer the glTF refers to cannot be found (or cannot be resolved because the glTF
    /// was loaded from bytes, without a directory to look in).
    #[error("glTF buffer {uri:?} is missing{}", path.as_ref().map(|p| format!(" (looked for {})", p.display())).unwrap_or_default())]
    MissingBuffer {
        /// The buffer's URI as written in the file (`"<BIN chunk>"` for a GLB's own chunk).
        uri: String,
        /// Where it was looked for, when there was a place to look.
        path: Option<PathBuf>,
    },
    /// The file uses a feature the loader does not support (e.g. sparse accessors).
    #[error("unsupported {format} feature: {feature}")]
    Unsupported {
        /// The format read.
        format: MeshFormat,
        /// The feature.
        feature: String,
    },
    /// The file makes more vertices or triangles than [`LoadOptions::max_elements`].
    #[error("the mesh makes more than {max} {what}, the most LoadOptions::max_elements allows")]
    TooLarge {
        /// `"vertices"` or `"triangles"`.
        what: &'static str,
        /// The limit.
        max: usize,
    },
    /// [`LoadOptions::scale`] is not finite and positive.
    #[error("scale must be finite and positive, got {scale}")]
    InvalidScale {
        /// The rejected scale.
        scale: f64,
    },
    /// The geometry read failed mesh validation (empty, NaN vertex, index out of range).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// Loads an OBJ, glTF or GLB file, chosen by its extension.
///
/// # Example
/// ```no_run
/// use macs_core::object::load::{LoadOptions, load_mesh};
/// let mug = load_mesh("mug.glb", &LoadOptions::default())?;
/// # Ok::<(), macs_core::object::load::LoadError>(())
/// ```
pub fn load_mesh(path: impl AsRef<Path>, options: &LoadOptions) -> Result<TriMesh, LoadError> {
    let path = path.as_ref();
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("obj") => load_obj(path, options),
        Some("gltf" | "glb") => load_gltf(path, options),
        _ => Err(LoadError::UnknownFormat {
            path: path.to_owned(),
        }),
    }
}

/// Loads every model of an OBJ file as one mesh; polygons are triangulated as fans.
pub fn load_obj(path: impl AsRef<Path>, options: &LoadOptions) -> Result<TriMesh, LoadError> {
    let path = path.as_ref();
    load_obj_bytes(&read_file(path)?, options)
}

/// [`load_obj`] from the file's contents. Material libraries are never opened.
pub fn load_obj_bytes(bytes: &[u8], options: &LoadOptions) -> Result<TriMesh, LoadError> {
    check_scale(options)?;
    let (positions, triangles) = obj_file::read(bytes)?;
    finish(positions, triangles, options)
}

/// Loads every triangle primitive reachable from the glTF's default scene (or, without
/// scenes, every mesh), with node transforms applied. External buffers are looked up next to
/// the file.
pub fn load_gltf(path: impl AsRef<Path>, options: &LoadOptions) -> Result<TriMesh, LoadError> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    check_scale(options)?;
    let (positions, triangles) = gltf_file::read(&bytes, path.parent(), options.max_elements)?;
    finish(positions, triangles, options)
}

/// [`load_gltf`] from the contents of a `.gltf` or `.glb`. Buffers must be embedded (data
/// URIs or the GLB chunk); an external one gives [`LoadError::MissingBuffer`].
pub fn load_gltf_bytes(bytes: &[u8], options: &LoadOptions) -> Result<TriMesh, LoadError> {
    check_scale(options)?;
    let (positions, triangles) = gltf_file::read(bytes, None, options.max_elements)?;
    finish(positions, triangles, options)
}

fn read_file(path: &Path) -> Result<Vec<u8>, LoadError> {
    std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_owned(),
        source,
    })
}

fn check_scale(options: &LoadOptions) -> Result<(), LoadError> {
    if options.scale.is_finite() && options.scale > 0.0 {
        Ok(())
    } else {
        Err(LoadError::InvalidScale {
            scale: options.scale,
        })
    }
}

fn check_size(vertices: usize, triangles: usize, max: usize) -> Result<(), LoadError> {
    for (what, count) in [("vertices", vertices), ("triangles", triangles)] {
        if count > max {
            return Err(LoadError::TooLarge { what, max });
        }
    }
    Ok(())
}

/// Scales, validates and optionally welds the geometry a reader produced.
fn finish(
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    options: &LoadOptions,
) -> Result<TriMesh, LoadError> {
    check_size(positions.len(), triangles.len(), options.max_elements)?;
    let positions = positions.into_iter().map(|p| p * options.scale).collect();
    let mesh = TriMesh::new(positions, triangles)?;
    Ok(if options.weld { mesh.welded() } else { mesh })
}

mod obj_file {
    //! OBJ geometry through tobj, behind a sanitising pass.
    //!
    //! tobj trusts face indices in ways that can overflow (`f -9223372036854775808`), and it
    //! would follow `mtllib` lines to other files. So before tobj sees the text we keep only
    //! vertex and face lines, resolve every face index (relative ones included) against the
    //! vertex count ourselves, reporting bad ones as [`MeshError::IndexOutOfRange`], and
    //! strip texture and normal indices, which a collision mesh does not use. tobj then
    //! parses the numbers and triangulates the polygons.

    use std::fmt::Write as _;

    use glam::DVec3;

    use super::{LoadError, MeshFormat};
    use crate::mesh::MeshError;

    fn parse_error(line: usize, message: &str) -> LoadError {
        LoadError::Parse {
            format: MeshFormat::Obj,
            message: format!("line {line}: {message}"),
        }
    }

    /// Positions and triangles of every model in the file, in file units.
    pub(super) fn read(bytes: &[u8]) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), LoadError> {
        let text = String::from_utf8_lossy(bytes);
        let (clean, vertex_count) = sanitise(&text)?;
        #[allow(
            clippy::needless_update,
            reason = "tobj's optional `merging` and `reordering` features add fields"
        )]
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
            ..Default::default()
        };
        let (models, _materials) = tobj::load_obj_buf(&mut clean.as_bytes(), &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        })
        .map_err(|e| LoadError::Parse {
            format: MeshFormat::Obj,
            message: e.to_string(),
        })?;
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for model in &models {
            let base = positions.len() as u32;
            let mesh = &model.mesh;
            positions.extend(
                mesh.positions
                    .chunks_exact(3)
                    .map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))),
            );
            triangles.extend(
                mesh.indices
                    .chunks_exact(3)
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
        }
        if triangles.is_empty() {
            return Err(if vertex_count == 0 {
                LoadError::NoMesh {
                    format: MeshFormat::Obj,
                }
            } else {
                MeshError::Empty {
                    vertices: vertex_count,
                    triangles: 0,
                }
                .into()
            });
        }
        Ok((positions, triangles))
    }

    /// The vertex and face lines of `text`, faces rewritten with absolute position indices,
    /// and the number of vertices.
    fn sanitise(text: &str) -> Result<(String, usize), LoadError> {
        let vertex_count = text
            .lines()
            .filter(|l| l.split_whitespace().next() == Some("v"))
            .count();
        let mut out = String::with_capacity(text.len());
        let mut seen_vertices = 0usize;
        let mut face = 0usize;
        for (number, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace();
            match words.next() {
                Some("v") => {
                    // tobj reads a word that is not a number as nothing, shifting every later
                    // vertex; refuse it here, where the line number is known.
                    let coordinates: Vec<&str> = words.collect();
                    if coordinates.len() < 3
                        || coordinates.iter().any(|c| c.parse::<f64>().is_err())
                    {
                        return Err(parse_error(number + 1, "a vertex needs three numbers"));
                    }
                    seen_vertices += 1;
                    out.push_str(line.trim());
                    out.push('\n');
                }
                Some("f") => {
                    let mut indices = Vec::new();
                    for word in words {
                        let position = word.split('/').next().unwrap_or_default();
                        let index: i64 = position
                            .parse()
                            .map_err(|_| parse_error(number + 1, "bad face index"))?;
                        if index == 0 {
                            // Counted back from the vertices seen so far, 0 would name the
                            // next vertex line: a 0-based exporter's mesh, silently rewired.
                            return Err(parse_error(
                                number + 1,
                                "face index 0 (OBJ numbers vertices from 1)",
                            ));
                        }
                        indices.push(resolve(index, seen_vertices, vertex_count).ok_or(
                            MeshError::IndexOutOfRange {
                                triangle: face,
                                vertex: u32::try_from(index.unsigned_abs()).unwrap_or(u32::MAX),
                                vertex_count,
                            },
                        )?);
                    }
                    // Points and lines have no surface.
                    if indices.len() >= 3 {
                        out.push('f');
                        for i in indices {
                            let _ = write!(out, " {}", i + 1);
                        }
                        out.push('\n');
                        face += 1;
                    }
                }
                _ => {}
            }
        }
        Ok((out, vertex_count))
    }

    /// A 0-based vertex index for an OBJ index: 1-based from the start of the file, or
    /// negative counting back from the last vertex defined so far.
    fn resolve(index: i64, seen_vertices: usize, vertex_count: usize) -> Option<usize> {
        let resolved = if index > 0 {
            usize::try_from(index - 1).ok()?
        } else {
            seen_vertices.checked_sub(usize::try_from(index.checked_neg()?).ok()?)?
        };
        (resolved < vertex_count && resolved <= u32::MAX as usize).then_some(resolved)
    }
}

mod gltf_file {
    //! glTF geometry: the document is parsed and validated by the `gltf` crate, but the
    //! bytes are read here, with checked ranges.
    //!
    //! The `gltf` crate's own readers assume a well-formed file in places (an accessor count
    //! of zero underflows, a mismatched element size trips an assertion, a GLB header
    //! shorter than 12 bytes underflows, a relative URI that is not UTF-8 after
    //! percent-decoding is unwrapped), so those steps are done by hand.

    use std::path::{Path, PathBuf};

    use glam::{DMat4, DVec3};
    use gltf::accessor::{DataType, Dimensions};
    use gltf::buffer::Source;
    use gltf::mesh::{Mode, Semantic};
    use gltf::{Accessor, Document, Gltf};

    use super::{LoadError, MeshFormat, check_size};
    use crate::gltf_guard::missing_position_accessor;

    fn parse_error(message: impl Into<String>) -> LoadError {
        LoadError::Parse {
            format: MeshFormat::Gltf,
            message: message.into(),
        }
    }

    /// Positions (transformed into the scene's frame) and triangles of every triangle
    /// primitive, in file units.
    pub(super) fn read(
        bytes: &[u8],
        base: Option<&Path>,
        max_elements: usize,
    ) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), LoadError> {
        check_glb_framing(bytes)?;
        check_position_accessors(bytes)?;
        let gltf = Gltf::from_slice(bytes).map_err(|e| map_gltf_error(e, bytes.len()))?;
        let Gltf { document, blob } = gltf;
        // Compressed geometry would otherwise read as all-zero positions.
        if let Some(extension) = document.extensions_required().find(|e| {
            matches!(
                *e,
                "KHR_draco_mesh_compression" | "EXT_meshopt_compression" | "KHR_mesh_quantization"
            )
        }) {
            return Err(LoadError::Unsupported {
                format: MeshFormat::Gltf,
                feature: format!("required extension {extension}"),
            });
        }
        let buffers = load_buffers(&document, base, blob)?;
        let mut out = Geometry::default();
        for (mesh, transform) in placed_meshes(&document) {
            for primitive in mesh.primitives() {
                out.add_primitive(&primitive, transform, &buffers)?;
                // Per primitive, so that memory stops growing at the limit.
                check_size(out.positions.len(), out.triangles.len(), max_elements)?;
            }
        }
        if out.triangles.is_empty() {
            return Err(if !out.skipped_modes.is_empty() {
                LoadError::NonTriangles {
                    format: MeshFormat::Gltf,
                    modes: out.skipped_modes.join(", "),
                }
            } else if document.meshes().len() == 0 {
                LoadError::NoMesh {
                    format: MeshFormat::Gltf,
                }
            } else {
                crate::mesh::MeshError::Empty {
                    vertices: out.positions.len(),
                    triangles: 0,
                }
                .into()
            });
        }
        Ok((out.positions, out.triangles))
    }

    /// Refuses what would panic the `gltf` crate's validation, on the unvalidated document.
    fn check_position_accessors(bytes: &[u8]) -> Result<(), LoadError> {
        let Ok(unchecked) = Gltf::from_slice_without_validation(bytes) else {
            return Ok(()); // the validating parse reports why
        };
        match missing_position_accessor(unchecked.document.as_json()) {
            Some(reason) => Err(parse_error(reason)),
            None => Ok(()),
        }
    }

    /// Checks the GLB header and JSON chunk header against the byte count, which the `gltf`
    /// crate would subtract without checking.
    fn check_glb_framing(bytes: &[u8]) -> Result<(), LoadError> {
        if !bytes.starts_with(b"glTF") {
            return Ok(());
        }
        let word = |at: usize| {
            bytes
                .get(at..at + 4)
                .and_then(|b| b.try_into().ok())
                .map(u32::from_le_bytes)
        };
        let actual = bytes.len() as u64;
        let truncated = |declared: u64| LoadError::TruncatedGlb { declared, actual };
        // Header (12 bytes) and the JSON chunk's header (8 bytes) must be present.
        let Some(declared) = word(8) else {
            return Err(truncated(20));
        };
        let declared = u64::from(declared);
        if declared < 20 {
            return Err(parse_error(format!(
                "GLB declares {declared} bytes, less than its headers"
            )));
        }
        if declared > actual {
            return Err(truncated(declared));
        }
        let json_length = word(12).map(u64::from).ok_or_else(|| truncated(20))?;
        if 20 + json_length > declared {
            return Err(truncated(20 + json_length));
        }
        Ok(())
    }

    fn map_gltf_error(error: gltf::Error, actual: usize) -> LoadError {
        match error {
            gltf::Error::Binary(gltf::binary::Error::ChunkLength {
                length,
                length_read,
                ..
            }) => LoadError::TruncatedGlb {
                declared: u64::from(length),
                actual: length_read as u64,
            },
            gltf::Error::Binary(gltf::binary::Error::Length {
                length,
                length_read,
            }) => LoadError::TruncatedGlb {
                declared: u64::from(length),
                actual: length_read as u64,
            },
            gltf::Error::Binary(gltf::binary::Error::Io(_)) => LoadError::TruncatedGlb {
                declared: actual as u64 + 1,
                actual: actual as u64,
            },
            other => parse_error(other.to_string()),
        }
    }

    /// The data of every buffer, from the GLB chunk, a data URI, or a file next to `base`.
    fn load_buffers(
        document: &Document,
        base: Option<&Path>,
        mut blob: Option<Vec<u8>>,
    ) -> Result<Vec<Vec<u8>>, LoadError> {
        let mut buffers = Vec::new();
        for buffer in document.buffers() {
            let data = match buffer.source() {
                Source::Bin => blob.take().ok_or(LoadError::MissingBuffer {
                    uri: "<BIN chunk>".into(),
                    path: None,
                })?,
                Source::Uri(uri) if uri.starts_with("data:") => {
                    gltf::buffer::Data::from_source(buffer.source(), None)
                        .map_err(|e| parse_error(format!("buffer {}: {e}", buffer.index())))?
                        .0
                }
                Source::Uri(uri) => read_external(uri, base)?,
            };
            if data.len() < buffer.length() {
                return Err(match buffer.source() {
                    Source::Bin => LoadError::TruncatedGlb {
                        declared: buffer.length() as u64,
                        actual: data.len() as u64,
                    },
                    Source::Uri(_) => parse_error(format!(
                        "buffer {} has {} bytes, {} declared",
                        buffer.index(),
                        data.len(),
                        buffer.length()
                    )),
                });
            }
            buffers.push(data);
        }
        Ok(buffers)
    }

    fn read_external(uri: &str, base: Option<&Path>) -> Result<Vec<u8>, LoadError> {
        let relative = if let Some(rest) = uri.strip_prefix("file://") {
            rest
        } else if let Some(rest) = uri.strip_prefix("file:") {
            rest
        } else if uri.contains(':') {
            return Err(LoadError::Unsupported {
                format: MeshFormat::Gltf,
                feature: format!("buffer URI scheme in {uri:?}"),
            });
        } else {
            uri
        };
        let Some(base) = base else {
            return Err(LoadError::MissingBuffer {
                uri: uri.into(),
                path: None,
            });
        };
        let decoded = percent_decode(relative)
            .ok_or_else(|| parse_error(format!("malformed buffer URI {uri:?}")))?;
        let path: PathBuf = base.join(decoded);
        std::fs::read(&path).map_err(|_| LoadError::MissingBuffer {
            uri: uri.into(),
            path: Some(path),
        })
    }

    /// Decodes `%XX` escapes; `None` when an escape is malformed or the result is not UTF-8.
    fn percent_decode(text: &str) -> Option<String> {
        let bytes = text.as_bytes();
        let mut out = Vec::with_capacity(bytes.len());
        let mut i = 0;
        while i < bytes.len() {
            if bytes[i] == b'%' {
                let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
                out.push(u8::from_str_radix(hex, 16).ok()?);
                i += 3;
            } else {
                out.push(bytes[i]);
                i += 1;
            }
        }
        String::from_utf8(out).ok()
    }

    /// Every mesh instance in the default scene (or the first scene) with its world
    /// transform; every mesh untransformed when no scene places any.
    fn placed_meshes(document: &Document) -> Vec<(gltf::Mesh<'_>, DMat4)> {
        let mut placed = Vec::new();
        if let Some(scene) = document
            .default_scene()
            .or_else(|| document.scenes().next())
        {
            // Each node once: a valid glTF is a forest, and this keeps a malformed file
            // with a cycle from looping.
            let mut visited = vec![false; document.nodes().len()];
            let mut stack: Vec<_> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
            while let Some((node, parent)) = stack.pop() {
                if std::mem::replace(&mut visited[node.index()], true) {
                    continue;
                }
                let local = node.transform().matrix().map(|c| c.map(f64::from));
                let world = parent * DMat4::from_cols_array_2d(&local);
                if let Some(mesh) = node.mesh() {
                    placed.push((mesh, world));
                }
                stack.extend(node.children().map(|c| (c, world)));
            }
        }
        if placed.is_empty() {
            placed = document.meshes().map(|m| (m, DMat4::IDENTITY)).collect();
        }
        placed
    }

    /// The merged geometry, plus the modes of primitives skipped for having no surface.
    #[derive(Default)]
    struct Geometry {
        positions: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        skipped_modes: Vec<String>,
    }

    impl Geometry {
        fn add_primitive(
            &mut self,
            primitive: &gltf::Primitive<'_>,
            transform: DMat4,
            buffers: &[Vec<u8>],
        ) -> Result<(), LoadError> {
            let mode = primitive.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                let name = format!("{mode:?}");
                if !self.skipped_modes.contains(&name) {
                    self.skipped_modes.push(name);
                }
                return Ok(());
            }
            let positions = primitive
                .get(&Semantic::Positions)
                .ok_or_else(|| parse_error("a triangle primitive has no POSITION attribute"))?;
            let positions = read_positions(&positions, buffers)?;
            let indices = match primitive.indices() {
                Some(accessor) => read_indices(&accessor, buffers)?,
                None => (0..positions.len() as u32).collect(),
            };
            // Checked here, per primitive: once offset into the merged vertices, an index
            // past this primitive's own would land on the next primitive's.
            if let Some(&index) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(LoadError::Mesh(crate::mesh::MeshError::IndexOutOfRange {
                    triangle: self.triangles.len(),
                    vertex: index,
                    vertex_count: positions.len(),
                }));
            }
            let base = u32::try_from(self.positions.len())
                .map_err(|_| parse_error("more than 2^32 vertices"))?;
            // A mirroring transform turns counter-clockwise into clockwise (glTF spec 3.7.4).
            let mirrored = transform.determinant() < 0.0;
            for tri in assemble(mode, &indices) {
                let [a, b, c] = tri.map(|i| i.saturating_add(base));
                self.triangles
                    .push(if mirrored { [a, c, b] } else { [a, b, c] });
            }
            self.positions
                .extend(positions.into_iter().map(|p| transform.transform_point3(p)));
            Ok(())
        }
    }

    /// Triangles from a triangle list, strip or fan, keeping counter-clockwise winding.
    fn assemble(mode: Mode, indices: &[u32]) -> Vec<[u32; 3]> {
        match mode {
            Mode::TriangleStrip => (0..indices.len().saturating_sub(2))
                .map(|i| {
                    let (a, b, c) = (indices[i], indices[i + 1], indices[i + 2]);
                    // Every other strip triangle is wound backwards.
                    if i % 2 == 0 { [a, b, c] } else { [b, a, c] }
                })
                .collect(),
            Mode::TriangleFan => (1..indices.len().saturating_sub(1))
                .map(|i| [indices[0], indices[i], indices[i + 1]])
                .collect(),
            _ => indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
        }
    }

    /// The raw elements of an accessor, each `element_size` bytes, with every range checked.
    fn elements<'b>(
        accessor: &Accessor<'_>,
        buffers: &'b [Vec<u8>],
        element_size: usize,
    ) -> Result<Vec<&'b [u8]>, LoadError> {
        if accessor.sparse().is_some() {
            return Err(LoadError::Unsupported {
                format: MeshFormat::Gltf,
                feature: "sparse accessors".into(),
            });
        }
        let count = accessor.count();
        // Without sparse values such an accessor is all zeros by the spec: no surface, and a
        // count of millions in a few bytes of JSON. (The `gltf` crate's validation refuses one
        // today; this does not rely on it.)
        let Some(view) = accessor.view() else {
            return Err(parse_error(format!(
                "accessor {} has no buffer view, so all its elements are zero",
                accessor.index()
            )));
        };
        let out_of_range = || parse_error(format!("accessor {} is out of range", accessor.index()));
        let buffer = buffers
            .get(view.buffer().index())
            .ok_or_else(out_of_range)?;
        let end = view
            .offset()
            .checked_add(view.length())
            .ok_or_else(out_of_range)?;
        let data = buffer.get(view.offset()..end).ok_or_else(out_of_range)?;
        let stride = view.stride().unwrap_or(element_size);
        if stride < element_size {
            return Err(parse_error(format!(
                "accessor {}: stride {stride} is shorter than its {element_size}-byte elements",
                accessor.index()
            )));
        }
        (0..count)
            .map(|i| {
                let start = i
                    .checked_mul(stride)
                    .and_then(|s| s.checked_add(accessor.offset()))
                    .ok_or_else(out_of_range)?;
                let end = start.checked_add(element_size).ok_or_else(out_of_range)?;
                data.get(start..end).ok_or_else(out_of_range)
            })
            .collect()
    }

    fn read_positions(
        accessor: &Accessor<'_>,
        buffers: &[Vec<u8>],
    ) -> Result<Vec<DVec3>, LoadError> {
        if accessor.dimensions() != Dimensions::Vec3 || accessor.data_type() != DataType::F32 {
            return Err(parse_error(format!(
                "POSITION accessor {} must be VEC3 of FLOAT",
                accessor.index()
            )));
        }
        let float = |b: &[u8], k: usize| {
            b.get(4 * k..4 * k + 4)
                .and_then(|w| w.try_into().ok())
                .map_or(f64::NAN, |w| f64::from(f32::from_le_bytes(w)))
        };
        Ok(elements(accessor, buffers, 12)?
            .into_iter()
            .map(|b| DVec3::new(float(b, 0), float(b, 1), float(b, 2)))
            .collect())
    }

    fn read_indices(accessor: &Accessor<'_>, buffers: &[Vec<u8>]) -> Result<Vec<u32>, LoadError> {
        let size = match (accessor.dimensions(), accessor.data_type()) {
            (Dimensions::Scalar, DataType::U8) => 1,
            (Dimensions::Scalar, DataType::U16) => 2,
            (Dimensions::Scalar, DataType::U32) => 4,
            _ => {
                return Err(parse_error(format!(
                    "index accessor {} must be SCALAR of unsigned integers",
                    accessor.index()
                )));
            }
        };
        Ok(elements(accessor, buffers, size)?
            .into_iter()
            .map(|b| {
                b.iter()
                    .rev()
                    .fold(0u32, |acc, &byte| (acc << 8) | u32::from(byte))
            })
            .collect())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A unit cube (half extent 0.5) as an OBJ with quads, comments, texture and normal
    /// indices, a relative index, a material library that does not exist, and a line.
    const CUBE_OBJ: &str = "\
# cube
mtllib missing.mtl
o cube
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v -0.5 0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v -0.5 0.5 0.5
v 0.5 0.5 0.5
vt 0 0
vn 0 0 1
usemtl red
f 1/1/1 5/1/1 7/1/1 3/1/1
f 2/1/1 4/1/1 8/1/1 6/1/1
f 1 2 6 5
g top
f 3 7 8 4
f 1 3 4 2
f 5 6 8 -2
l 1 8
";

    fn options(scale: f64) -> LoadOptions {
        LoadOptions {
            scale,
            ..LoadOptions::default()
        }
    }

    #[test]
    fn obj_cube_loads_closed_with_scale() {
        let mesh = load_obj_bytes(CUBE_OBJ.as_bytes(), &LoadOptions::default()).unwrap();
        assert_eq!(mesh.triangles().len(), 12);
        assert_eq!(mesh.positions().len(), 8);
        assert!(
            mesh.topology().is_closed_manifold(),
            "{:?}",
            mesh.topology()
        );
        assert!((mesh.signed_volume() - 1.0).abs() < 1e-12);
        let cm = load_obj_bytes(CUBE_OBJ.as_bytes(), &options(0.01)).unwrap();
        assert!((cm.signed_volume() - 1e-6).abs() < 1e-15);
        assert!((cm.bounds().max - DVec3::splat(0.005)).length() < 1e-12);
    }

    #[test]
    fn obj_from_a_file_and_by_extension() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cube.OBJ");
        std::fs::write(&path, CUBE_OBJ).unwrap();
        assert_eq!(
            load_mesh(&path, &LoadOptions::default())
                .unwrap()
                .triangles()
                .len(),
            12
        );
        assert!(matches!(
            load_mesh(dir.path().join("nothing.obj"), &LoadOptions::default()),
            Err(LoadError::Io { .. })
        ));
        assert!(matches!(
            load_mesh(dir.path().join("cube.stl"), &LoadOptions::default()),
            Err(LoadError::UnknownFormat { .. })
        ));
    }

    #[test]
    fn malformed_obj_gives_typed_errors() {
        let load = |text: &str| load_obj_bytes(text.as_bytes(), &LoadOptions::default());
        assert!(matches!(load(""), Err(LoadError::NoMesh { .. })));
        assert!(matches!(load("# nothing\n"), Err(LoadError::NoMesh { .. })));
        assert!(matches!(
            load("v 0 0 0\nv 1 0 0\n"),
            Err(LoadError::Mesh(MeshError::Empty { .. }))
        ));
        assert!(matches!(
            load("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"),
            Err(LoadError::Mesh(MeshError::NonFiniteVertex { index: 1, .. }))
        ));
        assert!(matches!(
            load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
            Err(LoadError::Mesh(MeshError::IndexOutOfRange {
                vertex: 4,
                ..
            }))
        ));
        for bad in [
            "f 1 2 0",
            "f 1 2 -9223372036854775808",
            "f 1 2 -4",
            "f 1 2 99999999999999999999",
        ] {
            let text = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\n{bad}\n");
            assert!(
                matches!(
                    load(&text),
                    Err(LoadError::Mesh(_) | LoadError::Parse { .. })
                ),
                "{bad}"
            );
        }
        // Index 0 with a vertex defined after the face, which a relative reading would take.
        let zero = load("v 0 0 0\nv 1 0 0\nf 1 2 0\nv 0 1 0\n").unwrap_err();
        assert!(zero.to_string().contains("line 3: face index 0"), "{zero}");
        assert!(matches!(
            load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n"),
            Err(LoadError::Parse { .. })
        ));
        assert!(matches!(
            load("v 0 zero 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
            Err(LoadError::Parse { .. })
        ));
        assert!(matches!(
            load_obj_bytes(CUBE_OBJ.as_bytes(), &options(-1.0)),
            Err(LoadError::InvalidScale { .. })
        ));
    }

    fn base64(bytes: &[u8]) -> String {
        const ALPHABET: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for chunk in bytes.chunks(3) {
            let b = [
                chunk[0],
                *chunk.get(1).unwrap_or(&0),
                *chunk.get(2).unwrap_or(&0),
            ];
            let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
            for k in 0..4 {
                if k <= chunk.len() {
                    out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    /// Binary data of a unit cube: 8 VEC3 float positions then 36 u16 indices (168 bytes).
    fn cube_buffer() -> Vec<u8> {
        let cube = crate::object::shapes::cuboid(DVec3::splat(0.5)).unwrap();
        let mut bytes = Vec::new();
        for p in cube.positions() {
            for x in p.to_array() {
                bytes.extend((x as f32).to_le_bytes());
            }
        }
        for t in cube.triangles() {
            for &i in t {
                bytes.extend((i as u16).to_le_bytes());
            }
        }
        bytes
    }

    /// A glTF document for the cube buffer: one node (translated by (1, 2, 3), scaled by 2)
    /// holding one primitive of `mode`; `uri` is the buffer's URI (none for a GLB).
    fn cube_gltf(uri: Option<&str>, mode: u32) -> String {
        let uri = uri.map(|u| format!(r#","uri":"{u}""#)).unwrap_or_default();
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
            "nodes":[{{"children":[1],"translation":[1,2,3]}},{{"mesh":0,"scale":[2,2,2]}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"mode":{mode}}}]}}],
            "accessors":[
              {{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3",
                "min":[-0.5,-0.5,-0.5],"max":[0.5,0.5,0.5]}},
              {{"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}}],
            "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":96}},
                           {{"buffer":0,"byteOffset":96,"byteLength":72}}],
            "buffers":[{{"byteLength":168{uri}}}]}}"#
        )
    }

    fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
        let mut json = json.as_bytes().to_vec();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend(b"glTF");
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(&json);
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
        out
    }

    fn assert_placed_cube(mesh: &TriMesh, scale: f64) {
        assert_eq!(mesh.triangles().len(), 12);
        assert!(mesh.topology().is_closed_manifold());
        // Scaled by 2 about the origin, then moved to (1, 2, 3), then unit-converted.
        let centre = DVec3::new(1.0, 2.0, 3.0) * scale;
        assert!((mesh.bounds().center() - centre).length() < 1e-9);
        assert!((mesh.signed_volume() - 8.0 * scale.powi(3)).abs() < 1e-9 * scale.powi(3));
    }

    #[test]
    fn gltf_with_embedded_buffer_applies_node_transforms_and_scale() {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64(&cube_buffer())
        );
        let json = cube_gltf(Some(&uri), 4);
        assert_placed_cube(
            &load_gltf_bytes(json.as_bytes(), &LoadOptions::default()).unwrap(),
            1.0,
        );
        assert_placed_cube(
            &load_gltf_bytes(json.as_bytes(), &options(0.1)).unwrap(),
            0.1,
        );
    }

    #[test]
    fn glb_loads_and_every_truncation_is_a_typed_error() {
        let bytes = glb(&cube_gltf(None, 4), &cube_buffer());
        assert_placed_cube(
            &load_gltf_bytes(&bytes, &LoadOptions::default()).unwrap(),
            1.0,
        );
        for len in 0..bytes.len() {
            let result = load_gltf_bytes(&bytes[..len], &LoadOptions::default());
            assert!(result.is_err(), "prefix of {len} bytes loaded");
        }
        assert!(matches!(
            load_gltf_bytes(&bytes[..bytes.len() - 10], &LoadOptions::default()),
            Err(LoadError::TruncatedGlb { .. })
        ));
        assert!(matches!(
            load_gltf_bytes(&bytes[..6], &LoadOptions::default()),
            Err(LoadError::TruncatedGlb { .. })
        ));
        // A header claiming fewer bytes than the headers themselves.
        let mut tiny = bytes.clone();
        tiny[8..12].copy_from_slice(&4u32.to_le_bytes());
        assert!(load_gltf_bytes(&tiny, &LoadOptions::default()).is_err());
    }

    #[test]
    fn gltf_external_buffers_resolve_next_to_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let gltf_path = dir.path().join("cube.gltf");
        std::fs::write(&gltf_path, cube_gltf(Some("cube%20data.bin"), 4)).unwrap();
        match load_gltf(&gltf_path, &LoadOptions::default()) {
            Err(LoadError::MissingBuffer {
                uri,
                path: Some(path),
            }) => {
                assert_eq!(uri, "cube%20data.bin");
                assert_eq!(path, dir.path().join("cube data.bin"));
            }
            other => panic!("expected a missing buffer, got {other:?}"),
        }
        std::fs::write(dir.path().join("cube data.bin"), cube_buffer()).unwrap();
        assert_placed_cube(
            &load_mesh(&gltf_path, &LoadOptions::default()).unwrap(),
            1.0,
        );
        // From bytes there is no directory to look in.
        let bytes = std::fs::read(&gltf_path).unwrap();
        assert!(matches!(
            load_gltf_bytes(&bytes, &LoadOptions::default()),
            Err(LoadError::MissingBuffer { path: None, .. })
        ));
        // A short external buffer is caught before any accessor reads it.
        std::fs::write(dir.path().join("cube data.bin"), &cube_buffer()[..100]).unwrap();
        assert!(matches!(
            load_gltf(&gltf_path, &LoadOptions::default()),
            Err(LoadError::Parse { .. })
        ));
    }

    #[test]
    fn gltf_without_meshes_or_triangles_is_rejected() {
        let empty = r#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[]}]}"#;
        assert!(matches!(
            load_gltf_bytes(empty.as_bytes(), &LoadOptions::default()),
            Err(LoadError::NoMesh { .. })
        ));
        let bin = cube_buffer();
        for (mode, name) in [(0, "Points"), (1, "Lines"), (3, "LineStrip")] {
            let bytes = glb(&cube_gltf(None, mode), &bin);
            match load_gltf_bytes(&bytes, &LoadOptions::default()) {
                Err(LoadError::NonTriangles { modes, .. }) => assert_eq!(modes, name),
                other => panic!("expected non-triangles, got {other:?}"),
            }
        }
        assert!(matches!(
            load_gltf_bytes(b"{not json", &LoadOptions::default()),
            Err(LoadError::Parse { .. })
        ));
    }

    #[test]
    fn gltf_with_bad_accessors_is_rejected() {
        let bin = cube_buffer();
        let json = cube_gltf(None, 4);
        let cases = [
            // Positions reaching past their view.
            json.replace(r#""count":8"#, r#""count":9"#),
            // Zero positions: the crate's own reader would underflow.
            json.replace(r#""count":8"#, r#""count":0"#),
            // Wrong element type for POSITION.
            json.replace(r#""type":"VEC3""#, r#""type":"VEC2""#),
            // A stride shorter than an element.
            json.replace(r#""byteLength":96}"#, r#""byteLength":96,"byteStride":4}"#),
            // An index out of range of the eight vertices.
            json.replace(r#""count":36"#, r#""count":36,"byteOffset":0"#)
                .replace(r#""byteOffset":96"#, r#""byteOffset":0"#),
        ];
        for case in &cases {
            let result = load_gltf_bytes(&glb(case, &bin), &LoadOptions::default());
            assert!(result.is_err(), "{case}");
        }
        // A primitive of the cube's first four vertices whose indices reach the eight: merged
        // with a second primitive, indices 4–7 would have joined that one's vertices.
        let two = json
            .replace(
                r#""primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":4}]"#,
                r#""primitives":[{"attributes":{"POSITION":2},"indices":1,"mode":4},
                                 {"attributes":{"POSITION":0},"indices":1,"mode":4}]"#,
            )
            .replace(
                r#""count":36,"type":"SCALAR"}]"#,
                r#""count":36,"type":"SCALAR"},
                   {"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",
                    "min":[-0.5,-0.5,-0.5],"max":[0.5,0.5,0.5]}]"#,
            );
        assert!(two.contains(r#""POSITION":2"#) && two.contains(r#""count":4"#));
        assert!(matches!(
            load_gltf_bytes(&glb(&two, &bin), &LoadOptions::default()),
            Err(LoadError::Mesh(MeshError::IndexOutOfRange {
                vertex_count: 4,
                ..
            }))
        ));
    }

    #[test]
    fn files_that_make_more_elements_than_allowed_are_refused() {
        let bin = cube_buffer();
        // The cube placed twice: 16 vertices, 24 triangles.
        let twice = cube_gltf(None, 4).replace(
            r#"{"children":[1],"translation":[1,2,3]}"#,
            r#"{"children":[1,2],"translation":[1,2,3]},{"mesh":0}"#,
        );
        let load = |json: &str, max_elements| {
            let options = LoadOptions {
                max_elements,
                ..LoadOptions::default()
            };
            load_gltf_bytes(&glb(json, &bin), &options)
        };
        assert_eq!(load(&twice, 24).unwrap().triangles().len(), 24);
        assert!(matches!(
            load(&twice, 23),
            Err(LoadError::TooLarge {
                what: "triangles",
                max: 23
            })
        ));
        assert!(matches!(
            load(&twice, 15),
            Err(LoadError::TooLarge {
                what: "vertices",
                ..
            })
        ));
        let obj = LoadOptions {
            max_elements: 7,
            ..LoadOptions::default()
        };
        assert!(matches!(
            load_obj_bytes(CUBE_OBJ.as_bytes(), &obj),
            Err(LoadError::TooLarge { .. })
        ));
        // Positions without a buffer view (zeros by the spec): 2^24 of them in a few bytes.
        let viewless = cube_gltf(None, 4).replace(
            r#"{"bufferView":0,"componentType":5126,"count":8,"#,
            r#"{"componentType":5126,"count":16777216,"#,
        );
        assert!(viewless.contains("16777216"));
        assert!(load(&viewless, 1 << 24).is_err());
    }

    #[test]
    fn compressed_gltf_is_unsupported_not_garbage() {
        let json = cube_gltf(None, 4).replacen(
            '{',
            r#"{"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"],"#,
            1,
        );
        assert!(matches!(
            load_gltf_bytes(&glb(&json, &cube_buffer()), &LoadOptions::default()),
            Err(LoadError::Unsupported { .. } | LoadError::Parse { .. })
        ));
    }

    /// Random and mutated inputs never panic (the result may be anything typed).
    #[test]
    fn arbitrary_bytes_never_panic() {
        let mut rng = ChaCha8Rng::seed_from_u64(61);
        let seeds = [
            glb(&cube_gltf(None, 4), &cube_buffer()),
            cube_gltf(Some("data:application/octet-stream;base64,AAAA"), 4).into_bytes(),
            CUBE_OBJ.as_bytes().to_vec(),
        ];
        for _ in 0..1500 {
            let mut bytes = seeds[rng.random_range(0..seeds.len())].clone();
            for _ in 0..rng.random_range(1..8) {
                if bytes.is_empty() {
                    break;
                }
                let at = rng.random_range(0..bytes.len());
                match rng.random_range(0..3) {
                    0 => bytes[at] = rng.random(),
                    1 => bytes.truncate(at),
                    _ => bytes.insert(at, rng.random()),
                }
            }
            let _ = load_gltf_bytes(&bytes, &LoadOptions::default());
            let _ = load_obj_bytes(&bytes, &LoadOptions::default());
        }
        for len in [0, 1, 4, 12, 20, 64] {
            let noise: Vec<u8> = (0..len).map(|_| rng.random()).collect();
            let _ = load_gltf_bytes(&noise, &LoadOptions::default());
            let _ = load_obj_bytes(&noise, &LoadOptions::default());
        }
    }
}
