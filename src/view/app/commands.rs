//! The script's commands (`--script`, `view::script`), applied to the window.

use super::*;

impl App {
    pub(super) fn command(&mut self, c: Command) -> Result<()> {
        match c {
            Command::Key { key, shift } => self.key(key, shift, false, true)?,
            Command::Resize(w, h) => {
                if let Some(win) = &self.window {
                    let size = PhysicalSize::new(w, h);
                    if let Some(now) = win.request_inner_size(size) {
                        self.on_resize(now);
                    }
                }
            }
            Command::Minimize => {
                self.script_minimized = true;
                self.on_resize(PhysicalSize::new(0, 0));
            }
            Command::Restore => {
                self.script_minimized = false;
                if let Some(win) = &self.window {
                    let size = win.inner_size();
                    self.on_resize(size);
                }
            }
            Command::CameraMove(d) => {
                self.rig.translate(d);
                self.camera_changed();
            }
            Command::CameraTurn(y, p) => {
                self.rig.turn(y, p);
                self.camera_changed();
            }
            Command::Orbit(y, p) => {
                self.rig.orbit(y, p);
                self.camera_changed();
            }
            Command::Drag(dx, dy) => {
                self.rig.drag(dx, dy);
                self.camera_changed();
            }
            Command::Scroll(lines) => {
                self.rig.scroll(lines);
                if self.rig.mode == CameraMode::Orbit {
                    self.camera_changed();
                }
            }
            Command::LightMove(d) => {
                self.uniforms_dirty |= light_translate(&mut self.scene, d);
            }
            Command::LightAim(y, p) => {
                self.uniforms_dirty |= light_aim(&mut self.scene, y, p);
            }
            Command::View(v) => {
                self.settings.view = v;
                self.renderer_dirty = true;
                crate::outln!("{}", self.status());
            }
            Command::Screenshot(p) => self.screenshots.push(p),
            Command::Ui(on) => self.set_ui(Some(on)),
            Command::Scene(name) => self.load_scene(&name)?,
            Command::LightKind(k, kind) => {
                let n = self.scene.lights.len();
                let above = super::super::overlay::above_centre(&self.scene);
                let l = self
                    .scene
                    .lights
                    .get_mut(k)
                    .ok_or_else(|| anyhow::anyhow!("light {k}: the scene has {n} light(s)"))?;
                super::super::overlay::set_light_kind(l, kind, above);
                self.renderer_dirty = true;
                crate::outln!("light {k} kind {kind}");
            }
            Command::LightIntensity(k, x) => {
                let n = self.scene.lights.len();
                let l = self
                    .scene
                    .lights
                    .get_mut(k)
                    .ok_or_else(|| anyhow::anyhow!("light {k}: the scene has {n} light(s)"))?;
                l.intensity = x;
                self.uniforms_dirty = true;
                crate::outln!("light {k} intensity {x}");
            }
            Command::Set(name, value) => {
                let setting = crate::settings::table::find(name)
                    .ok_or_else(|| anyhow::anyhow!("unknown setting {name:?}"))?;
                self.settings =
                    super::super::overlay::with_setting(&self.settings, setting, &value)
                        .map_err(|e| anyhow::anyhow!("set {name} {}: {e}", setting.show(&value)))?;
                self.renderer_dirty = true;
                crate::outln!("set {name} {}", setting.show(&value));
            }
            Command::Measure { side, spp } => {
                self.tools.measure.side = side.unwrap_or(self.tools.measure.side);
                self.tools.measure.spp = spp.unwrap_or(self.tools.measure.spp);
                self.start_measure()?;
                self.script_waits_for_measure = true;
            }
            Command::Click(label) => self
                .overlay
                .as_mut()
                .ok_or_else(|| anyhow::anyhow!("click {label}: the window has no panel yet"))?
                .click(&label)
                .map_err(anyhow::Error::msg)
                .map(|()| crate::outln!("click {label}"))?,
            Command::Pointer(x, y) => {
                self.cursor = Some((x as f64, y as f64));
                self.print_probe = true;
            }
            Command::Trace(p) => self.write_trace(&p)?,
            Command::Quit => self.quit = true,
        }
        Ok(())
    }
}

/// Double (`up`) or halve a whole-number setting, within its range in the settings table.
pub(super) fn double_or_halve(s: &mut Settings, name: &str, up: bool) {
    use crate::settings::vocabulary::{Kind, Value};
    let Some(setting) = crate::settings::table::find(name) else {
        return;
    };
    if let (Value::Uint(v), Kind::Uint { min, max }) = (setting.get(s), setting.kind) {
        let v = if up {
            v.saturating_mul(2).min(max)
        } else {
            (v / 2).max(min)
        };
        setting.set(s, &Value::Uint(v));
    }
}
