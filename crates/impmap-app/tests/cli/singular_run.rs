//! A scenario that drives SMM and CCT into the stretched-out singularity while CIC (and so
//! LDMM) stays well inside the workspace: both failures are recorded with their time and
//! reason, the run writes every result and exits with code 3 (a model failed); a diverging
//! reference is refused before the run, and with `--allow-unstable` it is stopped with the
//! reason, its models are marked not comparable and the exit code is 4.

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
    assert_eq!(
        o.status.code(),
        Some(3),
        "a model failure is exit code 3, with every output written: {}",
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
fn a_diverging_reference_is_refused_or_stopped_and_not_compared() {
    // Euler with h = 0.5 s is unstable for these gains (D_x/M_x = 10 /s, so h·|λ| ≈ 4.4 > 2):
    // `check` and `simulate` refuse it, naming the step's line; with --allow-unstable every
    // model, CIC included, blows up or runs into a singularity, and stops saying so.
    let dir = tempfile::tempdir().unwrap();
    let t = replace_line(CANONICAL, "solver =", "solver = \"ode1\"");
    let t = replace_line(&t, "step =", "step = 0.5");
    let t = replace_line(&t, "end_time =", "end_time = 400.0");
    let t = replace_line(&t, "output_interval =", "output_interval = 0.5");
    std::fs::write(dir.path().join("d.toml"), &t).unwrap();
    let line = line_of(&t, "step = 0.5");
    for args in [
        &["check", "d.toml"][..],
        &["simulate", "d.toml", "--out", "res"][..],
    ] {
        let o = impmap(dir.path(), args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let want = format!(
            "error: d.toml:{line}: `simulation.step`: h = 0.5 s is beyond the linear stability limit of ode1"
        );
        assert!(
            stderr(&o).contains(&want) && stderr(&o).contains("choose step <= 2.0e-1"),
            "{}",
            stderr(&o)
        );
        assert!(!dir.path().join("res").exists());
    }
    let o = impmap(
        dir.path(),
        &["simulate", "d.toml", "--out", "res", "--allow-unstable"],
    );
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: d.toml:") && stderr(&o).contains("beyond the linear stability limit")
    );
    let s = summary(&dir.path().join("res"));
    let f = &s["cic"]["failure"];
    let reason = f["reason"].as_str().unwrap();
    // It stops as soon as it goes non-finite, past the divergence bound, or out of the arm's
    // reach, whichever comes first.
    assert!(
        reason.contains("non-finite")
            || reason.contains("diverged")
            || reason.contains("left the robot's reachable workspace"),
        "{f}"
    );
    for m in ["SMM", "CCT", "LDMM"] {
        let model = &s["models"][m];
        assert!(!model["failure"].is_null(), "{m} should have stopped");
        // Nothing is compared with a reference that stopped.
        assert_eq!(model["comparable"], false);
        assert!(
            model["max_error_norm"].is_null() && model["windows"][0]["max_error_x"].is_null(),
            "{model}"
        );
    }
    assert!(stderr(&o).contains("warning: the CIC reference stopped"));
    // After the reference failed, its cells are empty.
    let mut rdr = csv::Reader::from_path(dir.path().join("res/timeseries.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 801);
    assert!(rows[800][3].is_empty() && !rows[0][3].is_empty());
}

#[test]
fn the_issue_stiff_scenario_no_longer_passes_as_a_result() {
    // K = 1e5 N/m, ode4, h = 0.05 s: the reference used to reach 1.3e46 m with exit code 0.
    let t = CANONICAL
        .replace("stiffness = [100.0, 100.0]", "stiffness = [1e5, 1e5]")
        .replace("solver = \"ode3\"", "solver = \"ode4\"");
    let t = replace_line(&t, "step =", "step = 0.05");
    let t = replace_line(&t, "end_time =", "end_time = 2.0");
    let t = replace_line(&t, "output_interval =", "output_interval = 0.05");
    let t = replace_line(&t, "methods =", "methods = [\"cct\"]");
    let t = replace_line(&first_pulse_only(&t), "duration =", "duration = 1.0");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("k.toml"), &t).unwrap();
    let o = impmap(dir.path(), &["check", "k.toml"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = impmap(
        dir.path(),
        &["simulate", "k.toml", "--out", "res", "--allow-unstable"],
    );
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let s = summary(&dir.path().join("res"));
    let reason = s["cic"]["failure"]["reason"].as_str().unwrap();
    assert!(
        reason.contains("diverged") || reason.contains("left the robot's reachable workspace"),
        "{}",
        s["cic"]
    );
    assert!(s["cic"]["peak_displacement"].as_f64().unwrap() < 1e6);
    assert!(!s["models"]["CCT"]["failure"].is_null());
    // Just beyond the limit (ode4's is 0.0291 s here) the run is only warned about.
    let t = replace_line(&t, "step =", "step = 0.03");
    let t = replace_line(&t, "end_time =", "end_time = 0.6");
    let t = replace_line(&t, "output_interval =", "output_interval = 0.03");
    std::fs::write(dir.path().join("w.toml"), &t).unwrap();
    let o = impmap(dir.path(), &["check", "w.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: w.toml:") && stderr(&o).contains("beyond the linear stability limit"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_pulse_shorter_than_a_few_steps_is_warned_about() {
    let t = replace_line(CANONICAL, "duration =", "duration = 0.0002");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.toml"), &t).unwrap();
    let o = impmap(dir.path(), &["check", "p.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = format!(
        "warning: p.toml:{}: `force.segments[0].duration`: 0.0002 s is 2.00 steps",
        line_of(&t, "duration = 0.0002")
    );
    assert!(stderr(&o).contains(&want), "{}", stderr(&o));
    // The canonical scenario is clean.
    std::fs::write(dir.path().join("c.toml"), CANONICAL).unwrap();
    let o = impmap(dir.path(), &["check", "c.toml"]);
    assert!(o.status.success() && stderr(&o).is_empty(), "{}", stderr(&o));
}

#[test]
fn a_reference_beyond_reach_is_named_as_the_cause() {
    // 60 N along +x from X₀ = (0.4, 0.3) m with K = 100 N/m asks for |X| ≈ 0.95 m, beyond the
    // FUM SCARA's 0.7 m reach: the reference leaves the workspace and stops there, and the
    // joint models that stop afterwards say that is why.
    let t = replace_line(CANONICAL, "amplitude =", "amplitude = 60.0");
    let t = replace_line(&t, "direction =", "direction = [1.0, 0.0]");
    let t = replace_line(&first_pulse_only(&t), "end_time =", "end_time = 6.0");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("far.toml"), t).unwrap();
    let o = impmap(dir.path(), &["simulate", "far.toml", "--out", "res"]);
    // The reference out of reach has failed: exit 4, and it says why.
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: the CIC reference stopped at t = ")
            && stderr(&o).contains("the reference left the robot's reachable workspace"),
        "{}",
        stderr(&o)
    );
    assert!(
        stdout(&o).contains("left the robot's reachable workspace at t = "),
        "{}",
        stdout(&o)
    );
    let s = summary(&dir.path().join("res"));
    let left = s["cic"]["left_workspace_at"]
        .as_f64()
        .expect("the reference left the workspace");
    assert!(left > 0.0 && left < 5.0, "{left}");
    let failed = failures_blame_the_reference_after(&s, left);
    // LDMM follows CIC exactly, so it must stop once CIC is out of reach.
    assert!(!s["models"]["LDMM"]["failure"].is_null() && failed >= 1);
    // The canonical run stays inside.
    let o = impmap(dir.path(), &["paper", "--out", "p"]);
    assert!(o.status.success());
    assert!(summary(&dir.path().join("p"))["cic"]["left_workspace_at"].is_null());
}
