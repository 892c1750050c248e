//! [`ViewerApp`]: the window — controls on the left, the timeline below, one or two 3D views.

use std::sync::Arc;
use std::time::Instant;

use egui::{Align2, Color32, FontId, Key, PointerButton, Pos2, Rect, Response, Sense, Ui, Vec2};
use macs::core::action::Action;
use macs::core::glam::{Vec2 as GVec2, Vec3};
use macs::export::{MotionRecord, write_glb};
use macs::{Pipeline, SamplerChoice};

use crate::automation::Script;
use crate::camera::OrbitCamera;
use crate::draw_path::{DrawPlane, PathDrawing};
use crate::jobs::{Generator, Observer, Progress, Slot};
use crate::mass_scale::{is_extrapolation, mass_slider};
use crate::render::ViewFrame;
use crate::scene::{ClipGeometry, Geometry, Overlays, drawn_path};
use crate::settings::{
    DEFAULT_COMPARE_MASS_KG, ObjectChoice, ObjectSelector, Settings, format_mass,
};
use crate::timeline::{SPEEDS, Timeline};

/// A motion on screen, and how long it took from the setting change to ready.
pub(crate) struct Shown {
    pub(crate) clip: Arc<ClipGeometry>,
    pub(crate) latency_s: f64,
}

/// Draw mode's state. Both planes keep their place, so switching between them and back
/// returns to the height or depth the user set.
pub(crate) struct Drawing {
    pub(crate) active: bool,
    horizontal: bool,
    height_m: f32,
    depth_m: f32,
    pub(crate) path: PathDrawing,
}

impl Drawing {
    /// The plane strokes land on.
    fn plane(&self) -> DrawPlane {
        if self.horizontal {
            DrawPlane::Horizontal {
                height_m: self.height_m,
            }
        } else {
            DrawPlane::Frontal {
                depth_m: self.depth_m,
            }
        }
    }
}

/// Recent frame intervals, for the fps readout.
#[derive(Default)]
pub(crate) struct FrameClock {
    last: Option<Instant>,
    /// Whether the last frame asked for the next one at once. An idle window draws nothing
    /// until input arrives, and that wait is no frame interval.
    continuous: bool,
    /// Seconds between the last frames (a short window).
    intervals_s: Vec<f64>,
}

impl FrameClock {
    /// Seconds since the previous frame (0 for the first).
    fn tick(&mut self) -> f64 {
        self.tick_at(Instant::now())
    }

    fn tick_at(&mut self, now: Instant) -> f64 {
        let dt = self.last.map_or(0.0, |last| (now - last).as_secs_f64());
        self.last = Some(now);
        if dt > 0.0 && self.continuous {
            self.intervals_s.push(dt);
            let excess = self.intervals_s.len().saturating_sub(60);
            self.intervals_s.drain(..excess);
        }
        dt
    }

    fn fps(&self) -> Option<f64> {
        let n = self.intervals_s.len();
        (n > 5).then(|| n as f64 / self.intervals_s.iter().sum::<f64>())
    }
}

/// The viewer's whole state.
pub struct ViewerApp {
    pipeline: Arc<Pipeline>,
    generator: Generator<Arc<ClipGeometry>>,
    pub(crate) settings: Settings,
    /// The requests last handed to the generator, per slot.
    submitted: [Option<macs::Request>; 2],
    pub(crate) shown: [Option<Shown>; 2],
    pub(crate) errors: [Option<String>; 2],
    pub(crate) timeline: Timeline,
    camera: OrbitCamera,
    /// Whether `camera` has been framed on a main motion since the start or the last F: until
    /// one arrives (or when the first request fails) a default view still orbits and draws.
    framed: bool,
    pub(crate) overlays: Overlays,
    pub(crate) drawing: Drawing,
    object_selector: ObjectSelector,
    export_path: String,
    overwrite: bool,
    notice: Option<String>,
    clock: FrameClock,
    script: Option<Script>,
}

impl ViewerApp {
    /// A viewer on `pipeline` starting from `settings`; `script` drives it unattended
    /// (screenshots, the benchmark). `repaint` wakes the UI when a motion is ready.
    pub fn new(
        pipeline: Arc<Pipeline>,
        settings: Settings,
        script: Option<Script>,
        repaint: Box<dyn Fn() + Send + Sync>,
    ) -> std::io::Result<Self> {
        let generator = {
            let pipeline = Arc::clone(&pipeline);
            let synthesize = move |request: &macs::Request, observe: &Observer<'_>| {
                let motion = pipeline
                    .synthesize_observed(request, observe)
                    .map_err(|e| e.to_string())?;
                let triangles = pipeline.hand_models().each_ref().map(|m| m.triangles());
                Ok(Arc::new(ClipGeometry::new(Arc::new(motion), triangles)?))
            };
            Generator::new(Box::new(synthesize), repaint)?
        };
        Ok(Self {
            object_selector: ObjectSelector::new(&settings.object),
            timeline: Timeline::new(pipeline.frames(), macs::FPS),
            pipeline,
            generator,
            settings,
            submitted: [None, None],
            shown: [None, None],
            errors: [None, None],
            camera: unframed_camera(),
            framed: false,
            overlays: Overlays::default(),
            drawing: Drawing {
                active: false,
                horizontal: true,
                height_m: 1.1,
                depth_m: -0.4,
                path: PathDrawing::default(),
            },
            export_path: "motion.glb".into(),
            overwrite: false,
            notice: None,
            clock: FrameClock::default(),
            script,
        })
    }

    /// Where the newest job of a slot stands.
    pub(crate) fn progress(&self, slot: Slot) -> Progress {
        self.generator.progress(slot)
    }

    /// Submits what changed, collects what finished.
    fn sync_jobs(&mut self) {
        for slot in [Slot::Main, Slot::Compare] {
            let wanted = self.settings.request(slot);
            if wanted != self.submitted[slot as usize] {
                // An error belongs to the request that failed, not to the one now running.
                self.errors[slot as usize] = None;
                match &wanted {
                    Some(request) => self.generator.submit(slot, request.clone()),
                    None => {
                        self.generator.clear(slot);
                        self.shown[slot as usize] = None;
                    }
                }
                self.submitted[slot as usize] = wanted;
            }
            if let Some(done) = self.generator.take_finished(slot) {
                match done.result {
                    Ok(clip) => {
                        self.timeline
                            .set_clip(clip.motion().frame_count(), clip.motion().fps);
                        if slot == Slot::Main && self.shown[0].is_none() {
                            // The first motion plays; later ones keep the user's play/pause.
                            self.timeline.play();
                        }
                        self.shown[slot as usize] = Some(Shown {
                            clip,
                            latency_s: done.latency.as_secs_f64(),
                        });
                        self.errors[slot as usize] = None;
                    }
                    Err(message) => self.errors[slot as usize] = Some(message),
                }
            }
        }
    }

    fn reframe(&mut self) {
        if let Some(shown) = &self.shown[0] {
            let (centre, radius) = shown.clip.bounds();
            self.camera = OrbitCamera::framing(centre, radius);
            self.framed = true;
        }
    }

    fn shortcuts(&mut self, ui: &Ui) {
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        ui.input(|input| {
            if input.key_pressed(Key::Space) {
                self.timeline.toggle_play();
            }
            if input.key_pressed(Key::ArrowRight) {
                self.timeline.step(1);
            }
            if input.key_pressed(Key::ArrowLeft) {
                self.timeline.step(-1);
            }
            if input.key_pressed(Key::Home) {
                self.timeline.seek_frame(0);
            }
            if input.key_pressed(Key::L) {
                self.timeline.looping = !self.timeline.looping;
            }
            if input.key_pressed(Key::N) {
                self.settings.seed = self.settings.seed.wrapping_add(1);
            }
            if input.key_pressed(Key::R) {
                // Forget what was submitted: the same requests go again (after an error, say).
                self.submitted = [None, None];
            }
            if input.key_pressed(Key::C) {
                self.toggle_compare();
            }
            if input.key_pressed(Key::D) {
                self.drawing.active = !self.drawing.active;
            }
            if input.key_pressed(Key::F) {
                self.framed = false;
            }
            if input.key_pressed(Key::K) {
                self.overlays.skeleton = !self.overlays.skeleton;
            }
            if input.key_pressed(Key::H) {
                self.overlays.contacts = !self.overlays.contacts;
            }
        });
    }

    fn toggle_compare(&mut self) {
        self.settings.compare_mass_kg = match self.settings.compare_mass_kg {
            Some(_) => None,
            None => Some(DEFAULT_COMPARE_MASS_KG),
        };
    }

    fn side_panel(&mut self, ui: &mut Ui) {
        ui.heading("MACS");
        ui.label("mass-conditioned hand and object motion");
        ui.separator();

        ui.label("Mass");
        mass_slider(ui, &mut self.settings.mass_kg);
        mass_readout(ui, self.settings.mass_kg);

        let mut compare = self.settings.compare_mass_kg.is_some();
        if ui
            .checkbox(&mut compare, "Compare with a second mass (C)")
            .changed()
        {
            self.toggle_compare();
        }
        if let Some(mass) = &mut self.settings.compare_mass_kg {
            mass_slider(ui, mass);
            mass_readout(ui, *mass);
        }
        ui.separator();

        let drawn = self.settings.trajectory.is_some();
        ui.add_enabled_ui(!drawn, |ui| {
            egui::ComboBox::from_label("Action")
                .selected_text(self.settings.action.to_string())
                .show_ui(ui, |ui| {
                    for action in Action::ALL {
                        ui.selectable_value(&mut self.settings.action, action, action.to_string());
                    }
                });
        });
        ui.horizontal(|ui| {
            ui.label("Seed");
            ui.add(egui::DragValue::new(&mut self.settings.seed));
            if ui.button("New seed (N)").clicked() {
                self.settings.seed = self.settings.seed.wrapping_add(1);
            }
        });
        ui.horizontal(|ui| {
            ui.label("Sampler");
            ui.radio_value(&mut self.settings.sampler, SamplerChoice::Fast, "fast");
            ui.radio_value(&mut self.settings.sampler, SamplerChoice::Ddpm, "full DDPM");
        });
        self.object_selector(ui);
        ui.separator();

        ui.label("Overlays");
        ui.checkbox(&mut self.overlays.contacts, "Contact heat map (H)");
        ui.checkbox(&mut self.overlays.skeleton, "Keypoint skeleton (K)");
        ui.checkbox(&mut self.overlays.path, "Object path");
        ui.separator();

        self.draw_controls(ui);
        ui.separator();
        self.export_controls(ui);
        ui.separator();
        self.status(ui);
    }

    fn object_selector(&mut self, ui: &mut Ui) {
        let selector = &mut self.object_selector;
        let mut choice = selector.choice();
        egui::ComboBox::from_label("Object")
            .selected_text(choice.label())
            .show_ui(ui, |ui| {
                for option in ObjectChoice::ALL {
                    ui.selectable_value(&mut choice, option, option.label());
                }
            });
        if choice != selector.choice()
            && let Some(shape) = selector.pick(choice)
        {
            self.settings.object = shape;
        }
        if selector.choice() == ObjectChoice::Mesh {
            ui.horizontal(|ui| {
                ui.add(
                    egui::TextEdit::singleline(&mut selector.mesh_path)
                        .hint_text("path to .obj / .gltf / .glb")
                        .desired_width(170.0),
                );
                if ui.button("Load").clicked()
                    && let Some(shape) = selector.load()
                {
                    self.settings.object = shape;
                    // The same path again is a reload: the file may have been fixed on disk.
                    self.submitted = [None, None];
                }
            });
        }
    }

    fn draw_controls(&mut self, ui: &mut Ui) {
        ui.checkbox(&mut self.drawing.active, "Draw a trajectory (D)");
        if !self.drawing.active && self.settings.trajectory.is_none() {
            return;
        }
        ui.label("Drag in the view to draw; right-drag orbits.");
        let drawing = &mut self.drawing;
        ui.horizontal(|ui| {
            ui.radio_value(&mut drawing.horizontal, true, "horizontal");
            ui.radio_value(&mut drawing.horizontal, false, "facing you");
        });
        if drawing.horizontal {
            ui.add(egui::Slider::new(&mut drawing.height_m, 0.5..=2.0).text("height m"));
        } else {
            ui.add(egui::Slider::new(&mut drawing.depth_m, -1.0..=0.0).text("depth m"));
        }
        let path = self.drawing.path.trajectory();
        let reach_m = path.as_deref().map_or(0.0, macs::drawn_path_reach_m);
        ui.label(format!(
            "{} points, {:.2} m long, reaching {reach_m:.2} m",
            self.drawing.path.points().len(),
            self.drawing.path.length_m()
        ));
        let refusal = path_refusal(reach_m);
        if let Some(warning) = refusal.or_else(|| path_warning(reach_m)) {
            ui.colored_label(Color32::from_rgb(230, 150, 40), warning);
        }
        ui.horizontal(|ui| {
            if ui
                .add_enabled(
                    path.is_some() && refusal.is_none(),
                    egui::Button::new("Time this path"),
                )
                .on_hover_text("the object follows the path with the timing of its mass")
                .clicked()
            {
                self.settings.trajectory = path;
            }
            if ui.button("Clear").clicked() {
                self.drawing.path.clear();
                self.settings.trajectory = None;
            }
        });
    }

    fn export_controls(&mut self, ui: &mut Ui) {
        ui.label("Export the main motion");
        ui.add(egui::TextEdit::singleline(&mut self.export_path).desired_width(200.0));
        ui.checkbox(&mut self.overwrite, "overwrite");
        ui.horizontal(|ui| {
            for (label, extension) in [(".glb", "glb"), (".json", "json")] {
                if ui.button(format!("Export {label}")).clicked() {
                    self.notice = Some(self.export(extension));
                }
            }
        });
        if let Some(notice) = &self.notice {
            ui.label(notice);
        }
    }

    /// Exports the main view's motion, and says which it was: after a failed or while a
    /// running request, that is not what the settings ask for.
    fn export(&mut self, extension: &str) -> String {
        let Some(shown) = &self.shown[0] else {
            return "nothing to export yet".into();
        };
        let path = std::path::Path::new(self.export_path.trim()).with_extension(extension);
        let motion = shown.clip.motion();
        let written = match extension {
            "glb" => write_glb(motion, self.pipeline.hand_models(), &path, self.overwrite),
            _ => MotionRecord::of(motion).write_json(&path, self.overwrite),
        };
        match written {
            Ok(()) => format!(
                "wrote {} ({}, seed {})",
                path.display(),
                Settings::label(&motion.request),
                motion.request.seed
            ),
            Err(e) => format!("export failed: {e}"),
        }
    }

    fn status(&mut self, ui: &mut Ui) {
        for slot in [Slot::Main, Slot::Compare] {
            let Some(request) = self.settings.request(slot) else {
                continue;
            };
            ui.horizontal(|ui| {
                ui.label(Settings::label(&request));
                match self.progress(slot) {
                    Progress::Running(stage) => {
                        ui.spinner();
                        ui.label(format!("{stage} ({}/4)", stage.index() + 1));
                    }
                    Progress::Queued => {
                        ui.spinner();
                        ui.label("queued");
                    }
                    Progress::Idle => {
                        if let Some(shown) = &self.shown[slot as usize] {
                            ui.label(format!("ready in {:.2} s", shown.latency_s));
                        }
                    }
                }
            });
            if let Some(error) = &self.errors[slot as usize] {
                ui.colored_label(Color32::from_rgb(240, 90, 80), error);
            }
            if let Some(shown) = &self.shown[slot as usize] {
                for warning in &shown.clip.motion().warnings {
                    ui.colored_label(Color32::from_rgb(230, 170, 60), warning);
                }
            }
        }
        if let Some(shown) = &self.shown[0] {
            let frame = self.timeline.frame();
            let [left, right] = shown.clip.diagnostics(frame);
            ui.label(format!("Fit at frame {frame} (left / right)"));
            egui::Grid::new("diagnostics").striped(true).show(ui, |ui| {
                for (name, l, r) in [
                    (
                        "keypoint error",
                        left.keypoint_error_mm,
                        right.keypoint_error_mm,
                    ),
                    (
                        "max penetration",
                        left.max_penetration_mm,
                        right.max_penetration_mm,
                    ),
                    (
                        "contact distance",
                        left.contact_distance_mm,
                        right.contact_distance_mm,
                    ),
                ] {
                    ui.label(name);
                    ui.label(format!("{l:.1} / {r:.1} mm"));
                    ui.end_row();
                }
            });
        }
        if let Some(fps) = self.clock.fps() {
            ui.label(format!("{fps:.0} fps"));
        }
    }

    fn timeline_panel(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            let label = if self.timeline.is_playing() {
                "Pause"
            } else {
                "Play"
            };
            if ui
                .button(label)
                .on_hover_text("play / pause (space)")
                .clicked()
            {
                self.timeline.toggle_play();
            }
            let last = self.timeline.frame_count().saturating_sub(1);
            let mut frame = self.timeline.frame();
            let width = (ui.available_width() - 330.0).max(80.0);
            ui.spacing_mut().slider_width = width;
            if ui
                .add(egui::Slider::new(&mut frame, 0..=last).show_value(false))
                .changed()
            {
                self.timeline.seek_frame(frame);
            }
            ui.label(format!(
                "frame {frame:>3} / {last} · {:.2} / {:.2} s",
                self.timeline.time_s(),
                self.timeline.duration_s()
            ));
            egui::ComboBox::from_id_salt("speed")
                .width(60.0)
                .selected_text(format!("{}×", self.timeline.speed))
                .show_ui(ui, |ui| {
                    for speed in SPEEDS {
                        ui.selectable_value(&mut self.timeline.speed, speed, format!("{speed}×"));
                    }
                });
            ui.checkbox(&mut self.timeline.looping, "loop");
        });
    }

    fn views(&mut self, ui: &mut Ui) {
        let area = ui.available_rect_before_wrap();
        let compare = self.settings.compare_mass_kg.is_some();
        let rects: Vec<Rect> = if compare {
            let half = area.width() / 2.0;
            vec![
                Rect::from_min_size(area.min, Vec2::new(half - 1.0, area.height())),
                Rect::from_min_size(
                    area.min + Vec2::new(half + 1.0, 0.0),
                    Vec2::new(half - 1.0, area.height()),
                ),
            ]
        } else {
            vec![area]
        };
        if !self.framed {
            self.reframe();
        }
        for (view, rect) in rects.into_iter().enumerate() {
            let response = ui.allocate_rect(rect, Sense::click_and_drag());
            self.view_input(&response, rect, view == 0);
            let slot = if view == 0 { Slot::Main } else { Slot::Compare };
            let aspect = rect.width() / rect.height().max(1.0);
            let geometry = self.geometry(slot);
            let focus = self.shown[slot as usize]
                .as_ref()
                .map_or(self.camera.target, |s| s.clip.bounds().0);
            let frame = ViewFrame::new(view, &self.camera, aspect, geometry, focus);
            ui.painter()
                .add(egui_wgpu::Callback::new_paint_callback(rect, frame));
            self.view_label(ui, rect, slot);
        }
    }

    fn geometry(&self, slot: Slot) -> Geometry {
        let mut geometry = self.shown[slot as usize]
            .as_ref()
            .map(|s| s.clip.at(self.timeline.time_s(), self.overlays))
            .unwrap_or_default();
        if self.drawing.active {
            geometry
                .overlay
                .extend(drawn_path(self.drawing.path.points()));
        }
        geometry
    }

    fn view_label(&self, ui: &Ui, rect: Rect, slot: Slot) {
        let shown = self.shown[slot as usize].as_ref();
        // The label names what is drawn: the settings may already ask for something else.
        let Some(request) = shown
            .map(|s| s.clip.motion().request.clone())
            .or_else(|| self.settings.request(slot))
        else {
            return;
        };
        let mut text = Settings::label(&request);
        if is_extrapolation(request.mass_kg) {
            text.push_str(" (extrapolation)");
        }
        let painter = ui.painter_at(rect);
        let at = rect.left_top() + Vec2::new(12.0, 10.0);
        painter.text(
            at,
            Align2::LEFT_TOP,
            text,
            FontId::proportional(18.0),
            Color32::WHITE,
        );
        let busy = !matches!(self.progress(slot), Progress::Idle);
        let failed = self.errors[slot as usize].is_some();
        if let Some(status) = view_status(shown.is_some(), busy, failed) {
            painter.text(
                at + Vec2::new(0.0, 24.0),
                Align2::LEFT_TOP,
                status,
                FontId::proportional(14.0),
                Color32::from_gray(200),
            );
        }
    }

    fn view_input(&mut self, response: &Response, rect: Rect, main: bool) {
        let camera = &mut self.camera;
        let drag = response.drag_delta();
        let delta = GVec2::new(drag.x, drag.y);
        let drawing = self.drawing.active && main;
        if drawing && response.dragged_by(PointerButton::Primary) {
            if response.drag_started() {
                self.drawing.path.clear();
            }
            if let Some(pointer) = response.interact_pointer_pos() {
                let ndc = to_ndc(pointer, rect);
                let (origin, direction) = camera.ray(ndc, rect.width() / rect.height().max(1.0));
                if let Some(point) = self.drawing.plane().intersect(origin, direction) {
                    self.drawing.path.add(point);
                }
            }
        } else if response.dragged_by(PointerButton::Primary)
            || (drawing && response.dragged_by(PointerButton::Secondary))
        {
            camera.orbit(delta);
        } else if response.dragged_by(PointerButton::Secondary)
            || response.dragged_by(PointerButton::Middle)
        {
            camera.pan(delta, rect.height());
        }
        if response.hovered() {
            let scroll = response.ctx.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                camera.zoom(scroll / 60.0);
            }
        }
    }
}

/// Normalised device coordinates (y up) of a screen point in `rect`.
fn to_ndc(point: Pos2, rect: Rect) -> GVec2 {
    GVec2::new(
        (point.x - rect.left()) / rect.width() * 2.0 - 1.0,
        1.0 - (point.y - rect.top()) / rect.height() * 2.0,
    )
}

fn mass_readout(ui: &mut Ui, mass_kg: f64) {
    ui.horizontal(|ui| {
        ui.label(format!("{} kg", format_mass(mass_kg)));
        if is_extrapolation(mass_kg) {
            let trained = macs::weights::TRAINED_MASS_KG;
            ui.colored_label(Color32::from_rgb(230, 150, 40), "extrapolation")
                .on_hover_text(format!(
                    "outside the {}–{} kg the motion networks were trained on",
                    trained.start(),
                    trained.end()
                ));
        }
    });
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        let dt = self.clock.tick();
        if let Some(mut script) = self.script.take() {
            script.step(self, ui.ctx());
            self.script = Some(script);
        }
        self.sync_jobs();
        self.shortcuts(ui);
        self.timeline.advance(dt);

        egui::Panel::left("controls")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.side_panel(ui));
            });
        egui::Panel::bottom("timeline").show(ui, |ui| self.timeline_panel(ui));
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.views(ui));

        let busy = [Slot::Main, Slot::Compare]
            .iter()
            .any(|&slot| self.progress(slot) != Progress::Idle);
        self.clock.continuous = self.timeline.is_playing() || busy || self.script.is_some();
        if self.clock.continuous {
            ui.ctx().request_repaint();
        }
    }
}

/// Where the view looks before any motion frames it: at the training sphere's usual place.
fn unframed_camera() -> OrbitCamera {
    OrbitCamera::framing(Vec3::new(0.0, 1.1, -0.4), 0.35)
}

/// The line under a view's label: whether what it draws is current. A failed request leaves
/// the previous motion in view, which must not pass for the new one.
fn view_status(shown: bool, busy: bool, failed: bool) -> Option<&'static str> {
    match (shown, busy, failed) {
        (false, true, _) | (false, false, false) => Some("synthesizing…"),
        (true, true, _) => Some("updating…"),
        (false, false, true) => Some("no motion: see the error on the left"),
        (true, false, true) => Some("the previous motion: the new request failed (see the left)"),
        (true, false, false) => None,
    }
}

/// Why the pipeline would refuse a drawn path of this reach (a stroke that crossed the
/// horizon lands metres away), said before the user asks for it.
fn path_refusal(reach_m: f64) -> Option<&'static str> {
    (reach_m > macs::ACCEPTED_PATH_REACH_M)
        .then_some("too far out for hands that stand in one place: clear it and draw nearer")
}

/// The pipeline's extrapolation warning for a path of this reach, in short.
fn path_warning(reach_m: f64) -> Option<&'static str> {
    (reach_m > macs::TRUSTED_PATH_REACH_M)
        .then_some("wider than any training clip: the hands will extrapolate")
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_path_the_pipeline_would_refuse_is_flagged_before_it_is_timed() {
        let stroke = |far_m: f64| vec![[0.0, 1.1, -0.4], [0.2, 1.1, -0.4], [far_m, 1.1, -0.4]];
        let reach = |far_m| macs::drawn_path_reach_m(&stroke(far_m));
        assert_eq!(
            (path_refusal(reach(0.4)), path_warning(reach(0.4))),
            (None, None)
        );
        assert!(path_refusal(reach(1.5)).is_none());
        assert!(path_warning(reach(1.5)).is_some());
        // A point past the horizon: the pipeline's own check agrees that it cannot be timed.
        assert!(path_refusal(reach(40.0)).is_some());
        let request = macs::Request {
            trajectory: Some(stroke(40.0)),
            ..Settings::default().request(Slot::Main).unwrap()
        };
        assert!(request.check().is_err());
        let request = macs::Request {
            trajectory: Some(stroke(1.5)),
            ..request
        };
        assert!(request.check().is_ok());
    }

    #[test]
    fn the_fps_readout_leaves_out_the_waits_of_an_idle_window() {
        let start = Instant::now();
        let at = |ms: u64| start + std::time::Duration::from_millis(ms);
        let mut clock = FrameClock::default();
        clock.tick_at(at(0));
        assert_eq!(
            clock.tick_at(at(5000)),
            5.0,
            "the playhead still sees the wait"
        );
        clock.continuous = true;
        for frame in 1..=10 {
            clock.tick_at(at(5000 + 20 * frame));
        }
        let fps = clock.fps().unwrap();
        assert!((fps - 50.0).abs() < 1e-6, "{fps}");
    }

    #[test]
    fn ndc_spans_the_rectangle_with_y_up() {
        let rect = Rect::from_min_size(Pos2::new(100.0, 50.0), Vec2::new(400.0, 200.0));
        assert_eq!(to_ndc(rect.left_top(), rect), GVec2::new(-1.0, 1.0));
        assert_eq!(to_ndc(rect.right_bottom(), rect), GVec2::new(1.0, -1.0));
        assert_eq!(to_ndc(rect.center(), rect), GVec2::ZERO);
    }

    #[test]
    fn a_view_left_on_the_previous_motion_after_a_failure_says_so() {
        assert_eq!(view_status(true, false, false), None);
        let stale = view_status(true, false, true).unwrap();
        assert!(stale.contains("previous motion"), "{stale}");
        assert_eq!(view_status(true, true, true), Some("updating…"));
        assert_eq!(view_status(false, true, false), Some("synthesizing…"));
        assert!(
            view_status(false, false, true)
                .unwrap()
                .contains("no motion")
        );
    }
}
