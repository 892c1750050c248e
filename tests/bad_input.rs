//! Bad input to the library: every case is an `Err` with a message that names the problem,
//! never a panic and never a motion made of nonsense.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::OnceLock;

use macs::core::action::Action;
use macs::{ObjectShape, Pipeline, PipelineError, Request};

fn pipeline() -> &'static Pipeline {
    static PIPELINE: OnceLock<Pipeline> = OnceLock::new();
    PIPELINE.get_or_init(|| Pipeline::load_default().unwrap())
}

fn synthesize(request: &Request) -> Result<macs::Motion, PipelineError> {
    pipeline().synthesize(request)
}

#[test]
fn masses_that_are_not_physical_or_far_outside_the_capture_are_refused() {
    for mass_kg in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let error = synthesize(&Request::new(mass_kg, Action::Lift)).unwrap_err();
        assert!(
            matches!(error, PipelineError::InvalidMass { .. }),
            "{mass_kg}: {error}"
        );
        assert!(error.to_string().contains("finite and positive"), "{error}");
    }
    for mass_kg in [1e9, 1e-9, 1000.0, 0.001] {
        let error = synthesize(&Request::new(mass_kg, Action::Lift)).unwrap_err();
        assert!(
            matches!(error, PipelineError::MassOutOfRange { .. }),
            "{mass_kg}: {error}"
        );
        assert!(error.to_string().contains("kilograms"), "{error}");
    }
}

#[test]
fn trajectories_that_cannot_be_followed_are_refused_wide_ones_warned_and_long_ones_resampled() {
    let with_path = |path: Vec<[f64; 3]>| Request {
        trajectory: Some(path),
        ..Request::new(1.0, Action::Move)
    };
    let point = [0.0, 1.1, -0.4];
    for (name, path) in [
        ("empty", vec![]),
        ("one point", vec![point]),
        ("identical points", vec![point; 50]),
        ("NaN", vec![point, [f64::NAN, 1.1, -0.4]]),
        ("infinite", vec![point, [0.0, f64::INFINITY, -0.4]]),
    ] {
        let error = synthesize(&with_path(path)).unwrap_err();
        assert!(
            matches!(error, PipelineError::InvalidTrajectory { .. }),
            "{name}: {error}"
        );
    }
    // The same 40 cm line drawn in centimetres: refused, with a hint about the unit.
    let centimetres = vec![[-20.0, 110.0, -40.0], [20.0, 110.0, -40.0]];
    let error = synthesize(&with_path(centimetres)).unwrap_err();
    assert!(
        matches!(error, PipelineError::InvalidTrajectory { .. })
            && error.to_string().contains("is the unit metres?"),
        "{error}"
    );
    // A 1.6 m line reaches further than any training clip: synthesized, with a warning.
    let wide = synthesize(&with_path(vec![[-0.8, 1.1, -0.4], [0.8, 1.1, -0.4]])).unwrap();
    assert_eq!(wide.warnings.len(), 1, "{:?}", wide.warnings);
    assert!(
        wide.warnings[0].contains("extrapolation"),
        "{:?}",
        wide.warnings
    );
    // A million points along a 30 cm line: resampled like any other path.
    let million: Vec<[f64; 3]> = (0..1_000_000)
        .map(|i| [0.3 * f64::from(i) / 1e6 - 0.15, 1.1, -0.4])
        .collect();
    let motion = synthesize(&with_path(million)).unwrap();
    assert_eq!(motion.frame_count(), 120);
}

/// A tetrahedron of edge `size` wound outward (or inward), as OBJ text.
fn tetrahedron(size: f64, outward: bool) -> String {
    let faces = if outward {
        "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    } else {
        "f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n"
    };
    format!("v 0 0 0\nv {size} 0 0\nv 0 {size} 0\nv 0 0 {size}\n{faces}")
}

fn mesh_error(dir: &Path, name: &str, contents: &[u8]) -> PipelineError {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    let request = Request {
        object: ObjectShape::Mesh(path),
        ..Request::new(1.0, Action::Hold)
    };
    synthesize(&request).unwrap_err()
}

#[test]
fn meshes_that_cannot_be_read_or_held_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let open_box = "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nv 0 0 0.1\nv 0.1 0 0.1\n\
                    v 0.1 0.1 0.1\nv 0 0.1 0.1\nf 1 4 3 2\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    let fin = format!("{}f 1 2 3\n", tetrahedron(0.1, true));
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.obj", b"".to_vec(), "empty"),
        ("comments.obj", b"# nothing here\n".to_vec(), "no mesh"),
        ("open.obj", open_box.as_bytes().to_vec(), "open"),
        ("fin.obj", fin.into_bytes(), "not manifold"),
        (
            "flat.obj",
            b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n".to_vec(),
            "degenerate",
        ),
        (
            "nan.obj",
            b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
            "finite",
        ),
        ("words.obj", b"v a b c\nf 1 2 3\n".to_vec(), "line 1"),
        (
            "huge.obj",
            tetrahedron(1e30, true).into_bytes(),
            "in metres",
        ),
        (
            "millimetres.obj",
            tetrahedron(100.0, true).into_bytes(),
            "in metres",
        ),
        (
            "inside_out.obj",
            tetrahedron(0.1, false).into_bytes(),
            "inside out",
        ),
        ("index.obj", b"v 0 0 0\nf 1 2 3\n".to_vec(), "index"),
        (
            "truncated.glb",
            b"glTF\x02\x00\x00\x00\xe8\x03\x00\x00".to_vec(),
            "truncated",
        ),
        (
            "nothing.gltf",
            br#"{"asset":{"version":"2.0"}}"#.to_vec(),
            "no mesh",
        ),
        (
            "external.gltf",
            br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"gone.bin","byteLength":36}],
                "bufferViews":[{"buffer":0,"byteLength":36}],
                "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                              "min":[0,0,0],"max":[1,1,0]}],
                "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]}"#
                .to_vec(),
            "gone.bin",
        ),
        ("mesh.stl", b"solid x\nendsolid x\n".to_vec(), "format"),
    ];
    for (name, contents, expected) in cases {
        let error = mesh_error(dir, name, &contents).to_string();
        assert!(
            error.contains(name),
            "{name}: the message names the file: {error}"
        );
        assert!(
            error.to_lowercase().contains(expected),
            "{name}: expected “{expected}” in: {error}"
        );
    }
    let missing = Request {
        object: ObjectShape::Mesh(dir.join("missing.obj")),
        ..Request::new(1.0, Action::Hold)
    };
    let error = synthesize(&missing).unwrap_err().to_string();
    assert!(error.contains("missing.obj"), "{error}");
}

#[test]
fn mass_guidance_beyond_the_plausible_is_refused() {
    use macs::core::diffusion::GuidanceScale;
    let guided = |weight: f32| {
        let scale = GuidanceScale::new(weight).unwrap();
        Pipeline::load_default().unwrap().with_mass_guidance(scale)
    };
    assert!(guided(macs::MAX_MASS_GUIDANCE).is_ok());
    let error = guided(10.5).err().unwrap();
    assert!(
        matches!(error, PipelineError::MassGuidanceTooStrong { weight } if weight == 10.5),
        "{error}"
    );
    assert!(
        error.to_string().contains("1 is the shipped setting"),
        "{error}"
    );
}
