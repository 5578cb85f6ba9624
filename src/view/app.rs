//! The winit application: window, presenter, renderer, input and the frame loop.
//!
//! One loop tick per `about_to_wait`: run the script commands due, apply held keys, then
//! render a frame unless the window is 0×0. A frame: (re)create the swapchain if needed,
//! (re)create the renderer if the swapchain size or the settings changed, wait for the
//! previous frame (the renderer's uniform buffer, query pool and targets exist once, so
//! its frames cannot overlap on the GPU), read that frame's timings, update uniforms,
//! acquire, record `Renderer::record` + the blit, submit, present.

use super::input::{
    action_for, cycle_view, fly_axis, light_aim, light_offset, light_translate, scene_size, Action,
    CameraMode, CameraRig, HELP,
};
use super::overlay::{Overlay, Status};
use super::script::{Command, Script};
use super::trace::{FrameRecord, PassTable, TraceRing};
use super::ViewOptions;
use crate::gpu::{
    BlitSource, Buffer, Context, Presented, Presenter, WindowFrame, WindowOutcome, FRAMES_IN_FLIGHT,
};
use crate::renderer::{Renderer, Settings};
use crate::scene::Scene;
use anyhow::{Context as _, Result};
use glam::Vec3;
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

mod commands;
mod measuring;
mod report;

/// Light move step: this fraction of the scene's diagonal per key press.
const LIGHT_STEP: f32 = 0.02;
/// Light aim step per key press, degrees.
const AIM_STEP_DEG: f32 = 2.0;
/// A scripted movement-key press moves for this long.
const SCRIPT_KEY_SECONDS: f32 = 1.0 / 30.0;
/// Tick interval while paused (0×0 window).
const PAUSED_TICK: Duration = Duration::from_millis(16);

/// (presented-frame index, tick start, submit time, CPU duration, width, height).
type PendingFrame = (u64, f64, f64, f64, u32, u32);

pub(super) struct App {
    ctx: Option<Context>,
    vsync: bool,
    initial_scene: Scene,
    scene: Scene,
    /// Wanted settings (the size is replaced by the swapchain's).
    settings: Settings,
    window: Option<Arc<Window>>,
    presenter: Option<Presenter<Window>>,
    /// The panel (egui), made with the window; shown while `visible`.
    overlay: Option<Overlay>,
    /// `--no-ui`: the overlay starts hidden.
    ui_at_start: bool,
    /// What the panel shows beside the timings (the memory report is refreshed with the
    /// once-a-second report).
    ui_status: Status,
    /// Root of `@assets/` paths for the scenes the panel or the script load.
    assets: PathBuf,
    /// A scene picked in the panel, loaded at the next tick.
    scene_to_load: Option<String>,
    renderer: Option<Renderer>,
    renderer_dirty: bool,
    uniforms_dirty: bool,
    swapchain_dirty: bool,
    /// Window size as last reported (0×0 while minimised).
    size: PhysicalSize<u32>,
    /// `minimize` from a script: the size stays 0×0 until `restore`.
    script_minimized: bool,
    /// The window system says the window is not visible: render as if 0×0.
    occluded: bool,
    rig: CameraRig,
    held: HashSet<KeyCode>,
    shift: bool,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    script: Option<Script>,
    /// The script's frame count: it stands still while the script waits for its
    /// measurement or a click under way (`script_held`).
    script_tick: u64,
    script_waits_for_measure: bool,
    /// "Measure this view" and the buffer viewer; `measure_asked`: the panel's button,
    /// started at the next tick.
    tools: super::overlay::Tools,
    measure_asked: bool,
    /// The script's `pointer`: print the next value under the cursor.
    print_probe: bool,
    /// `--target-ms`: the frame budget's controller.
    budget: Option<super::budget::Budget>,
    path: Option<(crate::app::MotionPath, u32)>,
    tick: u64,
    last_tick: Instant,
    presented: u64,
    /// Frames recorded while the previous one still ran (`Presenter::overlapped_frames`).
    overlapped: u64,
    paused: bool,
    screenshots: Vec<PathBuf>,
    shot_counter: u32,
    trace_counter: u32,
    trace: TraceRing,
    table: PassTable,
    /// Per frame-in-flight slot: (presented-frame index, tick start, submit time, CPU
    /// duration, width, height) of the frame whose timings are still to be read (once the
    /// slot's next acquire waited for it).
    pending: [Option<PendingFrame>; FRAMES_IN_FLIGHT],
    t0: Instant,
    window_start: Instant,
    window_frames: u32,
    error: Option<anyhow::Error>,
    quit: bool,
}

impl App {
    pub(super) fn new(ctx: Context, opts: ViewOptions) -> App {
        let rig = CameraRig::new(&opts.scene.camera, scene_size(&opts.scene));
        let now = Instant::now();
        App {
            ctx: Some(ctx),
            vsync: opts.vsync,
            initial_scene: opts.scene.clone(),
            scene: opts.scene,
            settings: opts.settings,
            window: None,
            presenter: None,
            overlay: None,
            ui_at_start: opts.ui,
            ui_status: Status {
                scenes: std::iter::once("default".to_string())
                    .chain(crate::scene::shipped_names())
                    .collect(),
                scene: opts.scene_name.clone(),
                ..Status::default()
            },
            assets: opts.assets.clone(),
            scene_to_load: None,
            renderer: None,
            renderer_dirty: true,
            uniforms_dirty: false,
            swapchain_dirty: true,
            size: PhysicalSize::new(0, 0),
            script_minimized: false,
            occluded: false,
            rig,
            held: HashSet::new(),
            shift: false,
            dragging: false,
            cursor: None,
            script: opts.script,
            script_tick: 0,
            script_waits_for_measure: false,
            tools: super::overlay::Tools::default(),
            measure_asked: false,
            print_probe: false,
            budget: opts
                .target_ms
                .map(|t| super::budget::Budget::new(t, measuring::knob_range())),
            path: opts.path,
            tick: 0,
            last_tick: now,
            presented: 0,
            overlapped: 0,
            paused: false,
            screenshots: Vec::new(),
            shot_counter: 0,
            trace_counter: 0,
            trace: TraceRing::default(),
            table: PassTable::default(),
            pending: [None; FRAMES_IN_FLIGHT],
            t0: now,
            window_start: now,
            window_frames: 0,
            error: None,
            quit: false,
        }
    }

    pub(super) fn presented(&self) -> u64 {
        self.presented
    }

    pub(super) fn overlapped(&self) -> u64 {
        self.overlapped
    }

    pub(super) fn take_error(&mut self) -> Option<anyhow::Error> {
        self.error.take()
    }

    /// Free the renderer, the swapchain and the surface, then the window. Idempotent.
    pub(super) fn teardown(&mut self) {
        if let Some(ctx) = &self.ctx {
            if let Some(p) = &self.presenter {
                let _ = p.wait_frames(ctx);
            }
            // The renderer first: its objects are retired, then destroyed by the wait.
            self.renderer = None;
            let _ = ctx.wait_idle();
            self.tools.measure.cancel();
            // No frame uses the overlay's buffers and textures any more.
            self.overlay = None;
            if let Some(p) = self.presenter.take() {
                self.overlapped += p.overlapped_frames();
            }
        }
        self.window = None;
    }

    fn us(&self, t: Instant) -> f64 {
        t.duration_since(self.t0).as_secs_f64() * 1e6
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: anyhow::Error) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        self.teardown();
        el.exit();
    }

    fn create_window(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let attrs = Window::default_attributes()
            .with_title("bounce view")
            .with_inner_size(PhysicalSize::new(
                self.settings.width.max(1),
                self.settings.height.max(1),
            ));
        let window = Arc::new(
            el.create_window(attrs)
                .context("cannot create the window")?,
        );
        let ctx = self.ctx.as_ref().expect("context");
        let presenter = Presenter::new(ctx, Arc::clone(&window), self.vsync)
            .context("cannot present to the window")?;
        self.size = window.inner_size();
        let mut overlay = Overlay::new(ctx, &window, crate::passes::composite::LDR_FORMAT)
            .context("cannot create the overlay")?;
        overlay.visible = self.ui_at_start;
        self.overlay = Some(overlay);
        self.ui_status.device = ctx.info.name.clone();
        crate::outln!("{HELP}");
        crate::outln!(
            "device: {} ({}), {} {:?}, vsync {}",
            ctx.info.name,
            ctx.info.device_type,
            if self.vsync {
                "present mode"
            } else {
                "no vsync:"
            },
            presenter.present_mode(),
            if self.vsync { "on" } else { "off" }
        );
        self.presenter = Some(presenter);
        self.window = Some(window);
        self.swapchain_dirty = true;
        Ok(())
    }

    /// The one handler for window size changes: real `Resized` events and scripted
    /// `minimize` (0×0) / `restore`.
    fn on_resize(&mut self, size: PhysicalSize<u32>) {
        if size != self.size {
            self.size = size;
            self.swapchain_dirty = true;
        }
    }

    fn camera_changed(&mut self) {
        self.rig.write(&mut self.scene.camera);
        self.uniforms_dirty = true;
    }

    fn action(&mut self, a: Action) -> Result<()> {
        let s = &mut self.settings;
        let mut rebuild = true;
        match a {
            Action::ToggleSsao => s.ssao.enabled = !s.ssao.enabled,
            Action::ToggleIndirect => s.indirect.enabled = !s.indirect.enabled,
            Action::ToggleInterpolation => s.indirect.interpolation = !s.indirect.interpolation,
            Action::ToggleShadows => s.shadows = !s.shadows,
            Action::CycleView(step) => s.view = cycle_view(s.view, step),
            Action::SsaoSamples(up) => commands::double_or_halve(s, "ssao-samples", up),
            Action::RsmSamples(up) => commands::double_or_halve(s, "rsm-samples", up),
            Action::ToggleOrbit => {
                self.rig.toggle_mode();
                rebuild = false;
            }
            Action::Reset => {
                self.scene = self.initial_scene.clone();
                self.rig = CameraRig::new(&self.scene.camera, scene_size(&self.scene));
                self.uniforms_dirty = true;
                rebuild = false;
            }
            Action::LightMove(local) => {
                let step = LIGHT_STEP * scene_size(&self.scene);
                let d = light_offset(&self.rig, local) * step;
                self.uniforms_dirty |= light_translate(&mut self.scene, d);
                return Ok(());
            }
            Action::LightAim(yaw, pitch) => {
                self.uniforms_dirty |=
                    light_aim(&mut self.scene, yaw * AIM_STEP_DEG, pitch * AIM_STEP_DEG);
                return Ok(());
            }
            Action::Screenshot => {
                self.shot_counter += 1;
                self.screenshots.push(PathBuf::from(format!(
                    "bounce-view-{:03}.png",
                    self.shot_counter
                )));
                return Ok(());
            }
            Action::Trace => {
                self.trace_counter += 1;
                let p = PathBuf::from(format!("bounce-trace-{:03}.json", self.trace_counter));
                return self.write_trace(&p);
            }
            Action::ToggleUi => {
                self.set_ui(None);
                return Ok(());
            }
            Action::Help => {
                crate::outln!("{HELP}\nnow: {}", self.status());
                return Ok(());
            }
            Action::Quit => {
                self.quit = true;
                return Ok(());
            }
        }
        if rebuild {
            self.renderer_dirty = true;
        }
        crate::outln!("{}", self.status());
        Ok(())
    }

    /// Show (`Some(true)`), hide or toggle (`None`) the overlay.
    fn set_ui(&mut self, on: Option<bool>) {
        if let Some(o) = self.overlay.as_mut() {
            o.visible = on.unwrap_or(!o.visible);
            crate::outln!("ui {}", on_off(o.visible));
        }
    }

    /// Load `name` (`default`, scenes/NAME.toml or a file) in place of the scene shown:
    /// camera and lights from the file, and its `[display]` and `[settings]` over the
    /// settings (as `--scene NAME` gives them, less the flags); the renderer is rebuilt.
    fn load_scene(&mut self, name: &str) -> Result<()> {
        let loaded = crate::scene::load(name, &self.assets)
            .with_context(|| format!("cannot load the scene {name:?}"))?;
        let d = &loaded.display;
        self.settings.exposure = d.exposure.unwrap_or(1.0);
        self.settings.tonemap = d.tonemap.unwrap_or_default();
        crate::settings::table::apply(&mut self.settings, &d.settings);
        self.scene = loaded.scene;
        self.initial_scene = self.scene.clone();
        self.rig = CameraRig::new(&self.scene.camera, scene_size(&self.scene));
        self.ui_status.scene = name.to_string();
        self.renderer_dirty = true;
        crate::outln!("scene {name}: {} triangles", self.scene.triangle_count());
        Ok(())
    }

    /// A key press, from the keyboard or a script.
    fn key(&mut self, key: KeyCode, shift: bool, repeat: bool, scripted: bool) -> Result<()> {
        if let Some(axis) = fly_axis(key) {
            if scripted {
                self.rig.fly(axis, SCRIPT_KEY_SECONDS);
                self.camera_changed();
            } else {
                self.held.insert(key);
            }
            return Ok(());
        }
        match action_for(key, shift) {
            // Only light moves repeat while held.
            Some(a @ (Action::LightMove(_) | Action::LightAim(..))) => self.action(a),
            Some(a) if !repeat => self.action(a),
            _ => Ok(()),
        }
    }

    fn tick(&mut self) -> Result<()> {
        let start = Instant::now();
        let dt = start.duration_since(self.last_tick).as_secs_f32().min(0.1);
        self.last_tick = start;
        self.poll_measure()?;
        self.poll_thumbnails();
        if self.script.is_some() && !self.script_held() {
            let due = self
                .script
                .as_mut()
                .map_or(Vec::new(), |s| s.take_due(self.script_tick));
            self.script_tick += 1;
            for t in due {
                self.command(t.command)
                    .with_context(|| format!("script line {}", t.line))?;
            }
        }
        self.tick += 1;
        if self.quit {
            return Ok(());
        }
        // A scene picked in the panel: an error (a model missing) is shown, not fatal.
        if let Some(name) = self.scene_to_load.take() {
            if let Err(e) = self.load_scene(&name) {
                crate::errln!("{e:#}");
            }
        }
        if let Some((p, n)) = self.path {
            let i = ((self.tick - 1) % n.max(1) as u64) as u32;
            p.place(&self.initial_scene, &mut self.scene, i, n);
            self.uniforms_dirty = true;
        }
        let axis: Vec3 = self.held.iter().filter_map(|k| fly_axis(*k)).sum();
        if axis != Vec3::ZERO {
            self.rig.fly(axis.normalize(), dt);
            self.camera_changed();
        }
        self.frame(start)
    }

    fn frame(&mut self, start: Instant) -> Result<()> {
        let ctx = self.ctx.as_ref().expect("context");
        let Some(presenter) = self.presenter.as_mut() else {
            return Ok(());
        };
        let size = if self.script_minimized || self.occluded {
            PhysicalSize::new(0, 0)
        } else {
            self.size
        };
        if size.width == 0 || size.height == 0 {
            if presenter.is_active() {
                // Same path as any resize: no swapchain while 0×0.
                presenter.recreate(ctx, ash::vk::Extent2D::default())?;
                crate::outln!("paused (window is 0x0)");
            }
            self.paused = true;
            return Ok(());
        }
        if self.swapchain_dirty || !presenter.is_active() {
            let extent = ash::vk::Extent2D {
                width: size.width,
                height: size.height,
            };
            let ok = presenter.recreate(ctx, extent)?;
            self.swapchain_dirty = false;
            if !ok {
                self.paused = true;
                return Ok(());
            }
            if self.paused {
                crate::outln!("resumed");
            }
        }
        self.paused = false;
        let extent = presenter.extent();
        let stale = match &self.renderer {
            Some(r) => r.settings.width != extent.width || r.settings.height != extent.height,
            None => true,
        };
        if stale && !self.renderer_dirty {
            if let Some(r) = self.renderer.as_mut() {
                // Only the size changed: rebuild the size-dependent targets and passes.
                presenter.wait_frames(ctx)?;
                self.settings.width = extent.width;
                self.settings.height = extent.height;
                let t = Instant::now();
                r.resize(ctx, &self.scene, extent.width, extent.height)
                    .context("cannot resize the renderer")?;
                crate::outln!(
                    "renderer resized to {}x{} in {:.0} ms",
                    extent.width,
                    extent.height,
                    t.elapsed().as_secs_f64() * 1e3
                );
                self.uniforms_dirty = false;
                self.pending = [None; FRAMES_IN_FLIGHT];
                if let Some(b) = self.budget.as_mut() {
                    b.restart();
                }
            }
        }
        let stale = match &self.renderer {
            Some(r) => r.settings.width != extent.width || r.settings.height != extent.height,
            None => true,
        };
        if stale || self.renderer_dirty {
            presenter.wait_frames(ctx)?;
            // Retired now, destroyed at the next allocation (the frames completed).
            self.renderer = None;
            self.settings.width = extent.width;
            self.settings.height = extent.height;
            let t = Instant::now();
            let r = Renderer::new(ctx, &self.scene, self.settings.clone())
                .context("cannot create the renderer")?;
            crate::outln!(
                "renderer {}x{} built in {:.0} ms",
                extent.width,
                extent.height,
                t.elapsed().as_secs_f64() * 1e3
            );
            self.renderer = Some(r);
            self.renderer_dirty = false;
            self.uniforms_dirty = false;
            self.pending = [None; FRAMES_IN_FLIGHT];
            if let Some(b) = self.budget.as_mut() {
                b.restart();
            }
        }
        // Textures egui freed last frame: once no frame in flight samples them.
        if let Some(o) = self.overlay.as_mut().filter(|o| o.textures_to_free()) {
            presenter.wait_frames(ctx)?;
            o.free_textures()?;
        }
        let renderer = self.renderer.as_mut().expect("renderer");
        // The panel over this frame; a setting it changed rebuilds the renderer at the
        // next frame (as the CLI flag would make it).
        let mut overlay = self.overlay.as_mut().filter(|o| o.visible);
        if let (Some(o), Some(w)) = (overlay.as_deref_mut(), self.window.as_ref()) {
            self.ui_status.plan = renderer.last_plan().to_vec();
            self.ui_status.budget = measuring::budget_line(&self.budget, &self.settings);
            let c = o.run(
                w,
                &mut self.settings,
                &mut self.scene,
                &self.ui_status,
                &mut self.tools,
            )?;
            self.measure_asked |= c.measure;
            if c.settings {
                self.renderer_dirty = true;
                crate::outln!("{}", super::overlay::command_line(&self.settings));
            }
            self.uniforms_dirty |= c.lights;
            self.scene_to_load = c.scene;
            if c.light_kinds {
                // Its layers changed: this renderer cannot draw the light any more; the
                // next tick builds the one that can.
                self.renderer_dirty = true;
                return Ok(());
            }
        }
        if self.uniforms_dirty {
            renderer.update_uniforms(&self.scene)?;
            self.uniforms_dirty = false;
        }
        let capture: Option<Buffer> = if self.screenshots.is_empty() {
            None
        } else {
            presenter.create_capture_buffer(ctx)?
        };
        // Without a capturable swapchain, screenshots read the renderer's image back; so
        // does the value under the cursor, every PROBE_EVERY frames.
        let probe = measuring::probe_at(self.cursor, self.size, self.print_probe, self.presented)
            .filter(|_| !overlay.as_ref().is_some_and(|o| o.wants_pointer()));
        let readback = (!self.screenshots.is_empty() && capture.is_none()) || probe.is_some();
        let src = BlitSource::from(renderer.display_image()?);
        let submit = Instant::now();
        // Frames in flight: the acquire waits only for the frame last submitted in this
        // slot (FRAMES_IN_FLIGHT ago); the previous frame may still run on the GPU while
        // this one is recorded into the other slot's uniforms and queries.
        let mut target = WindowFrame::new(presenter, src, capture.as_ref());
        let mut pass = overlay.map(|o| o.pass());
        let submitted = renderer.frame_with(
            ctx,
            &mut target,
            readback,
            pass.as_mut()
                .map(|p| p as &mut dyn crate::renderer::Overlay),
        );
        let outcome = target.into_outcome();
        let submitted = match submitted {
            Ok(Some(f)) => f,
            Ok(None) => {
                if outcome == WindowOutcome::OutOfDate {
                    self.swapchain_dirty = true;
                }
                return Ok(());
            }
            Err(e) => {
                drop(capture);
                return Err(e.into());
            }
        };
        if outcome == WindowOutcome::Presented(Presented::NeedsRecreate) {
            self.swapchain_dirty = true;
        }
        let slot = submitted.slot;
        if let (Some(passes), Some((index, cpu_start, submit, cpu_dur, w, h))) =
            (submitted.completed, self.pending[slot].take())
        {
            self.table.add(&passes);
            if let Some(o) = self.overlay.as_mut() {
                o.add_frame(&passes, cpu_dur * 1e-3);
            }
            measuring::budget_frame(
                &mut self.budget,
                &mut self.settings,
                &mut self.renderer_dirty,
                &passes,
            );
            self.trace.push(FrameRecord {
                index,
                width: w,
                height: h,
                cpu_start_us: cpu_start,
                cpu_dur_us: cpu_dur,
                submit_us: submit,
                passes,
            });
        }
        let end = Instant::now();
        self.pending[slot] = Some((
            self.presented,
            start.duration_since(self.t0).as_secs_f64() * 1e6,
            submit.duration_since(self.t0).as_secs_f64() * 1e6,
            end.duration_since(start).as_secs_f64() * 1e6,
            extent.width,
            extent.height,
        ));
        self.presented += 1;
        self.window_frames += 1;
        if let Some(at) = probe {
            presenter.wait_frames(ctx)?;
            self.tools.buffers.probe = measuring::read_probe(renderer, at, &mut self.print_probe)?;
        }

        if !self.screenshots.is_empty() {
            presenter.wait_frames(ctx)?;
            let rgba = match &capture {
                Some(b) => presenter.capture_rgba(b),
                None => renderer.read_images().map(|i| i.ldr),
            };
            drop(capture);
            let rgba = rgba?;
            for p in std::mem::take(&mut self.screenshots) {
                crate::output::write_png(&p, extent.width, extent.height, &rgba)?;
                crate::outln!(
                    "wrote {} ({}x{}, {:?})",
                    p.display(),
                    extent.width,
                    extent.height,
                    self.settings.view
                );
            }
        }
        self.report(end);
        Ok(())
    }
}

fn on_off(b: bool) -> &'static str {
    if b {
        "on"
    } else {
        "off"
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.window.is_some() || self.error.is_some() {
            return;
        }
        if let Err(e) = self.create_window(el) {
            self.fail(el, e);
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        // The panel sees every event first; what it takes (a click or drag on it, keys
        // while a field has focus) does not reach the camera or the key actions.
        let taken = match (self.overlay.as_mut(), self.window.as_ref()) {
            (Some(o), Some(w)) => o.on_window_event(w, &event),
            _ => false,
        };
        let over_panel = self.overlay.as_ref().is_some_and(|o| o.wants_pointer());
        let input = matches!(
            event,
            WindowEvent::KeyboardInput { .. }
                | WindowEvent::MouseInput { .. }
                | WindowEvent::MouseWheel { .. }
        );
        if taken && input {
            return;
        }
        let r = match event {
            WindowEvent::CloseRequested => {
                self.quit = true;
                Ok(())
            }
            WindowEvent::Resized(size) => {
                if !self.script_minimized {
                    self.on_resize(size);
                }
                Ok(())
            }
            WindowEvent::Occluded(hidden) => {
                self.occluded = hidden;
                Ok(())
            }
            WindowEvent::ModifiersChanged(m) => {
                self.shift = m.state().shift_key();
                Ok(())
            }
            WindowEvent::KeyboardInput { event, .. } => match event.physical_key {
                PhysicalKey::Code(code) => match event.state {
                    ElementState::Pressed => self.key(code, self.shift, event.repeat, false),
                    ElementState::Released => {
                        self.held.remove(&code);
                        Ok(())
                    }
                },
                PhysicalKey::Unidentified(_) => Ok(()),
            },
            WindowEvent::Focused(false) => {
                self.held.clear();
                self.dragging = false;
                Ok(())
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.dragging = state == ElementState::Pressed && !over_panel;
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some((x, y))) = (self.dragging, self.cursor) {
                    self.rig
                        .drag((position.x - x) as f32, (position.y - y) as f32);
                    self.camera_changed();
                }
                self.cursor = Some((position.x, position.y));
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                self.rig.scroll(lines);
                if self.rig.mode == CameraMode::Orbit {
                    self.camera_changed();
                }
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = r {
            self.fail(el, e);
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        if self.error.is_some() {
            return;
        }
        if !self.quit {
            if let Err(e) = self.tick() {
                self.fail(el, e);
                return;
            }
        }
        if self.quit {
            if self.window_frames > 0 {
                self.write_report(Instant::now());
            }
            self.teardown();
            el.exit();
            return;
        }
        el.set_control_flow(if self.paused {
            ControlFlow::WaitUntil(Instant::now() + PAUSED_TICK)
        } else {
            ControlFlow::Poll
        });
    }

    fn exiting(&mut self, _el: &ActiveEventLoop) {
        self.teardown();
    }
}
