//! `impmap check` of an experiment file applies the linear-stability check to the admittance
//! controller's integration (issue 24): its solver with `substeps` steps of
//! `control_period / substeps` per cycle, on the gains' modes, as `check` does for a
//! scenario's step. K_x = 5e9 N/m on the planar arm (25 kg) went non-finite within 0.05 s and
//! was "OK"; on the Panda (5 kg, critically damped) 1e8 N/m puts h λ = −4.5 beyond ode3's
//! real-axis limit of −2.51.

use crate::common;
use common::*;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo().join("scenarios").join(name))
        .unwrap()
        .replace("\"../robots/", &format!("\"{}/", repo().join("robots").display()))
}

fn check(text: &str, extra: &[&str]) -> std::process::Output {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("e.toml"), text).unwrap();
    let mut args = vec!["check", "e.toml"];
    args.extend_from_slice(extra);
    impmap(dir.path(), &args)
}

#[test]
fn a_planar_experiment_whose_controller_diverges_is_refused_at_its_substeps() {
    let text = shipped("paper-experiment.toml").replace("stiffness = [50.0, 50.0]", "stiffness = [5e9, 5e9]");
    let o = check(&text, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let err = stderr(&o);
    let line = line_of(&text, "substeps = 1");
    assert!(
        err.contains(&format!("e.toml:{line}: `controller.substeps`")),
        "{err}"
    );
    assert!(err.contains("beyond the linear stability limit of ode3"), "{err}");
    assert!(err.contains("choose controller.substeps >= "), "{err}");
    // The advice is sufficient: that many substeps pass.
    let n: String = err
        .split("choose controller.substeps >= ")
        .nth(1)
        .unwrap()
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    let fixed = text.replace("substeps = 1", &format!("substeps = {n}"));
    let o = check(&fixed, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // --allow-unstable turns the refusal into a warning.
    let o = check(&text, &["--allow-unstable"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: e.toml:"), "{}", stderr(&o));
}

#[test]
fn without_substeps_the_refusal_sits_at_the_control_period() {
    let text = common::replace_line(
        &shipped("paper-experiment.toml").replace("stiffness = [50.0, 50.0]", "stiffness = [5e9, 5e9]"),
        "substeps = 1",
        "",
    );
    let o = check(&text, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let line = line_of(&text, "control_period = 1e-3");
    assert!(
        stderr(&o).contains(&format!("e.toml:{line}: `plant.control_period`")),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_urdf_experiment_whose_controller_diverges_is_refused() {
    let text = shipped("panda-experiment.toml")
        .replace("stiffness = [300.0, 300.0, 300.0,", "stiffness = [1e8, 1e8, 1e8,");
    assert!(text.contains("1e8"));
    let o = check(&text, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let line = line_of(&text, "substeps = 1");
    assert!(
        stderr(&o).contains(&format!("e.toml:{line}: `controller.substeps`")),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_shipped_experiments_pass_the_stability_check_without_a_warning() {
    for name in [
        "paper-experiment.toml",
        "panda-experiment.toml",
        "panda-experiment-position.toml",
    ] {
        let o = check(&shipped(name), &[]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        assert!(!stderr(&o).contains("warning"), "{name}: {}", stderr(&o));
    }
}

/// `experiment` has no `--allow-unstable`: it runs such a file, but says first why its runs
/// will diverge.
#[test]
fn experiment_warns_before_running_a_controller_beyond_its_limit() {
    let text = shipped("paper-experiment.toml")
        .replace("stiffness = [50.0, 50.0]", "stiffness = [5e9, 5e9]")
        .replace("end_time = ", "end_time = 0.05 # ");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("e.toml"), &text).unwrap();
    let o = impmap(dir.path(), &["experiment", "e.toml", "--out", "res"]);
    let line = line_of(&text, "substeps = 1");
    assert!(
        stderr(&o).contains(&format!(
            "warning: e.toml:{line}: `controller.substeps`: the controller's step"
        )),
        "{}",
        stderr(&o)
    );
}
