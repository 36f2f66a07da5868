//! `impmap replay` with six-axis logs (`t,Fx,Fy,Fz,Mx,My,Mz`): extra columns are ignored, so
//! such a log replays to exactly the commands of its `t,Fx,Fy` columns alone; `--columns`
//! names the columns read as time, x and y force (any order, any case), so a log with other
//! names or another axis replays too; a named column that is missing fails on line 1 naming
//! it, and a malformed `--columns` is a usage error. Nothing is written on failure.

use crate::common;
use common::*;
use std::path::Path;

const EXAMPLE: &str = include_str!("../../../../scenarios/example-push.csv");

/// The example log's rows as `(t, Fx, Fy)` (comments dropped).
fn rows() -> Vec<[String; 3]> {
    EXAMPLE
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            [c[0].into(), c[1].into(), c[2].into()]
        })
        .collect()
}

fn run(dir: &Path, name: &str, log: &str, extra: &[&str]) -> std::process::Output {
    let file = dir.join(format!("{name}.csv"));
    std::fs::write(&file, log).unwrap();
    let out = dir.join(name);
    let mut args = vec![
        "replay",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    impmap(dir, &args)
}

fn commands(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name).join("commands.csv")).unwrap()
}

#[test]
fn a_six_axis_log_replays_like_its_planar_columns() {
    let dir = tempfile::tempdir().unwrap();
    let planar = run(dir.path(), "planar", EXAMPLE, &[]);
    assert!(planar.status.success(), "{}", stderr(&planar));
    // The same forces with Fz, Mx, My, Mz beside them (nonzero, so reading them would show).
    let mut six = String::from("t,Fx,Fy,Fz,Mx,My,Mz\n");
    for (k, [t, fx, fy]) in rows().iter().enumerate() {
        six.push_str(&format!(
            "{t},{fx},{fy},{},0.5,-0.25,{}\n",
            3.0 + k as f64 * 1e-3,
            k % 7
        ));
    }
    let o = run(dir.path(), "six", &six, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(commands(dir.path(), "six"), commands(dir.path(), "planar"));
    // Renamed and reordered columns, mapped by name.
    let mut other = String::from("MZ,force_y,time,force_x\n");
    for [t, fx, fy] in rows() {
        other.push_str(&format!("9,{fy},{t},{fx}\n"));
    }
    let o = run(
        dir.path(),
        "other",
        &other,
        &["--columns", "TIME,force_x,force_y"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(commands(dir.path(), "other"), commands(dir.path(), "planar"));
    // Another axis as the planar y: Fz here carries the example's Fy.
    let mut swapped = String::from("t,Fx,Fy,Fz,Mx,My,Mz\n");
    for [t, fx, fy] in rows() {
        swapped.push_str(&format!("{t},{fx},0,{fy},0,0,0\n"));
    }
    let o = run(dir.path(), "swapped", &swapped, &["--columns", "t,Fx,Fz"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(commands(dir.path(), "swapped"), commands(dir.path(), "planar"));
}

#[test]
fn a_missing_column_or_a_bad_mapping_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), "nofy", "t,Fx,Fz\n0,0,0\n1,1,1\n", &[]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("nofy.csv:1:") && e.contains("has no column `Fy`"),
        "{e}"
    );
    assert!(!dir.path().join("nofy").exists());
    let o = run(dir.path(), "twice", "t,Fx,fx,Fy\n0,0,0,0\n1,1,1,1\n", &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("has more than one column `Fx`"),
        "{}",
        stderr(&o)
    );
    let o = run(dir.path(), "bad", EXAMPLE, &["--columns", "t,Fx"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("expected three column names"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("bad").exists());
    // A six-axis row with a field missing names its line and the header's width.
    let o = run(
        dir.path(),
        "short",
        "t,Fx,Fy,Fz,Mx,My,Mz\n0,0,0,0,0,0,0\n1,1,1,1,1,1\n",
        &[],
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("short.csv:3:") && e.contains("row has 6 fields; expected 7"),
        "{e}"
    );
}
