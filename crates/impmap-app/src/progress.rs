//! The progress bar of long runs: steps done, steps per second, elapsed time and an ETA, on
//! stderr, only when stdout is a terminal and `--quiet` is not given (so pipes, files and CI
//! logs stay clean). Updated between output samples, never inside an integration step.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// A progress bar over `total` steps, or nothing.
#[derive(Debug)]
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// A bar for `total` steps labelled `what`, shown when `enabled` and stdout is a terminal.
    #[must_use]
    pub fn new(total: u64, what: &str, enabled: bool) -> Self {
        if !(enabled && std::io::stdout().is_terminal()) {
            return Self(None);
        }
        let bar = ProgressBar::new(total);
        let style = ProgressStyle::with_template(
            "{msg} [{bar:30}] {human_pos}/{human_len} steps, {per_sec}, {elapsed} elapsed, ETA {eta}",
        )
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_message(what.to_string());
        Self(Some(bar))
    }

    /// A bar over `total` cells of a sweep labelled `what` (cells done, cells per second,
    /// ETA), shown when `enabled` and stdout is a terminal.
    #[must_use]
    pub fn cells(total: u64, what: &str, enabled: bool) -> Self {
        if !(enabled && std::io::stdout().is_terminal()) {
            return Self(None);
        }
        let bar = ProgressBar::new(total);
        let style = ProgressStyle::with_template(
            "{msg} [{bar:30}] {human_pos}/{human_len} cells, {per_sec}, {elapsed} elapsed, ETA {eta}",
        )
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_message(what.to_string());
        Self(Some(bar))
    }

    /// No bar (for library callers and tests).
    #[must_use]
    pub const fn hidden() -> Self {
        Self(None)
    }

    /// Steps done so far.
    pub fn set(&self, done: u64) {
        if let Some(b) = &self.0 {
            b.set_position(done);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

/// Runs `run` with a progress callback over `total` steps, shown as a bar labelled `what`
/// when `enabled` and stdout is a terminal (see [`Progress::new`]); the bar is cleared after.
pub fn with_bar<T>(total: u64, what: &str, enabled: bool, run: impl FnOnce(&mut dyn FnMut(u64)) -> T) -> T {
    let bar = Progress::new(total, what, enabled);
    let out = run(&mut |done| bar.set(done));
    bar.finish();
    out
}

/// A rough run-time estimate [s] of `steps` steps of `models` models (CIC included), from the
/// benchmark figures (BENCHMARKS.md §1 and §8): about 0.1 µs per model-step on the planar arm,
/// 3 µs on a 6- or 7-joint chain with a pose task.
#[must_use]
pub fn estimate_seconds(steps: u64, models: usize, per_model_step: f64) -> f64 {
    steps as f64 * models as f64 * per_model_step
}

/// Seconds per model-step of the planar comparison (BENCHMARKS.md §1).
pub const PLANAR_MODEL_STEP: f64 = 0.1e-6;
/// Seconds per model-step of a 6- or 7-joint pose comparison (BENCHMARKS.md §8).
pub const CHAIN_MODEL_STEP: f64 = 3e-6;
