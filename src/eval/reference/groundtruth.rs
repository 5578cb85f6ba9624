//! Physical ground truth: a CPU path tracer for direct light plus exactly one diffuse
//! bounce, with full visibility — the reference the whole pipeline (shadow map, RSM
//! gather, interpolation, SSAO) is measured against. It shares no code with the GPU path:
//! only the scene data, the camera matrix and the lights' definitions.
//!
//! What it computes, per pixel (x the surface seen through the pixel, n its normal):
//! - **direct** radiance `ρ(x)/π · E_d(x)`, with `E_d(x) = Σ_k I_k·c_k · spot_k(x) ·
//!   max(0, n·l_k) / d_k² · V(x, light k)` over every light k of the scene, in the
//!   scene's order: each light exactly as the renderer evaluates it (intensity `I` in
//!   W/sr times the colour `c`; the spot's factor is linear in the angle from full at the
//!   inner half-angle to zero at the outer one; a point light has factor 1; a directional
//!   light gives its irradiance times max(0, n·l), no falloff), and visibility `V` by one
//!   shadow ray per light instead of a shadow map. Every light is a delta light, so this
//!   is next-event estimation without light sampling: a deterministic sum, one shadow ray
//!   for each light that would light x unshadowed (at most `MAX_LIGHTS` for a loaded
//!   scene).
//! - **irradiance** `E_i(x) = ∫ L(y → x) cos θ dω` over the hemisphere around n, where y is
//!   the first surface along ω and `L(y → x) = ρ(y)/π · E_d(y)` is its directly lit
//!   radiance (one bounce: next-event estimation at y over every light, each with its own
//!   shadow ray, as at x). Sampled
//!   with cosine-weighted directions, so each sample contributes `ρ(y) · E_d(y)`.
//!   This is the `E_indirect` that `bounce render --view indirect` shows.
//! - **indirect** radiance `ρ(x)/π · E_i(x)`, and **final** = direct + indirect (no
//!   ambient term and no AO: those are the renderer's approximations, not physics).
//!
//! Conventions matched to the rasterizer: camera rays through pixel centres (the G-buffer
//! samples pixel centres; `PixelFilter::Box` jitters them over the pixel instead, for an
//! anti-aliased image to compare with a box-filtered path tracer such as Mitsuba); both
//! faces of every triangle are hit and shade alike, the normal facing whoever looks at the
//! surface (the camera, or x for a bounce vertex y), as the G-buffer and the RSM do;
//! albedo = material albedo × texture, the texture sampled bilinearly with REPEAT wrap in
//! linear space (sRGB decoded per texel before filtering, as the GPU's sRGB sampler does),
//! at float precision. Every light of the scene is summed, like the renderer.
//!
//! Sampling: each pixel's samples come in two independent halves (each an unbiased
//! estimate with its own random shift of a rank-1 lattice, the R2/R4 sequence); their
//! difference gives the noise estimate that every comparison quotes. Per-pixel random
//! streams make the result deterministic for a seed, whatever the thread count.

use super::ao::{onb, HitTriangle, Pcg32, PrimaryRays};
use super::bvh::Bvh;
use crate::scene::{Light, LightKind, Scene};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::time::Instant;

/// Bump when what the ground truth computes changes (invalidates cached references).
pub const GT_VERSION: u32 = 1;

/// Most samples per pixel accepted.
pub const MAX_SPP: u32 = 1 << 20;

/// Self-intersection guard: secondary rays start `EPS_REL × (scene bounding-box diagonal)`
/// off the surface along its geometric normal and ignore hits closer than that, so a ray
/// never re-hits the triangle it leaves (float rounding of the hit point is ~1e-7 of the
/// coordinates). Relative to the scene so a scaled scene gives the same image; the bias it
/// adds (light reaching a point from 1e-5 of the scene away) is far below the noise.
const EPS_REL: f32 = 1e-5;

/// Where in the pixel camera rays start.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
pub enum PixelFilter {
    /// Through the pixel centre (what the rasterized G-buffer sees).
    Center,
    /// Uniformly over the pixel (an anti-aliased, box-filtered image).
    Box,
}

/// Parameters of a ground-truth render.
#[derive(Clone, Debug, PartialEq)]
pub struct GtParams {
    /// Samples per pixel, split into two halves (an odd count is rounded up).
    pub spp: u32,
    pub seed: u64,
    pub filter: PixelFilter,
}

impl GtParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(2..=MAX_SPP).contains(&self.spp) {
            return Err(format!(
                "--spp = {} must be within 2..={MAX_SPP} (two halves of at least one sample \
                 each give the noise estimate)",
                self.spp
            ));
        }
        Ok(())
    }

    /// Samples in each of the two halves.
    pub fn half(&self) -> u32 {
        self.spp.div_ceil(2)
    }
}

/// Relative noise of each image: ‖(A − B)/2‖ / ‖(A + B)/2‖ over the geometry pixels, A and
/// B the two independent half-sample images — an estimate of the relative RMS error of the
/// full-sample image. 0 for an image computed without sampling (direct light through the
/// pixel centre).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GtNoise {
    pub direct: f64,
    pub indirect: f64,
    pub irradiance: f64,
    #[serde(rename = "final")]
    pub final_image: f64,
}

/// A rendered ground truth: linear RGBA images (alpha 1), row-major, top row first.
#[derive(Clone, Debug)]
pub struct GroundTruth {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub filter: PixelFilter,
    /// Direct radiance.
    pub direct: Vec<f32>,
    /// One-bounce indirect radiance, ρ/π · irradiance.
    pub indirect: Vec<f32>,
    /// One-bounce indirect irradiance E_i (what `--view indirect` shows).
    pub irradiance: Vec<f32>,
    /// direct + indirect.
    pub final_rgba: Vec<f32>,
    /// Albedo at float precision (what the G-buffer stores in 8 bits).
    pub albedo: Vec<f32>,
    /// Pixels whose centre ray hits geometry (the G-buffer's coverage).
    pub mask: Vec<bool>,
    /// The centre ray's surface: shading normal (facing the camera) and distance to the
    /// eye, for masks (0 where the ray misses).
    pub normal: Vec<Vec3>,
    pub distance: Vec<f32>,
    /// Fraction of a pixel's direct-light shadow rays that reached their light: a ray is
    /// cast to each light whose unshadowed contribution at the surface is > 0 (it faces
    /// the light, inside a spot's cone, and the light is not black), so 1 is fully lit by
    /// every light that can reach it, 0.5 shadowed from one of two such lights (1 where
    /// no shadow ray was needed).
    pub light_visibility: Vec<f32>,
    pub noise: GtNoise,
    /// Rays traced (camera, bounce and shadow rays).
    pub rays: u64,
    pub seconds: f64,
}

impl GroundTruth {
    /// Rays per second of the run.
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.seconds.max(1e-9)
    }

    /// `gt.exr` → `gt.direct.exr` (and `indirect`, `irradiance`): the files written beside
    /// the final image.
    pub fn sibling(path: &Path, what: &str) -> PathBuf {
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        path.with_file_name(format!("{stem}.{what}.exr"))
    }

    /// Interior pixels: covered, and every pixel within `radius` is covered with a normal
    /// within 10° of this one and a distance to the eye within 2 % — away from silhouettes,
    /// creases and depth steps, where a pixel-centre rasterizer and a filtered or
    /// differently-biased reference legitimately differ.
    pub fn interior_mask(&self, radius: i32) -> Vec<bool> {
        let (w, h) = (self.width as i32, self.height as i32);
        let cos_max = 10f32.to_radians().cos();
        let mut out = vec![false; self.mask.len()];
        for y in 0..h {
            for x in 0..w {
                let k = (y * w + x) as usize;
                if !self.mask[k] {
                    continue;
                }
                let (n, d) = (self.normal[k], self.distance[k]);
                out[k] = (-radius..=radius).all(|dy| {
                    (-radius..=radius).all(|dx| {
                        let (u, v) = (x + dx, y + dy);
                        if u < 0 || v < 0 || u >= w || v >= h {
                            return false;
                        }
                        let q = (v * w + u) as usize;
                        self.mask[q]
                            && self.normal[q].dot(n) >= cos_max
                            && (self.distance[q] - d).abs() <= 0.02 * d
                    })
                });
            }
        }
        out
    }

    /// Write the final image to `path` and the parts beside it; returns the paths.
    pub fn write_exrs(&self, path: &Path) -> anyhow::Result<Vec<PathBuf>> {
        let mut out = vec![path.to_path_buf()];
        crate::output::write_exr(path, self.width, self.height, &self.final_rgba)?;
        for (what, data) in [
            ("direct", &self.direct),
            ("indirect", &self.indirect),
            ("irradiance", &self.irradiance),
        ] {
            let p = Self::sibling(path, what);
            crate::output::write_exr(&p, self.width, self.height, data)?;
            out.push(p);
        }
        Ok(out)
    }
}

/// One light of the scene as the renderer evaluates it.
struct GtLight {
    position: Vec3,
    /// Radiant intensity × colour (W/sr).
    radiance: Vec3,
    /// Spot: (unit axis, inner, outer half-angle in radians).
    spot: Option<(Vec3, f32, f32)>,
    /// Spot: the cosines of (inner, outer) less and more a margin, beyond which the
    /// factor is 1 or 0 without an arccosine (most directions are outside the cone).
    cos_bounds: (f32, f32),
    /// Directional light: the unit direction its rays travel (`radiance` is then the
    /// irradiance in W/m² on a surface facing them; a delta light: the shadow ray goes
    /// to infinity against it).
    directional: Option<Vec3>,
}

impl GtLight {
    fn of(l: &Light) -> GtLight {
        let spot = match &l.kind {
            LightKind::Spot {
                direction,
                inner_deg,
                outer_deg,
            } => Some((
                direction.normalize_or(Vec3::NEG_Y),
                inner_deg.to_radians(),
                outer_deg.to_radians(),
            )),
            LightKind::Point | LightKind::Directional { .. } => None,
        };
        let directional = match &l.kind {
            LightKind::Directional { direction } => Some(direction.normalize_or(Vec3::NEG_Y)),
            _ => None,
        };
        // The margin (1e-5 in cosine) is far wider than acos's rounding, so a direction
        // decided by the cosine gets exactly what the angle formula would give.
        let cos_bounds = spot.map_or((-2.0, -2.0), |(_, inner, outer)| {
            (inner.cos() + 1e-5, outer.cos() - 1e-5)
        });
        GtLight {
            position: l.position,
            radiance: l.color * l.intensity,
            spot,
            cos_bounds,
            directional,
        }
    }

    /// The cone factor towards unit direction `l` (from the light): linear in the angle,
    /// 1 inside the inner half-angle, 0 beyond the outer one.
    fn factor(&self, l: Vec3) -> f32 {
        match self.spot {
            None => 1.0,
            Some((axis, inner, outer)) => {
                let c = l.dot(axis);
                if c < self.cos_bounds.1 {
                    return 0.0;
                }
                if c > self.cos_bounds.0 && inner > 0.0 {
                    return 1.0;
                }
                let ang = c.clamp(-1.0, 1.0).acos();
                // Guard: inner = outer (a hard-edged cone) divides by at least 1e-6 rad.
                ((outer - ang) / (outer - inner).max(1e-6)).clamp(0.0, 1.0)
            }
        }
    }
}

/// A texture decoded to linear RGB.
struct LinearTexture {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
}

impl LinearTexture {
    fn new(t: &crate::scene::Texture) -> LinearTexture {
        let lut: Vec<f32> = (0..=255u8).map(crate::output::srgb_to_linear).collect();
        let texels = t
            .rgba8
            .chunks_exact(4)
            .map(|p| Vec3::new(lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]))
            .collect();
        LinearTexture {
            width: t.width as usize,
            height: t.height as usize,
            texels,
        }
    }

    /// Bilinear with REPEAT wrap, texel centres at (i + 0.5)/w (the GPU sampler's rules).
    fn sample(&self, uv: Vec2) -> Vec3 {
        if self.texels.len() < self.width * self.height || self.width == 0 || self.height == 0 {
            return Vec3::ONE;
        }
        // Guard: a non-finite texture coordinate reads texel (0, 0).
        let uv = if uv.is_finite() { uv } else { Vec2::ZERO };
        let x = uv.x as f64 * self.width as f64 - 0.5;
        let y = uv.y as f64 * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let at = |i: f64, j: f64| {
            let i = (i as i64).rem_euclid(self.width as i64) as usize;
            let j = (j as i64).rem_euclid(self.height as i64) as usize;
            self.texels[j * self.width + i]
        };
        let top = at(x0, y0).lerp(at(x0 + 1.0, y0), fx);
        let bottom = at(x0, y0 + 1.0).lerp(at(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy)
    }
}

/// A surface point as shaded: position, shading normal and geometric normal (both facing
/// the viewer), albedo.
#[derive(Clone, Copy, Debug)]
struct Surface {
    p: Vec3,
    n: Vec3,
    ng: Vec3,
    albedo: Vec3,
}

/// The scene prepared for tracing: the BVH over the drawn triangles, their materials, the
/// lights.
pub struct Tracer<'a> {
    scene: &'a Scene,
    bvh: Bvh,
    /// Index-buffer indices of the drawn triangles (the submeshes' ranges, concatenated);
    /// BVH triangle k is `drawn[3k..3k+3]`.
    drawn: Vec<u32>,
    /// Albedo and texture of drawn triangle k.
    tri_material: Vec<(Vec3, Option<u32>)>,
    textures: Vec<LinearTexture>,
    /// Every light of the scene, in its order.
    lights: Vec<GtLight>,
    eps: f32,
    /// Rays traced, summed from each worker's [`RAYS_HERE`] once per row (a counter
    /// shared by the workers and bumped per ray cost a fifth of the run: its cache line,
    /// which the tracer's other fields share, bounced between the cores).
    rays: AtomicU64,
}

thread_local! {
    /// Rays traced on this thread since the last [`Tracer::flush_rays`].
    static RAYS_HERE: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

impl<'a> Tracer<'a> {
    pub fn new(scene: &'a Scene) -> Tracer<'a> {
        let mut drawn = Vec::new();
        let mut tri_material = Vec::new();
        for s in scene.submeshes.iter().filter(|s| s.index_count > 0) {
            let (a, b) = (
                s.first_index as usize,
                (s.first_index + s.index_count) as usize,
            );
            let Some(range) = scene.indices.get(a..b.min(scene.indices.len())) else {
                continue;
            };
            let range = &range[..range.len() / 3 * 3];
            drawn.extend_from_slice(range);
            // The G-buffer's material rules: no material → albedo 0.8, no texture → white.
            let m = scene.materials.get(s.material);
            let albedo = m.map_or(Vec3::splat(0.8), |m| m.albedo);
            let tex = m
                .and_then(|m| m.texture)
                .filter(|&t| t < scene.textures.len())
                .map(|t| t as u32);
            tri_material.extend(std::iter::repeat_n((albedo, tex), range.len() / 3));
        }
        let positions: Vec<Vec3> = scene.vertices.iter().map(|v| Vec3::from(v.pos)).collect();
        let bvh = Bvh::build(&positions, &drawn);
        let (lo, hi) = scene.bounds();
        let diag = (hi - lo).length();
        let eps = if diag.is_finite() && diag > 0.0 {
            EPS_REL * diag
        } else {
            1e-6
        };
        Tracer {
            scene,
            bvh,
            drawn,
            tri_material,
            textures: scene.textures.iter().map(LinearTexture::new).collect(),
            lights: scene.lights.iter().map(GtLight::of).collect(),
            eps,
            rays: AtomicU64::new(0),
        }
    }

    fn count(&self, n: u64) {
        RAYS_HERE.with(|c| c.set(c.get() + n));
    }

    /// Add this thread's rays since the last flush to the tracer's total.
    fn flush_rays(&self) {
        self.rays
            .fetch_add(RAYS_HERE.with(|c| c.replace(0)), Ordering::Relaxed);
    }

    /// The first surface along the ray, shaded for a viewer at `viewer`.
    fn trace(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32, viewer: Vec3) -> Option<Surface> {
        self.count(1);
        let hit = self.bvh.intersect(o, d, t_min, t_max)?;
        let h = HitTriangle::new(&self.scene.vertices, &self.drawn, &hit);
        let ([a, b, c], [pa, pb, pc], p) = (h.vertices, h.corners, h.p);
        let (w0, n) = (h.w.x, h.shading_normal(viewer));
        let mut ng = (pb - pa).cross(pc - pa).normalize_or(n);
        if ng.dot(viewer - p) < 0.0 {
            ng = -ng;
        }
        let (albedo, tex) = self.tri_material[hit.triangle as usize];
        let albedo = match tex {
            Some(t) => {
                let uv =
                    Vec2::from(a.uv) * w0 + Vec2::from(b.uv) * hit.u + Vec2::from(c.uv) * hit.v;
                albedo * self.textures[t as usize].sample(uv)
            }
            None => albedo,
        };
        Some(Surface { p, n, ng, albedo })
    }

    /// Direct irradiance at `s` from every light, each with its own shadow ray, summed in
    /// the scene's order: (E_d, the shadow rays cast and how many reached their light).
    fn direct_irradiance(&self, s: &Surface) -> (Vec3, ShadowRays) {
        let mut e = Vec3::ZERO;
        let mut rays = ShadowRays::default();
        for light in &self.lights {
            let (e_light, reached) = self.light_irradiance(light, s);
            e += e_light;
            if let Some(reached) = reached {
                rays.cast += 1;
                rays.reached += reached as u32;
            }
        }
        (e, rays)
    }

    /// Direct irradiance at `s` from `light` with its shadow ray: (E, whether the ray
    /// reached the light; `None` where none was cast, the light's unshadowed contribution
    /// being zero).
    fn light_irradiance(&self, light: &GtLight, s: &Surface) -> (Vec3, Option<bool>) {
        if let Some(dir) = light.directional {
            let l = -dir;
            let cos = s.n.dot(l);
            if cos.is_nan() || cos <= 0.0 {
                return (Vec3::ZERO, None);
            }
            let e = light.radiance * cos;
            if e.max_element() <= 0.0 {
                return (Vec3::ZERO, None);
            }
            let origin = s.p + s.ng * self.eps;
            self.count(1);
            if self.bvh.any_hit(origin, l, self.eps, f32::INFINITY) {
                return (Vec3::ZERO, Some(false));
            }
            return (e, Some(true));
        }
        let to = light.position - s.p;
        // Guard: a receiver at the light position has no direction (the GPU clamps d² to
        // 1e-20 the same way).
        let d2 = to.length_squared().max(1e-20);
        let d = d2.sqrt();
        let l = to / d;
        let cos = s.n.dot(l);
        if cos.is_nan() || cos <= 0.0 {
            return (Vec3::ZERO, None);
        }
        // (A hard-edged cone, inner = outer, is guarded in `factor`; a receiver at the
        // light by the d² clamp above: receivers_at_the_light_and_hard_edged_cones_stay_finite.)
        let f = light.factor(-l);
        if f <= 0.0 {
            return (Vec3::ZERO, None);
        }
        let e = light.radiance * (f * cos / d2);
        if e.max_element() <= 0.0 {
            return (Vec3::ZERO, None);
        }
        let origin = s.p + s.ng * self.eps;
        let t_max = (to - s.ng * self.eps).length() - self.eps;
        self.count(1);
        if t_max > self.eps && self.bvh.any_hit(origin, l, self.eps, t_max) {
            return (Vec3::ZERO, Some(false));
        }
        (e, Some(true))
    }

    /// One cosine-weighted bounce sample of the irradiance at `x` from direction sample
    /// `u`: ρ(y) · E_d(y) for the surface y it reaches (0 for a miss or a direction below
    /// the geometric surface).
    fn bounce(&self, x: &Surface, u: Vec2) -> Vec3 {
        let r = u.x.sqrt();
        let phi = std::f32::consts::TAU * u.y;
        let (t, b) = onb(x.n);
        let z = (1.0 - u.x).max(0.0).sqrt();
        let dir = (t * (r * phi.cos()) + b * (r * phi.sin()) + x.n * z).normalize_or(x.n);
        // A shading normal tilted from the geometric one can send a direction into the
        // surface: it reaches nothing (the surface itself is in the way).
        if dir.dot(x.ng) <= 0.0 {
            return Vec3::ZERO;
        }
        let origin = x.p + x.ng * self.eps;
        match self.trace(origin, dir, self.eps, f32::INFINITY, x.p) {
            Some(y) => y.albedo * self.direct_irradiance(&y).0,
            None => Vec3::ZERO,
        }
    }

    /// Monte-Carlo irradiance at a point with unit normal `n` (facing the side that
    /// receives), `samples` cosine-weighted bounce samples from a lattice shifted by
    /// `rng`: for tests and point queries.
    pub fn irradiance_at(&self, p: Vec3, n: Vec3, samples: u32, seed: u64) -> Vec3 {
        let x = Surface {
            p,
            n,
            ng: n,
            albedo: Vec3::ONE,
        };
        let mut rng = Pcg32::for_pixel(seed, 0);
        let shift = Vec2::new(rng.next_f64() as f32, rng.next_f64() as f32);
        let mut sum = Vec3::ZERO;
        for k in 0..samples {
            sum += self.bounce(&x, lattice2(shift, k));
        }
        self.flush_rays();
        sum / samples.max(1) as f32
    }
}

/// The direct-light shadow rays at one surface point: how many were cast (one per light
/// that would light it unshadowed) and how many reached their light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct ShadowRays {
    cast: u32,
    reached: u32,
}

const R2: [f64; 2] = [0.754_877_666_246_692_7, 0.569_840_290_998_053_3];
/// The R4 sequence's steps: 1/g^k for g the root of x⁵ = x + 1.
const R4: [f64; 4] = [
    0.856_674_883_855_672_2,
    0.733_891_856_627_126_3,
    0.628_708_271_237_202_3,
    0.538_600_158_898_506_6,
];

/// Point k of the R2 lattice shifted by `shift` (Cranley–Patterson).
fn lattice2(shift: Vec2, k: u32) -> Vec2 {
    let f = |s: f32, a: f64| ((s as f64 + k as f64 * a).fract()) as f32;
    Vec2::new(f(shift.x, R2[0]), f(shift.y, R2[1]))
}

fn lattice4(shift: [f32; 4], k: u32) -> [f32; 4] {
    std::array::from_fn(|d| ((shift[d] as f64 + k as f64 * R4[d]).fract()) as f32)
}

/// Per pixel: the two halves' sums (direct radiance, irradiance, indirect radiance), the
/// centre's coverage, the albedo and the shadow rays' success fraction.
#[derive(Clone, Copy, Default)]
struct PixelResult {
    direct: [Vec3; 2],
    irradiance: [Vec3; 2],
    indirect: [Vec3; 2],
    albedo: Vec3,
    covered: bool,
    normal: Vec3,
    distance: f32,
    visibility: f32,
}

/// Render the ground truth of `scene` seen by its camera at `width × height`. With
/// `progress`, a bar with ETA (one tick per row) is drawn to stderr.
///
/// # Panics
/// When `p` fails [`GtParams::validate`].
pub fn render(scene: &Scene, width: u32, height: u32, p: &GtParams, progress: bool) -> GroundTruth {
    render_with(scene, width, height, p, progress, &Rows::default())
}

/// What a ground-truth render run elsewhere (a background thread) shares with its
/// caller: rows finished so far (for a progress bar drawn by the caller) and a flag that
/// stops it.
#[derive(Debug, Default)]
pub struct Rows {
    pub done: AtomicU32,
    /// Set: the rows not started yet are skipped (their pixels stay empty) and the render
    /// returns early; its images are then not a ground truth.
    pub cancel: AtomicBool,
}

/// [`render`] counting its rows in `rows` and stopping when `rows.cancel` is set.
pub fn render_with(
    scene: &Scene,
    width: u32,
    height: u32,
    p: &GtParams,
    progress: bool,
    rows: &Rows,
) -> GroundTruth {
    if let Err(e) = p.validate() {
        panic!("groundtruth::render: {e}");
    }
    let t0 = Instant::now();
    let tracer = Tracer::new(scene);
    let camera = PrimaryRays::new(scene, width, height);
    let (w, h) = (width as usize, height as usize);
    let half = p.half();
    let bar = progress.then(|| {
        crate::output::progress_bar(
            height as u64,
            "ground truth [{elapsed_precise}] {wide_bar} {pos}/{len} rows  ETA {eta}",
        )
    });
    let eye = scene.camera.eye;
    let mut pixels = vec![PixelResult::default(); w * h];
    pixels
        .par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(j, row)| {
            if rows.cancel.load(Ordering::Relaxed) {
                return;
            }
            // (Rays another tracer left on this thread are not this one's.)
            RAYS_HERE.with(|c| c.set(0));
            for (i, out) in row.iter_mut().enumerate() {
                let mut rng = Pcg32::for_pixel(p.seed, (j * w + i) as u64);
                *out = pixel(&tracer, &camera, eye, i, j, half, p.filter, &mut rng);
            }
            tracer.flush_rays();
            rows.done.fetch_add(1, Ordering::Relaxed);
            if let Some(bar) = &bar {
                bar.inc(1);
            }
        });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let inv = 1.0 / half as f32;
    let mut gt = GroundTruth {
        width,
        height,
        spp: 2 * half,
        filter: p.filter,
        direct: Vec::with_capacity(4 * w * h),
        indirect: Vec::with_capacity(4 * w * h),
        irradiance: Vec::with_capacity(4 * w * h),
        final_rgba: Vec::with_capacity(4 * w * h),
        albedo: Vec::with_capacity(4 * w * h),
        mask: pixels.iter().map(|q| q.covered).collect(),
        normal: pixels.iter().map(|q| q.normal).collect(),
        distance: pixels.iter().map(|q| q.distance).collect(),
        light_visibility: pixels.iter().map(|q| q.visibility).collect(),
        noise: GtNoise::default(),
        rays: 0,
        seconds: 0.0,
    };
    let mean = |v: [Vec3; 2]| (v[0] + v[1]) * (0.5 * inv);
    for q in &pixels {
        let push = |dst: &mut Vec<f32>, c: Vec3| dst.extend_from_slice(&[c.x, c.y, c.z, 1.0]);
        push(&mut gt.direct, mean(q.direct));
        push(&mut gt.indirect, mean(q.indirect));
        push(&mut gt.irradiance, mean(q.irradiance));
        push(&mut gt.final_rgba, mean(q.direct) + mean(q.indirect));
        push(&mut gt.albedo, q.albedo);
    }
    let noise = |halves: &dyn Fn(&PixelResult) -> [Vec3; 2]| {
        let (mut err, mut sig) = (0.0f64, 0.0f64);
        for q in pixels.iter().filter(|q| q.covered) {
            let [a, b] = halves(q);
            let (a, b) = (a * inv, b * inv);
            err += ((a - b) * 0.5).length_squared() as f64;
            sig += ((a + b) * 0.5).length_squared() as f64;
        }
        if sig > 0.0 {
            (err / sig).sqrt()
        } else {
            0.0
        }
    };
    gt.noise = GtNoise {
        direct: noise(&|q| q.direct),
        indirect: noise(&|q| q.indirect),
        irradiance: noise(&|q| q.irradiance),
        final_image: noise(&|q| [q.direct[0] + q.indirect[0], q.direct[1] + q.indirect[1]]),
    };
    gt.rays = tracer.rays.load(Ordering::Relaxed);
    gt.seconds = t0.elapsed().as_secs_f64();
    gt
}

/// One pixel's two halves of `half` samples each.
#[allow(clippy::too_many_arguments)]
fn pixel(
    tracer: &Tracer,
    camera: &PrimaryRays,
    eye: Vec3,
    i: usize,
    j: usize,
    half: u32,
    filter: PixelFilter,
    rng: &mut Pcg32,
) -> PixelResult {
    let mut out = PixelResult {
        visibility: 1.0,
        ..PixelResult::default()
    };
    let primary = |x: f64, y: f64| {
        let (o, d, t_max) = camera.ray_at(x, y)?;
        tracer.trace(o, d, 0.0, t_max, eye)
    };
    let centre = primary(i as f64 + 0.5, j as f64 + 0.5);
    out.covered = centre.is_some();
    if let Some(c) = &centre {
        out.albedo = c.albedo;
        out.normal = c.n;
        out.distance = c.p.distance(eye);
    }
    let (mut shadow_rays, mut lit) = (0u32, 0u32);
    let mut visible = |v: ShadowRays| {
        shadow_rays += v.cast;
        lit += v.reached;
    };
    match filter {
        PixelFilter::Center => {
            let Some(x) = centre else {
                return out;
            };
            let (e, v) = tracer.direct_irradiance(&x);
            visible(v);
            let direct = x.albedo / std::f32::consts::PI * e * half as f32;
            for h in 0..2 {
                let shift = Vec2::new(rng.next_f64() as f32, rng.next_f64() as f32);
                let mut e = Vec3::ZERO;
                for k in 0..half {
                    e += tracer.bounce(&x, lattice2(shift, k));
                }
                out.direct[h] = direct;
                out.irradiance[h] = e;
                out.indirect[h] = x.albedo / std::f32::consts::PI * e;
            }
        }
        PixelFilter::Box => {
            for h in 0..2 {
                let shift: [f32; 4] = std::array::from_fn(|_| rng.next_f64() as f32);
                for k in 0..half {
                    let u = lattice4(shift, k);
                    let Some(x) = primary(i as f64 + u[0] as f64, j as f64 + u[1] as f64) else {
                        continue;
                    };
                    let (e_d, v) = tracer.direct_irradiance(&x);
                    visible(v);
                    let e = tracer.bounce(&x, Vec2::new(u[2], u[3]));
                    out.direct[h] += x.albedo / std::f32::consts::PI * e_d;
                    out.irradiance[h] += e;
                    out.indirect[h] += x.albedo / std::f32::consts::PI * e;
                }
            }
        }
    }
    if shadow_rays > 0 {
        out.visibility = lit as f32 / shadow_rays as f32;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, Light, Material, Submesh, Vertex};

    fn scene(camera: Camera, light: Light) -> Scene {
        Scene {
            lights: vec![light],
            ..Scene::empty(camera)
        }
    }

    /// Append triangles `tris` (vertex positions with normals) as one submesh of albedo `a`.
    fn add_mesh(s: &mut Scene, verts: Vec<(Vec3, Vec3)>, idx: Vec<u32>, a: Vec3) {
        let base = s.vertices.len() as u32;
        let first = s.indices.len() as u32;
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for (p, n) in verts {
            lo = lo.min(p);
            hi = hi.max(p);
            s.vertices.push(Vertex {
                pos: p.into(),
                normal: n.into(),
                uv: [0.0, 0.0],
            });
        }
        s.indices.extend(idx.iter().map(|k| k + base));
        s.materials.push(Material {
            name: format!("m{}", s.materials.len()),
            albedo: a,
            texture: None,
        });
        s.submeshes.push(Submesh {
            name: format!("s{}", s.submeshes.len()),
            first_index: first,
            index_count: idx.len() as u32,
            material: s.materials.len() - 1,
            bounds_min: lo,
            bounds_max: hi,
        });
    }

    /// The quad o + s·e1 + t·e2 (s, t ∈ [0, 1]) split into `n × n` cells.
    fn add_plate(s: &mut Scene, o: Vec3, e1: Vec3, e2: Vec3, n: u32, a: Vec3) {
        let normal = e1.cross(e2).normalize();
        let mut v = Vec::new();
        let mut idx = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                v.push((
                    o + e1 * (i as f32 / n as f32) + e2 * (j as f32 / n as f32),
                    normal,
                ));
            }
        }
        for j in 0..n {
            for i in 0..n {
                let k = j * (n + 1) + i;
                idx.extend([k, k + 1, k + n + 2, k, k + n + 2, k + n + 1]);
            }
        }
        add_mesh(s, v, idx, a);
    }

    fn spot(position: Vec3, direction: Vec3, inner: f32, outer: f32, i: f32) -> Light {
        Light {
            position,
            kind: LightKind::Spot {
                direction,
                inner_deg: inner,
                outer_deg: outer,
            },
            intensity: i,
            color: Vec3::ONE,
        }
    }

    /// The spot's cone factor, written out again for the tests (linear in angle).
    fn cone(axis: Vec3, inner_deg: f64, outer_deg: f64, l: glam::DVec3) -> f64 {
        let ang = l
            .normalize()
            .dot(axis.as_dvec3().normalize())
            .clamp(-1.0, 1.0)
            .acos();
        let (a, b) = (inner_deg.to_radians(), outer_deg.to_radians());
        ((b - ang) / (b - a)).clamp(0.0, 1.0)
    }

    /// A directional light over a floor with a square plate above it: every lit point
    /// that faces up gets E cos θ (no distance falloff), the plate's shadow none, with the
    /// shadow ray running to infinity (an occluder far up the light's way shadows too).
    #[test]
    fn directional_light_gives_e_cos_theta_and_a_shadow() {
        let (albedo, e) = (0.5f32, 2.0f32);
        let dir = Vec3::new(1.0, -2.0, 0.0).normalize();
        let cos = -dir.y;
        let mut s = scene(
            Camera {
                eye: Vec3::new(0.0, 4.0, 0.01),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_deg: 30.0,
                near: 0.01,
                far: 100.0,
            },
            Light {
                position: Vec3::ZERO,
                kind: LightKind::Directional { direction: dir },
                intensity: e,
                color: Vec3::ONE,
            },
        );
        let a = Vec3::splat(albedo);
        add_plate(
            &mut s,
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::Z * 2.0,
            Vec3::X * 2.0,
            4,
            a,
        );
        add_plate(
            &mut s,
            Vec3::new(-0.25, 0.5, -0.25),
            Vec3::Z * 0.5,
            Vec3::X * 0.5,
            1,
            a,
        );
        // A plate far up the light's way, outside the camera's view, shadows the floor's
        // corner x, z < -0.6 (its shadow: x in [-1.6, -0.6], z in [-1.6, -0.6]).
        let far_up = -dir * 100.0;
        add_plate(
            &mut s,
            Vec3::new(-1.6, 0.0, -1.6) + far_up,
            Vec3::Z,
            Vec3::X,
            1,
            a,
        );
        let p = GtParams {
            spp: 2,
            seed: 1,
            filter: PixelFilter::Center,
        };
        let size = 64;
        let gt = render(&s, size, size, &p, false);
        let lit = albedo / std::f32::consts::PI * e * cos;
        let (mut dark, mut bright, mut n) = (0, 0, 0);
        for k in 0..(size * size) as usize {
            if !gt.mask[k] {
                continue;
            }
            n += 1;
            let d = gt.direct[4 * k];
            if d == 0.0 {
                dark += 1;
            } else {
                assert!(
                    (d / lit - 1.0).abs() < 1e-3,
                    "pixel {k}: direct {d}, expected {lit}"
                );
                bright += 1;
            }
        }
        // The near plate's visible shadow (1/8 of the floor seen from above) and the far
        // plate's corner (0.16 of the floor): about 3 % + 4 % of the view.
        let f = dark as f64 / n as f64;
        assert!(
            bright > 0 && (0.04..0.12).contains(&f),
            "shadowed fraction {f}"
        );
        // The far plate alone: without it the shadow is smaller.
        s.indices.truncate(s.indices.len() - 6);
        s.submeshes.pop();
        let gt2 = render(&s, size, size, &p, false);
        let dark2 = (0..(size * size) as usize)
            .filter(|&k| gt2.mask[k] && gt2.direct[4 * k] == 0.0)
            .count();
        assert!(
            dark2 < dark * 3 / 4,
            "far plate's shadow: {dark} vs {dark2} pixels"
        );
    }

    /// Largest relative difference `|a − b| / max(|a|, |b|)` over the colour channels of
    /// the RGBA images `a` and `b` where either is above `floor` (alpha is skipped), and
    /// how many such values there were.
    fn max_rel_diff(a: &[f32], b: &[f32], floor: f32) -> (f32, usize) {
        let (mut worst, mut n) = (0.0f32, 0);
        let rgb = |v: &[f32]| -> Vec<f32> {
            v.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
        };
        for (x, y) in rgb(a).iter().zip(&rgb(b)) {
            let m = x.abs().max(y.abs());
            if m > floor {
                worst = worst.max((x - y).abs() / m);
                n += 1;
            }
        }
        (worst, n)
    }

    /// Two lights (a spot and a coloured point light at different places) over a floor with
    /// a wall: every pixel's direct light and one-bounce irradiance is the sum of the two
    /// one-light renders. With the same seed each pixel traces the same camera and bounce
    /// rays whatever the lights, and a delta light's contribution is deterministic, so
    /// the sums agree to float rounding: measured ≤ 2e-7 relative, asserted < 1e-5 on
    /// every channel above 1e-6 (the two renders differ from either light alone by far
    /// more).
    #[test]
    fn two_lights_give_the_sum_of_their_one_light_renders() {
        let spot_light = spot(
            Vec3::new(0.4, 1.5, 0.3),
            Vec3::new(-0.8, -1.5, -0.3),
            25.0,
            40.0,
            2.0,
        );
        let point_light = Light {
            position: Vec3::new(-0.3, 1.1, -0.5),
            kind: LightKind::Point,
            intensity: 0.8,
            color: Vec3::new(1.0, 0.5, 0.25),
        };
        let mut both = scene(
            Camera {
                eye: Vec3::new(0.3, 1.6, 2.6),
                target: Vec3::new(-0.2, 0.3, 0.0),
                up: Vec3::Y,
                fov_y_deg: 50.0,
                near: 0.01,
                far: 100.0,
            },
            spot_light.clone(),
        );
        both.lights.push(point_light.clone());
        // Floor y = 0 and a wall x = −1, both x/z ∈ [−1, 1]: each lights the other.
        add_plate(
            &mut both,
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::Z * 2.0,
            Vec3::X * 2.0,
            4,
            Vec3::splat(0.6),
        );
        add_plate(
            &mut both,
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::Y * 2.0,
            Vec3::Z * 2.0,
            4,
            Vec3::new(0.7, 0.4, 0.2),
        );
        let only = |l: &Light| Scene {
            lights: vec![l.clone()],
            ..both.clone()
        };
        let p = GtParams {
            spp: 16,
            seed: 7,
            filter: PixelFilter::Center,
        };
        let size = 32;
        let two = render(&both, size, size, &p, false);
        let a = render(&only(&spot_light), size, size, &p, false);
        let b = render(&only(&point_light), size, size, &p, false);
        let sum =
            |x: &[f32], y: &[f32]| -> Vec<f32> { x.iter().zip(y).map(|(p, q)| p + q).collect() };
        for (what, got, one, other) in [
            ("direct", &two.direct, &a.direct, &b.direct),
            ("irradiance", &two.irradiance, &a.irradiance, &b.irradiance),
        ] {
            let (rel, n) = max_rel_diff(got, &sum(one, other), 1e-6);
            eprintln!("{what}: max relative difference {rel:e} over {n} channels");
            assert!(n > 1000, "{what}: only {n} lit channels");
            assert!(
                rel < 1e-5,
                "{what}: two lights vs the sum of one each: {rel}"
            );
            // Each light adds a share of its own: neither render alone is the sum.
            for single in [one, other] {
                let (rel, _) = max_rel_diff(got, single, 1e-6);
                assert!(rel > 0.1, "{what}: one light alone is within {rel} of both");
            }
        }
        // Where both lights reach a pixel, it casts both shadow rays.
        assert!(two.rays > a.rays.max(b.rays), "{} rays", two.rays);
    }

    /// Two equal point lights left and right above a floor, a small plate shadowing the
    /// floor's centre from the right one only: the centre pixel's light visibility is 0.5
    /// and its direct light the left light's alone; a pixel off to the side, reached by
    /// both, has visibility 1 and the sum of both.
    #[test]
    fn light_visibility_counts_the_shadow_rays_of_every_light() {
        let (albedo, intensity) = (0.5f32, 1.0f32);
        let point = |x: f32| Light {
            position: Vec3::new(x, 1.0, 0.0),
            kind: LightKind::Point,
            intensity,
            color: Vec3::ONE,
        };
        let mut s = scene(
            Camera {
                eye: Vec3::new(0.0, 3.0, 0.0),
                target: Vec3::ZERO,
                up: Vec3::NEG_Z,
                fov_y_deg: 40.0,
                near: 0.01,
                far: 100.0,
            },
            point(-1.0),
        );
        s.lights.push(point(1.0));
        let a = Vec3::splat(albedo);
        // Floor y = 0, x/z ∈ [−2, 2] (5 × 5 cells: the centre is inside a cell).
        add_plate(
            &mut s,
            Vec3::new(-2.0, 0.0, -2.0),
            Vec3::Z * 4.0,
            Vec3::X * 4.0,
            5,
            a,
        );
        // Across the segment from the floor's centre to the right light, (0.5, 0.5, 0);
        // from the camera it covers floor x ∈ [0.48, 0.72] only.
        add_plate(
            &mut s,
            Vec3::new(0.4, 0.5, -0.1),
            Vec3::Z * 0.2,
            Vec3::X * 0.2,
            1,
            a,
        );
        let p = GtParams {
            spp: 2,
            seed: 1,
            filter: PixelFilter::Center,
        };
        let size = 33;
        let gt = render(&s, size, size, &p, false);
        // The floor point at world (x, 0, 0) lit by a point light at (lx, 1, 0).
        let direct = |x: f32, lx: f32| {
            let d2 = (lx - x).powi(2) + 1.0;
            albedo / std::f32::consts::PI * intensity * (1.0 / d2.sqrt()) / d2
        };
        let centre = (16 * size + 16) as usize;
        assert!(gt.mask[centre]);
        assert_eq!(gt.light_visibility[centre], 0.5);
        let want = direct(0.0, -1.0);
        let got = gt.direct[4 * centre];
        assert!((got / want - 1.0).abs() < 1e-3, "centre: {got} vs {want}");
        // Column 4 sees the floor at x ≈ ±0.79 (either way the camera's right points):
        // both lights reach it.
        let side = (16 * size + 4) as usize;
        assert_eq!(gt.light_visibility[side], 1.0);
        let x = -(16.5 - 4.5) / 16.5 * 3.0 * 20f32.to_radians().tan();
        let want = direct(x, -1.0) + direct(x, 1.0);
        let got = gt.direct[4 * side];
        assert!((got / want - 1.0).abs() < 1e-3, "side: {got} vs {want}");
        // Only fractions of the two rays occur, and the right light's shadow is there.
        assert!(gt
            .light_visibility
            .iter()
            .all(|&v| v == 0.0 || v == 0.5 || v == 1.0));
        assert!(gt.light_visibility.iter().filter(|&&v| v == 0.5).count() > 4);
    }

    /// A closed diffuse sphere with a point light at its centre: the one-bounce irradiance
    /// is ρ·E_direct everywhere (a closed enclosure of uniform radiance L gives E = πL, and
    /// L = ρ/π · E_direct with E_direct = I/R² on the whole sphere).
    #[test]
    fn closed_sphere_with_a_point_light_at_its_centre() {
        let (radius, albedo, intensity) = (2.0f32, 0.6f32, 3.0f32);
        let mut s = scene(
            Camera {
                eye: Vec3::new(0.3, -0.2, 0.1),
                target: Vec3::new(1.0, 0.3, 0.5),
                up: Vec3::Y,
                fov_y_deg: 100.0,
                near: 0.01,
                far: 10.0,
            },
            Light {
                position: Vec3::ZERO,
                kind: LightKind::Point,
                intensity,
                color: Vec3::ONE,
            },
        );
        let (rings, segs) = (64u32, 128u32);
        let mut v = Vec::new();
        for r in 0..=rings {
            let th = std::f32::consts::PI * r as f32 / rings as f32;
            for k in 0..=segs {
                let ph = std::f32::consts::TAU * k as f32 / segs as f32;
                let n = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
                v.push((n * radius, n));
            }
        }
        let mut idx = Vec::new();
        for r in 0..rings {
            for k in 0..segs {
                let a = r * (segs + 1) + k;
                let b = a + segs + 1;
                idx.extend([a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        add_mesh(&mut s, v, idx, Vec3::splat(albedo));
        // 256 samples: one lost to a direction under a flat triangle's plane (the shading
        // normal is tilted up to 1.4° from it; P ≈ 6e-4 per sample) costs 0.4 % of a pixel.
        let p = GtParams {
            spp: 256,
            seed: 3,
            filter: PixelFilter::Center,
        };
        let gt = render(&s, 24, 24, &p, false);
        assert!(gt.mask.iter().all(|&m| m), "the camera is enclosed");
        let expected = albedo * intensity / (radius * radius);
        let mut worst = 0.0f32;
        let mut sum = 0.0f64;
        for (k, px) in gt.irradiance.chunks_exact(4).enumerate() {
            // The direct irradiance at this pixel's (tessellated) surface point, from the
            // direct radiance: E_d = π L_d / ρ.
            let e_direct = gt.direct[4 * k] * std::f32::consts::PI / albedo;
            assert!((e_direct / (intensity / (radius * radius)) - 1.0).abs() < 0.01);
            let rel = (px[0] / expected - 1.0).abs();
            worst = worst.max(rel);
            sum += px[0] as f64;
        }
        let mean = sum / (24.0 * 24.0) / expected as f64;
        eprintln!(
            "sphere: mean E_i / (ρ E_d) = {mean:.5}, worst pixel {worst:.4}, noise {:?}",
            gt.noise
        );
        // Tessellation (flat triangles 1.4° wide) and sampling keep every pixel within 1 %.
        assert!((mean - 1.0).abs() < 0.005, "mean ratio {mean}");
        assert!(worst < 0.01, "worst pixel off by {worst}");
        assert!(gt.noise.irradiance < 0.005, "noise {:?}", gt.noise);
        assert_eq!(
            gt.noise.direct, 0.0,
            "pixel-centre direct light is not sampled"
        );
    }

    /// A white square patch on the floor lit by a spot from above, a large ceiling above
    /// the light receiving: the irradiance there is the patch's exitance integrated with
    /// the point-to-area kernel (numerically, 400² cells), the same case as the exact
    /// model's analytic test in tests/suite/indirect.rs but with a larger patch (form factor
    /// ~0.03) so a few hundred thousand samples settle it.
    #[test]
    fn patch_form_factor() {
        let (half, light_h, ceiling_h, albedo, intensity) =
            (0.1f32, 0.3f32, 0.6f32, 0.8f32, 2.0f32);
        let mut s = scene(
            Camera {
                eye: Vec3::new(0.0, 0.05, 0.0),
                target: Vec3::new(0.0, 1.0, 0.0),
                up: Vec3::NEG_Z,
                fov_y_deg: 90.0,
                near: 0.01,
                far: 10.0,
            },
            spot(
                Vec3::new(0.0, light_h, 0.0),
                Vec3::NEG_Y,
                40.0,
                45.0,
                intensity,
            ),
        );
        let e1 = Vec3::new(2.0 * half, 0.0, 0.0);
        let e2 = Vec3::new(0.0, 0.0, 2.0 * half);
        add_plate(
            &mut s,
            Vec3::new(-half, 0.0, -half),
            e1,
            e2,
            1,
            Vec3::splat(albedo),
        );
        let c = 3.0;
        add_plate(
            &mut s,
            Vec3::new(-c, ceiling_h, -c),
            Vec3::new(2.0 * c, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0 * c),
            1,
            Vec3::splat(0.5),
        );
        let tracer = Tracer::new(&s);
        let exitance = |x: f64, z: f64| {
            let l = glam::DVec3::new(x, -(light_h as f64), z);
            let d2 = l.length_squared();
            let cos = light_h as f64 / d2.sqrt();
            let f = cone(Vec3::NEG_Y, 40.0, 45.0, l);
            albedo as f64 * intensity as f64 * f * cos / d2
        };
        for (px, pz) in [(0.0f64, 0.0f64), (0.15, 0.0), (0.1, 0.2), (-0.3, 0.1)] {
            let n = 400;
            let h = ceiling_h as f64;
            let da = (2.0 * half as f64 / n as f64).powi(2);
            let mut numeric = 0.0;
            for j in 0..n {
                for k in 0..n {
                    let x = -half as f64 + (j as f64 + 0.5) / n as f64 * 2.0 * half as f64;
                    let z = -half as f64 + (k as f64 + 0.5) / n as f64 * 2.0 * half as f64;
                    let d2 = (x - px).powi(2) + (z - pz).powi(2) + h * h;
                    numeric += exitance(x, z) * (h * h / d2) / (std::f64::consts::PI * d2) * da;
                }
            }
            let q = Vec3::new(px as f32, ceiling_h, pz as f32);
            let got = tracer.irradiance_at(q, Vec3::NEG_Y, 400_000, 5).x as f64;
            let rel = (got - numeric).abs() / numeric;
            eprintln!(
                "ceiling ({px}, {pz}): path tracer {got:.6}, integral {numeric:.6}, rel {rel:.4}"
            );
            // Measured ≤ 0.08 % (400k stratified samples; the integral is exact to 1e-5).
            assert!(rel < 0.005, "ceiling ({px}, {pz}): {got} vs {numeric}");
        }
    }

    /// A crease: a floor plate meeting a wall plate at a right angle, lit by a spot; the
    /// one-bounce irradiance on the floor near the crease (the RSM gather's near field) is
    /// the wall's directly lit exitance integrated with the point-to-area kernel over the
    /// wall (2000² cells), and the floor is planar, so the wall is its only source.
    #[test]
    fn crease_near_field() {
        let (albedo, intensity) = (0.7f32, 1.5f64);
        let light_pos = Vec3::new(0.5, 0.5, 0.1);
        let axis = Vec3::new(-1.0, -0.6, 0.0);
        let mut s = scene(
            Camera {
                eye: Vec3::new(1.5, 1.0, 0.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_deg: 60.0,
                near: 0.01,
                far: 10.0,
            },
            spot(light_pos, axis, 50.0, 70.0, intensity as f32),
        );
        // Floor y = 0, x ∈ [0, 1]; wall x = 0, y ∈ [0, 1]; both z ∈ [-0.5, 0.5].
        add_plate(
            &mut s,
            Vec3::new(0.0, 0.0, -0.5),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 0.0),
            4,
            Vec3::splat(0.5),
        );
        add_plate(
            &mut s,
            Vec3::new(0.0, 0.0, -0.5),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            4,
            Vec3::splat(albedo),
        );
        let tracer = Tracer::new(&s);
        let lp = light_pos.as_dvec3();
        // Exitance of wall point (0, y, z): ρ · I · cone · cos / d².
        let exitance = |y: f64, z: f64| {
            let to = lp - glam::DVec3::new(0.0, y, z);
            let d2 = to.length_squared();
            let cos = to.x / d2.sqrt();
            albedo as f64 * intensity * cone(axis, 50.0, 70.0, -to) * cos.max(0.0) / d2
        };
        for a in [0.02f64, 0.05, 0.15, 0.4] {
            let n = 2000;
            let d = 1.0 / n as f64;
            let mut numeric = 0.0;
            for j in 0..n {
                let y = (j as f64 + 0.5) * d;
                for k in 0..n {
                    let z = -0.5 + (k as f64 + 0.5) * d;
                    // Receiver (a, 0, 0) with normal +y; wall point (0, y, z), normal +x.
                    let r2 = a * a + y * y + z * z;
                    let kernel = (y * a) / (r2 * r2); // cos_x cos_y / r²
                    numeric += exitance(y, z) / std::f64::consts::PI * kernel * d * d;
                }
            }
            let q = Vec3::new(a as f32, 0.0, 0.0);
            let got = tracer.irradiance_at(q, Vec3::Y, 200_000, 9).x as f64;
            let rel = (got - numeric).abs() / numeric;
            eprintln!("crease at {a}: path tracer {got:.6}, integral {numeric:.6}, rel {rel:.4}");
            // Measured ≤ 0.01 % at 0.05 ... 0.4 from the crease.
            assert!(rel < 0.005, "floor {a} from the crease: {got} vs {numeric}");
        }
    }

    /// The guards at the light: a receiver at (or 1e-12 from) the light position stays
    /// finite (d² ≥ 1e-20), and a hard-edged cone (inner = outer) is a step, not a NaN.
    #[test]
    fn receivers_at_the_light_and_hard_edged_cones_stay_finite() {
        let cam = Camera {
            eye: Vec3::new(0.0, 2.0, 0.0),
            target: Vec3::ZERO,
            up: Vec3::Z,
            fov_y_deg: 60.0,
            near: 0.01,
            far: 10.0,
        };
        let mut s = scene(cam, spot(Vec3::ZERO, Vec3::Y, 30.0, 30.0, 1.0));
        add_plate(
            &mut s,
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0),
            1,
            Vec3::ONE,
        );
        let t = Tracer::new(&s);
        let light = &t.lights[0];
        assert_eq!(light.factor(Vec3::Y), 1.0);
        assert_eq!(light.factor(Vec3::new(1.0, 0.1, 0.0).normalize()), 0.0);
        let edge = Vec3::new(30f32.to_radians().sin(), 30f32.to_radians().cos(), 0.0);
        assert!(light.factor(edge).is_finite());
        for offset in [0.0, 1e-12, 1e-3] {
            let x = Surface {
                p: Vec3::new(0.0, offset, 0.0),
                n: Vec3::NEG_Y,
                ng: Vec3::NEG_Y,
                albedo: Vec3::ONE,
            };
            let (e, _) = t.direct_irradiance(&x);
            assert!(e.is_finite(), "offset {offset}: {e}");
        }
        // 1e-3 below the light, facing it: behind the upward spot's cone, so unlit.
        let x = Surface {
            p: Vec3::new(0.0, -1e-3, 0.0),
            n: Vec3::Y,
            ng: Vec3::Y,
            albedo: Vec3::ONE,
        };
        let (e, _) = t.direct_irradiance(&x);
        assert_eq!(e, Vec3::ZERO, "behind the spot's cone: unlit");
        let gt = render(
            &s,
            16,
            16,
            &GtParams {
                spp: 4,
                seed: 1,
                filter: PixelFilter::Box,
            },
            false,
        );
        assert!(gt.final_rgba.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn textures_are_sampled_like_the_gpu_sampler() {
        let t = crate::scene::Texture {
            path: "t".into(),
            width: 2,
            height: 1,
            rgba8: vec![0, 0, 0, 255, 255, 255, 255, 255],
        };
        let lt = LinearTexture::new(&t);
        // Texel centres give the texels; halfway between them the linear mean; REPEAT
        // wraps u = 0 between the last and the first texel.
        assert_eq!(lt.sample(Vec2::new(0.25, 0.5)), Vec3::ZERO);
        assert_eq!(lt.sample(Vec2::new(0.75, 0.5)), Vec3::ONE);
        assert!((lt.sample(Vec2::new(0.5, 0.5)).x - 0.5).abs() < 1e-6);
        assert!((lt.sample(Vec2::new(0.0, 0.5)).x - 0.5).abs() < 1e-6);
        assert!((lt.sample(Vec2::new(1.25, 7.5)).x).abs() < 1e-6);
        // Guard: NaN coordinates read texel (0, 0)'s neighbourhood, finite.
        assert!(lt.sample(Vec2::new(f32::NAN, 0.5)).is_finite());
    }

    /// `render_with` counts every row, gives `render`'s image, and a cancelled render
    /// traces no row (its pixels stay empty).
    #[test]
    fn rows_are_counted_and_a_cancelled_render_stops() {
        let s = Scene::default_scene();
        let p = GtParams {
            spp: 4,
            seed: 1,
            filter: PixelFilter::Center,
        };
        let rows = Rows::default();
        let a = render_with(&s, 12, 9, &p, false, &rows);
        assert_eq!(rows.done.load(Ordering::Relaxed), 9);
        assert_eq!(a.irradiance, render(&s, 12, 9, &p, false).irradiance);
        let cancelled = Rows::default();
        cancelled.cancel.store(true, Ordering::Relaxed);
        let b = render_with(&s, 12, 9, &p, false, &cancelled);
        assert_eq!(cancelled.done.load(Ordering::Relaxed), 0);
        assert!(b.mask.iter().all(|&m| !m) && b.rays == 0);
    }

    #[test]
    fn halves_are_independent_and_the_seed_is_deterministic() {
        let s = Scene::default_scene();
        let p = GtParams {
            spp: 8,
            seed: 1,
            filter: PixelFilter::Center,
        };
        let a = render(&s, 16, 16, &p, false);
        let b = render(&s, 16, 16, &p, false);
        assert_eq!(a.irradiance, b.irradiance, "same seed, same image");
        assert!(a.noise.irradiance > 0.0 && a.noise.irradiance.is_finite());
        let c = render(
            &s,
            16,
            16,
            &GtParams {
                seed: 2,
                ..p.clone()
            },
            false,
        );
        assert_ne!(a.irradiance, c.irradiance);
        assert!(GtParams {
            spp: 1,
            ..p.clone()
        }
        .validate()
        .is_err());
        assert!(GtParams {
            spp: MAX_SPP + 1,
            ..p
        }
        .validate()
        .is_err());
    }
}
