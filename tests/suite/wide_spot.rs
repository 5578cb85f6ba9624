//! Wide cones (`--wide-spot cube|single`, `Settings::wide_spot`): a spot wider than
//! `WIDE_SPOT_DEG` renders its shadow map and RSM as the point light's cube faces with its
//! cone falloff, skipping the faces outside the cone; and the shadow bias taken from the
//! texel footprint (`direct_light.frag`). cornell-box (inner 55°, outer 80°) is the scene.

use crate::common::*;
use bounce::app::render;
use bounce::eval::reference::groundtruth;
use bounce::renderer::{FrameImages, Renderer, Settings, View, WideSpot};
use bounce::scene::{LightKind, Scene};
use glam::Vec3;

fn cornell() -> Option<Scene> {
    scene_with_shared_assets("cornell-box.toml", "cornell-box-original")
}

fn settings(size: u32, wide_spot: WideSpot, view: View) -> Settings {
    Settings {
        width: size,
        height: size,
        wide_spot,
        view,
        ..Settings::default()
    }
}

fn render_one(scene: &Scene, s: &Settings) -> FrameImages {
    let ctx = gpu();
    render(&ctx, scene, s, 1).expect("render").images
}

/// Relative RMSE of the GPU direct light against the ground truth's on interior pixels
/// (no silhouette or crease within 2 pixels) that are fully lit with fully lit neighbours
/// (as tests/suite/groundtruth.rs), and the number of pixels.
fn direct_error(gpu: &FrameImages, gt: &groundtruth::GroundTruth, size: u32) -> (f64, usize) {
    lit_interior_direct_error(&gpu.hdr, gt, size)
}

#[test]
fn cornell_box_direct_light_matches_the_ground_truth_on_unshadowed_pixels() {
    let Some(scene) = cornell() else { return };
    let size = 128;
    let gt = ground_truth(&scene, size);
    let mut rel = Vec::new();
    for mode in [WideSpot::Cube, WideSpot::Single] {
        let gpu = render_one(&scene, &settings(size, mode, View::Direct));
        let (e, n) = direct_error(&gpu, &gt, size);
        eprintln!("cornell-box {mode:?}: direct rel RMSE {e:.5} over {n} unshadowed pixels");
        // The floor, the walls' lower parts and the boxes' tops: ~18 % of the image.
        assert!(
            n > size as usize * size as usize / 8,
            "too few pixels ({n})"
        );
        rel.push(e);
    }
    assert!(
        rel[0] < 0.02,
        "cube: direct rel RMSE {} (bound 2 %)",
        rel[0]
    );
}

/// Floor regions (world points, 5×5-pixel windows at 128²) in the shadow of the short box
/// (right, front) and of the tall box (left, back), and a lit floor region between them.
const SHORT_BOX_SHADOW: Vec3 = Vec3::new(0.85, 0.0, 0.5);
const TALL_BOX_SHADOW: Vec3 = Vec3::new(-0.9, 0.0, -0.75);
const LIT_FLOOR: Vec3 = Vec3::new(-0.25, 0.0, 0.55);

#[test]
fn cornell_box_shadows_are_present_with_cube_faces() {
    let Some(scene) = cornell() else { return };
    let size = 128;
    // The regions are what they claim: the ground truth's shadow rays agree.
    let gt = ground_truth(&scene, size);
    let vis = |p: Vec3| {
        let (x, y) = bounce::renderer::project_to_pixel(&scene, size, size, p).unwrap();
        let (x, y) = (x as i32, y as i32);
        let mut v = Vec::new();
        for dy in -2..=2 {
            for dx in -2..=2 {
                v.push(gt.light_visibility[((y + dy) * size as i32 + x + dx) as usize]);
            }
        }
        v
    };
    assert!(vis(SHORT_BOX_SHADOW).iter().all(|&v| v == 0.0));
    assert!(vis(TALL_BOX_SHADOW).iter().all(|&v| v == 0.0));
    assert!(vis(LIT_FLOOR).iter().all(|&v| v == 1.0));
    for mode in [WideSpot::Cube, WideSpot::Single] {
        let img = render_one(&scene, &settings(size, mode, View::Direct));
        let lum = |p| luminance(world_mean(&scene, &img, p, 2));
        let (lit, short, tall) = (lum(LIT_FLOOR), lum(SHORT_BOX_SHADOW), lum(TALL_BOX_SHADOW));
        eprintln!(
            "{mode:?}: lit floor {lit:.4}, short box shadow {short:.4}, tall box shadow {tall:.4}"
        );
        assert!(lit > 0.05, "{mode:?}: the lit floor is dark ({lit})");
        if mode == WideSpot::Cube {
            assert!(
                short < 0.05 * lit,
                "short box's shadow missing: {short} vs {lit}"
            );
            assert!(
                tall < 0.05 * lit,
                "tall box's shadow missing: {tall} vs {lit}"
            );
        }
    }
}

#[test]
fn faces_outside_the_cone_are_not_rendered() {
    let Some(scene) = cornell() else { return };
    let ctx = gpu();
    let mut s = settings(64, WideSpot::Cube, View::Final);
    s.cache_light = false;
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    r.render_frame(&ctx, false).unwrap();
    // The spot points down (−Y, outer 80°): the +Y face (layer 2) is at least 125° from
    // the axis; the four side faces reach down to 45° and −Y holds the axis.
    assert_eq!(r.light_faces(), (6, 0b111011));
    assert_eq!(r.light_layers_rendered(), 0b111011);
    let skipped: Vec<_> = r
        .last_culling()
        .iter()
        .filter(|v| v.view.contains("outside the cone"))
        .collect();
    assert_eq!(skipped.len(), 1, "{:?}", r.last_culling());
    assert_eq!(skipped[0].view, "light face 2 (outside the cone)");
    assert_eq!(skipped[0].drawn_triangles, 0);
    drop(r);
    // Single: one map, no cube.
    s.wide_spot = WideSpot::Single;
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    r.render_frame(&ctx, false).unwrap();
    assert_eq!(r.light_faces(), (1, 1));
    assert_eq!(r.light_layers_rendered(), 1);
}

#[test]
fn skipped_faces_follow_the_cone() {
    // Pure geometry (no device): which faces a cone of each width and direction keeps.
    let mut scene = Scene::default_scene();
    let s = Settings::default();
    let spot = |dir: Vec3, outer: f32| LightKind::Spot {
        direction: dir,
        inner_deg: outer * 0.5,
        outer_deg: outer,
    };
    let faces = |scene: &mut Scene, kind| {
        scene.lights[0].kind = kind;
        bounce::renderer::cube_faces_rendered(scene, &s)
    };
    // Narrow (≤ 60°): one map, the mask is the single layer.
    assert!(!bounce::renderer::light_uses_cube(&scene, &s));
    assert_eq!(bounce::renderer::light_layers(&scene, &s), 1);
    // Straight down, 61°: −Y and the four sides (their lower edges are 45° off).
    assert_eq!(faces(&mut scene, spot(Vec3::NEG_Y, 61.0)), 0b111011);
    assert!(bounce::renderer::light_uses_cube(&scene, &s));
    // 89.9° down: +Y's nearest direction is 125.3° off → still skipped.
    assert_eq!(faces(&mut scene, spot(Vec3::NEG_Y, 89.9)), 0b111011);
    // Along +X at 61°: every face but −X.
    assert_eq!(faces(&mut scene, spot(Vec3::X, 61.0)), 0b111101);
    // Diagonal (down and +X and +Z): −X, +Y and −Z are > 90° off at their nearest.
    let d = Vec3::new(1.0, -1.0, 1.0).normalize();
    let m = faces(&mut scene, spot(d, 62.0));
    assert_eq!(m, 0b011001, "{m:#b}");
    // Single: never cube.
    let single = Settings {
        wide_spot: WideSpot::Single,
        ..Settings::default()
    };
    assert!(!bounce::renderer::light_uses_cube(&scene, &single));
    assert_eq!(bounce::renderer::light_layers(&scene, &single), 1);
    // The angle helper: 0 inside the face, 45° to the side faces' edge, 125.26° to the
    // opposite face's corners.
    let a = |u, f| bounce::renderer::cube_face_angle(u, f).to_degrees();
    assert!(a(Vec3::NEG_Y, 3) == 0.0);
    assert!((a(Vec3::NEG_Y, 0) - 45.0).abs() < 1e-6);
    assert!(
        (a(Vec3::NEG_Y, 2) - 125.264).abs() < 1e-3,
        "{}",
        a(Vec3::NEG_Y, 2)
    );
}

#[test]
fn a_narrow_spot_renders_the_same_with_either_switch() {
    // The switch acts only above WIDE_SPOT_DEG: the default scene's spot (outer < 60°)
    // renders bit-identically with cube and single.
    let scene = Scene::default_scene();
    let a = render_one(&scene, &settings(64, WideSpot::Cube, View::Final));
    let b = render_one(&scene, &settings(64, WideSpot::Single, View::Final));
    assert_not_blank(&a, "default scene");
    assert!(a.hdr == b.hdr, "the switch changed a narrow spot's image");
}

#[test]
fn single_keeps_the_one_map_uniforms() {
    // `single` is today's configuration: one layer, the spot's own frustum (the enclosing
    // square frustum of the cone, at most 85°) and its texel size; `cube` the six faces.
    let Some(scene) = cornell() else { return };
    let single =
        bounce::renderer::frame_uniforms(&scene, &settings(64, WideSpot::Single, View::Final));
    let (vp, texel) = bounce::renderer::light_view_proj(&scene, 1.0, 512);
    assert_eq!(single.light_layers.x, 1);
    assert_eq!(single.light_view_proj, vp);
    assert_eq!(single.face_view_proj[0], vp);
    assert_eq!(single.spot_cos[0].w, texel);
    let cube = bounce::renderer::frame_uniforms(&scene, &settings(64, WideSpot::Cube, View::Final));
    let faces = bounce::renderer::cube_face_view_projs(&scene, scene.lights[0].position);
    assert_eq!(cube.modes.z, bounce::shared::LIGHT_SPOT);
    assert_eq!(cube.light_layers.x, bounce::shared::CUBE_FACES);
    assert_eq!(cube.face_view_proj[..6], faces);
    assert_eq!(cube.spot_cos[0].w, 2.0 / 512.0);
}

/// Lit floor pixels (direct > 0 without shadows) whose shadowed direct light is below
/// 99 % of the unshadowed: shadow acne. Returns (acne pixels, lit pixels).
fn acne(scene: &Scene, s: &Settings) -> (usize, usize) {
    let shadowed = render_one(scene, s);
    let open = render_one(
        scene,
        &Settings {
            shadows: false,
            ..s.clone()
        },
    );
    let (mut bad, mut lit) = (0, 0);
    for (a, b) in shadowed.hdr.chunks_exact(4).zip(open.hdr.chunks_exact(4)) {
        if b[0] > 1e-4 {
            lit += 1;
            if a[0] < 0.99 * b[0] {
                bad += 1;
            }
        }
    }
    (bad, lit)
}

/// Direct light alone (no SSAO, no indirect) at 96² with cube faces: the acne tests' view.
fn direct_only() -> Settings {
    let mut s = settings(96, WideSpot::Cube, View::Direct);
    s.ssao.enabled = false;
    s.indirect.enabled = false;
    s
}

/// Asserts that `scene` with `s` lights more than `min_lit` floor pixels and that none of
/// them has shadow acne (`what` names the case); the number of lit pixels.
fn assert_no_acne(scene: &Scene, s: &Settings, what: &str, min_lit: usize) -> usize {
    let (bad, lit) = acne(scene, s);
    eprintln!("{what}: {bad} acne pixels of {lit} lit");
    assert!(lit > min_lit, "{what}: too few lit pixels ({lit})");
    assert!(
        bad == 0,
        "{what}: {bad} of {lit} lit pixels have shadow acne"
    );
    lit
}

#[test]
fn grazing_floor_has_no_acne() {
    // The light 0.6 m above the floor, 12 m from the camera's target: the floor is lit at
    // 3°-10° from grazing — where a fixed bias either leaves acne or grows large. The
    // footprint bias (direct_light.frag) must leave every lit pixel unshadowed (nothing
    // occludes the floor), for a single spot map (narrow spot), a wide spot's cube faces
    // and a point light.
    let down = Vec3::new(12.0, -0.6, 0.0).normalize();
    let kinds = [
        (
            "narrow spot",
            LightKind::Spot {
                direction: down,
                inner_deg: 20.0,
                outer_deg: 30.0,
            },
        ),
        (
            "wide spot (cube)",
            LightKind::Spot {
                direction: down,
                inner_deg: 60.0,
                outer_deg: 75.0,
            },
        ),
        ("point light", LightKind::Point),
        // A sun at 3° from grazing: orthographic, every ray along `down`.
        (
            "directional light",
            LightKind::Directional { direction: down },
        ),
    ];
    for (what, kind) in kinds {
        let scene = floor_scene(kind, Vec3::new(-12.0, 0.6, 0.0));
        let mut s = direct_only();
        let lit = assert_no_acne(&scene, &s, what, 96 * 96 / 3);
        // Provoked: without the normal offset (K = 0) the same floor has acne, so the
        // bias is what removes it.
        s.shadow_normal_offset = 0.0;
        let (bad0, _) = acne(&scene, &s);
        eprintln!("{what}: K = 0: {bad0} acne pixels");
        assert!(
            bad0 > lit / 100,
            "{what}: no acne even without the offset ({bad0})"
        );
    }
}

#[test]
fn a_floor_facing_the_axis_has_no_acne() {
    // A spot straight above the floor: the floor faces the map's axis, so the footprint
    // offset is 0 there and only the rasterizer's constant bias (rsm.rs DEPTH_BIAS)
    // separates the stored from the looked-up depth of the same plane. Single map
    // (outer 50°) and cube faces (outer 80°, the -Y face and the four sides).
    for outer in [50.0, 80.0] {
        let kind = LightKind::Spot {
            direction: Vec3::NEG_Y,
            inner_deg: outer - 10.0,
            outer_deg: outer,
        };
        let scene = floor_scene(kind, Vec3::new(0.0, 3.0, 0.0));
        let what = format!("overhead spot, outer {outer}°");
        assert_no_acne(&scene, &direct_only(), &what, 96 * 96 / 4);
    }
    // A sun straight above: the orthographic map's depth is constant over the floor.
    let sun = LightKind::Directional {
        direction: Vec3::NEG_Y,
    };
    assert_no_acne(
        &floor_scene(sun, Vec3::ZERO),
        &direct_only(),
        "overhead sun",
        96 * 96 / 2,
    );
}
