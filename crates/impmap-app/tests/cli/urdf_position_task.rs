//! Position tasks on URDF arms in `impmap experiment` and `impmap replay`, and
//! `impmap replay --method …,cic`: with the ideal plant LDMM's command follows its own CIC twin
//! (CIC on the position) to ≤ 1e-9 m on the redundant Panda and UR5 (null space), while SMM and
//! CCT leave theirs by far more than that, a bound set by how far the push moved the hand; the
//! outputs have no rotation columns; replaying an experiment's own logged wrench gives back its
//! commands; replaying through LDMM and the controller's CIC mode side by side gives the same
//! commanded pose to the exactness bound, and `commands.csv` has each mode's columns.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo().join("scenarios").join(name)).unwrap()
}

/// The shipped position-task experiment with the ideal plant and a 4 s run.
fn position_ideal() -> String {
    let text = shipped("panda-experiment-position.toml");
    let text = replace_line(&text, "kind = \"dynamic\"", "kind = \"ideal\"");
    replace_line(&text, "end_time = 8.0", "end_time = 4.0")
}

fn num(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number: {x}"))
}

/// Writes `text` as `name` in `dir`, the URDF paths made absolute; returns its path.
fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    let robots = repo().join("robots");
    let text = text.replace("\"../robots/", &format!("\"{}/", robots.display()));
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `experiment` on `text` in `dir` into `dir/out`; returns the summary.
fn experiment(dir: &Path, text: &str, out: &str) -> serde_json::Value {
    write_config(dir, "exp.toml", text);
    let o = impmap(dir, &["experiment", "exp.toml", "--out", out, "-q"]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    summary(&dir.join(out))
}

/// The rows of a CSV file as maps from header to value (empty cells are NaN).
fn table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// The checks of an ideal-plant position-task run: LDMM on its twin, SMM and CCT off theirs by
/// more than 1 % of the push's travel, no rotation anywhere in the outputs.
fn ldmm_follows_its_twin_and_smm_cct_do_not(dir: &Path, s: &serde_json::Value, n: usize) {
    assert_eq!(s["robot"]["task"], "position");
    assert_eq!(s["robot"]["task_dim"], 3);
    assert_eq!(s["robot"]["n_joints"], n);
    assert!(s["nullspace"].is_object(), "a redundant arm runs with null space");
    let p = num(s, &["models", "LDMM", "max_error_norm"]);
    assert!(p <= 1e-9, "LDMM off its twin by {p:e} m");
    let along = num(s, &["models", "LDMM", "max_displacement_along_push"]);
    assert!(along > 0.02, "the push moved the hand {along} m");
    assert_eq!(num(s, &["models", "LDMM", "max_tracking_error"]), 0.0);
    for m in ["SMM", "CCT", "LDMM"] {
        let e = &s["models"][m];
        assert!(e["failure"].is_null(), "{m}: {}", e["failure"]);
        assert_eq!(e["held_cycles"], 0, "{m}");
        for k in [
            "max_rotation_error",
            "final_rotation_error",
            "max_tracking_rotation",
        ] {
            assert!(e.get(k).is_none(), "{m}: a position task has no {k}");
        }
    }
    // The mappings' own errors: far above LDMM's round-off, and a visible part of the travel.
    for m in ["SMM", "CCT"] {
        let e = num(s, &["models", m, "max_error_norm"]);
        assert!(
            e > 0.01 * along && e > 1e4 * p.max(1e-12),
            "{m} should leave its twin: {e:e} m for a travel of {along} m (LDMM {p:e} m)"
        );
    }
    // The CSV: three task coordinates, no rotation; the reference columns are LDMM's twin, and
    // the LDMM arm sits on it at every row.
    let (header, rows) = table(&dir.join("res/timeseries.csv"));
    assert!(
        header.join(",").starts_with("t,Fx,Fy,Fz,cic_x,cic_y,cic_z,"),
        "{header:?}"
    );
    assert!(
        !header
            .iter()
            .any(|h| h.ends_with("_rx") || h.ends_with("_erz") || h == "Mx"),
        "rotation columns in {header:?}"
    );
    let mut worst = 0.0_f64;
    for r in &rows {
        for x in ["x", "y", "z"] {
            let d = r[col(&header, &format!("ldmm_{x}"))] - r[col(&header, &format!("cic_{x}"))];
            worst = worst.max(d.abs());
        }
    }
    assert!(worst <= 1e-9, "LDMM's arm off the twin in the CSV by {worst:e} m");
}

#[test]
fn position_task_on_the_panda_ldmm_follows_its_twin_smm_and_cct_do_not() {
    let dir = tempfile::tempdir().unwrap();
    let s = experiment(dir.path(), &position_ideal(), "res");
    ldmm_follows_its_twin_and_smm_cct_do_not(dir.path(), &s, 7);
    let files = listing(&dir.path().join("res"));
    for f in ["paths.svg", "errors.svg", "report.html", "manifest.json"] {
        assert!(files.contains(&f.to_string()), "{f} missing from {files:?}");
    }
    let report = std::fs::read_to_string(dir.path().join("res/report.html")).unwrap();
    assert!(report.contains("position task") && !report.contains("max rotation [rad]"));
}

#[test]
fn position_task_on_the_ur5_ldmm_follows_its_twin_smm_and_cct_do_not() {
    let text = position_ideal().replace("\"../robots/panda/panda.urdf\"", "\"../robots/ur5/ur5.urdf\"");
    let text = replace_line(
        &text,
        "tip = \"panda_hand_tcp\"",
        "tip = \"tool0\"\nbase = \"base_link\"",
    );
    let text = replace_line(&text, "lock = ", "");
    let text = replace_line(&text, "unit = \"rad\"", "unit = \"deg\"");
    let text = replace_line(
        &text,
        "joints = [",
        "joints = [0.0, -100.0, 100.0, -90.0, -90.0, 0.0]",
    );
    let text = replace_line(
        &text,
        "max_velocity = [",
        "max_velocity = [2.0, 2.0, 2.0, 2.5, 2.5, 2.5]",
    );
    let text = replace_line(
        &text,
        "max_acceleration = [",
        "max_acceleration = [15.0, 15.0, 15.0, 20.0, 20.0, 20.0]",
    );
    let text = replace_line(&text, "viscous_friction = ", "");
    let text = replace_line(&text, "coulomb_friction = ", "");
    let text = replace_line(&text, "armature = ", "");
    let dir = tempfile::tempdir().unwrap();
    let s = experiment(dir.path(), &text, "res");
    ldmm_follows_its_twin_and_smm_cct_do_not(dir.path(), &s, 6);
}

#[test]
fn replaying_a_position_experiments_own_wrench_gives_back_its_commands() {
    // Every control cycle is a row, and LDMM alone runs: the F columns are the processed force
    // that drove each cycle (base axes, at the tip).
    let text = replace_line(&position_ideal(), "end_time = 4.0", "end_time = 2.0");
    let text = replace_line(&text, "output_interval = ", "output_interval = 0.001");
    let text = replace_line(&text, "methods = [", "methods = [\"ldmm\"]");
    let dir = tempfile::tempdir().unwrap();
    let s = experiment(dir.path(), &text, "res");
    assert_eq!(s["samples"], 2001);
    let (header, rows) = table(&dir.path().join("res/timeseries.csv"));
    // Row k + 1 (t = (k + 1) T) holds the force of cycle k: the log starts at row 1, so that
    // the replay's cycle k reads it at its own t = k T. The moments are not part of the task.
    let mut log = String::from("t,Fx,Fy,Fz,Mx,My,Mz\n");
    for r in &rows[1..] {
        let f = |c: &str| r[col(&header, c)];
        log.push_str(&format!(
            "{:?},{:?},{:?},{:?},0.0,0.0,0.0\n",
            f("t"),
            f("Fx"),
            f("Fy"),
            f("Fz")
        ));
    }
    std::fs::write(dir.path().join("wrench.csv"), log).unwrap();
    // The same controller without sensor processing: the logged force goes in as it is.
    write_config(dir.path(), "bare.toml", &without_processing(&text));
    let o = impmap(
        dir.path(),
        &[
            "replay",
            "wrench.csv",
            "--config",
            "bare.toml",
            "--out",
            "rep",
            "-q",
        ],
    );
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let (rh, rr) = table(&dir.path().join("rep/commands.csv"));
    assert_eq!(rr.len(), rows.len() - 2, "one row per replayed cycle");
    assert!(
        rh.join(",").contains(",Fx,Fy,Fz,q1_cmd,") && rh.contains(&"ez_cmd".to_string()),
        "{rh:?}"
    );
    assert!(!rh.iter().any(|h| h == "rx_cmd" || h == "Mx"), "{rh:?}");
    let (mut worst, mut moved) = (0.0_f64, 0.0_f64);
    for (k, r) in rr.iter().enumerate() {
        let e = &rows[k + 1];
        for i in 1..=7 {
            let q = r[col(&rh, &format!("q{i}_cmd"))];
            worst = worst.max((q - e[col(&header, &format!("ldmm_q{i}"))]).abs());
            moved = moved.max((q - rows[0][col(&header, &format!("ldmm_q{i}"))]).abs());
        }
    }
    assert!(moved > 1e-2, "the commands should move: {moved} rad");
    assert!(worst <= 1e-9, "replayed commands differ by {worst:e} rad");
}

/// Experiment `text` without its `[controller.sensor]` table: the reading is used as it is,
/// in base axes at the tip.
fn without_processing(text: &str) -> String {
    let a = text.find("[controller.sensor]").unwrap();
    let b = text.find("[controller.limits]").unwrap();
    format!("{}{}", &text[..a], &text[b..])
}

/// A six-axis log in sensor axes: a growing push along −y with a moment, over 1.5 s at 1 kHz.
fn push_log() -> String {
    let mut s = String::from("t,Fx,Fy,Fz,Mx,My,Mz\n");
    for k in 0..=1500 {
        let t = f64::from(k) * 1e-3;
        s.push_str(&format!(
            "{t:?},{:?},{:?},{:?},{:?},0.02,-0.04\n",
            1.0 + 0.5 * t.sin(),
            -1.1 - 10.0 * t.min(1.0),
            -7.4 + 0.1 * (3.0 * t).cos(),
            0.03 + 0.1 * t
        ));
    }
    s
}

/// Replays [`push_log`] through experiment `config` with `--method ldmm,cic`; LDMM's and
/// CIC's commanded `coords` agree to 1e-9 at every row, and the push moved them.
fn ldmm_and_cic_agree(config: &str, coords: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    write_config(dir.path(), "exp.toml", config);
    std::fs::write(dir.path().join("log.csv"), push_log()).unwrap();
    let o = impmap(
        dir.path(),
        &[
            "replay", "log.csv", "--config", "exp.toml", "--method", "ldmm,cic", "--out", "rep", "-q",
        ],
    );
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("LDMM,CIC") && out.contains("CIC: max |p_cmd"),
        "{out}"
    );
    let (h, rows) = table(&dir.path().join("rep/commands.csv"));
    assert_eq!(rows.len(), 1500);
    for c in [
        "q1_cmd_cic",
        "qdd1_cmd_cic",
        "Fy_cic",
        "status_cic",
        "held_cic",
        "flags_cic",
        "q1_ldmm",
    ] {
        assert!(h.contains(&c.to_string()), "{c} missing from {h:?}");
    }
    for x in coords {
        assert!(h.contains(&format!("{x}_cmd_cic")) && h.contains(&format!("e{x}_cmd_cic")));
    }
    let (mut worst, mut moved) = (0.0_f64, 0.0_f64);
    for r in &rows {
        for x in coords {
            let (l, c) = (
                r[col(&h, &format!("{x}_cmd_ldmm"))],
                r[col(&h, &format!("{x}_cmd_cic"))],
            );
            worst = worst.max((l - c).abs());
            moved = moved.max((c - rows[0][col(&h, &format!("{x}_cmd_cic"))]).abs());
        }
        assert_eq!(r[col(&h, "held_cic")], 0.0);
    }
    assert!(moved > 1e-3, "the push should move the commands: {moved}");
    assert!(worst <= 1e-9, "LDMM and CIC differ by {worst:e}");
    let s = summary(&dir.path().join("rep"));
    assert_eq!(s["method"], "LDMM,CIC");
    for m in ["LDMM", "CIC"] {
        assert!(num(&s, &["models", m, "max_error_norm"]) <= 1e-9, "{m}");
    }
    s
}

#[test]
fn replay_with_ldmm_and_cic_gives_one_commanded_pose() {
    // The whole six-axis processing: both commands share the hand's orientation, at which the
    // mount and the tool's weight are taken, so both see the same wrench.
    let s = ldmm_and_cic_agree(
        &shipped("panda-experiment.toml"),
        &["x", "y", "z", "rx", "ry", "rz"],
    );
    assert!(num(&s, &["models", "CIC", "max_rotation_error"]) <= 1e-9);
}

#[test]
fn replay_with_ldmm_and_cic_gives_one_commanded_position() {
    // A position task leaves the hand's orientation free: LDMM's null space and CIC's
    // minimum-norm inverse kinematics turn it differently, and with a mount and a tool the
    // processed force depends on it. With the force given in base axes both see the same one.
    let s = ldmm_and_cic_agree(
        &without_processing(&shipped("panda-experiment-position.toml")),
        &["x", "y", "z"],
    );
    assert!(s["models"]["CIC"].get("max_rotation_error").is_none());
}

#[test]
fn several_replay_methods_need_a_urdf_experiment_and_each_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("log.csv"), "t,Fx,Fy\n0,0,0\n1,0,-5\n").unwrap();
    let o = impmap(
        dir.path(),
        &["replay", "log.csv", "--method", "ldmm,cic", "--out", "r"],
    );
    assert!(!o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a planar replay runs one mode"),
        "{}",
        stderr(&o)
    );
    write_config(dir.path(), "exp.toml", &shipped("panda-experiment.toml"));
    std::fs::write(dir.path().join("log6.csv"), push_log()).unwrap();
    let o = impmap(
        dir.path(),
        &[
            "replay",
            "log6.csv",
            "--config",
            "exp.toml",
            "--method",
            "cic,ldmm,cic",
            "--out",
            "r",
        ],
    );
    assert!(!o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("`cic` is listed twice"), "{}", stderr(&o));
    assert!(!dir.path().join("r").exists());
}

#[test]
fn a_position_task_that_keeps_no_force_axis_is_refused_at_its_line() {
    let text = replace_line(
        &shipped("panda-experiment-position.toml"),
        "keep_axes = ",
        "keep_axes = [false, false, false, true, true, true]",
    );
    let dir = tempfile::tempdir().unwrap();
    write_config(dir.path(), "exp.toml", &text);
    let line = line_of(&text, "keep_axes = [false, false, false, true, true, true]");
    for args in [
        &["check", "exp.toml"][..],
        &["experiment", "exp.toml", "--out", "res"],
    ] {
        let o = impmap(dir.path(), args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let want = format!("error: exp.toml:{line}: `controller.sensor.keep_axes`: keeps no force axis");
        assert!(
            stderr(&o).contains(&want),
            "{args:?}: expected {want:?} in {}",
            stderr(&o)
        );
        assert!(!dir.path().join("res").exists());
    }
}
