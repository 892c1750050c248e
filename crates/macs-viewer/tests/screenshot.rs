//! The viewer's window, rendered for real: under the display of the environment, or under
//! Xvfb with Mesa's software renderer (`.ci/run` installs both and sets
//! `MACS_REQUIRE_VIEWER_TEST`, so CI cannot skip this).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

use image::RgbaImage;

const SIZE: (u32, u32) = (960, 600);
/// Left of this the side panel, below `VIEW_BOTTOM` the timeline, above `VIEW_TOP` the label.
const VIEW_LEFT: u32 = 330;
const VIEW_TOP: u32 = 70;
const VIEW_BOTTOM: u32 = 540;

fn viewer() -> Command {
    Command::new(env!("CARGO_BIN_EXE_macs-viewer"))
}

/// A command that runs the viewer where a window can open, or `None` where none can.
fn windowed() -> Option<Command> {
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|d| !d.is_empty()));
    if has_display {
        return Some(viewer());
    }
    let xvfb = Command::new("xvfb-run").arg("--help").output().is_ok();
    xvfb.then(|| {
        let mut command = Command::new("xvfb-run");
        command
            .args(["-a", "-s", "-screen 0 1280x800x24"])
            .arg(env!("CARGO_BIN_EXE_macs-viewer"));
        command
    })
}

fn windowed_or_skip() -> Option<Command> {
    let command = windowed();
    if command.is_none() {
        assert!(
            std::env::var_os("MACS_REQUIRE_VIEWER_TEST").is_none(),
            "MACS_REQUIRE_VIEWER_TEST is set but there is no display and no xvfb-run"
        );
        eprintln!("skipped: no display and no xvfb-run (install xvfb, see .ci/run)");
    }
    command
}

fn screenshot(command: &mut Command, out: &Path, extra: &[&str]) -> RgbaImage {
    let output = command
        .arg("--screenshot")
        .arg(out)
        .args([
            "--size",
            &format!("{}x{}", SIZE.0, SIZE.1),
            "--action",
            "lift",
            "--frame",
            "50",
        ])
        .args(extra)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    assert_success(&output);
    image::open(out).unwrap().to_rgba8()
}

fn assert_success(output: &Output) {
    assert!(
        output.status.success(),
        "viewer failed: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

fn is_skin(p: &image::Rgba<u8>) -> bool {
    let [r, g, b, _] = p.0.map(i32::from);
    r > 90 && r > g && g > b && r - b > 45
}

fn is_object(p: &image::Rgba<u8>) -> bool {
    let [r, g, b, _] = p.0.map(i32::from);
    b > 90 && b - r > 50 && b > g
}

/// How many pixels of a class lie inside columns `x0..x1` of the 3D view.
fn pixels(image: &RgbaImage, x0: u32, x1: u32, class: fn(&image::Rgba<u8>) -> bool) -> usize {
    let rows = VIEW_TOP..VIEW_BOTTOM.min(image.height());
    rows.flat_map(|y| (x0..x1.min(image.width())).map(move |x| (x, y)))
        .filter(|&(x, y)| class(image.get_pixel(x, y)))
        .count()
}

#[test]
fn a_light_and_a_heavy_object_render_hands_and_object_and_differ() {
    let Some(_) = windowed_or_skip() else { return };
    let dir = tempfile::tempdir().unwrap();
    let light = screenshot(
        &mut windowed().unwrap(),
        &dir.path().join("light.png"),
        &["--mass", "0.2"],
    );
    let heavy = screenshot(
        &mut windowed().unwrap(),
        &dir.path().join("heavy.png"),
        &["--mass", "5"],
    );
    assert_eq!(light.dimensions(), SIZE);

    for (name, image) in [("0.2 kg", &light), ("5 kg", &heavy)] {
        let skin = pixels(image, VIEW_LEFT, SIZE.0, is_skin);
        let object = pixels(image, VIEW_LEFT, SIZE.0, is_object);
        eprintln!("{name}: {skin} hand and {object} object pixels");
        assert!(skin > 2000, "{name}: {skin} hand pixels");
        assert!(object > 2000, "{name}: {object} object pixels");
    }
    // Same seed, same frame, same window: only the mass differs (each run frames its own
    // motion, so the difference is in where the hands and object are and how the camera
    // fits them).
    let mut changed = 0;
    for y in VIEW_TOP..VIEW_BOTTOM {
        for x in VIEW_LEFT..SIZE.0 {
            let (a, b) = (light.get_pixel(x, y).0, heavy.get_pixel(x, y).0);
            if a.iter().zip(b).any(|(&p, q)| p.abs_diff(q) > 40) {
                changed += 1;
            }
        }
    }
    let view = (SIZE.0 - VIEW_LEFT) * (VIEW_BOTTOM - VIEW_TOP);
    eprintln!("{changed} of {view} view pixels differ");
    assert!(
        changed as f64 > 0.01 * f64::from(view),
        "{changed} of {view} pixels differ"
    );
}

#[test]
fn compare_mode_shows_both_masses_side_by_side() {
    let Some(mut command) = windowed_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let image = screenshot(
        &mut command,
        &dir.path().join("compare.png"),
        &["--mass", "0.2", "--compare", "5"],
    );
    let middle = VIEW_LEFT + (SIZE.0 - VIEW_LEFT) / 2;
    for (name, x0, x1) in [("left", VIEW_LEFT, middle), ("right", middle, SIZE.0)] {
        let skin = pixels(&image, x0, x1, is_skin);
        let object = pixels(&image, x0, x1, is_object);
        assert!(
            skin > 1000 && object > 1000,
            "{name} view: {skin} hand, {object} object pixels"
        );
    }
}

#[test]
fn without_a_display_the_viewer_fails_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.png");
    let output = viewer()
        .arg("--screenshot")
        .arg(&out)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .env("XDG_RUNTIME_DIR", dir.path())
        .output()
        .unwrap();
    assert!(!output.status.success());
    assert!(!out.exists());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("macs-viewer:"), "{stderr}");
}

#[test]
fn bad_arguments_fail_before_any_window_opens() {
    let dir = tempfile::tempdir().unwrap();
    for (args, expected) in [
        (vec!["--mass", "-1"], "finite and positive"),
        (vec!["--mass", "NaN"], "finite and positive"),
        (vec!["--compare", "0"], "finite and positive"),
        (vec!["--object", "no/such/mesh.obj"], "no such mesh file"),
        (vec!["--action", "juggle"], "juggle"),
        (vec!["--size", "10x10"], "200–8192"),
        (vec!["--mass", "200"], "that can be synthesized"),
        (vec!["--compare", "0.001"], "that can be synthesized"),
        // 2 and 8 samples are adapter-specific; lavapipe's refusal was a wgpu panic.
        (vec!["--msaa", "8"], "expected 1 or 4"),
        (vec!["--frame", "5"], "--screenshot"),
    ] {
        let output = viewer().args(&args).env_remove("DISPLAY").output().unwrap();
        assert!(!output.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
    let out = dir.path().join("missing").join("shot.png");
    let output = viewer().arg("--screenshot").arg(&out).output().unwrap();
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("no directory"));
    let shot = dir.path().join("shot.png");
    for (args, expected) in [
        (
            vec!["--screenshot", dir.path().to_str().unwrap()],
            "is a directory",
        ),
        (
            vec!["--screenshot", shot.to_str().unwrap(), "--frame", "5000"],
            "the clip's frames are 0–",
        ),
    ] {
        let output = viewer().args(&args).env_remove("DISPLAY").output().unwrap();
        assert!(!output.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
    assert!(!shot.exists());
}
