//! The one place a `--scene` / `--scenes` argument becomes a scene: `default`, a path to
//! a `.toml`, `.gltf`, `.glb` or `.obj` file, or the bare name of a file in `scenes/`
//! (`bunny` → `scenes/bunny.toml`, looked up in the working directory, then in the
//! source tree). Used by `render`, `view`, `reference` and `bench`.
//!
//! A glTF file without a camera, or an OBJ file, gets a camera that frames the geometry;
//! one without a light gets a spot light near the camera (see `auto_camera` and
//! `auto_light`).

use super::{Camera, Display, Light, LightKind, Scene, SceneError, MAX_LIGHTS};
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

/// Names of the scene files shipped in `scenes/` (for messages and the window's scene
/// list), sorted.
pub fn shipped_names() -> Vec<String> {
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
/// `auto_camera`) and its `KHR_lights_punctual` lights, every placed instance in traversal
/// order (none: `auto_light`; more than `MAX_LIGHTS` is an error).
pub fn load_gltf_scene(path: &Path) -> Result<Scene, SceneError> {
    let bytes = super::read_model_file(path)?;
    load_gltf_scene_bytes(path, &bytes)
}

/// `load_gltf_scene` on the contents `bytes` of a file at `path`.
pub fn load_gltf_scene_bytes(path: &Path, bytes: &[u8]) -> Result<Scene, SceneError> {
    let g = super::gltf::load_gltf_bytes(path, bytes)?;
    if g.lights.len() > MAX_LIGHTS {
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
    scene.lights = g.lights.into_iter().map(|l| l.light).collect();
    if scene.lights.is_empty() {
        log::info!(
            "{}: no light; adding a spot light at the camera",
            path.display()
        );
        scene.lights = vec![auto_light(&scene)];
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// One triangle (positions, then u16 indices and padding) as a `data:` URI.
    const TRIANGLE_URI: &str = "data:application/octet-stream;base64,\
        AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=";

    /// A glTF file whose root node 0 draws the triangle and has `light_nodes` (JSON node
    /// objects, nodes 1, 2, …) as children; `lights` is the `KHR_lights_punctual` array.
    fn gltf_with_lights(light_nodes: &[String], lights: &str) -> String {
        let children: Vec<String> = (1..=light_nodes.len()).map(|k| k.to_string()).collect();
        let mut nodes = vec![format!(
            r#"{{"mesh": 0, "children": [{}]}}"#,
            children.join(", ")
        )];
        nodes.extend(light_nodes.iter().cloned());
        format!(
            r#"{{
  "asset": {{"version": "2.0"}},
  "buffers": [{{"byteLength": 44, "uri": "{TRIANGLE_URI}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 36, "byteLength": 6}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}}
  ],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
  "nodes": [{}],
  "scenes": [{{"nodes": [0]}}],
  "scene": 0,
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [{lights}]}}}}
}}"#,
            nodes.join(",\n")
        )
    }

    /// A node placing light `light` at `translation`, turned by the unit quaternion
    /// `rotation` (x, y, z, w).
    fn light_node(light: usize, translation: [f32; 3], rotation: [f32; 4]) -> String {
        format!(
            r#"{{"translation": {translation:?}, "rotation": {rotation:?},
               "extensions": {{"KHR_lights_punctual": {{"light": {light}}}}}}}"#
        )
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    /// A sun and two spots load as three lights in traversal order, each aimed along its
    /// node's −Z, with 1 lx ↦ 1 W/m² and 1 cd ↦ 1 W/sr.
    #[test]
    fn a_directional_light_and_two_spots_load_as_three_lights() {
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let nodes = [
            // −90° about x: −Z points down.
            light_node(0, [4.0, 9.0, 1.0], [-s, 0.0, 0.0, s]),
            // Unrotated: aimed along −Z.
            light_node(1, [0.0, 3.0, 0.0], [0.0, 0.0, 0.0, 1.0]),
            // +90° about y: −Z turns to −X.
            light_node(2, [1.0, 2.0, 0.5], [0.0, s, 0.0, s]),
        ];
        let lights = r#"
            {"type": "directional", "color": [1, 0.9, 0.8], "intensity": 2.5},
            {"type": "spot", "intensity": 12, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
            {"type": "spot", "color": [0.5, 0.5, 1], "intensity": 0.5, "spot": {"outerConeAngle": 0.7}}"#;
        let json = gltf_with_lights(&nodes, lights);
        let scene = load_gltf_scene_bytes(Path::new("three.gltf"), json.as_bytes())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene.lights.len(), 3);
        let [sun, a, b] = &scene.lights[..] else {
            unreachable!()
        };
        let LightKind::Directional { direction } = sun.kind else {
            panic!("light 0: expected a directional light, got {:?}", sun.kind);
        };
        assert!(close(direction, Vec3::NEG_Y), "{direction}");
        assert_eq!(
            (sun.intensity, sun.position),
            (2.5, Vec3::ZERO),
            "1 lx = 1 W/m²"
        );
        assert_eq!(sun.color, Vec3::new(1.0, 0.9, 0.8));
        for (l, position, axis, intensity, inner, outer) in [
            (
                a,
                Vec3::new(0.0, 3.0, 0.0),
                Vec3::NEG_Z,
                12.0,
                0.2f32,
                0.5f32,
            ),
            (b, Vec3::new(1.0, 2.0, 0.5), Vec3::NEG_X, 0.5, 0.0, 0.7),
        ] {
            let LightKind::Spot {
                direction,
                inner_deg,
                outer_deg,
            } = l.kind
            else {
                panic!("expected a spot light, got {:?}", l.kind);
            };
            assert!(close(l.position, position), "{}", l.position);
            assert!(close(direction, axis), "{direction} vs {axis}");
            assert_eq!(l.intensity, intensity, "1 cd = 1 W/sr");
            assert!((outer_deg - outer.to_degrees()).abs() < 1e-4, "{outer_deg}");
            // A zero inner angle becomes the smallest the renderer takes.
            assert!(
                (inner_deg - inner.to_degrees().max(0.01)).abs() < 1e-4,
                "{inner_deg}"
            );
        }
        assert_eq!(b.color, Vec3::new(0.5, 0.5, 1.0));
    }

    /// Every node that places a light is one instance: `MAX_LIGHTS` of them load, one
    /// more is refused naming the file, the extension, the lights and the count.
    #[test]
    fn more_light_instances_than_the_maximum_are_refused() {
        let lights = r#"{"type": "point", "intensity": 1, "name": "lamp"}"#;
        let nodes = |n: usize| -> Vec<String> {
            (0..n)
                .map(|k| light_node(0, [k as f32, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]))
                .collect()
        };
        let json = gltf_with_lights(&nodes(MAX_LIGHTS), lights);
        let scene = load_gltf_scene_bytes(Path::new("eight.gltf"), json.as_bytes())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene.lights.len(), MAX_LIGHTS);
        for (k, l) in scene.lights.iter().enumerate() {
            assert_eq!(l.kind, LightKind::Point);
            assert!(close(l.position, Vec3::new(k as f32, 1.0, 0.0)), "{k}");
        }
        let json = gltf_with_lights(&nodes(MAX_LIGHTS + 1), lights);
        let e = load_gltf_scene_bytes(Path::new("nine.gltf"), json.as_bytes())
            .expect_err("nine lights");
        assert!(matches!(e, SceneError::Invalid { .. }), "{e:?}");
        let text = e.to_string();
        for part in [
            "nine.gltf",
            "KHR_lights_punctual (lamp, ",
            "the scene has 9 lights, but at most 8 are supported; remove 1",
        ] {
            assert!(text.contains(part), "{text:?} lacks {part:?}");
        }
    }
}
