//! The paper's experiment on the real robot (spec §5, figures 22–35), in software, and the
//! replay of recorded force logs.
//!
//! | module | what |
//! | --- | --- |
//! | [`config`] | experiment files: parsing, located errors, the validated [`config::Experiment`] |
//! | [`run`] | one run: the closed loop of [`impmap_sim::planar`] stepped into a record |
//! | [`stream`] | every method run and written as it goes: flat memory, thinned figures |
//! | [`summary`] | statistics and `summary.json` |
//! | [`export`], [`figures`], [`report`] | `timeseries.csv`, the figures, `report.html` |
//! | [`replay`] | `impmap replay`: a recorded force log through the controller |
//! | [`chain`] | the same on a URDF arm (pose or position task) and the six-axis replay |

pub mod chain;
pub mod config;
pub mod export;
pub mod figures;
pub mod replay;
pub mod report;
pub mod run;
pub mod stream;
pub mod summary;

use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, Staged};
use crate::render::text::{render, sci};
use config::Experiment;
use run::{mode_label, mode_method, RunSeries};
use std::path::Path;
use std::time::Instant;
use summary::RunStats;

/// Every run's `[M, D, K]` (row-major; the order of every output) at every sample; empty for
/// a CIC-mode run.
#[must_use]
pub fn impedances(exp: &Experiment, runs: &[RunSeries]) -> Vec<Vec<[[f64; 4]; 3]>> {
    runs.iter()
        .map(|r| {
            (0..r.len())
                .map_while(|i| r.impedance(i, &exp.robot, exp.gains.impedance()))
                .map(|[k, d, m]| [m, d, k])
                .collect()
        })
        .collect()
}

/// `impmap experiment`: runs every method of `exp` and writes `timeseries.csv`,
/// `experiment.toml` (a copy of the input), the figures, `report.html` and `summary.json`
/// into `out`, as one set ([`Staged`]: rendered aside, then moved in together, so `out` gets
/// all of them or is left as it was); returns the terminal summary and the exit code
/// ([`crate::verdict::loop_exit_code`]: 4 when a run's twin stopped, 3 when a run stopped).
///
/// # Errors
/// Any write or figure error; a run that stops early is not an error (it is in the summary
/// and the exit code).
pub fn command(exp: &Experiment, out: &Path, started: Instant, quiet: bool) -> AppResult<(String, u8)> {
    // The staging folder first: an output folder that cannot be written fails before the run.
    let staged = Staged::new(out)?;
    let total = (exp.cycles() * exp.methods.len()) as u64;
    let dir = staged.dir();
    let streamed = crate::progress::with_bar(total, &exp.name, !quiet, |p| {
        stream::run_and_write(exp, &dir.join("timeseries.csv"), p)
    })?;
    let every = streamed.first().map_or(1, |r| r.every);
    let (runs, stats): (Vec<RunSeries>, Vec<RunStats>) =
        streamed.into_iter().map(|r| (r.series, r.stats)).unzip();
    let integration: f64 = runs.iter().map(|r| r.integration.as_secs_f64()).sum();
    let imps = impedances(exp, &runs);
    write_atomic(&dir.join("experiment.toml"), exp.toml.as_bytes())?;
    let fig_runs: Vec<figures::FigureRun<'_>> = runs
        .iter()
        .zip(&imps)
        .filter_map(|(r, i)| {
            mode_method(r.mode).map(|method| figures::FigureRun {
                method,
                series: r,
                impedance: i,
            })
        })
        .collect();
    let u = exp.hand.direction;
    let figs = figures::write(
        &fig_runs,
        *exp.robot.link_lengths(),
        [exp.equilibrium[0], exp.equilibrium[1]],
        [u[0], u[1]],
        exp.end_time,
        dir,
    )?;
    let summary = summary::build(
        "experiment",
        exp,
        &runs,
        &stats,
        integration,
        started.elapsed().as_secs_f64(),
    );
    let mut json = serde_json::to_vec_pretty(&summary.to_json())
        .map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    json.push(b'\n');
    report::write_report(
        exp,
        &runs,
        &summary,
        &figs,
        &String::from_utf8_lossy(&json),
        every,
        dir,
    )?;
    write_atomic(&dir.join("summary.json"), &json)?;
    staged.commit()?;
    let mut text = summary_table(exp, &runs, &stats, integration, started.elapsed().as_secs_f64());
    text.push_str(&format!(
        "wrote {} (timeseries.csv, summary.json, experiment.toml, {} figures, report.html)\n",
        out.display(),
        figs.len()
    ));
    let code = crate::verdict::loop_exit_code(stats.iter().map(|s| s.failure.as_ref()));
    Ok((text, code))
}

/// The terminal summary of an experiment: one row per run against its CIC twin, the setup and
/// the wall times [s].
#[must_use]
pub fn summary_table(
    exp: &Experiment,
    runs: &[RunSeries],
    stats: &[RunStats],
    integration: f64,
    total: f64,
) -> String {
    let p = &exp.plant;
    let mut out = format!(
        "experiment `{}` ({}): {} runs of {} s, control every {} s, {} plant ({} at ω_n = {:?} rad/s, plant step {} s)\n\n",
        exp.name,
        exp.file,
        runs.len(),
        exp.end_time,
        p.timing.control_period,
        p.kind.name(),
        p.position.law.name(),
        p.position.gains.natural_frequency,
        p.timing.plant_step,
    );
    let mut rows = vec![error_header(&["off-axis [m]"], &["failure"])];
    for (r, s) in runs.iter().zip(stats) {
        let failure = s
            .failure
            .as_ref()
            .map_or_else(|| "—".to_string(), |f| format!("stopped at t = {:.4} s", f.time));
        rows.push(error_row(r, s, &[sci(s.max_off_axis_drift)], failure));
    }
    out.push_str(&render(&rows, 1));
    out.push_str(
        "e = X(θ) − X_twin (mapping + position control), e_cmd = X(θ_cmd) − X_twin (mapping alone), \
         each against the CIC response to the run's own processed force\n",
    );
    out.push_str(&format!(
        "wall time: integration {integration:.3} s, total {total:.3} s\n"
    ));
    out
}

/// Header of a terminal table of runs against their twins: method, the error maxima, the
/// `middle` columns, peak force, held cycles, then the `last` columns.
pub(crate) fn error_header(middle: &[&str], last: &[&str]) -> Vec<String> {
    let mut h: Vec<String> = [
        "method",
        "max ‖e‖ [m]",
        "max |ex| [m]",
        "max |ey| [m]",
        "max ‖e_cmd‖ [m]",
    ]
    .map(String::from)
    .to_vec();
    h.extend(middle.iter().map(|c| c.to_string()));
    h.extend(["peak |f| [N]".to_string(), "held".into()]);
    h.extend(last.iter().map(|c| c.to_string()));
    h
}

/// One row under [`error_header`]: run `r` with its statistics `s`, the `middle` cells, and
/// the `last` cell.
pub(crate) fn error_row(r: &RunSeries, s: &RunStats, middle: &[String], last: String) -> Vec<String> {
    let mut row = vec![
        mode_label(r.mode).to_string(),
        sci(s.max_error_norm),
        sci(s.max_error_x),
        sci(s.max_error_y),
        sci(s.max_command_error_norm),
    ];
    row.extend_from_slice(middle);
    row.extend([format!("{:.2}", s.peak_force), s.held_cycles.to_string(), last]);
    row
}
