//! Shared helpers for the integration tests: one Vulkan device at a time (the Debian
//! validation layer 1.3.239 can crash when devices are created in parallel threads),
//! validation + synchronization validation always on, and image-region statistics.
#![allow(dead_code)]

pub mod cli;

use bounce::gpu::{Context, ContextOptions};
use bounce::renderer::{project_to_pixel, FrameImages};
use bounce::scene::Scene;
use glam::{Mat3, Vec3};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

static DEVICE_LOCK: Mutex<()> = Mutex::new(());

/// Serialize every test that touches Vulkan.
pub fn device_lock() -> MutexGuard<'static, ()> {
    DEVICE_LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// A validated context (lavapipe on CI). Fails the test if the layer is missing.
pub fn context() -> Context {
    // Every renderer the tests create counts NaN/Inf in every intermediate buffer and fails
    // the frame naming the buffer (the renderer reads this when it is created).
    std::env::set_var("BOUNCE_CHECK_FINITE", "1");
    // Validation messages are logged at warn/error: show them in the test output.
    let _ = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .is_test(true)
        .try_init();
    let opts = ContextOptions {
        validation: true,
        ..Default::default()
    };
    Context::new(&opts).expect("Vulkan context with VK_LAYER_KHRONOS_validation")
}

/// The end of every in-process GPU test (after every owner was dropped): asserts that every
/// Vulkan object made through the backend was destroyed and gpu-allocator holds nothing, then drops the context and
/// asserts zero validation messages over its whole life, including those the layer emits
/// at vkDestroyDevice / vkDestroyInstance (leaked objects).
pub fn finish(ctx: Context) {
    // Owners retire their objects when dropped; the wait destroys them.
    ctx.wait_idle().expect("vkDeviceWaitIdle");
    assert_eq!(
        ctx.retired_pending(),
        0,
        "retired objects left after wait_idle"
    );
    assert_eq!(
        ctx.live_object_count(),
        0,
        "Vulkan objects still alive at the end of the test"
    );
    assert_eq!(
        ctx.allocation_report().1,
        0,
        "gpu-allocator allocations still alive: {:?}",
        ctx.allocation_names()
    );
    let counter = ctx.validation_counter();
    drop(ctx);
    assert_eq!(
        counter.count(),
        0,
        "validation messages (see the log above), counted after the device was destroyed"
    );
}

/// The device lock and a validated context for one test, checked when the test ends:
/// dropped after everything the test made from it (declared first, dropped last), it runs
/// `finish` (no live object, no allocation, zero validation messages). When the test is
/// already failing, it only releases the device (a second panic would abort the run).
pub struct Gpu {
    ctx: Option<Context>,
    _lock: MutexGuard<'static, ()>,
}

/// Lock the device and make a validated context (see `Gpu`).
pub fn gpu() -> Gpu {
    let lock = device_lock();
    Gpu {
        ctx: Some(context()),
        _lock: lock,
    }
}

impl std::ops::Deref for Gpu {
    type Target = Context;
    fn deref(&self) -> &Context {
        self.ctx.as_ref().expect("context taken")
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        if let Some(ctx) = self.ctx.take() {
            if !std::thread::panicking() {
                finish(ctx);
            }
        }
    }
}

/// The ground truth the direct-light comparisons use: 2 paths per pixel through each
/// pixel's centre (no pixel filter, so that edges match the rasterizer's coverage), seed 1.
pub fn ground_truth(scene: &Scene, size: u32) -> bounce::eval::reference::groundtruth::GroundTruth {
    bounce::eval::reference::groundtruth::render(
        scene,
        size,
        size,
        &bounce::eval::reference::groundtruth::GtParams {
            spp: 2,
            seed: 1,
            filter: bounce::eval::reference::groundtruth::PixelFilter::Center,
        },
        false,
    )
}

/// The thesis' model and algorithm at `w × h` with an `rsm`² RSM: the tests that measure
/// Eq. 1-3, the exact model and the interpolation as the thesis has them (the techniques
/// beyond it: tests/suite/indirect_techniques.rs).
pub fn thesis_settings(w: u32, h: u32, rsm: u32) -> bounce::renderer::Settings {
    sized(w, h, rsm).without_techniques()
}

/// The default settings at `w × h` with an `rsm`² shadow map / RSM.
pub fn sized(w: u32, h: u32, rsm: u32) -> bounce::renderer::Settings {
    bounce::renderer::Settings {
        width: w,
        height: h,
        shadow_map_size: rsm,
        ..Default::default()
    }
}

/// `BOUNCE_REQUIRE_ASSETS=1` (set by `.ci/run`) turns every skip for a missing asset or
/// a missing X server into a failure.
pub fn assets_required() -> bool {
    std::env::var("BOUNCE_REQUIRE_ASSETS").is_ok_and(|v| !v.is_empty() && v != "0")
}

/// Skip a test for a missing prerequisite (prints why), or fail it with
/// `BOUNCE_REQUIRE_ASSETS=1`.
pub fn skip(why: &str) {
    assert!(
        !assets_required(),
        "BOUNCE_REQUIRE_ASSETS=1 and {why}: this test may not be skipped"
    );
    eprintln!("skipped: {why}");
}

/// A regression bound, not an accuracy claim (accuracy is the bench's, against ground
/// truth): the value measured on lavapipe when the test was written, + 25 %. Each call
/// site states the measured value.
pub fn regression_bound(measured: f64) -> f64 {
    measured * 1.25
}

pub fn assets_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets")
}

pub fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// The scene file `scenes/<toml>` loaded against the shared assets, or None (after
/// `skip`) when `needs`, a path under the shared assets, is absent.
pub fn scene_with_shared_assets(toml: &str, needs: &str) -> Option<Scene> {
    let needed = assets_dir().join(needs);
    if !needed.exists() {
        skip(&format!(
            "{} not found (the shared assets are absent)",
            needed.display()
        ));
        return None;
    }
    let scene = bounce::scene::load_scene_file(&scenes_dir().join(toml), &assets_dir())
        .unwrap_or_else(|e| panic!("{toml}: {e}"));
    Some(scene)
}

/// The default scene with its spot light in front of the open room, aimed away from it:
/// the light's frustum holds no geometry.
pub fn default_scene_with_the_light_aimed_away() -> Scene {
    let mut scene = Scene::default_scene();
    scene.lights[0].position = Vec3::new(0.0, 1.0, 3.0);
    if let bounce::scene::LightKind::Spot { direction, .. } = &mut scene.lights[0].kind {
        *direction = Vec3::Z;
    }
    scene
}

/// One frame of `s` showing `view`.
pub fn render_view(
    ctx: &bounce::gpu::Context,
    scene: &Scene,
    s: &bounce::renderer::Settings,
    view: bounce::renderer::View,
) -> FrameImages {
    let s = bounce::renderer::Settings { view, ..s.clone() };
    bounce::app::render(ctx, scene, &s, 1)
        .expect("render")
        .images
}

/// Mean red channel of the RGBA pixels `v` where `m` is true.
pub fn mean_red(v: &[f32], m: &[bool]) -> f64 {
    let s: f64 = v
        .chunks_exact(4)
        .zip(m)
        .filter(|(_, &k)| k)
        .map(|(p, _)| p[0] as f64)
        .sum();
    s / m.iter().filter(|&&k| k).count().max(1) as f64
}

/// Mean linear RGB of the (2r+1)² window around pixel (x, y).
pub fn window_mean(img: &FrameImages, x: f32, y: f32, r: i32) -> Vec3 {
    let (cx, cy) = (x.floor() as i32, y.floor() as i32);
    let mut sum = Vec3::ZERO;
    let mut n = 0.0;
    for dy in -r..=r {
        for dx in -r..=r {
            let (px, py) = (cx + dx, cy + dy);
            assert!(
                px >= 0 && py >= 0 && (px as u32) < img.width && (py as u32) < img.height,
                "window ({x}, {y}) ± {r} leaves the image"
            );
            let i = 4 * (py as usize * img.width as usize + px as usize);
            sum += Vec3::new(img.hdr[i], img.hdr[i + 1], img.hdr[i + 2]);
            n += 1.0;
        }
    }
    sum / n
}

/// Mean linear RGB around the projection of world point `p`.
pub fn world_mean(scene: &Scene, img: &FrameImages, p: Vec3, r: i32) -> Vec3 {
    let (x, y) = project_to_pixel(scene, img.width, img.height, p).expect("point in front");
    window_mean(img, x, y, r)
}

pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// An oriented box: centre, full size, rotation about +y (degrees).
#[derive(Clone, Copy)]
pub struct Obb {
    pub center: Vec3,
    pub size: Vec3,
    pub yaw_deg: f32,
}

impl Obb {
    /// Does the segment a→b pass through the box (slab test in box space)?
    pub fn hits_segment(&self, a: Vec3, b: Vec3) -> bool {
        let inv = Mat3::from_rotation_y(-self.yaw_deg.to_radians());
        let la = inv * (a - self.center);
        let lb = inv * (b - self.center);
        let d = lb - la;
        let h = self.size * 0.5;
        let (mut t0, mut t1) = (0.0f32, 1.0f32);
        for k in 0..3 {
            if d[k].abs() < 1e-9 {
                if la[k].abs() > h[k] {
                    return false;
                }
            } else {
                let mut ta = (-h[k] - la[k]) / d[k];
                let mut tb = (h[k] - la[k]) / d[k];
                if ta > tb {
                    std::mem::swap(&mut ta, &mut tb);
                }
                t0 = t0.max(ta);
                t1 = t1.min(tb);
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }
}

pub fn default_boxes() -> [Obb; 2] {
    use bounce::scene::default::*;
    [
        Obb {
            center: SHORT_BOX_CENTER,
            size: SHORT_BOX_SIZE,
            yaw_deg: SHORT_BOX_YAW_DEG,
        },
        Obb {
            center: TALL_BOX_CENTER,
            size: TALL_BOX_SIZE,
            yaw_deg: TALL_BOX_YAW_DEG,
        },
    ]
}

/// Count of NaN/Inf values.
pub fn non_finite(values: &[f32]) -> usize {
    values.iter().filter(|v| !v.is_finite()).count()
}

/// Fails when an image is (nearly) empty, so comparisons cannot pass vacuously.
pub fn assert_not_blank(img: &FrameImages, what: &str) {
    let lit = img
        .hdr
        .chunks_exact(4)
        .filter(|p| p[0] + p[1] + p[2] > 1e-4)
        .count();
    let n = (img.width * img.height) as usize;
    assert!(
        lit * 4 > n,
        "{what}: only {lit} of {n} pixels are non-black"
    );
}

/// Search the default room's floor (at height `y`) for a point the camera sees (`seen`)
/// that is `shadowed` with a 5 cm margin against the penumbra, and a point within 25 cm of
/// it that is `lit` with the same margin.
pub fn floor_shadow_pair(
    y: f32,
    shadowed: &dyn Fn(Vec3) -> bool,
    lit: &dyn Fn(Vec3) -> bool,
    seen: &dyn Fn(Vec3) -> bool,
) -> Option<(Vec3, Vec3)> {
    let around = |p: Vec3, f: &dyn Fn(Vec3) -> bool| {
        [
            (0.0, 0.0),
            (0.05, 0.0),
            (-0.05, 0.0),
            (0.0, 0.05),
            (0.0, -0.05),
        ]
        .iter()
        .all(|&(dx, dz)| f(p + Vec3::new(dx, 0.0, dz)))
    };
    for i in 0..40 {
        for j in 0..40 {
            let p = Vec3::new(-0.9 + 0.045 * i as f32, y, -0.9 + 0.045 * j as f32);
            if !(around(p, shadowed) && around(p, seen)) {
                continue;
            }
            for (dx, dz) in [
                (0.2, 0.0),
                (-0.2, 0.0),
                (0.0, 0.2),
                (0.0, -0.2),
                (0.25, 0.0),
                (0.0, 0.25),
            ] {
                let q = p + Vec3::new(dx, 0.0, dz);
                if q.x.abs() < 0.9 && q.z.abs() < 0.9 && around(q, lit) && around(q, seen) {
                    return Some((p, q));
                }
            }
        }
    }
    None
}

/// Relative RMSE of a GPU direct-light image (`hdr`, RGBA, `size`²) against the ground
/// truth's direct light on interior pixels (no silhouette or crease within 2 pixels) that
/// are fully lit with fully lit neighbours (within 2 pixels), and the number of pixels:
/// where a shadow map and shadow rays must agree.
#[allow(dead_code)]
pub fn lit_interior_direct_error(
    hdr: &[f32],
    gt: &bounce::eval::reference::groundtruth::GroundTruth,
    size: u32,
) -> (f64, usize) {
    let interior = gt.interior_mask(2);
    let s = size as i32;
    let lit = |x: i32, y: i32| {
        (-2..=2).all(|dy| {
            (-2..=2).all(|dx| {
                let (u, v) = (x + dx, y + dy);
                u >= 0 && v >= 0 && u < s && v < s && {
                    let k = (v * s + u) as usize;
                    gt.light_visibility[k] == 1.0 && gt.direct[4 * k] > 0.0
                }
            })
        })
    };
    let (mut err, mut sig, mut n) = (0.0f64, 0.0f64, 0usize);
    for y in 0..s {
        for x in 0..s {
            let k = (y * s + x) as usize;
            if !(interior[k] && lit(x, y)) {
                continue;
            }
            for c in 0..3 {
                let (a, b) = (hdr[4 * k + c] as f64, gt.direct[4 * k + c] as f64);
                err += (a - b) * (a - b);
                sig += b * b;
            }
            n += 1;
        }
    }
    ((err / sig.max(1e-30)).sqrt(), n)
}

/// Bit-identical frames: every HDR value and the display image (`what` names the case).
pub fn assert_same(a: &FrameImages, b: &FrameImages, what: &str) {
    assert_eq!(a.hdr.len(), b.hdr.len());
    let diff = a
        .hdr
        .iter()
        .zip(&b.hdr)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    assert_eq!(diff, 0, "{what}: {diff} HDR values differ");
    assert_eq!(a.ldr, b.ldr, "{what}: display images differ");
}

/// The exact model and the sampled images of several settings that share it: the first
/// setting's `indirect_pair`, then the indirect irradiance of every other setting. For
/// tests that compare variants of how the gather samples (sample counts, fallback,
/// rotation, denoise) against one exact model: it depends on the scene, the size, the RSM
/// and visibility, not on those, so it is evaluated once instead of once per variant.
pub fn exact_and_sampled(
    ctx: &bounce::gpu::Context,
    scene: &Scene,
    variants: &[bounce::renderer::Settings],
) -> (bounce::app::IndirectPair, Vec<Vec<f32>>) {
    let first = &variants[0];
    for v in &variants[1..] {
        assert_eq!(
            (v.width, v.height, v.shadow_map_size, v.indirect.visibility),
            (
                first.width,
                first.height,
                first.shadow_map_size,
                first.indirect.visibility
            ),
            "variants of one exact model share its size, RSM and visibility"
        );
    }
    let pair = bounce::app::indirect_pair(ctx, scene, first, 32, |_, _| {}).expect("indirect pair");
    let rest = variants[1..]
        .iter()
        .map(|v| render_view(ctx, scene, v, bounce::renderer::View::Indirect).hdr)
        .collect();
    (pair, rest)
}

/// Relative RMSE (RGB) of `img` against the exact model of `pair`, on its geometry mask.
pub fn rel_vs_exact(img: &[f32], pair: &bounce::app::IndirectPair) -> f64 {
    bounce::eval::compare::compare(
        &bounce::app::rgb(img),
        &bounce::app::rgb(&pair.exact),
        3,
        Some(&pair.mask),
    )
    .expect("compare")
    .rel_rmse
}

/// A 40 × 40 m floor (albedo 0.5) lit by a light at `position`; the camera looks down at
/// the origin.
pub fn floor_scene(kind: bounce::scene::LightKind, position: glam::Vec3) -> bounce::scene::Scene {
    use bounce::scene::{Camera, Light, Material, Scene, Submesh, Vertex};
    use glam::Vec3;
    let camera = Camera {
        eye: Vec3::new(0.0, 6.0, 4.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        near: 0.05,
        far: 100.0,
    };
    let mut s = Scene {
        lights: vec![Light {
            position,
            kind,
            intensity: 200.0,
            color: Vec3::ONE,
        }],
        ..Scene::empty(camera)
    };
    let h = 20.0;
    for p in [
        Vec3::new(-h, 0.0, -h),
        Vec3::new(h, 0.0, -h),
        Vec3::new(h, 0.0, h),
        Vec3::new(-h, 0.0, h),
    ] {
        s.vertices.push(Vertex {
            pos: p.into(),
            normal: [0.0, 1.0, 0.0],
            uv: [0.0, 0.0],
        });
    }
    s.indices = vec![0, 2, 1, 0, 3, 2];
    s.materials.push(Material {
        name: "floor".into(),
        albedo: Vec3::splat(0.5),
        texture: None,
    });
    s.submeshes.push(Submesh {
        name: "floor".into(),
        first_index: 0,
        index_count: 6,
        material: 0,
        bounds_min: Vec3::new(-h, 0.0, -h),
        bounds_max: Vec3::new(h, 0.0, h),
    });
    s
}

/// Relative RMSE of the RGBA image `a` against `b` and the ratio of their means, on the
/// pixels where `b` has geometry (alpha > 1/2).
pub fn against_on_geometry(a: &[f32], b: &[f32]) -> (f64, f64) {
    let mask: Vec<bool> = b.chunks_exact(4).map(|p| p[3] > 0.5).collect();
    let rgb = bounce::app::rgb;
    let e = bounce::eval::compare::compare(&rgb(a), &rgb(b), 3, Some(&mask))
        .unwrap()
        .rel_rmse;
    let sum = |v: &[f32]| -> f64 {
        v.chunks_exact(4)
            .zip(&mask)
            .filter(|(_, &m)| m)
            .map(|(p, _)| (p[0] + p[1] + p[2]) as f64)
            .sum()
    };
    (e, sum(a) / sum(b))
}

/// A spot straight above a bare floor: every receiver (on the floor) sees every pixel
/// light edge-on (n_p.(x - x_p) = 0), so no RSM sample carries indirect light.
pub fn edge_on_floor_scene() -> bounce::scene::Scene {
    let kind = bounce::scene::LightKind::Spot {
        direction: glam::Vec3::NEG_Y,
        inner_deg: 30.0,
        outer_deg: 40.0,
    };
    floor_scene(kind, glam::Vec3::new(0.0, 3.0, 0.0))
}

/// `edge_on_floor_scene`'s indirect image (RGBA, `pixels` in all): the floor covers more
/// than half of it, and every pixel is exactly 0, finite (`what` names the image).
pub fn assert_finite_and_unlit(img: &[f32], pixels: usize, what: &str) {
    let geometry = img.chunks_exact(4).filter(|p| p[3] > 0.5).count();
    assert!(geometry > pixels / 2, "the floor covers {geometry} pixels");
    assert_eq!(non_finite(img), 0, "{what}");
    let lit = img
        .chunks_exact(4)
        .filter(|p| p[0] + p[1] + p[2] != 0.0)
        .count();
    assert_eq!(lit, 0, "{what}: {lit} pixels with indirect light");
}
