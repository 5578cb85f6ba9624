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
        for_gather(s, several_lights, false)
    }

    /// `for_lights`, and with `resampled` (`--visibility-samples`) the stage's
    /// RESAMPLED_VISIBILITY variant where it has one: the reservoirs' code
    /// (indirect_resample.glsl) is compiled only there, because inlined at each of the
    /// gathers' call sites it made lavapipe's compile of the several-lights gather run
    /// past the 60 s fence timeout.
    pub fn for_gather(
        s: &'static crate::gpu::Shader,
        several_lights: bool,
        resampled: bool,
    ) -> &'static crate::gpu::Shader {
        let lights = if several_lights { "" } else { "+ONE_LIGHT" };
        let find = |suffix: String| {
            VARIANTS
                .iter()
                .find(|(base, v)| base.file == s.file && v.file == format!("{}{suffix}", s.file))
                .map(|&(_, v)| v)
        };
        resampled
            .then(|| find(format!("{lights}+RESAMPLED_VISIBILITY")))
            .flatten()
            .or_else(|| find(lights.to_string()))
            .unwrap_or(s)
    }

    /// `for_gather` for the low-res gather, and with `kept` (`--reservoir-history`) its
    /// KEPT_RESERVOIRS variant: the reuse's code (indirect_reservoirs.glsl) compiled into
    /// every resampled gather made lavapipe's cold compile of it, with the 33 warm-up
    /// frames of `bench --speed`'s accumulate rows, pass the 60 s fence timeout.
    pub fn for_lowres_gather(
        s: &'static crate::gpu::Shader,
        several_lights: bool,
        resampled: bool,
        kept: bool,
    ) -> &'static crate::gpu::Shader {
        let lights = if several_lights { "" } else { "+ONE_LIGHT" };
        let name = format!("{}{lights}+RESAMPLED_VISIBILITY+KEPT_RESERVOIRS", s.file);
        VARIANTS
            .iter()
            .find(|(base, v)| kept && resampled && base.file == s.file && v.file == name)
            .map(|&(_, v)| v)
            .unwrap_or_else(|| for_gather(s, several_lights, resampled))
    }
}

/// Constants shared with GLSL (`shaders/shared.h`).
#[allow(clippy::approx_constant)]
pub mod shared {
    include!(concat!(env!("OUT_DIR"), "/shared_consts.rs"));
}
