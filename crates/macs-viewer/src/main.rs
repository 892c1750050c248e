//! The MACS viewer. The interactive app (mass slider, timeline, overlays) lands with the viewer
//! issue; until then this binary exists so the workspace builds its GUI stack in CI.

fn main() -> std::process::ExitCode {
    eprintln!("macs-viewer: the interactive viewer is not built yet; see issue 7");
    std::process::ExitCode::FAILURE
}
