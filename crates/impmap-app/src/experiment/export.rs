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
use crate::export::numeric_csv_into;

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
    crate::output::write_atomic_with(path, ".csv", |tmp| {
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
                    vals.extend_from_slice(&r.force_raw[i]);
                    vals.extend_from_slice(&r.force[i]);
                    vals.extend_from_slice(&r.q_cmd[i]);
                    vals.extend_from_slice(&r.q[i]);
                    vals.extend_from_slice(&r.x[i]);
                    vals.extend_from_slice(&r.x_twin[i]);
                    vals.extend_from_slice(&r.error(i));
                    vals.extend_from_slice(&r.command_error(i));
                    match imp.get(i) {
                        Some(m) => {
                            for a in m {
                                vals.extend_from_slice(a);
                            }
                        }
                        None => vals.extend(std::iter::repeat_n(f64::NAN, 12)),
                    }
                    vals.push(f64::from(r.status[i]));
                } else {
                    vals.extend(std::iter::repeat_n(f64::NAN, RUN_COLUMNS.len()));
                }
            }
        },
    )
}
