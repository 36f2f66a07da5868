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

use crate::error::{AppError, AppResult};
use crate::record::{ModelSeries, RunRecord};
use std::fmt::Write as _;

/// Per-model column suffixes, in order.
pub const MODEL_COLUMNS: [&str; 21] = [
    "q1", "q2", "qd1", "qd2", "x", "y", "ex", "ey", "sing", "M11", "M12", "M21", "M22", "D11", "D12", "D21",
    "D22", "K11", "K12", "K21", "K22",
];

/// The header of `timeseries.csv` for `rec`'s models.
#[must_use]
pub fn timeseries_header(rec: &RunRecord) -> Vec<String> {
    let mut h: Vec<String> = ["t", "Fx", "Fy", "cic_x", "cic_y"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in &rec.models {
        for c in MODEL_COLUMNS {
            h.push(format!("{}_{c}", m.method.name()));
        }
    }
    h
}

fn model_values(s: &ModelSeries, i: usize, out: &mut Vec<f64>) {
    out.extend_from_slice(&s.q[i]);
    out.extend_from_slice(&s.qd[i]);
    out.extend_from_slice(&s.x[i]);
    out.extend_from_slice(&s.error[i]);
    out.push(s.singularity[i]);
    out.extend_from_slice(&s.mass[i]);
    out.extend_from_slice(&s.damping[i]);
    out.extend_from_slice(&s.stiffness[i]);
}

/// `timeseries.csv` of `rec` as bytes. Numbers are written in Rust's shortest round-trip form;
/// non-finite values and samples after a model's failure are empty cells.
///
/// # Errors
/// [`AppError::Usage`] if the CSV encoder fails (it writes to memory, so only on a defect).
pub fn timeseries_csv(rec: &RunRecord) -> AppResult<Vec<u8>> {
    let header = timeseries_header(rec);
    let capacity = rec.t.len() * header.len() * 12;
    numeric_csv("timeseries.csv", &header, 0..rec.t.len(), capacity, |i, vals| {
        vals.push(rec.t[i]);
        vals.extend_from_slice(&rec.force[i]);
        vals.extend_from_slice(&rec.cic_x[i]);
        for m in &rec.models {
            if i < m.series.len() {
                model_values(&m.series, i, vals);
            } else {
                vals.extend(std::iter::repeat_n(f64::NAN, MODEL_COLUMNS.len()));
            }
        }
    })
}

/// A CSV file of numbers, as bytes: the `header` row, then one row for each index of `rows`
/// whose cells `fill` pushes (one per header column). Numbers are written in Rust's shortest
/// round-trip form; a non-finite value is an empty cell. `capacity` presizes the buffer [bytes].
///
/// # Errors
/// [`AppError::Usage`] naming `name` if the CSV encoder fails (it writes to memory, so only on
/// a defect).
pub(crate) fn numeric_csv(
    name: &str,
    header: &[String],
    rows: impl Iterator<Item = usize>,
    capacity: usize,
    mut fill: impl FnMut(usize, &mut Vec<f64>),
) -> AppResult<Vec<u8>> {
    let enc = |e: &dyn std::fmt::Display| AppError::Usage(format!("encoding {name}: {e}"));
    let mut w = csv::WriterBuilder::new().from_writer(Vec::with_capacity(capacity));
    w.write_record(header).map_err(|e| enc(&e))?;
    let mut vals: Vec<f64> = Vec::with_capacity(header.len());
    let mut cell = String::with_capacity(32);
    for i in rows {
        vals.clear();
        fill(i, &mut vals);
        for v in &vals {
            cell.clear();
            if v.is_finite() {
                // Writing into a String cannot fail.
                let _ = write!(cell, "{v}");
            }
            w.write_field(cell.as_bytes()).map_err(|e| enc(&e))?;
        }
        w.write_record(None::<&[u8]>).map_err(|e| enc(&e))?;
    }
    w.into_inner().map_err(|e| enc(&e))
}
