//! The window's overlay (egui): a profiler and a settings panel over the image, drawn by
//! the frame's `ui` pass (`renderer::Overlay`, `gpu::OverlayPainter`), so it is timed
//! like every pass and screenshots show it. U (or the script's `ui off`) hides it;
//! `view --no-ui` starts without it.
//!
//! - Profiler: the per-pass GPU times of the last `HISTORY` frames as a stacked graph, a
//!   table of their medians and 95th percentiles, frame time, CPU time and fps, the GPU
//!   memory report and the frame plan (which passes ran, which were skipped and why).
//! - Settings: one widget per setting of the vocabulary (`settings::table::SETTINGS`:
//!   a toggle, a slider with its range and unit, or a choice; its help text as tooltip),
//!   the buffer view, and the command line that renders the same.
//! - Measure this view (`measure`): this view's errors against its path-traced truth.
//! - Buffers (`buffers`): every buffer as a thumbnail (a click shows it full screen) and
//!   the value under the cursor.
//! - The script's `click LABEL` clicks the widgets registered by `click`.

use super::buffers::Buffers;
use super::click::{clickable, Clicker};
use super::measure::Measure;
use crate::frame::PlannedPass;
use crate::gpu::{Cmd, Context, Image, OverlayPainter, PassTiming, VkResult};
use crate::renderer::Settings;
use crate::scene::{Light, LightKind, Scene};
use crate::settings::table::SETTINGS;
use crate::settings::vocabulary::{Kind, Setting, Value};
use glam::Vec3;
use std::collections::VecDeque;
use winit::window::Window;

/// Frames the profiler graph and table cover.
pub const HISTORY: usize = 300;
/// The panel's place and width (points): the top-left corner of the window.
pub const PANEL_POS: [f32; 2] = [8.0, 8.0];
pub const PANEL_WIDTH: f32 = 340.0;

/// What the panel changed this frame.
#[derive(Debug, Default, PartialEq)]
pub struct Changes {
    /// A render setting (the renderer is rebuilt, as the flag would make it).
    pub settings: bool,
    /// A light's intensity or direction (the uniforms are rewritten).
    pub lights: bool,
    /// A light's type (its shadow-map layers change: the renderer is rebuilt).
    pub light_kinds: bool,
    /// A scene picked from the list (loaded by the window).
    pub scene: Option<String>,
    /// "Measure this view" clicked.
    pub measure: bool,
}

/// The panel's tools the window keeps across frames: "Measure this view" and the buffer
/// viewer.
#[derive(Default)]
pub struct Tools {
    pub measure: Measure,
    pub buffers: Buffers,
}

/// One completed frame, as the profiler keeps it.
struct Sample {
    passes: Vec<(&'static str, f64)>,
    cpu_ms: f64,
}

/// What the panel shows of the frame beside the history (filled by the window each
/// frame).
#[derive(Default)]
pub struct Status {
    /// The scene list: `default`, then the shipped scenes/NAME.toml (`scene::shipped_names`).
    pub scenes: Vec<String>,
    /// The scene shown (a name of the list, or the `--scene` argument).
    pub scene: String,
    pub fps: f64,
    pub frame_ms: f64,
    pub plan: Vec<PlannedPass>,
    pub memory: String,
    pub device: String,
    /// `--target-ms`: the budget, the samples chosen and the last measurement.
    pub budget: Option<String>,
}

pub struct Overlay {
    pub visible: bool,
    egui: egui::Context,
    winit: egui_winit::State,
    painter: OverlayPainter,
    history: VecDeque<Sample>,
    primitives: Vec<egui::ClippedPrimitive>,
    pixels_per_point: f32,
    /// Textures egui freed in the last frame: freed once no frame in flight uses them.
    to_free: Vec<egui::TextureId>,
    /// The last setting the panel refused, and why.
    refused: Option<String>,
    clicker: Clicker,
}

impl Overlay {
    pub fn new(ctx: &Context, window: &Window, format: ash::vk::Format) -> VkResult<Overlay> {
        let egui = egui::Context::default();
        let winit = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            Some(4096),
        );
        let painter = OverlayPainter::new(ctx, format, crate::gpu::FRAMES_IN_FLIGHT)?;
        Ok(Overlay {
            visible: true,
            egui,
            winit,
            painter,
            history: VecDeque::new(),
            primitives: Vec::new(),
            pixels_per_point: 1.0,
            to_free: Vec::new(),
            refused: None,
            clicker: Clicker::default(),
        })
    }

    /// A window event: true when the panel takes it (the camera and keys then do not).
    pub fn on_window_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> bool {
        let r = self.winit.on_window_event(window, event);
        self.visible && r.consumed
    }

    /// The pointer is over the panel (a drag there is not a camera drag).
    pub fn wants_pointer(&self) -> bool {
        self.visible && (self.egui.is_pointer_over_egui() || self.egui.egui_wants_pointer_input())
    }

    /// Click the widget labelled `label` (over the next two frames), or say why not.
    pub fn click(&mut self, label: &str) -> Result<(), String> {
        if !self.visible {
            return Err(format!(
                "click {label}: the panel is hidden (ui on shows it)"
            ));
        }
        self.clicker.click(&self.egui, label)
    }

    /// A click asked for is still under way.
    pub fn clicking(&self) -> bool {
        !self.clicker.idle()
    }

    /// A completed frame's timings.
    pub fn add_frame(&mut self, passes: &[PassTiming], cpu_ms: f64) {
        if self.history.len() == HISTORY {
            self.history.pop_front();
        }
        self.history.push_back(Sample {
            passes: passes.iter().map(|p| (p.name, p.ms)).collect(),
            cpu_ms,
        });
    }

    /// Textures egui freed last frame, freed now (the caller waited for its frames).
    pub fn textures_to_free(&self) -> bool {
        !self.to_free.is_empty()
    }

    pub fn free_textures(&mut self) -> VkResult<()> {
        let ids = std::mem::take(&mut self.to_free);
        self.painter.free_textures(&ids)
    }

    /// Build this frame's panel over `settings` and `scene` (changed in place; `Changes`
    /// says what changed) and tessellate it for the `ui` pass.
    pub fn run(
        &mut self,
        window: &Window,
        settings: &mut Settings,
        scene: &mut Scene,
        status: &Status,
        tools: &mut Tools,
    ) -> VkResult<Changes> {
        let mut input = self.winit.take_egui_input(window);
        self.clicker.begin_frame(&self.egui, &mut input);
        let mut changes = Changes::default();
        let history = &self.history;
        let refused = &mut self.refused;
        let out = self.egui.run_ui(input, |ui| {
            let c = panel(ui.ctx(), settings, scene, status, history, refused, tools);
            changes.settings |= c.settings;
            changes.lights |= c.lights;
            changes.light_kinds |= c.light_kinds;
            changes.measure |= c.measure;
            if c.scene.is_some() {
                changes.scene = c.scene;
            }
        });
        self.winit
            .handle_platform_output(window, out.platform_output.clone());
        self.painter.set_textures(&out.textures_delta)?;
        self.to_free.extend(out.textures_delta.free.iter().copied());
        self.pixels_per_point = out.pixels_per_point;
        self.primitives = self.egui.tessellate(out.shapes, out.pixels_per_point);
        Ok(changes)
    }

    /// The `ui` pass of this frame (what `Renderer::frame_with` records).
    pub fn pass(&mut self) -> UiPass<'_> {
        UiPass {
            painter: &mut self.painter,
            pixels_per_point: self.pixels_per_point,
            primitives: &self.primitives,
        }
    }
}

/// The overlay's meshes of one frame, recorded as the frame's `ui` pass.
pub struct UiPass<'a> {
    painter: &'a mut OverlayPainter,
    pixels_per_point: f32,
    primitives: &'a [egui::ClippedPrimitive],
}

impl crate::renderer::Overlay for UiPass<'_> {
    fn prepare(&mut self, ctx: &Context, target: &Image) -> VkResult<()> {
        self.painter.prepare(ctx, target)
    }

    fn record(&mut self, cmd: &Cmd, target: &Image) -> VkResult<()> {
        self.painter
            .record(cmd, target, self.pixels_per_point, self.primitives)
    }
}

/// The panel: one window with the profiler, the frame plan, the memory report, the
/// scene and its lights, and the settings.
fn panel(
    ctx: &egui::Context,
    settings: &mut Settings,
    scene: &mut Scene,
    status: &Status,
    history: &VecDeque<Sample>,
    refused: &mut Option<String>,
    tools: &mut Tools,
) -> Changes {
    let mut changes = Changes::default();
    // A section header, registered for `click` under its title.
    let section =
        |ui: &mut egui::Ui, title: &str, open: bool, body: &mut dyn FnMut(&mut egui::Ui)| {
            let r = egui::CollapsingHeader::new(title)
                .default_open(open)
                .show(ui, |ui| body(ui));
            clickable(ui, title, &r.header_response);
        };
    egui::Window::new("bounce")
        .default_pos(PANEL_POS)
        .default_width(PANEL_WIDTH)
        .max_width(PANEL_WIDTH + 40.0)
        .default_height(600.0)
        .vscroll(true)
        .show(ctx, |ui| {
            // Sliders narrow enough that name, slider and value fit the panel's width.
            ui.spacing_mut().slider_width = 110.0;
            ui.label(format!(
                "{:.1} fps, {:.2} ms/frame: GPU {:.2} ms, CPU {:.2} ms",
                status.fps,
                status.frame_ms,
                history
                    .back()
                    .map_or(0.0, |s| s.passes.iter().map(|p| p.1).sum()),
                history.back().map_or(0.0, |s| s.cpu_ms),
            ));
            if let Some(b) = &status.budget {
                ui.label(b);
            }
            ui.small(&status.device);
            ui.small("U hides this panel; H prints the keys");
            section(ui, "Measure", true, &mut |ui| {
                changes.measure = tools.measure.panel(ui);
            });
            section(ui, "Buffers", false, &mut |ui| {
                changes.settings |= tools.buffers.panel(ui, &mut settings.view);
            });
            section(ui, "Profiler", true, &mut |ui| profiler(ui, history));
            section(ui, "Frame plan", false, &mut |ui| plan(ui, &status.plan));
            section(ui, "Memory", false, &mut |ui| {
                ui.monospace(&status.memory);
            });
            section(ui, "Scene and lights", false, &mut |ui| {
                let c = scene_panel(ui, scene, &status.scenes, &status.scene);
                changes.lights = c.lights;
                changes.light_kinds = c.light_kinds;
                changes.scene = c.scene;
            });
            section(ui, "Settings", true, &mut |ui| {
                changes.settings |= settings_panel(ui, settings, refused).changed;
            });
        });
    changes
}

/// The light kinds the panel offers, by name.
pub const LIGHT_KINDS: [&str; 3] = ["spot", "point", "directional"];

fn light_kind_name(k: &LightKind) -> &'static str {
    match k {
        LightKind::Spot { .. } => "spot",
        LightKind::Point => "point",
        LightKind::Directional { .. } => "directional",
    }
}

/// Yaw (degrees, about +y, 0 along -z) and pitch (degrees, up) of a direction; a zero
/// or non-finite direction reads as straight down.
pub fn yaw_pitch(d: Vec3) -> (f32, f32) {
    let d = d.normalize_or(Vec3::NEG_Y);
    (
        // (+ 0.0: -0 becomes +0, so straight down has yaw 0, not 180.)
        (d.x + 0.0).atan2(-d.z + 0.0).to_degrees(),
        d.y.clamp(-1.0, 1.0).asin().to_degrees(),
    )
}

/// The unit direction of a yaw and pitch (`yaw_pitch`'s inverse).
pub fn direction_of(yaw_deg: f32, pitch_deg: f32) -> Vec3 {
    let (y, p) = (yaw_deg.to_radians(), pitch_deg.to_radians());
    Vec3::new(p.cos() * y.sin(), p.sin(), -p.cos() * y.cos())
}

/// Make `l` a light of `kind` (a `LIGHT_KINDS` name), keeping what carries over: the
/// direction between a spot and a sun, the position between a spot and a point light. A
/// sun becoming a spot or point light is placed at `above` (over the scene's centre); a
/// point light becoming a spot or sun points down.
pub fn set_light_kind(l: &mut Light, kind: &str, above: Vec3) {
    let dir = match &l.kind {
        LightKind::Spot { direction, .. } | LightKind::Directional { direction } => *direction,
        LightKind::Point => Vec3::NEG_Y,
    };
    if l.is_directional() && kind != "directional" {
        l.position = above;
    }
    l.kind = match kind {
        "point" => LightKind::Point,
        "directional" => LightKind::Directional { direction: dir },
        _ => LightKind::Spot {
            direction: dir,
            inner_deg: 30.0,
            outer_deg: 45.0,
        },
    };
}

/// Where a sun turned spot or point light goes: over the scene's centre, 45 % of its
/// height up.
pub fn above_centre(scene: &Scene) -> Vec3 {
    let (lo, hi) = scene.bounds();
    (lo + hi) * 0.5 + Vec3::Y * (hi - lo).y.abs() * 0.45
}

/// The scene list, then per light its type, intensity and (spot, sun) direction.
fn scene_panel(ui: &mut egui::Ui, scene: &mut Scene, names: &[String], current: &str) -> Changes {
    let mut out = Changes::default();
    egui::ComboBox::from_label("scene")
        .selected_text(current)
        .show_ui(ui, |ui| {
            for n in names {
                if ui.selectable_label(n == current, n).clicked() && n != current {
                    out.scene = Some(n.clone());
                }
            }
        })
        .response
        .on_hover_text(
            "scenes/NAME.toml (models from ../shared/assets or --assets), with its [display] \
             and [settings]",
        );
    let above = above_centre(scene);
    for (i, l) in scene.lights.iter_mut().enumerate() {
        ui.separator();
        ui.label(format!("light {i}"));
        let mut kind = light_kind_name(&l.kind);
        egui::ComboBox::from_id_salt(("light kind", i))
            .selected_text(kind)
            .show_ui(ui, |ui| {
                for k in LIGHT_KINDS {
                    ui.selectable_value(&mut kind, k, k);
                }
            });
        if kind != light_kind_name(&l.kind) {
            set_light_kind(l, kind, above);
            out.light_kinds = true;
        }
        let unit = if l.is_directional() {
            " W/m²"
        } else {
            " W/sr"
        };
        out.lights |= ui
            .add(
                egui::Slider::new(&mut l.intensity, 0.0..=1000.0)
                    .logarithmic(true)
                    .suffix(unit)
                    .text("intensity"),
            )
            .changed();
        if let Some(d) = l.direction_mut() {
            let (mut yaw, mut pitch) = yaw_pitch(*d);
            let a = ui.add(
                egui::Slider::new(&mut yaw, -180.0..=180.0)
                    .suffix("°")
                    .text("yaw"),
            );
            let b = ui.add(
                egui::Slider::new(&mut pitch, -90.0..=90.0)
                    .suffix("°")
                    .text("pitch"),
            );
            if a.changed() || b.changed() {
                *d = direction_of(yaw, pitch);
                out.lights = true;
            }
        }
    }
    out
}

/// Distinct colours for the passes of the stacked graph, by position in the frame.
fn pass_colour(i: usize) -> egui::Color32 {
    const C: [(u8, u8, u8); 10] = [
        (230, 159, 0),
        (86, 180, 233),
        (0, 158, 115),
        (240, 228, 66),
        (0, 114, 178),
        (213, 94, 0),
        (204, 121, 167),
        (150, 150, 150),
        (120, 200, 120),
        (200, 80, 80),
    ];
    let (r, g, b) = C[i % C.len()];
    egui::Color32::from_rgb(r, g, b)
}

/// The pass names of the history, in frame order.
fn pass_names(history: &VecDeque<Sample>) -> Vec<&'static str> {
    let mut names: Vec<&'static str> = Vec::new();
    for s in history {
        for (n, _) in &s.passes {
            if !names.contains(n) {
                names.push(n);
            }
        }
    }
    names
}

/// Median and 95th percentile (nearest rank) of `v` (sorted here).
pub fn median_p95(v: &mut [f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    let rank = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
    (rank(0.5), rank(0.95))
}

fn profiler(ui: &mut egui::Ui, history: &VecDeque<Sample>) {
    let names = pass_names(history);
    // The stacked graph: one column per frame, one band per pass.
    let height = 90.0;
    let (rect, _) = ui.allocate_exact_size(
        egui::vec2(ui.available_width(), height),
        egui::Sense::hover(),
    );
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_black_alpha(160));
    let total = |s: &Sample| s.passes.iter().map(|p| p.1).sum::<f64>();
    let mut totals: Vec<f64> = history.iter().map(total).collect();
    let top = median_p95(&mut totals).1.max(1e-6) * 1.25;
    let w = rect.width() / HISTORY as f32;
    let offset = HISTORY - history.len();
    for (k, s) in history.iter().enumerate() {
        let x = rect.left() + (offset + k) as f32 * w;
        let mut y = rect.bottom();
        for (name, ms) in &s.passes {
            let h = (*ms / top) as f32 * height;
            let i = names.iter().position(|n| n == name).unwrap_or(0);
            let r = egui::Rect::from_min_max(
                egui::pos2(x, (y - h).max(rect.top())),
                egui::pos2(x + w.max(1.0), y),
            );
            painter.rect_filled(r, 0.0, pass_colour(i));
            y -= h;
        }
    }
    painter.text(
        rect.left_top() + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("{top:.1} ms"),
        egui::FontId::monospace(11.0),
        egui::Color32::WHITE,
    );
    // The table: median and p95 of each pass over the history.
    egui::Grid::new("pass table")
        .striped(true)
        .num_columns(3)
        .min_col_width(60.0)
        .show(ui, |ui| {
            ui.strong("pass");
            ui.strong("median ms");
            ui.strong("p95 ms");
            ui.end_row();
            for (i, name) in names.iter().enumerate() {
                let mut v: Vec<f64> = history
                    .iter()
                    .filter_map(|s| s.passes.iter().find(|p| p.0 == *name).map(|p| p.1))
                    .collect();
                let (m, p) = median_p95(&mut v);
                ui.colored_label(pass_colour(i), *name);
                ui.monospace(format!("{m:9.3}"));
                ui.monospace(format!("{p:9.3}"));
                ui.end_row();
            }
            let (m, p) = median_p95(&mut totals);
            ui.strong("frame (GPU)");
            ui.monospace(format!("{m:9.3}"));
            ui.monospace(format!("{p:9.3}"));
            ui.end_row();
            let mut cpu: Vec<f64> = history.iter().map(|s| s.cpu_ms).collect();
            let (m, p) = median_p95(&mut cpu);
            ui.strong("CPU (loop tick)");
            ui.monospace(format!("{m:9.3}"));
            ui.monospace(format!("{p:9.3}"));
            ui.end_row();
        });
    ui.small(format!("{} frames", history.len()));
}

fn plan(ui: &mut egui::Ui, plan: &[PlannedPass]) {
    egui::Grid::new("frame plan").striped(true).show(ui, |ui| {
        for p in plan {
            ui.monospace(p.decl.name);
            ui.label(p.status.label());
            ui.label(p.status.reason().unwrap_or_default());
            ui.end_row();
        }
    });
}

/// What the settings panel drew and did.
pub struct SettingsPanel {
    /// A setting changed (the renderer is rebuilt).
    pub changed: bool,
    /// The settings that got a widget, in order (every one of the vocabulary).
    pub shown: Vec<&'static str>,
}

/// One widget per setting of the vocabulary, then the command line of these settings.
/// A change the settings refuse (`IndirectSettings::validate`'s combinations) is undone
/// and its reason shown.
pub fn settings_panel(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    refused: &mut Option<String>,
) -> SettingsPanel {
    let mut out = SettingsPanel {
        changed: false,
        shown: Vec::new(),
    };
    egui::ComboBox::from_label("buffer view")
        .selected_text(format!("{:?}", settings.view))
        .show_ui(ui, |ui| {
            for v in super::input::VIEW_CYCLE {
                if ui
                    .selectable_label(settings.view == v, format!("{v:?}"))
                    .clicked()
                    && settings.view != v
                {
                    settings.view = v;
                    out.changed = true;
                }
            }
        })
        .response
        .on_hover_text("The image shown (V / B cycle it)");
    egui::Grid::new("settings").num_columns(2).show(ui, |ui| {
        for s in SETTINGS.iter() {
            out.shown.push(s.name);
            let before = s.get(settings);
            let acts = s.acts.is_none_or(|acts| acts(settings));
            ui.label(s.name).on_hover_text(s.help);
            let mut v = before.clone();
            ui.add_enabled_ui(acts, |ui| widget(ui, s, &mut v))
                .response
                .on_hover_text(s.help);
            ui.end_row();
            if v != before {
                match with_setting(settings, s, &v) {
                    Ok(next) => {
                        *settings = next;
                        *refused = None;
                        out.changed = true;
                    }
                    Err(e) => *refused = Some(format!("--{} {}: {e}", s.name, s.show(&v))),
                }
            }
        }
    });
    if let Some(r) = refused.as_deref() {
        ui.colored_label(egui::Color32::from_rgb(255, 120, 100), r);
    }
    ui.separator();
    ui.label("the same from the command line:");
    ui.add(egui::Label::new(egui::RichText::new(command_line(settings)).monospace()).wrap());
    out
}

/// `settings` with `setting` set to `value` and its coupled settings following (as the
/// flag would set them), or why the settings refuse the combination (the panel and the
/// script's `set`).
pub fn with_setting(
    settings: &Settings,
    setting: &Setting,
    value: &Value,
) -> Result<Settings, String> {
    let mut next = settings.clone();
    setting.set(&mut next, value);
    if let Some(couple) = setting.couple {
        couple(&mut next);
    }
    next.indirect.validate()?;
    Ok(next)
}

/// `bounce view` with the flags of every setting that differs from its default.
pub fn command_line(s: &Settings) -> String {
    let d = Settings::default();
    let mut cmd = String::from("bounce view");
    for set in SETTINGS.iter() {
        let v = set.get(s);
        if v == set.get(&d) {
            continue;
        }
        match (set.kind, &v) {
            (Kind::Switch, Value::Bool(false)) => cmd += &format!(" --{}", set.flag()),
            (Kind::Flag, Value::Bool(true)) => cmd += &format!(" --{}", set.name),
            _ => cmd += &format!(" --{} {}", set.name, set.show(&v)),
        }
    }
    if s.view != d.view {
        use clap::ValueEnum as _;
        if let Some(v) = s.view.to_possible_value() {
            cmd += &format!(" --view {}", v.get_name());
        }
    }
    cmd
}

/// The widget of one setting's value.
fn widget(ui: &mut egui::Ui, s: &Setting, v: &mut Value) {
    let unit = if s.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", s.unit)
    };
    match (s.kind, v) {
        (Kind::Bool | Kind::Switch | Kind::Flag, Value::Bool(b)) => {
            let r = ui.checkbox(b, "");
            clickable(ui, s.name, &r);
        }
        (Kind::Uint { min, max }, Value::Uint(n)) => {
            // Ranges up to 16384: a logarithmic slider keeps the small values reachable.
            ui.add(
                egui::Slider::new(n, min..=max)
                    .logarithmic(max > 64 * min.max(1))
                    .suffix(unit),
            );
        }
        (Kind::Float { min, max, .. }, Value::Float(x)) => {
            ui.add(float_slider(x, min, max, &unit));
        }
        (Kind::FloatOrAuto { min, max }, v) => {
            ui.horizontal(|ui| {
                let mut auto = *v == Value::Auto;
                if ui.checkbox(&mut auto, "auto").changed() {
                    *v = if auto {
                        Value::Auto
                    } else {
                        Value::Float(min.max(0.0).min(max.min(1.0)).max(min))
                    };
                }
                if let Value::Float(x) = v {
                    ui.add(float_slider(x, min, max, &unit));
                }
            });
        }
        (Kind::Fraction(list), Value::Uint(n)) => {
            egui::ComboBox::from_id_salt(s.name)
                .selected_text(s.show(&Value::Uint(*n)))
                .show_ui(ui, |ui| {
                    for &k in list {
                        ui.selectable_value(n, k, s.show(&Value::Uint(k)));
                    }
                });
        }
        (Kind::Choice(names), Value::Choice(c)) => {
            egui::ComboBox::from_id_salt(s.name)
                .selected_text(c.as_str())
                .show_ui(ui, |ui| {
                    for name in names() {
                        if ui.selectable_label(c == name, name).clicked() {
                            *c = name.to_string();
                        }
                    }
                });
        }
        (_, v) => {
            ui.label(s.show(v));
        }
    }
}

/// A slider over `[min, max]`; an infinite end is shown up to 100× the finite one.
fn float_slider<'a>(x: &'a mut f32, min: f32, max: f32, unit: &str) -> egui::Slider<'a> {
    let hi = if max.is_finite() {
        max
    } else {
        (min.abs().max(1.0) * 100.0).max(*x)
    };
    egui::Slider::new(x, min..=hi)
        .clamping(egui::SliderClamping::Never)
        .suffix(unit.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settings panel, drawn headless (an egui context without a window or GPU).
    fn draw_panel(settings: &mut Settings) -> SettingsPanel {
        let ctx = egui::Context::default();
        let mut refused = None;
        let mut out = None;
        let _ = ctx.run_ui(egui::RawInput::default(), |ui| {
            out = Some(settings_panel(ui, settings, &mut refused));
        });
        out.expect("the panel was drawn")
    }

    /// Every setting of the vocabulary gets a widget, in the table's order; drawing the
    /// panel changes nothing.
    #[test]
    fn every_setting_of_the_vocabulary_has_a_widget() {
        let mut s = Settings::default();
        let out = draw_panel(&mut s);
        let all: Vec<&str> = SETTINGS.iter().map(|s| s.name).collect();
        assert_eq!(out.shown, all);
        assert!(all.len() >= 40, "{} settings", all.len());
        assert!(!out.changed);
        assert_eq!(command_line(&s), "bounce view");
    }

    /// The equivalent command line names each changed setting as its flag takes it, and
    /// parsing those flags back gives the same settings.
    #[test]
    fn the_command_line_repeats_the_changed_settings() {
        let mut s = Settings::default();
        let set = |s: &mut Settings, name: &str, text: &str| {
            let setting = crate::settings::table::find(name).unwrap();
            setting.set(s, &setting.parse(text).unwrap());
        };
        set(&mut s, "rsm-samples", "64");
        set(&mut s, "ssao", "false");
        set(&mut s, "indirect-scale", "1/4");
        s.view = crate::renderer::View::AoRaw;
        let line = command_line(&s);
        assert_eq!(
            line,
            "bounce view --rsm-samples 64 --indirect-scale 1/4 --no-ssao --view ao-raw"
        );
        let mut back = Settings::default();
        for (flag, value) in [
            ("rsm-samples", "64"),
            ("indirect-scale", "1/4"),
            ("ssao", "false"),
        ] {
            set(&mut back, flag, value);
        }
        back.view = s.view;
        assert_eq!(command_line(&back), line);
    }

    /// Yaw and pitch round-trip a direction; the kinds keep what carries over (a spot's
    /// axis to a sun and back; a sun turned spot is placed above the scene).
    #[test]
    fn light_controls_round_trip() {
        for d in [
            Vec3::new(0.3, -0.8, 0.2),
            Vec3::NEG_Y * 0.999,
            Vec3::new(-1.0, 0.2, 0.5),
        ] {
            let (y, p) = yaw_pitch(d);
            let back = direction_of(y, p);
            assert!(
                (back - d.normalize()).length() < 1e-5,
                "{d} -> ({y}, {p}) -> {back}"
            );
        }
        assert_eq!(yaw_pitch(Vec3::ZERO), (0.0, -90.0));
        let mut l = Scene::default_scene().lights[0].clone();
        let axis = l.direction_mut().map(|d| *d).unwrap();
        set_light_kind(&mut l, "directional", Vec3::ONE);
        assert_eq!(l.kind, LightKind::Directional { direction: axis });
        set_light_kind(&mut l, "spot", Vec3::ONE);
        assert_eq!(l.position, Vec3::ONE);
        assert!(matches!(l.kind, LightKind::Spot { direction, .. } if direction == axis));
        set_light_kind(&mut l, "point", Vec3::ZERO);
        assert_eq!((l.kind.clone(), l.position), (LightKind::Point, Vec3::ONE));
        set_light_kind(&mut l, "spot", Vec3::ZERO);
        assert!(matches!(l.kind, LightKind::Spot { direction, .. } if direction == Vec3::NEG_Y));
    }

    /// Nearest-rank median and 95th percentile; empty gives zeros.
    #[test]
    fn median_and_p95_by_nearest_rank() {
        let mut v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(median_p95(&mut v), (50.0, 95.0));
        assert_eq!(median_p95(&mut [7.0]), (7.0, 7.0));
        assert_eq!(median_p95(&mut []), (0.0, 0.0));
    }
}
