//! One results schema for every command (`docs/results.md`): each `summary.json` has the
//! per-method block `models`, the same `solver`, `step` and `timing` keys, and a `provenance`
//! block (version, commit, date, the exact input); the deprecated aliases still resolve.

use crate::common;
use common::*;
use serde_json::Value;
use std::path::Path;

const EXAMPLE_LOG: &str = include_str!("../../../../scenarios/example-push.csv");

fn run(dir: &Path, args: &[&str]) -> Value {
    let out = dir.join("out");
    let mut all = args.to_vec();
    all.extend(["--out", out.to_str().unwrap()]);
    let o = impmap(dir, &all);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    summary(&out)
}

/// `YYYY-MM-DDTHH:MM:SSZ` with plausible fields.
fn assert_rfc3339_utc(d: &str) {
    let b = d.as_bytes();
    assert_eq!(b.len(), 20, "{d}");
    for (i, c) in b.iter().enumerate() {
        match i {
            4 | 7 => assert_eq!(*c, b'-', "{d}"),
            10 => assert_eq!(*c, b'T', "{d}"),
            13 | 16 => assert_eq!(*c, b':', "{d}"),
            19 => assert_eq!(*c, b'Z', "{d}"),
            _ => assert!(c.is_ascii_digit(), "{d}"),
        }
    }
    let n = |a: usize, z: usize| d[a..z].parse::<u32>().unwrap();
    assert!(n(0, 4) >= 2024, "{d}");
    assert!((1..=12).contains(&n(5, 7)), "{d}");
    assert!((1..=31).contains(&n(8, 10)), "{d}");
    assert!(n(11, 13) < 24 && n(14, 16) < 60 && n(17, 19) < 61, "{d}");
}

/// The report shows the setup (gains, solver, step) and the provenance, and wraps the
/// input listing.
fn assert_report_header(report: &Path, command: &str) {
    let html = std::fs::read_to_string(report).expect("report.html");
    let version = env!("CARGO_PKG_VERSION");
    assert!(html.contains(&format!("impmap {version}, ")), "provenance line");
    assert!(
        html.contains(&format!(": {command} run at ")),
        "command in provenance"
    );
    assert!(
        html.contains("M_x = diag(") && html.contains("ode3 with h = "),
        "setup line"
    );
    assert!(html.contains("white-space: pre-wrap"), "wrapped listing");
}

/// The keys every summary shares; returns the provenance input.
fn assert_common(s: &Value, command: &str, methods: &[&str]) -> Value {
    let p = &s["provenance"];
    assert_eq!(p["command"], command);
    assert_eq!(p["impmap_version"], env!("CARGO_PKG_VERSION"));
    match &p["git_commit"] {
        Value::Null => {}
        Value::String(c) => {
            assert_eq!(c.len(), 40, "{c}");
            assert!(c.bytes().all(|b| b.is_ascii_hexdigit()), "{c}");
        }
        other => panic!("git_commit = {other}"),
    }
    assert_rfc3339_utc(p["date"].as_str().expect("date"));
    assert!(
        s["solver"].as_str().is_some_and(|v| v.starts_with("ode")),
        "{}",
        s["solver"]
    );
    assert!(s["step"].as_f64().is_some_and(|h| h > 0.0));
    for k in ["integration_seconds", "total_seconds"] {
        assert!(s["timing"][k].as_f64().is_some_and(|t| t >= 0.0), "timing.{k}");
    }
    let models = s["models"].as_object().expect("models");
    assert_eq!(models.len(), methods.len(), "{:?}", models.keys());
    for m in methods {
        let e = &s["models"][m];
        for k in [
            "max_error_norm",
            "max_error_x",
            "max_error_y",
            "final_error_norm",
            "min_singularity_measure",
        ] {
            assert!(e[k].as_f64().is_some(), "models.{m}.{k}");
        }
        assert!(e.get("failure").is_some(), "models.{m}.failure");
    }
    p["input"].clone()
}

#[test]
fn paper_and_simulate_record_their_provenance_and_keep_the_legacy_paths() {
    let dir = tempfile::tempdir().unwrap();
    let s = run(dir.path(), &["paper"]);
    let input = assert_common(&s, "paper", &["SMM", "CCT", "LDMM"]);
    assert_eq!(input["kind"], "scenario");
    assert_eq!(input["text"], CANONICAL);
    // The paths existing scripts read.
    for m in ["SMM", "CCT", "LDMM"] {
        for k in ["max_error_norm", "max_error_x", "max_error_y"] {
            assert!(s["models"][m][k].as_f64().is_some(), "models.{m}.{k}");
        }
        assert!(s["models"][m]["failure"].is_null());
    }
    assert!(s["cic"]["peak_displacement"].as_f64().unwrap() > 0.1);
    assert!(s["timing"]["integration_seconds"].as_f64().is_some());
    assert_eq!(s["gains"]["mass"][0][0].as_f64(), Some(10.0));
    assert_report_header(&dir.path().join("out/report.html"), "paper");

    let text = first_pulse_only(&replace_line(CANONICAL, "end_time", "end_time = 8.0"));
    let file = dir.path().join("short.toml");
    std::fs::write(&file, &text).unwrap();
    let s = run(dir.path(), &["simulate", file.to_str().unwrap()]);
    let input = assert_common(&s, "simulate", &["SMM", "CCT", "LDMM"]);
    assert_eq!(input["text"], text.as_str());
    assert_eq!(input["file"], file.to_str().unwrap());
    assert!(input.get("log").is_none());
}

#[test]
fn experiment_records_its_provenance_and_keeps_the_deprecated_aliases() {
    let dir = tempfile::tempdir().unwrap();
    let text = replace_line(EXPERIMENT, "end_time =", "end_time = 2.0");
    let file = dir.path().join("exp.toml");
    std::fs::write(&file, &text).unwrap();
    let s = run(dir.path(), &["experiment", file.to_str().unwrap()]);
    let input = assert_common(&s, "experiment", &["SMM", "CCT", "LDMM"]);
    assert_eq!(input["kind"], "experiment");
    assert_eq!(input["text"], text.as_str());
    assert_eq!(s["methods"], s["models"], "deprecated alias `methods`");
    assert_eq!(s["controller_solver"], s["solver"], "deprecated alias");
    let period = s["control_period"].as_f64().unwrap();
    assert!(s["step"].as_f64().unwrap() <= period);
    assert!(s["gains"]["stiffness"][1][1].as_f64().is_some());
    assert_report_header(&dir.path().join("out/report.html"), "experiment");

    // The matrices in the CSV are in the order M, D, K, as in the simulation's.
    let csv = std::fs::read_to_string(dir.path().join("out/timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let at = |c: &str| {
        header
            .iter()
            .position(|h| *h == c)
            .unwrap_or_else(|| panic!("{c}"))
    };
    for m in ["smm", "cct", "ldmm"] {
        let (mm, d, k) = (
            at(&format!("{m}_M11")),
            at(&format!("{m}_D11")),
            at(&format!("{m}_K11")),
        );
        assert!(mm < d && d < k, "{m}: M {mm}, D {d}, K {k}");
        assert_eq!(at(&format!("{m}_M22")) + 1, d);
    }
}

#[test]
fn replay_records_the_log_and_keeps_the_deprecated_alias() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("push.csv");
    std::fs::write(&log, EXAMPLE_LOG).unwrap();
    for (method, label) in [("ldmm", "LDMM"), ("cic", "CIC")] {
        let s = run(dir.path(), &["replay", log.to_str().unwrap(), "--method", method]);
        let input = assert_common(&s, "replay", &[label]);
        assert_eq!(input["kind"], "experiment");
        assert_eq!(input["text"], EXPERIMENT);
        let l = &input["log"];
        assert_eq!(l["path"], log.to_str().unwrap());
        assert_eq!(l["bytes"].as_u64(), Some(EXAMPLE_LOG.len() as u64));
        assert_eq!(l["lines"].as_u64(), Some(EXAMPLE_LOG.lines().count() as u64));
        let sha = l["sha256"].as_str().unwrap();
        assert_eq!(sha.len(), 64);
        assert!(sha.bytes().all(|b| b.is_ascii_hexdigit()));
        assert_eq!(s["stats"], s["models"][label], "deprecated alias `stats`");
        assert_eq!(s["method"], label);
    }
}

#[test]
fn map_json_uses_the_models_block() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), &["map", "--q1", "10", "--q2", "80", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    for m in ["SMM", "CCT", "LDMM"] {
        assert!(v["models"][m]["stiffness"].is_array(), "{m}");
    }
    assert_eq!(v["methods"], v["models"], "deprecated alias `methods`");
}
