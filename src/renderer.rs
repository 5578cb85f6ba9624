//! The frame: an ordered list of passes (see `passes`), each recorded between a named
//! GPU timestamp pair, plus readback of the final images.

use crate::culling::{cull, ViewCull};
use crate::frame_plan::{prune, PassStatus, PlannedPass, Stage, SyncState};
use crate::gpu::{Buffer, Cmd, Context, DescriptorBinding, GpuTimer, PassTiming, VkResult};
use crate::gpu_scene::GpuScene;
use crate::passes::check_finite::{CheckFinite, Checked};
use crate::passes::composite::Composite;
use crate::passes::direct_light::DirectLight;
use crate::passes::gbuffer::{DeferredTargets, GBuffer};
use crate::passes::indirect::{FallbackStats, Indirect, IndirectSettings};
use crate::passes::rsm::Rsm;
use crate::passes::ssao::{Ssao, SsaoSettings};
use crate::passes::{self, PassDecl};
use crate::scene::{LightKind, Scene};
use crate::shared;
use ash::vk;
use glam::camera::rh::proj::vulkan;
use glam::camera::rh::view::{look_at_mat4, look_to_mat4};
use glam::{Mat4, Vec3, Vec4};

/// Render settings (what the CLI exposes).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Settings {
    pub width: u32,
    pub height: u32,
    pub shadow_map_size: u32,
    pub shadows: bool,
    /// Shadow normal offset: K of the texel-footprint bias in `direct_light.frag`
    /// (delta = K t d |cos θ a + cos α n|), in shadow-map texels.
    pub shadow_normal_offset: f32,
    /// How a spot wider than `shared::WIDE_SPOT_DEG` renders its shadow map and RSM.
    pub wide_spot: WideSpot,
    /// Ambient radiance (times albedo) added in the composite.
    pub ambient: f32,
    /// Multiplier of the display image before tone mapping (the HDR image is linear).
    pub exposure: f32,
    /// Tone mapping of the display image (`bounds_min.w` in the uniforms).
    pub tonemap: crate::output::Tonemap,
    pub ssao: SsaoSettings,
    pub indirect: IndirectSettings,
    /// Precision of the G-buffer's albedo target.
    pub albedo: crate::passes::gbuffer::AlbedoFormat,
    /// Which terms the ambient occlusion darkens in the composite.
    pub ao_term: crate::passes::composite::AoTerm,
    /// Which buffer the composite writes.
    pub view: View,
    /// Frustum-cull submeshes per view (camera, light faces) by their bounds.
    pub cull: bool,
    /// Reuse the shadow map / RSM while the light, the geometry and the RSM settings are
    /// unchanged (camera-only motion).
    pub cache_light: bool,
    /// Screen-space passes return at once on background pixels (off only to measure what
    /// that saves: the work is then done and discarded, the image is the same).
    pub skip_background: bool,
    /// Skip (and do not allocate) passes whose outputs nobody consumes. Off only to check
    /// that pruning does not change the image: every pass the frame can have is then
    /// allocated and recorded, and the composite ignores what it does not show.
    pub prune: bool,
    /// `--serialize-passes`: submit and wait after every pass, so each pass's time is its
    /// own (on lavapipe the per-pass split is otherwise not trustworthy; see
    /// README, "Reading the timings"). Costs a submission per pass; the image is the same.
    pub serialize_passes: bool,
}

/// Shadow map / RSM layout of a spot light whose outer half-angle exceeds
/// `shared::WIDE_SPOT_DEG` (`--wide-spot`; narrower spots always use one map).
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
pub enum WideSpot {
    /// The point light's six cube faces with the cone falloff; faces wholly outside the
    /// cone are not rendered.
    #[default]
    Cube,
    /// One perspective map enclosing the cone (at most 85° half-angle; the thesis'
    /// configuration).
    Single,
}

/// Buffers `bounce render --view` can write instead of the final image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
pub enum View {
    Final,
    Direct,
    /// Blurred AO.
    Ao,
    /// AO before the blur (thesis Fig. 3.4b).
    AoRaw,
    Normal,
    /// Distance to the camera.
    Depth,
    Albedo,
    Position,
    /// RSM reflected flux (thesis Fig. 3.6), stretched over the image. For a point light
    /// (this and the other RSM views) the six cube faces as a 3×2 atlas: +X −X +Y on top,
    /// −Y +Z −Z below.
    RsmFlux,
    RsmNormal,
    RsmPosition,
    /// Indirect irradiance at the low-resolution samples (thesis Fig. 3.10a).
    IndirectLowres,
    /// Indirect irradiance after interpolation and fallback (thesis Fig. 3.10b).
    Indirect,
    /// 1 where the interpolation failed and the fallback gathered.
    FallbackMask,
}

impl View {
    fn mode(self) -> u32 {
        match self {
            View::Final => shared::VIEW_FINAL,
            View::Direct => shared::VIEW_DIRECT,
            View::Ao => shared::VIEW_AO,
            View::AoRaw => shared::VIEW_AO_RAW,
            View::Normal => shared::VIEW_NORMAL,
            View::Depth => shared::VIEW_DEPTH,
            View::Albedo => shared::VIEW_ALBEDO,
            View::Position => shared::VIEW_POSITION,
            View::RsmFlux => shared::VIEW_RSM_FLUX,
            View::RsmNormal => shared::VIEW_RSM_NORMAL,
            View::RsmPosition => shared::VIEW_RSM_POSITION,
            View::IndirectLowres => shared::VIEW_INDIRECT_LOWRES,
            View::Indirect => shared::VIEW_INDIRECT,
            View::FallbackMask => shared::VIEW_FALLBACK_MASK,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            width: 512,
            height: 512,
            shadow_map_size: 512,
            shadows: true,
            // The farthest texel centre a bilinear PCF tap reads.
            shadow_normal_offset: (shared::PCF_RADIUS + 1) as f32,
            wide_spot: WideSpot::Cube,
            ambient: 0.0,
            exposure: 1.0,
            tonemap: crate::output::Tonemap::None,
            ssao: SsaoSettings::default(),
            indirect: IndirectSettings::default(),
            albedo: crate::passes::gbuffer::AlbedoFormat::Srgb,
            ao_term: crate::passes::composite::AoTerm::Ambient,
            view: View::Final,
            cull: true,
            cache_light: true,
            skip_background: true,
            prune: true,
            serialize_passes: false,
        }
    }
}

impl Settings {
    /// These settings with every technique beyond the thesis off: the thesis' model and
    /// algorithm (no pixel-light visibility, the fixed pattern, no denoise, the distance
    /// test, the full-gather fallback, the 2D SSAO blur at full resolution, UNORM albedo,
    /// AO on every term, one map for every spot): what the renderer did before issues 13
    /// and 15 (the bench's `before-13` row, with its own base settings).
    pub fn without_techniques(self) -> Settings {
        Settings {
            indirect: self.indirect.clone().without_techniques(),
            ssao: crate::passes::ssao::SsaoSettings {
                blur_kernel: crate::passes::ssao::BlurKernel::TwoD,
                resolution: crate::passes::ssao::AoResolution::Full,
                ..self.ssao.clone()
            },
            albedo: crate::passes::gbuffer::AlbedoFormat::Unorm,
            ao_term: crate::passes::composite::AoTerm::All,
            wide_spot: WideSpot::Single,
            ..self
        }
    }

    /// The final image does not use the AO: it darkens only the ambient term
    /// (`--ao-on ambient`) and there is none. SSAO is then skipped and not allocated.
    pub fn ao_unused(&self) -> bool {
        self.ao_term == crate::passes::composite::AoTerm::Ambient
            && self.ambient == 0.0
            && self.view == View::Final
    }

    /// SSAO runs and the composite reads it.
    pub fn ao_used(&self) -> bool {
        self.ssao.enabled && !self.ao_unused()
    }

    /// Reject sizes the device cannot make, with the limit in the message.
    pub fn validate(&self, ctx: &Context) -> VkResult<()> {
        let max = ctx.limits().max_image_dimension2_d;
        let check = |what: &str, v: u32| {
            if v == 0 || v > max {
                Err(crate::gpu::VkError::Unsupported(format!(
                    "{what} = {v} is outside 1..={max} (the device's maxImageDimension2D)"
                )))
            } else {
                Ok(())
            }
        };
        check("width", self.width)?;
        check("height", self.height)?;
        check("shadow map size", self.shadow_map_size)?;
        if !(self.exposure.is_finite() && self.exposure > 0.0) {
            return Err(crate::gpu::VkError::Unsupported(format!(
                "exposure = {} must be a positive number",
                self.exposure
            )));
        }
        let ssao = &self.ssao;
        if !(4..=shared::MAX_SSAO_SAMPLES).contains(&ssao.samples) {
            return Err(crate::gpu::VkError::Unsupported(format!(
                "SSAO samples = {} is outside 4..={}",
                ssao.samples,
                shared::MAX_SSAO_SAMPLES
            )));
        }
        if let Some(r) = ssao.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(crate::gpu::VkError::Unsupported(format!(
                    "SSAO radius = {r} must be a positive number"
                )));
            }
        }
        self.indirect
            .validate()
            .map_err(crate::gpu::VkError::Unsupported)?;
        if !(self.ambient.is_finite() && self.ambient >= 0.0) {
            return Err(crate::gpu::VkError::Unsupported(format!(
                "ambient = {} must be a non-negative number",
                self.ambient
            )));
        }
        Ok(())
    }
}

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
    /// test (0 distance, 1 tangent plane), zw unused.
    pub technique2: Vec4,
}

/// Camera view-projection for Vulkan (y down in NDC so images are upright) with reversed
/// Z: depth 1 at the near plane, 0 at the far plane (the standard matrix with near and far
/// swapped). Depth-precision guard: with a float depth buffer this keeps near/far ratios of
/// 10⁶ free of z-fighting and of SSAO reconstruction banding.
pub fn camera_view_proj(scene: &Scene, width: u32, height: u32) -> Mat4 {
    let c = &scene.camera;
    let view = look_at_mat4(c.eye, c.target, c.up);
    let proj = vulkan::perspective(
        c.fov_y_deg.to_radians(),
        width as f32 / height as f32,
        c.far,
        c.near,
    );
    proj * view
}

/// Pixel coordinates (x right, y down, pixel centres at +0.5) of a world point, or None
/// when it is behind the camera.
pub fn project_to_pixel(scene: &Scene, width: u32, height: u32, p: Vec3) -> Option<(f32, f32)> {
    let clip = camera_view_proj(scene, width, height) * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some((
        (ndc.x * 0.5 + 0.5) * width as f32,
        (ndc.y * 0.5 + 0.5) * height as f32,
    ))
}

/// Half-angle (radians) of the spot light's shadow/RSM frustum: the outer cone plus a
/// margin so PCF taps at the cone's edge stay inside, at most 85°.
pub fn light_frustum_half_angle(outer_deg: f32) -> f32 {
    (outer_deg.to_radians() * 1.05 + 0.02).min(85f32.to_radians())
}

/// Near and far planes of the light's frusta: far just beyond the scene-bounds corner
/// farthest from the light at `position`.
fn light_depth_range(scene: &Scene, position: Vec3) -> (f32, f32) {
    let (lo, hi) = scene.bounds();
    let extent = if lo.is_finite() && hi.is_finite() {
        // Farthest bounds corner from the light.
        let mut far: f32 = 0.0;
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            far = far.max(corner.distance(position));
        }
        far
    } else {
        1.0
    };
    let far = (extent * 1.01).max(1e-6);
    // Depth precision guard: near is a fixed fraction of far (ratio 1e-3), so the float
    // depth buffer resolves the same relative depth at every scene scale.
    let near = far * 1e-3;
    (near, far)
}

/// Axes of a point light's cube faces, in layer order (+X −X +Y −Y +Z −Z; `cube_face`
/// and `cube_face_axis` in shaders/frame.glsl).
pub const CUBE_FACE_AXES: [Vec3; 6] = [
    Vec3::X,
    Vec3::NEG_X,
    Vec3::Y,
    Vec3::NEG_Y,
    Vec3::Z,
    Vec3::NEG_Z,
];

/// The cube face (index into `CUBE_FACE_AXES`) that sees direction `d` from a point
/// light: its major axis, ties to x then y (as `cube_face` in shaders/frame.glsl).
pub fn cube_face(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 {
            0
        } else {
            1
        }
    } else if a.y >= a.z {
        if d.y >= 0.0 {
            2
        } else {
            3
        }
    } else if d.z >= 0.0 {
        4
    } else {
        5
    }
}

/// View-projections of a point light's six cube faces: 90° square frusta along
/// `CUBE_FACE_AXES` from the light's position (up +y for the side faces, +z / −z looking
/// up / down), with the spot light's near/far rule.
pub fn cube_face_view_projs(scene: &Scene, position: Vec3) -> [Mat4; 6] {
    let (near, far) = light_depth_range(scene, position);
    let mut proj = vulkan::perspective(std::f32::consts::FRAC_PI_2, 1.0, near, far);
    // Exactly 90°: 1 / tan(π/4) is 1.0000001 in f32, which would leave the faces' frusta
    // a hair narrower than their cube faces.
    proj.x_axis.x = 1.0;
    proj.y_axis.y = proj.y_axis.y.signum();
    std::array::from_fn(|k| {
        let up = match k {
            2 => Vec3::Z,
            3 => Vec3::NEG_Z,
            _ => Vec3::Y,
        };
        proj * look_to_mat4(position, CUBE_FACE_AXES[k], up)
    })
}

/// The light's view-projection and the world size of one shadow-map texel at distance 1
/// from the light. Spot light: the square frustum enclosing the outer cone; point light:
/// cube face 0 (`cube_face_view_projs` has all six) and 2 / N.
pub fn light_view_proj(scene: &Scene, shadow_size: u32) -> (Mat4, f32) {
    let Some(light) = scene.lights.first() else {
        return (Mat4::IDENTITY, 0.0);
    };
    let (direction, outer_deg) = match &light.kind {
        LightKind::Spot {
            direction,
            outer_deg,
            ..
        } => (direction, outer_deg),
        LightKind::Point => {
            let faces = cube_face_view_projs(scene, light.position);
            return (faces[0], 2.0 / shadow_size as f32);
        }
    };
    let dir = direction.normalize_or(Vec3::NEG_Y);
    // Any up vector not parallel to the axis.
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    // look_to, not look_at(position + dir): far from the origin, position + dir rounds
    // back to position in f32 and the view matrix would be NaN.
    let view = look_to_mat4(light.position, dir, up);
    let half = light_frustum_half_angle(*outer_deg);
    let (near, far) = light_depth_range(scene, light.position);
    let proj = vulkan::perspective(2.0 * half, 1.0, near, far);
    let texel_world = 2.0 * half.tan() / shadow_size as f32;
    (proj * view, texel_world)
}

/// Whether the scene's light renders its shadow map / RSM as `shared::CUBE_FACES` cube
/// faces: a point light, or (with `WideSpot::Cube`) a spot whose outer half-angle is above
/// `shared::WIDE_SPOT_DEG`.
pub fn light_uses_cube(scene: &Scene, s: &Settings) -> bool {
    match scene.lights.first().map(|l| &l.kind) {
        Some(LightKind::Point) => true,
        Some(LightKind::Spot { outer_deg, .. }) => {
            s.wide_spot == WideSpot::Cube && *outer_deg > shared::WIDE_SPOT_DEG as f32
        }
        None => false,
    }
}

/// Shadow map / RSM layers for the scene's light: 1 (spot light, or no light) or
/// `shared::CUBE_FACES` (point light, wide spot: `light_uses_cube`).
pub fn light_layers(scene: &Scene, s: &Settings) -> u32 {
    if light_uses_cube(scene, s) {
        shared::CUBE_FACES
    } else {
        1
    }
}

/// Angle (radians) between the unit vector `u` and the nearest direction of cube face
/// `face`'s frustum (0 when `u` lies in it): the nearest point of the face's four edges'
/// great-circle arcs, in f64.
pub fn cube_face_angle(u: Vec3, face: usize) -> f64 {
    let u = u.as_dvec3().normalize_or(glam::DVec3::NEG_Y);
    let axis = CUBE_FACE_AXES[face].as_dvec3();
    let (e1, e2) = axis.any_orthonormal_pair();
    // Inside the face's frustum: the axis component is the largest (|u.e| ≤ u.axis).
    let along = u.dot(axis);
    if along > 0.0 && u.dot(e1).abs() <= along && u.dot(e2).abs() <= along {
        return 0.0;
    }
    let corners = [
        axis - e1 - e2,
        axis + e1 - e2,
        axis + e1 + e2,
        axis - e1 + e2,
    ]
    .map(|c| c.normalize());
    let angle = |a: glam::DVec3| u.dot(a).clamp(-1.0, 1.0).acos();
    (0..4)
        .map(|i| {
            let (a, b) = (corners[i], corners[(i + 1) % 4]);
            let n = a.cross(b).normalize();
            let p = u - u.dot(n) * n;
            // The arc's nearest point is the projection of u onto its plane when that lies
            // between a and b (and u is not the plane's normal itself).
            if p.length() > 1e-12 && a.cross(p).dot(n) >= 0.0 && p.cross(b).dot(n) >= 0.0 {
                u.dot(n).abs().atan2(p.length())
            } else {
                angle(a).min(angle(b))
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Bit k set: cube face k is rendered (all six for a point light). A wide spot's face is
/// skipped when every direction of its frustum is farther from the spot axis than the
/// outer cone plus a margin: the largest normal offset (2 K t, `direct_light.frag`, as an
/// angle) and 0.5°, so no receiver inside the cone looks its shadow up in a skipped face.
/// Skipped faces are not rendered and hold no flux and no occluder (`Rsm::record`).
pub fn cube_faces_rendered(scene: &Scene, s: &Settings) -> u32 {
    let all = (1u32 << shared::CUBE_FACES) - 1;
    match scene.lights.first().map(|l| &l.kind) {
        Some(LightKind::Spot {
            direction,
            outer_deg,
            ..
        }) if light_uses_cube(scene, s) => {
            let dir = direction.normalize_or(Vec3::NEG_Y);
            let texel = 2.0 / s.shadow_map_size as f64;
            let margin = 2.0 * s.shadow_normal_offset.max(0.0) as f64 * texel + 0.5f64.to_radians();
            let limit = (*outer_deg as f64).to_radians() + margin;
            (0..shared::CUBE_FACES as usize)
                .filter(|&k| cube_face_angle(dir, k) <= limit)
                .fold(0, |m, k| m | (1 << k))
        }
        _ => all,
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

/// The resources the composite shows for the view (what the frame plan keeps alive).
pub fn view_reads(s: &Settings) -> Vec<&'static str> {
    match s.view {
        View::Final => {
            let mut v = vec!["direct", "albedo"];
            if s.ao_used() {
                v.push("ao");
            }
            if s.indirect.enabled {
                v.push("indirect");
            }
            v
        }
        View::Direct => vec!["direct"],
        View::Ao => vec!["ao"],
        View::AoRaw => vec!["ao_raw"],
        View::Normal => vec!["normal"],
        View::Depth | View::Position => vec!["position"],
        View::Albedo => vec!["albedo"],
        View::RsmFlux => vec!["rsm_flux"],
        View::RsmNormal => vec!["rsm_normal"],
        View::RsmPosition => vec!["rsm_position"],
        View::IndirectLowres => vec!["indirect_lowres"],
        View::Indirect | View::FallbackMask => vec!["indirect"],
    }
}

/// Every pass a frame can have, in recording order, with what these settings make of it:
/// run, or skipped with the reason (AO off, indirect off, shadows and indirect off, a view
/// that does not show the pass's outputs). Skipped passes are never recorded; those
/// skipped by the settings are not allocated either. The renderer adds, per frame, the
/// light's cache and empty-frustum decisions (`Renderer::last_plan`).
pub fn frame_plan(s: &Settings) -> Vec<PlannedPass> {
    let pass = |decl, off: Option<&'static str>| PlannedPass {
        decl,
        status: match off.filter(|_| s.prune) {
            Some(why) => PassStatus::Skipped(why),
            None => PassStatus::Run,
        },
    };
    let ind = s.indirect.enabled || !s.prune;
    let mut v = vec![pass(
        if ind {
            passes::rsm::DECL
        } else {
            passes::rsm::SHADOW_ONLY_DECL
        },
        (!s.shadows && !ind).then_some("shadows and indirect light are off"),
    )];
    v.push(pass(passes::gbuffer::DECL, None));
    v.push(pass(passes::direct_light::DECL, None));
    let ao_off = if !s.ssao.enabled {
        Some("SSAO is off")
    } else if s.ao_unused() {
        Some("AO darkens only the ambient term (--ao-on ambient), which is 0")
    } else {
        None
    };
    let ind_off = (!s.indirect.enabled).then_some("indirect light is off");
    v.push(pass(passes::ssao::DECL, ao_off));
    v.push(pass(passes::ssao::BLUR_DECL, ao_off));
    if s.indirect.interpolation && s.indirect.denoise {
        v.push(pass(passes::indirect::GATHER_RAW_DECL, ind_off));
        v.push(pass(passes::indirect::DENOISE_DECL, ind_off));
        v.push(pass(passes::indirect::INTERPOLATE_DECL, ind_off));
        v.push(pass(passes::indirect::FALLBACK_DECL, ind_off));
    } else if s.indirect.interpolation {
        v.push(pass(passes::indirect::GATHER_DECL, ind_off));
        v.push(pass(passes::indirect::INTERPOLATE_DECL, ind_off));
        v.push(pass(passes::indirect::FALLBACK_DECL, ind_off));
    } else {
        v.push(pass(passes::indirect::FULL_GATHER_DECL, ind_off));
    }
    if s.prune {
        prune(&mut v, &view_reads(s), "the view does not show its outputs");
    }
    v.push(pass(passes::composite::DECL, None));
    v
}

/// Why the light pass is skipped when there is nothing for it to do.
const NO_LIGHT: &str = "the scene has no light";
const EMPTY_LIGHT: &str = "the light's frusta contain no geometry";

/// The readback of the final images (not timed).
const READBACK_DECL: PassDecl = PassDecl {
    name: "readback",
    stage: Stage::Transfer,
    reads: &["final_hdr", "final_ldr"],
    writes: &["readback"],
};

/// BOUNCE_CHECK_FINITE's pass over every intermediate buffer (not timed).
const CHECK_DECL: PassDecl = PassDecl {
    name: "check_finite",
    stage: Stage::Compute,
    reads: &[
        "normal",
        "albedo",
        "position",
        "lightpos",
        "depth",
        "direct",
        "shadow_depth",
        "ao_raw",
        "ao",
        "rsm_position",
        "rsm_normal",
        "rsm_flux",
        "indirect_lowres",
        "indirect",
    ],
    writes: &["check_counts"],
};

/// The final images of a frame, read back from the GPU.
pub struct FrameImages {
    pub width: u32,
    pub height: u32,
    /// Linear RGBA, row-major, top row first.
    pub hdr: Vec<f32>,
    /// sRGB-encoded RGBA8.
    pub ldr: Vec<u8>,
}

pub struct Renderer {
    pub settings: Settings,
    scene: GpuScene,
    frame_layout: vk::DescriptorSetLayout,
    frame_pool: vk::DescriptorPool,
    frame_set: vk::DescriptorSet,
    frame_ubo: Buffer,
    shadow: Rsm,
    indirect: Option<Indirect>,
    targets: DeferredTargets,
    gbuffer: GBuffer,
    direct: DirectLight,
    /// None when AO is off (no AO targets are allocated).
    ssao: Option<Ssao>,
    composite: Composite,
    timer: GpuTimer,
    readback_hdr: Buffer,
    readback_ldr: Buffer,
    uniforms: FrameUniforms,
    /// BOUNCE_CHECK_FINITE=1: NaN/Inf counting over every intermediate buffer.
    check: Option<CheckFinite>,
    /// Access history of the named resources (barriers, across frames).
    sync: SyncState,
    /// What the shadow map / RSM hold: None = never written; Some(empty) = cleared;
    /// otherwise the `light_key` they were rendered with.
    light_content: Option<Vec<u8>>,
    /// Whether the deferred targets were ever written (a view that prunes the G-buffer
    /// clears them once so that every sampled image has a defined layout).
    targets_written: bool,
    /// Bumped by `update_geometry`; part of the light key.
    geometry_version: u64,
    has_light: bool,
    last_plan: Vec<PlannedPass>,
    last_culling: Vec<ViewCull>,
    /// The first error of a serialized submission inside `record` (returned by
    /// `render_frame`).
    serialize_error: Option<crate::gpu::VkError>,
}

impl Renderer {
    /// The passes this renderer's settings run, in order (before the per-frame cache and
    /// empty-light decisions; see `last_plan`).
    pub fn passes(&self) -> Vec<PassDecl> {
        frame_plan(&self.settings)
            .into_iter()
            .filter(|p| p.status == PassStatus::Run)
            .map(|p| p.decl)
            .collect()
    }

    /// Every pass of the last recorded frame with its status (run / skipped / cached).
    pub fn last_plan(&self) -> &[PlannedPass] {
        &self.last_plan
    }

    /// Drawn and culled triangles per view of the last recorded frame (camera; the light
    /// or its cube faces when the shadow map / RSM was rendered; a wide spot's faces
    /// outside the cone are named `light face K (outside the cone)`, nothing drawn).
    pub fn last_culling(&self) -> &[ViewCull] {
        &self.last_culling
    }

    /// Shadow map / RSM layers and the layers the light pass renders (bit k: layer k):
    /// (1, 1) for a spot, (6, 0b111111) for a point light, a wide spot's cube faces
    /// without those outside its cone.
    pub fn light_faces(&self) -> (u32, u32) {
        (self.shadow.layers(), self.uniforms.light_kind.z as u32)
    }

    /// Layers the last recorded light pass rendered geometry into (0 when it was cached
    /// or skipped); a wide spot's faces outside the cone are not among them.
    pub fn light_layers_rendered(&self) -> u32 {
        self.shadow.last_rendered()
    }

    pub fn new(ctx: &Context, scene: &Scene, settings: Settings) -> VkResult<Renderer> {
        settings.validate(ctx)?;
        // Before any allocation: sizes whose targets cannot fit in the device's memory.
        crate::memory_estimate::check(scene, &settings, ctx.device_local_heap_bytes())
            .map_err(crate::gpu::VkError::Unsupported)?;
        let gpu_scene = GpuScene::upload(ctx, scene)?;
        let mut owned = Owned {
            scene: Some(gpu_scene),
            ..Owned::default()
        };
        let r = (|| -> VkResult<Renderer> {
            let frame_layout = ctx.create_set_layout(&[DescriptorBinding {
                binding: shared::BINDING_FRAME_UBO,
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                stages: vk::ShaderStageFlags::ALL_GRAPHICS | vk::ShaderStageFlags::COMPUTE,
            }])?;
            owned.frame_layout = Some(frame_layout);
            let frame_pool = ctx.create_descriptor_pool(1)?;
            owned.frame_pool = Some(frame_pool);
            let frame_set = ctx.allocate_set(frame_pool, frame_layout)?;
            let uniforms = frame_uniforms(scene, &settings);
            let frame_ubo = ctx.create_buffer_with_data(
                "frame uniforms",
                bytemuck::bytes_of(&uniforms),
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            )?;
            ctx.write_uniform_buffer(frame_set, shared::BINDING_FRAME_UBO, frame_ubo.buffer);
            owned.buffers.push(frame_ubo);
            let extent = vk::Extent2D {
                width: settings.width,
                height: settings.height,
            };
            let material_layout = owned.scene.as_ref().unwrap().material_layout;
            let layers = light_layers(scene, &settings);
            let with_indirect = settings.indirect.enabled || !settings.prune;
            let shadow = Rsm::new(
                ctx,
                settings.shadow_map_size,
                layers,
                with_indirect,
                frame_layout,
                material_layout,
            )?;
            owned.shadow = Some(shadow);
            let targets = DeferredTargets::new(ctx, extent, settings.albedo)?;
            owned.targets = Some(targets);
            let t = owned.targets.as_ref().unwrap();
            if with_indirect {
                let rsm = owned.shadow.as_ref().unwrap();
                owned.indirect = Some(Indirect::new(
                    ctx,
                    t,
                    rsm,
                    frame_layout,
                    &settings.indirect,
                )?);
            }
            let gbuffer = GBuffer::new(ctx, t, frame_layout, material_layout)?;
            owned.gbuffer = Some(gbuffer);
            let direct = DirectLight::new(ctx, t, owned.shadow.as_ref().unwrap(), frame_layout)?;
            owned.direct = Some(direct);
            if settings.ao_used() || !settings.prune {
                let radius = ssao_radius(scene, &settings);
                let ssao = Ssao::new(ctx, t, frame_layout, &settings.ssao, radius)?;
                owned.ssao = Some(ssao);
            }
            let composite = Composite::new(
                ctx,
                t,
                owned.ssao.as_ref(),
                owned.shadow.as_ref().unwrap(),
                owned.indirect.as_ref(),
                frame_layout,
            )?;
            owned.composite = Some(composite);
            let timer = GpuTimer::new(ctx, 16)?;
            owned.timer = Some(timer);
            let c = owned.composite.as_ref().unwrap();
            let readback_hdr = ctx.create_readback_buffer(&c.hdr, 16)?;
            owned.buffers.push(readback_hdr);
            let readback_ldr = ctx.create_readback_buffer(&c.ldr, 4)?;
            owned.buffers.push(readback_ldr);
            let readback_ldr = owned.buffers.pop().unwrap();
            let readback_hdr = owned.buffers.pop().unwrap();
            let frame_ubo = owned.buffers.pop().unwrap();
            Ok(Renderer {
                settings: settings.clone(),
                scene: owned.scene.take().unwrap(),
                frame_layout: owned.frame_layout.take().unwrap(),
                frame_pool: owned.frame_pool.take().unwrap(),
                frame_set,
                frame_ubo,
                shadow: owned.shadow.take().unwrap(),
                indirect: owned.indirect.take(),
                targets: owned.targets.take().unwrap(),
                gbuffer: owned.gbuffer.take().unwrap(),
                direct: owned.direct.take().unwrap(),
                ssao: owned.ssao.take(),
                composite: owned.composite.take().unwrap(),
                timer: owned.timer.take().unwrap(),
                readback_hdr,
                readback_ldr,
                uniforms,
                check: None,
                sync: SyncState::default(),
                light_content: None,
                targets_written: false,
                geometry_version: 0,
                has_light: !scene.lights.is_empty(),
                last_plan: Vec::new(),
                last_culling: Vec::new(),
                serialize_error: None,
            })
        })();
        if r.is_err() {
            owned.destroy(ctx);
        }
        let mut r = r?;
        if passes::check_finite::enabled_by_env() {
            match CheckFinite::new(ctx, &r.checked_buffers()) {
                Ok(c) => r.check = Some(c),
                Err(e) => {
                    r.destroy(ctx);
                    return Err(e);
                }
            }
        }
        Ok(r)
    }

    /// Every intermediate buffer, with its layout after the frame (for BOUNCE_CHECK_FINITE).
    fn checked_buffers(&self) -> Vec<Checked<'_>> {
        let ro = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        let general = vk::ImageLayout::GENERAL;
        let t = &self.targets;
        let mut v = vec![
            Checked {
                name: "gbuffer normal",
                image: &t.normal,
                layout: ro,
            },
            Checked {
                name: "gbuffer albedo",
                image: &t.albedo,
                layout: ro,
            },
            Checked {
                name: "gbuffer position",
                image: &t.position,
                layout: ro,
            },
            Checked {
                name: "gbuffer light-space position",
                image: &t.lightpos,
                layout: ro,
            },
            Checked {
                name: "gbuffer depth",
                image: &t.depth,
                layout: ro,
            },
            Checked {
                name: "direct light",
                image: &t.direct,
                layout: ro,
            },
            Checked {
                name: "shadow depth",
                image: &self.shadow.depth,
                layout: ro,
            },
        ];
        if let Some(ssao) = &self.ssao {
            v.push(Checked {
                name: "ao raw",
                image: &ssao.ao_raw,
                layout: general,
            });
            v.push(Checked {
                name: "ao",
                image: &ssao.ao,
                layout: general,
            });
        }
        if let Some(r) = &self.shadow.targets {
            v.push(Checked {
                name: "rsm position",
                image: &r.position,
                layout: ro,
            });
            v.push(Checked {
                name: "rsm normal",
                image: &r.normal,
                layout: ro,
            });
            v.push(Checked {
                name: "rsm flux",
                image: &r.flux,
                layout: ro,
            });
        }
        if let Some(i) = &self.indirect {
            v.push(Checked {
                name: "indirect lowres",
                image: &i.lowres,
                layout: general,
            });
            v.push(Checked {
                name: "indirect",
                image: &i.indirect,
                layout: general,
            });
        }
        v
    }

    /// Update camera/light uniforms for a changed scene (same geometry, same light kind:
    /// a spot and a point light have different shadow-map layer counts).
    pub fn update_uniforms(&mut self, scene: &Scene) -> VkResult<()> {
        if light_layers(scene, &self.settings) != self.shadow.layers() {
            return Err(crate::gpu::VkError::Unsupported(
                "the light changed between one shadow map and cube faces (spot and point light, \
                 or a spot's cone across --wide-spot's threshold); create a new renderer"
                    .into(),
            ));
        }
        self.uniforms = frame_uniforms(scene, &self.settings);
        self.has_light = !scene.lights.is_empty();
        self.frame_ubo.write(0, bytemuck::bytes_of(&self.uniforms))
    }

    /// New vertex data for the same topology (an object moved, scaled or deformed): the
    /// vertex buffer is replaced, the uniforms (bounds, light depth range) recomputed, and
    /// the cached shadow map / RSM invalidated.
    pub fn update_geometry(&mut self, ctx: &Context, scene: &Scene) -> VkResult<()> {
        ctx.wait_idle()?;
        self.scene.update_vertices(ctx, scene)?;
        self.geometry_version += 1;
        self.update_uniforms(scene)
    }

    /// Everything the shadow map and RSM depend on besides the (fixed) settings and
    /// materials: the light's uniforms and the geometry version.
    fn light_key(&self) -> Vec<u8> {
        let u = &self.uniforms;
        let mut k = Vec::with_capacity(640);
        k.extend_from_slice(bytemuck::bytes_of(&u.light_view_proj));
        for v in [
            &u.light_pos,
            &u.light_dir,
            &u.light_radiance,
            &u.spot_cos,
            &u.shadow,
            &u.light_kind,
        ] {
            k.extend_from_slice(bytemuck::bytes_of(v));
        }
        k.extend_from_slice(bytemuck::cast_slice(&u.face_view_proj));
        k.extend_from_slice(&self.geometry_version.to_le_bytes());
        k
    }

    /// This frame's plan (settings plus the light's cache and empty-frustum decisions)
    /// and the per-view draw lists (camera; each light layer).
    fn plan_frame(&mut self, key: &[u8]) -> (Vec<PlannedPass>, Vec<bool>, Vec<Vec<bool>>) {
        let mut plan = frame_plan(&self.settings);
        let draws = &self.scene.draws;
        let cull_on = self.settings.cull;
        let (camera, cam_stats) = cull(draws, &self.uniforms.view_proj, cull_on, "camera");
        let mut culling = vec![cam_stats];
        let mut light = Vec::new();
        if plan[0].status == PassStatus::Run {
            if self.settings.cache_light && self.light_content.as_deref() == Some(key) {
                plan[0].status = PassStatus::Cached("light, geometry and RSM settings unchanged");
            } else {
                let layers = self.shadow.layers() as usize;
                let rendered = self.uniforms.light_kind.z as u32;
                let mut drawn = 0;
                for face in 0..layers {
                    let on = rendered & (1 << face) != 0;
                    let name = if layers == 1 {
                        "light".to_string()
                    } else if on {
                        format!("light face {face}")
                    } else {
                        format!("light face {face} (outside the cone)")
                    };
                    let vp = &self.uniforms.face_view_proj[face];
                    let (mut vis, mut st) = cull(draws, vp, cull_on, &name);
                    if !on {
                        // A wide spot's face outside the cone: nothing drawn (Rsm::record
                        // does not render it).
                        vis.iter_mut().for_each(|v| *v = false);
                        st.culled_triangles += st.drawn_triangles;
                        st.drawn_triangles = 0;
                    }
                    drawn += st.drawn_triangles;
                    culling.push(st);
                    light.push(vis);
                }
                if !self.has_light {
                    plan[0].status = PassStatus::Skipped(NO_LIGHT);
                } else if drawn == 0 {
                    plan[0].status = PassStatus::Skipped(EMPTY_LIGHT);
                }
            }
        }
        self.last_culling = culling;
        (plan, camera, light)
    }

    /// Record, submit and wait for one frame; returns the per-pass GPU times.
    /// With `readback`, the final images are copied to host memory as part of the frame.
    pub fn render_frame(&mut self, ctx: &Context, readback: bool) -> VkResult<Vec<PassTiming>> {
        ctx.record_and_submit(|cmd| {
            self.record(cmd, readback);
            match self.serialize_error.take() {
                Some(e) => Err(e),
                None => Ok(()),
            }
        })?;
        if let Some(check) = &self.check {
            check.result()?;
            if readback {
                let bad = self
                    .readback_hdr
                    .read()?
                    .chunks_exact(4)
                    .filter(|b| !f32::from_ne_bytes([b[0], b[1], b[2], b[3]]).is_finite());
                let n = bad.count();
                if n > 0 {
                    return Err(crate::gpu::VkError::NonFinite(format!(
                        "final hdr ({n} values)"
                    )));
                }
            }
        }
        self.timer.results(ctx)
    }

    /// Record one whole frame into `cmd` (for callers that submit themselves, such as the
    /// window, which adds a blit of `display_image()` to the swapchain). After the frame,
    /// `display_image()` is in TRANSFER_SRC_OPTIMAL layout; read the timings with
    /// `timings()` once the submission completed.
    pub fn record(&mut self, cmd: &Cmd, readback: bool) {
        let key = self.light_key();
        let (plan, camera, light) = self.plan_frame(&key);
        let runs = |name: &str| {
            plan.iter()
                .any(|p| p.decl.name == name && p.status == PassStatus::Run)
        };
        let direct_runs = runs(passes::direct_light::DECL.name);
        let Renderer {
            scene,
            frame_set,
            shadow,
            indirect,
            targets,
            gbuffer,
            direct,
            ssao,
            composite,
            timer,
            readback_hdr,
            readback_ldr,
            check,
            sync,
            light_content,
            targets_written,
            uniforms,
            serialize_error,
            settings,
            ..
        } = self;
        let frame_set = *frame_set;
        // --serialize-passes: submit and wait after each timed pass (outside render passes).
        let serialize = settings.serialize_passes;
        let split = |timer: &mut GpuTimer, err: &mut Option<crate::gpu::VkError>| {
            if !serialize || err.is_some() {
                return;
            }
            match cmd.serialize_point() {
                Ok(Some(ms)) => timer.end_segment(ms),
                Ok(None) => {}
                Err(e) => *err = Some(e),
            }
        };
        // The barrier a pass (or a render pass's subpasses) needs, from the declarations.
        let barrier = |decls: &[&PassDecl], sync: &mut SyncState| {
            if let Some(b) = sync.before_all(decls) {
                cmd.memory_barrier(b.src_stage, b.src_access, b.dst_stage, b.dst_access);
            }
        };
        timer.reset(cmd);
        for p in &plan {
            let decl = &p.decl;
            let name = decl.name;
            let run = p.status == PassStatus::Run;
            match name {
                "rsm" | "shadow_map" => {
                    if run {
                        barrier(&[decl], sync);
                        timer.begin(cmd, name);
                        let faces = uniforms.light_kind.z as u32;
                        shadow.record(cmd, scene, frame_set, &light, faces);
                        timer.end(cmd);
                        split(timer, serialize_error);
                        *light_content = Some(key.clone());
                    } else if let PassStatus::Skipped(why) = p.status {
                        // Not recorded, but its targets are sampled: they must hold "no
                        // occluder, no flux" (an empty light) or at least be defined.
                        let empty_light = why == NO_LIGHT || why == EMPTY_LIGHT;
                        let clear = if empty_light {
                            light_content.as_deref() != Some(&[])
                        } else {
                            light_content.is_none()
                        };
                        if clear {
                            barrier(&[decl], sync);
                            let none = vec![vec![false; scene.draws.len()]; 6];
                            shadow.record(cmd, scene, frame_set, &none, u32::MAX);
                            *light_content = Some(Vec::new());
                        }
                    }
                }
                "gbuffer" => {
                    // Subpass 0 of the deferred render pass; direct_light is subpass 1.
                    if !run && *targets_written {
                        continue;
                    }
                    let mut decls = vec![decl];
                    if direct_runs {
                        decls.push(&passes::direct_light::DECL);
                    }
                    barrier(&decls, sync);
                    if run {
                        timer.begin(cmd, name);
                    }
                    targets.begin(cmd);
                    if run {
                        gbuffer.record(cmd, scene, frame_set, &camera);
                        timer.end(cmd);
                    }
                    cmd.next_subpass();
                    if direct_runs {
                        timer.begin(cmd, passes::direct_light::DECL.name);
                        direct.record(cmd, frame_set);
                    }
                    cmd.end_render_pass();
                    if direct_runs {
                        timer.end(cmd);
                    }
                    split(timer, serialize_error);
                    *targets_written = true;
                }
                "composite" => {
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    composite.record(cmd, frame_set);
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
                _ if !run => {}
                "direct_light" => {} // recorded with the G-buffer
                "ssao" | "ssao_blur" => {
                    let Some(ssao) = ssao.as_ref() else { continue };
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    if name == "ssao" {
                        ssao.record(cmd, frame_set);
                    } else {
                        ssao.record_blur(cmd, frame_set);
                    }
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
                _ => {
                    let Some(ind) = indirect.as_ref() else {
                        continue;
                    };
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    match name {
                        "indirect_gather" if !ind.interpolates() => {
                            ind.record_full_gather(cmd, frame_set)
                        }
                        "indirect_gather" => ind.record_gather(cmd, frame_set),
                        "indirect_denoise" => ind.record_denoise(cmd, frame_set),
                        "indirect_interpolate" => ind.record_interpolate(cmd, frame_set),
                        "indirect_fallback" => ind.record_fallback(cmd, frame_set),
                        other => unreachable!("pass {other} has no recorder"),
                    }
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
            }
        }
        if let Some(check) = check.as_ref() {
            barrier(&[&CHECK_DECL], sync);
            check.record(cmd);
        }
        if readback {
            barrier(&[&READBACK_DECL], sync);
            cmd.copy_image_to_buffer(&composite.hdr, readback_hdr);
            cmd.copy_image_to_buffer(&composite.ldr, readback_ldr);
            cmd.memory_barrier(
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
                vk::PipelineStageFlags::HOST,
                vk::AccessFlags::HOST_READ,
            );
        }
        self.last_plan = plan;
    }

    /// Per-pass GPU times of the last completed frame.
    pub fn timings(&self, ctx: &Context) -> VkResult<Vec<PassTiming>> {
        self.timer.results(ctx)
    }

    /// The tone-mapped sRGB image of the last frame (R8G8B8A8_SRGB, TRANSFER_SRC_OPTIMAL).
    pub fn display_image(&self) -> &crate::gpu::Image {
        &self.composite.ldr
    }

    /// Fallback statistics of the last frame (zero without indirect light).
    pub fn fallback_stats(&self) -> VkResult<FallbackStats> {
        match &self.indirect {
            Some(i) => i.fallback_stats(),
            None => Ok(FallbackStats::default()),
        }
    }

    /// Exact-model indirect irradiance (Eq. 2 over every RSM texel) for the last rendered
    /// frame's G-buffer and RSM, as RGBA f32 per pixel (alpha 1 on geometry).
    /// Footprint corner rays the last `exact_indirect` rejected as grazing (0 without
    /// indirect light).
    pub fn footprint_grazing_count(&self) -> VkResult<u32> {
        self.indirect
            .as_ref()
            .map_or(Ok(0), |i| i.footprint_grazing_count())
    }

    pub fn exact_indirect(
        &self,
        ctx: &Context,
        tile: u32,
        progress: impl FnMut(u32, u32),
    ) -> VkResult<Vec<f32>> {
        match &self.indirect {
            Some(i) => i.exact(ctx, self.frame_set, tile, progress),
            None => Err(crate::gpu::VkError::Unsupported(
                "the exact indirect reference needs indirect light enabled".into(),
            )),
        }
    }

    /// The final images of the last frame rendered with `readback = true`.
    pub fn read_images(&self) -> VkResult<FrameImages> {
        let hdr: Vec<f32> = bytemuck::pod_collect_to_vec(self.readback_hdr.read()?);
        let ldr = self.readback_ldr.read()?.to_vec();
        Ok(FrameImages {
            width: self.settings.width,
            height: self.settings.height,
            hdr,
            ldr,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        let _ = ctx.wait_idle();
        if let Some(c) = self.check {
            c.destroy(ctx);
        }
        // One teardown order for a whole renderer and for a half-built one.
        Owned {
            scene: Some(self.scene),
            frame_layout: Some(self.frame_layout),
            frame_pool: Some(self.frame_pool),
            buffers: vec![self.readback_hdr, self.readback_ldr, self.frame_ubo],
            shadow: Some(self.shadow),
            indirect: self.indirect,
            targets: Some(self.targets),
            gbuffer: Some(self.gbuffer),
            direct: Some(self.direct),
            ssao: self.ssao,
            composite: Some(self.composite),
            timer: Some(self.timer),
        }
        .destroy(ctx);
    }
}

/// Partially built renderer parts, for cleanup when construction fails half-way.
#[derive(Default)]
struct Owned {
    scene: Option<GpuScene>,
    frame_layout: Option<vk::DescriptorSetLayout>,
    frame_pool: Option<vk::DescriptorPool>,
    buffers: Vec<Buffer>,
    shadow: Option<Rsm>,
    indirect: Option<Indirect>,
    targets: Option<DeferredTargets>,
    gbuffer: Option<GBuffer>,
    direct: Option<DirectLight>,
    ssao: Option<Ssao>,
    composite: Option<Composite>,
    timer: Option<GpuTimer>,
}

impl Owned {
    fn destroy(self, ctx: &Context) {
        let _ = ctx.wait_idle();
        if let Some(t) = self.timer {
            t.destroy(ctx);
        }
        if let Some(c) = self.composite {
            c.destroy(ctx);
        }
        if let Some(s) = self.ssao {
            s.destroy(ctx);
        }
        if let Some(d) = self.direct {
            d.destroy(ctx);
        }
        if let Some(g) = self.gbuffer {
            g.destroy(ctx);
        }
        if let Some(i) = self.indirect {
            i.destroy(ctx);
        }
        if let Some(t) = self.targets {
            t.destroy(ctx);
        }
        if let Some(s) = self.shadow {
            s.destroy(ctx);
        }
        for b in self.buffers {
            ctx.destroy_buffer(b);
        }
        if let Some(p) = self.frame_pool {
            ctx.destroy_descriptor_pool(p);
        }
        if let Some(l) = self.frame_layout {
            ctx.destroy_set_layout(l);
        }
        if let Some(s) = self.scene {
            s.destroy(ctx);
        }
    }
}
