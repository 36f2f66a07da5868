//! The explorer's state as a scenario file that `impmap simulate` accepts and runs to the same
//! summary: every number is written in Rust's shortest round-trip form, so the file holds the
//! exact values the page ran (including a `D_x` computed from a damping ratio).

use crate::state::{effective_gains, validate, State, StateError};
use std::fmt::Write;

/// `x` as a TOML float that reads back as exactly `x`.
#[must_use]
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x.fract() == 0.0 && a < 1e15 {
        format!("{x:.1}")
    } else if (1e-5..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn pair(a: [f64; 2]) -> String {
    format!("[{}, {}]", number(a[0]), number(a[1]))
}

fn gain(m: &[[f64; 2]; 2]) -> String {
    if m[0][1] == 0.0 && m[1][0] == 0.0 {
        pair([m[0][0], m[1][1]])
    } else {
        format!("[{}, {}]", pair(m[0]), pair(m[1]))
    }
}

fn quoted(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// The scenario file of `state`, which must validate.
///
/// # Errors
/// The first offending value of `state` ([`validate`]).
pub fn scenario_toml(state: &State) -> Result<String, StateError> {
    validate(state)?;
    let g = effective_gains(&state.gains)?;
    let rows = |m: &impmap::Matrix<2, 2>| [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]];
    let mut t = String::new();
    let w = &mut t;
    // `write!` to a String cannot fail.
    let _ = writeln!(
        w,
        "# A scenario from the impmap explorer: `impmap simulate FILE` runs the page's four models"
    );
    let _ = writeln!(
        w,
        "# and reproduces its summary. Every key is described in scenarios/paper-simulation.toml."
    );
    let _ = writeln!(w, "name = {}", quoted(crate::run::SCENARIO_NAME));
    let _ = writeln!(w, "description = \"Exported from the impmap explorer.\"\n");
    let _ = writeln!(w, "[robot]");
    let _ = writeln!(w, "kind = {}", quoted(&state.robot.kind));
    if state.robot.kind == "planar-2r" {
        if let Some(ls) = state.robot.link_lengths {
            let _ = writeln!(w, "link_lengths = {}", pair(ls));
        }
    }
    let _ = writeln!(
        w,
        "\n[equilibrium]\nunit = \"deg\"\njoints = {}\n",
        pair(state.equilibrium_deg)
    );
    let _ = writeln!(w, "[gains]");
    let _ = writeln!(w, "mass = {}", gain(&state.gains.mass));
    match state.gains.damping_ratio {
        Some(z) => {
            let _ = writeln!(
                w,
                "# D_x gives every mode of M_x, K_x the damping ratio ζ = {}",
                number(z)
            );
            let _ = writeln!(w, "damping = {}", gain(&rows(g.damping())));
        }
        None => {
            let _ = writeln!(w, "damping = {}", gain(&state.gains.damping));
        }
    }
    let _ = writeln!(w, "stiffness = {}\n", gain(&state.gains.stiffness));
    let _ = writeln!(w, "[force]");
    if state.force.is_empty() {
        let _ = writeln!(w, "segments = []");
    }
    for p in &state.force {
        let _ = writeln!(w, "\n[[force.segments]]");
        let _ = writeln!(w, "shape = {}", quoted(&p.shape));
        let _ = writeln!(w, "start = {}", number(p.start));
        let _ = writeln!(w, "duration = {}", number(p.duration));
        let _ = writeln!(w, "amplitude = {}", number(p.amplitude));
        let _ = writeln!(w, "direction = {}", pair(p.direction));
        if p.shape == "trapezoid" {
            if let Some(r) = p.rise {
                let _ = writeln!(w, "rise = {}", number(r));
            }
        }
    }
    let _ = writeln!(w, "\n[simulation]");
    let _ = writeln!(w, "solver = {}", quoted(&state.solver));
    let _ = writeln!(w, "step = {}", number(state.step));
    let _ = writeln!(w, "end_time = {}", number(state.end_time));
    let _ = writeln!(
        w,
        "# output_interval: the default, 0.01 s rounded to a whole number of steps"
    );
    let _ = writeln!(w, "methods = [\"smm\", \"cct\", \"ldmm\"]");
    let _ = writeln!(
        w,
        "singularity_threshold = {}",
        number(state.singularity_threshold)
    );
    Ok(t)
}
