//! Golden check for refactors that must not change a pixel: every scene in
//! scenes/ (and the built-in default) × every `--view`, plus the final image with SSAO on
//! every term and with the full-gather fallback, at 96×80, two frames (the second reuses
//! the cached RSM). Each image's HDR floats and LDR bytes are hashed (FNV-1a 64).
//!
//! Not part of `cargo test` (`test = false` in Cargo.toml; ~1 min in release, every asset
//! scene): run it through `scripts/golden.sh BASE`, which writes the hashes of commit BASE
//! and then checks the working tree against them.
//! - `BOUNCE_GOLDEN_WRITE=FILE`: write the hashes to FILE;
//! - `BOUNCE_GOLDEN_CHECK=FILE`: fail, listing every differing image, unless all match.

#[path = "../suite/common/mod.rs"]
mod common;

use bounce::app::render;
use bounce::passes::composite::AoTerm;
use bounce::passes::indirect::Fallback;
use bounce::renderer::{Settings, View};
use clap::ValueEnum;
use common::*;
use std::collections::BTreeMap;

fn fnv1a(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x100000001b3);
    }
}

fn scenes() -> Vec<String> {
    let mut v = vec!["default".to_string()];
    let mut files: Vec<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.display().to_string())
        .collect();
    files.sort();
    v.extend(files);
    v
}

fn configs() -> Vec<(String, Settings)> {
    let base = Settings {
        width: 96,
        height: 80,
        shadow_map_size: 128,
        ..Settings::default()
    };
    let mut v: Vec<(String, Settings)> = View::value_variants()
        .iter()
        .map(|&view| {
            let name = view.to_possible_value().unwrap().get_name().to_string();
            (
                format!("view={name}"),
                Settings {
                    view,
                    ..base.clone()
                },
            )
        })
        .collect();
    v.push((
        "final ambient=0.1 ao-on=all".into(),
        Settings {
            ambient: 0.1,
            ao_term: AoTerm::All,
            ..base.clone()
        },
    ));
    let mut gather = base.clone();
    gather.indirect.fallback = Fallback::Gather;
    v.push(("final fallback=gather".into(), gather));
    v
}

#[test]
fn every_scene_and_view_matches_the_golden_hashes() {
    let write = std::env::var_os("BOUNCE_GOLDEN_WRITE");
    let check = std::env::var_os("BOUNCE_GOLDEN_CHECK");
    assert!(
        write.is_some() || check.is_some(),
        "set BOUNCE_GOLDEN_WRITE=FILE or BOUNCE_GOLDEN_CHECK=FILE (scripts/golden.sh)"
    );
    let ctx = gpu();
    let mut hashes = BTreeMap::new();
    for name in scenes() {
        let scene = match bounce::scene::load(&name, &assets_dir()) {
            Ok(l) => l.scene,
            Err(e) => {
                skip(&format!("{name}: {e}"));
                continue;
            }
        };
        let short = std::path::Path::new(&name)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .to_string();
        for (what, s) in configs() {
            let r = render(&ctx, &scene, &s, 2).unwrap_or_else(|e| panic!("{short} {what}: {e}"));
            let mut h = 0xcbf29ce484222325u64;
            fnv1a(&mut h, bytemuck::cast_slice(&r.images.hdr));
            fnv1a(&mut h, &r.images.ldr);
            hashes.insert(format!("{short} {what}"), format!("{h:016x}"));
        }
        eprintln!("golden: {short} done");
    }
    let text: String = hashes.iter().map(|(k, v)| format!("{v} {k}\n")).collect();
    if let Some(path) = write {
        std::fs::write(&path, &text).unwrap();
        eprintln!("wrote {} images' hashes to {path:?}", hashes.len());
    }
    if let Some(path) = check {
        let base = std::fs::read_to_string(&path).unwrap();
        let base: BTreeMap<String, String> = base
            .lines()
            .filter_map(|l| l.split_once(' '))
            .map(|(h, k)| (k.to_string(), h.to_string()))
            .collect();
        let differ: Vec<&String> = hashes
            .iter()
            .filter(|(k, v)| base.get(*k) != Some(*v))
            .map(|(k, _)| k)
            .collect();
        let missing: Vec<&String> = base.keys().filter(|k| !hashes.contains_key(*k)).collect();
        assert!(
            differ.is_empty() && missing.is_empty(),
            "{} of {} images differ from {path:?}: {differ:?}; missing here: {missing:?}",
            differ.len(),
            hashes.len()
        );
        eprintln!(
            "golden: all {} images bit-identical to {path:?}",
            hashes.len()
        );
    }
}
