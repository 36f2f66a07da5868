//! Scenarios driven by a recorded force log (CSV): the path is relative to the scenario file,
//! the log is interpolated linearly, and a malformed row is reported with its line.

use crate::common;
use common::*;
use std::fmt::Write as _;

/// The first canonical pulse, 20 sin²(π t / 5) N along −y, sampled every `dt` s over 0–6 s.
fn pulse_log(dt: f64) -> String {
    let mut s = String::from("t,Fx,Fy\n");
    let n = (6.0 / dt).round() as usize;
    for i in 0..=n {
        let t = i as f64 * dt;
        let f = if t <= 5.0 {
            20.0 * (std::f64::consts::PI * t / 5.0).sin().powi(2)
        } else {
            0.0
        };
        writeln!(s, "{t},0,{}", -f).unwrap();
    }
    s
}

fn with_log(csv: &str) -> String {
    // Drop both analytic segments and point [force] at the log.
    let mut out = String::new();
    let mut skip = false;
    for l in CANONICAL.lines() {
        if l.starts_with("[[force.segments]]") {
            skip = true;
            continue;
        }
        if skip && l.starts_with('[') {
            skip = false;
        }
        if skip {
            continue;
        }
        if l == "[force]" {
            out.push_str(&format!("[force]\ncsv = \"{csv}\"\n"));
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    replace_line(&out, "end_time =", "end_time = 6.0")
}

fn segments_only_first() -> String {
    // The canonical scenario cut at 6 s, without the second pulse (10–15 s, outside the run).
    replace_line(&first_pulse_only(CANONICAL), "end_time =", "end_time = 6.0")
}

#[test]
fn a_log_reproduces_the_analytic_pulse() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sc")).unwrap();
    std::fs::write(dir.path().join("sc/pulse.csv"), pulse_log(1e-3)).unwrap();
    std::fs::write(dir.path().join("sc/log.toml"), with_log("pulse.csv")).unwrap();
    std::fs::write(dir.path().join("seg.toml"), segments_only_first()).unwrap();
    // Run from the parent folder: the CSV path resolves against the scenario's folder.
    let a = impmap(dir.path(), &["simulate", "sc/log.toml", "--out", "a"]);
    let b = impmap(dir.path(), &["simulate", "seg.toml", "--out", "b"]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(b.status.success(), "{}", stderr(&b));
    let (sa, sb) = (summary(&dir.path().join("a")), summary(&dir.path().join("b")));
    // The log is in the provenance, with its size and lines; the analytic run has none.
    let log = pulse_log(1e-3);
    let rec = &sa["provenance"]["input"]["log"];
    assert!(rec["path"].as_str().unwrap().ends_with("pulse.csv"), "{rec}");
    assert_eq!(rec["bytes"].as_u64(), Some(log.len() as u64));
    assert_eq!(rec["lines"].as_u64(), Some(log.lines().count() as u64));
    assert_eq!(rec["sha256"].as_str().map(str::len), Some(64));
    assert!(sb["provenance"]["input"].get("log").is_none());
    // One window, the whole run, for a log.
    let w = sa["models"]["SMM"]["windows"].as_array().unwrap();
    assert_eq!(w.len(), 1);
    assert_eq!(
        (w[0]["start"].as_f64(), w[0]["end"].as_f64()),
        (Some(0.0), Some(6.0))
    );
    // Linear interpolation of a 1 ms log of a 5 s sin² pulse differs from it by < 1e-5 N·(20 N),
    // so the responses agree to far better than the models' mutual differences (centimetres).
    let pa = sa["cic"]["peak_displacement"].as_f64().unwrap();
    let pb = sb["cic"]["peak_displacement"].as_f64().unwrap();
    assert!((pa - pb).abs() < 1e-6, "{pa} vs {pb}");
    for m in ["SMM", "CCT"] {
        let ea = sa["models"][m]["max_error_norm"].as_f64().unwrap();
        let eb = sb["models"][m]["max_error_norm"].as_f64().unwrap();
        assert!((ea - eb).abs() < 1e-6 * eb.max(1e-3), "{m}: {ea} vs {eb}");
        assert!(ea > 1e-3);
    }
    assert!(sa["models"]["LDMM"]["max_error_norm"].as_f64().unwrap() < 1e-10);
    // The CSV's force column is the interpolated log: at t = 2.5 s, -20 N (a sample point).
    let mut rdr = csv::Reader::from_path(dir.path().join("a/timeseries.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert!((rows[250][2].parse::<f64>().unwrap() + 20.0).abs() < 1e-9);
}

#[test]
fn a_malformed_row_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("t,Fx,Fy\n0,0,0\n0.5,1,1\n1.0,abc,1\n", 4, "`abc` is not a number"),
        ("t,Fx,Fy\n0,0,0\n0.5,1\n1.0,1,1\n", 3, "2 fields"),
        ("t,Fx,Fy\n0,0,0\n0.5,1,1\n0.5,1,1\n", 4, "does not increase"),
        ("t,Fx,Fy\n# a comment\n0,0,0\n1,inf,0\n", 4, "not finite"),
        ("time,force\n0,0\n", 1, "expected `t,Fx,Fy`"),
    ];
    for (i, (text, line, says)) in cases.iter().enumerate() {
        let csv = format!("f{i}.csv");
        std::fs::write(dir.path().join(&csv), text).unwrap();
        std::fs::write(dir.path().join("s.toml"), with_log(&csv)).unwrap();
        let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "o"]);
        assert!(!o.status.success());
        let err = stderr(&o);
        assert!(err.contains(&format!("error: {csv}:{line}: ")), "{err}");
        assert!(err.contains(says), "{says} not in {err}");
        assert!(!dir.path().join("o").exists());
    }
}

#[test]
fn a_missing_log_names_the_key() {
    fails_at(
        "s.toml",
        &with_log("absent.csv"),
        &["check", "s.toml"],
        "csv = \"absent.csv\"",
        "`force.csv`: cannot read",
    );
}
