//! Render passes, framebuffers, samplers, descriptor sets and pipelines from small
//! declarative descriptions.

use super::layout::DescriptorBinding;
use super::retire::{Handle, Owned};
use super::shader::{check_pipeline_layout, check_writes, set_bindings};
use super::Locked;
use super::{Bind, Check, Context, Shader, VkError, VkResult};
use ash::vk;
use std::ffi::CStr;

/// One subpass: which attachments (indices into the render pass) it writes and reads.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SubpassDesc {
    pub colors: Vec<u32>,
    pub inputs: Vec<u32>,
    pub depth: Option<u32>,
}

#[derive(Clone, Debug)]
pub struct RenderPassDesc {
    pub attachments: Vec<vk::AttachmentDescription>,
    pub subpasses: Vec<SubpassDesc>,
    /// Who touches the attachments outside the render pass; the subpass dependencies
    /// are derived from it and the subpasses (`RenderPassDesc::dependencies`).
    pub external: External,
}

/// Who uses a render pass's attachments outside it.
#[derive(Clone, Copy, Debug)]
pub struct External {
    /// Stages that read the attachments before the pass (the previous frame's readers):
    /// the pass's writes wait for them (write after read).
    pub readers_before: vk::PipelineStageFlags,
    /// Stages and accesses that read the attachments after the pass.
    pub readers_after: (vk::PipelineStageFlags, vk::AccessFlags),
    /// Earlier writes of attachments the pass loads (load op LOAD: the overlay drawn over
    /// the composite): the pass's attachment reads and writes wait for them. Empty for
    /// passes that clear or overwrite their attachments.
    pub writers_before: (vk::PipelineStageFlags, vk::AccessFlags),
}

impl RenderPassDesc {
    /// The subpass dependencies, from what each subpass writes (colour and depth
    /// attachments) and reads (input attachments):
    /// - external → each writing subpass: after `readers_before` (write after read) and
    ///   `writers_before` (a loaded attachment: its reads too wait for those writes);
    /// - subpass i → a later subpass j that reads i's output as an input attachment:
    ///   attachment writes before input-attachment reads, by region (the same pixel);
    /// - each writing subpass → external: its writes before `readers_after`.
    pub fn dependencies(&self) -> Vec<vk::SubpassDependency> {
        use vk::AccessFlags as A;
        use vk::PipelineStageFlags as S;
        let writes = |s: &SubpassDesc| {
            let mut w = (S::empty(), A::empty(), A::empty());
            if !s.colors.is_empty() {
                w.0 |= S::COLOR_ATTACHMENT_OUTPUT;
                w.1 |= A::COLOR_ATTACHMENT_WRITE;
            }
            if s.depth.is_some() {
                w.0 |= S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS;
                w.1 |= A::DEPTH_STENCIL_ATTACHMENT_WRITE;
                w.2 |= A::DEPTH_STENCIL_ATTACHMENT_READ;
            }
            w
        };
        let dep = |src, dst, (ss, sa), (ds, da), flags| vk::SubpassDependency {
            src_subpass: src,
            dst_subpass: dst,
            src_stage_mask: ss,
            dst_stage_mask: ds,
            src_access_mask: sa,
            dst_access_mask: da,
            dependency_flags: flags,
        };
        let none = vk::DependencyFlags::empty();
        let ext = vk::SUBPASS_EXTERNAL;
        let mut v = Vec::new();
        for (i, s) in self.subpasses.iter().enumerate() {
            let (stages, access, test_reads) = writes(s);
            if !stages.is_empty() {
                let (wstages, waccess) = self.external.writers_before;
                let before = (self.external.readers_before | wstages, waccess);
                let loads = if waccess.is_empty() || s.colors.is_empty() {
                    A::empty()
                } else {
                    A::COLOR_ATTACHMENT_READ
                };
                v.push(dep(
                    ext,
                    i as u32,
                    before,
                    (stages, access | test_reads | loads),
                    none,
                ));
            }
        }
        for (j, s) in self.subpasses.iter().enumerate() {
            for (i, earlier) in self.subpasses[..j].iter().enumerate() {
                // Only the kinds of attachment that j reads.
                let read = SubpassDesc {
                    colors: earlier
                        .colors
                        .iter()
                        .copied()
                        .filter(|a| s.inputs.contains(a))
                        .collect(),
                    inputs: vec![],
                    depth: earlier.depth.filter(|a| s.inputs.contains(a)),
                };
                let (stages, access, _) = writes(&read);
                if !stages.is_empty() {
                    let reads = (S::FRAGMENT_SHADER, A::INPUT_ATTACHMENT_READ);
                    v.push(dep(
                        i as u32,
                        j as u32,
                        (stages, access),
                        reads,
                        vk::DependencyFlags::BY_REGION,
                    ));
                }
            }
        }
        for (i, s) in self.subpasses.iter().enumerate() {
            let (stages, access, _) = writes(s);
            if !stages.is_empty() {
                v.push(dep(
                    i as u32,
                    ext,
                    (stages, access),
                    self.external.readers_after,
                    none,
                ));
            }
        }
        v
    }
}

/// A colour target cleared when the pass begins and left for shaders to sample (the
/// G-buffer's and the RSM's).
pub fn cleared_for_sampling(format: vk::Format) -> vk::AttachmentDescription {
    attachment(
        format,
        vk::AttachmentLoadOp::CLEAR,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    )
}

/// A target whose every pixel the pass writes, left to be copied out (the composite's).
pub fn written_for_copy(format: vk::Format) -> vk::AttachmentDescription {
    attachment(
        format,
        vk::AttachmentLoadOp::DONT_CARE,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
    )
}

/// A single-sample attachment that starts UNDEFINED (contents discarded or cleared by
/// `load`), is stored, and ends in `final_layout`.
pub fn attachment(
    format: vk::Format,
    load: vk::AttachmentLoadOp,
    final_layout: vk::ImageLayout,
) -> vk::AttachmentDescription {
    vk::AttachmentDescription::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(load)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(final_layout)
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VertexLayout {
    /// No vertex buffers (full-screen triangle).
    None,
    /// Position only (location 0) from `scene::Vertex`.
    PositionOnly,
    /// `scene::Vertex`: position, normal, uv (locations 0-2).
    Full,
}

#[derive(Clone, Debug)]
pub struct GraphicsPipelineDesc<'a> {
    pub name: &'a str,
    pub vertex: &'a Shader,
    pub fragment: Option<&'a Shader>,
    pub vertex_layout: VertexLayout,
    pub layout: vk::PipelineLayout,
    pub render_pass: vk::RenderPass,
    pub subpass: u32,
    pub color_attachments: u32,
    pub depth_test: bool,
    pub depth_write: bool,
    /// Reversed Z (near = 1, far = 0): the depth test passes GREATER instead of LESS.
    pub reversed_z: bool,
    /// (constant factor, slope factor): rasterizer depth bias, for shadow maps.
    pub depth_bias: Option<(f32, f32)>,
    pub cull_mode: vk::CullModeFlags,
}

impl<'a> GraphicsPipelineDesc<'a> {
    /// A full-screen pass: `fullscreen.vert`'s triangle and `fragment`, no vertex input,
    /// depth or culling.
    pub fn fullscreen(
        name: &'a str,
        fragment: &'a Shader,
        layout: vk::PipelineLayout,
        (render_pass, subpass): (vk::RenderPass, u32),
        color_attachments: u32,
    ) -> Self {
        GraphicsPipelineDesc {
            name,
            vertex: &crate::shaders::FULLSCREEN_VERT,
            fragment: Some(fragment),
            vertex_layout: VertexLayout::None,
            layout,
            render_pass,
            subpass,
            color_attachments,
            depth_test: false,
            depth_write: false,
            reversed_z: false,
            depth_bias: None,
            cull_mode: vk::CullModeFlags::NONE,
        }
    }
}

#[derive(Clone, Debug)]
pub struct ComputePipelineDesc<'a> {
    pub name: &'a str,
    pub shader: &'a Shader,
    pub layout: vk::PipelineLayout,
}

const MAIN: &CStr = c"main";
const VERTEX_STRIDE: u32 = 32; // scene::Vertex: 3 + 3 + 2 floats

impl Context {
    pub fn create_render_pass(&self, desc: &RenderPassDesc) -> VkResult<Owned<vk::RenderPass>> {
        let layout_of = |i: u32, depth: bool| vk::AttachmentReference {
            attachment: i,
            layout: if depth {
                vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
            } else {
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
            },
        };
        let refs: Vec<_> = desc
            .subpasses
            .iter()
            .map(|s| {
                let colors: Vec<_> = s.colors.iter().map(|&i| layout_of(i, false)).collect();
                let inputs: Vec<_> = s
                    .inputs
                    .iter()
                    .map(|&i| vk::AttachmentReference {
                        attachment: i,
                        layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    })
                    .collect();
                let depth = s.depth.map(|i| layout_of(i, true));
                (colors, inputs, depth)
            })
            .collect();
        let subpasses: Vec<_> = refs
            .iter()
            .map(|(c, i, d)| {
                let mut sp = vk::SubpassDescription::default()
                    .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
                    .color_attachments(c)
                    .input_attachments(i);
                if let Some(d) = d {
                    sp = sp.depth_stencil_attachment(d);
                }
                sp
            })
            .collect();
        let dependencies = desc.dependencies();
        let info = vk::RenderPassCreateInfo::default()
            .attachments(&desc.attachments)
            .subpasses(&subpasses)
            .dependencies(&dependencies);
        // SAFETY: all arrays referenced by `info` are locals alive for the call.
        self.counted(
            unsafe { self.device.create_render_pass(&info, None) }.check("vkCreateRenderPass"),
        )
    }

    pub fn create_framebuffer(
        &self,
        render_pass: vk::RenderPass,
        views: &[vk::ImageView],
        extent: vk::Extent2D,
    ) -> VkResult<Owned<vk::Framebuffer>> {
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass)
            .attachments(views)
            .width(extent.width)
            .height(extent.height)
            .layers(1);
        // SAFETY: views and render pass are valid and compatible (caller's contract).
        self.counted(
            unsafe { self.device.create_framebuffer(&info, None) }.check("vkCreateFramebuffer"),
        )
    }

    /// Nearest or linear sampler, clamp to edge; `compare` makes a shadow sampler.
    pub fn create_sampler(
        &self,
        linear: bool,
        compare: bool,
        repeat: bool,
    ) -> VkResult<Owned<vk::Sampler>> {
        let filter = if linear {
            vk::Filter::LINEAR
        } else {
            vk::Filter::NEAREST
        };
        let mode = if repeat {
            vk::SamplerAddressMode::REPEAT
        } else {
            vk::SamplerAddressMode::CLAMP_TO_EDGE
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(mode)
            .address_mode_v(mode)
            .address_mode_w(mode)
            .max_lod(0.0)
            .compare_enable(compare)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL);
        // SAFETY: valid device and create info.
        self.counted(unsafe { self.device.create_sampler(&info, None) }.check("vkCreateSampler"))
    }

    /// A set layout with exactly the bindings `shaders` declare in set `set` (their
    /// union), each visible to the stages that declare it.
    pub fn create_set_layout_for(
        &self,
        shaders: &[&Shader],
        set: u32,
    ) -> VkResult<Owned<vk::DescriptorSetLayout>> {
        self.create_set_layout(&set_bindings(shaders, set)?)
    }

    /// A set layout from an explicit binding list (sets that several unrelated
    /// pipelines share: the frame uniforms, the materials). Pipeline layouts that use it
    /// are still checked against their shaders.
    pub fn create_set_layout(
        &self,
        bindings: &[DescriptorBinding],
    ) -> VkResult<Owned<vk::DescriptorSetLayout>> {
        let b: Vec<_> = bindings
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(b.ty)
                    .descriptor_count(1)
                    .stage_flags(b.stages)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&b);
        // SAFETY: valid device; `b` outlives the call.
        let layout = self.counted(
            unsafe { self.device.create_descriptor_set_layout(&info, None) }
                .check("vkCreateDescriptorSetLayout"),
        )?;
        self.set_layouts
            .locked()
            .insert(layout.raw(), bindings.to_vec());
        Ok(layout)
    }

    fn set_layout_bindings(&self, layout: vk::DescriptorSetLayout) -> Vec<DescriptorBinding> {
        self.set_layouts
            .locked()
            .get(&layout)
            .cloned()
            .unwrap_or_default()
    }

    /// A pipeline layout of `sets` and a push-constant range of `push_constant_bytes`,
    /// checked against every shader that will use it (`shader::check_pipeline_layout`).
    pub fn create_pipeline_layout(
        &self,
        shaders: &[&Shader],
        sets: &[vk::DescriptorSetLayout],
        push_constant_bytes: u32,
    ) -> VkResult<Owned<vk::PipelineLayout>> {
        let bindings: Vec<Vec<DescriptorBinding>> =
            sets.iter().map(|&l| self.set_layout_bindings(l)).collect();
        let refs: Vec<&[DescriptorBinding]> = bindings.iter().map(|b| &b[..]).collect();
        check_pipeline_layout(shaders, &refs, push_constant_bytes)?;
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::ALL_GRAPHICS | vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: push_constant_bytes,
        }];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(sets)
            .push_constant_ranges(if push_constant_bytes > 0 {
                &ranges[..]
            } else {
                &[]
            });
        // SAFETY: valid device and set layouts.
        let layout = self.counted(
            unsafe { self.device.create_pipeline_layout(&info, None) }
                .check("vkCreatePipelineLayout"),
        )?;
        let signature = bindings
            .iter()
            .map(|set| {
                set.iter()
                    .map(|b| (b.binding, b.ty.as_raw(), b.stages.as_raw()))
                    .collect()
            })
            .collect();
        self.pipeline_layouts
            .locked()
            .insert(layout.raw(), (signature, push_constant_bytes));
        Ok(layout)
    }

    /// A descriptor pool sized for `max_sets` sets of mixed types.
    pub fn create_descriptor_pool(&self, max_sets: u32) -> VkResult<Owned<vk::DescriptorPool>> {
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: max_sets * 2,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: max_sets * 8,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::INPUT_ATTACHMENT,
                descriptor_count: max_sets * 8,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_IMAGE,
                descriptor_count: max_sets * 8,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: max_sets * 8,
            },
        ];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(max_sets)
            .pool_sizes(&sizes);
        // SAFETY: valid device and create info.
        self.counted(
            unsafe { self.device.create_descriptor_pool(&info, None) }
                .check("vkCreateDescriptorPool"),
        )
    }

    pub fn allocate_set(
        &self,
        pool: vk::DescriptorPool,
        layout: vk::DescriptorSetLayout,
    ) -> VkResult<vk::DescriptorSet> {
        let layouts = [layout];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: valid pool and layout.
        let sets = unsafe { self.device.allocate_descriptor_sets(&info) }
            .check("vkAllocateDescriptorSets")?;
        // A set is freed with its pool (owned by the caller), also after an injected
        // failure.
        self.injected_object_failure("descriptor set")?;
        Ok(sets[0])
    }

    /// Write every binding of `set` (allocated with `layout`) in one update: `binds`
    /// must cover the layout's bindings exactly, each with a resource of its type
    /// (`shader::check_writes`); `what` names the set in the error.
    pub fn write_set(
        &self,
        what: &str,
        layout: vk::DescriptorSetLayout,
        set: vk::DescriptorSet,
        binds: &[(u32, Bind)],
    ) -> VkResult<()> {
        let types: Vec<(u32, vk::DescriptorType)> =
            binds.iter().map(|(b, r)| (*b, r.ty())).collect();
        check_writes(what, &self.set_layout_bindings(layout), &types)?;
        let images: Vec<[vk::DescriptorImageInfo; 1]> = binds
            .iter()
            .map(|(_, r)| {
                let (image, sampler, layout) = match *r {
                    Bind::Sampled(i, s) => (i, s, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                    Bind::SampledGeneral(i, s) => (i, s, vk::ImageLayout::GENERAL),
                    Bind::Storage(i) => (i, vk::Sampler::null(), vk::ImageLayout::GENERAL),
                    Bind::Input(i) => (
                        i,
                        vk::Sampler::null(),
                        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    ),
                    Bind::StorageBuffer(_) | Bind::Uniform(_) => {
                        return [vk::DescriptorImageInfo::default()]
                    }
                };
                [vk::DescriptorImageInfo {
                    sampler,
                    image_view: image.view,
                    image_layout: layout,
                }]
            })
            .collect();
        let buffers: Vec<[vk::DescriptorBufferInfo; 1]> = binds
            .iter()
            .map(|(_, r)| {
                let buffer = match *r {
                    Bind::StorageBuffer(b) | Bind::Uniform(b) => b.buffer,
                    _ => vk::Buffer::null(),
                };
                [vk::DescriptorBufferInfo {
                    buffer,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }]
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = binds
            .iter()
            .enumerate()
            .map(|(k, (binding, r))| {
                let w = vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(*binding)
                    .descriptor_type(r.ty());
                match r {
                    Bind::StorageBuffer(_) | Bind::Uniform(_) => w.buffer_info(&buffers[k]),
                    _ => w.image_info(&images[k]),
                }
            })
            .collect();
        // SAFETY: the set is not in use by a pending command buffer (written at setup);
        // the infos outlive the call.
        unsafe { self.device.update_descriptor_sets(&writes, &[]) };
        Ok(())
    }

    fn shader_module(&self, name: &str, spv: &[u8]) -> VkResult<vk::ShaderModule> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spv)).map_err(|source| {
            VkError::Spirv {
                name: name.to_string(),
                source,
            }
        })?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by glslang in build.rs.
        let module = unsafe { self.device.create_shader_module(&info, None) }
            .check("vkCreateShaderModule")?;
        // Modules live only until their pipeline exists, so they are not owners; an
        // injected failure destroys this one again.
        if let Err(e) = self.injected_object_failure("shader module") {
            // SAFETY: the module was never used.
            unsafe { self.device.destroy_shader_module(module, None) };
            return Err(e);
        }
        Ok(module)
    }

    pub fn create_graphics_pipeline(
        &self,
        d: &GraphicsPipelineDesc,
    ) -> VkResult<Owned<vk::Pipeline>> {
        let vs = self.shader_module(d.name, d.vertex.spv)?;
        let fs = match d.fragment {
            Some(f) => match self.shader_module(d.name, f.spv) {
                Ok(m) => Some(m),
                Err(e) => {
                    // SAFETY: the module is unused.
                    unsafe { self.device.destroy_shader_module(vs, None) };
                    return Err(e);
                }
            },
            None => None,
        };
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs)
            .name(MAIN)];
        if let Some(fs) = fs {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(fs)
                    .name(MAIN),
            );
        }
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: VERTEX_STRIDE,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attrs = [
            vk::VertexInputAttributeDescription {
                location: 0,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 0,
            },
            vk::VertexInputAttributeDescription {
                location: 1,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 12,
            },
            vk::VertexInputAttributeDescription {
                location: 2,
                binding: 0,
                format: vk::Format::R32G32_SFLOAT,
                offset: 24,
            },
        ];
        let vertex_input = match d.vertex_layout {
            VertexLayout::None => vk::PipelineVertexInputStateCreateInfo::default(),
            VertexLayout::PositionOnly => vk::PipelineVertexInputStateCreateInfo::default()
                .vertex_binding_descriptions(&bindings)
                .vertex_attribute_descriptions(&attrs[..1]),
            VertexLayout::Full => vk::PipelineVertexInputStateCreateInfo::default()
                .vertex_binding_descriptions(&bindings)
                .vertex_attribute_descriptions(&attrs),
        };
        let ia = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let vp = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let mut rs = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(d.cull_mode)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        if let Some((constant, slope)) = d.depth_bias {
            rs = rs
                .depth_bias_enable(true)
                .depth_bias_constant_factor(constant)
                .depth_bias_slope_factor(slope);
        }
        let ms = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let ds = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(d.depth_test)
            .depth_write_enable(d.depth_write)
            .depth_compare_op(if d.reversed_z {
                vk::CompareOp::GREATER
            } else {
                vk::CompareOp::LESS
            });
        let blend: Vec<_> = (0..d.color_attachments)
            .map(|_| {
                vk::PipelineColorBlendAttachmentState::default()
                    .color_write_mask(vk::ColorComponentFlags::RGBA)
            })
            .collect();
        let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
        let dynamic = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dyn_info = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&ia)
            .viewport_state(&vp)
            .rasterization_state(&rs)
            .multisample_state(&ms)
            .depth_stencil_state(&ds)
            .color_blend_state(&cb)
            .dynamic_state(&dyn_info)
            .layout(d.layout)
            .render_pass(d.render_pass)
            .subpass(d.subpass);
        let started = std::time::Instant::now();
        // SAFETY: every state struct referenced by `info` is a local alive for the call;
        // modules are destroyed after creation (allowed once the pipeline exists).
        let result = unsafe {
            let r = self
                .device
                .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None);
            log::debug!(
                "pipeline {}: created in {:.1} ms",
                d.name,
                started.elapsed().as_secs_f64() * 1e3
            );
            self.device.destroy_shader_module(vs, None);
            if let Some(fs) = fs {
                self.device.destroy_shader_module(fs, None);
            }
            r
        };
        match result {
            Ok(p) => self.own(p[0]),
            Err((_, e)) => Err(VkError::Call {
                call: "vkCreateGraphicsPipelines",
                result: e,
            }),
        }
    }

    pub fn create_compute_pipeline(
        &self,
        d: &ComputePipelineDesc,
    ) -> VkResult<Owned<vk::Pipeline>> {
        if d.shader.stage != vk::ShaderStageFlags::COMPUTE {
            return Err(VkError::Interface(format!(
                "{}: {} is not a compute shader",
                d.name, d.shader.file
            )));
        }
        let signature = self.pipeline_layouts.locked().get(&d.layout).cloned();
        let key = signature.map(|sig| (d.shader.spv.as_ptr() as usize, d.shader.spv.len(), sig));
        if let Some(k) = &key {
            let memo = self.compute_memo.locked();
            if let Some(&p) = memo.get(k) {
                // Compatible with `d.layout` (identically defined), owned by the memo.
                self.count_memoized_pipeline();
                return Ok(Owned::shared(p));
            }
        }
        let module = self.shader_module(d.name, d.shader.spv)?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(MAIN);
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(d.layout);
        let started = std::time::Instant::now();
        // SAFETY: valid module and layout; the module is destroyed after creation.
        let result = unsafe {
            let r = self
                .device
                .create_compute_pipelines(vk::PipelineCache::null(), &[info], None);
            log::debug!(
                "pipeline {} ({}): created in {:.1} ms",
                d.name,
                d.shader.file,
                started.elapsed().as_secs_f64() * 1e3
            );
            self.device.destroy_shader_module(module, None);
            r
        };
        let p = match result {
            Ok(p) => p[0],
            Err((_, e)) => {
                return Err(VkError::Call {
                    call: "vkCreateComputePipelines",
                    result: e,
                })
            }
        };
        match key {
            // Into the memo (the context destroys it), unless fault injection says this
            // creation fails: then it is an owned object, retired at once.
            Some(k) => {
                if let Err(e) = self.injected_object_failure(<vk::Pipeline as Handle>::WHAT) {
                    self.count_objects(1);
                    // Retired: destroyed at the next collection.
                    drop(Owned::new(p, &self.bin));
                    return Err(e);
                }
                self.compute_memo.locked().insert(k, p);
                Ok(Owned::shared(p))
            }
            None => self.own(p),
        }
    }
}

impl Context {
    /// Own a successfully created object (counted in `live_object_count`).
    fn counted<H: Handle>(&self, r: VkResult<H>) -> VkResult<Owned<H>> {
        r.and_then(|h| self.own(h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::AccessFlags as A;
    use vk::PipelineStageFlags as S;

    /// The G-buffer's render pass (4 colour targets + depth, then the lighting subpass
    /// reading them as input attachments): the derived dependencies are the five that
    /// gbuffer.rs listed by hand before.
    #[test]
    fn dependencies_of_the_deferred_render_pass() {
        let readers = S::FRAGMENT_SHADER | S::COMPUTE_SHADER;
        let att = |f| attachment(f, vk::AttachmentLoadOp::CLEAR, vk::ImageLayout::GENERAL);
        let desc = RenderPassDesc {
            attachments: vec![att(vk::Format::R8G8B8A8_UNORM); 6],
            subpasses: vec![
                SubpassDesc {
                    colors: vec![0, 1, 2, 3],
                    inputs: vec![],
                    depth: Some(4),
                },
                SubpassDesc {
                    colors: vec![5],
                    inputs: vec![0, 1, 2, 3],
                    depth: None,
                },
            ],
            external: External {
                readers_before: readers,
                readers_after: (readers, A::SHADER_READ),
                writers_before: (S::empty(), A::empty()),
            },
        };
        let attachments =
            S::COLOR_ATTACHMENT_OUTPUT | S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS;
        let key = |d: &vk::SubpassDependency| {
            (
                d.src_subpass,
                d.dst_subpass,
                d.src_stage_mask,
                d.dst_stage_mask,
                d.src_access_mask,
                d.dst_access_mask,
                d.dependency_flags,
            )
        };
        let got: Vec<_> = desc.dependencies().iter().map(key).collect();
        let ext = vk::SUBPASS_EXTERNAL;
        let none = vk::DependencyFlags::empty();
        let writes = A::COLOR_ATTACHMENT_WRITE | A::DEPTH_STENCIL_ATTACHMENT_WRITE;
        let want = vec![
            (
                ext,
                0,
                readers,
                attachments,
                A::empty(),
                writes | A::DEPTH_STENCIL_ATTACHMENT_READ,
                none,
            ),
            (
                ext,
                1,
                readers,
                S::COLOR_ATTACHMENT_OUTPUT,
                A::empty(),
                A::COLOR_ATTACHMENT_WRITE,
                none,
            ),
            (
                0,
                1,
                S::COLOR_ATTACHMENT_OUTPUT,
                S::FRAGMENT_SHADER,
                A::COLOR_ATTACHMENT_WRITE,
                A::INPUT_ATTACHMENT_READ,
                vk::DependencyFlags::BY_REGION,
            ),
            (0, ext, attachments, readers, writes, A::SHADER_READ, none),
            (
                1,
                ext,
                S::COLOR_ATTACHMENT_OUTPUT,
                readers,
                A::COLOR_ATTACHMENT_WRITE,
                A::SHADER_READ,
                none,
            ),
        ];
        assert_eq!(got, want);
    }
}
