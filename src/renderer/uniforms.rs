//! The per-frame uniform block (`FrameUniforms`, shaders/shared.h) and how settings and
//! scene fill it.

use super::*;

/// Mirrors `FrameUniforms` in shaders/shared.h (all vec4/mat4 → std140 = repr(C)).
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
    pub shadow: Vec4,
    pub ambient: Vec4,
    pub view: Vec4,
    pub bounds_min: Vec4,
    pub bounds_max: Vec4,
    pub indirect: Vec4,
    pub interp: Vec4,
    /// x = `shared::LIGHT_SPOT` / `LIGHT_POINT`, y = shadow map / RSM layers.
    pub light_kind: Vec4,
    /// Point light: cube face k's view-projection (`CUBE_FACE_AXES[k]`); spot light:
    /// [0] = `light_view_proj`, the rest identity (unused).
    pub face_view_proj: [Mat4; 6],
    /// The inverses of `face_view_proj` (the RSM texels' footprints in the near-field
    /// indirect term); spot light: [0] only, the rest identity.
    pub inv_face_view_proj: [Mat4; 6],
    /// Beyond the thesis (issue 13): x = visibility march steps (0: off), y = visibility
    /// thickness in world units, z = per-pixel pattern rotation (0/1), w = AO on the
    /// indirect term (1) or on the ambient term only (0).
    pub technique: Vec4,
    /// x = `shared::VISIBILITY_RSM` / `VISIBILITY_RSM_CAMERA` (0: off), y = interpolation
    /// test (0 distance, 1 tangent plane), z unused, w = 0 always: a zero the shader
    /// compiler cannot see (`camera_view_proj` in shaders/frame.glsl).
    pub technique2: Vec4,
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
        shadow: Vec4::new(
            s.shadow_map_size as f32,
            1.0 / s.shadow_map_size as f32,
            if s.shadows { 1.0 } else { 0.0 },
            0.0,
        ),
        ambient: Vec4::new(s.ambient, s.ambient, s.ambient, s.exposure),
        view: Vec4::new(
            s.view.mode() as f32,
            if s.ao_used() { 1.0 } else { 0.0 },
            scene.camera.far,
            if s.skip_background { 1.0 } else { 0.0 },
        ),
        // w: the display tone mapping (not part of the light key).
        bounds_min: bounds.0.extend(s.tonemap.mode() as f32),
        bounds_max: bounds.1.extend(0.0),
        indirect: Vec4::new(
            if s.indirect.enabled { 1.0 } else { 0.0 },
            if s.indirect.interpolation {
                s.indirect.scale as f32
            } else {
                1.0
            },
            s.shadow_map_size as f32,
            s.indirect.samples as f32,
        ),
        interp: Vec4::new(
            s.indirect.position_threshold,
            s.indirect.normal_threshold_deg.to_radians().cos(),
            2.0 * (scene.camera.fov_y_deg.to_radians() * 0.5).tan() / s.height as f32,
            s.indirect.intensity,
        ),
        light_kind: Vec4::new(
            kind as f32,
            light_layers(scene, s) as f32,
            if cube {
                cube_faces_rendered(scene, s) as f32
            } else {
                1.0
            },
            0.0,
        ),
        face_view_proj,
        inv_face_view_proj: std::array::from_fn(|k| {
            if k == 0 || cube {
                face_view_proj[k].as_dmat4().inverse().as_mat4()
            } else {
                Mat4::IDENTITY
            }
        }),
        technique: Vec4::new(
            match s.indirect.visibility {
                crate::passes::indirect::Visibility::Off => 0.0,
                _ => s.indirect.visibility_steps as f32,
            },
            s.indirect.visibility_thickness * (bounds.1 - bounds.0).length(),
            match (s.indirect.rotate, s.indirect.weights) {
                (false, _) => 0.0,
                (true, crate::passes::indirect::Weights::Unbiased) => 1.0,
                (true, crate::passes::indirect::Weights::Thesis) => 2.0,
            },
            match s.ao_term {
                crate::passes::composite::AoTerm::All => 1.0,
                crate::passes::composite::AoTerm::Ambient => 0.0,
            },
        ),
        technique2: Vec4::new(
            match s.indirect.visibility {
                crate::passes::indirect::Visibility::Off => 0.0,
                crate::passes::indirect::Visibility::Rsm => shared::VISIBILITY_RSM as f32,
                crate::passes::indirect::Visibility::RsmCamera => {
                    shared::VISIBILITY_RSM_CAMERA as f32
                }
            },
            match s.indirect.interp_test {
                crate::passes::indirect::InterpTest::Distance => 0.0,
                crate::passes::indirect::InterpTest::Plane => 1.0,
            },
            0.0,
            0.0,
        ),
    }
}
