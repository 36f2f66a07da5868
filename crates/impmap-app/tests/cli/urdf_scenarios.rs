//! URDF scenarios through `impmap simulate`: the shipped UR5 pose and Panda redundant
//! scenarios run from their files, LDMM stays on CIC on SE(3) (≤ 1e-9 m and rad over every
//! step) while SMM and CCT visibly miss; the FUM SCARA's URDF with a planar task reproduces
//! `impmap paper`'s summary; a redundant position task runs with null-space gains; bad files
//! are refused naming file, line and key.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo().join("scenarios").join(name)).unwrap()
}

/// `text` with its relative URDF path made absolute, so it runs from any folder.
fn anchored(text: &str) -> String {
    let robots = repo().join("robots");
    text.replace("\"../robots/", &format!("\"{}/", robots.display()))
}

/// Runs `simulate` on `text` written as `s.toml` in a fresh folder; returns the folder, the
/// output folder and the summary.
fn simulate(text: &str) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let o = impmap(dir.path(), &["simulate", "s.toml", "--out", "res"]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let out = dir.path().join("res");
    let s = summary(&out);
    (dir, out, s)
}

fn num(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number: {x}"))
}

/// The shipped scenario runs from the repository root exactly as the README shows it.
fn run_shipped(name: &str) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let file = repo().join("scenarios").join(name);
    let o = impmap(
        &repo(),
        &["simulate", file.to_str().unwrap(), "--out", out.to_str().unwrap()],
    );
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let s = summary(&out);
    (dir, out, s)
}

fn assert_exact_and_misses(s: &serde_json::Value, out: &Path) {
    let ldmm_p = num(s, &["models", "LDMM", "max_error_norm"]);
    let ldmm_r = num(s, &["models", "LDMM", "max_rotation_error"]);
    assert!(
        ldmm_p <= 1e-9 && ldmm_r <= 1e-9,
        "LDMM off CIC: {ldmm_p:e} m, {ldmm_r:e} rad"
    );
    for m in ["SMM", "CCT"] {
        let (p, r) = (
            num(s, &["models", m, "max_error_norm"]),
            num(s, &["models", m, "max_rotation_error"]),
        );
        assert!(
            p > 1e-3 && r > 1e-3,
            "{m} should visibly miss: {p:e} m, {r:e} rad"
        );
        assert!(
            s["models"][m]["failure"].is_null(),
            "{m} failed: {}",
            s["models"][m]["failure"]
        );
    }
    assert!(num(s, &["cic", "peak_displacement"]) > 0.05);
    assert!(num(s, &["cic", "peak_rotation"]) > 0.1);
    assert_eq!(s["models"]["LDMM"]["windows"].as_array().unwrap().len(), 2);
    // The figure set and the report.
    for f in [
        "force",
        "paths",
        "errors",
        "joints",
        "ldmm_mass",
        "ldmm_damping",
        "ldmm_stiffness",
        "smm_stiffness",
    ] {
        for ext in ["svg", "png"] {
            let p = out.join(format!("{f}.{ext}"));
            assert!(
                std::fs::metadata(&p).is_ok_and(|m| m.len() > 0),
                "{} missing",
                p.display()
            );
        }
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("<svg") && report.contains("max |log(R R<sub>CIC</sub><sup>T</sup>)|"));
}

/// The CSV's pose columns agree with the summary: the sampled LDMM position error never
/// exceeds the maximum over every step, and SMM's sampled maximum is close to it.
fn check_csv(out: &Path, n: usize, s: &serde_json::Value) {
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "t",
        "Fx",
        "Mz",
        "cic_rz",
        "ldmm_q1",
        "ldmm_erz",
        "ldmm_sing",
        "ldmm_K36",
        "smm_K66",
        "cct_M11",
    ] {
        assert!(header.contains(&c), "no column {c}");
    }
    assert!(
        header.contains(&format!("ldmm_q{n}").as_str())
            && !header.contains(&format!("ldmm_q{}", n + 1).as_str())
    );
    // LDMM's quasi-stiffness is N×6, SMM's stiffness N×N.
    assert!(
        header.contains(&format!("ldmm_K{n}6").as_str()) && header.contains(&format!("smm_K{n}{n}").as_str())
    );
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (ex, ez) = (col("smm_ex"), col("smm_ez"));
    let mut worst: f64 = 0.0;
    for l in lines {
        let cells: Vec<f64> = l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect();
        let e = (ex..=ez).map(|k| cells[k] * cells[k]).sum::<f64>().sqrt();
        worst = worst.max(e);
    }
    let max = num(s, &["models", "SMM", "max_error_norm"]);
    assert!(
        worst <= max * (1.0 + 1e-12) && worst > 0.9 * max,
        "sampled {worst:e} vs every-step {max:e}"
    );
}

#[test]
fn ur5_pose_scenario_ldmm_is_cic_on_se3() {
    let (_d, out, s) = run_shipped("ur5-pose.toml");
    assert_eq!(s["robot"]["n_joints"], 6);
    assert_eq!(s["robot"]["task"], "pose");
    assert_exact_and_misses(&s, &out);
    check_csv(&out, 6, &s);
}

#[test]
fn panda_redundant_scenario_ldmm_is_cic_in_task_space() {
    let (_d, out, s) = run_shipped("panda-redundant.toml");
    assert_eq!(s["robot"]["n_joints"], 7);
    assert_eq!(s["nullspace"]["stiffness"][6][6], 10.0);
    assert_exact_and_misses(&s, &out);
    check_csv(&out, 7, &s);
}

/// The canonical scenario with the FUM SCARA read from its URDF and a planar task.
fn planar_twin() -> String {
    let text = CANONICAL;
    let robot = format!(
        "[robot]\nurdf = \"{}\"\ntip = \"tool\"\n\n[task]\nkind = \"planar\"\n",
        repo().join("robots/fum-scara/fum_scara.urdf").display()
    );
    let start = text.find("\n[robot]").unwrap() + 1;
    let end = start + text[start..].find("\n[equilibrium]").unwrap() + 1;
    format!("{}{robot}\n{}", &text[..start], &text[end..])
}

#[test]
fn planar_urdf_reproduces_the_paper_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), &["paper", "--out", "paper"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let paper = summary(&dir.path().join("paper"));
    let (_d, _out, twin) = simulate(&planar_twin());
    let close = |a: f64, b: f64, what: &str| {
        let rel = (a - b).abs() / a.abs().max(b.abs()).max(1e-300);
        // Values at round-off level (LDMM's errors, ~1e-14 m) are compared absolutely.
        assert!(
            rel <= 1e-9 || (a - b).abs() <= 1e-13,
            "{what}: paper {a:e}, URDF {b:e}"
        );
    };
    close(
        num(&paper, &["cic", "peak_displacement"]),
        num(&twin, &["cic", "peak_displacement"]),
        "cic.peak_displacement",
    );
    assert_eq!(paper["steps"], twin["steps"]);
    for m in ["SMM", "CCT", "LDMM"] {
        for k in [
            "max_error_norm",
            "max_error_x",
            "max_error_y",
            "final_error_norm",
            "min_singularity_measure",
        ] {
            close(
                num(&paper, &["models", m, k]),
                num(&twin, &["models", m, k]),
                &format!("{m}.{k}"),
            );
        }
        for w in 0..2 {
            for k in ["max_error_norm", "max_error_x", "max_error_y"] {
                close(
                    paper["models"][m]["windows"][w][k].as_f64().unwrap(),
                    twin["models"][m]["windows"][w][k].as_f64().unwrap(),
                    &format!("{m}.windows[{w}].{k}"),
                );
            }
        }
    }
}

#[test]
fn redundant_position_task_runs_with_nullspace_gains() {
    let text = anchored(&shipped("panda-redundant.toml"))
        .replace("kind = \"pose\"", "kind = \"position\"")
        .replace(
            "mass = [8.0, 8.0, 8.0, 0.15, 0.15, 0.15]",
            "mass = [8.0, 8.0, 8.0]",
        )
        .replace(
            "stiffness = [300.0, 300.0, 300.0, 12.0, 12.0, 12.0]",
            "stiffness = [300.0, 300.0, 300.0]",
        )
        .replace("moment = [2.0, 2.0, 0.0]", "")
        .replace("force = [0.0, 0.0, 0.0]", "force = [0.0, 20.0, 0.0]")
        .replace("end_time = 10.0", "end_time = 4.0")
        .replace("start = 5.0", "start = 3.0")
        .replace("duration = 3.0", "duration = 1.0");
    let (_d, out, s) = simulate(&text);
    assert_eq!(s["robot"]["task_dim"], 3);
    assert!(s["cic"].get("peak_rotation").is_none());
    let ldmm = num(&s, &["models", "LDMM", "max_error_norm"]);
    assert!(ldmm <= 1e-9, "LDMM off CIC: {ldmm:e}");
    assert!(num(&s, &["models", "SMM", "max_error_norm"]) > 1e-4);
    let header = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(
        header.starts_with("t,Fx,Fy,Fz,cic_x,cic_y,cic_z,smm_q1,"),
        "{header}"
    );
}

/// `edit` applied to the shipped `file` fails in `check` and `simulate` with
/// `error: s.toml:<line>: `<key>`: …<says>…`, the line being the first that starts with `at`,
/// and writes nothing.
fn refused(file: &str, edit: impl Fn(&str) -> String, at: &str, key: &str, says: &str) {
    let text = edit(&anchored(&shipped(file)));
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), &text).unwrap();
    for cmd in ["check", "simulate"] {
        let o = impmap(
            dir.path(),
            &[cmd, "s.toml", "--out", "res"][..if cmd == "check" { 2 } else { 4 }],
        );
        assert_eq!(o.status.code(), Some(1), "{cmd}: {}", stderr(&o));
        let line = text
            .lines()
            .position(|l| l.trim_start().starts_with(at))
            .expect("the edited line")
            + 1;
        let want = format!("error: s.toml:{line}: `{key}`: ");
        let err = stderr(&o);
        assert!(
            err.contains(&want) && err.contains(says),
            "{cmd}: expected {want:?} … {says:?} in {err}"
        );
        assert!(!dir.path().join("res").exists(), "{cmd} wrote outputs");
    }
}

#[test]
fn bad_urdf_scenarios_name_file_line_and_key() {
    let not_pd = "stiffness = [400.0, 400.0, 400.0, 15.0, -1.0, 15.0]";
    refused(
        "ur5-pose.toml",
        |t| t.replace("stiffness = [400.0, 400.0, 400.0, 15.0, 15.0, 15.0]", not_pd),
        not_pd,
        "gains.stiffness",
        "positive semi-definite",
    );
    let not_pd_mass = "mass = [[10, 20, 0, 0, 0, 0], [20, 10, 0, 0, 0, 0], [0, 0, 10, 0, 0, 0], [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]]";
    refused(
        "ur5-pose.toml",
        |t| t.replace("mass = [10.0, 10.0, 10.0, 0.2, 0.2, 0.2]", not_pd_mass),
        not_pd_mass,
        "gains.mass",
        "positive definite",
    );
    refused(
        "panda-redundant.toml",
        |t| t.replace("stiffness = 10.0", "stiffness = [1, 2, 3]"),
        "stiffness = [1, 2, 3]",
        "nullspace.stiffness",
        "7×7",
    );
    refused(
        "panda-redundant.toml",
        |t| {
            let a = t.find("[nullspace]").unwrap();
            let b = a + t[a..].find("[[force.segments]]").unwrap();
            format!("{}{}", &t[..a], &t[b..])
        },
        "[task]",
        "task",
        "null-space impedance",
    );
    refused(
        "ur5-pose.toml",
        |t| t.replace("tip = \"tool0\"", "tip = \"tool9\""),
        "tip = \"tool9\"",
        "robot.tip",
        "link `tool9`",
    );
    refused(
        "panda-redundant.toml",
        |t| t.replace("panda_finger_joint2 = 0.0", "panda_finger_jointX = 0.0"),
        "lock = { panda_finger_joint1 = 0.0, panda_finger_jointX = 0.0 }",
        "robot.lock",
        "joint `panda_finger_jointX`",
    );
    refused(
        "ur5-pose.toml",
        |t| t.replace("ur5/ur5.urdf", "ur5/missing.urdf"),
        "urdf = ",
        "robot.urdf",
        "cannot read",
    );
    refused(
        "ur5-pose.toml",
        |t| {
            t.replace(
                "joints = [0.0, -100.0, 100.0, -90.0, -90.0, 0.0]",
                "joints = [0.0, -100.0, 100.0]",
            )
        },
        "joints = [0.0, -100.0, 100.0]",
        "equilibrium.joints",
        "6 moving joints",
    );
    refused(
        "ur5-pose.toml",
        |t| t.replace("kind = \"pose\"", "kind = \"planar\""),
        "kind = \"planar\"",
        "task.kind",
        "parallel to the base z axis",
    );
    refused(
        "ur5-pose.toml",
        |t| t.replace("force = [0.0, 40.0, 0.0]", "force = [0.0, 40.0, 0.0]\ntorque = 3"),
        "torque = 3",
        "force.segments[0].torque",
        "unknown field",
    );
}

/// A 1.5 kN push on the UR5's 400 N/m asks for a 3.75 m deflection, beyond its 1.2 m reach: the
/// summary, the printed table and the report say when the reference left, and a model that
/// stopped afterwards names it as the cause.
#[test]
fn a_urdf_reference_beyond_reach_is_named_as_the_cause() {
    let t = anchored(&shipped("ur5-pose.toml"))
        .replace("force = [0.0, 40.0, 0.0]", "force = [0.0, 1500.0, 0.0]")
        .replace("end_time = 10.0", "end_time = 6.0")
        .replace("start = 5.0", "start = 4.0")
        .replace(
            "duration = 3.0\nforce = [0.0, 0.0, 0.0]",
            "duration = 1.0\nforce = [0.0, 0.0, 0.0]",
        )
        .replace("step = 2e-4", "step = 1e-3");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("far.toml"), &t).unwrap();
    let o = impmap(
        dir.path(),
        &["simulate", "far.toml", "--out", "res", "--allow-unstable"],
    );
    assert!(matches!(o.status.code(), Some(3 | 4)), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("left the arm's reach at t = "),
        "{}",
        stdout(&o)
    );
    let s = summary(&dir.path().join("res"));
    let left = s["cic"]["left_workspace_at"].as_f64().expect("left_workspace_at");
    assert!(left > 0.0 && left < 3.0, "{left}");
    let failed = failures_blame_the_reference_after(&s, left);
    assert!(failed >= 1, "{s}");
    let html = std::fs::read_to_string(dir.path().join("res/report.html")).unwrap();
    assert!(html.contains("left the robot's reachable workspace at t = "));
    // The shipped scenario stays within reach.
    let (_d, _o, s) = run_shipped("ur5-pose.toml");
    assert!(s["cic"]["left_workspace_at"].is_null());
}
