#![no_main]
//! `cargo fuzz run scene_values` (see ../README.md): the input picks the numbers of a
//! well-formed scene file (`bounce_fuzz::scene_toml_from_bytes`); loading it may fail,
//! never panic, and what loads satisfies `bounce_fuzz::check_scene`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = bounce_fuzz::scene_values(data);
});
