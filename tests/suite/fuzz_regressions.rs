//! Inputs found by fuzzing the scene loader (`fuzz/`, see fuzz/README.md), kept in
//! `tests/fuzz_regressions/` and run through exactly what the fuzz targets run
//! (`fuzz/src/lib.rs`: load next to the fixtures in `fuzz/fixtures/`, then check the
//! invariants the renderer relies on). Each file has an expected outcome below; every
//! file in the directory must be listed, and all failures are reported together.
//!
//! File names: `<target>-<what>.<ext>` for the targets `obj`, `mtl`, `scene`,
//! `scene_values` (binary input: the numbers of a generated scene file) and `gltf`.

use crate::fuzz;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// The entries of directory `dir` (`what` names it when it cannot be read), sorted.
fn sorted_entries(dir: &Path, what: &str) -> Vec<PathBuf> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect(what)
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    entries
}

/// The expected outcome: loads, or fails with this substring in the error message.
enum Expect {
    Loads,
    Fails(&'static str),
}
use Expect::*;

const CASES: &[(&str, Expect)] = &[
    // `obj` target crasher: w = 1e21 makes a 1e-21 triangle whose f32 cross product is
    // subnormal; its normal normalized to length 0.9997 (now computed in f64).
    ("obj-tiny-triangle-normal.obj", Loads),
    // `mtl` target: a nameless `newmtl` made tobj reject the whole MTL file (every
    // material lost, with only a warning); it now gets a placeholder name.
    ("mtl-nameless-material.mtl", Loads),
    ("mtl-nameless-and-garbage.mtl", Loads),
    // Nasty inputs from the `obj` corpus: a CR inside a line (whitespace to both the
    // pre-scan and tobj: "9999999999\r99999990" is x, w), a coordinate that underflows
    // to 0 next to a 1e7 one, and names after indentation / tabs (which tobj reads by
    // byte offset: now rewritten to "key name").
    ("obj-cr-inside-lines.obj", Loads),
    ("obj-underflowing-coordinate.obj", Loads),
    ("obj-indented-names.obj", Loads),
    // Found by the invariant checks of the `scene` target (loads that succeeded but gave
    // the renderer non-finite matrices, or failed with a misleading message).
    (
        "scene-fov-tiny.toml",
        Fails("camera.fov: 1e-40 degrees is too small"),
    ),
    (
        "scene-eye-target-far-apart.toml",
        Fails("camera.eye: [3e38, 1.0, 3.0] is too far from the origin"),
    ),
    (
        "scene-near-far-overflow.toml",
        Fails("camera.far: camera.near = 3e38 and camera.far = 3.4e38"),
    ),
    (
        "scene-model-scale-1e38.toml",
        Fails("model[0]: transformed vertex position"),
    ),
    ("scene-huge-and-tiny-directions.toml", Loads),
    // `gltf` target: gltf-json's validation indexed `accessors` with a POSITION index
    // before checking it (a panic); the auto camera of a model 1e11 from the origin
    // rounded to a view direction parallel to up (non-finite matrices).
    (
        "gltf-position-accessor-out-of-range.gltf",
        Fails("/meshes/0/primitives/0/attributes/POSITION: accessor 7 does not exist"),
    ),
    (
        "gltf-auto-camera-far-from-origin.gltf",
        Fails("camera placed to frame the geometry"),
    ),
    // Hand-made from `scene_values` corpus entries: every value at the edge of the range.
    ("scene-extreme-but-valid.toml", Loads),
];

fn run(name: &str, data: &[u8]) -> Result<(), String> {
    let kind = name.split('-').next().unwrap_or_default();
    let result: Result<(), String> = match kind {
        "obj" => fuzz::obj(data).map(|_| ()).map_err(|e| e.to_string()),
        "mtl" => fuzz::mtl(data).map(|_| ()),
        "gltf" => fuzz::gltf(data).map(|_| ()).map_err(|e| e.to_string()),
        "scene_values" => fuzz::scene_values(data)
            .1
            .map(|_| ())
            .map_err(|e| e.to_string()),
        "scene" => match fuzz::scene(data) {
            Some(r) => r.map(|_| ()).map_err(|e| e.to_string()),
            None => Err("not UTF-8".to_owned()),
        },
        _ => panic!("{name}: unknown target {kind:?} (obj, mtl, scene, scene_values or gltf)"),
    };
    result
}

#[test]
fn fuzz_regressions_load_without_panicking() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut failures = Vec::new();
    let files: Vec<String> = sorted_entries(&dir, "tests/fuzz_regressions")
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for f in &files {
        if !CASES.iter().any(|(n, _)| n == f) {
            failures.push(format!("{f}: not listed in CASES"));
        }
    }
    for (name, expect) in CASES {
        let data = match std::fs::read(dir.join(name)) {
            Ok(d) => d,
            Err(e) => {
                failures.push(format!("{name}: cannot read: {e}"));
                continue;
            }
        };
        match (catch_unwind(AssertUnwindSafe(|| run(name, &data))), expect) {
            (Err(p), _) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                failures.push(format!("{name}: panicked: {msg}"));
            }
            (Ok(Ok(())), Loads) => {}
            (Ok(Err(e)), Fails(part)) if e.contains(part) => {}
            (Ok(r), Loads) => failures.push(format!("{name}: expected it to load, got {r:?}")),
            (Ok(r), Fails(part)) => failures.push(format!(
                "{name}: expected an error with {part:?}, got {r:?}"
            )),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every seed of every target (`fuzz/seeds/<target>/`) runs through its target here too:
/// none may panic, and each seed is a valid input that loads (a seed that failed would
/// start the fuzzer from a syntax error).
#[test]
fn fuzz_seeds_load_without_panicking() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    let mut failures = Vec::new();
    let mut count = 0;
    for dir in sorted_entries(&root, "fuzz/seeds") {
        let target = dir.file_name().unwrap().to_string_lossy().into_owned();
        for seed in sorted_entries(&dir, "seed dir") {
            let data = std::fs::read(&seed).expect("seed");
            let name = format!("{target}-{}", seed.file_name().unwrap().to_string_lossy());
            count += 1;
            match catch_unwind(AssertUnwindSafe(|| run(&name, &data))) {
                Err(_) => failures.push(format!("{name}: panicked")),
                Ok(Err(e)) => failures.push(format!("{name}: does not load: {e}")),
                Ok(Ok(())) => {}
            }
        }
    }
    assert!(
        count >= 8,
        "only {count} seeds found under {}",
        root.display()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The fixtures the targets rely on are committed and reached: the `obj` seed that uses
/// `usemtl tex` decodes `fuzz/fixtures/t.png` through `m.mtl`, so texture decoding is
/// fuzzed (a missing t.png would only be a warning and an untextured material).
#[test]
fn fuzz_fixtures_are_present_and_the_texture_is_decoded() {
    let fixtures = fuzz::fixtures();
    for f in ["t.png", "m.mtl", "tri.obj", "assets/quad.obj"] {
        assert!(fixtures.join(f).is_file(), "fuzz/fixtures/{f} is missing");
    }
    let seed = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/obj/full.obj"))
        .unwrap();
    let m = fuzz::obj(&seed).expect("the full.obj seed loads");
    assert_eq!(m.textures.len(), 1, "t.png was not decoded");
    assert_eq!((m.textures[0].width, m.textures[0].height), (4, 4));
}
