//! MTL materials and their textures for the OBJ loader: `Kd` and `map_Kd`, each line
//! sanitized first; a missing or malformed MTL, or an unreadable texture, is a warning and
//! the default material (obj.rs). Textures are decoded once per file (`TextureCache`).

use super::obj_scan::{parse_f32, words};
use super::Texture;
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The `mtllib` callback for tobj: reads MTL files leniently and remembers the directory
/// each material came from (textures are relative to it).
pub(super) struct MtlLoader<'a> {
    pub(super) obj_dir: &'a Path,
    pub(super) obj_path: &'a Path,
    /// Directory of the MTL file of each material, in tobj's material order.
    pub(super) material_dirs: RefCell<Vec<PathBuf>>,
}

impl MtlLoader<'_> {
    pub(super) fn load(&self, name: &Path) -> tobj::MTLLoadResult {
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
pub(super) fn read_mtl(file: &Path) -> Result<Vec<tobj::Material>, String> {
    let bytes = std::fs::read(file).map_err(|e| format!("cannot read file: {e}"))?;
    parse_mtl(file, &bytes)
}

/// Parses the contents of the MTL file `file` (named in warnings).
pub(super) fn parse_mtl(file: &Path, bytes: &[u8]) -> Result<Vec<tobj::Material>, String> {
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
pub(super) fn sanitize_mtl_line(line: &str, line_no: usize) -> Result<Option<String>, String> {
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
pub(super) struct TextureCache {
    pub(super) by_path: HashMap<PathBuf, Option<usize>>,
}

impl TextureCache {
    /// Index into `textures` of the `map_Kd` texture `spec`, loading it if needed; `None`
    /// (with a warning) when it cannot be loaded. `spec` is looked up relative to each of
    /// `dirs` in turn (the MTL file's directory, then the OBJ file's).
    pub(super) fn get(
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
pub(super) fn load_texture(path: &Path) -> Result<Texture, String> {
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
