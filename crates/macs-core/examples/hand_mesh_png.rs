//! Renders the procedural hand: the rest mesh to `docs/img/hand_rest.png` (the back of the hand
//! on the left, the palm on the right) and the posed model at rest, in a fist and in a pinch to
//! `docs/img/hand_poses.png` (three-quarter palmar views), so a person can see at a glance that
//! it is a hand and that it articulates like one.
//!
//! ```text
//! cargo build --workspace --examples && ./target/debug/examples/hand_mesh_png [OUTPUT_DIR]
//! ```
//!
//! The rasteriser is a deliberately tiny z-buffer (orthographic views, Lambert shading with a
//! little ambient, gamma-corrected, faint wireframe to show the mesh density); the viewer
//! will replace it.

use std::error::Error;
use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use macs_core::hand::anatomy::Anatomy;
use macs_core::hand::mesh_gen::try_build_rest_mesh;
use macs_core::hand::{HandModel, HandParams, HandPose};
use macs_core::mesh::TriMesh;

/// Pixels per metre: a 21 cm hand fills most of a 900-pixel-high panel.
const PIXELS_PER_M: f64 = 3800.0;
const PANEL: [usize; 2] = [620, 900];
const SKIN: [f64; 3] = [0.80, 0.52, 0.42];
const BACKGROUND: [f64; 3] = [0.93, 0.94, 0.96];
const AMBIENT: f64 = 0.18;

/// An orthographic camera: `right` and `up` span the image, it looks along `forward`.
struct View {
    right: DVec3,
    up: DVec3,
    forward: DVec3,
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/img"));
    std::fs::create_dir_all(&dir)?;
    let output = dir.join("hand_rest.png");
    let started = Instant::now();
    let mesh = try_build_rest_mesh(&Anatomy::canonical())?;
    println!(
        "rest mesh: {} vertices, {} triangles, {:.1} cm³, built in {:.0} ms",
        mesh.positions().len(),
        mesh.triangles().len(),
        mesh.signed_volume() * 1e6,
        started.elapsed().as_secs_f64() * 1e3
    );

    // Dorsal: seen from +Z, thumb on the left. Palmar: seen from −Z, thumb on the right.
    let views = [
        View {
            right: DVec3::X,
            up: DVec3::Y,
            forward: -DVec3::Z,
        },
        View {
            right: -DVec3::X,
            up: DVec3::Y,
            forward: DVec3::Z,
        },
    ];
    let centre = mesh.bounds().center();
    let panels: Vec<_> = views
        .iter()
        .map(|view| render(&mesh, view, centre))
        .collect();
    save(&panels, &output)?;

    // The posed model in a three-quarter palmar view: palm towards the viewer, turned a little.
    let [_, right] = HandModel::procedural_pair()?;
    let forward = DVec3::new(0.7, 0.0, 1.0).normalize();
    let view = View {
        right: forward.cross(DVec3::Y).normalize(),
        up: DVec3::Y,
        forward,
    };
    let mut panels = Vec::new();
    for pose in [HandPose::REST, HandPose::fist(), HandPose::pinch()] {
        let posed = right.pose(&HandParams {
            pose,
            ..HandParams::default()
        });
        let mesh = posed.mesh()?;
        panels.push(render(&mesh, &view, mesh.bounds().center()));
    }
    save(&panels, &dir.join("hand_poses.png"))?;
    Ok(())
}

/// Writes panels side by side, gamma-encoded.
fn save(panels: &[Vec<[f64; 3]>], output: &std::path::Path) -> Result<(), Box<dyn Error>> {
    let [w, h] = PANEL;
    let mut image = image::RgbImage::new((w * panels.len()) as u32, h as u32);
    for (n, pixels) in panels.iter().enumerate() {
        for y in 0..h {
            for x in 0..w {
                let rgb = pixels[y * w + x]
                    .map(|c| (c.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0).round() as u8);
                image.put_pixel((n * w + x) as u32, y as u32, image::Rgb(rgb));
            }
        }
    }
    image.save(output)?;
    println!("wrote {}", output.canonicalize()?.display());
    Ok(())
}

/// Draws one view in linear RGB, row-major, top row first.
fn render(mesh: &TriMesh, view: &View, centre: DVec3) -> Vec<[f64; 3]> {
    let [w, h] = PANEL;
    let normals = mesh.vertex_normals();
    // Light from over the viewer's upper-left shoulder.
    let light = (-view.forward + 0.6 * view.up - 0.4 * view.right).normalize();
    let mut colour = vec![BACKGROUND.map(|c| c * c); w * h];
    let mut depth = vec![f64::NEG_INFINITY; w * h];
    let to_screen = |p: DVec3| {
        let q = p - centre;
        DVec3::new(
            0.5 * w as f64 + q.dot(view.right) * PIXELS_PER_M,
            0.5 * h as f64 - q.dot(view.up) * PIXELS_PER_M,
            -q.dot(view.forward),
        )
    };
    for (t, tri) in mesh.triangles().iter().enumerate() {
        if mesh.face_normal(t).dot(view.forward) >= 0.0 {
            continue; // back face
        }
        let s = tri.map(|v| to_screen(mesh.positions()[v as usize]));
        let n = tri.map(|v| normals[v as usize]);
        let area = edge(s[0], s[1], s[2]);
        if area.abs() < 1e-12 {
            continue;
        }
        let lo = s[0].min(s[1]).min(s[2]).max(DVec3::ZERO);
        let hi = s[0].max(s[1]).max(s[2]);
        let (x1, y1) = (
            (hi.x.ceil() as usize).min(w - 1),
            (hi.y.ceil() as usize).min(h - 1),
        );
        for y in lo.y.floor() as usize..=y1 {
            for x in lo.x.floor() as usize..=x1 {
                let p = DVec3::new(x as f64 + 0.5, y as f64 + 0.5, 0.0);
                let b = [
                    edge(s[1], s[2], p),
                    edge(s[2], s[0], p),
                    edge(s[0], s[1], p),
                ]
                .map(|e| e / area);
                if b.iter().any(|&c| c < 0.0) {
                    continue;
                }
                let z = b[0] * s[0].z + b[1] * s[1].z + b[2] * s[2].z;
                let at = y * w + x;
                if z <= depth[at] {
                    continue;
                }
                depth[at] = z;
                let normal = (n[0] * b[0] + n[1] * b[1] + n[2] * b[2]).normalize_or_zero();
                let lambert = normal.dot(light).max(0.0);
                // Darken near the triangle's sides, by screen distance, to show the mesh.
                let side_px = b
                    .iter()
                    .zip([
                        s[1].distance(s[2]),
                        s[2].distance(s[0]),
                        s[0].distance(s[1]),
                    ])
                    .map(|(&c, len)| c * area.abs() / len.max(1e-9))
                    .fold(f64::INFINITY, f64::min);
                let wire = if side_px < 0.6 { 0.8 } else { 1.0 };
                colour[at] = SKIN.map(|c| c * (AMBIENT + (1.0 - AMBIENT) * lambert) * wire);
            }
        }
    }
    colour
}

/// Twice the signed area of the screen triangle `a b p` (x and y only).
fn edge(a: DVec3, b: DVec3, p: DVec3) -> f64 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}
