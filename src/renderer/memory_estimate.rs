//! GPU memory a renderer will need, estimated from the settings before anything is
//! allocated: a legal but impossible size (16384², or a point light's cube RSM at 16384)
//! is a clear error naming the estimate and the device's heap, instead of an
//! out-of-memory failure (or the host swapping, on lavapipe) half-way through creation.
//!
//! The figures are the targets' texel sizes (formats in `crate::passes`), so the estimate
//! is a lower bound: the driver's alignment and the allocator's blocks come on top.

use crate::renderer::Settings;
use crate::scene::Scene;

/// Bytes per scene vertex (position, normal, uv: 32) and per index (4).
const VERTEX_BYTES: u64 = 32;
const INDEX_BYTES: u64 = 4;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryEstimate {
    pub screen: u64,
    pub rsm: u64,
    pub geometry: u64,
    /// RSM layers (1 spot, 6 point light or wide spot).
    pub layers: u32,
}

impl MemoryEstimate {
    pub fn total(&self) -> u64 {
        self.screen + self.rsm + self.geometry
    }
}

/// The estimate for `settings` rendering `scene` (textures are not counted: they are
/// limited per image by maxImageDimension2D and uploaded one at a time).
pub fn estimate(scene: &Scene, settings: &Settings) -> MemoryEstimate {
    let settings = &settings.clone().with_lights(scene.lights.len());
    let layers = crate::renderer::light_layers(scene, settings);
    MemoryEstimate {
        screen: crate::renderer::targets::planned_targets(settings)
            .iter()
            .map(|t| t.bytes(settings))
            .sum::<u64>()
            + crate::renderer::targets::planned_buffers(settings)
                .iter()
                .map(|b| b.bytes)
                .sum::<u64>(),
        // The light's targets, per layer, for those these settings allocate (the shadow
        // depth, d32, 4 B/texel; with indirect light also the RSM's position rgba32f 16,
        // normal rgba16f 8 and flux rgba32f 16); `--flux-samples` adds the flux pyramid
        // (about a third of a float per texel), and so do several lights (the gather's
        // light selection reads its per-light totals).
        rsm: crate::renderer::targets::planned_light_targets(settings)
            .iter()
            .map(|t| t.bytes(settings))
            .sum::<u64>()
            * layers as u64
            + if settings.flux_pyramid_runs() {
                crate::passes::flux_sampling::pyramid_bytes(settings.shadow_map_size, layers)
            } else {
                0
            },
        geometry: scene.vertices.len() as u64 * VERTEX_BYTES
            + scene.indices.len() as u64 * INDEX_BYTES,
        layers,
    }
}

fn gib(b: u64) -> f64 {
    b as f64 / (1u64 << 30) as f64
}

/// An error when the estimate exceeds `heap` bytes (the device's largest DEVICE_LOCAL
/// heap), naming both.
pub fn check(scene: &Scene, settings: &Settings, heap: u64) -> Result<MemoryEstimate, String> {
    let e = estimate(scene, settings);
    // Guard: a device that reports no DEVICE_LOCAL heap is not checked (nothing to compare).
    if heap > 0 && e.total() > heap {
        return Err(format!(
            "{}x{} with a {}² × {} shadow map / RSM needs about {:.1} GiB of GPU memory \
             (screen targets {:.1} GiB, shadow map and RSM {:.1} GiB, geometry {:.2} GiB), \
             but the device's largest memory heap is {:.1} GiB: lower --width/--height or \
             --rsm-size",
            settings.width,
            settings.height,
            settings.shadow_map_size,
            e.layers,
            gib(e.total()),
            gib(e.screen),
            gib(e.rsm),
            gib(e.geometry),
            gib(heap)
        ));
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impossible_sizes_exceed_a_16_gib_heap_and_the_default_fits_in_1() {
        let scene = Scene::default_scene();
        let heap = 16 << 30;
        let huge = Settings {
            width: 16384,
            height: 16384,
            ..Settings::default()
        };
        let err = check(&scene, &huge, heap).unwrap_err();
        assert!(
            err.contains("16384x16384") && err.contains("16.0 GiB"),
            "{err}"
        );
        // A point light at RSM 16384: 6 × 16384² × 44 bytes = 66 GiB.
        let mut point = scene.clone();
        point.lights[0].kind = crate::scene::LightKind::Point;
        let rsm = Settings {
            shadow_map_size: 16384,
            ..Settings::default()
        };
        let e = check(&point, &rsm, heap).unwrap_err();
        assert!(e.contains("16384² × 6"), "{e}");
        assert!(
            check(&scene, &rsm, heap).is_ok(),
            "the spot light's is 11 GiB"
        );
        let d = check(&scene, &Settings::default(), 1 << 30).unwrap();
        assert!(d.total() < 1 << 30, "{d:?}");
    }

    #[test]
    fn the_screen_estimate_counts_only_the_targets_the_settings_allocate() {
        let scene = Scene::default_scene();
        let s = Settings {
            ao_term: crate::passes::composite::AoTerm::All,
            ..Settings::default()
        };
        let with_ao = estimate(&scene, &s).screen;
        let mut off = s.clone();
        off.ssao.enabled = false;
        let pixels = (s.width * s.height) as u64;
        // Raw and blurred AO: R32F each.
        assert_eq!(with_ao - estimate(&scene, &off).screen, 2 * 4 * pixels);
        // Indirect off: the full-resolution and low-resolution irradiance (RGBA32F), and
        // the buffers: the fallback list (u32 per pixel), its counters and dispatch
        // arguments (16 B each), the hierarchy and the drawn flux texels.
        off.indirect.enabled = false;
        let low = (s.width.div_ceil(s.indirect.scale) * s.height.div_ceil(s.indirect.scale)) as u64;
        let no_ind = estimate(&scene, &off).screen;
        let raw = if s.indirect.denoise { low } else { 0 };
        let buffers = 4 * pixels
            + 16
            + 16
            + crate::passes::indirect::hier_bytes(&s)
            + crate::passes::flux_sampling::vpl_bytes(false);
        assert_eq!(
            with_ao - 8 * pixels - no_ind,
            16 * (pixels + low + raw) + buffers,
            "{with_ao} {no_ind}"
        );
        // The light's maps: 44 B per texel with the RSM, the shadow depth's 4 without.
        let texels = (s.shadow_map_size * s.shadow_map_size) as u64;
        assert_eq!(estimate(&scene, &s).rsm, 44 * texels);
        assert_eq!(estimate(&scene, &off).rsm, 4 * texels);
    }
}
