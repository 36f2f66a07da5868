//! The summary of a URDF scenario run, `summary.json`: the schema of `docs/results.md`
//! (`provenance`, the setup, `cic`, `models.<SMM|CCT|LDMM>`, `timing`) with the robot named by
//! its URDF, base, tip and joints, and, for pose tasks, rotation errors beside the position
//! errors.

use super::run::ChainOutcome;
use super::scenario::{ChainScenario, TaskGains};
use crate::io::provenance::{InputRecord, LogRecord, Provenance};
use crate::record::FailureRecord;
use crate::simulate::summary::{GainsSummary, TimingSummary};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Duration;

/// The robot of a URDF scenario.
#[derive(Debug, Clone, Serialize)]
pub struct ChainRobotSummary {
    /// The URDF file (as resolved against the scenario's folder), its size and SHA-256.
    pub urdf: LogRecord,
    /// Base link, `null` for the URDF's root.
    pub base: Option<String>,
    /// Tip link.
    pub tip: String,
    /// The moving joints, base to tip.
    pub joints: Vec<String>,
    /// Locked joints and their values [rad or m].
    pub locked: BTreeMap<String, f64>,
    /// The task (`pose`, `position`, `planar`).
    pub task: String,
    /// Number of joints `N`.
    pub n_joints: usize,
    /// Task dimension `M`.
    pub task_dim: usize,
    /// Equilibrium joint positions `θ₀` [rad, or m for prismatic joints].
    pub equilibrium: Vec<f64>,
}

/// Error maxima over one force window.
#[derive(Debug, Clone, Serialize)]
pub struct ChainWindowSummary {
    /// Window start [s].
    pub start: f64,
    /// Window end [s].
    pub end: f64,
    /// `max |p − p_CIC|` over the steps in the window [m].
    pub max_error_norm: f64,
    /// `max |log(R R_CICᵀ)^∨|` [rad] (pose tasks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_rotation_error: Option<f64>,
    /// Per-coordinate maxima `max |eᵢ|` [m], keyed `max_error_x`, … (position and planar tasks).
    #[serde(flatten)]
    pub max_error_axes: BTreeMap<String, f64>,
}

/// One joint model's entry under `models`.
#[derive(Debug, Clone, Serialize)]
pub struct ChainModelSummary {
    /// `max |p − p_CIC|` over every integration step [m].
    pub max_error_norm: f64,
    /// `max |log(R R_CICᵀ)^∨|` over every step [rad] (pose tasks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_rotation_error: Option<f64>,
    /// Per-coordinate maxima `max |eᵢ|` [m], keyed `max_error_x`, … (position and planar tasks).
    #[serde(flatten)]
    pub max_error_axes: BTreeMap<String, f64>,
    /// The same maxima per force window.
    pub windows: Vec<ChainWindowSummary>,
    /// Position error at the last completed step [m].
    pub final_error_norm: f64,
    /// Rotation error at the last completed step [rad] (pose tasks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_rotation_error: Option<f64>,
    /// Smallest singularity measure seen (dimensionless).
    pub min_singularity_measure: f64,
    /// `null`, or when and why the model stopped.
    pub failure: Option<FailureRecord>,
    /// `false` when the CIC reference stopped: every error above is then `null`.
    pub comparable: bool,
}

/// The `cic` entry.
#[derive(Debug, Clone, Serialize)]
pub struct ChainCicSummary {
    /// `max |p_CIC − p₀|` over every step [m].
    pub peak_displacement: f64,
    /// `max |log(R_CIC R₀ᵀ)^∨|` over every step [rad] (pose tasks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rotation: Option<f64>,
    /// `null` unless the reference stopped.
    pub failure: Option<FailureRecord>,
    /// When the reference first left the arm's reach (`|p − o₁|` beyond the longest the chain
    /// can stretch) [s], else `null`: from then on no joint model can follow it.
    pub left_workspace_at: Option<f64>,
    /// When the reference's rotation error `log(R_CIC R₀ᵀ)^∨` first reached π [s], else
    /// `null` (pose tasks only): π is the log map's cut locus, where the rotation vector jumps
    /// from `π u` to `−π u` (so do the rotation columns of `timeseries.csv`) and its derivative
    /// is singular, so rotation errors against the reference, LDMM's included, are no longer
    /// exact from then on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation_reached_pi_at: Option<f64>,
}

/// The null-space gains of a redundant arm, each as rows.
#[derive(Debug, Clone, Serialize)]
pub struct NullSpaceSummary {
    /// `M_n` [kg·m²].
    pub mass: Vec<Vec<f64>>,
    /// `D_n` [N·m·s/rad].
    pub damping: Vec<Vec<f64>>,
    /// `K_n` [N·m/rad].
    pub stiffness: Vec<Vec<f64>>,
}

/// The whole `summary.json` of a URDF scenario.
#[derive(Debug, Clone, Serialize)]
pub struct ChainSummary {
    /// Who produced it, when, from what.
    pub provenance: Provenance,
    /// Scenario name.
    pub scenario: String,
    /// The robot and task.
    pub robot: ChainRobotSummary,
    /// Cartesian impedance gains (`[linear; angular]` for a pose task).
    pub gains: GainsSummary,
    /// Null-space gains (redundant arms), else `null`.
    pub nullspace: Option<NullSpaceSummary>,
    /// Solver name (`ode1` … `ode5`; RKMK on SO(3) for CIC's rotation).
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
    pub cic: ChainCicSummary,
    /// Joint models by upper-case label (`SMM`, `CCT`, `LDMM`).
    pub models: BTreeMap<String, ChainModelSummary>,
    /// Wall times.
    pub timing: TimingSummary,
}

/// Square `n×n` row-major numbers as rows.
fn square_rows(v: &[f64]) -> Vec<Vec<f64>> {
    let n = (v.len() as f64).sqrt().round() as usize;
    v.chunks(n.max(1)).map(<[f64]>::to_vec).collect()
}

fn axes(coords: &[String], values: &[f64]) -> BTreeMap<String, f64> {
    coords
        .iter()
        .zip(values)
        .map(|(c, v)| (format!("max_error_{c}"), *v))
        .collect()
}

/// Builds the summary of `out`, a run of `scn` by `command`; `total` is the wall time so far.
#[must_use]
pub fn build(command: &str, scn: &ChainScenario, out: &ChainOutcome, total: Duration) -> ChainSummary {
    let coords = scn.task.coordinates();
    let models = out
        .models
        .iter()
        .map(|m| {
            let windows = out
                .windows
                .iter()
                .zip(&m.windows)
                .map(|(&(start, end), (p, a, r))| ChainWindowSummary {
                    start,
                    end,
                    max_error_norm: *p,
                    max_rotation_error: *r,
                    max_error_axes: axes(&coords, a),
                })
                .collect();
            let s = ChainModelSummary {
                max_error_norm: m.max_position_error,
                max_rotation_error: m.max_rotation_error,
                max_error_axes: axes(&coords, &m.max_error_abs),
                windows,
                final_error_norm: m.final_position_error,
                final_rotation_error: m.final_rotation_error,
                min_singularity_measure: m.min_singularity_measure,
                failure: m.failure.clone(),
                comparable: out.cic_failure.is_none(),
            };
            let s = if s.comparable {
                s
            } else {
                // Nothing is compared with a reference that stopped: the errors are null.
                let nan = |v: Option<f64>| v.map(|_| f64::NAN);
                let axes = |a: BTreeMap<String, f64>| a.into_keys().map(|k| (k, f64::NAN)).collect();
                ChainModelSummary {
                    max_error_norm: f64::NAN,
                    max_rotation_error: nan(s.max_rotation_error),
                    max_error_axes: axes(s.max_error_axes),
                    windows: s
                        .windows
                        .into_iter()
                        .map(|w| ChainWindowSummary {
                            max_error_norm: f64::NAN,
                            max_rotation_error: nan(w.max_rotation_error),
                            max_error_axes: axes(w.max_error_axes),
                            ..w
                        })
                        .collect(),
                    final_error_norm: f64::NAN,
                    final_rotation_error: nan(s.final_rotation_error),
                    ..s
                }
            };
            (m.method.label().to_string(), s)
        })
        .collect();
    let gains = match &scn.gains {
        TaskGains::Pose(g) => GainsSummary::of(g.impedance()),
        TaskGains::Position(g) => GainsSummary::of(g.impedance()),
        TaskGains::Planar(g) => GainsSummary::of(g.impedance()),
    };
    ChainSummary {
        provenance: Provenance::now(
            command,
            InputRecord {
                kind: "scenario".to_string(),
                file: scn.file.clone(),
                text: scn.toml.clone(),
                log: None,
            },
        ),
        scenario: scn.name.clone(),
        robot: ChainRobotSummary {
            urdf: scn.urdf_record.clone(),
            base: scn.base.clone(),
            tip: scn.tip.clone(),
            joints: scn.chain.joint_names().to_vec(),
            locked: scn.lock.clone(),
            task: scn.task.name().to_string(),
            n_joints: scn.dof(),
            task_dim: scn.task.dim(),
            equilibrium: scn.equilibrium.clone(),
        },
        gains,
        nullspace: scn.nullspace.as_ref().map(|ns| NullSpaceSummary {
            mass: square_rows(&ns.mass),
            damping: square_rows(&ns.damping),
            stiffness: square_rows(&ns.stiffness),
        }),
        solver: scn.solver.name().to_string(),
        step: scn.step,
        steps: out.steps,
        end_time: scn.end_time,
        output_interval: scn.output_interval,
        samples: out.record.rows,
        cic: ChainCicSummary {
            peak_displacement: out.cic_peak_displacement,
            peak_rotation: out.cic_peak_rotation,
            failure: out.cic_failure.clone(),
            left_workspace_at: out.cic_left_workspace,
            rotation_reached_pi_at: out.cic_rotation_reached_pi,
        },
        models,
        timing: TimingSummary {
            integration_seconds: out.integration.as_secs_f64(),
            total_seconds: total.as_secs_f64(),
        },
    }
}
