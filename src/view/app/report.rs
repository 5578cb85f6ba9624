//! The window's reports: the title, the once-a-second per-pass table on the terminal
//! (and the panel's fps and memory), the status line and the Chrome trace.

use super::*;

impl App {
    pub(super) fn set_title(&self, text: &str) {
        if let Some(w) = &self.window {
            w.set_title(text);
        }
    }

    pub(super) fn status(&self) -> String {
        let s = &self.settings;
        format!(
            "{}x{} view {:?}, SSAO {} ({} samples), indirect {} ({} samples, interpolation {}), shadows {}, camera {:?}",
            s.width,
            s.height,
            s.view,
            on_off(s.ssao.enabled),
            s.ssao.samples,
            on_off(s.indirect.enabled),
            s.indirect.samples,
            on_off(s.indirect.interpolation),
            on_off(s.shadows),
            self.rig.mode
        )
    }

    pub(super) fn write_trace(&self, path: &std::path::Path) -> Result<()> {
        let device = self
            .ctx
            .as_ref()
            .map(|c| c.info.name.clone())
            .unwrap_or_default();
        let json = self.trace.chrome_trace(&device);
        std::fs::write(path, serde_json::to_string(&json)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        crate::outln!(
            "wrote {} ({} frames of per-pass timings)",
            path.display(),
            self.trace.len()
        );
        Ok(())
    }

    /// Window title (fps, frame ms, GPU ms) and the per-pass table, once a second.
    pub(super) fn report(&mut self, now: Instant) {
        let el = now.duration_since(self.window_start).as_secs_f64();
        if el < 1.0 && self.presented > 1 {
            return;
        }
        self.write_report(now);
    }

    /// The report of the frames since the last one, whatever the time (also at exit, so a
    /// run shorter than a second still prints its per-pass table).
    pub(super) fn write_report(&mut self, now: Instant) {
        let el = now.duration_since(self.window_start).as_secs_f64();
        let fps = self.window_frames as f64 / el.max(1e-9);
        let gpu = self.table.gpu_ms();
        self.ui_status.fps = fps;
        self.ui_status.frame_ms = 1e3 / fps.max(1e-9);
        if let Some(ctx) = &self.ctx {
            self.ui_status.memory = ctx.memory_report().table();
        }
        let s = &self.settings;
        self.set_title(&format!(
            "bounce view - {fps:.1} fps, {:.1} ms/frame (GPU {gpu:.1} ms) - {}x{} {:?}",
            1e3 / fps.max(1e-9),
            s.width,
            s.height,
            s.view
        ));
        if self.table.frames() > 0 {
            let header = format!(
                "[{:.1} s] {fps:.1} fps, {:.2} ms/frame, {}x{}, view {:?}; per-pass GPU ms (mean of {} frames):",
                self.us(now) * 1e-6,
                1e3 / fps.max(1e-9),
                s.width,
                s.height,
                s.view,
                self.table.frames()
            );
            crate::out!("{}", self.table.take_table(&header));
            // Passes the plan did not run in the last frame (skipped, or cached: the RSM
            // while only the camera moves).
            if let Some(r) = &self.renderer {
                for p in r.last_plan().iter().filter(|p| p.status.reason().is_some()) {
                    let why = p.status.reason().unwrap_or_default();
                    crate::outln!("  {:<22} {} ({why})", p.decl.name, p.status.label());
                }
            }
        }
        self.window_start = now;
        self.window_frames = 0;
    }
}
