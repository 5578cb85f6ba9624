//! TOML scene files (every key is documented in docs/scene-format.md).
//!
//! ```toml
//! name = "bunny-room"              # optional; default: the file stem
//! include_default_room = true      # optional (default false): start from the built-in
//!                                  # room (walls, floor, ceiling; no boxes)
//! [camera]
//! eye = [0, 1, 3.4]
//! target = [0, 1, 0]
//! up = [0, 1, 0]                   # optional, default +y
//! fov = 40.0                       # vertical, degrees, in (0, 180)
//! near = 0.05                      # optional, default 0.01 × scene size
//! far = 50.0                       # optional, default 10 × scene size
//!
//! [[light]]                        # 1 to MAX_LIGHTS (8), any mix of types; a 9th is an
//!                                  # error
//! type = "spot"                    # optional: "spot" (default), "point" or "directional"
//! position = [-0.4, 1.9, 0.6]      # spot and point only
//! direction = [0.3, -1, -0.4]      # spot and directional: normalized on load; not zero
//!                                  # (directional: the way the light travels)
//! inner = 28.0                     # spot only: half-angles in degrees,
//! outer = 38.0                     #   0 < inner <= outer <= 90
//! intensity = 6.0                  # spot and point: W/sr (a point light's in every
//!                                  # direction), >= 0
//! irradiance = 3.0                 # directional only: W/m² on a surface facing it, >= 0
//! color = [1, 1, 1]                # optional, default white
//!
//! [[model]]                        # any number (zero is fine)
//! path = "@assets/stanford-bunny/stanford-bunny.obj"  # "@assets/…": relative to the
//!                                  # assets root; otherwise relative to this file
//! translate = [0, 0, 0]            # optional
//! rotate = [0, 0, 0]               # optional, degrees, applied about X, then Y, then Z
//! scale = 1.0                      # optional, number or [sx, sy, sz], all > 0
//! albedo = [0.8, 0.8, 0.8]         # optional: replaces Kd and map_Kd of every material
//!                                  # (.obj, .gltf and .glb models)
//! [display]                        # optional: the display (PNG) image only
//! exposure = 1.0                   # > 0
//! tonemap = "aces"                 # "none", "reinhard" or "aces"
//!
//! [settings]                       # optional: render settings (docs/settings.md), each
//! rsm_samples = 400                # a flag's name with _ for -; the flags override them
//! visibility = "rsm"
//! ssao = false                     # a switch: its flag is --no-ssao
//!
//! [[path.camera]]                  # optional: camera keys for `--path keys`, at least 2
//! t = 0.0                          # fraction of the run in [0, 1], strictly increasing
//! eye = [0, 1, 4]                  # eye != target; target - eye not parallel to up
//! target = [0, 1, 0]
//! fov = 60                         # optional, default camera.fov
//! [[path.light]]                   # optional: keys of the first light (the others stay
//!                                  # put), at least 2
//! t = 0.0
//! position = [0, 1.9, 0]
//! direction = [0, -1, 0]           # optional, spot only; default the light's direction
//! ```
//!
//! The keys' interpolation is documented in src/scene/keyframes.rs.
//!
//! Positions (camera eye and target, light positions, transformed vertices) must be
//! within `MAX_COORDINATE` of the origin, so that every distance and matrix the renderer
//! computes from them in 32-bit floats is finite.
//!
//! The transform `translate · Rz · Ry · Rx · scale` is baked into the vertex positions;
//! normals get its inverse transpose (renormalized). "Scene size" for the near/far
//! defaults is the larger of the geometry's bounding-box diagonal and the distance from
//! the eye to the farthest bounding-box corner (near uses the diagonal alone).

use super::obj::{load_obj, unit, LoadedModel};
use super::toml_fields::{Validator, MAX_ASPECT};
use super::toml_keyframes::PathDef;
use super::MAX_LIGHTS;
use super::{check_position, default, Camera, Display, Light, LightKind, Scene, SceneError};
use super::{Submesh, Vertex};
use crate::settings::Tonemap;
use crate::settings::{table, vocabulary};
use glam::camera::rh::proj::vulkan;
use glam::{DMat3, Mat3, Vec3};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// Prefix of model paths that are relative to the assets root instead of the scene file.
pub const ASSETS_PREFIX: &str = "@assets/";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneDef {
    name: Option<String>,
    #[serde(default)]
    include_default_room: bool,
    camera: CameraDef,
    #[serde(default)]
    light: Vec<LightDef>,
    #[serde(default)]
    model: Vec<ModelDef>,
    display: Option<DisplayDef>,
    settings: Option<toml::Table>,
    path: Option<PathDef>,
}

/// `[display]`: how the display (PNG) image is made from the linear HDR one.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DisplayDef {
    exposure: Option<f64>,
    tonemap: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    eye: Vec<f64>,
    target: Vec<f64>,
    up: Option<Vec<f64>>,
    fov: f64,
    near: Option<f64>,
    far: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    #[serde(rename = "type")]
    kind: Option<String>,
    // Which of these a light needs depends on its type (checked in `Validator::light`).
    position: Option<Vec<f64>>,
    direction: Option<Vec<f64>>,
    inner: Option<f64>,
    outer: Option<f64>,
    intensity: Option<f64>,
    irradiance: Option<f64>,
    color: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelDef {
    path: String,
    translate: Option<Vec<f64>>,
    rotate: Option<Vec<f64>>,
    scale: Option<ScaleDef>,
    albedo: Option<Vec<f64>>,
}

/// `scale = 2.0` or `scale = [1, 2, 1]`.
enum ScaleDef {
    Uniform(f64),
    PerAxis(Vec<f64>),
}

impl<'de> Deserialize<'de> for ScaleDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ScaleDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ScaleDef, E> {
                Ok(ScaleDef::Uniform(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ScaleDef, E> {
                Ok(ScaleDef::Uniform(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ScaleDef, E> {
                Ok(ScaleDef::Uniform(v))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<ScaleDef, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(ScaleDef::PerAxis(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// Loads a TOML scene file (see the module docs for the format) and every model it
/// references. Model paths starting with `@assets/` are resolved against `assets_root`,
/// others against the scene file's directory.
///
/// Errors: `Io` (cannot read the scene file), `Toml` (syntax, unknown key, wrong type;
/// the message has toml's line/column), `Invalid` (a value out of range, naming the
/// field, e.g. `camera.fov`, `light[0].outer`, `model[1].scale`), `Model` (a model file
/// that cannot be loaded, naming the resolved path).
pub fn load_scene_file(path: &Path, assets_root: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|error| SceneError::Io {
        path: path.to_owned(),
        error,
    })?;
    load_scene_str(&text, path, assets_root)
}

/// `load_scene_file` on the contents `text` of a scene file at `path`: `path` names the
/// file in messages, gives the default scene name, and relative model paths are resolved
/// against its directory (the models are read from disk).
pub fn load_scene_str(text: &str, path: &Path, assets_root: &Path) -> Result<Scene, SceneError> {
    load_scene_str_display(text, path, assets_root).map(|(s, _)| s)
}

/// `load_scene_file` that also returns the file's `[display]` settings.
pub(crate) fn load_scene_file_display(
    path: &Path,
    assets_root: &Path,
) -> Result<(Scene, Display), SceneError> {
    let text = std::fs::read_to_string(path).map_err(|error| SceneError::Io {
        path: path.to_owned(),
        error,
    })?;
    load_scene_str_display(&text, path, assets_root)
}

fn load_scene_str_display(
    text: &str,
    path: &Path,
    assets_root: &Path,
) -> Result<(Scene, Display), SceneError> {
    let def: SceneDef = toml::from_str(text).map_err(|e| SceneError::Toml {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    let v = Validator { path };

    let camera = v.camera(&def.camera)?;
    let lights = def
        .light
        .iter()
        .enumerate()
        .map(|(i, l)| v.light(i, l))
        .collect::<Result<Vec<_>, _>>()?;
    // The keys move the first light only.
    let keyframes = v.keyframes(def.path.as_ref(), camera.up, lights.first())?;
    if lights.is_empty() {
        return Err(v.invalid("light", "at least one [[light]] is required".to_owned()));
    }
    if lights.len() > MAX_LIGHTS {
        return Err(too_many_lights(path, "light", lights.len()));
    }
    let mut display = v.display(def.display.as_ref())?;
    display.settings = v.settings(def.settings.as_ref())?;

    let mut scene = Scene {
        name: def.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".to_owned())
        }),
        vertices: Vec::new(),
        indices: Vec::new(),
        submeshes: Vec::new(),
        materials: Vec::new(),
        textures: Vec::new(),
        camera: Camera {
            eye: camera.eye,
            target: camera.target,
            up: camera.up,
            fov_y_deg: camera.fov_y_deg,
            near: 0.0,
            far: 0.0,
        },
        lights,
        keyframes,
    };
    if def.include_default_room {
        let (vertices, indices, submeshes, materials) = default::room();
        scene.vertices = vertices;
        scene.indices = indices;
        scene.submeshes = submeshes;
        scene.materials = materials;
    }

    let scene_dir = path.parent().unwrap_or(Path::new(""));
    for (i, m) in def.model.iter().enumerate() {
        let placement = v.model(i, m)?;
        let file = resolve_model_path(&m.path, scene_dir, assets_root);
        let ext = file
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        let loaded = match ext.as_deref() {
            Some("obj") => load_obj(&file)?,
            Some("gltf" | "glb") => {
                let g = super::gltf::load_gltf(&file)?;
                if g.camera.is_some() || !g.lights.is_empty() {
                    log::info!(
                        "{}: model[{i}] {}: its cameras and lights are not used (the scene file sets them)",
                        path.display(),
                        file.display()
                    );
                }
                g.model
            }
            _ => {
                return Err(v.invalid(
                    &format!("model[{i}].path"),
                    format!(
                        "unsupported model format {} (.obj, .gltf and .glb files can be loaded)",
                        file.display()
                    ),
                ))
            }
        };
        append_model(&mut scene, loaded, &placement)
            .map_err(|message| v.invalid(&format!("model[{i}]"), message))?;
    }

    let (near, far) = v.near_far(def.camera.near, def.camera.far, &scene)?;
    scene.camera.near = near;
    scene.camera.far = far;
    Ok((scene, display))
}

/// The error for a scene with `n` > `MAX_LIGHTS` lights (`field` names where they are).
pub(crate) fn too_many_lights(path: &Path, field: &str, n: usize) -> SceneError {
    SceneError::Invalid {
        path: path.to_owned(),
        field: field.to_owned(),
        message: format!(
            "the scene has {n} lights, but at most {MAX_LIGHTS} are supported; remove {}",
            n.saturating_sub(MAX_LIGHTS)
        ),
    }
}

/// Validates a camera from another format (glTF) as the TOML `[camera]` is validated
/// (messages name `camera.*`), and sets its near/far planes (defaults from the scene's
/// size where `None`). The scene's geometry must already be in place.
pub(crate) fn finish_camera(
    path: &Path,
    cam: &super::gltf::GltfCamera,
    scene: &mut Scene,
) -> Result<(), SceneError> {
    let v = Validator { path };
    let arr = |p: Vec3| p.to_array().map(f64::from).to_vec();
    let def = CameraDef {
        eye: arr(cam.eye),
        target: arr(cam.target),
        up: Some(arr(cam.up)),
        fov: cam.fov_y_deg as f64,
        near: Some(cam.near as f64),
        far: cam.far.map(f64::from),
    };
    let c = v.camera(&def)?;
    scene.camera = Camera {
        eye: c.eye,
        target: c.target,
        up: c.up,
        fov_y_deg: c.fov_y_deg,
        near: 0.0,
        far: 0.0,
    };
    let (near, far) = v.near_far(def.near, def.far, scene)?;
    scene.camera.near = near;
    scene.camera.far = far;
    Ok(())
}

/// Near/far planes from the scene's size (the TOML defaults), for a camera the loader
/// placed itself.
pub(crate) fn default_near_far(path: &Path, scene: &Scene) -> Result<(f32, f32), SceneError> {
    Validator { path }.near_far(None, None, scene)
}

/// `@assets/x` → `assets_root/x`; anything else relative to the scene file's directory
/// (absolute paths stay absolute). Backslashes are treated as separators.
fn resolve_model_path(spec: &str, scene_dir: &Path, assets_root: &Path) -> PathBuf {
    let spec = spec.replace('\\', "/");
    match spec.strip_prefix(ASSETS_PREFIX) {
        Some(rest) => assets_root.join(rest),
        None => scene_dir.join(spec),
    }
}

/// A model's validated transform and albedo override.
struct Placement {
    translate: Vec3,
    /// Rotation (Rz · Ry · Rx) times scale.
    linear: Mat3,
    /// Inverse transpose of `linear`, in f64 (1 / scale overflows f32 for a tiny scale).
    normal: DMat3,
    albedo: Option<Vec3>,
}

/// Camera fields that do not depend on the geometry.
struct CameraParts {
    eye: Vec3,
    target: Vec3,
    up: Vec3,
    fov_y_deg: f32,
}

impl Validator<'_> {
    fn camera(&self, c: &CameraDef) -> Result<CameraParts, SceneError> {
        let eye = self.position("camera.eye", &c.eye)?;
        let target = self.position("camera.target", &c.target)?;
        let up = match &c.up {
            Some(u) => self.direction("camera.up", u)?,
            None => Vec3::Y,
        };
        let Some(view) = (target - eye).try_normalize() else {
            return Err(self.invalid(
                "camera.target",
                "must differ from camera.eye (they are equal, or too close to give a view direction)"
                    .to_owned(),
            ));
        };
        if view.cross(up).length() < 1e-4 {
            return Err(self.invalid(
                "camera.up",
                "is parallel to the view direction (target - eye)".to_owned(),
            ));
        }
        let fov = self.fov("camera.fov", c.fov)?;
        Ok(CameraParts {
            eye,
            target,
            up,
            fov_y_deg: fov,
        })
    }

    /// Near/far: given values or defaults from the scene's size; 0 < near < far.
    fn near_far(
        &self,
        near: Option<f64>,
        far: Option<f64>,
        scene: &Scene,
    ) -> Result<(f32, f32), SceneError> {
        let (lo, hi) = scene.bounds();
        let diag = (hi - lo).length();
        let (extent, reach) = if diag.is_finite() && diag > 1e-6 {
            let corners = (0..8).map(|k| {
                Vec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                )
            });
            let reach = corners
                .map(|p| (p - scene.camera.eye).length())
                .fold(0.0f32, f32::max);
            (diag, reach)
        } else {
            (1.0, 0.0)
        };
        let near = match near {
            Some(n) => self.number("camera.near", n)?,
            None => 0.01 * extent,
        };
        let far = match far {
            Some(f) => self.number("camera.far", f)?,
            None => 10.0 * extent.max(reach),
        };
        if near <= 0.0 {
            return Err(self.invalid("camera.near", format!("must be > 0, got {near}")));
        }
        if far <= near || !far.is_finite() {
            return Err(self.invalid(
                "camera.far",
                format!("must be greater than camera.near ({near}), got {far}"),
            ));
        }
        // The renderer's projection (for the widest aspect ratio) must be finite: this
        // rejects a tiny fov, and near/far so large or so close that 1 / (far - near) or
        // near · far overflows.
        let fov = scene.camera.fov_y_deg.to_radians();
        if !vulkan::perspective(fov, 1.0 / MAX_ASPECT, 1.0, 2.0).is_finite() {
            return Err(self.invalid(
                "camera.fov",
                format!(
                    "{:?} degrees is too small (the projection matrix is not finite)",
                    scene.camera.fov_y_deg
                ),
            ));
        }
        if !vulkan::perspective(fov, 1.0 / MAX_ASPECT, near, far).is_finite() {
            return Err(self.invalid(
                "camera.far",
                format!(
                    "camera.near = {near:?} and camera.far = {far:?} give a projection matrix \
                     that is not finite (values too large, or too close to each other)"
                ),
            ));
        }
        Ok((near, far))
    }

    fn display(&self, d: Option<&DisplayDef>) -> Result<Display, SceneError> {
        let Some(d) = d else {
            return Ok(Display::default());
        };
        let exposure = match d.exposure {
            None => None,
            Some(e) => {
                let e = self.number("display.exposure", e)?;
                if e <= 0.0 {
                    return Err(self.invalid("display.exposure", format!("must be > 0, got {e}")));
                }
                Some(e)
            }
        };
        let tonemap = match d.tonemap.as_deref() {
            None => None,
            Some(t) => Some(
                t.parse::<Tonemap>()
                    .map_err(|m| self.invalid("display.tonemap", m))?,
            ),
        };
        Ok(Display {
            exposure,
            tonemap,
            settings: Vec::new(),
        })
    }

    /// `[settings]`: each key a setting of the vocabulary, its value in range.
    fn settings(
        &self,
        t: Option<&toml::Table>,
    ) -> Result<Vec<(&'static vocabulary::Setting, vocabulary::Value)>, SceneError> {
        let Some(t) = t else {
            return Ok(Vec::new());
        };
        t.iter()
            .map(|(key, value)| {
                let field = format!("settings.{key}");
                let Some(setting) = table::find(key).filter(|s| s.key() == *key) else {
                    let known: Vec<String> = table::SETTINGS.iter().map(|s| s.key()).collect();
                    return Err(self.invalid(
                        &field,
                        format!("is not a setting (known: {})", known.join(", ")),
                    ));
                };
                vocabulary::from_toml(setting, value)
                    .map(|v| (setting, v))
                    .map_err(|m| self.invalid(&field, format!("{m}, got {value}")))
            })
            .collect()
    }

    fn light(&self, i: usize, l: &LightDef) -> Result<Light, SceneError> {
        let f = |name: &str| format!("light[{i}].{name}");
        let kind = l.kind.as_deref().unwrap_or("spot");
        // The keys each type takes; the others are refused, naming the first one given.
        let (takes, what): (&[&str], &str) = match kind {
            "spot" => (&["position", "direction", "inner", "outer", "intensity"], "a spot light"),
            "point" => (&["position", "intensity"], "a point light (it shines in every direction)"),
            "directional" => (
                &["direction", "irradiance"],
                "a directional light (it has no position, no cone and no intensity in W/sr; \
                 its strength is `irradiance` in W/m²)",
            ),
            _ => {
                return Err(self.invalid(
                    &f("type"),
                    format!(
                        "unknown light type \"{kind}\" (supported: \"spot\", \"point\", \"directional\")"
                    ),
                ))
            }
        };
        let given = [
            ("position", l.position.is_some()),
            ("direction", l.direction.is_some()),
            ("inner", l.inner.is_some()),
            ("outer", l.outer.is_some()),
            ("intensity", l.intensity.is_some()),
            ("irradiance", l.irradiance.is_some()),
        ];
        if let Some((name, _)) = given.iter().find(|(n, g)| *g && !takes.contains(n)) {
            return Err(self.invalid(&f(name), format!("is not allowed for {what}")));
        }
        if let Some((name, _)) = given.iter().find(|(n, g)| !*g && takes.contains(n)) {
            let hint = match kind {
                "spot" => " (or set type = \"point\")",
                _ => "",
            };
            return Err(self.invalid(&f(name), format!("is required for {what}{hint}")));
        }
        let position = match &l.position {
            Some(p) => self.position(&f("position"), p)?,
            None => Vec3::ZERO,
        };
        let (kind, strength, strength_key) = match kind {
            "point" => (LightKind::Point, l.intensity, "intensity"),
            "directional" => (
                LightKind::Directional {
                    direction: self
                        .direction(&f("direction"), l.direction.as_deref().unwrap_or(&[]))?,
                },
                l.irradiance,
                "irradiance",
            ),
            _ => (self.spot(&f, l)?, l.intensity, "intensity"),
        };
        let intensity = self.number(&f(strength_key), strength.unwrap_or(0.0))?;
        if intensity < 0.0 {
            return Err(self.invalid(&f(strength_key), format!("must be >= 0, got {intensity}")));
        }
        let color = match &l.color {
            Some(c) => self.color(&f("color"), c, false)?,
            None => Vec3::ONE,
        };
        Ok(Light {
            position,
            kind,
            intensity,
            color,
        })
    }

    /// The cone of a spot light: `direction`, `inner` and `outer` are required.
    fn spot(&self, f: &dyn Fn(&str) -> String, l: &LightDef) -> Result<LightKind, SceneError> {
        let required = |name: &str| {
            self.invalid(
                &f(name),
                "is required for a spot light (or set type = \"point\")".to_owned(),
            )
        };
        let direction = l
            .direction
            .as_deref()
            .ok_or_else(|| required("direction"))?;
        let direction = self.direction(&f("direction"), direction)?;
        let inner = self.number(&f("inner"), l.inner.ok_or_else(|| required("inner"))?)?;
        let outer = self.number(&f("outer"), l.outer.ok_or_else(|| required("outer"))?)?;
        if inner <= 0.0 {
            return Err(self.invalid(&f("inner"), format!("must be > 0 degrees, got {inner}")));
        }
        if outer > 90.0 {
            return Err(self.invalid(
                &f("outer"),
                format!("must be <= 90 degrees (a half-angle), got {outer}"),
            ));
        }
        if inner > outer {
            return Err(self.invalid(
                &f("inner"),
                format!("must be <= outer ({outer}), got {inner}"),
            ));
        }
        Ok(LightKind::Spot {
            direction,
            inner_deg: inner,
            outer_deg: outer,
        })
    }

    fn model(&self, i: usize, m: &ModelDef) -> Result<Placement, SceneError> {
        let f = |name: &str| format!("model[{i}].{name}");
        if m.path.trim().is_empty() {
            return Err(self.invalid(&f("path"), "must not be empty".to_owned()));
        }
        let translate = match &m.translate {
            Some(t) => self.vec3(&f("translate"), t)?,
            None => Vec3::ZERO,
        };
        let rotate = match &m.rotate {
            Some(r) => self.vec3(&f("rotate"), r)?,
            None => Vec3::ZERO,
        };
        let scale = match &m.scale {
            None => Vec3::ONE,
            Some(ScaleDef::Uniform(s)) => Vec3::splat(self.number(&f("scale"), *s)?),
            Some(ScaleDef::PerAxis(v)) => self.vec3(&f("scale"), v)?,
        };
        if scale.min_element() <= 0.0 {
            return Err(self.invalid(
                &f("scale"),
                format!("scale must be > 0 (every component), got {}", scale),
            ));
        }
        let albedo = match &m.albedo {
            Some(a) => Some(self.color(&f("albedo"), a, true)?),
            None => None,
        };
        let r = Mat3::from_rotation_z(rotate.z.to_radians())
            * Mat3::from_rotation_y(rotate.y.to_radians())
            * Mat3::from_rotation_x(rotate.x.to_radians());
        Ok(Placement {
            translate,
            linear: r * Mat3::from_diagonal(scale),
            // (R S)^-T = R S^-1 for a rotation R and a diagonal S.
            normal: r.as_dmat3() * DMat3::from_diagonal(scale.as_dvec3().recip()),
            albedo,
        })
    }
}

/// Appends a loaded model to the scene with its placement baked in. Textures already in
/// the scene (same path) are shared. Errors are messages for an `Invalid` on the model.
fn append_model(scene: &mut Scene, m: LoadedModel, p: &Placement) -> Result<(), String> {
    let base_vertex = scene.vertices.len();
    let base_index = scene.indices.len();
    if base_vertex + m.vertices.len() > u32::MAX as usize
        || base_index + m.indices.len() > u32::MAX as usize
    {
        return Err("the scene has too many vertices or indices (more than 2^32)".to_owned());
    }
    let mut transformed = Vec::with_capacity(m.vertices.len());
    for v in &m.vertices {
        let pos = p.linear * Vec3::from(v.pos) + p.translate;
        if let Err(why) = check_position(pos) {
            return Err(format!(
                "transformed vertex position: {why} (scale or translate too large?)"
            ));
        }
        let normal = unit(p.normal * Vec3::from(v.normal).as_dvec3()).unwrap_or(Vec3::Y);
        transformed.push(Vertex {
            pos: pos.into(),
            normal: normal.into(),
            uv: v.uv,
        });
    }
    scene.vertices.extend(transformed);
    scene
        .indices
        .extend(m.indices.iter().map(|&i| i + base_vertex as u32));

    // Textures: share by path with what the scene already has.
    let mut texture_map = Vec::with_capacity(m.textures.len());
    let mut existing: HashMap<PathBuf, usize> = scene
        .textures
        .iter()
        .enumerate()
        .map(|(i, t)| (t.path.clone(), i))
        .collect();
    for t in m.textures {
        let idx = match existing.get(&t.path) {
            Some(&i) => i,
            None => {
                scene.textures.push(t);
                let i = scene.textures.len() - 1;
                existing.insert(scene.textures[i].path.clone(), i);
                i
            }
        };
        texture_map.push(idx);
    }

    let base_material = scene.materials.len();
    for mut mat in m.materials {
        match p.albedo {
            Some(a) => {
                mat.albedo = a;
                mat.texture = None;
            }
            None => mat.texture = mat.texture.and_then(|t| texture_map.get(t).copied()),
        }
        scene.materials.push(mat);
    }

    for s in m.submeshes {
        let first = s.first_index as usize;
        let range = first..first + s.index_count as usize;
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for &i in m.indices.get(range).unwrap_or(&[]) {
            if let Some(v) = scene.vertices.get(base_vertex + i as usize) {
                lo = lo.min(Vec3::from(v.pos));
                hi = hi.max(Vec3::from(v.pos));
            }
        }
        scene.submeshes.push(Submesh {
            name: s.name,
            first_index: s.first_index + base_index as u32,
            index_count: s.index_count,
            material: s.material + base_material,
            bounds_min: lo,
            bounds_max: hi,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::obj::tests::{capture_warnings, temp_files};
    use super::super::CameraKey;
    use super::*;

    const CAMERA: &str = "[camera]\neye = [0, 1, 3.4]\ntarget = [0, 1, 0]\nfov = 40.0\n";
    const LIGHT: &str = "[[light]]\ntype = \"spot\"\nposition = [0, 1.9, 0]\n\
                         direction = [0, -1, 0]\ninner = 30.0\nouter = 40.0\nintensity = 10.0\n";
    const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

    fn manifest() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR"))
    }

    fn assets() -> PathBuf {
        manifest().join("../shared/assets")
    }

    /// Loads `toml` written as `scene.toml` next to `files`.
    fn load(toml: &str, files: &[(&str, &[u8])]) -> Result<Scene, SceneError> {
        let mut all = vec![("scene.toml", toml.as_bytes())];
        all.extend_from_slice(files);
        let dir = temp_files(&all);
        load_scene_file(&dir.path().join("scene.toml"), &dir.path().join("assets"))
    }

    /// The `[settings]` table: keys of the vocabulary in range; a bad key or value names
    /// the file and `settings.KEY`.
    #[test]
    fn the_settings_table_takes_the_vocabularys_keys() {
        let model = "[[model]]\npath = \"t.obj\"\n";
        let text = format!(
            "{CAMERA}{LIGHT}{model}[settings]\nrsm_samples = 64\nindirect_scale = \"1/4\"\n\
             visibility = \"rsm\"\nssao = false\nssao_radius = 2\n"
        );
        let dir = temp_files(&[("scene.toml", text.as_bytes()), ("t.obj", TRI.as_bytes())]);
        let (_, display) = load_scene_file_display(&dir.path().join("scene.toml"), dir.path())
            .unwrap_or_else(|e| panic!("{e}"));
        let mut s = crate::settings::Settings::default();
        table::apply(&mut s, &display.settings);
        assert_eq!((s.indirect.samples, s.indirect.scale), (64, 4));
        assert_eq!(
            s.indirect.visibility,
            crate::settings::indirect::Visibility::Rsm
        );
        assert_eq!((s.ssao.enabled, s.ssao.radius), (false, Some(2.0)));
        for (table, field, words) in [
            (
                "rsm_sample = 64",
                "settings.rsm_sample",
                &["is not a setting", "rsm_samples"][..],
            ),
            (
                "rsm-samples = 64",
                "settings.rsm-samples",
                &["is not a setting"],
            ),
            (
                "rsm_samples = 0",
                "settings.rsm_samples",
                &["1..=1024", "got 0"],
            ),
            (
                "rsm_samples = 2.5",
                "settings.rsm_samples",
                &["a whole number"],
            ),
            (
                "visibility = \"yes\"",
                "settings.visibility",
                &["one of off, rsm, rsm-camera"],
            ),
            ("ssao = \"off\"", "settings.ssao", &["true or false"]),
        ] {
            invalid(
                &format!("{CAMERA}{LIGHT}{model}[settings]\n{table}\n"),
                field,
                words,
            );
        }
    }

    fn ok(toml: &str, files: &[(&str, &[u8])]) -> Scene {
        load(toml, files).unwrap_or_else(|e| panic!("{e}\n{toml}"))
    }

    fn invalid(toml: &str, expect_field: &str, words: &[&str]) {
        match load(toml, &[("t.obj", TRI.as_bytes())]) {
            Err(SceneError::Invalid {
                path,
                field,
                message,
            }) => {
                assert!(path.ends_with("scene.toml"));
                assert_eq!(field, expect_field, "message: {message}");
                for w in words {
                    assert!(message.contains(w), "{message:?} lacks {w:?}");
                }
            }
            other => panic!("expected Invalid {expect_field}, got {other:?}\n{toml}"),
        }
    }

    fn toml_err(toml: &str, words: &[&str]) {
        match load(toml, &[]) {
            Err(SceneError::Toml { path, message }) => {
                assert!(path.ends_with("scene.toml"));
                for w in words {
                    assert!(message.contains(w), "{message:?} lacks {w:?}");
                }
            }
            other => panic!("expected Toml error, got {other:?}\n{toml}"),
        }
    }

    fn base() -> String {
        format!("{CAMERA}{LIGHT}")
    }

    #[test]
    fn minimal_scene_and_defaults() {
        let s = ok(&base(), &[]);
        assert_eq!(s.name, "scene");
        assert_eq!(s.triangle_count(), 0);
        assert_eq!(s.lights.len(), 1);
        assert_eq!(s.camera.up, Vec3::Y);
        assert!(s.camera.near > 0.0 && s.camera.far > s.camera.near);
        let s = ok(
            &format!("name = \"x\"\ninclude_default_room = true\n{}", base()),
            &[],
        );
        assert_eq!(s.name, "x");
        assert_eq!(s.triangle_count(), default::ROOM_TRIANGLES);
        let diag = (default::ROOM_MAX - default::ROOM_MIN).length();
        assert!((s.camera.near - 0.01 * diag).abs() < 1e-6);
        assert!(s.camera.far >= 10.0 * diag);
    }

    #[test]
    fn missing_scene_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("absent.toml");
        match load_scene_file(&p, dir.path()) {
            Err(e @ SceneError::Io { .. }) => assert!(e.to_string().contains("absent.toml")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn syntax_error() {
        toml_err(&format!("{}fov = = 3\n", base()), &["line"]);
        toml_err("[camera\n", &["line 1"]);
    }

    #[test]
    fn unknown_keys() {
        toml_err(&format!("colour = 1\n{}", base()), &["colour"]);
        toml_err(&format!("{CAMERA}fovy = 3\n{LIGHT}"), &["fovy"]);
        toml_err(&format!("{}colour = [1, 1, 1]\n", base()), &["colour"]);
        toml_err(
            &format!("{}[[model]]\npath = \"t.obj\"\nscael = 2\n", base()),
            &["scael"],
        );
        toml_err(&format!("{}[lights]\nx = 1\n", base()), &["lights"]);
    }

    #[test]
    fn wrong_types_and_missing_fields() {
        toml_err(
            &format!("[camera]\neye = [0, 1, 3.4]\ntarget = [0, 1, 0]\nfov = \"wide\"\n{LIGHT}"),
            &["fov", "line 4"],
        );
        toml_err(
            &format!("{}[[model]]\npath = \"t.obj\"\nscale = \"big\"\n", base()),
            &["scale", "a number or an array of 3 numbers"],
        );
        toml_err(
            &format!("[camera]\neye = [0, 1, 3.4]\nfov = 40\n{LIGHT}"),
            &["target"],
        );
        toml_err(
            &format!("{}include_default_room = \"yes\"\n", base()),
            &["include_default_room"],
        );
        toml_err(LIGHT, &["camera"]);
    }

    #[test]
    fn fov_range() {
        for bad in ["0", "0.0", "180", "180.0", "-5", "nan", "inf"] {
            let t = format!("[camera]\neye = [0, 1, 3]\ntarget = [0, 1, 0]\nfov = {bad}\n{LIGHT}");
            invalid(&t, "camera.fov", &[]);
        }
        let t = format!("[camera]\neye = [0, 1, 3]\ntarget = [0, 1, 0]\nfov = 179.5\n{LIGHT}");
        assert_eq!(ok(&t, &[]).camera.fov_y_deg, 179.5);
    }

    #[test]
    fn camera_checks() {
        let cam = |extra: &str| {
            format!("[camera]\neye = [0, 1, 3]\ntarget = [0, 1, 0]\nfov = 40\n{extra}\n{LIGHT}")
        };
        invalid(&cam("near = 0"), "camera.near", &["> 0"]);
        invalid(&cam("near = 2\nfar = 1"), "camera.far", &["greater"]);
        invalid(&cam("near = 1\nfar = 1"), "camera.far", &[]);
        invalid(&cam("up = [0, 0, 0]"), "camera.up", &["zero"]);
        invalid(&cam("up = [0, 0, 2]"), "camera.up", &["parallel"]);
        invalid(&cam("up = [0, 1]"), "camera.up", &["3"]);
        invalid(
            &format!("[camera]\neye = [0, 1, 0]\ntarget = [0, 1, 0]\nfov = 40\n{LIGHT}"),
            "camera.target",
            &["eye"],
        );
        invalid(
            &format!("[camera]\neye = [0, 1, 3, 4]\ntarget = [0, 1, 0]\nfov = 40\n{LIGHT}"),
            "camera.eye",
            &["exactly 3", "got 4"],
        );
        invalid(
            &format!("[camera]\neye = [0, nan, 3]\ntarget = [0, 1, 0]\nfov = 40\n{LIGHT}"),
            "camera.eye",
            &["finite"],
        );
        let s = ok(&cam("near = 0.5\nfar = 7\nup = [0, 2, 0]"), &[]);
        assert_eq!((s.camera.near, s.camera.far), (0.5, 7.0));
        assert_eq!(s.camera.up, Vec3::Y);
    }

    /// Values that are finite but would make the renderer's f32 matrices non-finite.
    #[test]
    fn camera_values_the_renderer_cannot_use() {
        let cam = |eye: &str, target: &str, extra: &str| {
            format!("[camera]\neye = {eye}\ntarget = {target}\nfov = 40\n{extra}\n{LIGHT}")
        };
        // (eye, target, extra lines, the field the error names, words its message has)
        let cases: [(&str, &str, &str, &str, &[&str]); 6] = [
            // Far apart: target - eye overflows f32 (was "must differ from camera.eye").
            (
                "[3e38, 1, 3]",
                "[-3e38, 1, 0]",
                "",
                "camera.eye",
                &["too far from the origin"],
            ),
            // Close together but huge: the f32 length of target - eye overflowed.
            (
                "[3e38, 3e38, 3e38]",
                "[3e38, 3e38, 2.9e38]",
                "",
                "camera.eye",
                &["too far from the origin", "1e18"],
            ),
            (
                "[0, 1, 3]",
                "[0, 1, 1e19]",
                "",
                "camera.target",
                &["too far"],
            ),
            (
                "[0, 0, 0]",
                "[1e-30, 0, 0]",
                "",
                "camera.target",
                &["too close"],
            ),
            // near · far / (far - near) overflows.
            (
                "[0, 1, 3]",
                "[0, 1, 0]",
                "near = 3e38\nfar = 3.4e38",
                "camera.far",
                &["not finite"],
            ),
            (
                "[0, 1, 3]",
                "[0, 1, 0]",
                "near = 1e30\nfar = 1.0000001e30",
                "camera.far",
                &["not finite"],
            ),
        ];
        for (eye, target, extra, field, words) in cases {
            invalid(&cam(eye, target, extra), field, words);
        }
        // A tiny fov gives an infinite projection (used to render NaN silently).
        invalid(
            &format!("[camera]\neye = [0, 1, 3]\ntarget = [0, 1, 0]\nfov = 1e-40\n{LIGHT}"),
            "camera.fov",
            &["too small"],
        );
        // Huge or tiny components of a direction normalize fine.
        let s = ok(&cam("[0, 1, 3]", "[0, 1, 0]", "up = [0, 1e30, 0]"), &[]);
        assert_eq!(s.camera.up, Vec3::Y);
        let s = ok(&cam("[0, 1, 3]", "[0, 1, 0]", "up = [0, 1e-40, 0]"), &[]);
        assert_eq!(s.camera.up, Vec3::Y);
        // Large but usable.
        let s = ok(
            &cam("[1e17, 0, 0]", "[0, 0, 0]", "near = 1e10\nfar = 1e18"),
            &[],
        );
        assert!(crate::renderer::camera_view_proj(&s, 16384, 1).is_finite());
        assert!(crate::renderer::camera_view_proj(&s, 1, 16384).is_finite());
    }

    #[test]
    fn light_checks() {
        let light = |body: &str| format!("{CAMERA}[[light]]\n{body}\n");
        let full = |over: &[(&str, &str)]| {
            let mut kv = vec![
                ("type", "\"spot\""),
                ("position", "[0, 1.9, 0]"),
                ("direction", "[0, -1, 0]"),
                ("inner", "30"),
                ("outer", "40"),
                ("intensity", "10"),
            ];
            for (k, v) in over {
                kv.retain(|(k2, _)| k2 != k);
                if !v.is_empty() {
                    kv.push((k, v));
                }
            }
            light(
                &kv.iter()
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect::<Vec<_>>()
                    .join("\n"),
            )
        };
        invalid(CAMERA, "light", &["at least one"]);
        // (key, value, the field the error names, words its message contains)
        let cases: [(&str, &str, &str, &[&str]); 11] = [
            (
                "type",
                "\"area\"",
                "light[0].type",
                &["area", "spot", "point"],
            ),
            ("direction", "[0, 0, 0]", "light[0].direction", &["zero"]),
            ("direction", "[0, -1]", "light[0].direction", &["3"]),
            ("inner", "0", "light[0].inner", &["> 0"]),
            ("inner", "50", "light[0].inner", &["outer"]),
            ("outer", "91", "light[0].outer", &["90"]),
            ("intensity", "-1", "light[0].intensity", &[">= 0"]),
            ("intensity", "inf", "light[0].intensity", &["finite"]),
            ("color", "[1, -1, 1]", "light[0].color", &[">= 0"]),
            ("position", "[0, 1, nan]", "light[0].position", &["finite"]),
            (
                "position",
                "[0, 3e38, 3e38]",
                "light[0].position",
                &["too far from the origin"],
            ),
        ];
        for (key, value, field, words) in cases {
            invalid(&full(&[(key, value)]), field, words);
        }
        // Was "must not be zero": the f32 length overflowed / underflowed.
        for d in ["[1e30, -1e30, 0]", "[0, -1e-40, 0]"] {
            let s = ok(&full(&[("direction", d)]), &[]);
            let LightKind::Spot { direction, .. } = s.lights[0].kind else {
                panic!("{d}: not a spot light");
            };
            assert!((direction.length() - 1.0).abs() < 1e-6, "{d}: {direction}");
        }
        // A spot light needs its cone (the fields are optional in the file because a point
        // light has none).
        for field in ["direction", "inner", "outer"] {
            invalid(
                &full(&[(field, "")]),
                &format!("light[0].{field}"),
                &["required", "spot light", "point"],
            );
            invalid(
                &full(&[(field, ""), ("type", "")]),
                &format!("light[0].{field}"),
                &["required"],
            );
        }
        toml_err(&full(&[("outer", "\"wide\"")]), &["outer"]);
        // Second light named by its index.
        let two = format!("{}[[light]]\nposition = [0, 1, 0]\ndirection = [1, 0, 0]\ninner = 10\nouter = 100\nintensity = 1\n", base());
        invalid(&two, "light[1].outer", &[]);

        let s = ok(
            &full(&[
                ("inner", "40"),
                ("direction", "[0, -2, 0]"),
                ("color", "[1, 0.5, 0]"),
                ("type", ""),
            ]),
            &[],
        );
        let l = &s.lights[0];
        assert_eq!(l.color, Vec3::new(1.0, 0.5, 0.0));
        assert_eq!(
            l.kind,
            LightKind::Spot {
                direction: Vec3::NEG_Y,
                inner_deg: 40.0,
                outer_deg: 40.0
            }
        );
    }

    #[test]
    fn point_light_checks() {
        let point = |body: &str| {
            format!("{CAMERA}[[light]]\ntype = \"point\"\nposition = [0, 1.5, 0]\n{body}\n")
        };
        // Minimal: position and intensity; colour defaults to white.
        let s = ok(&point("intensity = 2.0"), &[]);
        assert_eq!(
            s.lights[0],
            Light {
                position: Vec3::new(0.0, 1.5, 0.0),
                kind: LightKind::Point,
                intensity: 2.0,
                color: Vec3::ONE,
            }
        );
        let s = ok(&point("intensity = 0\ncolor = [1, 0.5, 0.25]"), &[]);
        assert_eq!(s.lights[0].kind, LightKind::Point);
        assert_eq!(s.lights[0].color, Vec3::new(1.0, 0.5, 0.25));
        // The cone fields are spot-light settings: rejected, naming the field.
        for (field, value) in [
            ("direction", "[0, -1, 0]"),
            ("inner", "30"),
            ("outer", "40"),
        ] {
            invalid(
                &point(&format!("intensity = 1\n{field} = {value}")),
                &format!("light[0].{field}"),
                &["not allowed", "point light"],
            );
        }
        // The other checks apply as for a spot light.
        invalid(&point("intensity = -1"), "light[0].intensity", &[">= 0"]);
        invalid(
            &point("intensity = 1\ncolor = [1, -1, 1]"),
            "light[0].color",
            &[">= 0"],
        );
        invalid(
            &point(""),
            "light[0].intensity",
            &["required", "point light"],
        );
        toml_err(&point("intensity = 1\nradius = 2"), &["radius"]);
        invalid(
            &format!(
                "{CAMERA}[[light]]\ntype = \"point\"\nposition = [0, nan, 0]\nintensity = 1\n"
            ),
            "light[0].position",
            &["finite"],
        );
        // A point light after a spot light is named by its index.
        let two = format!(
            "{}[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = 1\nouter = 40\n",
            base()
        );
        invalid(&two, "light[1].outer", &["point light"]);
    }

    /// `[[light]]` entry `i` of a mixed set: a spot, a point light and a sun in turn, each
    /// with values that tell it apart (position and strength grow with `i`).
    fn mixed_light(i: usize) -> String {
        let x = i as f32 * 0.1 - 0.4;
        match i % 3 {
            0 => format!(
                "[[light]]\ntype = \"spot\"\nposition = [{x}, 1.9, 0]\ndirection = [0, -1, 0]\n\
                 inner = 20\nouter = 30\nintensity = {}\n",
                i + 1
            ),
            1 => format!(
                "[[light]]\ntype = \"point\"\nposition = [{x}, 1.5, 0]\nintensity = {}\n",
                i + 1
            ),
            _ => format!(
                "[[light]]\ntype = \"directional\"\ndirection = [{x}, -1, 0]\nirradiance = {}\n",
                i + 1
            ),
        }
    }

    /// Up to `MAX_LIGHTS` lights of any mix of types load in the file's order, each checked
    /// as the first is (errors name `light[i]`); one more is refused, naming the file, the
    /// field `light` and the count.
    #[test]
    fn several_lights_up_to_the_maximum() {
        let lights = |n: usize| (0..n).map(mixed_light).collect::<String>();
        // Two: a spot and a point light, in order.
        let s = ok(&format!("{CAMERA}{}", lights(2)), &[]);
        assert_eq!(s.lights.len(), 2);
        assert!(matches!(s.lights[0].kind, LightKind::Spot { .. }));
        assert_eq!(
            s.lights[1],
            Light {
                position: Vec3::new(-0.3, 1.5, 0.0),
                kind: LightKind::Point,
                intensity: 2.0,
                color: Vec3::ONE,
            }
        );
        // The most: eight of three types, each with its own values.
        let s = ok(&format!("{CAMERA}{}", lights(MAX_LIGHTS)), &[]);
        assert_eq!(s.lights.len(), MAX_LIGHTS);
        for (i, l) in s.lights.iter().enumerate() {
            assert_eq!(l.intensity, (i + 1) as f32, "light[{i}]");
            let x = i as f32 * 0.1 - 0.4;
            match (i % 3, &l.kind) {
                (0, LightKind::Spot { direction, .. }) => {
                    assert_eq!((l.position.x, *direction), (x, Vec3::NEG_Y), "light[{i}]")
                }
                (1, LightKind::Point) => assert_eq!(l.position.x, x, "light[{i}]"),
                (2, LightKind::Directional { direction }) => {
                    assert!((*direction - Vec3::new(x, -1.0, 0.0).normalize()).length() < 1e-6)
                }
                (_, kind) => panic!("light[{i}]: unexpected {kind:?}"),
            }
        }
        // One more is refused, however valid each light is.
        match load(&format!("{CAMERA}{}", lights(MAX_LIGHTS + 1)), &[]) {
            Err(e @ SceneError::Invalid { .. }) => {
                let text = e.to_string();
                for part in [
                    "scene.toml",
                    ": light: ",
                    "the scene has 9 lights",
                    "at most 8 are supported",
                    "remove 1",
                ] {
                    assert!(text.contains(part), "{text:?} lacks {part:?}");
                }
            }
            other => panic!("expected Invalid light, got {other:?}"),
        }
        invalid(
            &format!("{CAMERA}{}", lights(12)),
            "light",
            &["12 lights", "remove 4"],
        );
        // Each light is checked with its type's keys, named by its index.
        invalid(
            &format!("{CAMERA}{}{}inner = 10\n", lights(4), mixed_light(4)),
            "light[4].inner",
            &["not allowed", "point light"],
        );
        invalid(
            &format!(
                "{CAMERA}{}{}position = [0, 1, 0]\n",
                lights(5),
                mixed_light(5)
            ),
            "light[5].position",
            &["not allowed", "directional light"],
        );
        invalid(
            &format!(
                "{CAMERA}{}[[light]]\nintensity = 1\nposition = [0, 1, 0]\n",
                lights(7)
            ),
            "light[7].direction",
            &["required", "spot light"],
        );
    }

    /// `[[path.light]]` keys move the first light: they are checked against its type (a
    /// direction is refused on a point light even when a later light is a spot).
    #[test]
    fn light_keys_belong_to_the_first_light() {
        let keys = "[[path.light]]\nt = 0\nposition = [0, 1, 0]\n\
                    [[path.light]]\nt = 1\nposition = [0, 1.5, 0]\ndirection = [0, -1, 0]\n";
        invalid(
            &format!("{CAMERA}{}{}{keys}", mixed_light(1), mixed_light(0)),
            "path.light[1].direction",
            &["not allowed for a point light"],
        );
        let s = ok(
            &format!("{CAMERA}{}{}{keys}", mixed_light(0), mixed_light(1)),
            &[],
        );
        assert_eq!(s.keyframes.light.len(), 2);
        assert_eq!(s.keyframes.light[1].direction, Some(Vec3::NEG_Y));
        let moved = s.keyframes.light_at(&s.lights[0], 1.0).unwrap();
        assert_eq!(moved.position, Vec3::new(0.0, 1.5, 0.0));
        assert!(matches!(moved.kind, LightKind::Spot { .. }));
    }

    #[test]
    fn directional_light_checks() {
        let sun = |body: &str| format!("{CAMERA}[[light]]\ntype = \"directional\"\n{body}\n");
        let s = ok(&sun("direction = [0, -2, 0]\nirradiance = 3"), &[]);
        assert_eq!(
            s.lights[0],
            Light {
                position: Vec3::ZERO,
                kind: LightKind::Directional {
                    direction: Vec3::NEG_Y
                },
                intensity: 3.0,
                color: Vec3::ONE,
            }
        );
        // A sun keeps its irradiance when the scene is scaled (a spot's intensity goes as s²).
        assert_eq!(s.scaled(10.0).lights[0].intensity, 3.0);
        invalid(
            &sun("direction = [0, 0, 0]\nirradiance = 1"),
            "light[0].direction",
            &["zero"],
        );
        invalid(
            &sun("direction = [0, -1, 0]\nirradiance = -1"),
            "light[0].irradiance",
            &[">= 0"],
        );
        invalid(
            &sun("direction = [0, -1, 0]\nirradiance = nan"),
            "light[0].irradiance",
            &["finite"],
        );
        invalid(
            &sun("irradiance = 1"),
            "light[0].direction",
            &["required", "directional"],
        );
        invalid(
            &sun("direction = [0, -1, 0]"),
            "light[0].irradiance",
            &["required", "directional"],
        );
        // Position, cone and intensity belong to spot and point lights.
        for (field, value) in [
            ("position", "[0, 5, 0]"),
            ("inner", "30"),
            ("outer", "40"),
            ("intensity", "2"),
        ] {
            invalid(
                &sun(&format!(
                    "direction = [0, -1, 0]\nirradiance = 1\n{field} = {value}"
                )),
                &format!("light[0].{field}"),
                &["not allowed", "directional light"],
            );
        }
        // Irradiance is a directional light's.
        invalid(
            &format!(
                "{CAMERA}[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = 1\nirradiance = 1\n"
            ),
            "light[0].irradiance",
            &["not allowed", "point light"],
        );
        invalid(
            &format!("{CAMERA}[[light]]\ntype = \"sun\"\n"),
            "light[0].type",
            &["unknown", "directional"],
        );
    }

    const CAMERA_KEYS: &str = "[[path.camera]]\nt = 0.0\neye = [0, 1, 4]\ntarget = [0, 1, 0]\n\
                               fov = 60\n[[path.camera]]\nt = 1\neye = [1, 1, 3]\n\
                               target = [0, 1, 0]\n";
    const LIGHT_KEYS: &str = "[[path.light]]\nt = 0.25\nposition = [0, 1.9, 0]\n\
                              [[path.light]]\nt = 0.75\nposition = [0.5, 1.8, 0]\n\
                              direction = [0, -2, 0.1]\n";

    /// `[[path.camera]]`, `[[path.light]]`: the keys as given, their optional fields
    /// left to the scene (`None`), directions normalised; none without `[path]`.
    #[test]
    fn path_keys_load_as_given() {
        assert!(ok(&base(), &[]).keyframes.is_empty());
        let s = ok(&format!("{}{CAMERA_KEYS}{LIGHT_KEYS}", base()), &[]);
        let k = &s.keyframes;
        assert_eq!(
            k.camera,
            vec![
                CameraKey {
                    t: 0.0,
                    eye: Vec3::new(0.0, 1.0, 4.0),
                    target: Vec3::new(0.0, 1.0, 0.0),
                    fov_y_deg: Some(60.0),
                },
                CameraKey {
                    t: 1.0,
                    eye: Vec3::new(1.0, 1.0, 3.0),
                    target: Vec3::new(0.0, 1.0, 0.0),
                    fov_y_deg: None,
                },
            ]
        );
        assert_eq!(k.light.len(), 2);
        assert_eq!((k.light[0].t, k.light[0].direction), (0.25, None));
        assert_eq!(k.light[1].position, Vec3::new(0.5, 1.8, 0.0));
        let d = k.light[1].direction.unwrap();
        assert!(
            (d - Vec3::new(0.0, -2.0, 0.1).normalize()).length() < 1e-6,
            "{d}"
        );
        // Either list alone.
        let s = ok(&format!("{}{LIGHT_KEYS}", base()), &[]);
        assert!(s.keyframes.camera.is_empty() && s.keyframes.light.len() == 2);
        // Scaling the scene scales the keys' positions.
        let scaled = ok(&format!("{}{CAMERA_KEYS}", base()), &[]).scaled(2.0);
        assert_eq!(scaled.keyframes.camera[1].eye, Vec3::new(2.0, 2.0, 6.0));
    }

    /// Every bad key names the file and its field (`path.camera[1].t`, …).
    #[test]
    fn bad_path_keys_name_the_field() {
        let cam =
            |a: &str, b: &str| format!("{}[[path.camera]]\n{a}\n[[path.camera]]\n{b}\n", base());
        let key =
            |t: &str, eye: &str, target: &str| format!("t = {t}\neye = {eye}\ntarget = {target}");
        let good0 = key("0", "[0, 1, 4]", "[0, 1, 0]");
        let good1 = key("1", "[1, 1, 4]", "[0, 1, 0]");
        let cases: Vec<(String, &str, &[&str])> = vec![
            (
                format!("{}[[path.camera]]\n{good0}\n", base()),
                "path.camera",
                &["at least 2 keys", "got 1"],
            ),
            (
                format!("{}[path]\ncamera = []\n", base()),
                "path.camera",
                &["at least 2 keys", "got 0"],
            ),
            (
                cam(&good0, &key("0", "[1, 1, 4]", "[0, 1, 0]")),
                "path.camera[1].t",
                &["greater than path.camera[0].t", "got 0"],
            ),
            (
                cam(
                    &key("0.5", "[0, 1, 4]", "[0, 1, 0]"),
                    &key("0.25", "[1, 1, 4]", "[0, 1, 0]"),
                ),
                "path.camera[1].t",
                &["greater than path.camera[0].t (0.5)"],
            ),
            (
                cam(&good0, &key("1.5", "[1, 1, 4]", "[0, 1, 0]")),
                "path.camera[1].t",
                &["[0, 1]", "got 1.5"],
            ),
            (
                cam(&key("-0.1", "[0, 1, 4]", "[0, 1, 0]"), &good1),
                "path.camera[0].t",
                &["[0, 1]"],
            ),
            (
                cam(&key("nan", "[0, 1, 4]", "[0, 1, 0]"), &good1),
                "path.camera[0].t",
                &["finite"],
            ),
            (
                cam(&good0, &key("1", "[0, 1, 0]", "[0, 1, 0]")),
                "path.camera[1].target",
                &["must differ from path.camera[1].eye"],
            ),
            (
                cam(&good0, &key("1", "[0, 3, 0]", "[0, 1, 0]")),
                "path.camera[1].target",
                &["parallel to camera.up"],
            ),
            (
                cam(&good0, &key("1", "[1, 1]", "[0, 1, 0]")),
                "path.camera[1].eye",
                &["exactly 3 numbers"],
            ),
            (
                cam(&good0, &key("1", "[1, 1, 4]", "[0, inf, 0]")),
                "path.camera[1].target",
                &["finite"],
            ),
            (
                cam(&good0, &format!("{good1}\nfov = 180")),
                "path.camera[1].fov",
                &["(0, 180)"],
            ),
            (
                cam(&format!("{good0}\nfov = 1e-40"), &good1),
                "path.camera[0].fov",
                &["too small"],
            ),
            (
                format!(
                    "{}[[path.light]]\nt = 0\nposition = [0, 1, 0]\ndirection = [0, 0, 0]\n\
                     [[path.light]]\nt = 1\nposition = [0, 1, 0]\n",
                    base()
                ),
                "path.light[0].direction",
                &["must not be zero"],
            ),
            (
                format!(
                    "{}[[path.light]]\nt = 0\nposition = [0, 1, 0]\n[[path.light]]\nt = 0\n\
                     position = [0, 1, 0]\n",
                    base()
                ),
                "path.light[1].t",
                &["greater than path.light[0].t"],
            ),
            (
                format!(
                    "{CAMERA}[[light]]\ntype = \"point\"\nposition = [0, 1.9, 0]\n\
                     intensity = 1\n[[path.light]]\nt = 0\nposition = [0, 1, 0]\n\
                     [[path.light]]\nt = 1\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\n"
                ),
                "path.light[1].direction",
                &["not allowed for a point light"],
            ),
            (
                format!("{CAMERA}{LIGHT_KEYS}"),
                "path.light",
                &["no [[light]]"],
            ),
        ];
        for (text, field, words) in &cases {
            invalid(text, field, words);
        }
        // Missing and unknown fields: toml's own errors, naming the field and the line.
        toml_err(
            &format!(
                "{}[[path.camera]]\nt = 0\neye = [0, 1, 4]\n{CAMERA_KEYS}",
                base()
            ),
            &["missing field `target`", "path.camera", "line"],
        );
        toml_err(
            &format!(
                "{}[[path.light]]\nposition = [0, 1, 0]\n{LIGHT_KEYS}",
                base()
            ),
            &["missing field `t`", "line"],
        );
        toml_err(
            &format!("{}{CAMERA_KEYS}up = [0, 1, 0]\n", base()),
            &["unknown field `up`", "line"],
        );
        toml_err(
            &format!("{}{LIGHT_KEYS}intensity = 2\n", base()),
            &["unknown field `intensity`"],
        );
        toml_err(
            &format!("{}[[path.lamp]]\nt = 0\n", base()),
            &["unknown field `lamp`"],
        );
    }

    /// `scenes/room-walk.toml`: a 4-key camera walk and a 3-key light path whose first
    /// keys are the scene's own camera and light (so `--path keys` starts from the plain
    /// render's image).
    #[test]
    fn room_walk_scene_file() {
        let path = manifest().join("scenes/room-walk.toml");
        let s = load_scene_file(&path, &assets()).unwrap_or_else(|e| panic!("{e}"));
        let k = &s.keyframes;
        assert_eq!((k.camera.len(), k.light.len()), (4, 3));
        assert_eq!((k.camera[0].t, k.light[0].t), (0.0, 0.0));
        assert_eq!(
            (k.camera[0].eye, k.camera[0].target),
            (s.camera.eye, s.camera.target)
        );
        assert_eq!(
            k.camera[0].fov_y_deg.unwrap_or(s.camera.fov_y_deg),
            s.camera.fov_y_deg
        );
        assert_eq!(k.light[0].position, s.lights[0].position);
        assert!(k.light[0].direction.is_none());
        // The light stays in the room; the camera looks into it from its open side.
        let (lo, hi) = s.bounds();
        let inside = |p: Vec3| p.cmpgt(lo).all() && p.cmplt(hi).all();
        for p in k
            .light
            .iter()
            .map(|l| l.position)
            .chain(k.camera.iter().map(|c| c.target))
        {
            assert!(inside(p), "{p} outside {lo} .. {hi}");
        }
        for c in &k.camera {
            assert!(inside(c.eye.with_z(0.0)) && c.eye.z > hi.z, "{c:?}");
        }
    }

    #[test]
    fn point_light_room_scene_file() {
        let path = manifest().join("scenes/point-light-room.toml");
        let s = load_scene_file(&path, &assets()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.lights[0].kind, LightKind::Point);
        // The room plus the built-in scene's two boxes, in the same places.
        assert_eq!(s.triangle_count(), default::DEFAULT_SCENE_TRIANGLES);
        let d = Scene::default_scene();
        let (lo, hi) = s.bounds();
        let (dlo, dhi) = d.bounds();
        assert!((lo - dlo).abs().max_element() < 1e-6 && (hi - dhi).abs().max_element() < 1e-6);
        for name in ["short_box", "tall_box"] {
            let b = d.submeshes.iter().find(|m| m.name == name).unwrap();
            let found = s.submeshes.iter().any(|m| {
                (m.bounds_min - b.bounds_min).abs().max_element() < 1e-5
                    && (m.bounds_max - b.bounds_max).abs().max_element() < 1e-5
            });
            assert!(
                found,
                "{name} not rebuilt at {} .. {}",
                b.bounds_min, b.bounds_max
            );
        }
        assert_eq!(s.camera.eye, d.camera.eye);
        assert_eq!(s.camera.target, d.camera.target);
    }

    /// `scenes/room-lamps.toml`: the room with the built-in boxes under a spot (left
    /// front, aimed at the floor) and a point light (right back), both inside the room.
    #[test]
    fn room_lamps_scene_file() {
        let path = manifest().join("scenes/room-lamps.toml");
        let (s, display) =
            load_scene_file_display(&path, &assets()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.triangle_count(), default::DEFAULT_SCENE_TRIANGLES);
        assert_eq!(s.camera.eye, default::CAMERA_EYE);
        assert_eq!(
            (display.exposure, display.tonemap),
            (Some(1.0), Some(Tonemap::Aces))
        );
        let [spot, point] = &s.lights[..] else {
            panic!("expected two lights, got {:?}", s.lights);
        };
        assert_eq!(point.kind, LightKind::Point);
        let LightKind::Spot { direction, .. } = spot.kind else {
            panic!("light[0]: expected a spot light, got {:?}", spot.kind);
        };
        let inside = |p: Vec3| p.cmpgt(default::ROOM_MIN).all() && p.cmplt(default::ROOM_MAX).all();
        assert!(inside(spot.position) && inside(point.position));
        assert!(spot.position.x < 0.0 && spot.position.z > 0.0, "left front");
        assert!(
            point.position.x > 0.0 && point.position.z < 0.0,
            "right back"
        );
        // The spot's axis meets the floor inside the room.
        let floor = spot.position + direction * (spot.position.y / -direction.y);
        assert!(
            direction.y < 0.0 && floor.x.abs() < 1.0 && floor.z.abs() < 1.0,
            "{floor}"
        );
    }

    #[test]
    fn model_checks() {
        let model = |extra: &str| format!("{}[[model]]\npath = \"t.obj\"\n{extra}\n", base());
        for bad in ["0", "-1", "0.0", "[1, 0, 1]", "[1, -2, 1]"] {
            invalid(
                &model(&format!("scale = {bad}")),
                "model[0].scale",
                &["scale must be > 0"],
            );
        }
        invalid(&model("scale = [1, 2]"), "model[0].scale", &["3"]);
        invalid(&model("scale = nan"), "model[0].scale", &["finite"]);
        invalid(&model("translate = [1, 2]"), "model[0].translate", &["3"]);
        invalid(
            &model("rotate = [0, inf, 0]"),
            "model[0].rotate",
            &["finite"],
        );
        invalid(
            &model("albedo = [1.5, 0, 0]"),
            "model[0].albedo",
            &["[0, 1]"],
        );
        invalid(
            &format!(
                "{}[[model]]\npath = \"t.obj\"\n[[model]]\npath = \"\"\n",
                base()
            ),
            "model[1].path",
            &["empty"],
        );
        invalid(
            &format!("{}[[model]]\npath = \"t.ply\"\n", base()),
            "model[0].path",
            &["t.ply", ".obj"],
        );
        invalid(
            &model("scale = 3e38\ntranslate = [3e38, 0, 0]"),
            "model[0]",
            &["too far from the origin"],
        );
        // Finite, but beyond MAX_COORDINATE: the renderer's light frustum would overflow.
        invalid(&model("scale = 1e38"), "model[0]", &["too far", "scale"]);
        invalid(&model("translate = [0, 2e18, 0]"), "model[0]", &["too far"]);
        // A tiny scale: 1 / scale overflows f32; the normals stay right.
        let s = ok(
            &model("scale = [1, 1, 1e-40]"),
            &[("t.obj", TRI.as_bytes())],
        );
        assert!(s.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
        let s = ok(&model("scale = 1e17"), &[("t.obj", TRI.as_bytes())]);
        assert!(crate::renderer::light_view_proj(&s, 1.0, 512).0.is_finite());
    }

    #[test]
    fn missing_model() {
        let t = format!("{}[[model]]\npath = \"sub/missing.obj\"\n", base());
        match load(&t, &[]) {
            Err(e @ SceneError::Model { .. }) => {
                let SceneError::Model { ref path, .. } = e else {
                    unreachable!()
                };
                assert!(path.ends_with("sub/missing.obj"), "{path:?}");
                assert!(e.to_string().contains("missing.obj"));
            }
            other => panic!("{other:?}"),
        }
        // A broken model's error comes through with its line.
        let t = format!("{}[[model]]\npath = \"bad.obj\"\n", base());
        match load(&t, &[("bad.obj", b"v 0 0 0\nf 1 2\n")]) {
            Err(SceneError::Model { path, message }) => {
                assert!(path.ends_with("bad.obj"));
                assert!(message.contains("line 2"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn assets_prefix_and_relative_paths() {
        let t = format!(
            "{}[[model]]\npath = \"@assets/a/t.obj\"\n[[model]]\npath = \"models\\\\t.obj\"\n",
            base()
        );
        let s = ok(
            &t,
            &[
                ("assets/a/t.obj", TRI.as_bytes()),
                ("models/t.obj", TRI.as_bytes()),
            ],
        );
        assert_eq!(s.triangle_count(), 2);
        assert_eq!(s.submeshes.len(), 2);
        assert_eq!(s.submeshes[1].first_index, 3);
        assert_eq!(s.indices[3..6], [3, 4, 5]);
        assert_eq!(s.materials.len(), 2);
        assert_eq!(s.submeshes[1].material, 1);
    }

    #[test]
    fn transforms_are_baked() {
        let t = format!(
            "{}[[model]]\npath = \"t.obj\"\ntranslate = [1, 2, 3]\nrotate = [0, 90, 0]\nscale = [2, 1, 1]\nalbedo = [0.1, 0.2, 0.3]\n",
            base()
        );
        let s = ok(&t, &[("t.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n")]);
        let p: Vec<Vec3> = s.vertices.iter().map(|v| Vec3::from(v.pos)).collect();
        // Scale x by 2, then rotate 90° about y (x -> -z, z -> x), then translate.
        let expect = [
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(1.0, 2.0, 1.0),
            Vec3::new(2.0, 3.0, 3.0),
        ];
        for (a, b) in p.iter().zip(expect) {
            assert!((*a - b).length() < 1e-5, "{a} vs {b}");
        }
        // The normal stays perpendicular to the transformed triangle and is unit length.
        let geo = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for v in &s.vertices {
            let n = Vec3::from(v.normal);
            assert!((n.length() - 1.0).abs() < 1e-5);
            assert!((n - geo).length() < 1e-5, "{n} vs {geo}");
        }
        assert_eq!(s.materials[0].albedo, Vec3::new(0.1, 0.2, 0.3));
        let m = &s.submeshes[0];
        assert!((m.bounds_min - Vec3::new(1.0, 2.0, 1.0)).length() < 1e-5);
        assert!((m.bounds_max - Vec3::new(2.0, 3.0, 3.0)).length() < 1e-5);
        // Rotation order: X first, then Y, then Z.
        let t = format!(
            "{}[[model]]\npath = \"t.obj\"\nrotate = [90, 90, 0]\n",
            base()
        );
        let s = ok(&t, &[("t.obj", b"v 0 1 0\nv 0 1 0\nv 0 1 0\nf 1 2 3\n")]);
        // y --Rx(90)--> z --Ry(90)--> x
        assert!((Vec3::from(s.vertices[0].pos) - Vec3::X).length() < 1e-5);
    }

    #[test]
    fn shared_textures_and_missing_mtl_warning() {
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl a\nf 1/1 2/1 3/1\n";
        let png = {
            let img = image::RgbaImage::from_pixel(1, 1, image::Rgba([1, 2, 3, 4]));
            let mut buf = std::io::Cursor::new(Vec::new());
            img.write_to(&mut buf, image::ImageFormat::Png)
                .expect("png");
            buf.into_inner()
        };
        let t = format!(
            "{}[[model]]\npath = \"a.obj\"\n[[model]]\npath = \"b.obj\"\n[[model]]\npath = \"c.obj\"\nalbedo = [0.5, 0.5, 0.5]\n",
            base()
        );
        let files: &[(&str, &[u8])] = &[
            ("a.obj", obj.as_bytes()),
            ("b.obj", obj.as_bytes()),
            ("c.obj", obj.as_bytes()),
            ("m.mtl", b"newmtl a\nmap_Kd t.png\n"),
            ("t.png", &png),
        ];
        let s = ok(&t, files);
        assert_eq!(s.textures.len(), 1);
        assert_eq!(s.materials.len(), 3);
        assert_eq!(s.materials[0].texture, Some(0));
        assert_eq!(s.materials[1].texture, Some(0));
        assert_eq!(
            s.materials[2].texture, None,
            "albedo override drops the texture"
        );
        assert_eq!(s.materials[2].albedo, Vec3::splat(0.5));

        let t = format!("{}[[model]]\npath = \"a.obj\"\n", base());
        let (r, warnings) = capture_warnings(|| load(&t, &[("a.obj", obj.as_bytes())]));
        assert_eq!(r.expect("load").triangle_count(), 1);
        warnings.assert_mentions("m.mtl");
    }

    // ---- the shipped scene files ----

    fn scene_file(name: &str) -> Option<Scene> {
        let assets = assets();
        if !assets.is_dir() {
            println!("skipping {name}: {} not found", assets.display());
            return None;
        }
        let p = manifest().join("scenes").join(name);
        let t = std::time::Instant::now();
        let s = load_scene_file(&p, &assets).unwrap_or_else(|e| panic!("{e}"));
        println!(
            "{name}: {} triangles, {} textures, bounds {:?}, loaded in {:?}",
            s.triangle_count(),
            s.textures.len(),
            s.bounds(),
            t.elapsed()
        );
        Some(s)
    }

    /// Fraction of the vertices of `s` (from index `first_vertex` on) inside the view
    /// frustum for a 16:9 and a 1:1 viewport.
    fn visible_fraction(s: &Scene, first_vertex: usize) -> (f32, f32) {
        let c = &s.camera;
        let f = (c.target - c.eye).normalize();
        let r = f.cross(c.up).normalize();
        let u = r.cross(f);
        let tan_half = (c.fov_y_deg.to_radians() * 0.5).tan();
        let mut inside = [0usize; 2];
        let verts = &s.vertices[first_vertex..];
        for v in verts {
            let d = Vec3::from(v.pos) - c.eye;
            let (x, y, z) = (d.dot(r), d.dot(u), d.dot(f));
            for (k, aspect) in [16.0 / 9.0, 1.0].into_iter().enumerate() {
                if z > c.near
                    && z < c.far
                    && y.abs() <= z * tan_half
                    && x.abs() <= z * tan_half * aspect
                {
                    inside[k] += 1;
                }
            }
        }
        let n = verts.len().max(1) as f32;
        (inside[0] as f32 / n, inside[1] as f32 / n)
    }

    /// The model part of a room scene stands on the floor inside the room and is fully
    /// in view.
    fn check_room_scene(s: &Scene, height: std::ops::Range<f32>) {
        let room_vertices = default::room().0.len();
        let lo = s.vertices[room_vertices..]
            .iter()
            .fold(Vec3::INFINITY, |a, v| a.min(Vec3::from(v.pos)));
        let hi = s.vertices[room_vertices..]
            .iter()
            .fold(Vec3::NEG_INFINITY, |a, v| a.max(Vec3::from(v.pos)));
        println!("  model bounds {lo} .. {hi}");
        assert!(
            lo.y.abs() < 0.01,
            "model stands on the floor: min y {}",
            lo.y
        );
        assert!(
            height.contains(&(hi.y - lo.y)),
            "model height {}",
            hi.y - lo.y
        );
        assert!(lo.cmpgt(default::ROOM_MIN).all() && hi.cmplt(default::ROOM_MAX).all());
        let (wide, square) = visible_fraction(s, room_vertices);
        assert_eq!((wide, square), (1.0, 1.0), "model fully in view");
    }

    #[test]
    fn bunny_scene() {
        let Some(s) = scene_file("bunny.toml") else {
            return;
        };
        let obj = assets().join("stanford-bunny/stanford-bunny.obj");
        let faces = std::fs::read_to_string(&obj)
            .expect("bunny obj")
            .lines()
            .filter(|l| l.starts_with("f "))
            .count();
        assert_eq!(faces, 69_451);
        assert_eq!(s.triangle_count(), default::ROOM_TRIANGLES + faces);
        check_room_scene(&s, 0.5..0.9);
        let room_vertices = default::room().0.len();
        let lo = s.vertices[room_vertices..]
            .iter()
            .fold(Vec3::INFINITY, |a, v| a.min(Vec3::from(v.pos)));
        let hi = s.vertices[room_vertices..]
            .iter()
            .fold(Vec3::NEG_INFINITY, |a, v| a.max(Vec3::from(v.pos)));
        let width = (hi.x - lo.x).max(hi.z - lo.z);
        assert!((0.7..0.9).contains(&width), "bunny ~0.8 m wide: {width}");
    }

    #[test]
    fn buddha_scene() {
        let Some(s) = scene_file("buddha.toml") else {
            return;
        };
        assert_eq!(s.triangle_count(), default::ROOM_TRIANGLES + 100_000);
        check_room_scene(&s, 1.15..1.25);
    }

    #[test]
    fn car_scene() {
        let Some(s) = scene_file("car.toml") else {
            return;
        };
        assert!(!s.textures.is_empty());
        assert_eq!(s.textures.len(), 1, "Blue.png shared by body and tyres");
        check_room_scene(&s, 0.3..0.7);
    }

    #[test]
    fn other_scenes() {
        for name in [
            "cornell-box.toml",
            "windmill.toml",
            "sponza.toml",
            "sponza-sun.toml",
        ] {
            let Some(s) = scene_file(name) else { return };
            assert!(s.triangle_count() > 0);
            assert!(!s.lights.is_empty());
            let mut model = s.clone();
            if name == "windmill.toml" {
                // The last model is the ground slab, wider than any view.
                model.vertices.truncate(model.vertices.len() - 24);
            }
            let (wide, square) = visible_fraction(&model, 0);
            println!("  {name}: visible fraction 16:9 {wide:.3}, 1:1 {square:.3}");
            if !name.starts_with("sponza") {
                assert!(wide > 0.99 && square > 0.95, "{name} framed");
            }
            // Lights of the enclosed scenes sit inside the geometry's bounds (a sun has no
            // position).
            if name != "windmill.toml" && name != "sponza-sun.toml" {
                let (lo, hi) = s.bounds();
                for l in &s.lights {
                    assert!(
                        l.position.cmpge(lo).all() && l.position.cmple(hi).all(),
                        "{name}"
                    );
                }
            }
        }
    }
}
