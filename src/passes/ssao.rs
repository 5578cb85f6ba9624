//! Screen-space ambient occlusion (thesis §3.1) and its blur. Shaders: `ssao.comp`,
//! `ssao_blur.comp` (the shader headers explain the estimator and why its expectation
//! equals the linear-falloff AO that `bounce reference ao` ray-traces).

use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::gpu::VkResult;
use crate::gpu::{
    Access, Bind, Buffer, Chain, Cmd, ComputePipelineDesc, Context, Image, ImageDesc, Objects,
};
use crate::shaders;
use crate::shared;
use ash::vk;

pub const DECL: PassDecl = crate::decl!(
    "ssao", Ssao;
    ComputeRead: Depth, Normal;
    ComputeWrite: AoRaw
);

pub const BLUR_DECL: PassDecl = crate::decl!(
    "ssao_blur", SsaoBlur;
    ComputeRead: AoRaw, Depth, Normal;
    ComputeWrite: Ao
);

pub use crate::settings::ssao::{AoResolution, Blur, BlurKernel, SsaoSettings};

/// Sine of the smallest elevation above the tangent plane an occluder needs to count
/// fully (the normal term; about 6°).
const NORMAL_SIN: f32 = 0.1;
/// Bilateral blur: plane-distance tolerance (fraction of the radius); the normal power is
/// `shared::SSAO_BLUR_NORMAL_POWER`.
const PLANE_TOLERANCE: f32 = 0.1;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SsaoParams {
    radius: f32,
    bias: f32,
    samples: u32,
    normal_sin: f32,
    /// 1, or 2 at half resolution.
    scale: i32,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct BlurParams {
    radius: f32,
    mode: u32,
    plane_tolerance: f32,
    /// 1, or 2 at half resolution.
    scale: i32,
    /// (0, 0): the 2D kernel; (1, 0) / (0, 1): the separable passes.
    step: [i32; 2],
    /// The SSAO estimator's, for the upsample's edge refinement.
    bias: f32,
    samples: u32,
    normal_sin: f32,
    /// The upsample re-estimates pixels with fewer of their four blocks on their surface.
    refine_below: u32,
}

fn radical_inverse(mut i: u32, base: u32) -> f32 {
    let (mut f, mut r) = (1.0f64, 0.0f64);
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r as f32
}

/// The sample kernel in tangent space (z along the normal): cosine-distributed directions
/// (Hammersley points) with lengths uniform in (0, 1] (radical inverse in base 3), so that
/// the fraction of occluded samples estimates AO with the linear falloff.
pub fn kernel(samples: u32) -> Vec<[f32; 4]> {
    let n = samples.max(1);
    (0..n)
        .map(|i| {
            let u1 = (i as f32 + 0.5) / n as f32;
            let u2 = radical_inverse(i, 2);
            let r = u1.sqrt();
            let phi = 2.0 * std::f32::consts::PI * u2;
            let z = (1.0 - u1).max(0.0).sqrt();
            let len = radical_inverse(i + 1, 3).max(0.5 / n as f32);
            [r * phi.cos() * len, r * phi.sin() * len, z * len, 0.0]
        })
        .collect()
}

/// 16 rotations of the tangent frame, one per pixel of the 4×4 tile: distinct angles
/// (k + 0.5)/16 · 2π in a fixed scrambled order, stored as (cos, sin).
pub fn noise() -> Vec<[f32; 2]> {
    const ORDER: [u32; 16] = [0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5];
    ORDER
        .iter()
        .map(|&k| {
            let a = (k as f32 + 0.5) / 16.0 * 2.0 * std::f32::consts::PI;
            [a.cos(), a.sin()]
        })
        .collect()
}

/// SSAO and its blur, writing the frame's `ao_raw` and `ao` targets.
pub struct Ssao {
    /// The separable blur's intermediate (after the row pass; 1×1 when unused).
    _ao_tmp: Image,
    /// Half resolution: the blurred half-resolution AO (1×1 when unused).
    _ao_half: Image,
    _noise: Image,
    _kernel: Buffer,
    /// Samplers, set layouts, pool, pipeline layouts, pipelines.
    _objects: Objects,
    ssao_set: vk::DescriptorSet,
    /// The blur's dispatches: 2D or rows + columns, then the upsample at half resolution.
    stages: Vec<BlurStage>,
    layouts: [vk::PipelineLayout; 2],
    /// SSAO, blur, upsample, tiled blur.
    pipelines: [vk::Pipeline; 4],
    params: SsaoParams,
    blur: BlurParams,
    /// SSAO's dispatch size.
    ssao_groups: (u32, u32),
    enabled: bool,
}

/// One dispatch of the blur pass (on the blur's pipeline layout).
struct BlurStage {
    set: vk::DescriptorSet,
    /// Index into `Ssao::pipelines` (1 = blur, 2 = upsample, 3 = tiled blur).
    pipeline: usize,
    step: [i32; 2],
    groups: (u32, u32),
    /// The images it reads and writes (for the barriers between the stages).
    io: (vk::Image, vk::Image),
}

impl Ssao {
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        frame_layout: vk::DescriptorSetLayout,
        settings: &SsaoSettings,
        radius: f32,
    ) -> VkResult<Self> {
        let extent = targets.extent();
        let (ao_raw, ao) = (targets.get(Res::AoRaw)?, targets.get(Res::Ao)?);
        let ((), mut built) = ctx.build(|b| {
            // The blur's grid: full or half resolution. The separable blur's intermediate
            // and the half-resolution result are 1×1 stand-ins when unused (so every
            // descriptor set stays complete).
            let image = |name, (width, height)| {
                ctx.create_image(&ImageDesc {
                    name,
                    width,
                    height,
                    format: vk::Format::R32_SFLOAT,
                    usage: vk::ImageUsageFlags::STORAGE
                        | vk::ImageUsageFlags::SAMPLED
                        | vk::ImageUsageFlags::TRANSFER_DST,
                })
            };
            let sc = settings.resolution.scale();
            let grid = (extent.width.div_ceil(sc), extent.height.div_ceil(sc));
            let tmp = b.image(
                if settings.blur_kernel == BlurKernel::Separable && sc == 1 {
                    image("ao blur rows", grid)?
                } else {
                    image("ao blur rows (unused)", (1, 1))?
                },
            );
            let half = b.image(if sc > 1 {
                image("ao half", grid)?
            } else {
                image("ao half (unused)", (1, 1))?
            });
            // The AO images live in GENERAL (storage writes, sampled reads); start at AO = 1
            // (the frame's targets start so too: `renderer::targets`).
            ctx.init_general_images(&[&b.images[tmp], &b.images[half]], [1.0; 4])?;
            let noise_data: Vec<f32> = noise().into_iter().flatten().collect();
            b.image(ctx.create_image_with_data(
                &ImageDesc {
                    name: "ssao noise",
                    width: shared::SSAO_NOISE_SIZE,
                    height: shared::SSAO_NOISE_SIZE,
                    format: vk::Format::R32G32_SFLOAT,
                    usage: vk::ImageUsageFlags::SAMPLED,
                },
                bytemuck::cast_slice(&noise_data),
            )?);
            let mut k = kernel(settings.samples.clamp(1, shared::MAX_SSAO_SAMPLES));
            k.resize(shared::MAX_SSAO_SAMPLES as usize, [0.0; 4]);
            b.buffer(ctx.create_buffer_with_data(
                "ssao kernel",
                bytemuck::cast_slice(&k),
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            )?);
            Ok(())
        })?;
        let [ao_tmp, ao_half, noise] = built.take_images();
        let [kernel] = built.take_buffers();
        let mut objects = ctx.objects();
        let nearest = objects.keep(ctx.create_sampler(false, false, false)?);
        let repeat = objects.keep(ctx.create_sampler(false, false, true)?);
        let ssao_shaders = [&shaders::SSAO_COMP];
        let blur_shaders = [
            &shaders::SSAO_BLUR_COMP,
            &shaders::SSAO_UPSAMPLE_COMP,
            &shaders::SSAO_BLUR_TILED_COMP,
        ];
        let ssao_layout = objects.keep(ctx.create_set_layout_for(&ssao_shaders, 1)?);
        let blur_layout = objects.keep(ctx.create_set_layout_for(&blur_shaders, 1)?);
        let sc = settings.resolution.scale();
        let groups = |w: u32, h: u32| (w.div_ceil(8), h.div_ceil(8));
        // The tiled shaders' 16×16 workgroups.
        let groups16 = |w: u32, h: u32| (w.div_ceil(16), h.div_ceil(16));
        let grid = (extent.width.div_ceil(sc), extent.height.div_ceil(sc));
        let grid_groups = groups(grid.0, grid.1);
        // (input, output, pipeline, step, groups) of each blur dispatch; the images
        // with a `Res` are the frame's, the others the blur's own intermediates.
        type Target<'a> = (&'a Image, Option<Res>);
        type Dispatch<'a> = (Target<'a>, Target<'a>, usize, [i32; 2], (u32, u32));
        let (raw_t, tmp_t, half_t) = (
            (ao_raw, Some(Res::AoRaw)),
            (&ao_tmp, None),
            (&ao_half, None),
        );
        let ao_t = (ao, Some(Res::Ao));
        let blurred = if sc > 1 { half_t } else { ao_t };
        let mut plan: Vec<Dispatch> = match (sc, settings.blur_kernel) {
            // Half resolution: the 3×3 tent over blocks, whatever the kernel (the kernels
            // differ in how they evaluate the 4×4 footprint at full resolution).
            (2.., _) | (_, BlurKernel::TwoD) => vec![(raw_t, blurred, 1, [0, 0], grid_groups)],
            (_, BlurKernel::Separable) => vec![
                (raw_t, tmp_t, 1, [1, 0], grid_groups),
                (tmp_t, blurred, 1, [0, 1], grid_groups),
            ],
            (_, BlurKernel::Tiled) => vec![(raw_t, blurred, 3, [0, 0], groups16(grid.0, grid.1))],
        };
        if sc > 1 {
            plan.push((half_t, ao_t, 2, [0, 0], groups(extent.width, extent.height)));
        }
        let sampled = |image| Bind::Sampled(image, nearest);
        let pool = objects.keep(ctx.create_descriptor_pool(1 + plan.len() as u32)?);
        let ssao_set = ctx.allocate_set(pool, ssao_layout)?;
        PassSet::new(&[&DECL])
            .read_target(shared::BINDING_SSAO_DEPTH, Res::Depth, targets, sampled)
            .read_target(shared::BINDING_SSAO_NORMAL, Res::Normal, targets, sampled)
            .private(shared::BINDING_SSAO_NOISE, Bind::Sampled(&noise, repeat))
            .private(shared::BINDING_SSAO_KERNEL, Bind::Uniform(&kernel))
            .write(shared::BINDING_SSAO_OUT, Res::AoRaw, Bind::Storage(ao_raw))
            .commit(ctx, ssao_layout, ssao_set)?;
        let mut stages = Vec::new();
        for &(input, output, pipeline, step, groups) in &plan {
            let set = ctx.allocate_set(pool, blur_layout)?;
            stages.push(BlurStage {
                set,
                pipeline,
                step,
                groups,
                io: (input.0.image, output.0.image),
            });
            let w = PassSet::new(&[&BLUR_DECL])
                .read_target(shared::BINDING_BLUR_DEPTH, Res::Depth, targets, sampled)
                .read_target(shared::BINDING_BLUR_NORMAL, Res::Normal, targets, sampled)
                .private(shared::BINDING_BLUR_NOISE, Bind::Sampled(&noise, repeat))
                .private(shared::BINDING_BLUR_KERNEL, Bind::Uniform(&kernel));
            let bin = Bind::SampledGeneral(input.0, nearest);
            let w = match input.1 {
                Some(r) => w.read(shared::BINDING_BLUR_IN, r, bin),
                None => w.private(shared::BINDING_BLUR_IN, bin),
            };
            let bout = Bind::Storage(output.0);
            let w = match output.1 {
                Some(r) => w.write(shared::BINDING_BLUR_OUT, r, bout),
                None => w.private(shared::BINDING_BLUR_OUT, bout),
            };
            w.commit(ctx, blur_layout, set)?;
        }
        let ssao_pl = objects.keep(ctx.create_pipeline_layout(
            &ssao_shaders,
            &[frame_layout, ssao_layout],
            std::mem::size_of::<SsaoParams>() as u32,
        )?);
        let blur_pl = objects.keep(ctx.create_pipeline_layout(
            &blur_shaders,
            &[frame_layout, blur_layout],
            std::mem::size_of::<BlurParams>() as u32,
        )?);
        let mut compute = |name, shader, layout| {
            let desc = ComputePipelineDesc {
                name,
                shader,
                layout,
            };
            Ok::<_, crate::gpu::VkError>(objects.keep(ctx.create_compute_pipeline(&desc)?))
        };
        let ssao_pipe = compute("ssao", ssao_shaders[0], ssao_pl)?;
        let blur_pipe = compute("ssao_blur", blur_shaders[0], blur_pl)?;
        let up_pipe = compute("ssao_upsample", blur_shaders[1], blur_pl)?;
        let tiled_pipe = compute("ssao_blur_tiled", blur_shaders[2], blur_pl)?;
        let samples = settings.samples.clamp(1, shared::MAX_SSAO_SAMPLES);
        Ok(Ssao {
            _ao_tmp: ao_tmp,
            _ao_half: ao_half,
            _noise: noise,
            _kernel: kernel,
            _objects: objects,
            ssao_set,
            stages,
            layouts: [ssao_pl, blur_pl],
            pipelines: [ssao_pipe, blur_pipe, up_pipe, tiled_pipe],
            params: SsaoParams {
                radius,
                bias: settings.bias,
                samples,
                normal_sin: NORMAL_SIN,
                scale: sc as i32,
            },
            blur: BlurParams {
                radius,
                mode: match settings.blur {
                    Blur::Box => shared::BLUR_BOX,
                    Blur::Bilateral => shared::BLUR_BILATERAL,
                },
                plane_tolerance: PLANE_TOLERANCE,
                scale: sc as i32,
                step: [0, 0],
                bias: settings.bias,
                samples,
                normal_sin: NORMAL_SIN,
                refine_below: settings.resolution.refine_below(),
            },
            ssao_groups: grid_groups,
            enabled: settings.enabled,
        })
    }

    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// The SSAO estimate into `ao_raw`. (Barriers come from the frame plan.)
    pub fn record(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        cmd.bind_compute(self.pipelines[0]);
        cmd.bind_sets(
            vk::PipelineBindPoint::COMPUTE,
            self.layouts[0],
            0,
            &[frame_set, self.ssao_set],
        );
        cmd.push_constants(self.layouts[0], bytemuck::bytes_of(&self.params));
        let (gx, gy) = self.ssao_groups;
        cmd.dispatch(gx, gy, 1);
    }

    /// The 4×4 blur from `ao_raw` into `ao`: one 2D pass, or rows into `ao_tmp` and then
    /// columns; at half resolution into `ao_half`, then the upsample into `ao`.
    pub fn record_blur(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        // Each stage reads what the one before it wrote.
        let mut chain = Chain::new(cmd);
        for st in &self.stages {
            chain.touch(&[
                (&st.io.0, Access::ComputeRead),
                (&st.io.1, Access::ComputeWrite),
            ]);
            cmd.bind_compute(self.pipelines[st.pipeline]);
            cmd.bind_sets(
                vk::PipelineBindPoint::COMPUTE,
                self.layouts[1],
                0,
                &[frame_set, st.set],
            );
            let params = BlurParams {
                step: st.step,
                ..self.blur
            };
            cmd.push_constants(self.layouts[1], bytemuck::bytes_of(&params));
            cmd.dispatch(st.groups.0, st.groups.1, 1);
        }
    }
}

#[cfg(test)]
mod layout_tests {
    use super::*;

    /// The push-constant blocks (std430) of ssao.comp and ssao_blur.comp /
    /// ssao_upsample.comp against their Rust mirrors, member by member.
    #[test]
    fn push_constants_match_the_shaders() {
        use crate::glsl_layout::{members, Rule};
        let ssao = members(
            include_str!("../../shaders/ssao.comp"),
            "uniform Params {",
            Rule::Std430,
            &[],
        );
        let rust = crate::rust_layout!(SsaoParams; radius, bias, samples, normal_sin, scale);
        assert_eq!(rust, ssao, "ssao.comp");
        assert_eq!(std::mem::size_of::<SsaoParams>(), 20);
        let rust = crate::rust_layout!(
            BlurParams;
            radius,
            mode,
            plane_tolerance,
            scale,
            step,
            bias,
            samples,
            normal_sin,
            refine_below
        );
        for (name, src) in [
            (
                "ssao_blur.comp",
                include_str!("../../shaders/ssao_blur.comp"),
            ),
            (
                "ssao_upsample.comp",
                include_str!("../../shaders/ssao_upsample.comp"),
            ),
            (
                "ssao_blur_tiled.comp",
                include_str!("../../shaders/ssao_blur_tiled.comp"),
            ),
        ] {
            let glsl = members(src, "uniform Params {", Rule::Std430, &[]);
            assert_eq!(rust, glsl, "{name}");
        }
    }
}
