//! `bounce view`: the interactive window. The frame is the one `bounce render` makes
//! (`Renderer::record`); this module only adds the window (winit), the swapchain
//! (`gpu::Presenter`: surface, swapchain, frames in flight, blit of the display image),
//! input (`input`), scripted input (`script`) and live timings (`trace`).

mod app;
pub mod budget;
pub mod buffers;
pub mod click;
pub mod input;
pub mod measure;
pub mod overlay;
pub mod script;
pub mod trace;

use crate::gpu::{surface_extensions, Context, ContextOptions};
use crate::renderer::Settings;
use crate::scene::Scene;
use anyhow::{bail, Context as _, Result};
use raw_window_handle::HasDisplayHandle;
pub use script::Script;
use winit::event_loop::EventLoop;

pub struct ViewOptions {
    pub scene: Scene,
    /// Render settings; `width`/`height` are the initial window size (the render
    /// resolution then follows the window).
    pub settings: Settings,
    /// FIFO presentation (on) or MAILBOX/IMMEDIATE (off, for profiling).
    pub vsync: bool,
    /// The overlay (profiler and settings panel) is shown at the start (`--no-ui`: not).
    pub ui: bool,
    /// `--target-ms`: a frame budget the RSM samples are fitted to (`budget`).
    pub target_ms: Option<f64>,
    /// The `--scene` argument (the panel's scene list starts there) and the root of
    /// `@assets/` paths for the scenes the panel loads.
    pub scene_name: String,
    pub assets: std::path::PathBuf,
    pub script: Option<Script>,
    /// Validation and device choice; the surface extensions are added here.
    pub context: ContextOptions,
    /// A motion played over this many frames, then again (`view --path`).
    pub path: Option<(crate::app::MotionPath, u32)>,
}

#[derive(Debug)]
pub struct ViewSummary {
    pub frames_presented: u64,
    /// Validation errors + warnings, including those reported at device/instance
    /// destruction (leaks). 0 when validation is off.
    pub validation_messages: u64,
}

/// Open the window and run until it is closed (or the script quits). Prints
/// `frames presented: N` and, with validation, `validation: N message(s)` at exit,
/// counted after the device and instance are destroyed.
pub fn run(opts: ViewOptions) -> Result<ViewSummary> {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        bail!(
            "no display: set DISPLAY (X11) or WAYLAND_DISPLAY; headless, run Xvfb \
             (`Xvfb :99 -screen 0 1280x1024x24 &` then DISPLAY=:99)"
        );
    }
    let event_loop = EventLoop::new().context("cannot open the window system")?;
    let display = event_loop
        .display_handle()
        .context("no display handle")?
        .as_raw();
    let mut copts = opts.context.clone();
    copts.surface_extensions = surface_extensions(display)?;
    let ctx = Context::new(&copts).context("cannot initialise Vulkan")?;
    let counter = ctx.validation_counter();
    let validation = ctx.validation_enabled();
    let mut app = app::App::new(ctx, opts);
    let loop_result = event_loop.run_app(&mut app);
    // Idempotent: frees every Vulkan object and the window if the loop did not.
    app.teardown();
    let frames_presented = app.presented();
    let frames_overlapped = app.overlapped();
    let app_error = app.take_error();
    // Drops the context: device, messenger, instance (leaks are reported here).
    drop(app);
    crate::outln!("frames presented: {frames_presented}");
    crate::outln!(
        "frames in flight: {frames_overlapped} of {frames_presented} frames were recorded while \
         the previous one still ran on the GPU (up to {} frames in flight)",
        crate::gpu::FRAMES_IN_FLIGHT
    );
    let validation_messages = if validation { counter.count() } else { 0 };
    if validation {
        crate::errln!("validation: {validation_messages} message(s)");
    }
    if let Some(e) = app_error {
        return Err(e);
    }
    loop_result.context("window event loop failed")?;
    if validation_messages > 0 {
        bail!(
            "{validation_messages} Vulkan validation message(s) were reported (see the log above)"
        );
    }
    Ok(ViewSummary {
        frames_presented,
        validation_messages,
    })
}
