//! The BIN chunk with its buffer views and accessors, and the GLB container around the JSON.

use serde_json::{Value, json};

use crate::PipelineError;

pub(super) const FLOAT: u32 = 5126;
pub(super) const UNSIGNED_BYTE: u32 = 5121;
pub(super) const UNSIGNED_SHORT: u32 = 5123;
pub(super) const UNSIGNED_INT: u32 = 5125;
pub(super) const ARRAY_BUFFER: u32 = 34962;
pub(super) const ELEMENT_ARRAY_BUFFER: u32 = 34963;

pub(super) const GLB_MAGIC: &[u8; 4] = b"glTF";
pub(super) const GLB_VERSION: u32 = 2;
pub(super) const CHUNK_JSON: u32 = 0x4E4F_534A;
pub(super) const CHUNK_BIN: u32 = 0x004E_4942;

/// Shapes of accessor elements.
#[derive(Debug, Clone, Copy)]
pub(super) enum Kind {
    Scalar,
    Vec3,
    Vec4,
    Mat4,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Scalar => "SCALAR",
            Kind::Vec3 => "VEC3",
            Kind::Vec4 => "VEC4",
            Kind::Mat4 => "MAT4",
        }
    }

    fn components(self) -> usize {
        match self {
            Kind::Scalar => 1,
            Kind::Vec3 => 3,
            Kind::Vec4 => 4,
            Kind::Mat4 => 16,
        }
    }
}

/// The BIN chunk being filled, with the buffer views and accessors that describe it. Every view
/// starts on a 4-byte boundary and holds one tightly packed accessor, so no view needs a stride.
#[derive(Default)]
pub(super) struct Binary {
    pub(super) bytes: Vec<u8>,
    pub(super) views: Vec<Value>,
    pub(super) accessors: Vec<Value>,
}

impl Binary {
    /// An accessor of `f32` values, with per-component bounds if asked (glTF requires them
    /// for `POSITION` and animation inputs). The bounds are written as the exact 64-bit value
    /// of each stored `f32`, so that a validator comparing them with the data finds equality
    /// whether it rounds the JSON to 32 bits or not.
    pub(super) fn floats(
        &mut self,
        values: &[f32],
        kind: Kind,
        target: Option<u32>,
        bounds: bool,
    ) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let accessor = self.raw(&bytes, FLOAT, kind, target);
        if bounds {
            let width = kind.components();
            let mut min = vec![f32::INFINITY; width];
            let mut max = vec![f32::NEG_INFINITY; width];
            for element in values.chunks_exact(width) {
                for (c, &v) in element.iter().enumerate() {
                    min[c] = min[c].min(v);
                    max[c] = max[c].max(v);
                }
            }
            let exact = |v: Vec<f32>| v.into_iter().map(f64::from).collect::<Vec<f64>>();
            self.accessors[accessor]["min"] = json!(exact(min));
            self.accessors[accessor]["max"] = json!(exact(max));
        }
        accessor
    }

    /// A new view on `bytes` and one accessor over all of it.
    pub(super) fn raw(
        &mut self,
        bytes: &[u8],
        component: u32,
        kind: Kind,
        target: Option<u32>,
    ) -> usize {
        let component_bytes = match component {
            UNSIGNED_BYTE => 1,
            UNSIGNED_SHORT => 2,
            _ => 4,
        };
        let count = bytes.len() / (component_bytes * kind.components());
        self.bytes.resize(self.bytes.len().next_multiple_of(4), 0);
        let mut view = json!({
            "buffer": 0,
            "byteOffset": self.bytes.len(),
            "byteLength": bytes.len(),
        });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.bytes.extend_from_slice(bytes);
        self.views.push(view);
        self.accessors.push(json!({
            "bufferView": self.views.len() - 1,
            "componentType": component,
            "count": count,
            "type": kind.name(),
        }));
        self.accessors.len() - 1
    }
}

/// The GLB container: 12-byte header, the JSON chunk padded with spaces and the BIN chunk
/// padded with zeros, each to a multiple of 4 bytes as the container requires.
pub(super) fn pack(json: &[u8], bin: &[u8]) -> Result<Vec<u8>, PipelineError> {
    let padded = |n: usize| n.next_multiple_of(4);
    let total = 12 + 8 + padded(json.len()) + 8 + padded(bin.len());
    let too_big = || PipelineError::Export {
        reason: format!("{total} bytes do not fit a GLB's 32-bit length"),
    };
    let word = |n: usize| {
        u32::try_from(n)
            .map(u32::to_le_bytes)
            .map_err(|_| too_big())
    };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&GLB_VERSION.to_le_bytes());
    out.extend_from_slice(&word(total)?);
    for (chunk, kind, fill) in [(json, CHUNK_JSON, b' '), (bin, CHUNK_BIN, 0u8)] {
        out.extend_from_slice(&word(padded(chunk.len()))?);
        out.extend_from_slice(&kind.to_le_bytes());
        out.extend_from_slice(chunk);
        out.resize(padded(out.len()), fill);
    }
    Ok(out)
}
