//! `impmap replay LOG.csv --config <URDF experiment>`: a recorded six-axis sensor log
//! (`t,Fx,Fy,Fz,Mx,My,Mz`, sensor axes about the sensor origin, as the sensor gives them)
//! through the URDF experiment's controller — its mount, tool gravity compensation, bias,
//! filter, dead band and axis selection — and its arm (the ideal plant by default, the file's
//! own on request), beside a CIC twin fed the processed wrench. Extra columns are ignored;
//! `--columns` names the seven read (time, then the six components) by header. `commands.csv`
//! holds every `every`-th cycle (and the last) with the `N` joint commands and the commanded
//! pose; it is streamed, so memory does not grow with the log.

use super::config::ChainExperiment;
use super::run::{Lane, Source};
use super::{ExperimentModelSummary, ExperimentPlantSummary};
use crate::error::{AppError, AppResult};
use crate::output::{write_atomic, Staged};
use crate::provenance::{InputRecord, LogRecord, Provenance};
use crate::summary::TimingSummary;
use impmap::force::SampledForce;
use impmap::mapping::Method;
use impmap::robot::{Chain, Pose, SerialChain, TaskPose};
use impmap::{with_chain, Vector};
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
    let bytes = std::fs::read(path).map_err(|source| AppError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let file = path.display().to_string();
    let record = LogRecord::of(&file, &bytes);
    let text = String::from_utf8(bytes).map_err(|_| AppError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ),
    })?;
    let (log, last_line) = crate::scenario::read_sampled_columns::<6>(
        &text,
        &file,
        columns,
        "time [s], then the wrench in sensor axes: force [N] along x, y, z and moment [N·m] about x, y, z; other columns are ignored",
    )?;
    let t0 = log.times()[0];
    let t: Vec<f64> = log.times().iter().map(|t| t - t0).collect();
    let force = SampledForce::new(t, log.forces().to_vec()).map_err(|e| AppError::Csv {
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

/// The header of `commands.csv` for `n` joints: `t`, the raw reading `Fx_raw … Mz_raw`, the
/// processed wrench `Fx … Mz` (base axes, at the tip), `q<i>_cmd`, `qd<i>_cmd`, `qdd<i>_cmd`,
/// the commanded pose `x_cmd, y_cmd, z_cmd, rx_cmd, ry_cmd, rz_cmd` (position [m], rotation
/// vector [rad]), its error against the twin `ex_cmd … erz_cmd`, the arm's `q<i>`, and the
/// controller's `status` bits, `held` (0/1) and `flags`.
#[must_use]
pub fn command_columns(n: usize) -> Vec<String> {
    let axes = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
    let mut c = vec!["t".to_string()];
    c.extend(axes.iter().map(|a| format!("{a}_raw")));
    c.extend(axes.iter().map(|a| (*a).to_string()));
    for p in ["q", "qd", "qdd"] {
        c.extend((1..=n).map(|i| format!("{p}{i}_cmd")));
    }
    for x in ["x", "y", "z", "rx", "ry", "rz"] {
        c.push(format!("{x}_cmd"));
    }
    for x in ["ex", "ey", "ez", "erx", "ery", "erz"] {
        c.push(format!("{x}_cmd"));
    }
    c.extend((1..=n).map(|i| format!("q{i}")));
    c.extend(["status", "held", "flags"].map(String::from));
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
    /// The method.
    pub method: String,
    /// The arm, as run.
    pub plant: ExperimentPlantSummary,
    /// Control cycles run.
    pub cycles: usize,
    /// First and last log time replayed [s].
    pub t_start: f64,
    /// [s].
    pub t_end: f64,
    /// The last joint command [rad, m].
    pub final_q_cmd: Vec<f64>,
    /// The run's statistics by method label (the same entry as an experiment's).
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

/// The whole command: read the log, run `method` through `exp`'s controller and arm, write
/// `commands.csv` and `summary.json` into `out` as one set; returns the terminal summary.
///
/// # Errors
/// Any read, validation or write error; nothing is written unless the inputs are valid.
pub fn command(
    exp: &ChainExperiment,
    method: Method,
    log_path: &Path,
    out: &Path,
    opts: ReplayOptions<'_>,
    started: Instant,
) -> AppResult<String> {
    let staged = Staged::new(out)?;
    let log = read_log6(log_path, &opts.columns)?;
    let cycles = replay_cycles(exp, &log)?;
    let path = staged.dir().join("commands.csv");
    let mut result: Option<(super::run::LaneStats, Vec<f64>)> = None;
    crate::output::write_atomic_with(&path, ".csv", |tmp| {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
        let io = |source: std::io::Error| AppError::Io {
            path: path.clone(),
            source,
        };
        let r = crate::progress::with_bar(
            cycles as u64,
            &log.file,
            !opts.quiet,
            |p| with_chain!(&exp.chain, c, N => replay_n::<N, _>(exp, c, method, &log, cycles, opts.every, &mut w, p)),
        )?;
        w.flush().map_err(io)?;
        result = Some(r.map_err(io)?);
        Ok(())
    })?;
    let Some((stats, final_q_cmd)) = result else {
        return Err(AppError::Usage(
            "replay: the run produced no result (a defect)".into(),
        ));
    };
    let p = &exp.plant;
    let times = log.force.times();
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
        method: method.label().to_string(),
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
        final_q_cmd,
        models: std::iter::once((method.label().to_string(), ExperimentModelSummary::of(&stats))).collect(),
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
        "replay of {} ({} cycles of {} s) through `{}` ({} joints, {} plant), {}\n",
        log.file,
        cycles,
        exp.control_period(),
        exp.name,
        exp.dof(),
        summary.plant.kind,
        method.label()
    );
    let m = &summary.models[method.label()];
    let _ = writeln!(
        text,
        "max |p_cmd − p_twin| = {} m, max rotation {} rad, max |p − p_cmd| = {} m, peak |f| = {:.2} N, held {} cycles, limited {}, saturated {}",
        crate::table::sci(m.max_error_norm),
        crate::table::sci(m.max_rotation_error),
        crate::table::sci(m.max_tracking_error),
        m.peak_force,
        m.held_cycles,
        m.limited_cycles,
        m.torque_saturated_periods
    );
    let _ = writeln!(text, "wrote {} (commands.csv, summary.json)", out.display());
    Ok(text)
}

/// A pose's six coordinates: position [m], then the rotation vector [rad].
fn coordinates(p: &Pose) -> Vector<6> {
    p.deviation_from(&Pose::origin())
}

/// The replay loop on `N` joints, streaming rows into `w`.
#[allow(clippy::too_many_arguments)]
fn replay_n<const N: usize, W: std::io::Write>(
    exp: &ChainExperiment,
    c: &Chain<N>,
    method: Method,
    log: &Log6,
    cycles: usize,
    every: usize,
    w: &mut W,
    progress: &mut dyn FnMut(u64),
) -> AppResult<std::io::Result<(super::run::LaneStats, Vec<f64>)>> {
    let mut lane = Lane::new(exp, c, method)?;
    let q0 = Vector::<N>::from_column_slice(&exp.equilibrium);
    let x0 = c.pose(&q0);
    let vel_limits: [f64; N] =
        std::array::from_fn(|i| exp.plant.velocity_limits.get(i).copied().unwrap_or(f64::INFINITY));
    let period = exp.control_period();
    let every = every.max(1);
    let mut line = command_columns(N).join(",");
    line.push('\n');
    let mut fmt = ryu::Buffer::new();
    let write = (|| -> std::io::Result<()> {
        w.write_all(line.as_bytes())?;
        for k in 0..cycles {
            if k % 1000 == 0 {
                progress(k as u64);
            }
            lane.step(
                exp,
                c,
                &x0,
                k as f64 * period,
                Source::Log(&log.force),
                &vel_limits,
            );
            if lane.stats.failure.is_some() {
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
            let out = &lane.out;
            put(&mut line, log.t0 + (k + 1) as f64 * period);
            for v in lane.raw.iter().chain(out.force.iter()) {
                put(&mut line, *v);
            }
            for v in out
                .q_cmd
                .iter()
                .chain(out.qd_cmd.iter())
                .chain(out.qdd_cmd.iter())
            {
                put(&mut line, *v);
            }
            let cmd = c.pose(&out.q_cmd);
            for v in coordinates(&cmd).iter() {
                put(&mut line, *v);
            }
            let e: Vector<6> =
                SerialChain::<N, 6>::task_error(c, &cmd, &impmap::law::se3::CicPoseLaw::pose(&lane.y));
            for v in e.iter().chain(lane.arm.state().pos.iter()) {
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
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        progress(cycles as u64);
        Ok(())
    })();
    Ok(write.map(|()| (lane.stats, lane.out.q_cmd.iter().copied().collect())))
}
