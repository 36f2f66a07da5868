//! The layout's rule, checked on the sources of every crate of the workspace:
//!
//! - no two modules that are children of one parent import each other, directly or around a
//!   circle: the crate's top-level modules, and the files of each folder module
//!   (`robot/chain.rs` and `robot/dynamics.rs`, say);
//! - the core's foundations (linear algebra, robots, integrators, forces, gains, mappings,
//!   errors) import none of the layers built on them (laws, simulation, plant, controller);
//! - the crate's errors import none of the crate's science.
//!
//! A module's imports are the paths its files name, comments and strings left out: `crate::…`,
//! `super::…` and `self::…`, in `use` trees (braces, nesting, `as` and globs) and inline. A
//! path through a re-export (`crate::Vector`, `crate::robot::BodyInertia`) counts as an import of
//! the module that defines the item, as `pub use` at the crate root or in a folder's `mod.rs`
//! says. A test-only module counts like any other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module path inside a crate (`["robot", "chain"]`; empty for the crate root).
type ModPath = Vec<String>;

/// The source files of a crate, each with its module path.
fn modules(src: &Path) -> BTreeMap<ModPath, String> {
    fn walk(dir: &Path, prefix: &[String], out: &mut BTreeMap<ModPath, String>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .expect("source folder")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for path in entries {
            let name = path.file_stem().expect("name").to_string_lossy().into_owned();
            if path.is_dir() {
                let mut p = prefix.to_vec();
                p.push(name);
                walk(&path, &p, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let mut p = prefix.to_vec();
                if !(name == "mod" || (prefix.is_empty() && (name == "lib" || name == "main"))) {
                    p.push(name);
                }
                let text = strip_comments_and_strings(&std::fs::read_to_string(&path).expect("file"));
                out.entry(p).or_default().push_str(&text);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, &[], &mut out);
    out
}

/// The source with comments, string and char literals blanked (their length kept).
fn strip_comments_and_strings(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c == 'r'
            && (next == Some('"') || next == Some('#'))
            && !ident_char(b.get(i.wrapping_sub(1)))
        {
            // Raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            'raw: while j < b.len() {
                if b[j] == '"' {
                    let mut k = 0;
                    while k < hashes && b.get(j + 1 + k) == Some(&'#') {
                        k += 1;
                    }
                    if k == hashes {
                        j += 1 + hashes;
                        break 'raw;
                    }
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != '"' {
                if b[j] == '\\' {
                    j += 1;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j + 1;
        } else if c == '\'' {
            // A char literal ('a', '\n', '\u{1F600}') or a lifetime ('a): a literal closes
            // within a few characters.
            let close = (i + 2..(i + 12).min(b.len()))
                .find(|&j| b[j] == '\'' && (b[j - 1] != '\\' || b[j - 2] == '\\'));
            match close {
                Some(j) if j == i + 2 || b[i + 1] == '\\' => {
                    out.push_str("' '");
                    i = j + 1;
                }
                _ => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_char(c: Option<&char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || *c == '_')
}

/// One path a file names, as written: its first segment (`crate`, `super`, `self`) and the rest.
fn paths_named(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if ident_char(chars.get(i.wrapping_sub(1))) || !chars[i].is_alphabetic() {
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && ident_char(Some(&chars[i])) {
            i += 1;
        }
        let word: String = chars[start..i].iter().collect();
        if word == "use" {
            // A use tree, up to its `;`.
            let end = (i..chars.len()).find(|&j| chars[j] == ';').unwrap_or(chars.len());
            let tree: String = chars[i..end].iter().collect();
            expand_use_tree(tree.trim(), &mut Vec::new(), &mut out);
            i = end;
        } else if matches!(word.as_str(), "crate" | "super" | "self") && chars.get(i) == Some(&':') {
            // An inline path: segments joined by `::`, up to anything else (a brace group
            // inline is not Rust outside `use`).
            let mut segs = vec![word];
            while chars.get(i) == Some(&':') && chars.get(i + 1) == Some(&':') {
                i += 2;
                let s = i;
                while i < chars.len() && ident_char(Some(&chars[i])) {
                    i += 1;
                }
                if s == i {
                    break;
                }
                segs.push(chars[s..i].iter().collect());
            }
            out.push(segs);
        }
    }
    out
}

/// The paths of a `use` tree (`crate::{a::B, c::{self, D as E}}`), each from the tree's root.
fn expand_use_tree(tree: &str, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let tree = tree.trim().trim_start_matches("::");
    if tree.is_empty() {
        return;
    }
    if let Some(inner) = tree.strip_prefix('{').and_then(|t| t.strip_suffix('}')) {
        for part in split_top_level(inner) {
            expand_use_tree(part, &mut prefix.clone(), out);
        }
        return;
    }
    match tree.find("::") {
        Some(k) if !tree[..k].contains('{') => {
            prefix.push(tree[..k].trim().to_string());
            expand_use_tree(&tree[k + 2..], prefix, out);
        }
        _ => {
            let leaf = tree.split(" as ").next().unwrap_or("").trim();
            let mut p = prefix.clone();
            if leaf != "self" && leaf != "*" && !leaf.is_empty() {
                p.push(leaf.to_string());
            }
            out.push(p);
        }
    }
}

fn split_top_level(s: &str) -> Vec<&str> {
    let (mut depth, mut start, mut parts) = (0i32, 0, Vec::new());
    for (i, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
}

/// The re-exports of a module's own file: item name → the path it re-exports (`pub use`,
/// `pub(crate) use`), relative to the module.
fn reexports(text: &str) -> BTreeMap<String, Vec<String>> {
    let mut out = BTreeMap::new();
    for stmt in text.split(';') {
        let s = stmt.trim();
        let Some(pos) = s.find("use ") else { continue };
        let before = s[..pos].trim_end();
        if !(before.ends_with("pub") || before.ends_with(')')) || !before.contains("pub") {
            continue;
        }
        let mut paths = Vec::new();
        expand_use_tree(&s[pos + 4..], &mut Vec::new(), &mut paths);
        for p in paths {
            if let Some(last) = p.last() {
                out.insert(last.clone(), p.clone());
            }
        }
    }
    out
}

/// The module a path names, resolved from the file of module `here`: the longest prefix that
/// is a module, followed through the re-exports of the module it stops in.
fn resolve(
    mods: &BTreeMap<ModPath, String>,
    exports: &BTreeMap<ModPath, BTreeMap<String, Vec<String>>>,
    here: &ModPath,
    path: &[String],
    depth: usize,
) -> Option<ModPath> {
    let (mut at, rest): (ModPath, &[String]) = match path.first().map(String::as_str) {
        Some("crate") => (Vec::new(), &path[1..]),
        Some("super") => {
            let mut at = here.clone();
            let mut rest = path;
            while rest.first().map(String::as_str) == Some("super") {
                at.pop();
                rest = &rest[1..];
            }
            (at, rest)
        }
        Some("self") => (here.clone(), &path[1..]),
        _ => {
            // A path relative to the module (`chain::Chain` in `robot/mod.rs`): only a child
            // module counts.
            let mut at = here.clone();
            at.push(path.first()?.clone());
            if !mods.contains_key(&at) {
                return None;
            }
            (here.clone(), path)
        }
    };
    for (k, seg) in rest.iter().enumerate() {
        let mut next = at.clone();
        next.push(seg.clone());
        if mods.contains_key(&next) {
            at = next;
            continue;
        }
        // `seg` is an item of `at`: defined there, or re-exported from elsewhere.
        if depth < 8 {
            if let Some(target) = exports.get(&at).and_then(|e| e.get(seg)) {
                let mut full = target.clone();
                full.extend(rest[k + 1..].iter().cloned());
                if let Some(m) = resolve(mods, exports, &at, &full, depth + 1) {
                    return Some(m);
                }
            }
        }
        return Some(at);
    }
    Some(at)
}

/// For every parent module, the import graph among its children: an edge `a → b` when a file of
/// the subtree `a` names an item of the subtree `b`.
fn graphs(src: &Path) -> BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> {
    let mods = modules(src);
    let exports: BTreeMap<ModPath, BTreeMap<String, Vec<String>>> =
        mods.iter().map(|(m, t)| (m.clone(), reexports(t))).collect();
    let mut out: BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (m, _) in mods.iter().filter(|(m, _)| !m.is_empty()) {
        let (parent, name) = (m[..m.len() - 1].to_vec(), m[m.len() - 1].clone());
        out.entry(parent).or_default().entry(name).or_default();
    }
    for (here, text) in &mods {
        for path in paths_named(text) {
            let Some(target) = resolve(&mods, &exports, here, &path, 0) else {
                continue;
            };
            let common = here.iter().zip(&target).take_while(|(a, b)| a == b).count();
            if common < here.len() && common < target.len() {
                let parent = here[..common].to_vec();
                out.entry(parent)
                    .or_default()
                    .entry(here[common].clone())
                    .or_default()
                    .insert(target[common].clone());
            }
        }
    }
    out
}

/// A circle through `start`, as the list of its modules, if there is one.
fn circle_through(g: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    let mut stack = vec![(start.to_string(), vec![start.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((at, path)) = stack.pop() {
        for d in g.get(&at).into_iter().flatten() {
            if d == start {
                let mut p = path.clone();
                p.push(start.to_string());
                return Some(p);
            }
            if seen.insert(d.clone()) {
                let mut p = path.clone();
                p.push(d.clone());
                stack.push((d.clone(), p));
            }
        }
    }
    None
}

fn crate_src(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(name)
        .join("src")
}

const CRATES: [&str; 5] = ["impmap", "impmap-sim", "impmap-app", "impmap-py", "impmap-wasm"];

fn circles(krate: &str) -> Vec<String> {
    let mut found = Vec::new();
    for (parent, g) in graphs(&crate_src(krate)) {
        for m in g.keys() {
            if let Some(c) = circle_through(&g, m) {
                let at = if parent.is_empty() {
                    "crate".to_string()
                } else {
                    parent.join("::")
                };
                found.push(format!("{at}: {}", c.join(" → ")));
            }
        }
    }
    found
}

#[test]
fn no_crate_has_an_import_circle() {
    let all: Vec<String> = CRATES
        .iter()
        .flat_map(|k| circles(k).into_iter().map(move |c| format!("{k}: {c}")))
        .collect();
    assert!(all.is_empty(), "import circles: {all:#?}");
}

#[test]
fn the_scan_finds_every_crate_s_modules() {
    // The check above is only as good as what the scan sees: each crate's known modules.
    let expect: [(&str, &[&str]); 5] = [
        ("impmap", &["robot", "law", "sim", "control", "error", "linalg"]),
        ("impmap-sim", &["chain", "planar", "operator", "plant"]),
        ("impmap-app", &["simulate", "experiment", "sweep", "io", "render"]),
        ("impmap-py", &["robot", "mapping", "controller"]),
        ("impmap-wasm", &["run", "state", "closed_loop"]),
    ];
    for (krate, names) in expect {
        let g = graphs(&crate_src(krate));
        let top = g.get(&Vec::new()).expect("top level");
        for n in names {
            assert!(
                top.contains_key(*n),
                "{krate}: no module `{n}` in {:?}",
                top.keys()
            );
        }
    }
    let robot = &graphs(&crate_src("impmap"))[&vec!["robot".to_string()]];
    assert!(
        robot["dynamics"].contains("chain"),
        "robot/dynamics.rs imports robot/chain.rs"
    );
}

#[test]
fn the_core_s_foundations_import_no_layer_built_on_them() {
    let g = &graphs(&crate_src("impmap"))[&Vec::new()];
    let upper = ["law", "sim", "plant", "control"];
    for low in [
        "linalg",
        "robot",
        "integrate",
        "force",
        "gains",
        "mapping",
        "error",
        "simd",
        "small",
    ] {
        let deps = g.get(low).unwrap_or_else(|| panic!("no module `{low}`"));
        let bad: Vec<&String> = deps.iter().filter(|d| upper.contains(&d.as_str())).collect();
        assert!(bad.is_empty(), "`{low}` imports {bad:?}");
    }
    // The errors sit below everything that returns them.
    let bad: Vec<&String> = g["error"].iter().filter(|d| *d != "linalg").collect();
    assert!(bad.is_empty(), "`error` imports {bad:?}");
    assert!(g["linalg"].is_empty(), "`linalg` imports {:?}", g["linalg"]);
}

#[test]
fn the_scanner_sees_imports_re_exports_and_circles() {
    // The checks above pass only if the scanner can see what they look for.
    let text = strip_comments_and_strings(
        "use crate::{robot::Chain, Vector as V}; // crate::sim in a comment\n\
         let x = crate::law::f(\"crate::plant\");\nuse super::{dynamics::{self, G}, *};",
    );
    let found = paths_named(&text);
    let want: Vec<Vec<String>> = [
        &["crate", "robot", "Chain"][..],
        &["crate", "Vector"],
        &["crate", "law", "f"],
        &["super", "dynamics"],
        &["super", "dynamics", "G"],
        &["super"],
    ]
    .iter()
    .map(|p| p.iter().map(|s| s.to_string()).collect())
    .collect();
    assert_eq!(found, want);
    // A re-export at the root resolves to the module defining the item.
    let mut mods = BTreeMap::new();
    mods.insert(vec![], "pub use linalg::{Matrix, Vector};".to_string());
    mods.insert(vec!["linalg".to_string()], String::new());
    mods.insert(vec!["robot".to_string()], String::new());
    let exports = mods.iter().map(|(m, t)| (m.clone(), reexports(t))).collect();
    let path = ["crate", "Vector"].map(String::from);
    assert_eq!(
        resolve(&mods, &exports, &vec!["robot".to_string()], &path, 0),
        Some(vec!["linalg".to_string()])
    );
    let mut g = BTreeMap::new();
    g.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    g.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    g.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    assert_eq!(circle_through(&g, "a").map(|c| c.len()), Some(4));
    g.get_mut("c").unwrap().clear();
    assert_eq!(circle_through(&g, "a"), None);
}
