//! glTF 2.0 (`.gltf` with embedded or external buffers, `.glb`) through the `gltf` crate.
//!
//! What is read (the mapping is documented in docs/scene-format.md):
//! * every triangle primitive of every mesh reachable from the default scene (or the
//!   first scene; or every root node when the file has no scene), with the node
//!   hierarchy's transforms baked into positions and normals (inverse transpose); a
//!   mirroring transform (negative determinant) reverses the winding;
//! * indexed or non-indexed primitives; `NORMAL` where given, otherwise area-weighted
//!   per-vertex normals (the OBJ loader's `fix_normals`); `TEXCOORD_0`;
//! * `baseColorFactor` (linear RGB, alpha ignored) and `baseColorTexture` (sRGB);
//! * the first perspective camera, and every `KHR_lights_punctual` light (spot, point,
//!   directional) placed on a node (a whole-scene load takes up to `MAX_LIGHTS`).
//!
//! Unsupported features (skins, morph targets, primitive modes other than triangles,
//! sparse accessors, orthographic cameras, …) are skipped with one
//! warning per kind. A file the JSON schema rejects is an error naming the JSON pointer
//! (`/materials/1/emissiveFactor/0`); an `emissiveFactor` that is not three numbers in
//! [0, 1] (as obj2gltf writes for some MTL files) is ignored with a warning instead, as
//! the renderer does not use emission.

use super::obj::{fix_normals, DEFAULT_ALBEDO, DEFAULT_MATERIAL_NAME};
use super::{LightKind, LoadedModel, Material, SceneError, Submesh, Texture, Vertex};
use glam::{DMat3, DMat4, Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Deepest node hierarchy followed (the traversal recurses; cycles and shared nodes are
/// caught by `Loader::visited`, this bounds the stack for an absurdly deep chain).
const MAX_NODE_DEPTH: usize = 256;

/// A perspective camera found in the file, in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfCamera {
    pub eye: Vec3,
    /// A point one unit along the view direction (−Z of the camera node).
    pub target: Vec3,
    pub up: Vec3,
    pub fov_y_deg: f32,
    pub near: f32,
    /// `None`: an infinite projection in the file; the loader picks a far plane.
    pub far: Option<f32>,
}

/// A light found in the file, in world space (see docs/scene-format.md for the mapping).
#[derive(Clone, Debug, PartialEq)]
pub struct GltfLight {
    pub light: super::Light,
    /// The glTF light's name or `#index`, for messages.
    pub name: String,
}

/// Everything a glTF file contributes to a scene.
#[derive(Clone, Debug, Default)]
pub struct GltfFile {
    pub model: LoadedModel,
    /// The first perspective camera in traversal order.
    pub camera: Option<GltfCamera>,
    /// Every light instance (spot, point, directional: one per node that places a
    /// light), in traversal order.
    pub lights: Vec<GltfLight>,
}

/// Loads a `.gltf` or `.glb` file; external buffers and images are resolved against its
/// directory.
pub fn load_gltf(path: &Path) -> Result<GltfFile, SceneError> {
    let bytes = super::read_model_file(path)?;
    load_gltf_bytes(path, &bytes)
}

/// Counts each kind of skipped feature, warned about once at the end.
#[derive(Default)]
struct Skipped(BTreeMap<String, usize>);

impl Skipped {
    fn add(&mut self, what: impl Into<String>) {
        *self.0.entry(what.into()).or_default() += 1;
    }
    fn warn(&self, path: &Path) {
        for (what, n) in &self.0 {
            log::warn!("{}: {what} ({n}×), skipped", path.display());
        }
    }
}

/// `load_gltf` on the contents `bytes` of a file at `path` (external buffers and images
/// are read relative to `path`'s directory).
pub fn load_gltf_bytes(path: &Path, bytes: &[u8]) -> Result<GltfFile, SceneError> {
    let err = |message: String| SceneError::Model {
        path: path.to_owned(),
        message,
    };
    let (json_bytes, blob): (Vec<u8>, Option<Vec<u8>>) = if bytes.starts_with(b"glTF") {
        let glb = gltf::binary::Glb::from_slice(bytes)
            .map_err(|e| err(format!("not a valid binary glTF (.glb): {e}")))?;
        (glb.json.into_owned(), glb.bin.map(|b| b.into_owned()))
    } else {
        (bytes.to_vec(), None)
    };
    let mut value: serde_json::Value = serde_json::from_slice(&json_bytes)
        .map_err(|e| err(format!("the glTF JSON is not valid JSON: {e}")))?;
    sanitize_emissive(path, &mut value);
    let root: gltf::json::Root = serde_path_to_error::deserialize(&value).map_err(|e| {
        err(format!(
            "{}: {} (glTF schema)",
            json_pointer(&e.path().to_string()),
            e.inner()
        ))
    })?;
    // gltf-json's validation indexes `accessors` with a primitive's POSITION before it
    // checks indices (a panic for an index out of range, found by the `gltf` fuzz
    // target): check those first.
    for (mi, m) in root.meshes.iter().enumerate() {
        for (pi, p) in m.primitives.iter().enumerate() {
            let pos = gltf::json::validation::Checked::Valid(gltf::Semantic::Positions);
            if let Some(a) = p.attributes.get(&pos) {
                if a.value() >= root.accessors.len() {
                    return Err(err(format!(
                        "/meshes/{mi}/primitives/{pi}/attributes/POSITION: accessor {} does not \
                         exist (the file has {})",
                        a.value(),
                        root.accessors.len()
                    )));
                }
            }
        }
    }
    let document = gltf::Document::from_json(root).map_err(|e| match e {
        gltf::Error::Validation(list) => {
            let items: Vec<String> = list
                .iter()
                .take(5)
                .map(|(p, e)| format!("{}: {e}", json_pointer(p.as_str())))
                .collect();
            err(format!("invalid glTF: {}", items.join("; ")))
        }
        other => err(format!("invalid glTF: {other}")),
    })?;
    for ext in document.extensions_required() {
        if ext != "KHR_lights_punctual" {
            return Err(err(format!(
                "requires the unsupported extension {ext} (extensionsRequired)"
            )));
        }
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = gltf::import_buffers(&document, Some(base), blob)
        .map_err(|e| err(format!("cannot load its buffers: {e}")))?;

    let mut out = GltfFile::default();
    let mut skipped = Skipped::default();
    for ext in document.extensions_used() {
        if ext != "KHR_lights_punctual" {
            skipped.add(format!("extension {ext}"));
        }
    }
    if document.animations().next().is_some() {
        skipped.add("animations");
    }
    let mut loader = Loader {
        path,
        base,
        buffers: &buffers,
        out: &mut out,
        skipped: &mut skipped,
        materials: HashMap::new(),
        textures: HashMap::new(),
        visited: vec![false; document.nodes().len()],
    };
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next());
    match scene {
        Some(s) => {
            for node in s.nodes() {
                loader.node(&node, DMat4::IDENTITY, 0)?;
            }
        }
        None => {
            // No scene: every node that is nobody's child is a root.
            let mut is_child = vec![false; document.nodes().len()];
            for n in document.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            for n in document.nodes().filter(|n| !is_child[n.index()]) {
                loader.node(&n, DMat4::IDENTITY, 0)?;
            }
        }
    }
    skipped.warn(path);
    if out.model.indices.is_empty() {
        return Err(err(
            "no triangles (no mesh with a triangle primitive in the scene)".to_owned(),
        ));
    }
    Ok(out)
}

/// `materials[1].emissiveFactor` (the `gltf` crate's path syntax) or serde's
/// `materials[1].emissiveFactor[0]` → the JSON pointer `/materials/1/emissiveFactor/0`.
fn json_pointer(path: &str) -> String {
    let mut s = String::from("/");
    for c in path.chars() {
        match c {
            '.' | '[' => s.push('/'),
            ']' | '"' => {}
            c => s.push(c),
        }
    }
    s = s.replace("//", "/");
    if s.len() > 1 && s.ends_with('/') {
        s.pop();
    }
    s
}

/// Drops every `emissiveFactor` that is not three numbers in [0, 1] (warning with its
/// JSON pointer): emission is not rendered, and obj2gltf writes MTL `Ke` values there.
fn sanitize_emissive(path: &Path, value: &mut serde_json::Value) {
    let Some(materials) = value.get_mut("materials").and_then(|m| m.as_array_mut()) else {
        return;
    };
    for (i, m) in materials.iter_mut().enumerate() {
        let Some(obj) = m.as_object_mut() else {
            continue;
        };
        let Some(e) = obj.get("emissiveFactor") else {
            continue;
        };
        let ok = e.as_array().is_some_and(|a| {
            a.len() == 3
                && a.iter()
                    .all(|x| x.as_f64().is_some_and(|x| (0.0..=1.0).contains(&x)))
        });
        if !ok {
            log::warn!(
                "{}: /materials/{i}/emissiveFactor = {e} is not three numbers in [0, 1]; \
                 ignored (emission is not rendered)",
                path.display()
            );
            obj.remove("emissiveFactor");
        }
    }
}

struct Loader<'a> {
    path: &'a Path,
    base: &'a Path,
    buffers: &'a [gltf::buffer::Data],
    out: &'a mut GltfFile,
    skipped: &'a mut Skipped,
    /// glTF material index (None = default material) → index into `out.model.materials`.
    materials: HashMap<Option<usize>, usize>,
    /// glTF texture index → index into `out.model.textures` (None: could not be loaded).
    textures: HashMap<usize, Option<usize>>,
    /// Nodes already drawn: glTF allows one parent per node, and a file that shares a
    /// node (or makes a cycle) would otherwise be traversed exponentially often.
    visited: Vec<bool>,
}

/// The element size in bytes of an accessor's (type, component) pair.
fn element_size(a: &gltf::Accessor) -> usize {
    a.dimensions().multiplicity() * a.data_type().size()
}

impl Loader<'_> {
    fn err(&self, message: String) -> SceneError {
        SceneError::Model {
            path: self.path.to_owned(),
            message,
        }
    }

    fn node(&mut self, node: &gltf::Node, parent: DMat4, depth: usize) -> Result<(), SceneError> {
        if depth > MAX_NODE_DEPTH {
            return Err(self.err(format!(
                "/nodes/{}: the node hierarchy is deeper than {MAX_NODE_DEPTH} levels",
                node.index()
            )));
        }
        if std::mem::replace(&mut self.visited[node.index()], true) {
            return Err(self.err(format!(
                "/nodes/{}: reached twice in the scene (a node may have only one parent, \
                 and a scene may list a root once)",
                node.index()
            )));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix()).as_dmat4();
        let world = parent * local;
        if !world.is_finite() {
            return Err(self.err(format!(
                "/nodes/{}: the transform is not finite",
                node.index()
            )));
        }
        if node.skin().is_some() {
            self.skipped
                .add("skins (the mesh is drawn in its bind pose)");
        }
        if let Some(mesh) = node.mesh() {
            if mesh.weights().is_some() || node.weights().is_some() {
                self.skipped.add("morph target weights");
            }
            for prim in mesh.primitives() {
                self.primitive(&mesh, &prim, world)?;
            }
        }
        if let Some(cam) = node.camera() {
            self.camera(&cam, world);
        }
        if let Some(light) = node.light() {
            self.light(&light, world)?;
        }
        for child in node.children() {
            self.node(&child, world, depth + 1)?;
        }
        Ok(())
    }

    fn camera(&mut self, cam: &gltf::Camera, world: DMat4) {
        let gltf::camera::Projection::Perspective(p) = cam.projection() else {
            self.skipped.add("orthographic cameras");
            return;
        };
        if self.out.camera.is_some() {
            self.skipped.add("cameras after the first");
            return;
        }
        let eye = world.transform_point3(glam::DVec3::ZERO);
        let fwd = world
            .transform_vector3(glam::DVec3::NEG_Z)
            .normalize_or_zero();
        let up = world.transform_vector3(glam::DVec3::Y).normalize_or_zero();
        self.out.camera = Some(GltfCamera {
            eye: eye.as_vec3(),
            target: (eye + fwd).as_vec3(),
            up: up.as_vec3(),
            fov_y_deg: p.yfov().to_degrees(),
            near: p.znear(),
            far: p.zfar(),
        });
    }

    fn light(
        &mut self,
        l: &gltf::khr_lights_punctual::Light,
        world: DMat4,
    ) -> Result<(), SceneError> {
        use gltf::khr_lights_punctual::Kind;
        let position = world.transform_point3(glam::DVec3::ZERO).as_vec3();
        if let Err(why) = super::check_position(position) {
            return Err(self.err(format!(
                "/extensions/KHR_lights_punctual/lights/{}: position {why}",
                l.index()
            )));
        }
        let kind = match l.kind() {
            Kind::Directional => {
                // The light shines along the node's -z, like a spot light.
                let direction = world
                    .transform_vector3(glam::DVec3::NEG_Z)
                    .try_normalize()
                    .ok_or_else(|| {
                        self.err(format!(
                            "/extensions/KHR_lights_punctual/lights/{}: the directional light's \
                             node transform has no direction (zero scale)",
                            l.index()
                        ))
                    })?
                    .as_vec3();
                LightKind::Directional { direction }
            }
            Kind::Point => LightKind::Point,
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let direction = world
                    .transform_vector3(glam::DVec3::NEG_Z)
                    .try_normalize()
                    .ok_or_else(|| {
                        self.err(format!(
                            "/extensions/KHR_lights_punctual/lights/{}: the spot light's node \
                             transform has no direction (zero scale)",
                            l.index()
                        ))
                    })?
                    .as_vec3();
                // glTF cone angles are half-angles from the axis in radians, 0 <= inner <
                // outer <= π/2; the renderer needs 0 < inner <= outer <= 90° (a zero inner
                // angle becomes 0.01°, or the outer angle when that is smaller).
                let outer = outer_cone_angle.to_degrees().clamp(0.01, 90.0);
                let inner = inner_cone_angle.to_degrees().clamp(0.01, outer);
                if !(outer.is_finite() && inner.is_finite()) {
                    return Err(self.err(format!(
                        "/extensions/KHR_lights_punctual/lights/{}/spot: cone angles must be finite",
                        l.index()
                    )));
                }
                LightKind::Spot {
                    direction,
                    inner_deg: inner,
                    outer_deg: outer,
                }
            }
        };
        if l.range().is_some() {
            self.skipped.add("light ranges (lights reach everything)");
        }
        let intensity = l.intensity();
        let color = Vec3::from(l.color());
        if !(intensity.is_finite()
            && intensity >= 0.0
            && color.is_finite()
            && color.min_element() >= 0.0)
        {
            return Err(self.err(format!(
                "/extensions/KHR_lights_punctual/lights/{}: intensity and color must be finite and >= 0",
                l.index()
            )));
        }
        self.out.lights.push(GltfLight {
            light: super::Light {
                // A directional light has no position (unused; zero like the TOML's).
                position: if matches!(kind, LightKind::Directional { .. }) {
                    Vec3::ZERO
                } else {
                    position
                },
                kind,
                // 1 cd (lm/sr) ↦ 1 W/sr, and for a directional light 1 lx (lm/m²) ↦
                // 1 W/m²: see docs/scene-format.md.
                intensity,
                color,
            },
            name: l
                .name()
                .map(str::to_owned)
                .unwrap_or_else(|| format!("#{}", l.index())),
        });
        Ok(())
    }

    /// Checks the bytes an accessor covers against its view and buffer (the `gltf`
    /// crate's readers assume a consistent file): `Ok(true)` usable, `Ok(false)` an
    /// unsupported kind (counted in `skipped`), `Err` inconsistent (names the accessor).
    fn check_accessor(&mut self, a: &gltf::Accessor, what: &str) -> Result<bool, SceneError> {
        if a.sparse().is_some() {
            self.skipped.add("sparse accessors");
            return Ok(false);
        }
        let Some(view) = a.view() else {
            self.skipped
                .add(format!("{what} accessors without a buffer view"));
            return Ok(false);
        };
        let size = element_size(a);
        let stride = view.stride().unwrap_or(size);
        let data = &self.buffers[view.buffer().index()].0;
        let view_end = view.offset().checked_add(view.length());
        let acc_end = (a.count().max(1) - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(size))
            .and_then(|x| x.checked_add(a.offset()));
        match (view_end, acc_end) {
            (Some(ve), Some(ae)) if stride >= size && ve <= data.len() && ae <= view.length() => {
                Ok(true)
            }
            _ => Err(self.err(format!(
                "/accessors/{}: the {what} accessor (count {}, offset {}, stride {stride}) reaches \
                 outside buffer view {} (offset {}, length {}) or buffer {} ({} bytes)",
                a.index(),
                a.count(),
                a.offset(),
                view.index(),
                view.offset(),
                view.length(),
                view.buffer().index(),
                data.len()
            ))),
        }
    }

    fn primitive(
        &mut self,
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
        world: DMat4,
    ) -> Result<(), SceneError> {
        if prim.mode() != Mode::Triangles {
            self.skipped
                .add(format!("primitives of mode {:?}", prim.mode()));
            return Ok(());
        }
        if prim.morph_targets().next().is_some() {
            self.skipped.add("morph targets (the base shape is drawn)");
        }
        let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
            self.skipped.add("primitives without POSITION");
            return Ok(());
        };
        if pos_acc.dimensions() != Dimensions::Vec3 || pos_acc.data_type() != DataType::F32 {
            self.skipped
                .add("POSITION accessors that are not float VEC3");
            return Ok(());
        }
        if !self.check_accessor(&pos_acc, "POSITION")? {
            return Ok(());
        }
        let normals_ok = match prim.get(&gltf::Semantic::Normals) {
            None => false,
            Some(n) => {
                let ok = n.dimensions() == Dimensions::Vec3
                    && n.data_type() == DataType::F32
                    && n.count() == pos_acc.count()
                    && self.check_accessor(&n, "NORMAL")?;
                if !ok {
                    self.skipped
                        .add("unusable NORMAL accessors (normals are computed)");
                }
                ok
            }
        };
        let uv_ok = match prim.get(&gltf::Semantic::TexCoords(0)) {
            None => false,
            Some(t) => {
                let ok = t.dimensions() == Dimensions::Vec2
                    && t.count() == pos_acc.count()
                    && (t.data_type() == DataType::F32 || t.normalized())
                    && matches!(t.data_type(), DataType::F32 | DataType::U8 | DataType::U16)
                    && self.check_accessor(&t, "TEXCOORD_0")?;
                if !ok {
                    self.skipped.add("unusable TEXCOORD_0 accessors");
                }
                ok
            }
        };
        if let Some(ind) = prim.indices() {
            let ok = ind.dimensions() == Dimensions::Scalar
                && matches!(
                    ind.data_type(),
                    DataType::U8 | DataType::U16 | DataType::U32
                );
            if !ok {
                return Err(self.err(format!(
                    "/accessors/{}: indices must be unsigned integer scalars",
                    ind.index()
                )));
            }
            if !self.check_accessor(&ind, "index")? {
                return Ok(());
            }
        }

        let buffers = self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let Some(positions) = reader.read_positions() else {
            self.skipped.add("unreadable POSITION accessors");
            return Ok(());
        };
        let positions: Vec<[f32; 3]> = positions.collect();
        let n = positions.len();
        let normals: Option<Vec<[f32; 3]>> = if normals_ok {
            reader.read_normals().map(|r| r.collect())
        } else {
            None
        };
        let uvs: Option<Vec<[f32; 2]>> = if uv_ok {
            reader.read_tex_coords(0).map(|r| r.into_f32().collect())
        } else {
            None
        };
        let indices: Vec<u32> = match reader.read_indices() {
            Some(r) => r.into_u32().collect(),
            None if prim.indices().is_some() => {
                self.skipped.add("unreadable index accessors");
                return Ok(());
            }
            None => (0..n as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
            let acc = prim.indices().map(|a| a.index()).unwrap_or(0);
            return Err(self.err(format!(
                "/accessors/{acc}: index {bad} is out of range (the primitive has {n} vertices)"
            )));
        }
        let tri_len = indices.len() / 3 * 3;
        if tri_len == 0 {
            return Ok(());
        }
        let model = &mut self.out.model;
        let base = model.vertices.len();
        if base + n > u32::MAX as usize || model.indices.len() + tri_len > u32::MAX as usize {
            return Err(self.err("too many vertices or indices (more than 2^32)".to_owned()));
        }
        let normal_m = DMat3::from_mat4(world).inverse().transpose();
        let mirrored = DMat3::from_mat4(world).determinant() < 0.0;
        for i in 0..n {
            let p = world
                .transform_point3(Vec3::from(positions[i]).as_dvec3())
                .as_vec3();
            if let Err(why) = super::check_position(p) {
                return Err(self.err(format!(
                    "mesh {} ({}): vertex {i}: {why}",
                    mesh.index(),
                    mesh.name().unwrap_or("unnamed")
                )));
            }
            let normal = normals
                .as_ref()
                .and_then(|v| super::obj::unit(normal_m * Vec3::from(v[i]).as_dvec3()))
                .map(|n| n.to_array())
                .unwrap_or([0.0; 3]);
            model.vertices.push(Vertex {
                pos: p.into(),
                normal,
                uv: uvs.as_ref().map(|u| u[i]).unwrap_or([0.0; 2]),
            });
        }
        let mut local: Vec<u32> = indices[..tri_len].to_vec();
        if mirrored {
            for t in local.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }
        fix_normals(&mut model.vertices[base..], &local, normals.is_none());
        let first_index = model.indices.len();
        model.indices.extend(local.iter().map(|&i| i + base as u32));
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for v in &model.vertices[base..] {
            lo = lo.min(Vec3::from(v.pos));
            hi = hi.max(Vec3::from(v.pos));
        }
        let material = self.material(prim.material());
        self.out.model.submeshes.push(Submesh {
            name: mesh
                .name()
                .map(str::to_owned)
                .unwrap_or_else(|| format!("mesh{}", mesh.index())),
            first_index: first_index as u32,
            index_count: tri_len as u32,
            material,
            bounds_min: lo,
            bounds_max: hi,
        });
        Ok(())
    }

    fn material(&mut self, m: gltf::Material) -> usize {
        if let Some(&i) = self.materials.get(&m.index()) {
            return i;
        }
        let mat = match m.index() {
            None => Material {
                name: DEFAULT_MATERIAL_NAME.to_owned(),
                albedo: DEFAULT_ALBEDO,
                texture: None,
            },
            Some(idx) => {
                let pbr = m.pbr_metallic_roughness();
                let f = pbr.base_color_factor();
                let albedo = Vec3::new(f[0], f[1], f[2]).map(|x| {
                    if x.is_nan() {
                        0.8
                    } else {
                        x.clamp(0.0, 1.0)
                    }
                });
                let texture = pbr.base_color_texture().and_then(|info| {
                    if info.tex_coord() != 0 {
                        self.skipped
                            .add("base colour textures on TEXCOORD_1 or later");
                        return None;
                    }
                    self.texture(&info.texture())
                });
                if m.normal_texture().is_some()
                    || m.occlusion_texture().is_some()
                    || m.emissive_texture().is_some()
                {
                    self.skipped.add("normal, occlusion and emissive textures");
                }
                Material {
                    name: m
                        .name()
                        .map(str::to_owned)
                        .unwrap_or_else(|| format!("material{idx}")),
                    albedo,
                    texture,
                }
            }
        };
        self.out.model.materials.push(mat);
        let i = self.out.model.materials.len() - 1;
        self.materials.insert(m.index(), i);
        i
    }

    fn texture(&mut self, t: &gltf::Texture) -> Option<usize> {
        if let Some(&r) = self.textures.get(&t.index()) {
            return r;
        }
        let image = t.source();
        let src = format!("{}#image{}", self.path.display(), image.index());
        let loaded = self.decode(&image).map_err(|e| {
            log::warn!(
                "{}: /images/{}: cannot load the texture ({e}); using the base colour factor alone",
                self.path.display(),
                image.index()
            )
        });
        let r = loaded.ok().map(|(width, height, rgba8)| {
            self.out.model.textures.push(Texture {
                path: PathBuf::from(src),
                width,
                height,
                rgba8,
            });
            self.out.model.textures.len() - 1
        });
        self.textures.insert(t.index(), r);
        r
    }

    /// Decodes an image (a buffer view or a URI) to RGBA8.
    fn decode(&self, image: &gltf::Image) -> Result<(u32, u32, Vec<u8>), String> {
        if let gltf::image::Source::View { view, .. } = image.source() {
            // Bounds-check before `gltf` slices the buffer.
            let len = self.buffers[view.buffer().index()].0.len();
            if view
                .offset()
                .checked_add(view.length())
                .is_none_or(|e| e > len)
            {
                return Err("its buffer view is outside the buffer".to_owned());
            }
        }
        let data = gltf::image::Data::from_source(image.source(), Some(self.base), self.buffers)
            .map_err(|e| e.to_string())?;
        use gltf::image::Format;
        let (w, h) = (data.width, data.height);
        let px = (w as usize) * (h as usize);
        let rgba: Vec<u8> = match data.format {
            Format::R8G8B8A8 => data.pixels,
            Format::R8G8B8 => data
                .pixels
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect(),
            Format::R8 => data.pixels.iter().flat_map(|&g| [g, g, g, 255]).collect(),
            Format::R8G8 => data
                .pixels
                .chunks_exact(2)
                .flat_map(|p| [p[0], p[0], p[0], p[1]])
                .collect(),
            other => return Err(format!("unsupported pixel format {other:?}")),
        };
        if w == 0 || h == 0 || rgba.len() != 4 * px {
            return Err("the image is empty or truncated".to_owned());
        }
        Ok((w, h, rgba))
    }
}
