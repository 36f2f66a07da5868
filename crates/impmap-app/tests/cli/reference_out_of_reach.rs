//! A CIC reference that leaves what the arm can reach has failed (issue 24): with a step beyond
//! ode1's stability limit (`--allow-unstable`) the reference of a 0.1 m push ran on to 72 m on
//! the UR5 and 229 m on the planar arm, yet its failure was null and the models were "ok".
//! It now stops there, the summary names why, and the exit code is 4.

use crate::common;
use common::*;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `simulate --allow-unstable` on `text`; returns the exit code, stdout and the summary.
fn run_unstable(text: &str) -> (Option<i32>, String, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let o = impmap(
        dir.path(),
        &["simulate", "s.toml", "--out", "res", "--allow-unstable"],
    );
    let s = summary(&dir.path().join("res"));
    (o.status.code(), stdout(&o), s)
}

fn assert_stopped_out_of_reach(code: Option<i32>, out: &str, s: &serde_json::Value) {
    let left = s["cic"]["left_workspace_at"]
        .as_f64()
        .unwrap_or_else(|| panic!("the reference left the reach: {}", s["cic"]));
    let failure = &s["cic"]["failure"];
    let reason = failure["reason"]
        .as_str()
        .unwrap_or_else(|| panic!("cic.failure: {failure}"));
    assert!(
        reason.contains("left the robot's reachable workspace"),
        "{reason}"
    );
    let t = failure["time"].as_f64().unwrap();
    assert!(t < left && t >= left - 0.5, "stopped at {t} s, left at {left} s");
    assert_eq!(code, Some(4), "{out}");
}

#[test]
fn a_ur5_reference_diverging_out_of_reach_stops_with_exit_4() {
    let text = std::fs::read_to_string(repo().join("scenarios/ur5-pose.toml"))
        .unwrap()
        .replace("\"../robots/", &format!("\"{}/", repo().join("robots").display()))
        .replace("solver = \"ode3\"", "solver = \"ode1\"")
        .replace("step = 2e-4", "step = 0.2")
        .replace("output_interval = 0.01", "output_interval = 0.2");
    let (code, out, s) = run_unstable(&text);
    assert_stopped_out_of_reach(code, &out, &s);
    let peak = s["cic"]["peak_displacement"].as_f64().unwrap();
    assert!(peak < 72.0, "the reference stopped before running on: {peak} m");
}

#[test]
fn a_planar_reference_diverging_out_of_reach_stops_with_exit_4() {
    let text = CANONICAL
        .replace("solver = \"ode3\"", "solver = \"ode1\"")
        .replace("step = 1e-4", "step = 0.25")
        .replace("output_interval = 0.01", "output_interval = 0.25");
    let (code, out, s) = run_unstable(&text);
    assert_stopped_out_of_reach(code, &out, &s);
    let peak = s["cic"]["peak_displacement"].as_f64().unwrap();
    assert!(peak < 229.0, "the reference stopped before running on: {peak} m");
}
