//! What the fuzz targets run, shared with `tests/suite/fuzz_regressions.rs` (the test
//! suite's main.rs includes this file with `#[path]`): load the input the way `bounce
//! render` would, next to the fixture files in `fuzz/fixtures/`, and check that whatever
//! loads is something the renderer can draw. Any result is fine; a panic (in the loader
//! or in a check) is a bug.

use bounce::scene::{
    load_obj_bytes, load_scene_str, parse_mtl_bytes, LightKind, LoadedModel, Material, Scene,
    SceneError, Submesh, Texture, Vertex,
};
use std::path::{Path, PathBuf};

/// `fuzz/fixtures` (from the fuzz crate or from the main crate's tests).
pub fn fixtures() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    if manifest.ends_with("fuzz") {
        manifest.join("fixtures")
    } else {
        manifest.join("fuzz").join("fixtures")
    }
}

/// Fuzz target `obj`: the bytes as the OBJ file `fixtures/fuzz.obj` (so `mtllib m.mtl`
/// finds the fixture MTL and its texture).
pub fn obj(data: &[u8]) -> Result<LoadedModel, SceneError> {
    let m = load_obj_bytes(&fixtures().join("fuzz.obj"), data)?;
    check_model(&m);
    Ok(m)
}

/// Fuzz target `gltf`: the bytes as the glTF file `fixtures/fuzz.glb` (JSON or binary;
/// external URIs resolve in `fixtures/`), loaded as a whole scene (camera and lights
/// from the file or placed by the loader).
pub fn gltf(data: &[u8]) -> Result<Scene, SceneError> {
    let s = bounce::scene::load_gltf_scene_bytes(&fixtures().join("fuzz.glb"), data)?;
    check_scene(&s);
    Ok(s)
}

/// Fuzz target `mtl`: the bytes as an MTL file; the number of materials parsed.
pub fn mtl(data: &[u8]) -> Result<usize, String> {
    parse_mtl_bytes(&fixtures().join("fuzz.mtl"), data)
}

/// Fuzz target `scene`: the bytes as the scene file `fixtures/fuzz.toml` (models
/// `tri.obj` and `@assets/quad.obj` exist). `None` for input that is not UTF-8 (the CLI
/// rejects that when reading the file, before any parsing).
pub fn scene(data: &[u8]) -> Option<Result<Scene, SceneError>> {
    let text = std::str::from_utf8(data).ok()?;
    let dir = fixtures();
    let r = load_scene_str(text, &dir.join("fuzz.toml"), &dir.join("assets"));
    if let Ok(s) = &r {
        check_scene(s);
    }
    Some(r)
}

/// Fuzz target `scene_values`: the bytes choose the numbers (and a few switches) of an
/// otherwise well-formed scene file, which then goes through `scene`. Unlike `scene`,
/// whose inputs mostly stop at TOML syntax errors, this reaches the range checks and the
/// invariants behind them. Returns the generated TOML too (for regression files).
pub fn scene_values(data: &[u8]) -> (String, Result<Scene, SceneError>) {
    let text = scene_toml_from_bytes(data);
    let r = scene(text.as_bytes()).expect("generated TOML is UTF-8");
    (text, r)
}

/// Reads choices from the fuzz input; zeros once it runs out.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    /// A number: mostly from a list of edge cases, otherwise any f64 bit pattern.
    fn number(&mut self) -> f64 {
        const SPECIAL: &[f64] = &[
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            2.0,
            10.0,
            40.0,
            89.9999,
            90.0,
            90.0001,
            179.9999,
            180.0,
            1e-3,
            1e-7,
            1e-20,
            1e-38,
            1e-40,
            1e-45,
            1e-300,
            1e6,
            1e17,
            1e18,
            1.01e18,
            1e19,
            1e30,
            3e38,
            3.4e38,
            3.5e38,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let sel = self.byte() as usize;
        if sel < 2 * SPECIAL.len() {
            let x = SPECIAL[sel % SPECIAL.len()];
            if sel >= SPECIAL.len() {
                -x
            } else {
                x
            }
        } else if sel < 240 {
            // A small integer-ish value.
            (self.byte() as i8) as f64 * 0.25
        } else {
            let mut b = [0u8; 8];
            for x in &mut b {
                *x = self.byte();
            }
            f64::from_le_bytes(b)
        }
    }

    fn vec3(&mut self) -> String {
        format!(
            "[{}, {}, {}]",
            toml_f64(self.number()),
            toml_f64(self.number()),
            toml_f64(self.number())
        )
    }

    /// `key = value` with probability 3/4 when `optional`.
    fn line(
        &mut self,
        out: &mut String,
        key: &str,
        optional: bool,
        value: impl FnOnce(&mut Self) -> String,
    ) {
        if optional && self.byte().is_multiple_of(4) {
            return;
        }
        let v = value(self);
        out.push_str(&format!("{key} = {v}\n"));
    }
}

/// An f64 as a TOML float (`nan`, `inf`, exponent notation as Rust's Debug writes it).
fn toml_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else {
        format!("{x:?}")
    }
}

/// A scene file whose numbers, optional keys and models come from `data`.
pub fn scene_toml_from_bytes(data: &[u8]) -> String {
    let mut b = Bytes(data);
    let mut t = String::new();
    if !b.byte().is_multiple_of(2) {
        t.push_str("include_default_room = true\n");
    }
    t.push_str("[camera]\n");
    b.line(&mut t, "eye", false, Bytes::vec3);
    b.line(&mut t, "target", false, Bytes::vec3);
    b.line(&mut t, "up", true, Bytes::vec3);
    b.line(&mut t, "fov", false, |b| toml_f64(b.number()));
    b.line(&mut t, "near", true, |b| toml_f64(b.number()));
    b.line(&mut t, "far", true, |b| toml_f64(b.number()));
    for _ in 0..1 + b.byte() % 2 {
        t.push_str("[[light]]\n");
        b.line(&mut t, "position", false, Bytes::vec3);
        b.line(&mut t, "direction", false, Bytes::vec3);
        b.line(&mut t, "inner", false, |b| toml_f64(b.number()));
        b.line(&mut t, "outer", false, |b| toml_f64(b.number()));
        b.line(&mut t, "intensity", false, |b| toml_f64(b.number()));
        b.line(&mut t, "color", true, Bytes::vec3);
    }
    for _ in 0..b.byte() % 4 {
        t.push_str("[[model]]\n");
        let path = if b.byte().is_multiple_of(2) {
            "tri.obj"
        } else {
            "@assets/quad.obj"
        };
        t.push_str(&format!("path = \"{path}\"\n"));
        b.line(&mut t, "translate", true, Bytes::vec3);
        b.line(&mut t, "rotate", true, Bytes::vec3);
        b.line(&mut t, "scale", true, |b| {
            if b.byte().is_multiple_of(2) {
                toml_f64(b.number())
            } else {
                b.vec3()
            }
        });
        b.line(&mut t, "albedo", true, Bytes::vec3);
    }
    t
}

fn check_geometry(
    vertices: &[Vertex],
    indices: &[u32],
    submeshes: &[Submesh],
    materials: &[Material],
    textures: &[Texture],
) {
    assert_eq!(indices.len() % 3, 0, "indices are whole triangles");
    for &i in indices {
        assert!((i as usize) < vertices.len(), "index {i} out of range");
    }
    for v in vertices {
        assert!(v.pos.iter().all(|x| x.is_finite()), "position {:?}", v.pos);
        assert!(v.uv.iter().all(|x| x.is_finite()), "uv {:?}", v.uv);
        let n = v.normal;
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-4, "normal {n:?} not unit length");
    }
    for s in submeshes {
        let end = s.first_index as usize + s.index_count as usize;
        assert!(end <= indices.len(), "submesh {} past the indices", s.name);
        assert_eq!(s.index_count % 3, 0, "submesh {} whole triangles", s.name);
        assert!(s.material < materials.len(), "submesh {} material", s.name);
        if s.index_count > 0 {
            assert!(
                s.bounds_min.is_finite() && s.bounds_max.is_finite(),
                "submesh {} bounds",
                s.name
            );
            assert!(s.bounds_min.cmple(s.bounds_max).all());
        }
    }
    for m in materials {
        assert!(
            m.albedo.is_finite() && m.albedo.min_element() >= 0.0 && m.albedo.max_element() <= 1.0,
            "material {} albedo {}",
            m.name,
            m.albedo
        );
        if let Some(t) = m.texture {
            assert!(t < textures.len(), "material {} texture index", m.name);
        }
    }
    for t in textures {
        assert!(t.width > 0 && t.height > 0);
        assert_eq!(t.rgba8.len(), 4 * t.width as usize * t.height as usize);
    }
}

/// The invariants `load_obj` documents for a model it returns.
pub fn check_model(m: &LoadedModel) {
    assert!(!m.indices.is_empty(), "a loaded model has triangles");
    check_geometry(
        &m.vertices,
        &m.indices,
        &m.submeshes,
        &m.materials,
        &m.textures,
    );
}

/// The invariants of a loaded scene: valid geometry, a camera and lights the renderer can
/// build finite matrices from.
pub fn check_scene(s: &Scene) {
    check_geometry(
        &s.vertices,
        &s.indices,
        &s.submeshes,
        &s.materials,
        &s.textures,
    );
    let far_out =
        |p: [f32; 3]| p.iter().map(|&x| x as f64 * x as f64).sum::<f64>().sqrt() > 1.01e18;
    for v in &s.vertices {
        assert!(!far_out(v.pos), "vertex {:?} beyond MAX_COORDINATE", v.pos);
    }
    let c = &s.camera;
    assert!(c.eye.is_finite() && c.target.is_finite() && c.up.is_finite());
    assert!(
        c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0,
        "fov {}",
        c.fov_y_deg
    );
    assert!(
        c.near > 0.0 && c.far > c.near && c.far.is_finite(),
        "near {} far {}",
        c.near,
        c.far
    );
    // The matrices the renderer builds, for the widest and the tallest image.
    for (w, h) in [(16384, 1), (1, 16384)] {
        let m = bounce::renderer::camera_view_proj(s, w, h);
        assert!(
            m.is_finite(),
            "camera view-projection at {w}x{h}: {m} for {c:?}"
        );
    }
    // Every light's matrices (`light_view_proj` reads a scene's first light).
    assert!(!s.lights.is_empty() && s.lights.len() <= bounce::scene::MAX_LIGHTS);
    let mut one = Scene {
        lights: Vec::new(),
        ..s.clone()
    };
    for (i, l) in s.lights.iter().enumerate() {
        one.lights = vec![l.clone()];
        let (m, texel) = bounce::renderer::light_view_proj(&one, 1.0, 512);
        assert!(
            m.is_finite() && texel.is_finite(),
            "light {i}'s view-projection {m}, texel {texel}"
        );
    }
    for l in &s.lights {
        assert!(l.position.is_finite() && l.color.is_finite());
        assert!(l.intensity.is_finite() && l.intensity >= 0.0);
        assert!(l.color.min_element() >= 0.0);
        if let LightKind::Spot {
            direction,
            inner_deg,
            outer_deg,
        } = &l.kind
        {
            assert!(direction.is_finite() && (direction.length() - 1.0).abs() < 1e-4);
            assert!(*inner_deg > 0.0 && inner_deg <= outer_deg && *outer_deg <= 90.0);
        }
    }
}
