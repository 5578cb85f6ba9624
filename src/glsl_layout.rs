//! Test-only: the byte layout of a GLSL block as the shader compiler lays it out, so that
//! each `#[repr(C)]` Rust mirror of a uniform or push-constant block is checked member by
//! member (`renderer::uniforms`, `passes::ssao`). Covers the member types the blocks use:
//! scalars, 2- and 4-component vectors, mat4 and arrays of those; a vec3 (or anything
//! else) is refused, since its packing is where repr(C) and GLSL part ways.

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Rule {
    /// Uniform blocks: array strides round up to 16.
    Std140,
    /// Push constants and storage blocks.
    Std430,
}

/// (name, offset, size) of every member of the first block whose declaration starts with
/// `head` (`struct FrameUniforms {`, `uniform Params {`) in `source`. Array lengths may
/// be numbers or names in `consts`.
pub fn members(
    source: &str,
    head: &str,
    rule: Rule,
    consts: &[(&str, usize)],
) -> Vec<(String, usize, usize)> {
    let start = source
        .find(head)
        .unwrap_or_else(|| panic!("no block {head:?}"));
    let body = &source[start..];
    let body = &body[body.find('{').unwrap() + 1..body.find('}').unwrap()];
    // Comments first (they may hold ';'), then one declaration per ';'.
    let body: String = body
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join(" ");
    let mut offset = 0;
    let mut out = Vec::new();
    for decl in body.split(';') {
        // The optional `layout(offset = N)`.
        let mut decl = decl.trim();
        if decl.is_empty() {
            continue;
        }
        if let Some(rest) = decl.strip_prefix("layout(") {
            let (args, tail) = rest.split_once(')').unwrap();
            let at: usize = args.split('=').nth(1).unwrap().trim().parse().unwrap();
            offset = at;
            decl = tail.trim();
        }
        let (ty, name) = decl.split_once(char::is_whitespace).expect("TYPE NAME");
        let name = name.trim();
        let (name, count) = match name.split_once('[') {
            Some((n, c)) => {
                let c = c.trim_end_matches(']');
                let c = consts
                    .iter()
                    .find(|(k, _)| *k == c)
                    .map(|&(_, v)| v)
                    .unwrap_or_else(|| c.parse().expect("array length"));
                (n, Some(c))
            }
            None => (name, None),
        };
        let (size, align): (usize, usize) = match ty {
            "float" | "int" | "uint" => (4, 4),
            "vec2" | "ivec2" | "uvec2" => (8, 8),
            "vec4" | "ivec4" | "uvec4" => (16, 16),
            "mat4" => (64, 16),
            other => panic!("{name}: {other} is not a type this check knows"),
        };
        let (size, align) = match count {
            Some(n) => {
                let stride = if rule == Rule::Std140 {
                    size.next_multiple_of(16)
                } else {
                    size
                };
                let align = if rule == Rule::Std140 {
                    align.max(16)
                } else {
                    align
                };
                (stride * n, align)
            }
            None => (size, align),
        };
        offset = offset.next_multiple_of(align);
        out.push((name.to_string(), offset, size));
        offset += size;
    }
    out
}

/// (name, offset, size) of a Rust struct's fields, for comparison with [`members`].
#[macro_export]
macro_rules! rust_layout {
    ($t:ty; $($f:ident),* $(,)?) => {{
        fn size_of_field<T, F>(_: impl Fn(&T) -> &F) -> usize {
            ::std::mem::size_of::<F>()
        }
        vec![$((
            stringify!($f).to_string(),
            ::std::mem::offset_of!($t, $f),
            size_of_field(|u: &$t| &u.$f),
        )),*]
    }};
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn std140_and_std430_differ_where_glsl_says() {
        let src = "uniform B { float a; vec2 b; float c[2]; vec4 d; layout(offset = 96) int e; };";
        let std430 = members(src, "uniform B {", Rule::Std430, &[]);
        let std140 = members(src, "uniform B {", Rule::Std140, &[]);
        let o = |v: &[(String, usize, usize)]| v.iter().map(|m| m.1).collect::<Vec<_>>();
        assert_eq!(o(&std430), [0, 8, 16, 32, 96]);
        // std140: an array of floats strides 16 and aligns 16.
        assert_eq!(o(&std140), [0, 8, 16, 48, 96]);
    }
}
