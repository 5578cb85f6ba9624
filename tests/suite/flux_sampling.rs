//! Flux importance sampling (`--flux-samples M`; passes/flux_sampling.rs,
//! indirect_common.glsl `gather_*_mis`): the gather with flux samples converges to the
//! exact model (Eq. 2 over every RSM texel) as M grows, also where the Eq. 3 disc cannot
//! reach (receivers outside a spot's frustum, a wide cone's cube faces); the draw is
//! cached with the RSM and redrawn per frame when accumulating; a light without flux
//! gives finite zeros; bad settings are refused.

use crate::common::*;
use bounce::app::rgb;
use bounce::passes::indirect::FluxCombine;
use bounce::renderer::frame_plan::PassStatus;
use bounce::renderer::{Renderer, Settings, View};
use bounce::scene::{LightKind, Scene};

/// The full-resolution gather (no interpolation, no denoise: the estimator alone) with
/// `disc` Eq. 3 samples and `flux` flux samples, combined by the balance heuristic (the
/// flux samples estimate every texel; `--flux-combine outside` is set where a test says).
fn settings(disc: u32, flux: u32) -> Settings {
    let mut s = Settings {
        width: 64,
        height: 64,
        shadow_map_size: 128,
        view: View::Indirect,
        ..Settings::default()
    };
    s.indirect.samples = disc;
    s.indirect.flux_samples = flux;
    s.indirect.flux_combine = FluxCombine::Balance;
    s.indirect.interpolation = false;
    s
}

/// One frame's indirect irradiance (RGBA) with `s`, and the exact model of that frame
/// when `exact` is set.
fn frame(scene: &Scene, s: Settings, exact: bool) -> (Vec<f32>, Option<Vec<f32>>) {
    let ctx = gpu();
    let flux = s.indirect.flux_samples;
    let mut r = Renderer::new(&ctx, scene, s).unwrap();
    assert_eq!(
        r.passes().iter().any(|p| p.name == "flux_sampling"),
        flux > 0 || scene.lights.len() > 1,
        "the flux pass runs exactly when --flux-samples > 0 or the scene has several lights"
    );
    r.render_frame(&ctx, true).unwrap();
    let img = r.read_images().unwrap().hdr;
    assert_eq!(non_finite(&img), 0, "non-finite irradiance");
    let exact = exact.then(|| r.exact_indirect(&ctx, 32, |_, _| {}).unwrap());
    (img, exact)
}

/// (disc, flux) → relative RMSE against the exact model on geometry pixels, for each
/// pair at `size`², printed. The exact model depends on the scene, the size and the RSM
/// only, so it is evaluated once, with the first frame that finds `exact` empty.
fn errors(
    scene: &Scene,
    what: &str,
    pairs: &[(u32, u32)],
    (size, radius, combine): (u32, f32, FluxCombine),
    exact: &mut Option<Vec<f32>>,
) -> Vec<f64> {
    let v: Vec<f64> = pairs
        .iter()
        .map(|&(d, f)| {
            let mut s = settings(d, f);
            (s.width, s.height) = (size, size);
            s.indirect.radius = radius;
            s.indirect.flux_combine = combine;
            let (img, e) = frame(scene, s, exact.is_none());
            let exact: &Vec<f32> = exact.get_or_insert_with(|| e.unwrap());
            let mask: Vec<bool> = exact.chunks_exact(4).map(|p| p[3] > 0.5).collect();
            bounce::eval::compare::compare(&rgb(&img), &rgb(exact), 3, Some(&mask))
                .unwrap()
                .rel_rmse
        })
        .collect();
    let rows: Vec<_> = pairs.iter().zip(&v).map(|(p, e)| (p.0, p.1, *e)).collect();
    eprintln!("{what}, {combine:?}: (disc, flux, rel RMSE vs the exact model) {rows:?}");
    v
}

#[test]
fn flux_samples_converge_to_the_exact_model() {
    // Measured (32², RSM 128): 16 + 64, 256, 1024 flux samples 0.177, 0.088, 0.0338; 256
    // disc samples 0.117, 192 + 64 0.081.
    flux_convergence(32, regression_bound(0.0338));
}

#[test]
#[ignore = "long tier: 64²"]
fn flux_samples_converge_to_the_exact_model_at_64() {
    // Measured (64², RSM 128): 16 + 64, 256, 1024 flux samples 0.203, 0.085, 0.033; 256
    // disc samples 0.116, 192 + 64 0.083.
    flux_convergence(64, 0.05);
}

/// The spot path (one layer, uv domain) at `size`²: the error against the exact model
/// halves from 64 to 1024 flux samples and ends below `bound`; MIS at 256 samples per
/// receiver beats the disc alone.
fn flux_convergence(size: u32, bound: f64) {
    let scene = Scene::default_scene();
    let e = errors(
        &scene,
        "default",
        &[(16, 64), (16, 256), (16, 1024), (256, 0), (192, 64)],
        (size, 1.0, FluxCombine::Balance),
        &mut None,
    );
    assert!(e[2] < 0.5 * e[0], "no convergence with M: {e:?}");
    assert!(e[2] < bound, "16 + 1024 samples: {:.4}", e[2]);
    // MIS at the same 256 samples per receiver beats the disc alone.
    assert!(e[4] < e[3], "192 disc + 64 flux vs 256 disc: {e:?}");
}

#[test]
fn several_lights_converge_to_their_exact_model() {
    // A spot and a point light (one layer and six cube faces): the flux samples span every
    // light's layers and the disc's density is its light's share times its own, so the
    // one gather (balance heuristic) converges to the exact model of both lights as M
    // grows. Measured (32², RSM 128): 16 + 64, 16 + 1024 flux samples 0.341, 0.0840; the
    // disc alone (256) 0.202.
    let mut scene = Scene::default_scene();
    let mut point = scene.lights[0].clone();
    point.kind = LightKind::Point;
    point.position = glam::Vec3::new(0.55, 1.55, -0.45);
    point.intensity = 0.8;
    scene.lights.push(point);
    let balance = errors(
        &scene,
        "spot + point",
        &[(16, 64), (16, 1024), (256, 0)],
        (32, 1.0, FluxCombine::Balance),
        &mut None,
    );
    assert!(
        balance[1] < 0.5 * balance[0],
        "no convergence with M: {balance:?}"
    );
    assert!(
        balance[1] < regression_bound(0.0840),
        "16 + 1024: {balance:?}"
    );
    assert!(
        balance[1] < balance[2],
        "16 + 1024 vs the disc's 256 alone: {balance:?}"
    );
}

#[test]
fn flux_samples_reach_what_the_disc_cannot() {
    // Measured (32², RSM 128): the disc alone 0.752, with 1024 flux samples 0.0277, and
    // --flux-combine outside 0.0199.
    flux_reach(32, regression_bound(0.0199));
}

#[test]
#[ignore = "long tier: 64²"]
fn flux_samples_reach_what_the_disc_cannot_at_64() {
    // Measured (64², RSM 128): the disc alone 0.741, with 1024 flux samples 0.030, and
    // --flux-combine outside 0.020.
    flux_reach(64, 0.05);
}

/// At `size`²: r_max = 0.3 of the map: receivers near the frustum's border and outside it
/// (the ceiling, upper walls; their pattern centred on the border texel) miss most of the
/// map, so the disc alone converges to the wrong sum; the flux samples do not, and with
/// `--flux-combine outside` the disc plus flux samples outside it end below `bound`.
fn flux_reach(size: u32, bound: f64) {
    let scene = Scene::default_scene();
    let pairs = [(1024, 0), (16, 1024)];
    let mut exact = None;
    let e = errors(
        &scene,
        "r_max 0.3",
        &pairs,
        (size, 0.3, FluxCombine::Balance),
        &mut exact,
    );
    assert!(e[1] < 0.5 * e[0], "flux vs a disc that misses: {e:?}");
    // --flux-combine outside: the flux samples estimate exactly what the disc misses, so
    // the disc's 1024 samples plus 256 outside it converge where the disc alone cannot.
    let e = errors(
        &scene,
        "r_max 0.3",
        &[(1024, 256)],
        (size, 0.3, FluxCombine::Outside),
        &mut exact,
    );
    assert!(e[0] < bound, "outside: {e:?}");
}

#[test]
fn outside_flux_samples_leave_a_disc_that_covers_everything_alone() {
    // A point light's disc with r_max = 1 covers the whole sphere: --flux-combine outside
    // drops every flux sample, and the image is the one without them, bit for bit.
    let mut scene = Scene::default_scene();
    scene.lights[0].kind = LightKind::Point;
    let ctx = gpu();
    let mut images = Vec::new();
    for flux in [0, 64] {
        let mut s = settings(64, flux);
        s.indirect.flux_combine = FluxCombine::Outside;
        let mut r = Renderer::new(&ctx, &scene, s).unwrap();
        r.render_frame(&ctx, true).unwrap();
        images.push(r.read_images().unwrap().hdr);
        drop(r);
    }
    assert!(
        images[0] == images[1],
        "flux samples inside the disc were not dropped"
    );
    assert!(rgb(&images[0]).iter().any(|&v| v > 0.0));
}

#[test]
fn a_wide_cone_converges_on_its_cube_faces() {
    // Measured at 32²: 0.203 and 0.0433.
    wide_cone_convergence(32, regression_bound(0.0433));
}

#[test]
#[ignore = "long tier: 64²"]
fn a_wide_cone_converges_on_its_cube_faces_at_64() {
    // Measured at 64²: 0.226 and 0.063.
    wide_cone_convergence(64, 0.09);
}

/// cornell-box (outer 80°): the RSM is the cube faces inside the cone (the sphere path,
/// (a, b) domain). At `size`², 16 disc + 1024 flux samples halve the error of 16 + 64
/// and stay below `bound`.
fn wide_cone_convergence(size: u32, bound: f64) {
    let Some(scene) = scene_with_shared_assets("cornell-box.toml", "cornell-box-original") else {
        return;
    };
    let pairs = [(16, 64), (16, 1024)];
    let e = errors(
        &scene,
        "cornell-box",
        &pairs,
        (size, 1.0, FluxCombine::Balance),
        &mut None,
    );
    assert!(e[1] < 0.5 * e[0], "no convergence with M: {e:?}");
    assert!(e[1] < bound, "16 + 1024 samples: {:.4}", e[1]);
}

fn flux_status(r: &Renderer) -> PassStatus {
    r.last_plan()
        .iter()
        .find(|p| p.decl.name == "flux_sampling")
        .expect("the flux pass is planned")
        .status
        .clone()
}

#[test]
fn the_draw_is_cached_with_the_rsm_and_redrawn_when_accumulating() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    let mut s = settings(16, 64);
    s.cache_light = true;
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    let frame = |r: &mut Renderer| {
        r.render_frame(&ctx, true).unwrap();
        r.read_images().unwrap().hdr
    };
    let a = frame(&mut r);
    assert_eq!(flux_status(&r), PassStatus::Run);
    let b = frame(&mut r);
    assert!(matches!(flux_status(&r), PassStatus::Cached(_)));
    assert!(a == b, "a cached draw changed the image");
    drop(r);
    // --accumulate: every frame draws a shifted set (and turns the pattern).
    s.indirect.accumulate = 4;
    let mut r = Renderer::new(&ctx, &scene, s).unwrap();
    let a2 = frame(&mut r);
    assert!(a2 == a, "frame 1 with --accumulate is the plain frame");
    let b2 = frame(&mut r);
    assert_eq!(flux_status(&r), PassStatus::Run);
    assert!(b2 != a2);
}

#[test]
fn a_light_without_flux_gives_finite_zeros() {
    // Guard (flux_draw.comp, flux_inv_total): a light that sees no geometry leaves the RSM
    // empty, the flux total 0; the gather then takes no flux samples (no 0 / 0).
    let ctx = gpu();
    let scene = default_scene_with_the_light_aimed_away();
    let mut s = settings(16, 64);
    s.cull = false; // render the empty RSM rather than skip it
    let mut r = Renderer::new(&ctx, &scene, s).unwrap();
    r.render_frame(&ctx, true).unwrap();
    let img = r.read_images().unwrap().hdr;
    assert_eq!(flux_status(&r), PassStatus::Run);
    assert_eq!(non_finite(&img), 0);
    assert!(
        rgb(&img).iter().all(|&v| v == 0.0),
        "irradiance without flux"
    );
}

#[test]
fn bad_flux_settings_are_refused() {
    let ctx = gpu();
    let scene = Scene::default_scene();
    type Change = Box<dyn Fn(&mut Settings)>;
    let cases: [(Change, &str); 3] = [
        (
            Box::new(|s| s.indirect.flux_samples = 1025),
            "--flux-samples 1025: at most 1024 per receiver",
        ),
        (
            Box::new(|s| s.indirect.weights = bounce::passes::indirect::Weights::Thesis),
            "needs --rsm-weights unbiased",
        ),
        (
            Box::new(|s| s.shadow_map_size = 8192),
            "flux sampling supports RSMs up to 4096²",
        ),
    ];
    for (change, want) in cases {
        let mut s = settings(16, 64);
        change(&mut s);
        let e = match Renderer::new(&ctx, &scene, s) {
            Ok(r) => {
                drop(r);
                panic!("accepted; wanted {want:?}")
            }
            Err(e) => e.to_string(),
        };
        assert!(e.contains(want), "{e:?} lacks {want:?}");
    }
}
