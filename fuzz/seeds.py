#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (run once; the seeds are committed).

Needs numpy, a captured dataset for the clip and manifest seeds, and a clip that
`macs generate --mass 2 --action hold --out clip.glb` wrote, whose hands seed the rig target:
    python3 fuzz/seeds.py /path/to/capture /path/to/clip.glb
"""
import io, json, struct, sys
from pathlib import Path

import numpy as np

here = Path(__file__).parent / "corpus"
capture = Path(sys.argv[1])
clip_glb = Path(sys.argv[2])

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

# Motion records: three frames of a lift with four contact values per hand, as JSON and as
# NPZ (the same values, which are f32 in both files).
frames, vertices = 3, 4
rest = [0.0, 0.0, 0.0, 1.0]
def hand(x):
    return {
        "keypoints_m": [[[x + 0.01 * j, 1.0 + 0.01 * f, -0.3] for j in range(21)] for f in range(frames)],
        "contact_probabilities": [[0.0, 0.25, 0.5, 1.0] for _ in range(frames)],
        "wrist_translation_m": [[x, 1.0 + 0.01 * f, -0.3] for f in range(frames)],
        "wrist_rotation_xyzw": [rest] * frames,
        "joint_angles_rad": [[0.1 * f] * 23 for f in range(frames)],
        "keypoint_error_mm": [2.0] * frames,
        "max_penetration_mm": [0.0] * frames,
    }
record = {
    "format": "macs-motion", "version": 1, "fps": 30.0, "frames": frames, "mass_kg": 2.0,
    "action": "lift", "seed": 0, "object": "sphere", "warnings": ["a test"],
    "object_translation_m": [[0.0, 1.0 + 0.01 * f, -0.3] for f in range(frames)],
    "object_rotation_xyzw": [rest] * frames,
    "left": hand(-0.15), "right": hand(0.15),
}
write("record", "lift_3_frames.json", json.dumps(record))
def stacked(key):
    return np.array([[record[side][key][f] for side in ("left", "right")] for f in range(frames)], np.float32)
npz = {
    "format_version": np.array(1, np.uint32), "fps": np.array(30.0), "frames": np.array(frames, np.uint64),
    "mass_kg": np.array(2.0), "action": np.array(2, np.uint8), "seed": np.array(0, np.uint64),
    "object": np.frombuffer(b"sphere", np.uint8), "warnings": np.frombuffer(b"a test", np.uint8),
    "object_translation_m": np.array(record["object_translation_m"], np.float32),
    "object_rotation_xyzw": np.array(record["object_rotation_xyzw"], np.float32),
}
for key in ["keypoints_m", "contact_probabilities", "wrist_translation_m", "wrist_rotation_xyzw",
            "joint_angles_rad", "keypoint_error_mm", "max_penetration_mm"]:
    npz[key] = stacked(key)
buffer = io.BytesIO()
np.savez(buffer, **npz)
write("record", "lift_3_frames.npz", buffer.getvalue())

# Rigged hands: the clip's two skinned hands without its animation and object, so the file is
# the rig alone (libFuzzer mutates small inputs best).
data = clip_glb.read_bytes()
json_length = struct.unpack_from("<I", data, 12)[0]
document = json.loads(data[20:20 + json_length])
old_bin = data[20 + json_length + 8:]
document.pop("animations", None)
hands = [i for i, node in enumerate(document["nodes"]) if node.get("name", "").endswith("-hand")]
kept_meshes = sorted({document["nodes"][i]["mesh"] for i in hands})
document["nodes"] = [
    {k: v for k, v in node.items() if k != "mesh" or v in kept_meshes} for node in document["nodes"]
]
used = set()
for m in kept_meshes:
    for primitive in document["meshes"][m]["primitives"]:
        used.update(primitive["attributes"].values())
        if "indices" in primitive:
            used.add(primitive["indices"])
for skin in document.get("skins", []):
    used.add(skin["inverseBindMatrices"])
accessor_map, accessors, views, blob = {}, [], [], b""
for old in sorted(used):
    accessor = dict(document["accessors"][old])
    view = document["bufferViews"][accessor["bufferView"]]
    start = view.get("byteOffset", 0)
    views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": view["byteLength"]})
    blob += old_bin[start:start + view["byteLength"]]
    blob += b"\0" * (-len(blob) % 4)
    accessor["bufferView"] = len(views) - 1
    accessor_map[old] = len(accessors)
    accessors.append(accessor)
meshes = []
mesh_map = {}
for m in kept_meshes:
    mesh = document["meshes"][m]
    for primitive in mesh["primitives"]:
        primitive["attributes"] = {k: accessor_map[v] for k, v in primitive["attributes"].items()}
        if "indices" in primitive:
            primitive["indices"] = accessor_map[primitive["indices"]]
    mesh_map[m] = len(meshes)
    meshes.append(mesh)
for node in document["nodes"]:
    if "mesh" in node:
        node["mesh"] = mesh_map[node["mesh"]]
for skin in document.get("skins", []):
    skin["inverseBindMatrices"] = accessor_map[skin["inverseBindMatrices"]]
document.update(accessors=accessors, bufferViews=views, meshes=meshes,
                buffers=[{"byteLength": len(blob)}])
text = json.dumps(document, separators=(",", ":")).encode()
text += b" " * (-len(text) % 4)
body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(blob), 0x004E4942) + blob
write("rig", "hands.glb", struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
