//! The per-frame uniform block (`FrameUniforms`, shaders/shared.h) and how settings and
//! scene fill it: a setting the shaders read as it is (or as a function of the settings)
//! declares its lane in the settings table (`Setting::lane`); this file derives the rest
//! (matrices, the light, lanes scaled by the scene) and writes the table's lanes over it.

use super::*;
use crate::settings::table::SETTINGS;
use crate::settings::vocabulary::{LaneValue, Setting};
use glam::UVec4;

/// Mirrors `FrameUniforms` in shaders/shared.h, whose comments say what each lane holds.
/// Every member is 16 bytes wide, so std140 = repr(C); `std140_layout_matches_shared_h`
/// (below) checks every offset against the GLSL declaration.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    pub view_proj: Mat4,
    pub inv_view_proj: Mat4,
    pub light_view_proj: Mat4,
    pub camera_pos: Vec4,
    pub light_pos: [Vec4; MAX_LIGHTS],
    pub light_dir: [Vec4; MAX_LIGHTS],
    pub light_radiance: [Vec4; MAX_LIGHTS],
    /// x, y = cos(inner), cos(outer); z of [0] = the normal offset (every light's);
    /// w = the texel size at distance 1.
    pub spot_cos: [Vec4; MAX_LIGHTS],
    pub screen: Vec4,
    pub ambient: Vec4,
    /// x = camera far, y = visibility thickness (world units), z = 1 / shadow map size,
    /// w = r_max of Eq. 3 (RSM uv units).
    pub misc: Vec4,
    pub bounds_min: Vec4,
    pub bounds_max: Vec4,
    pub interp: Vec4,
    /// x = `VIEW_*`, y = `TONEMAP_*`, z = the first light's `LIGHT_*` (each light's:
    /// `light_info[k].x`), w = `VISIBILITY_*` (0: off).
    pub modes: UVec4,
    /// 0/1: x = shadow-map test, y = AO in use, z = skip background, w = indirect light.
    pub switches: UVec4,
    /// x = RSM size, y = low-res scale (1 without interpolation), z = Eq. 3 samples,
    /// w = visibility march steps (0: off).
    pub counts: UVec4,
    /// x = shadow map / RSM layers of all lights, y = lights.
    pub light_layers: UVec4,
    /// Per light: x = `LIGHT_*`, y = its first layer, z = its layers (1 or `CUBE_FACES`),
    /// w = bit mask of its layers rendered.
    pub light_info: [UVec4; MAX_LIGHTS],
    /// The light of layer k: `[k / 4][k % 4]`.
    pub layer_light: [UVec4; MAX_LIGHT_LAYERS / 4],
    /// Layer k's view-projection: a point light's cube face f (`CUBE_FACE_AXES[f]`) at its
    /// first layer + f, a spot or sun's one map at its first layer; identity past the last.
    pub face_view_proj: [Mat4; MAX_LIGHT_LAYERS],
    /// The inverses of `face_view_proj` (the RSM texels' footprints in the near-field
    /// indirect term); identity past the last layer.
    pub inv_face_view_proj: [Mat4; MAX_LIGHT_LAYERS],
    /// Beyond the thesis: x = pattern rotation (0 off, else the weight's
    /// exponent: 1 unbiased, 2 thesis), y = AO on the indirect term (1) or on the ambient
    /// only (0), z = interpolation test (0 distance, 1 plane), w = 0 always: a zero the
    /// shader compiler cannot see (`camera_view_proj` in shaders/frame.glsl).
    pub technique: UVec4,
    /// The previous frame's `view_proj` (`--accumulate`; set per frame by the renderer).
    pub prev_view_proj: Mat4,
    /// `--accumulate`: x = frame index (0 when off), y = most frames averaged (0: off),
    /// z = history valid (0 in a renderer's first frame); set per frame by the renderer;
    /// w = the test-only `TEMPORAL_*` bits.
    pub temporal: UVec4,
    /// `--flux-samples`: x = flux-importance samples per receiver (0: off), y =
    /// `FLUX_COMBINE_*` (`--flux-combine`).
    pub flux: UVec4,
    /// The fallback gathers' pattern (`--fallback-samples`): x = first sample, y = count.
    pub fallback: UVec4,
    /// `--gradient-strata`: x = low-res samples per side of a gradient stratum (0: off),
    /// y = 1 when the light differs from the previous frame's (set per frame by the
    /// renderer).
    pub history: UVec4,
    /// The previous frame's `inv_view_proj` and `camera_pos` (`--accumulate`: the
    /// history's positions from its distances, shaders/history_geometry.glsl; set per
    /// frame by the renderer).
    pub prev_inv_view_proj: Mat4,
    pub prev_camera_pos: Vec4,
    /// `--visibility-samples`: x = visibility tests per receiver of resampled samples (0:
    /// every sample is tested).
    pub resample: UVec4,
}

const _: () = assert!(MAX_LIGHT_LAYERS == MAX_LIGHTS * shared::CUBE_FACES as usize);

impl FrameUniforms {
    /// Bit k: layer k of the shadow map / RSM array is rendered (every light's rendered
    /// faces, `light_info[i].w`, at its first layer).
    pub fn layers_rendered(&self) -> u64 {
        let lights = self.light_layers.y as usize;
        self.light_info[..lights.min(MAX_LIGHTS)]
            .iter()
            .fold(0, |m, i| m | (u64::from(i.w) << i.y))
    }

    /// The light of layer `layer` and its face among that light's layers.
    pub fn layer_light_face(&self, layer: usize) -> (usize, usize) {
        let light = self.layer_light[layer / 4][layer % 4] as usize;
        (light, layer - self.light_info[light].y as usize)
    }
}

/// The SSAO radius in world units: the setting, or 10 % of the scene's bounding-box
/// diagonal (so the default scales with the scene).
pub fn ssao_radius(scene: &Scene, s: &Settings) -> f32 {
    s.ssao.radius.unwrap_or_else(|| {
        let (lo, hi) = scene.bounds();
        let d = (hi - lo).length();
        if d.is_finite() && d > 0.0 {
            0.1 * d
        } else {
            1.0
        }
    })
}

/// The test-only bits of temporal accumulation (`temporal.w`), read once per process:
/// `BOUNCE_FREEZE_HISTORY` keeps the history it has and ignores every new frame where
/// history exists (the positive control of the lag that `bench --path` measures after a
/// light jump); `BOUNCE_POISON_INDIRECT` makes some pixels' irradiance NaN before the
/// accumulation (the positive control of its finite guard, indirect_temporal.comp).
fn temporal_test_bits() -> u32 {
    static BITS: std::sync::LazyLock<u32> = std::sync::LazyLock::new(|| {
        let bit = |name, b: u32| if crate::env::flag(name) { b } else { 0 };
        bit("BOUNCE_FREEZE_HISTORY", shared::TEMPORAL_FROZEN)
            | bit("BOUNCE_POISON_INDIRECT", shared::TEMPORAL_POISON)
    });
    *BITS
}

const MAX_LIGHTS: usize = shared::MAX_LIGHTS as usize;
const MAX_LIGHT_LAYERS: usize = shared::MAX_LIGHT_LAYERS as usize;

/// The lights' lanes of the block: each light's parameters and its layers' matrices, the
/// layers of light k following those of lights 0..k (`light_info[k].y`).
struct LightTable {
    pos: [Vec4; MAX_LIGHTS],
    dir: [Vec4; MAX_LIGHTS],
    radiance: [Vec4; MAX_LIGHTS],
    cone: [Vec4; MAX_LIGHTS],
    info: [UVec4; MAX_LIGHTS],
    layer_light: [UVec4; MAX_LIGHT_LAYERS / 4],
    face_view_proj: [Mat4; MAX_LIGHT_LAYERS],
    /// All lights' layers (at least 1: a scene without light has one empty map).
    layers: u32,
    /// The lights in the table.
    count: u32,
}

impl LightTable {
    /// The scene's lights (at most `MAX_LIGHTS`; the scene loaders refuse more, and any
    /// beyond are left out here). A light without flux (`light_shines`) keeps its layers
    /// but renders none of them (mask 0): they stay cleared, no occluder and no flux.
    fn new(scene: &Scene, s: &Settings, aspect: f32) -> LightTable {
        let mut t = LightTable {
            pos: [Vec4::ZERO; MAX_LIGHTS],
            dir: [Vec4::ZERO; MAX_LIGHTS],
            radiance: [Vec4::ZERO; MAX_LIGHTS],
            cone: [Vec4::new(1.0, 1.0, 0.0, 0.0); MAX_LIGHTS],
            info: [UVec4::ZERO; MAX_LIGHTS],
            layer_light: [UVec4::ZERO; MAX_LIGHT_LAYERS / 4],
            face_view_proj: [Mat4::IDENTITY; MAX_LIGHT_LAYERS],
            layers: 0,
            count: 0,
        };
        // No light: the block of a spot pointing down with no radiance (as before several
        // lights).
        t.dir[0] = Vec3::NEG_Y.extend(0.0);
        let mut first = 0usize;
        for (k, l) in scene.lights.iter().take(MAX_LIGHTS).enumerate() {
            let n = light_layers_of(l, s) as usize;
            if first + n > MAX_LIGHT_LAYERS {
                break;
            }
            let (vp, mut texel_world) = light_view_proj_of(scene, l, aspect, s.shadow_map_size);
            if light_uses_cube_of(l, s) {
                // A point light or a wide spot: the six cube faces (texels 2 / N at
                // distance 1).
                let faces = cube_face_view_projs(scene, l.position);
                t.face_view_proj[first..first + n].copy_from_slice(&faces);
                texel_world = 2.0 / s.shadow_map_size as f32;
            } else {
                t.face_view_proj[first] = vp;
            }
            let (kind, pos, dir, cos_inner, cos_outer) = match &l.kind {
                LightKind::Spot {
                    direction,
                    inner_deg,
                    outer_deg,
                } => (
                    shared::LIGHT_SPOT,
                    l.position,
                    direction.normalize_or(Vec3::NEG_Y),
                    inner_deg.to_radians().cos(),
                    outer_deg.to_radians().cos(),
                ),
                // No axis and no cone (the shaders skip both for a point light).
                LightKind::Point => (shared::LIGHT_POINT, l.position, Vec3::ZERO, -1.0, -1.0),
                // light_pos: the middle of the orthographic box's near face, upstream of
                // every surface, from which the shaders measure distances along the light
                // (light_depth in frame.glsl). No cone; radiance is the irradiance.
                LightKind::Directional { direction } => (
                    shared::LIGHT_DIRECTIONAL,
                    vp.inverse().project_point3(Vec3::ZERO),
                    direction.normalize_or(Vec3::NEG_Y),
                    -1.0,
                    -1.0,
                ),
            };
            t.pos[k] = pos.extend(1.0);
            t.dir[k] = dir.extend(0.0);
            t.radiance[k] = (l.color * l.intensity).extend(0.0);
            t.cone[k] = Vec4::new(cos_inner, cos_outer, 0.0, texel_world);
            let rendered = if light_shines(l) {
                cube_faces_rendered_of(l, s)
            } else {
                0
            };
            t.info[k] = UVec4::new(kind, first as u32, n as u32, rendered);
            for layer in first..first + n {
                t.layer_light[layer / 4][layer % 4] = k as u32;
            }
            first += n;
            t.count = k as u32 + 1;
        }
        t.layers = (first as u32).max(1);
        t
    }
}

pub fn frame_uniforms(scene: &Scene, s: &Settings) -> FrameUniforms {
    let mut u = derived_uniforms(scene, s);
    write_setting_lanes(&mut u, s);
    u
}

/// The scene's lanes and those derived from several settings and the scene; zero where
/// a setting of the table has its lane (`Setting::lane`, `write_setting_lanes`).
fn derived_uniforms(scene: &Scene, s: &Settings) -> FrameUniforms {
    let view_proj = camera_view_proj(scene, s.width, s.height);
    let bounds = {
        let (lo, hi) = scene.bounds();
        if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (Vec3::ZERO, Vec3::ONE)
        }
    };
    let aspect = s.width as f32 / s.height.max(1) as f32;
    let lights = LightTable::new(scene, s, aspect);
    FrameUniforms {
        view_proj,
        inv_view_proj: view_proj.inverse(),
        light_view_proj: lights.face_view_proj[0],
        camera_pos: scene.camera.eye.extend(scene.camera.near),
        light_pos: lights.pos,
        light_dir: lights.dir,
        light_radiance: lights.radiance,
        spot_cos: lights.cone,
        screen: Vec4::new(
            s.width as f32,
            s.height as f32,
            1.0 / s.width as f32,
            1.0 / s.height as f32,
        ),
        ambient: Vec4::new(0.0, 0.0, 0.0, s.exposure),
        misc: Vec4::new(
            scene.camera.far,
            s.indirect.visibility_thickness * (bounds.1 - bounds.0).length(),
            1.0 / s.shadow_map_size as f32,
            0.0,
        ),
        bounds_min: bounds.0.extend(0.0),
        bounds_max: bounds.1.extend(0.0),
        interp: Vec4::new(
            0.0,
            0.0,
            2.0 * (scene.camera.fov_y_deg.to_radians() * 0.5).tan() / s.height as f32,
            0.0,
        ),
        // The display tone mapping is not part of the light key.
        modes: UVec4::new(s.view.mode(), s.tonemap.mode(), lights.info[0].x, 0),
        switches: UVec4::ZERO,
        counts: UVec4::ZERO,
        light_layers: UVec4::new(lights.layers, lights.count, 0, 0),
        light_info: lights.info,
        layer_light: lights.layer_light,
        face_view_proj: lights.face_view_proj,
        inv_face_view_proj: lights.face_view_proj.map(|m| {
            if m == Mat4::IDENTITY {
                m
            } else {
                m.as_dmat4().inverse().as_mat4()
            }
        }),
        technique: UVec4::ZERO,
        prev_view_proj: view_proj,
        temporal: UVec4::new(0, 0, 0, temporal_test_bits()),
        flux: UVec4::ZERO,
        fallback: {
            let [_, [first, count]] = crate::passes::indirect::pattern_ranges(&s.indirect);
            UVec4::new(first, count, 0, u32::from(s.indirect.fallback_window > 0))
        },
        history: UVec4::ZERO,
        prev_inv_view_proj: view_proj.inverse(),
        prev_camera_pos: scene.camera.eye.extend(scene.camera.near),
        resample: UVec4::ZERO,
    }
}

/// A `vec4` or `uvec4` member of the block, by its name in shaders/shared.h (`None` for
/// the matrices and the names the block does not have).
enum Member<'a> {
    Float(&'a mut Vec4),
    Uint(&'a mut UVec4),
}

fn member<'a>(u: &'a mut FrameUniforms, name: &str) -> Option<Member<'a>> {
    macro_rules! members {
        ($($kind:ident: $($m:ident),+;)+) => {
            match name {
                $($(stringify!($m) => Some(Member::$kind(&mut u.$m)),)+)+
                // The normal offset of every light lives in the first light's cone.
                "spot_cos" => Some(Member::Float(&mut u.spot_cos[0])),
                _ => None,
            }
        };
    }
    members! {
        Float: camera_pos, screen, ambient, misc, bounds_min, bounds_max, interp;
        Uint: modes, switches, counts, light_layers, technique, temporal, flux, fallback,
            history, resample;
    }
}

/// Why a setting's lane cannot be written (a mistake in the settings table, which
/// `every_lane_is_a_component_of_its_type` catches).
fn lane_error(setting: &Setting, why: &str) -> String {
    let at = setting.lane.map_or("", |l| l.at);
    format!("--{}'s lane {at:?}: {why}", setting.name)
}

/// Write one setting's lane; the error names the setting and the lane.
fn write_lane(u: &mut FrameUniforms, setting: &Setting, s: &Settings) -> Result<(), String> {
    let Some(lane) = setting.lane else {
        return Ok(());
    };
    let (name, components) = lane
        .member_and_components()
        .ok_or_else(|| lane_error(setting, "not MEMBER.xyzw"))?;
    match (member(u, name), lane.value) {
        (Some(Member::Float(v)), LaneValue::Float(f)) => {
            components.iter().for_each(|&c| v[c] = f(s))
        }
        (Some(Member::Uint(v)), LaneValue::Uint(f)) => components.iter().for_each(|&c| v[c] = f(s)),
        (None, _) => {
            return Err(lane_error(
                setting,
                "no vec4 or uvec4 member of FrameUniforms",
            ))
        }
        _ => {
            return Err(lane_error(
                setting,
                "a member of the other type (vec4 / uvec4)",
            ))
        }
    }
    Ok(())
}

/// Every setting's lane (`Setting::lane`), over the lanes `frame_uniforms` derives.
fn write_setting_lanes(u: &mut FrameUniforms, s: &Settings) {
    for setting in SETTINGS.iter() {
        if let Err(e) = write_lane(u, setting, s) {
            // A mistake in the table, not in the input: the unit tests write every lane.
            panic!("{e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::vocabulary::{Kind, Lane, Value};
    use std::mem::size_of;

    #[test]
    fn std140_layout_matches_shared_h() {
        let glsl = crate::glsl_layout::members(
            include_str!("../../shaders/shared.h"),
            "struct FrameUniforms {",
            crate::glsl_layout::Rule::Std140,
            &[
                ("CUBE_FACES", shared::CUBE_FACES as usize),
                ("MAX_LIGHTS", MAX_LIGHTS),
                ("MAX_LIGHT_LAYERS", MAX_LIGHT_LAYERS),
                ("MAX_LIGHT_LAYERS / 4", MAX_LIGHT_LAYERS / 4),
            ],
        );
        let rust = crate::rust_layout!(FrameUniforms;
            view_proj,
            inv_view_proj,
            light_view_proj,
            camera_pos,
            light_pos,
            light_dir,
            light_radiance,
            spot_cos,
            screen,
            ambient,
            misc,
            bounds_min,
            bounds_max,
            interp,
            modes,
            switches,
            counts,
            light_layers,
            light_info,
            layer_light,
            face_view_proj,
            inv_face_view_proj,
            technique,
            prev_view_proj,
            temporal,
            flux,
            fallback,
            history,
            prev_inv_view_proj,
            prev_camera_pos,
            resample,
        );
        assert_eq!(
            rust, glsl,
            "FrameUniforms: Rust (left) vs shaders/shared.h (right)"
        );
        let (_, last_offset, last_size) = glsl.last().unwrap();
        // No member left out of the list above: the sizes add up to the whole struct.
        assert_eq!(size_of::<FrameUniforms>(), last_offset + last_size);
    }

    /// Values of `setting` to try besides the default: its axis's, its range's ends and
    /// middle, both truth values, every choice.
    fn values_to_try(setting: &Setting) -> Vec<Value> {
        let mut v: Vec<Value> = setting
            .axis
            .iter()
            .flat_map(|(_, values)| values.iter().filter_map(|x| setting.parse(x).ok()))
            .collect();
        match setting.kind {
            Kind::Uint { min, max } => v.extend([min, max, (min + max) / 2].map(Value::Uint)),
            Kind::Float { min, max, .. } | Kind::FloatOrAuto { min, max } => {
                let max = if max.is_finite() { max } else { min + 10.0 };
                v.extend([min, max, 0.5 * (min + max)].map(Value::Float));
            }
            Kind::Fraction(list) => v.extend(list.iter().map(|&d| Value::Uint(d))),
            Kind::Bool | Kind::Switch | Kind::Flag => v.extend([true, false].map(Value::Bool)),
            Kind::Choice(names) => v.extend(names().into_iter().map(|n| Value::Choice(n.into()))),
        }
        v.retain(|x| setting.checked(x.clone()).is_ok());
        v
    }

    /// The lanes' components as (member, component index).
    fn lane_components(setting: &Setting) -> Vec<(&'static str, usize)> {
        let (m, c) = setting.lane.unwrap().member_and_components().unwrap();
        c.into_iter().map(|c| (m, c)).collect()
    }

    /// The bits of one component of the block.
    fn component(u: &mut FrameUniforms, (m, c): (&str, usize)) -> u32 {
        match member(u, m).unwrap() {
            Member::Float(v) => v[c].to_bits(),
            Member::Uint(v) => v[c],
        }
    }

    #[test]
    fn every_lane_is_a_component_of_its_type() {
        let mut u = frame_uniforms(&Scene::default_scene(), &Settings::default());
        let with_lanes: Vec<_> = SETTINGS.iter().filter(|s| s.lane.is_some()).collect();
        assert!(with_lanes.len() >= 20, "{} lanes", with_lanes.len());
        for setting in with_lanes {
            write_lane(&mut u, setting, &Settings::default()).unwrap();
        }
        // The errors name the setting and the lane.
        let mut bad = *crate::settings::table::find("rsm-samples").unwrap();
        bad.lane = Lane::float("counts.z", |_| 1.0);
        let e = write_lane(&mut u, &bad, &Settings::default()).unwrap_err();
        assert!(
            e.contains("--rsm-samples's lane \"counts.z\"") && e.contains("other type"),
            "{e}"
        );
        bad.lane = Lane::uint("view_proj.x", |_| 1);
        let e = write_lane(&mut u, &bad, &Settings::default()).unwrap_err();
        assert!(e.contains("no vec4 or uvec4 member"), "{e}");
        bad.lane = Lane::uint("counts.q", |_| 1);
        let e = write_lane(&mut u, &bad, &Settings::default()).unwrap_err();
        assert!(e.contains("not MEMBER.xyzw"), "{e}");
    }

    #[test]
    fn each_component_has_one_writer() {
        // No two settings share a component, and the renderer's derived lanes leave the
        // table's at zero (a component written twice would hide one of the writers).
        let mut seen = std::collections::HashMap::new();
        let scene = Scene::default_scene();
        let s = Settings::default();
        // The block with the table's components zeroed is the derived lanes alone.
        let mut zero = frame_uniforms(&scene, &s);
        for setting in SETTINGS.iter().filter(|x| x.lane.is_some()) {
            for at in lane_components(setting) {
                if let Some(other) = seen.insert(at, setting.name) {
                    panic!("{at:?} is both --{other}'s and --{}'s", setting.name);
                }
                match member(&mut zero, at.0).unwrap() {
                    Member::Float(v) => v[at.1] = 0.0,
                    Member::Uint(v) => v[at.1] = 0,
                }
            }
        }
        let mut derived_only = derived_uniforms(&scene, &s);
        assert_eq!(bytemuck::bytes_of(&derived_only), bytemuck::bytes_of(&zero));
        for &at in seen.keys() {
            assert_eq!(
                component(&mut derived_only, at),
                0,
                "{at:?} is also derived"
            );
        }
    }

    #[test]
    fn each_lane_follows_its_setting() {
        // A positive control per lane: from the defaults, or from defaults whose AO is
        // in use (by default it darkens only an ambient term of 0, so SSAO is skipped),
        // some value of the setting changes its component.
        let scene = Scene::default_scene();
        let ao_in_use = Settings {
            ambient: 0.1,
            ..Settings::default()
        };
        assert!(ao_in_use.ao_used());
        // (And from defaults that accumulate: the temporal gradient acts only then.)
        let mut accumulating = Settings::default();
        accumulating.indirect.accumulate = 16;
        // (And from defaults that accumulate with resampled visibility: the reservoirs'
        // reuse acts only then.)
        let mut resampling = accumulating.clone();
        resampling.indirect.visibility_samples = 1;
        let bases = [Settings::default(), ao_in_use, accumulating, resampling];
        for setting in SETTINGS.iter().filter(|x| x.lane.is_some()) {
            let at = lane_components(setting)[0];
            let changed = bases.iter().any(|base| {
                let before = component(&mut frame_uniforms(&scene, base), at);
                values_to_try(setting).iter().any(|v| {
                    let mut s = base.clone();
                    setting.set(&mut s, v);
                    component(&mut frame_uniforms(&scene, &s), at) != before
                })
            });
            let at = setting.lane.unwrap().at;
            assert!(changed, "no value of --{} changes {at:?}", setting.name);
        }
    }

    #[test]
    fn integers_travel_as_integers() {
        let s = Settings {
            shadow_map_size: 384,
            ..Settings::default()
        };
        let u = frame_uniforms(&Scene::default_scene(), &s);
        assert_eq!(u.counts.x, 384);
        assert_eq!(u.counts.z, s.indirect.samples);
        assert_eq!(u.counts.y, s.indirect.scale);
        assert_eq!(u.modes.x, s.view.mode());
        assert_eq!(u.modes.z, shared::LIGHT_SPOT);
        assert_eq!(u.switches, UVec4::new(1, s.ao_used() as u32, 1, 1));
        assert_eq!(u.technique.w, 0, "the run-time zero of frame.glsl");
        assert_eq!(u.misc.z, 1.0 / 384.0);
    }
}
