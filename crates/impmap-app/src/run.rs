//! Running a scenario: the CIC reference and the chosen joint models side by side
//! ([`impmap::sim::Comparison`]), sampled into a [`RunRecord`] at the output interval.
//!
//! Sampling happens between integration steps, never inside one: the loop advances the
//! comparison by one output stride of `Comparison::step` calls (timed on their own), then
//! records every live model.

use crate::error::AppResult;
use crate::record::{FailureRecord, ModelRecord, ModelSeries, RunRecord};
use crate::scenario::{Scenario, ScenarioForce};
use impmap::force::ForceInput;
use impmap::mapping::{JointStiffness, Method};
use impmap::robot::{KinematicState, PlanarArm, SerialChain};
use impmap::sim::{Comparison, ComparisonConfig, ErrorStats};
use impmap::{Matrix, Vector};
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
    match &scn.force {
        ScenarioForce::Segments(p) => run_with(scn, p.clone()),
        ScenarioForce::Log { samples, .. } => run_with(scn, samples.clone()),
    }
}

fn row_major(m: &Matrix<2, 2>) -> [f64; 4] {
    [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]
}

fn pair(v: &Vector<2>) -> [f64; 2] {
    [v[0], v[1]]
}

fn failure_record(f: &impmap::sim::Failure) -> FailureRecord {
    FailureRecord {
        time: f.time,
        reason: f.error.to_string(),
    }
}

fn run_with<F: ForceInput<2>>(scn: &Scenario, force: F) -> AppResult<RunOutcome> {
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
    let mut record = RunRecord {
        name: scn.name.clone(),
        link_lengths: *scn.robot.link_lengths(),
        q0: pair(&scn.equilibrium),
        x0: pair(&x0),
        t: Vec::with_capacity(samples),
        force: Vec::with_capacity(samples),
        cic_x: Vec::with_capacity(samples),
        models: scn
            .methods
            .iter()
            .map(|&method| ModelRecord {
                method,
                series: ModelSeries::with_capacity(samples),
                failure: None,
            })
            .collect(),
    };

    let mut kin = KinematicState::<2, 2>::default();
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
        }
    }

    for (rec, lane) in record.models.iter_mut().zip(sim.lanes()) {
        rec.failure = lane.failure().map(failure_record);
    }
    let models = sim
        .lanes()
        .iter()
        .map(|lane| ModelOutcome {
            method: lane.method(),
            stats: lane.stats().clone(),
            failure: lane.failure().map(failure_record),
        })
        .collect();
    Ok(RunOutcome {
        record,
        models,
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_failure: sim.cic_failure().map(failure_record),
        windows,
        steps: sim.steps_done(),
        integration,
    })
}

/// Appends one sample of every live model at the comparison's current time.
fn sample<F: ForceInput<2>>(
    sim: &Comparison<PlanarArm<2>, F, 2, 2>,
    rec: &mut RunRecord,
    kin: &mut KinematicState<2, 2>,
) {
    let t = sim.time();
    let f = sim.force().force(t);
    let x_cic = if sim.cic_failure().is_none() {
        sim.cic_position()
    } else {
        Vector::repeat(f64::NAN)
    };
    rec.t.push(t);
    rec.force.push(pair(&f));
    rec.cic_x.push(pair(&x_cic));
    for (m, lane) in rec.models.iter_mut().zip(sim.lanes()) {
        if lane.failure().is_some() {
            continue;
        }
        let st = lane.state();
        let imp = sim.impedance(lane, &f, kin);
        let robot = sim.robot();
        let s = &mut m.series;
        s.q.push(pair(&st.pos));
        s.qd.push(pair(&st.vel));
        s.x.push(pair(&kin.x));
        s.error.push(pair(&robot.task_error(&kin.x, &x_cic)));
        s.singularity.push(robot.singularity_measure(&kin.j));
        s.mass.push(row_major(&imp.mass));
        s.damping.push(row_major(&imp.damping));
        s.stiffness.push(match imp.stiffness {
            JointStiffness::Joint(k) => row_major(&k),
            JointStiffness::Quasi(k) => row_major(&k),
        });
    }
}
