//! `impmap sweep` on a URDF arm's pose task: a cell equals `impmap simulate` of the same pose
//! and load, the outputs do not depend on the thread count, shards merge into the unsharded
//! output, a stopped sweep resumes into it, unreachable tip targets are reported (not fatal),
//! and bad `[sweep]` keys are refused with file, line and key.

use crate::common::{impmap, listing, stderr, summary};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped UR5 sweep's scenario part with the URDF's absolute path, a 0.2 s push over
/// 0.3 s, and the `[sweep]` table `sweep`.
fn ur5_text(sweep: &str) -> String {
    let shipped = std::fs::read_to_string(repo().join("scenarios/sweep-ur5.toml")).unwrap();
    let scenario = shipped.split("\n[sweep]").next().unwrap();
    let urdf = repo().join("robots/ur5/ur5.urdf");
    scenario
        .replace(
            "\"../robots/ur5/ur5.urdf\"",
            &format!("{:?}", urdf.display().to_string()),
        )
        .replace("duration = 1.0", "duration = 0.2")
        .replace("end_time = 2.0", "end_time = 0.3")
        + "\n[sweep]\n"
        + sweep
}

/// A grid with reachable targets only, two loads, two directions and two gain scales.
const GRID: &str = "pose = \"cartesian\"\nx = [0.3, 0.5, 2]\ny = [0.0, 0.2, 2]\nz = [0.3, 0.3, 1]\namplitudes = [20.0, 80.0]\ndirections = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\ngains_scale = [1.0, 2.0]";

/// Runs `impmap sweep` on `text` (written as `sweep.toml` in `dir`) with `args`.
fn run(dir: &Path, text: &str, args: &[&str]) -> std::process::Output {
    std::fs::write(dir.join("sweep.toml"), text).unwrap();
    let mut all = vec!["sweep", "sweep.toml", "-q"];
    all.extend_from_slice(args);
    impmap(dir, &all)
}

/// Every file of `a` equals the file of the same name in `b` (the manifest aside).
fn same_outputs(a: &Path, b: &Path) {
    let names: Vec<String> = listing(a).into_iter().filter(|n| n != "manifest.json").collect();
    let other: Vec<String> = listing(b).into_iter().filter(|n| n != "manifest.json").collect();
    assert_eq!(names, other, "{} vs {}", a.display(), b.display());
    for n in &names {
        let same = std::fs::read(a.join(n)).unwrap() == std::fs::read(b.join(n)).unwrap();
        assert!(same, "{n} differs between {} and {}", a.display(), b.display());
    }
}

fn table(dir: &Path) -> (Vec<String>, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    let h = r.headers().unwrap().iter().map(str::to_string).collect();
    (h, r.records().map(Result::unwrap).collect())
}

/// `a` (read from `summary.json`) equals `b` (read from `sweep.csv`) to one unit in the last
/// place: the JSON reader's default float parsing may round the last bit; the in-crate test
/// of the sweep's cells asserts bit equality with the single-scenario run.
fn same(a: Option<f64>, b: f64, what: &str) {
    let a = a.unwrap_or_else(|| panic!("{what}: missing"));
    assert!(
        (a - b).abs() <= f64::EPSILON * b.abs(),
        "{what}: simulate {a} vs sweep {b}"
    );
}

fn col(h: &[String], name: &str) -> usize {
    h.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn a_urdf_cell_equals_simulate_of_its_pose() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &ur5_text(GRID), &["--out", "out"]);
    assert!(
        o.status.code().is_some_and(|c| c != 1 && c != 2),
        "{}",
        stderr(&o)
    );
    let (h, rows) = table(&dir.path().join("out"));
    assert_eq!(rows.len(), 4 * 2 * 2 * 2);
    // Cells at two poses, both loads and directions, and a scaled gain.
    for k in [0usize, 5, 11, 14] {
        let row = &rows[k];
        let v = |c: &str| row.get(col(&h, c)).unwrap().to_string();
        let f = |c: &str| v(c).parse::<f64>().unwrap();
        let joints: Vec<String> = (1..=6).map(|i| v(&format!("q{i}"))).collect();
        let a = f("amplitude");
        let force = [f("dir_x") * a, f("dir_y") * a, f("dir_z") * a];
        let s = f("gains_scale");
        // The cell's scenario: the sweep's, with θ₀ in radians as written, the cell's force and
        // the scaled gains (K·s, D·√s) written out.
        let scn = ur5_text("")
            .split("\n[sweep]")
            .next()
            .unwrap()
            .replace("unit = \"deg\"", "unit = \"rad\"")
            .replace(
                "joints = [0.0, -100.0, 100.0, -90.0, -90.0, 0.0]",
                &format!("joints = [{}]", joints.join(", ")),
            )
            .replace("force = [0.0, 40.0, 0.0]", &format!("force = {force:?}"))
            .replace(
                "damping = [150.0, 150.0, 150.0, 3.0, 3.0, 3.0]",
                &format!(
                    "damping = {:?}",
                    [150.0, 150.0, 150.0, 3.0, 3.0, 3.0].map(|d: f64| d * s.sqrt())
                ),
            )
            .replace(
                "stiffness = [400.0, 400.0, 400.0, 15.0, 15.0, 15.0]",
                &format!(
                    "stiffness = {:?}",
                    [400.0, 400.0, 400.0, 15.0, 15.0, 15.0].map(|k: f64| k * s)
                ),
            );
        std::fs::write(dir.path().join("cell.toml"), &scn).unwrap();
        let o = impmap(dir.path(), &["simulate", "cell.toml", "--out", "sim", "-q"]);
        assert!(
            o.status.code().is_some_and(|c| c != 1 && c != 2),
            "{}",
            stderr(&o)
        );
        let sm = summary(&dir.path().join("sim"));
        same(
            sm["cic"]["peak_displacement"].as_f64(),
            f("cic_peak_displacement"),
            &format!("cell {k}"),
        );
        same(
            sm["cic"]["peak_rotation"].as_f64(),
            f("cic_peak_rotation"),
            &format!("cell {k}"),
        );
        for m in ["smm", "cct", "ldmm"] {
            let ms = &sm["models"][m.to_uppercase()];
            let at = |c: &str| f(&format!("{m}_{c}"));
            same(
                ms["max_error_norm"].as_f64(),
                at("max_error"),
                &format!("cell {k} {m} max_error"),
            );
            same(
                ms["max_rotation_error"].as_f64(),
                at("max_rotation_error"),
                &format!("cell {k} {m} max_rotation_error"),
            );
            same(
                ms["final_error_norm"].as_f64(),
                at("final_error"),
                &format!("cell {k} {m} final_error"),
            );
            same(
                ms["final_rotation_error"].as_f64(),
                at("final_rotation_error"),
                &format!("cell {k} {m} final_rotation_error"),
            );
            same(
                ms["min_singularity_measure"].as_f64(),
                at("min_singularity"),
                &format!("cell {k} {m} min_singularity"),
            );
            assert_eq!(
                ms["failure"]["time"].as_f64(),
                v(&format!("{m}_failure_time")).parse::<f64>().ok(),
                "cell {k} {m}"
            );
        }
        std::fs::remove_dir_all(dir.path().join("sim")).unwrap();
    }
}

#[test]
fn urdf_outputs_do_not_depend_on_threads_or_shards() {
    let dir = tempfile::tempdir().unwrap();
    let text = ur5_text(GRID);
    for (out, threads) in [("one", "1"), ("two", "2")] {
        let o = run(dir.path(), &text, &["--out", out, "--threads", threads]);
        assert!(
            o.status.code().is_some_and(|c| c != 1 && c != 2),
            "{}",
            stderr(&o)
        );
    }
    same_outputs(&dir.path().join("one"), &dir.path().join("two"));
    assert!(listing(&dir.path().join("one"))
        .iter()
        .any(|n| n == "heatmap_smm_z0.svg"));
    for i in 0..3 {
        let shard = format!("{i}/3");
        let out = format!("s{i}");
        let o = run(dir.path(), &text, &["--out", &out, "--shard", &shard]);
        assert!(
            o.status.code().is_some_and(|c| c != 1 && c != 2),
            "{}",
            stderr(&o)
        );
    }
    let o = impmap(
        dir.path(),
        &["sweep", "merge", "s2", "s0", "s1", "--out", "merged"],
    );
    assert!(o.status.success() || o.status.code() == Some(3), "{}", stderr(&o));
    same_outputs(&dir.path().join("one"), &dir.path().join("merged"));
}

#[test]
fn unreachable_targets_are_reported_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    // x = 1.8 m is beyond the UR5's reach (under 1 m); x = 0.3 m is reachable.
    let grid =
        "pose = \"cartesian\"\nx = [0.3, 1.8, 2]\ny = [0.0, 0.2, 2]\nz = [0.3, 0.3, 1]\namplitudes = [20.0]";
    let o = run(dir.path(), &ur5_text(grid), &["--out", "out"]);
    assert!(
        o.status.code().is_some_and(|c| c != 1 && c != 2),
        "{}",
        stderr(&o)
    );
    let out = dir.path().join("out");
    let s = summary(&out);
    assert_eq!(s["cells"]["runnable"], 2);
    assert_eq!(s["cells"]["skipped_unreachable"], 2);
    let u = s["unreachable"].as_array().unwrap();
    assert_eq!(u.len(), 2);
    for p in u {
        assert_eq!(p["target"][0].as_f64(), Some(1.8));
        assert!(p["reason"].as_str().unwrap().contains("did not converge"), "{p}");
    }
    let (h, rows) = table(&out);
    assert!(rows.iter().all(|r| r.get(col(&h, "x")) == Some("0.3")));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("Unreachable tip targets"));
}

#[test]
fn bad_urdf_sweep_keys_are_located() {
    let cases: [(&str, &str, &str, &str); 6] = [
        (
            "pose = \"cartesian\"\nx = [0.3, 0.5, 2]\ny = [0.0, 0.2, 2]",
            "pose = \"cartesian\"",
            "sweep.z",
            "needs x, y and z",
        ),
        (
            "directions = [[0.0, 0.0, 0.0]]",
            "directions = [[0.0, 0.0, 0.0]]",
            "sweep.directions",
            "non-zero",
        ),
        (
            "directions = [[1.0, 0.0]]",
            "directions = [[1.0, 0.0]]",
            "sweep.directions",
            "3-D",
        ),
        (
            "pose = \"joints\"",
            "pose = \"joints\"",
            "sweep.pose",
            "unknown pose grid",
        ),
        (
            "elbow = \"positive\"",
            "elbow = \"positive\"",
            "sweep.elbow",
            "unknown field",
        ),
        (
            "steps = [1e-3, -1.0]",
            "steps = [1e-3, -1.0]",
            "sweep.steps",
            "each > 0",
        ),
    ];
    for (table, at, key, says) in cases {
        let text = ur5_text(table);
        crate::common::fails_at(
            "sweep.toml",
            &text,
            &["sweep", "sweep.toml", "--out", "o"],
            at,
            &format!("`{key}`:"),
        );
        let dir = tempfile::tempdir().unwrap();
        let o = run(dir.path(), &text, &["--out", "o"]);
        assert!(stderr(&o).contains(says), "{key}: {}", stderr(&o));
        assert!(!dir.path().join("o").exists(), "{key}: nothing may be written");
    }
    // A task other than the pose task is refused at [task].
    let text = ur5_text("amplitudes = [1.0]").replace("kind = \"pose\"", "kind = \"position\"").replace(
        "mass = [10.0, 10.0, 10.0, 0.2, 0.2, 0.2]\ndamping = [150.0, 150.0, 150.0, 3.0, 3.0, 3.0]\nstiffness = [400.0, 400.0, 400.0, 15.0, 15.0, 15.0]",
        "mass = [10.0, 10.0, 10.0]\ndamping = [150.0, 150.0, 150.0]\nstiffness = [400.0, 400.0, 400.0]",
    );
    crate::common::fails_at("sweep.toml", &text, &["sweep", "sweep.toml"], "[task]", "`task`:");
    // The scenario part keeps the URDF reader's errors and lines.
    let text = ur5_text("amplitudes = [1.0]").replace("tip = \"tool0\"", "tip = \"nowhere\"");
    crate::common::fails_at(
        "sweep.toml",
        &text,
        &["sweep", "sweep.toml"],
        "tip = \"nowhere\"",
        "`robot.tip`:",
    );
}

#[test]
fn the_shipped_urdf_sweep_checks() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(
        dir.path(),
        &["check", repo().join("scenarios/sweep-ur5.toml").to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = crate::common::stdout(&o);
    assert!(
        out.contains("tip grid 5×5×2") && out.contains("216 cells to run"),
        "{out}"
    );
}

#[test]
fn a_stopped_urdf_sweep_resumes_into_the_uninterrupted_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = ur5_text(GRID);
    let o = run(dir.path(), &text, &["--out", "whole"]);
    assert!(
        o.status.code().is_some_and(|c| c != 1 && c != 2),
        "{}",
        stderr(&o)
    );
    let o = run(dir.path(), &text, &["--out", "part", "--max-cells", "5"]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let partial = std::fs::read_to_string(dir.path().join("part/sweep.partial.csv")).unwrap();
    assert_eq!(partial.lines().count(), 2 + 5, "preamble, header and five cells");
    let o = run(dir.path(), &text, &["--out", "part", "--resume"]);
    assert!(
        o.status.code().is_some_and(|c| c != 1 && c != 2),
        "{}",
        stderr(&o)
    );
    same_outputs(&dir.path().join("whole"), &dir.path().join("part"));
}
