//! `bounce view` end to end: the real binary in a child process, under X (the test starts
//! its own Xvfb on a free display when DISPLAY is unset; without Xvfb the tests are
//! skipped with a printed reason, or fail with BOUNCE_REQUIRE_ASSETS=1), on lavapipe
//! with `BOUNCE_VALIDATION=1`, driven by `--script`. Runs one child at a time (the validation layer and two cores).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

static SERIAL: Mutex<()> = Mutex::new(());

/// An Xvfb started for one test; killed on drop.
struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The display to use: $DISPLAY, or a fresh Xvfb (`-displayfd` picks a free number).
/// None (after printing why) when there is neither.
fn display() -> Option<(String, Option<Xvfb>)> {
    if let Some(d) = std::env::var_os("DISPLAY").filter(|d| !d.is_empty()) {
        return Some((d.to_string_lossy().into_owned(), None));
    }
    let child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1280x1024x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => {
            crate::common::skip(&format!(
                "DISPLAY is unset and Xvfb cannot be started ({e}); \
                 install it with scripts/deps.sh (package xvfb)"
            ));
            return None;
        }
    };
    let mut line = String::new();
    let stdout = child.stdout.take().expect("piped stdout");
    let _ = BufReader::new(stdout).read_line(&mut line);
    let n = line.trim();
    if n.is_empty() || n.parse::<u32>().is_err() {
        let _ = child.kill();
        let _ = child.wait();
        crate::common::skip(&format!("Xvfb did not report a display number ({line:?})"));
        return None;
    }
    Some((format!(":{n}"), Some(Xvfb(child))))
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    secs: f64,
}

impl Run {
    fn assert_clean(&self, what: &str) {
        assert_eq!(
            self.code,
            Some(0),
            "{what}: exit status\nstdout:\n{}\nstderr:\n{}",
            self.stdout,
            self.stderr
        );
        assert!(
            self.stderr.contains("validation: 0 message(s)"),
            "{what}: validation not clean\nstderr:\n{}",
            self.stderr
        );
        assert!(!self.stderr.contains("panicked"), "{what}: {}", self.stderr);
    }

    fn frames_presented(&self) -> u64 {
        self.stdout
            .lines()
            .find_map(|l| l.strip_prefix("frames presented: "))
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or_else(|| panic!("no 'frames presented' line:\n{}", self.stdout))
    }
}

fn bounce(dir: &Path, display: &str, args: &[&str]) -> Run {
    bounce_env(dir, display, args, &[])
}

/// `bounce ARGS` with `env` added (fault injection, timeouts).
fn bounce_env(dir: &Path, display: &str, args: &[&str], env: &[(&str, &str)]) -> Run {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args(args)
        .current_dir(dir)
        .env("DISPLAY", display)
        .env("BOUNCE_VALIDATION", "1")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("RUST_LOG")
        .envs(env.iter().copied())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn bounce");
    // Read both pipes on threads so a full pipe cannot stall the child.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut out, &mut s);
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut s);
        s
    });
    let limit = Duration::from_secs(120);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let run = Run {
        code: status.and_then(|s| s.code()),
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
        secs: t0.elapsed().as_secs_f64(),
    };
    assert!(
        status.is_some(),
        "bounce {args:?} timed out after {limit:?}\nstdout:\n{}\nstderr:\n{}",
        run.stdout,
        run.stderr
    );
    run
}

fn view_env(dir: &Path, display: &str, script: &str, extra: &[&str], env: &[(&str, &str)]) -> Run {
    let path = dir.join("script.txt");
    std::fs::write(&path, script).unwrap();
    let mut args = vec!["view", "--script", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    let run = bounce_env(dir, display, &args, env);
    eprintln!("bounce view {extra:?} {env:?}: {:.1} s", run.secs);
    run
}

/// Mean and max |difference| of two same-sized RGB images, in 8-bit code values.
fn image_difference(a: &image::RgbImage, b: &image::RgbImage) -> (f64, u8) {
    assert_eq!(a.dimensions(), b.dimensions());
    let (mut sum, mut max) = (0u64, 0u8);
    for (p, q) in a.as_raw().iter().zip(b.as_raw()) {
        let d = p.abs_diff(*q);
        sum += d as u64;
        max = max.max(d);
    }
    (sum as f64 / a.as_raw().len() as f64, max)
}

impl Run {
    /// A clean failure: exit 1, `error: …` with every part of `parts`, no panic, and the
    /// validation count printed after teardown is 0 (no leaked object).
    fn assert_fails_cleanly(&self, what: &str, parts: &[&str]) {
        assert_eq!(
            self.code,
            Some(1),
            "{what}: exit status\nstderr:\n{}",
            self.stderr
        );
        assert!(!self.stderr.contains("panicked"), "{what}: {}", self.stderr);
        assert!(
            self.stderr.contains("validation: 0 message(s)"),
            "{what}: validation not clean\nstderr:\n{}",
            self.stderr
        );
        for p in parts {
            assert!(
                self.stderr.contains(p),
                "{what}: no {p:?} in\nstderr:\n{}",
                self.stderr
            );
        }
    }
}

fn rgb(path: &Path) -> image::RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
        .into_rgb8()
}

/// One test's runs of the binary: under the serial lock, in a temp dir, on a display (and
/// the Xvfb the test started for it, if any). Dropped in field order: the lock last.
struct Session {
    _xvfb: Option<Xvfb>,
    display: String,
    dir: tempfile::TempDir,
    _serial: std::sync::MutexGuard<'static, ()>,
}

/// The session of one test, or None (after printing why) without a display.
fn setup() -> Option<Session> {
    let serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let (display, xvfb) = display()?;
    Some(Session {
        _xvfb: xvfb,
        display,
        dir: tempfile::tempdir().unwrap(),
        _serial: serial,
    })
}

impl Session {
    fn path(&self, name: &str) -> std::path::PathBuf {
        self.dir.path().join(name)
    }

    /// The image file `name` in the session's dir.
    fn image(&self, name: &str) -> image::RgbImage {
        rgb(&self.path(name))
    }

    /// `bounce view --script SCRIPT EXTRA`.
    fn view(&self, script: &str, extra: &[&str]) -> Run {
        self.view_env(script, extra, &[])
    }

    /// `view` with `env` added.
    fn view_env(&self, script: &str, extra: &[&str], env: &[(&str, &str)]) -> Run {
        view_env(self.dir.path(), &self.display, script, extra, env)
    }

    /// `bounce render ARGS`, asserted to exit 0.
    fn render(&self, args: &[&str]) {
        let mut all = vec!["render"];
        all.extend_from_slice(args);
        let off = bounce(self.dir.path(), &self.display, &all);
        assert_eq!(off.code, Some(0), "{}", off.stderr);
    }

    /// The events of the Chrome trace `name` the window wrote.
    fn trace_events(&self, name: &str) -> Vec<serde_json::Value> {
        let text = std::fs::read_to_string(self.path(name)).unwrap();
        let trace: serde_json::Value = serde_json::from_str(&text).unwrap();
        trace["traceEvents"]
            .as_array()
            .expect("traceEvents")
            .clone()
    }
}

/// ~60 frames with a real resize midway, a light move, an indirect toggle and a trace:
/// exit 0, no validation message (teardown included), most frames presented, the
/// post-resize screenshot has the new size, the trace is Chrome's format.
#[test]
fn scripted_run_with_resize_and_light_move_is_clean() {
    let Some(session) = setup() else { return };
    let script = "\
        frame 10 key I\n\
        frame 20 resize 320 200\n\
        frame 30 light_move 0.1 0 0\n\
        frame 31 key Shift+Left\n\
        frame 40 screenshot after-resize.png\n\
        frame 50 trace trace.json\n\
        frame 60 quit\n";
    let r = session.view(script, &["--width", "256", "--height", "192", "--no-vsync"]);
    r.assert_clean("scripted run");
    let n = r.frames_presented();
    // 60 ticks render; a resize may cost a tick or two (out-of-date swapchain).
    assert!(
        (50..=60).contains(&n),
        "frames presented: {n}\n{}",
        r.stdout
    );
    assert!(r.stdout.contains("per-pass GPU ms"), "{}", r.stdout);
    let shot = session.image("after-resize.png");
    assert_eq!(
        shot.dimensions(),
        (320, 200),
        "render size follows the window"
    );
    let events = session.trace_events("trace.json");
    let gpu: Vec<&serde_json::Value> = events
        .iter()
        .filter(|e| e["ph"] == "X" && e["cat"] == "gpu")
        .collect();
    assert!(gpu.iter().any(|e| e["name"] == "gbuffer"));
    assert!(gpu.iter().any(|e| e["name"] == "composite"));
    for e in &gpu {
        assert!(e["ts"].as_f64().unwrap() >= 0.0);
        assert!(e["dur"].as_f64().unwrap() >= 0.0);
    }
    // 49 frames were presented before tick 50 (its own frame is not timed yet).
    let frames = events
        .iter()
        .filter(|e| e["ph"] == "X" && e["cat"] == "cpu")
        .count();
    assert!((40..=50).contains(&frames), "{frames} frames in the trace");
}

/// Camera-only motion reuses the shadow map / RSM: over 20 frames of orbiting the trace has
/// no `rsm` pass; the light move after them re-renders it exactly once.
#[test]
fn orbiting_the_camera_reuses_the_rsm_until_the_light_moves() {
    let Some(session) = setup() else { return };
    let mut script = String::new();
    for f in 5..25 {
        script += &format!("frame {f} orbit 3 0\n");
    }
    script += "frame 30 light_move 0.1 0 0\nframe 36 trace trace.json\nframe 37 quit\n";
    let r = session.view(&script, &["--width", "128", "--height", "96", "--no-vsync"]);
    r.assert_clean("orbit run");
    let events = session.trace_events("trace.json");
    let count = |name: &str| {
        events
            .iter()
            .filter(|e| e["ph"] == "X" && e["cat"] == "gpu" && e["name"] == name)
            .count()
    };
    let (rsm, gbuffer) = (count("rsm"), count("gbuffer"));
    eprintln!("trace: {gbuffer} G-buffer passes, {rsm} RSM passes");
    assert!(gbuffer >= 30, "{gbuffer} frames traced");
    // The first frame and the frame after the light move.
    assert_eq!(rsm, 2, "RSM passes in {gbuffer} frames");
}

/// A screenshot of the start view (`--no-ui`: no panel over it) equals `bounce render` of
/// the same view, size and scene: per RGB channel in 8-bit sRGB code values, mean
/// |diff| < 1 and max < 8.
#[test]
fn screenshot_equals_offscreen_render() {
    let Some(session) = setup() else { return };
    let size = ["--width", "256", "--height", "192"];
    let mut args = size.to_vec();
    args.push("--no-ui");
    let r = session.view("frame 3 screenshot view.png\nframe 4 quit\n", &args);
    r.assert_clean("screenshot run");
    let mut args = vec!["--frames", "2", "--out", "render.png"];
    args.extend_from_slice(&size);
    session.render(&args);
    let a = session.image("view.png");
    let b = session.image("render.png");
    let (mean, max) = image_difference(&a, &b);
    eprintln!("view vs render: mean |diff| {mean:.4}/255, max {max}/255");
    assert!(mean < 1.0, "mean |diff| {mean}/255");
    assert!(max < 8, "max |diff| {max}/255");
}

/// `view --path`: the window plays the motion frame by frame, as `render --path` renders
/// it: the screenshots before and after a light jump equal those frames of the offscreen
/// run, and differ from each other.
#[test]
fn a_path_plays_in_the_window_as_it_renders_offscreen() {
    let Some(session) = setup() else { return };
    let size = ["--width", "128", "--height", "96"];
    let path = ["--path", "orbit:20,light-jump:3:90", "--frames", "6"];
    let mut args = size.to_vec();
    args.extend_from_slice(&path);
    args.push("--no-ui");
    let r = session.view(
        "frame 2 screenshot a.png\nframe 4 screenshot b.png\nframe 5 quit\n",
        &args,
    );
    r.assert_clean("path run");
    let mut args = vec!["--out", "r.png"];
    args.extend_from_slice(&size);
    args.extend_from_slice(&path);
    session.render(&args);
    for (shot, frame) in [("a.png", "r_0002.png"), ("b.png", "r_0004.png")] {
        let (mean, max) = image_difference(&session.image(shot), &session.image(frame));
        eprintln!("{shot} vs {frame}: mean |diff| {mean:.4}/255, max {max}/255");
        assert!(
            mean < 1.0 && max < 8,
            "{shot} vs {frame}: mean {mean}, max {max}"
        );
    }
    let (mean, _) = image_difference(&session.image("a.png"), &session.image("b.png"));
    assert!(
        mean > 2.0,
        "the light jumped between the screenshots: mean |diff| {mean}"
    );
}

/// `minimize` (a 0×0 resize through the real resize handler) pauses rendering; `restore`
/// resumes it; no error, no validation message; the frames of the paused ticks are not
/// presented.
#[test]
fn minimize_and_restore_pause_without_errors() {
    let Some(session) = setup() else { return };
    let script = "\
        frame 5 minimize\n\
        frame 15 restore\n\
        frame 25 screenshot restored.png\n\
        frame 30 quit\n";
    let r = session.view(script, &["--width", "160", "--height", "120"]);
    r.assert_clean("minimize/restore");
    assert!(r.stdout.contains("paused (window is 0x0)"), "{}", r.stdout);
    assert!(r.stdout.contains("resumed"), "{}", r.stdout);
    let n = r.frames_presented();
    // Ticks 0-4 and 15-29 render: 20 frames (fewer if an acquire was out of date).
    assert!(
        (16..=20).contains(&n),
        "frames presented: {n}\n{}",
        r.stdout
    );
    assert_eq!(session.image("restored.png").dimensions(), (160, 120));
}

/// `--accumulate` in the window: the camera orbits (Tab), the light moves and turns and the window
/// is resized while the history accumulates: exit 0, no validation message, and the
/// temporal pass is timed in the trace.
#[test]
fn accumulating_while_the_camera_and_light_move_is_clean() {
    let Some(session) = setup() else { return };
    let script = "\
        frame 5 key Tab\n\
        frame 12 light_move 0.1 0 0\n\
        frame 18 resize 200 160\n\
        frame 24 key Shift+Right\n\
        frame 30 trace trace.json\n\
        frame 36 quit\n";
    let r = session.view(
        script,
        &[
            "--width",
            "160",
            "--height",
            "128",
            "--no-vsync",
            "--accumulate",
            "8",
        ],
    );
    r.assert_clean("accumulating run");
    let events = session.trace_events("trace.json");
    assert!(
        events
            .iter()
            .any(|e| e["cat"] == "gpu" && e["name"] == "indirect_temporal"),
        "no indirect_temporal pass in the trace"
    );
}

/// A storm: 100 real resizes on consecutive ticks, every third acquire out of date and
/// every fourth present suboptimal (`BOUNCE_FAULT`), each one recreating the swapchain.
/// Exit 0, no validation message (no leaked swapchain object at teardown), and the last
/// screenshot has the last size and equals `bounce render` of it. The panel is drawn over
/// every frame of the storm (its framebuffer follows each size) and hidden (`ui off`)
/// before the screenshot.
#[test]
fn a_storm_of_resizes_and_out_of_date_swapchains_ends_with_a_correct_frame() {
    let Some(session) = setup() else { return };
    let mut script = String::new();
    for k in 0..100 {
        let (w, h) = (96 + 8 * (k % 7), 64 + 8 * (k % 5));
        script += &format!("frame {} resize {w} {h}\n", 2 + k);
    }
    script += "frame 104 resize 128 96\nframe 105 ui off\n";
    script += "frame 112 screenshot last.png\nframe 113 quit\n";
    let r = session.view_env(
        &script,
        &["--width", "128", "--height", "96", "--no-vsync"],
        &[(
            "BOUNCE_FAULT",
            "out-of-date@acquire:%3,suboptimal@present:%4",
        )],
    );
    r.assert_clean("storm");
    let shot = session.image("last.png");
    assert_eq!(shot.dimensions(), (128, 96), "the last size");
    session.render(&[
        "--frames",
        "2",
        "--out",
        "render.png",
        "--width",
        "128",
        "--height",
        "96",
    ]);
    let (mean, max) = image_difference(&shot, &session.image("render.png"));
    eprintln!("storm's last frame vs render: mean |diff| {mean:.4}/255, max {max}/255");
    assert!(mean < 1.0 && max < 8, "mean {mean}, max {max}");
}

/// A lost device at a present, and at the acquire after it: a clear error naming the
/// injected fault, exit 1, no validation message; well within a second or two of the
/// fault (the window's frames take milliseconds here).
#[test]
fn a_lost_device_in_the_window_is_a_clear_error() {
    let Some(session) = setup() else { return };
    for (rule, at) in [
        ("device-lost@present:5", "at vkQueuePresentKHR"),
        ("device-lost@acquire:3", "at vkAcquireNextImageKHR"),
        ("device-lost@submit:9", "at vkQueueSubmit"),
    ] {
        let r = session.view_env(
            "frame 50 quit\n",
            &["--width", "96", "--height", "64", "--no-vsync"],
            &[("BOUNCE_FAULT", rule)],
        );
        r.assert_fails_cleanly(
            rule,
            &[
                "device was lost",
                at,
                &format!("injected by BOUNCE_FAULT={rule}"),
            ],
        );
    }
}

/// A swapchain that never hands out an image: the acquire's wait is bounded by
/// BOUNCE_FENCE_TIMEOUT_S, so the window fails with a clear error instead of hanging.
#[test]
fn a_swapchain_that_hands_out_no_image_is_an_error_after_the_timeout() {
    let Some(session) = setup() else { return };
    let r = session.view_env(
        "frame 50 quit\n",
        &["--width", "96", "--height", "64"],
        &[
            ("BOUNCE_FAULT", "no-image"),
            ("BOUNCE_FENCE_TIMEOUT_S", "1"),
        ],
    );
    r.assert_fails_cleanly(
        "no image",
        &["handed out no image within 1s", "BOUNCE_FAULT=no-image"],
    );
    // 1 s of waiting plus start-up and teardown; a hang would be the 120 s test limit.
    assert!(r.secs < 30.0, "{:.1} s", r.secs);
}

/// The window's own objects failing to be created (its fences, command buffers and
/// semaphores come first, then the swapchain's per-image semaphores, then the renderer's):
/// every N up to the first semaphore failures gives a clean error and no leak.
#[test]
fn the_windows_object_creation_failures_are_clean_errors() {
    let Some(session) = setup() else { return };
    let mut kinds = Vec::new();
    for n in 0..12 {
        let n = n.to_string();
        let r = session.view_env(
            "frame 5 quit\n",
            &["--width", "96", "--height", "64"],
            &[("BOUNCE_FAIL_OBJECT_AFTER", &n)],
        );
        let marker = format!("failed (injected by BOUNCE_FAIL_OBJECT_AFTER={n})");
        r.assert_fails_cleanly(&format!("N = {n}"), &[&marker]);
        let kind = r
            .stderr
            .lines()
            .find_map(|l| l.split("creating a ").nth(1))
            .and_then(|l| l.split(" failed").next())
            .unwrap_or("?")
            .to_string();
        kinds.push(kind);
    }
    eprintln!("first objects of a window: {kinds:?}");
    for k in ["fence", "command buffer", "semaphore"] {
        assert!(kinds.iter().any(|x| x == k), "no {k} among {kinds:?}");
    }
}

/// `bounce view … | head -1`: stdout closed before the window prints its tables; the
/// run finishes and exits 0 without a panic.
#[test]
fn a_closed_stdout_ends_the_window_quietly() {
    let Some(session) = setup() else { return };
    let script = session.path("script.txt");
    std::fs::write(&script, "frame 20 quit\n").unwrap();
    let args = ["view", "--width", "96", "--height", "64", "--script"];
    let args = [&args[..], &[script.to_str().unwrap()]].concat();
    let code = crate::common::cli::run_with_closed_pipes(
        session.dir.path(),
        &args,
        &[("DISPLAY", &session.display)],
    );
    assert_eq!(code, 0, "bounce view with stdout and stderr closed");
}

/// The panel (egui overlay, on by default): a scripted session that changes three
/// settings through `set`, one of them on every frame for 20 frames, hides and shows
/// the panel and screenshots with it on and off. Exit 0, no validation message; the
/// panel covers its area (top left) and nothing else: with the UI on the screenshot
/// differs there from the one with `ui off` by a mean of more than 20/255 and matches
/// it to < 1/255 right of the panel (x ≥ 520 of 640); the `ui` pass is timed in the trace only while the
/// panel shows; each `set` rebuilt the renderer with the new value.
#[test]
fn the_panel_draws_over_its_area_and_settings_change_from_the_script() {
    let Some(session) = setup() else { return };
    let mut script = String::from(
        "frame 3 screenshot on.png\n\
         frame 4 ui off\n\
         frame 6 screenshot off.png\n\
         frame 7 trace hidden.json\n\
         frame 8 ui on\n\
         frame 9 set rsm-samples 64\n\
         frame 10 set ssao false\n\
         frame 11 set indirect-scale 1/4\n",
    );
    for f in 12..32 {
        let n = if f % 2 == 0 { 32 } else { 48 };
        script += &format!("frame {f} set ssao-samples {n}\n");
    }
    // Frames are timed from the last rebuild on (a rebuild drops the frames in flight's
    // timings): 25 frames with the panel after it.
    script += "frame 34 screenshot changed.png\nframe 58 trace shown.json\nframe 59 quit\n";
    let r = session.view(
        &script,
        &["--width", "640", "--height", "400", "--no-vsync"],
    );
    r.assert_clean("panel session");
    for line in [
        "ui off",
        "ui on",
        "set rsm-samples 64",
        "set ssao false",
        "set indirect-scale 1/4",
        "set ssao-samples 48",
    ] {
        assert!(r.stdout.contains(line), "no {line:?} in\n{}", r.stdout);
    }
    let (on, off) = (session.image("on.png"), session.image("off.png"));
    let region = |img: &image::RgbImage, x0: u32, x1: u32, y0: u32, y1: u32| {
        image::imageops::crop_imm(img, x0, y0, x1 - x0, y1 - y0).to_image()
    };
    let (panel, _) = image_difference(
        &region(&on, 10, 300, 10, 200),
        &region(&off, 10, 300, 10, 200),
    );
    let (right, _) = image_difference(
        &region(&on, 520, 640, 0, 400),
        &region(&off, 520, 640, 0, 400),
    );
    eprintln!(
        "ui on vs off: mean |diff| {panel:.2}/255 over the panel, {right:.3}/255 right of it"
    );
    assert!(panel > 20.0, "the panel does not cover its area: {panel}");
    assert!(
        right < 1.0,
        "the panel changed the image right of it: {right}"
    );
    let ui_passes = |name: &str| {
        session
            .trace_events(name)
            .iter()
            .filter(|e| e["ph"] == "X" && e["cat"] == "gpu" && e["name"] == "ui")
            .count()
    };
    // The hidden trace's 120 frames include the 3 with the panel at the start.
    assert!(ui_passes("hidden.json") <= 4, "ui passes while hidden");
    assert!(ui_passes("shown.json") >= 20, "ui passes while shown");
}

/// `scene NAME` (the panel's scene list, from the script): the window switches to the
/// shipped room-sun (its camera, sun and `[display]`), and its screenshot equals `bounce
/// render --scene room-sun` (mean |diff| < 1/255, max < 8/255); the sun made a spot, then
/// a point light (`light 0 kind …`, the panel's light type) changes the image and
/// stays clean under validation; a scene that does not
/// exist is an error naming it and the script line, exit 1, no validation message.
#[test]
fn a_scene_picked_in_the_window_renders_as_offscreen() {
    let Some(session) = setup() else { return };
    let size = ["--width", "160", "--height", "120", "--no-ui"];
    let r = session.view(
        "frame 2 scene room-sun\nframe 8 screenshot sun.png\n\
         frame 9 light 0 kind spot\nframe 12 light 0 intensity 3\nframe 14 light 0 kind point\n\
         frame 18 screenshot point.png\nframe 19 quit\n",
        &size,
    );
    r.assert_clean("scene switch");
    for line in [
        "scene room-sun: ",
        "light 0 kind spot",
        "light 0 intensity 3",
        "light 0 kind point",
    ] {
        assert!(r.stdout.contains(line), "no {line:?} in\n{}", r.stdout);
    }
    // The sun turned spot, then point light: another image.
    let (changed, _) = image_difference(&session.image("sun.png"), &session.image("point.png"));
    assert!(changed > 2.0, "the light's type changed nothing: {changed}");
    session.render(&[
        "--scene", "room-sun", "--frames", "2", "--out", "r.png", "--width", "160", "--height",
        "120",
    ]);
    let (mean, max) = image_difference(&session.image("sun.png"), &session.image("r.png"));
    eprintln!("room-sun in the window vs render: mean |diff| {mean:.4}/255, max {max}/255");
    assert!(mean < 1.0 && max < 8, "mean {mean}, max {max}");
    let bad = session.view("frame 2 scene no-such-scene\nframe 5 quit\n", &size);
    bad.assert_fails_cleanly(
        "missing scene",
        &["script line 1", "cannot load the scene \"no-such-scene\""],
    );
}

/// The number after `what` in `line` (`… indirect rel RMSE 12.3 %, …` → 12.3).
fn number_after(line: &str, what: &str) -> f64 {
    let rest = &line[line
        .find(what)
        .unwrap_or_else(|| panic!("no {what:?} in {line:?}"))
        + what.len()..];
    rest.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .find(|w| !w.is_empty())
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("no number after {what:?} in {line:?}"))
}

/// "Measure this view" from the script: `measure 32 16` traces the truth of the view
/// (32 px on the longer side, 16 samples/pixel) while the window goes on, and the script
/// waits for it (its screenshot comes after the result line); the indirect error is a
/// real one (between 1 % and 60 % at this size and noise) and, as the positive control,
/// 100 % with indirect light switched off (`set indirect false`); FLIP
/// is in (0, 0.5). `click truth` / `click error` switch the panel's image: the three
/// screenshots differ where the panel shows it (mean > 2/255) and match right of the
/// panel (< 1/255). An unknown label is an error listing the labels on screen.
#[test]
fn measuring_the_view_from_the_script_reports_its_errors_and_shows_the_truth() {
    let Some(session) = setup() else { return };
    let r = session.view(
        "frame 3 measure 32 16\nframe 4 screenshot image.png\nframe 5 click truth\n\
         frame 7 screenshot truth.png\nframe 8 click error\nframe 10 screenshot error.png\n\
         frame 11 set indirect false\nframe 13 measure\nframe 14 quit\n",
        &["--width", "480", "--height", "320", "--no-vsync"],
    );
    r.assert_clean("measure session");
    let results: Vec<&str> = r
        .stdout
        .lines()
        .filter(|l| l.starts_with("measure: 32x21, 16 samples/pixel: "))
        .collect();
    assert_eq!(results.len(), 2, "two measurements in\n{}", r.stdout);
    let (rmse, flip) = (
        number_after(results[0], "indirect rel RMSE"),
        number_after(results[0], "FLIP"),
    );
    eprintln!("measured: indirect rel RMSE {rmse} %, FLIP {flip}");
    assert!((1.0..60.0).contains(&rmse), "{}", results[0]);
    assert!(flip > 0.0 && flip < 0.5, "{}", results[0]);
    let off = number_after(results[1], "indirect rel RMSE");
    assert!((off - 100.0).abs() < 0.05, "indirect off: {}", results[1]);
    let at = |s: &str| r.stdout.find(s).unwrap_or_else(|| panic!("no {s:?}"));
    assert!(at(results[0]) < at("image.png"), "the script did not wait");
    for line in [
        "click truth",
        "measure: showing the truth",
        "measure: showing the error",
    ] {
        assert!(r.stdout.contains(line), "no {line:?} in\n{}", r.stdout);
    }
    let region = |img: &image::RgbImage, (x0, x1): (u32, u32), (y0, y1): (u32, u32)| {
        image::imageops::crop_imm(img, x0, y0, x1 - x0, y1 - y0).to_image()
    };
    // The measured image's place in the panel (below the section's text and toggles),
    // and the view right of the panel.
    let (picture, right) = (((60, 300), (220, 310)), ((400, 480), (0, 320)));
    let shots = ["image.png", "truth.png", "error.png"].map(|n| session.image(n));
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        let d = |(x, y)| image_difference(&region(&shots[a], x, y), &region(&shots[b], x, y)).0;
        let (p, q) = (d(picture), d(right));
        eprintln!(
            "shots {a} vs {b}: {p:.2}/255 over the measured image, {q:.3}/255 right of the panel"
        );
        assert!(p > 2.0, "the panel's image did not change ({a} vs {b})");
        assert!(q < 1.0, "the view changed right of the panel ({a} vs {b})");
    }
    let r = session.view(
        "frame 2 click nope\n",
        &["--width", "480", "--height", "320"],
    );
    r.assert_fails_cleanly(
        "click on no widget",
        &[
            "script line 1",
            "no widget labelled \"nope\" is on the panel (on screen now: ",
            "Measure this view",
        ],
    );
}

/// Median GPU frame time (the sum of a frame's passes) of the last `n` frames of a trace.
fn last_frames_median_ms(events: &[serde_json::Value], n: usize) -> f64 {
    let mut frames: std::collections::BTreeMap<u64, f64> = Default::default();
    for e in events
        .iter()
        .filter(|e| e["ph"] == "X" && e["cat"] == "gpu")
    {
        *frames
            .entry(e["args"]["frame"].as_u64().unwrap())
            .or_default() += e["args"]["ms"].as_f64().unwrap();
    }
    let mut last: Vec<f64> = frames.values().rev().take(n).copied().collect();
    assert_eq!(last.len(), n, "fewer than {n} frames in the trace");
    last.sort_by(f64::total_cmp);
    last[n / 2]
}

/// `--target-ms T`: the budget is taken from a first run's frame time at the default
/// samples (T = that time less half its indirect passes, a budget the samples can fill);
/// the second run settles within 10 % of T before its first trace, and settles again
/// within 10 % after a resize to 0.75× the size (the resize starts the controller afresh).
/// Each trace's last 24 frames have a median GPU frame time within 25 % of T: a check
/// that the trace agrees with the controller's windows, loose because this machine's
/// speed drifts within a run (the same settings measured 91.6 ms in the settling window
/// and 67.8 ms in the trace a hundred frames later), and tight enough to fail when the
/// budget is not kept (left at its samples, the smaller frame measured 40 % under T in
/// one run). The panel shows the budget; validation stays clean. A budget that is not
/// one is refused by the argument parser.
#[test]
fn a_frame_budget_is_met_within_ten_percent_and_kept_after_a_resize() {
    let Some(session) = setup() else { return };
    let size = ["--width", "256", "--height", "192", "--no-vsync"];
    let first = session.view(
        // A window is 8 to 32 frames after 2 skipped (view::budget): 40 frames hold one.
        "frame 40 quit\n",
        &[&size[..], &["--target-ms", "60000"]].concat(),
    );
    first.assert_clean("budget probe");
    let probe = first
        .stdout
        .lines()
        .find(|l| l.starts_with("target-ms: median "))
        .unwrap_or_else(|| panic!("no measurement in\n{}", first.stdout));
    let (t0, ind) = (
        number_after(probe, "median"),
        number_after(probe, "(indirect"),
    );
    let target = t0 - 0.5 * ind;
    eprintln!("probe: {t0:.2} ms, indirect {ind:.2} ms: budget {target:.2} ms");
    let t = format!("{target:.2}");
    let r = session.view(
        // Up to seven steps of up to 34 frames each way (a noisy window grows to 32
        // frames; in a CI run a window slowed by the machine sent a step the wrong way
        // and the first 160 frames did not settle).
        "frame 240 trace before.json\nframe 241 screenshot budget.png\n\
         frame 242 resize 192 144\nframe 480 trace after.json\nframe 481 quit\n",
        &[&size[..], &["--target-ms", &t]].concat(),
    );
    r.assert_clean("budget run");
    let settled: Vec<&str> = r
        .stdout
        .lines()
        .filter(|l| l.starts_with("target-ms: settled at rsm-samples "))
        .collect();
    eprintln!("{}", settled.join("\n"));
    let at = |s: &str| r.stdout.find(s).unwrap();
    let resized = at("renderer resized to 192x144");
    let after_resize = settled.iter().rev().find(|&&l| at(l) > resized);
    let (Some(before), Some(after)) = (settled.first(), after_resize) else {
        panic!("did not settle before and after the resize:\n{}", r.stdout);
    };
    for line in [before, after] {
        let off = number_after(line.split(", ").nth(1).unwrap(), "");
        assert!(off.abs() <= 10.0, "{line}");
    }
    assert!(at(before) < at("before.json"), "settled after the trace");
    for (trace, what) in [
        ("before.json", "before the resize"),
        ("after.json", "after it"),
    ] {
        let m = last_frames_median_ms(&session.trace_events(trace), 24);
        eprintln!("{what}: median {m:.2} ms for a budget of {target:.2} ms");
        assert!(
            (m / target - 1.0).abs() <= 0.25,
            "{what}: median {m:.2} ms is not within 25 % of {target:.2} ms"
        );
    }
    let bad = bounce(
        session.dir.path(),
        &session.display,
        &["view", "--target-ms", "0"],
    );
    assert_eq!(bad.code, Some(2), "{}", bad.stderr);
    assert!(
        bad.stderr
            .contains("0 ms is not a frame budget (0.1 to 60000 ms)"),
        "{}",
        bad.stderr
    );
}

/// The buffer viewer, driven from the script: `click Buffers` opens the section, `click
/// refresh thumbnails` renders every buffer small (`thumbnails: 14 buffers at 96x60`), a
/// click on the albedo thumbnail shows it full screen (with the panel hidden the
/// screenshot equals `bounce render --view albedo`: mean |diff| < 1/255), and `pointer X
/// Y` prints the value under the cursor, which is that render's pixel there, linear
/// (within 0.01).
#[test]
fn the_buffer_viewer_shows_a_thumbnail_full_screen_and_the_value_under_the_cursor() {
    let Some(session) = setup() else { return };
    let r = session.view(
        "frame 3 click Buffers\nframe 5 click refresh thumbnails\nframe 8 click view albedo\n\
         frame 10 ui off\nframe 12 pointer 320 200\nframe 14 screenshot albedo.png\nframe 15 quit\n",
        &["--width", "640", "--height", "400", "--no-vsync"],
    );
    r.assert_clean("buffer viewer");
    for line in ["thumbnails: 14 buffers at 96x60", "click view albedo"] {
        assert!(r.stdout.contains(line), "no {line:?} in\n{}", r.stdout);
    }
    let probe = r
        .stdout
        .lines()
        .find_map(|l| l.strip_prefix("under the cursor: albedo at (320, 200): "))
        .unwrap_or_else(|| panic!("no albedo value under the cursor in\n{}", r.stdout));
    let value: Vec<f64> = probe
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    session.render(&[
        "--width",
        "640",
        "--height",
        "400",
        "--view",
        "albedo",
        "--out",
        "offscreen.png",
    ]);
    let offscreen = session.image("offscreen.png");
    let linear = |c: u8| {
        let c = c as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let px = offscreen.get_pixel(320, 200).0;
    eprintln!("under the cursor {value:?}, offscreen sRGB {px:?}");
    for k in 0..3 {
        assert!(
            (value[k] - linear(px[k])).abs() < 0.01,
            "channel {k}: {} under the cursor, {} offscreen",
            value[k],
            linear(px[k])
        );
    }
    let (mean, _) = image_difference(&session.image("albedo.png"), &offscreen);
    assert!(mean < 1.0, "the albedo is not full screen: {mean}/255 off");
}
