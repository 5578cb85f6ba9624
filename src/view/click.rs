//! The script's `click LABEL`: the panel's labelled widgets (its buttons, section headers,
//! on/off settings and the measurement's image toggle) register where they are drawn each
//! frame; a click is then the pointer moved over the widget's centre, pressed and
//! released, fed to egui as the mouse's events are (the panel's own code handles it), and
//! the pointer gone in the next frame.

use std::collections::VecDeque;

/// Where the frame's registry lives in egui's memory.
fn key() -> egui::Id {
    egui::Id::new("clickable widgets")
}

/// Register `r` under `label` when it is on screen (a widget scrolled out of the panel's
/// view cannot be clicked).
pub fn clickable(ui: &egui::Ui, label: &str, r: &egui::Response) {
    if !ui.is_rect_visible(r.rect) {
        return;
    }
    let rect = r.rect.intersect(ui.clip_rect());
    ui.ctx().data_mut(|d| {
        d.get_temp_mut_or_default::<Vec<(String, egui::Rect)>>(key())
            .push((label.to_string(), rect))
    });
}

/// A button registered under its text.
pub fn button(ui: &mut egui::Ui, label: &str) -> egui::Response {
    let r = ui.button(label);
    clickable(ui, label, &r);
    r
}

/// The labels registered by the last frame, with their rectangles.
pub fn registered(ctx: &egui::Context) -> Vec<(String, egui::Rect)> {
    ctx.data(|d| d.get_temp::<Vec<(String, egui::Rect)>>(key()))
        .unwrap_or_default()
}

/// Clicks asked for and the one under way.
#[derive(Default)]
pub struct Clicker {
    queue: VecDeque<egui::Pos2>,
    /// Clicked in the last frame: the pointer leaves in this one.
    pressed: Option<egui::Pos2>,
}

impl Clicker {
    /// Queue a click on the widget labelled `label` in the last frame, or say which labels
    /// there are.
    pub fn click(&mut self, ctx: &egui::Context, label: &str) -> Result<(), String> {
        let all = registered(ctx);
        match all.iter().find(|(l, _)| l == label) {
            Some((_, rect)) => {
                self.queue.push_back(rect.center());
                Ok(())
            }
            None => {
                let mut names: Vec<&str> = all.iter().map(|(l, _)| l.as_str()).collect();
                names.dedup();
                Err(format!(
                    "no widget labelled {label:?} is on the panel (on screen now: {})",
                    names.join(", ")
                ))
            }
        }
    }

    /// No click under way or queued.
    pub fn idle(&self) -> bool {
        self.queue.is_empty() && self.pressed.is_none()
    }

    /// Before a frame: add this frame's pointer events to `input` and clear the registry
    /// the frame fills again.
    pub fn begin_frame(&mut self, ctx: &egui::Context, input: &mut egui::RawInput) {
        ctx.data_mut(|d| d.remove::<Vec<(String, egui::Rect)>>(key()));
        let button = |pos, pressed| egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        };
        // Press and release in one frame: egui counts a click only when the button is
        // released within 0.8 s of the press, and a lavapipe frame can take longer. The
        // pointer leaves in the next frame (no hover left behind).
        if self.pressed.take().is_some() {
            input.events.push(egui::Event::PointerGone);
        } else if let Some(pos) = self.queue.pop_front() {
            input.events.push(egui::Event::PointerMoved(pos));
            input.events.push(button(pos, true));
            input.events.push(button(pos, false));
            self.pressed = Some(pos);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One frame of a window with a button and a checkbox, clicks fed by `clicker`; a
    /// second passes per frame (a slow lavapipe frame: longer than egui's 0.8 s click).
    fn frame(ctx: &egui::Context, clicker: &mut Clicker, on: &mut bool) -> bool {
        let mut input = egui::RawInput {
            time: Some(ctx.input(|i| i.time) + 1.0),
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(400.0, 300.0),
            )),
            ..Default::default()
        };
        clicker.begin_frame(ctx, &mut input);
        let mut clicked = false;
        let _ = ctx.run_ui(input, |ui| {
            egui::Window::new("panel")
                .vscroll(true)
                .show(ui.ctx(), |ui| {
                    clicked = button(ui, "go").clicked();
                    let r = ui.checkbox(on, "");
                    clickable(ui, "switch", &r);
                });
        });
        clicked
    }

    #[test]
    fn a_click_by_label_presses_and_releases_over_the_widget_in_one_frame() {
        let ctx = egui::Context::default();
        let mut clicker = Clicker::default();
        let mut on = false;
        // A window's first frame is a sizing pass, not shown: nothing is registered.
        frame(&ctx, &mut clicker, &mut on);
        assert!(registered(&ctx).is_empty());
        frame(&ctx, &mut clicker, &mut on);
        let labels: Vec<String> = registered(&ctx).into_iter().map(|l| l.0).collect();
        assert_eq!(labels, ["go", "switch"]);
        clicker.click(&ctx, "go").unwrap();
        let clicks: Vec<bool> = (0..3).map(|_| frame(&ctx, &mut clicker, &mut on)).collect();
        assert_eq!(clicks, [true, false, false], "clicked in the first frame");
        assert!(clicker.idle());
        assert!(!on, "the checkbox was not clicked");
        clicker.click(&ctx, "switch").unwrap();
        for _ in 0..2 {
            frame(&ctx, &mut clicker, &mut on);
        }
        assert!(on, "the checkbox toggled");
        let e = clicker.click(&ctx, "stop").unwrap_err();
        assert!(e.contains("\"stop\"") && e.contains("go, switch"), "{e}");
    }
}
