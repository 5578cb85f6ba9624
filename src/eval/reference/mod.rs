//! CPU ground-truth renderers the GPU passes are measured against.

pub mod ao;
pub mod bvh;
pub mod groundtruth;
