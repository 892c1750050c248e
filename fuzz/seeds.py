#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (run once; the seeds are committed).

Needs numpy (for the clip seed) and a captured dataset for the clip and manifest seeds:
    python3 fuzz/seeds.py /path/to/capture
"""
import io, json, struct, sys
from pathlib import Path

import numpy as np

here = Path(__file__).parent / "corpus"
capture = Path(sys.argv[1])

def write(target, name, data):
    (here / target / name).write_bytes(data if isinstance(data, bytes) else data.encode())

# OBJ: a closed tetrahedron and cube of hand size, one with normals and quads.
tetra = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
write("obj", "tetrahedron.obj", tetra)
cube_v = [(x, y, z) for x in (0, 0.08) for y in (0, 0.08) for z in (0, 0.08)]
cube = "".join(f"v {x} {y} {z}\n" for x, y, z in cube_v)
cube += "vn 0 0 1\n# quads, 1-based\nf 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n"
write("obj", "cube.obj", cube)

# glb: the tetrahedron as one indexed primitive.
positions = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]], np.float32)
indices = np.array([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3], np.uint16)
blob = positions.tobytes() + indices.tobytes()
gltf = {
    "asset": {"version": "2.0"},
    "buffers": [{"byteLength": len(blob)}],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": 48},
        {"buffer": 0, "byteOffset": 48, "byteLength": 24},
    ],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
         "min": [0, 0, 0], "max": [0.1, 0.1, 0.1]},
        {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"},
    ],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "nodes": [{"mesh": 0}],
    "scenes": [{"nodes": [0]}],
}
text = json.dumps(gltf).encode()
text += b" " * (-len(text) % 4)
blob += b"\0" * (-len(blob) % 4)
body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(blob), 0x004E4942) + blob
write("gltf", "tetrahedron.glb", struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)

# Drawn paths: CSV with a comment, JSON.
write("trajectory", "arc.csv", "# x,y,z\n" + "".join(
    f"{0.3 * np.cos(a):.4f},1.1,{-0.4 + 0.3 * np.sin(a):.4f}\n" for a in np.linspace(0, 3, 12)))
write("trajectory", "line.json", json.dumps([[0, 1, -0.4], [0.2, 1.1, -0.4], [0.4, 1.0, -0.3]]))

# Dataset: a real clip cut to 4 frames, and the manifest's head with two clips.
clip = np.load(sorted((capture / "clips").glob("*.npz"))[0])
arrays = {}
for key in clip.files:
    value = clip[key]
    arrays[key] = value[:4] if value.ndim > 0 and value.shape[0] == 120 else value
buffer = io.BytesIO()
np.savez(buffer, **arrays)
write("dataset", "clip_4_frames.npz", buffer.getvalue())
manifest = json.loads((capture / "manifest.json").read_text())
manifest["clips"] = manifest["clips"][:2]
manifest["subjects"] = manifest["subjects"][:1]
write("dataset", "manifest.json", json.dumps(manifest))

# Weights: selector byte (network << 1 | half), then the mutated half. Configs only: the
# weight files are megabytes, which libFuzzer mutates poorly.
for index, name in enumerate(["traj", "hand", "contact", "ratio", "traj_no_mass"]):
    config = (Path(__file__).parent.parent / "assets/weights" / name / "config.json").read_bytes()
    write("weights", f"{name}_config.bin", bytes([index << 1]) + config)
