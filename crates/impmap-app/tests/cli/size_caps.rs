//! Files asking for more work or output than a run can hold are rejected up front, at the key
//! to change: at most 1e9 plant steps per experiment run (`plant.plant_step`), at most 1e7
//! control cycles per run (`run.end_time`), and at most 1e6 rows of `timeseries.csv`
//! (`simulation.output_interval`, `run.output_interval`); just inside the limits is accepted.

use crate::common;
use common::*;

#[test]
fn a_tiny_plant_step_is_too_many_plant_steps() {
    // 20 s at 1 kHz with 1e6 plant steps per period: 2e10 plant steps per run.
    rejects(
        "plant_step = 1e-4",
        "plant_step = 1e-9",
        "plant.plant_step",
        "2.000e10 plant steps per run is too many; at most 1e9",
    );
    // Also with a shorter run that stays under the cycle limit.
    let short = replace_line(EXPERIMENT, "end_time = 20.0", "end_time = 2.0");
    let text = replace_line(&short, "plant_step = 1e-4", "plant_step = 1e-9");
    fails_at(
        "e.toml",
        &text,
        &["experiment", "e.toml", "--out", "o"],
        "plant_step = 1e-9",
        "`plant.plant_step`: run.end_time / plant_step = 2.000e9 plant steps",
    );
}

#[test]
fn too_many_control_cycles_name_the_end_time() {
    // 2e4 s at 1 kHz: 2e7 cycles.
    rejects(
        "end_time = 20.0",
        "end_time = 20000.0",
        "run.end_time",
        "expected 1 to 1e7 periods",
    );
}

#[test]
fn too_many_experiment_rows_name_the_output_interval() {
    // 2000 s at 1 kHz (2e6 cycles, 2e7 plant steps) with a row every cycle: 2e6 + 1 rows.
    let long = replace_line(EXPERIMENT, "end_time = 20.0", "end_time = 2000.0");
    let text = replace_line(&long, "output_interval = 0.01", "output_interval = 0.001");
    fails_at(
        "e.toml",
        &text,
        &["experiment", "e.toml", "--out", "o"],
        "output_interval = 0.001",
        "`run.output_interval`: an output every 0.001 s over 2000 s is 2.000e6 rows of timeseries.csv; at most 1e6",
    );
}

#[test]
fn too_many_simulation_rows_name_the_output_interval() {
    // 200 s with h = 1e-4 (2e6 steps, under the step limit) and a row every step.
    let long = replace_line(CANONICAL, "end_time = 20.0", "end_time = 200.0");
    let text = replace_line(&long, "output_interval = 0.01", "output_interval = 1e-4");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "output_interval = 1e-4",
        "`simulation.output_interval`: an output every 0.0001 s over 200.0 s is 2.000e6 rows",
    );
    // Without the key, the default interval (0.01 s) is what is too fine: located at end_time.
    let long = replace_line(CANONICAL, "end_time = 20.0", "end_time = 20000.0");
    let long = replace_line(&long, "step = 1e-4", "step = 1e-2");
    let text = replace_line(&long, "output_interval = 0.01", "");
    fails_at(
        "s.toml",
        &text,
        &["check", "s.toml"],
        "end_time = 20000.0",
        "`simulation.output_interval`: an output every 0.01 s over 20000.0 s is 2.000e6 rows",
    );
}

#[test]
fn just_inside_the_limits_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    // 1e6 - 1 intervals of 0.01 s: 1e6 rows exactly.
    let long = replace_line(CANONICAL, "end_time = 20.0", "end_time = 9999.99");
    let text = replace_line(&long, "step = 1e-4", "step = 1e-2");
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let o = impmap(dir.path(), &["check", "s.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("(999999 steps)"), "{}", stdout(&o));
}

/// The value a message suggests, written in place of the refused one.
fn suggested(err: &str, after: &str) -> String {
    let rest = &err[err.find(after).unwrap_or_else(|| panic!("no {after:?} in {err}")) + after.len()..];
    rest.split_whitespace()
        .next()
        .unwrap()
        .trim_end_matches([',', ';'])
        .to_string()
}

/// Every value a message suggests is itself accepted: the plant step, the simulation's and
/// the experiment's output intervals.
#[test]
fn suggested_values_are_valid() {
    let dir = tempfile::tempdir().unwrap();
    let run = |file: &str, text: &str, args: &[&str]| {
        std::fs::write(dir.path().join(file), text).unwrap();
        impmap(dir.path(), args)
    };
    // The plant step: 2e10 plant steps refused, the suggestion divides the control period.
    let bad = replace_line(EXPERIMENT, "plant_step = 1e-4", "plant_step = 1e-9");
    let o = run("e.toml", &bad, &["check", "e.toml"]);
    let h = suggested(&stderr(&o), "choose plant_step = ");
    let ok = replace_line(EXPERIMENT, "plant_step = 1e-4", &format!("plant_step = {h}"));
    let o = run("e.toml", &ok, &["check", "e.toml"]);
    assert!(o.status.success(), "suggested plant_step = {h}: {}", stderr(&o));
    // The simulation's output interval, for too many rows and for a non-multiple of h.
    for (line, after) in [
        ("output_interval = 1e-4", "choose output_interval >= "),
        ("output_interval = 0.00015", "try "),
    ] {
        let t = replace_line(CANONICAL, "end_time =", "end_time = 200.0");
        let t = replace_line(&t, "output_interval =", line);
        let o = run("s.toml", &t, &["check", "s.toml"]);
        assert!(!o.status.success(), "{line} accepted");
        let v = suggested(&stderr(&o), after);
        let t = replace_line(&t, "output_interval =", &format!("output_interval = {v}"));
        let o = run("s.toml", &t, &["check", "s.toml"]);
        assert!(
            o.status.success(),
            "suggested output_interval = {v}: {}",
            stderr(&o)
        );
    }
    // The experiment's output interval.
    let t = replace_line(EXPERIMENT, "output_interval =", "output_interval = 0.0015");
    let o = run("e.toml", &t, &["check", "e.toml"]);
    let v = suggested(&stderr(&o), "try ");
    let t = replace_line(EXPERIMENT, "output_interval =", &format!("output_interval = {v}"));
    let o = run("e.toml", &t, &["check", "e.toml"]);
    assert!(
        o.status.success(),
        "suggested output_interval = {v}: {}",
        stderr(&o)
    );
}
