//! `sweep.csv`, one row per runnable cell, and the partial-results file of an interrupted
//! sweep; both written and read back losslessly (numbers in shortest round-trip form, `ryu`),
//! so a resumed or merged sweep renders exactly what one uninterrupted run renders.
//!
//! Columns: `cell, pose, q1_deg, q2_deg, x, y, amplitude, direction_deg, gains_scale, step`
//! (the cell's parameters: equilibrium joint angles [deg] and tip position [m], force peak
//! [N] and direction [deg from +x], gain scale, solver step [s]), then the reference's
//! `cic_peak_displacement` [m], `cic_left_workspace` [s], `cic_failure_time` [s],
//! `cic_failure_reason`, then for each joint model `<m>` of the scenario: `<m>_max_error`
//! [m], `<m>_final_error` [m], `<m>_failure_time` [s], `<m>_failure_reason`,
//! `<m>_min_singularity` (|sin θ₂|) and `<m>_equilibrium` (`yes`/`no`). Empty cells mean
//! "none" (no failure).

use super::run::{CellResult, ModelCell};
use super::spec::{Cell, Sweep};
use super::Job;
use crate::error::{AppError, AppResult};
use crate::record::FailureRecord;
use impmap::mapping::Method;

/// File name of the table in the output folder.
pub const CSV_FILE: &str = "sweep.csv";
/// File name of the partial results of an interrupted sweep, in the output folder.
pub const PARTIAL_FILE: &str = "sweep.partial.csv";

/// Prefix of the first line of [`PARTIAL_FILE`], before the sweep's SHA-256 and shard.
const PARTIAL_TAG: &str = "# impmap sweep partial results:";

/// The parameter columns.
const PARAMS: [&str; 10] = [
    "cell",
    "pose",
    "q1_deg",
    "q2_deg",
    "x",
    "y",
    "amplitude",
    "direction_deg",
    "gains_scale",
    "step",
];
/// The reference's columns.
const CIC: [&str; 4] = [
    "cic_peak_displacement",
    "cic_left_workspace",
    "cic_failure_time",
    "cic_failure_reason",
];
/// The columns of each joint model, after its `<name>_` prefix.
const MODEL: [&str; 6] = [
    "max_error",
    "final_error",
    "failure_time",
    "failure_reason",
    "min_singularity",
    "equilibrium",
];

/// The header of `sweep.csv` for the models `methods`.
#[must_use]
pub fn header(methods: &[Method]) -> Vec<String> {
    let mut h: Vec<String> = PARAMS.iter().chain(&CIC).map(|s| (*s).to_string()).collect();
    for m in methods {
        h.extend(MODEL.iter().map(|c| format!("{}_{c}", m.name())));
    }
    h
}

/// `v` in shortest round-trip form.
pub(crate) fn num(v: f64) -> String {
    ryu::Buffer::new().format(v).to_string()
}

/// `v` in shortest round-trip form, empty for `None`.
pub(crate) fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, num)
}

/// The row of `cell` with its result.
pub(crate) fn planar_row(sweep: &Sweep, cell: &Cell, r: &CellResult) -> Vec<String> {
    let mut out = vec![
        cell.index.to_string(),
        cell.pose.to_string(),
        num(cell.q[0].to_degrees()),
        num(cell.q[1].to_degrees()),
        num(cell.x[0]),
        num(cell.x[1]),
        num(sweep.amplitude_of(cell)),
        num(sweep.direction_of(cell)),
        num(sweep.gains_scale[cell.gains_scale]),
        num(sweep.steps[cell.step]),
        num(r.cic_peak_displacement),
        opt(r.cic_left_workspace),
        opt(r.cic_failure.as_ref().map(|f| f.time)),
        r.cic_failure
            .as_ref()
            .map_or_else(String::new, |f| f.reason.clone()),
    ];
    for m in &r.models {
        out.extend([
            num(m.max_error),
            num(m.final_error),
            opt(m.failure.as_ref().map(|f| f.time)),
            m.failure.as_ref().map_or_else(String::new, |f| f.reason.clone()),
            num(m.min_singularity),
            if m.equilibrium { "yes" } else { "no" }.to_string(),
        ]);
    }
    out
}

/// The CSV text of the finished cells `results` (by cell index; `None` = not run) of any
/// kind of sweep `job`, in cell order, after the optional first line `preamble`.
///
/// # Errors
/// [`AppError::Output`] if the CSV writer fails (it writes to memory).
pub fn render<J: Job>(
    job: &J,
    cells: &[J::Cell],
    results: &[Option<J::Result>],
    preamble: Option<&str>,
) -> AppResult<Vec<u8>> {
    let mut buf = Vec::new();
    if let Some(p) = preamble {
        buf.extend_from_slice(p.as_bytes());
        buf.push(b'\n');
    }
    let mut w = csv::WriterBuilder::new().from_writer(buf);
    let err = |e: csv::Error| AppError::Output(format!("sweep.csv: {e}"));
    w.write_record(job.header()).map_err(err)?;
    for (cell, r) in cells.iter().zip(results) {
        if let Some(r) = r {
            w.write_record(job.row(cell, r)).map_err(err)?;
        }
    }
    w.into_inner()
        .map_err(|e| AppError::Output(format!("sweep.csv: {e}")))
}

/// The first line of the partial-results file of `sweep` run as `shard` (`(index, count)`).
#[must_use]
pub fn partial_preamble(sweep_sha256: &str, shard: (usize, usize)) -> String {
    format!(
        "{PARTIAL_TAG} sha256 {sweep_sha256}, shard {}/{}",
        shard.0, shard.1
    )
}

/// One data row of a table being read back, with typed, located accessors: every error names
/// the file, the line and the column.
pub struct Row<'a> {
    rec: &'a csv::StringRecord,
    header: &'a [String],
    file: &'a str,
    line: u64,
}

impl Row<'_> {
    /// An [`AppError::Csv`] at this row.
    #[must_use]
    pub fn err(&self, message: String) -> AppError {
        AppError::Csv {
            file: self.file.to_string(),
            line: self.line as usize,
            message,
        }
    }

    /// The text of column `i` (empty when absent).
    #[must_use]
    pub fn text(&self, i: usize) -> String {
        self.rec.get(i).unwrap_or("").to_string()
    }

    /// Column `i` as a number.
    ///
    /// # Errors
    /// [`AppError::Csv`] naming the column when it is not a number.
    pub fn num(&self, i: usize) -> AppResult<f64> {
        let s = self.rec.get(i).unwrap_or("");
        s.parse::<f64>().map_err(|_| {
            self.err(format!(
                "`{}` = `{s}` is not a number",
                self.header.get(i).map_or("?", String::as_str)
            ))
        })
    }

    /// Column `i` as a number, `None` when empty.
    ///
    /// # Errors
    /// As [`Row::num`].
    pub fn opt(&self, i: usize) -> AppResult<Option<f64>> {
        if self.rec.get(i).unwrap_or("").is_empty() {
            Ok(None)
        } else {
            self.num(i).map(Some)
        }
    }

    /// Column `i` as `yes` / `no`.
    ///
    /// # Errors
    /// [`AppError::Csv`] naming the column for anything else.
    pub fn yes_no(&self, i: usize) -> AppResult<bool> {
        match self.rec.get(i) {
            Some("yes") => Ok(true),
            Some("no") => Ok(false),
            other => Err(self.err(format!(
                "`{}` = `{}` is not yes or no",
                self.header.get(i).map_or("?", String::as_str),
                other.unwrap_or("")
            ))),
        }
    }

    /// A failure from a time column `t` and a reason column `t + 1` (`None` when the time is
    /// empty).
    ///
    /// # Errors
    /// As [`Row::num`].
    pub fn failure(&self, t: usize) -> AppResult<Option<FailureRecord>> {
        Ok(self.opt(t)?.map(|time| FailureRecord {
            time,
            reason: self.text(t + 1),
        }))
    }
}

/// Reads a table written by [`render`] back into results by cell index (`cells` long).
/// `expect_preamble`: the first line a partial-results file must start with (its sweep and
/// shard), or `None` for `sweep.csv`.
///
/// # Errors
/// [`AppError::Csv`] naming `file` and the line of a row that does not fit this sweep (a
/// different header, an unknown cell, a cell twice, a malformed number); a partial file of
/// another sweep or shard.
pub fn read<J: Job>(
    job: &J,
    cells: &[J::Cell],
    text: &str,
    file: &str,
    expect_preamble: Option<&str>,
) -> AppResult<Vec<Option<J::Result>>> {
    let csv_err = |line: u64, message: String| AppError::Csv {
        file: file.to_string(),
        line: line as usize,
        message,
    };
    let mut body = text;
    let mut line0 = 0u64;
    if let Some(p) = expect_preamble {
        let (first, rest) = text.split_once('\n').unwrap_or((text, ""));
        if first.trim_end() != p {
            return Err(csv_err(
                1,
                format!("these partial results belong to another sweep or shard (`{}`; this run is `{p}`); remove the file or run without --resume", first.trim_end()),
            ));
        }
        body = rest;
        line0 = 1;
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(body.as_bytes());
    let want = job.header();
    let got = rdr
        .headers()
        .map_err(|e| csv_err(line0 + 1, format!("cannot read the header: {e}")))?
        .clone();
    if got.iter().ne(want.iter().map(String::as_str)) {
        return Err(csv_err(
            line0 + 1,
            "the header does not match this sweep's models".into(),
        ));
    }
    let mut out: Vec<Option<J::Result>> = vec![None; cells.len()];
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            csv_err(
                line0 + e.position().map_or(0, |p| p.line()),
                format!("malformed row: {e}"),
            )
        })?;
        let line = line0 + rec.position().map_or(0, |p| p.line());
        let idx = rec
            .get(0)
            .and_then(|c| c.parse::<usize>().ok())
            .filter(|&c| c < cells.len())
            .ok_or_else(|| {
                csv_err(
                    line,
                    format!(
                        "`cell` = `{}` is not a cell of this sweep (0..{})",
                        rec.get(0).unwrap_or(""),
                        cells.len()
                    ),
                )
            })?;
        if out[idx].is_some() {
            return Err(csv_err(line, format!("cell {idx} appears twice")));
        }
        let row = Row {
            rec: &rec,
            header: &want,
            file,
            line,
        };
        out[idx] = Some(job.parse_row(&row)?);
    }
    Ok(out)
}

/// The planar result of one row of `sweep.csv` ([`header`]'s columns).
///
/// # Errors
/// As [`Row::num`].
pub(crate) fn planar_result(methods: usize, row: &Row<'_>) -> AppResult<CellResult> {
    let base = PARAMS.len();
    let mut models = Vec::with_capacity(methods);
    for k in 0..methods {
        let c = base + CIC.len() + k * MODEL.len();
        models.push(ModelCell {
            max_error: row.num(c)?,
            final_error: row.num(c + 1)?,
            failure: row.failure(c + 2)?,
            min_singularity: row.num(c + 4)?,
            equilibrium: row.yes_no(c + 5)?,
        });
    }
    Ok(CellResult {
        cic_peak_displacement: row.num(base)?,
        cic_left_workspace: row.opt(base + 1)?,
        cic_failure: row.failure(base + 2)?,
        models,
    })
}
