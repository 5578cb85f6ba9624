//! The barriers inside one pass, derived from what each command touches. A pass that
//! records several commands on the same buffers and images (clear → dispatch, the
//! fallback's arguments → indirect dispatch → copy, a pyramid's levels) declares before
//! each command the resources it touches and how (`Chain::touch`); the chain records the
//! memory barrier those accesses need after the earlier ones in the pass: read after
//! write, write after write, and write after read (an execution dependency). Between
//! passes the frame plan places the barriers (`renderer::frame_plan::SyncState`); a chain
//! starts with nothing pending.
//!
//! Images live in GENERAL (compute passes read and write them there). A copy out of an
//! image moves it to TRANSFER_SRC_OPTIMAL (a copy into one, TRANSFER_DST_OPTIMAL) with
//! an image barrier that also carries that image's dependency, and the chain moves every
//! image it moved back to GENERAL when it ends (`finish` or drop).

use super::{Buffer, Cmd, Image};
use ash::vk;
use ash::vk::Handle as _;

/// How a command (or, in a frame plan declaration, a pass) touches a buffer or image.
/// The same kinds serve the barriers inside a pass (`Chain::touch`) and those between
/// passes (`renderer::frame_plan::SyncState`, from `PassDecl::uses`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// A fill or copy destination.
    TransferWrite,
    /// A copy source.
    TransferRead,
    /// Read by a compute shader (sampled, storage or uniform).
    ComputeRead,
    /// Written by a compute shader.
    ComputeWrite,
    /// Read and written by a compute shader (atomics, in-place updates).
    ComputeReadWrite,
    /// Indirect dispatch arguments.
    IndirectArgs,
    /// Read by the host once the submission completed.
    HostRead,
    /// Vertex and index buffers of draws.
    VertexInput,
    /// Read by a fragment shader (sampled or storage).
    FragmentRead,
    /// Read as an input attachment of the render pass that wrote it.
    InputAttachment,
    /// Written as a colour attachment (cleared at the render pass's start).
    ColorAttachment,
    /// Drawn over as a colour attachment whose content is kept (load op LOAD: the
    /// window's overlay over the composite): read and written.
    ColorAttachmentLoad,
    /// A depth attachment: cleared, tested and written.
    DepthAttachment,
}

/// The stages and access flags of one or more accesses of a resource (their union, for a
/// pass that touches a resource several ways: cleared, updated by atomics, copied).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Usage {
    pub stage: vk::PipelineStageFlags,
    pub reads: vk::AccessFlags,
    pub writes: vk::AccessFlags,
}

impl Usage {
    pub fn union(self, o: Usage) -> Usage {
        Usage {
            stage: self.stage | o.stage,
            reads: self.reads | o.reads,
            writes: self.writes | o.writes,
        }
    }
}

impl Access {
    /// The layout an image must be in for this access inside a chain (None: the
    /// graphics kinds, whose layouts their render pass sets; a chain leaves them alone).
    fn layout(self) -> Option<vk::ImageLayout> {
        match self {
            Access::TransferRead => Some(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            Access::TransferWrite => Some(vk::ImageLayout::TRANSFER_DST_OPTIMAL),
            Access::ComputeRead
            | Access::ComputeWrite
            | Access::ComputeReadWrite
            | Access::IndirectArgs
            | Access::HostRead => Some(vk::ImageLayout::GENERAL),
            Access::VertexInput
            | Access::FragmentRead
            | Access::InputAttachment
            | Access::ColorAttachment
            | Access::ColorAttachmentLoad
            | Access::DepthAttachment => None,
        }
    }

    /// Its pipeline stages and access flags.
    pub fn usage(self) -> Usage {
        use vk::AccessFlags as A;
        use vk::PipelineStageFlags as S;
        let (stage, reads, writes) = match self {
            Access::TransferWrite => (S::TRANSFER, A::empty(), A::TRANSFER_WRITE),
            Access::TransferRead => (S::TRANSFER, A::TRANSFER_READ, A::empty()),
            Access::ComputeRead => (S::COMPUTE_SHADER, A::SHADER_READ, A::empty()),
            Access::ComputeWrite => (S::COMPUTE_SHADER, A::empty(), A::SHADER_WRITE),
            Access::ComputeReadWrite => (S::COMPUTE_SHADER, A::SHADER_READ, A::SHADER_WRITE),
            Access::IndirectArgs => (S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ, A::empty()),
            Access::HostRead => (S::HOST, A::HOST_READ, A::empty()),
            Access::VertexInput => (
                S::VERTEX_INPUT,
                A::VERTEX_ATTRIBUTE_READ | A::INDEX_READ,
                A::empty(),
            ),
            Access::FragmentRead => (S::FRAGMENT_SHADER, A::SHADER_READ, A::empty()),
            Access::InputAttachment => (S::FRAGMENT_SHADER, A::INPUT_ATTACHMENT_READ, A::empty()),
            Access::ColorAttachment => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::empty(),
                A::COLOR_ATTACHMENT_WRITE,
            ),
            Access::ColorAttachmentLoad => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_READ,
                A::COLOR_ATTACHMENT_WRITE,
            ),
            Access::DepthAttachment => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ,
                A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
        };
        Usage {
            stage,
            reads,
            writes,
        }
    }

    /// Whether it reads the resource (a depth test does).
    pub fn is_read(self) -> bool {
        !self.usage().reads.is_empty()
    }

    /// Whether it writes the resource.
    pub fn is_write(self) -> bool {
        !self.usage().writes.is_empty()
    }
}

/// Something a chain tracks: a buffer or an image, by its Vulkan handle.
pub trait Tracked {
    fn key(&self) -> u64;
    /// The image, whose layout the chain changes for copies (None: a buffer, or a raw
    /// handle whose layout the chain must leave alone).
    fn image(&self) -> Option<&Image> {
        None
    }
}

impl Tracked for Buffer {
    fn key(&self) -> u64 {
        self.buffer.as_raw()
    }
}

impl Tracked for Image {
    fn key(&self) -> u64 {
        self.image.as_raw()
    }
    fn image(&self) -> Option<&Image> {
        Some(self)
    }
}

/// A shared resource (the frame's targets and buffers, held by several passes).
impl<T: Tracked> Tracked for std::rc::Rc<T> {
    fn key(&self) -> u64 {
        (**self).key()
    }
    fn image(&self) -> Option<&Image> {
        (**self).image()
    }
}

impl Tracked for vk::Image {
    fn key(&self) -> u64 {
        self.as_raw()
    }
}

impl Tracked for vk::Buffer {
    fn key(&self) -> u64 {
        self.as_raw()
    }
}

#[derive(Clone, Copy, Default)]
struct State {
    /// The last write (stage, access), if any in this chain.
    write: Option<(vk::PipelineStageFlags, vk::AccessFlags)>,
    /// Stages the last write was made visible to.
    visible: vk::PipelineStageFlags,
    /// Stages that read since the last write.
    readers: vk::PipelineStageFlags,
    /// An image's layout when the chain moved it out of GENERAL.
    moved: Option<vk::ImageLayout>,
}

/// The barrier one set of accesses needs after the earlier ones (`None`: nothing to wait
/// for). Pure bookkeeping, recorded by `Chain::touch`.
#[derive(Default)]
pub struct ChainState {
    resources: Vec<(u64, State)>,
}

/// (src stage, src access, dst stage, dst access).
pub type Dependency = (
    vk::PipelineStageFlags,
    vk::AccessFlags,
    vk::PipelineStageFlags,
    vk::AccessFlags,
);

/// An image layout change with the dependency of that image's access.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transition {
    pub key: u64,
    pub old: vk::ImageLayout,
    pub new: vk::ImageLayout,
    pub dependency: Dependency,
}

impl ChainState {
    /// The memory barrier the accesses `uses` need after the earlier ones, and the layout
    /// changes of the images among them (`is_image`) that the access needs.
    pub fn touch(&mut self, uses: &[(u64, Access, bool)]) -> (Option<Dependency>, Vec<Transition>) {
        let uses: Vec<(u64, Usage, Option<vk::ImageLayout>)> = uses
            .iter()
            .map(|&(key, a, is_image)| (key, a.usage(), a.layout().filter(|_| is_image)))
            .collect();
        self.touch_usage(&uses)
    }

    /// `touch` with the accesses given as stages and flags (a union of several), and the
    /// layout each image needs (None: a buffer, or an image whose layout stays).
    pub fn touch_usage(
        &mut self,
        uses: &[(u64, Usage, Option<vk::ImageLayout>)],
    ) -> (Option<Dependency>, Vec<Transition>) {
        let mut d: Dependency = Default::default();
        let mut transitions = Vec::new();
        for &(key, usage, layout) in uses {
            let i = match self.resources.iter().position(|(k, _)| *k == key) {
                Some(i) => i,
                None => {
                    self.resources.push((key, State::default()));
                    self.resources.len() - 1
                }
            };
            let s = &mut self.resources[i].1;
            let (stage, reads, writes) = (usage.stage, usage.reads, usage.writes);
            let old = s.moved.unwrap_or(vk::ImageLayout::GENERAL);
            if let Some(new) = layout.filter(|&new| new != old) {
                // A layout change writes the image: it waits for every earlier access of
                // the chain (nothing earlier: everything before it, whose barrier the
                // frame plan placed), and makes itself visible to this access.
                let prior = s.readers | s.write.map_or(vk::PipelineStageFlags::empty(), |w| w.0);
                let src = if prior.is_empty() {
                    vk::PipelineStageFlags::ALL_COMMANDS
                } else {
                    prior
                };
                let src_access = s.write.map_or(vk::AccessFlags::empty(), |w| w.1);
                transitions.push(Transition {
                    key,
                    old,
                    new,
                    dependency: (src, src_access, stage, reads | writes),
                });
                *s = State {
                    write: Some((stage, writes)),
                    visible: stage,
                    readers: if reads.is_empty() {
                        vk::PipelineStageFlags::empty()
                    } else {
                        stage
                    },
                    moved: (new != vk::ImageLayout::GENERAL).then_some(new),
                };
                continue;
            }
            // Readers of earlier commands (not this command's own read).
            let readers = s.readers;
            if !reads.is_empty() {
                if let Some((ws, wa)) = s.write {
                    if !s.visible.contains(stage) {
                        d.0 |= ws;
                        d.1 |= wa;
                        d.2 |= stage;
                        d.3 |= reads;
                        s.visible |= stage;
                    }
                }
                s.readers |= stage;
            }
            if !writes.is_empty() {
                // Write after read: an execution dependency on the earlier readers.
                if !readers.is_empty() {
                    d.0 |= readers;
                    d.2 |= stage;
                }
                if let Some((ws, wa)) = s.write {
                    d.0 |= ws;
                    d.1 |= wa;
                    d.2 |= stage;
                    d.3 |= writes | reads;
                }
                *s = State {
                    write: Some((stage, writes)),
                    moved: s.moved,
                    ..State::default()
                };
            }
        }
        ((!d.2.is_empty()).then_some(d), transitions)
    }

    /// The chain ends: every image it moved goes back to GENERAL after its accesses, and
    /// is then visible to everything that follows (so nothing is left pending).
    pub fn restore(&mut self) -> Vec<Transition> {
        let mut out = Vec::new();
        for (key, s) in &mut self.resources {
            if let Some(old) = s.moved {
                let prior = s.readers | s.write.map_or(vk::PipelineStageFlags::empty(), |w| w.0);
                out.push(Transition {
                    key: *key,
                    old,
                    new: vk::ImageLayout::GENERAL,
                    dependency: (
                        prior,
                        s.write.map_or(vk::AccessFlags::empty(), |w| w.1),
                        vk::PipelineStageFlags::ALL_COMMANDS,
                        vk::AccessFlags::MEMORY_READ | vk::AccessFlags::MEMORY_WRITE,
                    ),
                });
                *s = State::default();
            }
        }
        out
    }
}

/// A pass's commands and the barriers between them (see the module comment).
pub struct Chain<'c, 'd> {
    cmd: &'c Cmd<'d>,
    state: ChainState,
    /// The images the chain moved out of GENERAL: handle and subresources, to move them
    /// back when it ends.
    moved: Vec<(u64, vk::Image, vk::ImageSubresourceRange)>,
}

impl<'c, 'd> Chain<'c, 'd> {
    pub fn new(cmd: &'c Cmd<'d>) -> Self {
        Self::resume(cmd, ChainState::default())
    }

    /// Go on with a chain begun in an earlier command buffer submitted to the same queue
    /// (`finish` gave its state): one chain over several submissions.
    pub fn resume(cmd: &'c Cmd<'d>, state: ChainState) -> Self {
        Chain {
            cmd,
            state,
            moved: Vec::new(),
        }
    }

    /// End the chain (images back in GENERAL); its state, for `resume` in the next
    /// command buffer.
    pub fn finish(mut self) -> ChainState {
        self.restore();
        std::mem::take(&mut self.state)
    }

    /// The next command touches `uses`: record the barrier it needs after the earlier
    /// commands of the chain, and the layout changes of the images it copies.
    pub fn touch(&mut self, uses: &[(&dyn Tracked, Access)]) -> &'c Cmd<'d> {
        let keys: Vec<(u64, Access, bool)> = uses
            .iter()
            .map(|(r, a)| (r.key(), *a, r.image().is_some()))
            .collect();
        let (memory, transitions) = self.state.touch(&keys);
        if let Some((ss, sa, ds, da)) = memory {
            self.cmd.memory_barrier(ss, sa, ds, da);
        }
        for t in transitions {
            let Some(image) = uses
                .iter()
                .find_map(|(r, _)| r.image().filter(|_| r.key() == t.key))
            else {
                continue;
            };
            let range = super::resources::layers(image.aspect, 0, image.layers);
            if !self.moved.iter().any(|m| m.0 == t.key) {
                self.moved.push((t.key, image.image, range));
            }
            self.record(t, image.image, range);
        }
        self.cmd
    }

    fn record(&self, t: Transition, image: vk::Image, range: vk::ImageSubresourceRange) {
        let (ss, sa, ds, da) = t.dependency;
        self.cmd
            .raw_image_barrier(image, range, (t.old, t.new), (ss, sa), (ds, da));
    }

    fn restore(&mut self) {
        for t in self.state.restore() {
            if let Some(&(_, image, range)) = self.moved.iter().find(|m| m.0 == t.key) {
                self.record(t, image, range);
            }
        }
    }
}

impl Drop for Chain<'_, '_> {
    /// A chain that ends without `finish` still leaves its images in GENERAL.
    fn drop(&mut self) {
        self.restore();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::AccessFlags as A;
    use vk::PipelineStageFlags as S;

    /// Clear → atomics → indirect arguments → copy → host: each step waits for the one
    /// before it with exactly the stages and accesses involved; a repeated read needs
    /// nothing new.
    #[test]
    fn a_fill_dispatch_copy_chain_gets_each_dependency_once() {
        let mut c = ChainState::default();
        assert_eq!(
            c.touch(&[(1, Access::TransferWrite, false)]).0,
            None,
            "nothing before"
        );
        let d = c.touch(&[(1, Access::ComputeReadWrite, false)]).0.unwrap();
        assert_eq!(
            d,
            (
                S::TRANSFER,
                A::TRANSFER_WRITE,
                S::COMPUTE_SHADER,
                A::SHADER_WRITE | A::SHADER_READ
            )
        );
        let d = c.touch(&[(1, Access::IndirectArgs, false)]).0.unwrap();
        assert_eq!(
            d,
            (
                S::COMPUTE_SHADER,
                A::SHADER_WRITE,
                S::DRAW_INDIRECT,
                A::INDIRECT_COMMAND_READ
            )
        );
        assert_eq!(
            c.touch(&[(1, Access::IndirectArgs, false)]).0,
            None,
            "already visible"
        );
        let d = c.touch(&[(1, Access::TransferRead, false)]).0.unwrap();
        assert_eq!(
            d,
            (
                S::COMPUTE_SHADER,
                A::SHADER_WRITE,
                S::TRANSFER,
                A::TRANSFER_READ
            )
        );
        // Another resource written by a copy, then read by the host.
        assert_eq!(c.touch(&[(2, Access::TransferWrite, false)]).0, None);
        let d = c.touch(&[(2, Access::HostRead, false)]).0.unwrap();
        assert_eq!(d, (S::TRANSFER, A::TRANSFER_WRITE, S::HOST, A::HOST_READ));
    }

    /// Overwriting what an earlier command read needs an execution dependency only;
    /// overwriting an earlier write needs the memory dependency too.
    #[test]
    fn write_after_read_and_write_after_write() {
        let mut c = ChainState::default();
        c.touch(&[(1, Access::TransferRead, false)]);
        let d = c.touch(&[(1, Access::ComputeWrite, false)]).0.unwrap();
        assert_eq!(d, (S::TRANSFER, A::empty(), S::COMPUTE_SHADER, A::empty()));
        let d = c.touch(&[(1, Access::TransferWrite, false)]).0.unwrap();
        assert_eq!(
            d,
            (
                S::COMPUTE_SHADER,
                A::SHADER_WRITE,
                S::TRANSFER,
                A::TRANSFER_WRITE
            )
        );
        // One dispatch reads what the next overwrites in the same stage.
        let mut c = ChainState::default();
        c.touch(&[(3, Access::ComputeRead, false)]);
        let d = c.touch(&[(3, Access::ComputeWrite, false)]).0.unwrap();
        assert_eq!(
            d,
            (S::COMPUTE_SHADER, A::empty(), S::COMPUTE_SHADER, A::empty())
        );
    }

    /// A copy out of an image written by compute moves it to TRANSFER_SRC_OPTIMAL with that
    /// write's dependency, a second copy needs nothing, and the end of the chain moves it
    /// back to GENERAL after the copies; buffers beside it keep their memory barrier.
    #[test]
    fn a_copy_out_of_an_image_changes_its_layout_there_and_back() {
        let mut c = ChainState::default();
        c.touch(&[(1, Access::ComputeWrite, true)]);
        let (m, t) = c.touch(&[
            (1, Access::TransferRead, true),
            (2, Access::TransferWrite, false),
        ]);
        assert_eq!(m, None, "the buffer was not touched before");
        assert_eq!(
            t,
            [Transition {
                key: 1,
                old: vk::ImageLayout::GENERAL,
                new: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dependency: (
                    S::COMPUTE_SHADER,
                    A::SHADER_WRITE,
                    S::TRANSFER,
                    A::TRANSFER_READ
                ),
            }]
        );
        assert_eq!(c.touch(&[(1, Access::TransferRead, true)]), (None, vec![]));
        let back = c.restore();
        assert_eq!(back.len(), 1);
        assert_eq!(
            (back[0].old, back[0].new, back[0].dependency.0),
            (
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                vk::ImageLayout::GENERAL,
                S::TRANSFER
            )
        );
        assert!(c.restore().is_empty(), "restored once");
        // An image first touched by a copy waits for everything before the chain.
        let mut c = ChainState::default();
        let (_, t) = c.touch(&[(5, Access::TransferRead, true)]);
        assert_eq!(t[0].dependency.0, S::ALL_COMMANDS);
        // A compute access after the copy moves it back within the chain.
        let (_, t) = c.touch(&[(5, Access::ComputeWrite, true)]);
        assert_eq!(
            (t[0].new, t[0].dependency.0),
            (vk::ImageLayout::GENERAL, S::TRANSFER)
        );
        assert!(c.restore().is_empty(), "already in GENERAL");
    }
}
