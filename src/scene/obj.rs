//! Wavefront OBJ + MTL loading (through `tobj`), with a strict pre-scan of the OBJ text
//! so that malformed files are rejected with a message naming the line, and so that
//! nothing `tobj` would choke on (or panic on) ever reaches it.
//!
//! * Faces are triangulated as fans; one submesh per `tobj` model (object / group /
//!   material run).
//! * MTL: `Kd` (linear albedo) and `map_Kd` (RGBA8 texture). A missing or malformed MTL
//!   file, or a missing / unreadable / unsupported texture, is a warning, not an error:
//!   the default material (albedo 0.8 grey) or no texture is used instead.
//! * Normals: taken from the file where present and usable, otherwise area-weighted
//!   per-vertex normals are computed; every normal is finite and unit length.
//! * Texture coordinates: OBJ `vt` has its origin at the bottom left; `Vertex::uv` has it
//!   at the top left, so v is flipped (`uv = (u, 1 - v)`).

use super::{Material, SceneError, Submesh, Texture, Vertex};
use glam::{DVec3, Vec3};
use std::borrow::Cow;
use std::cell::RefCell;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Albedo of the material used where the OBJ names no (or an unknown) material, or the
/// MTL gives no `Kd` for an untextured material.
pub(crate) const DEFAULT_ALBEDO: Vec3 = Vec3::splat(0.8);

/// Name of the fallback material.
pub(crate) const DEFAULT_MATERIAL_NAME: &str = "default";

/// One OBJ file's geometry and materials, in the same layout as `Scene`: `indices` index
/// `vertices`, `Submesh::first_index` indexes `indices`, `Submesh::material` indexes
/// `materials` and `Material::texture` indexes `textures` (all local to this model).
#[derive(Clone, Debug, Default)]
pub struct LoadedModel {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    pub submeshes: Vec<Submesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
}

/// Loads an OBJ file (and the MTL files and `map_Kd` textures it references).
///
/// Errors (`SceneError::Model` with `path`): unreadable file, binary / non-UTF-8 data,
/// no triangles, a face with fewer than 3 vertices, an index that is 0, out of range or
/// (relative) before the first element, a malformed or non-finite vertex coordinate.
/// Messages name the offending line.
pub(crate) fn load_obj(path: &Path) -> Result<LoadedModel, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| SceneError::Model {
        path: path.to_owned(),
        message: format!("cannot read file: {e}"),
    })?;
    load_obj_bytes(path, &bytes)
}

/// `load_obj` on the contents `bytes` of an OBJ file at `path`: `path` names the file in
/// messages, and its directory is where `mtllib` files are looked up (they, and their
/// textures, are still read from disk).
pub fn load_obj_bytes(path: &Path, bytes: &[u8]) -> Result<LoadedModel, SceneError> {
    let err = |message: String| SceneError::Model {
        path: path.to_owned(),
        message,
    };
    let text = decode_text(bytes).map_err(err)?;
    let scan = prescan(&text).map_err(err)?;

    let dir = path.parent().unwrap_or(Path::new(""));
    let mtl = MtlLoader {
        obj_dir: dir,
        obj_path: path,
        material_dirs: RefCell::new(Vec::new()),
    };
    // `..Default::default()` covers the fields tobj's optional features add.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, materials) =
        tobj::load_obj_buf(&mut scan.text.as_bytes(), &options, |p| mtl.load(p))
            .map_err(|e| err(describe_tobj_error(&e)))?;
    // The MTL loader never reports an error to tobj (it warns instead), so this is Ok.
    let materials = materials.unwrap_or_default();
    let material_dirs = mtl.material_dirs.into_inner();

    for name in &scan.used_materials {
        if !materials.iter().any(|m| &m.name == name) {
            log::warn!(
                "{}: material '{name}' is not defined in any MTL file; using the default material",
                path.display()
            );
        }
    }

    let mut out = LoadedModel::default();
    let mut textures = TextureCache::default();
    // tobj material index (None = no material) -> index into out.materials
    let mut material_map: HashMap<Option<usize>, usize> = HashMap::new();

    for model in &models {
        let mesh = &model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let n = mesh.positions.len() / 3;
        let base = out.vertices.len();
        if base + n > u32::MAX as usize
            || out.indices.len() + mesh.indices.len() > u32::MAX as usize
        {
            return Err(err(
                "too many vertices or indices (more than 2^32)".to_owned()
            ));
        }

        let has_uv = n > 0 && mesh.texcoords.len() == 2 * n;
        if !mesh.texcoords.is_empty() && !has_uv {
            log::warn!(
                "{}: object '{}' gives texture coordinates for only some face vertices; ignoring them",
                path.display(),
                model.name
            );
        }
        let has_normals = n > 0 && mesh.normals.len() == 3 * n;
        if !mesh.normals.is_empty() && !has_normals {
            log::warn!(
                "{}: object '{}' gives normals for only some face vertices; computing normals instead",
                path.display(),
                model.name
            );
        }
        for i in 0..n {
            let p = &mesh.positions[3 * i..3 * i + 3];
            let normal = if has_normals {
                [
                    mesh.normals[3 * i],
                    mesh.normals[3 * i + 1],
                    mesh.normals[3 * i + 2],
                ]
            } else {
                [0.0; 3]
            };
            let uv = if has_uv {
                [mesh.texcoords[2 * i], 1.0 - mesh.texcoords[2 * i + 1]]
            } else {
                [0.0; 2]
            };
            out.vertices.push(Vertex {
                pos: [p[0], p[1], p[2]],
                normal,
                uv,
            });
        }

        let first_index = out.indices.len();
        for &i in &mesh.indices {
            if i as usize >= n {
                return Err(err(format!(
                    "object '{}': vertex index {i} out of range (internal tobj inconsistency)",
                    model.name
                )));
            }
        }
        // Only whole triangles (tobj always triangulates; be defensive anyway).
        let tri_len = mesh.indices.len() / 3 * 3;
        let local = &mesh.indices[..tri_len];
        fix_normals(&mut out.vertices[base..], local, !has_normals);
        out.indices.extend(local.iter().map(|&i| i + base as u32));

        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for v in &out.vertices[base..] {
            lo = lo.min(Vec3::from(v.pos));
            hi = hi.max(Vec3::from(v.pos));
        }

        let key = mesh.material_id.filter(|&i| i < materials.len());
        let material = match material_map.get(&key) {
            Some(&m) => m,
            None => {
                let m = match key {
                    Some(i) => {
                        let src = &materials[i];
                        let mtl_dir = material_dirs.get(i).map(PathBuf::as_path).unwrap_or(dir);
                        let texture = src.diffuse_texture.as_deref().and_then(|spec| {
                            textures.get(&[mtl_dir, dir], spec, &src.name, &mut out.textures)
                        });
                        Material {
                            name: src.name.clone(),
                            albedo: albedo_from_kd(src.diffuse, texture.is_some()),
                            texture,
                        }
                    }
                    None => Material {
                        name: DEFAULT_MATERIAL_NAME.to_owned(),
                        albedo: DEFAULT_ALBEDO,
                        texture: None,
                    },
                };
                out.materials.push(m);
                material_map.insert(key, out.materials.len() - 1);
                out.materials.len() - 1
            }
        };

        out.submeshes.push(Submesh {
            name: if model.name.is_empty() {
                "unnamed".to_owned()
            } else {
                model.name.clone()
            },
            first_index: first_index as u32,
            index_count: tri_len as u32,
            material,
            bounds_min: lo,
            bounds_max: hi,
        });
    }

    if out.indices.is_empty() {
        return Err(err("no triangles".to_owned()));
    }
    Ok(out)
}

/// `Kd` → linear albedo clamped to [0, 1]. Without `Kd`: 0.8 grey, or 1 (show the
/// texture unchanged) when the material has a texture.
fn albedo_from_kd(kd: Option<[f32; 3]>, textured: bool) -> Vec3 {
    match kd {
        Some(c) => Vec3::from(c).map(|x| if x.is_nan() { 0.8 } else { x.clamp(0.0, 1.0) }),
        None if textured => Vec3::ONE,
        None => DEFAULT_ALBEDO,
    }
}

/// 1-based line number of byte offset `pos`.
fn line_of(bytes: &[u8], pos: usize) -> usize {
    bytes[..pos.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The file as text. Invalid UTF-8 is tolerated only inside `#` comments (Latin-1
/// exporter banners); anywhere else, or any NUL byte, means binary data / not an OBJ.
fn decode_text(bytes: &[u8]) -> Result<Cow<'_, str>, String> {
    if let Some(pos) = bytes.iter().position(|&b| b == 0) {
        return Err(format!(
            "line {}: binary data (NUL byte); this is not a text OBJ file",
            line_of(bytes, pos)
        ));
    }
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => Cow::Borrowed(t),
        Err(_) => {
            let mut start = 0;
            for raw in bytes.split_inclusive(|&b| b == b'\n') {
                if std::str::from_utf8(raw).is_err()
                    && raw.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'#')
                {
                    return Err(format!(
                        "line {}: not valid UTF-8 text; this is not an OBJ file (binary data?)",
                        line_of(bytes, start)
                    ));
                }
                start += raw.len();
            }
            String::from_utf8_lossy(bytes)
        }
    };
    Ok(match text {
        Cow::Borrowed(t) => Cow::Borrowed(t.strip_prefix('\u{feff}').unwrap_or(t)),
        Cow::Owned(t) => match t.strip_prefix('\u{feff}') {
            Some(s) => Cow::Owned(s.to_owned()),
            None => Cow::Owned(t),
        },
    })
}

/// Result of the pre-scan: the text to hand to tobj (rewritten where needed) and what
/// was seen.
struct Scan<'a> {
    text: Cow<'a, str>,
    /// Distinct `usemtl` names in order of first use.
    used_materials: Vec<String>,
}

/// What to do with one line.
enum LineAction {
    Keep,
    /// Replace the line (without its line ending) by this text.
    Replace(String),
}

/// Counts of elements defined so far.
#[derive(Default)]
struct Counts {
    v: usize,
    vt: usize,
    vn: usize,
}

/// Up to `N` whitespace-separated words and the total number of words.
fn words<'a, const N: usize>(it: std::str::SplitWhitespace<'a>) -> ([&'a str; N], usize) {
    let mut out = [""; N];
    let mut n = 0;
    for w in it {
        if n < N {
            out[n] = w;
        }
        n += 1;
    }
    (out, n)
}

fn parse_f32(s: &str) -> Option<f32> {
    s.parse::<f32>().ok()
}

/// Validates every line tobj interprets and rewrites the few it would mis-handle:
/// `v` with colours (colours dropped), `vt` with one number (v = 0 added), `l` (dropped).
fn prescan(text: &str) -> Result<Scan<'_>, String> {
    // Old Mac line endings (CR only): make them LF.
    let text: Cow<'_, str> = if !text.contains('\n') && text.contains('\r') {
        Cow::Owned(text.replace('\r', "\n"))
    } else {
        Cow::Borrowed(text)
    };
    let mut counts = Counts::default();
    let mut triangles = 0usize;
    let mut used_materials = Vec::new();
    let mut seen_materials = HashSet::new();
    let mut rewritten: Option<String> = None;
    let mut offset = 0;

    for (idx, raw) in text.split_inclusive('\n').enumerate() {
        let line_no = idx + 1;
        let line = raw.strip_suffix('\n').unwrap_or(raw);
        let line = line.strip_suffix('\r').unwrap_or(line);
        let action = scan_line(
            line,
            line_no,
            &mut counts,
            &mut triangles,
            &mut used_materials,
            &mut seen_materials,
        )?;
        match action {
            LineAction::Keep => {
                if let Some(out) = rewritten.as_mut() {
                    out.push_str(raw);
                }
            }
            LineAction::Replace(new) => {
                let out = rewritten.get_or_insert_with(|| {
                    let mut s = String::with_capacity(text.len() + 64);
                    s.push_str(&text[..offset]);
                    s
                });
                out.push_str(&new);
                out.push('\n');
            }
        }
        offset += raw.len();
    }

    if triangles == 0 {
        return Err(if counts.v == 0 {
            "no triangles: no vertices and no faces found (empty file, or not an OBJ file)"
                .to_owned()
        } else {
            format!("no triangles: {} vertices but no faces", counts.v)
        });
    }
    let text = match rewritten {
        Some(s) => Cow::Owned(s),
        None => text,
    };
    Ok(Scan {
        text,
        used_materials,
    })
}

fn scan_line(
    line: &str,
    line_no: usize,
    counts: &mut Counts,
    triangles: &mut usize,
    used_materials: &mut Vec<String>,
    seen_materials: &mut HashSet<String>,
) -> Result<LineAction, String> {
    let mut it = line.split_whitespace();
    let Some(key) = it.next() else {
        return Ok(LineAction::Keep);
    };
    match key {
        "v" => {
            let (w, n) = words::<7>(it);
            if n < 3 {
                return Err(format!(
                    "line {line_no}: vertex position needs 3 numbers, found {n}"
                ));
            }
            let mut p = [0.0f32; 3];
            for (k, tok) in w[..3].iter().enumerate() {
                p[k] = parse_f32(tok).ok_or_else(|| {
                    format!("line {line_no}: malformed vertex coordinate '{tok}'")
                })?;
            }
            let mut action = LineAction::Keep;
            match n {
                3 => {}
                4 => {
                    let h = parse_f32(w[3]).ok_or_else(|| {
                        format!("line {line_no}: malformed vertex w coordinate '{}'", w[3])
                    })?;
                    if h == 0.0 || !h.is_finite() {
                        return Err(format!(
                            "line {line_no}: vertex w coordinate must be finite and non-zero, got '{}'",
                            w[3]
                        ));
                    }
                    p = p.map(|x| x / h);
                }
                6 => action = LineAction::Replace(format!("v {} {} {}", w[0], w[1], w[2])),
                _ => {
                    return Err(format!(
                        "line {line_no}: vertex has {n} numbers (expected 3, 4 or 6)"
                    ))
                }
            }
            if !p.iter().all(|x| x.is_finite()) {
                return Err(format!(
                    "line {line_no}: vertex coordinate is not finite (NaN or infinite): '{}'",
                    line.trim()
                ));
            }
            counts.v += 1;
            Ok(action)
        }
        "vt" => {
            let (w, n) = words::<2>(it);
            if n == 0 {
                return Err(format!(
                    "line {line_no}: texture coordinate needs at least 1 number"
                ));
            }
            for tok in &w[..n.min(2)] {
                let x = parse_f32(tok).ok_or_else(|| {
                    format!("line {line_no}: malformed texture coordinate '{tok}'")
                })?;
                if !x.is_finite() {
                    return Err(format!(
                        "line {line_no}: texture coordinate is not finite: '{tok}'"
                    ));
                }
            }
            counts.vt += 1;
            Ok(if n == 1 {
                LineAction::Replace(format!("vt {} 0", w[0]))
            } else {
                LineAction::Keep
            })
        }
        "vn" => {
            let (w, n) = words::<3>(it);
            if n < 3 {
                return Err(format!("line {line_no}: normal needs 3 numbers, found {n}"));
            }
            for tok in &w {
                // Non-finite or zero normals are allowed here and replaced later.
                parse_f32(tok)
                    .ok_or_else(|| format!("line {line_no}: malformed normal component '{tok}'"))?;
            }
            counts.vn += 1;
            Ok(LineAction::Keep)
        }
        "f" => {
            let mut n = 0usize;
            for tok in it {
                check_face_vertex(tok, line_no, counts)?;
                n += 1;
            }
            if n < 3 {
                return Err(format!(
                    "line {line_no}: face has {n} vertices, fewer than 3 (truncated face?)"
                ));
            }
            *triangles += n - 2;
            Ok(LineAction::Keep)
        }
        // Polylines: not drawn; tobj would turn long ones into faces.
        "l" => Ok(LineAction::Replace(String::new())),
        // tobj takes these names from the raw line: after the first ' ' (usemtl, mtllib)
        // or the first character (o, g). Leading whitespace or a tab after the keyword
        // would garble them ("  usemtl red" names material "usemtl red"), so such lines
        // are rewritten to "key name".
        "usemtl" | "mtllib" | "o" | "g" => {
            let name = line.trim_start()[key.len()..].trim();
            if key == "usemtl" {
                if name.is_empty() {
                    return Err(format!("line {line_no}: 'usemtl' without a material name"));
                }
                if seen_materials.insert(name.to_owned()) {
                    used_materials.push(name.to_owned());
                }
            }
            let canonical = if name.is_empty() {
                key.to_owned()
            } else {
                format!("{key} {name}")
            };
            Ok(if canonical == line {
                LineAction::Keep
            } else {
                LineAction::Replace(canonical)
            })
        }
        _ => Ok(LineAction::Keep),
    }
}

/// Checks one face vertex `v`, `v/vt`, `v//vn` or `v/vt/vn` against the elements defined
/// so far (relative indices are resolved like tobj does).
fn check_face_vertex(tok: &str, line_no: usize, counts: &Counts) -> Result<(), String> {
    let mut parts = tok.split('/');
    let kinds = [
        ("vertex", counts.v),
        ("texture coordinate", counts.vt),
        ("normal", counts.vn),
    ];
    for (k, (kind, count)) in kinds.iter().enumerate() {
        let Some(part) = parts.next() else { break };
        if part.is_empty() {
            if k == 0 {
                return Err(format!(
                    "line {line_no}: face vertex '{tok}' has no vertex index"
                ));
            }
            continue;
        }
        let x: i64 = part.parse().map_err(|_| {
            format!("line {line_no}: malformed {kind} index '{part}' in face vertex '{tok}'")
        })?;
        if x == 0 {
            return Err(format!(
                "line {line_no}: {kind} index 0 in face vertex '{tok}' (OBJ indices start at 1)"
            ));
        }
        if x > 0 && x as u64 > *count as u64 {
            return Err(format!(
                "line {line_no}: {kind} index {x} out of range (only {count} defined before this line)"
            ));
        }
        if x < 0 && x.unsigned_abs() > *count as u64 {
            return Err(format!(
                "line {line_no}: relative {kind} index {x} reaches before the first {kind} (only {count} defined before this line)"
            ));
        }
    }
    if parts.next().is_some() {
        return Err(format!(
            "line {line_no}: malformed face vertex '{tok}' (expected v, v/vt, v//vn or v/vt/vn)"
        ));
    }
    Ok(())
}

/// A human-readable description of a tobj error (after the pre-scan these are rare).
fn describe_tobj_error(e: &tobj::LoadError) -> String {
    use tobj::LoadError as E;
    let what = match e {
        E::OpenFileFailed => "cannot open file",
        E::ReadError => "read error (not a UTF-8 text file?)",
        E::UnrecognizedCharacter => "unrecognized character",
        E::PositionParseError => "malformed vertex position ('v' line)",
        E::ScalingByZeroError => "vertex with w coordinate 0",
        E::ColorParseError => "malformed vertex colour ('v' line)",
        E::NormalParseError => "malformed normal ('vn' line)",
        E::TexcoordParseError => "malformed texture coordinate ('vt' line)",
        E::FaceParseError => "malformed face ('f' line)",
        E::MaterialParseError => "malformed material statement ('usemtl' / MTL)",
        E::InvalidObjectName => "invalid object or material name",
        E::InvalidPolygon => "face with fewer than 3 vertices",
        E::FaceVertexOutOfBounds => "face refers to a vertex index out of range",
        E::FaceTexCoordOutOfBounds => "face refers to a texture coordinate index out of range",
        E::FaceNormalOutOfBounds => "face refers to a normal index out of range",
        E::FaceColorOutOfBounds => "vertex colours given for only some vertices",
        E::InvalidLoadOptionConfig => "internal error: invalid tobj load options",
        E::GenericFailure => "unspecified parse failure",
    };
    format!("OBJ parse error: {what} (tobj: {e})")
}

/// Makes every normal finite and unit length. With `recompute`, or for normals that are
/// zero / non-finite, uses the area-weighted sum of the adjacent face normals; where that
/// vanishes too (only degenerate or cancelling faces), the first non-degenerate adjacent
/// face's normal, else +Y.
///
/// Computed in f64: in f32 the cross product of a tiny triangle's edges (or a tiny file
/// normal) is subnormal and normalizes to a vector that is not unit length, and that of
/// a huge one overflows (both found by the `obj` fuzz target).
pub(crate) fn fix_normals(verts: &mut [Vertex], tris: &[u32], recompute: bool) {
    let usable = |n: [f32; 3]| unit(Vec3::from(n).as_dvec3());
    if !recompute && verts.iter().all(|v| usable(v.normal).is_some()) {
        for v in verts.iter_mut() {
            v.normal = usable(v.normal).unwrap_or(Vec3::Y).into();
        }
        return;
    }
    let mut sum = vec![DVec3::ZERO; verts.len()];
    let mut first = vec![DVec3::ZERO; verts.len()];
    for t in tris.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        let (Some(pa), Some(pb), Some(pc)) = (verts.get(a), verts.get(b), verts.get(c)) else {
            continue;
        };
        let [pa, pb, pc] = [pa, pb, pc].map(|v| Vec3::from(v.pos).as_dvec3());
        // |cross| = 2 × area: area weighting for free.
        let n = (pb - pa).cross(pc - pa);
        if !n.is_finite() || n == DVec3::ZERO {
            continue;
        }
        for k in [a, b, c] {
            sum[k] += n;
            if first[k] == DVec3::ZERO {
                first[k] = n;
            }
        }
    }
    for (i, v) in verts.iter_mut().enumerate() {
        let own = if recompute { None } else { usable(v.normal) };
        let n = own
            .or_else(|| unit(sum[i]))
            .or_else(|| unit(first[i]))
            .unwrap_or(Vec3::Y);
        v.normal = n.into();
    }
}

/// `n` normalized (in f64) and rounded to f32, or `None` when `n` is zero or not finite.
pub(crate) fn unit(n: DVec3) -> Option<Vec3> {
    n.try_normalize().map(DVec3::as_vec3)
}

/// The `mtllib` callback for tobj: reads MTL files leniently and remembers the directory
/// each material came from (textures are relative to it).
struct MtlLoader<'a> {
    obj_dir: &'a Path,
    obj_path: &'a Path,
    /// Directory of the MTL file of each material, in tobj's material order.
    material_dirs: RefCell<Vec<PathBuf>>,
}

impl MtlLoader<'_> {
    fn load(&self, name: &Path) -> tobj::MTLLoadResult {
        // An empty result of tobj's own map type.
        let (mut materials, mut map) = tobj::load_mtl_buf(&mut &b""[..])?;
        let spec = name.to_string_lossy().replace('\\', "/");
        let spec = spec.trim();
        if spec.is_empty() {
            log::warn!(
                "{}: 'mtllib' without a file name; using the default material",
                self.obj_path.display()
            );
            return Ok((materials, map));
        }
        // "mtllib a.mtl b.mtl" names several files; a single name may contain spaces.
        let candidates: Vec<&str> =
            if self.obj_dir.join(spec).is_file() || !spec.contains(char::is_whitespace) {
                vec![spec]
            } else {
                spec.split_whitespace().collect()
            };
        for c in candidates {
            let file = self.obj_dir.join(c);
            let mtl_dir = file.parent().unwrap_or(self.obj_dir).to_owned();
            match read_mtl(&file) {
                Ok(list) => {
                    for m in list {
                        map.insert(m.name.clone(), materials.len());
                        materials.push(m);
                        self.material_dirs.borrow_mut().push(mtl_dir.clone());
                    }
                }
                Err(message) => log::warn!(
                    "MTL file {} (referenced by {}): {message}; using the default material",
                    file.display(),
                    self.obj_path.display()
                ),
            }
        }
        Ok((materials, map))
    }
}

/// Reads one MTL file, dropping (with a warning) the lines tobj would reject or panic on.
fn read_mtl(file: &Path) -> Result<Vec<tobj::Material>, String> {
    let bytes = std::fs::read(file).map_err(|e| format!("cannot read file: {e}"))?;
    parse_mtl(file, &bytes)
}

/// Parses the contents of the MTL file `file` (named in warnings).
fn parse_mtl(file: &Path, bytes: &[u8]) -> Result<Vec<tobj::Material>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut clean = String::with_capacity(text.len());
    for (idx, line) in text.lines().enumerate() {
        match sanitize_mtl_line(line, idx + 1) {
            Ok(Some(fixed)) => clean.push_str(&fixed),
            Ok(None) => clean.push_str(line),
            Err(why) => log::warn!(
                "MTL file {} line {}: {why}; line ignored",
                file.display(),
                idx + 1
            ),
        }
        clean.push('\n');
    }
    match tobj::load_mtl_buf(&mut clean.as_bytes()) {
        Ok((materials, _)) => Ok(materials),
        Err(e) => Err(format!("malformed MTL file ({e})")),
    }
}

/// The MTL parser on in-memory contents, for fuzzing and tests: the number of materials,
/// or the message a failing file is warned about. Never panics.
pub fn parse_mtl_bytes(file: &Path, bytes: &[u8]) -> Result<usize, String> {
    parse_mtl(file, bytes).map(|m| m.len())
}

/// `Ok(None)`: keep the line; `Ok(Some(s))`: replace it; `Err`: drop it.
fn sanitize_mtl_line(line: &str, line_no: usize) -> Result<Option<String>, String> {
    let mut it = line.split_whitespace();
    let Some(key) = it.next() else {
        return Ok(None);
    };
    match key {
        // tobj fails the whole file on a nameless material (found by the `mtl` fuzz
        // target); give it a name no `usemtl` can refer to, so the others survive.
        "newmtl" if it.next().is_none() => {
            Ok(Some(format!("newmtl (unnamed material on line {line_no})")))
        }
        "Ka" | "Kd" | "Ks" | "Ke" => {
            let (w, n) = words::<3>(it);
            let mut c = [0.0f32; 3];
            for k in 0..n.min(3) {
                c[k] = parse_f32(w[k])
                    .ok_or_else(|| format!("'{key}' needs 1 or 3 numbers, got '{}'", w[k]))?;
            }
            match n {
                0 => Err(format!("'{key}' without a colour")),
                1 => Ok(Some(format!("{key} {0} {0} {0}", w[0]))),
                2 => Err(format!("'{key}' needs 1 or 3 numbers, got 2")),
                _ => Ok(None),
            }
        }
        "Ns" | "Ni" | "d" => match it.next().map(parse_f32) {
            Some(Some(_)) => Ok(None),
            _ => Err(format!("'{key}' needs a number")),
        },
        "illum" => match it.next().map(|s| s.parse::<u8>()) {
            Some(Ok(_)) => Ok(None),
            _ => Err("'illum' needs a small integer".to_owned()),
        },
        k if k.starts_with("map_") || k == "bump" => {
            if it.next().is_none() {
                Err(format!("'{key}' without a file name"))
            } else {
                Ok(None)
            }
        }
        _ => Ok(None),
    }
}

/// Loads each texture file once; remembers failures so each is warned about once.
#[derive(Default)]
struct TextureCache {
    by_path: HashMap<PathBuf, Option<usize>>,
}

impl TextureCache {
    /// Index into `textures` of the `map_Kd` texture `spec`, loading it if needed; `None`
    /// (with a warning) when it cannot be loaded. `spec` is looked up relative to each of
    /// `dirs` in turn (the MTL file's directory, then the OBJ file's).
    fn get(
        &mut self,
        dirs: &[&Path],
        spec: &str,
        material: &str,
        textures: &mut Vec<Texture>,
    ) -> Option<usize> {
        let spec = spec.replace('\\', "/");
        let spec = spec.trim();
        // "map_Kd -s 1 1 1 file.png": options before the name; a name may contain spaces.
        let last = spec.split_whitespace().last().unwrap_or(spec);
        let first_dir = dirs.first().copied().unwrap_or(Path::new(""));
        let path = dirs
            .iter()
            .flat_map(|d| [d.join(spec), d.join(last)])
            .find(|p| p.is_file())
            .unwrap_or_else(|| first_dir.join(spec));
        if let Some(&cached) = self.by_path.get(&path) {
            return cached;
        }
        let result = match load_texture(&path) {
            Ok(t) => {
                textures.push(t);
                Some(textures.len() - 1)
            }
            Err(why) => {
                log::warn!(
                    "texture {} (map_Kd of material '{material}'): {why}; material is untextured",
                    path.display()
                );
                None
            }
        };
        self.by_path.insert(path, result);
        result
    }
}

/// Decodes an image file (PNG, JPEG, EXR) to RGBA8.
fn load_texture(path: &Path) -> Result<Texture, String> {
    let reader = image::ImageReader::open(path)
        .map_err(|e| format!("cannot open file: {e}"))?
        .with_guessed_format()
        .map_err(|e| format!("cannot read file: {e}"))?;
    let img = reader
        .decode()
        .map_err(|e| format!("cannot decode image: {e}"))?;
    let rgba = img.to_rgba8();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err("image is empty".to_owned());
    }
    Ok(Texture {
        path: path.to_owned(),
        width,
        height,
        rgba8: rgba.into_raw(),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::cell::RefCell as TestCell;
    use std::fs;

    thread_local! {
        static LOGS: TestCell<Vec<String>> = const { TestCell::new(Vec::new()) };
    }

    /// Captures log records of the current thread (tests run in parallel threads).
    struct CaptureLogger;

    impl log::Log for CaptureLogger {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= log::Level::Warn
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata()) {
                LOGS.with(|l| l.borrow_mut().push(r.args().to_string()));
            }
        }
        fn flush(&self) {}
    }

    static LOGGER: CaptureLogger = CaptureLogger;

    /// Warnings captured by `capture_warnings`; `None` when another logger was installed
    /// first (then assertions on warnings are skipped).
    pub(crate) struct Warnings(Option<Vec<String>>);

    impl Warnings {
        /// Asserts that some warning contains `part`.
        pub(crate) fn assert_mentions(&self, part: &str) {
            match &self.0 {
                Some(w) => assert!(
                    w.iter().any(|m| m.contains(part)),
                    "no warning mentions {part:?}: {w:?}"
                ),
                None => println!("(another logger is installed; not checking warnings)"),
            }
        }

        /// Asserts that nothing was warned about.
        pub(crate) fn assert_empty(&self) {
            if let Some(w) = &self.0 {
                assert!(w.is_empty(), "unexpected warnings: {w:?}");
            }
        }
    }

    /// Runs `f` and returns its result and the warnings it logged on this thread.
    pub(crate) fn capture_warnings<R>(f: impl FnOnce() -> R) -> (R, Warnings) {
        static INSTALLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        let installed = *INSTALLED.get_or_init(|| {
            let ok = log::set_logger(&LOGGER).is_ok();
            if ok {
                log::set_max_level(log::LevelFilter::Warn);
            }
            ok
        });
        LOGS.with(|l| l.borrow_mut().clear());
        let r = f();
        let logs = LOGS.with(|l| l.borrow_mut().split_off(0));
        (r, Warnings(installed.then_some(logs)))
    }

    /// Writes `files` (name, contents) into a fresh temp dir.
    pub(crate) fn temp_files(files: &[(&str, &[u8])]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("tempdir");
        for (name, data) in files {
            let p = dir.path().join(name);
            if let Some(parent) = p.parent() {
                fs::create_dir_all(parent).expect("mkdir");
            }
            fs::write(p, data).expect("write");
        }
        dir
    }

    fn load_str(obj: &str) -> Result<LoadedModel, SceneError> {
        let dir = temp_files(&[("m.obj", obj.as_bytes())]);
        load_obj(&dir.path().join("m.obj"))
    }

    /// The error message of a failed load, asserting it is `SceneError::Model`.
    fn model_err(obj: &str) -> String {
        match load_str(obj) {
            Err(SceneError::Model { path, message }) => {
                assert!(path.ends_with("m.obj"), "path {path:?}");
                message
            }
            Err(e) => panic!("wrong error variant: {e:?}"),
            Ok(_) => panic!("loaded invalid OBJ:\n{obj}"),
        }
    }

    fn assert_contains(msg: &str, parts: &[&str]) {
        for p in parts {
            assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
        }
    }

    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    fn assets() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets")
    }

    fn asset(rel: &str) -> Option<PathBuf> {
        let p = assets().join(rel);
        if p.is_file() {
            Some(p)
        } else {
            println!("skipping: {} not found", p.display());
            None
        }
    }

    #[test]
    fn missing_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("nope.obj");
        match load_obj(&p) {
            Err(SceneError::Model { path, message }) => {
                assert_eq!(path, p);
                assert_contains(&message, &["cannot read"]);
                let full = SceneError::Model { path, message }.to_string();
                assert_contains(&full, &["nope.obj"]);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn garbage_bytes() {
        let mut x: u32 = 12345;
        let bytes: Vec<u8> = (0..4096)
            .map(|_| {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (x >> 24) as u8
            })
            .collect();
        let dir = temp_files(&[("m.obj", &bytes)]);
        match load_obj(&dir.path().join("m.obj")) {
            Err(SceneError::Model { message, .. }) => {
                assert_contains(&message, &["line ", "not"]);
            }
            other => panic!("{other:?}"),
        }
        // Latin-1 in a comment is fine.
        let mut obj = b"# caf\xe9\n".to_vec();
        obj.extend_from_slice(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        let dir = temp_files(&[("m.obj", &obj)]);
        assert!(load_obj(&dir.path().join("m.obj")).is_ok());
        // ... but not elsewhere.
        let dir = temp_files(&[("m.obj", b"v 0 0 0\ng caf\xe9\n")]);
        match load_obj(&dir.path().join("m.obj")) {
            Err(SceneError::Model { message, .. }) => {
                assert_contains(&message, &["line 2", "UTF-8"])
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn empty_and_faceless() {
        assert_contains(&model_err(""), &["no triangles"]);
        assert_contains(&model_err("hello world\nthis is text\n"), &["no triangles"]);
        assert_contains(&model_err(QUAD), &["no triangles", "4 vertices"]);
    }

    #[test]
    fn truncated_face() {
        let msg = model_err(&format!("{QUAD}f 1 2\n"));
        assert_contains(&msg, &["line 5", "fewer than 3"]);
        let msg = model_err(&format!("{QUAD}f 1\n"));
        assert_contains(&msg, &["line 5", "fewer than 3"]);
        let msg = model_err(&format!("{QUAD}f\n"));
        assert_contains(&msg, &["line 5", "fewer than 3"]);
    }

    #[test]
    fn index_out_of_range() {
        let msg = model_err(&format!("{QUAD}f 1 2 3\nf 1 2 5\n"));
        assert_contains(&msg, &["line 6", "vertex index 5 out of range", "only 4"]);
        // Forward reference to a vertex defined later is rejected too.
        let msg = model_err("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n");
        assert_contains(&msg, &["line 3", "out of range"]);
        let msg = model_err(&format!("{QUAD}vt 0 0\nf 1/1 2/2 3/3\n"));
        assert_contains(&msg, &["line 6", "texture coordinate index 2"]);
        let msg = model_err(&format!("{QUAD}vn 0 0 1\nf 1//1 2//1 3//2\n"));
        assert_contains(&msg, &["line 6", "normal index 2"]);
        let msg = model_err(&format!("{QUAD}f 1 2 99999999999999999999999\n"));
        assert_contains(&msg, &["line 5", "malformed vertex index"]);
        let msg = model_err(&format!("{QUAD}vt 0 0\nvn 0 0 1\nf 1 2 3/1/1/1\n"));
        assert_contains(&msg, &["line 7", "malformed face vertex"]);
        let msg = model_err(&format!("{QUAD}f 1 2 /3\n"));
        assert_contains(&msg, &["line 5", "no vertex index"]);
        let msg = model_err(&format!("{QUAD}f 1 2 x\n"));
        assert_contains(&msg, &["line 5", "malformed vertex index 'x'"]);
    }

    #[test]
    fn index_zero() {
        let msg = model_err(&format!("{QUAD}f 0 1 2\n"));
        assert_contains(&msg, &["line 5", "index 0"]);
        let msg = model_err(&format!("{QUAD}vt 0 0\nf 1/0 2/1 3/1\n"));
        assert_contains(&msg, &["line 6", "texture coordinate index 0"]);
    }

    #[test]
    fn negative_index_before_start() {
        let msg = model_err(&format!("{QUAD}f -1 -2 -5\n"));
        assert_contains(&msg, &["line 5", "-5", "before the first vertex"]);
        let msg = model_err(&format!("{QUAD}vn 0 0 1\nf 1//-1 2//-1 3//-2\n"));
        assert_contains(&msg, &["line 6", "before the first normal"]);
        // In range relative indices are fine.
        let m = load_str(&format!("{QUAD}f -4 -3 -2 -1\n")).expect("load");
        assert_eq!(m.indices.len(), 6);
    }

    #[test]
    fn non_finite_vertex() {
        for bad in ["nan", "NaN", "inf", "-infinity", "1e39"] {
            let msg = model_err(&format!("v 0 0 0\nv 1 {bad} 0\nv 0 1 0\nf 1 2 3\n"));
            assert_contains(&msg, &["line 2", "not finite"]);
        }
        let msg = model_err("v 0 0 0\nv 1 0 0 0\nv 0 1 0\nf 1 2 3\n");
        assert_contains(&msg, &["line 2", "w coordinate"]);
        let msg = model_err("v 0 0\nf 1 1 1\n");
        assert_contains(&msg, &["line 1", "3 numbers"]);
        let msg = model_err("v 0 0 zero\nf 1 1 1\n");
        assert_contains(&msg, &["line 1", "malformed vertex coordinate 'zero'"]);
        let msg = model_err("v 0 0 0 1 1\nf 1 1 1\n");
        assert_contains(&msg, &["line 1", "5 numbers"]);
        let msg = model_err(&format!("{QUAD}vt 0 nan\nf 1 2 3\n"));
        assert_contains(&msg, &["line 5", "not finite"]);
        let msg = model_err(&format!("{QUAD}vn 0 1\nf 1 2 3\n"));
        assert_contains(&msg, &["line 5", "normal needs 3"]);
        let msg = model_err(&format!("{QUAD}usemtl\nf 1 2 3\n"));
        assert_contains(&msg, &["line 5", "usemtl"]);
    }

    #[test]
    fn crlf_slashes_negative_indices_and_uv_flip() {
        let obj = "# test\r\nv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nvt 0 0\r\nvt 1 0\r\n\
                   vt 1 1\r\nvt 0 1\r\nvn 0 0 1\r\ng a\r\nf 1/1/1 2/2/1 3/3/1\r\ng b\r\n\
                   f -4//-1 -2//-1 -1//-1\r\ng c\r\nf 1/1 3/3 4/4\r\n";
        let (r, warnings) = capture_warnings(|| load_str(obj));
        let m = r.expect("load");
        warnings.assert_empty();
        assert_eq!(m.indices.len(), 9);
        let names: Vec<_> = m.submeshes.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["a", "b", "c"]);
        assert!(m.submeshes.iter().all(|s| s.index_count == 3));
        assert_eq!(m.materials.len(), 1);
        assert_eq!(m.materials[0].albedo, DEFAULT_ALBEDO);
        assert!(m.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
        // vt (1, 1) (top right of the image) -> uv (1, 0).
        let v3 = m
            .vertices
            .iter()
            .find(|v| v.pos == [1.0, 1.0, 0.0] && v.uv != [0.0, 0.0])
            .expect("vertex 3");
        assert_eq!(v3.uv, [1.0, 0.0]);
        assert_eq!(m.submeshes[1].bounds_min, Vec3::ZERO);
        assert_eq!(m.submeshes[1].bounds_max, Vec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn cr_only_line_endings() {
        let m = load_str("v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r").expect("load");
        assert_eq!(m.indices.len(), 3);
    }

    #[test]
    fn polygons_lines_colours_and_w() {
        let obj = "v 0 0 0 1 0 0\nv 2 0 0 0 1 0\nv 4 2 0 2\nv 1 2 0\nv 0 1 0\nl 1 2 3\n\
                   f 1 2 3 4 5\nvt 0.5\ng uv\nf 1/1 2/1 3/1\n";
        let m = load_str(obj).expect("load");
        assert_eq!(m.indices.len() / 3, 4);
        assert!(
            m.vertices.iter().any(|v| v.pos == [2.0, 1.0, 0.0]),
            "w divides"
        );
        let uv = m.vertices.iter().find(|v| v.uv != [0.0, 0.0]).expect("uv");
        assert_eq!(uv.uv, [0.5, 1.0]);
    }

    #[test]
    fn computed_normals_area_weighted() {
        // Two triangles in z = 0 (CCW from +z) and one big one tilted: vertex 1 is shared.
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 -10\nv 0 10 0\nf 1 2 3\nf 1 5 4\n";
        let m = load_str(obj).expect("load");
        for v in &m.vertices {
            let n = Vec3::from(v.normal);
            assert!((n.length() - 1.0).abs() < 1e-5);
        }
        let v1 = m.vertices.iter().find(|v| v.pos == [0.0; 3]).expect("v1");
        // Face normals: +z (area 0.5) and -x (area 50): the big one dominates.
        assert!(v1.normal[0] < -0.99, "{:?}", v1.normal);
        let v2 = m
            .vertices
            .iter()
            .find(|v| v.pos == [1.0, 0.0, 0.0])
            .expect("v2");
        assert_eq!(v2.normal, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn degenerate_triangles_have_finite_normals() {
        let obj = "v 1 1 1\nv 1 1 1\nv 1 1 1\nv 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 4 5 6\n\
                   v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvn nan 0 0\nf 7//1 8//2 9//1\n";
        let m = load_str(obj).expect("load");
        assert_eq!(m.indices.len(), 9);
        for v in &m.vertices {
            let n = Vec3::from(v.normal);
            assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5, "{n}");
        }
        // Zero / NaN file normals replaced by the face normal.
        let last = &m.submeshes[0];
        let tri = &m.indices[(last.first_index + 6) as usize..(last.first_index + 9) as usize];
        for &i in tri {
            assert_eq!(m.vertices[i as usize].normal, [0.0, 0.0, 1.0]);
        }
    }

    /// Found by the `obj` fuzz target: a tiny triangle (w = 1e21 divides a vertex down to
    /// 1e-21) has a subnormal f32 cross product that normalized to length 0.9997.
    #[test]
    fn tiny_and_huge_triangles_have_unit_normals() {
        for obj in [
            "v 0 0 0\nv 1 0 0 999999999999999999995\nv 0 1 1\nf -3 3 2\n",
            "v 0 0 0\nv 1e-22 0 0\nv 0 1e-22 0\nf 1 2 3\n",
            "v 0 0 0\nv 1e-40 0 0\nv 0 1e-40 0\nf 1 2 3\n",
            "v 0 0 0\nv 3e38 0 0\nv 0 3e38 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1e-22\nf 1//1 2//1 3//1\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 3e38 3e38\nf 1//1 2//1 3//1\n",
        ] {
            let m = load_str(obj).unwrap_or_else(|e| panic!("{e}\n{obj}"));
            for v in &m.vertices {
                let n = Vec3::from(v.normal);
                assert!((n.length() - 1.0).abs() < 1e-6, "{n} for\n{obj}");
            }
        }
        let m = load_str("v 0 0 0\nv 1e-40 0 0\nv 0 1e-40 0\nf 1 2 3\n").expect("load");
        assert_eq!(m.vertices[0].normal, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn file_normals_are_normalized() {
        let m = load_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 5\nf 1//1 2//1 3//1\n").expect("load");
        assert!(m.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
    }

    fn tiny_png() -> Vec<u8> {
        let img = image::RgbaImage::from_fn(3, 2, |x, y| {
            image::Rgba([x as u8 * 80, y as u8 * 200, 7, 255])
        });
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, image::ImageFormat::Png)
            .expect("png");
        buf.into_inner()
    }

    const TRI_WITH_MTL: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
                                usemtl red\nf 1/1 2/2 3/3\nusemtl tex\nf 1/1 3/3 2/2\n\
                                usemtl nosuch\nf 1 2 3\n";

    #[test]
    fn materials_and_textures() {
        let png = tiny_png();
        let mtl = "newmtl red\nKd 0.9 0.1 0.2\r\nnewmtl tex\nKd 0.5\nmap_Kd sub\\t.png\nKs 1 2\n";
        let dir = temp_files(&[
            ("m.obj", TRI_WITH_MTL.as_bytes()),
            ("m.mtl", mtl.as_bytes()),
            ("sub/t.png", &png),
        ]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("load");
        assert_eq!(m.submeshes.len(), 3);
        let mat = |i: usize| &m.materials[m.submeshes[i].material];
        assert_eq!(mat(0).name, "red");
        assert_eq!(mat(0).albedo, Vec3::new(0.9, 0.1, 0.2));
        assert_eq!(mat(0).texture, None);
        assert_eq!(mat(1).albedo, Vec3::splat(0.5));
        let t = &m.textures[mat(1).texture.expect("texture")];
        assert_eq!((t.width, t.height, t.rgba8.len()), (3, 2, 24));
        assert_eq!(&t.rgba8[4..8], &[80, 0, 7, 255]);
        assert_eq!(mat(2).name, DEFAULT_MATERIAL_NAME);
        assert_eq!(mat(2).albedo, DEFAULT_ALBEDO);
        warnings.assert_mentions("nosuch");
        // "Ks 1 2" was dropped with a warning, "Kd 0.5" expanded: no panic inside tobj.
        warnings.assert_mentions("Ks");
    }

    #[test]
    fn missing_mtl_is_a_warning() {
        let dir = temp_files(&[("m.obj", TRI_WITH_MTL.as_bytes())]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("missing MTL must not be an error");
        assert_eq!(m.indices.len(), 9);
        assert!(m
            .materials
            .iter()
            .all(|x| x.albedo == DEFAULT_ALBEDO && x.texture.is_none()));
        warnings.assert_mentions("m.mtl");
    }

    #[test]
    fn missing_or_bad_texture_is_a_warning() {
        let mtl = "newmtl red\nKd 1 0 0\nnewmtl tex\nmap_Kd nothere.png\n";
        let dir = temp_files(&[
            ("m.obj", TRI_WITH_MTL.as_bytes()),
            ("m.mtl", mtl.as_bytes()),
        ]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("missing texture must not be an error");
        assert!(m.textures.is_empty());
        assert!(m.materials.iter().all(|x| x.texture.is_none()));
        warnings.assert_mentions("nothere.png");

        let mtl = "newmtl tex\nmap_Kd bad.png\n";
        let dir = temp_files(&[
            ("m.obj", TRI_WITH_MTL.as_bytes()),
            ("m.mtl", mtl.as_bytes()),
            ("bad.png", b"not a png at all"),
        ]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        assert!(r.expect("load").textures.is_empty());
        warnings.assert_mentions("bad.png");
    }

    /// tobj reads these names by byte offsets into the raw line.
    #[test]
    fn names_after_leading_whitespace_or_tabs() {
        let obj =
            "  mtllib\tm.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n\t g  grp \n \tusemtl\tred\nf 1 2 3\n";
        let mtl = "newmtl red\nKd 1 0 0\n";
        let dir = temp_files(&[("m.obj", obj.as_bytes()), ("m.mtl", mtl.as_bytes())]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("load");
        warnings.assert_empty();
        assert_eq!(m.submeshes[0].name, "grp");
        let mat = &m.materials[m.submeshes[0].material];
        assert_eq!((mat.name.as_str(), mat.albedo), ("red", Vec3::X));
    }

    /// Found by the `mtl` fuzz target: one nameless `newmtl` made tobj reject the whole
    /// file, dropping every material in it.
    #[test]
    fn nameless_material_does_not_drop_the_others() {
        let mtl = b"newmtl red\nKd 1 0 0\nnewmtl\nKd 0 1 0\nnewmtl \t\nnewmtl blue\nKd 0 0 1\n";
        let n = parse_mtl_bytes(Path::new("m.mtl"), mtl).expect("parse");
        assert_eq!(n, 4);
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl blue\nf 1 2 3\n";
        let dir = temp_files(&[("m.obj", obj.as_bytes()), ("m.mtl", mtl)]);
        let m = load_obj(&dir.path().join("m.obj")).expect("load");
        assert_eq!(m.materials[0].albedo, Vec3::Z);
    }

    #[test]
    fn malformed_mtl_is_a_warning() {
        // A nameless material, binary garbage, a colour with 2 numbers, a texture
        // statement without a file: none of the OBJ's materials is defined.
        let mtl = b"newmtl\nKd 1 0 0\n\xff\xfe garbage\nKs 1 2\nmap_Kd\n";
        let dir = temp_files(&[("m.obj", TRI_WITH_MTL.as_bytes()), ("m.mtl", mtl)]);
        let (r, warnings) = capture_warnings(|| load_obj(&dir.path().join("m.obj")));
        let m = r.expect("load");
        assert!(m.materials.iter().all(|x| x.albedo == DEFAULT_ALBEDO));
        warnings.assert_mentions("m.mtl line 4");
        warnings.assert_mentions("m.mtl line 5");
        warnings.assert_mentions("material 'red' is not defined");
    }

    /// Mutated versions of a valid file: any result is fine, panics are not.
    #[test]
    fn mutations_never_panic() {
        let base = format!(
            "{TRI_WITH_MTL}vn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf -1 -2 -3\ng grp\no obj\nv 1e30 1e30 1e30\nf 1 2 4\n"
        );
        let mtl = "newmtl red\nKd 0.9 0.1 0.2\nnewmtl tex\nKd 0.5 0.5 0.5\nmap_Kd t.png\n";
        let dir = temp_files(&[("m.mtl", mtl.as_bytes()), ("t.png", &tiny_png())]);
        let p = dir.path().join("m.obj");
        let alphabet = b" \n\r/-0123456789.efvtnlgo#\xff\x00eEinfa";
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..600 {
            let mut bytes = base.clone().into_bytes();
            for _ in 0..(next() % 6 + 1) {
                let pos = (next() as usize) % bytes.len();
                match next() % 4 {
                    0 => bytes[pos] = alphabet[(next() as usize) % alphabet.len()],
                    1 => {
                        bytes.remove(pos);
                    }
                    2 => bytes.insert(pos, alphabet[(next() as usize) % alphabet.len()]),
                    _ => bytes.truncate(pos),
                }
                if bytes.is_empty() {
                    break;
                }
            }
            fs::write(&p, &bytes).expect("write");
            if let Ok(m) = load_obj(&p) {
                assert_eq!(m.indices.len() % 3, 0);
                assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
                for v in &m.vertices {
                    assert!(Vec3::from(v.pos).is_finite());
                    assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-4);
                    assert!(v.uv.iter().all(|c| c.is_finite()));
                }
            }
        }
    }

    fn check_asset(rel: &str, expect_triangles: usize) -> Option<LoadedModel> {
        let p = asset(rel)?;
        let t = std::time::Instant::now();
        let m = load_obj(&p).unwrap_or_else(|e| panic!("{e}"));
        println!(
            "{rel}: {} triangles, {} vertices, {} submeshes, {} materials, {} textures in {:?}",
            m.indices.len() / 3,
            m.vertices.len(),
            m.submeshes.len(),
            m.materials.len(),
            m.textures.len(),
            t.elapsed()
        );
        assert_eq!(m.indices.len() / 3, expect_triangles, "{rel}");
        for v in &m.vertices {
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-4);
        }
        Some(m)
    }

    /// Number of triangles the `f` lines of a file describe.
    fn face_triangles(p: &Path) -> usize {
        let text = fs::read_to_string(p).expect("read");
        text.lines()
            .filter_map(|l| l.trim_start().strip_prefix("f "))
            .map(|f| f.split_whitespace().count().saturating_sub(2))
            .sum()
    }

    #[test]
    fn bunny_and_buddha() {
        if let Some(p) = asset("stanford-bunny/stanford-bunny.obj") {
            let n = face_triangles(&p);
            assert_eq!(n, 69_451);
            check_asset("stanford-bunny/stanford-bunny.obj", n);
        }
        if let Some(m) = check_asset("happy-buddha/buddha.obj", 100_000) {
            assert_eq!(m.materials.len(), 1);
            assert_eq!(m.materials[0].albedo, DEFAULT_ALBEDO);
        }
    }

    #[test]
    fn other_assets() {
        for rel in [
            "cornell-box-original/CornellBox-Original.obj",
            "car-muscle/car.obj",
            "car-muscle/tyref.obj",
            "car-muscle/tyreb.obj",
            "windmill/windmill.obj",
            "sponza-dabrovic/sponza.obj",
        ] {
            if let Some(p) = asset(rel) {
                let n = face_triangles(&p);
                let m = check_asset(rel, n).expect("asset");
                if rel.contains("car") || rel.contains("windmill") {
                    assert!(!m.textures.is_empty(), "{rel}: textures");
                    assert!(m.materials.iter().all(|x| x.texture.is_some()));
                }
                if rel.contains("Cornell") {
                    let left = m
                        .materials
                        .iter()
                        .find(|x| x.name == "leftWall")
                        .expect("leftWall");
                    assert_eq!(left.albedo, Vec3::new(0.63, 0.065, 0.05));
                }
            }
        }
    }
}
