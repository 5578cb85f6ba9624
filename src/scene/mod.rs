//! Scene description: geometry (triangles with per-vertex normals and UVs), materials,
//! the camera and the lights (1 to `MAX_LIGHTS`). Loaded from a TOML scene file that references OBJ/MTL or
//! glTF models, from a glTF or OBJ file alone, or built in (`Scene::default_scene`, needs
//! no file). `load` (src/scene/resolve.rs) turns a `--scene` argument into a scene.
//! The file format is documented in docs/scene-format.md.
//!
//! Everything here is plain CPU data; the Vulkan side uploads it.

use glam::Vec3;
use std::path::PathBuf;

pub mod default;
mod gltf;
mod keyframes;
mod mtl;
mod obj;
mod obj_scan;
mod resolve;
mod toml_fields;
mod toml_file;
mod toml_keyframes;

pub use self::gltf::{load_gltf, load_gltf_bytes, GltfCamera, GltfFile, GltfLight};
pub use keyframes::{CameraKey, Keyframes, LightKey};
pub use mtl::parse_mtl_bytes;
pub use obj::{load_obj_bytes, LoadedModel};
pub use resolve::{
    auto_camera, auto_light, load, load_gltf_scene, load_gltf_scene_bytes, load_obj_scene,
    scene_path, shipped_names, LoadedScene, SCENE_EXTENSIONS,
};
pub use toml_file::{load_scene_file, load_scene_str};

/// The most lights a scene may have: a TOML file or glTF file with more is refused on
/// load. The renderer's light table holds this many.
pub const MAX_LIGHTS: usize = 8;

/// Largest distance from the origin of any position in a scene (1e18; squared lengths of
/// vectors up to twice this are still finite in `f32`).
pub const MAX_COORDINATE: f32 = 1e18;

/// `Err(message)` unless `p` is finite and at most `MAX_COORDINATE` from the origin.
pub(crate) fn check_position(p: Vec3) -> Result<(), String> {
    // In f64: the f32 length of a finite vector can overflow.
    if p.is_finite() && p.as_dvec3().length() <= MAX_COORDINATE as f64 {
        Ok(())
    } else {
        // Debug: large and small numbers in exponent notation.
        Err(format!(
            "{:?} is too far from the origin (at most {MAX_COORDINATE:e} allowed)",
            p.to_array()
        ))
    }
}

/// What a scene file asks of the image: the display image's exposure and tone mapping
/// (`[display]` in TOML; `None`: not set, exposure 1, no tone mapping) and render
/// settings (`[settings]`, keys of `settings::vocabulary`); the command line overrides
/// both.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Display {
    pub exposure: Option<f32>,
    pub tonemap: Option<crate::settings::Tonemap>,
    pub settings: Vec<(
        &'static crate::settings::vocabulary::Setting,
        crate::settings::vocabulary::Value,
    )>,
}

/// One vertex as uploaded to the GPU (location 0 = pos, 1 = normal, 2 = uv).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub pos: [f32; 3],
    pub normal: [f32; 3],
    /// Texture coordinate with (0, 0) at the top-left texel of the image (first row in
    /// `Texture::rgba8`); OBJ `vt` coordinates (origin bottom-left) are flipped on load.
    pub uv: [f32; 2],
}

/// RGBA8 texture, sRGB-encoded as stored in the file.
#[derive(Clone, Debug)]
pub struct Texture {
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// Linear diffuse reflectance (MTL `Kd`, or the scene file's albedo override).
    pub albedo: Vec3,
    /// Index into `Scene::textures` (MTL `map_Kd`), multiplied with `albedo`.
    pub texture: Option<usize>,
}

/// A run of indices drawn with one material.
#[derive(Clone, Debug)]
pub struct Submesh {
    pub name: String,
    pub first_index: u32,
    pub index_count: u32,
    pub material: usize,
    pub bounds_min: Vec3,
    pub bounds_max: Vec3,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_y_deg: f32,
    pub near: f32,
    pub far: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// Spot light: full intensity inside `inner_deg` (half-angle), linear falloff to zero
    /// at `outer_deg` (half-angle), both in (0, 90].
    Spot {
        direction: Vec3,
        inner_deg: f32,
        outer_deg: f32,
    },
    /// Point light: the same radiant intensity in every direction (omnidirectional; shadow
    /// map and RSM are cube maps, six 90° faces).
    Point,
    /// Directional light (a sun): parallel rays travelling along `direction` (unit), with
    /// `Light::intensity` the irradiance in W/m² on a surface facing them; `position` is
    /// unused. Shadow map and RSM are one orthographic layer fitted to the view
    /// (`renderer::directional_view_proj`).
    Directional { direction: Vec3 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Spot and point lights; unused (zero) for a directional light.
    pub position: Vec3,
    pub kind: LightKind,
    /// Radiant intensity in W/sr (times `color`): along the axis for a spot light, in
    /// every direction for a point light. A directional light: irradiance in W/m² on a
    /// surface facing it.
    pub intensity: f32,
    pub color: Vec3,
}

impl Light {
    pub fn is_directional(&self) -> bool {
        matches!(self.kind, LightKind::Directional { .. })
    }

    /// The axis of a spot light or the travel direction of a directional light (both
    /// turn with the window's light keys and the motion paths); None for a point light.
    pub fn direction_mut(&mut self) -> Option<&mut Vec3> {
        match &mut self.kind {
            LightKind::Spot { direction, .. } | LightKind::Directional { direction } => {
                Some(direction)
            }
            LightKind::Point => None,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    pub submeshes: Vec<Submesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub camera: Camera,
    /// Every light, in file order (a loaded scene has 1 to `MAX_LIGHTS`); the renderer
    /// sums their direct light.
    pub lights: Vec<Light>,
    /// The camera's and the first light's keyframes (`[[path.camera]]`, `[[path.light]]`
    /// in a TOML file), played by `--path keys`; none by default.
    pub keyframes: Keyframes,
}

/// Every way loading a scene can fail. Messages name the file (and line / field).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    // The I/O error is part of the message, not a `source()`: `anyhow`'s `{:#}` would
    // print it twice otherwise.
    #[error("cannot read scene file {path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("scene file {path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("scene file {path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
    #[error("model {path}: {message}")]
    Model { path: PathBuf, message: String },
}

/// The bytes of a model file (OBJ, glTF); the error names it.
pub(crate) fn read_model_file(path: &std::path::Path) -> Result<Vec<u8>, SceneError> {
    std::fs::read(path).map_err(|e| SceneError::Model {
        path: path.to_owned(),
        message: format!("cannot read file: {e}"),
    })
}

impl Scene {
    /// A scene with `camera`, no geometry and no light (for building scenes in code).
    pub fn empty(camera: Camera) -> Scene {
        Scene {
            name: "scene".into(),
            vertices: Vec::new(),
            indices: Vec::new(),
            submeshes: Vec::new(),
            materials: Vec::new(),
            textures: Vec::new(),
            camera,
            lights: Vec::new(),
            keyframes: Keyframes::default(),
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Axis-aligned bounds of all geometry.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for v in &self.vertices {
            let p = Vec3::from(v.pos);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo, hi)
    }

    /// The built-in Cornell-style "three colour walls" room with two boxes and a spot light.
    pub fn default_scene() -> Scene {
        default::build()
    }

    /// The same scene uniformly scaled about the origin by `s`: geometry, camera (eye,
    /// target, near, far), the lights' positions and the keyframes' positions. The
    /// intensity of every spot and point light is scaled by `s²` so the irradiance at
    /// corresponding points is unchanged.
    pub fn scaled(&self, s: f32) -> Scene {
        let mut out = self.clone();
        for v in &mut out.vertices {
            v.pos = (Vec3::from(v.pos) * s).into();
        }
        for m in &mut out.submeshes {
            m.bounds_min *= s;
            m.bounds_max *= s;
        }
        out.camera.eye *= s;
        out.camera.target *= s;
        out.camera.near *= s;
        out.camera.far *= s;
        for l in &mut out.lights {
            l.position *= s;
            // A directional light's irradiance does not fall off with distance.
            if !l.is_directional() {
                l.intensity *= s * s;
            }
        }
        out.keyframes = self.keyframes.scaled(s);
        out
    }
}
