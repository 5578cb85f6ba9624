//! The references a bench row is measured against, computed once per scene and view and
//! cached on disk:
//! - ray-traced AO (`reference::ao`, CPU), keyed by the scene's geometry and camera, the
//!   resolution, the AO radius, the rays per pixel and the seed (the light, materials and
//!   RSM do not change it);
//! - the exact-model indirect irradiance (Eq. 2 over every RSM texel, GPU) together with
//!   the direct light and the albedo of the same view, keyed by the scene's geometry,
//!   materials, camera and every light, the resolution, the RSM size, the shadow settings
//!   and the SPIR-V of the shaders that produce them.
//!
//! - the physical ground truth (`reference::groundtruth`, CPU path tracer: direct light and
//!   one diffuse bounce with visibility), keyed by the scene, the resolution and its fixed
//!   sample count and seed — one per scene and resolution, independent of every row's
//!   settings (RSM size included).
//!
//! A key is a readable string; the file name carries its 64-bit FNV-1a hash and the file
//! stores the whole key, so a hash collision is detected and recomputed, not reused.

use crate::gpu::Context;
use crate::renderer::{Renderer, Settings, View};
use crate::scene::{LightKind, Scene};
use anyhow::{bail, Context as _, Result};
use std::collections::HashMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Bump when what a reference means changes (invalidates every cached file).
pub const REFERENCE_VERSION: u32 = 1;
/// Version of the exact model's banding (`Indirect::exact`), part of the exact-indirect
/// key: 2 since the band budget counts the visibility march (before, llvmpipe's loop
/// limit cut a few per cent of every sum, so those cached references are not reused).
pub const EXACT_BANDS_VERSION: u32 = 2;
const MAGIC: &[u8; 8] = b"BNCREF01";

/// FNV-1a, 64 bit: stable across Rust versions and platforms (unlike `DefaultHasher`).
#[derive(Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub fn bytes(&mut self, data: &[u8]) -> &mut Self {
        for &b in data {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        self
    }
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }
    pub fn f32s(&mut self, v: &[f32]) -> &mut Self {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
        self
    }
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// Hash of what the AO reference sees: triangle positions and normals, and the camera.
pub fn geometry_camera_hash(scene: &Scene) -> u64 {
    let mut h = Fnv::default();
    h.u64(scene.vertices.len() as u64);
    for v in &scene.vertices {
        h.f32s(&v.pos).f32s(&v.normal);
    }
    h.bytes(bytemuck::cast_slice(&scene.indices));
    let c = &scene.camera;
    h.f32s(&c.eye.to_array())
        .f32s(&c.target.to_array())
        .f32s(&c.up.to_array())
        .f32s(&[c.fov_y_deg, c.near, c.far]);
    h.finish()
}

/// Hash of everything the rasterized references see: geometry (with UVs), submeshes,
/// materials, textures, camera and lights.
pub fn scene_hash(scene: &Scene) -> u64 {
    let mut h = Fnv::default();
    h.u64(geometry_camera_hash(scene));
    for v in &scene.vertices {
        h.f32s(&v.uv);
    }
    for m in &scene.submeshes {
        h.u64(m.first_index as u64)
            .u64(m.index_count as u64)
            .u64(m.material as u64);
    }
    for m in &scene.materials {
        h.f32s(&m.albedo.to_array())
            .u64(m.texture.map_or(u64::MAX, |t| t as u64));
    }
    for t in &scene.textures {
        h.u64(t.width as u64).u64(t.height as u64).bytes(&t.rgba8);
    }
    h.u64(scene.lights.len() as u64);
    for l in &scene.lights {
        h.f32s(&l.position.to_array())
            .f32s(&l.color.to_array())
            .f32s(&[l.intensity]);
        match &l.kind {
            LightKind::Spot {
                direction: axis,
                inner_deg: inner,
                outer_deg: outer,
            } => {
                h.f32s(&axis.to_array()).f32s(&[*inner, *outer]);
            }
            LightKind::Point => {
                h.u64(u64::MAX);
            }
            LightKind::Directional { direction } => {
                h.u64(u64::MAX - 1).f32s(&direction.to_array());
            }
        }
    }
    h.finish()
}

/// Hash of the SPIR-V that renders the G-buffer, RSM, direct light and exact model.
fn shader_hash() -> u64 {
    use crate::shaders::*;
    let mut h = Fnv::default();
    for spv in [
        GBUFFER_VERT,
        GBUFFER_FRAG,
        RSM_VERT,
        RSM_FRAG,
        SHADOW_MAP_VERT,
        FULLSCREEN_VERT,
        DIRECT_LIGHT_FRAG,
        COMPOSITE_FRAG,
        INDIRECT_EXACT_COMP,
    ] {
        h.u64(spv.spv.len() as u64).bytes(spv.spv);
    }
    h.finish()
}

/// Which reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RefKind {
    /// Ray-traced AO.
    Ao,
    /// Exact-model indirect irradiance + direct light + albedo.
    Indirect,
    /// Path-traced ground truth.
    GroundTruth,
}

/// One reference lookup: what was asked, whether it was computed (else loaded from disk
/// or reused from memory) and how long that took.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RefEvent {
    pub kind: RefKind,
    pub scene: String,
    pub key: String,
    pub path: PathBuf,
    /// Computed now (false: read from the cache file).
    pub computed: bool,
    pub seconds: f64,
}

/// Ray-traced AO, one value per pixel.
pub struct AoRef {
    pub width: u32,
    pub height: u32,
    pub ao: Vec<f32>,
}

/// Exact indirect irradiance, direct light and albedo of one view (RGB each), and the
/// geometry mask.
pub struct IndirectRef {
    pub width: u32,
    pub height: u32,
    pub exact: Vec<f32>,
    pub direct: Vec<f32>,
    pub albedo: Vec<f32>,
    pub mask: Vec<bool>,
}

impl IndirectRef {
    /// The reference final image (RGB), composed as shaders/composite.frag does:
    /// direct + albedo · (E · intensity / π + ambient) · AO.
    pub fn compose(&self, ao: &[f32], intensity: f32, ambient: f32) -> Vec<f32> {
        let k = intensity / std::f32::consts::PI;
        let mut out = Vec::with_capacity(self.direct.len());
        for (i, &a) in ao.iter().enumerate() {
            for c in 0..3 {
                let j = 3 * i + c;
                out.push(self.direct[j] + self.albedo[j] * (self.exact[j] * k + ambient) * a);
            }
        }
        out
    }
}

/// The path-traced ground truth of one view (RGB each), its masks and its noise.
pub struct GtRef {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub final_rgb: Vec<f32>,
    pub direct: Vec<f32>,
    /// Indirect radiance ρ/π · E.
    pub indirect: Vec<f32>,
    /// Indirect irradiance E.
    pub irradiance: Vec<f32>,
    /// Centre-ray coverage, and interior pixels (`GroundTruth::interior_mask(1)`).
    pub mask: Vec<bool>,
    pub interior: Vec<bool>,
    pub noise: crate::eval::reference::groundtruth::GtNoise,
}

/// Progress callbacks of a reference computation.
pub trait RefProgress {
    /// A reference is being computed (`what` describes it).
    fn reference_started(&self, what: &str);
    /// `done` of `total` tiles of the exact model.
    fn reference_tiles(&self, done: u32, total: u32);
}

/// References on disk under one directory, with the ones of the current scene in memory.
pub struct ReferenceCache {
    dir: PathBuf,
    ao: HashMap<String, Arc<AoRef>>,
    indirect: HashMap<String, Arc<IndirectRef>>,
    gt: HashMap<String, Arc<GtRef>>,
    /// Every lookup, in order.
    pub events: Vec<RefEvent>,
}

pub(super) fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl ReferenceCache {
    pub fn new(dir: &Path) -> Result<ReferenceCache> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the cache directory {}", dir.display()))?;
        Ok(ReferenceCache {
            dir: dir.to_path_buf(),
            ao: HashMap::new(),
            indirect: HashMap::new(),
            gt: HashMap::new(),
            events: Vec::new(),
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Log one lookup.
    fn record(
        &mut self,
        kind: RefKind,
        scene: &Scene,
        key: &str,
        path: PathBuf,
        computed: bool,
        t0: std::time::Instant,
    ) {
        self.events.push(RefEvent {
            kind,
            scene: scene.name.clone(),
            key: key.to_string(),
            path,
            computed,
            seconds: t0.elapsed().as_secs_f64(),
        });
    }

    /// Forget the in-memory copies (the files stay).
    pub fn clear_memory(&mut self) {
        self.ao.clear();
        self.indirect.clear();
        self.gt.clear();
    }

    fn path(&self, prefix: &str, scene: &Scene, key: &str) -> PathBuf {
        let h = Fnv::default().bytes(key.as_bytes()).finish();
        self.dir
            .join(format!("{prefix}-{}-{h:016x}.bin", sanitize(&scene.name)))
    }

    /// The AO key for `scene` at `settings`' resolution and radius.
    pub fn ao_key(scene: &Scene, settings: &Settings, rays: u32, seed: u64) -> String {
        let radius = crate::renderer::ssao_radius(scene, settings);
        format!(
            "ao v{REFERENCE_VERSION} geometry+camera {:016x} {}x{} radius {radius:e} ({:08x}) rays {rays} seed {seed}",
            geometry_camera_hash(scene),
            settings.width,
            settings.height,
            radius.to_bits()
        )
    }

    /// The exact-indirect key for `scene` at `settings`' resolution, RSM size and shadows.
    pub fn indirect_key(scene: &Scene, settings: &Settings) -> String {
        format!(
            "indirect v{REFERENCE_VERSION}.{EXACT_BANDS_VERSION} scene {:016x} shaders {:016x} {}x{} rsm {} shadows {} offset {:08x} layers {}",
            scene_hash(scene),
            shader_hash(),
            settings.width,
            settings.height,
            settings.shadow_map_size,
            settings.shadows,
            settings.shadow_normal_offset.to_bits(),
            crate::renderer::light_layers(scene, settings)
        )
    }

    /// Ray-traced AO for `scene` at `settings` (resolution, SSAO radius).
    pub fn ao(
        &mut self,
        scene: &Scene,
        settings: &Settings,
        rays: u32,
        seed: u64,
        progress: &dyn RefProgress,
    ) -> Result<Arc<AoRef>> {
        let key = Self::ao_key(scene, settings, rays, seed);
        if let Some(r) = self.ao.get(&key) {
            return Ok(r.clone());
        }
        let path = self.path("ao", scene, &key);
        let t0 = std::time::Instant::now();
        let (r, computed) = match read_planes(&path, &key) {
            Some((w, h, mut planes))
                if (w, h) == (settings.width, settings.height)
                    && planes.len() == 1
                    && planes[0].0 == "ao"
                    && planes[0].1 == 1 =>
            {
                (
                    AoRef {
                        width: w,
                        height: h,
                        ao: planes.remove(0).2,
                    },
                    false,
                )
            }
            _ => {
                let (w, h) = (settings.width, settings.height);
                progress.reference_started(&format!(
                    "{}: ray-traced AO {w}x{h}, {rays} rays/pixel",
                    scene.name
                ));
                let params = crate::eval::reference::ao::AoParams {
                    radius: crate::renderer::ssao_radius(scene, settings),
                    rays_per_pixel: rays,
                    seed,
                };
                params.validate().map_err(anyhow::Error::msg)?;
                let ao = crate::eval::reference::ao::reference_ao(scene, w, h, &params, false);
                write_planes(&path, &key, w, h, &[("ao", 1, &ao)])?;
                (
                    AoRef {
                        width: w,
                        height: h,
                        ao,
                    },
                    true,
                )
            }
        };
        self.record(RefKind::Ao, scene, &key, path, computed, t0);
        let r = Arc::new(r);
        self.ao.insert(key, r.clone());
        Ok(r)
    }

    /// Exact indirect irradiance + direct + albedo for `scene` at `settings` (resolution,
    /// RSM size, shadows; the sampling settings do not matter).
    pub fn indirect(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        settings: &Settings,
        tile: u32,
        progress: &dyn RefProgress,
    ) -> Result<Arc<IndirectRef>> {
        let key = Self::indirect_key(scene, settings);
        if let Some(r) = self.indirect.get(&key) {
            return Ok(r.clone());
        }
        let path = self.path("indirect", scene, &key);
        let t0 = std::time::Instant::now();
        let loaded = read_planes(&path, &key).and_then(|(w, h, mut planes)| {
            if (w, h) != (settings.width, settings.height) {
                return None;
            }
            let mut take = |name: &str, channels: u32| {
                let i = planes.iter().position(|p| p.0 == name && p.1 == channels)?;
                Some(std::mem::take(&mut planes[i].2))
            };
            let exact = take("exact", 3)?;
            let direct = take("direct", 3)?;
            let albedo = take("albedo", 3)?;
            let mask = take("mask", 1)?;
            Some(IndirectRef {
                width: w,
                height: h,
                exact,
                direct,
                albedo,
                mask: mask.iter().map(|&m| m > 0.5).collect(),
            })
        });
        let (r, computed) = match loaded {
            Some(r) => (r, false),
            None => {
                progress.reference_started(&format!(
                    "{}: exact indirect {}x{}, RSM {}²",
                    scene.name, settings.width, settings.height, settings.shadow_map_size
                ));
                let r = compute_indirect(ctx, scene, settings, tile, progress)?;
                let mask: Vec<f32> = r.mask.iter().map(|&m| m as u8 as f32).collect();
                write_planes(
                    &path,
                    &key,
                    r.width,
                    r.height,
                    &[
                        ("exact", 3, &r.exact),
                        ("direct", 3, &r.direct),
                        ("albedo", 3, &r.albedo),
                        ("mask", 1, &mask),
                    ],
                )?;
                (r, true)
            }
        };
        self.record(RefKind::Indirect, scene, &key, path, computed, t0);
        let r = Arc::new(r);
        self.indirect.insert(key, r.clone());
        Ok(r)
    }
}

impl ReferenceCache {
    /// The ground-truth key for `scene` at `width × height` with `spp` samples and `seed`.
    pub fn gt_key(scene: &Scene, width: u32, height: u32, spp: u32, seed: u64) -> String {
        format!(
            "groundtruth v{REFERENCE_VERSION}.{} scene {:016x} {width}x{height} spp {spp} seed {seed} filter center",
            crate::eval::reference::groundtruth::GT_VERSION,
            scene_hash(scene),
        )
    }

    /// The path-traced ground truth of `scene` at `width × height` (pixel centres), with
    /// `spp` samples per pixel.
    pub fn groundtruth(
        &mut self,
        scene: &Scene,
        (width, height): (u32, u32),
        spp: u32,
        seed: u64,
        progress: &dyn RefProgress,
    ) -> Result<Arc<GtRef>> {
        use crate::eval::reference::groundtruth::{self as gt, GtNoise, GtParams, PixelFilter};
        let key = Self::gt_key(scene, width, height, spp, seed);
        if let Some(r) = self.gt.get(&key) {
            return Ok(r.clone());
        }
        let path = self.path("groundtruth", scene, &key);
        let noise_path = path.with_extension("noise.json");
        let t0 = std::time::Instant::now();
        let noise: Option<GtNoise> = std::fs::read_to_string(&noise_path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let loaded = noise.and_then(|noise| {
            let (w, h, mut planes) = read_planes(&path, &key)?;
            if (w, h) != (width, height) {
                return None;
            }
            let mut take = |name: &str, channels: u32| {
                let i = planes.iter().position(|p| p.0 == name && p.1 == channels)?;
                Some(std::mem::take(&mut planes[i].2))
            };
            let flag = |v: Vec<f32>| v.iter().map(|&m| m > 0.5).collect();
            Some(GtRef {
                width,
                height,
                spp,
                final_rgb: take("final", 3)?,
                direct: take("direct", 3)?,
                indirect: take("indirect", 3)?,
                irradiance: take("irradiance", 3)?,
                mask: flag(take("mask", 1)?),
                interior: flag(take("interior", 1)?),
                noise,
            })
        });
        let (r, computed) = match loaded {
            Some(r) => (r, false),
            None => {
                progress.reference_started(&format!(
                    "{}: ground truth {width}x{height}, {spp} samples/pixel",
                    scene.name
                ));
                let params = GtParams {
                    spp,
                    seed,
                    filter: PixelFilter::Center,
                };
                params.validate().map_err(anyhow::Error::msg)?;
                let g = gt::render(scene, width, height, &params, false);
                let flags = |m: &[bool]| m.iter().map(|&b| b as u8 as f32).collect::<Vec<_>>();
                let r = GtRef {
                    width,
                    height,
                    spp: g.spp,
                    final_rgb: rgb(&g.final_rgba),
                    direct: rgb(&g.direct),
                    indirect: rgb(&g.indirect),
                    irradiance: rgb(&g.irradiance),
                    interior: g.interior_mask(1),
                    mask: g.mask.clone(),
                    noise: g.noise,
                };
                write_planes(
                    &path,
                    &key,
                    width,
                    height,
                    &[
                        ("final", 3, &r.final_rgb),
                        ("direct", 3, &r.direct),
                        ("indirect", 3, &r.indirect),
                        ("irradiance", 3, &r.irradiance),
                        ("mask", 1, &flags(&r.mask)),
                        ("interior", 1, &flags(&r.interior)),
                    ],
                )?;
                std::fs::write(&noise_path, serde_json::to_string(&r.noise)?)
                    .with_context(|| format!("cannot write {}", noise_path.display()))?;
                (r, true)
            }
        };
        self.record(RefKind::GroundTruth, scene, &key, path, computed, t0);
        let r = Arc::new(r);
        self.gt.insert(key, r.clone());
        Ok(r)
    }
}

fn rgb(rgba: &[f32]) -> Vec<f32> {
    crate::app::rgb(rgba)
}

/// One renderer: the direct-light and albedo views, then the exact model on its G-buffer.
fn compute_indirect(
    ctx: &Context,
    scene: &Scene,
    settings: &Settings,
    tile: u32,
    progress: &dyn RefProgress,
) -> Result<IndirectRef> {
    let mut s = settings.clone();
    s.indirect.enabled = true;
    // The exact model is the thesis' physics (Eq. 2 over every texel, no visibility):
    // visibility would multiply its cost by the march steps and is judged against the
    // ground truth instead. The albedo view is read at float precision (f16) whatever
    // the row's target, so the reference does not inherit an 8-bit rounding.
    s.indirect.visibility = crate::passes::indirect::Visibility::Off;
    s.albedo = crate::passes::gbuffer::AlbedoFormat::F16;
    s.view = View::Direct;
    let mut r = Renderer::new(ctx, scene, s)?;
    let result = (|| -> Result<IndirectRef> {
        r.render_frame(ctx, true)?;
        let direct = rgb(&r.read_images()?.hdr);
        r.settings.view = View::Albedo;
        r.update_uniforms(scene)?;
        r.render_frame(ctx, true)?;
        let albedo = rgb(&r.read_images()?.hdr);
        let exact = r.exact_indirect(ctx, tile, |done, total| {
            progress.reference_tiles(done, total)
        })?;
        let mask = exact.chunks_exact(4).map(|p| p[3] > 0.5).collect();
        Ok(IndirectRef {
            width: settings.width,
            height: settings.height,
            exact: rgb(&exact),
            direct,
            albedo,
            mask,
        })
    })();
    drop(r);
    result
}

type Plane = (String, u32, Vec<f32>);

/// Write `planes` (name, channels, values) atomically: a temporary file, then a rename.
fn write_planes(
    path: &Path,
    key: &str,
    width: u32,
    height: u32,
    planes: &[(&str, u32, &Vec<f32>)],
) -> Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    let put_u32 = |out: &mut Vec<u8>, v: u32| out.extend_from_slice(&v.to_le_bytes());
    put_u32(&mut out, key.len() as u32);
    out.extend_from_slice(key.as_bytes());
    put_u32(&mut out, width);
    put_u32(&mut out, height);
    put_u32(&mut out, planes.len() as u32);
    for (name, channels, data) in planes {
        if data.len() != (width * height * channels) as usize {
            bail!(
                "reference plane {name}: {} values for {width}x{height}x{channels}",
                data.len()
            );
        }
        put_u32(&mut out, name.len() as u32);
        out.extend_from_slice(name.as_bytes());
        put_u32(&mut out, *channels);
        for v in data.iter() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&out)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().with_context(|| format!("cannot write the reference {}", path.display()))?;
    // A readable description of the key next to the data.
    let _ = std::fs::write(path.with_extension("txt"), format!("{key}\n"));
    Ok(())
}

/// Read a file written by `write_planes` whose stored key is `key`; None when it is
/// missing, truncated, of another format or for another key.
fn read_planes(path: &Path, key: &str) -> Option<(u32, u32, Vec<Plane>)> {
    let mut data = Vec::new();
    std::fs::File::open(path)
        .ok()?
        .read_to_end(&mut data)
        .ok()?;
    let mut r = Reader { data: &data, at: 0 };
    if r.bytes(8)? != MAGIC {
        return None;
    }
    let key_len = r.u32()? as usize;
    if r.bytes(key_len)? != key.as_bytes() {
        log::warn!("{}: stored for another key, recomputing", path.display());
        return None;
    }
    let (w, h) = (r.u32()?, r.u32()?);
    let n = r.u32()?;
    let mut planes = Vec::new();
    for _ in 0..n {
        let len = r.u32()? as usize;
        let name = String::from_utf8(r.bytes(len)?.to_vec()).ok()?;
        let channels = r.u32()?;
        let count = (w as usize) * (h as usize) * channels as usize;
        let raw = r.bytes(4 * count)?;
        let values = raw
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        planes.push((name, channels, values));
    }
    Some((w, h, planes))
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn bytes(&mut self, n: usize) -> Option<&[u8]> {
        let s = self.data.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.bytes(4)?.try_into().ok()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn planes_roundtrip_and_reject_another_key() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.bin");
        let a = vec![0.5f32, -1.0, 2.0, 3.0];
        let b = vec![1.0f32, 0.0];
        write_planes(&p, "key one", 2, 1, &[("a", 2, &a), ("b", 1, &b)]).unwrap();
        let (w, h, planes) = read_planes(&p, "key one").unwrap();
        assert_eq!((w, h), (2, 1));
        assert_eq!(planes[0], ("a".to_string(), 2, a));
        assert_eq!(planes[1], ("b".to_string(), 1, b));
        assert!(read_planes(&p, "key two").is_none());
        std::fs::write(&p, b"BNCREF01\x07").unwrap();
        assert!(read_planes(&p, "key one").is_none());
        assert!(write_planes(&p, "k", 3, 1, &[("a", 1, &vec![0.0; 2])]).is_err());
    }

    #[test]
    fn hashes_see_what_the_references_depend_on() {
        let s = Scene::default_scene();
        let (g, f) = (geometry_camera_hash(&s), scene_hash(&s));
        assert_eq!(g, geometry_camera_hash(&Scene::default_scene()));
        let mut lit = s.clone();
        lit.lights[0].position.x += 0.1;
        assert_eq!(
            geometry_camera_hash(&lit),
            g,
            "the light does not change AO"
        );
        assert_ne!(scene_hash(&lit), f);
        let mut moved = s.clone();
        moved.camera.eye.z += 0.1;
        assert_ne!(geometry_camera_hash(&moved), g);
        let mut red = s.clone();
        red.materials[0].albedo.x *= 0.5;
        assert_eq!(geometry_camera_hash(&red), g);
        assert_ne!(scene_hash(&red), f);
    }

    /// Every light enters the scene hash (and so every rasterized and ground-truth key):
    /// scenes that differ only in a second light, or in their lights' order, get their own
    /// references.
    #[test]
    fn every_light_enters_the_scene_hash() {
        let s = Scene::default_scene();
        let point = |x: f32, intensity: f32| {
            crate::scene::default::point_light(Vec3::new(x, 1.5, 0.0), intensity)
        };
        let with = |second: crate::scene::Light| {
            let mut t = s.clone();
            t.lights.push(second);
            t
        };
        let hashes = [
            scene_hash(&s),
            scene_hash(&with(point(0.5, 1.0))),
            scene_hash(&with(point(-0.5, 1.0))),
            scene_hash(&with(point(0.5, 2.0))),
            scene_hash(&{
                let mut t = with(point(0.5, 1.0));
                t.lights.swap(0, 1);
                t
            }),
        ];
        for i in 0..hashes.len() {
            for j in 0..i {
                assert_ne!(hashes[i], hashes[j], "scenes {i} and {j}");
            }
        }
        let key = |t: &Scene| ReferenceCache::gt_key(t, 64, 64, 256, 1);
        assert_ne!(key(&with(point(0.5, 1.0))), key(&with(point(-0.5, 1.0))));
        // The AO reference does not see lights.
        assert_eq!(
            geometry_camera_hash(&with(point(0.5, 1.0))),
            geometry_camera_hash(&s)
        );
    }
}
