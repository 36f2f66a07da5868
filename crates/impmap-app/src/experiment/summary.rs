//! Statistics of the runs and `summary.json` of `impmap experiment`.
//!
//! The summary follows the schema every command shares (`docs/results.md`): `provenance`,
//! the setup (`gains`, `plant`, `solver`, `step`, `control_period`, …), the per-method block
//! `models.<SMM|CCT|LDMM>` ([`RunStats`]: the errors against each run's CIC twin, the command
//! error, drift, force, holds, failure) and `timing`. `methods` (the same block) and
//! `controller_solver` (= `solver`) are deprecated aliases, kept for one release.
//!
//! Every maximum is taken over every control cycle, not only over the rows of the CSV.

use super::config::Experiment;
use super::run::{mode_label, RunSeries};
use crate::io::provenance::{InputRecord, Provenance};
use crate::record::FailureRecord;
use crate::simulate::summary::{GainsSummary, TimingSummary};
use impmap::robot::TaskPose;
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

/// The task deviation `x ⊖ x0` of the planar arm's poses ([`TaskPose::deviation_from`]).
fn deviation(x: [f64; 2], x0: [f64; 2]) -> [f64; 2] {
    let e = Vector::<2>::new(x[0], x[1]).deviation_from(&Vector::<2>::new(x0[0], x0[1]));
    [e[0], e[1]]
}

fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

/// The statistics of `run`, with push direction `u` (unit) and equilibrium `x0` [m].
#[must_use]
pub fn stats(run: &RunSeries, u: &Vector<2>, x0: [f64; 2]) -> RunStats {
    let mut fold = StatsFold::new(u, x0);
    fold.add(run, run.len());
    fold.finish(run)
}

/// [`stats`] over a run handed on in pieces ([`super::run::run_mode_streamed`]): each piece's
/// samples are added in order, and the run's counters are read at the end.
#[derive(Debug, Clone)]
pub struct StatsFold {
    s: RunStats,
    u: [f64; 2],
    x0: [f64; 2],
}

impl StatsFold {
    /// No sample yet; push direction `u` (unit) and equilibrium `x0` [m].
    #[must_use]
    pub fn new(u: &Vector<2>, x0: [f64; 2]) -> Self {
        Self {
            s: RunStats {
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
                held_cycles: 0,
                limited_cycles: 0,
                torque_saturated_periods: 0,
                first_hold: None,
                failure: None,
                integration_seconds: 0.0,
            },
            u: [u[0], u[1]],
            x0,
        }
    }

    /// Adds the first `rows` samples of `run`.
    pub fn add(&mut self, run: &RunSeries, rows: usize) {
        let (u, x0, s) = (self.u, self.x0, &mut self.s);
        let n = [-u[1], u[0]];
        // NaN-propagating maximum: a non-finite value makes the statistic non-finite.
        let up = |m: &mut f64, v: f64| {
            if v.is_nan() || v > *m {
                *m = v;
            }
        };
        for i in 0..rows.min(run.len()) {
            let e = run.error(i);
            up(&mut s.max_error_norm, norm(e));
            up(&mut s.max_error_x, e[0].abs());
            up(&mut s.max_error_y, e[1].abs());
            let c = run.command_error(i);
            up(&mut s.max_command_error_norm, norm(c));
            up(&mut s.max_command_error_x, c[0].abs());
            up(&mut s.max_command_error_y, c[1].abs());
            let d = deviation(run.x[i], x0);
            up(&mut s.max_off_axis_drift, (n[0] * d[0] + n[1] * d[1]).abs());
            up(&mut s.max_push_displacement, u[0] * d[0] + u[1] * d[1]);
            up(&mut s.peak_force, norm(run.force[i]));
            up(&mut s.peak_raw_force, norm(run.force_raw[i]));
            for j in 0..2 {
                up(&mut s.max_tracking_error, (run.q_cmd[i][j] - run.q[i][j]).abs());
            }
            let w = deviation(run.x_twin[i], x0);
            up(&mut s.twin_peak_displacement, norm(w));
            // |det J| / (l₁ l₂) of the planar 2R arm.
            let sing = run.q[i][1].sin().abs();
            if sing.is_nan() || sing < s.min_singularity_measure {
                s.min_singularity_measure = sing;
            }
            s.final_error_norm = norm(e);
        }
    }

    /// The statistics, with the counters, first hold, failure and wall time of `run`.
    #[must_use]
    pub fn finish(self, run: &RunSeries) -> RunStats {
        RunStats {
            held_cycles: run.held_cycles,
            limited_cycles: run.limited_cycles,
            torque_saturated_periods: run.torque_saturated_periods,
            first_hold: run.first_hold.map(|(time, flags)| HoldRecord {
                time,
                flags: flags.names().map(str::to_string).collect(),
            }),
            failure: run.failure.clone(),
            integration_seconds: run.integration.as_secs_f64(),
            ..self.s
        }
    }
}

/// The `plant` entry of an experiment's summary.
#[derive(Debug, Clone, Serialize)]
pub struct PlantSummary {
    /// `dynamic` or `ideal`.
    pub kind: String,
    /// The joint position law.
    pub position_law: String,
    /// Position controller natural frequency per joint [rad/s].
    pub natural_frequency: [f64; 2],
    /// Position controller damping ratio per joint.
    pub damping_ratio: [f64; 2],
    /// Plant integration step [s].
    pub plant_step: f64,
    /// Control period [s].
    pub control_period: f64,
    /// Plant solver.
    pub plant_solver: String,
}

/// The whole `summary.json` of an experiment (see the module docs).
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentSummary {
    /// Who produced it, when, from what.
    pub provenance: Provenance,
    /// Experiment name.
    pub experiment: String,
    /// Link lengths [m].
    pub link_lengths: [f64; 2],
    /// Equilibrium θ₀ [deg].
    pub equilibrium_deg: [f64; 2],
    /// Cartesian impedance gains.
    pub gains: GainsSummary,
    /// The robot under its position controller.
    pub plant: PlantSummary,
    /// Solver of the impedance models (the controller's admittance model and the twin).
    pub solver: String,
    /// Its step, control period / substeps [s].
    pub step: f64,
    /// Control period [s].
    pub control_period: f64,
    /// Push direction u (unit).
    pub push_direction: [f64; 2],
    /// Control cycles per run.
    pub cycles: usize,
    /// End time [s].
    pub end_time: f64,
    /// Output interval of `timeseries.csv` [s].
    pub output_interval: f64,
    /// Each run's statistics by method label.
    pub models: BTreeMap<String, RunStats>,
    /// Wall times.
    pub timing: TimingSummary,
}

impl ExperimentSummary {
    /// The `summary.json` value: the summary plus its deprecated aliases `methods` (=
    /// `models`) and `controller_solver` (= `solver`).
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or_default();
        if let Some(obj) = v.as_object_mut() {
            let models = obj.get("models").cloned().unwrap_or_default();
            obj.insert("methods".to_string(), models);
            obj.insert("controller_solver".to_string(), self.solver.clone().into());
        }
        v
    }
}

/// The summary of an experiment by `command` and its runs' statistics, with the wall times
/// `integration` (the loops) and `total` [s].
#[must_use]
pub fn build(
    command: &str,
    exp: &Experiment,
    runs: &[RunSeries],
    stats: &[RunStats],
    integration: f64,
    total: f64,
) -> ExperimentSummary {
    let models: BTreeMap<String, RunStats> = runs
        .iter()
        .zip(stats)
        .map(|(r, s)| (mode_label(r.mode).to_string(), s.clone()))
        .collect();
    let p = &exp.plant;
    let u = exp.hand.direction;
    ExperimentSummary {
        provenance: Provenance::now(command, experiment_input(exp)),
        experiment: exp.name.clone(),
        link_lengths: *exp.robot.link_lengths(),
        equilibrium_deg: [exp.equilibrium[0].to_degrees(), exp.equilibrium[1].to_degrees()],
        gains: GainsSummary::of(exp.gains.impedance()),
        plant: PlantSummary {
            kind: p.kind.name().to_string(),
            position_law: p.position.law.name().to_string(),
            natural_frequency: p.position.gains.natural_frequency,
            damping_ratio: p.position.gains.damping_ratio,
            plant_step: p.timing.plant_step,
            control_period: p.timing.control_period,
            plant_solver: p.timing.solver.name().to_string(),
        },
        solver: exp.controller.solver.name().to_string(),
        step: model_step(exp),
        control_period: exp.control_period(),
        push_direction: [u[0], u[1]],
        cycles: exp.cycles(),
        end_time: exp.end_time,
        output_interval: exp.output_interval,
        models,
        timing: TimingSummary {
            integration_seconds: integration,
            total_seconds: total,
        },
    }
}

/// Step of the controller's admittance model and of the twin, `control period / substeps` [s].
#[must_use]
pub fn model_step(exp: &Experiment) -> f64 {
    exp.control_period() / exp.controller.substeps as f64
}

/// The `provenance.input` of an experiment file.
#[must_use]
pub fn experiment_input(exp: &Experiment) -> InputRecord {
    InputRecord {
        kind: "experiment".to_string(),
        file: exp.file.clone(),
        text: exp.toml.clone(),
        log: None,
    }
}
