//! Render settings: what the CLI, the scene files, the bench and the tests configure,
//! with their validation. The lowest layer above the backend (docs/architecture.md): the
//! passes, the frame's resources and the renderer read them; they read nothing above.

pub mod indirect;
pub mod ssao;
pub mod table;
pub mod vocabulary;

use crate::gpu::{Context, VkResult};
use crate::shared;
use ash::vk;
pub use indirect::IndirectSettings;
pub use ssao::SsaoSettings;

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
    pub tonemap: Tonemap,
    pub ssao: SsaoSettings,
    pub indirect: IndirectSettings,
    /// Precision of the G-buffer's albedo target.
    pub albedo: AlbedoFormat,
    /// Which terms the ambient occlusion darkens in the composite.
    pub ao_term: AoTerm,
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
    /// Not a setting: the scene has several lights (set by the renderer from its scene,
    /// `Settings::with_lights`), so the flux pyramid runs for the gather's light selection
    /// even without `--flux-samples`.
    #[serde(skip)]
    pub several_lights: bool,
}

crate::setting_enum! {
    /// Shadow map / RSM layout of a spot light whose outer half-angle exceeds
    /// `shared::WIDE_SPOT_DEG` (`--wide-spot`; narrower spots always use one map).
    pub enum WideSpot {
        /// The point light's six cube faces with the cone falloff; faces wholly outside the
        /// cone are not rendered.
        #[default]
        Cube,
        /// One perspective map enclosing the cone (at most 85° half-angle; the thesis'
        /// configuration).
        Single,
    }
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
    pub(crate) fn mode(self) -> u32 {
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
            tonemap: Tonemap::None,
            ssao: SsaoSettings::default(),
            indirect: IndirectSettings::default(),
            albedo: AlbedoFormat::Srgb,
            ao_term: AoTerm::Ambient,
            view: View::Final,
            cull: true,
            cache_light: true,
            skip_background: true,
            prune: true,
            serialize_passes: false,
            several_lights: false,
        }
    }
}

impl Settings {
    /// These settings for rendering a scene of `lights` lights (`several_lights`).
    pub fn with_lights(mut self, lights: usize) -> Settings {
        self.several_lights = lights > 1;
        self
    }

    /// The flux pyramid and its draw run: for `--flux-samples`, and for the light
    /// selection of a scene with several lights (its per-light flux totals).
    pub fn flux_pyramid_runs(&self) -> bool {
        self.indirect.flux_samples > 0 || self.several_lights
    }

    /// These settings with every technique beyond the thesis off: the thesis' model and
    /// algorithm (no pixel-light visibility, the fixed pattern, no denoise, the distance
    /// test, the full-gather fallback, the 2D SSAO blur at full resolution, UNORM albedo,
    /// AO on every term, one map for every spot): the renderer before the techniques beyond
    /// the thesis (the bench's `techniques-off` row, with its own base settings).
    pub fn without_techniques(self) -> Settings {
        Settings {
            indirect: self.indirect.clone().without_techniques(),
            ssao: ssao::SsaoSettings {
                blur_kernel: ssao::BlurKernel::TwoD,
                resolution: ssao::AoResolution::Full,
                ..self.ssao.clone()
            },
            albedo: AlbedoFormat::Unorm,
            ao_term: AoTerm::All,
            wide_spot: WideSpot::Single,
            ..self
        }
    }

    /// The final image does not use the AO: it darkens only the ambient term
    /// (`--ao-on ambient`) and there is none. SSAO is then skipped and not allocated.
    pub fn ao_unused(&self) -> bool {
        self.ao_term == AoTerm::Ambient && self.ambient == 0.0 && self.view == View::Final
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
        if self.indirect.flux_samples > 0 && self.shadow_map_size > shared::FLUX_MAX_RSM_SIZE {
            return Err(crate::gpu::VkError::Unsupported(format!(
                "--flux-samples with a {}² RSM: flux sampling supports RSMs up to {}² (its \
                 texel list packs 12-bit coordinates)",
                self.shadow_map_size,
                shared::FLUX_MAX_RSM_SIZE
            )));
        }
        if self.indirect.temporal_reservoirs()
            && self.shadow_map_size > shared::RESERVOIR_MAX_RSM_SIZE
        {
            return Err(crate::gpu::VkError::Unsupported(format!(
                "--reservoir-history with a {}² RSM: the kept reservoirs support RSMs up to {}² \
                 (a kept sample packs 13-bit texel coordinates)",
                self.shadow_map_size,
                shared::RESERVOIR_MAX_RSM_SIZE
            )));
        }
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

crate::setting_enum! {
    /// Which terms SSAO darkens (`--ao-on`). The thesis multiplies the whole indirect term by
    /// AO: final = direct + albedo · (E/π + ambient) · AO. Once the pixel lights have
    /// visibility (`--visibility rsm`), their occlusion is already in E, and AO on it counts
    /// the same occlusion twice.
    pub enum AoTerm {
        /// AO on the indirect and the ambient term (the thesis).
        #[default]
        All,
        /// AO on the ambient term only: final = direct + albedo · (E/π + ambient · AO).
        Ambient,
    }
}

crate::setting_enum! {
    /// The albedo target's precision (`--albedo`). Albedo is linear reflectance; 8-bit UNORM
    /// (the thesis-era default) quantizes it in linear steps of 1/255, so dark channels
    /// (ρ ≈ 0.02–0.05, the saturated walls' minor channels) are off by up to 1/510 absolute,
    /// 1–25 % relative, and every one of them rounds the same way per material. sRGB stores
    /// perceptual steps (≈ 0.0003 at ρ = 0.02); 16-bit float is exact to 2⁻¹¹ relative.
    pub enum AlbedoFormat {
        /// R8G8B8A8_UNORM: linear 8-bit.
        #[default]
        Unorm,
        /// R8G8B8A8_SRGB: 8-bit with the sRGB curve (encoded by the attachment write, decoded
        /// by every read).
        Srgb,
        /// R16G16B16A16_SFLOAT.
        F16,
    }
}

impl AlbedoFormat {
    pub fn format(self) -> vk::Format {
        match self {
            AlbedoFormat::Unorm => vk::Format::R8G8B8A8_UNORM,
            AlbedoFormat::Srgb => vk::Format::R8G8B8A8_SRGB,
            AlbedoFormat::F16 => vk::Format::R16G16B16A16_SFLOAT,
        }
    }
}

/// Tone mapping of the display (PNG) image, after exposure; the HDR (EXR) image stays
/// linear. The numbers are `FrameUniforms.modes.y` (shaders/composite.frag).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Tonemap {
    /// Linear: clamp to [0, 1] (for measurement).
    #[default]
    None,
    /// x / (1 + x) per channel.
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
}

impl Tonemap {
    /// The shader's mode number.
    pub fn mode(self) -> u32 {
        match self {
            Tonemap::None => 0,
            Tonemap::Reinhard => 1,
            Tonemap::Aces => 2,
        }
    }

    /// The curve on one linear channel (host copy of shaders/composite.frag's, for
    /// tests and CPU previews); the result is clamped to [0, 1].
    pub fn apply(self, x: f32) -> f32 {
        let x = x.max(0.0);
        let y = match self {
            Tonemap::None => x,
            Tonemap::Reinhard => x / (1.0 + x),
            Tonemap::Aces => (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14),
        };
        y.clamp(0.0, 1.0)
    }
}

impl std::str::FromStr for Tonemap {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(Tonemap::None),
            "reinhard" => Ok(Tonemap::Reinhard),
            "aces" => Ok(Tonemap::Aces),
            _ => Err(format!(
                "unknown tone mapping \"{s}\" (supported: \"none\", \"reinhard\", \"aces\")"
            )),
        }
    }
}
