//! `timeseries.csv` of `impmap experiment`: one row every output interval.
//!
//! Columns: `t` [s], then for each run, prefixed with its method (`smm_`, `cct_`, `ldmm_`):
//!
//! | column | what | unit |
//! | --- | --- | --- |
//! | `Fx_raw`, `Fy_raw` | raw sensor reading held over the cycle ending at `t` | N |
//! | `Fx`, `Fy` | processed force the controller used over that cycle (axis-selected) | N |
//! | `q1_cmd`, `q2_cmd` | joint position command θ_cmd | rad |
//! | `q1`, `q2` | measured joint positions θ | rad |
//! | `x`, `y` | actual end-effector position X(θ) | m |
//! | `x_twin`, `y_twin` | the run's CIC twin | m |
//! | `ex`, `ey` | actual error X(θ) − X_twin | m |
//! | `ex_cmd`, `ey_cmd` | command-level error X(θ_cmd) − X_twin | m |
//! | `M11` … `M22` | M_θ = Jᵀ M_x J, row-major | kg·m² |
//! | `D11` … `D22` | D_θ, row-major | N·m·s/rad |
//! | `K11` … `K22` | K_θ (SMM, CCT) [N·m/rad]; LDMM: K'_θ = Jᵀ K_x [N], row-major | |
//! | `status` | the controller's status bits of the cycle | – |
//!
//! A run that stopped early has empty cells from then on. Numbers are written in Rust's
//! shortest round-trip form.

use super::run::{mode_name, RunSeries};
use crate::error::{AppError, AppResult};
use crate::simulate::export::{numeric_csv_into, NumericCsv};
use std::path::{Path, PathBuf};

/// Per-run column suffixes, in order.
pub const RUN_COLUMNS: [&str; 29] = [
    "Fx_raw", "Fy_raw", "Fx", "Fy", "q1_cmd", "q2_cmd", "q1", "q2", "x", "y", "x_twin", "y_twin", "ex", "ey",
    "ex_cmd", "ey_cmd", "M11", "M12", "M21", "M22", "D11", "D12", "D21", "D22", "K11", "K12", "K21", "K22",
    "status",
];

/// Writes `timeseries.csv` of `runs` (each with its `[M, D, K]` per sample), every `stride`
/// samples, to `path`, streamed row by row
/// into a temporary file that is renamed into place (whole or not at all): the text is never
/// held in memory.
///
/// # Errors
/// [`AppError::Io`] naming `path`.
pub fn write_timeseries_csv(
    runs: &[(&RunSeries, &[[[f64; 4]; 3]])],
    stride: usize,
    path: &std::path::Path,
) -> AppResult<()> {
    crate::io::output::write_atomic_with(path, ".csv", |tmp| {
        let w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
        let w = timeseries_into(runs, stride, w)?;
        w.into_inner().map(|_| ()).map_err(|e| AppError::Io {
            path: path.to_path_buf(),
            source: e.into_error(),
        })
    })
}

/// Streams `timeseries.csv` of `runs` into `w`.
fn timeseries_into<W: std::io::Write>(
    runs: &[(&RunSeries, &[[[f64; 4]; 3]])],
    stride: usize,
    w: W,
) -> AppResult<W> {
    let rows = runs.iter().map(|(r, _)| r.len()).max().unwrap_or(0);
    let t: &[f64] = runs
        .iter()
        .map(|(r, _)| &r.t[..])
        .max_by_key(|t| t.len())
        .unwrap_or(&[]);
    let width = 1 + RUN_COLUMNS.len() * runs.len();
    let mut header = Vec::with_capacity(width);
    header.push("t".to_string());
    for (r, _) in runs {
        for c in RUN_COLUMNS {
            header.push(format!("{}_{c}", mode_name(r.mode)));
        }
    }
    numeric_csv_into(
        w,
        "timeseries.csv",
        &header,
        (0..rows).step_by(stride.max(1)),
        |i, vals| {
            vals.push(t[i]);
            for (r, imp) in runs {
                if i < r.len() {
                    run_cells(r, i, imp.get(i), vals);
                } else {
                    vals.extend(std::iter::repeat_n(f64::NAN, RUN_COLUMNS.len()));
                }
            }
        },
    )
}

/// Pushes the [`RUN_COLUMNS`] of sample `i` of `r`, whose `[M, D, K]` there is `imp` (`None`:
/// empty cells), into `vals`.
fn run_cells(r: &RunSeries, i: usize, imp: Option<&[[f64; 4]; 3]>, vals: &mut Vec<f64>) {
    vals.extend_from_slice(&r.force_raw[i]);
    vals.extend_from_slice(&r.force[i]);
    vals.extend_from_slice(&r.q_cmd[i]);
    vals.extend_from_slice(&r.q[i]);
    vals.extend_from_slice(&r.x[i]);
    vals.extend_from_slice(&r.x_twin[i]);
    vals.extend_from_slice(&r.error(i));
    vals.extend_from_slice(&r.command_error(i));
    match imp {
        Some(m) => {
            for a in m {
                vals.extend_from_slice(a);
            }
        }
        None => vals.extend(std::iter::repeat_n(f64::NAN, 12)),
    }
    vals.push(f64::from(r.status[i]));
}

type PartCsv = NumericCsv<std::io::BufWriter<tempfile::NamedTempFile>>;

/// `timeseries.csv` written while the runs go on, so that memory stays flat whatever their
/// length. The methods run one after another, so each run's columns go to a temporary file of
/// their own as its samples come ([`TimeseriesParts::begin_run`], [`RunPart::take`]); at the
/// end, [`TimeseriesParts::finish`] joins them line by line, side by side, into `path` (a
/// temporary file renamed into place: whole or not at all). The bytes are those of
/// [`write_timeseries_csv`] on the whole runs.
pub struct TimeseriesParts {
    path: PathBuf,
    stride: usize,
    parts: Vec<(tempfile::NamedTempFile, usize)>,
}

/// The columns of one run being written ([`TimeseriesParts::begin_run`]).
pub struct RunPart {
    csv: PartCsv,
    /// Samples handed in so far (the run's index of the next one).
    seen: usize,
    /// Rows written.
    rows: usize,
}

impl TimeseriesParts {
    /// A `timeseries.csv` to be written to `path`, one row every `stride` samples.
    #[must_use]
    pub fn new(path: &Path, stride: usize) -> Self {
        Self {
            path: path.to_path_buf(),
            stride: stride.max(1),
            parts: Vec::new(),
        }
    }

    /// Starts the columns of the next run, of `mode`.
    ///
    /// # Errors
    /// [`AppError::Io`] naming the output when its temporary file cannot be created.
    pub fn begin_run(&self, mode: impmap::control::Mode) -> AppResult<RunPart> {
        let tmp = crate::io::output::temp_beside(&self.path, ".part")?;
        let w = std::io::BufWriter::with_capacity(1 << 16, tmp);
        let mut header = Vec::with_capacity(1 + RUN_COLUMNS.len());
        header.push("t".to_string());
        header.extend(RUN_COLUMNS.iter().map(|c| format!("{}_{c}", mode_name(mode))));
        Ok(RunPart {
            csv: NumericCsv::new(w, "timeseries.csv", &header)?,
            seen: 0,
            rows: 0,
        })
    }

    /// Ends a run's columns.
    ///
    /// # Errors
    /// [`AppError::Io`] when they cannot be flushed.
    pub fn end_run(&mut self, part: RunPart) -> AppResult<()> {
        let w = part.csv.finish()?;
        let tmp = w.into_inner().map_err(|e| self.io(e.into_error()))?;
        self.parts.push((tmp, part.rows));
        Ok(())
    }

    fn io(&self, source: std::io::Error) -> AppError {
        AppError::Io {
            path: self.path.clone(),
            source,
        }
    }

    /// Joins the runs' columns into `path`: `t` (of the longest run), then each run's
    /// columns, empty where a run has stopped.
    ///
    /// # Errors
    /// [`AppError::Io`] naming `path`.
    pub fn finish(self) -> AppResult<()> {
        use std::io::{BufRead, Write};
        let rows = self.parts.iter().map(|p| p.1).max().unwrap_or(0);
        let mut readers = Vec::with_capacity(self.parts.len());
        for (tmp, _) in &self.parts {
            let f = tmp.reopen().map_err(|e| self.io(e))?;
            readers.push(std::io::BufReader::with_capacity(1 << 16, f));
        }
        let empty = ",".repeat(RUN_COLUMNS.len() - 1);
        let path = self.path.clone();
        crate::io::output::write_atomic_with(&path, ".csv", |tmp| {
            let mut w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
            let mut line = Vec::with_capacity(1024);
            let mut out = Vec::with_capacity(4096);
            // The header, then every row; `rows + 1` lines in all.
            for _ in 0..=rows {
                out.clear();
                let mut have_t = false;
                for (k, r) in readers.iter_mut().enumerate() {
                    line.clear();
                    let n = r.read_until(b'\n', &mut line).map_err(|e| self.io(e))?;
                    while line.last().is_some_and(|b| *b == b'\n' || *b == b'\r') {
                        line.pop();
                    }
                    if n == 0 {
                        // This run stopped before `row`: its cells are empty.
                        if !have_t {
                            continue;
                        }
                        out.push(b',');
                        out.extend_from_slice(empty.as_bytes());
                        continue;
                    }
                    let comma = line.iter().position(|b| *b == b',').unwrap_or(line.len());
                    if !have_t {
                        // The earlier runs, stopped already, get their empty cells after `t`.
                        out.extend_from_slice(&line[..comma]);
                        for _ in 0..k {
                            out.push(b',');
                            out.extend_from_slice(empty.as_bytes());
                        }
                        have_t = true;
                    }
                    out.extend_from_slice(&line[comma..]);
                }
                out.push(b'\n');
                w.write_all(&out).map_err(|e| self.io(e))?;
            }
            w.flush().map_err(|e| self.io(e))
        })
    }
}

impl RunPart {
    /// Writes the rows among the first `n` samples of `r` (a streamed run's record, whose
    /// first sample is the run's sample [`RunPart::seen`]) that fall on the stride, with each
    /// written row's `[M, D, K]` from `imp(r, i)`; `stride` as given to [`TimeseriesParts::new`].
    ///
    /// # Errors
    /// [`AppError::Usage`] naming `timeseries.csv` when the row cannot be written.
    pub fn take(
        &mut self,
        r: &RunSeries,
        n: usize,
        stride: usize,
        mut imp: impl FnMut(&RunSeries, usize) -> Option<[[f64; 4]; 3]>,
    ) -> AppResult<()> {
        for i in 0..n.min(r.len()) {
            if (self.seen + i).is_multiple_of(stride.max(1)) {
                let m = imp(r, i);
                self.csv.row(|vals| {
                    vals.push(r.t[i]);
                    run_cells(r, i, m.as_ref(), vals);
                })?;
                self.rows += 1;
            }
        }
        self.seen += n.min(r.len());
        Ok(())
    }

    /// Samples handed in so far.
    #[must_use]
    pub fn seen(&self) -> usize {
        self.seen
    }
}

impl TimeseriesParts {
    /// The stride given to [`TimeseriesParts::new`].
    #[must_use]
    pub fn stride(&self) -> usize {
        self.stride
    }
}
