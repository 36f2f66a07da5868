//! Malformed scenarios: each is rejected with a message naming the file, the 1-based line and
//! the dotted key, exits non-zero, and writes nothing.

use crate::common;
use common::*;

/// One bad-input case: replace the line starting with `from` by `to`, expect an error at the
/// line equal to `at` (default: the first line of `to`) naming `key`, with `says` in the text.
struct Case {
    what: &'static str,
    from: &'static str,
    to: &'static str,
    at: Option<&'static str>,
    key: &'static str,
    says: &'static str,
}

const CASES: &[Case] = &[
    Case {
        what: "non-symmetric mass",
        from: "mass =",
        to: "mass = [[10.0, 1.0], [0.0, 10.0]]",
        at: None,
        key: "gains.mass",
        says: "not symmetric",
    },
    Case {
        what: "mass not positive definite",
        from: "mass =",
        to: "mass = [10.0, -1.0]",
        at: None,
        key: "gains.mass",
        says: "positive definite",
    },
    Case {
        what: "zero mass (singular)",
        from: "mass =",
        to: "mass = [10.0, 0.0]",
        at: None,
        key: "gains.mass",
        says: "positive definite",
    },
    Case {
        what: "indefinite stiffness",
        from: "stiffness =",
        to: "stiffness = [[100.0, 200.0], [200.0, 100.0]]",
        at: None,
        key: "gains.stiffness",
        says: "indefinite",
    },
    Case {
        what: "indefinite damping",
        from: "damping =",
        to: "damping = [100.0, -5.0]",
        at: None,
        key: "gains.damping",
        says: "indefinite",
    },
    Case {
        what: "gain of the wrong shape",
        from: "damping =",
        to: "damping = [1.0, 2.0, 3.0]",
        at: None,
        key: "gains.damping",
        says: "diagonal",
    },
    Case {
        what: "non-finite gain",
        from: "stiffness =",
        to: "stiffness = [nan, 100.0]",
        at: None,
        // The core names the element; the diagonal holds it as its first entry.
        key: "gains.stiffness[0]",
        says: "non-finite",
    },
    Case {
        what: "non-finite amplitude",
        from: "amplitude =",
        to: "amplitude = inf",
        at: None,
        key: "force.segments[0].amplitude",
        says: "finite",
    },
    Case {
        what: "non-finite step",
        from: "step =",
        to: "step = nan",
        at: None,
        key: "simulation.step",
        says: "finite",
    },
    Case {
        what: "zero step",
        from: "step =",
        to: "step = 0.0",
        at: None,
        key: "simulation.step",
        says: "> 0",
    },
    Case {
        what: "negative step",
        from: "step =",
        to: "step = -1e-4",
        at: None,
        key: "simulation.step",
        says: "> 0",
    },
    Case {
        what: "step larger than the end time",
        from: "step =",
        to: "step = 25.0",
        at: None,
        key: "simulation.step",
        says: "larger than end_time",
    },
    Case {
        what: "end time not positive",
        from: "end_time =",
        to: "end_time = 0.0",
        at: None,
        key: "simulation.end_time",
        says: "> 0",
    },
    Case {
        what: "negative link length",
        from: "kind =",
        to: "kind = \"planar-2r\"\nlink_lengths = [0.4, -0.3]",
        at: Some("link_lengths = [0.4, -0.3]"),
        key: "robot.link_lengths",
        says: "> 0",
    },
    Case {
        what: "zero link length",
        from: "kind =",
        to: "kind = \"planar-2r\"\nlink_lengths = [0.0, 0.3]",
        at: Some("link_lengths = [0.0, 0.3]"),
        key: "robot.link_lengths",
        says: "> 0",
    },
    Case {
        what: "planar arm with one link (under-actuated)",
        from: "kind =",
        to: "kind = \"planar\"\nlink_lengths = [0.7]",
        at: Some("link_lengths = [0.7]"),
        key: "robot.link_lengths",
        says: "under-actuated",
    },
    Case {
        what: "redundant planar arm (needs null-space gains)",
        from: "kind =",
        to: "kind = \"planar\"\nlink_lengths = [0.4, 0.3, 0.1]",
        at: Some("link_lengths = [0.4, 0.3, 0.1]"),
        key: "robot.link_lengths",
        says: "null-space gains",
    },
    Case {
        what: "singular equilibrium (stretched out)",
        from: "joints =",
        to: "joints = [30.0, 0.0]",
        at: None,
        key: "equilibrium.joints",
        says: "singular",
    },
    Case {
        what: "unknown angle unit",
        from: "unit =",
        to: "unit = \"grad\"",
        at: None,
        key: "equilibrium.unit",
        says: "\"deg\", \"rad\"",
    },
    Case {
        what: "unknown robot",
        from: "kind =",
        to: "kind = \"puma-560\"",
        at: None,
        key: "robot.kind",
        says: "fum-scara",
    },
    Case {
        what: "unknown method",
        from: "methods =",
        to: "methods = [\"smm\", \"jacobian-transpose\"]",
        at: None,
        key: "simulation.methods",
        says: "\"ldmm\"",
    },
    Case {
        what: "unknown solver",
        from: "solver =",
        to: "solver = \"ode45\"",
        at: None,
        key: "simulation.solver",
        says: "unknown value `ode45`; valid values: \"ode1\" (Euler), \"ode2\" (Heun), \"ode3\" (Bogacki–Shampine), \"ode4\" (RK4), \"ode5\" (Dormand–Prince)",
    },
    Case {
        what: "unknown top-level key",
        from: "name =",
        to: "name = \"paper-simulation\"\ntitle = \"x\"",
        at: Some("title = \"x\""),
        key: "title",
        says: "unknown field",
    },
    Case {
        what: "unknown key in a table",
        from: "stiffness =",
        to: "stiffness = [100.0, 100.0]\ninertia = [1.0, 1.0]",
        at: Some("inertia = [1.0, 1.0]"),
        key: "gains.inertia",
        says: "unknown field",
    },
    Case {
        what: "unknown key in the second segment",
        from: "direction = [-1.0, 0.0]",
        to: "direction = [-1.0, 0.0]\nphase = 0.5",
        at: Some("phase = 0.5"),
        key: "force.segments[1].phase",
        says: "unknown field",
    },
    Case {
        what: "wrong value type",
        from: "step =",
        to: "step = \"fast\"",
        at: None,
        key: "simulation.step",
        says: "invalid type",
    },
    Case {
        what: "unknown pulse shape",
        from: "shape =",
        to: "shape = \"square\"",
        at: None,
        key: "force.segments[0].shape",
        says: "trapezoid",
    },
    Case {
        what: "zero duration",
        from: "duration =",
        to: "duration = 0.0",
        at: None,
        key: "force.segments[0].duration",
        says: "> 0",
    },
    Case {
        what: "zero direction",
        from: "direction =",
        to: "direction = [0.0, 0.0]",
        at: None,
        key: "force.segments[0].direction",
        says: "non-zero",
    },
    Case {
        what: "output interval zero",
        from: "output_interval =",
        to: "output_interval = 0.0",
        at: None,
        key: "simulation.output_interval",
        says: "> 0",
    },
    Case {
        what: "output interval smaller than the step",
        from: "output_interval =",
        to: "output_interval = 5e-5",
        at: None,
        key: "simulation.output_interval",
        says: "smaller than the step",
    },
    Case {
        what: "output interval not a multiple of the step",
        from: "output_interval =",
        to: "output_interval = 0.01005",
        at: None,
        key: "simulation.output_interval",
        says: "whole multiple",
    },
    Case {
        what: "singularity threshold out of range",
        from: "singularity_threshold =",
        to: "singularity_threshold = 1.5",
        at: None,
        key: "simulation.singularity_threshold",
        says: "[0, 1)",
    },
];

#[test]
fn every_bad_input_names_file_line_and_key_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for (i, c) in CASES.iter().enumerate() {
        let text = replace_line(CANONICAL, c.from, c.to);
        let name = format!("case{i}.toml");
        std::fs::write(dir.path().join(&name), &text).unwrap();
        let line = line_of(&text, c.at.unwrap_or(c.to));
        let out_dir = format!("out{i}");
        for args in [
            vec!["check", name.as_str()],
            vec!["simulate", name.as_str(), "--out", out_dir.as_str()],
        ] {
            let o = impmap(dir.path(), &args);
            let err = stderr(&o);
            let want = format!("error: {name}:{line}: `{}`: ", c.key);
            if o.status.success() || !err.contains(&want) || !err.contains(c.says) {
                failures.push(format!(
                    "{} ({}): status {:?}, wanted {want:?} and {:?}; stderr: {err}",
                    c.what, args[0], o.status, c.says
                ));
            }
        }
        if dir.path().join(&out_dir).exists() {
            failures.push(format!("{}: the output folder was created", c.what));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn folded_equilibrium_in_radians_is_singular() {
    let text = replace_line(CANONICAL, "unit =", "unit = \"rad\"");
    let text = replace_line(&text, "joints =", "joints = [0.0, 3.14159]");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "joints = [0.0, 3.14159]",
        "`equilibrium.joints`: the pose is singular",
    );
}

#[test]
fn missing_key_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let text = replace_line(CANONICAL, "damping =", "");
    std::fs::write(dir.path().join("s.toml"), &text).unwrap();
    let o = impmap(dir.path(), &["check", "s.toml"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("`gains.damping`: missing field"), "{err}");
}

#[test]
fn segments_and_csv_together_are_rejected() {
    let text = replace_line(CANONICAL, "[force]", "[force]\ncsv = \"f.csv\"");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "csv = \"f.csv\"",
        "`force.csv`: give either",
    );
}

#[test]
fn missing_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), &["simulate", "nope.toml"]);
    assert!(!o.status.success());
    assert!(stderr(&o).starts_with("error: nope.toml: "), "{}", stderr(&o));
    assert!(!dir.path().join("out").exists());
}
