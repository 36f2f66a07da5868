//! The layout's rule, checked on the sources: no two top-level modules of the core or of the
//! app import each other, directly or around a circle, and the core's foundations (robots,
//! integrators, forces, gains, mappings, errors) import none of the layers built on them
//! (laws, simulation, plant, controller). A module's imports are the `crate::<module>` paths in
//! its files, comments left out; a test-only module counts like any other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("source folder") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level module a source file belongs to (`robot` for `robot/chain.rs`), `None` for the
/// crate root.
fn module_of(root: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(root).expect("under the root");
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (!matches!(name.as_str(), "lib" | "main")).then_some(name)
}

/// The `crate::<name>` paths of `text`, line comments removed.
fn imports(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let tail = &rest[i + "crate::".len()..];
            let name: String = tail
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.insert(name);
            }
            rest = tail;
        }
    }
    out
}

fn graph(root: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(root, &mut files);
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let Some(m) = module_of(root, f) else { continue };
        let text = std::fs::read_to_string(f).expect("source file");
        let deps = g.entry(m.clone()).or_default();
        deps.extend(imports(&text).into_iter().filter(|d| *d != m));
    }
    // Only edges between modules of this crate.
    let names: BTreeSet<String> = g.keys().cloned().collect();
    for deps in g.values_mut() {
        deps.retain(|d| names.contains(d));
    }
    g
}

/// A circle through `start`, as the list of its modules, if there is one.
fn circle_through(g: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    let mut stack = vec![(start.to_string(), vec![start.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((at, path)) = stack.pop() {
        for d in &g[&at] {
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

fn assert_no_circle(krate: &str) {
    let g = graph(&crate_src(krate));
    assert!(g.len() > 5, "{krate}: found only {:?}", g.keys());
    let circles: Vec<String> = g
        .keys()
        .filter_map(|m| circle_through(&g, m))
        .map(|c| c.join(" → "))
        .collect();
    assert!(circles.is_empty(), "{krate} has import circles: {circles:#?}");
}

#[test]
fn the_core_has_no_import_circle() {
    assert_no_circle("impmap");
}

#[test]
fn the_app_has_no_import_circle() {
    assert_no_circle("impmap-app");
}

#[test]
fn the_core_s_foundations_import_no_layer_built_on_them() {
    let g = graph(&crate_src("impmap"));
    let upper = ["law", "sim", "plant", "control"];
    for low in [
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
}

#[test]
fn the_scanner_sees_imports_and_circles() {
    // The checks above pass only if the scanner can see what they look for.
    let text = "use crate::robot::Chain; // crate::sim in a comment\nlet x = crate::law::f();";
    let found = imports(text);
    assert_eq!(found, ["law", "robot"].iter().map(|s| s.to_string()).collect());
    let mut g = BTreeMap::new();
    g.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    g.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    g.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    assert_eq!(circle_through(&g, "a").map(|c| c.len()), Some(4));
    g.get_mut("c").unwrap().clear();
    assert_eq!(circle_through(&g, "a"), None);
}
