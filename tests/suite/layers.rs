//! The layers of docs/architecture.md, checked on the source: every module of the library
//! may import only modules of lower layers (the fenced `layers` block there, top layer
//! first), so the top-level modules form no import circle; and within each module the
//! files below its root form none either (the root — `mod.rs` — is the module's face: its
//! re-exports and the types its files share, so edges to and from it are not counted).
//!
//! An import is any `crate::…` or `super::…` path outside comments and `#[cfg(test)]`
//! modules, resolved through the `pub use` re-exports of every `mod.rs` to the file that
//! defines the item. What this cannot see: a method called on a value of another file's
//! type (no path is written), and macros' bodies written elsewhere.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, &mut files);
    files
}

/// Every library file's module path and its text without comments and test modules.
fn sources(src: &Path) -> BTreeMap<Module, String> {
    let files = rust_files(src);
    let mut m = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(src).unwrap();
        let mut parts: Module = rel
            .with_extension("")
            .iter()
            .map(|c| c.to_string_lossy().into_owned())
            .collect();
        if parts[0] == "cli" {
            continue; // the binary crate: it may use every layer
        }
        if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
            parts.pop();
        }
        let text = std::fs::read_to_string(&f).unwrap();
        m.insert(parts, strip(&text));
    }
    m
}

/// The text without `//` comments and from `#[cfg(test)]` on (test modules come last).
fn strip(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break;
        }
        let code = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        out.push_str(code);
        out.push('\n');
    }
    out
}

/// The paths after every `crate::` / `super::` in `text`, brace groups expanded:
/// `crate::a::{b, c::d}` gives `crate::a::b` and `crate::a::c::d`.
fn paths(text: &str) -> Vec<Vec<String>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if !text.is_char_boundary(i) {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        let head = ["crate::", "super::"]
            .into_iter()
            .find(|h| rest.starts_with(h));
        let boundary = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        match head {
            Some(h) if boundary => {
                let (tree, used) = read_tree(&rest[h.len()..]);
                for mut p in expand(&tree) {
                    p.insert(0, h.trim_end_matches(':').to_string());
                    out.push(p);
                }
                i += h.len() + used;
            }
            _ => i += 1,
        }
    }
    out
}

/// A path tree: `a::b::{c, d::e}`.
#[derive(Debug)]
enum Tree {
    Path(Vec<String>, Vec<Tree>),
}

/// Read a path (with brace groups) from the start of `s`; returns it and the bytes used.
fn read_tree(s: &str) -> (Tree, usize) {
    let mut segs = Vec::new();
    let mut i = 0;
    let b = s.as_bytes();
    loop {
        let start = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'*') {
            i += 1;
        }
        if i > start {
            segs.push(s[start..i].to_string());
        }
        if s[i..].starts_with("::{") {
            i += 3;
            let mut kids = Vec::new();
            loop {
                while i < b.len() && (b[i] == b' ' || b[i] == b'\n' || b[i] == b',') {
                    i += 1;
                }
                if i >= b.len() || b[i] == b'}' {
                    i += 1;
                    break;
                }
                let (t, used) = read_tree(&s[i..]);
                kids.push(t);
                i += used.max(1);
            }
            return (Tree::Path(segs, kids), i);
        }
        if s[i..].starts_with("::") {
            i += 2;
            continue;
        }
        return (Tree::Path(segs, Vec::new()), i);
    }
}

fn expand(t: &Tree) -> Vec<Vec<String>> {
    let Tree::Path(segs, kids) = t;
    if kids.is_empty() {
        return vec![segs.clone()];
    }
    kids.iter()
        .flat_map(expand)
        .map(|k| segs.iter().cloned().chain(k).collect())
        .collect()
}

/// `pub use` re-exports of each module root: (module, item) → the module the item's path
/// names.
fn reexports(src: &BTreeMap<Module, String>) -> BTreeMap<(Module, String), Vec<String>> {
    let mut m = BTreeMap::new();
    for (module, text) in src {
        for stmt in text.split(';') {
            let Some(rest) = stmt.trim().strip_prefix("pub use ") else {
                continue;
            };
            let (tree, _) = read_tree(rest.trim());
            for p in expand(&tree) {
                let Some(item) = p.last().cloned() else {
                    continue;
                };
                let item = match stmt.split(" as ").nth(1) {
                    Some(alias) => alias.trim().to_string(),
                    None => item,
                };
                // Relative to this module (`pub use child::X`) or absolute.
                let target: Vec<String> = if p[0] == "crate" {
                    p[1..p.len() - 1].to_vec()
                } else if p[0] == "super" {
                    let mut t = module[..module.len().saturating_sub(1)].to_vec();
                    t.extend(p[1..p.len() - 1].iter().cloned());
                    t
                } else {
                    let mut t = module.clone();
                    t.extend(p[..p.len() - 1].iter().cloned());
                    t
                };
                m.insert((module.clone(), item), target);
            }
        }
    }
    m
}

/// The file that `path` (absolute, without `crate`) lands in: the longest prefix that is
/// a module, followed through re-exports.
fn resolve(
    mut path: Vec<String>,
    modules: &BTreeSet<Module>,
    re: &BTreeMap<(Module, String), Vec<String>>,
) -> Option<Module> {
    for _ in 0..8 {
        let k = (0..=path.len())
            .rev()
            .find(|&k| modules.contains(&path[..k].to_vec()))?;
        let module = path[..k].to_vec();
        match path
            .get(k)
            .and_then(|item| re.get(&(module.clone(), item.clone())))
        {
            Some(target) => {
                let mut p = target.clone();
                p.extend(path[k + 1..].iter().cloned());
                if p == path {
                    return Some(module);
                }
                path = p;
            }
            None => return Some(module),
        }
    }
    None
}

/// Module → the modules it imports (resolved to files).
fn imports(src: &BTreeMap<Module, String>) -> BTreeMap<Module, BTreeSet<Module>> {
    let modules: BTreeSet<Module> = src.keys().cloned().collect();
    let re = reexports(src);
    let mut g: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (module, text) in src {
        for p in paths(text) {
            let abs: Vec<String> = match p[0].as_str() {
                "crate" => p[1..].to_vec(),
                _ => {
                    // `super::super::x`: one level up per `super`.
                    let ups = p.iter().take_while(|s| *s == "super").count();
                    let keep = module.len().saturating_sub(ups);
                    module[..keep]
                        .iter()
                        .cloned()
                        .chain(p[ups..].iter().cloned())
                        .collect()
                }
            };
            if let Some(target) = resolve(abs, &modules, &re) {
                if &target != module && !target.is_empty() {
                    g.entry(module.clone()).or_default().insert(target);
                }
            }
        }
    }
    g
}

/// The layers of docs/architecture.md (top first), each a set of top-level modules.
fn layers() -> Vec<Vec<String>> {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/architecture.md"))
            .expect("docs/architecture.md");
    let block = doc
        .split("```layers\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a ```layers block in docs/architecture.md");
    block
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .map(|l| l.split_whitespace().map(String::from).collect::<Vec<_>>())
        .filter(|l| !l.is_empty())
        .collect()
}

/// Circles among `nodes` in `g` (each a strongly connected component of 2 or more).
fn circles(g: &BTreeMap<Module, BTreeSet<Module>>, nodes: &BTreeSet<Module>) -> Vec<Vec<Module>> {
    // Reachability by repeated search (the graphs have tens of nodes).
    let reach = |from: &Module| -> BTreeSet<Module> {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for m in g.get(&n).into_iter().flatten() {
                if nodes.contains(m) && seen.insert(m.clone()) {
                    stack.push(m.clone());
                }
            }
        }
        seen
    };
    let r: BTreeMap<&Module, BTreeSet<Module>> = nodes.iter().map(|n| (n, reach(n))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for n in nodes {
        if done.contains(n) {
            continue;
        }
        let comp: Vec<Module> = nodes
            .iter()
            .filter(|m| *m == n || (r[n].contains(*m) && r[*m].contains(n)))
            .cloned()
            .collect();
        done.extend(comp.iter().cloned());
        if comp.len() > 1 {
            out.push(comp);
        }
    }
    out
}

fn name(m: &Module) -> String {
    m.join("::")
}

#[test]
fn every_module_imports_only_lower_layers_and_no_files_form_a_circle() {
    let src = sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    let g = imports(&src);
    let layers = layers();
    let rank = |top: &str| layers.iter().position(|l| l.iter().any(|m| m == top));
    // Every top-level module is in a layer.
    for m in src.keys().filter(|m| !m.is_empty()) {
        assert!(
            rank(&m[0]).is_some(),
            "module `{}` is in no layer of docs/architecture.md",
            m[0]
        );
    }
    // Imports between top-level modules go down (a layer below: a higher index).
    let mut up = Vec::new();
    for (from, tos) in &g {
        for to in tos {
            let (Some(a), Some(b)) = (from.first(), to.first()) else {
                continue;
            };
            if a != b && rank(a) >= rank(b) {
                up.push(format!("{} → {}", name(from), name(to)));
            }
        }
    }
    assert!(
        up.is_empty(),
        "imports that do not go down a layer: {up:#?}"
    );
    // No circle among the files below each module's root.
    let mut found = Vec::new();
    for root in src.keys().filter(|m| m.len() == 1) {
        let files: BTreeSet<Module> = src
            .keys()
            .filter(|m| m.len() >= 2 && m[0] == root[0])
            .cloned()
            .collect();
        for c in circles(&g, &files) {
            found.push(c.iter().map(name).collect::<Vec<_>>().join(" ↔ "));
        }
    }
    assert!(found.is_empty(), "import circles: {found:#?}");
}

#[test]
fn the_import_scanner_sees_paths_groups_and_reexports() {
    // Positive control: a circle and an upward import written in the forms the source
    // uses are found.
    let mut src = BTreeMap::new();
    src.insert(vec!["low".to_string()], "pub use a::Thing;\n".to_string());
    src.insert(
        vec!["low".to_string(), "a".to_string()],
        "use super::b::{X, y::Z};\n".to_string(),
    );
    src.insert(
        vec!["low".to_string(), "b".to_string()],
        "fn f() -> crate::low::Thing { todo!() }\nuse crate::high::H;\n".to_string(),
    );
    src.insert(vec!["high".to_string()], String::new());
    let g = imports(&src);
    let m = |s: &str| s.split("::").map(String::from).collect::<Module>();
    assert!(g[&m("low::a")].contains(&m("low::b")), "{g:?}");
    assert!(
        g[&m("low::b")].contains(&m("low::a")),
        "through the re-export: {g:?}"
    );
    assert!(g[&m("low::b")].contains(&m("high")), "{g:?}");
    let files: BTreeSet<Module> = [m("low::a"), m("low::b")].into();
    assert_eq!(circles(&g, &files).len(), 1);
    assert_eq!(
        paths("x crate::a::{b, c::{d, e}} super::f"),
        vec![
            vec!["crate", "a", "b"],
            vec!["crate", "a", "c", "d"],
            vec!["crate", "a", "c", "e"],
            vec!["super", "f"],
        ]
    );
    assert_eq!(strip("a // crate::x\n#[cfg(test)]\nuse crate::y;"), "a \n");
}

#[test]
fn no_library_file_is_over_800_lines_before_its_tests() {
    // Split by concern before a file grows past this (docs/architecture.md).
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let files = rust_files(&src);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            let n = text
                .lines()
                .take_while(|l| !l.trim_start().starts_with("#[cfg(test)]"))
                .count();
            (n > 800).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over 800 lines before their tests: {long:?}"
    );
}
