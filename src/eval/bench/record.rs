//! The file format of a bench row's configuration: the flat record `bench.json` stores
//! (and reads back, also from files written before the newer switches existed: each
//! missing field takes the value those rows ran with). The bench itself works on
//! `Config`, whose settings are the renderer's `Settings`; this is only their form on disk.

use crate::passes::composite::AoTerm;
use crate::passes::gbuffer::AlbedoFormat;
use crate::passes::indirect::{
    Fallback, FluxCombine, IndirectSettings, InterpTest, Visibility, Weights,
};
use crate::passes::ssao::{AoResolution, Blur, BlurKernel, SsaoSettings};
use crate::renderer::{Settings, WideSpot};

/// One measured configuration: a name and the renderer settings it renders with (the
/// image size, ambient and exposure are set per scene by `settings`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(into = "ConfigRecord", from = "ConfigRecord")]
pub struct Config {
    /// Row label: `base`, `rsm-samples=25`, `thesis-200`, `dl+ssao`, …
    pub name: String,
    /// The axis this row varies (`base`, `thesis`, `table` or an [`Axis`] name).
    pub axis: String,
    /// One of the thesis' own configurations (highlighted in the plot).
    pub thesis: bool,
    pub settings: Settings,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ConfigRecord {
    name: String,
    axis: String,
    thesis: bool,
    indirect: bool,
    rsm_samples: u32,
    indirect_scale: u32,
    interpolation: bool,
    #[serde(deserialize_with = "de_weights")]
    weights: Weights,
    ssao_samples: u32,
    #[serde(deserialize_with = "de_blur")]
    blur: Blur,
    rsm_size: u32,
    /// Rows from before the switch existed were single-map rows of narrow spots: the
    /// default reads them.
    #[serde(default)]
    wide_spot: WideSpot,
    /// Beyond the thesis. Absent in older files: the values before them (no
    /// visibility, no rotation or denoise, the distance test, UNORM albedo, AO on all).
    #[serde(default)]
    visibility: Visibility,
    #[serde(default = "default_visibility_steps")]
    visibility_steps: u32,
    #[serde(default)]
    rotate: bool,
    #[serde(default)]
    denoise: bool,
    #[serde(default)]
    interp_test: InterpTest,
    #[serde(default)]
    albedo: AlbedoFormat,
    #[serde(default)]
    ao_term: AoTerm,
    /// Absent in older files: `gather`, what those rows ran.
    #[serde(default = "old_fallback")]
    fallback: Fallback,
    /// Absent in older files: 0 (the RSM samples).
    #[serde(default)]
    fallback_samples: u32,
    /// Absent in older files: 0 (off).
    #[serde(default)]
    fallback_window: u32,
    /// Absent in older files: `2d`.
    #[serde(default = "old_blur_kernel")]
    blur_kernel: BlurKernel,
    /// Absent in older files: `full`.
    #[serde(default = "old_ssao_res")]
    ssao_res: AoResolution,
    /// Temporal accumulation, 0 = off (absent in older files: off).
    #[serde(default)]
    accumulate: u32,
    /// The temporal gradient's strata, 0 = off (absent in older files: off, what they ran).
    #[serde(default)]
    gradient_strata: u32,
    /// The history fill's refresh period, 0 = off (absent in older files: off).
    #[serde(default)]
    fallback_history: u32,
    /// Flux importance samples per receiver, 0 = off (absent in older files: off).
    #[serde(default)]
    flux_samples: u32,
    #[serde(default)]
    flux_combine: FluxCombine,
    /// Resampled visibility tests per receiver, 0 = every sample (absent in older files:
    /// every sample, what they ran).
    #[serde(default)]
    visibility_samples: u32,
    /// Frames a kept reservoir stands for, 0 = off (absent in older files: off).
    #[serde(default)]
    reservoir_history: u32,
}

fn default_visibility_steps() -> u32 {
    IndirectSettings::default().visibility_steps
}
fn old_fallback() -> Fallback {
    Fallback::Gather
}
fn old_blur_kernel() -> BlurKernel {
    BlurKernel::TwoD
}
fn old_ssao_res() -> AoResolution {
    AoResolution::Full
}

/// `Weights` as serialized ("Thesis" / "Unbiased").
fn de_weights<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Weights, D::Error> {
    use serde::Deserialize;
    match String::deserialize(d)?.as_str() {
        "Thesis" => Ok(Weights::Thesis),
        "Unbiased" => Ok(Weights::Unbiased),
        s => Err(serde::de::Error::custom(format!("unknown weights {s:?}"))),
    }
}

/// `Blur` as serialized ("Box" / "Bilateral").
fn de_blur<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Blur, D::Error> {
    use serde::Deserialize;
    match String::deserialize(d)?.as_str() {
        "Box" => Ok(Blur::Box),
        "Bilateral" => Ok(Blur::Bilateral),
        s => Err(serde::de::Error::custom(format!("unknown blur {s:?}"))),
    }
}

impl From<Config> for ConfigRecord {
    fn from(c: Config) -> ConfigRecord {
        let s = c.settings;
        let (i, a) = (s.indirect, s.ssao);
        ConfigRecord {
            name: c.name,
            axis: c.axis,
            thesis: c.thesis,
            indirect: i.enabled,
            rsm_samples: i.samples,
            indirect_scale: i.scale,
            interpolation: i.interpolation,
            weights: i.weights,
            ssao_samples: a.samples,
            blur: a.blur,
            rsm_size: s.shadow_map_size,
            wide_spot: s.wide_spot,
            visibility: i.visibility,
            visibility_steps: i.visibility_steps,
            rotate: i.rotate,
            denoise: i.denoise,
            interp_test: i.interp_test,
            albedo: s.albedo,
            ao_term: s.ao_term,
            fallback: i.fallback,
            fallback_samples: i.fallback_samples,
            fallback_window: i.fallback_window,
            blur_kernel: a.blur_kernel,
            ssao_res: a.resolution,
            accumulate: i.accumulate,
            gradient_strata: i.gradient_strata,
            fallback_history: i.fallback_history,
            flux_samples: i.flux_samples,
            flux_combine: i.flux_combine,
            visibility_samples: i.visibility_samples,
            reservoir_history: i.reservoir_history,
        }
    }
}

/// The record's settings on the bench's base (every setting the record does not store
/// keeps the base's value).
impl From<ConfigRecord> for Config {
    fn from(r: ConfigRecord) -> Config {
        let base = Config::base(r.rsm_size).settings;
        Config {
            name: r.name,
            axis: r.axis,
            thesis: r.thesis,
            settings: Settings {
                wide_spot: r.wide_spot,
                albedo: r.albedo,
                ao_term: r.ao_term,
                ssao: SsaoSettings {
                    samples: r.ssao_samples,
                    blur: r.blur,
                    blur_kernel: r.blur_kernel,
                    resolution: r.ssao_res,
                    ..base.ssao.clone()
                },
                indirect: IndirectSettings {
                    enabled: r.indirect,
                    samples: r.rsm_samples,
                    scale: r.indirect_scale,
                    interpolation: r.interpolation,
                    weights: r.weights,
                    visibility: r.visibility,
                    visibility_steps: r.visibility_steps,
                    rotate: r.rotate,
                    denoise: r.denoise,
                    interp_test: r.interp_test,
                    fallback: r.fallback,
                    fallback_samples: r.fallback_samples,
                    fallback_window: r.fallback_window,
                    accumulate: r.accumulate,
                    gradient_strata: r.gradient_strata,
                    fallback_history: r.fallback_history,
                    flux_samples: r.flux_samples,
                    flux_combine: r.flux_combine,
                    visibility_samples: r.visibility_samples,
                    reservoir_history: r.reservoir_history,
                    ..base.indirect.clone()
                },
                ..base
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::bench::{sweep, Axis};

    #[test]
    fn every_swept_configuration_survives_the_file_format() {
        // Around the base, and around a base that accumulates (where the temporal
        // gradient's rows act), and the motion rows.
        let mut accumulating = Config::base(256);
        accumulating.settings.indirect.accumulate = 16;
        let mut all = sweep(&Config::base(256), &Axis::all(), true);
        all.extend(sweep(&accumulating, &Axis::all(), false));
        all.extend(crate::eval::bench::sweep::motion_configs(
            &Config::base(256),
            true,
        ));
        for c in all {
            let text = serde_json::to_string(&c).unwrap();
            let back: Config = serde_json::from_str(&text).unwrap();
            assert!(
                back.same_as(&c),
                "{} changed on its way through bench.json",
                c.name
            );
            assert_eq!(serde_json::to_string(&back).unwrap(), text);
        }
    }

    #[test]
    fn rows_written_before_the_newer_switches_read_as_what_they_ran() {
        let old = r#"{"name":"base","axis":"base","thesis":false,"indirect":true,
            "rsm_samples":200,"indirect_scale":8,"interpolation":true,"weights":"Thesis",
            "ssao_samples":16,"blur":"Box","rsm_size":256}"#;
        let c: Config = serde_json::from_str(old).unwrap();
        let s = &c.settings;
        assert_eq!(
            (s.indirect.fallback, s.ssao.blur_kernel, s.ssao.resolution),
            (Fallback::Gather, BlurKernel::TwoD, AoResolution::Full)
        );
        assert_eq!((s.indirect.accumulate, s.indirect.flux_samples), (0, 0));
        assert_eq!(
            s.indirect.gradient_strata, 0,
            "no gradient before it existed"
        );
        assert_eq!(
            (s.shadow_map_size, s.indirect.weights),
            (256, Weights::Thesis)
        );
        assert!(!s.cache_light, "bench rows never reuse the light");
        let bad = old.replace("\"Thesis\"", "\"Thesys\"");
        let e = serde_json::from_str::<Config>(&bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown weights \"Thesys\""), "{e}");
    }
}
