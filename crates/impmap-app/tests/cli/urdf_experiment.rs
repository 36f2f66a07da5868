//! `impmap experiment` on a URDF arm: the shipped Panda experiment runs from its file and
//! writes every output; with the ideal plant LDMM's command stays on its own CIC twin (≤ 1e-9 m
//! and rad) and on the pushing axis while SMM and CCT leave both; with the URDF's dynamics the
//! arm tracks its command; bad inertials in the URDF and an unknown joint in a friction table
//! are refused naming file, line and key.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped() -> String {
    std::fs::read_to_string(repo().join("scenarios/panda-experiment.toml")).unwrap()
}

fn num(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number: {x}"))
}

/// Runs `experiment` on `text` written as `exp.toml` in a fresh folder (the URDF path made
/// absolute); returns the folder, the output folder and the summary.
fn run(text: &str) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let robots = repo().join("robots");
    let text = text.replace("\"../robots/", &format!("\"{}/", robots.display()));
    std::fs::write(dir.path().join("exp.toml"), text).unwrap();
    let o = impmap(dir.path(), &["experiment", "exp.toml", "--out", "res", "-q"]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let out = dir.path().join("res");
    let s = summary(&out);
    (dir, out, s)
}

#[test]
fn shipped_panda_experiment_runs_and_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let file = repo().join("scenarios/panda-experiment.toml");
    let o = impmap(
        &repo(),
        &[
            "experiment",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ],
    );
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let files = listing(&out);
    for f in [
        "timeseries.csv",
        "summary.json",
        "experiment.toml",
        "report.html",
        "manifest.json",
        "paths.svg",
        "paths.png",
        "errors.svg",
        "joints.svg",
        "force.svg",
        "ldmm_stiffness.svg",
    ] {
        assert!(files.contains(&f.to_string()), "{f} missing from {files:?}");
    }
    no_staging_left(dir.path());
    assert_eq!(
        std::fs::read_to_string(out.join("experiment.toml")).unwrap(),
        shipped(),
        "the input is copied as it is"
    );
    let s = summary(&out);
    // 8 s at 1 kHz, a row every 10 ms: 801 rows, and the CSV has them all.
    assert_eq!(s["cycles"], 8000);
    assert_eq!(s["samples"], 801);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t,Fx,Fy,Fz,Mx,My,Mz,cic_x,"), "{header}");
    assert!(
        header.contains(",ldmm_q7,") && header.contains(",cct_ex,"),
        "{header}"
    );
    assert_eq!(lines.count(), 801);
    assert_eq!(s["robot"]["n_joints"], 7);
    assert_eq!(s["plant"]["kind"], "dynamic");
    // The Panda's URDF effort limits are in force (no override in the file).
    assert_eq!(s["plant"]["effort_limits"][0], 87.0);
    assert_eq!(s["plant"]["effort_limits"][6], 12.0);
    // The push moves the hand along −y by several centimetres (K = 300 N/m against a
    // 400 N/m hand reaching 0.15 m: about 0.086 m), LDMM stays on its twin on the dynamic
    // plant too (the command does not depend on the arm), and the arm tracks the command.
    let along = num(&s, &["models", "LDMM", "max_displacement_along_push"]);
    assert!((0.06..0.11).contains(&along), "along the push: {along}");
    assert!(num(&s, &["models", "LDMM", "max_error_norm"]) <= 1e-9);
    assert!(num(&s, &["models", "LDMM", "max_rotation_error"]) <= 1e-9);
    for m in ["SMM", "CCT", "LDMM"] {
        let tracking = num(&s, &["models", m, "max_tracking_error"]);
        assert!(
            tracking > 0.0 && tracking < 2e-3,
            "{m}: the arm lags its command by {tracking} m"
        );
        assert!(
            s["models"][m]["failure"].is_null(),
            "{m}: {}",
            s["models"][m]["failure"]
        );
        assert_eq!(s["models"][m]["held_cycles"], 0, "{m}");
        let f = num(&s, &["models", m, "peak_force"]);
        assert!((15.0..40.0).contains(&f), "{m}: peak force {f}");
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("Each run against its twin"));
    // `check` accepts and describes it.
    let o = impmap(&repo(), &["check", file.to_str().unwrap()]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("URDF experiment `panda-experiment`")
            && text.contains("7 joints")
            && text.contains("keeps axes fy")
            && text.contains("1 kg tool"),
        "{text}"
    );
}

#[test]
fn with_the_ideal_plant_ldmm_matches_its_twin_and_smm_cct_leave_it() {
    let text = replace_line(&shipped(), "kind = \"dynamic\"", "kind = \"ideal\"");
    let text = replace_line(&text, "end_time = 8.0", "end_time = 4.0");
    let (_d, _out, s) = run(&text);
    assert_eq!(s["plant"]["kind"], "ideal");
    let p = num(&s, &["models", "LDMM", "max_error_norm"]);
    let r = num(&s, &["models", "LDMM", "max_rotation_error"]);
    assert!(p <= 1e-9 && r <= 1e-9, "LDMM off its twin: {p:e} m, {r:e} rad");
    // Only fy is kept: the twin moves along y alone, and LDMM with it.
    let off = num(&s, &["models", "LDMM", "max_off_axis_drift"]);
    assert!(off <= 1e-9, "LDMM off the axis by {off:e} m");
    // The ideal arm is its command.
    assert_eq!(num(&s, &["models", "LDMM", "max_tracking_error"]), 0.0);
    for m in ["SMM", "CCT"] {
        let p = num(&s, &["models", m, "max_error_norm"]);
        let r = num(&s, &["models", m, "max_rotation_error"]);
        assert!(
            p > 1e-4 && r > 1e-4,
            "{m} should leave its twin: {p:e} m, {r:e} rad"
        );
        assert!(num(&s, &["models", m, "max_off_axis_drift"]) > 1e-4, "{m}");
    }
}

/// The shipped experiment with its URDF copied beside it, edited by `urdf_edit`; `check` and
/// `experiment` must fail at `robot.urdf` naming the URDF, its line `urdf_line` and `says`.
fn urdf_refused(urdf_edit: impl Fn(&str) -> String, urdf_line: usize, says: &str) {
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(repo().join("robots/panda/panda.urdf")).unwrap();
    std::fs::write(dir.path().join("arm.urdf"), urdf_edit(&urdf)).unwrap();
    let text = shipped().replace("\"../robots/panda/panda.urdf\"", "\"arm.urdf\"");
    std::fs::write(dir.path().join("exp.toml"), &text).unwrap();
    let line = line_of(&text, "urdf = \"arm.urdf\"");
    for args in [
        &["check", "exp.toml"][..],
        &["experiment", "exp.toml", "--out", "res"],
    ] {
        let o = impmap(dir.path(), args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        let want = format!("error: exp.toml:{line}: `robot.urdf`: ");
        let at = format!("arm.urdf:{urdf_line}: ");
        assert!(
            err.contains(&want) && err.contains(&at) && err.contains(says),
            "{args:?}: expected {want:?}, {at:?} and {says:?} in {err}"
        );
        assert!(!dir.path().join("res").exists(), "{args:?} wrote outputs");
    }
}

/// The URDF line of `<link name="panda_link3">`.
fn link3_line(urdf: &str) -> usize {
    line_of(urdf, "<link name=\"panda_link3\">")
}

#[test]
fn bad_inertials_in_the_urdf_are_refused_at_the_urdf_file_line_and_link() {
    let urdf = std::fs::read_to_string(repo().join("robots/panda/panda.urdf")).unwrap();
    let line = link3_line(&urdf);
    let link3_inertial = |u: &str| {
        let a = u.find("<link name=\"panda_link3\">").unwrap();
        let b = a + u[a..].find("<inertial>").unwrap();
        let e = b + u[b..].find("</inertial>").unwrap() + "</inertial>".len();
        (b, e)
    };
    // No <inertial> on a moving link: the arm's dynamics cannot be computed.
    urdf_refused(
        |u| {
            let (b, e) = link3_inertial(u);
            format!("{}{}", &u[..b], &u[e..])
        },
        line,
        "link `panda_link3` (moved by joint `panda_joint3`) has no <inertial>",
    );
    // A negative mass.
    urdf_refused(
        |u| u.replacen("<mass value=\"3.228604\"/>", "<mass value=\"-3.2\"/>", 1),
        line,
        "link `panda_link3`: its mass -3.2 must be finite and >= 0",
    );
    // An inertia tensor that is not positive semi-definite.
    urdf_refused(
        |u| u.replacen("ixx=\"0.037242\"", "ixx=\"-0.037242\"", 1),
        line,
        "is not positive semi-definite",
    );
}

fn refused(text: &str, at: &str, key: &str, says: &str) {
    let dir = tempfile::tempdir().unwrap();
    let robots = repo().join("robots");
    let text = text.replace("\"../robots/", &format!("\"{}/", robots.display()));
    std::fs::write(dir.path().join("exp.toml"), &text).unwrap();
    let line = text
        .lines()
        .position(|l| l.trim_start().starts_with(at))
        .expect("the edited line")
        + 1;
    for args in [
        &["check", "exp.toml"][..],
        &["experiment", "exp.toml", "--out", "res"],
    ] {
        let o = impmap(dir.path(), args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let want = format!("error: exp.toml:{line}: `{key}`: ");
        let err = stderr(&o);
        assert!(
            err.contains(&want) && err.contains(says),
            "{args:?}: expected {want:?} … {says:?} in {err}"
        );
        assert!(!dir.path().join("res").exists(), "{args:?} wrote outputs");
    }
}

#[test]
fn bad_experiment_keys_are_refused_at_file_line_and_key() {
    let s = shipped();
    refused(
        &s.replace(
            "viscous_friction = { panda_joint1 = 0.5,",
            "viscous_friction = { panda_joint9 = 0.5,",
        ),
        "viscous_friction",
        "plant.viscous_friction.panda_joint9",
        "`panda_joint9` is not a moving joint of the chain; its joints are panda_joint1,",
    );
    refused(
        &s.replace(
            "armature = { panda_joint1 = 0.1,",
            "armature = { panda_joint1 = -0.1,",
        ),
        "armature",
        "plant.armature.panda_joint1",
        ">= 0",
    );
    // The sensor's values are the core's to check: its paths (`tool.mass`, `dead_band[1]`)
    // name the file's keys, on the line of the key or the element.
    refused(
        &replace_line(&s, "tool_mass", "tool_mass = -1.0"),
        "tool_mass = -1.0",
        "controller.sensor.tool_mass",
        "-1 must be finite and >= 0 [kg]",
    );
    refused(
        &replace_line(&s, "dead_band", "dead_band = [0.2, -0.2, 0.2, 0.01, 0.01, 0.01]"),
        "dead_band = [0.2, -0.2",
        "controller.sensor.dead_band[1]",
        "every width must be finite and >= 0 [N]",
    );
    refused(
        &replace_line(&s, "keep_axes", "keep_axes = [false, true, false]"),
        "keep_axes",
        "controller.sensor.keep_axes",
        "expected 6 booleans",
    );
    refused(
        &replace_line(&s, "direction = [0.0, -1.0, 0.0]", "direction = [0.0, 0.0, 0.0]"),
        "direction = [0.0, 0.0, 0.0]",
        "operator.direction",
        "is zero",
    );
    refused(
        &replace_line(&s, "max_velocity", "max_velocity = [2.0, 2.0]"),
        "max_velocity",
        "controller.limits.max_velocity",
        "expected 7",
    );
    refused(
        &replace_line(&s, "kind = \"pose\"", "kind = \"planar\""),
        "kind = \"planar\"",
        "task.kind",
        "runs a pose or a position task",
    );
}

/// The output folder is written whole or not at all: nothing is left when the input is bad.
#[test]
fn a_refused_experiment_leaves_no_staging_folder() {
    let dir = tempfile::tempdir().unwrap();
    let robots = repo().join("robots");
    let text = replace_line(&shipped(), "seed = 42", "seed = -1")
        .replace("\"../robots/", &format!("\"{}/", robots.display()));
    std::fs::write(dir.path().join("exp.toml"), text).unwrap();
    let o = impmap(dir.path(), &["experiment", "exp.toml", "--out", "res"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("`sensor.seed`"), "{}", stderr(&o));
    no_staging_left(dir.path());
    assert!(!Path::new(&dir.path().join("res")).exists());
}
