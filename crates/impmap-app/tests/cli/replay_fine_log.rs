//! A replayed force log sampled more finely than the control period (issue 24) is warned
//! about: the controller reads the force once per cycle, so what lies between two cycles is
//! never seen. The shipped 200 Hz log under the 1 kHz controller says nothing.

use crate::common;
use common::*;
use std::path::PathBuf;

#[test]
fn a_log_finer_than_the_control_period_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    // 5 kHz for 0.5 s under the paper experiment's 1 kHz controller.
    let mut log = String::from("t,Fx,Fy\n");
    for i in 0..2500 {
        let t = i as f64 * 2e-4;
        log.push_str(&format!("{t},0.0,{}\n", -5.0 * (std::f64::consts::PI * t).sin()));
    }
    std::fs::write(dir.path().join("fine.csv"), &log).unwrap();
    let o = impmap(
        dir.path(),
        &["replay", "fine.csv", "--method", "ldmm", "--out", "r"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "warning: fine.csv: the log has samples 2e-4 s apart, finer than the control period 0.001 s"
        ),
        "{}",
        stderr(&o)
    );
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/example-push.csv");
    let o = impmap(
        dir.path(),
        &[
            "replay",
            shipped.to_str().unwrap(),
            "--method",
            "ldmm",
            "--out",
            "s",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("finer than the control period"),
        "{}",
        stderr(&o)
    );
}

/// One dropped reading (`NaN`) in a replayed log is fed to the controller, which holds its
/// command over the cycles that see it and counts them, instead of the whole log being refused.
#[test]
fn a_nan_sample_in_a_replayed_log_is_held_by_the_controller_and_counted() {
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/example-push.csv");
    let text = std::fs::read_to_string(shipped).unwrap();
    let dropped = text.replace("0.474,0.5492,-0.6360", "0.474,0.5492,NaN");
    assert_ne!(dropped, text);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("dropped.csv"), &dropped).unwrap();
    let o = impmap(
        dir.path(),
        &["replay", "dropped.csv", "--method", "ldmm", "--out", "r"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary(&dir.path().join("r"));
    let held = s["stats"]["held_cycles"].as_u64().unwrap();
    // The sample's two 5 ms intervals at 1 kHz: about ten cycles see it.
    assert!((8..=11).contains(&held), "held {held} cycles: {}", s["stats"]);
    assert!(s["stats"]["failure"].is_null(), "{}", s["stats"]);
    // A NaN time is still refused, with its line.
    let bad_time = text.replace("0.474,0.5492,-0.6360", "NaN,0.5492,-0.6360");
    std::fs::write(dir.path().join("bad.csv"), &bad_time).unwrap();
    let o = impmap(
        dir.path(),
        &["replay", "bad.csv", "--method", "ldmm", "--out", "b"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = text.lines().position(|l| l == "0.474,0.5492,-0.6360").unwrap() + 1;
    assert!(stderr(&o).contains(&format!("bad.csv:{line}")), "{}", stderr(&o));
}
