//! GPU memory per named allocation (`--stats`), from gpu-allocator's report.

use super::Context;
use super::Locked;

/// One named allocation (an image target or a buffer); allocations that share a name
/// (per-mesh buffers) are summed.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct MemoryTarget {
    pub name: String,
    pub bytes: u64,
    /// Allocations under this name.
    pub count: usize,
}

/// gpu-allocator's view of device memory: every live allocation by name, largest first,
/// and the totals.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct MemoryReport {
    /// Sum of the live allocations' sizes (alignment included).
    pub total_allocated_bytes: u64,
    /// Capacity of the memory blocks gpu-allocator holds (allocated + free space in them).
    pub total_reserved_bytes: u64,
    pub allocations: usize,
    pub targets: Vec<MemoryTarget>,
}

const MIB: f64 = 1024.0 * 1024.0;

impl MemoryReport {
    /// Bytes under `name` (0 when there is no such allocation).
    pub fn bytes_of(&self, name: &str) -> u64 {
        self.targets
            .iter()
            .find(|t| t.name == name)
            .map_or(0, |t| t.bytes)
    }

    /// The timing table's memory lines: the totals, then every target of 64 KiB or more.
    pub fn table(&self) -> String {
        let mut s = format!(
            "GPU memory: {:.2} MiB in {} allocations ({:.2} MiB reserved)\n",
            self.total_allocated_bytes as f64 / MIB,
            self.allocations,
            self.total_reserved_bytes as f64 / MIB
        );
        let (big, small): (Vec<_>, Vec<_>) =
            self.targets.iter().partition(|t| t.bytes >= 64 * 1024);
        for t in big {
            let n = if t.count > 1 {
                format!(" ({} allocations)", t.count)
            } else {
                String::new()
            };
            s += &format!("  {:<28} {:>9.3} MiB{n}\n", t.name, t.bytes as f64 / MIB);
        }
        if !small.is_empty() {
            let b: u64 = small.iter().map(|t| t.bytes).sum();
            s += &format!(
                "  {:<28} {:>9.3} MiB ({} targets under 64 KiB)\n",
                "(small)",
                b as f64 / MIB,
                small.len()
            );
        }
        s
    }
}

impl Context {
    /// Every live allocation by name with the totals (gpu-allocator's report).
    pub fn memory_report(&self) -> MemoryReport {
        let alloc = self.allocator.locked();
        let report = alloc.generate_report();
        let mut targets: Vec<MemoryTarget> = Vec::new();
        for a in &report.allocations {
            match targets.iter_mut().find(|t| t.name == a.name) {
                Some(t) => {
                    t.bytes += a.size;
                    t.count += 1;
                }
                None => targets.push(MemoryTarget {
                    name: a.name.clone(),
                    bytes: a.size,
                    count: 1,
                }),
            }
        }
        targets.sort_by(|a, b| b.bytes.cmp(&a.bytes).then_with(|| a.name.cmp(&b.name)));
        MemoryReport {
            total_allocated_bytes: report.total_allocated_bytes,
            total_reserved_bytes: report.total_capacity_bytes,
            allocations: report.allocations.len(),
            targets,
        }
    }
}
