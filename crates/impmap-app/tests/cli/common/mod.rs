//! Helpers shared by the CLI tests: running the built binary and editing the canonical scenario.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// The canonical scenario's text, as shipped.
pub const CANONICAL: &str = include_str!("../../../../../scenarios/paper-simulation.toml");

/// Runs `impmap` with `args` in `cwd`.
pub fn impmap(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_impmap"))
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("the impmap binary runs")
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The canonical text with the first line that starts with `from` (after indentation)
/// replaced by `to` (which may span several lines, or be empty to delete it).
pub fn replace_line(text: &str, from: &str, to: &str) -> String {
    let mut done = false;
    let mut out = String::new();
    for l in text.lines() {
        if !done && l.trim_start().starts_with(from) {
            done = true;
            if !to.is_empty() {
                out.push_str(to);
                out.push('\n');
            }
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    assert!(done, "no line starts with {from:?}");
    out
}

/// A scenario `text` without its last `[[force.segments]]` table (the canonical scenario's
/// second pulse, 10–15 s), for runs cut short before it: a pulse wholly outside the run is an
/// error.
pub fn first_pulse_only(text: &str) -> String {
    let second = text.rfind("\n[[force.segments]]").expect("a segment table") + 1;
    let next = second + 1 + text[second + 1..].find("\n[").expect("a table after it");
    let out = format!("{}{}", &text[..second], &text[next + 1..]);
    let headers = out
        .lines()
        .filter(|l| l.starts_with("[[force.segments]]"))
        .count();
    assert_eq!(headers, 1, "expected one segment left");
    out
}

/// 1-based number of the first line equal to `line` (trimmed).
pub fn line_of(text: &str, line: &str) -> usize {
    text.lines()
        .position(|l| l.trim() == line.trim())
        .unwrap_or_else(|| panic!("no line {line:?}"))
        + 1
}

/// Reads `summary.json` in `dir`.
pub fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json exists");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// Writes `text` as `file` in a fresh folder, runs `impmap` with `args` there and asserts that
/// it fails with `error: <file>:<line>: <says>` on stderr, `<line>` being the 1-based number
/// of the line of `text` equal to `at`.
pub fn fails_at(file: &str, text: &str, args: &[&str], at: &str, says: &str) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(file), text).unwrap();
    let o = impmap(dir.path(), args);
    assert!(!o.status.success(), "{args:?}: accepted");
    let want = format!("error: {file}:{}: {says}", line_of(text, at));
    assert!(stderr(&o).contains(&want), "expected {want:?} in {}", stderr(&o));
}

/// Sorted names of the entries of `dir`.
pub fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Asserts that no `.impmap-staging-*` folder is left in `dir`.
pub fn no_staging_left(dir: &Path) {
    let left: Vec<String> = listing(dir)
        .into_iter()
        .filter(|n| n.starts_with(".impmap-staging-"))
        .collect();
    assert!(left.is_empty(), "staging left in {}: {left:?}", dir.display());
}

/// The shipped experiment file.
pub const EXPERIMENT: &str = include_str!("../../../../../scenarios/paper-experiment.toml");

/// Runs `impmap experiment` on the shipped file with the line starting with `from` replaced by
/// `to`; asserts failure, an error at `key` on the last line of `to` (the line the edit
/// produced) with `reason` in the text, and an untouched output folder.
pub fn rejects(from: &str, to: &str, key: &str, reason: &str) {
    let toml = replace_line(EXPERIMENT, from, to);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, &toml).unwrap();
    let out = dir.path().join("out");
    let o = impmap(
        dir.path(),
        &[
            "experiment",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(!o.status.success(), "{key}: accepted");
    let err = stderr(&o);
    let line = line_of(&toml, to.lines().last().unwrap_or(to));
    let want = format!("bad.toml:{line}: `{key}`:");
    assert!(err.contains(&want), "{key}: expected {want:?} in {err:?}");
    assert!(err.contains(reason), "{key}: expected {reason:?} in {err:?}");
    assert!(!out.exists(), "{key}: nothing may be written");
}

/// Checks the failures in `summary.json` `s` against the time `left` [s] the reference left
/// the workspace: a model that stopped at or after it names the reference as the cause, one
/// that stopped before keeps its own reason. Returns how many models stopped.
pub fn failures_blame_the_reference_after(s: &serde_json::Value, left: f64) -> usize {
    let mut failed = 0;
    for m in ["SMM", "CCT", "LDMM"] {
        let f = &s["models"][m]["failure"];
        if f.is_null() {
            continue;
        }
        failed += 1;
        let blames = f["reason"]
            .as_str()
            .unwrap()
            .contains("left the robot's reachable workspace");
        assert_eq!(blames, f["time"].as_f64().unwrap() >= left - 1e-9, "{m}: {f}");
    }
    failed
}
