//! Every render setting, declared once (docs/architecture.md, "Adding a setting"): the
//! words are `vocabulary.rs`'s. From this table come the command-line flags
//! (`cli/args.rs`' `TechniqueArgs`), the scene file's `[settings]` keys, the bench's sweep
//! axes (`eval/bench/sweep.rs`' `Axis`), the shaders' uniform lanes (`renderer/uniforms.rs`),
//! the stats' `settings` and docs/settings.md.

use super::indirect::{Fallback, FluxCombine, InterpTest, Visibility, Weights};
use super::ssao::{AoResolution, Blur, BlurKernel};
use super::vocabulary::{name_of, names, parse_choice, Field, Kind, Lane, Setting, Value};
use super::{AlbedoFormat, AoTerm, Settings, WideSpot};
use crate::shared;
use std::sync::LazyLock;

/// A choice field: `choice!(Type, path.to.field)`.
macro_rules! choice {
    ($t:ty, $($f:ident).+) => {
        Field::Choice {
            get: |s| name_of(s.$($f).+),
            set: |s, n| s.$($f).+ = parse_choice::<$t>(n),
        }
    };
}

const NO_AXIS: Option<(&str, &[&str])> = None;
const ON_OFF: &[&str] = &["on", "off"];

/// Every render setting, in the order of `bounce render --help`.
pub static SETTINGS: LazyLock<Vec<Setting>> = LazyLock::new(|| {
    let inf = f32::INFINITY;
    let base = Setting {
        name: "",
        aliases: &[],
        kind: Kind::Bool,
        unit: "",
        help: "",
        field: Field::Bool(|s| &mut s.shadows),
        axis: NO_AXIS,
        couple: None,
        acts: None,
        lane: None,
    };
    // What acts only with another setting on (`Setting::acts`).
    let with_interpolation: Option<fn(&Settings) -> bool> = Some(|s| s.indirect.interpolation);
    let with_visibility: Option<fn(&Settings) -> bool> =
        Some(|s| s.indirect.visibility != Visibility::Off);
    // A march setting swept from the thesis' base (no visibility) turns visibility on.
    let visibility_on: Option<fn(&mut Settings)> = Some(|s| {
        if s.indirect.visibility == Visibility::Off {
            s.indirect.visibility = Visibility::RsmCamera;
        }
    });
    vec![
        Setting {
            name: "rsm-size",
            aliases: &["shadow-size"],
            kind: Kind::Uint { min: 1, max: 16384 },
            unit: "texels",
            help: "Shadow map / reflective shadow map resolution (square).",
            field: Field::Uint(|s| &mut s.shadow_map_size),
            axis: Some(("rsm-size", &["128", "256", "512"])),
            lane: Lane::uint("counts.x", |s| s.shadow_map_size),
            ..base
        },
        Setting {
            name: "rsm-samples",
            kind: Kind::Uint {
                min: 1,
                max: shared::MAX_RSM_SAMPLES,
            },
            unit: "samples",
            help: "Eq. 3 samples per indirect gather.",
            field: Field::Uint(|s| &mut s.indirect.samples),
            axis: Some((
                "rsm-samples",
                &["25", "50", "100", "150", "200", "400", "800"],
            )),
            lane: Lane::uint("counts.z", |s| s.indirect.samples),
            ..base
        },
        Setting {
            name: "rsm-radius",
            kind: Kind::Float {
                min: 0.0,
                max: 1.5,
                open_min: true,
            },
            unit: "RSM widths",
            help: "r_max of Eq. 3 in RSM texture units (fraction of the map).",
            field: Field::Float(|s| &mut s.indirect.radius),
            lane: Lane::float("misc.w", |s| s.indirect.radius),
            ..base
        },
        Setting {
            name: "rsm-weights",
            kind: Kind::Choice(names::<Weights>),
            help: "Sample weights: the thesis' ξ1² or the unbiased ξ1 (3-4× less error).",
            field: choice!(Weights, indirect.weights),
            axis: Some(("weights", &["thesis", "unbiased"])),
            ..base
        },
        Setting {
            name: "indirect-scale",
            kind: Kind::Fraction(&[1, 2, 4, 8, 16]),
            unit: "of the image's resolution",
            help: "Indirect resolution: low-resolution samples per pixel along each axis.",
            field: Field::Uint(|s| &mut s.indirect.scale),
            axis: Some(("indirect-res", &["1/16", "1/8", "1/4", "1/2", "1"])),
            acts: with_interpolation,
            lane: Lane::uint("counts.y", |s| {
                if s.indirect.interpolation {
                    s.indirect.scale
                } else {
                    1
                }
            }),
            ..base
        },
        Setting {
            name: "indirect",
            kind: Kind::Switch,
            help: "Indirect light (off: no RSM colour targets, no indirect passes).",
            field: Field::Bool(|s| &mut s.indirect.enabled),
            lane: Lane::uint("switches.w", |s| s.indirect.enabled.into()),
            ..base
        },
        Setting {
            name: "interpolation",
            kind: Kind::Switch,
            help: "Interpolate from the low-resolution samples (off: gather at every pixel).",
            field: Field::Bool(|s| &mut s.indirect.interpolation),
            axis: Some(("interpolation", ON_OFF)),
            ..base
        },
        Setting {
            name: "interp-position",
            kind: Kind::Float {
                min: 0.0,
                max: inf,
                open_min: true,
            },
            unit: "low-res spacings",
            help: "Interpolation: largest distance to a low-res sample.",
            field: Field::Float(|s| &mut s.indirect.position_threshold),
            acts: with_interpolation,
            lane: Lane::float("interp.x", |s| s.indirect.position_threshold),
            ..base
        },
        Setting {
            name: "interp-normal",
            kind: Kind::Float {
                min: 0.0,
                max: 180.0,
                open_min: false,
            },
            unit: "degrees",
            help: "Interpolation: largest normal difference to a low-res sample.",
            field: Field::Float(|s| &mut s.indirect.normal_threshold_deg),
            acts: with_interpolation,
            lane: Lane::float("interp.y", |s| {
                s.indirect.normal_threshold_deg.to_radians().cos()
            }),
            ..base
        },
        Setting {
            name: "indirect-intensity",
            kind: Kind::Float {
                min: 0.0,
                max: inf,
                open_min: false,
            },
            help: "Multiplier of the indirect term.",
            field: Field::Float(|s| &mut s.indirect.intensity),
            lane: Lane::float("interp.w", |s| s.indirect.intensity),
            ..base
        },
        Setting {
            name: "visibility",
            kind: Kind::Choice(names::<Visibility>),
            help: "Visibility of the pixel lights: off (the thesis: light leaks through \
                   objects), rsm (march each pixel light's segment to the receiver through \
                   the RSM) or rsm-camera (a point hidden from the light must also be hidden \
                   from the camera).",
            field: choice!(Visibility, indirect.visibility),
            axis: Some(("visibility", &["off", "rsm", "rsm-camera"])),
            lane: Lane::uint("modes.w", |s| match s.indirect.visibility {
                Visibility::Off => 0,
                Visibility::Rsm => shared::VISIBILITY_RSM,
                Visibility::RsmCamera => shared::VISIBILITY_RSM_CAMERA,
            }),
            ..base
        },
        Setting {
            name: "visibility-steps",
            kind: Kind::Uint {
                min: 1,
                max: shared::MAX_VISIBILITY_STEPS,
            },
            unit: "points per segment",
            help: "Points tested along each pixel light's segment with --visibility rsm or \
                   rsm-camera.",
            field: Field::Uint(|s| &mut s.indirect.visibility_steps),
            axis: Some(("visibility-steps", &["2", "4", "8", "16"])),
            couple: visibility_on,
            acts: with_visibility,
            lane: Lane::uint("counts.w", |s| match s.indirect.visibility {
                Visibility::Off => 0,
                _ => s.indirect.visibility_steps,
            }),
            ..base
        },
        Setting {
            name: "visibility-samples",
            kind: Kind::Uint {
                min: 0,
                max: shared::MAX_VISIBILITY_SAMPLES,
            },
            unit: "tests per receiver (0: every sample)",
            help: "Resampled visibility: of a receiver's RSM samples, K drawn in proportion \
                   to their unshadowed irradiance are tested for visibility, and their \
                   estimate stands for the sum (unbiased for the visibility of the \
                   receiver's samples). 0 tests every sample.",
            field: Field::Uint(|s| &mut s.indirect.visibility_samples),
            axis: Some(("visibility-samples", &["0", "1", "2", "4", "8"])),
            couple: visibility_on,
            acts: with_visibility,
            lane: Lane::uint("resample.x", |s| match s.indirect.visibility {
                Visibility::Off => 0,
                _ => s.indirect.visibility_samples,
            }),
            ..base
        },
        Setting {
            name: "reservoir-history",
            kind: Kind::Uint {
                min: 0,
                max: shared::MAX_RESERVOIR_HISTORY,
            },
            unit: "frames (0: off)",
            help: "Temporal reuse of --visibility-samples' reservoirs (with --accumulate): each \
                   low-res sample's reservoirs also draw from the ones its surface point had \
                   in the previous frame, re-weighted at this receiver, standing for up to \
                   H - 1 frames of samples (0: each frame's samples only).",
            field: Field::Uint(|s| &mut s.indirect.reservoir_history),
            axis: Some(("reservoir-history", &["0", "4", "8", "20"])),
            couple: Some(|s| {
                if s.indirect.reservoir_history > 0 {
                    if s.indirect.visibility == Visibility::Off {
                        s.indirect.visibility = Visibility::RsmCamera;
                    }
                    s.indirect.visibility_samples = s.indirect.visibility_samples.max(1);
                }
            }),
            acts: Some(|s| s.indirect.reservoirs_can_persist()),
            lane: Lane::uint("resample.y", |s| {
                s.indirect.reservoir_history * u32::from(s.indirect.temporal_reservoirs())
            }),
            ..base
        },
        Setting {
            name: "visibility-thickness",
            kind: Kind::Float {
                min: 0.0,
                max: 1.0,
                open_min: true,
            },
            unit: "scene diagonals",
            help: "How far behind the light's visible surface a point counts as inside an \
                   object, as a fraction of the scene's bounding-box diagonal.",
            field: Field::Float(|s| &mut s.indirect.visibility_thickness),
            acts: with_visibility,
            ..base
        },
        Setting {
            name: "rotate",
            kind: Kind::Bool,
            help: "Rotate the Eq. 3 pattern per pixel (4×4 interleave), decorrelating \
                   neighbours' noise.",
            field: Field::Bool(|s| &mut s.indirect.rotate),
            axis: Some(("rotate", ON_OFF)),
            lane: Lane::uint("technique.x", |s| {
                match (s.indirect.rotate, s.indirect.weights) {
                    (false, _) => 0,
                    (true, Weights::Unbiased) => 1,
                    (true, Weights::Thesis) => 2,
                }
            }),
            ..base
        },
        Setting {
            name: "denoise",
            kind: Kind::Bool,
            help: "Joint bilateral filter (position, normal) of the low-resolution indirect \
                   samples before the interpolation.",
            field: Field::Bool(|s| &mut s.indirect.denoise),
            axis: Some(("denoise", ON_OFF)),
            acts: with_interpolation,
            ..base
        },
        Setting {
            name: "interp-test",
            kind: Kind::Choice(names::<InterpTest>),
            help: "Interpolation's position test: distance (the thesis) or plane (tangent \
                   plane; no streaks on walls seen at grazing angles).",
            field: choice!(InterpTest, indirect.interp_test),
            axis: Some(("interp-test", &["distance", "plane"])),
            acts: with_interpolation,
            lane: Lane::uint("technique.z", |s| match s.indirect.interp_test {
                InterpTest::Distance => 0,
                InterpTest::Plane => 1,
            }),
            ..base
        },
        Setting {
            name: "albedo",
            kind: Kind::Choice(names::<AlbedoFormat>),
            help: "Precision of the G-buffer albedo: unorm (8-bit linear), srgb (8-bit sRGB) \
                   or f16.",
            field: choice!(AlbedoFormat, albedo),
            axis: Some(("albedo", &["unorm", "srgb", "f16"])),
            ..base
        },
        Setting {
            name: "ao-on",
            kind: Kind::Choice(names::<AoTerm>),
            help: "Which terms the AO darkens: all (indirect and ambient, the thesis) or \
                   ambient.",
            field: choice!(AoTerm, ao_term),
            axis: Some(("ao-on", &["all", "ambient"])),
            lane: Lane::uint("technique.y", |s| match s.ao_term {
                AoTerm::All => 1,
                AoTerm::Ambient => 0,
            }),
            ..base
        },
        Setting {
            name: "shadows",
            kind: Kind::Switch,
            help: "The shadow map test in the direct light.",
            field: Field::Bool(|s| &mut s.shadows),
            lane: Lane::uint("switches.x", |s| s.shadows.into()),
            ..base
        },
        Setting {
            name: "shadow-normal-offset",
            kind: Kind::Float {
                min: 0.0,
                max: 16.0,
                open_min: false,
            },
            unit: "shadow-map texels",
            help: "K of the direct light's shadow bias: the receiver moves K texel footprints \
                   along its normal and towards the light before the shadow-map test (0: no \
                   offset, acne on grazing surfaces).",
            field: Field::Float(|s| &mut s.shadow_normal_offset),
            lane: Lane::float("spot_cos.z", |s| s.shadow_normal_offset),
            ..base
        },
        Setting {
            name: "wide-spot",
            kind: Kind::Choice(names::<WideSpot>),
            help: "A spot wider than 60° (outer half-angle; shared.h WIDE_SPOT_DEG): cube = \
                   the point light's six cube faces with the cone falloff, faces outside the \
                   cone not rendered; single = one perspective map enclosing the cone (the \
                   thesis').",
            field: choice!(WideSpot, wide_spot),
            axis: Some(("wide-spot", &["cube", "single"])),
            ..base
        },
        Setting {
            name: "ambient",
            kind: Kind::Float {
                min: 0.0,
                max: inf,
                open_min: false,
            },
            unit: "radiance",
            help: "Ambient radiance added as albedo · ambient.",
            field: Field::Float(|s| &mut s.ambient),
            lane: Lane::float("ambient.xyz", |s| s.ambient),
            ..base
        },
        Setting {
            name: "ssao-samples",
            kind: Kind::Uint {
                min: 4,
                max: shared::MAX_SSAO_SAMPLES,
            },
            unit: "samples",
            help: "SSAO samples per pixel.",
            field: Field::Uint(|s| &mut s.ssao.samples),
            axis: Some(("ssao-samples", &["4", "8", "16", "32"])),
            ..base
        },
        Setting {
            name: "ssao-radius",
            kind: Kind::FloatOrAuto { min: 0.0, max: inf },
            unit: "scene units",
            help: "SSAO world-space radius (auto: 10 % of the scene's bounding-box diagonal).",
            field: Field::OptionalFloat(|s| &mut s.ssao.radius),
            ..base
        },
        Setting {
            name: "ssao-bias",
            kind: Kind::Float {
                min: 0.0,
                max: 1.0,
                open_min: false,
            },
            unit: "SSAO radii",
            help: "Self-occlusion bias of the SSAO samples: a sample counts as occluded only \
                   this far (times the radius) behind the surface the G-buffer saw.",
            field: Field::Float(|s| &mut s.ssao.bias),
            ..base
        },
        Setting {
            name: "ssao-blur",
            kind: Kind::Choice(names::<Blur>),
            help: "Blur removing the 4×4 noise pattern: the thesis' box or the edge-aware \
                   bilateral.",
            field: choice!(Blur, ssao.blur),
            axis: Some(("blur", &["box", "bilateral"])),
            ..base
        },
        Setting {
            name: "ssao",
            kind: Kind::Switch,
            help: "Ambient occlusion (off: no SSAO passes or targets).",
            field: Field::Bool(|s| &mut s.ssao.enabled),
            lane: Lane::uint("switches.y", |s| s.ao_used().into()),
            ..base
        },
        Setting {
            name: "light-cache",
            kind: Kind::Switch,
            help: "Reuse the shadow map and RSM while the light, the geometry and the RSM \
                   settings are unchanged (off: re-render them every frame).",
            field: Field::Bool(|s| &mut s.cache_light),
            ..base
        },
        Setting {
            name: "culling",
            kind: Kind::Switch,
            help: "Frustum-cull submeshes per view (off: draw every submesh in every view).",
            field: Field::Bool(|s| &mut s.cull),
            ..base
        },
        Setting {
            name: "background-skip",
            kind: Kind::Switch,
            help: "Screen-space passes return at once on background pixels (off: they do and \
                   discard the work, for measuring what skipping saves).",
            field: Field::Bool(|s| &mut s.skip_background),
            lane: Lane::uint("switches.z", |s| s.skip_background.into()),
            ..base
        },
        Setting {
            name: "prune",
            kind: Kind::Switch,
            help: "Skip and do not allocate passes whose outputs nothing consumes (off: the \
                   reference the pruned frame must equal).",
            field: Field::Bool(|s| &mut s.prune),
            ..base
        },
        Setting {
            name: "serialize-passes",
            kind: Kind::Flag,
            help: "Submit and wait after every pass, so that each pass's time is its own \
                   (per-pass times on lavapipe are otherwise not trustworthy; \
                   docs/notebook.md, \"Reading the timings\"). Adds the CPU time of each \
                   pass's own submission to the table and the stats.",
            field: Field::Bool(|s| &mut s.serialize_passes),
            ..base
        },
        Setting {
            name: "ssao-blur-kernel",
            kind: Kind::Choice(names::<BlurKernel>),
            help: "The SSAO blur's 4×4 footprint as two separable passes of four taps (exact \
                   for the box blur, an approximation of the bilateral one), one 2D pass of \
                   16, or the 2D pass from workgroup shared memory (tiled).",
            field: choice!(BlurKernel, ssao.blur_kernel),
            axis: Some(("blur-kernel", &["2d", "separable", "tiled"])),
            ..base
        },
        Setting {
            name: "ssao-res",
            kind: Kind::Choice(names::<AoResolution>),
            help: "SSAO at every pixel (full, the thesis) or at one pixel per 2×2 block, \
                   blurred at that resolution and upsampled depth-aware (half; \
                   half-unrefined without the edge refinement).",
            field: choice!(AoResolution, ssao.resolution),
            axis: Some(("ssao-res", &["full", "half", "half-unrefined"])),
            ..base
        },
        Setting {
            name: "fallback",
            kind: Kind::Choice(names::<Fallback>),
            help: "Pixels the interpolation cannot serve: hierarchical interpolates them from \
                   samples gathered at 1/2 resolution where pixels failed, then gathers each \
                   remaining pixel and averages it with its neighbours' gathers on the same \
                   surface; gather (the thesis) gathers at every failed pixel at once.",
            field: choice!(Fallback, indirect.fallback),
            axis: Some(("fallback", &["gather", "hierarchical"])),
            acts: with_interpolation,
            ..base
        },
        Setting {
            name: "fallback-samples",
            kind: Kind::Uint {
                min: 0,
                max: shared::MAX_RSM_SAMPLES,
            },
            unit: "samples (0: --rsm-samples)",
            help: "Eq. 3 samples of each fallback gather.",
            field: Field::Uint(|s| &mut s.indirect.fallback_samples),
            axis: Some((
                "fallback-samples",
                &["25", "50", "100", "200", "400", "800"],
            )),
            acts: with_interpolation,
            ..base
        },
        Setting {
            name: "fallback-window",
            kind: Kind::Uint {
                min: 0,
                max: super::indirect::MAX_FALLBACK_WINDOW,
            },
            unit: "texels each side (0: off)",
            help: "The fallback gathers sum the (2W+1)² RSM texels around the receiver's \
                   projection exactly and sample only outside them. Spot lights' single map \
                   only: point lights, wide spots' cube faces and --flux-samples ignore it.",
            field: Field::Uint(|s| &mut s.indirect.fallback_window),
            axis: Some(("fallback-window", &["0", "3", "6"])),
            acts: with_interpolation,
            lane: Lane::uint("fallback.z", |s| s.indirect.fallback_window),
            ..base
        },
        Setting {
            name: "accumulate",
            kind: Kind::Uint {
                min: 0,
                max: shared::MAX_ACCUMULATE,
            },
            unit: "frames (0: off)",
            help: "Temporal accumulation: average each pixel's indirect light over up to N \
                   frames (reprojected; history rejected where another surface was seen; the \
                   pattern turns every frame). With render --frames F, the image is frame F's.",
            field: Field::Uint(|s| &mut s.indirect.accumulate),
            axis: Some(("accumulate", &["0", "4", "16"])),
            // The pattern must turn per frame for the average to converge.
            couple: Some(|s| s.indirect.rotate |= s.indirect.accumulate > 0),
            lane: Lane::uint("temporal.y", |s| s.indirect.accumulate),
            ..base
        },
        Setting {
            name: "gradient-strata",
            kind: Kind::Uint {
                min: 0,
                max: shared::MAX_GRADIENT_STRATA,
            },
            unit: "low-res samples per side (0: off)",
            help: "Temporal gradients of --accumulate's history: one low-res sample in every \
                   S×S is gathered again, with the same pattern, whenever the light moved, and \
                   the history is dropped in proportion to how much its irradiance changed \
                   (0: off; history then follows a moving light only by its 1/N weight).",
            field: Field::Uint(|s| &mut s.indirect.gradient_strata),
            axis: Some(("gradient-strata", &["0", "2", "3", "4"])),
            acts: Some(|s| s.indirect.accumulate > 0 && s.indirect.interpolation),
            lane: Lane::uint("history.x", |s| {
                if s.indirect.gradient_runs() {
                    s.indirect.gradient_strata
                } else {
                    0
                }
            }),
            ..base
        },
        Setting {
            name: "fallback-history",
            kind: Kind::Uint {
                min: 0,
                max: shared::MAX_FALLBACK_HISTORY,
            },
            unit: "frames (0: off)",
            help: "With --accumulate: a pixel the interpolation cannot serve takes its \
                   reprojected history instead of a fallback gather (unless the light changed \
                   it), and gathers again only every R-th frame, staggered by pixel; so the \
                   fallback gathers where the view is new (0: every such pixel gathers every \
                   frame).",
            field: Field::Uint(|s| &mut s.indirect.fallback_history),
            axis: Some(("fallback-history", &["0", "2", "4", "8"])),
            acts: Some(|s| s.indirect.accumulate > 0 && s.indirect.interpolation),
            lane: Lane::uint("history.z", |s| {
                if s.indirect.history_fill_runs() {
                    s.indirect.fallback_history
                } else {
                    0
                }
            }),
            ..base
        },
        Setting {
            name: "flux-samples",
            kind: Kind::Uint {
                min: 0,
                max: shared::MAX_RSM_SAMPLES,
            },
            unit: "samples (0: off)",
            help: "Flux importance sampling: per receiver, M RSM texels drawn over the whole \
                   map in proportion to their flux, added to the --rsm-samples disc samples \
                   and combined with them by multiple importance sampling. Needs \
                   --rsm-weights unbiased.",
            field: Field::Uint(|s| &mut s.indirect.flux_samples),
            // Powers of two: a receiver's block of the Sobol-ordered draw is then a
            // (0, m, 2)-net (flux_draw.comp).
            axis: Some(("flux-samples", &["0", "16", "32", "64"])),
            // The sweep's flux samples come out of the disc's (the same total per
            // receiver); MIS needs the unbiased disc weights.
            couple: Some(|s| {
                let i = &mut s.indirect;
                i.flux_samples = i.flux_samples.min(i.samples.saturating_sub(1));
                i.samples -= i.flux_samples;
                if i.flux_samples > 0 {
                    i.weights = Weights::Unbiased;
                }
            }),
            lane: Lane::uint("flux.x", |s| s.indirect.flux_samples),
            ..base
        },
        Setting {
            name: "flux-combine",
            kind: Kind::Choice(names::<FluxCombine>),
            help: "How --flux-samples combine with the disc: balance (multiple importance \
                   sampling over the whole map) or outside (the disc keeps its disc, the flux \
                   samples estimate only the texels beyond r_max).",
            field: choice!(FluxCombine, indirect.flux_combine),
            acts: Some(|s| s.indirect.flux_samples > 0),
            lane: Lane::uint("flux.y", |s| match s.indirect.flux_combine {
                FluxCombine::Outside => shared::FLUX_COMBINE_OUTSIDE,
                FluxCombine::Balance => shared::FLUX_COMBINE_BALANCE,
            }),
            ..base
        },
    ]
});

/// The setting named `name` (its flag without dashes, or an alias, or its file key).
pub fn find(name: &str) -> Option<&'static Setting> {
    SETTINGS.iter().find(|s| {
        s.name == name || s.aliases.contains(&name) || s.key() == name || s.flag() == name
    })
}

/// The setting the bench sweeps under the axis name `axis`.
pub fn find_axis(axis: &str) -> Option<&'static Setting> {
    SETTINGS
        .iter()
        .find(|s| s.axis.is_some_and(|(a, _)| a == axis))
}

/// `values` applied to `s` in order.
pub fn apply(s: &mut Settings, values: &[(&'static Setting, Value)]) {
    for (setting, v) in values {
        setting.set(s, v);
    }
}

/// docs/settings.md: every setting, its flag, file key, range, unit, default and help, and
/// the bench's axis.
pub fn markdown_table() -> String {
    let mut md = String::from(
        "# Settings\n\n\
         Generated from `src/settings/table.rs`: `UPDATE_DOCS=1 cargo test --release \
         --lib settings_doc` rewrites it, the test fails when it is stale. Every setting is a flag of \
         `render`, `view` and `reference indirect`, a key of a scene file's `[settings]` table (its \
         name with `_` for `-`; the command line overrides the file) and, where the last \
         column but one names one, an axis of `bounce bench --axes`. The last column is \
         where the shaders read it: a component of `FrameUniforms` (shaders/shared.h), \
         written from this table by `renderer/uniforms.rs` (empty: used on the host, or \
         a lane the renderer derives with the scene).\n\n\
         | flag | file key | takes | unit | default | bench axis: values | what it does | shader lane |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for s in SETTINGS.iter() {
        let flag = match s.kind {
            Kind::Switch | Kind::Flag => format!("`--{}`", s.flag()),
            _ => format!("`--{} V`", s.flag()),
        };
        let axis = match s.axis {
            Some((a, v)) => format!("`{a}`: {}", v.join(", ")),
            None => String::new(),
        };
        let lane = s.lane.map_or(String::new(), |l| format!("`{}`", l.at));
        md += &format!(
            "| {flag} | `{}` | {} | {} | `{}` | {axis} | {} | {lane} |\n",
            s.key(),
            s.accepts().replace('|', "\\|"),
            s.unit,
            s.default_text(),
            s.help.replace('|', "\\|")
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::super::vocabulary::from_toml;
    use super::*;

    /// Names, file keys, flags and axes are unique, every default is in range and every
    /// sweep value parses.
    #[test]
    fn the_vocabulary_is_consistent() {
        let d = Settings::default();
        let mut seen = std::collections::HashSet::new();
        for s in SETTINGS.iter() {
            for n in [s.name.to_string(), s.key(), s.flag()] {
                assert!(
                    seen.insert((n.clone(), s.name)) || n == s.name || n == s.key(),
                    "{n}"
                );
            }
            assert!(
                s.checked(s.get(&d)).is_ok(),
                "{s:?} default {:?}",
                s.get(&d)
            );
            if let Some((_, values)) = s.axis {
                for v in values {
                    assert!(s.parse(v).is_ok(), "{s:?} sweep value {v}");
                }
            }
        }
        let names: Vec<&str> = SETTINGS.iter().map(|s| s.name).collect();
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(names.len(), unique.len(), "duplicate names");
    }

    #[test]
    fn settings_doc_is_generated_from_the_vocabulary() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/settings.md");
        let want = markdown_table();
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        if have != want {
            if std::env::var_os("UPDATE_DOCS").is_some() {
                std::fs::write(&path, &want).unwrap();
            } else {
                panic!("docs/settings.md is stale: run with UPDATE_DOCS=1");
            }
        }
        for s in SETTINGS.iter() {
            assert!(want.contains(&format!("`{}`", s.key())), "{s:?}");
        }
    }

    #[test]
    fn values_round_trip_and_bad_ones_name_what_is_expected() {
        let mut s = Settings::default();
        for (name, text) in [
            ("rsm-samples", "64"),
            ("indirect-scale", "1/4"),
            ("visibility", "rsm"),
            ("ssao-radius", "0.5"),
            ("ssao-radius", "auto"),
            ("rotate", "false"),
            ("interp-normal", "0"),
        ] {
            let setting = find(name).unwrap();
            let v = setting.parse(text).unwrap();
            setting.set(&mut s, &v);
            assert_eq!(setting.show(&setting.get(&s)), text, "{name}");
        }
        assert_eq!(s.indirect.scale, 4);
        for (name, text, expect) in [
            ("rsm-samples", "0", "a whole number in 1..=1024"),
            ("rsm-samples", "-3", "a whole number in 1..=1024"),
            ("rsm-radius", "0", "a number in (0, 1.5]"),
            ("indirect-scale", "1/3", "1/16, 1/8, 1/4, 1/2, 1"),
            ("visibility", "maybe", "one of off, rsm, rsm-camera"),
            ("ambient", "NaN", "a number in [0, ∞]"),
            ("rotate", "yes", "true or false"),
        ] {
            let e = find(name).unwrap().parse(text).unwrap_err();
            assert!(e.contains(expect) && e.contains(name), "{name} {text}: {e}");
        }
        // A file's values: a float key takes an integer, a whole number refuses a float.
        let radius = find("rsm_radius").unwrap();
        assert_eq!(
            from_toml(radius, &toml::Value::Integer(1)),
            Ok(Value::Float(1.0))
        );
        let samples = find("rsm_samples").unwrap();
        assert!(from_toml(samples, &toml::Value::Float(2.5)).is_err());
        assert!(from_toml(samples, &toml::Value::Integer(-1)).is_err());
    }
}
