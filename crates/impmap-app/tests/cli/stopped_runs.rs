//! `experiment` and `replay` exit as `simulate` does when runs stop: 4 when the CIC twin (the
//! reference) stopped, so the joint models are not comparable from then on, 3 when only a
//! joint model's run stopped. A stiffness far beyond the solver's stability limit (K_x = 5e9 on
//! the planar arm, 3e9 on the Panda: ode3 with one step per 1 ms cycle is stable up to about
//! 3.1e7 there) sends every method's twin to non-finite values before the run ends; the URDF
//! replay's terminal lines say each mode stopped, when and why.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped planar experiment, 0.5 s long, with `stiffness` as the Cartesian stiffness.
fn planar(dir: &Path, stiffness: &str) -> PathBuf {
    let t = replace_line(EXPERIMENT, "end_time = 20.0", "end_time = 0.5");
    let t = replace_line(
        &t,
        "stiffness = [50.0, 50.0]",
        &format!("stiffness = {stiffness}"),
    );
    let p = dir.join("e.toml");
    std::fs::write(&p, t).unwrap();
    p
}

/// The shipped Panda experiment, 1 s long (the operator pushes from 0.5 s), its URDF path made
/// absolute, with `stiffness`.
fn panda(dir: &Path, stiffness: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/panda-experiment.toml")).unwrap();
    let text = text.replace("\"../robots/", &format!("\"{}/", repo().join("robots").display()));
    let text = replace_line(&text, "end_time = 8.0", "end_time = 1.0");
    let text = replace_line(
        &text,
        "stiffness = [300.0, 300.0, 300.0, 10.0, 10.0, 10.0]",
        &format!("stiffness = {stiffness}"),
    );
    let p = dir.join("panda.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Every run of `summary.json` in `out` stopped before `end` [s], and the twin was what stopped.
fn every_twin_stopped(out: &Path, end: f64) {
    let s = summary(out);
    let models = s["models"].as_object().unwrap();
    assert!(!models.is_empty());
    for (m, v) in models {
        let reason = v["failure"]["reason"]
            .as_str()
            .unwrap_or_else(|| panic!("{m}: no failure: {v}"));
        assert!(reason.contains("the CIC twin stopped"), "{m}: {reason}");
        assert!(v["failure"]["time"].as_f64().unwrap() < end, "{m}: {v}");
    }
}

#[test]
fn a_planar_experiment_whose_twins_stop_exits_4() {
    let dir = tempfile::tempdir().unwrap();
    let f = planar(dir.path(), "[5e9, 5e9]");
    let o = impmap(
        dir.path(),
        &["experiment", f.to_str().unwrap(), "--out", "res", "-q"],
    );
    assert_eq!(o.status.code(), Some(4), "{}{}", stdout(&o), stderr(&o));
    every_twin_stopped(&dir.path().join("res"), 0.5);
    // The same file with the shipped gains runs to the end.
    let f = planar(dir.path(), "[50.0, 50.0]");
    let o = impmap(
        dir.path(),
        &["experiment", f.to_str().unwrap(), "--out", "ok", "-q"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_planar_replay_whose_twin_stops_exits_4() {
    let dir = tempfile::tempdir().unwrap();
    let f = planar(dir.path(), "[5e9, 5e9]");
    std::fs::write(
        dir.path().join("push.csv"),
        std::fs::read_to_string(repo().join("scenarios/example-push.csv")).unwrap(),
    )
    .unwrap();
    let o = impmap(
        dir.path(),
        &[
            "replay",
            "push.csv",
            "--config",
            f.to_str().unwrap(),
            "--out",
            "res",
            "-q",
        ],
    );
    assert_eq!(o.status.code(), Some(4), "{}{}", stdout(&o), stderr(&o));
    every_twin_stopped(&dir.path().join("res"), 0.5);
}

#[test]
fn a_panda_experiment_whose_twins_stop_exits_4() {
    let dir = tempfile::tempdir().unwrap();
    let f = panda(dir.path(), "[3e9, 3e9, 3e9, 10.0, 10.0, 10.0]");
    let o = impmap(
        dir.path(),
        &["experiment", f.to_str().unwrap(), "--out", "res", "-q"],
    );
    assert_eq!(o.status.code(), Some(4), "{}{}", stdout(&o), stderr(&o));
    every_twin_stopped(&dir.path().join("res"), 1.0);
}

#[test]
fn a_panda_replay_whose_twins_stop_exits_4_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let f = panda(dir.path(), "[3e9, 3e9, 3e9, 10.0, 10.0, 10.0]");
    let mut log = String::from("t,Fx,Fy,Fz,Mx,My,Mz\n");
    for k in 0..=200 {
        let t = f64::from(k) * 1e-3;
        let fy = if t >= 0.05 { -20.0 } else { 0.0 };
        log.push_str(&format!("{t},0,{fy},0,0,0,0\n"));
    }
    std::fs::write(dir.path().join("six.csv"), log).unwrap();
    let o = impmap(
        dir.path(),
        &[
            "replay",
            "six.csv",
            "--config",
            f.to_str().unwrap(),
            "--method",
            "smm,ldmm",
            "--out",
            "res",
            "-q",
        ],
    );
    assert_eq!(o.status.code(), Some(4), "{}{}", stdout(&o), stderr(&o));
    every_twin_stopped(&dir.path().join("res"), 0.2);
    let out = stdout(&o);
    for label in ["SMM", "LDMM"] {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("{label}:")))
            .unwrap_or_else(|| panic!("no {label} line in {out}"));
        assert!(line.contains("stopped at t = "), "{line}");
        assert!(line.contains("the CIC twin stopped"), "{line}");
    }
}
