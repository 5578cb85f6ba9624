//! The strict pre-scan of an OBJ file's text (before `tobj` sees it): every line checked,
//! a malformed one rejected with its line number, so that nothing `tobj` would choke on
//! (or panic on) reaches it; text that is not UTF-8 is decoded or refused here too.

use std::borrow::Cow;
use std::collections::HashSet;

/// 1-based line number of byte offset `pos`.
pub(super) fn line_of(bytes: &[u8], pos: usize) -> usize {
    bytes[..pos.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The file as text. Invalid UTF-8 is tolerated only inside `#` comments (Latin-1
/// exporter banners); anywhere else, or any NUL byte, means binary data / not an OBJ.
pub(super) fn decode_text(bytes: &[u8]) -> Result<Cow<'_, str>, String> {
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
pub(super) struct Scan<'a> {
    pub(super) text: Cow<'a, str>,
    /// Distinct `usemtl` names in order of first use.
    pub(super) used_materials: Vec<String>,
}

/// What to do with one line.
pub(super) enum LineAction {
    Keep,
    /// Replace the line (without its line ending) by this text.
    Replace(String),
}

/// Counts of elements defined so far.
#[derive(Default)]
pub(super) struct Counts {
    pub(super) v: usize,
    pub(super) vt: usize,
    pub(super) vn: usize,
}

/// Up to `N` whitespace-separated words and the total number of words.
pub(super) fn words<'a, const N: usize>(
    it: std::str::SplitWhitespace<'a>,
) -> ([&'a str; N], usize) {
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

pub(super) fn parse_f32(s: &str) -> Option<f32> {
    s.parse::<f32>().ok()
}

/// Validates every line tobj interprets and rewrites the few it would mis-handle:
/// `v` with colours (colours dropped), `vt` with one number (v = 0 added), `l` (dropped).
pub(super) fn prescan(text: &str) -> Result<Scan<'_>, String> {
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

pub(super) fn scan_line(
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
pub(super) fn check_face_vertex(tok: &str, line_no: usize, counts: &Counts) -> Result<(), String> {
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
