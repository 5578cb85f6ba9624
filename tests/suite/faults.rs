//! Tests that prove the checks can fail: positive controls for the validation counter
//! (one invalid call, one write-after-write hazard), and faults — allocation failures at
//! every stage of renderer creation, fence timeouts, impossible memory sizes, textures
//! over the device limit, non-UTF-8 paths.

use crate::common::*;
use bounce::app::render;
use bounce::gpu::{Context, ContextOptions, Faults};
use bounce::renderer::{Renderer, Settings};
use bounce::scene::Scene;
use std::sync::Arc;
use std::time::Duration;

fn small() -> Settings {
    sized(32, 32, 64)
}

fn context_with(opts: ContextOptions) -> Context {
    std::env::set_var("BOUNCE_CHECK_FINITE", "1");
    Context::new(&ContextOptions {
        validation: true,
        ..opts
    })
    .expect("validated context")
}

/// The validation messages a fresh validated context has counted once `provoke` ran on
/// it (counted before the context is destroyed).
fn messages_after(provoke: impl FnOnce(&Context)) -> u64 {
    let _g = device_lock();
    let ctx = context();
    let counter = ctx.validation_counter();
    provoke(&ctx);
    let n = counter.count();
    drop(ctx);
    n
}

#[test]
fn the_validation_counter_sees_an_invalid_call() {
    let n = messages_after(|ctx| ctx.provoke_invalid_call().unwrap());
    assert!(n >= 1, "an invalid vkCreateSampler went unreported");
}

#[test]
fn the_validation_counter_sees_a_write_after_write_hazard() {
    let n = messages_after(|ctx| {
        assert_eq!(ctx.validation_counter().count(), 0);
        ctx.provoke_write_after_write().unwrap();
    });
    assert!(n >= 1, "two unsynchronized vkCmdFillBuffer went unreported");
}

#[test]
fn the_validation_counter_sees_a_leak_at_device_teardown() {
    // What finish(ctx) relies on: a buffer never destroyed is reported by the layer at
    // vkDestroyDevice, i.e. only after the context is dropped.
    let _g = device_lock();
    let ctx = context();
    let counter = ctx.validation_counter();
    let b = ctx
        .create_buffer(
            "leaked on purpose",
            64,
            ash::vk::BufferUsageFlags::TRANSFER_DST,
            gpu_allocator::MemoryLocation::GpuOnly,
        )
        .unwrap();
    assert_eq!(ctx.live_object_count(), 1);
    std::mem::forget(b);
    assert_eq!(
        counter.count(),
        0,
        "nothing reported while the device lives"
    );
    drop(ctx);
    assert!(counter.count() >= 1, "the leaked buffer went unreported");
}

#[test]
fn allocation_failures_at_every_stage_are_clean_errors_without_leaks() {
    allocation_failures_without_leaks(&Scene::default_scene(), &small());
}

#[test]
fn allocation_failures_with_the_optional_passes_are_clean_errors_without_leaks() {
    // Flux sampling (its pyramid, level table and two pipelines), temporal accumulation
    // (six history images) and the hierarchical fallback's buffer: each constructor frees
    // what it made when a later allocation fails.
    let mut s = small();
    s.indirect.flux_samples = 16;
    s.indirect.accumulate = 4;
    s.indirect.fallback = bounce::passes::indirect::Fallback::Hierarchical;
    allocation_failures_without_leaks(&Scene::default_scene(), &s);
}

#[test]
fn allocation_failures_with_a_point_light_are_clean_errors_without_leaks() {
    // Cube shadow map and RSM (6 layers, layer views and framebuffers per face).
    let mut scene = Scene::default_scene();
    scene.lights[0].kind = bounce::scene::LightKind::Point;
    allocation_failures_without_leaks(&scene, &small());
}

/// One renderer's creation and first frame failing at its N-th allocation, for every N:
/// a clean error naming the injection, and every object destroyed (checked after each N)
/// with no validation message over the whole sweep (leaks included, reported when the
/// device is destroyed). One context serves every N (`Context::fail_allocations_after`):
/// a fresh one per N costs ~0.6 s, as a new lavapipe device compiles its shaders again.
fn allocation_failures_without_leaks(scene: &Scene, settings: &Settings) {
    let ctx = gpu();
    // How many allocations one renderer makes (creation + one frame).
    let before = ctx.allocation_report().1;
    let mut r = Renderer::new(&ctx, scene, settings.clone()).unwrap();
    r.render_frame(&ctx, true).unwrap();
    let total = ctx.allocation_report().1 - before;
    drop(r);
    assert!(total > 20, "only {total} allocations");
    // Fail the N-th for every N up to there (scene upload, light pass, G-buffer, SSAO,
    // indirect, composite, finite check, readback; staging buffers inside uploads).
    for n in 0..=total as u64 + 4 {
        match render_failing_after(&ctx, scene, settings, n, Context::fail_allocations_after) {
            Err(msg) => {
                assert!(
                    msg.contains("out of device memory")
                        && msg.contains(&format!("BOUNCE_FAIL_ALLOC_AFTER={n}")),
                    "N = {n}: {msg}"
                );
            }
            // Past the last allocation the render succeeds (each frame's readback buffers
            // are made once, at creation).
            Ok(_) => assert!(n >= total as u64, "N = {n} succeeded"),
        }
        assert_nothing_alive(&ctx, &format!("N = {n}"));
    }
}

/// One frame of `s` with a failure injected at the `n`-th step by `inject` (called with
/// `Some(n)` before the render and `None` after it): Ok, or the error with its causes.
fn render_failing_after(
    ctx: &Context,
    scene: &Scene,
    s: &Settings,
    n: u64,
    inject: impl Fn(&Context, Option<u64>),
) -> Result<(), String> {
    inject(ctx, Some(n));
    let r = render(ctx, scene, s, 1);
    inject(ctx, None);
    r.map(|_| ()).map_err(|e| format!("{e:#}"))
}

/// After a failure: every object and allocation of the failed renderer is destroyed.
fn assert_nothing_alive(ctx: &Context, what: &str) {
    ctx.wait_idle().unwrap();
    assert_eq!(ctx.live_object_count(), 0, "{what}: Vulkan objects left");
    assert_eq!(
        ctx.allocation_report().1,
        0,
        "{what}: allocations left: {:?}",
        ctx.allocation_names()
    );
}

#[test]
fn object_creation_failures_at_every_stage_are_clean_errors_without_leaks() {
    // Between the allocations: a sampler, layout, pool, pipeline, shader module, render
    // pass, framebuffer, layer view, descriptor set, fence, command buffer or query pool
    // failing half-way through a constructor. Every owner made before it is dropped on the
    // error path (`gpu::retire`): nothing leaks, nothing is reported by validation. Point
    // light + every optional pass, so that the cube faces' views and framebuffers and the
    // optional constructors are crossed too. One context for every N, as above; its
    // submission slot is dropped before each N so that it is created again, as on a fresh
    // context, and memoized compute pipelines count as the objects they stand for.
    let mut scene = Scene::default_scene();
    scene.lights[0].kind = bounce::scene::LightKind::Point;
    let mut s = small();
    s.indirect.flux_samples = 16;
    s.indirect.accumulate = 4;
    let ctx = gpu();
    ctx.forget_submission_slot().unwrap();
    let before = ctx.small_objects_made();
    let mut r = Renderer::new(&ctx, &scene, s.clone()).unwrap();
    r.render_frame(&ctx, true).unwrap();
    let total = ctx.small_objects_made() - before;
    drop(r);
    assert!(total > 40, "only {total} objects");
    let mut kinds = std::collections::BTreeSet::new();
    for n in 0..=total + 2 {
        ctx.forget_submission_slot().unwrap();
        match render_failing_after(&ctx, &scene, &s, n, Context::fail_objects_after) {
            Err(msg) => {
                assert!(
                    msg.contains("failed (injected by BOUNCE_FAIL_OBJECT_AFTER=")
                        && msg.contains(&format!("={n})")),
                    "N = {n}: {msg}"
                );
                // "creating a KIND failed (injected …)"
                if let Some(kind) = msg
                    .split("creating a ")
                    .nth(1)
                    .and_then(|m| m.split(" failed").next())
                {
                    kinds.insert(kind.to_string());
                }
            }
            Ok(_) => assert!(n >= total, "N = {n} succeeded"),
        }
        assert_nothing_alive(&ctx, &format!("N = {n}"));
    }
    // Every kind of object the headless renderer makes failed at some N (the window's
    // semaphores: view::the_windows_object_creation_failures_are_clean_errors).
    for kind in [
        "pipeline",
        "shader module",
        "pipeline layout",
        "descriptor set layout",
        "render pass",
        "framebuffer",
        "image view",
        "sampler",
        "descriptor pool",
        "descriptor set",
        "fence",
        "command buffer",
        "query pool",
    ] {
        assert!(
            kinds.contains(kind),
            "no injected {kind} failure among {kinds:?}"
        );
    }
}

/// `BOUNCE_FAULT`'s rules, parsed as the CLI does.
fn faults(rule: &str) -> Arc<Faults> {
    Arc::new(Faults::parse(rule).expect("a valid BOUNCE_FAULT rule"))
}

#[test]
fn a_lost_device_at_any_submission_or_wait_is_a_clear_error_within_two_seconds() {
    // Every queue submission and every fence wait of a two-frame render (scene upload,
    // light pass, frames in flight, readback): VK_ERROR_DEVICE_LOST there is an error that
    // names the fault, the render stops (every later call fails at once instead of waiting
    // for work that will never run), every object is destroyed and the validation layer
    // reports nothing at teardown, all within 2 s of the fault.
    let _g = device_lock();
    let scene = Scene::default_scene();
    let s = small();
    // How many submissions and waits the render makes (a rule that never fires counts them).
    let probe = faults("device-lost@present:1");
    let ctx = context_with(ContextOptions {
        faults: Some(Arc::clone(&probe)),
        ..Default::default()
    });
    render(&ctx, &scene, &s, 2).expect("no present headless: nothing fires");
    finish(ctx);
    let [submits, waits, ..] = probe.calls_seen();
    assert!(
        submits >= 3 && waits >= 3,
        "{submits} submits, {waits} waits"
    );
    for (call, count) in [("submit", submits), ("wait", waits)] {
        for n in 1..=count {
            let rule = format!("device-lost@{call}:{n}");
            let f = faults(&rule);
            let ctx = context_with(ContextOptions {
                faults: Some(Arc::clone(&f)),
                ..Default::default()
            });
            let msg = match render(&ctx, &scene, &s, 2) {
                Ok(_) => panic!("{rule}: rendered on a lost device"),
                Err(e) => format!("{e:#}"),
            };
            assert!(
                msg.contains("the Vulkan device was lost")
                    && msg.contains(&format!("injected by BOUNCE_FAULT={rule}")),
                "{rule}: {msg}"
            );
            finish(ctx);
            let since = f.first_fired().expect("the fault fired").elapsed();
            assert!(
                since < Duration::from_secs(2),
                "{rule}: {since:?} from the fault to the context destroyed"
            );
        }
    }
}

#[test]
fn an_owner_dropped_while_its_commands_are_recorded_outlives_the_submission() {
    // The deletion queue's contract (`gpu::retire`): a buffer dropped after a command
    // using it was recorded, but before the submission, is destroyed only once that
    // submission completed. The allocation after the drop collects the queue: had the
    // buffer been tagged with the last *completed* submission, it would be destroyed there,
    // and the submission would reference a destroyed buffer (a validation error).
    let ctx = gpu();
    let make = |name| {
        ctx.create_buffer(
            name,
            256,
            ash::vk::BufferUsageFlags::TRANSFER_DST,
            gpu_allocator::MemoryLocation::GpuOnly,
        )
    };
    ctx.record_and_submit(|cmd| {
        let b = make("dropped while recording")?;
        cmd.fill_buffer(&b, 7);
        drop(b);
        let c = make("made after the drop")?;
        assert_eq!(
            ctx.retired_pending(),
            1,
            "the dropped buffer must still wait"
        );
        cmd.fill_buffer(&c, 9);
        Ok(())
    })
    .unwrap();
    // The submission completed: both were destroyed after its fence wait.
    assert_eq!(ctx.retired_pending(), 0);
}

#[test]
fn a_fence_wait_past_its_timeout_is_an_error() {
    let _g = device_lock();
    let ctx = context_with(ContextOptions {
        fence_timeout: Some(Duration::from_nanos(1)),
        ..Default::default()
    });
    let msg = match render(&ctx, &Scene::default_scene(), &small(), 1) {
        Ok(_) => panic!("rendered within 1 ns"),
        Err(e) => format!("{e:#}"),
    };
    assert!(
        msg.contains("did not finish") && msg.contains("BOUNCE_FENCE_TIMEOUT_S"),
        "{msg}"
    );
    finish(ctx);
}

#[test]
fn sizes_beyond_the_heap_fail_before_any_allocation() {
    let ctx = gpu();
    let heap = ctx.device_local_heap_bytes();
    assert!(heap > 0);
    let mut point = Scene::default_scene();
    point.lights[0].kind = bounce::scene::LightKind::Point;
    for (scene, s) in [
        (
            Scene::default_scene(),
            Settings {
                width: 16384,
                height: 16384,
                ..small()
            },
        ),
        (
            point,
            Settings {
                shadow_map_size: 16384,
                ..small()
            },
        ),
    ] {
        let before = ctx.allocation_report().1;
        let e = Renderer::new(&ctx, &scene, s).err().expect("an error");
        let msg = e.to_string();
        assert!(
            msg.contains("GiB of GPU memory") && msg.contains("largest memory heap"),
            "{msg}"
        );
        assert_eq!(
            ctx.allocation_report().1,
            before,
            "allocated before failing"
        );
    }
}

const SCENE: &str = "[camera]\neye = [0, 1, 3.4]\ntarget = [0, 1, 0]\nfov = 40.0\n\
                     [[light]]\nposition = [0, 1.9, 0]\ndirection = [0, -1, 0]\n\
                     inner = 30.0\nouter = 40.0\nintensity = 10.0\n\
                     [[model]]\npath = \"m.obj\"\n";
const TEXTURED_OBJ: &str = "mtllib m.mtl\nusemtl tex\nv -1 0 -1\nv 1 0 -1\nv 0 1.5 -1\n\
                            vt 0 0\nvt 1 0\nvt 0.5 1\nf 1/1 2/2 3/3\n";

fn bounce(args: &[&std::ffi::OsStr]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args(args)
        .env("BOUNCE_VALIDATION", "1")
        .env_remove("RUST_LOG")
        .output()
        .expect("run bounce");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("[vulkan"), "{stderr}");
    (out.status.code().expect("exit code"), stderr)
}

#[cfg(unix)]
#[test]
fn non_utf8_paths_are_read_and_written() {
    use std::ffi::{OsStr, OsString};
    use std::os::unix::ffi::{OsStrExt, OsStringExt};
    let tmp = tempfile::tempdir().unwrap();
    // A directory, a scene file and output files whose names are not UTF-8.
    let dir = tmp.path().join(OsStr::from_bytes(b"d\xff"));
    std::fs::create_dir(&dir).unwrap();
    let scene = dir.join(OsStr::from_bytes(b"scene\xfc.toml"));
    std::fs::write(&scene, SCENE.replace("m.obj", "tri.obj")).unwrap();
    std::fs::write(
        dir.join("tri.obj"),
        "v 0 0 -1\nv 1 0 -1\nv 0 1 -1\nf 1 2 3\n",
    )
    .unwrap();
    let name = |n: &[u8]| dir.join(OsString::from_vec(n.to_vec()));
    let (png, exr, json) = (name(b"o\xfd.png"), name(b"o\xfd.exr"), name(b"s\xfd.json"));
    let args: Vec<&OsStr> = [
        OsStr::new("render"),
        OsStr::new("--width"),
        OsStr::new("16"),
        OsStr::new("--height"),
        OsStr::new("16"),
        OsStr::new("--frames"),
        OsStr::new("1"),
        OsStr::new("--scene"),
        scene.as_os_str(),
        OsStr::new("--out"),
        png.as_os_str(),
        OsStr::new("--exr"),
        exr.as_os_str(),
        OsStr::new("--stats"),
        json.as_os_str(),
    ]
    .to_vec();
    let (code, stderr) = bounce(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    for f in [&png, &exr, &json] {
        assert!(f.is_file(), "{} not written", f.display());
    }
    // A missing non-UTF-8 scene file: the error shows its name (lossily).
    let missing = dir.join(OsStr::from_bytes(b"missing\xfc.toml"));
    let mut args = args;
    args[8] = missing.as_os_str();
    let (code, stderr) = bounce(&args);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("error: cannot read scene file") && stderr.contains("missing\u{fffd}.toml"),
        "{stderr}"
    );
}

#[test]
fn a_texture_over_the_device_limit_is_downscaled_with_a_warning() {
    // lavapipe's maxImageDimension2D is 16384: a 16400×2 texture is over it (as is any
    // texture wider than the limit on any device that reports 16384 or less).
    let limit = {
        let _g = device_lock();
        let ctx = context();
        let l = ctx.limits().max_image_dimension2_d;
        finish(ctx);
        l
    };
    let w = limit + 16;
    let tmp = tempfile::tempdir().unwrap();
    let img = image::RgbaImage::from_fn(w, 2, |x, _| image::Rgba([255, (x % 256) as u8, 0, 255]));
    img.save(tmp.path().join("wide.png")).unwrap();
    std::fs::write(
        tmp.path().join("m.mtl"),
        "newmtl tex\nKd 1 1 1\nmap_Kd wide.png\n",
    )
    .unwrap();
    std::fs::write(tmp.path().join("m.obj"), TEXTURED_OBJ).unwrap();
    let scene = tmp.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = tmp.path().join("out.png");
    let (code, stderr) = bounce(&[
        "render".as_ref(),
        "--width".as_ref(),
        "16".as_ref(),
        "--height".as_ref(),
        "16".as_ref(),
        "--frames".as_ref(),
        "1".as_ref(),
        "--scene".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let expected = format!(
        "{w}x2 exceeds the device limit maxImageDimension2D = {limit}; downscaled to {limit}x2"
    );
    assert!(
        stderr.contains("wide.png") && stderr.contains(&expected),
        "{stderr}"
    );
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
}
