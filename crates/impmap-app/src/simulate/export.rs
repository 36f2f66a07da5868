//! The time-series exporter: `timeseries.csv`, one row per output sample.
//!
//! Columns, in order:
//!
//! | column | what | unit |
//! | --- | --- | --- |
//! | `t` | time | s |
//! | `Fx`, `Fy` | external force, base frame | N |
//! | `cic_x`, `cic_y` | CIC end-effector position | m |
//!
//! then for each joint model, prefixed with its lower-case name (`smm_`, `cct_`, `ldmm_`):
//!
//! | column | what | unit |
//! | --- | --- | --- |
//! | `q1`, `q2` | joint positions θ | rad |
//! | `qd1`, `qd2` | joint velocities θ̇ | rad/s |
//! | `x`, `y` | end-effector position X(θ) | m |
//! | `ex`, `ey` | error against CIC, X − X_CIC | m |
//! | `sing` | singularity measure \|sin θ₂\| | – |
//! | `M11` … `M22` | M_θ = Jᵀ M_x J, row-major | kg·m² |
//! | `D11` … `D22` | D_θ (LDMM: Jᵀ D_x J + Jᵀ M_x J̇) | N·m·s/rad |
//! | `K11` … `K22` | K_θ (SMM, CCT) [N·m/rad]; LDMM: K'_θ = Jᵀ K_x [N] | |
//!
//! A model that failed has empty cells from its failure on.
//!
//! The columns follow the chain's run-time size `(N, M)` (see [`model_columns`]): `q1 … qN`,
//! task coordinates `x, y` for a 2-D task and `x1 … xM` otherwise, matrix elements
//! `M{i}{j}` (1-based, row-major; `M{i}_{j}` once a dimension exceeds 9). LDMM's
//! quasi-stiffness is `N×M`.

use crate::error::{AppError, AppResult};
pub use crate::record::task_coordinate_names;
use crate::record::{MatrixKind, ModelSeries, RunRecord};

/// The name of element `(i, j)` (0-based) of matrix `symbol`: `M12` (1-based, no separator)
/// when both dimensions are at most 9, else `M1_2`.
#[must_use]
pub fn element_name(symbol: &str, (rows, cols): (usize, usize), i: usize, j: usize) -> String {
    if rows <= 9 && cols <= 9 {
        format!("{symbol}{}{}", i + 1, j + 1)
    } else {
        format!("{symbol}{}_{}", i + 1, j + 1)
    }
}

/// Per-model column suffixes of `s`, in order: `q1…qN`, `qd1…qdN`, the task coordinates `coords`
/// (a record's [`RunRecord::coordinates`]), the
/// errors (`e` + coordinate), `sing`, then `M_θ`, `D_θ` and the stiffness element by element,
/// row-major. For the planar 2R arm: `q1, q2, qd1, qd2, x, y, ex, ey, sing, M11 … M22, D11 …
/// D22, K11 … K22`.
#[must_use]
pub fn model_columns(s: &ModelSeries, coords: &[String]) -> Vec<String> {
    let n = s.n_joints;
    let mut c: Vec<String> = (1..=n).map(|i| format!("q{i}")).collect();
    c.extend((1..=n).map(|i| format!("qd{i}")));
    c.extend(coords.iter().cloned());
    c.extend(coords.iter().map(|x| format!("e{x}")));
    c.push("sing".to_string());
    for (symbol, kind) in [
        ("M", MatrixKind::Mass),
        ("D", MatrixKind::Damping),
        ("K", MatrixKind::Stiffness),
    ] {
        let shape = s.shape(kind);
        for i in 0..shape.0 {
            for j in 0..shape.1 {
                c.push(element_name(symbol, shape, i, j));
            }
        }
    }
    c
}

/// The header of `timeseries.csv` for `rec`'s models: `t`, the force (`F` + coordinate), the
/// CIC position (`cic_` + coordinate), then each model's [`model_columns`] prefixed with its
/// lower-case name.
#[must_use]
pub fn timeseries_header(rec: &RunRecord) -> Vec<String> {
    let coords = &rec.coordinates;
    let mut h = vec!["t".to_string()];
    // The wrench: a force `F` along each position coordinate, a moment `M` about each
    // rotation coordinate (`rx` → `Mx`).
    h.extend(coords.iter().map(|x| match x.strip_prefix('r') {
        Some(axis) => format!("M{axis}"),
        None => format!("F{x}"),
    }));
    h.extend(coords.iter().map(|x| format!("cic_{x}")));
    for m in &rec.models {
        for c in model_columns(&m.series, coords) {
            h.push(format!("{}_{c}", m.method.name()));
        }
    }
    h
}

fn model_values(s: &ModelSeries, i: usize, out: &mut Vec<f64>) {
    out.extend_from_slice(s.q(i));
    out.extend_from_slice(s.qd(i));
    out.extend_from_slice(s.x(i));
    out.extend_from_slice(s.error(i));
    out.push(s.singularity[i]);
    for kind in [MatrixKind::Mass, MatrixKind::Damping, MatrixKind::Stiffness] {
        out.extend_from_slice(s.matrix(kind, i));
    }
}

/// `timeseries.csv` of `rec` as bytes (for small records and tests; the commands stream it
/// with [`write_timeseries_csv`]). Numbers are written in their shortest round-trip form;
/// non-finite values and samples after a model's failure are empty cells.
///
/// # Errors
/// [`AppError::Output`] if the CSV encoder fails (it writes to memory, so only on a defect).
#[cfg(test)]
pub fn timeseries_csv(rec: &RunRecord) -> AppResult<Vec<u8>> {
    let capacity = rec.t.len() * timeseries_header(rec).len() * 12;
    timeseries_into(rec, Vec::with_capacity(capacity))
}

/// The widths of each model's columns in `timeseries.csv`.
fn model_widths(rec: &RunRecord) -> Vec<usize> {
    rec.models
        .iter()
        .map(|m| model_columns(&m.series, &rec.coordinates).len())
        .collect()
}

/// The cells of row `i` of `rec`: time, force, CIC, then each model's (empty after it failed).
fn timeseries_row(rec: &RunRecord, widths: &[usize], i: usize, vals: &mut Vec<f64>) {
    vals.push(rec.t[i]);
    vals.extend_from_slice(rec.force(i));
    vals.extend_from_slice(rec.cic_x(i));
    for (m, &width) in rec.models.iter().zip(widths) {
        if i < m.series.len() {
            model_values(&m.series, i, vals);
        } else {
            vals.extend(std::iter::repeat_n(f64::NAN, width));
        }
    }
}

/// Streams `timeseries.csv` of `rec` into `w` (see [`numeric_csv_into`]).
fn timeseries_into<W: std::io::Write>(rec: &RunRecord, w: W) -> AppResult<W> {
    let widths = model_widths(rec);
    numeric_csv_into(
        w,
        "timeseries.csv",
        &timeseries_header(rec),
        0..rec.t.len(),
        |i, vals| {
            timeseries_row(rec, &widths, i, vals);
        },
    )
}

/// Streams a CSV file of numbers into `w`: the `header` row, then one row for each index of
/// `rows` whose cells `fill` pushes. Numbers are written in their shortest round-trip form
/// (`ryu`: `0.1`, `1e-7`, `20.0`); a non-finite value is an empty cell. Memory stays flat
/// whatever the number of rows: only one row is held at a time.
///
/// # Errors
/// [`AppError::Output`] naming `name` when writing fails (a full disk).
pub(crate) fn numeric_csv_into<W: std::io::Write>(
    w: W,
    name: &str,
    header: &[String],
    rows: impl Iterator<Item = usize>,
    mut fill: impl FnMut(usize, &mut Vec<f64>),
) -> AppResult<W> {
    let mut csv = NumericCsv::new(w, name, header)?;
    for i in rows {
        csv.row(|vals| fill(i, vals))?;
    }
    csv.finish()
}

/// A CSV writer of numbers, one row at a time ([`numeric_csv_into`]'s format).
pub(crate) struct NumericCsv<W: std::io::Write> {
    w: csv::Writer<W>,
    name: String,
    vals: Vec<f64>,
    fmt: ryu::Buffer,
}

impl<W: std::io::Write> NumericCsv<W> {
    /// Writes `header` into `w`.
    pub(crate) fn new(w: W, name: &str, header: &[String]) -> AppResult<Self> {
        let mut w = csv::WriterBuilder::new().buffer_capacity(1 << 16).from_writer(w);
        w.write_record(header).map_err(|e| Self::error(name, &e))?;
        Ok(Self {
            w,
            name: name.to_string(),
            vals: Vec::with_capacity(header.len()),
            fmt: ryu::Buffer::new(),
        })
    }

    /// A write of `name` that failed (a full disk): an output that could not be written.
    fn error(name: &str, e: &dyn std::fmt::Display) -> AppError {
        AppError::Output(format!("writing {name}: {e}"))
    }

    /// Writes one row, whose cells `fill` pushes.
    pub(crate) fn row(&mut self, fill: impl FnOnce(&mut Vec<f64>)) -> AppResult<()> {
        self.vals.clear();
        fill(&mut self.vals);
        for v in &self.vals {
            let cell: &[u8] = if v.is_finite() {
                self.fmt.format_finite(*v).as_bytes()
            } else {
                b""
            };
            self.w
                .write_field(cell)
                .map_err(|e| Self::error(&self.name, &e))?;
        }
        self.w
            .write_record(None::<&[u8]>)
            .map_err(|e| Self::error(&self.name, &e))
    }

    /// Flushes and returns the inner writer.
    pub(crate) fn finish(self) -> AppResult<W> {
        let name = self.name;
        self.w.into_inner().map_err(|e| Self::error(&name, &e))
    }
}

/// Writes `timeseries.csv` of `rec` to `path`, streamed into a temporary file that is renamed
/// into place (whole or not at all).
///
/// # Errors
/// [`AppError::Io`] naming `path`.
pub fn write_timeseries_csv(rec: &RunRecord, path: &std::path::Path) -> AppResult<()> {
    crate::io::output::write_atomic_with(path, ".csv", |tmp| {
        let w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
        let w = timeseries_into(rec, w)?;
        w.into_inner().map(|_| ()).map_err(|e| AppError::Io {
            path: path.to_path_buf(),
            source: e.into_error(),
        })
    })
}

/// At most this many samples are kept in memory for the figures of a streamed run; a longer run
/// keeps every k-th sample (and its last), k the smallest that fits.
pub const FIGURE_SAMPLES: usize = 20_001;

/// Samples held before a streamed run writes them out.
const CHUNK: usize = 4096;

/// The room to reserve in a run's record for `samples` samples: all of them, or one chunk
/// when the record is `streamed` ([`TimeseriesStream`]).
#[must_use]
pub fn record_capacity(samples: usize, streamed: bool) -> usize {
    if streamed {
        samples.min(CHUNK)
    } else {
        samples
    }
}

/// `timeseries.csv` written while the run goes on, so that memory stays flat whatever the
/// number of rows: the run pushes its samples into a [`RunRecord`] as usual and calls
/// [`TimeseriesStream::take`] after each; every [`CHUNK`] samples the rows are written and the
/// record emptied, keeping a thinned copy (at most [`FIGURE_SAMPLES`] samples) for the figures
/// and the report. [`TimeseriesStream::finish`] writes the rest and moves the file into place
/// (whole or not at all: until then it is a temporary file beside `path`). The bytes are those
/// of [`write_timeseries_csv`] on the whole record.
pub struct TimeseriesStream {
    path: std::path::PathBuf,
    csv: Option<NumericCsv<std::io::BufWriter<tempfile::NamedTempFile>>>,
    widths: Vec<usize>,
    kept: RunRecord,
    every: usize,
    total: usize,
    written: usize,
    error: Option<AppError>,
}

impl TimeseriesStream {
    /// Opens the stream for a run of `total` samples whose record is `rec` (its models and
    /// coordinates give the header; it holds no sample yet, or only the first ones).
    ///
    /// # Errors
    /// [`AppError::Io`] naming `path` when its temporary file cannot be created or written.
    pub fn create(path: &std::path::Path, rec: &RunRecord, total: usize) -> AppResult<Self> {
        Self::keeping(path, rec, total, FIGURE_SAMPLES)
    }

    /// [`TimeseriesStream::create`], keeping at most `limit ≥ 2` samples for the figures.
    fn keeping(path: &std::path::Path, rec: &RunRecord, total: usize, limit: usize) -> AppResult<Self> {
        let tmp = crate::io::output::temp_beside(path, ".csv")?;
        let w = std::io::BufWriter::with_capacity(1 << 16, tmp);
        let csv = NumericCsv::new(w, "timeseries.csv", &timeseries_header(rec))?;
        let every = total.saturating_sub(1).div_ceil(limit.max(2) - 1).max(1);
        Ok(Self {
            path: path.to_path_buf(),
            csv: Some(csv),
            widths: model_widths(rec),
            kept: rec.empty_like(total.min(limit)),
            every,
            total,
            written: 0,
            error: None,
        })
    }

    /// Called after each sample pushed into `rec`: writes out and empties `rec` once it holds
    /// [`CHUNK`] samples. A write error is kept and returned by [`TimeseriesStream::finish`].
    pub fn take(&mut self, rec: &mut RunRecord) {
        if rec.len() >= CHUNK {
            self.spill(rec);
        }
    }

    fn spill(&mut self, rec: &mut RunRecord) {
        for i in 0..rec.len() {
            let g = self.written + i;
            if g.is_multiple_of(self.every) || g + 1 == self.total {
                self.kept.push_sample_of(rec, i);
            }
            if self.error.is_none() {
                if let Some(csv) = self.csv.as_mut() {
                    let widths = &self.widths;
                    if let Err(e) = csv.row(|vals| timeseries_row(rec, widths, i, vals)) {
                        self.error = Some(e);
                    }
                }
            }
        }
        self.written += rec.len();
        rec.clear_samples();
    }

    /// Writes the samples left in `rec`, moves `timeseries.csv` into place and returns the
    /// record the figures and the report read: every sample when the run had at most
    /// [`FIGURE_SAMPLES`], else every k-th; its `rows` is the number of rows written and its
    /// models' failures are `rec`'s.
    ///
    /// # Errors
    /// The first write error, naming the file; or [`AppError::Io`] naming `path` when the file
    /// cannot be synced or renamed.
    pub fn finish(mut self, mut rec: RunRecord) -> AppResult<RunRecord> {
        self.spill(&mut rec);
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let io = |source: std::io::Error| AppError::Io {
            path: self.path.clone(),
            source,
        };
        if let Some(csv) = self.csv.take() {
            let tmp = csv.finish()?.into_inner().map_err(|e| io(e.into_error()))?;
            crate::io::output::persist_temp(tmp, &self.path)?;
        }
        let mut kept = self.kept;
        kept.rows = self.written;
        kept.every = self.every;
        for (k, m) in kept.models.iter_mut().zip(rec.models) {
            k.failure = m.failure;
        }
        Ok(kept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::figures::tests::synthetic_record;

    /// Feeds `full` sample by sample through a stream into `path`, as a run does, checking that
    /// the record in memory never holds more than one chunk; returns the kept record.
    fn stream_through(full: &RunRecord, path: &std::path::Path, limit: usize) -> RunRecord {
        let mut rec = full.empty_like(CHUNK);
        let mut stream = TimeseriesStream::keeping(path, &rec, full.len(), limit).unwrap();
        for i in 0..full.len() {
            rec.push_sample_of(full, i);
            stream.take(&mut rec);
            assert!(rec.len() < CHUNK, "the record holds at most one chunk");
        }
        for (r, f) in rec.models.iter_mut().zip(&full.models) {
            r.failure = f.failure.clone();
        }
        stream.finish(rec).unwrap()
    }

    /// The streamed file has the bytes of the whole record's, a model that failed midway
    /// (CCT at 4 s) included; with room for every sample the kept record is the whole record.
    #[test]
    fn streamed_csv_equals_the_whole_records() {
        let full = synthetic_record();
        assert!(full.len() > 2 * CHUNK && full.models[1].series.len() < full.len());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.csv");
        let kept = stream_through(&full, &path, FIGURE_SAMPLES);
        assert_eq!(std::fs::read(&path).unwrap(), timeseries_csv(&full).unwrap());
        assert_eq!((kept.rows, kept.every), (full.len(), 1));
        assert_eq!(timeseries_csv(&kept).unwrap(), timeseries_csv(&full).unwrap());
        // Nothing but the output is left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    /// A run longer than the figures' limit keeps every k-th sample and the last, each equal to
    /// the whole record's, and the failed model's kept samples stop where it stopped.
    #[test]
    fn a_long_run_is_thinned_for_the_figures_only() {
        let full = synthetic_record();
        let n = full.len();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.csv");
        let kept = stream_through(&full, &path, 1001);
        assert_eq!(std::fs::read(&path).unwrap(), timeseries_csv(&full).unwrap());
        let every = (n - 1).div_ceil(1000);
        assert_eq!((kept.rows, kept.every), (n, every));
        let idx: Vec<usize> = (0..n).filter(|g| g.is_multiple_of(every) || g + 1 == n).collect();
        assert!(kept.len() <= 1001 && kept.len() == idx.len());
        for (k, &g) in idx.iter().enumerate() {
            assert_eq!(kept.t[k], full.t[g]);
            assert_eq!(kept.cic_x(k), full.cic_x(g));
        }
        let cct_full = full.models[1].series.len();
        let cct_kept = kept.models[1].series.len();
        assert_eq!(cct_kept, idx.iter().filter(|&&g| g < cct_full).count());
        assert_eq!(
            kept.models[1].series.q(cct_kept - 1),
            full.models[1].series.q(idx[cct_kept - 1])
        );
        assert_eq!(kept.models[1].failure, full.models[1].failure);
    }

    /// A stream that is dropped (a run that failed) leaves no file behind.
    #[test]
    fn an_unfinished_stream_leaves_nothing() {
        let full = synthetic_record();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.csv");
        let mut rec = full.empty_like(CHUNK);
        let mut stream = TimeseriesStream::create(&path, &rec, full.len()).unwrap();
        for i in 0..2 * CHUNK {
            rec.push_sample_of(&full, i);
            stream.take(&mut rec);
        }
        drop(stream);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
