//! Ground-truth ambient occlusion, ray traced on the CPU — the reference the screen-space
//! AO pass (thesis §3.1) is measured against.
//!
//! Definition (the SAME one the GPU SSAO pass approximates):
//! - Primary hit: for pixel (i, j) cast the camera ray through the pixel centre using the
//!   inverse of `camera_view_proj` (compute from the same matrices so it lines up exactly
//!   with the rasterized G-buffer). No hit → AO = 1.0 (background).
//! - At the hit x, use the interpolated vertex normal (barycentric from u, v), normalized
//!   (fall back to the geometric normal if degenerate), flipped to face the camera
//!   (dot(n, eye − x) < 0 → n = −n), exactly as the G-buffer shader does.
//! - AO(x) = 1 − (1/N) Σ_i f(t_i / R) · [t_i < R], with N = rays_per_pixel cosine-weighted
//!   directions ω_i in the hemisphere around n, t_i the closest-hit distance along ω_i from
//!   x, R = radius, and the falloff f(u) = 1 − u (linear: an occluder touching the point
//!   occludes fully, one at distance R not at all). Equivalent to
//!   1 − (1/π)∫ f(t(ω)/R) cosθ dω.
//! - Self-intersection guard: start rays at t_min = 1e-4 · R (relative to the radius so it
//!   is scale-invariant: the scene scaled by 100 with R scaled by 100 must give the same
//!   AO) and offset the origin by n · 1e-4 · R.
//! - Stratify/jitter: per-pixel RNG seeded from (seed, pixel index) so results are
//!   deterministic for a given seed regardless of thread count.
//!
//! Implementation notes:
//! - Pixel (i, j) is column i (x right), row j (y down, row 0 = top), centre at
//!   NDC ((i + 0.5)/w·2 − 1, (j + 0.5)/h·2 − 1) — Vulkan NDC has y down, matching
//!   `renderer::project_to_pixel`. The primary ray is the segment between the unprojected
//!   NDC depths 1 and 0 (near and far plane: the camera uses reversed Z), unprojected in f64, so geometry clipped by the
//!   rasterizer's near/far planes is not hit here either. Both faces of a triangle are hit
//!   (the G-buffer pass draws without culling).
//! - The hit point is rebuilt from the barycentrics (it lies on the triangle's plane).
//! - Directions: a 2-D rank-1 lattice (the R2 sequence) with a per-pixel random
//!   Cranley–Patterson shift from the pixel's RNG, mapped to the cosine-weighted hemisphere
//!   (`sinθ = √u₁`, `φ = 2π u₂`). Each direction is uniformly distributed on its own
//!   (unbiased), while the N directions of one pixel are stratified.
//! - The sum is accumulated in f64; an unoccluded pixel gives exactly 1.0.

use super::bvh::{Bvh, Hit};
use crate::scene::{Scene, Vertex};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// Parameters of the reference AO.
#[derive(Clone, Debug, PartialEq)]
pub struct AoParams {
    /// Occlusion radius R in world units (the falloff reaches 0 at R).
    pub radius: f32,
    /// Hemisphere rays per pixel (N).
    pub rays_per_pixel: u32,
    /// Seed of the per-pixel random streams.
    pub seed: u64,
}

impl AoParams {
    /// Ok when radius is a positive finite number and rays_per_pixel ≥ 1.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(format!(
                "AO radius = {} must be a positive number",
                self.radius
            ));
        }
        if self.rays_per_pixel == 0 {
            return Err("AO rays per pixel must be at least 1".to_string());
        }
        Ok(())
    }
}

/// Relative self-intersection guard: rays start at `EPS_REL · R` along the ray, from an
/// origin moved `EPS_REL · R` along the normal.
const EPS_REL: f32 = 1e-4;

/// Reference AO of `scene` seen by its camera at `width × height`: one value per pixel,
/// row-major, top row first (see the module doc for the definition). Rows are traced in
/// parallel (rayon); with `progress`, a progress bar (one tick per row, with ETA) is drawn
/// to stderr.
///
/// # Panics
/// When `p` fails [`AoParams::validate`].
pub fn reference_ao(
    scene: &Scene,
    width: u32,
    height: u32,
    p: &AoParams,
    progress: bool,
) -> Vec<f32> {
    if let Err(e) = p.validate() {
        panic!("reference_ao: {e}");
    }
    let (w, h) = (width as usize, height as usize);
    let mut out = vec![1.0f32; w * h];
    if w == 0 || h == 0 {
        return out;
    }
    let bvh = Bvh::from_scene(scene);
    let camera = PrimaryRays::new(scene, width, height);

    let bar = progress.then(|| {
        crate::output::progress_bar(
            height as u64,
            "reference AO [{elapsed_precise}] {wide_bar} {pos}/{len} rows  ETA {eta}",
        )
    });

    out.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
        for (i, value) in row.iter_mut().enumerate() {
            let pixel = (j * w + i) as u64;
            let mut rng = Pcg32::for_pixel(p.seed, pixel);
            *value = match camera.hit(scene, &bvh, i as u32, j as u32) {
                Some((x, n)) => ao_estimate(&bvh, x, n, p.radius, p.rays_per_pixel, &mut rng).0,
                None => 1.0,
            };
        }
        if let Some(bar) = &bar {
            bar.inc(1);
        }
    });
    if let Some(bar) = bar {
        bar.finish();
    }
    out
}

/// Camera rays through pixel centres, from the inverse of `camera_view_proj`.
pub(crate) struct PrimaryRays {
    inv_view_proj: glam::DMat4,
    eye: Vec3,
    width: f64,
    height: f64,
}

impl PrimaryRays {
    pub(crate) fn new(scene: &Scene, width: u32, height: u32) -> PrimaryRays {
        let vp = crate::renderer::camera_view_proj(scene, width, height).as_dmat4();
        PrimaryRays {
            inv_view_proj: vp.inverse(),
            eye: scene.camera.eye,
            width: width as f64,
            height: height as f64,
        }
    }

    /// (origin on the near plane, unit direction, distance to the far plane) of the ray
    /// through the centre of pixel (i, j).
    fn ray(&self, i: u32, j: u32) -> Option<(Vec3, Vec3, f32)> {
        self.ray_at(i as f64 + 0.5, j as f64 + 0.5)
    }

    /// The same through the point (x, y) of the image, in pixels (x right, y down; the
    /// centre of pixel (i, j) is (i + 0.5, j + 0.5)).
    pub(crate) fn ray_at(&self, x: f64, y: f64) -> Option<(Vec3, Vec3, f32)> {
        let ndc_x = x / self.width * 2.0 - 1.0;
        let ndc_y = y / self.height * 2.0 - 1.0;
        // The camera uses reversed Z (near plane at depth 1, far plane at depth 0).
        let near = self
            .inv_view_proj
            .project_point3(DVec3::new(ndc_x, ndc_y, 1.0));
        let far = self
            .inv_view_proj
            .project_point3(DVec3::new(ndc_x, ndc_y, 0.0));
        let d = far - near;
        let len = d.length();
        if !(near.is_finite() && far.is_finite() && len > 0.0) {
            return None;
        }
        Some((near.as_vec3(), (d / len).as_vec3(), len as f32))
    }

    /// World position and camera-facing shading normal of the first surface seen through
    /// pixel (i, j), or None for background.
    fn hit(&self, scene: &Scene, bvh: &Bvh, i: u32, j: u32) -> Option<(Vec3, Vec3)> {
        let (o, d, t_max) = self.ray(i, j)?;
        let hit = bvh.intersect(o, d, 0.0, t_max)?;
        let h = HitTriangle::new(&scene.vertices, &scene.indices, &hit);
        Some((h.p, h.shading_normal(self.eye)))
    }
}

/// The triangle a ray hit and the hit point's barycentric interpolation of its vertices.
pub(crate) struct HitTriangle<'a> {
    pub vertices: [&'a Vertex; 3],
    /// The barycentric weights of the three vertices.
    pub w: Vec3,
    pub corners: [Vec3; 3],
    pub p: Vec3,
    /// The interpolated vertex normal (not normalized).
    pub normal: Vec3,
}

impl<'a> HitTriangle<'a> {
    /// `hit`'s triangle in the index list `indices` (three per triangle) of `vertices`.
    pub fn new(vertices: &'a [Vertex], indices: &[u32], hit: &Hit) -> Self {
        let k = hit.triangle as usize * 3;
        let vtx = |c: usize| &vertices[indices[k + c] as usize];
        let (a, b, c) = (vtx(0), vtx(1), vtx(2));
        let w0 = 1.0 - hit.u - hit.v;
        let (pa, pb, pc) = (Vec3::from(a.pos), Vec3::from(b.pos), Vec3::from(c.pos));
        let p = pa * w0 + pb * hit.u + pc * hit.v;
        let normal =
            Vec3::from(a.normal) * w0 + Vec3::from(b.normal) * hit.u + Vec3::from(c.normal) * hit.v;
        HitTriangle {
            vertices: [a, b, c],
            w: Vec3::new(w0, hit.u, hit.v),
            corners: [pa, pb, pc],
            p,
            normal,
        }
    }

    /// The G-buffer's normal at the hit, facing `eye` (`shading_normal`).
    pub fn shading_normal(&self, eye: Vec3) -> Vec3 {
        let [pa, pb, pc] = self.corners;
        shading_normal(self.normal, pa, pb, pc, self.p, eye)
    }
}

/// The G-buffer shader's normal: the interpolated normal normalized, or the geometric
/// normal when it vanishes (or +y when that does too), flipped to face the eye.
pub(crate) fn shading_normal(
    interp: Vec3,
    pa: Vec3,
    pb: Vec3,
    pc: Vec3,
    x: Vec3,
    eye: Vec3,
) -> Vec3 {
    let mut n = interp;
    let mut len2 = n.length_squared();
    // (NaN-safe: a NaN length also takes the fallback.)
    if len2.is_nan() || len2 <= 1e-12 {
        n = (pb - pa).cross(pc - pa);
        len2 = n.length_squared();
        if !(len2 > 0.0 && len2.is_finite()) {
            n = Vec3::Y;
            len2 = 1.0;
        }
    }
    n /= len2.sqrt();
    if n.dot(eye - x) < 0.0 {
        n = -n;
    }
    n
}

/// Monte-Carlo AO at point `x` with unit normal `n`: (estimate, standard error of the
/// estimate from the sample variance — conservative for the stratified directions used).
pub(crate) fn ao_estimate(
    bvh: &Bvh,
    x: Vec3,
    n: Vec3,
    radius: f32,
    rays: u32,
    rng: &mut Pcg32,
) -> (f32, f32) {
    // Self-intersection guard, relative to R so the result is scale-invariant: the origin
    // is lifted off the surface by 1e-4·R along n and hits closer than t_min = 1e-4·R are
    // ignored, so the surface the ray starts on (and its neighbours across an edge, at
    // float-rounding distance) cannot occlude it. The bias is below 1e-4 in f(t/R).
    let eps = EPS_REL * radius;
    let origin = x + n * eps;
    let (t, b) = onb(n);
    // Cranley–Patterson shift of the R2 lattice for this pixel.
    let (s1, s2) = (rng.next_f64(), rng.next_f64());
    const G: f64 = 1.324_717_957_244_746; // plastic number
    const A1: f64 = 1.0 / G;
    const A2: f64 = 1.0 / (G * G);
    let mut sum = 0.0f64;
    let mut sum2 = 0.0f64;
    for k in 0..rays {
        let u1 = (s1 + k as f64 * A1).fract();
        let u2 = (s2 + k as f64 * A2).fract();
        let r = u1.sqrt();
        let phi = std::f64::consts::TAU * u2;
        let (lx, ly, lz) = (r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt());
        let dir = (t * lx as f32 + b * ly as f32 + n * lz as f32).normalize_or(n);
        if let Some(hit_t) = bvh.occluded(origin, dir, eps, radius) {
            let f = (1.0 - hit_t as f64 / radius as f64).max(0.0);
            sum += f;
            sum2 += f * f;
        }
    }
    let nf = rays as f64;
    let mean = sum / nf;
    let var = if rays > 1 {
        ((sum2 - nf * mean * mean) / (nf - 1.0)).max(0.0)
    } else {
        0.0
    };
    ((1.0 - mean) as f32, (var / nf).sqrt() as f32)
}

/// Orthonormal basis (t, b) around unit n (Duff et al. 2017, branchless).
pub(crate) fn onb(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// PCG32 (XSH-RR), one stream per pixel.
pub(crate) struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    const MUL: u64 = 6_364_136_223_846_793_005;

    pub(crate) fn new(seed: u64, stream: u64) -> Pcg32 {
        let mut rng = Pcg32 {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    /// The stream of pixel `pixel` (row-major index) for `seed`.
    pub(crate) fn for_pixel(seed: u64, pixel: u64) -> Pcg32 {
        let mixed = splitmix64(pixel ^ splitmix64(seed));
        Pcg32::new(splitmix64(seed ^ mixed), mixed)
    }

    pub(crate) fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MUL).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1).
    pub(crate) fn next_f64(&mut self) -> f64 {
        let hi = (self.next_u32() as u64) << 21;
        let lo = (self.next_u32() >> 11) as u64;
        (hi | lo) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, Vertex};

    fn empty_scene(camera: Camera) -> Scene {
        Scene::empty(camera)
    }

    /// Append the quad `o + s·e1 + t·e2`, s, t ∈ [0, 1], with vertex normal `n`.
    fn add_quad(scene: &mut Scene, o: Vec3, e1: Vec3, e2: Vec3, n: Vec3) {
        let base = scene.vertices.len() as u32;
        for p in [o, o + e1, o + e1 + e2, o + e2] {
            scene.vertices.push(Vertex {
                pos: p.into(),
                normal: n.into(),
                uv: [0.0, 0.0],
            });
        }
        scene
            .indices
            .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    fn camera(eye: Vec3, target: Vec3) -> Camera {
        Camera {
            eye,
            target,
            up: Vec3::Y,
            fov_y_deg: 50.0,
            near: 0.05,
            far: 100.0,
        }
    }

    #[test]
    fn ao_open_plane_is_exactly_one() {
        let mut scene = empty_scene(camera(Vec3::new(0.0, 5.0, 3.0), Vec3::ZERO));
        let l = 1000.0;
        // Vertex normals point away from the camera: the shading normal must be flipped.
        add_quad(
            &mut scene,
            Vec3::new(-l, 0.0, -l),
            Vec3::new(2.0 * l, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0 * l),
            -Vec3::Y,
        );
        let (w, h) = (24, 16);
        let p = AoParams {
            radius: 3.0,
            rays_per_pixel: 64,
            seed: 1,
        };
        // Every pixel sees the plane (so this tests hits, not background).
        let bvh = Bvh::from_scene(&scene);
        let rays = PrimaryRays::new(&scene, w, h);
        for j in 0..h {
            for i in 0..w {
                let (x, n) = rays.hit(&scene, &bvh, i, j).expect("pixel sees the plane");
                assert!(x.y.abs() < 1e-3);
                assert_eq!(n, Vec3::Y, "normal flipped towards the camera");
            }
        }
        let ao = reference_ao(&scene, w, h, &p, false);
        assert_eq!(ao.len(), (w * h) as usize);
        assert!(ao.iter().all(|&v| v == 1.0), "{ao:?}");
    }

    #[test]
    fn ao_background_is_one() {
        // Camera looking away from the only quad.
        let mut scene = empty_scene(camera(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 5.0)));
        add_quad(
            &mut scene,
            Vec3::new(-1.0, 0.0, -3.0),
            Vec3::X * 2.0,
            Vec3::Y * 2.0,
            Vec3::Z,
        );
        let p = AoParams {
            radius: 1.0,
            rays_per_pixel: 8,
            seed: 0,
        };
        assert!(reference_ao(&scene, 8, 8, &p, false)
            .iter()
            .all(|&v| v == 1.0));
        assert!(reference_ao(&scene, 0, 8, &p, false).is_empty());
    }

    /// Closed form of the corner AO with linear falloff. Floor y = 0 (normal +y), wall
    /// x = 0 (the room is x > 0, y > 0), point on the floor at distance d from the wall,
    /// a = d / R. Directions hitting the wall within R are those with s = −ω_x > a, at
    /// t = d / s. On the unit sphere dω = ds dφ (φ around the x axis), ω_y = √(1−s²) cos φ,
    /// and ∫ over the upper half (φ ∈ (−π/2, π/2)) of ω_y dφ = 2√(1−s²), so
    ///   AO = 1 − (2/π) ∫_a^1 (1 − a/s) √(1−s²) ds = 1 − (2/π) (I₁ − a I₂),
    ///   I₁ = ∫_a^1 √(1−s²) ds = π/4 − (a√(1−a²) + asin a)/2,
    ///   I₂ = ∫_a^1 √(1−s²)/s ds = ln((1 + √(1−a²))/a) − √(1−a²).
    /// a → 0 (point on the edge line) gives 1/2: half the cosine-weighted hemisphere is
    /// the wall at distance 0; a ≥ 1 gives 1.
    fn corner_ao_exact(a: f64) -> f64 {
        if a >= 1.0 {
            return 1.0;
        }
        let c = (1.0 - a * a).sqrt();
        let i1 = std::f64::consts::FRAC_PI_4 - 0.5 * (a * c + a.asin());
        let i2 = ((1.0 + c) / a).ln() - c;
        1.0 - 2.0 / std::f64::consts::PI * (i1 - a * i2)
    }

    /// The same quantity straight from the definition 1 − (1/π)∫ f(t(ω)/R) cosθ dω, by a
    /// 2-D midpoint rule over (θ, φ) around the floor normal.
    fn corner_ao_numeric(a: f64) -> f64 {
        let (nt, np) = (1500, 1500);
        let (dt, dp) = (
            std::f64::consts::FRAC_PI_2 / nt as f64,
            std::f64::consts::TAU / np as f64,
        );
        let mut acc = 0.0;
        for it in 0..nt {
            let th = (it as f64 + 0.5) * dt;
            let (st, ct) = th.sin_cos();
            for ip in 0..np {
                let ph = (ip as f64 + 0.5) * dp;
                let s = -st * ph.cos(); // −ω_x; ω_y = cos θ
                if s > a {
                    acc += (1.0 - a / s) * ct * st * dt * dp;
                }
            }
        }
        1.0 - acc / std::f64::consts::PI
    }

    fn corner_scene(d: f32, floor_normal: Vec3) -> Scene {
        let target = Vec3::new(d, 0.0, 0.0);
        let mut scene = empty_scene(camera(target + Vec3::new(1.2, 2.0, 0.7), target));
        let l = 50.0;
        add_quad(
            &mut scene,
            Vec3::new(0.0, 0.0, -l),
            Vec3::X * l,
            Vec3::Z * 2.0 * l,
            floor_normal,
        );
        add_quad(
            &mut scene,
            Vec3::new(0.0, 0.0, -l),
            Vec3::Y * l,
            Vec3::Z * 2.0 * l,
            Vec3::X,
        );
        scene
    }

    #[test]
    fn ao_corner_closed_form_matches_numeric_integral() {
        for a in [0.05, 0.2, 0.5, 0.9] {
            let (e, n) = (corner_ao_exact(a), corner_ao_numeric(a));
            assert!(
                (e - n).abs() < 2e-4,
                "a = {a}: closed form {e}, numeric {n}"
            );
        }
        assert!((corner_ao_exact(1e-9) - 0.5).abs() < 1e-6);
        assert_eq!(corner_ao_exact(1.0), 1.0);
    }

    #[test]
    fn ao_corner_matches_analytic() {
        let radius = 0.8f32;
        for (k, a) in [0.1f32, 0.3, 0.6, 0.95].into_iter().enumerate() {
            let d = a * radius;
            let exact = corner_ao_exact(a as f64) as f32;
            // Whole pipeline: a 1×1 image whose pixel centre is the camera target. The
            // floor's vertex normals point down, so this also checks the flip.
            let scene = corner_scene(d, -Vec3::Y);
            let p = AoParams {
                radius,
                rays_per_pixel: 20_000,
                seed: 42 + k as u64,
            };
            let ao = reference_ao(&scene, 1, 1, &p, false)[0];
            assert!((ao - exact).abs() < 0.01, "a = {a}: AO {ao}, exact {exact}");

            // At the exact point: within 3 standard errors (a plain-MC bound, loose for the
            // stratified directions).
            let bvh = Bvh::from_scene(&scene);
            let mut rng = Pcg32::for_pixel(7 + k as u64, 0);
            let x = Vec3::new(d, 0.0, 0.0);
            let (est, se) = ao_estimate(&bvh, x, Vec3::Y, radius, 4096, &mut rng);
            eprintln!(
                "corner a = {a}: exact {exact:.5}, 1x1 image {ao:.5}, point {est:.5} ± {se:.5}"
            );
            assert!(se > 0.0);
            assert!(
                (est - exact).abs() <= 3.0 * se,
                "a = {a}: estimate {est} ± {se}, exact {exact}"
            );
        }
    }

    /// Shading normal seen through each pixel (zero for background).
    fn primary_normals(scene: &Scene, w: u32, h: u32) -> Vec<Vec3> {
        let bvh = Bvh::from_scene(scene);
        let rays = PrimaryRays::new(scene, w, h);
        (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| rays.hit(scene, &bvh, i, j).map_or(Vec3::ZERO, |(_, n)| n))
            .collect()
    }

    #[test]
    fn ao_scale_invariant() {
        let scene = Scene::default_scene();
        let p = AoParams {
            radius: 0.5,
            rays_per_pixel: 64,
            seed: 9,
        };
        let (w, h) = (32, 24);
        let a = reference_ao(&scene, w, h, &p, false);
        let big = scene.scaled(100.0);
        let pb = AoParams {
            radius: p.radius * 100.0,
            ..p.clone()
        };
        let b = reference_ao(&big, w, h, &pb, false);
        // A pixel centre that lands (within float rounding) on an edge between two
        // surfaces may see the other surface after scaling — the AO is discontinuous
        // there (at 32×24 six pixel centres lie within float rounding of the floor/side-wall
        // edges or of the room's open front edge; 12 with the reversed-Z unprojection).
        // Those are excluded; at most 2 %.
        let (na, nb) = (primary_normals(&scene, w, h), primary_normals(&big, w, h));
        let same: Vec<bool> = na
            .iter()
            .zip(&nb)
            .map(|(x, y)| x.dot(*y) > 0.999 || x == y)
            .collect();
        let flipped = same.iter().filter(|&&s| !s).count();
        assert!(
            flipped * 50 <= na.len(),
            "{flipped} pixels see a different surface"
        );
        let diffs: Vec<f32> = a
            .iter()
            .zip(&b)
            .zip(&same)
            .filter(|(_, &s)| s)
            .map(|((x, y), _)| (x - y).abs())
            .collect();
        let max = diffs.iter().copied().fold(0.0f32, f32::max);
        // A secondary ray that grazes an edge can flip between hit and miss after scaling
        // (one ray of 64 = 0.0156); allow that at ≤ 1 % of pixels, nothing larger.
        let off = diffs.iter().filter(|&&d| d > 1e-3).count();
        eprintln!(
            "scale ×100: {flipped} edge pixels excluded, {off} pixels > 1e-3, max abs diff {max:e}"
        );
        assert!(
            off * 100 <= diffs.len(),
            "{off} pixels differ by more than 1e-3"
        );
        assert!(max <= 1.0 / 64.0 + 1e-4, "max |AO - AO(×100)| = {max}");
        assert!(
            a.iter().any(|&v| v < 0.9),
            "the scene should have occlusion"
        );
    }

    #[test]
    fn ao_deterministic_across_runs_and_threads() {
        let scene = Scene::default_scene();
        let p = AoParams {
            radius: 0.5,
            rays_per_pixel: 16,
            seed: 123,
        };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| reference_ao(&scene, 20, 15, &p, false))
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, reference_ao(&scene, 20, 15, &p, false));
        let other = reference_ao(
            &scene,
            20,
            15,
            &AoParams {
                seed: 124,
                ..p.clone()
            },
            false,
        );
        assert_ne!(one, other, "a different seed gives different noise");
        assert!(one.iter().all(|v| (0.0..=1.0).contains(v)));
    }

    #[test]
    fn ao_params_validate() {
        let ok = AoParams {
            radius: 1.0,
            rays_per_pixel: 1,
            seed: 0,
        };
        assert!(ok.validate().is_ok());
        for r in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let e = AoParams {
                radius: r,
                ..ok.clone()
            }
            .validate()
            .unwrap_err();
            assert!(e.contains("radius"), "{e}");
        }
        let e = AoParams {
            rays_per_pixel: 0,
            ..ok
        }
        .validate()
        .unwrap_err();
        assert!(e.contains("rays"), "{e}");
    }

    #[test]
    fn pcg_streams_differ_and_are_uniform() {
        let mut a = Pcg32::for_pixel(1, 0);
        let mut b = Pcg32::for_pixel(1, 1);
        let xa: Vec<u32> = (0..8).map(|_| a.next_u32()).collect();
        let xb: Vec<u32> = (0..8).map(|_| b.next_u32()).collect();
        assert_ne!(xa, xb);
        let mut r = Pcg32::for_pixel(5, 5);
        let mean = (0..100_000).map(|_| r.next_f64()).sum::<f64>() / 100_000.0;
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
    }
}
