//! The barriers inside one pass, derived from what each command touches. A pass that
//! records several commands on the same buffers and images (clear → dispatch, the
//! fallback's arguments → indirect dispatch → copy, a pyramid's levels) declares before
//! each command the resources it touches and how (`Chain::touch`); the chain records the
//! memory barrier those accesses need after the earlier ones in the pass: read after
//! write, write after write, and write after read (an execution dependency). Between
//! passes the frame plan places the barriers (`renderer::frame_plan::SyncState`); a chain
//! starts with nothing pending.

use super::{Buffer, Cmd, Image};
use ash::vk;
use ash::vk::Handle as _;

/// How a command touches a buffer or image.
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
}

impl Access {
    fn stage(self) -> vk::PipelineStageFlags {
        match self {
            Access::TransferWrite | Access::TransferRead => vk::PipelineStageFlags::TRANSFER,
            Access::ComputeRead | Access::ComputeWrite | Access::ComputeReadWrite => {
                vk::PipelineStageFlags::COMPUTE_SHADER
            }
            Access::IndirectArgs => vk::PipelineStageFlags::DRAW_INDIRECT,
            Access::HostRead => vk::PipelineStageFlags::HOST,
        }
    }

    fn reads(self) -> vk::AccessFlags {
        match self {
            Access::TransferRead => vk::AccessFlags::TRANSFER_READ,
            Access::ComputeRead | Access::ComputeReadWrite => vk::AccessFlags::SHADER_READ,
            Access::IndirectArgs => vk::AccessFlags::INDIRECT_COMMAND_READ,
            Access::HostRead => vk::AccessFlags::HOST_READ,
            Access::TransferWrite | Access::ComputeWrite => vk::AccessFlags::empty(),
        }
    }

    fn writes(self) -> vk::AccessFlags {
        match self {
            Access::TransferWrite => vk::AccessFlags::TRANSFER_WRITE,
            Access::ComputeWrite | Access::ComputeReadWrite => vk::AccessFlags::SHADER_WRITE,
            _ => vk::AccessFlags::empty(),
        }
    }
}

/// Something a chain tracks: a buffer or an image, by its Vulkan handle.
pub trait Tracked {
    fn key(&self) -> u64;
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

impl ChainState {
    pub fn touch(&mut self, uses: &[(u64, Access)]) -> Option<Dependency> {
        let mut d: Dependency = Default::default();
        for &(key, a) in uses {
            let i = match self.resources.iter().position(|(k, _)| *k == key) {
                Some(i) => i,
                None => {
                    self.resources.push((key, State::default()));
                    self.resources.len() - 1
                }
            };
            let s = &mut self.resources[i].1;
            let (stage, reads, writes) = (a.stage(), a.reads(), a.writes());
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
                    visible: vk::PipelineStageFlags::empty(),
                    readers: vk::PipelineStageFlags::empty(),
                };
            }
        }
        (!d.2.is_empty()).then_some(d)
    }
}

/// A pass's commands and the barriers between them (see the module comment).
pub struct Chain<'c, 'd> {
    cmd: &'c Cmd<'d>,
    state: ChainState,
}

impl<'c, 'd> Chain<'c, 'd> {
    pub fn new(cmd: &'c Cmd<'d>) -> Self {
        Chain {
            cmd,
            state: ChainState::default(),
        }
    }

    /// The next command touches `uses`: record the barrier it needs after the earlier
    /// commands of the chain.
    pub fn touch(&mut self, uses: &[(&dyn Tracked, Access)]) -> &'c Cmd<'d> {
        let keys: Vec<(u64, Access)> = uses.iter().map(|(r, a)| (r.key(), *a)).collect();
        if let Some((ss, sa, ds, da)) = self.state.touch(&keys) {
            self.cmd.memory_barrier(ss, sa, ds, da);
        }
        self.cmd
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
            c.touch(&[(1, Access::TransferWrite)]),
            None,
            "nothing before"
        );
        let d = c.touch(&[(1, Access::ComputeReadWrite)]).unwrap();
        assert_eq!(
            d,
            (
                S::TRANSFER,
                A::TRANSFER_WRITE,
                S::COMPUTE_SHADER,
                A::SHADER_WRITE | A::SHADER_READ
            )
        );
        let d = c.touch(&[(1, Access::IndirectArgs)]).unwrap();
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
            c.touch(&[(1, Access::IndirectArgs)]),
            None,
            "already visible"
        );
        let d = c.touch(&[(1, Access::TransferRead)]).unwrap();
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
        assert_eq!(c.touch(&[(2, Access::TransferWrite)]), None);
        let d = c.touch(&[(2, Access::HostRead)]).unwrap();
        assert_eq!(d, (S::TRANSFER, A::TRANSFER_WRITE, S::HOST, A::HOST_READ));
    }

    /// Overwriting what an earlier command read needs an execution dependency only;
    /// overwriting an earlier write needs the memory dependency too.
    #[test]
    fn write_after_read_and_write_after_write() {
        let mut c = ChainState::default();
        c.touch(&[(1, Access::TransferRead)]);
        let d = c.touch(&[(1, Access::ComputeWrite)]).unwrap();
        assert_eq!(d, (S::TRANSFER, A::empty(), S::COMPUTE_SHADER, A::empty()));
        let d = c.touch(&[(1, Access::TransferWrite)]).unwrap();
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
        c.touch(&[(3, Access::ComputeRead)]);
        let d = c.touch(&[(3, Access::ComputeWrite)]).unwrap();
        assert_eq!(
            d,
            (S::COMPUTE_SHADER, A::empty(), S::COMPUTE_SHADER, A::empty())
        );
    }
}
