//! Running a scenario: the CIC reference and the chosen joint models side by side
//! ([`impmap::sim::Comparison`]), sampled into a [`RunRecord`] at the output interval.
//!
//! Sampling happens between integration steps, never inside one: the loop advances the
//! comparison by one output stride of `Comparison::step` calls (timed on their own), then
//! records every live model.

use crate::error::AppResult;
use crate::record::{FailureRecord, RunRecord};
use crate::simulate::export::TimeseriesStream;
use crate::simulate::scenario::{Scenario, ScenarioForce};
use impmap::force::ForceInput;
use impmap::mapping::Method;
use impmap::robot::{KinematicState, PlanarArm, SerialChain, TaskPose};
use impmap::sim::{Comparison, ComparisonConfig, ErrorStats};
use impmap::Vector;
use std::path::Path;
use std::time::{Duration, Instant};

/// Final statistics of one joint model, over every integration step.
#[derive(Debug, Clone)]
pub struct ModelOutcome {
    /// The method.
    pub method: Method,
    /// Error maxima against CIC, per run and per window; `e = X_model − X_CIC` [m].
    pub stats: ErrorStats<2>,
    /// `Some` when the model stopped early.
    pub failure: Option<FailureRecord>,
}

/// What a run produced: the sampled record and the statistics of every step.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The samples at the output interval.
    pub record: RunRecord,
    /// Statistics of each joint model, in the scenario's order.
    pub models: Vec<ModelOutcome>,
    /// `max ‖X_CIC − X₀‖` over every step [m].
    pub cic_peak_displacement: f64,
    /// `Some` when the CIC reference itself diverged (a step too large for the gains).
    pub cic_failure: Option<FailureRecord>,
    /// When the CIC reference first left the robot's reachable workspace [s], if it did.
    pub cic_left_workspace: Option<f64>,
    /// Error windows `[start, end]` [s], in the order of [`ErrorStats::window_max`].
    pub windows: Vec<(f64, f64)>,
    /// Integration steps taken.
    pub steps: u64,
    /// Wall time of the `Comparison::step` calls alone.
    pub integration: Duration,
}

/// Runs `scn` to its end time.
///
/// # Errors
/// [`crate::error::AppError::Core`] when the comparison cannot be built (only for a scenario
/// that bypassed validation).
pub fn run(scn: &Scenario) -> AppResult<RunOutcome> {
    run_observed(scn, &mut |_| {})
}

/// [`run`], calling `progress(steps done)` after every output sample.
///
/// # Errors
/// As [`run`].
pub fn run_observed(scn: &Scenario, progress: &mut dyn FnMut(u64)) -> AppResult<RunOutcome> {
    run_to(scn, progress, None)
}

/// [`run_observed`], writing `timeseries.csv` to `csv` while the run goes on
/// ([`TimeseriesStream`]): memory stays flat whatever the number of rows, and the outcome's
/// record is the figures' (every sample, or every k-th of a long run).
///
/// # Errors
/// As [`run`], and [`crate::error::AppError::Io`] naming `csv` when it cannot be written.
pub fn run_streamed(scn: &Scenario, progress: &mut dyn FnMut(u64), csv: &Path) -> AppResult<RunOutcome> {
    run_to(scn, progress, Some(csv))
}

fn run_to(scn: &Scenario, progress: &mut dyn FnMut(u64), csv: Option<&Path>) -> AppResult<RunOutcome> {
    match &scn.force {
        ScenarioForce::Segments(p) => run_with(scn, p.clone(), progress, csv),
        ScenarioForce::Log { samples, .. } => run_with(scn, samples.clone(), progress, csv),
    }
}

fn failure_record(f: &impmap::sim::Failure) -> FailureRecord {
    FailureRecord {
        time: f.time,
        reason: f.error.to_string(),
    }
}

/// The failure record of a joint model, its reason pointing at the reference when the model
/// failed after the reference left the workspace at `left` [s] ([`impmap::sim::Failure::reason`]).
pub(crate) fn model_failure_record(f: &impmap::sim::Failure, left: Option<f64>) -> FailureRecord {
    FailureRecord {
        time: f.time,
        reason: f.reason(left),
    }
}

fn run_with<F: ForceInput<2>>(
    scn: &Scenario,
    force: F,
    progress: &mut dyn FnMut(u64),
    csv: Option<&Path>,
) -> AppResult<RunOutcome> {
    let windows = scn.windows();
    let cfg = ComparisonConfig {
        robot: scn.robot,
        gains: scn.gains,
        equilibrium: scn.equilibrium,
        methods: scn.methods.clone(),
        solver: scn.solver,
        step: scn.step,
        singularity_threshold: scn.singularity_threshold,
        windows: windows.clone(),
    };
    let mut sim: Comparison<PlanarArm<2>, F, 2, 2> = Comparison::new(cfg, force)?;
    let steps = scn.steps();
    let stride = scn.output_stride();
    let samples = (steps / stride + 1) as usize;

    let x0 = *sim.equilibrium_task();
    let mut record = RunRecord::new(
        &scn.name,
        scn.robot.link_lengths().to_vec(),
        scn.equilibrium.as_slice(),
        x0.as_slice(),
        &scn.methods,
        crate::simulate::export::record_capacity(samples, csv.is_some()),
    );
    let mut stream = csv
        .map(|p| TimeseriesStream::create(p, &record, samples))
        .transpose()?;

    let mut kin = KinematicState::default();
    sample(&sim, &mut record, &mut kin);
    let mut integration = Duration::ZERO;
    let mut done = 0;
    while done < steps {
        let chunk = stride.min(steps - done);
        let started = Instant::now();
        for _ in 0..chunk {
            sim.step();
        }
        integration += started.elapsed();
        done += chunk;
        if done % stride == 0 {
            sample(&sim, &mut record, &mut kin);
            if let Some(s) = stream.as_mut() {
                s.take(&mut record);
            }
        }
        progress(done);
    }
    if let Some(s) = stream {
        record = s.finish(record)?;
    }

    let left = sim.cic_left_workspace();
    for (rec, lane) in record.models.iter_mut().zip(sim.lanes()) {
        rec.failure = lane.failure().map(|f| model_failure_record(f, left));
    }
    let models = sim
        .lanes()
        .iter()
        .map(|lane| ModelOutcome {
            method: lane.method(),
            stats: lane.stats().clone(),
            failure: lane.failure().map(|f| model_failure_record(f, left)),
        })
        .collect();
    Ok(RunOutcome {
        record,
        models,
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_left_workspace: left,
        cic_failure: sim.cic_failure().map(failure_record),
        windows,
        steps: sim.steps_done(),
        integration,
    })
}

/// Appends one sample of every live model at the comparison's current time. Generic over the
/// chain, so any `(N, M)` is recorded by the same code.
pub(crate) fn sample<R, F, const N: usize, const M: usize>(
    sim: &Comparison<R, F, N, M>,
    rec: &mut RunRecord,
    kin: &mut KinematicState<N, M, R::Pose>,
) where
    R: SerialChain<N, M>,
    F: ForceInput<M>,
{
    let t = sim.time();
    let f = sim.force().force(t);
    let x_cic = sim.cic_failure().is_none().then(|| sim.cic_position());
    let nan = Vector::<M>::repeat(f64::NAN);
    rec.push_reference(t, &f, &x_cic.as_ref().map_or(nan, task_coordinates));
    for (m, lane) in rec.models.iter_mut().zip(sim.lanes()) {
        if lane.failure().is_some() {
            continue;
        }
        let st = lane.state();
        let imp = sim.impedance(lane, &f, kin);
        let robot = sim.robot();
        let error = x_cic.as_ref().map_or(nan, |c| robot.task_error(&kin.x, c));
        let measure = robot.singularity_measure(&kin.j);
        m.series
            .push(&st.pos, &st.vel, &task_coordinates(&kin.x), &error, measure, &imp);
    }
}

/// A pose's task coordinates: its deviation from the base frame's origin (the vector itself
/// for vector tasks).
fn task_coordinates<const M: usize, P: TaskPose<M>>(x: &P) -> Vector<M> {
    x.deviation_from(&P::origin())
}
