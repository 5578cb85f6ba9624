//! The scene on the GPU: one vertex buffer, one index buffer, the material textures and a
//! descriptor set per texture for the G-buffer pass.

use crate::gpu::{Bind, Buffer, Context, Image, ImageDesc, Objects, VkResult};
use crate::scene::Scene;
use crate::shaders;
use crate::shared;
use ash::vk;

pub struct GpuScene {
    pub vertices: Buffer,
    pub indices: Buffer,
    /// Texture images; index `scene.textures.len()` is the 1×1 white default.
    _textures: Vec<Image>,
    pub material_layout: vk::DescriptorSetLayout,
    /// Per submesh: (first index, index count, albedo, texture set).
    pub draws: Vec<Draw>,
    /// The sampler, the material layout and the pool of the texture sets.
    _objects: Objects,
}

#[derive(Clone, Copy, Debug)]
pub struct Draw {
    pub first_index: u32,
    pub index_count: u32,
    pub albedo: [f32; 4],
    pub set: vk::DescriptorSet,
    /// World-space bounds of the submesh (for frustum culling).
    pub bounds_min: glam::Vec3,
    pub bounds_max: glam::Vec3,
}

/// A texture larger than the device's maxImageDimension2D is downscaled (keeping its
/// aspect ratio, triangle filter) to fit, with a warning naming the file and both sizes;
/// None when it fits as it is.
fn fit_texture(t: &crate::scene::Texture, max: u32) -> Option<(u32, u32, Vec<u8>)> {
    if t.width <= max && t.height <= max {
        return None;
    }
    let k = max as f64 / t.width.max(t.height) as f64;
    // Guard: at least one texel per side (a 100000×1 strip stays 1 texel high).
    let w = ((t.width as f64 * k).round() as u32).clamp(1, max);
    let h = ((t.height as f64 * k).round() as u32).clamp(1, max);
    log::warn!(
        "texture {}: {}x{} exceeds the device limit maxImageDimension2D = {max}; \
         downscaled to {w}x{h}",
        t.path.display(),
        t.width,
        t.height
    );
    let img = image::RgbaImage::from_raw(t.width, t.height, t.rgba8.clone())?;
    let small = image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle);
    Some((w, h, small.into_raw()))
}

impl GpuScene {
    pub fn upload(ctx: &Context, scene: &Scene) -> VkResult<GpuScene> {
        // Empty scenes still get valid (tiny) buffers so binding them is legal.
        let vbytes: &[u8] = if scene.vertices.is_empty() {
            &[0u8; 32]
        } else {
            bytemuck::cast_slice(&scene.vertices)
        };
        let ibytes: &[u8] = if scene.indices.is_empty() {
            &[0u8; 4]
        } else {
            bytemuck::cast_slice(&scene.indices)
        };
        let ((), mut built) = ctx.build(|b| {
            b.buffer(ctx.create_buffer_with_data(
                "vertices",
                vbytes,
                vk::BufferUsageFlags::VERTEX_BUFFER,
            )?);
            b.buffer(ctx.create_buffer_with_data(
                "indices",
                ibytes,
                vk::BufferUsageFlags::INDEX_BUFFER,
            )?);
            let max = ctx.limits().max_image_dimension2_d;
            for t in &scene.textures {
                let fitted = fit_texture(t, max);
                let (width, height, rgba8) = match &fitted {
                    Some((w, h, data)) => (*w, *h, &data[..]),
                    None => (t.width, t.height, &t.rgba8[..]),
                };
                b.image(ctx.create_image_with_data(
                    &ImageDesc {
                        name: "albedo texture",
                        width,
                        height,
                        format: vk::Format::R8G8B8A8_SRGB,
                        usage: vk::ImageUsageFlags::SAMPLED,
                    },
                    rgba8,
                )?);
            }
            b.image(ctx.create_image_with_data(
                &ImageDesc {
                    name: "white texture",
                    width: 1,
                    height: 1,
                    format: vk::Format::R8G8B8A8_SRGB,
                    usage: vk::ImageUsageFlags::SAMPLED,
                },
                &[255, 255, 255, 255],
            )?);
            Ok(())
        })?;
        let [vertices, indices] = built.take_buffers();
        let textures = std::mem::take(&mut built.images);
        let mut objects = ctx.objects();
        let sampler = objects.keep(ctx.create_sampler(true, false, true)?);
        // Set 1 of the G-buffer's and the RSM's fragment shaders (their pipeline layouts
        // are checked against both).
        let material_layout =
            objects.keep(ctx.create_set_layout_for(&[&shaders::GBUFFER_FRAG], 1)?);
        let pool = objects.keep(ctx.create_descriptor_pool(textures.len() as u32)?);
        let mut texture_sets = Vec::new();
        for t in &textures {
            let set = ctx.allocate_set(pool, material_layout)?;
            ctx.write_set(
                t.name,
                material_layout,
                set,
                &[(shared::BINDING_ALBEDO_TEXTURE, Bind::Sampled(t, sampler))],
            )?;
            texture_sets.push(set);
        }
        let white = *texture_sets.last().expect("white texture set");
        let draws = scene
            .submeshes
            .iter()
            .filter(|s| s.index_count > 0)
            .map(|s| {
                let m = scene.materials.get(s.material);
                let albedo = m.map(|m| m.albedo).unwrap_or(glam::Vec3::splat(0.8));
                let set = m
                    .and_then(|m| m.texture)
                    .and_then(|t| texture_sets.get(t).copied())
                    .unwrap_or(white);
                Draw {
                    first_index: s.first_index,
                    index_count: s.index_count,
                    albedo: [albedo.x, albedo.y, albedo.z, 1.0],
                    set,
                    bounds_min: s.bounds_min,
                    bounds_max: s.bounds_max,
                }
            })
            .collect();
        Ok(GpuScene {
            vertices,
            indices,
            _textures: textures,
            material_layout,
            draws,
            _objects: objects,
        })
    }

    /// Replace the vertex positions/normals (same topology: vertex count, indices and
    /// submeshes unchanged) and the submeshes' bounds, e.g. after moving an object.
    pub fn update_vertices(&mut self, ctx: &Context, scene: &Scene) -> VkResult<()> {
        let n = self.vertices.size / std::mem::size_of::<crate::scene::Vertex>() as u64;
        if scene.vertices.len() as u64 != n || scene.submeshes.len() < self.draws.len() {
            return Err(crate::gpu::VkError::Unsupported(format!(
                "update_geometry: the scene has {} vertices, the renderer {n}; a new topology needs a new renderer",
                scene.vertices.len()
            )));
        }
        let fresh = ctx.create_buffer_with_data(
            "vertices",
            bytemuck::cast_slice(&scene.vertices),
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        // The old buffer is retired: destroyed once the frames that read it completed.
        self.vertices = fresh;
        let live = scene.submeshes.iter().filter(|s| s.index_count > 0);
        for (d, s) in self.draws.iter_mut().zip(live) {
            d.bounds_min = s.bounds_min;
            d.bounds_max = s.bounds_max;
        }
        Ok(())
    }
}
