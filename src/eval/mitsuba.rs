//! `bounce export-mitsuba`: the scene as a Mitsuba 3 scene, so that the field's standard
//! path tracer can cross-check `bounce reference groundtruth` (docs/ground-truth.md).
//!
//! What is written into the output folder:
//! - `scene.xml`: camera, film, sampler, integrator, one emitter per light (in the scene's
//!   order) and one `twosided` diffuse BSDF per material. `spp`, `max_depth`, `resx` and `resy` are `<default>`s, so they
//!   can be overridden (`mitsuba -D max_depth=2 scene.xml`, or
//!   `mi.load_file("scene.xml", max_depth=2)`). `max_depth = 3` (the default) is direct
//!   light plus exactly one diffuse bounce; `max_depth = 2` is direct light only.
//! - `meshes/NNN-name.ply`: one binary little-endian PLY per submesh (positions, normals,
//!   uvs), with only the vertices that submesh uses.
//! - `textures/`: each texture once as the RGB PNG bounce samples (sRGB, 8 bit), shared by
//!   every material with a white albedo; a material whose albedo is not white gets the
//!   product albedo × texture as a linear float EXR (`raw`), so Mitsuba multiplies at float
//!   precision in linear space, exactly as the G-buffer does.
//!
//! Conventions matched (each checked against bounce's shaders):
//! - Camera: bounce's fov is vertical → `fov_axis = "y"`; `lookat` with the same eye,
//!   target and up; near/far clip. The film's aspect is width / height as in bounce.
//! - Spot light: intensity (W/sr) × colour on the axis; Mitsuba's `spot` ramps linearly in
//!   angle from `beam_width` (= inner half-angle) to `cutoff_angle` (= outer), the same
//!   linear-in-angle falloff as `shaders/direct_light.frag`. Point light → `point`.
//! - Surfaces are two-sided (the G-buffer flips the normal towards the camera) →
//!   `twosided` around `diffuse` (ρ/π, the same Lambertian BRDF).
//! - uv (0, 0) is the top-left texel in bounce and in Mitsuba's `bitmap` (PLY uvs are used
//!   as they are; only Mitsuba's OBJ loader flips v), bilinear, repeat, no mipmaps;
//!   `format = "variant"` keeps the decoded texels at float precision (Mitsuba's default
//!   stores 8-bit images as half floats).
//! - Pixel filter: `hdrfilm` with a `box` rfilter (an area average over each pixel), to
//!   compare with `reference groundtruth --pixel-filter box`.
//! - Several lights: every light is its own emitter; Mitsuba sums them, as the renderer
//!   and the ground truth sum the lights' direct light.

use crate::output::{srgb_to_linear, write_exr, write_png};
use crate::scene::{LightKind, Scene, Vertex};
use anyhow::{bail, Context as _, Result};
use glam::Vec3;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Film size, samples per pixel and path depth written as the scene's defaults.
#[derive(Clone, Debug)]
pub struct ExportOptions {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// Mitsuba's `max_depth`: 2 = direct light, 3 = direct + one diffuse bounce.
    pub max_depth: u32,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            width: 256,
            height: 256,
            spp: 1024,
            max_depth: 3,
        }
    }
}

/// What an export wrote (paths relative to the output folder).
#[derive(Clone, Debug, Default)]
pub struct ExportSummary {
    pub xml: PathBuf,
    pub meshes: Vec<PathBuf>,
    pub textures: Vec<PathBuf>,
    /// Vertices and triangles written over all PLY files.
    pub vertices: usize,
    pub triangles: usize,
    /// Things a user should know (repaired normals).
    pub warnings: Vec<String>,
}

/// Albedo used for a submesh whose material index is out of range (as `GpuScene` does).
const MISSING_MATERIAL_ALBEDO: f32 = 0.8;

/// Write the Mitsuba 3 scene for `scene` into `out_dir` (created if missing).
pub fn export(scene: &Scene, out_dir: &Path, opts: &ExportOptions) -> Result<ExportSummary> {
    if opts.width == 0 || opts.height == 0 {
        bail!(
            "film size {}x{}: width and height must be at least 1",
            opts.width,
            opts.height
        );
    }
    if opts.spp == 0 {
        bail!("--spp must be at least 1");
    }
    if opts.max_depth == 0 {
        bail!("max_depth must be at least 1");
    }
    if out_dir.exists() && !out_dir.is_dir() {
        bail!("--out {}: exists and is not a directory", out_dir.display());
    }
    for sub in ["meshes", "textures"] {
        let d = out_dir.join(sub);
        std::fs::create_dir_all(&d)
            .with_context(|| format!("cannot create directory {}", d.display()))?;
    }
    let mut summary = ExportSummary {
        xml: PathBuf::from("scene.xml"),
        ..Default::default()
    };

    // BSDFs: one per material, plus a grey one for out-of-range material indices.
    let mut textures = TextureWriter {
        out_dir,
        scene,
        png: HashMap::new(),
        exr: HashMap::new(),
        written: Vec::new(),
    };
    let mut bsdfs = String::new();
    for (i, m) in scene.materials.iter().enumerate() {
        let reflectance = match m.texture.filter(|&t| t < scene.textures.len()) {
            None => rgb_element("reflectance", m.albedo),
            Some(t) => {
                let (file, raw) = textures.file_for(t, m.albedo)?;
                bitmap_element(&file, raw)
            }
        };
        let _ = write!(
            bsdfs,
            "    <!-- material {i}: {} -->\n    <bsdf type=\"twosided\" id=\"mat-{i}\">\n        \
             <bsdf type=\"diffuse\">\n            {reflectance}\n        </bsdf>\n    </bsdf>\n",
            comment_text(&m.name)
        );
    }
    let missing = scene
        .submeshes
        .iter()
        .any(|s| s.index_count > 0 && s.material >= scene.materials.len());
    if missing {
        let _ = write!(
            bsdfs,
            "    <!-- submeshes with a missing material (bounce draws them grey) -->\n    \
             <bsdf type=\"twosided\" id=\"mat-missing\">\n        <bsdf type=\"diffuse\">\n            \
             {}\n        </bsdf>\n    </bsdf>\n",
            rgb_element("reflectance", Vec3::splat(MISSING_MATERIAL_ALBEDO))
        );
    }
    summary.textures = textures.written;

    // Meshes: one PLY per non-empty submesh.
    let mut shapes = String::new();
    for (i, s) in scene.submeshes.iter().enumerate() {
        if s.index_count == 0 {
            continue;
        }
        let first = s.first_index as usize;
        let Some(idx) = scene.indices.get(first..first + s.index_count as usize) else {
            bail!(
                "submesh {i} ({}) indexes past the end of the index buffer",
                s.name
            );
        };
        let mesh = submesh_mesh(&scene.vertices, idx)
            .with_context(|| format!("submesh {i} ({})", s.name))?;
        if mesh.repaired_normals > 0 {
            summary.warnings.push(format!(
                "submesh {i} ({}): {} vertex normal(s) of zero length or not finite replaced by the face normal",
                s.name, mesh.repaired_normals
            ));
        }
        let rel = PathBuf::from("meshes").join(format!("{i:03}-{}.ply", file_stem(&s.name)));
        let path = out_dir.join(&rel);
        std::fs::write(&path, mesh.ply_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        summary.vertices += mesh.vertices.len();
        summary.triangles += mesh.triangles.len();
        let bsdf = if s.material < scene.materials.len() {
            format!("mat-{}", s.material)
        } else {
            "mat-missing".to_owned()
        };
        let _ = write!(
            shapes,
            "    <shape type=\"ply\">\n        <string name=\"filename\" value=\"{}\"/>\n        \
             <boolean name=\"face_normals\" value=\"false\"/>\n        <ref id=\"{bsdf}\"/>\n    </shape>\n",
            rel_str(&rel)
        );
        summary.meshes.push(rel);
    }

    let xml = scene_xml(scene, opts, &bsdfs, &shapes);
    let path = out_dir.join(&summary.xml);
    std::fs::write(&path, xml).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(summary)
}

/// The complete `scene.xml` around the BSDF and shape elements.
fn scene_xml(scene: &Scene, opts: &ExportOptions, bsdfs: &str, shapes: &str) -> String {
    let c = &scene.camera;
    let mut x = String::new();
    let _ = write!(
        x,
        "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n\
         <!-- Mitsuba 3 scene exported by `bounce export-mitsuba` from scene \"{name}\".\n     \
         max_depth 3 = direct light + one diffuse bounce; max_depth 2 = direct light only.\n     \
         Render: mitsuba -m scalar_rgb -D max_depth=2 -D spp=256 scene.xml\n     \
         (or scripts/mitsuba_reference.py; conventions in docs/ground-truth.md) -->\n\
         <scene version=\"3.0.0\">\n    \
         <default name=\"spp\" value=\"{spp}\"/>\n    \
         <default name=\"max_depth\" value=\"{depth}\"/>\n    \
         <default name=\"resx\" value=\"{w}\"/>\n    \
         <default name=\"resy\" value=\"{h}\"/>\n\n    \
         <integrator type=\"path\">\n        \
         <integer name=\"max_depth\" value=\"$max_depth\"/>\n    \
         </integrator>\n\n    \
         <sensor type=\"perspective\">\n        \
         <!-- bounce's fov is vertical -->\n        \
         <string name=\"fov_axis\" value=\"y\"/>\n        \
         <float name=\"fov\" value=\"{fov}\"/>\n        \
         <float name=\"near_clip\" value=\"{near}\"/>\n        \
         <float name=\"far_clip\" value=\"{far}\"/>\n        \
         <transform name=\"to_world\">\n            \
         <lookat origin=\"{eye}\" target=\"{target}\" up=\"{up}\"/>\n        \
         </transform>\n        \
         <sampler type=\"independent\">\n            \
         <integer name=\"sample_count\" value=\"$spp\"/>\n        \
         </sampler>\n        \
         <film type=\"hdrfilm\">\n            \
         <integer name=\"width\" value=\"$resx\"/>\n            \
         <integer name=\"height\" value=\"$resy\"/>\n            \
         <string name=\"pixel_format\" value=\"rgb\"/>\n            \
         <rfilter type=\"box\"/>\n        \
         </film>\n    \
         </sensor>\n\n",
        name = comment_text(&scene.name),
        spp = opts.spp,
        depth = opts.max_depth,
        w = opts.width,
        h = opts.height,
        fov = c.fov_y_deg,
        near = c.near,
        far = c.far,
        eye = vec3_str(c.eye),
        target = vec3_str(c.target),
        up = vec3_str(c.up),
    );
    for l in &scene.lights {
        x.push_str(&emitter_xml(l));
        x.push('\n');
    }
    x.push_str(bsdfs);
    x.push('\n');
    x.push_str(shapes);
    x.push_str("</scene>\n");
    x
}

fn emitter_xml(l: &crate::scene::Light) -> String {
    let intensity = rgb_element("intensity", l.color * l.intensity);
    match &l.kind {
        LightKind::Spot {
            direction,
            inner_deg,
            outer_deg,
        } => {
            // The renderer's own fallback for a zero direction (renderer.rs).
            let d = direction.normalize_or(Vec3::NEG_Y);
            // Any up vector not parallel to the axis: the cone is rotationally symmetric.
            let up = if d.y.abs() > 0.9 { Vec3::X } else { Vec3::Y };
            // Mitsuba asserts beam_width <= cutoff_angle; the scene loader already
            // guarantees inner <= outer, and the shaders treat inner > outer as a hard
            // edge at outer, which beam_width = cutoff_angle reproduces.
            let beam = inner_deg.min(*outer_deg);
            format!(
                "    <!-- spot: intensity in W/sr on the axis, linear falloff in angle from \
                 beam_width (inner) to cutoff_angle (outer) -->\n    \
                 <emitter type=\"spot\">\n        \
                 <transform name=\"to_world\">\n            \
                 <lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>\n        \
                 </transform>\n        \
                 {intensity}\n        \
                 <float name=\"cutoff_angle\" value=\"{outer_deg}\"/>\n        \
                 <float name=\"beam_width\" value=\"{beam}\"/>\n    \
                 </emitter>\n",
                vec3_str(l.position),
                vec3_str(l.position + d),
                vec3_str(up),
            )
        }
        LightKind::Point => format!(
            "    <!-- point: intensity in W/sr in every direction -->\n    \
             <emitter type=\"point\">\n        \
             <point name=\"position\" value=\"{}\"/>\n        \
             {intensity}\n    \
             </emitter>\n",
            vec3_str(l.position)
        ),
        LightKind::Directional { direction } => format!(
            "    <!-- directional: irradiance in W/m² on a surface facing the light, \
             travelling along `direction` -->\n    \
             <emitter type=\"directional\">\n        \
             <vector name=\"direction\" value=\"{}\"/>\n        \
             {}\n    \
             </emitter>\n",
            vec3_str(direction.normalize_or(Vec3::NEG_Y)),
            rgb_element("irradiance", l.color * l.intensity)
        ),
    }
}

/// Writes each texture file once: `png` by texture index, `exr` by (texture, albedo bits).
struct TextureWriter<'a> {
    out_dir: &'a Path,
    scene: &'a Scene,
    png: HashMap<usize, PathBuf>,
    exr: HashMap<(usize, [u32; 3]), PathBuf>,
    written: Vec<PathBuf>,
}

impl TextureWriter<'_> {
    /// The file (relative to the output folder) for texture `t` times `albedo`, and
    /// whether Mitsuba must read it `raw` (linear, no sRGB decode).
    fn file_for(&mut self, t: usize, albedo: Vec3) -> Result<(PathBuf, bool)> {
        let tex = &self.scene.textures[t];
        let stem = format!("tex{t:03}-{}", file_stem(&tex.path.to_string_lossy()));
        if tex.rgba8.len() != tex.width as usize * tex.height as usize * 4 {
            bail!(
                "texture {}: {}x{} does not match its {} bytes",
                tex.path.display(),
                tex.width,
                tex.height,
                tex.rgba8.len()
            );
        }
        if albedo == Vec3::ONE {
            if let Some(p) = self.png.get(&t) {
                return Ok((p.clone(), false));
            }
            let rel = PathBuf::from("textures").join(format!("{stem}.png"));
            let path = self.out_dir.join(&rel);
            // The very texels bounce uploads (alpha is not used by the renderer).
            write_png(&path, tex.width, tex.height, &tex.rgba8)?;
            self.png.insert(t, rel.clone());
            self.written.push(rel.clone());
            return Ok((rel, false));
        }
        let key = (t, albedo.to_array().map(f32::to_bits));
        if let Some(p) = self.exr.get(&key) {
            return Ok((p.clone(), true));
        }
        let rel = PathBuf::from("textures").join(format!("{stem}-x{}.exr", self.exr.len()));
        let path = self.out_dir.join(&rel);
        let rgba: Vec<f32> = tex
            .rgba8
            .chunks_exact(4)
            .flat_map(|p| {
                [
                    albedo.x * srgb_to_linear(p[0]),
                    albedo.y * srgb_to_linear(p[1]),
                    albedo.z * srgb_to_linear(p[2]),
                    1.0,
                ]
            })
            .collect();
        write_exr(&path, tex.width, tex.height, &rgba)?;
        self.exr.insert(key, rel.clone());
        self.written.push(rel.clone());
        Ok((rel, true))
    }
}

fn bitmap_element(file: &Path, raw: bool) -> String {
    format!(
        "<texture type=\"bitmap\" name=\"reflectance\">\n                \
         <string name=\"filename\" value=\"{}\"/>\n                \
         <string name=\"filter_type\" value=\"bilinear\"/>\n                \
         <string name=\"wrap_mode\" value=\"repeat\"/>\n                \
         <string name=\"format\" value=\"variant\"/>\n                \
         <boolean name=\"raw\" value=\"{raw}\"/>\n            \
         </texture>",
        rel_str(file)
    )
}

fn rgb_element(name: &str, v: Vec3) -> String {
    format!("<rgb name=\"{name}\" value=\"{}\"/>", vec3_str(v))
}

/// "x, y, z" with Rust's shortest round-trip formatting (never an exponent).
fn vec3_str(v: Vec3) -> String {
    format!("{}, {}, {}", v.x, v.y, v.z)
}

/// A relative path with `/` separators (Mitsuba resolves it against the XML's folder).
fn rel_str(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// A file-name-safe version of a name: ASCII letters, digits, `_` and `-`, at most 40.
fn file_stem(name: &str) -> String {
    let base = Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let s: String = base
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(40)
        .collect();
    if s.is_empty() {
        "mesh".to_owned()
    } else {
        s
    }
}

/// Text safe inside an XML comment: no `--`, no markup characters, one line.
fn comment_text(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '-' | '<' | '>' | '&' => '_',
            c if c.is_control() => ' ',
            c => c,
        })
        .collect()
}

/// One submesh's own vertex list (only the vertices it uses) and triangles.
struct Mesh {
    vertices: Vec<Vertex>,
    triangles: Vec<[u32; 3]>,
    repaired_normals: usize,
}

fn submesh_mesh(all: &[Vertex], indices: &[u32]) -> Result<Mesh> {
    let mut remap: HashMap<u32, u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut triangles = Vec::with_capacity(indices.len() / 3);
    for tri in indices.chunks_exact(3) {
        let mut t = [0u32; 3];
        for (k, &i) in tri.iter().enumerate() {
            if i as usize >= all.len() {
                bail!(
                    "index {i} is past the end of the vertex buffer ({} vertices)",
                    all.len()
                );
            }
            t[k] = *remap.entry(i).or_insert_with(|| {
                vertices.push(all[i as usize]);
                (vertices.len() - 1) as u32
            });
        }
        triangles.push(t);
    }
    let repaired_normals = repair_normals(&mut vertices, &triangles);
    Ok(Mesh {
        vertices,
        triangles,
        repaired_normals,
    })
}

/// Guard: Mitsuba normalizes the PLY's vertex normals, and a zero (or NaN) normal turns
/// into NaN radiance there, where bounce's G-buffer falls back to the geometric normal.
/// Such a normal is replaced by the area-weighted normal of the vertex's triangles (or +y
/// when those are degenerate too). Returns how many were replaced.
fn repair_normals(vertices: &mut [Vertex], triangles: &[[u32; 3]]) -> usize {
    let bad = |v: &Vertex| {
        let n = Vec3::from(v.normal);
        !(n.is_finite() && n.length_squared() > 1e-12)
    };
    if !vertices.iter().any(bad) {
        return 0;
    }
    let mut face_sum = vec![Vec3::ZERO; vertices.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| Vec3::from(vertices[i as usize].pos));
        let n = (b - a).cross(c - a); // length = 2 × area
        if n.is_finite() {
            for &i in t {
                face_sum[i as usize] += n;
            }
        }
    }
    let mut count = 0;
    for (v, s) in vertices.iter_mut().zip(face_sum) {
        if bad(v) {
            v.normal = s.try_normalize().unwrap_or(Vec3::Y).into();
            count += 1;
        }
    }
    count
}

impl Mesh {
    /// Binary little-endian PLY: float x y z nx ny nz u v; faces as uchar-counted uints.
    fn ply_bytes(&self) -> Vec<u8> {
        let header = format!(
            "ply\nformat binary_little_endian 1.0\ncomment written by bounce export-mitsuba\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\n\
             property float u\nproperty float v\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            self.vertices.len(),
            self.triangles.len()
        );
        let mut out = header.into_bytes();
        out.reserve(self.vertices.len() * 32 + self.triangles.len() * 13);
        for v in &self.vertices {
            for f in v.pos.iter().chain(&v.normal).chain(&v.uv) {
                out.extend_from_slice(&f.to_le_bytes());
            }
        }
        for t in &self.triangles {
            out.push(3);
            for i in t {
                out.extend_from_slice(&i.to_le_bytes());
            }
        }
        out
    }
}

/// The vertex and face counts of a PLY file's header (`element vertex N`, `element face
/// N`) and the header's length in bytes, or None without a complete header: an export read
/// back (for checking it).
pub fn ply_header_counts(bytes: &[u8]) -> Option<(usize, usize, usize)> {
    const END: &[u8] = b"end_header\n";
    let end = bytes.windows(END.len()).position(|w| w == END)? + END.len();
    let h = std::str::from_utf8(&bytes[..end]).ok()?;
    let count = |el: &str| -> Option<usize> {
        let prefix = format!("element {el} ");
        h.lines()
            .find_map(|l| l.strip_prefix(&prefix))?
            .parse()
            .ok()
    };
    Some((count("vertex")?, count("face")?, end))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::default as d;
    use crate::scene::{Light, Material, Submesh, Texture};

    /// A parsed XML element (enough of XML for what `scene_xml` writes).
    #[derive(Debug)]
    struct El {
        tag: String,
        attrs: Vec<(String, String)>,
        children: Vec<El>,
    }

    impl El {
        fn attr(&self, k: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(a, _)| a == k)
                .map(|(_, v)| v.as_str())
        }
        /// Every descendant (and self) with this tag, in document order.
        fn all<'a>(&'a self, tag: &str, out: &mut Vec<&'a El>) {
            if self.tag == tag {
                out.push(self);
            }
            for c in &self.children {
                c.all(tag, out);
            }
        }
        fn find_all(&self, tag: &str) -> Vec<&El> {
            let mut v = Vec::new();
            self.all(tag, &mut v);
            v
        }
        /// The `value` of the child `<tag name="name" value=.../>`.
        fn param(&self, tag: &str, name: &str) -> &str {
            self.children
                .iter()
                .find(|c| c.tag == tag && c.attr("name") == Some(name))
                .and_then(|c| c.attr("value"))
                .unwrap_or_else(|| panic!("no <{tag} name={name:?}> in <{}>", self.tag))
        }
        fn child(&self, tag: &str) -> &El {
            self.children
                .iter()
                .find(|c| c.tag == tag)
                .unwrap_or_else(|| panic!("no <{tag}> in <{}>", self.tag))
        }
    }

    /// A strict little XML parser: well-formed nesting, quoted attributes, comments,
    /// the `<?xml ...?>` declaration; panics with the position on anything else.
    fn parse_xml(s: &str) -> El {
        let b = s.as_bytes();
        let mut i = 0;
        let mut stack: Vec<El> = vec![El {
            tag: "#document".into(),
            attrs: vec![],
            children: vec![],
        }];
        let skip_ws = |i: &mut usize| {
            while *i < b.len() && b[*i].is_ascii_whitespace() {
                *i += 1;
            }
        };
        while i < b.len() {
            if b[i] != b'<' {
                assert!(
                    b[i].is_ascii_whitespace(),
                    "text content at byte {i}: {:?}",
                    &s[i..(i + 20).min(s.len())]
                );
                i += 1;
                continue;
            }
            if s[i..].starts_with("<!--") {
                let end = s[i + 4..].find("-->").expect("unterminated comment");
                assert!(!s[i + 4..i + 4 + end].contains("--"), "'--' in a comment");
                i += 4 + end + 3;
                continue;
            }
            if s[i..].starts_with("<?") {
                i += s[i..].find("?>").expect("unterminated declaration") + 2;
                continue;
            }
            if s[i..].starts_with("</") {
                let end = i + s[i..].find('>').expect("unterminated end tag");
                let name = s[i + 2..end].trim();
                let el = stack.pop().expect("stack");
                assert_eq!(el.tag, name, "mismatched end tag at byte {i}");
                stack.last_mut().expect("unbalanced").children.push(el);
                i = end + 1;
                continue;
            }
            i += 1;
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let mut el = El {
                tag: s[start..i].to_owned(),
                attrs: vec![],
                children: vec![],
            };
            assert!(!el.tag.is_empty(), "empty tag name at byte {start}");
            loop {
                skip_ws(&mut i);
                if s[i..].starts_with("/>") {
                    i += 2;
                    stack.last_mut().expect("stack").children.push(el);
                    break;
                }
                if b[i] == b'>' {
                    i += 1;
                    stack.push(el);
                    break;
                }
                let ks = i;
                while b[i] != b'=' {
                    assert!(
                        b[i].is_ascii_alphanumeric() || b[i] == b'_',
                        "bad attribute at {i}"
                    );
                    i += 1;
                }
                let key = s[ks..i].to_owned();
                i += 1;
                assert_eq!(b[i], b'"', "unquoted attribute {key} at byte {i}");
                let ve = i + 1 + s[i + 1..].find('"').expect("unterminated attribute");
                let value = s[i + 1..ve].to_owned();
                assert!(
                    !value.contains('<') && !value.contains('&'),
                    "unescaped {value:?}"
                );
                el.attrs.push((key, value));
                i = ve + 1;
            }
        }
        assert_eq!(
            stack.len(),
            1,
            "unclosed element <{}>",
            stack.last().unwrap().tag
        );
        let mut doc = stack.pop().unwrap();
        assert_eq!(doc.children.len(), 1, "one root element");
        doc.children.pop().unwrap()
    }

    fn floats(s: &str) -> Vec<f32> {
        s.split(',')
            .map(|t| {
                t.trim()
                    .parse::<f32>()
                    .unwrap_or_else(|e| panic!("{s:?}: {e}"))
            })
            .collect()
    }

    fn vec3(s: &str) -> Vec3 {
        let f = floats(s);
        assert_eq!(f.len(), 3, "{s:?}");
        Vec3::new(f[0], f[1], f[2])
    }

    /// (vertex count, face count) from a PLY header; checks the layout we write.
    fn ply_header(bytes: &[u8]) -> (usize, usize, usize) {
        let (nv, nf, end) = ply_header_counts(bytes).expect("a PLY header with both counts");
        let h = std::str::from_utf8(&bytes[..end]).expect("ascii header");
        assert!(
            h.starts_with("ply\nformat binary_little_endian 1.0\n"),
            "{h}"
        );
        for p in ["x", "y", "z", "nx", "ny", "nz", "u", "v"] {
            assert!(h.contains(&format!("property float {p}\n")), "{p} in {h}");
        }
        assert!(h.contains("property list uchar uint vertex_indices\n"));
        assert_eq!(bytes.len(), end + nv * 32 + nf * 13, "body size");
        (nv, nf, end)
    }

    fn export_to_temp(scene: &Scene) -> (tempfile::TempDir, ExportSummary, El) {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("mi");
        let s = export(scene, &out, &ExportOptions::default()).expect("export");
        let xml = std::fs::read_to_string(out.join(&s.xml)).expect("xml");
        let root = parse_xml(&xml);
        (dir, s, root)
    }

    #[test]
    fn default_scene_exports_camera_light_materials_and_meshes() {
        let scene = Scene::default_scene();
        let (dir, s, root) = export_to_temp(&scene);
        let out = dir.path().join("mi");
        assert_eq!(root.tag, "scene");
        assert_eq!(root.attr("version"), Some("3.0.0"));
        // Defaults a script can override.
        let defaults: HashMap<&str, &str> = root
            .find_all("default")
            .iter()
            .map(|e| (e.attr("name").unwrap(), e.attr("value").unwrap()))
            .collect();
        assert_eq!(defaults["max_depth"], "3");
        assert_eq!(defaults["spp"], "1024");
        assert_eq!((defaults["resx"], defaults["resy"]), ("256", "256"));
        let integ = root.child("integrator");
        assert_eq!(integ.attr("type"), Some("path"));
        assert_eq!(integ.param("integer", "max_depth"), "$max_depth");

        // Camera: vertical fov, same eye/target/up, clip planes, box-filtered film.
        let sensor = root.child("sensor");
        assert_eq!(sensor.attr("type"), Some("perspective"));
        assert_eq!(sensor.param("string", "fov_axis"), "y");
        assert_eq!(
            sensor.param("float", "fov").parse::<f32>(),
            Ok(d::CAMERA_FOV_Y_DEG)
        );
        assert_eq!(
            sensor.param("float", "near_clip").parse::<f32>(),
            Ok(d::CAMERA_NEAR)
        );
        assert_eq!(
            sensor.param("float", "far_clip").parse::<f32>(),
            Ok(d::CAMERA_FAR)
        );
        let look = sensor.child("transform").child("lookat");
        assert_eq!(vec3(look.attr("origin").unwrap()), d::CAMERA_EYE);
        assert_eq!(vec3(look.attr("target").unwrap()), d::CAMERA_TARGET);
        assert_eq!(vec3(look.attr("up").unwrap()), d::CAMERA_UP);
        let film = sensor.child("film");
        assert_eq!(film.attr("type"), Some("hdrfilm"));
        assert_eq!(film.param("string", "pixel_format"), "rgb");
        assert_eq!(film.child("rfilter").attr("type"), Some("box"));
        assert_eq!(film.param("integer", "width"), "$resx");

        // Spot: beam_width = inner, cutoff_angle = outer, intensity = I × colour, aimed
        // along the light's direction.
        let em = root.find_all("emitter");
        assert_eq!(em.len(), 1);
        assert_eq!(em[0].attr("type"), Some("spot"));
        assert_eq!(
            em[0].param("float", "beam_width").parse::<f32>(),
            Ok(d::LIGHT_INNER_DEG)
        );
        assert_eq!(
            em[0].param("float", "cutoff_angle").parse::<f32>(),
            Ok(d::LIGHT_OUTER_DEG)
        );
        assert_eq!(
            vec3(em[0].param("rgb", "intensity")),
            d::LIGHT_COLOR * d::LIGHT_INTENSITY
        );
        let look = em[0].child("transform").child("lookat");
        let o = vec3(look.attr("origin").unwrap());
        assert_eq!(o, d::LIGHT_POSITION);
        let axis = (vec3(look.attr("target").unwrap()) - o).normalize();
        let want = (d::LIGHT_TARGET - d::LIGHT_POSITION).normalize();
        assert!(axis.dot(want) > 0.999_999, "spot axis {axis} vs {want}");

        // One twosided diffuse per material, with the material's albedo.
        let top_bsdfs: Vec<&El> = root.children.iter().filter(|c| c.tag == "bsdf").collect();
        assert_eq!(top_bsdfs.len(), scene.materials.len());
        assert_eq!(root.find_all("bsdf").len(), 2 * scene.materials.len());
        for (i, (b, m)) in top_bsdfs.iter().zip(&scene.materials).enumerate() {
            assert_eq!(b.attr("type"), Some("twosided"));
            assert_eq!(b.attr("id"), Some(format!("mat-{i}").as_str()));
            let inner = b.child("bsdf");
            assert_eq!(inner.attr("type"), Some("diffuse"));
            assert_eq!(vec3(inner.param("rgb", "reflectance")), m.albedo);
        }

        // Meshes: one PLY per submesh; together they hold every vertex and triangle.
        let shapes = root.find_all("shape");
        assert_eq!(shapes.len(), scene.submeshes.len());
        let (mut nv, mut nf) = (0, 0);
        for (sh, sub) in shapes.iter().zip(&scene.submeshes) {
            assert_eq!(sh.attr("type"), Some("ply"));
            assert_eq!(
                sh.child("ref").attr("id"),
                Some(format!("mat-{}", sub.material).as_str())
            );
            let bytes = std::fs::read(out.join(sh.param("string", "filename"))).expect("ply");
            let (v, f, _) = ply_header(&bytes);
            assert_eq!(f as u32 * 3, sub.index_count);
            nv += v;
            nf += f;
        }
        assert_eq!(nv, scene.vertices.len());
        assert_eq!(nf, scene.triangle_count());
        assert_eq!((s.vertices, s.triangles), (nv, nf));
        assert!(s.textures.is_empty() && s.warnings.is_empty(), "{s:?}");
    }

    #[test]
    fn ply_body_holds_the_submesh_vertices_and_triangles() {
        let scene = Scene::default_scene();
        let (dir, s, _) = export_to_temp(&scene);
        let sub = &scene.submeshes[0];
        let bytes = std::fs::read(dir.path().join("mi").join(&s.meshes[0])).unwrap();
        let (nv, nf, off) = ply_header(&bytes);
        let f32_at = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let face0 = off + nv * 32;
        for t in 0..nf {
            let o = face0 + t * 13;
            assert_eq!(bytes[o], 3);
            for k in 0..3 {
                let local = u32_at(o + 1 + 4 * k) as usize;
                assert!(local < nv);
                let want =
                    scene.vertices[scene.indices[sub.first_index as usize + 3 * t + k] as usize];
                let vo = off + local * 32;
                let got: Vec<f32> = (0..8).map(|j| f32_at(vo + 4 * j)).collect();
                let want: Vec<f32> = want
                    .pos
                    .iter()
                    .chain(&want.normal)
                    .chain(&want.uv)
                    .copied()
                    .collect();
                assert_eq!(got, want, "triangle {t} corner {k}");
            }
        }
    }

    #[test]
    fn point_light_exports_a_point_emitter() {
        let mut scene = Scene::default_scene();
        scene.lights = vec![d::point_light(Vec3::new(0.1, 1.5, -0.2), 3.0)];
        scene.lights[0].color = Vec3::new(1.0, 0.5, 0.25);
        scene.lights.push(d::light());
        let (_dir, s, root) = export_to_temp(&scene);
        let em = root.find_all("emitter");
        assert_eq!(em.len(), 2, "both lights, in order");
        assert_eq!(em[0].attr("type"), Some("point"));
        assert_eq!(
            vec3(em[0].param("point", "position")),
            Vec3::new(0.1, 1.5, -0.2)
        );
        assert_eq!(
            vec3(em[0].param("rgb", "intensity")),
            Vec3::new(3.0, 1.5, 0.75)
        );
        assert_eq!(em[1].attr("type"), Some("spot"));
        assert_eq!(
            vec3(
                em[1]
                    .child("transform")
                    .child("lookat")
                    .attr("origin")
                    .unwrap()
            ),
            d::LIGHT_POSITION
        );
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    }

    /// A sun and two spots: three emitters in the scene's order, each with its own type,
    /// placement and strength.
    #[test]
    fn every_light_exports_its_own_emitter() {
        let mut scene = Scene::default_scene();
        let spot = |position: Vec3, direction: Vec3, inner, outer, intensity, color| Light {
            position,
            kind: LightKind::Spot {
                direction,
                inner_deg: inner,
                outer_deg: outer,
            },
            intensity,
            color,
        };
        scene.lights = vec![
            Light {
                position: Vec3::ZERO,
                kind: LightKind::Directional {
                    direction: Vec3::new(0.0, -3.0, -4.0),
                },
                intensity: 2.0,
                color: Vec3::new(1.0, 0.9, 0.8),
            },
            spot(
                Vec3::new(-0.6, 1.9, 0.5),
                Vec3::NEG_Y,
                20.0,
                35.0,
                4.0,
                Vec3::ONE,
            ),
            spot(
                Vec3::new(0.7, 1.2, -0.4),
                Vec3::new(-1.0, 0.0, 0.0),
                10.0,
                60.0,
                1.5,
                Vec3::new(0.2, 0.4, 1.0),
            ),
        ];
        let (_dir, s, root) = export_to_temp(&scene);
        let em = root.find_all("emitter");
        let types: Vec<_> = em.iter().map(|e| e.attr("type").unwrap()).collect();
        assert_eq!(types, ["directional", "spot", "spot"]);
        let d = vec3(em[0].param("vector", "direction"));
        assert!((d - Vec3::new(0.0, -0.6, -0.8)).length() < 1e-6, "{d}");
        assert_eq!(
            vec3(em[0].param("rgb", "irradiance")),
            Vec3::new(2.0, 1.8, 1.6)
        );
        for (e, l) in em[1..].iter().zip(&scene.lights[1..]) {
            let LightKind::Spot {
                direction,
                inner_deg,
                outer_deg,
            } = l.kind
            else {
                unreachable!()
            };
            let look = e.child("transform").child("lookat");
            let o = vec3(look.attr("origin").unwrap());
            assert_eq!(o, l.position);
            let axis = (vec3(look.attr("target").unwrap()) - o).normalize();
            assert!(axis.dot(direction.normalize()) > 0.999_999, "{axis}");
            assert_eq!(e.param("float", "beam_width").parse::<f32>(), Ok(inner_deg));
            assert_eq!(
                e.param("float", "cutoff_angle").parse::<f32>(),
                Ok(outer_deg)
            );
            assert_eq!(vec3(e.param("rgb", "intensity")), l.color * l.intensity);
        }
        let i = vec3(em[2].param("rgb", "intensity"));
        assert!((i - Vec3::new(0.3, 0.6, 1.5)).length() < 1e-6, "{i}");
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    }

    #[test]
    fn directional_light_exports_a_directional_emitter() {
        let mut scene = Scene::default_scene();
        scene.lights[0].kind = LightKind::Directional {
            direction: Vec3::new(0.0, -2.0, 0.0),
        };
        scene.lights[0].intensity = 2.0;
        scene.lights[0].color = Vec3::new(1.0, 0.5, 0.25);
        let (_dir, _s, root) = export_to_temp(&scene);
        let em = root.find_all("emitter");
        assert_eq!(em.len(), 1);
        assert_eq!(em[0].attr("type"), Some("directional"));
        assert_eq!(vec3(em[0].param("vector", "direction")), Vec3::NEG_Y);
        assert_eq!(
            vec3(em[0].param("rgb", "irradiance")),
            Vec3::new(2.0, 1.0, 0.5)
        );
    }

    /// A 2×1 texture shared by three materials: white albedo twice (one PNG with the very
    /// texels), a grey albedo once (a linear EXR of albedo × decoded texel, read `raw`).
    #[test]
    fn textures_are_written_once_and_albedo_is_multiplied_in_linear() {
        let mut scene = Scene::default_scene();
        let texels = [200u8, 10, 30, 255, 0, 128, 255, 7];
        scene.textures = vec![Texture {
            path: PathBuf::from("some dir/wood & oak.png"),
            width: 2,
            height: 1,
            rgba8: texels.to_vec(),
        }];
        for (i, albedo) in [Vec3::ONE, Vec3::ONE, Vec3::new(0.5, 0.25, 1.0)]
            .iter()
            .enumerate()
        {
            scene.materials[i].texture = Some(0);
            scene.materials[i].albedo = *albedo;
        }
        let (dir, s, root) = export_to_temp(&scene);
        let out = dir.path().join("mi");
        assert_eq!(s.textures.len(), 2, "{:?}", s.textures);
        let bitmaps = root.find_all("texture");
        assert_eq!(bitmaps.len(), 3);
        let files: Vec<&str> = bitmaps
            .iter()
            .map(|b| b.param("string", "filename"))
            .collect();
        assert_eq!(files[0], files[1], "white-albedo materials share one file");
        assert_ne!(files[0], files[2]);
        for b in &bitmaps {
            assert_eq!(b.param("string", "filter_type"), "bilinear");
            assert_eq!(b.param("string", "wrap_mode"), "repeat");
            assert_eq!(b.param("string", "format"), "variant");
        }
        assert_eq!(bitmaps[0].param("boolean", "raw"), "false");
        assert_eq!(bitmaps[2].param("boolean", "raw"), "true");
        let png = image::open(out.join(files[0])).unwrap().into_rgb8();
        assert_eq!(png.into_raw(), vec![200, 10, 30, 0, 128, 255]);
        let (w, h, exr) = crate::output::read_linear_rgb(&out.join(files[2])).unwrap();
        assert_eq!((w, h), (2, 1));
        let want = [
            0.5 * srgb_to_linear(200),
            0.25 * srgb_to_linear(10),
            srgb_to_linear(30),
            0.0,
            0.25 * srgb_to_linear(128),
            1.0,
        ];
        for (g, w) in exr.iter().zip(want) {
            assert!((g - w).abs() <= 1e-6 * w.max(1.0), "{exr:?} vs {want:?}");
        }
    }

    #[test]
    fn zero_and_nan_normals_are_replaced_by_the_face_normal() {
        let v = |p: [f32; 3], n: [f32; 3]| Vertex {
            pos: p,
            normal: n,
            uv: [0.0; 2],
        };
        let all = vec![
            v([0.0, 0.0, 0.0], [0.0; 3]),
            v([1.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0]),
            v([0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
            // Degenerate triangle's own vertices: no face normal either → +y.
            v([5.0, 5.0, 5.0], [0.0; 3]),
        ];
        let m = submesh_mesh(&all, &[0, 1, 2, 3, 3, 3]).unwrap();
        assert_eq!(m.repaired_normals, 3);
        assert_eq!(m.vertices[0].normal, [0.0, 1.0, 0.0]);
        assert_eq!(m.vertices[1].normal, [0.0, 1.0, 0.0]);
        assert_eq!(m.vertices[3].normal, [0.0, 1.0, 0.0]);
        // Counter-clockwise seen from -y: the face normal is -y (local order: 0, 2, 1).
        let m = submesh_mesh(&all, &[0, 2, 1]).unwrap();
        assert_eq!(m.vertices[0].normal, [0.0, -1.0, 0.0]);
        assert_eq!(m.vertices[2].normal, [0.0, -1.0, 0.0]);
        assert_eq!(
            m.vertices[1].normal,
            [0.0, 1.0, 0.0],
            "a good normal is kept"
        );
    }

    #[test]
    fn missing_material_gets_the_renderers_grey_and_empty_submesh_is_skipped() {
        let mut scene = Scene::default_scene();
        scene.submeshes[0].material = 99;
        scene.submeshes.push(Submesh {
            name: "empty".into(),
            first_index: 0,
            index_count: 0,
            material: 0,
            bounds_min: Vec3::ZERO,
            bounds_max: Vec3::ZERO,
        });
        scene.materials.push(Material {
            name: "unused <--> material".into(),
            albedo: Vec3::splat(0.5),
            texture: None,
        });
        let (_dir, _s, root) = export_to_temp(&scene);
        let shapes = root.find_all("shape");
        assert_eq!(shapes.len(), scene.submeshes.len() - 1);
        assert_eq!(shapes[0].child("ref").attr("id"), Some("mat-missing"));
        let grey = root
            .children
            .iter()
            .find(|c| c.attr("id") == Some("mat-missing"))
            .expect("mat-missing");
        assert_eq!(
            vec3(grey.child("bsdf").param("rgb", "reflectance")),
            Vec3::splat(0.8)
        );
    }

    #[test]
    fn bad_options_and_bad_geometry_are_clear_errors() {
        let scene = Scene::default_scene();
        let dir = tempfile::tempdir().unwrap();
        let msg = |r: Result<ExportSummary>| format!("{:#}", r.expect_err("must fail"));
        let zero = ExportOptions {
            width: 0,
            ..Default::default()
        };
        assert!(msg(export(&scene, dir.path(), &zero)).contains("0x256"));
        let no_spp = ExportOptions {
            spp: 0,
            ..Default::default()
        };
        assert!(msg(export(&scene, dir.path(), &no_spp)).contains("--spp"));
        let file = dir.path().join("file");
        std::fs::write(&file, "x").unwrap();
        assert!(msg(export(&scene, &file, &ExportOptions::default())).contains("not a directory"));
        let mut bad = scene.clone();
        bad.indices[5] = bad.vertices.len() as u32;
        let e = msg(export(
            &bad,
            &dir.path().join("a"),
            &ExportOptions::default(),
        ));
        assert!(
            e.contains("submesh 0") && e.contains("past the end of the vertex buffer"),
            "{e}"
        );
        let mut bad = scene.clone();
        bad.submeshes[0].index_count = bad.indices.len() as u32 + 3;
        let e = msg(export(
            &bad,
            &dir.path().join("b"),
            &ExportOptions::default(),
        ));
        assert!(e.contains("past the end of the index buffer"), "{e}");
    }
}
