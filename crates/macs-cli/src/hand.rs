//! `macs hand`: pose the procedural hand and write its mesh.

use anyhow::{Context, bail};
use macs::core::export::{mesh_to_obj, write_atomic};
use macs::core::hand::{HandModel, HandParams, HandPose, Side};

use crate::args::{HandArgs, PoseArg, SideArg};

pub fn run(args: &HandArgs) -> anyhow::Result<()> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("obj") {
        bail!("--out must end in .obj, got {}", args.out.display());
    }
    let side = match args.side {
        SideArg::Left => Side::Left,
        SideArg::Right => Side::Right,
    };
    let pose = match args.pose {
        PoseArg::Rest => HandPose::REST,
        PoseArg::Fist => HandPose::fist(),
        PoseArg::Pinch => HandPose::pinch(),
    };
    let [left, right] = HandModel::procedural_pair().context("building the hand model")?;
    let model = if side == Side::Left { left } else { right };
    let posed = model.pose(&HandParams {
        pose,
        ..HandParams::default()
    });
    let vertices = posed.vertices();
    let text = mesh_to_obj(&vertices, model.triangles());
    write_atomic(&args.out, text.as_bytes(), args.force)
        .with_context(|| format!("writing the hand mesh to {}", args.out.display()))?;
    if args.json {
        let summary = serde_json::json!({
            "out": args.out,
            "side": side.name(),
            "vertices": vertices.len(),
            "triangles": model.triangles().len(),
        });
        println!("{summary}");
    }
    Ok(())
}
