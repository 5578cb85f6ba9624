#![no_main]
//! `cargo fuzz run gltf` (see ../README.md): a .gltf or .glb file through the `gltf`
//! crate's parser and bounce's glTF loader; any input may fail to load, none may panic,
//! and whatever loads satisfies `bounce_fuzz::check_scene`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = bounce_fuzz::gltf(data);
});
