//! `impmap experiment` on a URDF arm (`[robot] urdf = …`): the admittance controller with a
//! pose or a position task (and null space on a redundant arm) on a simulated arm whose rigid-body dynamics
//! come from the URDF, an operator pushing in 3-D through a simulated six-axis sensor with a
//! tool, each method beside its own CIC twin; the outputs of a URDF simulation
//! (`timeseries.csv`, `summary.json`, figures, `report.html`) and a copy of the input,
//! `experiment.toml`, written as one set.
//!
//! - `config`: the file format and its validation;
//! - `run`: every method's closed loop ([`impmap_sim::chain::ChainLoop`]) in lockstep, streamed;
//! - `task`: the pose and the position task, and the one dispatch on the chain and task;
//! - this file: the command, the summary, the terminal table and the report.

pub mod config;
pub mod replay;
pub mod run;
pub mod task;

use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, Staged};
use crate::io::provenance::{InputRecord, Provenance};
use crate::record::FailureRecord;
use crate::render::figure::Figure;
use crate::render::html::{
    close_page, escape, figure_nav, open_page, provenance_line, read_svgs, sci, REPORT_FILE,
};
use crate::simulate::chain::scenario::TaskKind;
use crate::simulate::chain::summary::{ChainRobotSummary, NullSpaceSummary};
use crate::simulate::summary::{GainsSummary, TimingSummary};
use config::ChainExperiment;
use impmap::plant::PlantKind;
use run::{ExperimentOutcome, LaneStats, Source};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One run's entry under `models` of `summary.json`: the simulation schema's errors (here of
/// the command against the run's own CIC twin) and the experiment's counts.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentModelSummary {
    /// `max |p(θ_cmd) − p_twin|` over every control cycle [m].
    pub max_error_norm: f64,
    /// `max |log(R(θ_cmd) R_twinᵀ)^∨|` [rad]; absent for a position task.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_rotation_error: Option<f64>,
    /// The same at the last cycle [m].
    pub final_error_norm: f64,
    /// [rad]; absent for a position task.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_rotation_error: Option<f64>,
    /// `max |p(θ) − p(θ_cmd)|`: how far the simulated arm lags its command [m].
    pub max_tracking_error: f64,
    /// `max |log(R(θ) R(θ_cmd)ᵀ)^∨|` [rad]; absent for a position task.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_tracking_rotation: Option<f64>,
    /// Largest displacement of the command along the push direction [m].
    pub max_displacement_along_push: f64,
    /// Largest displacement of the command across the push direction [m].
    pub max_off_axis_drift: f64,
    /// Smallest singularity measure of the command (1 at `θ₀`).
    pub min_singularity_measure: f64,
    /// Largest processed force `|f|` [N].
    pub peak_force: f64,
    /// Control cycles the controller held.
    pub held_cycles: u64,
    /// End time [s] and flags of the first held cycle, or `null`.
    pub first_hold: Option<(f64, String)>,
    /// Cycles whose command was velocity- or acceleration-limited.
    pub limited_cycles: u64,
    /// Control periods whose torque was clamped at an effort limit.
    pub torque_saturated_periods: u64,
    /// Control periods that ended with a joint faster than its velocity limit.
    pub velocity_limit_periods: u64,
    /// `null`, or when and why the run stopped.
    pub failure: Option<FailureRecord>,
}

impl ExperimentModelSummary {
    /// The entry of one run's statistics; `rotation` says whether the task has an orientation
    /// (a pose task), else the rotation fields are left out.
    fn of(lane: &LaneStats, rotation: bool) -> Self {
        let (s, e) = (&lane.stats, &lane.stats.events);
        Self {
            max_error_norm: s.max_error_norm,
            max_rotation_error: rotation.then_some(s.max_rotation_error),
            final_error_norm: s.final_error_norm,
            final_rotation_error: rotation.then_some(s.final_rotation_error),
            max_tracking_error: s.max_tracking_error,
            max_tracking_rotation: rotation.then_some(s.max_tracking_rotation),
            max_displacement_along_push: s.max_along,
            max_off_axis_drift: s.max_off_axis,
            min_singularity_measure: s.min_singularity_measure,
            peak_force: s.peak_force,
            held_cycles: e.held_cycles,
            first_hold: e.first_hold.map(|(t, status)| (t, status.to_string())),
            limited_cycles: e.limited_cycles,
            torque_saturated_periods: e.torque_saturated_periods,
            velocity_limit_periods: e.velocity_limit_periods,
            failure: lane.failure.clone(),
        }
    }
}

/// The simulated arm, as run.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentPlantSummary {
    /// `dynamic` or `ideal`.
    pub kind: String,
    /// Control period [s].
    pub control_period: f64,
    /// Plant step [s].
    pub plant_step: f64,
    /// Plant solver.
    pub solver: String,
    /// Effort limits in force [N·m], base to tip.
    pub effort_limits: Vec<f64>,
    /// Velocity limits [rad/s], base to tip.
    pub velocity_limits: Vec<f64>,
}

/// The whole `summary.json` of a URDF experiment.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentSummary {
    /// Who produced it, when, from what.
    pub provenance: Provenance,
    /// Experiment name.
    pub experiment: String,
    /// The robot and task.
    pub robot: ChainRobotSummary,
    /// Cartesian impedance gains `[linear; angular]`.
    pub gains: GainsSummary,
    /// Null-space gains, or `null`.
    pub nullspace: Option<NullSpaceSummary>,
    /// The controller's solver (its twins use it too).
    pub solver: String,
    /// Control cycles per run.
    pub cycles: u64,
    /// End time [s].
    pub end_time: f64,
    /// Output interval [s].
    pub output_interval: f64,
    /// Rows of `timeseries.csv`.
    pub samples: usize,
    /// The simulated arm.
    pub plant: ExperimentPlantSummary,
    /// The run whose twin and processed wrench fill the `cic_*` and `F*` columns of
    /// `timeseries.csv` (each run's errors are against its own twin).
    pub reference_run: String,
    /// Each run by upper-case label (`SMM`, `CCT`, `LDMM`).
    pub models: BTreeMap<String, ExperimentModelSummary>,
    /// Wall times.
    pub timing: TimingSummary,
}

fn summary(
    command: &str,
    exp: &ChainExperiment,
    out: &ExperimentOutcome,
    started: Instant,
) -> ExperimentSummary {
    let g = match &exp.gains {
        crate::simulate::chain::scenario::TaskGains::Pose(g) => GainsSummary::of(g.impedance()),
        crate::simulate::chain::scenario::TaskGains::Position(g) => GainsSummary::of(g.impedance()),
        crate::simulate::chain::scenario::TaskGains::Planar(g) => GainsSummary::of(g.impedance()),
    };
    let rows = |v: &[f64]| -> Vec<Vec<f64>> {
        let n = (v.len() as f64).sqrt().round() as usize;
        v.chunks(n.max(1)).map(<[f64]>::to_vec).collect()
    };
    let p = &exp.plant;
    ExperimentSummary {
        provenance: Provenance::now(
            command,
            InputRecord {
                kind: "experiment".to_string(),
                file: exp.file.clone(),
                text: exp.toml.clone(),
                log: None,
            },
        ),
        experiment: exp.name.clone(),
        robot: ChainRobotSummary {
            urdf: exp.urdf_record.clone(),
            base: exp.base.clone(),
            tip: exp.tip.clone(),
            joints: exp.chain.joint_names().to_vec(),
            locked: exp.lock.clone(),
            task: exp.task.name().to_string(),
            n_joints: exp.dof(),
            task_dim: exp.task.dim(),
            equilibrium: exp.equilibrium.clone(),
        },
        gains: g,
        nullspace: exp.nullspace.as_ref().map(|ns| NullSpaceSummary {
            mass: rows(&ns.mass),
            damping: rows(&ns.damping),
            stiffness: rows(&ns.stiffness),
        }),
        solver: exp.controller.solver.name().to_string(),
        cycles: out.chain.steps,
        end_time: exp.end_time,
        output_interval: exp.output_interval,
        samples: out.chain.record.rows,
        plant: ExperimentPlantSummary {
            kind: plant_kind(p.kind).to_string(),
            control_period: p.timing.control_period,
            plant_step: p.timing.plant_step,
            solver: p.timing.solver.name().to_string(),
            effort_limits: p.effort_limits.clone(),
            velocity_limits: p.velocity_limits.clone(),
        },
        reference_run: out.reference.label().to_string(),
        models: out
            .lanes
            .iter()
            .map(|(m, s)| {
                (
                    m.label().to_string(),
                    ExperimentModelSummary::of(s, exp.task == TaskKind::Pose),
                )
            })
            .collect(),
        timing: TimingSummary {
            integration_seconds: out.chain.integration.as_secs_f64(),
            total_seconds: started.elapsed().as_secs_f64(),
        },
    }
}

fn plant_kind(k: PlantKind) -> &'static str {
    match k {
        PlantKind::Dynamic => "dynamic",
        PlantKind::Ideal => "ideal",
    }
}

/// `impmap experiment` on a URDF arm: runs every method of `exp` and writes
/// `timeseries.csv`, `summary.json`, `experiment.toml`, the figures and `report.html` into
/// `out` as one set; returns the terminal summary and the exit code
/// ([`crate::verdict::loop_exit_code`]: 4 when a run's twin stopped, 3 when a run stopped).
///
/// # Errors
/// Any write or figure error, or a controller or plant that cannot be built; a run that stops
/// early is not an error (it is in the summary and the exit code).
pub fn command(exp: &ChainExperiment, out: &Path, started: Instant, quiet: bool) -> AppResult<(String, u8)> {
    let staged = Staged::new(out)?;
    let dir = staged.dir();
    let cycles = exp.cycles();
    let total = (cycles * exp.methods.len()) as u64;
    let outcome = crate::progress::with_bar(total, &exp.name, !quiet, |p| {
        run::run_streamed(
            exp,
            &exp.methods,
            Source::Operator,
            cycles,
            &dir.join("timeseries.csv"),
            p,
        )
    })?;
    write_atomic(&dir.join("experiment.toml"), exp.toml.as_bytes())?;
    let figures = crate::simulate::chain::figures::write_figures(&outcome.chain, dir)?;
    let s = summary("experiment", exp, &outcome, started);
    let mut json = serde_json::to_vec_pretty(&s).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    json.push(b'\n');
    let svgs = read_svgs(&figures)?;
    let html = report(
        exp,
        &outcome,
        &s,
        &figures,
        &svgs,
        &String::from_utf8_lossy(&json),
    );
    write_atomic(&dir.join(REPORT_FILE), html.as_bytes())?;
    write_atomic(&dir.join("summary.json"), &json)?;
    staged.commit()?;
    let mut text = table(exp, &s);
    let _ = writeln!(
        text,
        "wrote {} (timeseries.csv, summary.json, experiment.toml, {} figures, report.html)",
        out.display(),
        figures.len()
    );
    let code = crate::verdict::loop_exit_code(s.models.values().map(|m| m.failure.as_ref()));
    Ok((text, code))
}

/// The terminal table: one row per run against its own twin.
fn table(exp: &ChainExperiment, s: &ExperimentSummary) -> String {
    let mut out = format!(
        "experiment `{}` ({}): {} joints of {}, {} runs of {} s, control every {} s, {} plant\n\n",
        exp.name,
        exp.file,
        exp.dof(),
        exp.urdf.display(),
        exp.methods.len(),
        exp.end_time,
        exp.control_period(),
        plant_kind(exp.plant.kind),
    );
    let pose = exp.task == TaskKind::Pose;
    let mut header = vec!["method", "max |p_cmd − p_twin| [m]"];
    if pose {
        header.push("max rot. [rad]");
    }
    header.extend([
        "max |p − p_cmd| [m]",
        "off-axis [m]",
        "peak |f| [N]",
        "held",
        "saturated",
        "status",
    ]);
    let mut rows = vec![header.into_iter().map(String::from).collect::<Vec<_>>()];
    for m in &exp.methods {
        let Some(r) = s.models.get(m.label()) else {
            continue;
        };
        let mut row = vec![m.label().to_string(), crate::render::text::sci(r.max_error_norm)];
        if let Some(rot) = r.max_rotation_error {
            row.push(crate::render::text::sci(rot));
        }
        row.extend([
            crate::render::text::sci(r.max_tracking_error),
            crate::render::text::sci(r.max_off_axis_drift),
            format!("{:.2}", r.peak_force),
            r.held_cycles.to_string(),
            r.torque_saturated_periods.to_string(),
            r.failure
                .as_ref()
                .map_or_else(|| "ok".into(), |f| format!("stopped at t = {:.3} s", f.time)),
        ]);
        rows.push(row);
    }
    out.push_str(&crate::render::text::render(&rows, 1));
    out.push_str("each run's command against the CIC response to its own processed wrench\n");
    let _ = writeln!(
        out,
        "wall time: integration {:.3} s, total {:.3} s",
        s.timing.integration_seconds, s.timing.total_seconds
    );
    out
}

/// A one-paragraph description of a valid URDF experiment (for `impmap check`).
#[must_use]
pub fn check_summary(exp: &ChainExperiment) -> String {
    let methods: Vec<&str> = exp.methods.iter().map(|m| m.label()).collect();
    let u = exp.operator.direction;
    let keep = exp.controller.sensor.keep_axes.map_or_else(
        || "all axes".to_string(),
        |k| {
            let names = ["fx", "fy", "fz", "mx", "my", "mz"];
            let kept: Vec<&str> = (0..6).filter(|&i| k[i]).map(|i| names[i]).collect();
            format!("axes {}", kept.join(", "))
        },
    );
    let mut s = format!(
        "OK: {}: URDF experiment `{}`: {} joints of {} from `{}` to `{}`, {} task{}; the admittance controller with {} on the {} plant (control every {} s, plant step {} s), each run beside its own CIC twin; the operator pushes along [{:.3}, {:.3}, {:.3}] through a six-axis sensor ({} kg tool), processing keeps {}; {} s, output every {} s\n",
        exp.file,
        exp.name,
        exp.dof(),
        exp.urdf.display(),
        exp.base.as_deref().unwrap_or("<root>"),
        exp.tip,
        exp.task.name(),
        if exp.nullspace.is_some() { " with null-space impedance" } else { "" },
        methods.join(", "),
        plant_kind(exp.plant.kind),
        exp.control_period(),
        exp.plant.timing.plant_step,
        u[0],
        u[1],
        u[2],
        exp.sensor.tool.mass,
        keep,
        exp.end_time,
        exp.output_interval
    );
    if !exp.description.is_empty() {
        let _ = writeln!(s, "    {}", exp.description);
    }
    s
}

fn report(
    exp: &ChainExperiment,
    out: &ExperimentOutcome,
    s: &ExperimentSummary,
    figures: &[Figure],
    svgs: &[String],
    json: &str,
) -> String {
    let mut h = String::with_capacity(64 * 1024);
    let title = escape(&format!("impmap: experiment {}", s.experiment));
    open_page(&mut h, &title, &title);
    provenance_line(&mut h, &s.provenance);
    let _ = writeln!(
        h,
        "<p class=\"sub\">{} joints ({}) to <code>{}</code> of <code>{}</code>; {} task{}; {} plant, control every {} s; {} output samples{}. Each method runs on its own simulated arm beside its own CIC twin fed that run's processed wrench; the paths show the measured arm, the reference path (CIC) and the <code>cic_*</code> columns are the twin of the {} run; the errors are each command against its own twin.</p>",
        s.robot.n_joints,
        escape(&s.robot.joints.join(", ")),
        escape(&s.robot.tip),
        escape(&exp.urdf.display().to_string()),
        exp.task.name(),
        if exp.task == TaskKind::Position {
            " (the sensor's force drives it; its moments are not part of the task)"
        } else {
            ""
        },
        plant_kind(exp.plant.kind),
        exp.control_period(),
        out.chain.record.rows,
        crate::render::html::thinned(&out.chain.record),
        escape(&s.reference_run),
    );
    figure_nav(&mut h, figures);
    let pose = exp.task == TaskKind::Pose;
    let _ = writeln!(
        h,
        "<h2>Each run against its twin</h2>\n<table><tr><th>method</th><th>max |p<sub>cmd</sub> − p<sub>twin</sub>| [m]</th>{}<th>max |p − p<sub>cmd</sub>| [m]</th><th>off-axis drift [m]</th><th>peak |f| [N]</th><th>held</th><th>limited</th><th>saturated</th><th>status</th></tr>",
        if pose { "<th>max rotation [rad]</th>" } else { "" }
    );
    for m in &exp.methods {
        let Some(r) = s.models.get(m.label()) else {
            continue;
        };
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td>{}<td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td><td>{}</td><td>{}</td>",
            m.label(),
            sci(r.max_error_norm),
            r.max_rotation_error
                .map_or_else(String::new, |v| format!("<td>{}</td>", sci(v))),
            sci(r.max_tracking_error),
            sci(r.max_off_axis_drift),
            r.peak_force,
            r.held_cycles,
            r.limited_cycles,
            r.torque_saturated_periods
        );
        match &r.failure {
            Some(f) => {
                let _ = writeln!(
                    h,
                    "<td class=\"fail\">stopped at t = {:.4} s: {}</td></tr>",
                    f.time,
                    escape(&f.reason)
                );
            }
            None => h.push_str("<td class=\"ok\">ran to the end</td></tr>\n"),
        }
    }
    h.push_str("</table>\n");
    close_page(&mut h, "Experiment", &exp.toml, figures, svgs, json);
    h
}
