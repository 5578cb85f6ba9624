//! The panel's "Measure this view": the ground truth of the camera and lights shown, at
//! a small size, path traced on a background thread while the window goes on drawing,
//! then the view's errors against it (`eval::measure_view`) and a toggle between the
//! image, the truth and the FLIP heat map.
//!
//! The renderer's side is rendered when the measurement starts (its own small renderer,
//! on the window's thread: the GPU is not shared with the thread), so the camera may move
//! on while the truth is traced.

use super::click::{button, clickable};
use crate::eval::measure_view::{self, ViewImages, ViewMeasure};
use crate::eval::reference::groundtruth::{self, GroundTruth, GtParams, PixelFilter, Rows};
use crate::gpu::Context;
use crate::renderer::Settings;
use crate::scene::Scene;
use anyhow::{bail, Result};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;

/// Default longer side of a measurement, pixels.
pub const DEFAULT_SIDE: u32 = 128;
/// Default samples per pixel of its truth.
pub const DEFAULT_SPP: u32 = 256;

/// Which image the measurement shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Shown {
    #[default]
    Image,
    Truth,
    Error,
}

impl Shown {
    pub const ALL: [(Shown, &'static str); 3] = [
        (Shown::Image, "image"),
        (Shown::Truth, "truth"),
        (Shown::Error, "error"),
    ];
}

/// A truth being traced.
struct Running {
    rows: Arc<Rows>,
    total: u32,
    images: ViewImages,
    thread: JoinHandle<GroundTruth>,
    summary: String,
}

/// The measurement's state and choices (kept by the window across frames).
pub struct Measure {
    /// Longer side of the measured image, pixels.
    pub side: u32,
    pub spp: u32,
    pub shown: Shown,
    running: Option<Running>,
    /// The last result; `generation` counts results (the panel reloads its textures when
    /// it changes).
    pub result: Option<ViewMeasure>,
    pub generation: u64,
    pub failed: Option<String>,
    textures: Option<(u64, [egui::TextureHandle; 3])>,
}

impl Default for Measure {
    fn default() -> Measure {
        Measure {
            side: DEFAULT_SIDE,
            spp: DEFAULT_SPP,
            shown: Shown::Image,
            running: None,
            result: None,
            generation: 0,
            failed: None,
            textures: None,
        }
    }
}

impl Measure {
    pub fn running(&self) -> bool {
        self.running.is_some()
    }

    /// Rows traced of the truth, 0..1, while one is traced.
    pub fn progress(&self) -> Option<f32> {
        self.running
            .as_ref()
            .map(|r| r.rows.done.load(Ordering::Relaxed) as f32 / r.total.max(1) as f32)
    }

    /// Render the view of `scene` with `settings` at the measurement's size (the aspect of
    /// `window`), then start tracing its truth. One at a time.
    pub fn start(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        settings: &Settings,
        window: (u32, u32),
    ) -> Result<()> {
        if self.running.is_some() {
            bail!("a measurement is already running");
        }
        let params = GtParams {
            spp: self.spp,
            seed: 1,
            filter: PixelFilter::Center,
        };
        params.validate().map_err(anyhow::Error::msg)?;
        let (w, h) = measure_view::measure_size(window.0, window.1, self.side);
        let images = measure_view::render_view(ctx, scene, settings, (w, h))?;
        let summary = format!("{w}x{h}, {} samples/pixel", params.half() * 2);
        let rows = Arc::new(Rows::default());
        let scene = scene.clone();
        let thread = {
            let rows = Arc::clone(&rows);
            std::thread::Builder::new()
                .name("ground truth".into())
                .spawn(move || groundtruth::render_with(&scene, w, h, &params, false, &rows))?
        };
        crate::outln!("measure: tracing the truth at {summary}");
        self.failed = None;
        self.running = Some(Running {
            rows,
            total: h,
            images,
            thread,
            summary,
        });
        Ok(())
    }

    /// Stop the truth being traced (its result is dropped).
    pub fn cancel(&mut self) {
        if let Some(r) = self.running.take() {
            r.rows.cancel.store(true, Ordering::Relaxed);
            let _ = r.thread.join();
            crate::outln!("measure: cancelled");
        }
    }

    /// Once the truth is traced: compare, keep the result, print it and return true.
    pub fn poll(&mut self) -> Result<bool> {
        if !self
            .running
            .as_ref()
            .is_some_and(|r| r.thread.is_finished())
        {
            return Ok(false);
        }
        let r = self.running.take().expect("running");
        let gt = match r.thread.join() {
            Ok(gt) => gt,
            Err(_) => {
                self.failed = Some("the ground-truth thread panicked".into());
                bail!("measure: the ground-truth thread panicked");
            }
        };
        let m = match measure_view::compare(&r.images, &gt) {
            Ok(m) => m,
            Err(e) => {
                self.failed = Some(format!("{e:#}"));
                return Err(e);
            }
        };
        crate::outln!(
            "measure: {}: indirect rel RMSE {:.1} %, FLIP {:.3} (final rel RMSE {:.1} %; the \
             truth's own noise {:.1} %), truth traced in {:.1} s",
            r.summary,
            100.0 * m.indirect.all.errors.rel_rmse,
            m.final_image.all.flip,
            100.0 * m.final_image.all.errors.rel_rmse,
            100.0 * m.truth_noise,
            m.truth_seconds
        );
        self.result = Some(m);
        self.generation += 1;
        Ok(true)
    }

    /// The panel's section: the size and samples, the button, the progress bar, then the
    /// errors and the image chosen. True when the button was clicked.
    pub fn panel(&mut self, ui: &mut egui::Ui) -> bool {
        let mut clicked = false;
        ui.horizontal(|ui| {
            ui.label("size");
            ui.add(
                egui::DragValue::new(&mut self.side)
                    .range(8..=measure_view::MAX_SIDE)
                    .suffix(" px"),
            )
            .on_hover_text("the longer side of the measured image (the window's aspect)");
            ui.label("truth");
            ui.add(
                egui::DragValue::new(&mut self.spp)
                    .range(2..=4096)
                    .suffix(" spp"),
            )
            .on_hover_text("samples per pixel of the path-traced ground truth");
        });
        match &self.running {
            Some(r) => {
                let p = self.progress().unwrap_or(0.0);
                ui.add(
                    egui::ProgressBar::new(p)
                        .show_percentage()
                        .text(format!("tracing the truth, {}", r.summary)),
                );
                if button(ui, "cancel").clicked() {
                    self.cancel();
                }
            }
            None => {
                clicked = button(ui, "Measure this view")
                    .on_hover_text(
                        "render the path-traced ground truth of this camera and these lights \
                         at the size above, in the background, then show this view's errors",
                    )
                    .clicked();
            }
        }
        if let Some(f) = &self.failed {
            ui.colored_label(egui::Color32::from_rgb(255, 120, 100), f);
        }
        let Some(m) = &self.result else {
            return clicked;
        };
        ui.label(format!(
            "indirect rel RMSE {:.1} %   FLIP {:.3}",
            100.0 * m.indirect.all.errors.rel_rmse,
            m.final_image.all.flip
        ));
        ui.small(format!(
            "{}x{}, truth {} spp in {:.1} s (its own noise {:.1} %); final rel RMSE {:.1} %",
            m.width,
            m.height,
            m.spp,
            m.truth_seconds,
            100.0 * m.truth_noise,
            100.0 * m.final_image.all.errors.rel_rmse
        ));
        ui.horizontal(|ui| {
            for (s, name) in Shown::ALL {
                let r = ui.selectable_value(&mut self.shown, s, name);
                clickable(ui, name, &r);
                if r.clicked() {
                    crate::outln!("measure: showing the {name}");
                }
            }
        });
        if self
            .textures
            .as_ref()
            .is_none_or(|t| t.0 != self.generation)
        {
            let load = |name: &str, rgba: &[u8]| {
                ui.ctx().load_texture(
                    name,
                    egui::ColorImage::from_rgba_unmultiplied(
                        [m.width as usize, m.height as usize],
                        rgba,
                    ),
                    egui::TextureOptions::NEAREST,
                )
            };
            self.textures = Some((
                self.generation,
                [
                    load("measured image", &m.image),
                    load("measured truth", &m.truth),
                    load("measured error", &m.heat),
                ],
            ));
        }
        if let Some((_, t)) = &self.textures {
            let tex = &t[self.shown as usize];
            let w = ui.available_width();
            let size = egui::vec2(w, w * m.height as f32 / m.width as f32);
            ui.image((tex.id(), size));
        }
        clicked
    }
}
