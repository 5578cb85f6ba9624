//! Images and buffers, every one backed by gpu-allocator. Dropping one retires it to the
//! context's deletion queue (`gpu::retire`), which destroys it once the GPU is done.

use super::retire::{Bin, Dead, Owned};
use super::Locked;
use super::{Check, Context, VkError, VkResult};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

#[derive(Clone, Copy, Debug)]
pub struct ImageDesc {
    pub name: &'static str,
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
}

pub struct Image {
    pub name: &'static str,
    pub image: vk::Image,
    /// A view of every layer: TYPE_2D for `create_image`, TYPE_2D_ARRAY for
    /// `create_array_image` (also with one layer).
    pub view: vk::ImageView,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub aspect: vk::ImageAspectFlags,
    /// Array layers (1 for `create_image`).
    pub layers: u32,
    /// The type of `view`.
    pub view_type: vk::ImageViewType,
    allocation: Option<Allocation>,
    bin: Bin,
}

pub struct Buffer {
    pub buffer: vk::Buffer,
    pub size: u64,
    allocation: Option<Allocation>,
    bin: Bin,
}

impl Drop for Image {
    fn drop(&mut self) {
        self.bin.retire(Dead::Image {
            image: self.image,
            view: self.view,
            allocation: self.allocation.take(),
        });
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        self.bin.retire(Dead::Buffer {
            buffer: self.buffer,
            allocation: self.allocation.take(),
        });
    }
}

fn is_depth(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::D24_UNORM_S8_UINT
    )
}

impl Context {
    /// A 2D image with one mip level and a view of its whole aspect.
    pub fn create_image(&self, desc: &ImageDesc) -> VkResult<Image> {
        self.create_layered_image(desc, 1, vk::ImageViewType::TYPE_2D)
    }

    /// A 2D-array image of `layers` layers (one mip level) and a TYPE_2D_ARRAY view of all
    /// of them (sampled as `sampler2DArray`; `create_layer_view` gives one layer as a
    /// render target).
    pub fn create_array_image(&self, desc: &ImageDesc, layers: u32) -> VkResult<Image> {
        let max = self.limits.max_image_array_layers;
        if layers == 0 || layers > max {
            return Err(VkError::Unsupported(format!(
                "image {}: {layers} layers is outside 1..={max} (maxImageArrayLayers)",
                desc.name
            )));
        }
        self.create_layered_image(desc, layers, vk::ImageViewType::TYPE_2D_ARRAY)
    }

    fn create_layered_image(
        &self,
        desc: &ImageDesc,
        layers: u32,
        view_type: vk::ImageViewType,
    ) -> VkResult<Image> {
        if desc.width == 0 || desc.height == 0 {
            return Err(VkError::Unsupported(format!(
                "image {}: zero size {}x{}",
                desc.name, desc.width, desc.height
            )));
        }
        let max = self.limits.max_image_dimension2_d;
        if desc.width > max || desc.height > max {
            return Err(VkError::Unsupported(format!(
                "image {}: {}x{} exceeds the device limit maxImageDimension2D = {max}",
                desc.name, desc.width, desc.height
            )));
        }
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(layers)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        self.collect();
        // SAFETY: valid device and create info.
        let image = unsafe { self.device.create_image(&info, None) }.check("vkCreateImage")?;
        // SAFETY: `image` was just created from this device.
        let reqs = unsafe { self.device.get_image_memory_requirements(image) };
        let alloc = self.allocate_and_bind(
            desc.name,
            reqs,
            MemoryLocation::GpuOnly,
            false,
            // SAFETY: memory satisfies `reqs`; the image is not yet bound.
            |memory, offset| unsafe { self.device.bind_image_memory(image, memory, offset) },
            "vkBindImageMemory",
            // SAFETY: the image is unused (and unbound, or its binding failed).
            || unsafe { self.device.destroy_image(image, None) },
        )?;
        let aspect = if is_depth(desc.format) {
            vk::ImageAspectFlags::DEPTH
        } else {
            vk::ImageAspectFlags::COLOR
        };
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(view_type)
            .format(desc.format)
            .subresource_range(self::layers(aspect, 0, layers));
        // SAFETY: valid image with bound memory.
        let view = match unsafe { self.device.create_image_view(&view_info, None) } {
            Ok(v) => v,
            Err(result) => {
                // SAFETY: the image is unused.
                unsafe { self.device.destroy_image(image, None) };
                self.free_allocation(alloc);
                return Err(VkError::Call {
                    call: "vkCreateImageView",
                    result,
                });
            }
        };
        self.count_objects(2);
        Ok(Image {
            name: desc.name,
            image,
            view,
            format: desc.format,
            extent: vk::Extent2D {
                width: desc.width,
                height: desc.height,
            },
            aspect,
            layers,
            view_type,
            allocation: Some(alloc),
            bin: self.bin.clone(),
        })
    }

    /// A TYPE_2D view of array layer `layer` of `img` (a framebuffer attachment that
    /// renders into that layer). Keep it no longer than the image.
    pub fn create_layer_view(&self, img: &Image, layer: u32) -> VkResult<Owned<vk::ImageView>> {
        if layer >= img.layers {
            return Err(VkError::Unsupported(format!(
                "image {}: layer {layer} of {}",
                img.name, img.layers
            )));
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(img.image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(img.format)
            .subresource_range(layers(img.aspect, layer, 1));
        // SAFETY: valid image with bound memory; `layer` is one of its layers.
        let v = unsafe { self.device.create_image_view(&view_info, None) }
            .check("vkCreateImageView")?;
        self.own(v)
    }

    fn free_allocation(&self, a: Allocation) {
        let _ = self.allocator.locked().free(a);
    }

    /// Memory for a new image or buffer (`linear`), bound to it by `bind`. On failure
    /// (an injected one included) `destroy` frees the object, the memory is given back and
    /// the error returned, so nothing is left behind.
    #[allow(clippy::too_many_arguments)]
    fn allocate_and_bind(
        &self,
        name: &'static str,
        requirements: vk::MemoryRequirements,
        location: MemoryLocation,
        linear: bool,
        bind: impl FnOnce(vk::DeviceMemory, u64) -> Result<(), vk::Result>,
        bind_call: &'static str,
        destroy: impl FnOnce(),
    ) -> VkResult<Allocation> {
        let alloc = self.injected_alloc_failure(name).and_then(|()| {
            self.allocator
                .locked()
                .allocate(&AllocationCreateDesc {
                    name,
                    requirements,
                    location,
                    linear,
                    allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                })
                .map_err(VkError::from)
        });
        let alloc = match alloc {
            Ok(a) => a,
            Err(e) => {
                destroy();
                return Err(e);
            }
        };
        // SAFETY: the handle of a live allocation, bound once and freed only with it (the
        // caller's `bind` states why binding is sound).
        let memory = unsafe { alloc.memory() };
        if let Err(e) = bind(memory, alloc.offset()).check(bind_call) {
            destroy();
            self.free_allocation(alloc);
            return Err(e);
        }
        Ok(alloc)
    }

    /// A buffer; `host_visible` buffers are persistently mapped (CpuToGpu / GpuToCpu).
    /// A device-local storage buffer of counters: cleared by a fill, counted into by
    /// shader atomics, copied out for the host.
    pub fn create_counter_buffer(&self, name: &'static str, size: u64) -> VkResult<Buffer> {
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER
            | vk::BufferUsageFlags::TRANSFER_DST
            | vk::BufferUsageFlags::TRANSFER_SRC;
        self.create_buffer(name, size, usage, MemoryLocation::GpuOnly)
    }

    pub fn create_buffer(
        &self,
        name: &'static str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> VkResult<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        self.collect();
        // SAFETY: valid device and create info.
        let buffer = unsafe { self.device.create_buffer(&info, None) }.check("vkCreateBuffer")?;
        // SAFETY: `buffer` was just created from this device.
        let reqs = unsafe { self.device.get_buffer_memory_requirements(buffer) };
        let alloc = self.allocate_and_bind(
            name,
            reqs,
            location,
            true,
            // SAFETY: memory satisfies `reqs`; the buffer is not yet bound.
            |memory, offset| unsafe { self.device.bind_buffer_memory(buffer, memory, offset) },
            "vkBindBufferMemory",
            // SAFETY: the buffer is unused (and unbound, or its binding failed).
            || unsafe { self.device.destroy_buffer(buffer, None) },
        )?;
        self.count_objects(1);
        Ok(Buffer {
            buffer,
            size,
            allocation: Some(alloc),
            bin: self.bin.clone(),
        })
    }

    /// A host-visible buffer filled with `data`.
    pub fn create_buffer_with_data(
        &self,
        name: &'static str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> VkResult<Buffer> {
        let mut b = self.create_buffer(name, data.len() as u64, usage, MemoryLocation::CpuToGpu)?;
        b.write(0, data)?;
        Ok(b)
    }
}

impl Buffer {
    fn mapped(&self) -> VkResult<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .ok_or_else(|| VkError::Unsupported("buffer is not host-visible".into()))
    }

    /// Copy `data` into the mapped buffer at `offset`.
    pub fn write(&mut self, offset: usize, data: &[u8]) -> VkResult<()> {
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| VkError::Unsupported("buffer is not host-visible".into()))?;
        let end = offset
            .checked_add(data.len())
            .filter(|&e| e <= slice.len())
            .ok_or_else(|| VkError::Unsupported("buffer write out of range".into()))?;
        slice[offset..end].copy_from_slice(data);
        Ok(())
    }

    /// The mapped contents (host-visible buffers; coherent memory from gpu-allocator).
    pub fn read(&self) -> VkResult<&[u8]> {
        let s = self.mapped()?;
        Ok(&s[..(self.size as usize).min(s.len())])
    }
}

/// The images and buffers a constructor makes, gathered so that it can destructure them
/// once it succeeded (if it fails half-way, dropping `Built` retires what it made).
#[derive(Default)]
pub struct Built {
    pub images: Vec<Image>,
    pub buffers: Vec<Buffer>,
}

impl Built {
    /// Keep `img`; returns its index in `images`.
    pub fn image(&mut self, img: Image) -> usize {
        self.images.push(img);
        self.images.len() - 1
    }

    /// Keep `buf`; returns its index in `buffers`.
    pub fn buffer(&mut self, buf: Buffer) -> usize {
        self.buffers.push(buf);
        self.buffers.len() - 1
    }

    /// The images in creation order (for destructuring once construction succeeded).
    pub fn take_images<const N: usize>(&mut self) -> [Image; N] {
        let v = std::mem::take(&mut self.images);
        match <[Image; N]>::try_from(v) {
            Ok(a) => a,
            Err(v) => panic!("Built: {} images, expected {N}", v.len()),
        }
    }

    /// The buffers in creation order.
    pub fn take_buffers<const N: usize>(&mut self) -> [Buffer; N] {
        let v = std::mem::take(&mut self.buffers);
        match <[Buffer; N]>::try_from(v) {
            Ok(a) => a,
            Err(v) => panic!("Built: {} buffers, expected {N}", v.len()),
        }
    }
}

impl Context {
    /// Run a constructor that creates images and buffers into `Built`.
    pub fn build<T>(&self, f: impl FnOnce(&mut Built) -> VkResult<T>) -> VkResult<(T, Built)> {
        let mut b = Built::default();
        let t = f(&mut b)?;
        Ok((t, b))
    }
}

/// Mip 0 of `count` array layers from `first`, of one aspect.
pub(super) fn layers(
    aspect: vk::ImageAspectFlags,
    first: u32,
    count: u32,
) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: first,
        layer_count: count,
    }
}
