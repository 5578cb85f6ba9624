//! Command recording through a small safe wrapper, one-shot submission, uploads and
//! image readback.

use super::resources::layers;
use super::Locked;
use super::{Buffer, Check, Context, Image, VkResult};
use ash::vk;
use ash::vk::{AccessFlags as Access, ImageLayout as Layout, PipelineStageFlags as Stage};
use gpu_allocator::MemoryLocation;

/// A tightly packed buffer ↔ whole-image copy region (every array layer, one after the
/// other).
fn whole_image_copy(image: &Image) -> vk::BufferImageCopy {
    vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: image.aspect,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: image.layers,
        },
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D {
            width: image.extent.width,
            height: image.extent.height,
            depth: 1,
        },
    }
}

/// A command buffer in the recording state. Created by `Context::record_and_submit`.
pub struct Cmd<'a> {
    pub(super) device: &'a ash::Device,
    pub(super) cb: vk::CommandBuffer,
    /// `record_and_submit`'s context and fence, for `serialize_point`; `None` where the
    /// caller submits itself (the window's frames).
    pub(super) split: Option<(&'a Context, vk::Fence)>,
}

impl Cmd<'_> {
    pub fn raw(&self) -> vk::CommandBuffer {
        self.cb
    }

    /// Serialized timing (`--serialize-passes`): submit what was recorded so far, wait for
    /// it and go on recording into the same command buffer. Returns the CPU wall time of
    /// that submit + wait in ms, or `None` when this command buffer cannot be split (the
    /// window's). Call outside render passes only. On lavapipe, whose timestamps land at
    /// rasterizer flushes while compute runs in the queue thread at dispatch, a wait after
    /// every pass is what makes the per-pass split trustworthy (README, "Reading the timings").
    pub fn serialize_point(&self) -> VkResult<Option<f64>> {
        let Some((ctx, fence)) = self.split else {
            return Ok(None);
        };
        let t0 = std::time::Instant::now();
        // SAFETY: recording state, outside any render pass (the caller's contract).
        unsafe { self.device.end_command_buffer(self.cb) }.check("vkEndCommandBuffer")?;
        // SAFETY: the fence is not in use by a pending submission (each split waits).
        unsafe { self.device.reset_fences(&[fence]) }.check("vkResetFences")?;
        let cbs = [self.cb];
        let submit = [vk::SubmitInfo::default().command_buffers(&cbs)];
        // SAFETY: the command buffer is executable; the fence is unsignalled. (Part of
        // `record_and_submit`'s submission: its serial, reserved there, covers this one.)
        unsafe { ctx.queue_submit(&submit, fence) }?;
        ctx.wait_fences(&[fence], "a serialized pass")?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the submission completed (waited above), so the buffer is not pending;
        // begin resets it implicitly (the pool allows resetting individual buffers).
        unsafe { self.device.begin_command_buffer(self.cb, &begin) }
            .check("vkBeginCommandBuffer")?;
        Ok(Some(ms))
    }

    pub fn begin_render_pass(
        &self,
        render_pass: vk::RenderPass,
        framebuffer: vk::Framebuffer,
        extent: vk::Extent2D,
        clears: &[vk::ClearValue],
    ) {
        let info = vk::RenderPassBeginInfo::default()
            .render_pass(render_pass)
            .framebuffer(framebuffer)
            .render_area(vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent,
            })
            .clear_values(clears);
        // SAFETY: recording state; render pass and framebuffer are compatible.
        unsafe {
            self.device
                .cmd_begin_render_pass(self.cb, &info, vk::SubpassContents::INLINE)
        };
        self.set_viewport(extent);
    }

    pub fn next_subpass(&self) {
        // SAFETY: inside a render pass with another subpass left.
        unsafe {
            self.device
                .cmd_next_subpass(self.cb, vk::SubpassContents::INLINE)
        }
    }

    pub fn end_render_pass(&self) {
        // SAFETY: inside a render pass, at its last subpass.
        unsafe { self.device.cmd_end_render_pass(self.cb) }
    }

    pub fn set_viewport(&self, extent: vk::Extent2D) {
        let vp = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let sc = [vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        }];
        // SAFETY: recording state; viewport/scissor are dynamic in every pipeline.
        unsafe {
            self.device.cmd_set_viewport(self.cb, 0, &vp);
            self.device.cmd_set_scissor(self.cb, 0, &sc);
        }
    }

    pub fn bind_graphics(&self, pipeline: vk::Pipeline) {
        // SAFETY: recording state; valid pipeline.
        unsafe {
            self.device
                .cmd_bind_pipeline(self.cb, vk::PipelineBindPoint::GRAPHICS, pipeline)
        }
    }

    pub fn bind_compute(&self, pipeline: vk::Pipeline) {
        // SAFETY: recording state; valid pipeline.
        unsafe {
            self.device
                .cmd_bind_pipeline(self.cb, vk::PipelineBindPoint::COMPUTE, pipeline)
        }
    }

    pub fn bind_sets(
        &self,
        bind_point: vk::PipelineBindPoint,
        layout: vk::PipelineLayout,
        first: u32,
        sets: &[vk::DescriptorSet],
    ) {
        // SAFETY: recording state; sets match the layout.
        unsafe {
            self.device
                .cmd_bind_descriptor_sets(self.cb, bind_point, layout, first, sets, &[])
        }
    }

    /// Push constants from byte 0 (the layout's range covers `data`).
    pub fn push_constants(&self, layout: vk::PipelineLayout, data: &[u8]) {
        self.push_constants_at(layout, 0, data);
    }

    /// Push constants at byte `offset` (a multiple of 4; the layout's range covers it).
    pub fn push_constants_at(&self, layout: vk::PipelineLayout, offset: u32, data: &[u8]) {
        // SAFETY: recording state; the layout declares a range covering `offset..offset +
        // data.len()` for all stages (caller's contract).
        unsafe {
            self.device.cmd_push_constants(
                self.cb,
                layout,
                vk::ShaderStageFlags::ALL_GRAPHICS | vk::ShaderStageFlags::COMPUTE,
                offset,
                data,
            )
        }
    }

    pub fn bind_vertex_index(&self, vertices: &Buffer, indices: &Buffer) {
        // SAFETY: recording state; buffers were created with vertex/index usage.
        unsafe {
            self.device
                .cmd_bind_vertex_buffers(self.cb, 0, &[vertices.buffer], &[0]);
            self.device
                .cmd_bind_index_buffer(self.cb, indices.buffer, 0, vk::IndexType::UINT32);
        }
    }

    pub fn draw_indexed(&self, index_count: u32, first_index: u32) {
        // SAFETY: recording state inside a render pass with a bound graphics pipeline.
        unsafe {
            self.device
                .cmd_draw_indexed(self.cb, index_count, 1, first_index, 0, 0)
        }
    }

    pub fn draw(&self, vertex_count: u32) {
        // SAFETY: recording state inside a render pass with a bound graphics pipeline.
        unsafe { self.device.cmd_draw(self.cb, vertex_count, 1, 0, 0) }
    }

    /// A fullscreen pass (`fullscreen.vert`'s one triangle) with `sets` bound from set 0.
    pub fn draw_fullscreen(
        &self,
        pipeline: vk::Pipeline,
        layout: vk::PipelineLayout,
        sets: &[vk::DescriptorSet],
    ) {
        self.bind_graphics(pipeline);
        self.bind_sets(vk::PipelineBindPoint::GRAPHICS, layout, 0, sets);
        self.draw(3);
    }

    pub fn dispatch(&self, x: u32, y: u32, z: u32) {
        // SAFETY: recording state outside a render pass with a bound compute pipeline.
        unsafe { self.device.cmd_dispatch(self.cb, x, y, z) }
    }

    /// An image layout transition / memory dependency (synchronization2-free classic form).
    /// `layouts` is (old, new); `src` and `dst` are (stage, access).
    pub fn image_barrier(
        &self,
        image: &Image,
        layouts: (vk::ImageLayout, vk::ImageLayout),
        src: (vk::PipelineStageFlags, vk::AccessFlags),
        dst: (vk::PipelineStageFlags, vk::AccessFlags),
    ) {
        let range = layers(image.aspect, 0, image.layers);
        self.raw_image_barrier(image.image, range, layouts, src, dst)
    }

    /// `image_barrier` for a raw image handle and subresource range (swapchain images).
    pub(super) fn raw_image_barrier(
        &self,
        image: vk::Image,
        range: vk::ImageSubresourceRange,
        (old, new): (vk::ImageLayout, vk::ImageLayout),
        (src_stage, src_access): (vk::PipelineStageFlags, vk::AccessFlags),
        (dst_stage, dst_access): (vk::PipelineStageFlags, vk::AccessFlags),
    ) {
        let b = [vk::ImageMemoryBarrier::default()
            .image(image)
            .old_layout(old)
            .new_layout(new)
            .src_access_mask(src_access)
            .dst_access_mask(dst_access)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .subresource_range(range)];
        // SAFETY: recording state outside a render pass; a valid image (a swapchain image
        // acquired for this frame, for the swapchain's barriers).
        unsafe {
            self.device.cmd_pipeline_barrier(
                self.cb,
                src_stage,
                dst_stage,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &b,
            )
        }
    }

    /// Global memory barrier (buffer writes → reads).
    pub fn memory_barrier(
        &self,
        src_stage: vk::PipelineStageFlags,
        src_access: vk::AccessFlags,
        dst_stage: vk::PipelineStageFlags,
        dst_access: vk::AccessFlags,
    ) {
        let b = [vk::MemoryBarrier::default()
            .src_access_mask(src_access)
            .dst_access_mask(dst_access)];
        // SAFETY: recording state outside a render pass.
        unsafe {
            self.device.cmd_pipeline_barrier(
                self.cb,
                src_stage,
                dst_stage,
                vk::DependencyFlags::empty(),
                &b,
                &[],
                &[],
            )
        }
    }

    /// Copy a whole colour image (in TRANSFER_SRC_OPTIMAL) to a buffer, tightly packed.
    pub fn copy_image_to_buffer(&self, image: &Image, buffer: &Buffer) {
        let region = [whole_image_copy(image)];
        // SAFETY: recording state; the image is in TRANSFER_SRC_OPTIMAL and the buffer is large enough.
        unsafe {
            self.device.cmd_copy_image_to_buffer(
                self.cb,
                image.image,
                Layout::TRANSFER_SRC_OPTIMAL,
                buffer.buffer,
                &region,
            )
        }
    }

    /// Copy a tightly packed buffer into a whole image (in TRANSFER_DST_OPTIMAL).
    pub fn copy_buffer_to_image(&self, buffer: &Buffer, image: &Image) {
        let region = [whole_image_copy(image)];
        // SAFETY: recording state; the image is in TRANSFER_DST_OPTIMAL and the buffer holds it.
        unsafe {
            self.device.cmd_copy_buffer_to_image(
                self.cb,
                buffer.buffer,
                image.image,
                Layout::TRANSFER_DST_OPTIMAL,
                &region,
            )
        }
    }

    /// Fill a buffer with a 32-bit value.
    pub fn fill_buffer(&self, buffer: &Buffer, value: u32) {
        // SAFETY: recording state outside a render pass; TRANSFER_DST usage (caller's contract).
        unsafe {
            self.device
                .cmd_fill_buffer(self.cb, buffer.buffer, 0, vk::WHOLE_SIZE, value)
        }
    }

    /// Fill `size` bytes of a buffer from `offset` (both multiples of 4) with a value.
    pub fn fill_buffer_range(&self, buffer: &Buffer, offset: u64, size: u64, value: u32) {
        // SAFETY: recording state outside a render pass; TRANSFER_DST usage and the range
        // inside the buffer (caller's contract).
        unsafe {
            self.device
                .cmd_fill_buffer(self.cb, buffer.buffer, offset, size, value)
        }
    }

    /// Copy `size` bytes from `src` at `src_offset` to `dst` at `dst_offset`.
    pub fn copy_buffer_region(
        &self,
        src: &Buffer,
        src_offset: u64,
        dst: &Buffer,
        dst_offset: u64,
        size: u64,
    ) {
        let region = [vk::BufferCopy {
            src_offset,
            dst_offset,
            size,
        }];
        // SAFETY: recording state outside a render pass; both ranges lie inside the buffers.
        unsafe {
            self.device
                .cmd_copy_buffer(self.cb, src.buffer, dst.buffer, &region)
        }
    }

    /// Copy the first `size` bytes of `src` to `dst`.
    pub fn copy_buffer(&self, src: &Buffer, dst: &Buffer, size: u64) {
        let region = [vk::BufferCopy {
            src_offset: 0,
            dst_offset: 0,
            size,
        }];
        // SAFETY: recording state outside a render pass; both buffers hold `size` bytes.
        unsafe {
            self.device
                .cmd_copy_buffer(self.cb, src.buffer, dst.buffer, &region)
        }
    }

    /// A dispatch whose group counts are read from `args` (three u32) on the GPU.
    pub fn dispatch_indirect(&self, args: &Buffer) {
        // SAFETY: recording state outside a render pass with a bound compute pipeline;
        // `args` has INDIRECT_BUFFER usage and holds a VkDispatchIndirectCommand.
        unsafe { self.device.cmd_dispatch_indirect(self.cb, args.buffer, 0) }
    }

    /// `dispatch_indirect` with the VkDispatchIndirectCommand at byte `offset` (a multiple
    /// of 4).
    pub fn dispatch_indirect_at(&self, args: &Buffer, offset: u64) {
        // SAFETY: as `dispatch_indirect`; the command lies inside the buffer (caller's
        // contract).
        unsafe {
            self.device
                .cmd_dispatch_indirect(self.cb, args.buffer, offset)
        }
    }

    /// Fill a colour image (in GENERAL layout) with one value.
    pub fn clear_color_general(&self, image: &Image, value: [f32; 4]) {
        let range = [layers(image.aspect, 0, image.layers)];
        // SAFETY: recording state outside a render pass; the image is in GENERAL layout
        // and was created with TRANSFER_DST usage.
        unsafe {
            self.device.cmd_clear_color_image(
                self.cb,
                image.image,
                Layout::GENERAL,
                &vk::ClearColorValue { float32: value },
                &range,
            )
        }
    }

    pub fn write_timestamp(&self, pool: vk::QueryPool, query: u32) {
        // SAFETY: recording state; the query was reset in this command buffer.
        unsafe {
            self.device
                .cmd_write_timestamp(self.cb, Stage::BOTTOM_OF_PIPE, pool, query)
        }
    }

    pub fn reset_queries(&self, pool: vk::QueryPool, count: u32) {
        // SAFETY: recording state outside a render pass.
        unsafe { self.device.cmd_reset_query_pool(self.cb, pool, 0, count) }
    }
}

impl Context {
    /// Record commands with `f`, submit them to the queue and wait for completion.
    /// `n` primary command buffers from the context's pool (RESET_COMMAND_BUFFER).
    pub(super) fn allocate_command_buffers(&self, n: u32) -> VkResult<Vec<vk::CommandBuffer>> {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(n);
        // SAFETY: valid pool; used from this thread only.
        unsafe { self.device.allocate_command_buffers(&alloc) }.check("vkAllocateCommandBuffers")
    }

    pub fn record_and_submit<R>(&self, f: impl FnOnce(&Cmd) -> VkResult<R>) -> VkResult<R> {
        // One command buffer and fence are reused from submission to submission (creating
        // and freeing them every frame made the validation layer's memory grow ~13 KB per
        // frame in 10,000-frame runs). A nested call finds the slot empty and makes its own.
        let cached = self.submit_slot.locked().take();
        let (cb, fence) = match cached {
            Some(slot) => slot,
            None => {
                let cb = self.allocate_command_buffers(1)?[0];
                // The slot is the context's own (not a counted owner), but its creation
                // fails under BOUNCE_FAIL_OBJECT_AFTER like any other object's.
                let fence = self
                    .injected_object_failure("command buffer")
                    .and_then(|()| {
                        // SAFETY: valid device.
                        unsafe {
                            self.device
                                .create_fence(&vk::FenceCreateInfo::default(), None)
                        }
                        .check("vkCreateFence")
                    })
                    .and_then(|f| match self.injected_object_failure("fence") {
                        Ok(()) => Ok(f),
                        Err(e) => {
                            // SAFETY: the fence was never used.
                            unsafe { self.device.destroy_fence(f, None) };
                            Err(e)
                        }
                    });
                match fence {
                    Ok(f) => (cb, f),
                    Err(e) => {
                        // SAFETY: the command buffer was never used.
                        unsafe { self.device.free_command_buffers(self.command_pool, &[cb]) };
                        return Err(e);
                    }
                }
            }
        };
        // Reserved before recording: an owner dropped while this command buffer is recorded
        // is retired with this serial, so it lives until this submission completed.
        let serial = self.next_submission();
        let result = (|| {
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            // SAFETY: the command buffer is not pending (its last submission was waited on);
            // the pool allows resetting individual buffers, and begin resets it implicitly.
            unsafe { self.device.begin_command_buffer(cb, &begin) }
                .check("vkBeginCommandBuffer")?;
            let cmd = Cmd {
                device: &self.device,
                cb,
                split: Some((self, fence)),
            };
            let r = f(&cmd)?;
            // SAFETY: recording state.
            unsafe { self.device.end_command_buffer(cb) }.check("vkEndCommandBuffer")?;
            // SAFETY: the fence is not in use by a pending submission.
            unsafe { self.device.reset_fences(&[fence]) }.check("vkResetFences")?;
            let cbs = [cb];
            let submit = [vk::SubmitInfo::default().command_buffers(&cbs)];
            // SAFETY: the command buffer is executable; the fence is unsignalled.
            unsafe { self.queue_submit(&submit, fence) }?;
            self.wait_fences(&[fence], "a submission")?;
            self.completed(serial);
            Ok(r)
        })();
        let mut slot = self.submit_slot.locked();
        if result.is_ok() && slot.is_none() {
            *slot = Some((cb, fence));
        } else {
            // SAFETY: after a failure (or when another slot is already cached) wait for the
            // device so nothing is pending, then free this command buffer and fence.
            unsafe {
                let _ = self.device.device_wait_idle();
                self.device.destroy_fence(fence, None);
                self.device.free_command_buffers(self.command_pool, &[cb]);
            }
        }
        result
    }

    /// Upload tightly packed texel data into a new sampled image (ends in SHADER_READ_ONLY).
    pub fn create_image_with_data(&self, desc: &super::ImageDesc, data: &[u8]) -> VkResult<Image> {
        let mut desc = *desc;
        desc.usage |= vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED;
        let image = self.create_image(&desc)?;
        self.upload_image(image, data)
    }

    /// `create_image_with_data` for a 2D-array image (`create_array_image`); `data` holds
    /// the layers one after the other.
    pub fn create_array_image_with_data(
        &self,
        desc: &super::ImageDesc,
        layers: u32,
        data: &[u8],
    ) -> VkResult<Image> {
        let mut desc = *desc;
        desc.usage |= vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED;
        let image = self.create_array_image(&desc, layers)?;
        self.upload_image(image, data)
    }

    /// Copy `data` into every layer of a fresh image and leave it in SHADER_READ_ONLY.
    fn upload_image(&self, image: Image, data: &[u8]) -> VkResult<Image> {
        let staging =
            self.create_buffer_with_data("staging", data, vk::BufferUsageFlags::TRANSFER_SRC)?;
        self.record_and_submit(|cmd| {
            cmd.image_barrier(
                &image,
                (Layout::UNDEFINED, Layout::TRANSFER_DST_OPTIMAL),
                (Stage::TOP_OF_PIPE, Access::empty()),
                (Stage::TRANSFER, Access::TRANSFER_WRITE),
            );
            cmd.copy_buffer_to_image(&staging, &image);
            cmd.image_barrier(
                &image,
                (
                    Layout::TRANSFER_DST_OPTIMAL,
                    Layout::SHADER_READ_ONLY_OPTIMAL,
                ),
                (Stage::TRANSFER, Access::TRANSFER_WRITE),
                (
                    Stage::FRAGMENT_SHADER | Stage::COMPUTE_SHADER,
                    Access::SHADER_READ,
                ),
            );
            Ok(())
        })?;
        Ok(image)
    }

    /// Move fresh colour images into GENERAL layout (where compute passes keep their
    /// storage images) and fill them with `value`, ready for shader reads and writes.
    pub fn init_general_images(&self, images: &[&Image], value: [f32; 4]) -> VkResult<()> {
        self.record_and_submit(|cmd| {
            for img in images {
                cmd.image_barrier(
                    img,
                    (Layout::UNDEFINED, Layout::GENERAL),
                    (Stage::TOP_OF_PIPE, Access::empty()),
                    (Stage::TRANSFER, Access::TRANSFER_WRITE),
                );
                cmd.clear_color_general(img, value);
                cmd.image_barrier(
                    img,
                    (Layout::GENERAL, Layout::GENERAL),
                    (Stage::TRANSFER, Access::TRANSFER_WRITE),
                    (
                        Stage::COMPUTE_SHADER | Stage::FRAGMENT_SHADER,
                        Access::SHADER_READ | Access::SHADER_WRITE,
                    ),
                );
            }
            Ok(())
        })
    }

    /// A host-readable buffer big enough for `image` (bytes per texel given).
    pub fn create_readback_buffer(&self, image: &Image, bytes_per_texel: u64) -> VkResult<Buffer> {
        let size = image.extent.width as u64
            * image.extent.height as u64
            * image.layers as u64
            * bytes_per_texel;
        self.create_buffer(
            "readback",
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )
    }
}
