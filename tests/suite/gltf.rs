//! glTF 2.0 scenes: small files generated here (hierarchies, cameras, lights, embedded
//! and external buffers, .glb), bad files, and the shared obj2gltf conversions rendered
//! against their OBJ originals (within 1 % relative RMSE under the same camera and light).

use crate::common::*;
use bounce::scene::{load, load_gltf, load_gltf_scene, LightKind, SceneError};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// Little-endian bytes of f32s / u16s.
fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn u16s(v: &[u16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// One triangle in the z = 0 plane (counter-clockwise seen from +z) and its indices.
fn triangle_bin() -> Vec<u8> {
    let mut b = f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    b.extend(u16s(&[0, 1, 2, 0])); // 3 indices + padding
    b
}

/// A glTF JSON with one triangle mesh (accessor 0 positions, 1 indices), a buffer given
/// by `uri` (None: the GLB binary chunk) and the given nodes/scene/extras.
fn gltf_json(uri: Option<&str>, nodes: &str, extra: &str) -> String {
    let buffer = match uri {
        Some(u) => format!(r#"{{"byteLength": 44, "uri": "{u}"}}"#),
        None => r#"{"byteLength": 44}"#.to_owned(),
    };
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "buffers": [{buffer}],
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
  "nodes": [{nodes}],
  "scenes": [{{"nodes": [0]}}],
  "scene": 0{extra}
}}"#
    )
}

fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out.extend((b.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(b);
    out
}

fn write(dir: &Path, name: &str, data: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, data).unwrap();
    p
}

fn embedded(nodes: &str, extra: &str) -> String {
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64(&triangle_bin())
    );
    gltf_json(Some(&uri), nodes, extra)
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn embedded_external_and_glb_buffers_give_the_same_triangle() {
    let dir = tempfile::tempdir().unwrap();
    let node = r#"{"mesh": 0}"#;
    let a = write(dir.path(), "a.gltf", embedded(node, "").as_bytes());
    write(dir.path(), "tri.bin", &triangle_bin());
    let b = write(
        dir.path(),
        "b.gltf",
        gltf_json(Some("tri.bin"), node, "").as_bytes(),
    );
    let c = write(
        dir.path(),
        "c.glb",
        &glb(&gltf_json(None, node, ""), &triangle_bin()),
    );
    let models: Vec<_> = [a, b, c]
        .iter()
        .map(|p| load_gltf(p).unwrap_or_else(|e| panic!("{e}")).model)
        .collect();
    for m in &models {
        assert_eq!(m.indices, vec![0, 1, 2]);
        assert_eq!(m.vertices.len(), 3);
        assert_eq!(m.vertices[1].pos, [1.0, 0.0, 0.0]);
        // No NORMAL: computed from the face (+z for this winding).
        for v in &m.vertices {
            assert!(close(Vec3::from(v.normal), Vec3::Z), "{:?}", v.normal);
        }
        // No material: the default 0.8 grey.
        assert_eq!(m.materials.len(), 1);
        assert_eq!(m.materials[0].albedo, Vec3::splat(0.8));
    }
}

#[test]
fn node_hierarchy_transforms_are_baked_in_order() {
    let dir = tempfile::tempdir().unwrap();
    // Parent: translate (10, 0, 0), scale 2. Child: rotate 90° about +y (quaternion
    // [0, sin 45°, 0, cos 45°]), draws the mesh. A second root draws it untransformed
    // but mirrored (scale x = -1: the winding must be reversed to keep the normal).
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let nodes = format!(
        r#"{{"children": [1, 2], "translation": [10, 0, 0], "scale": [2, 2, 2]}},
           {{"mesh": 0, "rotation": [0, {s}, 0, {s}]}},
           {{"mesh": 0, "scale": [-1, 1, 1]}}"#
    );
    let p = write(dir.path(), "h.gltf", embedded(&nodes, "").as_bytes());
    let m = load_gltf(&p).unwrap().model;
    assert_eq!(m.vertices.len(), 6);
    // Child: world = T · S · R. Vertex (1, 0, 0) → R → (0, 0, -1) → S → (0, 0, -2) → T.
    let v1 = Vec3::from(m.vertices[1].pos);
    assert!(close(v1, Vec3::new(10.0, 0.0, -2.0)), "{v1}");
    let v2 = Vec3::from(m.vertices[2].pos);
    assert!(close(v2, Vec3::new(10.0, 2.0, 0.0)), "{v2}");
    // Its normal: +z rotated 90° about y = +x.
    assert!(close(Vec3::from(m.vertices[0].normal), Vec3::X));
    // The mirrored copy: (1, 0, 0) → (-1, 0, 0) → (8, 0, 0) after the parent; the face
    // normal stays the geometric one of the mirrored triangle (+z), not -z.
    let w1 = Vec3::from(m.vertices[4].pos);
    assert!(close(w1, Vec3::new(8.0, 0.0, 0.0)), "{w1}");
    assert!(close(Vec3::from(m.vertices[3].normal), Vec3::Z));
    assert_eq!(m.submeshes.len(), 2);
}

#[test]
fn perspective_camera_and_spot_light_from_nodes() {
    let dir = tempfile::tempdir().unwrap();
    // Camera at (0, 1, 5) looking along -z; spot at (0, 3, 0) rotated -90° about x so
    // its -z axis points down (-y).
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let nodes = format!(
        r#"{{"mesh": 0, "children": [1, 2]}},
           {{"camera": 0, "translation": [0, 1, 5]}},
           {{"translation": [0, 3, 0], "rotation": [{neg}, 0, 0, {s}],
             "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}"#,
        neg = -s
    );
    let extra = r#",
  "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1, "zfar": 100}}],
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"type": "spot", "color": [1, 0.5, 0.25], "intensity": 12,
     "spot": {"innerConeAngle": 0, "outerConeAngle": 0.5}}]}}"#;
    let p = write(dir.path(), "cam.gltf", embedded(&nodes, extra).as_bytes());
    let scene = load_gltf_scene(&p).unwrap_or_else(|e| panic!("{e}"));
    let c = &scene.camera;
    assert!(close(c.eye, Vec3::new(0.0, 1.0, 5.0)), "{:?}", c.eye);
    assert!(close((c.target - c.eye).normalize(), Vec3::NEG_Z));
    assert!((c.fov_y_deg - 0.7f32.to_degrees()).abs() < 1e-4);
    assert_eq!((c.near, c.far), (0.1, 100.0));
    assert_eq!(scene.lights.len(), 1);
    let l = &scene.lights[0];
    assert!(close(l.position, Vec3::new(0.0, 3.0, 0.0)));
    assert_eq!(l.intensity, 12.0, "1 cd = 1 W/sr");
    assert_eq!(l.color, Vec3::new(1.0, 0.5, 0.25));
    let LightKind::Spot {
        direction: axis,
        inner_deg: inner,
        outer_deg: outer,
    } = l.kind
    else {
        panic!("expected a spot light, got {:?}", l.kind);
    };
    assert!(close(axis, Vec3::NEG_Y), "{axis}");
    assert!((outer - 0.5f32.to_degrees()).abs() < 1e-4);
    // A zero inner angle becomes the smallest the renderer takes.
    assert!(inner > 0.0 && inner <= 0.011, "{inner}");
}

#[test]
fn directional_light_from_a_node_in_lux() {
    let dir = tempfile::tempdir().unwrap();
    // Rotated -90° about x: the node's -z, the way the light travels, points down.
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let nodes = format!(
        r#"{{"mesh": 0, "children": [1]}},
           {{"translation": [4, 9, 1], "rotation": [{neg}, 0, 0, {s}],
             "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}"#,
        neg = -s
    );
    let extra = r#",
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"type": "directional", "color": [1, 0.9, 0.8], "intensity": 2.5}]}}"#;
    let p = write(dir.path(), "sun.gltf", embedded(&nodes, extra).as_bytes());
    let scene = load_gltf_scene(&p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.lights.len(), 1, "loaded, not skipped");
    let l = &scene.lights[0];
    let LightKind::Directional { direction } = l.kind else {
        panic!("expected a directional light, got {:?}", l.kind);
    };
    assert!(close(direction, Vec3::NEG_Y), "{direction}");
    assert_eq!(l.intensity, 2.5, "1 lx = 1 W/m²");
    assert_eq!(l.color, Vec3::new(1.0, 0.9, 0.8));
    // The node's position means nothing for a sun.
    assert_eq!(l.position, Vec3::ZERO);
}

#[test]
fn point_light_and_defaults_without_camera() {
    let dir = tempfile::tempdir().unwrap();
    let nodes = r#"{"mesh": 0, "children": [1]},
           {"translation": [0.2, 0.3, 2], "extensions": {"KHR_lights_punctual": {"light": 0}}}"#;
    let extra = r#",
  "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 3}]}}"#;
    let p = write(dir.path(), "pt.gltf", embedded(nodes, extra).as_bytes());
    let scene = load_gltf_scene(&p).unwrap();
    assert_eq!(scene.lights[0].kind, LightKind::Point);
    assert!(close(scene.lights[0].position, Vec3::new(0.2, 0.3, 2.0)));
    // No camera: one framing the triangle from +z, looking at its bounds' centre.
    let c = &scene.camera;
    assert!(close(c.target, Vec3::new(0.5, 0.5, 0.0)), "{:?}", c.target);
    assert!(c.eye.z > 1.0 && c.near > 0.0 && c.far > c.near);
}

#[test]
fn two_lights_load_in_traversal_order() {
    let dir = tempfile::tempdir().unwrap();
    let nodes = r#"{"mesh": 0, "children": [1, 2]},
           {"translation": [0, 1, 0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
           {"translation": [0, 2, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}}"#;
    let extra = r#",
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"type": "point", "intensity": 3, "name": "key"}, {"type": "point", "intensity": 1}]}}"#;
    let p = write(dir.path(), "two.gltf", embedded(nodes, extra).as_bytes());
    let scene = load_gltf_scene(&p).unwrap_or_else(|e| panic!("{e}"));
    // Node order, not the order of the extension's light array.
    let got: Vec<(f32, f32)> = scene
        .lights
        .iter()
        .map(|l| (l.position.y, l.intensity))
        .collect();
    assert_eq!(got, [(1.0, 1.0), (2.0, 3.0)]);
}

#[test]
fn unsupported_primitive_modes_are_skipped() {
    let dir = tempfile::tempdir().unwrap();
    // The same mesh twice: as triangles and as points (mode 0); only the triangles stay.
    let json = embedded(r#"{"mesh": 0}"#, "").replace(
        r#""indices": 1}]"#,
        r#""indices": 1}, {"attributes": {"POSITION": 0}, "mode": 0}]"#,
    );
    let p = write(dir.path(), "modes.gltf", json.as_bytes());
    let m = load_gltf(&p).unwrap().model;
    assert_eq!(m.indices.len(), 3);
    // Points only: no triangles is an error, not an empty scene.
    let only_points =
        embedded(r#"{"mesh": 0}"#, "").replace(r#", "indices": 1}"#, r#", "mode": 0}"#);
    let p = write(dir.path(), "points.gltf", only_points.as_bytes());
    let e = load_gltf(&p).unwrap_err().to_string();
    assert!(e.contains("no triangles"), "{e}");
}

#[test]
fn malformed_files_are_errors_naming_the_json_pointer() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, String, &[&str])] = &[
        (
            "type.gltf",
            embedded(r#"{"mesh": 0}"#, "").replace(r#""POSITION": 0"#, r#""POSITION": "x""#),
            &["/meshes/0/primitives/0/attributes"],
        ),
        (
            "index.gltf",
            embedded(r#"{"mesh": 7}"#, ""),
            &["/nodes/0/mesh"],
        ),
        (
            "range.gltf",
            embedded(r#"{"mesh": 0}"#, "").replace(
                r#""count": 3, "type": "SCALAR""#,
                r#""count": 30, "type": "SCALAR""#,
            ),
            &["/accessors/1", "index accessor", "outside buffer view 1"],
        ),
        ("json.gltf", "{ not json".to_owned(), &["not valid JSON"]),
        (
            "cycle.gltf",
            embedded(r#"{"mesh": 0, "children": [0]}"#, ""),
            &["/nodes/0", "reached twice"],
        ),
        ("trunc.glb", "glTF\u{2}\0\0\0".to_owned(), &["binary glTF"]),
    ];
    for (name, text, parts) in cases {
        let p = write(dir.path(), name, text.as_bytes());
        match load_gltf(&p) {
            Err(e @ SceneError::Model { .. }) => {
                let e = e.to_string();
                assert!(e.contains(name), "{e}");
                for part in *parts {
                    assert!(e.contains(part), "{name}: {e:?} lacks {part:?}");
                }
            }
            other => panic!("{name}: expected a model error, got {other:?}"),
        }
    }
}

#[test]
fn toml_scene_references_a_gltf_model_with_a_transform() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "tri.gltf",
        embedded(r#"{"mesh": 0}"#, "").as_bytes(),
    );
    let toml = "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\nfov = 40\n\
                [[light]]\ntype = \"point\"\nposition = [0, 0, 3]\nintensity = 5\n\
                [[model]]\npath = \"tri.gltf\"\ntranslate = [1, 2, 3]\nscale = 2\n\
                [display]\nexposure = 2.5\ntonemap = \"aces\"\n";
    let p = write(dir.path(), "s.toml", toml.as_bytes());
    let loaded = load(p.to_str().unwrap(), dir.path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.scene.vertices[1].pos, [3.0, 2.0, 3.0]);
    assert_eq!(loaded.display.exposure, Some(2.5));
    assert_eq!(loaded.display.tonemap, Some(bounce::output::Tonemap::Aces));
}

#[test]
fn cornell_box_conversion_loads_with_a_warning_not_a_panic() {
    let p = assets_dir().join("gltf/CornellBox-Original.glb");
    if !p.is_file() {
        println!("skipping: {} not found", p.display());
        return;
    }
    // Its /materials/1/emissiveFactor holds nulls and /materials/7's exceeds 1: both are
    // ignored (with a warning naming the pointer) since emission is not rendered.
    let m = load_gltf(&p).unwrap_or_else(|e| panic!("{e}")).model;
    assert_eq!(m.indices.len() / 3, 36);
}

/// (glb, obj) pairs of the shared assets.
const PAIRS: &[(&str, &str)] = &[
    (
        "gltf/CornellBox-Original.glb",
        "cornell-box-original/CornellBox-Original.obj",
    ),
    (
        "gltf/stanford-bunny.glb",
        "stanford-bunny/stanford-bunny.obj",
    ),
    ("gltf/car.glb", "car-muscle/car.obj"),
    ("gltf/windmill.glb", "windmill/windmill.obj"),
    ("gltf/sponza.glb", "sponza-dabrovic/sponza.obj"),
];

#[test]
fn shared_gltf_files_render_like_their_obj_originals() {
    let assets = assets_dir();
    let _g = device_lock();
    let ctx = context();
    let settings = bounce::renderer::Settings {
        width: 64,
        height: 64,
        shadow_map_size: 256,
        ..Default::default()
    };
    let mut compared = 0;
    for (glb, obj) in PAIRS {
        let (glb, obj) = (assets.join(glb), assets.join(obj));
        if !glb.is_file() || !obj.is_file() {
            println!("skipping {}: asset not found", glb.display());
            continue;
        }
        let reference = bounce::scene::load_obj_scene(&obj).unwrap();
        let mut scene = load_gltf_scene(&glb).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            scene.triangle_count(),
            reference.triangle_count(),
            "{}",
            glb.display()
        );
        // The same camera and light (the glTF files have none; both were framed from
        // their own bounds, which agree to rounding).
        scene.camera = reference.camera.clone();
        scene.lights = reference.lights.clone();
        // obj2gltf changes two albedo conventions: an OBJ without materials gets the OBJ
        // loader's 0.8 grey, while obj2gltf writes its own default (baseColorFactor 0.5);
        // a textured MTL material is Kd × map_Kd for the OBJ loader, while obj2gltf drops
        // Kd (baseColorFactor 1). Compare geometry, normals, UVs and textures under the
        // OBJ's albedo factors (matched by material name; texturing must agree).
        for m in &mut scene.materials {
            let r = reference
                .materials
                .iter()
                .find(|r| r.name == m.name)
                .unwrap_or_else(|| panic!("{}: material {} not in the OBJ", glb.display(), m.name));
            assert_eq!(
                m.texture.is_some(),
                r.texture.is_some(),
                "{}: {}",
                glb.display(),
                m.name
            );
            m.albedo = r.albedo;
        }
        let render = |s: &bounce::scene::Scene| {
            let r = bounce::app::render(&ctx, s, &settings, 1).unwrap();
            bounce::app::rgb(&r.images.hdr)
        };
        let reference_img = render(&reference);
        let e = bounce::eval::compare::compare(&render(&scene), &reference_img, 3, None).unwrap();
        // obj2gltf splits some quads along the other diagonal than the OBJ loader's fan
        // (car, windmill): shading is then interpolated across another edge. The 1 %
        // bound is checked on the file's own triangles where they agree with the OBJ's,
        // and otherwise with the OBJ's index buffer on the glTF's vertices (every vertex,
        // normal, UV, material, texture and submesh from the glTF loader); the raw
        // difference is printed and bounded loosely.
        let unoriented = |ix: &[u32]| -> std::collections::HashSet<[u32; 3]> {
            ix.chunks_exact(3)
                .map(|t| {
                    let mut t = [t[0], t[1], t[2]];
                    t.sort_unstable();
                    t
                })
                .collect()
        };
        let (ta, tb) = (unoriented(&scene.indices), unoriented(&reference.indices));
        let differ = ta.difference(&tb).count();
        println!(
            "{}: {e} ({differ} of {} triangles split differently)",
            glb.display(),
            ta.len()
        );
        if differ == 0 {
            assert!(
                e.rel_rmse < 0.01,
                "{}: rel RMSE {}",
                glb.display(),
                e.rel_rmse
            );
        } else {
            assert!(
                e.rel_rmse < 0.10,
                "{}: rel RMSE {}",
                glb.display(),
                e.rel_rmse
            );
            assert_eq!(scene.vertices.len(), reference.vertices.len());
            let mut same_split = scene.clone();
            same_split.indices = reference.indices.clone();
            let e2 = bounce::eval::compare::compare(&render(&same_split), &reference_img, 3, None)
                .unwrap();
            println!("{}: with the OBJ's triangulation: {e2}", glb.display());
            assert!(
                e2.rel_rmse < 0.01,
                "{}: rel RMSE {}",
                glb.display(),
                e2.rel_rmse
            );
        }
        compared += 1;
    }
    if compared == 0 {
        println!("skipping: no shared glTF assets under {}", assets.display());
    }
    assert_eq!(ctx.validation_message_count(), 0);
}

/// A glTF file with a directional light and two spots renders with all three: the direct
/// light of the triangle (z = 0, facing +z) drops when any one of them is turned off.
#[test]
fn a_sun_and_two_spots_from_gltf_all_light_the_image() {
    let dir = tempfile::tempdir().unwrap();
    // No rotation: every light travels along its node's -z, towards the triangle.
    let nodes = r#"{"mesh": 0, "children": [1, 2, 3]},
           {"translation": [0, 0, 2], "extensions": {"KHR_lights_punctual": {"light": 0}}},
           {"translation": [0.2, 0.2, 1], "extensions": {"KHR_lights_punctual": {"light": 1}}},
           {"translation": [0.6, 0.2, 1], "extensions": {"KHR_lights_punctual": {"light": 1}}}"#;
    let extra = r#",
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"type": "directional", "intensity": 0.5},
    {"type": "spot", "intensity": 1.0, "color": [1, 0.6, 0.3],
     "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.2}}]}}"#;
    let p = write(dir.path(), "three.gltf", embedded(nodes, extra).as_bytes());
    let scene = load_gltf_scene(&p).unwrap_or_else(|e| panic!("{e}"));
    let kinds: Vec<_> = scene
        .lights
        .iter()
        .map(|l| std::mem::discriminant(&l.kind))
        .collect();
    assert_eq!(scene.lights.len(), 3, "{:?}", scene.lights);
    assert_ne!(kinds[0], kinds[1], "a sun and spots");
    let ctx = gpu();
    let s = bounce::renderer::Settings {
        width: 48,
        height: 48,
        shadow_map_size: 64,
        view: bounce::renderer::View::Direct,
        ..Default::default()
    };
    let energy = |scene: &bounce::scene::Scene| -> f64 {
        let img = bounce::app::render(&ctx, scene, &s, 1)
            .expect("render")
            .images;
        img.hdr
            .chunks_exact(4)
            .map(|p| (p[0] + p[1] + p[2]) as f64)
            .sum()
    };
    let all = energy(&scene);
    for k in 0..3 {
        let mut off = scene.clone();
        off.lights[k].intensity = 0.0;
        let without = energy(&off);
        eprintln!("light {k} off: {:.3} of the direct light", without / all);
        assert!(
            without < 0.97 * all,
            "light {k} lights nothing: {without} of {all}"
        );
    }
}
