//! Running a URDF experiment: every method's closed loop ([`impmap_sim::chain::ChainLoop`]:
//! operator, six-axis sensor, controller, the chain's plant and its own CIC twin), advanced
//! together one control period at a time.
//!
//! The loop is written once, generic in the joint count and the task (`M = 6` or `3`);
//! [`on_task`] picks both.
//!
//! The runs are independent (each has its own arm, operator and a sensor started from the same
//! seed); they are advanced in lockstep only so that one `timeseries.csv` row holds every
//! method at the same time. Statistics are folded every cycle and samples streamed, so memory
//! does not grow with the run.

use super::config::ChainExperiment;
use super::task::{on_task, ExperimentTask, TaskRun};
use crate::error::{AppError, AppResult};
use crate::record::{FailureRecord, RunRecord};
use crate::simulate::chain::run::{ChainModelOutcome, ChainOutcome};
use crate::simulate::chain::scenario::TaskKind;
use crate::simulate::export::{record_capacity, TimeseriesStream};
use impmap::control::{ControllerConfig, Limits, Mode};
use impmap::mapping::{map_to_joint, Method};
use impmap::plant::{ChainPlantConfig, PlantKind};
use impmap::robot::{Chain, KinematicState, SerialChain};
use impmap::{CartesianGains, Vector};
pub use impmap_sim::chain::ChainSource as Source;
use impmap_sim::chain::{ChainLoop, ChainLoopConfig, ChainPlantKind, ChainStats};
use impmap_sim::Failure;
use std::path::Path;
use std::time::{Duration, Instant};

/// Statistics of one run: the loop's own, folded every control cycle (the rotation fields
/// stay 0 for a position task, whose summary leaves them out), and its failure.
#[derive(Debug, Clone)]
pub struct LaneStats {
    /// Errors, tracking, drift, singularity, force and the counted events of the run.
    pub stats: ChainStats,
    /// `Some` when the run stopped early.
    pub failure: Option<FailureRecord>,
}

/// The label of a controller mode in outputs: `SMM`, `CCT`, `LDMM` or `CIC`.
#[must_use]
pub fn mode_label(mode: Mode) -> &'static str {
    match mode {
        Mode::Joint(m) => m.label(),
        Mode::Cic => "CIC",
    }
}

/// One run of a controller mode: its closed loop on the chain, for a task of `M`
/// coordinates with pose type `P`.
pub(crate) type Lane<'a, const N: usize, const M: usize, P> = ChainLoop<'a, N, M, P>;

/// The closed loop of `mode` on `c` under `exp`, at rest at `θ₀`, reading from `source`.
///
/// # Errors
/// [`AppError::Core`] when the controller or the plant cannot be built.
pub(crate) fn lane<'a, const N: usize, const M: usize, P>(
    exp: &ChainExperiment,
    c: &'a Chain<N>,
    mode: Mode,
    source: Source<'a>,
) -> AppResult<Lane<'a, N, M, P>>
where
    P: ExperimentTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    let plant = match exp.plant.kind {
        PlantKind::Ideal => ChainPlantKind::Ideal,
        PlantKind::Dynamic => ChainPlantKind::Dynamic(plant_config::<N>(exp)),
    };
    Ok(ChainLoop::new(ChainLoopConfig {
        controller: controller_config::<N, M, P>(exp, c, mode)?,
        sensor: exp.controller.sensor,
        control_period: exp.control_period(),
        plant,
        velocity_limits: velocity_limits::<N>(exp),
        operator: exp.operator,
        sim_sensor: exp.sensor,
        source,
    })?)
}

/// The plant's joint velocity limits [rad/s] (`∞` where none is given).
pub(crate) fn velocity_limits<const N: usize>(exp: &ChainExperiment) -> [f64; N] {
    std::array::from_fn(|i| exp.plant.velocity_limits.get(i).copied().unwrap_or(f64::INFINITY))
}

impl LaneStats {
    /// The statistics of `lane` so far, with its failure.
    pub(crate) fn of<const N: usize, const M: usize, P>(lane: &Lane<'_, N, M, P>) -> Self
    where
        P: ExperimentTask<M>,
        Chain<N>: SerialChain<N, M, Pose = P>,
    {
        Self {
            stats: *lane.stats(),
            failure: lane.failure().map(failure_record),
        }
    }
}

/// The record of a loop's failure.
pub(crate) fn failure_record(f: &Failure) -> FailureRecord {
    FailureRecord {
        time: f.time,
        reason: f.to_string(),
    }
}

/// What a run produced: the figures' outcome (thinned record, per-model statistics in the
/// simulation's shape) and each run's own statistics.
pub struct ExperimentOutcome {
    /// Record (thinned when long) and per-model statistics, as for a URDF simulation; the
    /// record's reference columns are the reference run's twin and processed wrench.
    pub chain: ChainOutcome,
    /// Each run's statistics, in the experiment's method order.
    pub lanes: Vec<(Method, LaneStats)>,
    /// The method whose twin and processed wrench fill the reference columns.
    pub reference: Method,
}

/// The controller configuration of one run of `exp` in `mode` on `c`, for the task of pose
/// type `P` (`M` coordinates): the experiment's gains, solver, limits and null space, and its
/// sensor processing for that task ([`ExperimentTask::controller_sensor`]).
///
/// # Errors
/// [`AppError::Usage`] for gains of another task; [`AppError::Core`] for null-space gains of
/// the wrong size.
pub fn controller_config<'a, const N: usize, const M: usize, P>(
    exp: &ChainExperiment,
    c: &'a Chain<N>,
    mode: Mode,
) -> AppResult<ControllerConfig<&'a Chain<N>, N, M>>
where
    P: ExperimentTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    let g = task_gains::<M, P>(exp)?;
    let q0 = Vector::<N>::from_column_slice(&exp.equilibrium);
    let s = &exp.controller;
    let mut cfg = ControllerConfig::new(c, mode, g, q0);
    cfg.solver = s.solver;
    cfg.substeps = s.substeps;
    cfg.sensor = P::controller_sensor(&s.sensor);
    cfg.limits = Limits {
        max_velocity: s.max_velocity.as_ref().map(|v| Vector::<N>::from_column_slice(v)),
        max_acceleration: s
            .max_acceleration
            .as_ref()
            .map(|v| Vector::<N>::from_column_slice(v)),
    };
    cfg.singularity_threshold = s.singularity_threshold;
    cfg.singularity_warning = s.singularity_warning;
    cfg.max_dt = cfg.max_dt.max(2.0 * exp.control_period());
    cfg.nullspace = match &exp.nullspace {
        Some(ns) => Some(ns.gains::<N>()?),
        None => None,
    };
    Ok(cfg)
}

/// The plant configuration of `exp` for `N` joints.
#[must_use]
pub fn plant_config<const N: usize>(exp: &ChainExperiment) -> ChainPlantConfig<N> {
    exp.plant.config::<N>()
}

fn task_gains<const M: usize, P: ExperimentTask<M>>(exp: &ChainExperiment) -> AppResult<CartesianGains<M>> {
    P::gains(&exp.gains).ok_or_else(|| {
        AppError::Usage(format!(
            "the gains do not match the {} task (a defect: the reader sizes them)",
            P::KIND.name()
        ))
    })
}

/// The first three components of `v` (the position or force part).
fn head3<const M: usize>(v: &Vector<M>) -> Vector<3> {
    Vector::<3>::new(v[0], v[1], v[2])
}

/// The norm of components 3..6 of `v`, 0 when it has fewer (the rotation part of a pose).
fn tail3_norm<const M: usize>(v: &Vector<M>) -> f64 {
    if M >= 6 {
        Vector::<3>::new(v[3], v[4], v[5]).norm()
    } else {
        0.0
    }
}

/// Control cycles between two progress reports.
const PROGRESS_EVERY: usize = 1000;

/// Runs every method of `exp` for `cycles` control periods, reading from `source`, writing
/// `timeseries.csv` to `csv` as it goes; `progress(cycles done over every run)`.
///
/// # Errors
/// [`AppError::Core`] when a controller or plant cannot be built (an experiment that bypassed
/// validation, or a URDF whose mass matrix is singular at `θ₀`); [`AppError::Io`] when the CSV
/// cannot be written. A run whose plant diverges is not an error: it stops and says why.
pub fn run_streamed(
    exp: &ChainExperiment,
    methods: &[Method],
    source: Source<'_>,
    cycles: usize,
    csv: &Path,
    progress: &mut dyn FnMut(u64),
) -> AppResult<ExperimentOutcome> {
    on_task(
        exp,
        Streamed {
            exp,
            methods,
            source,
            cycles,
            csv,
            progress,
        },
    )
}

/// [`run_streamed`]'s arguments, run on the chain and task by [`on_task`].
struct Streamed<'x> {
    exp: &'x ChainExperiment,
    methods: &'x [Method],
    source: Source<'x>,
    cycles: usize,
    csv: &'x Path,
    progress: &'x mut dyn FnMut(u64),
}

impl TaskRun for Streamed<'_> {
    type Output = ExperimentOutcome;

    fn run<const N: usize, const M: usize, P>(self, c: &Chain<N>) -> AppResult<ExperimentOutcome>
    where
        P: ExperimentTask<M>,
        Chain<N>: SerialChain<N, M, Pose = P>,
    {
        run_n::<N, M, P>(self, c)
    }
}

#[allow(clippy::too_many_lines)]
fn run_n<const N: usize, const M: usize, P>(a: Streamed<'_>, c: &Chain<N>) -> AppResult<ExperimentOutcome>
where
    P: ExperimentTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    let Streamed {
        exp,
        methods,
        source,
        cycles,
        csv,
        progress,
    } = a;
    let gains = task_gains::<M, P>(exp)?;
    let q0 = Vector::<N>::from_column_slice(&exp.equilibrium);
    let period = exp.control_period();
    let mut lanes: Vec<Lane<'_, N, M, P>> = Vec::with_capacity(methods.len());
    for &m in methods {
        lanes.push(lane(exp, c, Mode::Joint(m), source)?);
    }
    let reference = methods.iter().position(|&m| m == Method::Ldmm).unwrap_or(0);
    let x0 = c.pose(&q0);
    let stride = exp.output_stride();
    let samples = cycles / stride + 1;
    let mut record = RunRecord::new(
        &exp.name,
        Vec::new(),
        q0.as_slice(),
        P::of_pose(&x0).coordinates().as_slice(),
        methods,
        record_capacity(samples, true),
    )
    .with_coordinates(P::KIND.coordinates());
    let mut stream = TimeseriesStream::create(csv, &record, samples)?;
    let mut kin = KinematicState::<N, M, P>::default();
    let mut ref_peak = (0.0_f64, 0.0_f64);

    let sample =
        |lanes: &[Lane<'_, N, M, P>], t: f64, rec: &mut RunRecord, kin: &mut KinematicState<N, M, P>| {
            let r = &lanes[reference];
            let twin = if r.failure().is_none() {
                r.twin().coordinates()
            } else {
                Vector::<M>::repeat(f64::NAN)
            };
            rec.push_reference(t, &r.output().force, &twin);
            for ((m, lane), method) in rec.models.iter_mut().zip(lanes).zip(methods) {
                if lane.failure().is_some() {
                    continue;
                }
                let st = lane.arm_state();
                let tw = lane.twin();
                let out = lane.output();
                SerialChain::<N, M>::kinematic_state_into(c, &out.q_cmd, &out.qd_cmd, &out.force, kin);
                let error = SerialChain::<N, M>::task_error(c, &kin.x, &tw);
                let measure = SerialChain::<N, M>::singularity_measure(c, &kin.j);
                let imp = map_to_joint(*method, kin, gains.impedance());
                m.series.push(
                    &st.pos,
                    &st.vel,
                    &P::of_pose(&c.pose(&st.pos)).coordinates(),
                    &error,
                    measure,
                    &imp,
                );
            }
        };
    sample(&lanes, 0.0, &mut record, &mut kin);
    stream.take(&mut record);

    let started = Instant::now();
    let mut handing = Duration::ZERO;
    for k in 0..cycles {
        if k % PROGRESS_EVERY == 0 {
            progress((k * lanes.len()) as u64);
        }
        let t = k as f64 * period;
        for lane in &mut lanes {
            if lane.failure().is_some() {
                continue;
            }
            // A failure stops the lane; it is in the lane's record.
            let _ = lane.step();
        }
        let r = &lanes[reference];
        if r.failure().is_none() {
            let d = P::cic_deviation(r.equilibrium_task(), r.twin_state());
            ref_peak.0 = ref_peak.0.max(head3(&d).norm());
            ref_peak.1 = ref_peak.1.max(tail3_norm(&d));
        }
        if (k + 1) % stride == 0 {
            let t_hand = Instant::now();
            sample(&lanes, t + period, &mut record, &mut kin);
            stream.take(&mut record);
            handing += t_hand.elapsed();
        }
    }
    let integration = started.elapsed().saturating_sub(handing);
    progress((cycles * lanes.len()) as u64);
    let mut record = stream.finish(record)?;
    let stats: Vec<LaneStats> = lanes.iter().map(LaneStats::of).collect();
    for (rec, s) in record.models.iter_mut().zip(&stats) {
        rec.failure.clone_from(&s.failure);
    }
    let arm = crate::simulate::chain::run::arm_points(c, &q0);
    let pose = P::KIND == TaskKind::Pose;
    let models = stats
        .iter()
        .zip(methods)
        .map(|(l, &method)| ChainModelOutcome {
            method,
            max_position_error: l.stats.max_error_norm,
            max_error_abs: Vec::new(),
            max_rotation_error: pose.then_some(l.stats.max_rotation_error),
            windows: Vec::new(),
            final_position_error: l.stats.final_error_norm,
            final_rotation_error: pose.then_some(l.stats.final_rotation_error),
            min_singularity_measure: l.stats.min_singularity_measure,
            failure: l.failure.clone(),
        })
        .collect();
    Ok(ExperimentOutcome {
        chain: ChainOutcome {
            record,
            models,
            cic_peak_displacement: ref_peak.0,
            cic_peak_rotation: pose.then_some(ref_peak.1),
            cic_failure: None,
            cic_left_workspace: None,
            cic_rotation_reached_pi: None,
            arm,
            windows: Vec::new(),
            steps: cycles as u64,
            integration,
        },
        lanes: stats.into_iter().zip(methods).map(|(l, &m)| (m, l)).collect(),
        reference: methods[reference],
    })
}
