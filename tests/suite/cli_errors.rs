//! `bounce render` on bad input: every case exits with 1 (our error) or 2 (clap's), prints
//! an `error: ...` naming the problem (file, line or field), and never panics. Missing
//! MTL files and textures are warnings; an empty scene renders. The real binary runs in a
//! child process with `BOUNCE_VALIDATION=1`, in a temp dir, at tiny sizes and one frame.

use std::path::{Path, PathBuf};
use std::process::Command;

const CAMERA: &str = "[camera]\neye = [0, 1, 3.4]\ntarget = [0, 1, 0]\nfov = 40.0\n";
const LIGHT: &str = "[[light]]\nposition = [0, 1.9, 0]\ndirection = [0, -1, 0]\n\
                     inner = 30.0\nouter = 40.0\nintensity = 10.0\n";
const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

use crate::common::cli::Run as Output;

/// A temp dir with files in it, where the binary runs.
struct Dir(tempfile::TempDir);

impl Dir {
    fn new(files: &[(&str, &[u8])]) -> Dir {
        let d = Dir(tempfile::tempdir().expect("tempdir"));
        for (name, data) in files {
            d.write(name, data);
        }
        d
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.path().join(name)
    }

    fn write(&self, name: &str, data: &[u8]) -> PathBuf {
        let p = self.path(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).expect("mkdir");
        }
        std::fs::write(&p, data).expect("write");
        p
    }

    /// `bounce render --out DIR/out.png --width 16 --height 16 --frames 1 ARGS` (later
    /// options override the defaults) in this dir.
    fn render(&self, args: &[&str]) -> Output {
        self.render_env(args, &[])
    }

    /// `render` with extra environment variables.
    fn render_env(&self, args: &[&str], env: &[(&str, &str)]) -> Output {
        let out = self.path("out.png");
        let mut full: Vec<String> = vec![
            "render".into(),
            "--out".into(),
            out.display().to_string(),
            "--assets".into(),
            self.0.path().display().to_string(),
        ];
        for (flag, default) in [("--width", "16"), ("--height", "16"), ("--frames", "1")] {
            if !args.contains(&flag) {
                full.extend([flag.into(), default.into()]);
            }
        }
        full.extend(args.iter().map(|s| s.to_string()));
        run_env(self.0.path(), &full, env)
    }

    /// Renders the scene file `toml` written as `scene.toml` (with `args`).
    fn render_scene(&self, toml: &str, args: &[&str]) -> Output {
        let scene = self.write("scene.toml", toml.as_bytes());
        let scene = scene.display().to_string();
        let mut all = vec!["--scene", scene.as_str()];
        all.extend_from_slice(args);
        self.render(&all)
    }

    /// `render ARGS` is a clean failure with exit `code` naming every part.
    fn render_fails(&self, args: &[&str], parts: &[&str], code: i32) {
        self.render(args).fails_with(parts).exit_code(code);
    }

    /// `render ARGS` fails once the device is open (exit 1) naming every part, and still
    /// reports a clean validation count.
    fn render_fails_on_the_device(&self, args: &[&str], parts: &[&str]) {
        self.render(args).fails_with(parts).validated().exit_code(1);
    }

    /// The scene file `toml` is refused (exit 1) with an error naming every part.
    fn scene_fails(&self, toml: &str, parts: &[&str]) {
        self.render_scene(toml, &[]).fails_with(parts).exit_code(1);
    }
}

fn run_env(cwd: &Path, args: &[String], env: &[(&str, &str)]) -> Output {
    crate::common::cli::run(cwd, args, env)
}

fn base() -> String {
    format!("{CAMERA}{LIGHT}")
}

/// A scene with the camera `fov` line replaced.
fn with_fov(fov: &str) -> String {
    base().replace("fov = 40.0", &format!("fov = {fov}"))
}

/// A scene referencing the model `bad.obj` with contents `obj`; asserts the error names
/// the OBJ file and has every part.
fn bad_obj(obj: &[u8], parts: &[&str]) {
    let d = Dir::new(&[("models/bad.obj", obj)]);
    let toml = format!("{}[[model]]\npath = \"models/bad.obj\"\n", base());
    let obj_path = d.path("models/bad.obj").display().to_string();
    let mut all = vec![obj_path.as_str()];
    all.extend_from_slice(parts);
    d.render_scene(&toml, &[]).fails_with(&all).exit_code(1);
}

// ---- 1, 2: missing files ----

#[test]
fn missing_scene_file_names_the_path() {
    let d = Dir::new(&[]);
    let o = d.render(&["--scene", "/nonexistent/x.toml"]);
    o.fails_with(&["cannot read scene file /nonexistent/x.toml", "(os error 2)"])
        .exit_code(1);
    assert_eq!(
        o.stderr.matches("(os error 2)").count(),
        1,
        "the OS error is printed once:\n{}",
        o.stderr
    );
}

#[test]
fn scene_file_that_is_not_text_names_the_path() {
    let d = Dir::new(&[("bin.toml", b"\x89PNG\r\n\x1a\n\xff\xfe")]);
    let bin = d.path("bin.toml").display().to_string();
    d.render_fails(
        &["--scene", &bin],
        &["cannot read scene file", &bin, "UTF-8"],
        1,
    );
    // A directory.
    let dir = d.path("").display().to_string();
    d.render_fails(&["--scene", &dir], &["cannot read scene file", &dir], 1);
}

#[test]
fn missing_obj_names_the_obj_path() {
    let d = Dir::new(&[]);
    let toml = format!("{}[[model]]\npath = \"models/missing.obj\"\n", base());
    let obj = d.path("models/missing.obj").display().to_string();
    d.scene_fails(&toml, &[&obj, "cannot read file"]);
    // `@assets/` paths are resolved against --assets and named resolved.
    let toml = format!("{}[[model]]\npath = \"@assets/gone/x.obj\"\n", base());
    let obj = d.path("gone/x.obj").display().to_string();
    d.scene_fails(&toml, &[&obj]);
}

// ---- 3: malformed OBJ ----

#[test]
fn obj_binary_garbage() {
    // A NUL byte on line 3: binary data.
    bad_obj(
        b"\x7fELF\x02\x01\x01\n\xff\xfe\xfd\n\x03\x00\x3e\x00",
        &["line 3", "binary data"],
    );
    // No NUL, but not UTF-8 (a JPEG header) on line 1.
    bad_obj(
        b"\xff\xd8\xff\xe0\x10JFIF\nv 0 0 0\n",
        &["line 1", "not valid UTF-8"],
    );
}

#[test]
fn obj_truncated_face() {
    bad_obj(
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
        &["line 4", "fewer than 3"],
    );
}

#[test]
fn obj_index_out_of_range() {
    bad_obj(
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
        &["line 5", "vertex index 4 out of range"],
    );
}

#[test]
fn obj_index_zero() {
    bad_obj(
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
        &["line 4", "index 0", "start at 1"],
    );
}

#[test]
fn obj_negative_index_before_start() {
    bad_obj(
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n",
        &["line 4", "-4", "before the first vertex"],
    );
}

#[test]
fn obj_nan_vertex() {
    bad_obj(
        b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n",
        &["line 2", "not finite"],
    );
}

// ---- 4, 5: TOML errors ----

#[test]
fn unknown_top_level_key() {
    Dir::new(&[]).scene_fails(
        &format!("bogus_key = 1\n{}", base()),
        &["scene.toml", "line 1", "unknown field `bogus_key`"],
    );
}

#[test]
fn unknown_camera_key() {
    Dir::new(&[]).scene_fails(
        &format!("{CAMERA}fovy = 40\n{LIGHT}"),
        &["scene.toml", "line 5", "unknown field `fovy`"],
    );
}

#[test]
fn toml_syntax_error() {
    Dir::new(&[]).scene_fails(
        &format!("{}[[model]\npath = \"x.obj\"\n", base()),
        &["scene.toml", "line 11"],
    );
}

#[test]
fn toml_wrong_type() {
    Dir::new(&[]).scene_fails(
        &with_fov("\"wide\""),
        &["scene.toml", "line 4", "fov = \"wide\"", "invalid type"],
    );
}

// ---- 6: invalid numbers ----

#[test]
fn width_negative_is_a_usage_error() {
    Dir::new(&[]).render_fails(&["--width", "-5"], &["-5"], 2);
}

#[test]
fn width_or_height_zero() {
    let d = Dir::new(&[]);
    d.render_fails_on_the_device(&["--width", "0"], &["width = 0"]);
    d.render_fails_on_the_device(&["--height", "0"], &["height = 0"]);
}

#[test]
fn width_above_the_device_limit() {
    Dir::new(&[])
        .render_fails_on_the_device(&["--width", "100000"], &["100000", "maxImageDimension2D"]);
}

// ---- 6b: render settings out of range ----

// Render settings out of their range are usage errors (exit 2) before anything starts:
// the settings vocabulary (src/settings/table.rs) parses every flag against its range and
// names the flag, the value and what it takes.
fn refused(d: &Dir, flag: &str, value: &str, takes: &str) {
    d.render(&[&format!("--{flag}={value}")])
        .fails_with(&[&format!("--{flag} \"{value}\""), takes])
        .exit_code(2)
        .before_rendering();
}

#[test]
fn rsm_size_zero() {
    refused(
        &Dir::new(&[]),
        "rsm-size",
        "0",
        "a whole number in 1..=16384",
    );
}

#[test]
fn ssao_samples_below_four_and_rsm_samples_zero() {
    let d = Dir::new(&[]);
    for n in ["0", "3"] {
        refused(&d, "ssao-samples", n, "a whole number in 4..=64");
    }
    refused(&d, "rsm-samples", "0", "a whole number in 1..=1024");
}

#[test]
fn rsm_radius_out_of_range() {
    let d = Dir::new(&[]);
    for r in ["0", "-0.5", "2", "nan", "inf"] {
        refused(&d, "rsm-radius", r, "a number in (0, 1.5]");
    }
}

#[test]
fn interpolation_thresholds_out_of_range() {
    let d = Dir::new(&[]);
    for t in ["0", "-1", "nan"] {
        refused(&d, "interp-position", t, "a number in (0, ∞]");
    }
    for t in ["-1", "181", "nan"] {
        refused(&d, "interp-normal", t, "a number in [0, 180]");
    }
}

#[test]
fn exposure_and_ambient_out_of_range() {
    let d = Dir::new(&[]);
    for e in ["0", "-1", "nan", "inf"] {
        d.render_fails_on_the_device(
            &[&format!("--exposure={e}")],
            &["exposure", "must be a positive number"],
        );
    }
    for a in ["-0.1", "nan", "inf"] {
        refused(&d, "ambient", a, "a number in [0, ∞]");
    }
}

#[test]
fn device_matching_nothing_lists_the_devices() {
    Dir::new(&[]).render_fails(
        &["--device", "no-such-gpu-xyz"],
        &["no Vulkan device", "no-such-gpu-xyz", "devices present"],
        1,
    );
}

// ---- 6c: faults ----

#[test]
fn sizes_that_cannot_fit_in_gpu_memory_fail_before_allocating() {
    let d = Dir::new(&[]);
    // 16384² screen targets: ~35 GB; a point light's cube RSM at 16384: ~70 GB.
    d.render_fails_on_the_device(
        &["--width", "16384", "--height", "16384"],
        &["GPU memory", "GiB", "heap"],
    );
    let toml =
        format!("{CAMERA}[[light]]\ntype = \"point\"\nposition = [0, 1.5, 0]\nintensity = 10.0\n");
    d.render_scene(&toml, &["--rsm-size", "16384"])
        .fails_with(&["GPU memory", "16384² × 6", "heap"])
        .validated()
        .exit_code(1);
}

#[test]
fn injected_allocation_failures_fail_cleanly_at_every_stage() {
    // The N-th allocation fails: the first (frame uniforms, scene buffers) through the
    // last (readback buffers, the exact reference's staging). Each is a clean error with
    // no leaked object (the validation layer reports leaks at vkDestroyDevice).
    let d = Dir::new(&[]);
    for n in ["0", "1", "3", "7", "12", "20", "30"] {
        d.render_env(
            &["--width", "32", "--height", "32"],
            &[("BOUNCE_FAIL_ALLOC_AFTER", n)],
        )
        .fails_with(&[
            "out of device memory",
            &format!("BOUNCE_FAIL_ALLOC_AFTER={n}"),
        ])
        .validated()
        .exit_code(1);
    }
    // Far more than a frame needs: the render succeeds.
    d.render_env(&[], &[("BOUNCE_FAIL_ALLOC_AFTER", "100000")])
        .succeeds_with(&[]);
    d.render_env(&[], &[("BOUNCE_FAIL_ALLOC_AFTER", "many")])
        .fails_with(&["BOUNCE_FAIL_ALLOC_AFTER", "\"many\""])
        .exit_code(1);
}

#[test]
fn fence_timeout_is_a_clear_error() {
    let d = Dir::new(&[]);
    // 1 µs: the first submission (an upload) cannot finish in time on any device.
    d.render_env(
        &["--width", "64", "--height", "64"],
        &[("BOUNCE_FENCE_TIMEOUT_S", "0.000001")],
    )
    .fails_with(&["did not finish", "BOUNCE_FENCE_TIMEOUT_S", "hung"])
    .validated()
    .exit_code(1);
    for bad in ["0", "-1", "soon", "nan"] {
        d.render_env(&[], &[("BOUNCE_FENCE_TIMEOUT_S", bad)])
            .fails_with(&["BOUNCE_FENCE_TIMEOUT_S", "positive number of seconds"])
            .exit_code(1);
    }
}

#[test]
fn fov_zero_and_180() {
    let d = Dir::new(&[]);
    for fov in ["0", "180", "0.0", "-10", "200"] {
        d.scene_fails(&with_fov(fov), &["scene.toml", "camera.fov", "(0, 180)"]);
    }
}

#[test]
fn model_scale_zero_or_negative() {
    let d = Dir::new(&[("t.obj", TRI.as_bytes())]);
    for scale in ["0", "-1", "[1, 0, 1]", "[1, -2, 1]"] {
        let toml = format!("{}[[model]]\npath = \"t.obj\"\nscale = {scale}\n", base());
        d.scene_fails(&toml, &["scene.toml", "model[0].scale", "> 0"]);
    }
}

#[test]
fn frames_zero() {
    Dir::new(&[]).render_fails(&["--frames", "0"], &["--frames"], 1);
}

#[test]
fn orbit_not_a_number() {
    Dir::new(&[]).render_fails(
        &["--orbit", "nan", "--frames", "2"],
        &["--orbit", "finite"],
        1,
    );
}

#[test]
fn ssao_samples_too_many() {
    refused(&Dir::new(&[]), "ssao-samples", "1000", "4..=64");
}

#[test]
fn rsm_samples_too_many() {
    refused(&Dir::new(&[]), "rsm-samples", "100000", "1..=1024");
}

#[test]
fn fallback_samples_and_window_out_of_range() {
    let d = Dir::new(&[]);
    refused(&d, "fallback-samples", "5000", "a whole number in 0..=1024");
    refused(&d, "fallback-window", "9", "a whole number in 0..=8");
}

#[test]
fn indirect_scale_not_a_power_of_two() {
    Dir::new(&[]).render_fails(
        &["--indirect-scale", "1/3"],
        &["--indirect-scale", "1/3", "1/16, 1/8, 1/4, 1/2, 1"],
        2,
    );
}

#[test]
fn scale_nan() {
    let d = Dir::new(&[]);
    for s in ["nan", "0", "-2", "inf"] {
        // `--scale=-2`: as a separate word, clap takes "-2" for an unknown flag.
        d.render_fails(
            &[&format!("--scale={s}")],
            &["--scale", "must be a positive number"],
            1,
        );
    }
}

// ---- 7: warnings only ----

#[test]
fn missing_mtl_is_a_warning() {
    let obj = "mtllib nomtl.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let d = Dir::new(&[("m.obj", obj.as_bytes())]);
    let toml = format!("{}[[model]]\npath = \"m.obj\"\n", base());
    d.render_scene(&toml, &[])
        .succeeds_with(&["WARN", "nomtl.mtl"]);
    assert!(d.path("out.png").is_file());
}

#[test]
fn missing_texture_is_a_warning() {
    let obj = "mtllib t.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n";
    let mtl = "newmtl a\nKd 1 0 0\nmap_Kd notex.png\n";
    let d = Dir::new(&[("t.obj", obj.as_bytes()), ("t.mtl", mtl.as_bytes())]);
    let toml = format!("{}[[model]]\npath = \"t.obj\"\n", base());
    d.render_scene(&toml, &[])
        .succeeds_with(&["WARN", "notex.png"]);
    assert!(d.path("out.png").is_file());
}

// ---- 8: empty scene ----

#[test]
fn empty_scene_renders_the_background() {
    let d = Dir::new(&[]);
    d.render_scene(&base(), &[])
        .succeeds_with(&["(0 triangles)"]);
    let img = image::open(d.path("out.png")).expect("out.png").to_rgba8();
    assert_eq!(img.dimensions(), (16, 16));
    let first = *img.get_pixel(0, 0);
    assert!(
        img.pixels().all(|p| *p == first),
        "an empty scene is background only"
    );
}

// ---- stats ----

#[test]
fn stats_json_has_positive_pass_times_and_validation_is_clean() {
    let d = Dir::new(&[]);
    let stats = d.path("s.json").display().to_string();
    let o = d.render(&[
        "--scene", "default", "--width", "64", "--height", "64", "--stats", &stats,
    ]);
    o.succeeds_with(&["validation: 0 message(s)"]);
    assert!(
        o.stdout.contains("composite"),
        "timing table on stdout:\n{}",
        o.stdout
    );
    let text = std::fs::read_to_string(&stats).expect("stats json");
    let json: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    let passes = json["passes_ms"].as_object().expect("passes_ms object");
    assert!(!passes.is_empty(), "no passes in {text}");
    for (name, ms) in passes {
        let ms = ms
            .as_f64()
            .unwrap_or_else(|| panic!("{name}: {ms} is not a number"));
        assert!(ms.is_finite() && ms > 0.0, "{name}: {ms} ms");
    }
    assert_eq!(json["width"], 64);
    assert_eq!(json["height"], 64);
    assert_eq!(json["validation_messages"], 0);
}

#[test]
fn no_vulkan_driver_is_a_clear_error() {
    // Point the loader at a driver manifest that does not exist: no device at all.
    let out = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args([
            "render", "--width", "16", "--height", "16", "--frames", "1", "--out",
        ])
        .arg(std::env::temp_dir().join("bounce-no-driver.png"))
        .env("VK_ICD_FILENAMES", "/nonexistent/no-driver.json")
        .env("VK_DRIVER_FILES", "/nonexistent/no-driver.json")
        .env_remove("BOUNCE_VALIDATION")
        .output()
        .expect("run bounce");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("no Vulkan device found"), "{stderr}");
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
}
