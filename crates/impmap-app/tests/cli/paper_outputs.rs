//! `impmap paper`: the embedded canonical scenario writes every output file, with the
//! documented CSV header and summary fields, and LDMM reproduces CIC while SMM and CCT do not.

use crate::common;
use common::*;

const MODEL_COLUMNS: [&str; 21] = [
    "q1", "q2", "qd1", "qd2", "x", "y", "ex", "ey", "sing", "M11", "M12", "M21", "M22", "D11", "D12", "D21",
    "D22", "K11", "K12", "K21", "K22",
];

fn expected_header(models: &[&str]) -> Vec<String> {
    let mut h: Vec<String> = ["t", "Fx", "Fy", "cic_x", "cic_y"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in models {
        h.extend(MODEL_COLUMNS.iter().map(|c| format!("{m}_{c}")));
    }
    h
}

#[test]
fn paper_writes_every_output_and_ldmm_matches_cic() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), &["paper", "--out", "res"]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let out = dir.path().join("res");
    for f in ["timeseries.csv", "summary.json", "scenario.toml"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // The paper's figure set (figs 5–21), each as SVG and PNG, and the one-page report.
    let mut figures: Vec<String> = ["force", "paths", "x", "y", "error_x", "error_y"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in ["smm", "cct", "ldmm"] {
        for k in ["stiffness", "damping", "mass"] {
            figures.push(format!("{m}_{k}"));
        }
    }
    for f in &figures {
        for ext in ["svg", "png"] {
            let p = out.join(format!("{f}.{ext}"));
            assert!(
                std::fs::metadata(&p).map(|m| m.len() > 0).unwrap_or(false),
                "{} missing",
                p.display()
            );
        }
    }
    let report = std::fs::read_to_string(out.join("report.html")).expect("report.html exists");
    assert!(report.contains("paper-simulation") && report.contains("LDMM"));
    assert!(
        stdout(&o).contains(&format!("{} figures", figures.len())),
        "{}",
        stdout(&o)
    );
    // No temporary file is left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "left over: {name}");
    }

    // --- timeseries.csv
    let mut rdr = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    assert_eq!(header, expected_header(&["smm", "cct", "ldmm"]));
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    // 20 s every 0.01 s, both ends included.
    assert_eq!(rows.len(), 2001);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let val = |r: &csv::StringRecord, name: &str| -> f64 { r[col(name)].parse().unwrap() };
    let first = &rows[0];
    // X0 = (l1 cos 0 + l2 cos 90°, l1 sin 0 + l2 sin 90°) = (0.4, 0.3).
    assert!((val(first, "cic_x") - 0.4).abs() < 1e-12);
    assert!((val(first, "cic_y") - 0.3).abs() < 1e-12);
    // At θ = (0, 90°): J = [[-0.3, -0.3], [0.4, 0]], so M_θ = 10 JᵀJ = [[2.5, 0.9], [0.9, 0.9]].
    for m in ["smm", "cct", "ldmm"] {
        for (c, want) in [("M11", 2.5), ("M12", 0.9), ("M21", 0.9), ("M22", 0.9)] {
            let got = val(first, &format!("{m}_{c}"));
            assert!((got - want).abs() < 1e-12, "{m}_{c} = {got}");
        }
        // K_θ = 100 JᵀJ for SMM/CCT at rest; LDMM's K'_θ = Jᵀ K_x = 100 Jᵀ.
        let k12 = val(first, &format!("{m}_K12"));
        let want = if m == "ldmm" { 40.0 } else { 9.0 };
        assert!((k12 - want).abs() < 1e-12, "{m}_K12 = {k12}");
    }
    // The force column follows the canonical profile: 20 sin²(π t / 5) along -y at t = 2.5 s.
    let mid = &rows[250];
    assert!((val(mid, "t") - 2.5).abs() < 1e-12);
    assert!((val(mid, "Fy") + 20.0).abs() < 1e-9 && val(mid, "Fx").abs() < 1e-12);
    // The error columns are X_model − X_CIC.
    let e = val(mid, "smm_x") - val(mid, "cic_x");
    assert!((val(mid, "smm_ex") - e).abs() < 1e-15);

    // --- summary.json
    let s = summary(&out);
    assert_eq!(s["scenario"], "paper-simulation");
    assert_eq!(s["solver"], "ode3");
    assert_eq!(s["step"], 1e-4);
    assert_eq!(s["steps"], 200_000);
    let peak = s["cic"]["peak_displacement"].as_f64().unwrap();
    // A 20 N push on a 100 N/m spring cannot move the arm more than 20/100 m.
    assert!(peak > 0.05 && peak < 0.2, "peak {peak}");
    for t in ["integration_seconds", "total_seconds"] {
        assert!(s["timing"][t].as_f64().unwrap() > 0.0, "{t}");
    }
    assert!(s["timing"]["integration_seconds"].as_f64() <= s["timing"]["total_seconds"].as_f64());
    for m in ["SMM", "CCT", "LDMM"] {
        let v = &s["models"][m];
        for f in [
            "max_error_norm",
            "max_error_x",
            "max_error_y",
            "final_error_norm",
            "min_singularity_measure",
        ] {
            assert!(v[f].is_f64(), "models.{m}.{f} = {}", v[f]);
        }
        assert!(v["failure"].is_null(), "{m} failed: {}", v["failure"]);
        let windows = v["windows"].as_array().unwrap();
        assert_eq!(windows.len(), 2);
        assert_eq!(
            (windows[0]["start"].as_f64(), windows[0]["end"].as_f64()),
            (Some(0.0), Some(5.0))
        );
        assert_eq!(
            (windows[1]["start"].as_f64(), windows[1]["end"].as_f64()),
            (Some(10.0), Some(15.0))
        );
        // The overall maximum is at least every window's, and the norm at least each axis.
        let max = v["max_error_norm"].as_f64().unwrap();
        for w in windows {
            assert!(w["max_error_norm"].as_f64().unwrap() <= max);
        }
        assert!(v["max_error_x"].as_f64().unwrap() <= max && v["max_error_y"].as_f64().unwrap() <= max);
        // The maxima cover every integration step, so they bound the sampled errors.
        let ex = col(&format!("{}_ex", m.to_lowercase()));
        let sampled = rows
            .iter()
            .map(|r| r[ex].parse::<f64>().unwrap().abs())
            .fold(0.0, f64::max);
        assert!(sampled <= v["max_error_x"].as_f64().unwrap());
    }
    let err = |m: &str| s["models"][m]["max_error_norm"].as_f64().unwrap();
    assert!(err("LDMM") < 1e-10, "LDMM {}", err("LDMM"));
    assert!(err("SMM") > 1e-3, "SMM {}", err("SMM"));
    assert!(err("CCT") > 1e-3, "CCT {}", err("CCT"));

    // --- the terminal table names every model and the wall time
    let table = stdout(&o);
    for w in [
        "SMM",
        "CCT",
        "LDMM",
        "CIC peak displacement",
        "wall time: integration",
    ] {
        assert!(table.contains(w), "{w} not in {table}");
    }
}

#[test]
fn simulate_on_the_shipped_file_matches_paper() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.toml"), CANONICAL).unwrap();
    let a = impmap(dir.path(), &["simulate", "p.toml", "--out", "a"]);
    let b = impmap(dir.path(), &["paper", "--out", "b"]);
    assert!(a.status.success() && b.status.success());
    let ta = std::fs::read(dir.path().join("a/timeseries.csv")).unwrap();
    let tb = std::fs::read(dir.path().join("b/timeseries.csv")).unwrap();
    assert!(ta == tb, "the shipped file and the embedded scenario differ");
}

#[test]
fn a_planar_kind_with_the_scara_links_simulates_like_the_fum_scara() {
    let dir = tempfile::tempdir().unwrap();
    let planar = replace_line(
        CANONICAL,
        "kind =",
        "kind = \"planar\"\nlink_lengths = [0.4, 0.3]",
    );
    std::fs::write(dir.path().join("p.toml"), planar).unwrap();
    std::fs::write(dir.path().join("s.toml"), CANONICAL).unwrap();
    let a = impmap(dir.path(), &["simulate", "p.toml", "--out", "a"]);
    let b = impmap(dir.path(), &["simulate", "s.toml", "--out", "b"]);
    assert!(a.status.success() && b.status.success(), "{}", stderr(&a));
    let ta = std::fs::read(dir.path().join("a/timeseries.csv")).unwrap();
    let tb = std::fs::read(dir.path().join("b/timeseries.csv")).unwrap();
    assert!(
        ta == tb,
        "kind = \"planar\" with [0.4, 0.3] differs from the fum-scara"
    );
    assert_eq!(summary(&dir.path().join("a"))["robot"], "planar");
}

#[test]
fn simulate_defaults_to_out_slash_name() {
    let dir = tempfile::tempdir().unwrap();
    let text = replace_line(CANONICAL, "name =", "name = \"short\"");
    let text = replace_line(&first_pulse_only(&text), "end_time =", "end_time = 0.5");
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.path().join("out/short"));
    assert_eq!(s["steps"], 5000);
    assert_eq!(s["samples"], 51);
}
