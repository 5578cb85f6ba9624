//! Keyframes of the camera and the first light from a scene file (`[[path.camera]]`,
//! `[[path.light]]`, played by `--path keys`), and where they put the camera and that
//! light at a fraction t ∈ [0, 1] of a run. A scene's other lights have no keys: they stay
//! where the scene puts them.
//!
//! Each key has a time t (strictly increasing from key to key). Between keys:
//!
//! - **positions** (the eye, the target, the light's position) follow a Catmull–Rom
//!   spline parameterised by t: on each span a cubic Hermite curve whose tangent at key k
//!   is (p[k+1] − p[k−1]) / (t[k+1] − t[k−1]), with the end keys repeated (at an end the
//!   tangent is the one-sided difference to the neighbouring key). The curve passes
//!   through every key at its t, and its derivative in t is continuous (C¹) there, also
//!   where the keys are unevenly spaced in t. Keys evenly spaced along a straight line
//!   and in t give a constant speed.
//! - **the field of view** is linear in t between keys (a key without `fov` has the scene
//!   camera's).
//! - **a spot's direction** is the same spline through the keys' directions, normalised
//!   (a key without `direction` has the first light's); where the interpolated vector is
//!   zero (opposite directions on neighbouring keys), the nearer key's direction is kept.
//!
//! Before the first key and after the last, the end key holds. Everything the keys do not
//! name stays the scene's: the camera's up vector, near and far planes, the first light's
//! kind, cone, intensity and colour.

use super::{Camera, Light};
use glam::Vec3;

/// Where the camera is at time `t` of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraKey {
    pub t: f32,
    pub eye: Vec3,
    pub target: Vec3,
    /// Vertical field of view in degrees; `None`: the scene camera's.
    pub fov_y_deg: Option<f32>,
}

/// Where the first light is at time `t` of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct LightKey {
    pub t: f32,
    pub position: Vec3,
    /// A spot's axis (unit length); `None`: the first light's.
    pub direction: Option<Vec3>,
}

/// A scene's keyframes; either list may be empty (then that part does not move).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Keyframes {
    pub camera: Vec<CameraKey>,
    pub light: Vec<LightKey>,
}

impl Keyframes {
    /// Whether there are no keys at all.
    pub fn is_empty(&self) -> bool {
        self.camera.is_empty() && self.light.is_empty()
    }

    /// The same keys with their positions scaled about the origin by `s`.
    pub fn scaled(&self, s: f32) -> Keyframes {
        let mut out = self.clone();
        for k in &mut out.camera {
            k.eye *= s;
            k.target *= s;
        }
        for k in &mut out.light {
            k.position *= s;
        }
        out
    }

    /// The camera at time `t` (`scene` gives what the keys leave out); `None` without
    /// camera keys.
    pub fn camera_at(&self, scene: &Camera, t: f32) -> Option<Camera> {
        let keys = &self.camera;
        if keys.is_empty() {
            return None;
        }
        let times: Vec<f32> = keys.iter().map(|k| k.t).collect();
        let fov = |k: &CameraKey| k.fov_y_deg.unwrap_or(scene.fov_y_deg);
        let fovs: Vec<f32> = keys.iter().map(fov).collect();
        Some(Camera {
            eye: spline(&times, |k| keys[k].eye, t),
            target: spline(&times, |k| keys[k].target, t),
            fov_y_deg: linear(&times, &fovs, t),
            ..scene.clone()
        })
    }

    /// The first light at time `t` (`first` is the scene's first light, which gives what
    /// the keys leave out; the keys move no other light); `None` without light keys.
    pub fn light_at(&self, first: &Light, t: f32) -> Option<Light> {
        let keys = &self.light;
        if keys.is_empty() {
            return None;
        }
        let times: Vec<f32> = keys.iter().map(|k| k.t).collect();
        let mut l = first.clone();
        l.position = spline(&times, |k| keys[k].position, t);
        if let Some(direction) = l.direction_mut() {
            let start = *direction;
            let dir = |k: usize| keys[k].direction.unwrap_or(start);
            *direction = match span(&times, t) {
                // Held: the key's direction as given, not renormalised.
                Err(k) => dir(k),
                Ok(_) => spline(&times, dir, t).normalize_or(dir(nearest_key(&times, t))),
            };
        }
        Some(l)
    }
}

/// The span `i` (keys i and i + 1) that holds `t` and the fraction of it at `t`, or the
/// key to hold outside the keys (`Err`). `times` is not empty.
fn span(times: &[f32], t: f32) -> Result<(usize, f32), usize> {
    let last = times.len() - 1;
    if last == 0 || t.is_nan() || t <= times[0] {
        return Err(0);
    }
    if t >= times[last] {
        return Err(last);
    }
    // times[i] <= t < times[i + 1].
    let i = times
        .partition_point(|&k| k <= t)
        .saturating_sub(1)
        .min(last - 1);
    let h = times[i + 1] - times[i];
    if h.is_nan() || h <= 0.0 {
        // Keys out of order (only in scenes built in code): no curve between them.
        return Err(i + 1);
    }
    Ok((i, (t - times[i]) / h))
}

/// The key nearest to `t` in time.
fn nearest_key(times: &[f32], t: f32) -> usize {
    match span(times, t) {
        Err(k) => k,
        Ok((i, u)) => i + usize::from(u >= 0.5),
    }
}

/// The Catmull–Rom spline through `(times[k], point(k))` at `t` (see the module doc).
fn spline(times: &[f32], point: impl Fn(usize) -> Vec3, t: f32) -> Vec3 {
    let (i, u) = match span(times, t) {
        Ok(s) => s,
        Err(k) => return point(k),
    };
    let last = times.len() - 1;
    let tangent = |k: usize| {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(last));
        (point(b) - point(a)) / (times[b] - times[a])
    };
    let h = times[i + 1] - times[i];
    let (u2, u3) = (u * u, u * u * u);
    let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
    let h10 = u3 - 2.0 * u2 + u;
    let h01 = 3.0 * u2 - 2.0 * u3;
    let h11 = u3 - u2;
    point(i) * h00 + tangent(i) * (h * h10) + point(i + 1) * h01 + tangent(i + 1) * (h * h11)
}

/// The piecewise linear curve through `(times[k], values[k])` at `t`.
fn linear(times: &[f32], values: &[f32], t: f32) -> f32 {
    match span(times, t) {
        Ok((i, u)) => values[i] + (values[i + 1] - values[i]) * u,
        Err(k) => values[k],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::LightKind;

    fn camera() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 1.0, 4.0),
            target: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            fov_y_deg: 50.0,
            near: 0.05,
            far: 20.0,
        }
    }

    fn spot() -> Light {
        Light {
            position: Vec3::new(0.0, 2.9, 0.0),
            kind: LightKind::Spot {
                direction: Vec3::NEG_Y,
                inner_deg: 20.0,
                outer_deg: 30.0,
            },
            intensity: 5.0,
            color: Vec3::ONE,
        }
    }

    fn direction(l: &Light) -> Vec3 {
        match l.kind {
            LightKind::Spot { direction, .. } => direction,
            _ => panic!("not a spot light"),
        }
    }

    /// Keys unevenly spaced in t, on a curve (not a line), with fov on some keys only.
    fn walk() -> Keyframes {
        let key = |t, eye: [f32; 3], target: [f32; 3], fov| CameraKey {
            t,
            eye: Vec3::from(eye),
            target: Vec3::from(target),
            fov_y_deg: fov,
        };
        let light = |t, p: [f32; 3], d: Option<[f32; 3]>| LightKey {
            t,
            position: Vec3::from(p),
            direction: d.map(|d| Vec3::from(d).normalize()),
        };
        Keyframes {
            camera: vec![
                key(0.0, [0.0, 1.0, 4.0], [0.0, 1.0, 0.0], Some(60.0)),
                key(0.2, [2.0, 1.5, 3.0], [0.0, 0.5, 0.0], None),
                key(0.7, [3.0, 1.0, -1.0], [0.5, 1.0, 0.0], Some(40.0)),
                key(1.0, [0.0, 2.0, -3.0], [0.0, 1.0, 0.5], Some(70.0)),
            ],
            light: vec![
                light(0.1, [0.0, 2.9, 0.0], None),
                light(0.5, [1.0, 2.5, 0.5], Some([1.0, -1.0, 0.0])),
                light(0.9, [-1.0, 2.0, 1.0], Some([0.0, -1.0, 1.0])),
            ],
        }
    }

    #[test]
    fn the_path_passes_through_every_key_at_its_time() {
        let (k, cam, light) = (walk(), camera(), spot());
        for key in &k.camera {
            let c = k.camera_at(&cam, key.t).unwrap();
            assert_eq!((c.eye, c.target), (key.eye, key.target), "t = {}", key.t);
            assert_eq!(c.fov_y_deg, key.fov_y_deg.unwrap_or(cam.fov_y_deg));
            // What the keys do not name is the scene camera's.
            assert_eq!((c.up, c.near, c.far), (cam.up, cam.near, cam.far));
        }
        for key in &k.light {
            let l = k.light_at(&light, key.t).unwrap();
            assert_eq!(l.position, key.position, "t = {}", key.t);
            let want = key.direction.unwrap_or(direction(&light));
            assert!((direction(&l) - want).length() < 1e-6, "{l:?}");
            assert_eq!((l.intensity, l.color), (light.intensity, light.color));
        }
    }

    #[test]
    fn the_path_is_smooth_at_an_interior_key() {
        let (k, cam, light) = (walk(), camera(), spot());
        let eye = |t: f32| k.camera_at(&cam, t).unwrap().eye;
        let target = |t: f32| k.camera_at(&cam, t).unwrap().target;
        let pos = |t: f32| k.light_at(&light, t).unwrap().position;
        let dir = |t: f32| direction(&k.light_at(&light, t).unwrap());
        let h = 1e-3;
        for (what, f, t) in [
            ("eye", &eye as &dyn Fn(f32) -> Vec3, 0.2),
            ("eye", &eye, 0.7),
            ("target", &target, 0.2),
            ("light position", &pos, 0.5),
            ("light direction", &dir, 0.5),
        ] {
            // Continuous: both sides approach the key's value.
            assert!((f(t - 1e-5) - f(t)).length() < 1e-3, "{what} at {t}");
            assert!((f(t + 1e-5) - f(t)).length() < 1e-3, "{what} at {t}");
            // C¹: the one-sided derivatives agree, though the spans on either side
            // differ in length (second-order one-sided differences, error O(h²)).
            let left = (3.0 * f(t) - 4.0 * f(t - h) + f(t - 2.0 * h)) / (2.0 * h);
            let right = (4.0 * f(t + h) - 3.0 * f(t) - f(t + 2.0 * h)) / (2.0 * h);
            assert!(left.length() > 0.1, "{what} at {t} stands still: {left}");
            assert!(
                (left - right).length() < 0.01 * left.length().max(1.0),
                "{what} at {t}: {left} ≠ {right}"
            );
        }
        // The same measure sees a kink where there is one: the field of view is linear
        // between keys, so its slope changes at a key.
        let fov = |t: f32| k.camera_at(&cam, t).unwrap().fov_y_deg;
        let left = (3.0 * fov(0.7) - 4.0 * fov(0.7 - h) + fov(0.7 - 2.0 * h)) / (2.0 * h);
        let right = (4.0 * fov(0.7 + h) - 3.0 * fov(0.7) - fov(0.7 + 2.0 * h)) / (2.0 * h);
        assert!((left - right).abs() > 10.0, "{left} {right}");
    }

    #[test]
    fn the_end_keys_hold_outside_the_keys() {
        let (k, cam, light) = (walk(), camera(), spot());
        let first = &k.light[0];
        let last = &k.light[2];
        for t in [0.0, 0.05, first.t] {
            assert_eq!(k.light_at(&light, t).unwrap().position, first.position);
        }
        for t in [last.t, 0.95, 1.0, 2.0] {
            let l = k.light_at(&light, t).unwrap();
            assert_eq!(l.position, last.position);
            assert_eq!(Some(direction(&l)), last.direction);
        }
        let c = k.camera_at(&cam, -1.0).unwrap();
        assert_eq!((c.eye, c.fov_y_deg), (k.camera[0].eye, 60.0));
        assert_eq!(k.camera_at(&cam, 1.5).unwrap().eye, k.camera[3].eye);
        // Inside the keys it moves.
        assert_ne!(k.light_at(&light, 0.3).unwrap().position, first.position);
        // No keys: nothing to say.
        let none = Keyframes::default();
        assert!(none.is_empty() && none.camera_at(&cam, 0.5).is_none());
        assert!(none.light_at(&light, 0.5).is_none());
    }

    #[test]
    fn evenly_spaced_keys_on_a_line_give_a_constant_speed() {
        let k = Keyframes {
            camera: (0..5)
                .map(|i| CameraKey {
                    t: i as f32 / 4.0,
                    eye: Vec3::new(1.0, 1.0, 4.0) + Vec3::new(-0.5, 0.1, -0.75) * i as f32,
                    target: Vec3::new(0.0, 1.0, 0.0),
                    fov_y_deg: None,
                })
                .collect(),
            light: Vec::new(),
        };
        let cam = camera();
        let n = 41;
        let eyes: Vec<Vec3> = (0..n)
            .map(|i| k.camera_at(&cam, i as f32 / (n - 1) as f32).unwrap().eye)
            .collect();
        let step = (k.camera[4].eye - k.camera[0].eye).length() / (n - 1) as f32;
        for w in eyes.windows(2) {
            let d = (w[1] - w[0]).length();
            assert!((d - step).abs() < 1e-4 * step.max(1.0), "{d} ≠ {step}");
        }
        // On the line, not only at the right speed.
        let line = (k.camera[4].eye - k.camera[0].eye).normalize();
        for e in &eyes {
            assert!((*e - k.camera[0].eye).cross(line).length() < 1e-5, "{e}");
        }
    }

    #[test]
    fn keys_out_of_order_or_without_a_time_give_a_key_and_no_panic() {
        let (cam, mut k) = (camera(), walk());
        k.camera[2].t = 0.1; // before key 1
        k.camera[3].t = f32::NAN;
        for i in 0..=20 {
            let c = k.camera_at(&cam, i as f32 / 20.0).unwrap();
            assert!(c.eye.is_finite() && c.fov_y_deg.is_finite(), "{c:?}");
        }
        assert!(k.camera_at(&cam, f32::NAN).unwrap().eye.is_finite());
    }

    #[test]
    fn a_point_light_keeps_its_kind_and_opposite_directions_stay_unit() {
        let mut point = spot();
        point.kind = LightKind::Point;
        let mut k = walk();
        let l = k.light_at(&point, 0.3).unwrap();
        assert_eq!(l.kind, LightKind::Point);
        // Two keys with opposite directions: halfway the sum is zero; the direction is
        // still a unit vector (the nearer key's).
        k.light[1].direction = Some(Vec3::Y);
        k.light[2].direction = Some(Vec3::NEG_Y);
        k.light.truncate(2);
        k.light[0].direction = Some(Vec3::Y);
        k.light.push(LightKey {
            t: 1.0,
            position: Vec3::ZERO,
            direction: Some(Vec3::NEG_Y),
        });
        for t in [0.6, 0.75, 0.8, 0.95] {
            let d = direction(&k.light_at(&spot(), t).unwrap());
            assert!((d.length() - 1.0).abs() < 1e-5, "t = {t}: {d}");
        }
    }
}
