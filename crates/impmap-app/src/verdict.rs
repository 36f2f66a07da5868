//! Whether a run can be trusted, before and after it runs.
//!
//! Before: [`preflight`] checks a scenario's step against the solver's linear stability limit
//! for its gains (`impmap::integrate::stability`), and its force pulses against the step. A
//! step beyond the limit is a warning; one whose fastest mode would grow more than
//! [`GROWTH_LIMIT`]-fold over the run is an error (file, line, `simulation.step`) unless
//! `--allow-unstable` is given. A pulse shorter than [`MIN_PULSE_STEPS`] steps, or a force log
//! sampled more finely than the step, is a warning: the solver would sample it coarsely or
//! miss it.
//!
//! After: the exit code says whether the results are trustworthy — [`EXIT_OK`] when every
//! model ran to the end, [`EXIT_MODEL_FAILED`] when a joint model stopped, and
//! [`EXIT_REFERENCE_FAILED`] when the CIC reference itself stopped, so nothing could be
//! compared with it from then on.

use crate::error::{AppError, AppResult};
use crate::record::FailureRecord;
use impmap::integrate::stability::StabilityCheck;
use impmap::integrate::Solver;

/// Every model ran to the end.
pub const EXIT_OK: u8 = 0;
/// A joint model stopped early (a singularity, divergence); its results end there.
pub const EXIT_MODEL_FAILED: u8 = 3;
/// The CIC reference stopped: the joint models are not comparable from then on.
pub const EXIT_REFERENCE_FAILED: u8 = 4;
/// A sweep stopped before its last cell (`--max-cells`); its finished cells are kept in the
/// output folder's partial-results file, and `--resume` continues from them.
pub const EXIT_INCOMPLETE: u8 = 5;
/// A run was interrupted (SIGINT/SIGTERM), as shells report it (128 + 2).
pub const EXIT_INTERRUPTED: u8 = 130;

/// Growth of the fastest mode over the run beyond which a scenario is refused (unless
/// `--allow-unstable`): a thousandfold is no longer a result.
pub const GROWTH_LIMIT: f64 = 1e3;

/// A pulse lasting fewer steps than this is warned about.
pub const MIN_PULSE_STEPS: f64 = 4.0;

/// How the reason of a closed-loop run's failure begins when its CIC twin (the reference it is
/// compared with) stopped: `impmap_sim::Failure`'s text for `Stage::Twin`.
pub const TWIN_STOPPED: &str = "the CIC twin stopped";

/// The exit code of closed-loop runs (`experiment`, `replay`), each beside its own CIC twin,
/// from their failures (`None`: ran to the end): [`EXIT_REFERENCE_FAILED`] when some run's
/// twin stopped (its model is not comparable from then on), [`EXIT_MODEL_FAILED`] when some
/// run stopped itself (its plant, a non-finite command), [`EXIT_OK`] otherwise — what the
/// codes mean for `simulate`.
pub fn loop_exit_code<'a>(failures: impl IntoIterator<Item = Option<&'a FailureRecord>>) -> u8 {
    let (mut twin, mut run) = (false, false);
    for f in failures.into_iter().flatten() {
        if f.reason.starts_with(TWIN_STOPPED) {
            twin = true;
        } else {
            run = true;
        }
    }
    exit_code(twin, run)
}

/// The exit code of a run with these failures.
#[must_use]
pub fn exit_code(reference_failed: bool, model_failed: bool) -> u8 {
    if reference_failed {
        EXIT_REFERENCE_FAILED
    } else if model_failed {
        EXIT_MODEL_FAILED
    } else {
        EXIT_OK
    }
}

/// What a scenario needs for its preflight: where its step is written and what it asks for.
#[derive(Debug, Clone)]
pub struct Preflight<'a> {
    /// The scenario file, as named in messages.
    pub file: &'a str,
    /// 1-based line of `simulation.step`.
    pub step_line: usize,
    /// The solver.
    pub solver: Solver,
    /// The step \[s\].
    pub step: f64,
    /// Steps of the run.
    pub steps: u64,
    /// The stability of `solver` with `step` on the scenario's gains.
    pub stability: StabilityCheck,
    /// `(index, line, duration [s])` of every force pulse.
    pub pulses: Vec<(usize, usize, f64)>,
    /// The smallest interval between two force-log samples \[s\], for a log.
    pub log_interval: Option<f64>,
}

/// Two significant digits, rounded down (a suggested step that is itself within the limit).
fn floor_2sig(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return v;
    }
    let p = 10f64.powf(v.log10().floor() - 1.0);
    (v / p).floor() * p
}

/// The warnings of `p`, or the error that refuses it.
///
/// # Errors
/// [`AppError::Scenario`] at `simulation.step` when the step would make the run diverge and
/// `allow_unstable` is false.
pub fn preflight(p: &Preflight, allow_unstable: bool) -> AppResult<Vec<String>> {
    let mut warnings = Vec::new();
    let s = &p.stability;
    if !s.is_stable() {
        let (re, im) = s.limiting_mode;
        let growth = s.growth_over(p.steps);
        let suggestion = floor_2sig(0.9 * s.step_limit);
        let suggestion = format!("{suggestion:.1e}");
        let limit = if s.step_limit > 1e-9 {
            format!(
                "h ≤ {:.3e} s (the stiffest mode λ = {re:.3e} ± {:.3e}i 1/s); choose step <= {suggestion}",
                s.step_limit,
                im.abs()
            )
        } else {
            format!(
                "which has no stable step for the undamped mode λ = {re:.3e} ± {:.3e}i 1/s; add damping or choose ode3, ode4 or ode5",
                im.abs()
            )
        };
        let text = format!(
            "h = {} s is beyond the linear stability limit of {} for these gains, {limit}: each step amplifies that mode {:.3}-fold, {growth:.2e}-fold over the {} steps",
            p.step, p.solver, s.amplification, p.steps
        );
        if growth > GROWTH_LIMIT && !allow_unstable {
            return Err(AppError::Scenario {
                file: p.file.to_string(),
                line: p.step_line,
                key: "simulation.step".into(),
                message: format!("{text}; the run would diverge (pass --allow-unstable to run it anyway)"),
            });
        }
        warnings.push(format!("{}:{}: `simulation.step`: {text}", p.file, p.step_line));
    }
    for &(i, line, duration) in &p.pulses {
        if duration < MIN_PULSE_STEPS * p.step {
            warnings.push(format!(
                "{}:{line}: `force.segments[{i}].duration`: {duration} s is {:.2} steps of h = {} s; a pulse shorter than {MIN_PULSE_STEPS} steps is sampled coarsely or missed between the stages; lengthen it or choose step <= {:.1e}",
                p.file,
                duration / p.step,
                p.step,
                floor_2sig(duration / MIN_PULSE_STEPS)
            ));
        }
    }
    if let Some(dt) = p.log_interval {
        if dt < p.step {
            warnings.push(format!(
                "{}: `force.csv`: the log has samples {dt:e} s apart, finer than the step h = {} s; the solver reads it only at its stage times, so content between them is skipped; choose step <= {dt:e} to use all of it",
                p.file, p.step
            ));
        }
    }
    Ok(warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stopped(reason: &str) -> FailureRecord {
        FailureRecord {
            time: 0.01,
            reason: reason.to_string(),
        }
    }

    /// The reason a stopped twin gives is the one the closed loop writes.
    #[test]
    fn a_stopped_twin_reads_as_the_reference() {
        let twin = impmap_sim::Failure {
            time: 0.01,
            stage: impmap_sim::Stage::Twin,
            error: impmap::Error::NonFinite { what: "state" },
        };
        let plant = impmap_sim::Failure {
            stage: impmap_sim::Stage::Plant,
            ..twin.clone()
        };
        let (t, p) = (stopped(&twin.to_string()), stopped(&plant.to_string()));
        assert_eq!(loop_exit_code([None, Some(&t)]), EXIT_REFERENCE_FAILED);
        assert_eq!(loop_exit_code([Some(&p), None]), EXIT_MODEL_FAILED);
        assert_eq!(loop_exit_code([Some(&p), Some(&t)]), EXIT_REFERENCE_FAILED);
        assert_eq!(loop_exit_code([None, None]), EXIT_OK);
    }
}
