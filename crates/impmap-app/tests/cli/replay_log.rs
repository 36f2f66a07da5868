//! `impmap replay`: a recorded force log through the controller. With the ideal plant, LDMM's
//! commands reproduce the CIC response to the same processed force; a malformed log names its
//! line, fails and writes nothing.

use crate::common;
use common::*;
use std::path::Path;

const EXAMPLE: &str = include_str!("../../../../scenarios/example-push.csv");

fn replay(dir: &Path, log: &str, extra: &[&str]) -> (std::process::Output, std::path::PathBuf) {
    let file = dir.join("push.csv");
    std::fs::write(&file, log).unwrap();
    let out = dir.join("out");
    let mut args = vec!["replay", file.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    (impmap(dir, &args), out)
}

fn stat(s: &serde_json::Value, key: &str) -> f64 {
    let method = s["method"].as_str().expect("method");
    s["models"][method][key]
        .as_f64()
        .unwrap_or_else(|| panic!("models.{method}.{key} in {s}"))
}

#[test]
fn ldmm_with_the_ideal_plant_matches_its_cic_twin() {
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = replay(dir.path(), EXAMPLE, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("LDMM"), "{}", stdout(&o));
    let s = summary(&out);
    assert_eq!(s["method"], "LDMM");
    assert_eq!(s["plant"], "ideal");
    assert!(stat(&s, "max_error_norm") < 1e-9, "{s}");
    // The log really moved the arm (about 0.2 m at its peak along −y).
    assert!(stat(&s, "max_push_displacement") > 0.1, "{s}");
    // One row per control cycle, from the log's first time to its last.
    let csv = std::fs::read_to_string(out.join("commands.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t,Fx_raw,Fy_raw,Fx,Fy,q1_cmd,q2_cmd,qd1_cmd,qd2_cmd,qdd1_cmd,qdd2_cmd"));
    let rows = csv.lines().count() - 1;
    let cycles = s["cycles"].as_u64().unwrap() as usize;
    assert_eq!(rows, cycles + 1);
    assert!((s["t_start"].as_f64().unwrap() - 0.004).abs() < 1e-12);
    assert!((s["t_end"].as_f64().unwrap() - 12.0).abs() < 1.5e-3, "{s}");
}

#[test]
fn other_methods_and_the_scenario_plant() {
    let dir = tempfile::tempdir().unwrap();
    // CIC through exact inverse kinematics is its own twin.
    let (o, out) = replay(dir.path(), EXAMPLE, &["--method", "cic"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stat(&summary(&out), "max_error_norm") < 1e-9);
    // SMM drifts off the push axis even on an ideal robot.
    let (o, out) = replay(dir.path(), EXAMPLE, &["--method", "smm"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let smm = summary(&out);
    assert!(stat(&smm, "max_error_x") > 1e-2, "{smm}");
    // On the experiment's dynamic plant, LDMM's command still matches its twin, but the arm
    // lags it.
    let (o, out) = replay(dir.path(), EXAMPLE, &["--plant", "scenario"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&out);
    assert_eq!(s["plant"], "dynamic");
    assert!(stat(&s, "max_command_error_norm") < 1e-9, "{s}");
    assert!(stat(&s, "max_error_norm") > 1e-5, "{s}");
}

#[test]
fn a_malformed_log_names_its_line_and_writes_nothing() {
    let mut lines: Vec<&str> = EXAMPLE.lines().collect();
    let bad_at = 40; // 0-based index: line 41 of the file
    lines[bad_at] = "0.175,0.4,oops";
    let bad = lines.join("\n");
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = replay(dir.path(), &bad, &[]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains(&format!("push.csv:{}:", bad_at + 1)), "{err}");
    assert!(err.contains("Fy = `oops` is not a number"), "{err}");
    assert!(!out.exists(), "nothing may be written");

    for (text, line) in [
        ("t,Fx,Fy\n0,0,0\n0.001,0,0\n0.001,1,1\n", 4),
        ("t,Fx\n0,0\n", 1),
        // One data row: too short to replay, located at that row.
        ("t,Fx,Fy\n0,0,0\n", 2),
        // A span of 1e9 s would be 1e12 control cycles: refused at its last row, not run.
        ("t,Fx,Fy\n0,0,0\n1e9,0,0\n", 3),
    ] {
        let (o, out) = replay(dir.path(), text, &[]);
        assert!(!o.status.success(), "{text:?}");
        assert!(
            stderr(&o).contains(&format!("push.csv:{line}:")),
            "{text:?}: {}",
            stderr(&o)
        );
        assert!(!out.exists());
    }
}

/// `controller.sensor.rotation_deg` turns sensor-frame readings into base-frame forces: a log
/// of pure sensor-x force from a sensor mounted at 90° pushes the arm along base −y, and the
/// y-only axis selection keeps it.
#[test]
fn a_rotated_sensor_frame_is_turned_into_the_base_frame() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = include_str!("../../../../scenarios/paper-experiment.toml");
    let rotated = replace_line(
        shipped,
        "cutoff_hz = 20.0",
        "rotation_deg = 90.0\ncutoff_hz = 20.0",
    );
    let scenario = dir.path().join("rotated.toml");
    std::fs::write(&scenario, rotated).unwrap();
    let mut log = String::from("t,Fx,Fy\n");
    for k in 0..=400 {
        log.push_str(&format!("{},-10.0,0.0\n", k as f64 * 0.005));
    }
    let (o, out) = replay(dir.path(), &log, &["--scenario", scenario.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("commands.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .take(header.len() - 2)
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    // Bias (0.35, −0.6) comes off in the sensor frame, then R(90°) (−10.35, 0.6) = (−0.6, −10.35).
    assert!((last[col("Fy")] + 10.35).abs() < 1e-3, "Fy = {}", last[col("Fy")]);
    assert_eq!(last[col("Fx")], 0.0);
    assert!(
        last[col("y_cmd")] < 0.3 - 0.05,
        "moved along −y: {}",
        last[col("y_cmd")]
    );
}

/// `--every K` writes every K-th cycle and the last, the same numbers as the full file at
/// those cycles (shortest round-trip form), with the summary of every cycle; `--every 0` is a
/// usage error.
#[test]
fn every_k_decimates_commands_csv_only() {
    let dir = tempfile::tempdir().unwrap();
    let (full, out_full) = replay(dir.path(), EXAMPLE, &[]);
    assert!(full.status.success(), "{}", stderr(&full));
    let all = std::fs::read_to_string(out_full.join("commands.csv")).unwrap();
    let sum_full = summary(&out_full);
    let d2 = tempfile::tempdir().unwrap();
    let (o, out) = replay(d2.path(), EXAMPLE, &["--every", "7"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let some = std::fs::read_to_string(out.join("commands.csv")).unwrap();
    let rows: Vec<&str> = all.lines().collect();
    let kept: Vec<&str> = some.lines().collect();
    assert_eq!(kept[0], rows[0], "header");
    let n = rows.len() - 1;
    assert_eq!(
        kept.len() - 1,
        n.div_ceil(7) + usize::from(!(n - 1).is_multiple_of(7))
    );
    for (k, line) in kept[1..kept.len() - 1].iter().enumerate() {
        assert_eq!(*line, rows[1 + 7 * k], "row {k}");
    }
    assert_eq!(kept.last(), rows.last());
    // Every number in the file reads back as written.
    for cell in rows[1].split(',').take(20).filter(|c| !c.is_empty()) {
        let v: f64 = cell.parse().unwrap();
        assert_eq!(
            ryu::Buffer::new().format(v),
            cell,
            "not shortest round-trip: {cell}"
        );
    }
    let strip = |mut v: serde_json::Value| {
        v["LDMM"].as_object_mut().unwrap().remove("integration_seconds");
        v
    };
    assert_eq!(
        strip(summary(&out)["models"].clone()),
        strip(sum_full["models"].clone()),
        "the summary covers every cycle"
    );
    let (bad, _) = replay(d2.path(), EXAMPLE, &["--every", "0"]);
    assert_eq!(bad.status.code(), Some(2));
}
