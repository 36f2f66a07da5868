//! Inputs that parse but cannot mean what they say are rejected at their key: a force pulse
//! whose window lies wholly outside the run, an output interval longer than the run, and a
//! sensor cut-off at or above the control rate's Nyquist frequency 1/(2·control_period).
//! The nearest valid values are accepted.

use crate::common;
use common::*;

fn check_accepts(text: &str) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let o = impmap(dir.path(), &["check", "s.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_pulse_wholly_outside_the_run_is_rejected() {
    // The second pulse (5 s long) after the 20 s run, or ending before t = 0.
    for start in ["20.0", "25.0", "-5.0", "-7.5"] {
        let to = format!("start = {start}");
        let text = replace_line(CANONICAL, "start = 10.0", &to);
        fails_at(
            "s.toml",
            &text,
            &["check", "s.toml"],
            &to,
            "`force.segments[1].start`: the window",
        );
    }
    // Overlapping the run at either end is fine.
    for start in ["19.99", "-4.99"] {
        check_accepts(&replace_line(
            CANONICAL,
            "start = 10.0",
            &format!("start = {start}"),
        ));
    }
}

#[test]
fn an_output_interval_longer_than_the_run_is_rejected() {
    let text = replace_line(CANONICAL, "output_interval = 0.01", "output_interval = 30.0");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "output_interval = 30.0",
        "`simulation.output_interval`: 30 s is longer than the run (end_time = 20 s)",
    );
    check_accepts(&replace_line(
        CANONICAL,
        "output_interval = 0.01",
        "output_interval = 20.0",
    ));
    rejects(
        "output_interval = 0.01",
        "output_interval = 30.0",
        "run.output_interval",
        "30 s is longer than the run (end_time = 20 s)",
    );
}

#[test]
fn a_cutoff_at_or_above_nyquist_is_rejected() {
    // control_period = 1 ms: Nyquist 500 Hz.
    for hz in ["500.0", "2000.0"] {
        rejects(
            "cutoff_hz = 20.0",
            &format!("cutoff_hz = {hz}"),
            "controller.sensor.cutoff_hz",
            "at or above the Nyquist frequency 1/(2·control_period) = 500 Hz",
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let text = replace_line(EXPERIMENT, "cutoff_hz = 20.0", "cutoff_hz = 499.0");
    std::fs::write(dir.path().join("e.toml"), text).unwrap();
    let o = impmap(dir.path(), &["experiment", "e.toml", "--out", "o"]);
    assert!(o.status.success(), "{}", stderr(&o));
}
