//! What the fuzz targets run, shared with `tests/fuzz_regressions.rs` (which includes this
//! file with `#[path]`): load the input the way `bounce render` would, next to the
//! fixture files in `fuzz/fixtures/`, and check that whatever loads is something the
//! renderer can draw. Any result is fine; a panic (in the loader or in a check) is a bug.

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
    let c = &s.camera;
    assert!(c.eye.is_finite() && c.target.is_finite() && c.up.is_finite());
    assert!(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0, "fov {}", c.fov_y_deg);
    assert!(
        c.near > 0.0 && c.far > c.near && c.far.is_finite(),
        "near {} far {}",
        c.near,
        c.far
    );
    // The matrices the renderer builds (`renderer::camera_view_proj`), for the widest
    // aspect ratio a device allows (16384 × 1).
    let view = glam::camera::rh::view::look_at_mat4(c.eye, c.target, c.up);
    let proj = glam::camera::rh::proj::vulkan::perspective(
        c.fov_y_deg.to_radians(),
        1.0 / 16384.0,
        c.near,
        c.far,
    );
    assert!(view.is_finite(), "camera view matrix is not finite: {c:?}");
    assert!(proj.is_finite(), "camera projection is not finite: {c:?}");
    assert!(!s.lights.is_empty());
    for l in &s.lights {
        assert!(l.position.is_finite() && l.color.is_finite());
        assert!(l.intensity.is_finite() && l.intensity >= 0.0);
        assert!(l.color.min_element() >= 0.0);
        let LightKind::Spot {
            direction,
            inner_deg,
            outer_deg,
        } = &l.kind;
        assert!(direction.is_finite() && (direction.length() - 1.0).abs() < 1e-4);
        assert!(*inner_deg > 0.0 && inner_deg <= outer_deg && *outer_deg <= 90.0);
    }
}
