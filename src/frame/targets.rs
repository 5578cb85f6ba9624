//! The frame's targets and buffers as the passes see them: looked up by `Res`, an error
//! naming the resource when the settings do not allocate it. What is allocated, and how,
//! is the renderer's (`renderer::targets`, from the passes' declarations).

use super::Res;
use crate::gpu::{Buffer, Image, VkError, VkResult};
use ash::vk;
use std::rc::Rc;

/// Targets, owned here (freed on drop, also when a later allocation failed; shared ones
/// when their last holder drops).
pub struct Targets {
    pub(crate) extent: vk::Extent2D,
    pub(crate) images: Vec<(Res, Rc<Image>)>,
    pub(crate) buffers: Vec<(Res, Rc<Buffer>)>,
}

impl Targets {
    /// Hold `other`'s targets too (the light's, in the screen's), so that lookups find
    /// them here; they are freed when both have dropped them.
    pub fn share(&mut self, other: &Targets) {
        for (r, i) in &other.images {
            if self.image(*r).is_none() {
                self.images.push((*r, Rc::clone(i)));
            }
        }
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The target of `res`, if these settings allocate it.
    pub fn image(&self, res: Res) -> Option<&Image> {
        self.images
            .iter()
            .find(|(r, _)| *r == res)
            .map(|(_, i)| &**i)
    }

    /// The target of `res`; an error naming it when no pass these settings run writes it.
    pub fn get(&self, res: Res) -> VkResult<&Image> {
        self.image(res).ok_or_else(|| {
            VkError::Interface(format!(
                "`{}` is not allocated: no pass these settings run writes it",
                res.name()
            ))
        })
    }

    /// The buffer of `res`, if these settings allocate it (shared: a pass keeps a clone).
    pub fn buffer(&self, res: Res) -> Option<Rc<Buffer>> {
        self.buffers
            .iter()
            .find(|(r, _)| *r == res)
            .map(|(_, b)| Rc::clone(b))
    }

    /// Every buffer of `res` in allocation order (the readbacks: HDR, then LDR).
    pub fn buffers(&self, res: Res) -> Vec<&Buffer> {
        all_of(&self.buffers, res)
    }

    /// Every image of `res` in allocation order (the temporal history has three).
    pub fn get_all(&self, res: Res) -> Vec<&Image> {
        all_of(&self.images, res)
    }
}

/// The entries of `res` in `v`, in order.
fn all_of<T>(v: &[(Res, Rc<T>)], res: Res) -> Vec<&T> {
    v.iter()
        .filter(|(r, _)| *r == res)
        .map(|(_, x)| &**x)
        .collect()
}
