//! `impmap replay FORCE.csv`: a recorded raw force log through the admittance controller.
//!
//! The log (`t, Fx, Fy`, the format of [`crate::simulate::scenario::read_force_csv`]; a six-axis log
//! `t,Fx,Fy,Fz,Mx,My,Mz` or any other extra columns are ignored, and `--columns` names the
//! three columns to read) is what a real sensor recorded. It is interpolated linearly at every control tick from its first time to
//! its last and fed, as the raw reading, through the controller of an experiment file (the
//! embedded paper experiment by default: its gains, equilibrium, sensor processing and limits)
//! and a robot — the ideal plant by default, or the file's own plant — so users can see the
//! joint commands a method would have sent, and how far they are from the CIC response to
//! the same processed force, before running it on their robot. The log's force does not act
//! on the simulated arm.
//!
//! Outputs: `commands.csv` (one row per control cycle) and `summary.json`; a summary table on
//! the terminal. Nothing is written unless the log and the experiment file are valid.

use super::config::Experiment;
use super::config::MAX_CYCLES;
use super::run::{mode_label, run_mode, run_mode_streamed, ForceSource, RunSeries};
use super::summary::{experiment_input, model_step, stats, RunStats, StatsFold};
use super::{error_header, error_row};
use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, Staged};
use crate::io::provenance::{LogRecord, Provenance};
use crate::render::text::render;
use crate::simulate::scenario::{read_force_columns, ForceGaps};
use crate::simulate::summary::TimingSummary;
use impmap::control::{Mode, Status};
use impmap::force::SampledForce;
use impmap::Vector;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Columns of `commands.csv`, in order.
pub const COMMAND_COLUMNS: [&str; 24] = [
    "t", "Fx_raw", "Fy_raw", "Fx", "Fy", "q1_cmd", "q2_cmd", "qd1_cmd", "qd2_cmd", "qdd1_cmd", "qdd2_cmd",
    "x_cmd", "y_cmd", "x_twin", "y_twin", "ex_cmd", "ey_cmd", "q1", "q2", "ex", "ey", "status", "held",
    "flags",
];

/// What a replay produced.
#[derive(Debug)]
pub struct Replay {
    /// Time of the log's first sample [s]; the run's `t = 0` is there.
    pub t0: f64,
    /// The run: every sample, or, for a streamed replay, only those not yet written (at least
    /// the last).
    pub series: RunSeries,
    /// Its statistics against the CIC twin, over every cycle.
    pub stats: RunStats,
    /// Control cycles run.
    pub cycles: usize,
}

/// A force log read for replay.
#[derive(Debug)]
pub struct Log {
    /// The samples, shifted to start at `t = 0` [s, N].
    pub force: SampledForce<2>,
    /// Time of the first sample in the file [s].
    pub t0: f64,
    /// The file, as named in messages.
    pub file: String,
    /// 1-based line of the last data row.
    pub last_line: usize,
    /// Its size, line count and SHA-256.
    pub record: LogRecord,
}

/// Reads the log at `path` and shifts it to start at `t = 0`.
///
/// # Errors
/// [`AppError::Io`] when it cannot be read, [`AppError::Csv`] naming the line of a malformed row.
pub fn read_log(path: &Path) -> AppResult<Log> {
    read_log_columns(path, &crate::simulate::scenario::DEFAULT_LOG_COLUMNS)
}

/// [`read_log`] with the columns read as time, x force and y force named (see
/// [`crate::simulate::scenario::read_force_columns`]); every other column is ignored.
///
/// # Errors
/// As [`read_log`], and [`AppError::Csv`] on line 1 for a named column missing from the header.
pub fn read_log_columns(path: &Path, columns: &[&str; 3]) -> AppResult<Log> {
    let bytes = crate::io::input::read_input(path)?;
    let file = path.display().to_string();
    let record = LogRecord::of(&file, &bytes);
    // The message of `std::fs::read_to_string` for the same failure.
    let text = String::from_utf8(bytes).map_err(|_| AppError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ),
    })?;
    let (log, last_line) = read_force_columns(&text, &file, columns, ForceGaps::Keep)?;
    let t0 = log.times()[0];
    let t: Vec<f64> = log.times().iter().map(|t| t - t0).collect();
    let force = SampledForce::with_gaps(t, log.forces().to_vec()).map_err(|e| AppError::Csv {
        file: file.clone(),
        line: last_line,
        message: e.to_string(),
    })?;
    Ok(Log {
        force,
        t0,
        file,
        last_line,
        record,
    })
}

/// Replays `log` through `exp`'s controller in `mode` and `exp`'s robot.
///
/// # Errors
/// [`AppError::Csv`] at the log's last row when it spans less than one control period; core
/// errors only for an experiment that bypassed validation.
pub fn replay(exp: &Experiment, mode: Mode, log: &Log) -> AppResult<Replay> {
    replay_observed(exp, mode, log, &mut |_| {})
}

/// The number of control cycles a replay of `log` under `exp` runs.
///
/// # Errors
/// As [`replay`].
pub fn replay_cycles(exp: &Experiment, log: &Log) -> AppResult<usize> {
    let span = log.force.times().last().copied().unwrap_or(0.0);
    let period = exp.control_period();
    let periods = (span / period * (1.0 + 1e-12)).floor();
    if periods.is_nan() || periods > MAX_CYCLES {
        return Err(AppError::Csv {
            file: log.file.clone(),
            line: log.last_line,
            message: format!(
                "the log spans {span} s, {periods:.3e} control periods of {period} s; at most {MAX_CYCLES:.0e} periods can be replayed (split the log)"
            ),
        });
    }
    let cycles = periods as usize;
    if cycles == 0 {
        return Err(AppError::Csv {
            file: log.file.clone(),
            line: log.last_line,
            message: format!("the log spans {span} s, less than one control period ({period} s); record at least two samples"),
        });
    }
    Ok(cycles)
}

/// [`replay`], calling `progress(control cycles done)` as it goes (out of [`replay_cycles`]).
///
/// # Errors
/// As [`replay`].
pub fn replay_observed(
    exp: &Experiment,
    mode: Mode,
    log: &Log,
    progress: &mut dyn FnMut(u64),
) -> AppResult<Replay> {
    let cycles = replay_cycles(exp, log)?;
    let series = run_mode(exp, mode, ForceSource::Log(&log.force), cycles, progress)?;
    let x0 = series.x_twin[0];
    let stats = stats(&series, &exp.hand.direction, x0);
    Ok(Replay {
        t0: log.t0,
        cycles: series.len().saturating_sub(1),
        series,
        stats,
    })
}

/// Streams `commands.csv` of a replay into `out`: one row per `every` control cycles, the
/// last cycle always included (see [`COMMAND_COLUMNS`]; `t` is the log's own time, `flags` the
/// status names joined by `|`). Numbers are in their shortest round-trip form (`ryu`), empty
/// when not finite; one row is formatted at a time, so memory stays flat.
///
/// # Errors
/// The writer's error.
pub fn write_commands_csv<W: std::io::Write>(r: &Replay, every: usize, out: W) -> std::io::Result<W> {
    let mut w = CommandsWriter::new(out, every, r.t0)?;
    w.rows(&r.series, r.series.len(), true)?;
    Ok(w.out)
}

/// `commands.csv` written a piece at a time ([`write_commands_csv`]'s bytes): the header at
/// once, then the rows of each piece of a streamed run ([`super::run::run_mode_streamed`]),
/// counting cycles across pieces so that every `every`-th cycle and the last are written.
struct CommandsWriter<W: std::io::Write> {
    out: W,
    every: usize,
    t0: f64,
    /// Cycles written or skipped so far: the index of the next piece's first sample.
    done: usize,
    line: String,
    fmt: ryu::Buffer,
}

impl<W: std::io::Write> CommandsWriter<W> {
    fn new(mut out: W, every: usize, t0: f64) -> std::io::Result<Self> {
        let mut line = COMMAND_COLUMNS.join(",");
        line.push('\n');
        out.write_all(line.as_bytes())?;
        Ok(Self {
            out,
            every: every.max(1),
            t0,
            done: 0,
            line,
            fmt: ryu::Buffer::new(),
        })
    }

    /// The first `n` samples of `s`; `last` when the run ends with them (its last sample is
    /// then written whatever `every` says).
    fn rows(&mut self, s: &RunSeries, n: usize, last: bool) -> std::io::Result<()> {
        for i in 0..n.min(s.len()) {
            let g = self.done + i;
            if !(g.is_multiple_of(self.every) || (last && i + 1 == n)) {
                continue;
            }
            self.row(s, i)?;
        }
        self.done += n;
        Ok(())
    }

    fn row(&mut self, s: &RunSeries, i: usize) -> std::io::Result<()> {
        let (line, fmt) = (&mut self.line, &mut self.fmt);
        line.clear();
        let mut put = |line: &mut String, v: f64| {
            if v.is_finite() {
                line.push_str(fmt.format_finite(v));
            }
            line.push(',');
        };
        put(line, self.t0 + s.t[i]);
        for a in [
            s.force_raw[i],
            s.force[i],
            s.q_cmd[i],
            s.qd_cmd[i],
            s.qdd_cmd[i],
            s.x_cmd[i],
            s.x_twin[i],
        ] {
            put(line, a[0]);
            put(line, a[1]);
        }
        for a in [s.command_error(i), s.q[i], s.error(i)] {
            put(line, a[0]);
            put(line, a[1]);
        }
        let bits = s.status[i];
        let status = status_of(bits);
        let _ = write!(line, "{bits},{},", u8::from(status.is_held()));
        for (k, name) in status.names().enumerate() {
            if k > 0 {
                line.push('|');
            }
            line.push_str(name);
        }
        line.push('\n');
        self.out.write_all(line.as_bytes())
    }
}

/// Replays `log` and streams `commands.csv` into `out` as the run goes on: memory stays flat
/// whatever the number of cycles. Returns the replay, whose series holds only the run's last
/// sample, and whose statistics cover every cycle.
fn replay_streamed<W: std::io::Write>(
    exp: &Experiment,
    mode: Mode,
    log: &Log,
    every: usize,
    out: W,
    progress: &mut dyn FnMut(u64),
) -> AppResult<(Replay, std::io::Result<W>)> {
    let cycles = replay_cycles(exp, log)?;
    let mut w = CommandsWriter::new(out, every, log.t0);
    // The twin starts at the equilibrium: the first sample's twin position is X₀.
    let u = exp.hand.direction;
    let mut fold: Option<StatsFold> = None;
    let mut handed = 0;
    let mut take = |s: &RunSeries| {
        let n = s.len() - 1;
        handed += n;
        fold.get_or_insert_with(|| StatsFold::new(&u, s.x_twin[0]))
            .add(s, n);
        let failed = match &mut w {
            Ok(cw) => cw.rows(s, n, false).err(),
            Err(_) => None,
        };
        if let Some(e) = failed {
            w = Err(e);
        }
    };
    let series = run_mode_streamed(
        exp,
        mode,
        ForceSource::Log(&log.force),
        cycles,
        progress,
        &mut take,
    )?;
    let mut fold = fold.unwrap_or_else(|| StatsFold::new(&u, series.x_twin[0]));
    fold.add(&series, series.len());
    let written = w.and_then(|mut w| {
        w.rows(&series, series.len(), true)?;
        Ok(w.out)
    });
    let stats = fold.finish(&series);
    Ok((
        Replay {
            t0: log.t0,
            cycles: handed + series.len().saturating_sub(1),
            series,
            stats,
        },
        written,
    ))
}

/// The status with the given bits.
fn status_of(bits: u16) -> Status {
    let mut s = Status::OK;
    for flag in [
        Status::HELD_WRENCH_NON_FINITE,
        Status::HELD_WRENCH_OVER_LIMIT,
        Status::HELD_Q_MEASURED_NON_FINITE,
        Status::HELD_DT_INVALID,
        Status::HELD_SINGULAR,
        Status::HELD_UNREACHABLE,
        Status::HELD_NUMERICAL,
        Status::SINGULARITY_WARNING,
        Status::VELOCITY_LIMITED,
        Status::ACCELERATION_LIMITED,
        Status::BLENDING_GAINS,
    ] {
        if bits & flag.bits() != 0 {
            s |= flag;
        }
    }
    s
}

/// The whole `summary.json` of a replay (the schema every command shares, see
/// `docs/results.md`): `models` holds one entry, the replayed method's; `stats` is its
/// deprecated alias, kept for one release.
#[derive(Debug, Clone, Serialize)]
pub struct ReplaySummary {
    /// Who produced it, when, from what (the experiment file and the log).
    pub provenance: Provenance,
    /// The log, as named on the command line.
    pub log: String,
    /// Experiment name (its controller and robot).
    pub experiment: String,
    /// The replayed method's label.
    pub method: String,
    /// `ideal` or `dynamic`.
    pub plant: String,
    /// Solver of the impedance models (controller and twin).
    pub solver: String,
    /// Its step [s].
    pub step: f64,
    /// Control period [s].
    pub control_period: f64,
    /// Control cycles replayed.
    pub cycles: usize,
    /// Log time of the first cycle [s].
    pub t_start: f64,
    /// Log time of the last [s].
    pub t_end: f64,
    /// The last joint command [rad].
    pub final_q_cmd: [f64; 2],
    /// `‖X(θ) − X_twin‖` at the end [m].
    pub final_error_norm: f64,
    /// The replayed method's statistics, keyed by its label.
    pub models: BTreeMap<String, RunStats>,
    /// Wall times.
    pub timing: TimingSummary,
}

impl ReplaySummary {
    /// The `summary.json` value: the summary plus the deprecated alias `stats`.
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or_default();
        if let (Some(obj), Some(s)) = (v.as_object_mut(), self.models.values().next()) {
            obj.insert("stats".to_string(), serde_json::to_value(s).unwrap_or_default());
        }
        v
    }
}

/// The summary of replay `r` of `log` through `exp`; `total` is the wall time so far [s].
#[must_use]
pub fn build_summary(exp: &Experiment, r: &Replay, log: &Log, total: f64) -> ReplaySummary {
    let last = r.series.len().saturating_sub(1);
    let v = |a: [f64; 2]| Vector::<2>::new(a[0], a[1]);
    let label = mode_label(r.series.mode).to_string();
    let mut input = experiment_input(exp);
    input.log = Some(log.record.clone());
    ReplaySummary {
        provenance: Provenance::now("replay", input),
        log: log.file.clone(),
        experiment: exp.name.clone(),
        method: label.clone(),
        plant: exp.plant.kind.name().to_string(),
        solver: exp.controller.solver.name().to_string(),
        step: model_step(exp),
        control_period: exp.control_period(),
        cycles: r.cycles,
        t_start: r.t0,
        t_end: r.t0 + r.series.t[last],
        final_q_cmd: r.series.q_cmd[last],
        final_error_norm: v(r.series.error(last)).norm(),
        models: BTreeMap::from([(label, r.stats.clone())]),
        timing: TimingSummary {
            integration_seconds: r.series.integration.as_secs_f64(),
            total_seconds: total,
        },
    }
}

/// The terminal summary of a replay.
#[must_use]
pub fn summary_table(exp: &Experiment, r: &Replay, log_file: &str) -> String {
    let s = &r.stats;
    let last = r.series.len() - 1;
    let mut out = format!(
        "replay of {log_file}: {} cycles of {} s from t = {} s through {} ({} plant)\n\n",
        r.cycles,
        exp.control_period(),
        r.t0,
        mode_label(r.series.mode),
        exp.plant.kind.name(),
    );
    let rows = vec![
        error_header(&[], &["limited"]),
        error_row(&r.series, s, &[], s.limited_cycles.to_string()),
    ];
    out.push_str(&render(&rows, 1));
    let q = r.series.q_cmd[last];
    let _ = writeln!(
        out,
        "final command θ = ({:.6}, {:.6}) rad; errors are against the CIC response to the same processed force",
        q[0], q[1]
    );
    if let Some(h) = &s.first_hold {
        let _ = writeln!(
            out,
            "first held cycle at t = {:.4} s: {}",
            r.t0 + h.time,
            h.flags.join(", ")
        );
    }
    if let Some(f) = &s.failure {
        let _ = writeln!(out, "stopped at t = {:.4} s: {}", r.t0 + f.time, f.reason);
    }
    let _ = writeln!(
        out,
        "wall time: integration {:.3} s",
        r.series.integration.as_secs_f64()
    );
    out
}

/// How `impmap replay` reads its log and writes its rows.
#[derive(Debug, Clone, Copy)]
pub struct ReplayOptions<'a> {
    /// Write every `every`-th control cycle to `commands.csv` (and the last), `≥ 1`.
    pub every: usize,
    /// The log's columns read as time, x force and y force (header names, any case).
    pub columns: [&'a str; 3],
    /// No progress bar.
    pub quiet: bool,
}

/// The whole command: read, validate, run, write `commands.csv` and `summary.json` into `out`
/// as one set ([`Staged`]), return the terminal summary and the exit code
/// ([`crate::verdict::loop_exit_code`]).
///
/// # Errors
/// Any read, validation or write error; nothing is written unless the inputs are valid.
pub fn command(
    exp: &Experiment,
    mode: Mode,
    log_path: &Path,
    out: &Path,
    opts: ReplayOptions<'_>,
    started: Instant,
) -> AppResult<(String, u8)> {
    let ReplayOptions {
        every,
        columns,
        quiet,
    } = opts;
    let columns = &columns;
    // The staging folder first: an output folder that cannot be written fails before the run.
    let staged = Staged::new(out)?;
    let log = read_log_columns(log_path, columns)?;
    let cycles = replay_cycles(exp, &log)?;
    if let Some(w) = crate::verdict::log_finer_than_period(&log.file, log.force.times(), exp.control_period())
    {
        eprintln!("warning: {w}");
    }
    let path = staged.dir().join("commands.csv");
    let mut r = None;
    crate::io::output::write_atomic_with(&path, ".csv", |tmp| {
        let w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
        let (replay, written) = crate::progress::with_bar(cycles as u64, &log.file, !quiet, |p| {
            replay_streamed(exp, mode, &log, every, w, p)
        })?;
        r = Some(replay);
        written
            .and_then(|w| w.into_inner().map_err(std::io::IntoInnerError::into_error))
            .map(|_| ())
            .map_err(|source| AppError::Io {
                path: path.clone(),
                source,
            })
    })?;
    let Some(r) = r else {
        return Err(AppError::Usage(
            "replay: the run produced no result (a defect)".into(),
        ));
    };
    let value = build_summary(exp, &r, &log, started.elapsed().as_secs_f64()).to_json();
    let mut json = serde_json::to_vec_pretty(&value).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    json.push(b'\n');
    write_atomic(&staged.dir().join("summary.json"), &json)?;
    staged.commit()?;
    Ok((
        summary_table(exp, &r, &log.file)
            + &format!("wrote {} (commands.csv, summary.json)\n", out.display()),
        crate::verdict::loop_exit_code([r.stats.failure.as_ref()]),
    ))
}

#[cfg(test)]
mod tests {
    //! The streamed replay writes the bytes and statistics of the whole-run replay while
    //! holding one chunk at a time.

    use super::*;
    use crate::experiment::run::STREAM_CHUNK;
    use impmap::mapping::Method;

    fn log() -> Log {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/example-push.csv");
        read_log(&p).unwrap()
    }

    #[test]
    fn streamed_commands_and_statistics_equal_the_whole_runs() {
        let exp = Experiment::paper().unwrap();
        let log = log();
        let cycles = replay_cycles(&exp, &log).unwrap();
        assert!(
            cycles > 2 * STREAM_CHUNK,
            "the log spans several chunks: {cycles} cycles"
        );
        for mode in [Mode::Joint(Method::Ldmm), Mode::Joint(Method::Smm), Mode::Cic] {
            let whole = replay(&exp, mode, &log).unwrap();
            for every in [1, 7, cycles + 5] {
                let expected = write_commands_csv(&whole, every, Vec::new()).unwrap();
                let (r, written) = replay_streamed(&exp, mode, &log, every, Vec::new(), &mut |_| {}).unwrap();
                let bytes = written.unwrap();
                assert!(
                    bytes == expected,
                    "{mode:?}, every {every}: the streamed file differs"
                );
                assert!(
                    r.series.len() <= STREAM_CHUNK + 1,
                    "{} samples held",
                    r.series.len()
                );
                let (a, b) = (&r.stats, &whole.stats);
                assert_eq!(
                    (
                        a.max_error_norm,
                        a.final_error_norm,
                        a.twin_peak_displacement,
                        a.peak_force
                    ),
                    (
                        b.max_error_norm,
                        b.final_error_norm,
                        b.twin_peak_displacement,
                        b.peak_force
                    )
                );
                assert_eq!(
                    (
                        a.max_tracking_error,
                        a.min_singularity_measure,
                        a.max_push_displacement
                    ),
                    (
                        b.max_tracking_error,
                        b.min_singularity_measure,
                        b.max_push_displacement
                    )
                );
                assert_eq!(
                    (a.held_cycles, a.limited_cycles),
                    (b.held_cycles, b.limited_cycles)
                );
                assert_eq!((r.cycles, whole.cycles), (cycles, cycles));
                let last = whole.series.len() - 1;
                assert_eq!(r.series.q_cmd.last(), Some(&whole.series.q_cmd[last]));
                assert_eq!(r.series.t.last(), Some(&whole.series.t[last]));
            }
        }
    }
}
