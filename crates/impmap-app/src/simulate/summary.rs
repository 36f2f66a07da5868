//! The run summary, `summary.json`, of `impmap paper` and `impmap simulate`.
//!
//! Every command's summary follows one schema, documented in `docs/results.md`: the run's
//! `provenance`, its setup (`gains`, `solver`, `step`, …), the per-method block `models`
//! keyed `SMM`, `CCT`, `LDMM` (and `CIC` in a replay) with the same error keys, and `timing`.
//! This module holds the simulation's summary and the pieces every summary shares.

use crate::io::provenance::{InputRecord, Provenance};
use crate::record::FailureRecord;
use crate::simulate::run::RunOutcome;
use crate::simulate::scenario::{Scenario, ScenarioForce};
use impmap::CartesianImpedance;
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Duration;

/// Error maxima over one force window.
#[derive(Debug, Clone, Serialize)]
pub struct WindowSummary {
    /// Window start [s].
    pub start: f64,
    /// Window end [s].
    pub end: f64,
    /// `max ‖e‖` over the steps in the window [m].
    pub max_error_norm: f64,
    /// `max |e_x|` [m].
    pub max_error_x: f64,
    /// `max |e_y|` [m].
    pub max_error_y: f64,
}

/// One joint model's entry under `models`.
#[derive(Debug, Clone, Serialize)]
pub struct ModelSummary {
    /// `max ‖X − X_CIC‖` over every integration step [m].
    pub max_error_norm: f64,
    /// `max |x − x_CIC|` [m].
    pub max_error_x: f64,
    /// `max |y − y_CIC|` [m].
    pub max_error_y: f64,
    /// The same maxima per force window.
    pub windows: Vec<WindowSummary>,
    /// `‖X − X_CIC‖` at the last completed step [m].
    pub final_error_norm: f64,
    /// Smallest singularity measure seen (dimensionless).
    pub min_singularity_measure: f64,
    /// `None` (null) or when and why the model stopped.
    pub failure: Option<FailureRecord>,
    /// `false` when the CIC reference stopped: nothing can be compared with it, so every
    /// error above is `null`.
    pub comparable: bool,
}

/// The `cic` entry.
#[derive(Debug, Clone, Serialize)]
pub struct CicSummary {
    /// `max ‖X_CIC − X₀‖` over every step [m].
    pub peak_displacement: f64,
    /// `None` (null) unless the reference diverged.
    pub failure: Option<FailureRecord>,
    /// When the reference first left the robot's reachable workspace [s], else `null`: from
    /// then on no joint model can follow it.
    pub left_workspace_at: Option<f64>,
}

/// The `gains` entry: the Cartesian impedance `M_x`, `D_x`, `K_x`, each as rows.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct GainsSummary {
    /// `M_x` [kg].
    pub mass: Vec<Vec<f64>>,
    /// `D_x` [N·s/m].
    pub damping: Vec<Vec<f64>>,
    /// `K_x` [N/m].
    pub stiffness: Vec<Vec<f64>>,
}

impl GainsSummary {
    /// The entry of `g`.
    #[must_use]
    pub fn of<const M: usize>(g: &CartesianImpedance<M>) -> Self {
        Self {
            mass: crate::record::rows(&g.mass),
            damping: crate::record::rows(&g.damping),
            stiffness: crate::record::rows(&g.stiffness),
        }
    }
}

/// The `timing` entry, the same in every summary.
#[derive(Debug, Clone, Serialize)]
pub struct TimingSummary {
    /// Wall time of the integration loop alone [s].
    pub integration_seconds: f64,
    /// Wall time of the command up to this summary [s].
    pub total_seconds: f64,
}

/// The whole `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Who produced it, when, from what.
    pub provenance: Provenance,
    /// Scenario name.
    pub scenario: String,
    /// Robot kind.
    pub robot: String,
    /// Link lengths [m].
    pub link_lengths: Vec<f64>,
    /// Cartesian impedance gains.
    pub gains: GainsSummary,
    /// Solver name (`ode1` … `ode5`).
    pub solver: String,
    /// Step size h [s].
    pub step: f64,
    /// Integration steps taken.
    pub steps: u64,
    /// End time [s].
    pub end_time: f64,
    /// Output interval [s].
    pub output_interval: f64,
    /// Rows of `timeseries.csv`.
    pub samples: usize,
    /// The reference.
    pub cic: CicSummary,
    /// Joint models by upper-case label (`SMM`, `CCT`, `LDMM`).
    pub models: BTreeMap<String, ModelSummary>,
    /// Wall times.
    pub timing: TimingSummary,
}

/// `m` with every error against the (failed) reference replaced by NaN, written as `null`.
fn not_comparable(mut m: ModelSummary) -> ModelSummary {
    m.max_error_norm = f64::NAN;
    m.max_error_x = f64::NAN;
    m.max_error_y = f64::NAN;
    m.final_error_norm = f64::NAN;
    for w in &mut m.windows {
        w.max_error_norm = f64::NAN;
        w.max_error_x = f64::NAN;
        w.max_error_y = f64::NAN;
    }
    m
}

/// Builds the summary of `out`, a run of `scn` by `command` (`paper` or `simulate`); `total`
/// is the wall time so far.
#[must_use]
pub fn build(command: &str, scn: &Scenario, out: &RunOutcome, total: Duration) -> Summary {
    let models = out
        .models
        .iter()
        .map(|m| {
            let s = &m.stats;
            let windows = out
                .windows
                .iter()
                .zip(&s.window_max)
                .map(|(&(start, end), (n, a))| WindowSummary {
                    start,
                    end,
                    max_error_norm: *n,
                    max_error_x: a[0],
                    max_error_y: a[1],
                })
                .collect();
            let summary = ModelSummary {
                max_error_norm: s.max_error_norm,
                max_error_x: s.max_error_abs[0],
                max_error_y: s.max_error_abs[1],
                windows,
                final_error_norm: s.final_error_norm,
                min_singularity_measure: s.min_singularity_measure,
                failure: m.failure.clone(),
                comparable: out.cic_failure.is_none(),
            };
            let summary = if summary.comparable {
                summary
            } else {
                not_comparable(summary)
            };
            (m.method.label().to_string(), summary)
        })
        .collect();
    Summary {
        provenance: Provenance::now(
            command,
            InputRecord {
                kind: "scenario".to_string(),
                file: scn.file.clone(),
                text: scn.toml.clone(),
                log: match &scn.force {
                    ScenarioForce::Log { record, .. } => Some(record.clone()),
                    ScenarioForce::Segments(_) => None,
                },
            },
        ),
        scenario: scn.name.clone(),
        robot: scn.robot_kind.name().to_string(),
        link_lengths: scn.robot.link_lengths().to_vec(),
        gains: GainsSummary::of(scn.gains.impedance()),
        solver: scn.solver.name().to_string(),
        step: scn.step,
        steps: out.steps,
        end_time: scn.end_time,
        output_interval: scn.output_interval,
        samples: out.record.rows,
        cic: CicSummary {
            peak_displacement: out.cic_peak_displacement,
            failure: out.cic_failure.clone(),
            left_workspace_at: out.cic_left_workspace,
        },
        models,
        timing: TimingSummary {
            integration_seconds: out.integration.as_secs_f64(),
            total_seconds: total.as_secs_f64(),
        },
    }
}
