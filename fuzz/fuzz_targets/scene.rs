#![no_main]
//! `cargo fuzz run scene` (see ../README.md): any input may fail to load, none may panic,
//! and whatever loads satisfies the invariants in `bounce_fuzz::check_*`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = bounce_fuzz::scene(data);
});
