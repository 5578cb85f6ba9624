//! The command line as a Unix tool: output formats from extensions, every output path
//! checked before any work, atomic writes, `--stats -`, quiet broken pipes, one path per
//! output; `--scene` names; the one-light rule; boolean environment switches; `--help`,
//! `--version` and `devices`. The real binary runs in a child process, at 16×16.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const SCENE: &str = "[camera]\neye = [0, 1, 3.4]\ntarget = [0, 1, 0]\nfov = 40.0\n\
                     [[light]]\nposition = [0, 1.9, 0]\ndirection = [0, -1, 0]\n\
                     inner = 30.0\nouter = 40.0\nintensity = 10.0\n";

use crate::common::cli::Run;

fn bounce(cwd: &Path, args: &[&str], env: &[(&str, &str)]) -> Run {
    crate::common::cli::run(cwd, args, env)
}

fn render(dir: &Path, args: &[&str]) -> Run {
    let mut all = vec!["render", "--width", "16", "--height", "16", "--frames", "1"];
    all.extend_from_slice(args);
    bounce(dir, &all, &[])
}

/// `render` at 16² for `frames` frames, writing `out`.
fn render_args<'a>(frames: &'a str, out: &'a str) -> [&'a str; 9] {
    [
        "render", "--width", "16", "--height", "16", "--frames", frames, "--out", out,
    ]
}

fn temp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

#[test]
fn out_exr_writes_an_exr_and_png_a_png() {
    let d = temp();
    let exr = d.path().join("x.exr");
    let png = d.path().join("y.png");
    render(d.path(), &["--out", &s(&exr)]).ok();
    let bytes = std::fs::read(&exr).unwrap();
    assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "EXR magic");
    let (w, h, px) = bounce::output::read_linear_rgb(&exr).unwrap();
    assert_eq!((w, h), (16, 16));
    // Linear HDR: some lit pixel, no clamping to a display range needed.
    assert!(px.iter().any(|&v| v > 0.0));
    render(d.path(), &["--out", &s(&png)]).ok();
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
    // Atomic writes leave no temporary files behind.
    let leftovers: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn bad_outputs_are_refused_before_rendering() {
    let d = temp();
    let p = |n: &str| s(&d.path().join(n));
    render(d.path(), &["--out", &p("x.jpg")])
        .fails_with(&["--out", "x.jpg", "unsupported image format", ".exr"])
        .before_rendering();
    render(d.path(), &["--exr", &p("x.png")])
        .fails_with(&["--exr", "must be written as .exr"])
        .before_rendering();
    render(d.path(), &["--out", "/nonexistent-dir/x.png"])
        .fails_with(&["--out", "/nonexistent-dir", "does not exist"])
        .before_rendering();
    // Even root cannot create files in /proc.
    render(d.path(), &["--stats", "/proc/bounce-stats.json"])
        .fails_with(&["--stats", "cannot write to directory /proc"])
        .before_rendering();
    std::fs::create_dir(d.path().join("sub")).unwrap();
    render(d.path(), &["--out", &p("sub")])
        .fails_with(&["unsupported image format"])
        .before_rendering();
    render(d.path(), &["--out", &p("a.exr"), "--exr", &p("a.exr")])
        .fails_with(&["--out and --exr both name", "a.exr"])
        .before_rendering();
    render(d.path(), &["--out", &p("a.png"), "--stats", "./a.png"])
        .fails_with(&["--out and --stats both name"])
        .before_rendering();
    // Nothing was created by the refused runs.
    assert!(!d.path().join("a.png").exists() && !d.path().join("x.jpg").exists());
}

#[test]
fn stats_dash_writes_json_to_stdout_and_the_table_to_stderr() {
    let d = temp();
    let r = render(
        d.path(),
        &["--out", &s(&d.path().join("o.png")), "--stats", "-"],
    );
    r.ok();
    let v: serde_json::Value = serde_json::from_str(&r.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}):\n{}", r.stdout));
    assert_eq!(v["width"], 16);
    assert!(v["passes"].as_array().is_some_and(|p| !p.is_empty()));
    assert!(r.stderr.contains("frame (sum)"), "{}", r.stderr);
    assert!(!d.path().join("-").exists());
}

fn closed_pipes(dir: &Path, args: &[&str]) -> i32 {
    crate::common::cli::run_with_closed_pipes(dir, args, &[])
}

/// Runs with stdout a pipe whose reading end is closed before the child writes.
fn closed_pipe(dir: &Path, args: &[&str]) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .args(args)
        .current_dir(dir)
        .env_remove("RUST_LOG")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    (status.code().unwrap_or(-1), err)
}

#[test]
fn a_closed_stdout_ends_quietly_with_the_usual_status() {
    let d = temp();
    let out = s(&d.path().join("o.png"));
    for args in [vec!["devices"], render_args("1", &out).to_vec()] {
        let (code, err) = closed_pipe(d.path(), &args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{args:?}: {err}"
        );
    }
    assert!(Path::new(&out).is_file(), "render still wrote its image");
    let (code, err) = closed_pipe(d.path(), &["compare", &out, &out]);
    assert_eq!(code, 0, "compare: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn closed_stdout_and_stderr_end_render_and_bench_quietly() {
    // `bounce … 2>&1 | head -1` with the reader gone: every message to either stream is
    // dropped, the work is done, the status is the usual one (a panic would be 101).
    let d = temp();
    let out = s(&d.path().join("o.png"));
    let bench_out = s(&d.path().join("bench"));
    for args in [
        render_args("2", &out).to_vec(),
        vec![
            "bench", "--speed", "--scenes", "default", "--width", "32", "--height", "32",
            "--frames", "1", "--rounds", "1", "--out", &bench_out,
        ],
        vec!["devices"],
    ] {
        assert_eq!(closed_pipes(d.path(), &args), 0, "{args:?}");
    }
    assert!(Path::new(&out).is_file(), "render wrote its image");
    assert!(
        Path::new(&bench_out).join("speed.md").is_file(),
        "bench wrote its table"
    );
    // A failure's message is dropped too, its status kept.
    let code = closed_pipes(d.path(), &["render", "--width", "0"]);
    assert!(code == 1 || code == 2, "exit {code}");
}

#[test]
fn a_lost_device_leaves_whole_outputs_or_none() {
    // VK_ERROR_DEVICE_LOST at the first frame's submission, at a wait in the second
    // frame and at the readback's wait: exit 1 with the error naming the fault, every
    // object destroyed (validation counts leaks at teardown: 0), and each output either
    // absent or a whole file that decodes; no temporary file is left beside them.
    let d = temp();
    let base = render(d.path(), &["--out", &s(&d.path().join("clean.png"))]);
    base.ok();
    for rule in [
        "device-lost@submit:2",
        "device-lost@wait:4",
        "device-lost@wait:6",
        "device-lost@submit:%1",
    ] {
        let dir = temp();
        let (png, exr, json) = (
            dir.path().join("o.png"),
            dir.path().join("o.exr"),
            dir.path().join("o.json"),
        );
        let r = bounce(
            dir.path(),
            &[
                "render",
                "--width",
                "16",
                "--height",
                "16",
                "--frames",
                "2",
                "--out",
                &s(&png),
                "--exr",
                &s(&exr),
                "--stats",
                &s(&json),
            ],
            &[("BOUNCE_FAULT", rule)],
        );
        r.fails_with(&[
            "the Vulkan device was lost",
            &format!("injected by BOUNCE_FAULT={rule}"),
        ])
        .validated();
        assert!(
            r.elapsed < base.elapsed + std::time::Duration::from_secs(2),
            "{rule}: {:?} against {:?} for a whole clean run",
            r.elapsed,
            base.elapsed
        );
        if png.exists() {
            image::open(&png).expect("a whole PNG");
        }
        if exr.exists() {
            image::open(&exr).expect("a whole EXR");
        }
        if json.exists() {
            serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&json).unwrap())
                .expect("whole JSON");
        }
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .filter(|n| !["o.png", "o.exr", "o.json"].contains(&n.to_str().unwrap_or("")))
            .collect();
        assert!(left.is_empty(), "{rule}: left behind {left:?}");
    }
}

#[test]
fn scene_names_resolve_like_bench() {
    let d = temp();
    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets");
    bounce(
        d.path(),
        &["render", "--scene", "nonesuch", "--out", "o.png"],
        &[],
    )
    .fails_with(&["no scene named \"nonesuch\"", "bunny", "windmill"])
    .before_rendering();
    bounce(
        d.path(),
        &["render", "--scene", "x.fbx", "--out", "o.png"],
        &[],
    )
    .fails_with(&["unknown scene file type", ".glb"]);
    if !assets.join("stanford-bunny").is_dir() {
        println!("skipping the bunny render: {} not found", assets.display());
        return;
    }
    let a = s(&assets);
    render(
        d.path(),
        &["--scene", "bunny", "--assets", &a, "--out", "o.png"],
    )
    .ok();
}

#[test]
fn more_than_eight_lights_are_refused_naming_the_file_and_the_count() {
    let d = temp();
    let light = SCENE
        .split("[[light]]")
        .nth(1)
        .map(|l| format!("[[light]]{l}"))
        .unwrap();
    let toml = format!("{SCENE}{}", light.repeat(bounce::scene::MAX_LIGHTS));
    let p = d.path().join("nine.toml");
    std::fs::write(&p, toml).unwrap();
    render(d.path(), &["--scene", &s(&p)])
        .fails_with(&["nine.toml", "light", "9 lights", "at most 8", "remove 1"])
        .before_rendering();
}

#[test]
fn display_settings_from_flags_and_scene_files() {
    let d = temp();
    render(d.path(), &["--tonemap", "filmic"]).fails_with(&["--tonemap", "reinhard", "aces"]);
    render(d.path(), &["--exposure", "0"]).fails_with(&["exposure"]);
    let p = d.path().join("t.toml");
    std::fs::write(&p, format!("{SCENE}[display]\ntonemap = \"filmic\"\n")).unwrap();
    render(d.path(), &["--scene", &s(&p)]).fails_with(&["t.toml", "display.tonemap", "filmic"]);
    std::fs::write(&p, format!("{SCENE}[display]\nexposure = -1\n")).unwrap();
    render(d.path(), &["--scene", &s(&p)]).fails_with(&["display.exposure", "> 0"]);
    std::fs::write(&p, format!("{SCENE}[display]\ngamma = 2\n")).unwrap();
    render(d.path(), &["--scene", &s(&p)]).fails_with(&["gamma"]);
}

/// The settings vocabulary: a scene file's `[settings]` sets what the flags set, a flag
/// overrides the file, the stats JSON lists every setting, and a bad key or value is an
/// error naming the file and the key before anything renders.
#[test]
fn render_settings_from_scene_files_and_flags() {
    let d = temp();
    let p = d.path().join("t.toml");
    std::fs::write(
        &p,
        format!("{SCENE}[settings]\nrsm_samples = 64\nindirect_scale = \"1/4\"\nssao = false\n"),
    )
    .unwrap();
    let stats = |extra: &[&str]| {
        let mut args = vec!["--scene", p.to_str().unwrap(), "--stats", "-"];
        args.extend_from_slice(extra);
        let r = render(d.path(), &args);
        r.ok();
        let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("stats JSON");
        v
    };
    let v = stats(&[]);
    let setting = |v: &serde_json::Value, k: &str| v["settings"][k].as_str().unwrap().to_string();
    assert_eq!(setting(&v, "rsm-samples"), "64");
    assert_eq!(setting(&v, "indirect-scale"), "1/4");
    assert_eq!(setting(&v, "ssao"), "false");
    assert_eq!(setting(&v, "visibility"), "rsm-camera", "a default");
    let ssao = v["passes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "ssao");
    assert_eq!(ssao.unwrap()["status"], "skipped");
    let v = stats(&["--rsm-samples", "32"]);
    assert_eq!(setting(&v, "rsm-samples"), "32", "the flag wins");
    assert_eq!(
        setting(&v, "indirect-scale"),
        "1/4",
        "the file's other keys stay"
    );
    std::fs::write(&p, format!("{SCENE}[settings]\nrsm_samples = 5000\n")).unwrap();
    render(d.path(), &["--scene", &s(&p)])
        .fails_with(&["t.toml", "settings.rsm_samples", "1..=1024", "5000"])
        .before_rendering();
    std::fs::write(&p, format!("{SCENE}[settings]\nsamples = 64\n")).unwrap();
    render(d.path(), &["--scene", &s(&p)])
        .fails_with(&[
            "t.toml",
            "settings.samples",
            "is not a setting",
            "rsm_samples",
        ])
        .before_rendering();
    // The same ranges on the command line, before anything renders.
    render(d.path(), &["--rsm-samples", "5000"])
        .fails_with(&["--rsm-samples", "1..=1024"])
        .before_rendering();
}

/// `render --path`: every frame written (NAME_NNNN or a {frame} pattern), the light jump
/// changes the image at its frame and nowhere else, `--path orbit:DEG`'s last frame is
/// `--orbit DEG`'s image, and bad paths are refused naming the motion.
#[test]
fn a_path_renders_and_writes_every_frame() {
    let d = temp();
    let f = |name: &str| std::fs::read(d.path().join(name)).unwrap();
    // `render` without its --frames 1.
    let frames = |args: &[&str]| {
        let mut all = vec!["render", "--width", "16", "--height", "16"];
        all.extend_from_slice(args);
        bounce(d.path(), &all, &[])
    };
    frames(&[
        "--frames",
        "4",
        "--path",
        "light-jump:2:90",
        "--out",
        "j.png",
    ])
    .validated()
    .mentions(&["wrote 4 frames", "j_0000.png", "j_0003.png"]);
    assert_eq!(
        f("j_0000.png"),
        f("j_0001.png"),
        "the light has not moved yet"
    );
    assert_ne!(
        f("j_0001.png"),
        f("j_0002.png"),
        "the light jumped at frame 2"
    );
    assert_eq!(f("j_0002.png"), f("j_0003.png"), "and stays");
    frames(&[
        "--frames",
        "3",
        "--path",
        "orbit:30",
        "--out",
        "o_{frame}.png",
    ])
    .validated();
    frames(&["--frames", "3", "--orbit", "30", "--out", "last.png"]).validated();
    assert_ne!(f("o_0000.png"), f("o_0001.png"), "the camera moves");
    assert_eq!(
        f("o_0002.png"),
        f("last.png"),
        "--orbit writes the last frame"
    );
    render(d.path(), &["--path", "spin:3"])
        .exit_code(2)
        .fails_with(&["unknown motion \"spin\"", "orbit:DEG", "light-jump:K:DEG"])
        .before_rendering();
    frames(&["--frames", "3", "--path", "light-jump:5:30"])
        .exit_code(1)
        .fails_with(&["light-jump:5", "frames 0..2"]);
    render(d.path(), &["--path", "orbit:3", "--orbit", "3"]).exit_code(2);
}

/// `render --path keys` plays the scene file's keyframes (`scenes/room-walk.toml`: the
/// camera walks and the spot rises): every frame differs from the others, frame 0 is the
/// plain render (the first keys are the scene's camera and light), and `keys` is refused
/// on a scene without keys and beside a motion of what the keys already move.
#[test]
fn a_keyframe_path_plays_the_scene_files_keys() {
    let d = temp();
    let f = |name: &str| std::fs::read(d.path().join(name)).unwrap();
    let walk = s(&crate::common::scenes_dir().join("room-walk.toml"));
    let size = ["--width", "32", "--height", "32"];
    let run = |args: &[&str]| {
        let mut all = vec!["render", "--scene", &walk];
        all.extend_from_slice(&size);
        all.extend_from_slice(args);
        bounce(d.path(), &all, &[])
    };
    run(&["--path", "keys", "--frames", "3", "--out", "k.png"])
        .validated()
        .mentions(&["wrote 3 frames", "k_0000.png", "k_0002.png"]);
    run(&["--frames", "1", "--out", "plain.png"]).validated();
    let frames = [f("k_0000.png"), f("k_0001.png"), f("k_0002.png")];
    assert_ne!(frames[0], frames[1], "frame 1 moved");
    assert_ne!(frames[1], frames[2], "frame 2 moved on");
    assert_ne!(frames[0], frames[2], "and is not back at the start");
    assert_eq!(
        frames[0],
        f("plain.png"),
        "frame 0 is at the first keys: the scene's camera and light"
    );
    // Camera keys and a camera motion: refused, naming both.
    run(&["--path", "keys,orbit:30", "--frames", "3"])
        .exit_code(1)
        .fails_with(&["--path keys and orbit:30", "camera"]);
    // A scene without keys.
    std::fs::write(d.path().join("t.toml"), SCENE).unwrap();
    bounce(
        d.path(),
        &[
            "render", "--scene", "t.toml", "--path", "keys", "--frames", "3",
        ],
        &[],
    )
    .exit_code(1)
    .fails_with(&["--path keys", "no keyframes"]);
}

#[test]
fn environment_switches_are_booleans() {
    let d = temp();
    let out = s(&d.path().join("o.png"));
    let args = render_args("1", &out);
    bounce(d.path(), &args, &[("BOUNCE_VALIDATION", "maybe")])
        .fails_with(&["BOUNCE_VALIDATION", "\"maybe\"", "not a boolean"])
        .before_rendering();
    bounce(d.path(), &args, &[("BOUNCE_CHECK_FINITE", "2")])
        .fails_with(&["BOUNCE_CHECK_FINITE", "not a boolean"]);
    // "false" is off: no validation layer, so no message count at exit.
    let r = bounce(d.path(), &args, &[("BOUNCE_VALIDATION", "false")]);
    r.ok();
    assert!(!r.stderr.contains("validation:"), "{}", r.stderr);
    let r = bounce(d.path(), &args, &[("BOUNCE_VALIDATION", "yes")]);
    r.ok();
    assert!(
        r.stderr.contains("validation: 0 message(s)"),
        "{}",
        r.stderr
    );
}

#[test]
fn help_version_and_devices() {
    let d = temp();
    let r = bounce(d.path(), &["--help"], &[]);
    r.ok();
    for part in [
        "BOUNCE_VALIDATION",
        "BOUNCE_CHECK_FINITE",
        "RUST_LOG",
        "1/true/yes/on",
    ] {
        assert!(
            r.stdout.contains(part),
            "--help lacks {part}:\n{}",
            r.stdout
        );
    }
    let r = bounce(d.path(), &["--version"], &[]);
    r.ok();
    assert!(r.stdout.contains("(commit "), "{}", r.stdout);
    let r = bounce(d.path(), &["devices"], &[]);
    r.ok();
    for part in ["driver", "Vulkan 1.", "timestamps", "* = picked"] {
        assert!(
            r.stdout.contains(part),
            "devices lacks {part}:\n{}",
            r.stdout
        );
    }
    bounce(d.path(), &["devices", "--device", "no-such-gpu"], &[]).fails_with(&["no-such-gpu"]);
}

#[test]
fn every_flag_has_help_text() {
    let d = temp();
    let commands: &[&[&str]] = &[
        &["render"],
        &["reference", "ao"],
        &["reference", "indirect"],
        &["reference", "groundtruth"],
        &["export-mitsuba"],
        &["compare"],
        &["devices"],
        &["view"],
        &["bench"],
    ];
    for c in commands {
        let mut args = c.to_vec();
        args.push("--help");
        let r = bounce(d.path(), &args, &[]);
        r.ok();
        let lines: Vec<&str> = r.stdout.lines().collect();
        let mut flags = 0;
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim_start();
            let is_flag = t.starts_with("--") || (t.starts_with('-') && t.get(2..4) == Some(", "));
            if !is_flag {
                continue;
            }
            flags += 1;
            // clap puts the help after the flag, or on the next line when it is long.
            let same_line = t.split("  ").filter(|p| !p.trim().is_empty()).count() > 1;
            let next = lines.get(i + 1).map(|n| n.trim_start()).unwrap_or("");
            let next_line = !next.is_empty() && !next.starts_with('-');
            assert!(
                same_line || next_line,
                "bounce {}: {t:?} has no help text",
                c.join(" ")
            );
        }
        assert!(
            flags > 0,
            "bounce {}: no flags parsed from\n{}",
            c.join(" "),
            r.stdout
        );
    }
}

#[test]
fn rust_log_info_and_debug_say_what_happens() {
    let d = temp();
    let out = s(&d.path().join("o.png"));
    let args = render_args("2", &out);
    let quiet = bounce(d.path(), &args, &[]);
    quiet.ok();
    assert!(!quiet.stderr.contains(" INFO "), "{}", quiet.stderr);
    let info = bounce(d.path(), &args, &[("RUST_LOG", "info")]);
    info.ok();
    for part in [
        "device: ",
        "scene default: 664 triangles",
        "settings: 16x16",
        "pass plan: gbuffer",
        "allocations after frame 1: ",
        "timings: frame ",
    ] {
        assert!(
            info.stderr.contains(part),
            "RUST_LOG=info lacks {part:?}:\n{}",
            info.stderr
        );
    }
    let debug = bounce(d.path(), &args, &[("RUST_LOG", "debug")]);
    debug.ok();
    for part in ["allocation: ", "frame 2: "] {
        assert!(
            debug.stderr.contains(part),
            "RUST_LOG=debug lacks {part:?}:\n{}",
            debug.stderr
        );
    }
}

/// A verb accepts only the flags it uses. Each of these was accepted and ignored
/// before (`view` took render's file and run flags; the references took every frame flag).
#[test]
fn each_verb_rejects_the_flags_it_would_ignore() {
    let d = temp();
    let rejected: &[(&[&str], &[&str])] = &[
        (&["view"], &["--out", "x.png"]),
        (&["view"], &["--exr", "x.exr"]),
        (&["view"], &["--stats", "s.json"]),
        (&["view"], &["--orbit", "10"]),
        (&["view"], &["--check-leaks"]),
        (&["reference", "ao"], &["--stats", "s.json"]),
        (&["reference", "ao"], &["--frames", "2"]),
        (&["reference", "ao"], &["--view", "ao"]),
        (&["reference", "ao"], &["--rsm-samples", "10"]),
        (&["reference", "ao"], &["--exposure", "2"]),
        (&["reference", "indirect"], &["--view", "final"]),
        (&["reference", "indirect"], &["--stats", "s.json"]),
        (&["reference", "indirect"], &["--exr", "x.exr"]),
        (&["reference", "groundtruth"], &["--ambient", "0"]),
        (&["reference", "groundtruth"], &["--rsm-size", "64"]),
        (&["reference", "groundtruth"], &["--out", "gt.png"]),
        (&["reference", "groundtruth"], &["--device", "llvmpipe"]),
    ];
    for (verb, flag) in rejected {
        let mut args = verb.to_vec();
        args.extend_from_slice(flag);
        let r = bounce(d.path(), &args, &[]);
        r.exit_code(2)
            .fails_with(&[&format!("unexpected argument '{}'", flag[0])])
            .before_rendering();
    }
    // --frames belongs to a path in the window (and in the truth).
    for verb in [&["view"][..], &["reference", "groundtruth"]] {
        let mut args = verb.to_vec();
        args.extend_from_slice(&["--frames", "3"]);
        bounce(d.path(), &args, &[])
            .exit_code(2)
            .fails_with(&["--path"])
            .before_rendering();
    }
    // The flags each verb does use still parse (help lists them).
    let kept: &[(&[&str], &[&str])] = &[
        (
            &["view"],
            &[
                "--view",
                "--rsm-samples",
                "--exposure",
                "--device",
                "--script",
            ],
        ),
        (
            &["reference", "ao"],
            &["--ssao-radius", "--out", "--exr", "--scale"],
        ),
        (
            &["reference", "indirect"],
            &["--rsm-samples", "--visibility", "--out", "--tile"],
        ),
        (
            &["reference", "groundtruth"],
            &["--exr", "--tonemap", "--spp", "--scene"],
        ),
        (
            &["render"],
            &["--out", "--stats", "--orbit", "--check-leaks", "--view"],
        ),
    ];
    for (verb, flags) in kept {
        let mut args = verb.to_vec();
        args.push("--help");
        let r = bounce(d.path(), &args, &[]);
        r.ok();
        for f in *flags {
            assert!(
                r.stdout.contains(&format!("{f} ")) || r.stdout.contains(&format!("{f}\n")),
                "bounce {} lacks {f}:\n{}",
                verb.join(" "),
                r.stdout
            );
        }
    }
}
