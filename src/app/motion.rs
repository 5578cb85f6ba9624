//! Motion over a run of N frames (`--path`, `--orbit`): how the camera and the light move
//! from frame to frame, so that what keeps history across frames is measured in motion.
//!
//! `--path` is a comma-separated list of motions, each `KIND:ARGS`:
//!
//! | motion | what moves |
//! |---|---|
//! | `orbit:DEG` | the camera orbits its target about its up vector by DEG over the run |
//! | `dolly:D` | the eye moves D scene units towards its target over the run (D < 0: away) |
//! | `light-sweep:DEG` | the light turns by DEG over the run about the vertical (the camera's up) through the scene's centre; a spot's axis turns with it |
//! | `light-jump:K:DEG` | at frame K (0-based) the light turns by DEG at once, about the same axis |
//! | `keys` | the scene file's keyframes (`[[path.camera]]`, `[[path.light]]`): the camera, the light, or both, whichever has keys |
//!
//! Frame i of N is at t = i / (N − 1) of the path (t = 0 for one frame); every built-in
//! motion is linear in t (a constant angular or linear speed), so consecutive frames
//! differ by the same step. `keys` follows a smooth curve through the keys
//! (`scene::Keyframes`, src/scene/keyframes.rs). Motions combine where they move
//! different things: `keys` with camera keys and `orbit`/`dolly`, or with light keys and
//! `light-sweep`/`light-jump`, are refused by `check`.

use crate::scene::{Camera, Light, Scene};
use glam::{Quat, Vec3};

/// The camera's and the light's motion over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotionPath {
    /// Degrees the camera orbits its target about its up vector over the run.
    pub orbit_deg: f32,
    /// Scene units the eye moves towards its target over the run.
    pub dolly: f32,
    /// Degrees the light turns about the vertical through the scene's centre over the run.
    pub light_sweep_deg: f32,
    /// (frame, degrees): the light turns by that much at once at that frame.
    pub light_jump: Option<(u32, f32)>,
    /// The scene's keyframes move the camera and/or the light (`Scene::keyframes`).
    pub keys: bool,
}

impl MotionPath {
    /// The camera orbiting by `deg` (`--orbit DEG`).
    pub fn orbit(deg: f32) -> MotionPath {
        MotionPath {
            orbit_deg: deg,
            ..MotionPath::default()
        }
    }

    /// Parse `--path`'s value; the error names the motion and what it takes.
    pub fn parse(text: &str) -> Result<MotionPath, String> {
        let kinds = "orbit:DEG, dolly:D, light-sweep:DEG, light-jump:K:DEG, keys";
        let mut p = MotionPath::default();
        let mut seen = Vec::new();
        for item in text.split(',').map(str::trim) {
            let mut parts = item.split(':').map(str::trim);
            let kind = parts.next().unwrap_or("");
            let args: Vec<&str> = parts.collect();
            let number = |s: &str| -> Result<f32, String> {
                match s.parse::<f32>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(format!("--path {item:?}: {s:?} is not a finite number")),
                }
            };
            let want = |n: usize, form: &str| -> Result<(), String> {
                match args.len() == n {
                    true => Ok(()),
                    false => Err(format!("--path {item:?}: write {form}")),
                }
            };
            if seen.contains(&kind) {
                return Err(format!("--path {text:?}: {kind} is given twice"));
            }
            match kind {
                "orbit" => {
                    want(1, "orbit:DEG")?;
                    p.orbit_deg = number(args[0])?;
                }
                "dolly" => {
                    want(1, "dolly:D")?;
                    p.dolly = number(args[0])?;
                }
                "light-sweep" => {
                    want(1, "light-sweep:DEG")?;
                    p.light_sweep_deg = number(args[0])?;
                }
                "light-jump" => {
                    want(2, "light-jump:K:DEG (K: the frame, from 0)")?;
                    let k = args[0].parse::<u32>().map_err(|_| {
                        format!(
                            "--path {item:?}: the frame {:?} is not a whole number",
                            args[0]
                        )
                    })?;
                    p.light_jump = Some((k, number(args[1])?));
                }
                "keys" => {
                    want(
                        0,
                        "keys (the scene file's [[path.camera]] and [[path.light]])",
                    )?;
                    p.keys = true;
                }
                "" => {
                    return Err(format!(
                        "--path {text:?}: an empty motion (motions: {kinds})"
                    ))
                }
                other => {
                    return Err(format!(
                        "--path {text:?}: unknown motion {other:?} (motions: {kinds})"
                    ))
                }
            }
            seen.push(kind);
        }
        Ok(p)
    }

    /// Whether nothing moves (with `keys`, the scene's keys may move things).
    pub fn is_static(&self) -> bool {
        !self.keys
            && self.orbit_deg == 0.0
            && self.dolly == 0.0
            && self.light_sweep_deg == 0.0
            && self.light_jump.is_none_or(|(_, d)| d == 0.0)
    }

    /// Whether a built-in motion moves the light (`light-sweep`, `light-jump`; the
    /// scene's light keys are not counted).
    pub fn moves_light(&self) -> bool {
        self.light_sweep_deg != 0.0 || self.light_jump.is_some_and(|(_, d)| d != 0.0)
    }

    /// The path is possible for `scene` over `frames`: finite numbers, a dolly that stops
    /// short of the target, a jump within the run; `keys` with keys in the scene, not
    /// moving what another motion moves, and a camera with a view direction at every
    /// frame.
    pub fn check(&self, scene: &Scene, frames: u32) -> Result<(), String> {
        let finite = [self.orbit_deg, self.dolly, self.light_sweep_deg]
            .iter()
            .chain(self.light_jump.as_ref().map(|(_, d)| d))
            .all(|v| v.is_finite());
        if !finite {
            return Err("the path's numbers must be finite".into());
        }
        let distance = (scene.camera.target - scene.camera.eye).length();
        // Guard: the eye must stay in front of the target (the view matrix of an eye at
        // the target has no direction); 1 % of the distance is kept.
        if self.dolly >= 0.99 * distance {
            return Err(format!(
                "--path dolly:{} would move the eye onto or past its target ({distance} away)",
                self.dolly
            ));
        }
        if let Some((k, _)) = self.light_jump {
            if k >= frames {
                return Err(format!(
                    "--path light-jump:{k}: the run has frames 0..{} (--frames {frames})",
                    frames.saturating_sub(1)
                ));
            }
        }
        if self.moves_light() && scene.lights.is_empty() {
            return Err("--path moves the light, and the scene has none".into());
        }
        if self.keys {
            self.check_keys(scene, frames)?;
        }
        Ok(())
    }

    /// `check` of `keys`.
    fn check_keys(&self, scene: &Scene, frames: u32) -> Result<(), String> {
        let keys = &scene.keyframes;
        if keys.is_empty() {
            return Err(format!(
                "--path keys: the scene {:?} has no keyframes (give [[path.camera]] or \
                 [[path.light]] in its TOML file; docs/scene-format.md)",
                scene.name
            ));
        }
        let given = |motions: &[(&str, bool)]| -> Vec<String> {
            motions
                .iter()
                .filter(|(_, on)| *on)
                .map(|(m, _)| m.to_string())
                .collect()
        };
        let clash = |keys: &str, what: &str, others: Vec<String>| {
            format!(
                "--path keys and {} both move the {what} (the scene has {keys} keys); \
                 drop one of them",
                others.join(" and ")
            )
        };
        let camera_motions = given(&[
            (&format!("orbit:{}", self.orbit_deg), self.orbit_deg != 0.0),
            (&format!("dolly:{}", self.dolly), self.dolly != 0.0),
        ]);
        if !keys.camera.is_empty() && !camera_motions.is_empty() {
            return Err(clash("[[path.camera]]", "camera", camera_motions));
        }
        let jump = self.light_jump.unwrap_or((0, 0.0));
        let light_motions = given(&[
            (
                &format!("light-sweep:{}", self.light_sweep_deg),
                self.light_sweep_deg != 0.0,
            ),
            (&format!("light-jump:{}:{}", jump.0, jump.1), jump.1 != 0.0),
        ]);
        if !keys.light.is_empty() && !light_motions.is_empty() {
            return Err(clash("[[path.light]]", "light", light_motions));
        }
        if !keys.light.is_empty() && scene.lights.is_empty() {
            return Err("--path keys: the scene has [[path.light]] keys and no light".into());
        }
        // Between keys the curve may pass where the camera has no view direction (the
        // eye on the target, or looking along the up vector).
        for i in 0..frames {
            let t = Self::t(i, frames);
            if let Some(c) = keys.camera_at(&scene.camera, t) {
                let view = (c.target - c.eye).normalize_or_zero();
                if view.cross(c.up.normalize_or_zero()).length() < 1e-4 {
                    return Err(format!(
                        "--path keys: at frame {i} (t = {t}) the camera's eye {} and target \
                         {} give no view direction apart from its up vector {}",
                        c.eye, c.target, c.up
                    ));
                }
            }
        }
        Ok(())
    }

    /// The fraction of the path at frame `i` of `frames`.
    fn t(i: u32, frames: u32) -> f32 {
        if frames > 1 {
            i as f32 / (frames - 1) as f32
        } else {
            0.0
        }
    }

    /// The camera of frame `i` of `frames`.
    pub fn camera(&self, start: &Camera, i: u32, frames: u32) -> Camera {
        let t = Self::t(i, frames);
        let axis = start.up.normalize_or(Vec3::Y);
        let rot = Quat::from_axis_angle(axis, (self.orbit_deg * t).to_radians());
        let mut c = start.clone();
        let to_eye = start.eye - start.target;
        let d = to_eye.length();
        let dollied = if d > 0.0 {
            to_eye * ((d - self.dolly * t) / d)
        } else {
            to_eye
        };
        c.eye = start.target + rot * dollied;
        c
    }

    /// Put `scene`'s camera and first light where they are at frame `i` of `frames`,
    /// starting from `start`'s.
    pub fn place(&self, start: &Scene, scene: &mut Scene, i: u32, frames: u32) {
        let t = Self::t(i, frames);
        let keys = self.keys.then_some(&start.keyframes);
        scene.camera = match keys.and_then(|k| k.camera_at(&start.camera, t)) {
            Some(c) => c,
            None => self.camera(&start.camera, i, frames),
        };
        if let (Some(l), Some(s)) = (scene.lights.first_mut(), start.lights.first()) {
            *l = match keys.and_then(|k| k.light_at(s, t)) {
                Some(keyed) => keyed,
                None => self.light(start, s, i, frames),
            };
        }
    }

    /// The light of frame `i` of `frames` in `scene` (whose first light is the start).
    pub fn light(&self, scene: &Scene, start: &Light, i: u32, frames: u32) -> Light {
        let mut deg = self.light_sweep_deg * Self::t(i, frames);
        if let Some((k, d)) = self.light_jump {
            if i >= k {
                deg += d;
            }
        }
        let mut l = start.clone();
        if deg == 0.0 {
            return l;
        }
        let (lo, hi) = scene.bounds();
        let centre = if lo.is_finite() && hi.is_finite() {
            0.5 * (lo + hi)
        } else {
            scene.camera.target
        };
        let rot = Quat::from_axis_angle(scene.camera.up.normalize_or(Vec3::Y), deg.to_radians());
        l.position = centre + rot * (start.position - centre);
        if let Some(direction) = l.direction_mut() {
            *direction = rot * *direction;
        }
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_and_bad_ones_say_why() {
        let p = MotionPath::parse("orbit:30, light-jump:4:90").unwrap();
        assert_eq!((p.orbit_deg, p.light_jump), (30.0, Some((4, 90.0))));
        assert!(p.moves_light() && !p.is_static());
        assert!(MotionPath::parse("orbit:0").unwrap().is_static());
        for (text, words) in [
            ("spin:3", &["unknown motion", "orbit:DEG"][..]),
            ("orbit", &["write orbit:DEG"]),
            ("orbit:nan", &["not a finite number"]),
            ("dolly:1,dolly:2", &["dolly is given twice"]),
            ("light-jump:x:30", &["not a whole number"]),
            ("light-jump:3", &["light-jump:K:DEG"]),
            ("orbit:10,", &["an empty motion"]),
        ] {
            let e = MotionPath::parse(text).unwrap_err();
            assert!(words.iter().all(|w| e.contains(w)), "{text}: {e}");
        }
    }

    #[test]
    fn motions_move_what_they_say_at_a_constant_rate() {
        let scene = Scene::default_scene();
        let c0 = &scene.camera;
        let d0 = (c0.eye - c0.target).length();
        // Dolly: the distance to the target shrinks linearly; orbit keeps it.
        let p = MotionPath::parse("dolly:1").unwrap();
        let d = |i| (p.camera(c0, i, 5).eye - c0.target).length();
        assert!((d(0) - d0).abs() < 1e-5 && (d(4) - (d0 - 1.0)).abs() < 1e-4);
        assert!(((d(1) - d(2)) - (d(3) - d(4))).abs() < 1e-4);
        let o = MotionPath::orbit(90.0);
        let e = o.camera(c0, 4, 5).eye;
        assert!(((e - c0.target).length() - d0).abs() < 1e-4);
        // The light jump: unchanged before frame K, turned from K on; a spot's axis turns
        // with its position.
        let l0 = &scene.lights[0];
        let j = MotionPath::parse("light-jump:2:90").unwrap();
        assert_eq!(j.light(&scene, l0, 1, 4).position, l0.position);
        let l2 = j.light(&scene, l0, 2, 4);
        assert_eq!(l2.position, j.light(&scene, l0, 3, 4).position);
        assert!((l2.position - l0.position).length() > 0.1, "{l2:?}");
        // Checks: a dolly onto the target, a jump after the last frame, finite numbers.
        let far = MotionPath::parse(&format!("dolly:{d0}")).unwrap();
        assert!(far
            .check(&scene, 4)
            .unwrap_err()
            .contains("past its target"));
        assert!(j.check(&scene, 2).unwrap_err().contains("frames 0..1"));
        assert!(j.check(&scene, 3).is_ok());
    }

    fn camera_key(t: f32, eye: Vec3, target: Vec3) -> crate::scene::CameraKey {
        crate::scene::CameraKey {
            t,
            eye,
            target,
            fov_y_deg: None,
        }
    }

    #[test]
    fn keys_parse_and_a_scene_without_keys_is_refused() {
        let keys = MotionPath::parse("keys").unwrap();
        assert!(keys.keys && !keys.is_static() && !keys.moves_light());
        assert_eq!(
            keys,
            MotionPath {
                keys: true,
                ..MotionPath::default()
            }
        );
        let both = MotionPath::parse("keys, light-jump:8:90").unwrap();
        assert_eq!((both.keys, both.light_jump), (true, Some((8, 90.0))));
        for (text, words) in [
            ("keys:2", &["write keys"][..]),
            ("keys,keys", &["keys is given twice"]),
            ("key", &["unknown motion \"key\"", "keys"]),
        ] {
            let e = MotionPath::parse(text).unwrap_err();
            assert!(words.iter().all(|w| e.contains(w)), "{text}: {e}");
        }
        let e = keys.check(&Scene::default_scene(), 3).unwrap_err();
        assert!(
            e.contains("--path keys") && e.contains("no keyframes"),
            "{e}"
        );
    }

    #[test]
    fn keys_move_what_has_keys_and_refuse_a_second_motion_of_the_same_thing() {
        let mut scene = Scene::default_scene();
        let (eye, target) = (scene.camera.eye, scene.camera.target);
        let end = eye + Vec3::new(0.6, 0.2, -0.5);
        scene.keyframes.camera = vec![
            camera_key(0.0, eye, target),
            camera_key(1.0, end, target + Vec3::X * 0.1),
        ];
        let path = |text: &str| MotionPath::parse(text).unwrap();
        assert!(path("keys").check(&scene, 3).is_ok());
        // Camera keys and a camera motion: an error naming both.
        for (text, other) in [
            ("keys,orbit:30", "orbit:30"),
            ("dolly:0.5,keys", "dolly:0.5"),
        ] {
            let e = path(text).check(&scene, 3).unwrap_err();
            assert!(
                e.contains("--path keys") && e.contains(other) && e.contains("camera"),
                "{text}: {e}"
            );
        }
        // The camera follows its keys while a light motion moves the light.
        let p = path("keys,light-jump:1:90");
        p.check(&scene, 3).unwrap();
        let mut moving = scene.clone();
        p.place(&scene, &mut moving, 0, 3);
        assert_eq!(
            (moving.camera.eye, moving.lights[0].position),
            (eye, scene.lights[0].position)
        );
        p.place(&scene, &mut moving, 2, 3);
        assert_eq!(moving.camera.eye, end);
        assert_eq!(moving.camera.up, scene.camera.up);
        assert!((moving.lights[0].position - scene.lights[0].position).length() > 0.1);
        // Without `keys` the keys are not played.
        MotionPath::default().place(&scene, &mut moving, 2, 3);
        assert_eq!(moving.camera, scene.camera);

        // Light keys: a light motion now clashes; the camera motions do not.
        let light_end = scene.lights[0].position + Vec3::new(0.3, -0.2, 0.1);
        scene.keyframes.light = vec![
            crate::scene::LightKey {
                t: 0.0,
                position: scene.lights[0].position,
                direction: None,
            },
            crate::scene::LightKey {
                t: 1.0,
                position: light_end,
                direction: None,
            },
        ];
        for (text, other) in [
            ("keys,light-sweep:20", "light-sweep:20"),
            ("keys,light-jump:1:90", "light-jump:1:90"),
        ] {
            let e = path(text).check(&scene, 3).unwrap_err();
            assert!(e.contains(other) && e.contains("light"), "{text}: {e}");
        }
        scene.keyframes.camera.clear();
        let p = path("keys,orbit:30");
        p.check(&scene, 3).unwrap();
        p.place(&scene, &mut moving, 2, 3);
        assert_eq!(moving.lights[0].position, light_end);
        assert_eq!(
            moving.camera,
            MotionPath::orbit(30.0).camera(&scene.camera, 2, 3)
        );
        // Light keys need a light.
        let mut dark = scene.clone();
        dark.lights.clear();
        assert!(path("keys")
            .check(&dark, 3)
            .unwrap_err()
            .contains("no light"));
    }

    #[test]
    fn keys_that_pass_where_the_camera_has_no_view_direction_are_refused() {
        let mut scene = Scene::default_scene();
        let target = scene.camera.target;
        // The last key looks straight down the up vector (a scene built in code; a scene
        // file refuses such a key on load).
        scene.keyframes.camera = vec![
            camera_key(0.0, scene.camera.eye, target),
            camera_key(1.0, target + Vec3::Y * 2.0, target),
        ];
        let keys = MotionPath::parse("keys").unwrap();
        let e = keys.check(&scene, 5).unwrap_err();
        assert!(
            e.contains("frame 4") && e.contains("no view direction"),
            "{e}"
        );
        // One frame is at t = 0 only: the first key, which has one.
        assert!(keys.check(&scene, 1).is_ok());
    }
}
