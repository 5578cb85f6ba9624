//! The panel's buffer viewer: every buffer the composite can show (`input::VIEW_CYCLE`:
//! the G-buffer, raw and blurred AO, the RSM's flux, normal and position, the low-res and
//! interpolated indirect light, the failed-pixel mask, …) as a thumbnail, rendered on
//! request, one per frame, by a small renderer of its own (the window's frames in flight
//! are left alone);
//! a click on one shows it full screen (the buffer view). Beside them, the value under the
//! cursor: the shown buffer's linear RGBA at the pointer, read back from the window's
//! renderer every `PROBE_EVERY` frames while the pointer is over the image.

use super::click::{button, clickable};
use crate::gpu::Context;
use crate::renderer::{Renderer, Settings, View};
use crate::scene::Scene;
use anyhow::Result;
use clap::ValueEnum as _;

/// Longer side of a thumbnail, pixels.
pub const THUMB_SIDE: u32 = 96;
/// Frames between two reads of the value under the cursor (each waits for the frame).
pub const PROBE_EVERY: u64 = 10;

/// A view's command-line name (`ao-raw`).
pub fn view_name(v: View) -> String {
    v.to_possible_value()
        .map_or_else(|| format!("{v:?}"), |p| p.get_name().to_string())
}

/// One buffer rendered at `THUMB_SIDE` (the window's aspect) by a renderer of its own,
/// built for that view (a renderer's passes are those of the view it was built for: with
/// no ambient light the AO passes exist only for the AO views): sRGB RGBA8, as the window
/// shows it.
pub fn render_thumbnail(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    window: (u32, u32),
    view: View,
) -> Result<Thumbnail> {
    let (w, h) = crate::eval::measure_view::measure_size(window.0, window.1, THUMB_SIDE);
    let mut s = settings.clone();
    (s.width, s.height, s.view) = (w, h, view);
    let mut r = Renderer::new(ctx, scene, s)?;
    r.render_frame(ctx, true)?;
    Ok(Thumbnail {
        view,
        width: w,
        height: h,
        rgba: r.read_images()?.ldr,
    })
}

pub struct Thumbnail {
    pub view: View,
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// The value under the cursor.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    pub x: u32,
    pub y: u32,
    pub view: View,
    pub rgba: [f32; 4],
}

impl Probe {
    pub fn describe(&self) -> String {
        let [r, g, b, a] = self.rgba;
        format!(
            "{} at ({}, {}): {r:.4} {g:.4} {b:.4} {a:.4}",
            view_name(self.view),
            self.x,
            self.y
        )
    }
}

/// The pixel (`x`, `y`) of a read-back RGBA float image `width` wide.
pub fn probe(hdr: &[f32], width: u32, (x, y): (u32, u32), view: View) -> Option<Probe> {
    let i = 4 * (y as usize * width as usize + x as usize);
    let p = hdr.get(i..i + 4)?;
    Some(Probe {
        x,
        y,
        view,
        rgba: [p[0], p[1], p[2], p[3]],
    })
}

/// The viewer's state, kept by the window.
#[derive(Default)]
pub struct Buffers {
    /// "refresh thumbnails" clicked: the views still to render, one per tick.
    pub queue: Vec<View>,
    /// Rendered, not yet turned into textures.
    pub fresh: Vec<Thumbnail>,
    textures: Vec<(View, egui::TextureHandle, f32)>,
    pub probe: Option<Probe>,
}

impl Buffers {
    /// The panel's section; a thumbnail clicked sets `view` (true: changed).
    pub fn panel(&mut self, ui: &mut egui::Ui, view: &mut View) -> bool {
        for t in self.fresh.drain(..) {
            let image = egui::ColorImage::from_rgba_unmultiplied(
                [t.width as usize, t.height as usize],
                &t.rgba,
            );
            let name = format!("thumbnail {}", view_name(t.view));
            let tex = ui
                .ctx()
                .load_texture(name, image, egui::TextureOptions::LINEAR);
            let aspect = t.height as f32 / t.width.max(1) as f32;
            self.textures.retain(|(v, ..)| *v != t.view);
            self.textures.push((t.view, tex, aspect));
        }
        // In the order of the buffer views.
        self.textures
            .sort_by_key(|(v, ..)| super::input::VIEW_CYCLE.iter().position(|x| x == v));
        ui.label(match &self.probe {
            Some(p) => format!("under the cursor: {}", p.describe()),
            None => "under the cursor: (move the pointer over the image)".into(),
        })
        .on_hover_text("the shown buffer's linear RGBA at the pointer (read back every 10 frames)");
        if self.queue.is_empty() {
            if button(ui, "refresh thumbnails")
                .on_hover_text("render every buffer of this view at 96 px, one per frame")
                .clicked()
            {
                self.queue = super::input::VIEW_CYCLE.iter().rev().copied().collect();
            }
        } else {
            let n = super::input::VIEW_CYCLE.len();
            ui.add(
                egui::ProgressBar::new((n - self.queue.len()) as f32 / n as f32)
                    .text("rendering the thumbnails"),
            );
        }
        let mut changed = false;
        let w = ((ui.available_width() - 16.0) / 3.0).max(32.0);
        egui::Grid::new("thumbnails").num_columns(3).show(ui, |ui| {
            for (i, (v, tex, aspect)) in self.textures.iter().enumerate() {
                let label = format!("view {}", view_name(*v));
                let selected = *view == *v;
                let r = ui
                    .vertical(|ui| {
                        let img = egui::Image::new((tex.id(), egui::vec2(w, w * aspect)))
                            .sense(egui::Sense::click());
                        let r = ui.add(img);
                        let text = egui::RichText::new(view_name(*v)).small();
                        ui.label(if selected { text.strong() } else { text });
                        r
                    })
                    .inner
                    .on_hover_text("show it full screen");
                clickable(ui, &label, &r);
                if r.clicked() && !selected {
                    *view = *v;
                    changed = true;
                }
                if i % 3 == 2 {
                    ui.end_row();
                }
            }
        });
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_probe_reads_the_pixel_and_refuses_outside() {
        let (w, h) = (3u32, 2u32);
        let hdr: Vec<f32> = (0..w * h * 4).map(|i| i as f32).collect();
        let p = probe(&hdr, w, (2, 1), View::Ao).unwrap();
        assert_eq!(p.rgba, [20.0, 21.0, 22.0, 23.0]);
        assert_eq!(
            p.describe(),
            "ao at (2, 1): 20.0000 21.0000 22.0000 23.0000"
        );
        assert!(probe(&hdr, w, (0, 2), View::Ao).is_none());
        assert_eq!(view_name(View::AoRaw), "ao-raw");
    }
}
