//! A game's use of MACS: synthesize a clip once (at load time, or on a worker thread), then
//! pose the hands and the object every render frame at whatever time the game is at.
//!
//! `cargo run --release --example game_loop -- 3.5` (the mass in kg; default 1).

use macs::core::action::Action;
use macs::{Pipeline, Request};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mass_kg: f64 = std::env::args().nth(1).map_or(Ok(1.0), |m| m.parse())?;
    let pipeline = Pipeline::load_default()?;
    let motion = pipeline.synthesize(&Request {
        seed: 42,
        ..Request::new(mass_kg, Action::Lift)
    })?;
    for warning in &motion.warnings {
        eprintln!("warning: {warning}");
    }
    let [left, right] = pipeline.hand_models();
    // A 144 Hz render loop over the 4 s clip: the motion interpolates between its 30 fps frames.
    let render_hz = 144.0;
    let frames = (motion.duration_s() * render_hz) as usize;
    for tick in (0..=frames).step_by(72) {
        let time_s = tick as f64 / render_hz;
        let now = motion.sample_at(time_s);
        // A renderer would skin its own hand meshes from these parameters; here the model does.
        let right_tip = right.pose(&now.hands[1]).skeleton().keypoints()[8];
        let left_wrist = left.pose(&now.hands[0]).skeleton().keypoints()[0];
        println!(
            "t = {time_s:4.2} s  object at {:6.3?}  right index tip {:6.3?}  left wrist {:6.3?}",
            now.object_pose.translation.to_array(),
            right_tip.to_array(),
            left_wrist.to_array()
        );
    }
    Ok(())
}
