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
use crate::record::{MatrixKind, ModelSeries, RunRecord};

/// Names of the `dim` task coordinates: `x`, `y` for a 2-D task, else `x1` … `x<dim>`.
#[must_use]
pub fn task_coordinate_names(dim: usize) -> Vec<String> {
    if dim == 2 {
        vec!["x".to_string(), "y".to_string()]
    } else {
        (1..=dim).map(|i| format!("x{i}")).collect()
    }
}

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
/// [`AppError::Usage`] if the CSV encoder fails (it writes to memory, so only on a defect).
#[cfg(test)]
pub fn timeseries_csv(rec: &RunRecord) -> AppResult<Vec<u8>> {
    let capacity = rec.t.len() * timeseries_header(rec).len() * 12;
    timeseries_into(rec, Vec::with_capacity(capacity))
}

/// Streams `timeseries.csv` of `rec` into `w` (see [`numeric_csv_into`]).
fn timeseries_into<W: std::io::Write>(rec: &RunRecord, w: W) -> AppResult<W> {
    let header = timeseries_header(rec);
    let widths: Vec<usize> = rec
        .models
        .iter()
        .map(|m| model_columns(&m.series, &rec.coordinates).len())
        .collect();
    numeric_csv_into(w, "timeseries.csv", &header, 0..rec.t.len(), |i, vals| {
        vals.push(rec.t[i]);
        vals.extend_from_slice(rec.force(i));
        vals.extend_from_slice(rec.cic_x(i));
        for (m, &width) in rec.models.iter().zip(&widths) {
            if i < m.series.len() {
                model_values(&m.series, i, vals);
            } else {
                vals.extend(std::iter::repeat_n(f64::NAN, width));
            }
        }
    })
}

/// Streams a CSV file of numbers into `w`: the `header` row, then one row for each index of
/// `rows` whose cells `fill` pushes. Numbers are written in their shortest round-trip form
/// (`ryu`: `0.1`, `1e-7`, `20.0`); a non-finite value is an empty cell. Memory stays flat
/// whatever the number of rows: only one row is held at a time.
///
/// # Errors
/// [`AppError::Usage`] naming `name` when writing fails.
pub(crate) fn numeric_csv_into<W: std::io::Write>(
    w: W,
    name: &str,
    header: &[String],
    rows: impl Iterator<Item = usize>,
    mut fill: impl FnMut(usize, &mut Vec<f64>),
) -> AppResult<W> {
    let enc = |e: &dyn std::fmt::Display| AppError::Usage(format!("writing {name}: {e}"));
    let mut w = csv::WriterBuilder::new().buffer_capacity(1 << 16).from_writer(w);
    w.write_record(header).map_err(|e| enc(&e))?;
    let mut vals: Vec<f64> = Vec::with_capacity(header.len());
    let mut fmt = ryu::Buffer::new();
    for i in rows {
        vals.clear();
        fill(i, &mut vals);
        for v in &vals {
            if v.is_finite() {
                w.write_field(fmt.format_finite(*v)).map_err(|e| enc(&e))?;
            } else {
                w.write_field(b"").map_err(|e| enc(&e))?;
            }
        }
        w.write_record(None::<&[u8]>).map_err(|e| enc(&e))?;
    }
    w.into_inner().map_err(|e| enc(&e))
}

/// Writes `timeseries.csv` of `rec` to `path`, streamed into a temporary file that is renamed
/// into place (whole or not at all).
///
/// # Errors
/// [`AppError::Io`] naming `path`.
pub fn write_timeseries_csv(rec: &RunRecord, path: &std::path::Path) -> AppResult<()> {
    crate::output::write_atomic_with(path, ".csv", |tmp| {
        let w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
        let w = timeseries_into(rec, w)?;
        w.into_inner().map(|_| ()).map_err(|e| AppError::Io {
            path: path.to_path_buf(),
            source: e.into_error(),
        })
    })
}
