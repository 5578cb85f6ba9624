//! `[[path.camera]]` and `[[path.light]]` of a TOML scene file: the keyframes that
//! `--path keys` plays (`scene::Keyframes`; their interpolation is documented in
//! src/scene/keyframes.rs).

use super::toml_fields::{Validator, MAX_ASPECT};
use super::{CameraKey, Keyframes, Light, LightKey, LightKind, SceneError};
use glam::camera::rh::proj::vulkan;
use glam::Vec3;
use serde::Deserialize;

/// `[[path.camera]]`, `[[path.light]]`: keyframes for `--path keys`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PathDef {
    camera: Option<Vec<CameraKeyDef>>,
    light: Option<Vec<LightKeyDef>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraKeyDef {
    t: f64,
    eye: Vec<f64>,
    target: Vec<f64>,
    fov: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightKeyDef {
    t: f64,
    position: Vec<f64>,
    direction: Option<Vec<f64>>,
}

impl Validator<'_> {
    /// `[[path.camera]]` and `[[path.light]]` (absent: no keys). `up` is the scene
    /// camera's up vector (which the keys keep), `light` its first light (what the light
    /// keys move).
    pub(super) fn keyframes(
        &self,
        path: Option<&PathDef>,
        up: Vec3,
        light: Option<&Light>,
    ) -> Result<Keyframes, SceneError> {
        let mut out = Keyframes::default();
        let Some(path) = path else {
            return Ok(out);
        };
        if let Some(keys) = &path.camera {
            let times = self.key_times("path.camera", keys.iter().map(|k| k.t))?;
            for (i, (k, t)) in keys.iter().zip(times).enumerate() {
                let f = |name: &str| format!("path.camera[{i}].{name}");
                let eye = self.position(&f("eye"), &k.eye)?;
                let target = self.position(&f("target"), &k.target)?;
                let Some(view) = (target - eye).try_normalize() else {
                    return Err(self.invalid(
                        &f("target"),
                        format!(
                            "must differ from {} (they are equal, or too close to give a \
                             view direction)",
                            f("eye")
                        ),
                    ));
                };
                if view.cross(up).length() < 1e-4 {
                    return Err(self.invalid(
                        &f("target"),
                        "target - eye is parallel to camera.up (the camera's up vector, \
                         which the keys keep)"
                            .to_owned(),
                    ));
                }
                let fov_y_deg = match k.fov {
                    Some(x) => {
                        let fov = self.fov(&f("fov"), x)?;
                        if !vulkan::perspective(fov.to_radians(), 1.0 / MAX_ASPECT, 1.0, 2.0)
                            .is_finite()
                        {
                            return Err(self.invalid(
                                &f("fov"),
                                format!(
                                    "{fov:?} degrees is too small (the projection matrix \
                                     is not finite)"
                                ),
                            ));
                        }
                        Some(fov)
                    }
                    None => None,
                };
                out.camera.push(CameraKey {
                    t,
                    eye,
                    target,
                    fov_y_deg,
                });
            }
        }
        if let Some(keys) = &path.light {
            let Some(light) = light else {
                return Err(self.invalid(
                    "path.light",
                    "moves the scene's light, and the scene has no [[light]]".to_owned(),
                ));
            };
            let times = self.key_times("path.light", keys.iter().map(|k| k.t))?;
            for (i, (k, t)) in keys.iter().zip(times).enumerate() {
                let f = |name: &str| format!("path.light[{i}].{name}");
                let position = self.position(&f("position"), &k.position)?;
                let direction = match (&k.direction, &light.kind) {
                    (None, _) => None,
                    (Some(d), LightKind::Spot { .. } | LightKind::Directional { .. }) => {
                        Some(self.direction(&f("direction"), d)?)
                    }
                    (Some(_), LightKind::Point) => {
                        return Err(self.invalid(
                            &f("direction"),
                            "is not allowed for a point light (it shines in every direction)"
                                .to_owned(),
                        ))
                    }
                };
                out.light.push(LightKey {
                    t,
                    position,
                    direction,
                });
            }
        }
        Ok(out)
    }

    /// The keys' times of `list`: at least two, each in [0, 1], strictly increasing.
    fn key_times(
        &self,
        list: &str,
        times: impl Iterator<Item = f64>,
    ) -> Result<Vec<f32>, SceneError> {
        let mut out: Vec<f32> = Vec::new();
        for (i, x) in times.enumerate() {
            let field = format!("{list}[{i}].t");
            let t = self.number(&field, x)?;
            if !(0.0..=1.0).contains(&t) {
                return Err(self.invalid(
                    &field,
                    format!("must be in [0, 1] (a fraction of the run), got {x}"),
                ));
            }
            if let Some(&before) = out.last() {
                if t <= before {
                    return Err(self.invalid(
                        &field,
                        format!(
                            "must be greater than {list}[{}].t ({before}), got {x} (the keys' \
                             times increase strictly)",
                            i - 1
                        ),
                    ));
                }
            }
            out.push(t);
        }
        if out.len() < 2 {
            return Err(self.invalid(list, format!("needs at least 2 keys, got {}", out.len())));
        }
        Ok(out)
    }
}
