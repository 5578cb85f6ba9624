//! `bounce export-mitsuba` through the real binary (no GPU, no Mitsuba): the built-in
//! scene exports from an empty folder, a scene file with an OBJ, an MTL and a texture
//! exports its texels and uvs, and bad input is a clear error.

use std::path::Path;
use std::process::Command;

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn bounce(cwd: &Path, args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_bounce"))
        .arg("export-mitsuba")
        .args(args)
        .current_dir(cwd)
        .env_remove("RUST_LOG")
        .output()
        .expect("run bounce");
    let r = Run {
        code: out.status.code().expect("exit code"),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    r
}

/// The `value` of every `<string name="filename" value="..."/>` in the XML.
fn filenames(xml: &str) -> Vec<String> {
    xml.split("<string name=\"filename\" value=\"")
        .skip(1)
        .map(|s| s[..s.find('"').expect("quote")].to_owned())
        .collect()
}

/// (vertex, face) counts of a PLY header.
fn ply_counts(bytes: &[u8]) -> (usize, usize) {
    let (nv, nf, _) = bounce::eval::mitsuba::ply_header_counts(bytes).expect("PLY header");
    (nv, nf)
}

#[test]
fn default_scene_exports_from_an_empty_folder() {
    let dir = tempfile::tempdir().unwrap();
    let r = bounce(dir.path(), &["default", "--out", "mi", "--spp", "64"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout
            .contains("7 meshes (453 vertices, 664 triangles), 0 textures"),
        "{}",
        r.stdout
    );
    let out = dir.path().join("mi");
    let xml = std::fs::read_to_string(out.join("scene.xml")).unwrap();
    for want in [
        "<default name=\"spp\" value=\"64\"/>",
        "<default name=\"max_depth\" value=\"3\"/>",
        "<emitter type=\"spot\">",
        "<string name=\"fov_axis\" value=\"y\"/>",
        "<rfilter type=\"box\"/>",
    ] {
        assert!(xml.contains(want), "{want} missing from\n{xml}");
    }
    // Every referenced mesh exists (relative to the XML), and together they hold the
    // built-in scene's 664 triangles.
    let files = filenames(&xml);
    assert_eq!(files.len(), 7);
    let faces: usize = files
        .iter()
        .map(|f| ply_counts(&std::fs::read(out.join(f)).expect(f)).1)
        .sum();
    assert_eq!(faces, 664);
}

#[test]
fn scene_file_with_texture_exports_texels_uvs_and_albedo() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    // Two materials share one 2×2 texture: white albedo (the PNG itself) and red-tinted
    // (albedo × texture as a linear EXR).
    let tex = [
        255u8, 0, 0, 255, 0, 255, 0, 255, //
        0, 0, 255, 255, 255, 255, 255, 255,
    ];
    image::save_buffer(
        p.join("tex.png"),
        &tex,
        2,
        2,
        image::ExtendedColorType::Rgba8,
    )
    .unwrap();
    std::fs::write(
        p.join("m.mtl"),
        "newmtl a\nKd 1 1 1\nmap_Kd tex.png\nnewmtl b\nKd 0.5 0.25 0.125\nmap_Kd tex.png\n",
    )
    .unwrap();
    std::fs::write(
        p.join("quad.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1/1 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        p.join("s.toml"),
        "[camera]\neye = [0.5, 0.5, 2]\ntarget = [0.5, 0.5, 0]\nfov = 50.0\n\
         [[light]]\ntype = \"point\"\nposition = [0.5, 0.5, 1]\nintensity = 2.0\n\
         [[model]]\npath = \"quad.obj\"\n",
    )
    .unwrap();
    let r = bounce(p, &["s.toml", "--out", "mi"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("2 textures"), "{}", r.stdout);
    let out = p.join("mi");
    let xml = std::fs::read_to_string(out.join("scene.xml")).unwrap();
    assert!(xml.contains("<emitter type=\"point\">"), "{xml}");
    let files = filenames(&xml);
    let pngs: Vec<_> = files.iter().filter(|f| f.ends_with(".png")).collect();
    let exrs: Vec<_> = files.iter().filter(|f| f.ends_with(".exr")).collect();
    assert_eq!((pngs.len(), exrs.len()), (1, 1), "{files:?}");
    let png = image::open(out.join(pngs[0])).unwrap().into_rgb8();
    assert_eq!(
        png.into_raw(),
        vec![255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255]
    );
    let exr = image::open(out.join(exrs[0])).unwrap().into_rgb32f();
    // Top-left texel red (1, 0, 0) × albedo (0.5, 0.25, 0.125); bottom-right white.
    assert_eq!(exr.get_pixel(0, 0).0, [0.5, 0.0, 0.0]);
    assert_eq!(exr.get_pixel(1, 1).0, [0.5, 0.25, 0.125]);
    // The OBJ's vt (origin bottom-left) arrive flipped to bounce's top-left origin, and
    // the PLY carries them as they are: vertex (0, 0, 0) with vt (0, 0) has uv (0, 1).
    let ply_files: Vec<_> = files.iter().filter(|f| f.ends_with(".ply")).collect();
    assert_eq!(ply_files.len(), 2);
    let bytes = std::fs::read(out.join(ply_files[0])).unwrap();
    let (nv, nf) = ply_counts(&bytes);
    assert_eq!((nv, nf), (3, 1));
    let body = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let f =
        |k: usize| f32::from_le_bytes(bytes[body + 4 * k..body + 4 * k + 4].try_into().unwrap());
    let first: Vec<f32> = (0..8).map(f).collect();
    assert_eq!(&first[0..3], &[0.0, 0.0, 0.0]);
    assert_eq!(&first[6..8], &[0.0, 1.0], "uv of the first vertex");
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let r = bounce(dir.path(), &["no-such-scene.toml", "--out", "mi"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("error: ") && r.stderr.contains("no-such-scene.toml"),
        "{}",
        r.stderr
    );
    let r = bounce(dir.path(), &["default", "--out", "mi", "--width", "0"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("0x256"), "{}", r.stderr);
    let r = bounce(dir.path(), &["default", "--out", "mi", "--max-depth", "0"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("max_depth"), "{}", r.stderr);
    let r = bounce(dir.path(), &["default"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--out"), "{}", r.stderr);
}
