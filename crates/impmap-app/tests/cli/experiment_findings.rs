//! The findings of the paper's hardware experiment (spec §5), reproduced by `impmap
//! experiment`: LDMM stays on the force's axis with the smallest error against its CIC twin;
//! SMM and CCT drift off the axis; LDMM's remaining error is the position controller's and
//! shrinks as its gains rise, vanishing with an ideal plant; every run has its own force.

use crate::common;
use common::*;
use serde_json::Value;
use std::path::Path;

fn run(dir: &Path, toml: &str) -> Value {
    let file = dir.join("exp.toml");
    std::fs::write(&file, toml).unwrap();
    let out = dir.join("out");
    let o = impmap(
        dir,
        &[
            "experiment",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    summary(&out)
}

fn stat(s: &Value, method: &str, key: &str) -> f64 {
    s["models"][method][key]
        .as_f64()
        .unwrap_or_else(|| panic!("models.{method}.{key} in {s}"))
}

/// The experiment with only LDMM, a shorter run and the given position controller gains.
fn ldmm_with(omega: f64, plant: &str) -> String {
    let t = replace_line(EXPERIMENT, "methods =", "methods = [\"ldmm\"]");
    let t = replace_line(&t, "end_time =", "end_time = 10.0");
    let t = replace_line(&t, "kind = \"dynamic\"", &format!("kind = \"{plant}\""));
    replace_line(
        &t,
        "natural_frequency =",
        &format!("natural_frequency = [{omega}, {omega}]"),
    )
}

#[test]
fn default_experiment_shows_the_papers_findings() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let o = impmap(dir.path(), &["experiment", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let text = stdout(&o);
    for m in ["SMM", "CCT", "LDMM"] {
        assert!(text.contains(m), "{text}");
    }
    let s = summary(&out);
    let (ldmm, smm, cct) = ("LDMM", "SMM", "CCT");
    // LDMM has the smallest error against its twin, by an order of magnitude.
    let e = |m| stat(&s, m, "max_error_norm");
    assert!(e(ldmm) * 10.0 < e(smm) && e(ldmm) * 10.0 < e(cct), "{s}");
    // It stays on the force's axis; SMM and CCT drift off it.
    let drift = |m| stat(&s, m, "max_off_axis_drift");
    assert!(drift(ldmm) < 1e-3, "LDMM drift {}", drift(ldmm));
    assert!(
        drift(smm) > 20.0 * drift(ldmm) && drift(cct) > 20.0 * drift(ldmm),
        "{s}"
    );
    let ex = |m| stat(&s, m, "max_error_x");
    assert!(ex(smm) > 20.0 * ex(ldmm) && ex(cct) > 20.0 * ex(ldmm), "{s}");
    // LDMM's command reproduces the twin (the mapping is exact); its remaining error is the
    // position controller's tracking, small but not zero.
    assert!(stat(&s, ldmm, "max_command_error_norm") < 1e-9, "{s}");
    assert!(e(ldmm) > 1e-5, "{s}");
    assert!(stat(&s, ldmm, "max_tracking_error") > 1e-4, "{s}");
    // SMM's and CCT's errors are the mapping's: the command alone is already as far off.
    for m in [smm, cct] {
        let c = stat(&s, m, "max_command_error_norm");
        assert!(
            (c - e(m)).abs() < 0.2 * e(m),
            "{m}: command {c} vs actual {}",
            e(m)
        );
    }
    // The push is of the paper's size, and nothing was held or stopped.
    for m in [smm, cct, ldmm] {
        let f = stat(&s, m, "peak_force");
        assert!((10.0..=25.0).contains(&f), "{m}: peak force {f}");
        assert_eq!(stat(&s, m, "held_cycles"), 0.0);
        assert!(s["models"][m]["failure"].is_null());
    }
    assert_eq!(s["cycles"], 20_000);
    assert!(s["timing"]["total_seconds"].as_f64().unwrap() > 0.0);
    // Every output is there.
    for f in ["timeseries.csv", "summary.json", "experiment.toml", "report.html"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    for fig in [
        "force",
        "paths",
        "error_x",
        "error_y",
        "error_sources",
        "ldmm_damping",
        "smm_stiffness",
    ] {
        assert!(out.join(format!("{fig}.svg")).is_file(), "{fig}.svg");
        assert!(out.join(format!("{fig}.png")).is_file(), "{fig}.png");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 14);
}

/// Max over rows of `|a − b|` for two columns of `timeseries.csv`.
fn max_diff(csv: &str, a: &str, b: &str) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("column {n}"))
    };
    let (ia, ib) = (col(a), col(b));
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[ia].parse::<f64>().unwrap() - v[ib].parse::<f64>().unwrap()).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn each_run_has_its_own_force_history() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let o = impmap(dir.path(), &["experiment", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    // The hand pushes against arms that give way differently, so the forces differ by far
    // more than the filtered noise (the noise sequence is the same in every run).
    assert!(max_diff(&csv, "smm_Fy", "ldmm_Fy") > 0.3);
    assert!(max_diff(&csv, "cct_Fy", "ldmm_Fy") > 0.3);
    assert!(max_diff(&csv, "smm_Fy", "cct_Fy") > 0.3);
    // Axis selection: the controller never saw a force across the push.
    assert_eq!(max_diff(&csv, "ldmm_Fx", "smm_Fx"), 0.0);
    assert!(
        max_diff(&csv, "ldmm_Fx_raw", "ldmm_Fx") > 0.1,
        "the raw reading has a lateral part"
    );
}

#[test]
fn ldmm_error_shrinks_with_the_position_gains_and_vanishes_with_an_ideal_plant() {
    let dir = tempfile::tempdir().unwrap();
    let errors: Vec<f64> = [20.0, 40.0, 80.0]
        .iter()
        .map(|&w| {
            stat(
                &run(dir.path(), &ldmm_with(w, "dynamic")),
                "LDMM",
                "max_error_norm",
            )
        })
        .collect();
    // Each doubling of ω_n cuts the error by more than half (the disturbance and lag of a
    // PD + feedforward servo fall roughly as 1/ω_n² and 1/ω_n).
    assert!(
        errors[1] < 0.5 * errors[0] && errors[2] < 0.5 * errors[1],
        "{errors:?}"
    );
    assert!(errors[2] > 0.0);
    let s = run(dir.path(), &ldmm_with(40.0, "ideal"));
    assert!(stat(&s, "LDMM", "max_error_norm") < 1e-9, "{s}");
    assert_eq!(stat(&s, "LDMM", "max_tracking_error"), 0.0);
    assert_eq!(s["plant"]["kind"], "ideal");
    // With the arm on its twin, the twin's peak displacement is the arm's push (the push is
    // along the axis, so the off-axis part adds nothing beyond roundoff), the final error is
    // bounded by the maximum, and the arm stays far from the θ₂ = 0 singularity.
    let twin = stat(&s, "LDMM", "twin_peak_displacement");
    assert!(
        (twin - stat(&s, "LDMM", "max_push_displacement")).abs() < 1e-9,
        "{s}"
    );
    assert!(stat(&s, "LDMM", "final_error_norm") <= stat(&s, "LDMM", "max_error_norm"));
    let sing = stat(&s, "LDMM", "min_singularity_measure");
    assert!(sing > 0.5 && sing < 1.0, "{s}");
}
