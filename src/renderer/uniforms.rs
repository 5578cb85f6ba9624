//! The per-frame uniform block (`FrameUniforms`, shaders/shared.h) and how settings and
//! scene fill it.

use super::*;
use crate::passes::indirect::{InterpTest, Visibility, Weights};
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
    pub light_pos: Vec4,
    pub light_dir: Vec4,
    pub light_radiance: Vec4,
    pub spot_cos: Vec4,
    pub screen: Vec4,
    pub ambient: Vec4,
    /// x = camera far, y = visibility thickness (world units), z = 1 / shadow map size,
    /// w = r_max of Eq. 3 (RSM uv units).
    pub misc: Vec4,
    pub bounds_min: Vec4,
    pub bounds_max: Vec4,
    pub interp: Vec4,
    /// x = `VIEW_*`, y = `TONEMAP_*`, z = `LIGHT_SPOT` / `LIGHT_POINT`, w = `VISIBILITY_*`
    /// (0: off).
    pub modes: UVec4,
    /// 0/1: x = shadow-map test, y = AO in use, z = skip background, w = indirect light.
    pub switches: UVec4,
    /// x = RSM size, y = low-res scale (1 without interpolation), z = Eq. 3 samples,
    /// w = visibility march steps (0: off).
    pub counts: UVec4,
    /// x = shadow map / RSM layers (1 or `CUBE_FACES`), y = bit mask of the cube faces
    /// rendered.
    pub light_layers: UVec4,
    /// Point light: cube face k's view-projection (`CUBE_FACE_AXES[k]`); spot light:
    /// [0] = `light_view_proj`, the rest identity (unused).
    pub face_view_proj: [Mat4; 6],
    /// The inverses of `face_view_proj` (the RSM texels' footprints in the near-field
    /// indirect term); spot light: [0] only, the rest identity.
    pub inv_face_view_proj: [Mat4; 6],
    /// Beyond the thesis: x = pattern rotation (0 off, else the weight's
    /// exponent: 1 unbiased, 2 thesis), y = AO on the indirect term (1) or on the ambient
    /// only (0), z = interpolation test (0 distance, 1 plane), w = 0 always: a zero the
    /// shader compiler cannot see (`camera_view_proj` in shaders/frame.glsl).
    pub technique: UVec4,
    /// The previous frame's `view_proj` (`--accumulate`; set per frame by the renderer).
    pub prev_view_proj: Mat4,
    /// `--accumulate`: x = frame index (0 when off), y = most frames averaged (0: off),
    /// z = history valid (0 in a renderer's first frame); set per frame by the renderer.
    pub temporal: UVec4,
    /// `--flux-samples`: x = flux-importance samples per receiver (0: off), y =
    /// `FLUX_COMBINE_*` (`--flux-combine`).
    pub flux: UVec4,
    /// The fallback gathers' pattern (`--fallback-samples`): x = first sample, y = count.
    pub fallback: UVec4,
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

/// `BOUNCE_FREEZE_HISTORY` (tests only): temporal accumulation keeps the history it has
/// and ignores every new frame where history exists, the positive control of the lag
/// that `bench --path` measures after a light jump. Read once per process.
fn history_frozen() -> bool {
    static FROZEN: std::sync::LazyLock<bool> =
        std::sync::LazyLock::new(|| crate::env::flag("BOUNCE_FREEZE_HISTORY"));
    *FROZEN
}

pub fn frame_uniforms(scene: &Scene, s: &Settings) -> FrameUniforms {
    let view_proj = camera_view_proj(scene, s.width, s.height);
    let bounds = {
        let (lo, hi) = scene.bounds();
        if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (Vec3::ZERO, Vec3::ONE)
        }
    };
    let cube = light_uses_cube(scene, s);
    let (mut light_vp, mut texel_world) = light_view_proj(scene, s.shadow_map_size);
    let mut face_view_proj = [Mat4::IDENTITY; 6];
    face_view_proj[0] = light_vp;
    if let (true, Some(l)) = (cube, scene.lights.first()) {
        // A point light or a wide spot: the six cube faces (texels 2 / N at distance 1).
        face_view_proj = cube_face_view_projs(scene, l.position);
        light_vp = face_view_proj[0];
        texel_world = 2.0 / s.shadow_map_size as f32;
    }
    let mut kind = shared::LIGHT_SPOT;
    let (light_pos, light_dir, radiance, cos_inner, cos_outer) = match scene.lights.first() {
        Some(l) => match &l.kind {
            LightKind::Spot {
                direction,
                inner_deg,
                outer_deg,
            } => (
                l.position,
                direction.normalize_or(Vec3::NEG_Y),
                l.color * l.intensity,
                inner_deg.to_radians().cos(),
                outer_deg.to_radians().cos(),
            ),
            LightKind::Point => {
                kind = shared::LIGHT_POINT;
                // No axis and no cone (the shaders skip both for a point light).
                (l.position, Vec3::ZERO, l.color * l.intensity, -1.0, -1.0)
            }
        },
        None => (Vec3::ZERO, Vec3::NEG_Y, Vec3::ZERO, 1.0, 1.0),
    };
    let u = |b: bool| b as u32;
    FrameUniforms {
        view_proj,
        inv_view_proj: view_proj.inverse(),
        light_view_proj: light_vp,
        camera_pos: scene.camera.eye.extend(scene.camera.near),
        light_pos: light_pos.extend(1.0),
        light_dir: light_dir.extend(0.0),
        light_radiance: radiance.extend(0.0),
        spot_cos: Vec4::new(cos_inner, cos_outer, s.shadow_normal_offset, texel_world),
        screen: Vec4::new(
            s.width as f32,
            s.height as f32,
            1.0 / s.width as f32,
            1.0 / s.height as f32,
        ),
        ambient: Vec4::new(s.ambient, s.ambient, s.ambient, s.exposure),
        misc: Vec4::new(
            scene.camera.far,
            s.indirect.visibility_thickness * (bounds.1 - bounds.0).length(),
            1.0 / s.shadow_map_size as f32,
            s.indirect.radius,
        ),
        bounds_min: bounds.0.extend(0.0),
        bounds_max: bounds.1.extend(0.0),
        interp: Vec4::new(
            s.indirect.position_threshold,
            s.indirect.normal_threshold_deg.to_radians().cos(),
            2.0 * (scene.camera.fov_y_deg.to_radians() * 0.5).tan() / s.height as f32,
            s.indirect.intensity,
        ),
        modes: UVec4::new(
            s.view.mode(),
            // The display tone mapping (not part of the light key).
            s.tonemap.mode(),
            kind,
            match s.indirect.visibility {
                Visibility::Off => 0,
                Visibility::Rsm => shared::VISIBILITY_RSM,
                Visibility::RsmCamera => shared::VISIBILITY_RSM_CAMERA,
            },
        ),
        switches: UVec4::new(
            u(s.shadows),
            u(s.ao_used()),
            u(s.skip_background),
            u(s.indirect.enabled),
        ),
        counts: UVec4::new(
            s.shadow_map_size,
            if s.indirect.interpolation {
                s.indirect.scale
            } else {
                1
            },
            s.indirect.samples,
            match s.indirect.visibility {
                Visibility::Off => 0,
                _ => s.indirect.visibility_steps,
            },
        ),
        light_layers: UVec4::new(
            light_layers(scene, s),
            if cube {
                cube_faces_rendered(scene, s)
            } else {
                1
            },
            0,
            0,
        ),
        face_view_proj,
        inv_face_view_proj: std::array::from_fn(|k| {
            if k == 0 || cube {
                face_view_proj[k].as_dmat4().inverse().as_mat4()
            } else {
                Mat4::IDENTITY
            }
        }),
        technique: UVec4::new(
            match (s.indirect.rotate, s.indirect.weights) {
                (false, _) => 0,
                (true, Weights::Unbiased) => 1,
                (true, Weights::Thesis) => 2,
            },
            match s.ao_term {
                crate::passes::composite::AoTerm::All => 1,
                crate::passes::composite::AoTerm::Ambient => 0,
            },
            match s.indirect.interp_test {
                InterpTest::Distance => 0,
                InterpTest::Plane => 1,
            },
            0,
        ),
        prev_view_proj: view_proj,
        temporal: UVec4::new(0, s.indirect.accumulate, 0, history_frozen() as u32),
        flux: UVec4::new(
            s.indirect.flux_samples,
            match s.indirect.flux_combine {
                crate::passes::indirect::FluxCombine::Outside => shared::FLUX_COMBINE_OUTSIDE,
                crate::passes::indirect::FluxCombine::Balance => shared::FLUX_COMBINE_BALANCE,
            },
            0,
            0,
        ),
        fallback: {
            let [_, [first, count]] = crate::passes::indirect::pattern_ranges(&s.indirect);
            let w = s.indirect.fallback_window;
            UVec4::new(first, count, w, u32::from(w > 0))
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::size_of;

    #[test]
    fn std140_layout_matches_shared_h() {
        let glsl = crate::glsl_layout::members(
            include_str!("../../shaders/shared.h"),
            "struct FrameUniforms {",
            crate::glsl_layout::Rule::Std140,
            &[("CUBE_FACES", shared::CUBE_FACES as usize)],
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
            face_view_proj,
            inv_face_view_proj,
            technique,
            prev_view_proj,
            temporal,
            flux,
            fallback,
        );
        assert_eq!(
            rust, glsl,
            "FrameUniforms: Rust (left) vs shaders/shared.h (right)"
        );
        let (_, last_offset, last_size) = glsl.last().unwrap();
        // No member left out of the list above: the sizes add up to the whole struct.
        assert_eq!(size_of::<FrameUniforms>(), last_offset + last_size);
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
