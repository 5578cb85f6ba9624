//! `BOUNCE_CHECK_FINITE=1`: after the frame, a small compute pass counts the texels of every
//! intermediate buffer that hold NaN or Inf; the frame then fails with the names of the
//! buffers that had any. The final HDR image is checked on the host when it is read back.

use super::{PassDecl, PassSet, Res};
use crate::gpu::{Access, Bind, Buffer, Chain, Cmd, ComputePipelineDesc, Context, Image};
use crate::gpu::{Objects, VkError, VkResult};
use crate::shaders;
use crate::shared;
use ash::vk;
use gpu_allocator::MemoryLocation;

/// BOUNCE_CHECK_FINITE's pass over every intermediate image (not timed); its counts are
/// cleared, counted by atomics and copied to the host.
pub const DECL: PassDecl = crate::decl!(
    "check_finite", CheckFinite;
    ComputeRead: Normal, Albedo, Position, Lightpos, Depth, Direct, ShadowDepth, AoRaw, Ao,
        RsmPosition, RsmNormal, RsmFlux, IndirectLowres, IndirectLowresRaw, Indirect,
        TemporalHistory, TemporalGradient;
    TransferWrite: CheckCounts;
    ComputeReadWrite: CheckCounts;
    TransferRead: CheckCounts
);

/// Is the check requested by the environment?
pub fn enabled_by_env() -> bool {
    crate::env::flag("BOUNCE_CHECK_FINITE")
}

/// One buffer to check: its name, image, and the layout it is in after the frame.
pub struct Checked<'a> {
    pub name: &'static str,
    /// The frame resource it is (in `DECL`'s reads).
    pub res: Res,
    pub image: &'a Image,
    pub layout: vk::ImageLayout,
}

pub struct CheckFinite {
    names: Vec<&'static str>,
    /// (set, layered, extent, layers) per checked image.
    dispatches: Vec<(vk::DescriptorSet, bool, vk::Extent2D, u32)>,
    counts: Buffer,
    counts_host: Buffer,
    layouts: [vk::PipelineLayout; 2],
    pipelines: [vk::Pipeline; 2],
    _objects: Objects,
}

impl CheckFinite {
    pub fn new(ctx: &Context, images: &[Checked]) -> VkResult<Self> {
        if images.len() > shared::MAX_CHECKED_BUFFERS as usize {
            return Err(VkError::Unsupported(format!(
                "{} buffers to check, at most {}",
                images.len(),
                shared::MAX_CHECKED_BUFFERS
            )));
        }
        let bytes = 4 * shared::MAX_CHECKED_BUFFERS as u64;
        // Destroyed again if the second fails (no leak from a part-built pass).
        let ((), mut built) = ctx.build(|b| {
            b.buffer(ctx.create_counter_buffer("finite-check counts", bytes)?);
            b.buffer(ctx.create_buffer(
                "finite-check counts readback",
                bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?);
            Ok(())
        })?;
        let [counts, counts_host] = built.take_buffers();
        let mut objects = ctx.objects();
        let sampler = objects.keep(ctx.create_sampler(false, false, false)?);
        let shaders = [
            &shaders::CHECK_FINITE_COMP,
            &shaders::CHECK_FINITE_ARRAY_COMP,
        ];
        // Separate layouts keep the 2D and array pipelines independent.
        let set_layouts = [
            objects.keep(ctx.create_set_layout_for(&shaders[..1], 0)?),
            objects.keep(ctx.create_set_layout_for(&shaders[1..], 0)?),
        ];
        let pool = objects.keep(ctx.create_descriptor_pool(images.len().max(1) as u32)?);
        let layouts = [
            objects.keep(ctx.create_pipeline_layout(&shaders[..1], &[set_layouts[0]], 16)?),
            objects.keep(ctx.create_pipeline_layout(&shaders[1..], &[set_layouts[1]], 16)?),
        ];
        let pipelines = [
            objects.keep(ctx.create_compute_pipeline(&ComputePipelineDesc {
                name: "check_finite",
                shader: shaders[0],
                layout: layouts[0],
            })?),
            objects.keep(ctx.create_compute_pipeline(&ComputePipelineDesc {
                name: "check_finite_array",
                shader: shaders[1],
                layout: layouts[1],
            })?),
        ];
        let mut dispatches = Vec::new();
        let mut names = Vec::new();
        for c in images {
            let layered =
                c.image.layers > 1 || c.image.view_type == vk::ImageViewType::TYPE_2D_ARRAY;
            let set_layout = set_layouts[layered as usize];
            let set = ctx.allocate_set(pool, set_layout)?;
            let input = if c.layout == vk::ImageLayout::GENERAL {
                Bind::SampledGeneral(c.image, sampler)
            } else {
                Bind::Sampled(c.image, sampler)
            };
            PassSet::new(&[&DECL])
                .read(0, c.res, input)
                .write(1, Res::CheckCounts, Bind::StorageBuffer(&counts))
                .commit(ctx, set_layout, set)?;
            dispatches.push((set, layered, c.image.extent, c.image.layers.max(1)));
            names.push(c.name);
        }
        Ok(CheckFinite {
            names,
            dispatches,
            counts,
            counts_host,
            layouts,
            pipelines,
            _objects: objects,
        })
    }

    /// Record the checks (after every checked buffer was written and made visible to
    /// compute reads) and the copy of the counts to the host.
    pub fn record(&self, cmd: &Cmd) {
        // (The frame plan's barrier before this pass orders it after last frame's.)
        let mut chain = Chain::new(cmd);
        chain.touch(&[(&self.counts, Access::TransferWrite)]);
        cmd.fill_buffer(&self.counts, 0);
        // One group of dispatches, each counting into its own slot.
        chain.touch(&[(&self.counts, Access::ComputeReadWrite)]);
        for (slot, &(set, layered, extent, layers)) in self.dispatches.iter().enumerate() {
            let k = layered as usize;
            cmd.bind_compute(self.pipelines[k]);
            cmd.bind_sets(vk::PipelineBindPoint::COMPUTE, self.layouts[k], 0, &[set]);
            cmd.push_constants(self.layouts[k], bytemuck::bytes_of(&[slot as u32, 0, 0, 0]));
            cmd.dispatch(extent.width.div_ceil(8), extent.height.div_ceil(8), layers);
        }
        chain.touch(&[
            (&self.counts, Access::TransferRead),
            (&self.counts_host, Access::TransferWrite),
        ]);
        cmd.copy_buffer(
            &self.counts,
            &self.counts_host,
            4 * self.names.len().max(1) as u64,
        );
        chain.touch(&[(&self.counts_host, Access::HostRead)]);
    }

    /// After the frame completed: Err naming every buffer with non-finite texels.
    pub fn result(&self) -> VkResult<()> {
        let n = self.names.len();
        if n == 0 {
            return Ok(());
        }
        let counts: Vec<u32> = bytemuck::pod_collect_to_vec(&self.counts_host.read()?[..4 * n]);
        let bad: Vec<String> = self
            .names
            .iter()
            .zip(&counts)
            .filter(|(_, &c)| c > 0)
            .map(|(name, c)| format!("{name} ({c} texels)"))
            .collect();
        if bad.is_empty() {
            Ok(())
        } else {
            Err(VkError::NonFinite(bad.join(", ")))
        }
    }
}
