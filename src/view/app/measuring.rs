//! "Measure this view" in the window's loop: started by the panel's button (at the next
//! tick) or the script's `measure` (the script then waits for it), polled every tick.

use super::*;

impl App {
    /// Render this view at the measurement's size and start tracing its truth.
    pub(super) fn start_measure(&mut self) -> Result<()> {
        let ctx = self.ctx.as_ref().expect("context");
        let window = (self.settings.width, self.settings.height);
        self.tools
            .measure
            .start(ctx, &self.scene, &self.settings, window)
            .context("cannot measure this view")
    }

    /// The panel's button, and a truth traced: its errors are printed (and shown by the
    /// panel). A failure is shown in the panel; in a measurement the script waits for, it
    /// ends the run.
    pub(super) fn poll_measure(&mut self) -> Result<()> {
        if std::mem::take(&mut self.measure_asked) {
            if let Err(e) = self.start_measure() {
                crate::errln!("{e:#}");
                self.tools.measure.failed = Some(format!("{e:#}"));
            }
        }
        let polled = self.tools.measure.poll();
        if self.script_waits_for_measure && !self.tools.measure.running() {
            self.script_waits_for_measure = false;
            polled?;
        } else if let Err(e) = polled {
            crate::errln!("{e:#}");
        }
        Ok(())
    }

    /// The panel's "refresh thumbnails": one buffer a tick, rendered small (an error is
    /// shown, not fatal).
    pub(super) fn poll_thumbnails(&mut self) {
        let Some(view) = self.tools.buffers.queue.pop() else {
            return;
        };
        let ctx = self.ctx.as_ref().expect("context");
        let window = (self.settings.width, self.settings.height);
        let t0 = Instant::now();
        let b = &mut self.tools.buffers;
        match super::super::buffers::render_thumbnail(
            ctx,
            &self.scene,
            &self.settings,
            window,
            view,
        ) {
            Ok(t) => {
                if b.queue.is_empty() {
                    crate::outln!(
                        "thumbnails: {} buffers at {}x{}, the last in {:.0} ms",
                        super::super::input::VIEW_CYCLE.len(),
                        t.width,
                        t.height,
                        t0.elapsed().as_secs_f64() * 1e3
                    );
                }
                b.fresh.push(t);
            }
            Err(e) => {
                b.queue.clear();
                crate::errln!("cannot render the thumbnail of {view:?}: {e:#}");
            }
        }
    }

    /// The script waits: for its measurement, a click still under way or thumbnails
    /// being rendered.
    pub(super) fn script_held(&self) -> bool {
        self.script_waits_for_measure
            || self.overlay.as_ref().is_some_and(|o| o.clicking())
            || !self.tools.buffers.queue.is_empty()
    }
}

/// The setting `--target-ms` turns.
const KNOB: &str = "rsm-samples";

/// The knob's range, from the settings table.
pub(super) fn knob_range() -> (u32, u32) {
    use crate::settings::vocabulary::Kind;
    match crate::settings::table::find(KNOB).map(|s| s.kind) {
        Some(Kind::Uint { min, max }) => (min, max),
        _ => (1, 1),
    }
}

fn knob(settings: &Settings) -> u32 {
    use crate::settings::vocabulary::Value;
    match crate::settings::table::find(KNOB).map(|s| s.get(settings)) {
        Some(Value::Uint(n)) => n,
        _ => 0,
    }
}

/// A completed frame for the `--target-ms` controller: the knob it asks for is set as the
/// panel would set it (the renderer is rebuilt at the next frame).
pub(super) fn budget_frame(
    budget: &mut Option<super::super::budget::Budget>,
    settings: &mut Settings,
    renderer_dirty: &mut bool,
    passes: &[crate::gpu::PassTiming],
) {
    let Some(b) = budget.as_mut() else { return };
    let Some(n) = b.add_frame(passes, knob(settings)) else {
        return;
    };
    let Some(setting) = crate::settings::table::find(KNOB) else {
        return;
    };
    let v = crate::settings::vocabulary::Value::Uint(n);
    match super::super::overlay::with_setting(settings, setting, &v) {
        Ok(next) => {
            *settings = next;
            *renderer_dirty = true;
        }
        Err(e) => crate::errln!("target-ms: {KNOB} {n}: {e}"),
    }
}

/// The panel's budget line.
pub(super) fn budget_line(
    budget: &Option<super::super::budget::Budget>,
    s: &Settings,
) -> Option<String> {
    budget.as_ref().map(|b| b.describe(knob(s)))
}

/// The pixel to read back this frame for the value under the cursor: every
/// `PROBE_EVERY` frames (or now, for the script's `pointer`) while the pointer is inside
/// the window.
pub(super) fn probe_at(
    cursor: Option<(f64, f64)>,
    size: PhysicalSize<u32>,
    now: bool,
    frame: u64,
) -> Option<(u32, u32)> {
    let (x, y) = cursor?;
    let inside = x >= 0.0 && y >= 0.0 && x < size.width as f64 && y < size.height as f64;
    let due = now || frame.is_multiple_of(super::super::buffers::PROBE_EVERY);
    (inside && due).then_some((x as u32, y as u32))
}

/// The value under the cursor from the frame just read back (the caller waited for it),
/// printed when `print` (the script's `pointer`) asks.
pub(super) fn read_probe(
    renderer: &Renderer,
    at: (u32, u32),
    print: &mut bool,
) -> Result<Option<super::super::buffers::Probe>> {
    let images = renderer.read_images()?;
    let p = super::super::buffers::probe(&images.hdr, images.width, at, renderer.settings.view);
    if std::mem::take(print) {
        let text = p.as_ref().map_or("-".into(), |p| p.describe());
        crate::outln!("under the cursor: {text}");
    }
    Ok(p)
}
