//! The one place a `--scene` / `--scenes` argument becomes a scene: `default`, a path to
//! a `.toml`, `.gltf`, `.glb` or `.obj` file, or the bare name of a file in `scenes/`
//! (`bunny` → `scenes/bunny.toml`, looked up in the working directory, then in the
//! source tree). Used by `render`, `view`, `reference` and `bench`.
//!
//! A glTF file without a camera, or an OBJ file, gets a camera that frames the geometry;
//! one without a light gets a spot light near the camera (see `auto_camera` and
//! `auto_light`).

use super::{Camera, Display, Light, LightKind, Scene, SceneError};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// A loaded scene and what its file asks of the display image.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    pub display: Display,
    /// The file it came from (`None` for the built-in scene).
    pub path: Option<PathBuf>,
}

/// Extensions a scene file may have.
pub const SCENE_EXTENSIONS: &[&str] = &["toml", "gltf", "glb", "obj"];

/// Resolves a scene argument to a file: `None` for `default`; a name with an extension
/// or a directory part is a path; a bare name is `scenes/NAME.toml` (working directory
/// first, then the source tree).
/// (A path, not a string: a non-UTF-8 file name reaches the loader and its messages.)
pub fn scene_path(name: impl AsRef<Path>) -> Option<PathBuf> {
    let p = name.as_ref();
    if p == Path::new("default") {
        return None;
    }
    if p.extension().is_some() || p.components().count() > 1 {
        return Some(p.to_path_buf());
    }
    let mut file = p.as_os_str().to_os_string();
    file.push(".toml");
    let local = Path::new("scenes").join(&file);
    if local.is_file() {
        return Some(local);
    }
    Some(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(file),
    )
}

/// Names of the scene files shipped in `scenes/` (for messages).
fn shipped_names() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|it| {
            it.filter_map(|e| e.ok())
                .filter_map(|e| {
                    let p = e.path();
                    if p.extension()? != "toml" {
                        return None;
                    }
                    Some(p.file_stem()?.to_string_lossy().into_owned())
                })
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Loads a scene argument (see `scene_path`); `assets_root` resolves `@assets/` paths.
pub fn load(name: impl AsRef<Path>, assets_root: &Path) -> Result<LoadedScene, SceneError> {
    let name = name.as_ref();
    let Some(path) = scene_path(name) else {
        let scene = Scene::default_scene();
        log_scene(&scene);
        return Ok(LoadedScene {
            scene,
            display: Display::default(),
            path: None,
        });
    };
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let (scene, display) = match ext.as_deref() {
        Some("toml") => {
            if !path.is_file() && name.extension().is_none() {
                return Err(SceneError::Invalid {
                    path,
                    field: "--scene".to_owned(),
                    message: format!(
                        "no scene named {:?} (shipped scenes: default, {})",
                        name.display(),
                        shipped_names().join(", ")
                    ),
                });
            }
            super::toml_file::load_scene_file_display(&path, assets_root)?
        }
        Some("gltf" | "glb") => (load_gltf_scene(&path)?, Display::default()),
        Some("obj") => (load_obj_scene(&path)?, Display::default()),
        _ => {
            // No extension (a directory, `dir/`): the read error says what is wrong.
            if path.extension().is_none() {
                if let Err(error) = std::fs::read(&path) {
                    return Err(SceneError::Io { path, error });
                }
            }
            return Err(SceneError::Invalid {
                path,
                field: "--scene".to_owned(),
                message: format!(
                    "unknown scene file type (expected one of .{}, or a name from scenes/)",
                    SCENE_EXTENSIONS.join(", .")
                ),
            });
        }
    };
    log_scene(&scene);
    Ok(LoadedScene {
        scene,
        display,
        path: Some(path),
    })
}

/// `RUST_LOG=info`: what was loaded.
fn log_scene(scene: &Scene) {
    let (lo, hi) = scene.bounds();
    log::info!(
        "scene {}: {} triangles, {} vertices, {} submeshes, {} materials, {} textures \
         ({:.1} MiB), {} light(s), bounds {lo} .. {hi}",
        scene.name,
        scene.triangle_count(),
        scene.vertices.len(),
        scene.submeshes.len(),
        scene.materials.len(),
        scene.textures.len(),
        scene.textures.iter().map(|t| t.rgba8.len()).sum::<usize>() as f64 / 1048576.0,
        scene.lights.len()
    );
    log::info!("camera: {:?}", scene.camera);
    for l in &scene.lights {
        log::info!("light: {l:?}");
    }
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".to_owned())
}

fn empty_scene(path: &Path, model: super::LoadedModel) -> Scene {
    Scene {
        name: stem(path),
        vertices: model.vertices,
        indices: model.indices,
        submeshes: model.submeshes,
        materials: model.materials,
        textures: model.textures,
        camera: Camera {
            eye: Vec3::Z,
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 45.0,
            near: 0.01,
            far: 100.0,
        },
        lights: Vec::new(),
        keyframes: Default::default(),
    }
}

/// A glTF file as a whole scene: its geometry, its first perspective camera (else
/// `auto_camera`) and its one light (else `auto_light`; more than one is an error).
pub fn load_gltf_scene(path: &Path) -> Result<Scene, SceneError> {
    let bytes = super::read_model_file(path)?;
    load_gltf_scene_bytes(path, &bytes)
}

/// `load_gltf_scene` on the contents `bytes` of a file at `path`.
pub fn load_gltf_scene_bytes(path: &Path, bytes: &[u8]) -> Result<Scene, SceneError> {
    let g = super::gltf::load_gltf_bytes(path, bytes)?;
    if g.lights.len() > 1 {
        let names: Vec<&str> = g.lights.iter().map(|l| l.name.as_str()).collect();
        return Err(super::toml_file::too_many_lights(
            path,
            &format!("KHR_lights_punctual ({})", names.join(", ")),
            g.lights.len(),
        ));
    }
    let mut scene = empty_scene(path, g.model);
    match &g.camera {
        Some(c) => super::toml_file::finish_camera(path, c, &mut scene)?,
        None => {
            log::info!(
                "{}: no perspective camera; framing the geometry",
                path.display()
            );
            auto_frame(path, &mut scene)?;
        }
    }
    scene.lights = match g.lights.into_iter().next() {
        Some(l) => vec![l.light],
        None => {
            log::info!(
                "{}: no light; adding a spot light at the camera",
                path.display()
            );
            vec![auto_light(&scene)]
        }
    };
    Ok(scene)
}

/// An OBJ file as a whole scene, with `auto_camera` and `auto_light`.
pub fn load_obj_scene(path: &Path) -> Result<Scene, SceneError> {
    let m = super::obj::load_obj(path)?;
    let mut scene = empty_scene(path, m);
    auto_frame(path, &mut scene)?;
    scene.lights = vec![auto_light(&scene)];
    Ok(scene)
}

/// Places `auto_camera` and validates it like a file's camera (far from the origin, f32
/// rounding can make the eye and the target coincide: found by the `gltf` fuzz target).
fn auto_frame(path: &Path, scene: &mut Scene) -> Result<(), SceneError> {
    let c = auto_camera(scene);
    let cam = super::gltf::GltfCamera {
        eye: c.eye,
        target: c.target,
        up: c.up,
        fov_y_deg: c.fov_y_deg,
        near: super::toml_file::default_near_far(path, scene)?.0,
        far: None,
    };
    super::toml_file::finish_camera(path, &cam, scene).map_err(|e| match e {
        SceneError::Invalid {
            path,
            field,
            message,
        } => SceneError::Invalid {
            path,
            field: format!("{field} (of the camera placed to frame the geometry)"),
            message,
        },
        other => other,
    })
}

/// A 40° camera on the +Z side of the geometry, slightly above its centre, at the
/// distance where the bounding sphere fills the view.
pub fn auto_camera(scene: &Scene) -> Camera {
    let (lo, hi) = scene.bounds();
    let (center, radius) = if lo.is_finite() && hi.is_finite() {
        ((lo + hi) * 0.5, ((hi - lo).length() * 0.5).max(1e-6))
    } else {
        (Vec3::ZERO, 1.0)
    };
    let fov = 40.0f32;
    let dist = radius / (fov.to_radians() * 0.5).sin();
    let dir = Vec3::new(0.0, 0.3, 1.0).normalize();
    Camera {
        eye: center + dir * dist,
        target: center,
        up: Vec3::Y,
        fov_y_deg: fov,
        near: 0.01 * radius,
        far: 10.0 * (dist + radius),
    }
}

/// A 35°/45° spot light a little above and to the left of the camera, aimed at its
/// target, with an intensity that gives irradiance π at the target (a white surface
/// facing it then has radiance 1).
pub fn auto_light(scene: &Scene) -> Light {
    let c = &scene.camera;
    let view = c.target - c.eye;
    let dist = view.length().max(1e-6);
    let right = view.cross(c.up).normalize_or(Vec3::X);
    let up = right.cross(view).normalize_or(Vec3::Y);
    let position = c.eye + (up * 0.25 - right * 0.15) * dist;
    let to_target = c.target - position;
    Light {
        position,
        kind: LightKind::Spot {
            direction: to_target.normalize_or(Vec3::NEG_Y),
            inner_deg: 35.0,
            outer_deg: 45.0,
        },
        intensity: std::f32::consts::PI * to_target.length_squared(),
        color: Vec3::ONE,
    }
}
