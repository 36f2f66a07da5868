//! Invalid experiment files: every error names the file, the line and the dotted key, the
//! command fails, and nothing is written.

mod common;
use common::*;

const EXPERIMENT: &str = include_str!("../../../scenarios/paper-experiment.toml");

/// Runs `impmap experiment` on `toml`; asserts failure, an error at `key` on the line of
/// `line_text` (the line the edit produced) and an untouched output folder.
fn rejects(toml: &str, key: &str, line_text: &str, reason: &str) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, toml).unwrap();
    let out = dir.path().join("out");
    let o = impmap(
        dir.path(),
        &[
            "experiment",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(!o.status.success(), "{key}: accepted");
    let err = stderr(&o);
    let line = line_of(toml, line_text);
    let want = format!("bad.toml:{line}: `{key}`:");
    assert!(err.contains(&want), "{key}: expected {want:?} in {err:?}");
    assert!(err.contains(reason), "{key}: expected {reason:?} in {err:?}");
    assert!(!out.exists(), "{key}: nothing may be written");
}

#[test]
fn non_positive_masses() {
    let t = replace_line(EXPERIMENT, "# link_masses =", "link_masses = [7.0, -3.5]");
    rejects(&t, "plant.link_masses", "link_masses = [7.0, -3.5]", "not > 0");
    let t = replace_line(EXPERIMENT, "# link_masses =", "link_masses = [0, 3.5]");
    rejects(&t, "plant.link_masses", "link_masses = [0, 3.5]", "not > 0");
    let t = replace_line(EXPERIMENT, "mass = [25.0, 25.0]", "mass = [25.0, 0.0]");
    rejects(&t, "gains.mass", "mass = [25.0, 0.0]", "positive definite");
}

#[test]
fn negative_friction() {
    let t = replace_line(
        EXPERIMENT,
        "# viscous_friction =",
        "viscous_friction = [0.4, -0.2]",
    );
    rejects(
        &t,
        "plant.viscous_friction",
        "viscous_friction = [0.4, -0.2]",
        "negative",
    );
    let t = replace_line(
        EXPERIMENT,
        "# coulomb_friction =",
        "coulomb_friction = [-0.5, 0.3]",
    );
    rejects(
        &t,
        "plant.coulomb_friction",
        "coulomb_friction = [-0.5, 0.3]",
        "negative",
    );
}

#[test]
fn limits_at_or_below_zero() {
    let t = replace_line(EXPERIMENT, "# torque_limits =", "torque_limits = [40.0, 0.0]");
    rejects(
        &t,
        "plant.torque_limits",
        "torque_limits = [40.0, 0.0]",
        "not > 0",
    );
    let t = replace_line(EXPERIMENT, "max_velocity =", "max_velocity = [3.0, -1.0]");
    rejects(
        &t,
        "controller.limits.max_velocity",
        "max_velocity = [3.0, -1.0]",
        "not > 0",
    );
    let t = replace_line(EXPERIMENT, "max_acceleration =", "max_acceleration = [0, 100]");
    rejects(
        &t,
        "controller.limits.max_acceleration",
        "max_acceleration = [0, 100]",
        "not > 0",
    );
    let t = replace_line(EXPERIMENT, "max_force =", "max_force = 0");
    rejects(&t, "controller.sensor.max_force", "max_force = 0", "not > 0");
}

#[test]
fn control_period_not_a_multiple_of_the_plant_step() {
    let t = replace_line(EXPERIMENT, "control_period =", "control_period = 1.5e-4");
    rejects(
        &t,
        "plant.control_period",
        "control_period = 1.5e-4",
        "not an integer multiple",
    );
    let t = replace_line(EXPERIMENT, "plant_step =", "plant_step = -1e-4");
    rejects(&t, "plant.plant_step", "plant_step = -1e-4", "not > 0");
}

#[test]
fn other_invalid_values_and_unknown_keys() {
    let t = replace_line(
        EXPERIMENT,
        "natural_frequency =",
        "natural_frequency = [4000.0, 40.0]",
    );
    rejects(
        &t,
        "plant.position_controller.natural_frequency",
        "natural_frequency = [4000.0, 40.0]",
        "unstable",
    );
    let t = replace_line(EXPERIMENT, "law =", "law = \"pid\"");
    rejects(
        &t,
        "plant.position_controller.law",
        "law = \"pid\"",
        "unknown law",
    );
    let t = replace_line(EXPERIMENT, "stiffness = 300.0", "stiffness = 0.0");
    rejects(&t, "operator.stiffness", "stiffness = 0.0", "not > 0");
    let t = replace_line(EXPERIMENT, "noise_std =", "noise_std = [0.15, -0.1]");
    rejects(&t, "sensor.noise_std", "noise_std = [0.15, -0.1]", "negative");
    let t = replace_line(EXPERIMENT, "cutoff_hz =", "cutoff_hz = 0");
    rejects(&t, "controller.sensor.cutoff_hz", "cutoff_hz = 0", "not > 0");
    let t = replace_line(EXPERIMENT, "keep_axes =", "keep_axes = [false, false]");
    rejects(
        &t,
        "controller.sensor.keep_axes",
        "keep_axes = [false, false]",
        "keeps no axis",
    );
    let t = replace_line(EXPERIMENT, "joints =", "joints = [0.0, 180.0]");
    rejects(&t, "equilibrium.joints", "joints = [0.0, 180.0]", "singular");
    let t = replace_line(EXPERIMENT, "retract =", "retract = 0.05\ncolour = 3");
    rejects(&t, "operator.colour", "colour = 3", "unknown field");
    let t = replace_line(EXPERIMENT, "methods =", "methods = [\"ldmm\", \"xyz\"]");
    rejects(
        &t,
        "controller.methods",
        "methods = [\"ldmm\", \"xyz\"]",
        "unknown method",
    );
}

#[test]
fn the_shipped_file_equals_the_embedded_default() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("paper-experiment.toml");
    std::fs::write(&file, EXPERIMENT).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = impmap(dir.path(), &["experiment", "--out", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = impmap(
        dir.path(),
        &["experiment", file.to_str().unwrap(), "--out", b.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Same seed, same file: the same numbers, bit for bit.
    let (ca, cb) = (
        std::fs::read(a.join("timeseries.csv")).unwrap(),
        std::fs::read(b.join("timeseries.csv")).unwrap(),
    );
    assert!(ca == cb, "runs of the same experiment differ");
}
