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
pub mod export;
pub mod kinematics;
pub mod output;
pub mod plots;
pub mod provenance;
pub mod record;
pub mod report;
pub mod run;
pub mod scenario;
pub mod summary;
pub mod table;
pub mod toml_util;

pub use error::{AppError, AppResult};

use scenario::Scenario;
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

/// Everything a simulation produced: the validated scenario, the run and its summary.
#[derive(Debug, Clone)]
pub struct SimOutcome {
    /// The validated scenario.
    pub scenario: Scenario,
    /// The samples at the output interval and the statistics of every step.
    pub run: run::RunOutcome,
    /// The summary as typed data.
    pub summary: summary::Summary,
    /// The summary as the JSON value `summary.json` holds, key for key and bit for bit (only
    /// `provenance.date` and `timing` differ from run to run).
    pub summary_json: serde_json::Value,
}

/// Runs a scenario as `impmap simulate` (or, for [`ScenarioSource::Canonical`], `impmap
/// paper`) does — parse, validate, run — and returns the results instead of writing them.
/// The summary's `provenance.command` is `simulate` (`paper` for the canonical scenario).
///
/// # Errors
/// [`AppError::Scenario`] / [`AppError::Csv`] / [`AppError::Io`] for a scenario that cannot be
/// read or is invalid (file, line and key in the message); [`AppError::Core`] if the core
/// refuses the run; [`AppError::Usage`] if the summary cannot be serialised.
pub fn simulate_scenario(source: ScenarioSource<'_>) -> AppResult<SimOutcome> {
    let started = Instant::now();
    let (scn, command) = match source {
        ScenarioSource::Canonical => (Scenario::canonical()?, "paper"),
        ScenarioSource::File(path) => (Scenario::load(path)?, "simulate"),
        ScenarioSource::Text { text, file, base_dir } => {
            let mut s = Scenario::parse(text, file, base_dir)?;
            if s.name.is_empty() {
                s.name = Path::new(file)
                    .file_stem()
                    .map_or_else(|| "scenario".into(), |n| n.to_string_lossy().into_owned());
            }
            (s, "simulate")
        }
    };
    let outcome = run::run(&scn)?;
    let summary = summary::build(command, &scn, &outcome, started.elapsed());
    let summary_json =
        serde_json::to_value(&summary).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    Ok(SimOutcome {
        scenario: scn,
        run: outcome,
        summary,
        summary_json,
    })
}
