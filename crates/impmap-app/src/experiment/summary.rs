//! Statistics of the runs and `summary.json` of `impmap experiment`.
//!
//! ```text
//! {
//!   "experiment": "paper-experiment",
//!   "robot": …, "link_lengths": [0.4, 0.3], "equilibrium_deg": [0, 90],
//!   "gains": { "mass": [[…]], "damping": [[…]], "stiffness": [[…]] },
//!   "plant": { "kind": "dynamic", "position_law": "pd_feedforward",
//!              "natural_frequency": [40, 40], "damping_ratio": [1, 1],
//!              "plant_step": 1e-4, "control_period": 1e-3 },
//!   "push_direction": [0, -1], "cycles": 20000, "end_time": 20,
//!   "methods": { "LDMM": {
//!       "max_error_norm", "max_error_x", "max_error_y":      X(θ) − X_twin       [m]
//!       "max_command_error_norm", "…_x", "…_y":             X(θ_cmd) − X_twin   [m]
//!       "max_off_axis_drift":   max |n·(X(θ) − X₀)|, n ⟂ push                    [m]
//!       "max_push_displacement": max u·(X(θ) − X₀)                               [m]
//!       "peak_force":      max ‖f‖ of the processed force                        [N]
//!       "peak_raw_force":  max ‖w‖ of the raw sensor reading                     [N]
//!       "max_tracking_error": max |θ_cmd − θ| over both joints                   [rad]
//!       "held_cycles", "limited_cycles", "torque_saturated_periods",
//!       "first_hold": null | { "time", "flags": [...] },
//!       "failure": null | { "time", "reason" },
//!       "integration_seconds"
//!     }, … },
//!   "timing": { "integration_seconds": …, "total_seconds": … }
//! }
//! ```
//!
//! Every maximum is taken over every control cycle, not only over the rows of the CSV.

use super::config::Experiment;
use super::run::{mode_label, RunSeries};
use crate::record::FailureRecord;
use impmap::plant::{PlantKind, PositionLaw};
use impmap::Vector;
use serde::Serialize;
use std::collections::BTreeMap;

/// The first held cycle of a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct HoldRecord {
    /// End time of the held cycle [s].
    pub time: f64,
    /// Its flags, snake-case.
    pub flags: Vec<String>,
}

/// Statistics of one run against its CIC twin (see the module docs).
#[derive(Debug, Clone, Serialize)]
pub struct RunStats {
    /// `max ‖X(θ) − X_twin‖` [m].
    pub max_error_norm: f64,
    /// `max |x − x_twin|` [m].
    pub max_error_x: f64,
    /// `max |y − y_twin|` [m].
    pub max_error_y: f64,
    /// `‖X(θ) − X_twin‖` at the last sample [m].
    pub final_error_norm: f64,
    /// `max ‖X_twin − X₀‖`: how far the run's CIC twin moved [m].
    pub twin_peak_displacement: f64,
    /// Smallest singularity measure `|sin θ₂|` of the measured joints.
    pub min_singularity_measure: f64,
    /// `max ‖X(θ_cmd) − X_twin‖` [m]: the mapping's error alone.
    pub max_command_error_norm: f64,
    /// `max |x_cmd − x_twin|` [m].
    pub max_command_error_x: f64,
    /// `max |y_cmd − y_twin|` [m].
    pub max_command_error_y: f64,
    /// `max |n·(X(θ) − X₀)|` across the push [m].
    pub max_off_axis_drift: f64,
    /// `max u·(X(θ) − X₀)` along the push [m].
    pub max_push_displacement: f64,
    /// `max ‖f‖` of the processed force [N].
    pub peak_force: f64,
    /// `max ‖w‖` of the raw reading [N].
    pub peak_raw_force: f64,
    /// `max |θ_cmd − θ|` over both joints [rad].
    pub max_tracking_error: f64,
    /// Held control cycles.
    pub held_cycles: usize,
    /// Velocity- or acceleration-limited cycles.
    pub limited_cycles: usize,
    /// Plant periods with a motor at its torque limit.
    pub torque_saturated_periods: usize,
    /// The first held cycle.
    pub first_hold: Option<HoldRecord>,
    /// When and why the run stopped early.
    pub failure: Option<FailureRecord>,
    /// Wall time of the run's loop [s].
    pub integration_seconds: f64,
}

fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

/// The statistics of `run`, with push direction `u` (unit) and equilibrium `x0` [m].
#[must_use]
pub fn stats(run: &RunSeries, u: &Vector<2>, x0: [f64; 2]) -> RunStats {
    let n = [-u[1], u[0]];
    let mut s = RunStats {
        max_error_norm: 0.0,
        max_error_x: 0.0,
        max_error_y: 0.0,
        final_error_norm: 0.0,
        twin_peak_displacement: 0.0,
        min_singularity_measure: f64::INFINITY,
        max_command_error_norm: 0.0,
        max_command_error_x: 0.0,
        max_command_error_y: 0.0,
        max_off_axis_drift: 0.0,
        max_push_displacement: 0.0,
        peak_force: 0.0,
        peak_raw_force: 0.0,
        max_tracking_error: 0.0,
        held_cycles: run.held_cycles,
        limited_cycles: run.limited_cycles,
        torque_saturated_periods: run.torque_saturated_periods,
        first_hold: run.first_hold.map(|(time, flags)| HoldRecord {
            time,
            flags: flags.names().map(str::to_string).collect(),
        }),
        failure: run.failure.clone(),
        integration_seconds: run.integration.as_secs_f64(),
    };
    // NaN-propagating maximum: a non-finite value makes the statistic non-finite.
    let up = |m: &mut f64, v: f64| {
        if v.is_nan() || v > *m {
            *m = v;
        }
    };
    for i in 0..run.len() {
        let e = run.error(i);
        up(&mut s.max_error_norm, norm(e));
        up(&mut s.max_error_x, e[0].abs());
        up(&mut s.max_error_y, e[1].abs());
        let c = run.command_error(i);
        up(&mut s.max_command_error_norm, norm(c));
        up(&mut s.max_command_error_x, c[0].abs());
        up(&mut s.max_command_error_y, c[1].abs());
        let d = [run.x[i][0] - x0[0], run.x[i][1] - x0[1]];
        up(&mut s.max_off_axis_drift, (n[0] * d[0] + n[1] * d[1]).abs());
        up(&mut s.max_push_displacement, u[0] * d[0] + u[1] * d[1]);
        up(&mut s.peak_force, norm(run.force[i]));
        up(&mut s.peak_raw_force, norm(run.force_raw[i]));
        for j in 0..2 {
            up(&mut s.max_tracking_error, (run.q_cmd[i][j] - run.q[i][j]).abs());
        }
        let w = [run.x_twin[i][0] - x0[0], run.x_twin[i][1] - x0[1]];
        up(&mut s.twin_peak_displacement, norm(w));
        // |det J| / (l₁ l₂) of the planar 2R arm.
        let sing = run.q[i][1].sin().abs();
        if sing.is_nan() || sing < s.min_singularity_measure {
            s.min_singularity_measure = sing;
        }
        s.final_error_norm = norm(e);
    }
    s
}

/// Name of a position law as in experiment files.
#[must_use]
pub fn law_name(law: PositionLaw) -> &'static str {
    match law {
        PositionLaw::ComputedTorque => "computed_torque",
        PositionLaw::PdFeedforward => "pd_feedforward",
        PositionLaw::Pd => "pd",
    }
}

/// Name of a plant kind as in experiment files.
#[must_use]
pub fn plant_name(kind: PlantKind) -> &'static str {
    match kind {
        PlantKind::Dynamic => "dynamic",
        PlantKind::Ideal => "ideal",
    }
}

fn rows(m: &impmap::Matrix<2, 2>) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

/// The `summary.json` value of an experiment and its runs' statistics, with the wall times
/// `integration` (the loops) and `total` [s].
#[must_use]
pub fn summary_json(
    exp: &Experiment,
    runs: &[RunSeries],
    stats: &[RunStats],
    integration: f64,
    total: f64,
) -> serde_json::Value {
    let methods: BTreeMap<&str, &RunStats> = runs
        .iter()
        .zip(stats)
        .map(|(r, s)| (mode_label(r.mode), s))
        .collect();
    let p = &exp.plant;
    let u = exp.hand.direction;
    serde_json::json!({
        "experiment": exp.name,
        "link_lengths": exp.robot.link_lengths(),
        "equilibrium_deg": [exp.equilibrium[0].to_degrees(), exp.equilibrium[1].to_degrees()],
        "gains": {
            "mass": rows(exp.gains.mass()),
            "damping": rows(exp.gains.damping()),
            "stiffness": rows(exp.gains.stiffness()),
        },
        "plant": {
            "kind": plant_name(p.kind),
            "position_law": law_name(p.position.law),
            "natural_frequency": p.position.gains.natural_frequency,
            "damping_ratio": p.position.gains.damping_ratio,
            "plant_step": p.timing.plant_step,
            "control_period": p.timing.control_period,
            "plant_solver": p.timing.solver.name(),
        },
        "controller_solver": exp.controller.solver.name(),
        "push_direction": [u[0], u[1]],
        "cycles": exp.cycles(),
        "end_time": exp.end_time,
        "output_interval": exp.output_interval,
        "methods": methods,
        "timing": {
            "integration_seconds": integration,
            "total_seconds": total,
        },
    })
}
