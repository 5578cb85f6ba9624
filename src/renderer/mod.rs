//! The frame: an ordered list of passes (see `passes`), each recorded between a named
//! GPU timestamp pair, plus readback of the final images. The settings
//! (`renderer/settings.rs`), the camera and light geometry (`light.rs`), the uniform block
//! (`uniforms.rs`) and the frame plan's policy (`plan.rs`) live beside it.

mod light;
pub mod memory_estimate;
mod plan;
mod record;
mod screen;
pub mod targets;
mod uniforms;

pub use crate::frame as frame_plan;
pub use crate::frame::{culling, gpu_scene};
pub use crate::settings::{Settings, View, WideSpot};
pub use light::*;
pub use plan::*;
pub use uniforms::*;

use crate::frame::culling::{cull, ViewCull};
use crate::frame::gpu_scene::GpuScene;
use crate::frame::{prune, PassId, PassStatus, PlannedPass, Res, SyncState};
use crate::gpu::{Access, Bind, Buffer, Chain, Cmd, Context, DescriptorBinding, GpuTimer};
use crate::gpu::{FrameTarget, Objects, PassTiming, VkResult, WaitedFrames, FRAMES_IN_FLIGHT};
use crate::passes::check_finite::{CheckFinite, Checked};
use crate::passes::composite::Composite;
use crate::passes::deferred::DeferredPass;
use crate::passes::direct_light::DirectLight;
use crate::passes::flux_sampling::FluxSampling;
use crate::passes::gbuffer::GBuffer;
use crate::passes::gradient::Gradient;
use crate::passes::indirect::{FallbackStats, Indirect};
use crate::passes::rsm::Rsm;
use crate::passes::ssao::Ssao;
use crate::passes::temporal::Temporal;
use crate::passes::{self, PassDecl};
use crate::scene::{Light, LightKind, Scene};
use crate::shared;
use ash::vk;
use glam::camera::rh::proj::vulkan;
use glam::camera::rh::view::{look_at_mat4, look_to_mat4};
use glam::{Mat4, Vec3, Vec4};
use screen::Screen;

/// Why the light pass is skipped when there is nothing for it to do.
const NO_LIGHT: &str = "the scene has no light, or its light has zero intensity or irradiance";

/// Whether the scene's light sends any light: it exists and its intensity (irradiance)
/// times its colour is not zero. A zero light's shadow map and RSM are not rendered.
fn shines(scene: &Scene) -> bool {
    scene.lights.iter().any(light_shines)
}

/// Whether one light gives any light (its intensity or irradiance and its colour are
/// above 0); one that does not renders no shadow map or RSM layer.
pub fn light_shines(l: &Light) -> bool {
    l.intensity > 0.0 && l.color.max_element() > 0.0
}
const EMPTY_LIGHT: &str = "the light's frusta contain no geometry";

pub use crate::passes::READBACK_DECL;

/// What the window draws over the display image (its egui overlay), as the frame's `ui`
/// pass: after the composite, with the barrier its declaration (`passes::UI_DECL`) gets
/// from the frame plan, between timestamps like every pass. Screenshots and the blit to
/// the window read the image after it.
pub trait Overlay {
    /// Before recording (outside the command buffer): framebuffers for `target`.
    fn prepare(&mut self, ctx: &Context, target: &crate::gpu::Image) -> VkResult<()>;
    /// Record the overlay over `target` (TRANSFER_SRC_OPTIMAL before and after).
    fn record(&mut self, cmd: &crate::gpu::Cmd, target: &crate::gpu::Image) -> VkResult<()>;
}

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
    /// Per frame in flight (`gpu::FRAMES_IN_FLIGHT`): the uniform buffer, its set and
    /// the timestamp queries, so that a frame can be recorded while the last one runs.
    slots: Vec<FrameSlot>,
    /// The slot of the last recorded frame.
    slot: usize,
    /// Set 0 of every pass (the frame uniforms).
    frame_layout: vk::DescriptorSetLayout,
    shadow: Rsm,
    /// The size-dependent targets and passes (rebuilt by `resize`).
    screen: Screen,
    /// The light's targets (shadow depth, RSM): they outlive a resize, and the screen's
    /// targets share them. (After the passes that view them, so it drops last.)
    light_targets: targets::Targets,
    /// Whether the flux pass has drawn from the RSM's current content.
    flux_drawn: bool,
    /// Frames recorded with accumulation (the pattern's per-frame rotation, the history
    /// parity) and the camera they were seen from.
    temporal_frame: u64,
    prev_camera: Option<PrevCamera>,
    /// The previous frame's `light_key` (the temporal gradient runs when it changed).
    prev_light_key: Option<Vec<u8>>,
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
    /// Each light's layers (`light_layer_shape`), fixed for the renderer's targets.
    light_shape: Vec<u32>,
    last_plan: Vec<PlannedPass>,
    last_culling: Vec<ViewCull>,
    /// The first error of a serialized submission inside `record` (returned by
    /// `render_frame`).
    serialize_error: Option<crate::gpu::VkError>,
    /// The frame set's layout and pool.
    _objects: Objects,
}

/// What one frame in flight owns.
struct FrameSlot {
    ubo: Buffer,
    set: vk::DescriptorSet,
    timer: GpuTimer,
    /// A frame was submitted in this slot and its timings not yet taken (`frame`).
    pending: bool,
}

/// What `Renderer::frame` submitted.
#[derive(Debug)]
pub struct FrameSubmitted {
    /// The frame slot it went into.
    pub slot: usize,
    /// The per-pass times of the frame this slot held before (it completed before this
    /// one was recorded), if its times were not taken yet.
    pub completed: Option<Vec<PassTiming>>,
}

/// The camera of the previous frame with accumulation, as the history saw it
/// (`FrameUniforms::prev_*`).
#[derive(Clone, Copy)]
struct PrevCamera {
    view_proj: Mat4,
    inv_view_proj: Mat4,
    pos: glam::Vec4,
}

impl PrevCamera {
    /// The camera of the frame `u` describes.
    fn of(u: &FrameUniforms) -> PrevCamera {
        PrevCamera {
            view_proj: u.view_proj,
            inv_view_proj: u.inv_view_proj,
            pos: u.camera_pos,
        }
    }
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
    /// Several lights: all lights' layers, and every light's rendered faces at its first
    /// layer.
    pub fn light_faces(&self) -> (u32, u64) {
        (self.shadow.layers(), self.uniforms.layers_rendered())
    }

    /// Layers the last recorded light pass rendered geometry into (0 when it was cached
    /// or skipped); a wide spot's faces outside the cone are not among them.
    pub fn light_layers_rendered(&self) -> u64 {
        // The RSM keeps the layers of the last frame that recorded it.
        let ran = self
            .last_plan
            .iter()
            .any(|p| p.decl.id == PassId::Light && p.status == PassStatus::Run);
        if ran {
            self.shadow.last_rendered()
        } else {
            0
        }
    }

    pub fn new(ctx: &Context, scene: &Scene, settings: Settings) -> VkResult<Renderer> {
        let settings = settings.with_lights(scene.lights.len());
        settings.validate(ctx)?;
        // Before any allocation: sizes whose targets cannot fit in the device's memory.
        crate::renderer::memory_estimate::check(scene, &settings, ctx.device_local_heap_bytes())
            .map_err(crate::gpu::VkError::Unsupported)?;
        let gpu_scene = GpuScene::upload(ctx, scene)?;
        // Every part is owned by a local until the renderer is assembled: a failure
        // half-way drops (retires) what was made.
        let mut objects = ctx.objects();
        let frame_layout = objects.keep(ctx.create_set_layout(&[DescriptorBinding {
            binding: shared::BINDING_FRAME_UBO,
            ty: vk::DescriptorType::UNIFORM_BUFFER,
            stages: vk::ShaderStageFlags::ALL_GRAPHICS | vk::ShaderStageFlags::COMPUTE,
        }])?);
        let frame_pool = objects.keep(ctx.create_descriptor_pool(FRAMES_IN_FLIGHT as u32)?);
        let uniforms = frame_uniforms(scene, &settings);
        let mut slots = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            let set = ctx.allocate_set(frame_pool, frame_layout)?;
            let ubo = ctx.create_buffer_with_data(
                "frame uniforms",
                bytemuck::bytes_of(&uniforms),
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            )?;
            let bind = [(shared::BINDING_FRAME_UBO, Bind::Uniform(&ubo))];
            ctx.write_set("frame", frame_layout, set, &bind)?;
            let timer = GpuTimer::new(ctx, 16)?;
            slots.push(FrameSlot {
                ubo,
                set,
                timer,
                pending: false,
            });
        }
        // Every pass's pipeline layout takes set 0 from this layout (any slot's set fits).
        let material_layout = gpu_scene.material_layout;
        let layers = light_layers(scene, &settings);
        let light_targets = targets::Targets::light(ctx, &settings, layers)?;
        let shadow = Rsm::new(ctx, &light_targets, frame_layout, material_layout)?;
        let screen = Screen::new(
            ctx,
            scene,
            &settings,
            &light_targets,
            frame_layout,
            material_layout,
        )?;
        let mut r = Renderer {
            settings: settings.clone(),
            scene: gpu_scene,
            slots,
            slot: 0,
            frame_layout,
            shadow,
            screen,
            light_targets,
            flux_drawn: false,
            temporal_frame: 0,
            prev_camera: None,
            prev_light_key: None,
            uniforms,
            check: None,
            sync: SyncState::default(),
            light_content: None,
            targets_written: false,
            geometry_version: 0,
            has_light: shines(scene),
            light_shape: light_layer_shape(scene, &settings),
            last_plan: Vec::new(),
            last_culling: Vec::new(),
            serialize_error: None,
            _objects: objects,
        };
        if passes::check_finite::enabled_by_env() {
            r.check = Some(CheckFinite::new(ctx, &r.checked_buffers())?);
        }
        Ok(r)
    }

    /// A new render size: only the size-dependent targets and passes are rebuilt
    /// (`Screen`); the scene upload, the shadow map / RSM with its cached content and the
    /// frame slots stay, and the compute pipelines come from the context's memo. The
    /// frames that used the old targets must have completed (the window waits for its
    /// frames in flight first). The new targets are made before the old ones are retired,
    /// so both are alive for a moment.
    pub fn resize(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        width: u32,
        height: u32,
    ) -> VkResult<()> {
        let mut settings = self.settings.clone();
        settings.width = width;
        settings.height = height;
        settings.validate(ctx)?;
        crate::renderer::memory_estimate::check(scene, &settings, ctx.device_local_heap_bytes())
            .map_err(crate::gpu::VkError::Unsupported)?;
        let material_layout = self.scene.material_layout;
        let screen = Screen::new(
            ctx,
            scene,
            &settings,
            &self.light_targets,
            self.frame_layout,
            material_layout,
        )?;
        // The finite check reads the old targets: it goes first.
        self.check = None;
        self.screen = screen;
        self.settings = settings;
        self.update_uniforms(scene)?;
        // New targets: never written, no history, no flux drawn from the RSM yet.
        self.targets_written = false;
        self.prev_camera = None;
        self.prev_light_key = None;
        self.temporal_frame = 0;
        self.flux_drawn = false;
        if passes::check_finite::enabled_by_env() {
            self.check = Some(CheckFinite::new(ctx, &self.checked_buffers())?);
        }
        Ok(())
    }

    /// Every intermediate buffer that exists, with its name in the check's error and its
    /// layout after the frame (for BOUNCE_CHECK_FINITE; the check's declaration reads them).
    fn checked_buffers(&self) -> Vec<Checked<'_>> {
        let ro = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        let general = vk::ImageLayout::GENERAL;
        let t = |res| (res, self.screen.targets.image(res));
        let table = [
            ("gbuffer normal", t(Res::Normal), ro),
            ("gbuffer albedo", t(Res::Albedo), ro),
            ("gbuffer position", t(Res::Position), ro),
            ("gbuffer light-space position", t(Res::Lightpos), ro),
            ("gbuffer depth", t(Res::Depth), ro),
            ("direct light", t(Res::Direct), ro),
            ("shadow depth", t(Res::ShadowDepth), ro),
            ("ao raw", t(Res::AoRaw), general),
            ("ao", t(Res::Ao), general),
            ("rsm position", t(Res::RsmPosition), ro),
            ("rsm normal", t(Res::RsmNormal), ro),
            ("rsm flux", t(Res::RsmFlux), ro),
            ("indirect lowres", t(Res::IndirectLowres), general),
            ("indirect lowres raw", t(Res::IndirectLowresRaw), general),
            ("indirect", t(Res::Indirect), general),
        ];
        let mut v: Vec<Checked> = table
            .into_iter()
            .filter_map(|(name, (res, image), layout)| {
                Some(Checked {
                    name,
                    res,
                    image: image?,
                    layout,
                })
            })
            .collect();
        // The resources of several images: the temporal history and gradient. (The
        // history's geometry holds integers, never NaN: it is not checked.)
        let names = passes::temporal::HISTORY.map(|(n, _)| n);
        let names = &names[..passes::temporal::GEOMETRY];
        let several = [
            (Res::TemporalHistory, names),
            (
                Res::TemporalGradient,
                &passes::gradient::IMAGES.map(|(n, _)| n)[..],
            ),
        ];
        for (res, names) in several {
            for (image, &name) in self.screen.targets.get_all(res).into_iter().zip(names) {
                v.push(Checked {
                    name,
                    res,
                    image,
                    layout: general,
                });
            }
        }
        v
    }

    /// Update camera/light uniforms for a changed scene (same geometry, same light kind:
    /// a spot and a point light have different shadow-map layer counts).
    pub fn update_uniforms(&mut self, scene: &Scene) -> VkResult<()> {
        if light_layer_shape(scene, &self.settings) != self.light_shape {
            return Err(crate::gpu::VkError::Unsupported(
                "the lights changed their number, or one changed between one shadow map and cube \
                 faces (spot and point light, or a spot's cone across --wide-spot's threshold); \
                 create a new renderer"
                    .into(),
            ));
        }
        self.uniforms = frame_uniforms(scene, &self.settings);
        self.has_light = shines(scene);
        // Written into the next frame's slot when it is recorded.
        Ok(())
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

    /// One frame into `target`: the one frame loop of the window (`gpu::WindowFrame`) and
    /// of headless rendering (`gpu::FrameRing`, `gpu::WaitedFrames`). Waits until the
    /// target's next slot is free, takes the timings of the frame that slot held, records
    /// this frame into the slot and submits it. `None`: the target made no frame now (a
    /// window out of date or minimised).
    pub fn frame(
        &mut self,
        ctx: &Context,
        target: &mut dyn FrameTarget,
        readback: bool,
    ) -> VkResult<Option<FrameSubmitted>> {
        self.frame_with(ctx, target, readback, None)
    }

    /// `frame` with the window's overlay drawn over the display image (the `ui` pass).
    pub fn frame_with(
        &mut self,
        ctx: &Context,
        target: &mut dyn FrameTarget,
        readback: bool,
        mut overlay: Option<&mut dyn Overlay>,
    ) -> VkResult<Option<FrameSubmitted>> {
        let Some(slot) = target.begin_frame(ctx)? else {
            return Ok(None);
        };
        let slot = slot % FRAMES_IN_FLIGHT;
        let completed = if std::mem::take(&mut self.slots[slot].pending) {
            Some(self.slot_timings(ctx, slot)?)
        } else {
            None
        };
        if let (Some(o), Ok(ldr)) = (overlay.as_deref_mut(), self.display_image()) {
            o.prepare(ctx, ldr)?;
        }
        target.end_frame(ctx, &mut |cmd| {
            // Reborrowed for this call only, with the trait object's lifetime shortened to
            // the reborrow's: `as_deref_mut` keeps the outer one, which escapes the closure.
            #[allow(clippy::option_as_ref_deref)]
            let o = overlay.as_mut().map(|o| -> &mut dyn Overlay { &mut **o });
            self.record_with(cmd, readback, slot, o);
            match self.serialize_error.take() {
                Some(e) => Err(e),
                None => Ok(()),
            }
        })?;
        self.slots[slot].pending = true;
        Ok(Some(FrameSubmitted { slot, completed }))
    }

    /// Each frame must be submitted through `render_frame` and waited for: with
    /// --serialize-passes (submissions inside a frame) or BOUNCE_CHECK_FINITE (each
    /// frame's counters are read).
    pub fn waits_each_frame(&self) -> bool {
        self.settings.serialize_passes || self.check.is_some()
    }

    /// Once the target's frames completed (`FrameRing::wait_all`): the timings of the
    /// frames `frame` has not returned yet, oldest first.
    pub fn remaining_timings(&mut self, ctx: &Context) -> VkResult<Vec<Vec<PassTiming>>> {
        let mut out = Vec::new();
        for k in 1..=FRAMES_IN_FLIGHT {
            let slot = (self.slot + k) % FRAMES_IN_FLIGHT;
            if std::mem::take(&mut self.slots[slot].pending) {
                out.push(self.slot_timings(ctx, slot)?);
            }
        }
        Ok(out)
    }

    /// Record, submit and wait for one frame (`WaitedFrames`); returns the per-pass GPU
    /// times. With `readback`, the final images are copied to host memory as part of the
    /// frame.
    pub fn render_frame(&mut self, ctx: &Context, readback: bool) -> VkResult<Vec<PassTiming>> {
        let mut waited = WaitedFrames::after(self.slot);
        let slot = match self.frame(ctx, &mut waited, readback)? {
            Some(f) => f.slot,
            None => unreachable!("a waited frame is always made"),
        };
        self.slots[slot].pending = false;
        self.check_frame(readback)?;
        self.slot_timings(ctx, slot)
    }

    /// BOUNCE_CHECK_FINITE: the counters of the last completed frame, and its read-back
    /// final image.
    pub fn check_frame(&self, readback: bool) -> VkResult<()> {
        if let Some(check) = &self.check {
            check.result()?;
            if readback {
                let (hdr, _) = self.screen.readbacks()?;
                let bad = hdr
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
        Ok(())
    }

    /// Per-pass GPU times of the last recorded frame (once it completed).
    pub fn timings(&self, ctx: &Context) -> VkResult<Vec<PassTiming>> {
        self.slot_timings(ctx, self.slot)
    }

    /// Per-pass GPU times of the frame last recorded into `slot` (once it completed).
    pub fn slot_timings(&self, ctx: &Context, slot: usize) -> VkResult<Vec<PassTiming>> {
        self.slots[slot % FRAMES_IN_FLIGHT].timer.results(ctx)
    }

    /// The tone-mapped sRGB image of the last frame (R8G8B8A8_SRGB, TRANSFER_SRC_OPTIMAL).
    /// (The composite always runs, so its outputs exist: `Screen::new` fails otherwise.)
    pub fn display_image(&self) -> VkResult<&crate::gpu::Image> {
        self.screen.targets.get(Res::FinalLdr)
    }

    /// Fallback statistics of the last frame (zero without indirect light).
    pub fn fallback_stats(&self) -> VkResult<FallbackStats> {
        match &self.screen.indirect {
            Some(i) => i.fallback_stats(),
            None => Ok(FallbackStats::default()),
        }
    }

    /// Exact-model indirect irradiance (Eq. 2 over every RSM texel) for the last rendered
    /// frame's G-buffer and RSM, as RGBA f32 per pixel (alpha 1 on geometry).
    /// Footprint corner rays the last `exact_indirect` rejected as grazing (0 without
    /// indirect light).
    pub fn footprint_grazing_count(&self) -> VkResult<u32> {
        self.screen
            .indirect
            .as_ref()
            .map_or(Ok(0), |i| i.footprint_grazing_count())
    }

    pub fn exact_indirect(
        &mut self,
        ctx: &Context,
        tile: u32,
        progress: impl FnMut(u32, u32),
    ) -> VkResult<Vec<f32>> {
        match &self.screen.indirect {
            Some(i) => {
                // The uniforms as they are now, into the last frame's slot (completed).
                let slot = &mut self.slots[self.slot];
                slot.ubo.write(0, bytemuck::bytes_of(&self.uniforms))?;
                let before = self.sync.before(&passes::indirect::EXACT_DECL);
                let image = self.screen.targets.get(Res::Indirect)?;
                i.exact(ctx, image, slot.set, before, tile, progress)
            }
            None => Err(crate::gpu::VkError::Unsupported(
                "the exact indirect reference needs indirect light enabled".into(),
            )),
        }
    }

    /// The final images of the last frame rendered with `readback = true`.
    pub fn read_images(&self) -> VkResult<FrameImages> {
        let (hdr, ldr) = self.screen.readbacks()?;
        let hdr: Vec<f32> = bytemuck::pod_collect_to_vec(hdr.read()?);
        let ldr = ldr.read()?.to_vec();
        Ok(FrameImages {
            width: self.settings.width,
            height: self.settings.height,
            hdr,
            ldr,
        })
    }
}
