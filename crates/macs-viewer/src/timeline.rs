//! [`Timeline`]: where playback is in a clip, and how it moves.

/// Playback state of one clip (or of two in sync, in compare mode): a time in seconds that
/// advances with the wall clock at `speed` while playing, and wraps or stops at the end.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    time_s: f64,
    duration_s: f64,
    fps: f64,
    playing: bool,
    /// Set when playback starts: the next [`Timeline::advance`] measures time spent paused
    /// (an idle window draws no frames), which must not move the playhead.
    resumed: bool,
    /// Playback rate, 1 = real time.
    pub speed: f64,
    /// Whether the end wraps to the start (otherwise playback pauses on the last frame).
    pub looping: bool,
}

/// The playback rates offered.
pub const SPEEDS: [f64; 5] = [0.25, 0.5, 1.0, 1.5, 2.0];

impl Timeline {
    /// A paused timeline at the start of a clip of `frames` frames at `fps`.
    pub fn new(frames: usize, fps: f64) -> Self {
        Self {
            time_s: 0.0,
            duration_s: last_frame_time(frames, fps),
            fps,
            playing: false,
            resumed: false,
            speed: 1.0,
            looping: true,
        }
    }

    /// Adopts a new clip's length, keeping the playhead where it was (clamped), so that a
    /// regenerated motion continues at the same moment instead of jumping to the start.
    pub fn set_clip(&mut self, frames: usize, fps: f64) {
        self.duration_s = last_frame_time(frames, fps);
        self.fps = fps;
        self.time_s = self.time_s.clamp(0.0, self.duration_s);
    }

    /// Seconds from the first to the last frame.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The playhead, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The frame nearest the playhead.
    pub fn frame(&self) -> usize {
        (self.time_s * self.fps).round() as usize
    }

    /// The frame count of the clip.
    pub fn frame_count(&self) -> usize {
        (self.duration_s * self.fps).round() as usize + 1
    }

    /// Whether time advances.
    pub fn is_playing(&self) -> bool {
        self.playing
    }

    /// Starts playback (from the start when a non-looping clip stands at its end).
    pub fn play(&mut self) {
        if !self.playing && !self.looping && self.time_s >= self.duration_s {
            self.time_s = 0.0;
        }
        self.resumed |= !self.playing;
        self.playing = true;
    }

    /// Stops playback where it is.
    pub fn pause(&mut self) {
        self.playing = false;
    }

    /// Play ↔ pause.
    pub fn toggle_play(&mut self) {
        if self.playing {
            self.pause();
        } else {
            self.play();
        }
    }

    /// Moves the playhead by `dt_s` wall-clock seconds if playing, unless playback started
    /// since the last call: then `dt_s` is time it spent paused.
    pub fn advance(&mut self, dt_s: f64) {
        let resumed = std::mem::take(&mut self.resumed);
        if !self.playing || resumed || !dt_s.is_finite() || dt_s <= 0.0 {
            return;
        }
        let t = self.time_s + dt_s * self.speed;
        if t <= self.duration_s {
            self.time_s = t;
        } else if self.looping && self.duration_s > 0.0 {
            self.time_s = t.rem_euclid(self.duration_s);
        } else {
            self.time_s = self.duration_s;
            self.playing = false;
        }
    }

    /// Puts the playhead at `time_s` (clamped into the clip).
    pub fn scrub_to(&mut self, time_s: f64) {
        if time_s.is_finite() {
            self.time_s = time_s.clamp(0.0, self.duration_s);
        }
    }

    /// Puts the playhead on `frame` (clamped).
    pub fn seek_frame(&mut self, frame: usize) {
        self.scrub_to(frame as f64 / self.fps);
    }

    /// Steps `frames` frames forward (negative: back), stopping at the ends.
    pub fn step(&mut self, frames: i64) {
        let target = (self.frame() as i64 + frames).max(0);
        self.seek_frame(target as usize);
    }
}

fn last_frame_time(frames: usize, fps: f64) -> f64 {
    frames.saturating_sub(1) as f64 / fps
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn clip() -> Timeline {
        Timeline::new(120, 30.0)
    }

    /// Starts playback as a key press does, then lets the frame that saw the press pass: its
    /// time is the pause before it.
    fn start(t: &mut Timeline) {
        t.play();
        t.advance(100.0);
    }

    #[test]
    fn the_time_spent_paused_does_not_move_the_playhead() {
        let mut t = clip();
        t.seek_frame(30);
        t.toggle_play();
        t.advance(7.0);
        assert_eq!(
            t.frame(),
            30,
            "the first frame after play measured the pause"
        );
        t.advance(0.5);
        assert_eq!(t.frame(), 45);
        t.toggle_play();
        t.advance(1.0);
        assert_eq!(t.frame(), 45, "paused");

        // At the end of a clip that does not loop, play restarts it, whatever the pause.
        t.looping = false;
        t.seek_frame(119);
        t.toggle_play();
        t.advance(10.0);
        assert_eq!(t.frame(), 0);
        assert!(t.is_playing());
    }

    #[test]
    fn a_paused_timeline_does_not_move() {
        let mut t = clip();
        t.advance(1.0);
        assert_eq!(t.time_s(), 0.0);
    }

    #[test]
    fn playing_advances_at_speed() {
        let mut t = clip();
        start(&mut t);
        t.speed = 0.5;
        t.advance(1.0);
        assert!((t.time_s() - 0.5).abs() < 1e-12);
        assert_eq!(t.frame(), 15);
    }

    #[test]
    fn looping_wraps_and_non_looping_stops_on_the_last_frame() {
        let mut t = clip();
        assert!((t.duration_s() - 119.0 / 30.0).abs() < 1e-12);
        start(&mut t);
        t.advance(t.duration_s() + 0.5);
        assert!((t.time_s() - 0.5).abs() < 1e-9, "{}", t.time_s());
        assert!(t.is_playing());

        let mut t = clip();
        t.looping = false;
        start(&mut t);
        t.advance(10.0);
        assert_eq!(t.frame(), 119);
        assert!(!t.is_playing());
        t.toggle_play();
        assert_eq!(t.frame(), 0, "play at the end restarts");
    }

    #[test]
    fn scrubbing_and_stepping_clamp_to_the_clip() {
        let mut t = clip();
        t.scrub_to(-1.0);
        assert_eq!(t.frame(), 0);
        t.scrub_to(1e6);
        assert_eq!(t.frame(), 119);
        t.scrub_to(f64::NAN);
        assert_eq!(t.frame(), 119, "NaN leaves the playhead alone");
        t.step(5);
        assert_eq!(t.frame(), 119);
        t.step(-200);
        assert_eq!(t.frame(), 0);
        t.seek_frame(45);
        t.step(1);
        assert_eq!(t.frame(), 46);
    }

    #[test]
    fn a_new_clip_keeps_the_playhead_when_it_fits() {
        let mut t = clip();
        t.seek_frame(60);
        t.set_clip(120, 30.0);
        assert_eq!(t.frame(), 60);
        t.set_clip(30, 30.0);
        assert_eq!(t.frame(), 29);
        assert_eq!(t.frame_count(), 30);
    }

    #[test]
    fn a_one_frame_clip_never_advances() {
        let mut t = Timeline::new(1, 30.0);
        start(&mut t);
        t.advance(1.0);
        assert_eq!(t.frame(), 0);
        assert!(t.time_s().is_finite());
    }
}
