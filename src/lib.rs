//! bounce: the deferred pipeline of Lin 2010, "Ambient Occlusion and Indirect Illumination
//! in Screen Space", on raw Vulkan — measured pass by pass.
//!
//! Layout: `gpu` is the Vulkan backend (knows nothing of the techniques); `passes` holds one
//! file per technique; `renderer` orders them into a frame; `scene` loads what is drawn;
//! `output` writes images and timing reports; `app` is the headless runner the CLI uses;
//! `mitsuba` writes a scene for Mitsuba 3 (the cross-check of `reference`).

/// An enum setting: copyable, comparable, (de)serialized, a clap value, with a `#[default]`
/// variant (the derive list every such enum shares, in one place).
#[macro_export]
macro_rules! setting_enum {
    ($(#[$meta:meta])* pub enum $name:ident $body:tt) => {
        $(#[$meta])*
        #[derive(
            Clone,
            Copy,
            Debug,
            Default,
            PartialEq,
            Eq,
            serde::Serialize,
            serde::Deserialize,
            clap::ValueEnum,
        )]
        pub enum $name $body
    };
}

pub mod app;
pub mod env;
pub mod eval;
pub mod frame;
#[cfg(test)]
mod glsl_layout;
pub mod gpu;
pub mod output;
pub mod passes;
pub mod renderer;
pub mod scene;
pub mod settings;
pub mod view;

/// SPIR-V of every shader under `shaders/`, compiled by build.rs.
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

    /// The stage to run for a scene of one light (`several_lights` false) or several:
    /// `s`'s ONE_LIGHT variant where it has one (`light_count()` is the constant 1 there,
    /// so the several-lights code compiles away: lavapipe compiles the gathers in half the
    /// time), else `s`, which serves any number of lights.
    pub fn for_lights(
        s: &'static crate::gpu::Shader,
        several_lights: bool,
    ) -> &'static crate::gpu::Shader {
        if several_lights {
            return s;
        }
        VARIANTS
            .iter()
            .find(|(base, v)| base.file == s.file && v.file.ends_with("+ONE_LIGHT"))
            .map_or(s, |&(_, v)| v)
    }
}

/// Constants shared with GLSL (`shaders/shared.h`).
#[allow(clippy::approx_constant)]
pub mod shared {
    include!(concat!(env!("OUT_DIR"), "/shared_consts.rs"));
}
