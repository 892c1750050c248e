//! Rigged glTF hands: an artist's skinned hand whose bones carry the WebXR joint names, turned
//! into a [`HandTemplate`] so that a game can pose its own hand art with the model.
//!
//! The importer reads the first skin of the file that makes a hand of the requested side (a
//! file may hold both), finds its 25 WebXR joints by name ([`joint_from_rig_name`]), and takes
//! the bind pose as the rest pose of the template: joint positions from the inverse bind
//! matrices, vertices as stored in the skinned mesh (the glTF skinning rules ignore the
//! transform of the skinned mesh's own node, so the vertices are already in the space the
//! inverse bind matrices map from). Everything is then expressed in the model's right-hand
//! frame (see [`crate::hand::Anatomy`]): a left rig is mirrored first, and the frame is
//! anchored on the wrist, the middle knuckle and the index–pinky knuckle line, so that an
//! imported hand flexes towards its own palm whatever its proportions.
//!
//! Skinning weights keep the rig's artistry: weight on a tip joint (tips carry no bone in the
//! model) goes to the bone that ends there, weight on extra bones goes to their nearest WebXR
//! ancestor, and each vertex keeps its four largest shares. Flesh radii are estimated from the
//! mesh, so that the anatomy describes how thick this hand is rather than the canonical one.

use std::path::Path;

use glam::{DMat4, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};

use super::anatomy::Anatomy;
use super::model::{HandTemplate, TemplateError};
use super::side::Side;
use super::skeleton::{Finger, JOINT_COUNT, Joint};
use super::skin::{Influence, MAX_INFLUENCES, SkinError, SkinWeights};
use crate::gltf_guard::missing_position_accessor;
use crate::mesh::{MeshError, TriMesh};

/// Hand lengths (wrist to middle fingertip) accepted as a human-scale hand, in metres. glTF is
/// in metres, but rigs exported from centimetre or millimetre scenes are common; a hand 17 m
/// long would silently break every tolerance of the model, so it is refused instead.
pub const PLAUSIBLE_HAND_LENGTH_M: std::ops::RangeInclusive<f64> = 0.05..=1.0;

/// Flesh radii estimated from the mesh are clamped to this range, in metres: a few stray
/// vertices (a cuff, a badly weighted patch) must not give a finger a centimetre of extra flesh.
const RADIUS_RANGE_M: (f64, f64) = (0.002, 0.03);

/// How far the thumb and fingertips must lie on one side of the palm plane, on average, before
/// the importer trusts its guess of which side the palm faces, in metres. Below it (a perfectly
/// flat rig) the file is taken to be the side the caller asked for.
const PALM_SIDE_MARGIN_M: f64 = 0.002;

/// Why a rigged hand could not be imported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RigImportError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A binary glTF ends before the length its header or one of its chunks declares.
    #[error("truncated glb: {declared_bytes} bytes declared, {available_bytes} present")]
    TruncatedGlb {
        /// The length declared by the header or chunk.
        declared_bytes: u64,
        /// The bytes actually there.
        available_bytes: usize,
    },
    /// A binary glTF container is malformed (wrong version, chunk types or lengths).
    #[error("invalid glb: {reason}")]
    InvalidGlb {
        /// What is wrong.
        reason: String,
    },
    /// The glTF JSON does not parse or does not validate (dangling indices and the like).
    #[error("invalid glTF: {reason}")]
    InvalidGltf {
        /// The parser's or validator's message.
        reason: String,
    },
    /// A buffer lives in an external file that cannot be used: bytes loaded from memory have no
    /// folder to resolve it against, or the file cannot be read.
    #[error("buffer {buffer} refers to the external file {uri:?}, which {reason}")]
    ExternalBuffer {
        /// Index of the buffer.
        buffer: usize,
        /// Its URI.
        uri: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// A buffer holds fewer bytes than it declares.
    #[error("buffer {buffer} declares {declared_bytes} bytes but holds {available_bytes}")]
    BufferTooShort {
        /// Index of the buffer.
        buffer: usize,
        /// Its declared length.
        declared_bytes: usize,
        /// The bytes actually there.
        available_bytes: usize,
    },
    /// The file has no skin, so it is not a rigged hand.
    #[error("the file has no skin")]
    NoSkin,
    /// Some WebXR joints are not among the skin's joints.
    #[error("the skin lacks the WebXR joints {}", missing.join(", "))]
    MissingJoints {
        /// The WebXR names of the joints not found.
        missing: Vec<&'static str>,
    },
    /// Two skin joints map to the same WebXR joint.
    #[error("skin joints {first:?} and {second:?} both name the WebXR joint {joint}")]
    DuplicateJoint {
        /// The WebXR name.
        joint: &'static str,
        /// The node name of the first skin joint.
        first: String,
        /// The node name of the second one.
        second: String,
    },
    /// No node draws a mesh with the skin.
    #[error("no node draws a mesh with skin {skin}")]
    NoSkinnedMesh {
        /// Index of the skin.
        skin: usize,
    },
    /// A primitive of the skinned mesh lacks an attribute skinning needs.
    #[error("primitive {primitive} of mesh {mesh} has no {attribute} attribute")]
    MissingAttribute {
        /// Index of the mesh.
        mesh: usize,
        /// Index of the primitive in the mesh.
        primitive: usize,
        /// The attribute (`POSITION`, `JOINTS_0`, `WEIGHTS_0`, …).
        attribute: String,
    },
    /// A primitive of the skinned mesh draws points, lines, strips or fans.
    #[error("primitive {primitive} of mesh {mesh} draws {mode}, not triangles")]
    NonTrianglePrimitive {
        /// Index of the mesh.
        mesh: usize,
        /// Index of the primitive in the mesh.
        primitive: usize,
        /// The glTF mode it uses.
        mode: String,
    },
    /// An accessor has the wrong type or points outside its data.
    #[error("accessor {accessor}: {reason}")]
    InvalidAccessor {
        /// Index of the accessor.
        accessor: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A vertex's `JOINTS_n` refers to a joint the skin does not have.
    #[error("vertex {vertex} refers to skin joint {joint}, the skin has {joint_count}")]
    JointIndexOutOfRange {
        /// Index of the vertex in the merged vertex array.
        vertex: usize,
        /// The out-of-range joint index.
        joint: usize,
        /// Number of joints of the skin.
        joint_count: usize,
    },
    /// A joint's bind transform cannot be recovered (singular or non-finite matrix).
    #[error("the bind transform of {joint} is singular or non-finite")]
    InvalidBindTransform {
        /// The WebXR name of the joint.
        joint: &'static str,
    },
    /// The bind pose is too degenerate to anchor the hand frame (coincident knuckles, say).
    #[error("cannot anchor the hand frame: {reason}")]
    DegenerateHand {
        /// What is degenerate.
        reason: String,
    },
    /// The hand is not of human scale, most likely because the rig is not in metres.
    #[error(
        "the hand is {hand_length_m} m long from wrist to middle fingertip; is the rig in metres?"
    )]
    ImplausibleSize {
        /// The measured hand length in the file's units.
        hand_length_m: f64,
    },
    /// The rig is the other hand than the one asked for.
    #[error(
        "asked for a {} hand, but the file looks like a {} hand",
        requested.name(),
        looks_like.name()
    )]
    WrongSide {
        /// The side passed to the loader.
        requested: Side,
        /// The side the rig appears to be.
        looks_like: Side,
    },
    /// The merged mesh is invalid (empty, non-finite, dangling indices).
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The skinning weights are invalid.
    #[error(transparent)]
    Skin(#[from] SkinError),
    /// Mesh, weights and anatomy do not fit together.
    #[error(transparent)]
    Template(#[from] TemplateError),
}

/// Loads a rigged glTF (`.gltf` or `.glb`) hand of the given side as a template.
///
/// External buffers are resolved against the file's folder. A left rig loaded as
/// [`Side::Left`] is mirrored into the right hand the template stores; asking for the wrong
/// side is a [`RigImportError::WrongSide`] rather than a silently inside-out hand.
///
/// # Example
///
/// ```no_run
/// use std::{path::Path, sync::Arc};
/// use macs_core::hand::{HandModel, HandParams, HandShape, Side};
/// use macs_core::hand::rig_import::load_rigged_hand;
///
/// let template = load_rigged_hand(Path::new("assets/left.glb"), Side::Left)?;
/// let hand = HandModel::new(Arc::new(template), Side::Left, HandShape::CANONICAL)?;
/// let vertices = hand.pose(&HandParams::default()).vertices();
/// # Ok::<(), macs_core::hand::rig_import::RigImportError>(())
/// ```
pub fn load_rigged_hand(path: &Path, side: Side) -> Result<HandTemplate, RigImportError> {
    let bytes = std::fs::read(path).map_err(|source| RigImportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    import(&bytes, Some(path.parent().unwrap_or(Path::new("."))), side)
}

/// Loads a rigged hand from the bytes of a `.glb` (or of a `.gltf` whose buffers are embedded
/// as `data:` URIs), for assets bundled into a game or fetched over the network.
///
/// There is no folder to resolve external buffers against, so they are a
/// [`RigImportError::ExternalBuffer`]. Any bytes give a result or an error, never a panic.
pub fn load_rigged_hand_from_slice(
    bytes: &[u8],
    side: Side,
) -> Result<HandTemplate, RigImportError> {
    import(bytes, None, side)
}

/// The WebXR joint a rig's bone name stands for, if any.
///
/// Names match exactly, or ignoring case with `_` or spaces for `-`, and may carry any prefix
/// that ends in a separator (`left_`, `Right-`, `b_l_`, `hand:`): `b_l_Index_Finger_Tip` is
/// [`Joint::IndexFingerTip`]. Suffixes (`wrist.L`) are not recognised; rename such bones.
pub fn joint_from_rig_name(name: &str) -> Option<Joint> {
    if let Some(joint) = Joint::from_name(name) {
        return Some(joint);
    }
    let normalised: String = name
        .trim()
        .chars()
        .map(|c| match c {
            '_' | ' ' => '-',
            c => c.to_ascii_lowercase(),
        })
        .collect();
    Joint::ALL.into_iter().find(|joint| {
        normalised
            .strip_suffix(joint.name())
            .is_some_and(|prefix| prefix.is_empty() || prefix.ends_with(['-', ':', '.', '|']))
    })
}

/// The rig as found in the file, in the file's space and units, before mirroring.
struct RawRig {
    /// Bind positions of the 25 joints.
    joints: [DVec3; JOINT_COUNT],
    /// Bind positions of the merged vertices.
    positions: Vec<DVec3>,
    /// Triangles into `positions`, as wound in the file.
    triangles: Vec<[u32; 3]>,
    /// Per vertex, the bones (never tips) and raw weights, possibly repeated, unnormalised.
    influences: Vec<Vec<(Joint, f64)>>,
}

fn import(bytes: &[u8], folder: Option<&Path>, side: Side) -> Result<HandTemplate, RigImportError> {
    let (document, blob) = parse_document(bytes)?;
    let buffers = load_buffers(&document, blob, folder)?;
    // A file may hold both hands, as a `macs generate` clip does: the hand is the first skin
    // that builds one of the requested side, and the first skin's error stands when none does.
    let mut first_error = None;
    for skin in document.skins() {
        match read_rig(&document, &skin, &buffers).and_then(|rig| build_template(rig, side)) {
            Ok(template) => return Ok(template),
            Err(error) => {
                first_error.get_or_insert(error);
            }
        }
    }
    Err(first_error.unwrap_or(RigImportError::NoSkin))
}

/// Splits a `.glb` into its JSON and BIN chunks (or takes the bytes as glTF JSON) and parses
/// and validates the document.
///
/// The container is split here rather than by the `gltf` crate, whose splitter assumes a
/// header length of at least 12 bytes and would overflow on hostile input.
fn parse_document(bytes: &[u8]) -> Result<(gltf::Document, Option<&[u8]>), RigImportError> {
    let (json, blob) = if bytes.starts_with(b"glTF") {
        split_glb(bytes)?
    } else {
        (bytes, None)
    };
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(json).map_err(|e| RigImportError::InvalidGltf {
            reason: format!("JSON: {e}"),
        })?;
    if let Some(reason) = missing_position_accessor(&root) {
        return Err(RigImportError::InvalidGltf { reason });
    }
    let document = gltf::Document::from_json(root).map_err(|e| RigImportError::InvalidGltf {
        reason: e.to_string(),
    })?;
    Ok((document, blob))
}

const GLB_JSON_CHUNK: u32 = 0x4E4F_534A;
const GLB_BIN_CHUNK: u32 = 0x004E_4942;

fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), RigImportError> {
    let truncated = |declared_bytes: u64, available_bytes: usize| RigImportError::TruncatedGlb {
        declared_bytes,
        available_bytes,
    };
    let (Some(version), Some(declared)) = (le_word(bytes, 4), le_word(bytes, 8)) else {
        return Err(truncated(12, bytes.len()));
    };
    if version != 2 {
        return Err(RigImportError::InvalidGlb {
            reason: format!("version {version}, only 2 is supported"),
        });
    }
    // Trailing bytes past the declared length are not part of the file.
    let file = usize::try_from(declared)
        .ok()
        .and_then(|length| bytes.get(..length))
        .ok_or(truncated(u64::from(declared), bytes.len()))?;
    let json = match GlbChunk::read(file, 12)? {
        Some(chunk) if chunk.kind == GLB_JSON_CHUNK => chunk,
        _ => {
            return Err(RigImportError::InvalidGlb {
                reason: "the first chunk is not JSON".into(),
            });
        }
    };
    // Chunks other than BIN are extensions' business: skip them, as the format asks.
    let mut bin = None;
    let mut at = json.end;
    while let Some(chunk) = GlbChunk::read(file, at)? {
        if chunk.kind == GLB_BIN_CHUNK && bin.is_none() {
            bin = Some(chunk.data);
        }
        at = chunk.end;
    }
    Ok((json.data, bin))
}

/// The little-endian `u32` at `at`, if the bytes reach that far.
fn le_word(bytes: &[u8], at: usize) -> Option<u32> {
    let word = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(word.try_into().ok()?))
}

/// One chunk of a glb: its type, its payload and where the next chunk starts.
struct GlbChunk<'a> {
    kind: u32,
    data: &'a [u8],
    end: usize,
}

impl<'a> GlbChunk<'a> {
    /// The chunk starting at `at`, `None` at the end of the file.
    fn read(file: &'a [u8], at: usize) -> Result<Option<Self>, RigImportError> {
        if at >= file.len() {
            return Ok(None);
        }
        let truncated = |declared_bytes: u64| RigImportError::TruncatedGlb {
            declared_bytes,
            available_bytes: file.len(),
        };
        let (Some(length), Some(kind)) = (le_word(file, at), le_word(file, at + 4)) else {
            return Err(truncated(at as u64 + 8));
        };
        let start = at + 8;
        let end = usize::try_from(length)
            .ok()
            .and_then(|length| start.checked_add(length));
        let data = end
            .and_then(|end| file.get(start..end))
            .ok_or(truncated(start as u64 + u64::from(length)))?;
        Ok(Some(Self {
            kind,
            data,
            end: start + data.len(),
        }))
    }
}

fn load_buffers(
    document: &gltf::Document,
    blob: Option<&[u8]>,
    folder: Option<&Path>,
) -> Result<Vec<Vec<u8>>, RigImportError> {
    document
        .buffers()
        .map(|buffer| {
            let index = buffer.index();
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => blob
                    .ok_or_else(|| RigImportError::InvalidGlb {
                        reason: format!("buffer {index} refers to a BIN chunk the file lacks"),
                    })?
                    .to_vec(),
                source @ gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    gltf::buffer::Data::from_source(source, None)
                        .map_err(|e| RigImportError::InvalidGltf {
                            reason: format!("buffer {index}: {e}"),
                        })?
                        .0
                }
                gltf::buffer::Source::Uri(uri) => read_external(index, uri, folder)?,
            };
            if data.len() < buffer.length() {
                return Err(RigImportError::BufferTooShort {
                    buffer: index,
                    declared_bytes: buffer.length(),
                    available_bytes: data.len(),
                });
            }
            Ok(data)
        })
        .collect()
}

/// Reads a buffer stored beside the glTF file. Only relative URIs are followed: a `file:` or
/// `http:` URI would make the asset depend on where it was authored.
fn read_external(
    index: usize,
    uri: &str,
    folder: Option<&Path>,
) -> Result<Vec<u8>, RigImportError> {
    let external = |reason: String| RigImportError::ExternalBuffer {
        buffer: index,
        uri: uri.to_owned(),
        reason,
    };
    let Some(folder) = folder else {
        return Err(external(
            "cannot be resolved when loading from bytes".into(),
        ));
    };
    if uri.contains(':') {
        return Err(external("uses a URI scheme other than data:".into()));
    }
    let path = folder.join(percent_decode(uri));
    std::fs::read(&path).map_err(|e| external(format!("cannot be read ({}: {e})", path.display())))
}

/// Decodes `%XX` escapes of a relative URI; malformed escapes are kept as written.
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let escaped = (bytes[i] == b'%')
            .then(|| bytes.get(i + 1..i + 3))
            .flatten()
            .and_then(|hex| std::str::from_utf8(hex).ok())
            .and_then(|hex| u8::from_str_radix(hex, 16).ok());
        match escaped {
            Some(byte) => {
                out.push(byte);
                i += 3;
            }
            None => {
                out.push(bytes[i]);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Reads every component of an accessor as `f64`, element after element, mapping normalised
/// integers to `[0, 1]` or `[-1, 1]`.
///
/// Written here instead of using the `gltf` crate's readers because those trust the document
/// (element sizes, strides and counts) and can panic on files that validate but lie.
fn read_accessor(
    accessor: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    dimensions: Dimensions,
) -> Result<Vec<f64>, RigImportError> {
    let invalid = |reason: String| RigImportError::InvalidAccessor {
        accessor: accessor.index(),
        reason,
    };
    if accessor.dimensions() != dimensions {
        return Err(invalid(format!(
            "is {:?}, expected {dimensions:?}",
            accessor.dimensions()
        )));
    }
    let data_type = accessor.data_type();
    if matches!(
        dimensions,
        Dimensions::Mat2 | Dimensions::Mat3 | Dimensions::Mat4
    ) && data_type != DataType::F32
    {
        // Small-integer matrices pad their columns; no hand rig stores its matrices that way.
        return Err(invalid("matrices must have float components".into()));
    }
    if accessor.sparse().is_some() {
        return Err(invalid("sparse accessors are not supported".into()));
    }
    let count = accessor.count();
    if count == 0 {
        return Ok(Vec::new());
    }
    let view = accessor
        .view()
        .ok_or_else(|| invalid("has no buffer view".into()))?;
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or_else(|| invalid("its buffer was not loaded".into()))?;
    let component_size = data_type.size();
    let components = dimensions.multiplicity();
    let element_size = component_size * components;
    let stride = view.stride().unwrap_or(element_size);
    if stride < element_size {
        return Err(invalid(format!(
            "stride {stride} is smaller than its {element_size}-byte elements"
        )));
    }
    let span = (count - 1)
        .checked_mul(stride)
        .and_then(|s| s.checked_add(element_size))
        .ok_or_else(|| invalid("its extent overflows".into()))?;
    let end = accessor
        .offset()
        .checked_add(span)
        .ok_or_else(|| invalid("its extent overflows".into()))?;
    let view_bytes = view
        .offset()
        .checked_add(view.length())
        .and_then(|end| buffer.get(view.offset()..end))
        .ok_or_else(|| invalid("its buffer view runs past the end of its buffer".into()))?;
    let bytes = view_bytes
        .get(accessor.offset()..end)
        .ok_or_else(|| invalid("runs past the end of its buffer view".into()))?;
    let normalized = accessor.normalized();
    let mut values = Vec::with_capacity(count * components);
    for element in bytes.chunks(stride) {
        for component in element.chunks_exact(component_size).take(components) {
            values.push(decode_component(component, data_type, normalized));
        }
    }
    if values.len() != count * components {
        return Err(invalid("holds fewer elements than it declares".into()));
    }
    Ok(values)
}

fn decode_component(bytes: &[u8], data_type: DataType, normalized: bool) -> f64 {
    // The caller hands over exactly one component (it splits with `chunks_exact`).
    fn word<const N: usize>(bytes: &[u8]) -> [u8; N] {
        bytes.try_into().unwrap_or([0; N])
    }
    let (value, full_scale) = match data_type {
        DataType::I8 => (f64::from(i8::from_le_bytes(word(bytes))), 127.0),
        DataType::U8 => (f64::from(u8::from_le_bytes(word(bytes))), 255.0),
        DataType::I16 => (f64::from(i16::from_le_bytes(word(bytes))), 32767.0),
        DataType::U16 => (f64::from(u16::from_le_bytes(word(bytes))), 65535.0),
        DataType::U32 => return f64::from(u32::from_le_bytes(word(bytes))),
        DataType::F32 => return f64::from(f32::from_le_bytes(word(bytes))),
    };
    if normalized {
        (value / full_scale).max(-1.0)
    } else {
        value
    }
}

/// Parent of every node (the first, should a broken file give a node several).
fn node_parents(document: &gltf::Document) -> Vec<Option<usize>> {
    let mut parents = vec![None; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            if let Some(slot) = parents.get_mut(child.index()) {
                slot.get_or_insert(node.index());
            }
        }
    }
    parents
}

/// The node and its ancestors, nearest first. Bounded by the node count, so a cyclic
/// hierarchy (which validation does not catch) ends instead of looping.
fn lineage(parents: &[Option<usize>], node: usize) -> impl Iterator<Item = usize> + '_ {
    std::iter::successors(Some(node), |&n| parents.get(n).copied().flatten()).take(parents.len())
}

/// Scene-space transform of a node in the file's current pose, from every node's local one.
fn global_transform(locals: &[DMat4], parents: &[Option<usize>], node: usize) -> DMat4 {
    lineage(parents, node).fold(DMat4::IDENTITY, |below, n| {
        locals.get(n).map_or(below, |local| *local * below)
    })
}

fn read_rig(
    document: &gltf::Document,
    skin: &gltf::Skin<'_>,
    buffers: &[Vec<u8>],
) -> Result<RawRig, RigImportError> {
    let skin_joints: Vec<gltf::Node<'_>> = skin.joints().collect();
    let joint_of_slot = map_skin_joints(&skin_joints)?;
    let parents = node_parents(document);
    let joints = bind_positions(
        document,
        skin,
        &skin_joints,
        &joint_of_slot,
        &parents,
        buffers,
    )?;

    // The bone that carries each skin joint's weight: its own, the one ending at a tip, or that
    // of its nearest WebXR ancestor (dropped if it has none).
    let node_joint: std::collections::HashMap<usize, Joint> = skin_joints
        .iter()
        .zip(&joint_of_slot)
        .filter_map(|(node, joint)| joint.map(|j| (node.index(), j)))
        .collect();
    let bone_of_slot: Vec<Option<Joint>> = skin_joints
        .iter()
        .map(|node| {
            lineage(&parents, node.index())
                .find_map(|n| node_joint.get(&n).copied())
                .map(carrying_bone)
        })
        .collect();

    let mesh = document
        .nodes()
        .filter(|n| n.skin().is_some_and(|s| s.index() == skin.index()))
        .find_map(|n| n.mesh())
        .ok_or(RigImportError::NoSkinnedMesh { skin: skin.index() })?;
    let mut rig = RawRig {
        joints,
        positions: Vec::new(),
        triangles: Vec::new(),
        influences: Vec::new(),
    };
    for primitive in mesh.primitives() {
        read_primitive(&mesh, &primitive, buffers, &bone_of_slot, &mut rig)?;
    }
    Ok(rig)
}

/// Which WebXR joint each skin joint is, checking that all 25 are there exactly once.
fn map_skin_joints(skin_joints: &[gltf::Node<'_>]) -> Result<Vec<Option<Joint>>, RigImportError> {
    let joint_of_slot: Vec<Option<Joint>> = skin_joints
        .iter()
        .map(|node| node.name().and_then(joint_from_rig_name))
        .collect();
    let mut slot_of: [Option<usize>; JOINT_COUNT] = [None; JOINT_COUNT];
    for (slot, joint) in joint_of_slot.iter().enumerate() {
        let Some(joint) = joint else { continue };
        if let Some(first) = slot_of[joint.index()] {
            let name = |s: usize| {
                skin_joints
                    .get(s)
                    .and_then(gltf::Node::name)
                    .unwrap_or_default()
                    .to_owned()
            };
            return Err(RigImportError::DuplicateJoint {
                joint: joint.name(),
                first: name(first),
                second: name(slot),
            });
        }
        slot_of[joint.index()] = Some(slot);
    }
    let missing: Vec<&'static str> = Joint::ALL
        .iter()
        .filter(|j| slot_of[j.index()].is_none())
        .map(|j| j.name())
        .collect();
    if missing.is_empty() {
        Ok(joint_of_slot)
    } else {
        Err(RigImportError::MissingJoints { missing })
    }
}

/// Bind positions of the 25 joints: the inverse of a joint's inverse bind matrix is its bind
/// transform. A skin without inverse bind matrices is taken to be saved in its bind pose.
fn bind_positions(
    document: &gltf::Document,
    skin: &gltf::Skin<'_>,
    skin_joints: &[gltf::Node<'_>],
    joint_of_slot: &[Option<Joint>],
    parents: &[Option<usize>],
    buffers: &[Vec<u8>],
) -> Result<[DVec3; JOINT_COUNT], RigImportError> {
    let bind_transforms: Vec<DMat4> = match skin.inverse_bind_matrices() {
        Some(accessor) => {
            let values = read_accessor(&accessor, buffers, Dimensions::Mat4)?;
            if values.len() < skin_joints.len() * 16 {
                return Err(RigImportError::InvalidAccessor {
                    accessor: accessor.index(),
                    reason: format!(
                        "holds {} inverse bind matrices for {} joints",
                        values.len() / 16,
                        skin_joints.len()
                    ),
                });
            }
            values
                .chunks_exact(16)
                .map(|m| {
                    let mut columns = [0.0; 16];
                    columns.copy_from_slice(m);
                    DMat4::from_cols_array(&columns).inverse()
                })
                .collect()
        }
        None => {
            let locals: Vec<DMat4> = document
                .nodes()
                .map(|node| {
                    let columns = node.transform().matrix().map(|c| c.map(f64::from));
                    DMat4::from_cols_array_2d(&columns)
                })
                .collect();
            skin_joints
                .iter()
                .map(|node| global_transform(&locals, parents, node.index()))
                .collect()
        }
    };
    let mut joints = [None; JOINT_COUNT];
    for (joint, transform) in joint_of_slot.iter().zip(&bind_transforms) {
        if let Some(joint) = joint {
            let position = transform.transform_point3(DVec3::ZERO);
            joints[joint.index()] = Some(position).filter(|p| p.is_finite());
        }
    }
    let mut positions = [DVec3::ZERO; JOINT_COUNT];
    for joint in Joint::ALL {
        positions[joint.index()] =
            joints[joint.index()].ok_or(RigImportError::InvalidBindTransform {
                joint: joint.name(),
            })?;
    }
    Ok(positions)
}

/// Appends one primitive's vertices, triangles and raw weights to the merged rig.
fn read_primitive(
    mesh: &gltf::Mesh<'_>,
    primitive: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
    bone_of_slot: &[Option<Joint>],
    rig: &mut RawRig,
) -> Result<(), RigImportError> {
    let missing = |attribute: String| RigImportError::MissingAttribute {
        mesh: mesh.index(),
        primitive: primitive.index(),
        attribute,
    };
    if primitive.mode() != Mode::Triangles {
        return Err(RigImportError::NonTrianglePrimitive {
            mesh: mesh.index(),
            primitive: primitive.index(),
            mode: format!("{:?}", primitive.mode()),
        });
    }
    let position_accessor = primitive
        .get(&Semantic::Positions)
        .ok_or_else(|| missing("POSITION".into()))?;
    let count = position_accessor.count();
    let first = rig.positions.len();
    let offset = u32::try_from(first + count).map_err(|_| RigImportError::InvalidGltf {
        reason: "the skinned mesh has more than 2^32 vertices".into(),
    })? - count as u32;
    let positions = read_accessor(&position_accessor, buffers, Dimensions::Vec3)?;
    rig.positions.extend(
        positions
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2])),
    );

    let mut influences = vec![Vec::new(); count];
    for set in 0u32.. {
        let (joints_accessor, weights_accessor) = match (
            primitive.get(&Semantic::Joints(set)),
            primitive.get(&Semantic::Weights(set)),
        ) {
            (None, None) if set > 0 => break,
            (Some(j), Some(w)) => (j, w),
            (None, _) => return Err(missing(format!("JOINTS_{set}"))),
            (_, None) => return Err(missing(format!("WEIGHTS_{set}"))),
        };
        for accessor in [&joints_accessor, &weights_accessor] {
            if accessor.count() != count {
                return Err(RigImportError::InvalidAccessor {
                    accessor: accessor.index(),
                    reason: format!("has {} elements, POSITION has {count}", accessor.count()),
                });
            }
        }
        require_unsigned_integers(&joints_accessor)?;
        let slots = read_accessor(&joints_accessor, buffers, Dimensions::Vec4)?;
        let weights = read_accessor(&weights_accessor, buffers, Dimensions::Vec4)?;
        let per_vertex = slots.chunks_exact(4).zip(weights.chunks_exact(4));
        for (v, ((slots, weights), list)) in per_vertex.zip(&mut influences).enumerate() {
            for (&slot, &weight) in slots.iter().zip(weights) {
                // Negative or non-finite weights mean nothing to blending: treat them as 0.
                if !(weight > 0.0 && weight.is_finite()) {
                    continue;
                }
                let slot = slot as usize;
                let bone = bone_of_slot
                    .get(slot)
                    .ok_or(RigImportError::JointIndexOutOfRange {
                        vertex: first + v,
                        joint: slot,
                        joint_count: bone_of_slot.len(),
                    })?;
                if let Some(bone) = bone {
                    list.push((*bone, weight));
                }
            }
        }
    }
    rig.influences.extend(influences);

    let corners: Vec<u32> = match primitive.indices() {
        Some(accessor) => {
            require_unsigned_integers(&accessor)?;
            let values = read_accessor(&accessor, buffers, Dimensions::Scalar)?;
            if let Some(&bad) = values.iter().find(|&&i| i >= count as f64) {
                return Err(RigImportError::InvalidAccessor {
                    accessor: accessor.index(),
                    reason: format!("index {bad} is past the primitive's {count} vertices"),
                });
            }
            values.iter().map(|&i| i as u32).collect()
        }
        None => (0..count as u32).collect(),
    };
    if !corners.len().is_multiple_of(3) {
        let accessor = primitive.indices().unwrap_or(position_accessor);
        return Err(RigImportError::InvalidAccessor {
            accessor: accessor.index(),
            reason: format!("{} corners do not make whole triangles", corners.len()),
        });
    }
    rig.triangles.extend(
        corners
            .chunks_exact(3)
            .map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]),
    );
    Ok(())
}

/// Joint and vertex indices must be plain unsigned integers, or they would be read as
/// fractions or negative slots.
fn require_unsigned_integers(accessor: &gltf::Accessor<'_>) -> Result<(), RigImportError> {
    let integers = matches!(
        accessor.data_type(),
        DataType::U8 | DataType::U16 | DataType::U32
    );
    if integers && !accessor.normalized() {
        Ok(())
    } else {
        Err(RigImportError::InvalidAccessor {
            accessor: accessor.index(),
            reason: "indices must be unsigned, unnormalised integers".into(),
        })
    }
}

/// The bone that carries weight painted on `joint`: tips carry no bone in the model, so theirs
/// goes to the phalanx that ends at them.
fn carrying_bone(joint: Joint) -> Joint {
    match joint.parent() {
        Some(parent) if joint.is_tip() => parent,
        _ => joint,
    }
}

/// The segment a bone's flesh wraps: from its joint to its child, or for the wrist (the palm
/// base, whose bone has five children) to the middle finger's carpometacarpal joint.
fn bone_segment(joints: &[DVec3; JOINT_COUNT], bone: Joint) -> (DVec3, DVec3) {
    let end = bone.child().unwrap_or(Joint::MiddleFingerMetacarpal);
    (joints[bone.index()], joints[end.index()])
}

/// The offset of `p` from the nearest point of the segment.
fn offset_from_segment(p: DVec3, (a, b): (DVec3, DVec3)) -> DVec3 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p - (a + t * ab)
}

fn distance_to_segment(p: DVec3, segment: (DVec3, DVec3)) -> f64 {
    offset_from_segment(p, segment).length()
}

/// Whether the bone lies inside the palm (the wrist and the four finger metacarpals), where
/// the anatomy's radius means half the palm's thickness rather than a finger's girth.
fn is_palm_bone(bone: Joint) -> bool {
    match bone.finger() {
        None => true,
        Some(Finger::Thumb) => false,
        Some(finger) => finger.joints().first() == Some(&bone),
    }
}

/// The rotation and origin of the hand frame in the (right-handed, mirrored) file space.
struct HandFrame {
    origin: DVec3,
    x: DVec3,
    y: DVec3,
    z: DVec3,
}

impl HandFrame {
    /// Origin at the wrist, +Y towards the middle knuckle, +X from the index towards the pinky
    /// knuckle across +Y, +Z = X × Y. For a right hand that is the model's frame: dorsal +Z,
    /// thumb towards −X.
    fn of(joints: &[DVec3; JOINT_COUNT]) -> Result<Self, RigImportError> {
        let at = |j: Joint| joints[j.index()];
        let origin = at(Joint::Wrist);
        let y = (at(Joint::MiddleFingerPhalanxProximal) - origin)
            .try_normalize()
            .ok_or_else(|| RigImportError::DegenerateHand {
                reason: "the wrist and the middle knuckle coincide".into(),
            })?;
        let across = at(Joint::PinkyFingerPhalanxProximal) - at(Joint::IndexFingerPhalanxProximal);
        let x = (across - across.dot(y) * y)
            .try_normalize()
            .ok_or_else(|| RigImportError::DegenerateHand {
                reason:
                    "the index and pinky knuckles lie on the wrist's line to the middle knuckle"
                        .into(),
            })?;
        Ok(Self {
            origin,
            x,
            y,
            z: x.cross(y),
        })
    }

    fn local(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        DVec3::new(d.dot(self.x), d.dot(self.y), d.dot(self.z))
    }
}

/// How far, on average, the thumb and the fingertips lie on the palmar side (−Z) of the palm
/// plane of a hand in its hand frame, in metres; negative when they lie on the dorsal side.
///
/// The frame itself cannot tell a right hand from a mirrored left one (its X comes from the
/// index and pinky knuckles, so the thumb is on −X either way); what does is which side of the
/// palm the relaxed thumb and the gently curled fingers of a bind pose lie on.
fn palmar_offset_m(joints: &[DVec3; JOINT_COUNT]) -> f64 {
    let cues = [
        Joint::ThumbPhalanxDistal,
        Joint::ThumbTip,
        Joint::IndexFingerTip,
        Joint::MiddleFingerTip,
        Joint::RingFingerTip,
        Joint::PinkyFingerTip,
    ];
    -cues.iter().map(|j| joints[j.index()].z).sum::<f64>() / cues.len() as f64
}

fn build_template(rig: RawRig, side: Side) -> Result<HandTemplate, RigImportError> {
    let RawRig {
        joints,
        positions,
        triangles,
        influences,
    } = rig;
    // Mirroring a left rig makes it a right one; re-winding keeps its normals outwards.
    let joints = joints.map(|p| side.mirror_point(p));
    let frame = HandFrame::of(&joints)?;
    let joints = joints.map(|p| frame.local(p));
    let positions: Vec<DVec3> = positions
        .into_iter()
        .map(|p| frame.local(side.mirror_point(p)))
        .collect();
    let triangles: Vec<[u32; 3]> = triangles
        .into_iter()
        .map(|[a, b, c]| {
            if side.flips_winding() {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();

    let hand_length_m = joints[Joint::MiddleFingerTip.index()].length();
    if !PLAUSIBLE_HAND_LENGTH_M.contains(&hand_length_m) {
        return Err(RigImportError::ImplausibleSize { hand_length_m });
    }
    // The thumb is on the index side of any hand; on the pinky side, the finger names are off.
    if joints[Joint::ThumbTip.index()].x >= 0.0 {
        return Err(RigImportError::DegenerateHand {
            reason: "the thumb lies on the pinky's side; are the index and pinky names swapped?"
                .into(),
        });
    }
    let palmar = palmar_offset_m(&joints);
    if palmar < -PALM_SIDE_MARGIN_M {
        let looks_like = match side {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        };
        return Err(RigImportError::WrongSide {
            requested: side,
            looks_like,
        });
    }

    let influences: Vec<Vec<Influence>> = influences
        .iter()
        .zip(&positions)
        .map(|(raw, &p)| blend(raw).unwrap_or_else(|| vec![nearest_bone(&joints, p)]))
        .collect();
    let radii = estimate_radii(&joints, &positions, &influences);

    let anatomy = Anatomy {
        joints,
        radii,
        palm_pad_m: 0.0,
    };
    let mesh = TriMesh::new(positions, triangles)?;
    let weights = SkinWeights::new(influences)?;
    Ok(HandTemplate::from_parts(anatomy, mesh, weights)?)
}

/// Merges a vertex's raw shares per bone, keeps the [`MAX_INFLUENCES`] largest and makes them
/// sum to one; `None` when no weight is left.
fn blend(raw: &[(Joint, f64)]) -> Option<Vec<Influence>> {
    let mut per_bone = [0.0; JOINT_COUNT];
    for &(joint, weight) in raw {
        per_bone[joint.index()] += weight;
    }
    let mut kept: Vec<Influence> = Joint::ALL
        .into_iter()
        .zip(per_bone)
        .filter(|&(_, w)| w > 0.0 && w.is_finite())
        .map(|(joint, weight)| Influence { joint, weight })
        .collect();
    // Largest first; equal shares keep skeleton order so the result is deterministic.
    kept.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    kept.truncate(MAX_INFLUENCES);
    let total: f64 = kept.iter().map(|i| i.weight).sum();
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    for influence in &mut kept {
        influence.weight /= total;
    }
    Some(kept)
}

/// An unweighted vertex (painted only on bones outside the WebXR skeleton, or not at all)
/// follows the bone nearest to it rather than failing the import: artists leave such strays,
/// and a game should still get its hand.
fn nearest_bone(joints: &[DVec3; JOINT_COUNT], p: DVec3) -> Influence {
    let joint = Joint::ALL
        .into_iter()
        .filter(|j| !j.is_tip())
        .map(|j| (j, distance_to_segment(p, bone_segment(joints, j))))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(Joint::Wrist, |(j, _)| j);
    Influence { joint, weight: 1.0 }
}

/// Flesh radius at each joint: the median distance from the vertices a bone dominates to that
/// bone's segment, clamped to [`RADIUS_RANGE_M`]. In the palm only the distance along the palm
/// normal (Z) counts, as the anatomy's radii there are half the palm's thickness and the palm
/// is much wider than thick. A tip takes the radius of the phalanx that ends at it; a bone that
/// dominates no vertex takes its parent's.
fn estimate_radii(
    joints: &[DVec3; JOINT_COUNT],
    positions: &[DVec3],
    influences: &[Vec<Influence>],
) -> [f64; JOINT_COUNT] {
    let mut distances: Vec<Vec<f64>> = vec![Vec::new(); JOINT_COUNT];
    for (p, list) in positions.iter().zip(influences) {
        if let Some(dominant) = list.first() {
            let bone = dominant.joint;
            let offset = offset_from_segment(*p, bone_segment(joints, bone));
            let distance = if is_palm_bone(bone) {
                offset.z.abs()
            } else {
                offset.length()
            };
            distances[bone.index()].push(distance);
        }
    }
    let mut radii = [0.0; JOINT_COUNT];
    // Parents come first in `Joint::ALL`, so their radii are known when a child needs them.
    for joint in Joint::ALL {
        let inherited = joint.parent().map(|p| radii[p.index()]);
        let list = &mut distances[joint.index()];
        radii[joint.index()] = if joint.is_tip() || list.is_empty() {
            inherited.unwrap_or(0.5 * (RADIUS_RANGE_M.0 + RADIUS_RANGE_M.1))
        } else {
            list.sort_by(f64::total_cmp);
            list[list.len() / 2].clamp(RADIUS_RANGE_M.0, RADIUS_RANGE_M.1)
        };
    }
    radii
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use std::sync::Arc;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use serde_json::{Value, json};

    use super::*;
    use crate::hand::kinematics::tests::{assert_jacobians_agree, numeric_jacobian, random_params};
    use crate::hand::{HandModel, HandParams, HandPose, HandShape};

    fn fixture(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/fixtures/webxr-generic-hand")
            .join(name)
    }

    fn fixture_bytes(name: &str) -> Vec<u8> {
        std::fs::read(fixture(name)).expect("the WebXR generic hand fixture beside the repo")
    }

    fn load(name: &str, side: Side) -> Result<HandTemplate, RigImportError> {
        load_rigged_hand(&fixture(name), side)
    }

    /// The JSON and BIN chunks of a glb, to build altered copies with [`glb`].
    fn chunks(bytes: &[u8]) -> (Value, Vec<u8>) {
        let (json, bin) = split_glb(bytes).unwrap();
        (serde_json::from_slice(json).unwrap(), bin.unwrap().to_vec())
    }

    fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
        let mut json = serde_json::to_vec(json).unwrap();
        json.resize(json.len().next_multiple_of(4), b' ');
        let mut bin = bin.to_vec();
        bin.resize(bin.len().next_multiple_of(4), 0);
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        for word in [0x4654_6C67, 2, total as u32, json.len() as u32, 0x4E4F_534A] {
            out.extend_from_slice(&u32::to_le_bytes(word));
        }
        out.extend_from_slice(&json);
        for word in [bin.len() as u32, 0x004E_4942] {
            out.extend_from_slice(&u32::to_le_bytes(word));
        }
        out.extend_from_slice(&bin);
        out
    }

    fn right_from_slice(bytes: &[u8]) -> Result<HandTemplate, RigImportError> {
        load_rigged_hand_from_slice(bytes, Side::Right)
    }

    fn max_joint_distance(a: &Anatomy, b: &Anatomy) -> f64 {
        a.joints
            .iter()
            .zip(&b.joints)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    }

    #[test]
    fn rig_names_match_webxr_joints() {
        use Joint::*;
        for joint in Joint::ALL {
            assert_eq!(joint_from_rig_name(joint.name()), Some(joint));
        }
        assert_eq!(
            joint_from_rig_name("b_l_Index_Finger_Tip"),
            Some(IndexFingerTip)
        );
        assert_eq!(joint_from_rig_name("right_wrist"), Some(Wrist));
        assert_eq!(joint_from_rig_name("LEFT-THUMB-TIP"), Some(ThumbTip));
        assert_eq!(
            joint_from_rig_name("hand:middle finger phalanx distal"),
            Some(MiddleFingerPhalanxDistal)
        );
        assert_eq!(
            joint_from_rig_name("thumb_phalanx_proximal"),
            Some(ThumbPhalanxProximal)
        );
        // A prefix must end in a separator, and suffixes are not prefixes.
        assert_eq!(joint_from_rig_name("nowrist"), None);
        assert_eq!(joint_from_rig_name("wrist.L"), None);
        assert_eq!(joint_from_rig_name("index-finger"), None);
        assert_eq!(joint_from_rig_name(""), None);
    }

    #[test]
    fn the_generic_right_hand_loads_with_valid_weights() {
        let template = load("right.glb", Side::Right).unwrap();
        assert_eq!(template.mesh().positions().len(), 1360);
        assert_eq!(template.mesh().triangles().len(), 6942 / 3);
        assert_eq!(template.weights().len(), 1360);
        for (v, influences) in template.weights().iter().enumerate() {
            assert!(
                (1..=MAX_INFLUENCES).contains(&influences.len()),
                "vertex {v}"
            );
            assert!(
                influences
                    .iter()
                    .all(|i| !i.joint.is_tip() && (0.0..=1.0).contains(&i.weight))
            );
            let total: f64 = influences.iter().map(|i| i.weight).sum();
            assert!((total - 1.0).abs() < 1e-12, "vertex {v}: {total}");
        }
        let anatomy = template.anatomy();
        let length = anatomy.joint(Joint::MiddleFingerTip).length();
        assert!((0.16..=0.19).contains(&length), "hand length {length}");
        assert!(anatomy.joint(Joint::Wrist).length() < 1e-12);
        let knuckle = anatomy.joint(Joint::MiddleFingerPhalanxProximal);
        assert!(knuckle.x.abs() < 1e-12 && knuckle.z.abs() < 1e-12 && knuckle.y > 0.05);
        // Thumb towards −X, fingers in front of the palm.
        let thumb_tip = anatomy.joint(Joint::ThumbTip);
        assert!(thumb_tip.x < -0.02, "thumb tip {thumb_tip:?}");
        assert!(thumb_tip.x < anatomy.joint(Joint::IndexFingerTip).x);
        assert!(palmar_offset_m(&anatomy.joints) > PALM_SIDE_MARGIN_M);
        assert_eq!(anatomy.palm_pad_m, 0.0);
        for joint in Joint::ALL {
            let r = anatomy.radii[joint.index()];
            assert!(
                (RADIUS_RANGE_M.0..=RADIUS_RANGE_M.1).contains(&r),
                "{joint:?}: {r}"
            );
        }
        let radii: Vec<String> = Joint::ALL
            .iter()
            .map(|j| format!("{} {:.1}", j.name(), anatomy.radii[j.index()] * 1e3))
            .collect();
        println!("estimated radii in mm: {}", radii.join(", "));
        // Fingers are thinner than the palm, and taper towards the tips.
        let radius = |j: Joint| anatomy.radii[j.index()];
        assert!(
            radius(Joint::IndexFingerPhalanxDistal) < radius(Joint::IndexFingerPhalanxProximal)
        );
        assert!(radius(Joint::IndexFingerPhalanxProximal) < 0.015);
        assert!(is_palm_bone(Joint::Wrist) && is_palm_bone(Joint::PinkyFingerMetacarpal));
        assert!(!is_palm_bone(Joint::ThumbMetacarpal) && !is_palm_bone(Joint::IndexFingerTip));
        for palm in [Joint::Wrist, Joint::MiddleFingerMetacarpal] {
            assert!(
                (0.008..0.02).contains(&radius(palm)),
                "{palm:?}: {}",
                radius(palm)
            );
        }
    }

    #[test]
    fn the_bind_matrices_agree_with_the_saved_node_pose() {
        // The fixture is saved in its bind pose, so dropping the inverse bind matrices (the
        // importer then reads the node transforms) must give the same hand.
        let bytes = fixture_bytes("right.glb");
        let (mut json, bin) = chunks(&bytes);
        json["skins"][0]
            .as_object_mut()
            .unwrap()
            .remove("inverseBindMatrices");
        let without = right_from_slice(&glb(&json, &bin)).unwrap();
        let with = right_from_slice(&bytes).unwrap();
        let distance = max_joint_distance(with.anatomy(), without.anatomy());
        assert!(distance < 1e-5, "{distance} m");
        assert_eq!(with.mesh().triangles(), without.mesh().triangles());
    }

    #[test]
    fn the_left_rig_mirrors_the_right_one() {
        let left = load("left.glb", Side::Left).unwrap();
        let right = load("right.glb", Side::Right).unwrap();
        assert_eq!(
            left.mesh().positions().len(),
            right.mesh().positions().len()
        );
        // The two files are mirror images to a fraction of a millimetre, except that the artist
        // placed the left index metacarpal and knuckle 7.1 and 3.4 mm further from the wrist.
        let mut gaps = Vec::new();
        for joint in Joint::ALL {
            let gap = left
                .anatomy()
                .joint(joint)
                .distance(right.anatomy().joint(joint));
            gaps.push(format!("{} {:.2}", joint.name(), gap * 1e3));
            let tolerance = match joint {
                Joint::IndexFingerMetacarpal => 0.008,
                Joint::IndexFingerPhalanxProximal => 0.004,
                _ => 0.001,
            };
            assert!(gap < tolerance, "{joint:?}: {gap} m");
        }
        println!(
            "left (mirrored) vs right joint gaps in mm: {}",
            gaps.join(", ")
        );
        // The mirrored left mesh is wound outwards like the right one.
        assert!(left.mesh().signed_volume() > 0.0 && right.mesh().signed_volume() > 0.0);
        let volume_ratio = left.mesh().signed_volume() / right.mesh().signed_volume();
        assert!((0.95..1.05).contains(&volume_ratio), "{volume_ratio}");
    }

    #[test]
    fn loading_the_other_side_is_refused() {
        // How clearly the bind pose tells the sides apart.
        for (file, side) in [
            ("right.glb", Side::Right),
            ("left.glb", Side::Left),
            ("right.glb", Side::Left),
        ] {
            let bytes = fixture_bytes(file);
            let (document, blob) = parse_document(&bytes).unwrap();
            let buffers = load_buffers(&document, blob, None).unwrap();
            let skin = document.skins().next().unwrap();
            let rig = read_rig(&document, &skin, &buffers).unwrap();
            let joints = rig.joints.map(|p| side.mirror_point(p));
            let frame = HandFrame::of(&joints).unwrap();
            let joints = joints.map(|p| frame.local(p));
            let z = |j: Joint| joints[j.index()].z * 1e3;
            println!(
                "{file} as {side:?}: palmar offset {:.1} mm (thumb distal {:.1}, thumb tip {:.1}, index tip {:.1}, pinky tip {:.1} mm)",
                palmar_offset_m(&joints) * 1e3,
                -z(Joint::ThumbPhalanxDistal),
                -z(Joint::ThumbTip),
                -z(Joint::IndexFingerTip),
                -z(Joint::PinkyFingerTip),
            );
        }
        for (file, side, looks) in [
            ("right.glb", Side::Left, Side::Right),
            ("left.glb", Side::Right, Side::Left),
        ] {
            match load(file, side) {
                Err(RigImportError::WrongSide {
                    requested,
                    looks_like,
                }) => {
                    assert_eq!((requested, looks_like), (side, looks));
                }
                other => panic!("{file} as {side:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn rest_params_reproduce_the_bind_mesh_and_flexion_curls_towards_the_palm() {
        let template = Arc::new(load("right.glb", Side::Right).unwrap());
        let hand = HandModel::new(template.clone(), Side::Right, HandShape::CANONICAL).unwrap();
        let rest = hand.pose(&HandParams::default());
        for (posed, bind) in rest.vertices().iter().zip(template.mesh().positions()) {
            assert!(posed.distance(*bind) < 1e-12, "{posed:?} vs {bind:?}");
        }
        for (posed, bind) in rest
            .skeleton()
            .joint_positions()
            .iter()
            .zip(&template.anatomy().joints)
        {
            assert!(posed.distance(*bind) < 1e-12);
        }

        let mut params = HandParams::default();
        let flexion = HandPose::index_of("index_mcp_flexion").unwrap();
        params.pose.set_angle(flexion, 0.8).unwrap();
        let flexed = hand.pose(&params);
        let tip = Joint::IndexFingerTip.index();
        let (before, after) = (
            rest.skeleton().joint_positions()[tip],
            flexed.skeleton().joint_positions()[tip],
        );
        assert!(
            after.z < before.z - 0.03,
            "index tip {before:?} → {after:?}"
        );
        // The flesh follows: the vertex nearest the index tip goes palmar too, the pinky's stays.
        let nearest = |p: DVec3| {
            (0..hand.vertex_count())
                .min_by(|&a, &b| {
                    rest.vertex(a)
                        .distance(p)
                        .total_cmp(&rest.vertex(b).distance(p))
                })
                .unwrap()
        };
        let v = nearest(before);
        assert!(flexed.vertex(v).z < rest.vertex(v).z - 0.03);
        let pinky = nearest(rest.skeleton().joint_positions()[Joint::PinkyFingerTip.index()]);
        assert!(flexed.vertex(pinky).distance(rest.vertex(pinky)) < 1e-12);
    }

    #[test]
    fn vertex_jacobians_match_finite_differences() {
        let template = Arc::new(load("right.glb", Side::Right).unwrap());
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for side in Side::BOTH {
            let hand = HandModel::new(template.clone(), side, HandShape::CANONICAL).unwrap();
            for _ in 0..3 {
                let params = random_params(&mut rng, 1e-3);
                let posed = hand.pose(&params);
                for _ in 0..8 {
                    let v = rng.random_range(0..hand.vertex_count());
                    let numeric = numeric_jacobian(&params, |p| hand.pose(p).vertex(v));
                    assert_jacobians_agree(
                        &posed.vertex_jacobian(v),
                        &numeric,
                        &format!("{side:?} vertex {v}"),
                    );
                }
            }
        }
    }

    #[test]
    fn proportions_are_close_to_the_canonical_hand() {
        let rig = load("right.glb", Side::Right).unwrap();
        let rig = rig.anatomy();
        let canonical = Anatomy::canonical();
        // Digit length from its knuckle (the thumb: from its carpometacarpal joint) to its tip.
        let digit_length = |anatomy: &Anatomy, finger: Finger| {
            let chain = finger.joints();
            let first = usize::from(finger != Finger::Thumb);
            chain[first..]
                .windows(2)
                .map(|w| anatomy.joint(w[0]).distance(anatomy.joint(w[1])))
                .sum::<f64>()
        };
        let mut report = Vec::new();
        for finger in Finger::ALL {
            let ratio = digit_length(rig, finger) / digit_length(&canonical, finger);
            report.push(format!("{finger:?} {ratio:.3}"));
            // The artist's thumb is a quarter shorter than the canonical one (0.75): its
            // metacarpal (0.71) and its distal phalanx to the tip (0.51) are, see the printout.
            let bounds = if finger == Finger::Thumb {
                0.7..1.3
            } else {
                0.75..1.25
            };
            assert!(bounds.contains(&ratio), "{finger:?}: {ratio}");
        }
        let thumb_bones: Vec<String> = Finger::Thumb
            .joints()
            .windows(2)
            .map(|w| {
                let length = |a: &Anatomy| a.joint(w[0]).distance(a.joint(w[1]));
                format!("{:?} {:.3}", w[0], length(rig) / length(&canonical))
            })
            .collect();
        println!("thumb bones rig / canonical: {}", thumb_bones.join(", "));
        let palm = |a: &Anatomy| a.joint(Joint::MiddleFingerPhalanxProximal).length();
        let breadth = |a: &Anatomy| {
            a.joint(Joint::IndexFingerPhalanxProximal)
                .distance(a.joint(Joint::PinkyFingerPhalanxProximal))
        };
        let length = |a: &Anatomy| a.joint(Joint::MiddleFingerTip).length();
        for (what, ratio) in [
            ("palm length", palm(rig) / palm(&canonical)),
            ("knuckle breadth", breadth(rig) / breadth(&canonical)),
            ("hand length", length(rig) / length(&canonical)),
        ] {
            report.push(format!("{what} {ratio:.3}"));
            assert!((0.75..1.25).contains(&ratio), "{what}: {ratio}");
        }
        println!("rig / canonical: {}", report.join(", "));
    }

    #[test]
    fn respelled_and_prefixed_joint_names_load_the_same_hand() {
        let bytes = fixture_bytes("right.glb");
        let (mut json, bin) = chunks(&bytes);
        for node in json["nodes"].as_array_mut().unwrap() {
            if let Some(Value::String(name)) = node.get_mut("name")
                && Joint::from_name(name).is_some()
            {
                *name = format!("b_r_{}", name.replace('-', "_").to_uppercase());
            }
        }
        let renamed = right_from_slice(&glb(&json, &bin)).unwrap();
        let original = right_from_slice(&bytes).unwrap();
        assert_eq!(renamed, original);
    }

    #[test]
    fn a_renamed_joint_is_reported_missing() {
        // Patch the name inside the JSON chunk, keeping its length.
        let mut bytes = fixture_bytes("right.glb");
        let needle = b"\"index-finger-tip\"";
        let at = bytes
            .windows(needle.len())
            .position(|w| w == needle)
            .unwrap();
        bytes[at + 16] = b'x';
        match right_from_slice(&bytes) {
            Err(RigImportError::MissingJoints { missing }) => {
                assert_eq!(missing, ["index-finger-tip"])
            }
            other => panic!("{other:?}"),
        }
        // And a second joint of the same name is ambiguous.
        let (mut json, bin) = chunks(&fixture_bytes("right.glb"));
        json["nodes"][9]["name"] = json!("index-finger-phalanx-distal");
        assert!(matches!(
            right_from_slice(&glb(&json, &bin)),
            Err(RigImportError::DuplicateJoint {
                joint: "index-finger-phalanx-distal",
                ..
            })
        ));
    }

    #[test]
    fn weight_on_extra_bones_and_tips_goes_to_webxr_bones() {
        let bytes = fixture_bytes("right.glb");
        let (mut json, mut bin) = chunks(&bytes);
        let original = right_from_slice(&bytes).unwrap();
        // A 26th skin joint (a nail bone, say) under the index distal phalanx. The inverse bind
        // matrices are the last bytes of the buffer, so one more fits at the end.
        let distal = json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .position(|n| n["name"] == "index-finger-phalanx-distal")
            .unwrap();
        let nail = json["nodes"].as_array().unwrap().len();
        json["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "name": "index_nail" }));
        json["nodes"][distal]["children"] = json!([nail]);
        json["skins"][0]["joints"]
            .as_array_mut()
            .unwrap()
            .push(json!(nail));
        let ibm = json["skins"][0]["inverseBindMatrices"].as_u64().unwrap() as usize;
        let view = json["accessors"][ibm]["bufferView"].as_u64().unwrap() as usize;
        let view_end = json["bufferViews"][view]["byteOffset"].as_u64().unwrap()
            + json["bufferViews"][view]["byteLength"].as_u64().unwrap();
        assert_eq!(view_end, json["buffers"][0]["byteLength"].as_u64().unwrap());
        bin.truncate(view_end as usize);
        for x in DMat4::IDENTITY.to_cols_array() {
            bin.extend_from_slice(&(x as f32).to_le_bytes());
        }
        json["accessors"][ibm]["count"] = json!(26);
        json["bufferViews"][view]["byteLength"] = json!(1664);
        json["buffers"][0]["byteLength"] = json!(view_end + 64);

        // Vertex 0 gets its first share painted on the nail; vertex 1 all of its on the nail.
        let joints_view = json["accessors"][3]["bufferView"].as_u64().unwrap() as usize;
        let weights_view = json["accessors"][4]["bufferView"].as_u64().unwrap() as usize;
        assert_eq!(json["accessors"][3]["componentType"], 5121);
        let joints_at = json["bufferViews"][joints_view]["byteOffset"]
            .as_u64()
            .unwrap() as usize;
        let weights_at = json["bufferViews"][weights_view]["byteOffset"]
            .as_u64()
            .unwrap() as usize;
        bin[joints_at] = 25;
        bin[joints_at + 4..joints_at + 8].copy_from_slice(&[25, 25, 25, 25]);
        // Vertex 2 keeps only weight on the index tip joint (index 9 in this file's skin).
        assert_eq!(json["nodes"][9]["name"], "index-finger-tip");
        bin[joints_at + 8..joints_at + 12].copy_from_slice(&[9, 9, 9, 9]);
        // Vertex 3 has no weight at all.
        for b in &mut bin[weights_at + 48..weights_at + 64] {
            *b = 0;
        }
        let template = right_from_slice(&glb(&json, &bin)).unwrap();
        let of = |t: &HandTemplate, v: usize| t.weights().of(v).to_vec();

        // Vertex 0: the nail's share joins the distal phalanx.
        let raw = {
            let j = &bin[joints_at..joints_at + 4];
            let w: Vec<f64> = bin[weights_at..weights_at + 16]
                .chunks_exact(4)
                .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap())))
                .collect();
            let skin: Vec<Option<Joint>> = json["skins"][0]["joints"]
                .as_array()
                .unwrap()
                .iter()
                .map(|n| {
                    json["nodes"][n.as_u64().unwrap() as usize]["name"]
                        .as_str()
                        .and_then(Joint::from_name)
                })
                .collect();
            j.iter()
                .zip(w)
                .filter(|(_, w)| *w > 0.0)
                .map(|(&s, w)| {
                    let joint = skin[s as usize].unwrap_or(Joint::IndexFingerPhalanxDistal);
                    (carrying_bone(joint), w)
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(of(&template, 0), blend(&raw).unwrap());
        let only = |joint| vec![Influence { joint, weight: 1.0 }];
        assert_eq!(of(&template, 1), only(Joint::IndexFingerPhalanxDistal));
        assert_eq!(of(&template, 2), only(Joint::IndexFingerPhalanxDistal));
        // Vertex 3 follows its nearest bone; the others are untouched.
        let p = template.mesh().positions()[3];
        assert_eq!(
            of(&template, 3),
            vec![nearest_bone(&template.anatomy().joints, p)]
        );
        for v in 4..template.weights().len() {
            assert_eq!(of(&template, v), of(&original, v));
        }
    }

    #[test]
    fn blending_merges_keeps_four_and_renormalises() {
        use Joint::*;
        let raw = [
            (IndexFingerPhalanxDistal, 0.2),
            (Wrist, 0.05),
            (IndexFingerPhalanxDistal, 0.2),
            (IndexFingerPhalanxIntermediate, 0.3),
            (MiddleFingerMetacarpal, 0.1),
            (IndexFingerMetacarpal, 0.1),
        ];
        let blended = blend(&raw).unwrap();
        let joints: Vec<Joint> = blended.iter().map(|i| i.joint).collect();
        assert_eq!(
            joints,
            [
                IndexFingerPhalanxDistal,
                IndexFingerPhalanxIntermediate,
                IndexFingerMetacarpal,
                MiddleFingerMetacarpal
            ]
        );
        assert!((blended[0].weight - 0.4 / 0.9).abs() < 1e-12);
        assert!((blended.iter().map(|i| i.weight).sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(blend(&[(Wrist, 0.0)]), None);
        assert_eq!(blend(&[]), None);
        assert_eq!(carrying_bone(ThumbTip), ThumbPhalanxDistal);
        assert_eq!(carrying_bone(Wrist), Wrist);
    }

    #[test]
    fn an_external_buffer_is_read_beside_the_file_but_not_from_bytes() {
        let bytes = fixture_bytes("right.glb");
        let (mut json, bin) = chunks(&bytes);
        json["buffers"][0]["uri"] = json!("hand%20data.bin");
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("hand data.bin"), &bin).unwrap();
        let path = dir.path().join("hand.gltf");
        std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
        assert_eq!(
            load_rigged_hand(&path, Side::Right).unwrap(),
            right_from_slice(&bytes).unwrap()
        );

        let text = serde_json::to_vec(&json).unwrap();
        assert!(matches!(
            right_from_slice(&text),
            Err(RigImportError::ExternalBuffer { buffer: 0, .. })
        ));
        std::fs::remove_file(dir.path().join("hand data.bin")).unwrap();
        assert!(matches!(
            load_rigged_hand(&path, Side::Right),
            Err(RigImportError::ExternalBuffer { buffer: 0, .. })
        ));
        assert!(matches!(
            load_rigged_hand(&dir.path().join("absent.glb"), Side::Right),
            Err(RigImportError::Io { .. })
        ));
    }

    #[test]
    fn a_gltf_with_an_embedded_buffer_loads_from_bytes() {
        fn base64(bytes: &[u8]) -> String {
            const ALPHABET: &[u8; 64] =
                b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
            let mut out = String::new();
            for group in bytes.chunks(3) {
                let word = group
                    .iter()
                    .enumerate()
                    .fold(0u32, |w, (i, &b)| w | u32::from(b) << (16 - 8 * i));
                for k in 0..4 {
                    out.push(if k <= group.len() {
                        char::from(ALPHABET[(word >> (18 - 6 * k)) as usize & 63])
                    } else {
                        '='
                    });
                }
            }
            out
        }
        let bytes = fixture_bytes("right.glb");
        let (mut json, bin) = chunks(&bytes);
        json["buffers"][0]["uri"] = json!(format!(
            "data:application/octet-stream;base64,{}",
            base64(&bin)
        ));
        let text = serde_json::to_vec(&json).unwrap();
        assert_eq!(
            right_from_slice(&text).unwrap(),
            right_from_slice(&bytes).unwrap()
        );
    }

    #[test]
    fn truncated_and_garbage_bytes_are_errors() {
        let bytes = fixture_bytes("right.glb");
        assert!(matches!(
            right_from_slice(&bytes[..100]),
            Err(RigImportError::TruncatedGlb {
                declared_bytes: 94004,
                available_bytes: 100
            })
        ));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let garbage: Vec<u8> = (0..4096).map(|_| rng.random()).collect();
        assert!(matches!(
            right_from_slice(&garbage),
            Err(RigImportError::InvalidGltf { .. })
        ));
        assert!(matches!(
            right_from_slice(&[]),
            Err(RigImportError::InvalidGltf { .. })
        ));
        assert!(matches!(
            right_from_slice(b"glTF"),
            Err(RigImportError::TruncatedGlb { .. })
        ));
        // A header declaring fewer bytes than itself, and a chunk longer than the file.
        let mut short = bytes[..12].to_vec();
        short[8..12].copy_from_slice(&4u32.to_le_bytes());
        assert!(right_from_slice(&short).is_err());
        let mut long_chunk = bytes.clone();
        long_chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            right_from_slice(&long_chunk),
            Err(RigImportError::TruncatedGlb { .. })
        ));
        // Cut anywhere, the file gives an error.
        for len in (0..bytes.len()).step_by(389) {
            assert!(right_from_slice(&bytes[..len]).is_err(), "cut at {len}");
        }
    }

    /// An edit of a glTF document.
    type Edit = Box<dyn Fn(&mut Value)>;

    #[test]
    fn corrupted_files_never_panic() {
        let bytes = fixture_bytes("right.glb");
        let (json, bin) = chunks(&bytes);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        // Random bytes flipped anywhere (mostly in the BIN chunk: the JSON then rarely parses).
        for _ in 0..200 {
            let mut corrupt = bytes.clone();
            for _ in 0..rng.random_range(1..8) {
                let at = rng.random_range(0..corrupt.len());
                corrupt[at] = rng.random();
            }
            let _ = right_from_slice(&corrupt);
        }
        // Lies the validator lets through, each of which must be an error.
        let edits: Vec<(&str, Edit)> = vec![
            (
                "huge count",
                Box::new(|j| j["accessors"][0]["count"] = json!(u32::MAX)),
            ),
            (
                "offset past view",
                Box::new(|j| j["accessors"][0]["byteOffset"] = json!(1 << 30)),
            ),
            (
                "stride below element",
                Box::new(|j| j["bufferViews"][0]["byteStride"] = json!(4)),
            ),
            (
                "view past buffer",
                Box::new(|j| j["bufferViews"][4]["byteLength"] = json!(1 << 30)),
            ),
            (
                "position as scalar",
                Box::new(|j| j["accessors"][0]["type"] = json!("SCALAR")),
            ),
            (
                "weights as vec2",
                Box::new(|j| j["accessors"][4]["type"] = json!("VEC2")),
            ),
            (
                "float indices",
                Box::new(|j| j["accessors"][5]["componentType"] = json!(5126)),
            ),
            (
                "short joints",
                Box::new(|j| j["accessors"][3]["count"] = json!(10)),
            ),
            (
                "matrix of bytes",
                Box::new(|j| j["accessors"][6]["componentType"] = json!(5121)),
            ),
            (
                "few matrices",
                Box::new(|j| j["accessors"][6]["count"] = json!(3)),
            ),
            (
                "sparse",
                Box::new(|j| {
                    j["accessors"][0]["sparse"] = json!({
                        "count": 1,
                        "indices": { "bufferView": 5, "componentType": 5123 },
                        "values": { "bufferView": 0 }
                    })
                }),
            ),
            (
                "points",
                Box::new(|j| j["meshes"][0]["primitives"][0]["mode"] = json!(0)),
            ),
            (
                "no weights",
                Box::new(|j| {
                    j["meshes"][0]["primitives"][0]["attributes"]
                        .as_object_mut()
                        .unwrap()
                        .remove("WEIGHTS_0");
                }),
            ),
            (
                "joints_1 alone",
                Box::new(|j| j["meshes"][0]["primitives"][0]["attributes"]["JOINTS_1"] = json!(3)),
            ),
            (
                "no skinned node",
                Box::new(|j| {
                    j["nodes"][25].as_object_mut().unwrap().remove("skin");
                }),
            ),
            (
                "no skin",
                Box::new(|j| {
                    j.as_object_mut().unwrap().remove("skins");
                    j["nodes"][25].as_object_mut().unwrap().remove("skin");
                }),
            ),
            (
                "buffer too short",
                Box::new(|j| j["buffers"][0]["byteLength"] = json!(1 << 20)),
            ),
            (
                "collapsed hand",
                Box::new(|j| {
                    j["skins"][0]
                        .as_object_mut()
                        .unwrap()
                        .remove("inverseBindMatrices");
                    for n in j["nodes"].as_array_mut().unwrap() {
                        n.as_object_mut().unwrap().remove("translation");
                    }
                }),
            ),
            (
                "index and pinky swapped",
                Box::new(|j| {
                    for node in j["nodes"].as_array_mut().unwrap() {
                        let name = node["name"].as_str().unwrap_or_default();
                        let swapped = if name.starts_with("index") {
                            name.replacen("index", "pinky", 1)
                        } else {
                            name.replacen("pinky", "index", 1)
                        };
                        node["name"] = json!(swapped);
                    }
                }),
            ),
            (
                "centimetres",
                Box::new(|j| {
                    j["skins"][0]
                        .as_object_mut()
                        .unwrap()
                        .remove("inverseBindMatrices");
                    j["nodes"][26]["scale"] = json!([100.0, 100.0, 100.0]);
                }),
            ),
        ];
        for (what, edit) in &edits {
            let mut edited = json.clone();
            edit(&mut edited);
            let result = right_from_slice(&glb(&edited, &bin));
            assert!(result.is_err(), "{what}: loaded");
            println!("{what}: {}", result.err().unwrap());
        }
        // A cyclic hierarchy (which validation lets through) does not hang the node walk.
        let mut cyclic = json.clone();
        cyclic["skins"][0]
            .as_object_mut()
            .unwrap()
            .remove("inverseBindMatrices");
        cyclic["nodes"][0]["children"] = json!([26]);
        let _ = right_from_slice(&glb(&cyclic, &bin));
    }

    #[test]
    fn hand_written_gltf_without_a_rig_is_refused() {
        let no_skin =
            br#"{"asset":{"version":"2.0"},"nodes":[{"name":"wrist"}],"scenes":[{"nodes":[0]}]}"#;
        assert!(matches!(
            right_from_slice(no_skin),
            Err(RigImportError::NoSkin)
        ));
        let few_joints = br#"{"asset":{"version":"2.0"},
            "nodes":[{"name":"wrist"},{"name":"Right_Thumb_Tip"},{"name":"elbow"}],
            "skins":[{"joints":[0,1,2]}]}"#;
        match right_from_slice(few_joints) {
            Err(RigImportError::MissingJoints { missing }) => {
                assert_eq!(missing.len(), 23);
                assert!(!missing.contains(&"wrist") && !missing.contains(&"thumb-tip"));
                assert!(missing.contains(&"pinky-finger-tip"));
            }
            other => panic!("{other:?}"),
        }
        let dangling =
            br#"{"asset":{"version":"2.0"},"nodes":[{"name":"wrist"}],"skins":[{"joints":[7]}]}"#;
        assert!(matches!(
            right_from_slice(dangling),
            Err(RigImportError::InvalidGltf { .. })
        ));
        // The `gltf` crate's validation indexed the missing accessor and panicked.
        let no_accessor =
            br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]}"#;
        match right_from_slice(no_accessor) {
            Err(RigImportError::InvalidGltf { reason }) => {
                assert!(reason.contains("POSITION is accessor 0"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }
}
