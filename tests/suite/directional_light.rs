//! Directional light (a sun): the orthographic shadow map and RSM fitted to the view and
//! snapped to its texels (`renderer::directional_view_proj`), the RSM flux of a texel
//! (irradiance × its area across the light), and shadows that do not swim as the camera
//! moves. Direct light against the ground truth: tests/suite/groundtruth.rs; shadow acne:
//! tests/suite/wide_spot.rs.

use crate::common::*;
use bounce::app::motion::MotionPath;
use bounce::app::render;
use bounce::eval::reference::groundtruth;
use bounce::renderer::{directional_view_proj, Settings, View};
use bounce::scene::{Camera, Light, LightKind, Material, Scene, Submesh, Vertex};
use glam::Vec3;

/// Appends the quad `o + s e1 + t e2` (s, t in [0, 1]) with normal e1 × e2.
fn quad(scene: &mut Scene, o: Vec3, e1: Vec3, e2: Vec3, albedo: f32) {
    let n = e1.cross(e2).normalize();
    let base = scene.vertices.len() as u32;
    for p in [o, o + e1, o + e1 + e2, o + e2] {
        scene.vertices.push(Vertex {
            pos: p.into(),
            normal: n.into(),
            uv: [0.0, 0.0],
        });
    }
    let first = scene.indices.len() as u32;
    scene.indices.extend([0, 1, 2, 0, 2, 3].map(|k| base + k));
    scene.materials.push(Material {
        name: format!("m{}", scene.materials.len()),
        albedo: Vec3::splat(albedo),
        texture: None,
    });
    let corners = [o, o + e1, o + e1 + e2, o + e2];
    scene.submeshes.push(Submesh {
        name: format!("q{}", scene.submeshes.len()),
        first_index: first,
        index_count: 6,
        material: scene.materials.len() - 1,
        bounds_min: corners.iter().fold(Vec3::INFINITY, |a, &p| a.min(p)),
        bounds_max: corners.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p)),
    });
}

/// A floor of albedo 0.5 at y = 0 from -h to h in x and z, facing up.
fn floor(scene: &mut Scene, h: f32) {
    let o = Vec3::new(-h, 0.0, -h);
    quad(scene, o, Vec3::Z * 2.0 * h, Vec3::X * 2.0 * h, 0.5);
}

/// A box of size `s` standing on the floor at `c` (five faces: no bottom).
fn pillar(scene: &mut Scene, c: Vec3, s: Vec3, albedo: f32) {
    let lo = c - Vec3::new(s.x, 0.0, s.z) * 0.5;
    let (x, y, z) = (Vec3::X * s.x, Vec3::Y * s.y, Vec3::Z * s.z);
    quad(scene, lo + y, z, x, albedo); // top
    quad(scene, lo, x, y, albedo); // -z
    quad(scene, lo + z, y, x, albedo); // +z
    quad(scene, lo, y, z, albedo); // -x
    quad(scene, lo + x, z, y, albedo); // +x
}

/// An empty scene seen from `eye` towards the origin, lit by a sun of irradiance 1
/// travelling along `dir`.
fn sunlit(eye: Vec3, dir: Vec3) -> Scene {
    let camera = Camera {
        eye,
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        near: 0.05,
        far: 200.0,
    };
    Scene {
        lights: vec![Light {
            position: Vec3::ZERO,
            kind: LightKind::Directional { direction: dir },
            intensity: 1.0,
            color: Vec3::ONE,
        }],
        ..Scene::empty(camera)
    }
}

#[test]
fn rsm_flux_sums_to_what_the_floor_intercepts() {
    // A 4 × 4 m floor of albedo 0.5, seen whole from above: the sum of the RSM's flux is
    // albedo × E × the floor's area across the light, 16 cos θ m², whatever the sun's
    // angle θ (a texel's flux is E × its area across the light, not across the floor).
    let ctx = gpu();
    let mut sums = Vec::new();
    for deg in [0.0f32, 60.0] {
        let th = deg.to_radians();
        let mut scene = sunlit(
            Vec3::new(0.0, 14.0, 0.5),
            Vec3::new(th.sin(), -th.cos(), 0.0),
        );
        floor(&mut scene, 2.0);
        let s = Settings {
            view: View::RsmFlux,
            ..sized(256, 256, 256)
        };
        let img = render(&ctx, &scene, &s, 1).expect("render").images;
        let sum: f64 = img.hdr.chunks_exact(4).map(|p| p[0] as f64).sum();
        let expected = 0.5 * 16.0 * th.cos() as f64;
        eprintln!("sun at {deg}°: RSM flux {sum:.4} W, expected {expected:.4} W");
        // Rasterized by texel centres: the floor's outline costs up to half a texel of its
        // 125-250 texels per side (measured: -0.8 % overhead, +0.02 % at 60°).
        assert!(
            (sum / expected - 1.0).abs() < 0.015,
            "sun at {deg}°: RSM flux {sum}, expected {expected}"
        );
        sums.push(sum);
    }
    assert!(
        sums[1] < 0.6 * sums[0],
        "tilting the sun must lower the flux"
    );
}

#[test]
fn the_sun_window_moves_by_whole_texels() {
    // A 40 m floor the camera sees a part of: as the camera moves, the window follows
    // it, but only by whole texels and at one texel size, so every world point keeps its
    // place within its texel (no swimming). Without the snapping the texel phase of a
    // fixed point would follow the camera's sub-texel moves.
    let dir = Vec3::new(0.3, -1.0, 0.2).normalize();
    let size = 512;
    let mut scene = sunlit(Vec3::new(0.0, 6.0, 4.0), dir);
    floor(&mut scene, 20.0);
    let points = [
        Vec3::ZERO,
        Vec3::new(1.3, 0.0, -0.7),
        Vec3::new(-2.1, 0.4, 1.9),
    ];
    let texel_coords = |s: &Scene| {
        let (m, texel) = directional_view_proj(s, dir, 1.0, size);
        let uv = points.map(|p| {
            let h = m * p.extend(1.0);
            (glam::Vec2::new(h.x, h.y) / h.w * 0.5 + 0.5) * size as f32
        });
        (m, texel, uv)
    };
    let (m0, t0, uv0) = texel_coords(&scene);
    let mut moved = 0;
    for (k, step) in [0.013f32, 0.071, 0.29, 0.55].iter().enumerate() {
        let mut s = scene.clone();
        let d = Vec3::new(*step, 0.0, -0.6 * step);
        s.camera.eye += d;
        s.camera.target += d;
        let (m, t, uv) = texel_coords(&s);
        assert_eq!(t, t0, "move {k}: the texel size changed");
        if m != m0 {
            moved += 1;
        }
        for (a, b) in uv0.iter().zip(&uv) {
            let shift = *b - *a;
            let off = (shift - shift.round()).abs().max_element();
            assert!(
                off < 2e-3,
                "move {k}: a world point moved {shift} texels, not a whole number"
            );
        }
    }
    assert!(
        moved >= 2,
        "the window never followed the camera ({moved} moves)"
    );
    // The window is fitted to the view: from close up it is smaller (by √2 steps), from
    // far away it is the scene's extent.
    scene.camera.eye = Vec3::new(0.0, 1.5, 1.0);
    let (_, near_texel, _) = texel_coords(&scene);
    let steps = (t0 / near_texel).log2() * 2.0;
    assert!(steps > 0.99, "close-up texel {near_texel} vs {t0}");
    assert!((steps - steps.round()).abs() < 1e-3, "{steps} half-octaves");
}

/// Mean over frames of RMS(I_k − I_{k−1}) of the direct image along an orbit, for the
/// GPU and for the ground truth, and the GPU's flicker against the truth's
/// (`eval::motion::flicker`), over the pixels that are geometry in both frames.
fn direct_change_along_an_orbit(
    scene: &Scene,
    w: u32,
    h: u32,
    frames: u32,
    deg: f32,
) -> (f64, f64, f64) {
    let ctx = gpu();
    let path = MotionPath::orbit(deg);
    let s = Settings {
        view: View::Direct,
        ..sized(w, h, 512)
    };
    let p = groundtruth::GtParams {
        spp: 2,
        seed: 1,
        filter: groundtruth::PixelFilter::Center,
    };
    let (mut gpu_frames, mut gt_frames, mut masks) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..frames {
        let mut at = scene.clone();
        path.place(scene, &mut at, i, frames);
        let img = render(&ctx, &at, &s, 1).expect("render").images;
        gpu_frames.push(
            img.hdr
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect::<Vec<f32>>(),
        );
        let gt = groundtruth::render(&at, w, h, &p, false);
        gt_frames.push(
            gt.direct
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect::<Vec<f32>>(),
        );
        masks.push(gt.mask);
    }
    let n = (w * h) as usize;
    let mask: Vec<bool> = (0..n).map(|k| masks.iter().all(|m| m[k])).collect();
    let change = |f: &[Vec<f32>]| {
        let mut sum = 0.0;
        for k in 1..f.len() {
            let (mut sq, mut m) = (0.0f64, 0usize);
            for p in (0..n).filter(|&p| mask[p]) {
                for c in 0..3 {
                    let d = (f[k][3 * p + c] - f[k - 1][3 * p + c]) as f64;
                    sq += d * d;
                    m += 1;
                }
            }
            sum += (sq / m.max(1) as f64).sqrt();
        }
        sum / (f.len() - 1) as f64
    };
    let flicker = bounce::eval::motion::flicker(&gpu_frames, &gt_frames, 3, &mask);
    (change(&gpu_frames), change(&gt_frames), flicker)
}

#[test]
fn shadows_do_not_swim_as_the_camera_orbits() {
    // A 40 m floor with pillars under a sun, the camera orbiting over part of it: the
    // window follows the camera (the_sun_window_moves_by_whole_texels), and the direct
    // image changes from frame to frame no more than the truth's does.
    let dir = Vec3::new(0.5, -0.8, 0.3).normalize();
    let mut scene = sunlit(Vec3::new(0.0, 4.0, 6.0), dir);
    floor(&mut scene, 20.0);
    for i in -2..=2 {
        for j in -2..=2 {
            let c = Vec3::new(i as f32 * 1.3, 0.0, j as f32 * 1.3);
            pillar(
                &mut scene,
                c,
                Vec3::new(0.25, 1.0 + 0.2 * (i + j + 4) as f32, 0.25),
                0.6,
            );
        }
    }
    let (gpu_change, gt_change, flicker) = direct_change_along_an_orbit(&scene, 96, 64, 8, 8.0);
    let ratio = gpu_change / gt_change;
    eprintln!(
        "pillars orbit: direct change per frame {gpu_change:.5} (truth {gt_change:.5}), \
         ratio {ratio:.3}, flicker {flicker:.4}"
    );
    assert!(gt_change > 0.0, "the truth must change along the orbit");
    assert!(
        ratio < 1.2,
        "the direct image changes {ratio:.3}× the truth's"
    );
}

#[test]
#[ignore = "long tier: sponza-sun orbit, 16 frames at 192×128 with a ground truth per frame"]
fn sponza_sun_shadows_do_not_swim() {
    let Some(scene) = scene_with_shared_assets("sponza-sun.toml", "sponza-dabrovic") else {
        return;
    };
    let (gpu_change, gt_change, flicker) = direct_change_along_an_orbit(&scene, 192, 128, 16, 20.0);
    let ratio = gpu_change / gt_change;
    eprintln!(
        "sponza-sun orbit: direct change per frame {gpu_change:.5} (truth {gt_change:.5}), \
         ratio {ratio:.3}, flicker {flicker:.4}"
    );
    assert!(
        ratio < 1.2,
        "the direct image changes {ratio:.3}× the truth's"
    );
}

#[test]
fn degenerate_scenes_get_a_finite_window() {
    let dir = Vec3::new(0.2, -1.0, 0.1).normalize();
    let finite = |s: &Scene, what: &str| {
        let (m, texel) = directional_view_proj(s, dir, 1.5, 256);
        assert!(
            m.is_finite() && texel.is_finite() && texel > 0.0,
            "{what}: {m} {texel}"
        );
        texel
    };
    // No geometry: the unit box stands in.
    finite(&sunlit(Vec3::new(0.0, 2.0, 3.0), dir), "empty scene");
    // All geometry at one point: the window's floor, 1e-5 of the coordinates (1e-12 at
    // the origin), so that f32 tells its edges and its depth range apart.
    for at in [Vec3::splat(0.5), Vec3::ZERO, Vec3::splat(3e4)] {
        let mut point = sunlit(Vec3::new(0.0, 2.0, 3.0), dir);
        quad(&mut point, at, Vec3::ZERO, Vec3::ZERO, 0.5);
        let t = finite(&point, &format!("a point at {at}"));
        let bound = 2e-5 * at.max_element().max(1e-7);
        assert!(t * 256.0 <= bound, "a point at {at}: texel {t}");
    }
    // A camera that sees none of the scene gets the scene's whole extent, as a camera that
    // sees all of it does; a camera of almost no field of view (corner rays parallel to
    // the box's slabs in f32) sees a sliver.
    let mut ground = sunlit(Vec3::new(0.0, 30.0, 0.1), dir);
    floor(&mut ground, 2.0);
    let whole = finite(&ground, "the whole floor in view");
    let mut away = ground.clone();
    away.camera.target = Vec3::new(0.0, 60.0, 0.2);
    assert_eq!(finite(&away, "looking away"), whole);
    let mut narrow = ground.clone();
    narrow.camera.fov_y_deg = 1e-10;
    assert!(finite(&narrow, "no field of view") < whole);
}
