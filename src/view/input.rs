//! Controls of the demo: the key map, the fly/orbit camera rig and the light moves. Pure
//! logic on `Scene` data (no window, no GPU), so it is unit-tested.

use crate::renderer::View;
use crate::scene::{Camera, Scene};
use glam::Vec3;
use winit::keyboard::KeyCode;

/// The help text, printed at start and on H.
pub const HELP: &str = "\
bounce view controls
  camera   W/S forward/back, A/D left/right, Q/E down/up (fly mode)
           left-drag: look (fly) / orbit around the target (orbit mode)
           scroll: fly speed (fly) / distance to the target (orbit)
           Tab: fly <-> orbit mode     Home: reset camera and light
  light    arrows: move (camera-relative, horizontal)   PageUp/PageDown: up/down (not a sun)
           Shift+arrows: aim the spot light or turn the sun
  toggles  O: SSAO   I: indirect light   N: interpolation   M: shadows
  views    V / B (or Shift+V): next / previous buffer view
           (final, albedo, normal, depth, ao-raw, ao, rsm-flux, indirect-lowres,
            indirect, fallback-mask, direct, position, rsm-normal, rsm-position)
  samples  X / Z: SSAO samples x2 / /2 (4..64)   R / F: RSM samples x2 / /2 (1..1024)
  output   P: screenshot PNG of the presented image   T: Chrome trace JSON of the
           last 120 frames' per-pass GPU timings (chrome://tracing, ui.perfetto.dev)
  panel    U: show / hide the panel (top left): per-pass GPU times (graph, median,
           p95), frame plan, memory, and a widget for every render setting
  other    H: this help   Esc: quit";

/// The buffer views in cycling order (the list first, then the rest).
pub const VIEW_CYCLE: [View; 14] = [
    View::Final,
    View::Albedo,
    View::Normal,
    View::Depth,
    View::AoRaw,
    View::Ao,
    View::RsmFlux,
    View::IndirectLowres,
    View::Indirect,
    View::FallbackMask,
    View::Direct,
    View::Position,
    View::RsmNormal,
    View::RsmPosition,
];

/// The view `step` places after `v` in `VIEW_CYCLE` (wrapping; negative steps go back).
pub fn cycle_view(v: View, step: i32) -> View {
    let n = VIEW_CYCLE.len() as i32;
    let i = VIEW_CYCLE.iter().position(|x| *x == v).unwrap_or(0) as i32;
    VIEW_CYCLE[(i + step).rem_euclid(n) as usize]
}

/// What a key press does (movement keys are held instead: see `fly_axis`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    ToggleSsao,
    ToggleIndirect,
    ToggleInterpolation,
    ToggleShadows,
    /// Step through `VIEW_CYCLE`.
    CycleView(i32),
    /// Multiply (true) or divide the SSAO sample count by 2.
    SsaoSamples(bool),
    RsmSamples(bool),
    ToggleOrbit,
    /// Show or hide the overlay (the panel).
    ToggleUi,
    Reset,
    /// Move the light along (right, up, forward) of the camera's horizontal frame, in steps.
    LightMove(Vec3),
    /// Turn the spot light's axis by (yaw, pitch) steps.
    LightAim(f32, f32),
    Screenshot,
    Trace,
    Help,
    Quit,
}

/// The key map (`shift`: a Shift key is held).
pub fn action_for(key: KeyCode, shift: bool) -> Option<Action> {
    use KeyCode as K;
    Some(match (key, shift) {
        (K::KeyO, _) => Action::ToggleSsao,
        (K::KeyI, _) => Action::ToggleIndirect,
        (K::KeyN, _) => Action::ToggleInterpolation,
        (K::KeyM, _) => Action::ToggleShadows,
        (K::KeyV, false) => Action::CycleView(1),
        (K::KeyV, true) | (K::KeyB, _) => Action::CycleView(-1),
        (K::KeyX, _) => Action::SsaoSamples(true),
        (K::KeyZ, _) => Action::SsaoSamples(false),
        (K::KeyR, _) => Action::RsmSamples(true),
        (K::KeyF, _) => Action::RsmSamples(false),
        (K::Tab, _) => Action::ToggleOrbit,
        (K::KeyU, _) => Action::ToggleUi,
        (K::Home, _) => Action::Reset,
        (K::ArrowUp, false) => Action::LightMove(Vec3::Z),
        (K::ArrowDown, false) => Action::LightMove(Vec3::NEG_Z),
        (K::ArrowLeft, false) => Action::LightMove(Vec3::NEG_X),
        (K::ArrowRight, false) => Action::LightMove(Vec3::X),
        (K::PageUp, _) => Action::LightMove(Vec3::Y),
        (K::PageDown, _) => Action::LightMove(Vec3::NEG_Y),
        (K::ArrowUp, true) => Action::LightAim(0.0, 1.0),
        (K::ArrowDown, true) => Action::LightAim(0.0, -1.0),
        (K::ArrowLeft, true) => Action::LightAim(-1.0, 0.0),
        (K::ArrowRight, true) => Action::LightAim(1.0, 0.0),
        (K::KeyP, _) => Action::Screenshot,
        (K::KeyT, _) => Action::Trace,
        (K::KeyH, _) => Action::Help,
        (K::Escape, _) => Action::Quit,
        _ => return None,
    })
}

/// Held movement keys: direction in the camera frame (x right, y up, z forward).
pub fn fly_axis(key: KeyCode) -> Option<Vec3> {
    Some(match key {
        KeyCode::KeyW => Vec3::Z,
        KeyCode::KeyS => Vec3::NEG_Z,
        KeyCode::KeyA => Vec3::NEG_X,
        KeyCode::KeyD => Vec3::X,
        KeyCode::KeyE => Vec3::Y,
        KeyCode::KeyQ => Vec3::NEG_Y,
        _ => return None,
    })
}

/// A key by name, as scripts write it: a letter or digit, `Tab`, `Escape`/`Esc`, `Space`,
/// `Up`/`Down`/`Left`/`Right`, `PageUp`, `PageDown`, `Home`, `End`, `Enter`, `F1`-`F12`;
/// a `Shift+` prefix holds Shift. Case-insensitive.
pub fn parse_key(name: &str) -> Option<(KeyCode, bool)> {
    let (shift, rest) = match name.split_once('+') {
        Some((m, k)) if m.eq_ignore_ascii_case("shift") => (true, k),
        Some(_) => return None,
        None => (false, name),
    };
    let lower = rest.to_ascii_lowercase();
    let bytes = lower.as_bytes();
    use KeyCode as K;
    const LETTERS: [KeyCode; 26] = [
        K::KeyA,
        K::KeyB,
        K::KeyC,
        K::KeyD,
        K::KeyE,
        K::KeyF,
        K::KeyG,
        K::KeyH,
        K::KeyI,
        K::KeyJ,
        K::KeyK,
        K::KeyL,
        K::KeyM,
        K::KeyN,
        K::KeyO,
        K::KeyP,
        K::KeyQ,
        K::KeyR,
        K::KeyS,
        K::KeyT,
        K::KeyU,
        K::KeyV,
        K::KeyW,
        K::KeyX,
        K::KeyY,
        K::KeyZ,
    ];
    const DIGITS: [KeyCode; 10] = [
        K::Digit0,
        K::Digit1,
        K::Digit2,
        K::Digit3,
        K::Digit4,
        K::Digit5,
        K::Digit6,
        K::Digit7,
        K::Digit8,
        K::Digit9,
    ];
    const F: [KeyCode; 12] = [
        K::F1,
        K::F2,
        K::F3,
        K::F4,
        K::F5,
        K::F6,
        K::F7,
        K::F8,
        K::F9,
        K::F10,
        K::F11,
        K::F12,
    ];
    let key = match (bytes, lower.as_str()) {
        ([c @ b'a'..=b'z'], _) => LETTERS[(c - b'a') as usize],
        ([c @ b'0'..=b'9'], _) => DIGITS[(c - b'0') as usize],
        (_, "tab") => K::Tab,
        (_, "escape" | "esc") => K::Escape,
        (_, "space") => K::Space,
        (_, "enter" | "return") => K::Enter,
        (_, "up") => K::ArrowUp,
        (_, "down") => K::ArrowDown,
        (_, "left") => K::ArrowLeft,
        (_, "right") => K::ArrowRight,
        (_, "pageup") => K::PageUp,
        (_, "pagedown") => K::PageDown,
        (_, "home") => K::Home,
        (_, "end") => K::End,
        (_, f) if f.len() >= 2 && f.starts_with('f') => {
            let n: usize = f[1..].parse().ok()?;
            *F.get(n.checked_sub(1)?)?
        }
        _ => return None,
    };
    Some((key, shift))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraMode {
    Fly,
    Orbit,
}

/// Camera state as yaw/pitch about world +y: forward = (cos p sin y, sin p, −cos p cos y).
#[derive(Clone, Debug)]
pub struct CameraRig {
    pub mode: CameraMode,
    pub eye: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    /// Eye-to-target distance (the orbit radius).
    pub distance: f32,
    /// Fly speed, world units per second.
    pub speed: f32,
    /// Degrees per pixel of mouse drag.
    pub sensitivity: f32,
}

const MAX_PITCH: f32 = 89.0 * std::f32::consts::PI / 180.0;

/// Yaw and pitch (radians) of a direction.
pub fn yaw_pitch(d: Vec3) -> (f32, f32) {
    let d = d.normalize_or(Vec3::NEG_Z);
    (d.x.atan2(-d.z), d.y.clamp(-1.0, 1.0).asin())
}

pub fn direction(yaw: f32, pitch: f32) -> Vec3 {
    Vec3::new(
        pitch.cos() * yaw.sin(),
        pitch.sin(),
        -pitch.cos() * yaw.cos(),
    )
}

/// Length of the scene's bounding-box diagonal (1 for an empty scene): the unit of moves.
pub fn scene_size(scene: &Scene) -> f32 {
    let (lo, hi) = scene.bounds();
    let d = (hi - lo).length();
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1.0
    }
}

impl CameraRig {
    pub fn new(cam: &Camera, scene_size: f32) -> CameraRig {
        let d = cam.target - cam.eye;
        let (yaw, pitch) = yaw_pitch(d);
        CameraRig {
            mode: CameraMode::Fly,
            eye: cam.eye,
            yaw,
            pitch: pitch.clamp(-MAX_PITCH, MAX_PITCH),
            distance: d.length().max(1e-3 * scene_size),
            speed: 0.5 * scene_size,
            sensitivity: 0.25,
        }
    }

    pub fn forward(&self) -> Vec3 {
        direction(self.yaw, self.pitch)
    }

    /// Right-pointing horizontal axis.
    pub fn right(&self) -> Vec3 {
        Vec3::new(self.yaw.cos(), 0.0, self.yaw.sin())
    }

    pub fn target(&self) -> Vec3 {
        self.eye + self.forward() * self.distance
    }

    /// Write eye and target into the camera (its up, fov and planes are kept).
    pub fn write(&self, cam: &mut Camera) {
        cam.eye = self.eye;
        cam.target = self.target();
    }

    pub fn toggle_mode(&mut self) {
        self.mode = match self.mode {
            CameraMode::Fly => CameraMode::Orbit,
            CameraMode::Orbit => CameraMode::Fly,
        };
    }

    /// Move eye (and target) by a world offset.
    pub fn translate(&mut self, d: Vec3) {
        self.eye += d;
    }

    /// Held movement keys: `axis` in the camera frame (x right, y world up, z forward),
    /// for `dt` seconds. In orbit mode forward/back zooms and left/right orbits.
    pub fn fly(&mut self, axis: Vec3, dt: f32) {
        match self.mode {
            CameraMode::Fly => {
                let d = self.right() * axis.x + Vec3::Y * axis.y + self.forward() * axis.z;
                self.eye += d * self.speed * dt;
            }
            CameraMode::Orbit => {
                // 90° per second of orbit, zoom by the fly speed.
                self.orbit(-axis.x * 90.0 * dt, axis.y * 45.0 * dt);
                let zoom = (-axis.z * self.speed * dt).max(-0.9 * self.distance);
                let t = self.target();
                self.distance = (self.distance + zoom).max(1e-4);
                self.eye = t - self.forward() * self.distance;
            }
        }
    }

    /// Turn by degrees (yaw right, pitch up) around the eye, keeping the eye.
    pub fn turn(&mut self, yaw_deg: f32, pitch_deg: f32) {
        self.yaw += yaw_deg.to_radians();
        self.pitch = (self.pitch + pitch_deg.to_radians()).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Move the eye around the target by degrees, keeping the target.
    pub fn orbit(&mut self, yaw_deg: f32, pitch_deg: f32) {
        let t = self.target();
        self.turn(yaw_deg, pitch_deg);
        self.eye = t - self.forward() * self.distance;
    }

    /// A mouse drag of (dx, dy) pixels (x right, y down).
    pub fn drag(&mut self, dx: f32, dy: f32) {
        let (yaw, pitch) = (dx * self.sensitivity, -dy * self.sensitivity);
        match self.mode {
            CameraMode::Fly => self.turn(yaw, pitch),
            // Dragging right moves the eye left around the target (the scene turns right).
            CameraMode::Orbit => self.orbit(-yaw, -pitch),
        }
    }

    /// Scroll by `lines` (positive = away from the user): fly speed or orbit distance.
    pub fn scroll(&mut self, lines: f32) {
        let f = 1.2f32.powf(lines);
        match self.mode {
            CameraMode::Fly => self.speed = (self.speed * f).clamp(1e-6, 1e6),
            CameraMode::Orbit => {
                let t = self.target();
                self.distance = (self.distance / f).max(1e-4);
                self.eye = t - self.forward() * self.distance;
            }
        }
    }
}

/// Move the first light by a world offset (false for a directional light, which has no
/// position: its aim keys turn it instead).
pub fn light_translate(scene: &mut Scene, d: Vec3) -> bool {
    match scene.lights.first_mut() {
        Some(l) if l.is_directional() => false,
        Some(l) => {
            l.position += d;
            true
        }
        None => false,
    }
}

/// Turn the first (spot or directional) light's axis by degrees of yaw (right) and pitch (up).
pub fn light_aim(scene: &mut Scene, yaw_deg: f32, pitch_deg: f32) -> bool {
    let Some(l) = scene.lights.first_mut() else {
        return false;
    };
    if let Some(dir) = l.direction_mut() {
        let (y, p) = yaw_pitch(*dir);
        let p = (p + pitch_deg.to_radians()).clamp(-MAX_PITCH, MAX_PITCH);
        *dir = direction(y + yaw_deg.to_radians(), p);
        return true;
    }
    false
}

/// A camera-frame light move (x right, y up, z forward; horizontal axes from the camera's
/// yaw) as a world offset.
pub fn light_offset(rig: &CameraRig, local: Vec3) -> Vec3 {
    let fwd = Vec3::new(rig.yaw.sin(), 0.0, -rig.yaw.cos());
    rig.right() * local.x + Vec3::Y * local.y + fwd * local.z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::LightKind;

    fn cam() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 1.0, 3.4),
            target: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            fov_y_deg: 40.0,
            near: 0.01,
            far: 20.0,
        }
    }

    #[test]
    fn rig_round_trips_the_camera() {
        let c = cam();
        let rig = CameraRig::new(&c, 4.0);
        let mut out = c.clone();
        rig.write(&mut out);
        assert!((out.eye - c.eye).length() < 1e-6);
        assert!((out.target - c.target).length() < 1e-5, "{:?}", out.target);
    }

    #[test]
    fn fly_forward_moves_toward_the_target() {
        let mut rig = CameraRig::new(&cam(), 4.0);
        rig.fly(Vec3::Z, 0.5);
        // speed = 0.5 * 4 = 2 units/s, for 0.5 s.
        assert!(
            (rig.eye - Vec3::new(0.0, 1.0, 2.4)).length() < 1e-5,
            "{}",
            rig.eye
        );
        rig.fly(Vec3::X, 0.5);
        assert!(
            rig.eye.x > 0.99,
            "right is +x when looking down -z: {}",
            rig.eye
        );
    }

    #[test]
    fn orbit_keeps_the_target() {
        let mut rig = CameraRig::new(&cam(), 4.0);
        rig.toggle_mode();
        let t = rig.target();
        rig.drag(100.0, 30.0);
        assert!((rig.target() - t).length() < 1e-4);
        assert!((rig.eye - t).length() - 3.4 < 1e-4);
        assert!(rig.eye.x.abs() > 0.1, "the eye moved around: {}", rig.eye);
        rig.scroll(1.0);
        assert!(((rig.eye - t).length() - 3.4 / 1.2).abs() < 1e-4);
    }

    #[test]
    fn fly_look_keeps_the_eye_and_clamps_pitch() {
        let mut rig = CameraRig::new(&cam(), 4.0);
        let e = rig.eye;
        rig.drag(0.0, -10000.0);
        assert_eq!(rig.eye, e);
        assert!(rig.pitch <= MAX_PITCH + 1e-6);
        assert!(rig.forward().y > 0.99);
    }

    #[test]
    fn light_moves_and_aims() {
        let mut s = Scene::default_scene();
        let p0 = s.lights[0].position;
        assert!(light_translate(&mut s, Vec3::new(0.1, 0.0, 0.0)));
        assert!((s.lights[0].position - p0 - Vec3::new(0.1, 0.0, 0.0)).length() < 1e-6);
        let LightKind::Spot { direction: d0, .. } = s.lights[0].kind.clone() else {
            unreachable!()
        };
        assert!(light_aim(&mut s, 0.0, 10.0));
        let LightKind::Spot { direction: d1, .. } = s.lights[0].kind.clone() else {
            unreachable!()
        };
        assert!((d1.length() - 1.0).abs() < 1e-5);
        assert!(d1.normalize().y > d0.normalize().y + 0.01, "{d0} -> {d1}");
        // A sun does not move, but it turns.
        s.lights[0].kind = LightKind::Directional { direction: d1 };
        assert!(!light_translate(&mut s, Vec3::X));
        assert!(light_aim(&mut s, 0.0, 10.0));
        let LightKind::Directional { direction: d2 } = s.lights[0].kind else {
            unreachable!()
        };
        assert!(d2.dot(d1) < 0.99, "{d1} -> {d2}");
    }

    #[test]
    fn keys_parse_and_map() {
        assert_eq!(parse_key("I"), Some((KeyCode::KeyI, false)));
        assert_eq!(parse_key("shift+up"), Some((KeyCode::ArrowUp, true)));
        assert_eq!(parse_key("F12"), Some((KeyCode::F12, false)));
        assert_eq!(parse_key("7"), Some((KeyCode::Digit7, false)));
        assert_eq!(parse_key("ctrl+a"), None);
        assert_eq!(parse_key("F13"), None);
        assert_eq!(parse_key("nope"), None);
        assert_eq!(
            action_for(KeyCode::KeyI, false),
            Some(Action::ToggleIndirect)
        );
        assert_eq!(action_for(KeyCode::KeyV, true), Some(Action::CycleView(-1)));
        assert_eq!(action_for(KeyCode::KeyW, false), None);
        assert_eq!(fly_axis(KeyCode::KeyW), Some(Vec3::Z));
    }

    #[test]
    fn views_cycle_through_all() {
        let mut v = View::Final;
        for _ in 0..VIEW_CYCLE.len() {
            v = cycle_view(v, 1);
        }
        assert_eq!(v, View::Final);
        assert_eq!(cycle_view(View::Final, -1), View::RsmPosition);
        assert_eq!(cycle_view(View::Final, 1), View::Albedo);
    }
}
