//! A scenario that drives SMM and CCT into the stretched-out singularity while CIC (and so
//! LDMM) stays well inside the workspace: both failures are recorded with their time and
//! reason, the run still succeeds, and every other result is written.

use crate::common;
use common::*;

/// θ0 = (0°, 40°), a 12 N sin² push along +y: the Cartesian reference moves about 0.1 m and
/// keeps |sin θ2| > 0.2, but the small-displacement laws fold the elbow straight.
fn scenario() -> String {
    let t = replace_line(CANONICAL, "name =", "name = \"fold\"");
    let t = replace_line(&t, "joints =", "joints = [0.0, 40.0]");
    let t = replace_line(&t, "amplitude =", "amplitude = 12.0");
    let t = replace_line(&t, "direction =", "direction = [0.0, 1.0]");
    replace_line(&first_pulse_only(&t), "end_time =", "end_time = 6.0")
}

#[test]
fn smm_and_cct_fail_at_the_singularity_and_the_rest_is_written() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("fold.toml"), scenario()).unwrap();
    let o = impmap(dir.path(), &["simulate", "fold.toml", "--out", "res"]);
    assert!(
        o.status.success(),
        "a model failure is not a command failure: {}",
        stderr(&o)
    );
    let out = dir.path().join("res");
    for f in [
        "timeseries.csv",
        "summary.json",
        "report.html",
        "paths.svg",
        "paths.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let s = summary(&out);
    let mut fail_time = std::collections::HashMap::new();
    for m in ["SMM", "CCT"] {
        let f = &s["models"][m]["failure"];
        let t = f["time"]
            .as_f64()
            .unwrap_or_else(|| panic!("{m} did not fail: {f}"));
        assert!(t > 0.5 && t < 6.0, "{m} failed at {t}");
        assert!(f["reason"].as_str().unwrap().contains("singular"), "{f}");
        // It did get close: the smallest measure seen is near the threshold 0.01.
        let min = s["models"][m]["min_singularity_measure"].as_f64().unwrap();
        assert!(min < 0.02, "{m}: min measure {min}");
        fail_time.insert(m.to_lowercase(), t);
        assert!(
            stderr(&o).contains(&format!("warning: {m} stopped at t = ")),
            "{}",
            stderr(&o)
        );
    }
    let ldmm = &s["models"]["LDMM"];
    assert!(ldmm["failure"].is_null());
    assert!(ldmm["max_error_norm"].as_f64().unwrap() < 1e-10);
    assert!(ldmm["min_singularity_measure"].as_f64().unwrap() > 0.2);

    // The CSV keeps every row; a failed model's cells are empty after its failure only.
    let mut rdr = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 601);
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    for r in &rows {
        let t: f64 = r[col("t")].parse().unwrap();
        for (m, &tf) in &fail_time {
            for c in ["q1", "x", "ey", "sing", "K22"] {
                let cell = &r[col(&format!("{m}_{c}"))];
                // The failing step starts at tf; samples up to tf were recorded.
                assert_eq!(cell.is_empty(), t > tf + 1e-9, "{m}_{c} at t = {t}: {cell:?}");
            }
        }
        assert!(!r[col("ldmm_x")].is_empty() && !r[col("cic_x")].is_empty());
    }
}

#[test]
fn a_diverging_reference_is_reported_and_the_run_still_writes() {
    // Euler with h = 0.5 s is unstable for these gains (D_x/M_x = 10 /s, so h·|λ| ≈ 4.4 > 2):
    // every model, CIC included, blows up or runs into a singularity.
    let dir = tempfile::tempdir().unwrap();
    let t = replace_line(CANONICAL, "solver =", "solver = \"ode1\"");
    let t = replace_line(&t, "step =", "step = 0.5");
    let t = replace_line(&t, "end_time =", "end_time = 400.0");
    let t = replace_line(&t, "output_interval =", "output_interval = 0.5");
    std::fs::write(dir.path().join("d.toml"), t).unwrap();
    let o = impmap(dir.path(), &["simulate", "d.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.path().join("res"));
    let f = &s["cic"]["failure"];
    assert!(f["reason"].as_str().unwrap().contains("non-finite"), "{f}");
    for m in ["SMM", "CCT", "LDMM"] {
        assert!(!s["models"][m]["failure"].is_null(), "{m} should have stopped");
    }
    assert!(stderr(&o).contains("warning: the CIC reference stopped"));
    // After the reference failed, its cells are empty.
    let mut rdr = csv::Reader::from_path(dir.path().join("res/timeseries.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 801);
    assert!(rows[800][3].is_empty() && !rows[0][3].is_empty());
}
