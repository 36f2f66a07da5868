//! Running a URDF scenario: CIC and the chosen joint models side by side on the scenario's
//! chain and task, sampled into a [`RunRecord`] at the output interval.
//!
//! The chain's joint count is known at run time only; [`with_chain!`] dispatches once to the
//! const-generic comparison: [`PoseComparison`] for a pose task (CIC on SE(3)),
//! [`Comparison`] on the chain's position task or on its [`PlanarChain`] otherwise. Sampling,
//! recording and the statistics are written once for every size.

use super::scenario::{ChainScenario, TaskGains, TaskKind};
use crate::error::{AppError, AppResult};
use crate::record::{FailureRecord, RunRecord};
use crate::simulate::export::{record_capacity, TimeseriesStream};
use crate::simulate::run::sample;
use impmap::force::{ForceInput, ForceProfile};
use impmap::mapping::Method;
use impmap::robot::{Chain, KinematicState, Pose, SerialChain, TaskPose};
use impmap::sim::pose::{PoseComparison, PoseComparisonConfig};
use impmap::sim::{Comparison, ComparisonConfig, Failure};
use impmap::{with_chain, CartesianGains, Vector};
use std::path::Path;
use std::time::{Duration, Instant};

/// Final statistics of one joint model against CIC, over every integration step.
#[derive(Debug, Clone)]
pub struct ChainModelOutcome {
    /// The method.
    pub method: Method,
    /// `max |p − p_CIC|` [m] (for a planar task, `‖(x, y) − (x, y)_CIC‖`).
    pub max_position_error: f64,
    /// Per-coordinate `max |eᵢ|` of a position or planar task [m]; empty for a pose task.
    pub max_error_abs: Vec<f64>,
    /// `max |log(R R_CICᵀ)^∨|` [rad] of a pose task; `None` otherwise.
    pub max_rotation_error: Option<f64>,
    /// Per force window: `(max position error [m], per-coordinate maxima [m] of a vector
    /// task, max rotation error [rad] of a pose task)`.
    pub windows: Vec<(f64, Vec<f64>, Option<f64>)>,
    /// Position error at the last completed step [m].
    pub final_position_error: f64,
    /// Rotation error at the last completed step [rad] (pose task).
    pub final_rotation_error: Option<f64>,
    /// Smallest singularity measure seen (dimensionless).
    pub min_singularity_measure: f64,
    /// `Some` when the model stopped early.
    pub failure: Option<FailureRecord>,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct ChainOutcome {
    /// The samples at the output interval.
    pub record: RunRecord,
    /// Statistics of each joint model, in the scenario's order.
    pub models: Vec<ChainModelOutcome>,
    /// `max |p_CIC − p₀|` over every step [m].
    pub cic_peak_displacement: f64,
    /// `max |log(R_CIC R₀ᵀ)^∨|` over every step [rad] (pose task).
    pub cic_peak_rotation: Option<f64>,
    /// `Some` when the CIC reference itself stopped.
    pub cic_failure: Option<FailureRecord>,
    /// When the CIC reference first left the robot's reachable workspace [s], if it did.
    pub cic_left_workspace: Option<f64>,
    /// When the CIC reference's rotation error first reached π, the log map's cut locus [s]
    /// (pose task; see `impmap::sim::pose::PoseComparison::cic_rotation_reached_pi`).
    pub cic_rotation_reached_pi: Option<f64>,
    /// Base, joint origins and tip at `θ₀`, base frame [m]: the arm drawn in the figures.
    pub arm: Vec<[f64; 3]>,
    /// Error windows `[start, end]` [s].
    pub windows: Vec<(f64, f64)>,
    /// Integration steps taken.
    pub steps: u64,
    /// Wall time of the stepping alone.
    pub integration: Duration,
}

fn failure_record(f: &Failure) -> FailureRecord {
    FailureRecord {
        time: f.time,
        reason: f.error.to_string(),
    }
}

/// Where a run reports: its progress (steps done, after every output sample) and, when
/// streamed, the path of `timeseries.csv`.
struct Observer<'a> {
    progress: &'a mut dyn FnMut(u64),
    csv: Option<&'a Path>,
}

/// Runs `scn` to its end time.
///
/// # Errors
/// [`AppError::Core`] when the comparison cannot be built (a scenario that bypassed
/// validation, or gains of the wrong size).
pub fn run(scn: &ChainScenario) -> AppResult<ChainOutcome> {
    run_observed(scn, &mut |_| {})
}

/// [`run`], calling `progress(steps done)` after every output sample.
///
/// # Errors
/// As [`run`].
pub fn run_observed(scn: &ChainScenario, progress: &mut dyn FnMut(u64)) -> AppResult<ChainOutcome> {
    with_chain!(&scn.chain, c, N => run_n::<N>(scn, c, Observer { progress, csv: None }))
}

/// [`run_observed`], writing `timeseries.csv` to `csv` while the run goes on
/// ([`TimeseriesStream`]): memory stays flat whatever the number of rows, and the outcome's
/// record is the figures' (every sample, or every k-th of a long run).
///
/// # Errors
/// As [`run`], and [`AppError::Io`] naming `csv` when it cannot be written.
pub fn run_streamed(
    scn: &ChainScenario,
    progress: &mut dyn FnMut(u64),
    csv: &Path,
) -> AppResult<ChainOutcome> {
    with_chain!(&scn.chain, c, N => run_n::<N>(scn, c, Observer { progress, csv: Some(csv) }))
}

fn run_n<const N: usize>(scn: &ChainScenario, c: &Chain<N>, out: Observer<'_>) -> AppResult<ChainOutcome> {
    let q0 = Vector::<N>::from_column_slice(&scn.equilibrium);
    let arm = arm_points(c, &q0);
    let ns = match &scn.nullspace {
        Some(spec) => Some(spec.gains::<N>()?),
        None => None,
    };
    let mut out = match (scn.task, scn.gains) {
        (TaskKind::Pose, TaskGains::Pose(g)) => run_pose(scn, c, g, q0, ns, out)?,
        (TaskKind::Position, TaskGains::Position(g)) => {
            run_vector::<_, N, 3>(scn, c, g, q0, ns, Vec::new(), out)?
        }
        (TaskKind::Planar, TaskGains::Planar(g)) => {
            let task = super::scenario::planar_task(c)?;
            let ls = task.link_lengths().to_vec();
            run_vector::<_, N, 2>(scn, task, g, q0, ns, ls, out)?
        }
        _ => {
            return Err(AppError::Usage(format!(
                "the gains do not match the {} task (a defect: the scenario reader sizes them)",
                scn.task.name()
            )))
        }
    };
    out.arm = arm;
    Ok(out)
}

/// Base origin, each joint's origin and the tip at `q` [m].
pub(crate) fn arm_points<const N: usize>(c: &Chain<N>, q: &Vector<N>) -> Vec<[f64; 3]> {
    let (origins, _) = c.joint_frames(q);
    let mut pts = vec![[0.0; 3]];
    pts.extend(origins.iter().map(|o| [o[0], o[1], o[2]]));
    let tip = c.pose(q).position;
    pts.push([tip[0], tip[1], tip[2]]);
    pts
}

/// The position or planar task: the generic [`Comparison`], sampled by [`sample`].
fn run_vector<R, const N: usize, const M: usize>(
    scn: &ChainScenario,
    robot: R,
    gains: CartesianGains<M>,
    q0: Vector<N>,
    ns: Option<impmap::law::nullspace::NullSpaceGains<N>>,
    link_lengths: Vec<f64>,
    out: Observer<'_>,
) -> AppResult<ChainOutcome>
where
    R: SerialChain<N, M, Pose = Vector<M>>,
{
    let windows = scn.windows();
    let force: ForceProfile<M> = scn.force_profile()?;
    let cfg = ComparisonConfig {
        robot,
        gains,
        equilibrium: q0,
        methods: scn.methods.clone(),
        solver: scn.solver,
        step: scn.step,
        singularity_threshold: scn.singularity_threshold,
        windows: windows.clone(),
    };
    let mut sim: Comparison<R, ForceProfile<M>, N, M> = match ns {
        Some(ns) => Comparison::with_nullspace(cfg, force, ns)?,
        None => Comparison::new(cfg, force)?,
    };
    let (steps, stride) = (scn.steps(), scn.output_stride());
    let x0 = *sim.equilibrium_task();
    let mut record = RunRecord::new(
        &scn.name,
        link_lengths,
        q0.as_slice(),
        x0.as_slice(),
        &scn.methods,
        record_capacity((steps / stride + 1) as usize, out.csv.is_some()),
    )
    .with_coordinates(scn.task.coordinates());
    let mut stream = out
        .csv
        .map(|p| TimeseriesStream::create(p, &record, (steps / stride + 1) as usize))
        .transpose()?;
    let mut kin = KinematicState::default();
    sample(&sim, &mut record, &mut kin);
    let integration = drive(
        &mut sim,
        steps,
        stride,
        Comparison::step,
        |s| {
            sample(s, &mut record, &mut kin);
            if let Some(st) = stream.as_mut() {
                st.take(&mut record);
            }
        },
        out.progress,
    );
    if let Some(st) = stream {
        record = st.finish(record)?;
    }
    let models = sim
        .lanes()
        .iter()
        .map(|lane| {
            let s = lane.stats();
            ChainModelOutcome {
                method: lane.method(),
                max_position_error: s.max_error_norm,
                max_error_abs: s.max_error_abs.iter().copied().collect(),
                max_rotation_error: None,
                windows: s
                    .window_max
                    .iter()
                    .map(|(n, a)| (*n, a.iter().copied().collect(), None))
                    .collect(),
                final_position_error: s.final_error_norm,
                final_rotation_error: None,
                min_singularity_measure: s.min_singularity_measure,
                failure: lane
                    .failure()
                    .map(|f| crate::simulate::run::model_failure_record(f, sim.cic_left_workspace())),
            }
        })
        .collect();
    for (rec, lane) in record.models.iter_mut().zip(sim.lanes()) {
        rec.failure = lane
            .failure()
            .map(|f| crate::simulate::run::model_failure_record(f, sim.cic_left_workspace()));
    }
    Ok(ChainOutcome {
        record,
        models,
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_peak_rotation: None,
        cic_failure: sim.cic_failure().map(failure_record),
        cic_left_workspace: sim.cic_left_workspace(),
        cic_rotation_reached_pi: None,
        arm: Vec::new(),
        windows,
        steps: sim.steps_done(),
        integration,
    })
}

/// Advances `steps` steps with `step`, calling `sample` after every `stride` of them; returns
/// the wall time of the stepping alone (sampling happens between steps, never inside one).
fn drive<S>(
    sim: &mut S,
    steps: u64,
    stride: u64,
    step: impl Fn(&mut S),
    mut sample: impl FnMut(&S),
    progress: &mut dyn FnMut(u64),
) -> Duration {
    let mut integration = Duration::ZERO;
    let mut done = 0;
    while done < steps {
        let chunk = stride.min(steps - done);
        let started = Instant::now();
        for _ in 0..chunk {
            step(sim);
        }
        integration += started.elapsed();
        done += chunk;
        if done % stride == 0 {
            sample(sim);
        }
        progress(done);
    }
    integration
}

/// The pose task: [`PoseComparison`], CIC on SE(3).
fn run_pose<const N: usize>(
    scn: &ChainScenario,
    robot: &Chain<N>,
    gains: CartesianGains<6>,
    q0: Vector<N>,
    ns: Option<impmap::law::nullspace::NullSpaceGains<N>>,
    out: Observer<'_>,
) -> AppResult<ChainOutcome> {
    let windows = scn.windows();
    let force: ForceProfile<6> = scn.force_profile()?;
    let cfg = PoseComparisonConfig {
        robot,
        gains,
        equilibrium: q0,
        methods: scn.methods.clone(),
        solver: scn.solver,
        step: scn.step,
        singularity_threshold: scn.singularity_threshold,
        windows: windows.clone(),
        nullspace: ns,
    };
    let mut sim = PoseComparison::new(cfg, force)?;
    let (steps, stride) = (scn.steps(), scn.output_stride());
    let x0 = coordinates(sim.equilibrium_pose());
    let mut record = RunRecord::new(
        &scn.name,
        Vec::new(),
        q0.as_slice(),
        x0.as_slice(),
        &scn.methods,
        record_capacity((steps / stride + 1) as usize, out.csv.is_some()),
    )
    .with_coordinates(scn.task.coordinates());
    let mut stream = out
        .csv
        .map(|p| TimeseriesStream::create(p, &record, (steps / stride + 1) as usize))
        .transpose()?;
    let mut kin = KinematicState::default();
    let mut columns = PoseColumns::new(scn.methods.len());
    sample_pose(&sim, &mut record, &mut kin, &mut columns);
    let integration = drive(
        &mut sim,
        steps,
        stride,
        PoseComparison::step,
        |s| {
            sample_pose(s, &mut record, &mut kin, &mut columns);
            if let Some(st) = stream.as_mut() {
                st.take(&mut record);
            }
        },
        out.progress,
    );
    if let Some(st) = stream {
        record = st.finish(record)?;
    }
    let models = sim
        .lanes()
        .iter()
        .map(|lane| {
            let s = lane.stats();
            ChainModelOutcome {
                method: lane.method(),
                max_position_error: s.max_position_error,
                max_error_abs: Vec::new(),
                max_rotation_error: Some(s.max_rotation_error),
                windows: s
                    .window_max
                    .iter()
                    .map(|(p, r)| (*p, Vec::new(), Some(*r)))
                    .collect(),
                final_position_error: s.final_position_error,
                final_rotation_error: Some(s.final_rotation_error),
                min_singularity_measure: s.min_singularity_measure,
                failure: lane
                    .failure()
                    .map(|f| crate::simulate::run::model_failure_record(f, sim.cic_left_workspace())),
            }
        })
        .collect();
    for (rec, lane) in record.models.iter_mut().zip(sim.lanes()) {
        rec.failure = lane
            .failure()
            .map(|f| crate::simulate::run::model_failure_record(f, sim.cic_left_workspace()));
    }
    Ok(ChainOutcome {
        record,
        models,
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_peak_rotation: Some(sim.cic_peak_rotation()),
        cic_failure: sim.cic_failure().map(failure_record),
        cic_left_workspace: sim.cic_left_workspace(),
        cic_rotation_reached_pi: sim.cic_rotation_reached_pi(),
        arm: Vec::new(),
        windows,
        steps: sim.steps_done(),
        integration,
    })
}

/// A pose's six coordinates: position [m], then the rotation vector `log(R)^∨` [rad].
fn coordinates(p: &Pose) -> Vector<6> {
    p.deviation_from(&Pose::origin())
}

/// The rotation vector of the same rotation as `r` [rad] (`(|r| + 2πk) r/|r|` for a whole
/// `k`) that is nearest `prev`: a column written sample by sample stays continuous through the
/// log map's cut locus at π, where `log(R)^∨` itself jumps from `π u` to `−π u`; its norm may
/// then exceed π.
fn unwrap_rotation(r: Vector<3>, prev: &Vector<3>) -> Vector<3> {
    use std::f64::consts::TAU;
    let a = r.norm();
    if !(a > 1e-12 && a.is_finite() && prev.iter().all(|v| v.is_finite())) {
        return r;
    }
    let u = r / a;
    let k = ((prev.dot(&u) - a) / TAU).round();
    u * (a + TAU * k)
}

/// The pose columns of a comparison's models (the reference first), each with its rotation
/// vector unwrapped against the one written before it ([`unwrap_rotation`]).
struct PoseColumns {
    last: Vec<Option<Vector<3>>>,
}

impl PoseColumns {
    fn new(models: usize) -> Self {
        Self {
            last: vec![None; models + 1],
        }
    }

    /// The coordinates of pose `p` in column group `slot` (0: the reference).
    fn of(&mut self, slot: usize, p: &Pose) -> Vector<6> {
        let mut x = coordinates(p);
        if let Some(last) = self.last.get_mut(slot) {
            let r = x.fixed_rows::<3>(3).into_owned();
            let r = last.as_ref().map_or(r, |prev| unwrap_rotation(r, prev));
            x.fixed_rows_mut::<3>(3).copy_from(&r);
            *last = Some(r);
        }
        x
    }
}

/// Appends one sample of every live model of a pose comparison: the pose coordinates, the
/// error `[p − p_CIC; log(R R_CICᵀ)^∨]`, the measure and the joint impedance.
fn sample_pose<R, F, const N: usize>(
    sim: &PoseComparison<R, F, N>,
    rec: &mut RunRecord,
    kin: &mut KinematicState<N, 6, Pose>,
    columns: &mut PoseColumns,
) where
    R: SerialChain<N, 6, Pose = Pose>,
    F: ForceInput<6>,
{
    let t = sim.time();
    let w = sim.force().force(t);
    let cic = sim.cic_failure().is_none().then(|| sim.cic_pose());
    let nan = Vector::<6>::repeat(f64::NAN);
    let reference = cic.as_ref().map_or(nan, |c| columns.of(0, c));
    rec.push_reference(t, &w, &reference);
    for (i, (m, lane)) in rec.models.iter_mut().zip(sim.lanes()).enumerate() {
        if lane.failure().is_some() {
            continue;
        }
        let imp = sim.impedance(lane, &w, kin);
        let robot = sim.robot();
        let error = cic.as_ref().map_or(nan, |c| robot.task_error(&kin.x, c));
        let measure = robot.singularity_measure(&kin.j);
        let st = lane.state();
        m.series.push(
            &st.pos,
            &st.vel,
            &columns.of(i + 1, &kin.x),
            &error,
            measure,
            &imp,
        );
    }
}
