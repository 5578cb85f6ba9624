//! Flux importance sampling over the whole RSM (beyond the thesis; the
//! thesis' own future work; `--flux-samples M`; shaders/flux_pyramid.comp and
//! flux_draw.comp, flux_pyramid.glsl): a sum
//! pyramid of the RSM's flux, then `FLUX_VPLS` texels drawn from it in proportion to
//! their flux by hierarchical sample warping, once per frame. Each receiver's gather adds
//! M of them to its Eq. 3 disc samples and weighs both by multiple importance sampling
//! (indirect_common.glsl, `gather_spot_mis` / `gather_point_mis`), so texels the disc
//! never reaches (receivers outside a spot's frustum, far cube faces of a wide cone)
//! converge to the exact model as M grows.
//!
//! The drawn list is the indirect pass's buffer (`Indirect::flux_vpls`); this pass owns
//! the pyramid, its level table and the two pipelines that fill them.

use super::{PassDecl, PassSet, Res};
use crate::frame::targets::Targets;
use crate::gpu::VkResult;
use crate::gpu::{Access, Bind, Buffer, Chain, Cmd, ComputePipelineDesc, Context, Objects};
use crate::{shaders, shared};
use ash::vk;
use gpu_allocator::MemoryLocation;

pub const DECL: PassDecl = crate::decl!(
    "flux_sampling", FluxSampling;
    ComputeRead: RsmFlux;
    ComputeWrite: FluxVpls
);

/// The pyramid's level sizes above level 0 (the RSM itself), finest first:
/// ceil(size / 2), ... 1 (as flux_sampling.glsl's `level_size`).
pub fn level_sizes(rsm_size: u32) -> Vec<u32> {
    let mut v = Vec::new();
    let mut s = rsm_size;
    while s > 1 {
        s = s.div_ceil(2);
        v.push(s);
    }
    v
}

/// The level table of flux_pyramid.glsl: per level 0 (the RSM) ..= top, (nodes per side,
/// start of layer 0's nodes in the pyramid or `FLUX_LEVEL_RSM`, nodes per layer, top).
pub fn level_table(rsm_size: u32) -> Vec<[u32; 4]> {
    let sizes = level_sizes(rsm_size);
    let top = sizes.len() as u32;
    let per_layer: u32 = sizes.iter().map(|s| s * s).sum();
    let mut v = vec![[rsm_size, shared::FLUX_LEVEL_RSM, per_layer, top]];
    let mut offset = 0;
    for s in sizes {
        v.push([s, offset, per_layer, top]);
        offset += s * s;
    }
    v
}

/// Bytes of the pyramid for `layers` layers of `rsm_size`² (for the memory estimate).
pub fn pyramid_bytes(rsm_size: u32, layers: u32) -> u64 {
    let per_layer: u64 = level_sizes(rsm_size).iter().map(|&s| (s * s) as u64).sum();
    4 * per_layer * layers as u64
}

/// Bytes of the drawn list (`Indirect::flux_vpls`): the header, and the texels when on.
pub fn vpl_bytes(on: bool) -> u64 {
    4 * (shared::FLUX_VPL_HEADER + if on { shared::FLUX_VPLS } else { 0 }) as u64
}

pub struct FluxSampling {
    pyramid: Buffer,
    /// `level_table` (host-written, read by both shaders).
    _table: Buffer,
    levels: Vec<u32>,
    layers: u32,
    layout: vk::PipelineLayout,
    /// [pyramid level, draw].
    pipelines: [vk::Pipeline; 2],
    set: vk::DescriptorSet,
    _objects: Objects,
}

impl FluxSampling {
    /// The pass over the RSM's flux among `targets`, writing its draws into `vpls` (the
    /// indirect pass's list).
    pub fn new(
        ctx: &Context,
        targets: &Targets,
        vpls: &Buffer,
        frame_layout: vk::DescriptorSetLayout,
    ) -> VkResult<FluxSampling> {
        let flux = targets.get(Res::RsmFlux)?;
        let (size, layers) = (flux.extent.width, flux.layers);
        let (_, mut built) = ctx.build(|b| {
            b.buffer(ctx.create_buffer(
                "flux pyramid",
                pyramid_bytes(size, layers),
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
            )?);
            b.buffer(ctx.create_buffer_with_data(
                "flux pyramid levels",
                bytemuck::cast_slice(&level_table(size)),
                vk::BufferUsageFlags::STORAGE_BUFFER,
            )?);
            Ok(())
        })?;
        let [pyramid, table] = built.take_buffers();
        let mut o = ctx.objects();
        let sampler = o.keep(ctx.create_sampler(false, false, false)?);
        let shaders = [&shaders::FLUX_PYRAMID_COMP, &shaders::FLUX_DRAW_COMP];
        let set_layout = o.keep(ctx.create_set_layout_for(&shaders, 1)?);
        let pool = o.keep(ctx.create_descriptor_pool(1)?);
        let set = ctx.allocate_set(pool, set_layout)?;
        PassSet::new(&[&DECL])
            .read_target(shared::BINDING_FLX_RSM_FLUX, Res::RsmFlux, targets, |i| {
                Bind::Sampled(i, sampler)
            })
            .private(shared::BINDING_FLX_PYRAMID, Bind::StorageBuffer(&pyramid))
            .write(
                shared::BINDING_FLX_VPLS,
                Res::FluxVpls,
                Bind::StorageBuffer(vpls),
            )
            .private(shared::BINDING_FLX_LEVELS, Bind::StorageBuffer(&table))
            .commit(ctx, set_layout, set)?;
        // Push constants: the pyramid level.
        let layout =
            o.keep(ctx.create_pipeline_layout(&shaders, &[frame_layout, set_layout], 4)?);
        let mut pipelines = [vk::Pipeline::null(); 2];
        for (p, (name, shader)) in pipelines
            .iter_mut()
            .zip([("flux_pyramid", shaders[0]), ("flux_draw", shaders[1])])
        {
            let desc = ComputePipelineDesc {
                name,
                shader,
                layout,
            };
            *p = o.keep(ctx.create_compute_pipeline(&desc)?);
        }
        Ok(FluxSampling {
            pyramid,
            _table: table,
            levels: level_sizes(size),
            layers,
            layout,
            pipelines,
            set,
            _objects: o,
        })
    }

    /// The pyramid, level by level (each reads the one below it), then the draw.
    pub fn record(&self, cmd: &Cmd, frame_set: vk::DescriptorSet) {
        let o = self;
        cmd.bind_compute(o.pipelines[0]);
        cmd.bind_sets(
            vk::PipelineBindPoint::COMPUTE,
            o.layout,
            0,
            &[frame_set, self.set],
        );
        // Level l + 1 reads what level l wrote, the draw reads them all.
        let mut chain = Chain::new(cmd);
        for (i, &s) in self.levels.iter().enumerate() {
            let level = i as u32 + 1;
            chain.touch(&[(&self.pyramid, Access::ComputeReadWrite)]);
            cmd.push_constants(o.layout, bytemuck::bytes_of(&level));
            cmd.dispatch(s.div_ceil(8), s.div_ceil(8), self.layers);
        }
        chain.touch(&[(&self.pyramid, Access::ComputeRead)]);
        cmd.bind_compute(o.pipelines[1]);
        cmd.dispatch(shared::FLUX_VPLS.div_ceil(shared::FLUX_GROUP), 1, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_levels_halve_up_to_one() {
        assert_eq!(level_sizes(256), vec![128, 64, 32, 16, 8, 4, 2, 1]);
        // Odd sizes round up (the last node of a row has one column of children).
        assert_eq!(level_sizes(300), vec![150, 75, 38, 19, 10, 5, 3, 2, 1]);
        assert_eq!(level_sizes(1), Vec::<u32>::new());
        assert_eq!(pyramid_bytes(4, 6), 4 * (4 + 1) * 6);
        let rsm = shared::FLUX_LEVEL_RSM;
        assert_eq!(
            level_table(4),
            vec![[4, rsm, 5, 2], [2, 0, 5, 2], [1, 4, 5, 2]]
        );
    }
}
