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

/// The solvers that keep an undamped mode bounded for small enough steps (ode3, ode4, ode5:
/// their stability regions contain a piece of the imaginary axis), less `chosen`, as
/// "ode4 or ode5".
fn other_solvers(chosen: Solver) -> String {
    let names: Vec<&str> = [Solver::Ode3, Solver::Ode4, Solver::Ode5]
        .into_iter()
        .filter(|&s| s != chosen)
        .map(Solver::name)
        .collect();
    match names.as_slice() {
        [a, b] => format!("{a} or {b}"),
        [a, b, c] => format!("{a}, {b} or {c}"),
        _ => names.join(", "),
    }
}

/// A per-step amplification for messages: `1.306` below a million, `6.053e30` beyond.
fn per_step(a: f64) -> String {
    if a < 1e6 {
        format!("{a:.3}")
    } else {
        format!("{a:.3e}")
    }
}

/// A growth factor for messages: `1.23e5-fold`, or `more than 1e308-fold` once it overflows.
fn fold(growth: f64) -> String {
    if growth.is_finite() {
        format!("{growth:.2e}-fold")
    } else {
        "more than 1e308-fold".to_string()
    }
}

/// How `s` limits the step: the limit and the stiffest mode, or the undamped mode that no step
/// of this solver keeps (without advice on what to choose).
fn limit_text(s: &StabilityCheck) -> String {
    let (re, im) = s.limiting_mode;
    if s.step_limit > 0.0 {
        format!(
            "h ≤ {:.3e} s (the stiffest mode λ = {re:.3e} ± {:.3e}i 1/s)",
            s.step_limit,
            im.abs()
        )
    } else {
        format!(
            "which has no stable step for the undamped mode λ = {re:.3e} ± {:.3e}i 1/s",
            im.abs()
        )
    }
}

/// What the stability check of an admittance controller's integration needs: its
/// impedance is integrated by `solver` with `substeps` steps of `period / substeps` per
/// control cycle.
#[derive(Debug, Clone)]
pub struct ControllerPreflight<'a> {
    /// The experiment file, as named in messages.
    pub file: &'a str,
    /// 1-based line of `key`.
    pub line: usize,
    /// The written key that sets the step: `controller.substeps`, else `plant.control_period`.
    pub key: &'static str,
    /// The controller's solver.
    pub solver: Solver,
    /// Control period \[s\].
    pub period: f64,
    /// Solver steps per control cycle, `≥ 1`.
    pub substeps: usize,
    /// Control cycles of one run.
    pub cycles: u64,
    /// The stability of `solver` with the step `period / substeps` on the experiment's gains.
    pub stability: StabilityCheck,
}

/// The warning of `p`, or the error that refuses it: as [`preflight`] for a scenario's step,
/// with the controller's step `h = period / substeps` and the steps of one run.
///
/// # Errors
/// [`AppError::Scenario`] at `p.key` when the run would grow its fastest mode more than
/// [`GROWTH_LIMIT`]-fold and `allow_unstable` is false.
pub fn controller_preflight(p: &ControllerPreflight, allow_unstable: bool) -> AppResult<Vec<String>> {
    let s = &p.stability;
    if s.is_stable() {
        return Ok(Vec::new());
    }
    let substeps = p.substeps.max(1);
    let h = p.period / substeps as f64;
    let steps = p.cycles.saturating_mul(substeps as u64);
    let advice = if s.step_limit > 0.0 {
        let needed = (p.period / (0.9 * s.step_limit)).ceil();
        if needed <= 1e6 {
            format!("; choose controller.substeps >= {needed:.0}")
        } else {
            "; lower the gains' stiffness or raise their mass".to_string()
        }
    } else {
        format!(
            "; add damping or choose controller.solver = {}",
            other_solvers(p.solver)
        )
    };
    let text = format!(
        "the controller's step h = control_period / substeps = {} s / {substeps} = {h:e} s is beyond the linear stability limit of {} for these gains, {}: each step amplifies that mode {}-fold, {} over the {steps} steps of a run{advice}",
        p.period,
        p.solver,
        limit_text(s),
        per_step(s.amplification),
        fold(s.growth_over(steps)),
    );
    if s.growth_over(steps) > GROWTH_LIMIT && !allow_unstable {
        return Err(AppError::Scenario {
            file: p.file.to_string(),
            line: p.line,
            key: p.key.into(),
            message: format!("{text}; every run would diverge (pass --allow-unstable to check it anyway)"),
        });
    }
    Ok(vec![format!("{}:{}: `{}`: {text}", p.file, p.line, p.key)])
}

/// The warning for a replayed log whose samples at `times` [s] are closer than the
/// controller's `period` [s] somewhere, or `None`: the controller reads the force once per
/// cycle, so what the log holds between two cycles is never seen (as by a real controller at
/// that rate).
#[must_use]
pub fn log_finer_than_period(file: &str, times: &[f64], period: f64) -> Option<String> {
    let dt = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    (dt < period * (1.0 - 1e-9)).then(|| {
        // Twelve significant digits: the difference of two times written in decimal.
        let dt: f64 = format!("{dt:.11e}").parse().unwrap_or(dt);
        format!(
            "{file}: the log has samples {dt:e} s apart, finer than the control period {period} s; the controller reads the force once per cycle, so what the log holds between two cycles is not seen (resample it to the control rate, or choose a shorter plant.control_period)"
        )
    })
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
        let limit = if s.step_limit > 0.0 {
            format!(
                "h ≤ {:.3e} s (the stiffest mode λ = {re:.3e} ± {:.3e}i 1/s); choose step <= {suggestion}",
                s.step_limit,
                im.abs()
            )
        } else {
            format!(
                "which has no stable step for the undamped mode λ = {re:.3e} ± {:.3e}i 1/s; add damping or choose {}",
                im.abs(),
                other_solvers(p.solver)
            )
        };
        let text = format!(
            "h = {} s is beyond the linear stability limit of {} for these gains, {limit}: each step amplifies that mode {}-fold, {} over the {} steps",
            p.step,
            p.solver,
            per_step(s.amplification),
            fold(growth),
            p.steps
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

    use impmap::integrate::stability::check;
    use impmap::CartesianGains;

    /// An undamped 2-D impedance of stiffness `k` [N/m] on 1 kg: ode3 keeps it bounded for
    /// `h ω < √3`.
    fn undamped(k: f64) -> CartesianGains<2> {
        CartesianGains::diagonal([1.0, 1.0], [0.0, 0.0], [k, k]).unwrap()
    }

    fn refusal(solver: Solver, k: f64, steps: u64) -> String {
        let p = Preflight {
            file: "s.toml",
            step_line: 7,
            solver,
            step: 0.5,
            steps,
            stability: check(solver, 0.5, &undamped(k)),
            pulses: Vec::new(),
            log_interval: None,
        };
        match preflight(&p, false) {
            Err(e) => e.to_string(),
            Ok(w) => panic!("not refused: {w:?}"),
        }
    }

    #[test]
    fn advice_never_names_the_solver_already_chosen_nor_prints_inf_fold() {
        let ode3 = refusal(Solver::Ode3, 100.0, 1_000_000_000);
        assert!(!ode3.contains("inf-fold"), "{ode3}");
        assert!(ode3.contains("more than 1e308-fold"), "{ode3}");
        // ω = 1e10 rad/s: ode3's limit is tiny (the modes' round-off at this stiffness makes it
        // smaller than √3/ω) but a limit, not a reason to choose ode3, which the message used
        // to advise below 1e-9 s.
        let stiff = refusal(Solver::Ode3, 1e20, 10);
        assert!(!stiff.contains("choose ode3"), "{stiff}");
        assert!(stiff.contains("h ≤ "), "{stiff}");
        assert_eq!(other_solvers(Solver::Ode3), "ode4 or ode5");
        assert_eq!(other_solvers(Solver::Ode5), "ode3 or ode4");
    }
}
