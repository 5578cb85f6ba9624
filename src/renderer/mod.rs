//! The frame: an ordered list of passes (see `passes`), each recorded between a named
//! GPU timestamp pair, plus readback of the final images. The settings
//! (`renderer/settings.rs`), the camera and light geometry (`light.rs`), the uniform block
//! (`uniforms.rs`) and the frame plan's policy (`plan.rs`) live beside it.

mod light;
pub mod memory_estimate;
mod plan;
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
use crate::passes::indirect::{FallbackStats, Indirect};
use crate::passes::rsm::Rsm;
use crate::passes::ssao::Ssao;
use crate::passes::temporal::Temporal;
use crate::passes::{self, PassDecl};
use crate::scene::{LightKind, Scene};
use crate::shared;
use ash::vk;
use glam::camera::rh::proj::vulkan;
use glam::camera::rh::view::{look_at_mat4, look_to_mat4};
use glam::{Mat4, Vec3, Vec4};

/// Why the light pass is skipped when there is nothing for it to do.
const NO_LIGHT: &str = "the scene has no light";
const EMPTY_LIGHT: &str = "the light's frusta contain no geometry";

pub use crate::passes::READBACK_DECL;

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
    prev_view_proj: Option<Mat4>,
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
    /// The frame set's layout and pool.
    _objects: Objects,
}

/// The size-dependent part of a renderer: the camera's targets and every pass that reads
/// or writes them (a resize rebuilds these only; the scene upload, the shadow map / RSM
/// and its cached content, the frame slots and the memoized compute pipelines stay).
struct Screen {
    targets: targets::Targets,
    deferred: DeferredPass,
    gbuffer: GBuffer,
    direct: DirectLight,
    /// None when AO is off (no AO targets are allocated).
    ssao: Option<Ssao>,
    indirect: Option<Indirect>,
    /// `--accumulate`: the indirect light's history (None when off).
    temporal: Option<Temporal>,
    /// `--flux-samples`: the flux pyramid and draw (None when off).
    flux: Option<FluxSampling>,
    composite: Composite,
}

impl Screen {
    fn new(
        ctx: &Context,
        scene: &Scene,
        settings: &Settings,
        light: &targets::Targets,
        frame_layout: vk::DescriptorSetLayout,
        material_layout: vk::DescriptorSetLayout,
    ) -> VkResult<Screen> {
        // The screen targets the settings' passes write, and the light's; then the
        // passes, which bind them.
        let mut targets = targets::Targets::new(ctx, settings)?;
        targets.share(light);
        let t = &targets;
        let deferred = DeferredPass::new(ctx, t)?;
        // Indirect light exists when its targets do.
        let with_indirect = t.image(Res::Indirect).is_some();
        let (mut indirect, mut temporal, mut flux) = (None, None, None);
        if with_indirect {
            let ind = Indirect::new(ctx, t, frame_layout, &settings.indirect)?;
            if settings.indirect.accumulate > 0 {
                temporal = Some(Temporal::new(ctx, t, frame_layout)?);
            }
            if settings.indirect.flux_samples > 0 {
                flux = Some(FluxSampling::new(ctx, t, &ind.flux_vpls, frame_layout)?);
            }
            indirect = Some(ind);
        }
        let gbuffer = GBuffer::new(ctx, deferred.render_pass, frame_layout, material_layout)?;
        let direct = DirectLight::new(ctx, t, deferred.render_pass, frame_layout)?;
        // SSAO exists when its targets do (the passes these settings run write them).
        let ssao = if t.image(Res::Ao).is_some() {
            let radius = ssao_radius(scene, settings);
            Some(Ssao::new(ctx, t, frame_layout, &settings.ssao, radius)?)
        } else {
            None
        };
        let composite = Composite::new(ctx, t, frame_layout)?;
        Ok(Screen {
            targets,
            deferred,
            gbuffer,
            direct,
            ssao,
            indirect,
            temporal,
            flux,
            composite,
        })
    }

    /// The host copies of the final HDR and LDR images.
    fn readbacks(&self) -> VkResult<(&Buffer, &Buffer)> {
        match self.targets.buffers(Res::Readback)[..] {
            [hdr, ldr] => Ok((hdr, ldr)),
            _ => Err(crate::gpu::VkError::Interface(
                "the final images' readbacks are not allocated".into(),
            )),
        }
    }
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
        (self.shadow.layers(), self.uniforms.light_layers.y)
    }

    /// Layers the last recorded light pass rendered geometry into (0 when it was cached
    /// or skipped); a wide spot's faces outside the cone are not among them.
    pub fn light_layers_rendered(&self) -> u32 {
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
            prev_view_proj: None,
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
        self.prev_view_proj = None;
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
            ("indirect", t(Res::Indirect), general),
        ];
        table
            .into_iter()
            .filter_map(|(name, (res, image), layout)| {
                Some(Checked {
                    name,
                    res,
                    image: image?,
                    layout,
                })
            })
            .collect()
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

    /// Everything the shadow map and RSM depend on besides the (fixed) settings and
    /// materials: the light's uniforms and the geometry version.
    fn light_key(&self) -> Vec<u8> {
        let u = &self.uniforms;
        let mut k = Vec::with_capacity(640);
        k.extend_from_slice(bytemuck::bytes_of(&u.light_view_proj));
        for v in [&u.light_pos, &u.light_dir, &u.light_radiance, &u.spot_cos] {
            k.extend_from_slice(bytemuck::bytes_of(v));
        }
        // The light's kind, its layers and faces, and the map's size.
        for v in [u.modes.z, u.light_layers.x, u.light_layers.y, u.counts.x] {
            k.extend_from_slice(&v.to_le_bytes());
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
                let rendered = self.uniforms.light_layers.y;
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
        // --flux-samples: the drawn texels depend only on the RSM (and, with --accumulate, on
        // the frame index): a cached RSM keeps the last draw.
        let rsm_cached = matches!(plan[0].status, PassStatus::Cached(_));
        if rsm_cached && self.flux_drawn && self.settings.indirect.accumulate == 0 {
            for p in plan.iter_mut() {
                if p.decl.id == PassId::FluxSampling && p.status == PassStatus::Run {
                    p.status = PassStatus::Cached("the RSM is cached, so its flux draw is too");
                }
            }
        }
        self.last_culling = culling;
        (plan, camera, light)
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
        let Some(slot) = target.begin_frame(ctx)? else {
            return Ok(None);
        };
        let slot = slot % FRAMES_IN_FLIGHT;
        let completed = if std::mem::take(&mut self.slots[slot].pending) {
            Some(self.slot_timings(ctx, slot)?)
        } else {
            None
        };
        target.end_frame(ctx, &mut |cmd| {
            self.record(cmd, readback, slot);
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

    /// Record one whole frame into `cmd` (for callers that submit themselves, such as the
    /// window, which adds a blit of `display_image()` to the swapchain). After the frame,
    /// `display_image()` is in TRANSFER_SRC_OPTIMAL layout; read the timings with
    /// `timings()` once the submission completed.
    ///
    /// `slot` (mod `FRAMES_IN_FLIGHT`) picks the uniform buffer and timestamp queries:
    /// the frame last recorded into that slot must have completed (the window passes its
    /// swapchain frame's slot, whose fence the acquire waited on); the other slot's frame
    /// may still run.
    pub fn record(&mut self, cmd: &Cmd, readback: bool, slot: usize) {
        self.slot = slot % FRAMES_IN_FLIGHT;
        let key = self.light_key();
        let (plan, camera, light) = self.plan_frame(&key);
        let runs = |id: PassId| {
            plan.iter()
                .any(|p| p.decl.id == id && p.status == PassStatus::Run)
        };
        // --accumulate: this frame's index (the pattern's rotation) and the camera the
        // history was seen from; the first frame has no history.
        let temporal_runs = self.screen.temporal.is_some() && runs(PassId::IndirectTemporal);
        if temporal_runs {
            let u = &mut self.uniforms;
            u.prev_view_proj = self.prev_view_proj.unwrap_or(u.view_proj);
            u.temporal.x = self.temporal_frame as u32;
            u.temporal.z = self.prev_view_proj.is_some() as u32;
        }
        let slot = &mut self.slots[self.slot];
        if let Err(e) = slot.ubo.write(0, bytemuck::bytes_of(&self.uniforms)) {
            self.serialize_error.get_or_insert(e);
        }
        let temporal_frame = self.temporal_frame;
        let direct_runs = runs(PassId::DirectLight);
        let Renderer {
            scene,
            slots,
            slot,
            shadow,
            screen,
            check,
            sync,
            light_content,
            targets_written,
            uniforms,
            serialize_error,
            settings,
            flux_drawn,
            ..
        } = self;
        let FrameSlot {
            set: frame_set,
            timer,
            ..
        } = &mut slots[*slot];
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
                b.record(cmd);
            }
        };
        timer.reset(cmd);
        for p in &plan {
            let decl = &p.decl;
            let name = decl.name;
            let run = p.status == PassStatus::Run;
            match decl.id {
                PassId::Light => {
                    if run {
                        barrier(&[decl], sync);
                        timer.begin(cmd, name);
                        let faces = uniforms.light_layers.y;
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
                PassId::Gbuffer => {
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
                    screen.deferred.begin(cmd);
                    if run {
                        screen.gbuffer.record(cmd, scene, frame_set, &camera);
                        timer.end(cmd);
                    }
                    cmd.next_subpass();
                    if direct_runs {
                        timer.begin(cmd, passes::direct_light::DECL.name);
                        screen.direct.record(cmd, frame_set);
                    }
                    cmd.end_render_pass();
                    if direct_runs {
                        timer.end(cmd);
                    }
                    split(timer, serialize_error);
                    *targets_written = true;
                }
                PassId::Composite => {
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    screen.composite.record(cmd, frame_set);
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
                _ if !run => {}
                PassId::DirectLight => {} // recorded with the G-buffer
                PassId::Ssao | PassId::SsaoBlur => {
                    let Some(ssao) = screen.ssao.as_ref() else {
                        continue;
                    };
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    if decl.id == PassId::Ssao {
                        ssao.record(cmd, frame_set);
                    } else {
                        ssao.record_blur(cmd, frame_set);
                    }
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
                PassId::CheckFinite | PassId::Readback => {} // after the loop
                PassId::IndirectExact => {}                  // never in a frame (exact_indirect)
                id @ (PassId::IndirectGather
                | PassId::IndirectDenoise
                | PassId::IndirectInterpolate
                | PassId::IndirectFallback
                | PassId::IndirectTemporal
                | PassId::FluxSampling) => {
                    let Some(ind) = screen.indirect.as_ref() else {
                        continue;
                    };
                    barrier(&[decl], sync);
                    timer.begin(cmd, name);
                    match id {
                        PassId::IndirectGather if !ind.interpolates() => {
                            ind.record_full_gather(cmd, frame_set)
                        }
                        PassId::IndirectGather => ind.record_gather(cmd, frame_set),
                        PassId::IndirectDenoise => ind.record_denoise(cmd, frame_set),
                        PassId::IndirectInterpolate => ind.record_interpolate(cmd, frame_set),
                        PassId::IndirectFallback => ind.record_fallback(cmd, frame_set),
                        PassId::IndirectTemporal => {
                            if let Some(t) = screen.temporal.as_ref() {
                                t.record(cmd, frame_set, temporal_frame);
                            }
                        }
                        PassId::FluxSampling => {
                            if let Some(f) = screen.flux.as_ref() {
                                f.record(cmd, frame_set);
                                *flux_drawn = true;
                            }
                        }
                        _ => {} // the other passes have their arms above
                    }
                    timer.end(cmd);
                    split(timer, serialize_error);
                }
            }
        }
        if let Some(check) = check.as_ref() {
            barrier(&[&passes::check_finite::DECL], sync);
            check.record(cmd);
        }
        if readback {
            barrier(&[&READBACK_DECL], sync);
            // Allocated whenever the renderer exists (the composite writes the images;
            // the readbacks are always in the buffer table).
            if let (Ok((hdr, ldr)), Some(h), Some(l)) = (
                screen.readbacks(),
                screen.targets.image(Res::FinalHdr),
                screen.targets.image(Res::FinalLdr),
            ) {
                let mut chain = Chain::new(cmd);
                chain.touch(&[(hdr, Access::TransferWrite), (ldr, Access::TransferWrite)]);
                cmd.copy_image_to_buffer(h, hdr);
                cmd.copy_image_to_buffer(l, ldr);
                chain.touch(&[(hdr, Access::HostRead), (ldr, Access::HostRead)]);
            }
        }
        self.last_plan = plan;
        if temporal_runs {
            self.prev_view_proj = Some(self.uniforms.view_proj);
            self.temporal_frame += 1;
        }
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
