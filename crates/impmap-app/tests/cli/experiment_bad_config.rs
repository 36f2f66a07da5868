//! Invalid experiment files: every error names the file, the line and the dotted key, the
//! command fails, and nothing is written.

use crate::common;
use common::*;

#[test]
fn non_positive_masses() {
    rejects(
        "# link_masses =",
        "link_masses = [7.0, -3.5]",
        // The core checks the plant and names the link; the file lists the links' masses.
        "plant.link_masses[1]",
        "-3.5; must be finite and > 0 [kg]",
    );
    rejects(
        "# link_masses =",
        "link_masses = [0, 3.5]",
        "plant.link_masses[0]",
        "0; must be finite and > 0 [kg]",
    );
    rejects(
        "mass = [25.0, 25.0]",
        "mass = [25.0, 0.0]",
        "gains.mass",
        "positive definite",
    );
}

#[test]
fn negative_friction() {
    rejects(
        "# viscous_friction =",
        "viscous_friction = [0.4, -0.2]",
        "plant.viscous_friction[1]",
        "-0.2; must be finite and >= 0",
    );
    rejects(
        "# coulomb_friction =",
        "coulomb_friction = [-0.5, 0.3]",
        "plant.coulomb_friction[0]",
        "-0.5; must be finite and >= 0",
    );
}

#[test]
fn limits_at_or_below_zero() {
    rejects(
        "# torque_limits =",
        "torque_limits = [40.0, 0.0]",
        "plant.torque_limits[1]",
        "0; must be > 0 [N·m]",
    );
    rejects(
        "max_velocity =",
        "max_velocity = [3.0, -1.0]",
        // The core checks the limits and names the joint's element.
        "controller.limits.max_velocity[1]",
        "joint 2 has limit -1; every limit must be finite and > 0",
    );
    rejects(
        "max_acceleration =",
        "max_acceleration = [0, 100]",
        "controller.limits.max_acceleration[0]",
        "joint 1 has limit 0; every limit must be finite and > 0",
    );
    rejects(
        "max_force =",
        "max_force = 0",
        "controller.sensor.max_force",
        "0 is not a finite force > 0 [N]",
    );
}

#[test]
fn control_period_not_a_multiple_of_the_plant_step() {
    rejects(
        "control_period =",
        "control_period = 1.5e-4",
        "plant.control_period",
        "not an integer multiple",
    );
    rejects(
        "plant_step =",
        "plant_step = -1e-4",
        "plant.plant_step",
        "not > 0",
    );
}

#[test]
fn other_invalid_values_and_unknown_keys() {
    rejects(
        "natural_frequency =",
        "natural_frequency = [4000.0, 40.0]",
        "plant.position_controller.natural_frequency",
        "unstable",
    );
    rejects(
        "law =",
        "law = \"pid\"",
        "plant.position_controller.law",
        "unknown value `pid`; valid values: \"computed_torque\", \"pd_feedforward\", \"pd\"",
    );
    rejects(
        "kind = \"dynamic\"",
        "kind = \"rigid\"",
        "plant.kind",
        "unknown value `rigid`; valid values: \"dynamic\", \"ideal\"",
    );
    rejects(
        "solver = \"ode4\"",
        "solver = \"rk45\"",
        "plant.solver",
        "unknown value `rk45`; valid values: \"ode1\" (Euler)",
    );
    rejects(
        "stiffness = 300.0",
        "stiffness = 0.0",
        "operator.stiffness",
        "not > 0",
    );
    rejects(
        "noise_std =",
        "noise_std = [0.15, -0.1]",
        "sensor.noise_std",
        "negative",
    );
    rejects(
        "cutoff_hz =",
        "cutoff_hz = 0",
        "controller.sensor.cutoff_hz",
        "0 is not a finite frequency > 0 [Hz]",
    );
    rejects(
        "keep_axes =",
        "keep_axes = [false, false]",
        "controller.sensor.keep_axes",
        "keeps no axis",
    );
    rejects(
        "joints =",
        "joints = [0.0, 180.0]",
        "equilibrium.joints",
        "singular",
    );
    rejects(
        "retract =",
        "retract = 0.05\ncolour = 3",
        "operator.colour",
        "unknown field",
    );
    rejects(
        "methods =",
        "methods = [\"ldmm\", \"xyz\"]",
        "controller.methods",
        "unknown value `xyz`; valid values: \"smm\", \"cct\", \"ldmm\"",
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
