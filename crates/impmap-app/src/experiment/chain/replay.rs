//! `impmap replay LOG.csv --config <URDF experiment>`: a recorded six-axis sensor log
//! (`t,Fx,Fy,Fz,Mx,My,Mz`, sensor axes about the sensor origin, as the sensor gives them)
//! through the URDF experiment's controller — its mount, tool gravity compensation, bias,
//! filter, dead band and axis selection — and its arm (the ideal plant by default, the file's
//! own on request), beside a CIC twin fed the processed wrench. Each mode given
//! (`--method ldmm,cic`: any of the joint methods and CIC, the controller's Cartesian mode with
//! damped least-squares inverse kinematics) runs on its own arm and twin. A position task is
//! driven by the force part of the wrench only. Extra columns are ignored; `--columns` names
//! the seven read (time, then the six components) by header. `commands.csv` holds every
//! `every`-th cycle (and the last) with the `N` joint commands and the commanded pose or
//! position of each mode; it is streamed, so memory does not grow with the log.

use super::config::ChainExperiment;
use super::run::{lane, mode_label, Lane, LaneStats, Source};
use super::task::{on_task, ExperimentTask, TaskRun};
use super::{ExperimentModelSummary, ExperimentPlantSummary};
use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, Staged};
use crate::io::provenance::{InputRecord, LogRecord, Provenance};
use crate::simulate::chain::scenario::TaskKind;
use crate::simulate::summary::TimingSummary;
use impmap::control::Mode;
use impmap::force::{ForceInput, SampledForce};
use impmap::robot::{Chain, SerialChain};
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::time::Instant;

/// The columns a six-axis log is read from by default.
pub const DEFAULT_COLUMNS: [&str; 7] = ["t", "Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// A six-axis log read for replay, shifted to start at `t = 0`.
#[derive(Debug)]
pub struct Log6 {
    /// The samples `[f; m]` [N, N·m], sensor axes.
    pub force: SampledForce<6>,
    /// Time of the first sample in the file [s].
    pub t0: f64,
    /// The file, as named in messages.
    pub file: String,
    /// 1-based line of the last data row.
    pub last_line: usize,
    /// Its size, line count and SHA-256.
    pub record: LogRecord,
}

/// Reads the six-axis log at `path` from the columns named `columns` (time, then
/// `Fx, Fy, Fz, Mx, My, Mz`, matched case-insensitively by header); every other column is
/// ignored.
///
/// # Errors
/// [`AppError::Io`] when it cannot be read; [`AppError::Csv`] naming the line of a malformed
/// row, or line 1 for a named column missing from the header.
pub fn read_log6(path: &Path, columns: &[&str; 7]) -> AppResult<Log6> {
    let bytes = crate::io::input::read_input(path)?;
    let file = path.display().to_string();
    let record = LogRecord::of(&file, &bytes);
    let text = String::from_utf8(bytes).map_err(|_| AppError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ),
    })?;
    let (log, last_line) = crate::simulate::scenario::read_sampled_columns::<6>(
        &text,
        &file,
        columns,
        crate::simulate::scenario::ForceGaps::Keep,
        "time [s], then the wrench in sensor axes: force [N] along x, y, z and moment [N·m] about x, y, z; other columns are ignored",
    )?;
    let t0 = log.times()[0];
    let t: Vec<f64> = log.times().iter().map(|t| t - t0).collect();
    let force = SampledForce::with_gaps(t, log.forces().to_vec()).map_err(|e| AppError::Csv {
        file: file.clone(),
        line: last_line,
        message: e.to_string(),
    })?;
    Ok(Log6 {
        force,
        t0,
        file,
        last_line,
        record,
    })
}

/// The header of `commands.csv` for `n` joints, a `task` and the modes `labels`: `t`, the raw
/// reading `Fx_raw … Mz_raw`, then for each mode the processed wrench `Fx … Mz` (base axes, at
/// the tip; `Fx, Fy, Fz` for a position task), `q<i>_cmd`, `qd<i>_cmd`, `qdd<i>_cmd`, the
/// commanded pose `x_cmd, y_cmd, z_cmd, rx_cmd, ry_cmd, rz_cmd` (position [m], rotation vector
/// [rad]; `x_cmd, y_cmd, z_cmd` for a position task), its error against the mode's twin
/// `ex_cmd …`, the arm's `q<i>`, and the controller's `status` bits, `held` (0/1) and `flags`.
/// With more than one mode every per-mode column ends in `_<mode>` (`q1_cmd_ldmm`,
/// `x_cmd_cic`, …).
#[must_use]
pub fn command_columns(n: usize, task: TaskKind, labels: &[&str]) -> Vec<String> {
    let axes = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
    let coords = task.coordinates();
    let mut c = vec!["t".to_string()];
    c.extend(axes.iter().map(|a| format!("{a}_raw")));
    for label in labels {
        let mut own: Vec<String> = axes[..task.dim()].iter().map(|a| (*a).to_string()).collect();
        for p in ["q", "qd", "qdd"] {
            own.extend((1..=n).map(|i| format!("{p}{i}_cmd")));
        }
        own.extend(coords.iter().map(|x| format!("{x}_cmd")));
        own.extend(coords.iter().map(|x| format!("e{x}_cmd")));
        own.extend((1..=n).map(|i| format!("q{i}")));
        own.extend(["status", "held", "flags"].map(String::from));
        if labels.len() > 1 {
            let suffix = label.to_lowercase();
            c.extend(own.into_iter().map(|o| format!("{o}_{suffix}")));
        } else {
            c.extend(own);
        }
    }
    c
}

/// The summary of a URDF replay, `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ChainReplaySummary {
    /// Who produced it, when, from what (the experiment file; the log below).
    pub provenance: Provenance,
    /// The log: its file, size and SHA-256.
    pub log: LogRecord,
    /// The experiment whose controller and arm were used.
    pub experiment: String,
    /// The modes, comma-separated upper-case labels (`LDMM`, `LDMM,CIC`).
    pub method: String,
    /// The arm, as run.
    pub plant: ExperimentPlantSummary,
    /// Control cycles run.
    pub cycles: usize,
    /// First and last log time replayed [s].
    pub t_start: f64,
    /// [s].
    pub t_end: f64,
    /// The last joint command of the first mode [rad, m].
    pub final_q_cmd: Vec<f64>,
    /// Each mode's statistics by label (the same entry as an experiment's).
    pub models: std::collections::BTreeMap<String, ExperimentModelSummary>,
    /// Wall times.
    pub timing: TimingSummary,
}

/// Options of [`command`].
#[derive(Debug, Clone, Copy)]
pub struct ReplayOptions<'a> {
    /// Write every `every`-th cycle to `commands.csv` (and the last), `≥ 1`.
    pub every: usize,
    /// The log's seven columns: time, then `Fx, Fy, Fz, Mx, My, Mz` (header names, any case).
    pub columns: [&'a str; 7],
    /// No progress bar.
    pub quiet: bool,
}

/// Control cycles a replay of `log` runs under `exp`: the whole periods the log spans.
///
/// # Errors
/// [`AppError::Csv`] at the log's last row when it spans less than one period or too many.
pub fn replay_cycles(exp: &ChainExperiment, log: &Log6) -> AppResult<usize> {
    let span = log.force.times().last().copied().unwrap_or(0.0);
    let period = exp.control_period();
    let periods = (span / period * (1.0 + 1e-12)).floor();
    let bad = |message: String| AppError::Csv {
        file: log.file.clone(),
        line: log.last_line,
        message,
    };
    if periods.is_nan() || periods > super::config::MAX_CYCLES {
        return Err(bad(format!(
            "the log spans {span} s, {periods:.3e} control periods of {period} s; at most {:.0e} periods can be replayed (split the log)",
            super::config::MAX_CYCLES
        )));
    }
    if periods < 1.0 {
        return Err(bad(format!(
            "the log spans {span} s, less than one control period ({period} s); record at least two samples"
        )));
    }
    Ok(periods as usize)
}

/// What one mode's replay left: its mode, statistics and last joint command.
type ModeResult = (Mode, LaneStats, Vec<f64>);

/// The whole command: read the log, run each of `modes` through `exp`'s controller and its own
/// arm and twin, write `commands.csv` and `summary.json` into `out` as one set; returns the
/// terminal summary (a mode that stopped says when and why) and the exit code
/// ([`crate::verdict::loop_exit_code`]).
///
/// # Errors
/// Any read, validation or write error; nothing is written unless the inputs are valid.
pub fn command(
    exp: &ChainExperiment,
    modes: &[Mode],
    log_path: &Path,
    out: &Path,
    opts: ReplayOptions<'_>,
    started: Instant,
) -> AppResult<(String, u8)> {
    if modes.is_empty() {
        return Err(AppError::Usage("replay: give at least one --method".into()));
    }
    let staged = Staged::new(out)?;
    let log = read_log6(log_path, &opts.columns)?;
    let cycles = replay_cycles(exp, &log)?;
    if let Some(w) = crate::verdict::log_finer_than_period(&log.file, log.force.times(), exp.control_period())
    {
        eprintln!("warning: {w}");
    }
    let path = staged.dir().join("commands.csv");
    let mut result: Option<Vec<ModeResult>> = None;
    crate::io::output::write_atomic_with(&path, ".csv", |tmp| {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
        let io = |source: std::io::Error| AppError::Io {
            path: path.clone(),
            source,
        };
        let r = crate::progress::with_bar(cycles as u64, &log.file, !opts.quiet, |p| {
            on_task(
                exp,
                Replayed {
                    exp,
                    modes,
                    log: &log,
                    cycles,
                    every: opts.every,
                    w: &mut w,
                    progress: p,
                },
            )
        })?;
        w.flush().map_err(io)?;
        result = Some(r.map_err(io)?);
        Ok(())
    })?;
    let Some(runs) = result else {
        return Err(AppError::Usage(
            "replay: the run produced no result (a defect)".into(),
        ));
    };
    let p = &exp.plant;
    let times = log.force.times();
    let labels: Vec<&str> = modes.iter().map(|m| mode_label(*m)).collect();
    let rotation = exp.task == TaskKind::Pose;
    let summary = ChainReplaySummary {
        provenance: Provenance::now(
            "replay",
            InputRecord {
                kind: "experiment".to_string(),
                file: exp.file.clone(),
                text: exp.toml.clone(),
                log: Some(log.record.clone()),
            },
        ),
        log: log.record.clone(),
        experiment: exp.name.clone(),
        method: labels.join(","),
        plant: ExperimentPlantSummary {
            kind: if p.kind == impmap::plant::PlantKind::Ideal {
                "ideal"
            } else {
                "dynamic"
            }
            .to_string(),
            control_period: p.timing.control_period,
            plant_step: p.timing.plant_step,
            solver: p.timing.solver.name().to_string(),
            effort_limits: p.effort_limits.clone(),
            velocity_limits: p.velocity_limits.clone(),
        },
        cycles,
        t_start: log.t0,
        t_end: log.t0
            + times
                .last()
                .copied()
                .unwrap_or(0.0)
                .min(cycles as f64 * exp.control_period()),
        final_q_cmd: runs.first().map(|r| r.2.clone()).unwrap_or_default(),
        models: runs
            .iter()
            .map(|(m, s, _)| {
                (
                    mode_label(*m).to_string(),
                    ExperimentModelSummary::of(s, rotation),
                )
            })
            .collect(),
        timing: TimingSummary {
            integration_seconds: 0.0,
            total_seconds: started.elapsed().as_secs_f64(),
        },
    };
    let mut json =
        serde_json::to_vec_pretty(&summary).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    json.push(b'\n');
    write_atomic(&staged.dir().join("summary.json"), &json)?;
    staged.commit()?;
    let mut text = format!(
        "replay of {} ({} cycles of {} s) through `{}` ({} joints, {} task, {} plant), {}\n",
        log.file,
        cycles,
        exp.control_period(),
        exp.name,
        exp.dof(),
        exp.task.name(),
        summary.plant.kind,
        summary.method
    );
    for label in &labels {
        let m = &summary.models[*label];
        let _ = writeln!(
            text,
            "{label}: max |p_cmd − p_twin| = {} m{}, max |p − p_cmd| = {} m, peak |f| = {:.2} N, held {} cycles, limited {}, saturated {}{}",
            crate::render::text::sci(m.max_error_norm),
            m.max_rotation_error
                .map_or_else(String::new, |r| format!(", max rotation {} rad", crate::render::text::sci(r))),
            crate::render::text::sci(m.max_tracking_error),
            m.peak_force,
            m.held_cycles,
            m.limited_cycles,
            m.torque_saturated_periods,
            m.failure.as_ref().map_or_else(String::new, |f| format!(
                "; stopped at t = {:.4} s: {}",
                log.t0 + f.time,
                f.reason
            ))
        );
    }
    let _ = writeln!(text, "wrote {} (commands.csv, summary.json)", out.display());
    let code = crate::verdict::loop_exit_code(summary.models.values().map(|m| m.failure.as_ref()));
    Ok((text, code))
}

/// The replay loop's arguments, run on the chain and task by [`on_task`].
struct Replayed<'x, W> {
    exp: &'x ChainExperiment,
    modes: &'x [Mode],
    log: &'x Log6,
    cycles: usize,
    every: usize,
    w: &'x mut W,
    progress: &'x mut dyn FnMut(u64),
}

impl<W: std::io::Write> TaskRun for Replayed<'_, W> {
    type Output = std::io::Result<Vec<ModeResult>>;

    fn run<const N: usize, const M: usize, P>(self, c: &Chain<N>) -> AppResult<Self::Output>
    where
        P: ExperimentTask<M>,
        Chain<N>: SerialChain<N, M, Pose = P>,
    {
        replay_n::<N, M, P, W>(self, c)
    }
}

/// The replay loop on `N` joints and the task `P`, streaming rows into `w`: every mode steps
/// each cycle; a mode whose run stopped leaves its cells empty, and the loop ends when every
/// mode has stopped.
fn replay_n<const N: usize, const M: usize, P, W: std::io::Write>(
    a: Replayed<'_, W>,
    c: &Chain<N>,
) -> AppResult<std::io::Result<Vec<ModeResult>>>
where
    P: ExperimentTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    let Replayed {
        exp,
        modes,
        log,
        cycles,
        every,
        w,
        progress,
    } = a;
    let mut lanes: Vec<Lane<'_, N, M, P>> = Vec::with_capacity(modes.len());
    for &m in modes {
        lanes.push(lane(exp, c, m, Source::Log(&log.force))?);
    }
    let period = exp.control_period();
    let every = every.max(1);
    let labels: Vec<&str> = modes.iter().map(|m| mode_label(*m)).collect();
    let mut line = command_columns(N, P::KIND, &labels).join(",");
    line.push('\n');
    // Cells of one mode: processed force, q/qd/qdd commands, pose, error, arm, status.
    let per_mode = M + 3 * N + 2 * M + N + 3;
    let mut fmt = ryu::Buffer::new();
    let write = (|| -> std::io::Result<()> {
        w.write_all(line.as_bytes())?;
        for k in 0..cycles {
            if k % 1000 == 0 {
                progress(k as u64);
            }
            for lane in &mut lanes {
                if lane.failure().is_none() {
                    // A failure stops the lane; it is in the lane's record.
                    let _ = lane.step();
                }
            }
            if lanes.iter().all(|l| l.failure().is_some()) {
                break;
            }
            if !((k + 1) % every == 0 || k + 1 == cycles) {
                continue;
            }
            line.clear();
            let mut put = |line: &mut String, v: f64| {
                if v.is_finite() {
                    line.push_str(fmt.format_finite(v));
                }
                line.push(',');
            };
            put(&mut line, log.t0 + (k + 1) as f64 * period);
            let raw = log.force.force(k as f64 * period);
            for v in &raw {
                put(&mut line, *v);
            }
            for lane in &lanes {
                if lane.failure().is_some() {
                    line.extend(std::iter::repeat_n(',', per_mode));
                    continue;
                }
                let out = lane.output();
                for v in out
                    .force
                    .iter()
                    .chain(out.q_cmd.iter())
                    .chain(out.qd_cmd.iter())
                    .chain(out.qdd_cmd.iter())
                {
                    put(&mut line, *v);
                }
                let cmd = P::of_pose(&c.pose(&out.q_cmd));
                for v in cmd.coordinates().iter() {
                    put(&mut line, *v);
                }
                let e = SerialChain::<N, M>::task_error(c, &cmd, &lane.twin());
                for v in e.iter().chain(lane.arm_state().pos.iter()) {
                    put(&mut line, *v);
                }
                let status = out.status;
                let _ = write!(line, "{},{},", status.bits(), u8::from(status.is_held()));
                for (i, name) in status.names().enumerate() {
                    if i > 0 {
                        line.push('|');
                    }
                    line.push_str(name);
                }
                line.push(',');
            }
            line.pop();
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        progress(cycles as u64);
        Ok(())
    })();
    Ok(write.map(|()| {
        lanes
            .into_iter()
            .map(|l| {
                (
                    l.mode(),
                    LaneStats::of(&l),
                    l.output().q_cmd.iter().copied().collect(),
                )
            })
            .collect()
    }))
}
