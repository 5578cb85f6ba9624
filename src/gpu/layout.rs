//! The shapes the context keeps of what it made: descriptor-set-layout bindings, pipeline
//! layouts' signatures (Vulkan's compatibility) and the compute-pipeline memo's key.

use ash::vk;

/// An identically defined pipeline layout (Vulkan's layout compatibility): per set its
/// (binding, descriptor type, stages), and the push-constant bytes.
pub(super) type LayoutSignature = (Vec<Vec<(u32, i32, u32)>>, u32);
/// A compute pipeline's memo key: its SPIR-V (address and length of the static words) and
/// its layout's signature.
pub(super) type MemoKey = (usize, usize, LayoutSignature);

/// One descriptor-set-layout binding.
#[derive(Clone, Copy, Debug)]
pub struct DescriptorBinding {
    pub binding: u32,
    pub ty: vk::DescriptorType,
    pub stages: vk::ShaderStageFlags,
}
