//! The library behind the `impmap` binary: scenario and experiment files, the runs, their
//! summaries, the exporters, figures and reports. The binary (`main.rs`) only parses the
//! command line and dispatches here.
//!
//! Other front ends (the Python package `crates/impmap-py`) run scenarios through
//! [`simulate_scenario`], which returns what `impmap simulate` computes — the sampled time
//! series, the per-step statistics and the exact `summary.json` value — without writing files.

// The record types were written for the binary, where `len` without `is_empty` is no public API
// question; as library items they keep their interface unchanged.
#![allow(clippy::len_without_is_empty)]

pub mod cli;
pub mod commands;
pub mod error;
pub mod experiment;
pub mod explore;
pub mod io;
pub mod kinematics;
pub mod progress;
pub mod record;
pub mod render;
pub mod simulate;
pub mod sweep;
pub mod verdict;

pub use error::{AppError, AppResult};

#[cfg(test)]
mod any_size_tests;
#[cfg(test)]
pub(crate) mod test_heap;

use simulate::chain::scenario::ChainScenario;
use simulate::scenario::Scenario;
use simulate::{run, summary};
use std::path::Path;
use std::time::Instant;

/// Where [`simulate_scenario`] takes its scenario from.
#[derive(Debug, Clone, Copy)]
pub enum ScenarioSource<'a> {
    /// The canonical scenario embedded in the binary (what `impmap paper` runs).
    Canonical,
    /// A scenario file, read as `impmap simulate FILE` reads it (a relative `force.csv` is
    /// found next to it).
    File(&'a Path),
    /// Scenario text in the file schema. `file` names it in errors and in the summary's
    /// `provenance.input.file`; a relative `force.csv` is resolved against `base_dir` (the
    /// current directory when `None`).
    Text {
        /// The TOML text.
        text: &'a str,
        /// Its name in messages and in the summary.
        file: &'a str,
        /// Directory of relative paths inside it.
        base_dir: Option<&'a Path>,
    },
}

/// Everything a simulation produced: the sampled run and its summary.
#[derive(Debug, Clone)]
pub struct SimOutcome {
    /// The scenario's name.
    pub name: String,
    /// The scenario text that ran.
    pub scenario_toml: String,
    /// The samples at the output interval (what `timeseries.csv` holds).
    pub record: record::RunRecord,
    /// The summary as the JSON value `summary.json` holds, key for key and bit for bit (only
    /// `provenance.date` and `timing` differ from run to run).
    pub summary_json: serde_json::Value,
    /// The preflight's warnings (what the command prints as `warning: …` before the run).
    pub warnings: Vec<String>,
}

/// Runs a scenario as `impmap simulate` (or, for [`ScenarioSource::Canonical`], `impmap
/// paper`) does — parse, validate, run — and returns the results instead of writing them.
/// A scenario naming a URDF robot (`[robot] urdf = …`) runs as a chain scenario, any other as
/// a planar one, exactly as the command decides. The summary's `provenance.command` is
/// `simulate` (`paper` for the canonical scenario). Before the run, the command's preflight
/// ([`verdict::preflight`]) refuses a step beyond the stability margin unless
/// `allow_unstable` (the CLI's `--allow-unstable`), and its warnings are returned.
///
/// # Errors
/// [`AppError::Scenario`] / [`AppError::Csv`] / [`AppError::Io`] / [`AppError::Urdf`] for a
/// scenario that cannot be read or is invalid (file, line and key in the message);
/// [`AppError::Core`] if the core refuses the run; [`AppError::Usage`] if the summary cannot
/// be serialised.
pub fn simulate_scenario(source: ScenarioSource<'_>, allow_unstable: bool) -> AppResult<SimOutcome> {
    let started = Instant::now();
    match source {
        ScenarioSource::Canonical => planar(Scenario::canonical()?, "paper", false, started),
        ScenarioSource::File(path) => {
            let urdf =
                crate::io::input::read_input_text(path).is_ok_and(|t| ChainScenario::is_urdf_scenario(&t));
            if urdf {
                chain_run(ChainScenario::load(path)?, allow_unstable, started)
            } else {
                planar(Scenario::load(path)?, "simulate", allow_unstable, started)
            }
        }
        ScenarioSource::Text { text, file, base_dir } => {
            let stem = || {
                Path::new(file)
                    .file_stem()
                    .map_or_else(|| "scenario".into(), |n| n.to_string_lossy().into_owned())
            };
            if ChainScenario::is_urdf_scenario(text) {
                let mut s = ChainScenario::parse(text, file, base_dir)?;
                if s.name.is_empty() {
                    s.name = stem();
                }
                chain_run(s, allow_unstable, started)
            } else {
                let mut s = Scenario::parse(text, file, base_dir)?;
                if s.name.is_empty() {
                    s.name = stem();
                }
                planar(s, "simulate", allow_unstable, started)
            }
        }
    }
}

fn to_json<T: serde::Serialize>(summary: &T) -> AppResult<serde_json::Value> {
    serde_json::to_value(summary).map_err(|e| AppError::Usage(format!("summary: {e}")))
}

fn planar(scn: Scenario, command: &str, allow_unstable: bool, started: Instant) -> AppResult<SimOutcome> {
    let warnings = verdict::preflight(&scn.preflight(), allow_unstable)?;
    let outcome = run::run(&scn)?;
    let summary = summary::build(command, &scn, &outcome, started.elapsed());
    Ok(SimOutcome {
        summary_json: to_json(&summary)?,
        name: scn.name,
        scenario_toml: scn.toml,
        record: outcome.record,
        warnings,
    })
}

fn chain_run(scn: ChainScenario, allow_unstable: bool, started: Instant) -> AppResult<SimOutcome> {
    let warnings = verdict::preflight(&scn.preflight(), allow_unstable)?;
    let outcome = simulate::chain::run::run(&scn)?;
    let summary = simulate::chain::summary::build("simulate", &scn, &outcome, started.elapsed());
    Ok(SimOutcome {
        summary_json: to_json(&summary)?,
        name: scn.name,
        scenario_toml: scn.toml,
        record: outcome.record,
        warnings,
    })
}
