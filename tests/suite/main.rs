//! The integration tests, one binary (one link of the library instead of one per file).
//! Every module is one behaviour's tests; `common` holds the helpers they share.
//!
//! Two tiers (docs/tests.md): `cargo test --release` runs the default tier, every
//! behaviour at the smallest size that proves it; the long tier is every test marked
//! `#[ignore = "long tier: …"]` (the checks at the sizes they were written for, 256²
//! accuracy, the 10,000-frame run, the 10-million-face OBJ), run with `-- --ignored`
//! (long only) or `-- --include-ignored` (both).

mod common;

#[path = "../../fuzz/src/lib.rs"]
mod fuzz;

mod bench;
mod cli_errors;
mod cli_outputs;
mod directional_light;
mod export_mitsuba;
mod faults;
mod flux_sampling;
mod frame_plan;
mod frames_in_flight;
mod fuzz_regressions;
mod gltf;
mod groundtruth;
mod indirect;
mod indirect_techniques;
mod layers;
mod motion_bench;
mod point_light;
mod render_default;
mod resampled_visibility;
mod reservoirs;
mod several_lights;
mod shader_interface;
mod speed;
mod ssao;
mod stress;
mod temporal;
mod tonemap;
mod view;
mod wide_spot;
