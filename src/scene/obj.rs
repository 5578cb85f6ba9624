//! Wavefront OBJ + MTL loading (through `tobj`), with a strict pre-scan of the OBJ text
//! so that malformed files are rejected with a message naming the line, and so that
//! nothing `tobj` would choke on (or panic on) ever reaches it.
//!
//! * Faces are triangulated as fans; one submesh per `tobj` model (object / group /
//!   material run).
//! * MTL: `Kd` (linear albedo) and `map_Kd` (RGBA8 texture). A missing or malformed MTL
//!   file, or a missing / unreadable / unsupported texture, is a warning, not an error:
//!   the default material (albedo 0.8 grey) or no texture is used instead.
//! * Normals: taken from the file where present and usable, otherwise area-weighted
//!   per-vertex normals are computed; every normal is finite and unit length.
//! * Texture coordinates: OBJ `vt` has its origin at the bottom left; `Vertex::uv` has it
//!   at the top left, so v is flipped (`uv = (u, 1 - v)`).

use super::mtl::{MtlLoader, TextureCache};
use super::obj_scan::{decode_text, prescan};
use super::{Material, SceneError, Submesh, Texture, Vertex};
use glam::{DVec3, Vec3};
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Albedo of the material used where the OBJ names no (or an unknown) material, or the
/// MTL gives no `Kd` for an untextured material.
pub(crate) const DEFAULT_ALBEDO: Vec3 = Vec3::splat(0.8);

/// Name of the fallback material.
pub(crate) const DEFAULT_MATERIAL_NAME: &str = "default";

/// One OBJ file's geometry and materials, in the same layout as `Scene`: `indices` index
/// `vertices`, `Submesh::first_index` indexes `indices`, `Submesh::material` indexes
/// `materials` and `Material::texture` indexes `textures` (all local to this model).
#[derive(Clone, Debug, Default)]
pub struct LoadedModel {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    pub submeshes: Vec<Submesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
}

/// Loads an OBJ file (and the MTL files and `map_Kd` textures it references).
///
/// Errors (`SceneError::Model` with `path`): unreadable file, binary / non-UTF-8 data,
/// no triangles, a face with fewer than 3 vertices, an index that is 0, out of range or
/// (relative) before the first element, a malformed or non-finite vertex coordinate.
/// Messages name the offending line.
pub(crate) fn load_obj(path: &Path) -> Result<LoadedModel, SceneError> {
    let bytes = super::read_model_file(path)?;
    load_obj_bytes(path, &bytes)
}

/// `load_obj` on the contents `bytes` of an OBJ file at `path`: `path` names the file in
/// messages, and its directory is where `mtllib` files are looked up (they, and their
/// textures, are still read from disk).
pub fn load_obj_bytes(path: &Path, bytes: &[u8]) -> Result<LoadedModel, SceneError> {
    let err = |message: String| SceneError::Model {
        path: path.to_owned(),
        message,
    };
    let text = decode_text(bytes).map_err(err)?;
    let scan = prescan(&text).map_err(err)?;

    let dir = path.parent().unwrap_or(Path::new(""));
    let mtl = MtlLoader {
        obj_dir: dir,
        obj_path: path,
        material_dirs: RefCell::new(Vec::new()),
    };
    // `..Default::default()` covers the fields tobj's optional features add.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, materials) =
        tobj::load_obj_buf(&mut scan.text.as_bytes(), &options, |p| mtl.load(p))
            .map_err(|e| err(describe_tobj_error(&e)))?;
    // The MTL loader never reports an error to tobj (it warns instead), so this is Ok.
    let materials = materials.unwrap_or_default();
    let material_dirs = mtl.material_dirs.into_inner();

    for name in &scan.used_materials {
        if !materials.iter().any(|m| &m.name == name) {
            log::warn!(
                "{}: material '{name}' is not defined in any MTL file; using the default material",
                path.display()
            );
        }
    }

    let mut out = LoadedModel::default();
    let mut textures = TextureCache::default();
    // tobj material index (None = no material) -> index into out.materials
    let mut material_map: HashMap<Option<usize>, usize> = HashMap::new();

    for model in &models {
        let mesh = &model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let n = mesh.positions.len() / 3;
        let base = out.vertices.len();
        if base + n > u32::MAX as usize
            || out.indices.len() + mesh.indices.len() > u32::MAX as usize
        {
            return Err(err(
                "too many vertices or indices (more than 2^32)".to_owned()
            ));
        }

        let has_uv = n > 0 && mesh.texcoords.len() == 2 * n;
        if !mesh.texcoords.is_empty() && !has_uv {
            log::warn!(
                "{}: object '{}' gives texture coordinates for only some face vertices; ignoring them",
                path.display(),
                model.name
            );
        }
        let has_normals = n > 0 && mesh.normals.len() == 3 * n;
        if !mesh.normals.is_empty() && !has_normals {
            log::warn!(
                "{}: object '{}' gives normals for only some face vertices; computing normals instead",
                path.display(),
                model.name
            );
        }
        for i in 0..n {
            let p = &mesh.positions[3 * i..3 * i + 3];
            let normal = if has_normals {
                [
                    mesh.normals[3 * i],
                    mesh.normals[3 * i + 1],
                    mesh.normals[3 * i + 2],
                ]
            } else {
                [0.0; 3]
            };
            let uv = if has_uv {
                [mesh.texcoords[2 * i], 1.0 - mesh.texcoords[2 * i + 1]]
            } else {
                [0.0; 2]
            };
            out.vertices.push(Vertex {
                pos: [p[0], p[1], p[2]],
                normal,
                uv,
            });
        }

        let first_index = out.indices.len();
        for &i in &mesh.indices {
            if i as usize >= n {
                return Err(err(format!(
                    "object '{}': vertex index {i} out of range (internal tobj inconsistency)",
                    model.name
                )));
            }
        }
        // Only whole triangles (tobj always triangulates; be defensive anyway).
        let tri_len = mesh.indices.len() / 3 * 3;
        let local = &mesh.indices[..tri_len];
        fix_normals(&mut out.vertices[base..], local, !has_normals);
        out.indices.extend(local.iter().map(|&i| i + base as u32));

        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for v in &out.vertices[base..] {
            lo = lo.min(Vec3::from(v.pos));
            hi = hi.max(Vec3::from(v.pos));
        }

        let key = mesh.material_id.filter(|&i| i < materials.len());
        let material = match material_map.get(&key) {
            Some(&m) => m,
            None => {
                let m = match key {
                    Some(i) => {
                        let src = &materials[i];
                        let mtl_dir = material_dirs.get(i).map(PathBuf::as_path).unwrap_or(dir);
                        let texture = src.diffuse_texture.as_deref().and_then(|spec| {
                            textures.get(&[mtl_dir, dir], spec, &src.name, &mut out.textures)
                        });
                        Material {
                            name: src.name.clone(),
                            albedo: albedo_from_kd(src.diffuse, texture.is_some()),
                            texture,
                        }
                    }
                    None => Material {
                        name: DEFAULT_MATERIAL_NAME.to_owned(),
                        albedo: DEFAULT_ALBEDO,
                        texture: None,
                    },
                };
                out.materials.push(m);
                material_map.insert(key, out.materials.len() - 1);
                out.materials.len() - 1
            }
        };

        out.submeshes.push(Submesh {
            name: if model.name.is_empty() {
                "unnamed".to_owned()
            } else {
                model.name.clone()
            },
            first_index: first_index as u32,
            index_count: tri_len as u32,
            material,
            bounds_min: lo,
            bounds_max: hi,
        });
    }

    if out.indices.is_empty() {
        return Err(err("no triangles".to_owned()));
    }
    Ok(out)
}

/// `Kd` → linear albedo clamped to [0, 1]. Without `Kd`: 0.8 grey, or 1 (show the
/// texture unchanged) when the material has a texture.
fn albedo_from_kd(kd: Option<[f32; 3]>, textured: bool) -> Vec3 {
    match kd {
        Some(c) => Vec3::from(c).map(|x| if x.is_nan() { 0.8 } else { x.clamp(0.0, 1.0) }),
        None if textured => Vec3::ONE,
        None => DEFAULT_ALBEDO,
    }
}

/// A human-readable description of a tobj error (after the pre-scan these are rare).
fn describe_tobj_error(e: &tobj::LoadError) -> String {
    use tobj::LoadError as E;
    let what = match e {
        E::OpenFileFailed => "cannot open file",
        E::ReadError => "read error (not a UTF-8 text file?)",
        E::UnrecognizedCharacter => "unrecognized character",
        E::PositionParseError => "malformed vertex position ('v' line)",
        E::ScalingByZeroError => "vertex with w coordinate 0",
        E::ColorParseError => "malformed vertex colour ('v' line)",
        E::NormalParseError => "malformed normal ('vn' line)",
        E::TexcoordParseError => "malformed texture coordinate ('vt' line)",
        E::FaceParseError => "malformed face ('f' line)",
        E::MaterialParseError => "malformed material statement ('usemtl' / MTL)",
        E::InvalidObjectName => "invalid object or material name",
        E::InvalidPolygon => "face with fewer than 3 vertices",
        E::FaceVertexOutOfBounds => "face refers to a vertex index out of range",
        E::FaceTexCoordOutOfBounds => "face refers to a texture coordinate index out of range",
        E::FaceNormalOutOfBounds => "face refers to a normal index out of range",
        E::FaceColorOutOfBounds => "vertex colours given for only some vertices",
        E::InvalidLoadOptionConfig => "internal error: invalid tobj load options",
        E::GenericFailure => "unspecified parse failure",
    };
    format!("OBJ parse error: {what} (tobj: {e})")
}

/// Makes every normal finite and unit length. With `recompute`, or for normals that are
/// zero / non-finite, uses the area-weighted sum of the adjacent face normals; where that
/// vanishes too (only degenerate or cancelling faces), the first non-degenerate adjacent
/// face's normal, else +Y.
///
/// Computed in f64: in f32 the cross product of a tiny triangle's edges (or a tiny file
/// normal) is subnormal and normalizes to a vector that is not unit length, and that of
/// a huge one overflows (both found by the `obj` fuzz target).
pub(crate) fn fix_normals(verts: &mut [Vertex], tris: &[u32], recompute: bool) {
    let usable = |n: [f32; 3]| unit(Vec3::from(n).as_dvec3());
    if !recompute && verts.iter().all(|v| usable(v.normal).is_some()) {
        for v in verts.iter_mut() {
            v.normal = usable(v.normal).unwrap_or(Vec3::Y).into();
        }
        return;
    }
    let mut sum = vec![DVec3::ZERO; verts.len()];
    let mut first = vec![DVec3::ZERO; verts.len()];
    for t in tris.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        let (Some(pa), Some(pb), Some(pc)) = (verts.get(a), verts.get(b), verts.get(c)) else {
            continue;
        };
        let [pa, pb, pc] = [pa, pb, pc].map(|v| Vec3::from(v.pos).as_dvec3());
        // |cross| = 2 × area: area weighting for free.
        let n = (pb - pa).cross(pc - pa);
        if !n.is_finite() || n == DVec3::ZERO {
            continue;
        }
        for k in [a, b, c] {
            sum[k] += n;
            if first[k] == DVec3::ZERO {
                first[k] = n;
            }
        }
    }
    for (i, v) in verts.iter_mut().enumerate() {
        let own = if recompute { None } else { usable(v.normal) };
        let n = own
            .or_else(|| unit(sum[i]))
            .or_else(|| unit(first[i]))
            .unwrap_or(Vec3::Y);
        v.normal = n.into();
    }
}

/// `n` normalized (in f64) and rounded to f32, or `None` when `n` is zero or not finite.
pub(crate) fn unit(n: DVec3) -> Option<Vec3> {
    n.try_normalize().map(DVec3::as_vec3)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::scene::parse_mtl_bytes;
    use std::cell::RefCell as TestCell;
    use std::fs;

    thread_local! {
        static LOGS: TestCell<Vec<String>> = const { TestCell::new(Vec::new()) };
    }

    /// Captures log records of the current thread (tests run in parallel threads).
    struct CaptureLogger;

    impl log::Log for CaptureLogger {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= log::Level::Warn
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata()) {
                LOGS.with(|l| l.borrow_mut().push(r.args().to_string()));
            }
        }
        fn flush(&self) {}
    }

    static LOGGER: CaptureLogger = CaptureLogger;

    /// Warnings captured by `capture_warnings`; `None` when another logger was installed
    /// first (then assertions on warnings are skipped).
    pub(crate) struct Warnings(Option<Vec<String>>);

    impl Warnings {
        /// Asserts that some warning contains `part`.
        pub(crate) fn assert_mentions(&self, part: &str) {
            match &self.0 {
                Some(w) => assert!(
                    w.iter().any(|m| m.contains(part)),
                    "no warning mentions {part:?}: {w:?}"
                ),
                None => println!("(another logger is installed; not checking warnings)"),
            }
        }

        /// Asserts that nothing was warned about.
        pub(crate) fn assert_empty(&self) {
            if let Some(w) = &self.0 {
                assert!(w.is_empty(), "unexpected warnings: {w:?}");
            }
        }
    }

    /// Runs `f` and returns its result and the warnings it logged on this thread.
    pub(crate) fn capture_warnings<R>(f: impl FnOnce() -> R) -> (R, Warnings) {
        static INSTALLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        let installed = *INSTALLED.get_or_init(|| {
            let ok = log::set_logger(&LOGGER).is_ok();
            if ok {
                log::set_max_level(log::LevelFilter::Warn);
            }
            ok
        });
        LOGS.with(|l| l.borrow_mut().clear());
        let r = f();
        let logs = LOGS.with(|l| l.borrow_mut().split_off(0));
        (r, Warnings(installed.then_some(logs)))
    }

    /// Writes `files` (name, contents) into a fresh temp dir.
    pub(crate) fn temp_files(files: &[(&str, &[u8])]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("tempdir");
        for (name, data) in files {
            let p = dir.path().join(name);
            if let Some(parent) = p.parent() {
                fs::create_dir_all(parent).expect("mkdir");
            }
            fs::write(p, data).expect("write");
        }
        dir
    }

    fn load_str(obj: &str) -> Result<LoadedModel, SceneError> {
        let dir = temp_files(&[("m.obj", obj.as_bytes())]);
        load_obj(&dir.path().join("m.obj"))
    }

    /// The error message of a failed load, asserting it is `SceneError::Model`.
    fn model_err(obj: &str) -> String {
        match load_str(obj) {
            Err(SceneError::Model { path, message }) => {
                assert!(path.ends_with("m.obj"), "path {path:?}");
                message
            }
            Err(e) => panic!("wrong error variant: {e:?}"),
            Ok(_) => panic!("loaded invalid OBJ:\n{obj}"),
        }
    }

    fn assert_contains(msg: &str, parts: &[&str]) {
        for p in parts {
            assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
        }
    }

    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    fn assets() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets")
    }

    fn asset(rel: &str) -> Option<PathBuf> {
        let p = assets().join(rel);
        if p.is_file() {
            Some(p)
        } else {
            println!("skipping: {} not found", p.display());
            None
        }
    }

    #[test]
    fn missing_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("nope.obj");
        match load_obj(&p) {
            Err(SceneError::Model { path, message }) => {
                assert_eq!(path, p);
                assert_contains(&message, &["cannot read"]);
                let full = SceneError::Model { path, message }.to_string();
                assert_contains(&full, &["nope.obj"]);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn garbage_bytes() {
        let mut x: u32 = 12345;
        let bytes: Vec<u8> = (0..4096)
            .map(|_| {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (x >> 24) as u8
            })
            .collect();
        let dir = temp_files(&[("m.obj", &bytes)]);
        match load_obj(&dir.path().join("m.obj")) {
            Err(SceneError::Model { message, .. }) => {
                assert_contains(&message, &["line ", "not"]);
            }
            other => panic!("{other:?}"),
        }
        // Latin-1 in a comment is fine.
        let mut obj = b"# caf\xe9\n".to_vec();
        obj.extend_from_slice(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        let dir = temp_files(&[("m.obj", &obj)]);
        assert!(load_obj(&dir.path().join("m.obj")).is_ok());
        // ... but not elsewhere.
        let dir = temp_files(&[("m.obj", b"v 0 0 0\ng caf\xe9\n")]);
        match load_obj(&dir.path().join("m.obj")) {
            Err(SceneError::Model { message, .. }) => {
                assert_contains(&message, &["line 2", "UTF-8"])
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn empty_and_faceless() {
        assert_contains(&model_err(""), &["no triangles"]);
        assert_contains(&model_err("hello world\nthis is text\n"), &["no triangles"]);
        assert_contains(&model_err(QUAD), &["no triangles", "4 vertices"]);
    }

    #[test]
    fn truncated_face() {
        let msg = model_err(&format!("{QUAD}f 1 2\n"));
        assert_contains(&msg, &["line 5", "fewer than 3"]);
        let msg = model_err(&format!("{QUAD}f 1\n"));
        assert_contains(&msg, &["line 5", "fewer than 3"]);
        let msg = model_err(&format!("{QUAD}f\n"));
        assert_contains(&msg, &["line 5", "fewer than 3"]);
    }

    #[test]
    fn index_out_of_range() {
        let msg = model_err(&format!("{QUAD}f 1 2 3\nf 1 2 5\n"));
        assert_contains(&msg, &["line 6", "vertex index 5 out of range", "only 4"]);
        // Forward reference to a vertex defined later is rejected too.
        let msg = model_err("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n");
        assert_contains(&msg, &["line 3", "out of range"]);
        let msg = model_err(&format!("{QUAD}vt 0 0\nf 1/1 2/2 3/3\n"));
        assert_contains(&msg, &["line 6", "texture coordinate index 2"]);
        let msg = model_err(&format!("{QUAD}vn 0 0 1\nf 1//1 2//1 3//2\n"));
        assert_contains(&msg, &["line 6", "normal index 2"]);
        let msg = model_err(&format!("{QUAD}f 1 2 99999999999999999999999\n"));
        assert_contains(&msg, &["line 5", "malformed vertex index"]);
        let msg = model_err(&format!("{QUAD}vt 0 0\nvn 0 0 1\nf 1 2 3/1/1/1\n"));
        assert_contains(&msg, &["line 7", "malformed face vertex"]);
        let msg = model_err(&format!("{QUAD}f 1 2 /3\n"));
        assert_contains(&msg, &["line 5", "no vertex index"]);
        let msg = model_err(&format!("{QUAD}f 1 2 x\n"));
        assert_contains(&msg, &["line 5", "malformed vertex index 'x'"]);
    }

    #[test]
    fn index_zero() {
        let msg = model_err(&format!("{QUAD}f 0 1 2\n"));
        assert_contains(&msg, &["line 5", "index 0"]);
        let msg = model_err(&format!("{QUAD}vt 0 0\nf 1/0 2/1 3/1\n"));
        assert_contains(&msg, &["line 6", "texture coordinate index 0"]);
    }

    #[test]
    fn negative_index_before_start() {
        let msg = model_err(&format!("{QUAD}f -1 -2 -5\n"));
        assert_contains(&msg, &["line 5", "-5", "before the first vertex"]);
        let msg = model_err(&format!("{QUAD}vn 0 0 1\nf 1//-1 2//-1 3//-2\n"));
        assert_contains(&msg, &["line 6", "before the first normal"]);
        // In range relative indices are fine.
        let m = load_str(&format!("{QUAD}f -4 -3 -2 -1\n")).expect("load");
        assert_eq!(m.indices.len(), 6);
    }

    #[test]
    fn non_finite_vertex() {
        for bad in ["nan", "NaN", "inf", "-infinity", "1e39"] {
            let msg = model_err(&format!("v 0 0 0\nv 1 {bad} 0\nv 0 1 0\nf 1 2 3\n"));
            assert_contains(&msg, &["line 2", "not finite"]);
        }
        let msg = model_err("v 0 0 0\nv 1 0 0 0\nv 0 1 0\nf 1 2 3\n");
        assert_contains(&msg, &["line 2", "w coordinate"]);
        let msg = model_err("v 0 0\nf 1 1 1\n");
        assert_contains(&msg, &["line 1", "3 numbers"]);
        let msg = model_err("v 0 0 zero\nf 1 1 1\n");
        assert_contains(&msg, &["line 1", "malformed vertex coordinate 'zero'"]);
        let msg = model_err("v 0 0 0 1 1\nf 1 1 1\n");
        assert_contains(&msg, &["line 1", "5 numbers"]);
        let msg = model_err(&format!("{QUAD}vt 0 nan\nf 1 2 3\n"));
        assert_contains(&msg, &["line 5", "not finite"]);
        let msg = model_err(&format!("{QUAD}vn 0 1\nf 1 2 3\n"));
        assert_contains(&msg, &["line 5", "normal needs 3"]);
        let msg = model_err(&format!("{QUAD}usemtl\nf 1 2 3\n"));
        assert_contains(&msg, &["line 5", "usemtl"]);
    }

    #[test]
    fn crlf_slashes_negative_indices_and_uv_flip() {
        let obj = "# test\r\nv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nvt 0 0\r\nvt 1 0\r\n\
                   vt 1 1\r\nvt 0 1\r\nvn 0 0 1\r\ng a\r\nf 1/1/1 2/2/1 3/3/1\r\ng b\r\n\
                   f -4//-1 -2//-1 -1//-1\r\ng c\r\nf 1/1 3/3 4/4\r\n";
        let (r, warnings) = capture_warnings(|| load_str(obj));
        let m = r.expect("load");
        warnings.assert_empty();
        assert_eq!(m.indices.len(), 9);
        let names: Vec<_> = m.submeshes.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["a", "b", "c"]);
        assert!(m.submeshes.iter().all(|s| s.index_count == 3));
        assert_eq!(m.materials.len(), 1);
        assert_eq!(m.materials[0].albedo, DEFAULT_ALBEDO);
        assert!(m.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
        // vt (1, 1) (top right of the image) -> uv (1, 0).
        let v3 = m
            .vertices
            .iter()
            .find(|v| v.pos == [1.0, 1.0, 0.0] && v.uv != [0.0, 0.0])
            .expect("vertex 3");
        assert_eq!(v3.uv, [1.0, 0.0]);
        assert_eq!(m.submeshes[1].bounds_min, Vec3::ZERO);
        assert_eq!(m.submeshes[1].bounds_max, Vec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn cr_only_line_endings() {
        let m = load_str("v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r").expect("load");
        assert_eq!(m.indices.len(), 3);
    }

    #[test]
    fn polygons_lines_colours_and_w() {
        let obj = "v 0 0 0 1 0 0\nv 2 0 0 0 1 0\nv 4 2 0 2\nv 1 2 0\nv 0 1 0\nl 1 2 3\n\
                   f 1 2 3 4 5\nvt 0.5\ng uv\nf 1/1 2/1 3/1\n";
        let m = load_str(obj).expect("load");
        assert_eq!(m.indices.len() / 3, 4);
        assert!(
            m.vertices.iter().any(|v| v.pos == [2.0, 1.0, 0.0]),
            "w divides"
        );
        let uv = m.vertices.iter().find(|v| v.uv != [0.0, 0.0]).expect("uv");
        assert_eq!(uv.uv, [0.5, 1.0]);
    }

    #[test]
    fn computed_normals_area_weighted() {
        // Two triangles in z = 0 (CCW from +z) and one big one tilted: vertex 1 is shared.
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 -10\nv 0 10 0\nf 1 2 3\nf 1 5 4\n";
        let m = load_str(obj).expect("load");
        for v in &m.vertices {
            let n = Vec3::from(v.normal);
            assert!((n.length() - 1.0).abs() < 1e-5);
        }
        let v1 = m.vertices.iter().find(|v| v.pos == [0.0; 3]).expect("v1");
        // Face normals: +z (area 0.5) and -x (area 50): the big one dominates.
        assert!(v1.normal[0] < -0.99, "{:?}", v1.normal);
        let v2 = m
            .vertices
            .iter()
            .find(|v| v.pos == [1.0, 0.0, 0.0])
            .expect("v2");
        assert_eq!(v2.normal, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn degenerate_triangles_have_finite_normals() {
        let obj = "v 1 1 1\nv 1 1 1\nv 1 1 1\nv 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 4 5 6\n\
                   v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvn nan 0 0\nf 7//1 8//2 9//1\n";
        let m = load_str(obj).expect("load");
        assert_eq!(m.indices.len(), 9);
        for v in &m.vertices {
            let n = Vec3::from(v.normal);
            assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5, "{n}");
        }
        // Zero / NaN file normals replaced by the face normal.
        let last = &m.submeshes[0];
        let tri = &m.indices[(last.first_index + 6) as usize..(last.first_index + 9) as usize];
        for &i in tri {
            assert_eq!(m.vertices[i as usize].normal, [0.0, 0.0, 1.0]);
        }
    }

    /// Found by the `obj` fuzz target: a tiny triangle (w = 1e21 divides a vertex down to
    /// 1e-21) has a subnormal f32 cross product that normalized to length 0.9997.
    #[test]
    fn tiny_and_huge_triangles_have_unit_normals() {
        for obj in [
            "v 0 0 0\nv 1 0 0 999999999999999999995\nv 0 1 1\nf -3 3 2\n",
            "v 0 0 0\nv 1e-22 0 0\nv 0 1e-22 0\nf 1 2 3\n",
            "v 0 0 0\nv 1e-40 0 0\nv 0 1e-40 0\nf 1 2 3\n",
            "v 0 0 0\nv 3e38 0 0\nv 0 3e38 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1e-22\nf 1//1 2//1 3//1\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 3e38 3e38\nf 1//1 2//1 3//1\n",
        ] {
            let m = load_str(obj).unwrap_or_else(|e| panic!("{e}\n{obj}"));
            for v in &m.vertices {
                let n = Vec3::from(v.normal);
                assert!((n.length() - 1.0).abs() < 1e-6, "{n} for\n{obj}");
            }
        }
        let m = load_str("v 0 0 0\nv 1e-40 0 0\nv 0 1e-40 0\nf 1 2 3\n").expect("load");
        assert_eq!(m.vertices[0].normal, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn file_normals_are_normalized() {
        let m = load_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 5\nf 1//1 2//1 3//1\n").expect("load");
        assert!(m.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
    }

    fn tiny_png() -> Vec<u8> {
        let img = image::RgbaImage::from_fn(3, 2, |x, y| {
            image::Rgba([x as u8 * 80, y as u8 * 200, 7, 255])
        });
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, image::ImageFormat::Png)
            .expect("png");
        buf.into_inner()
    }

    const TRI_WITH_MTL: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
                                usemtl red\nf 1/1 2/2 3/3\nusemtl tex\nf 1/1 3/3 2/2\n\
                                usemtl nosuch\nf 1 2 3\n";

    #[test]
    fn materials_and_textures() {
        let png = tiny_png();
        let mtl = "newmtl red\nKd 0.9 0.1 0.2\r\nnewmtl tex\nKd 0.5\nmap_Kd sub\\t.png\nKs 1 2\n";
        let dir = temp_files(&[
            ("m.obj", TRI_WITH_MTL.as_bytes()),
            ("m.mtl", mtl.as_bytes()),
            ("sub/t.png", &png),
        ]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("load");
        assert_eq!(m.submeshes.len(), 3);
        let mat = |i: usize| &m.materials[m.submeshes[i].material];
        assert_eq!(mat(0).name, "red");
        assert_eq!(mat(0).albedo, Vec3::new(0.9, 0.1, 0.2));
        assert_eq!(mat(0).texture, None);
        assert_eq!(mat(1).albedo, Vec3::splat(0.5));
        let t = &m.textures[mat(1).texture.expect("texture")];
        assert_eq!((t.width, t.height, t.rgba8.len()), (3, 2, 24));
        assert_eq!(&t.rgba8[4..8], &[80, 0, 7, 255]);
        assert_eq!(mat(2).name, DEFAULT_MATERIAL_NAME);
        assert_eq!(mat(2).albedo, DEFAULT_ALBEDO);
        warnings.assert_mentions("nosuch");
        // "Ks 1 2" was dropped with a warning, "Kd 0.5" expanded: no panic inside tobj.
        warnings.assert_mentions("Ks");
    }

    #[test]
    fn missing_mtl_is_a_warning() {
        let dir = temp_files(&[("m.obj", TRI_WITH_MTL.as_bytes())]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("missing MTL must not be an error");
        assert_eq!(m.indices.len(), 9);
        assert!(m
            .materials
            .iter()
            .all(|x| x.albedo == DEFAULT_ALBEDO && x.texture.is_none()));
        warnings.assert_mentions("m.mtl");
    }

    #[test]
    fn missing_or_bad_texture_is_a_warning() {
        let mtl = "newmtl red\nKd 1 0 0\nnewmtl tex\nmap_Kd nothere.png\n";
        let dir = temp_files(&[
            ("m.obj", TRI_WITH_MTL.as_bytes()),
            ("m.mtl", mtl.as_bytes()),
        ]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("missing texture must not be an error");
        assert!(m.textures.is_empty());
        assert!(m.materials.iter().all(|x| x.texture.is_none()));
        warnings.assert_mentions("nothere.png");

        let mtl = "newmtl tex\nmap_Kd bad.png\n";
        let dir = temp_files(&[
            ("m.obj", TRI_WITH_MTL.as_bytes()),
            ("m.mtl", mtl.as_bytes()),
            ("bad.png", b"not a png at all"),
        ]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        assert!(r.expect("load").textures.is_empty());
        warnings.assert_mentions("bad.png");
    }

    /// tobj reads these names by byte offsets into the raw line.
    #[test]
    fn names_after_leading_whitespace_or_tabs() {
        let obj =
            "  mtllib\tm.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n\t g  grp \n \tusemtl\tred\nf 1 2 3\n";
        let mtl = "newmtl red\nKd 1 0 0\n";
        let dir = temp_files(&[("m.obj", obj.as_bytes()), ("m.mtl", mtl.as_bytes())]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("load");
        warnings.assert_empty();
        assert_eq!(m.submeshes[0].name, "grp");
        let mat = &m.materials[m.submeshes[0].material];
        assert_eq!((mat.name.as_str(), mat.albedo), ("red", Vec3::X));
    }

    /// Found by the `mtl` fuzz target: one nameless `newmtl` made tobj reject the whole
    /// file, dropping every material in it.
    #[test]
    fn nameless_material_does_not_drop_the_others() {
        let mtl = b"newmtl red\nKd 1 0 0\nnewmtl\nKd 0 1 0\nnewmtl \t\nnewmtl blue\nKd 0 0 1\n";
        let n = parse_mtl_bytes(Path::new("m.mtl"), mtl).expect("parse");
        assert_eq!(n, 4);
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl blue\nf 1 2 3\n";
        let dir = temp_files(&[("m.obj", obj.as_bytes()), ("m.mtl", mtl)]);
        let m = load_obj(&dir.path().join("m.obj")).expect("load");
        assert_eq!(m.materials[0].albedo, Vec3::Z);
    }

    #[test]
    fn malformed_mtl_is_a_warning() {
        // A nameless material, binary garbage, a colour with 2 numbers, a texture
        // statement without a file: none of the OBJ's materials is defined.
        let mtl = b"newmtl\nKd 1 0 0\n\xff\xfe garbage\nKs 1 2\nmap_Kd\n";
        let dir = temp_files(&[("m.obj", TRI_WITH_MTL.as_bytes()), ("m.mtl", mtl)]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("load");
        assert!(m.materials.iter().all(|x| x.albedo == DEFAULT_ALBEDO));
        warnings.assert_mentions("m.mtl line 4");
        warnings.assert_mentions("m.mtl line 5");
        warnings.assert_mentions("material 'red' is not defined");
    }

    /// Mutated versions of a valid file: any result is fine, panics are not.
    #[test]
    fn mutations_never_panic() {
        let base = format!(
            "{TRI_WITH_MTL}vn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf -1 -2 -3\ng grp\no obj\nv 1e30 1e30 1e30\nf 1 2 4\n"
        );
        let mtl = "newmtl red\nKd 0.9 0.1 0.2\nnewmtl tex\nKd 0.5 0.5 0.5\nmap_Kd t.png\n";
        let dir = temp_files(&[("m.mtl", mtl.as_bytes()), ("t.png", &tiny_png())]);
        let p = dir.path().join("m.obj");
        let alphabet = b" \n\r/-0123456789.efvtnlgo#\xff\x00eEinfa";
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..600 {
            let mut bytes = base.clone().into_bytes();
            for _ in 0..(next() % 6 + 1) {
                let pos = (next() as usize) % bytes.len();
                match next() % 4 {
                    0 => bytes[pos] = alphabet[(next() as usize) % alphabet.len()],
                    1 => {
                        bytes.remove(pos);
                    }
                    2 => bytes.insert(pos, alphabet[(next() as usize) % alphabet.len()]),
                    _ => bytes.truncate(pos),
                }
                if bytes.is_empty() {
                    break;
                }
            }
            fs::write(&p, &bytes).expect("write");
            if let Ok(m) = load_obj(&p) {
                assert_eq!(m.indices.len() % 3, 0);
                assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
                for v in &m.vertices {
                    assert!(Vec3::from(v.pos).is_finite());
                    assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-4);
                    assert!(v.uv.iter().all(|c| c.is_finite()));
                }
            }
        }
    }

    fn check_asset(rel: &str, expect_triangles: usize) -> Option<LoadedModel> {
        let p = asset(rel)?;
        let t = std::time::Instant::now();
        let m = load_obj(&p).unwrap_or_else(|e| panic!("{e}"));
        println!(
            "{rel}: {} triangles, {} vertices, {} submeshes, {} materials, {} textures in {:?}",
            m.indices.len() / 3,
            m.vertices.len(),
            m.submeshes.len(),
            m.materials.len(),
            m.textures.len(),
            t.elapsed()
        );
        assert_eq!(m.indices.len() / 3, expect_triangles, "{rel}");
        for v in &m.vertices {
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-4);
        }
        Some(m)
    }

    /// Number of triangles the `f` lines of a file describe.
    fn face_triangles(p: &Path) -> usize {
        let text = fs::read_to_string(p).expect("read");
        text.lines()
            .filter_map(|l| l.trim_start().strip_prefix("f "))
            .map(|f| f.split_whitespace().count().saturating_sub(2))
            .sum()
    }

    #[test]
    fn bunny_and_buddha() {
        if let Some(p) = asset("stanford-bunny/stanford-bunny.obj") {
            let n = face_triangles(&p);
            assert_eq!(n, 69_451);
            check_asset("stanford-bunny/stanford-bunny.obj", n);
        }
        if let Some(m) = check_asset("happy-buddha/buddha.obj", 100_000) {
            assert_eq!(m.materials.len(), 1);
            assert_eq!(m.materials[0].albedo, DEFAULT_ALBEDO);
        }
    }

    #[test]
    fn other_assets() {
        for rel in [
            "cornell-box-original/CornellBox-Original.obj",
            "car-muscle/car.obj",
            "car-muscle/tyref.obj",
            "car-muscle/tyreb.obj",
            "windmill/windmill.obj",
            "sponza-dabrovic/sponza.obj",
        ] {
            if let Some(p) = asset(rel) {
                let n = face_triangles(&p);
                let m = check_asset(rel, n).expect("asset");
                if rel.contains("car") || rel.contains("windmill") {
                    assert!(!m.textures.is_empty(), "{rel}: textures");
                    assert!(m.materials.iter().all(|x| x.texture.is_some()));
                }
                if rel.contains("Cornell") {
                    let left = m
                        .materials
                        .iter()
                        .find(|x| x.name == "leftWall")
                        .expect("leftWall");
                    assert_eq!(left.albedo, Vec3::new(0.63, 0.065, 0.05));
                }
            }
        }
    }
}
