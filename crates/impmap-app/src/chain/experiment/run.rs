//! Running a URDF experiment: every method on its own simulated arm, advanced together one
//! control period at a time, each beside its own CIC twin.
//!
//! # One control cycle `k` of one method (from `t_k` to `t_{k+1} = t_k + T`)
//!
//! 1. The operator's wrench at `t_k` follows from the *measured* tip (its deviation from `X₀`
//!    and its velocity `J(θ) θ̇`): a unilateral spring–damper along the push direction, a weak
//!    lateral hold across it, and a twist ([`operator_wrench`]).
//! 2. The simulated sensor, on the measured tip, reads that wrench plus the weight of the tool
//!    it carries, in its own axes, about its own origin, with its bias and seeded noise
//!    ([`SensorModel::read`]).
//! 3. The controller processes the reading (mount, tool gravity, bias, low-pass, dead band,
//!    axis selection), integrates the admittance model over `T` and returns the joint
//!    command; the measured `θ(t_k)` goes in for monitoring. For a position task only the
//!    force part of the wrench acts: it is taken to the tip in base axes first
//!    ([`ExperimentTask::controller_input`]), and the controller processes three axes.
//! 4. The arm follows the command for one period: the rigid-body dynamics of the URDF under
//!    computed-torque position control at the control rate ([`ChainPlant`]), or exactly (the
//!    ideal plant).
//! 5. The twin integrates CIC over `T` (on SE(3) for a pose task, on the position for a
//!    position task), with the controller's solver and substeps, fed the processed wrench (or
//!    force) the controller used.
//!
//! The loop is written once, generic in the joint count and the task (`M = 6` or `3`);
//! [`on_task`] picks both.
//!
//! The runs are independent (each has its own arm, operator and a sensor started from the same
//! seed); they are advanced in lockstep only so that one `timeseries.csv` row holds every
//! method at the same time. Statistics are folded every cycle and samples streamed, so memory
//! does not grow with the run.

// `!(x > 0)` is deliberate: it is true for NaN, which must count as no contact.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::config::{ChainExperiment, Operator3, SimSensor};
use super::task::{on_task, ExperimentTask, TaskRun};
use crate::chain::run::{ChainModelOutcome, ChainOutcome};
use crate::chain::scenario::TaskKind;
use crate::error::{AppError, AppResult};
use crate::experiment::operator::Hand;
use crate::record::{FailureRecord, RunRecord};
use crate::simulate::export::{record_capacity, TimeseriesStream};
use impmap::control::ik::DampedLeastSquares;
use impmap::control::{Controller, ControllerConfig, Input, Limits, Mode, Output, Status};
use impmap::force::ForceInput;
use impmap::integrate::PhaseState;
use impmap::mapping::{map_to_joint, Method};
use impmap::plant::{ChainCommand, ChainPlant, ChainPlantConfig, PlantKind};
use impmap::robot::{Chain, KinematicState, Pose, SerialChain, TaskPose, GRAVITY};
use impmap::{CartesianGains, Vector};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::path::Path;
use std::time::{Duration, Instant};

/// The operator's wrench `[f; m]` on the tip at time `t` [s], at the tip origin in base axes,
/// for the tip's deviation `xe = p − p₀` [m] and velocity `xd` [m/s]: along `u`,
/// `f = k (s − u·xe) + d (ṡ − u·xd)` while the hand touches and presses (else the whole wrench
/// is zero: a hand pushes, it does not pull), across `u` the hold `−k_n e⊥ − d_n v⊥`, and the
/// moment `twist · clamp(s / reach, 0, 1)`.
#[must_use]
pub fn operator_wrench(op: &Operator3, hand: &Hand, t: f64, xe: &Vector<3>, xd: &Vector<3>) -> Vector<6> {
    let p = &op.hand;
    let u = &op.direction;
    let (s, ds) = hand.target(t);
    let depth = s - u.dot(xe);
    if !(depth > 0.0) {
        return Vector::zeros();
    }
    let push = p.stiffness * depth + p.damping * (ds - u.dot(xd));
    if !(push > 0.0) {
        return Vector::zeros();
    }
    let e_lat = xe - u * u.dot(xe);
    let v_lat = xd - u * u.dot(xd);
    let f = u * push - e_lat * p.lateral_stiffness - v_lat * p.lateral_damping;
    let m = op.twist * (s / p.reach).clamp(0.0, 1.0);
    Vector::<6>::new(f[0], f[1], f[2], m[0], m[1], m[2])
}

/// The simulated six-axis sensor: mount, tool, bias and seeded Gaussian noise.
#[derive(Debug, Clone)]
pub struct SensorModel {
    p: SimSensor,
    rng: ChaCha8Rng,
}

impl SensorModel {
    /// A sensor whose noise starts from `p.seed`.
    #[must_use]
    pub fn new(p: SimSensor) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(p.seed),
            p,
        }
    }

    /// The reading, sensor axes about the sensor origin `[f; m]` [N, N·m], for the external
    /// wrench `w` at the tip origin in base axes and the tip pose `tip`: the tool's weight
    /// (its centre of mass at `R_tip (offset + R_mount c)` from the tip origin) added to `w`,
    /// taken to the sensor, plus bias and noise. Allocation-free.
    pub fn read(&mut self, tip: &Pose, w: &Vector<6>) -> Vector<6> {
        let (m, tool) = (&self.p.mount, &self.p.tool);
        let com = tip.rotation * (m.offset + m.rotation * tool.com);
        let weight = GRAVITY * tool.mass;
        let mg = com.cross(&weight);
        let w_tool = Vector::<6>::new(weight[0], weight[1], weight[2], mg[0], mg[1], mg[2]);
        let mut r = m.from_tip_in_base(&(w_tool + w), &tip.rotation) + self.p.bias;
        for i in 0..6 {
            let sd = self.p.noise_std[i];
            if sd > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                r[i] += sd * z;
            }
        }
        r
    }
}

/// Where each cycle's raw reading comes from.
#[derive(Clone, Copy)]
pub enum Source<'a> {
    /// The simulated operator through the simulated sensor.
    Operator,
    /// A recorded six-axis log `[f; m]` in sensor axes (times relative to the run's start).
    Log(&'a impmap::force::SampledForce<6>),
}

/// Statistics of one run, folded every control cycle. The rotation fields stay 0 for a
/// position task (its summary leaves them out).
#[derive(Debug, Clone, Default)]
pub struct LaneStats {
    /// `max |p_cmd − p_twin|` [m].
    pub max_error_norm: f64,
    /// `max |log(R_cmd R_twinᵀ)|` [rad].
    pub max_rotation_error: f64,
    /// The same at the last cycle.
    pub final_error_norm: f64,
    /// [rad].
    pub final_rotation_error: f64,
    /// `max |p_arm − p_cmd|` [m]: how far the arm lags its command.
    pub max_tracking_error: f64,
    /// `max |log(R_arm R_cmdᵀ)|` [rad].
    pub max_tracking_rotation: f64,
    /// Largest displacement of the command along the push direction [m].
    pub max_along: f64,
    /// Largest displacement of the command across the push direction [m].
    pub max_off_axis: f64,
    /// Smallest singularity measure of the command.
    pub min_singularity_measure: f64,
    /// Largest processed force `|f|` [N].
    pub peak_force: f64,
    /// Held control cycles.
    pub held_cycles: u64,
    /// Cycles whose command was velocity- or acceleration-limited.
    pub limited_cycles: u64,
    /// Control periods whose torque was clamped at an effort limit.
    pub torque_saturated_periods: u64,
    /// Control periods that ended with a joint faster than its velocity limit.
    pub velocity_limit_periods: u64,
    /// End time [s] and flags of the first held cycle.
    pub first_hold: Option<(f64, String)>,
    /// `Some` when the run stopped early.
    pub failure: Option<FailureRecord>,
}

/// The arm of one run.
pub(crate) enum Arm<'a, const N: usize> {
    Ideal(PhaseState<N>),
    Dynamic(Box<ChainPlant<'a, N>>),
}

impl<const N: usize> Arm<'_, N> {
    pub(crate) fn state(&self) -> PhaseState<N> {
        match self {
            Arm::Ideal(s) => *s,
            Arm::Dynamic(p) => *p.state(),
        }
    }
}

/// The label of a controller mode in outputs: `SMM`, `CCT`, `LDMM` or `CIC`.
#[must_use]
pub fn mode_label(mode: Mode) -> &'static str {
    match mode {
        Mode::Joint(m) => m.label(),
        Mode::Cic => "CIC",
    }
}

/// The controller of one run: any mode, with damped least squares as the inverse kinematics
/// of [`Mode::Cic`] (the joint modes never call it).
pub(crate) type LaneController<'a, const N: usize, const M: usize> =
    Controller<&'a Chain<N>, N, M, DampedLeastSquares<&'a Chain<N>>>;

/// One run of a controller mode: its controller, arm, operator, sensor and CIC twin, for a
/// task of `M` coordinates with pose type `P`.
pub(crate) struct Lane<'a, const N: usize, const M: usize, P>
where
    P: ExperimentTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    pub(crate) mode: Mode,
    pub(crate) ctrl: LaneController<'a, N, M>,
    pub(crate) arm: Arm<'a, N>,
    pub(crate) hand: Hand,
    pub(crate) sensor: SensorModel,
    /// The twin's gains and equilibrium `X₀`.
    pub(crate) gains: CartesianGains<M>,
    pub(crate) x0: P,
    /// The twin's state.
    pub(crate) y: P::State,
    pub(crate) out: Output<N, M, P>,
    /// The raw reading of the last cycle, sensor axes [N, N·m].
    pub(crate) raw: Vector<6>,
    pub(crate) stats: LaneStats,
}

impl<'a, const N: usize, const M: usize, P> Lane<'a, N, M, P>
where
    P: ExperimentTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    /// The run of `mode` on `c` under `exp`, at rest at `θ₀`.
    ///
    /// # Errors
    /// [`AppError::Core`] when the controller or the plant cannot be built.
    pub(crate) fn new(exp: &ChainExperiment, c: &'a Chain<N>, mode: Mode) -> AppResult<Self> {
        let gains = task_gains::<M, P>(exp)?;
        let q0 = Vector::<N>::from_column_slice(&exp.equilibrium);
        let ctrl = Controller::with_inverse_kinematics(
            controller_config::<N, M, P>(exp, c, mode)?,
            DampedLeastSquares::new(c),
        )?;
        let arm = match exp.plant.kind {
            PlantKind::Ideal => Arm::Ideal(PhaseState::new(q0, Vector::zeros())),
            PlantKind::Dynamic => Arm::Dynamic(Box::new(ChainPlant::new(c, plant_config::<N>(exp), q0)?)),
        };
        let x0 = *ctrl.equilibrium_task();
        let y = P::cic_state(&x0, &x0, &Vector::zeros());
        let out = ctrl.rest_output();
        Ok(Lane {
            mode,
            ctrl,
            arm,
            hand: Hand::new(exp.operator.hand),
            sensor: SensorModel::new(exp.sensor),
            gains,
            x0,
            y,
            out,
            raw: Vector::zeros(),
            stats: LaneStats {
                min_singularity_measure: f64::INFINITY,
                ..LaneStats::default()
            },
        })
    }

    /// The twin's pose.
    pub(crate) fn twin(&self) -> P {
        P::cic_pose(&self.x0, &self.y)
    }

    /// One control cycle from `t` [s] (see the module docs); `x0` is the tip's pose at `θ₀`.
    pub(crate) fn step(
        &mut self,
        exp: &ChainExperiment,
        c: &Chain<N>,
        x0: &Pose,
        t: f64,
        source: Source<'_>,
        vel_limits: &[f64; N],
    ) {
        step_lane(self, exp, c, x0, t, source, vel_limits);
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
        lanes.push(Lane::new(exp, c, Mode::Joint(m))?);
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
    let vel_limits: [f64; N] =
        std::array::from_fn(|i| exp.plant.velocity_limits.get(i).copied().unwrap_or(f64::INFINITY));
    let mut ref_peak = (0.0_f64, 0.0_f64);

    let sample =
        |lanes: &[Lane<'_, N, M, P>], t: f64, rec: &mut RunRecord, kin: &mut KinematicState<N, M, P>| {
            let r = &lanes[reference];
            let twin = if r.stats.failure.is_none() {
                r.twin().coordinates()
            } else {
                Vector::<M>::repeat(f64::NAN)
            };
            rec.push_reference(t, &r.out.force, &twin);
            for ((m, lane), method) in rec.models.iter_mut().zip(lanes).zip(methods) {
                if lane.stats.failure.is_some() {
                    continue;
                }
                let st = lane.arm.state();
                let tw = lane.twin();
                SerialChain::<N, M>::kinematic_state_into(
                    c,
                    &lane.out.q_cmd,
                    &lane.out.qd_cmd,
                    &lane.out.force,
                    kin,
                );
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
            if lane.stats.failure.is_some() {
                continue;
            }
            lane.step(exp, c, &x0, t, source, &vel_limits);
        }
        let r = &lanes[reference];
        if r.stats.failure.is_none() {
            let d = P::cic_deviation(&r.x0, &r.y);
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
    for (rec, lane) in record.models.iter_mut().zip(&lanes) {
        rec.failure.clone_from(&lane.stats.failure);
    }
    let arm = crate::chain::run::arm_points(c, &q0);
    let pose = P::KIND == TaskKind::Pose;
    let models = lanes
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
            failure: l.stats.failure.clone(),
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
            arm,
            windows: Vec::new(),
            steps: cycles as u64,
            integration,
        },
        lanes: lanes
            .into_iter()
            .zip(methods)
            .map(|(l, &m)| (m, l.stats))
            .collect(),
        reference: methods[reference],
    })
}

/// One control cycle of one run (see the module docs).
fn step_lane<const N: usize, const M: usize, P>(
    lane: &mut Lane<'_, N, M, P>,
    exp: &ChainExperiment,
    c: &Chain<N>,
    x0: &Pose,
    t: f64,
    source: Source<'_>,
    vel_limits: &[f64; N],
) where
    P: ExperimentTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    let (solver, substeps) = (exp.controller.solver, exp.controller.substeps);
    let period = exp.control_period();
    let h = period / substeps as f64;
    let op = &exp.operator;
    let u = &op.direction;
    let state = lane.arm.state();
    let raw = match source {
        Source::Operator => {
            let tip = c.pose(&state.pos);
            let j = c.jacobian6(&state.pos);
            let v = j * state.vel;
            let xe = tip.position - x0.position;
            let xd = Vector::<3>::new(v[0], v[1], v[2]);
            let w = operator_wrench(op, &lane.hand, t, &xe, &xd);
            lane.sensor.read(&tip, &w)
        }
        Source::Log(log) => log.force(t),
    };
    lane.raw = raw;
    let q_cmd = lane.out.q_cmd;
    let input = Input {
        wrench: P::controller_input(&exp.controller.sensor, &raw, || c.pose(&q_cmd).rotation),
        q_measured: Some(state.pos),
        dt: period,
    };
    let status = lane.ctrl.update(&input, &mut lane.out);
    let out = &lane.out;
    let cmd = ChainCommand {
        pos: out.q_cmd,
        vel: out.qd_cmd,
        acc: out.qdd_cmd,
    };
    let s = &mut lane.stats;
    match &mut lane.arm {
        Arm::Ideal(st) => *st = PhaseState::new(cmd.pos, cmd.vel),
        Arm::Dynamic(p) => {
            let before = p.saturated_periods();
            if let Err(e) = p.step(&cmd) {
                s.failure = Some(FailureRecord {
                    time: t,
                    reason: format!("the plant stopped: {e}"),
                });
                return;
            }
            s.torque_saturated_periods += p.saturated_periods() - before;
        }
    }
    for i in 0..substeps {
        match P::cic_step(
            solver,
            &lane.gains,
            &lane.x0,
            &lane.y,
            &out.force,
            t + i as f64 * h,
            h,
        ) {
            Ok(y) => lane.y = y,
            Err(e) => {
                s.failure = Some(FailureRecord {
                    time: t,
                    reason: format!("the CIC twin stopped: {e}"),
                });
                return;
            }
        }
    }
    if status.is_held() {
        s.held_cycles += 1;
        if s.first_hold.is_none() {
            s.first_hold = Some((t + period, status.to_string()));
        }
    }
    if status.intersects(Status::VELOCITY_LIMITED | Status::ACCELERATION_LIMITED) {
        s.limited_cycles += 1;
    }
    let st = lane.arm.state();
    if st.vel.iter().zip(vel_limits).any(|(v, l)| v.abs() > *l) {
        s.velocity_limit_periods += 1;
    }
    let cmd_pose = c.pose(&out.q_cmd);
    let cmd_task = P::of_pose(&cmd_pose);
    let tw = P::cic_pose(&lane.x0, &lane.y);
    let (pe, re) = (cmd_task.position_distance(&tw), cmd_task.rotation_distance(&tw));
    s.max_error_norm = s.max_error_norm.max(pe);
    s.max_rotation_error = s.max_rotation_error.max(re);
    s.final_error_norm = pe;
    s.final_rotation_error = re;
    let arm_pose = c.pose(&st.pos);
    s.max_tracking_error = s.max_tracking_error.max(arm_pose.position_distance(&cmd_pose));
    if P::KIND == TaskKind::Pose {
        s.max_tracking_rotation = s.max_tracking_rotation.max(arm_pose.rotation_distance(&cmd_pose));
    }
    let d = cmd_pose.position - x0.position;
    let along = u.dot(&d);
    s.max_along = s.max_along.max(along);
    s.max_off_axis = s.max_off_axis.max((d - u * along).norm());
    s.min_singularity_measure = s.min_singularity_measure.min(out.singularity_measure);
    s.peak_force = s.peak_force.max(head3(&out.force).norm());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::operator::HandParams;
    use impmap::control::wrench::{SensorMount, Tool};
    use impmap::robot::so3;

    fn operator() -> Operator3 {
        Operator3 {
            hand: HandParams {
                direction: Vector::<2>::new(1.0, 0.0),
                stiffness: 400.0,
                damping: 20.0,
                lateral_stiffness: 30.0,
                lateral_damping: 3.0,
                start: 1.0,
                reach_time: 2.0,
                reach: 0.2,
                hold_time: 3.0,
                release_time: 1.0,
                retract: 0.02,
            },
            direction: Vector::<3>::new(0.0, -1.0, 0.0),
            twist: Vector::<3>::new(0.2, 0.0, -0.3),
        }
    }

    #[test]
    fn the_operator_is_a_unilateral_spring_damper_along_its_3d_push() {
        let op = operator();
        let hand = Hand::new(op.hand);
        // Hold phase (s = 0.2 m): the tip 0.05 m along −y, 0.01 m off in x and 0.02 m in z.
        let xe = Vector::<3>::new(0.01, -0.05, 0.02);
        let xd = Vector::<3>::new(0.1, -0.2, 0.0);
        let w = operator_wrench(&op, &hand, 4.0, &xe, &xd);
        // Push: 400 (0.2 − 0.05) + 20 (0 − 0.2) = 56 N along −y; lateral −30 e⊥ − 3 v⊥.
        let f = Vector::<3>::new(-30.0 * 0.01 - 3.0 * 0.1, -56.0, -30.0 * 0.02);
        let want = Vector::<6>::new(f[0], f[1], f[2], 0.2, 0.0, -0.3);
        assert!((w - want).norm() < 1e-12, "{w} vs {want}");
        // The tip ahead of the target: no contact, no wrench (a hand does not pull).
        let ahead = Vector::<3>::new(0.0, -0.25, 0.0);
        assert_eq!(
            operator_wrench(&op, &hand, 4.0, &ahead, &Vector::<3>::zeros()),
            Vector::<6>::zeros()
        );
        // Before the reach the hand only touches.
        assert_eq!(
            operator_wrench(&op, &hand, 0.5, &Vector::<3>::zeros(), &Vector::<3>::zeros()),
            Vector::<6>::zeros()
        );
    }

    #[test]
    fn the_simulated_reading_is_undone_by_the_cores_compensation() {
        // The sensor model adds the tool's weight and takes the wrench into sensor axes; the
        // core's mount and tool (the controller's processing) must give the wrench back.
        let mount = SensorMount {
            rotation: so3::from_rpy(0.3, -0.2, -0.7),
            offset: Vector::<3>::new(0.01, -0.02, -0.05),
        };
        let tool = Tool {
            mass: 1.2,
            com: Vector::<3>::new(0.0, 0.01, 0.08),
        };
        let bias = Vector::<6>::new(0.8, -1.1, 2.4, 0.03, 0.02, -0.04);
        let mut s = SensorModel::new(SimSensor {
            mount,
            tool,
            bias,
            noise_std: Vector::<6>::zeros(),
            seed: 1,
        });
        let tip = Pose::new(Vector::<3>::new(0.4, 0.1, 0.5), so3::from_rpy(2.9, 0.4, -1.1));
        let w = Vector::<6>::new(3.0, -20.0, 1.0, 0.2, -0.1, 0.3);
        let raw = s.read(&tip, &w);
        let rs = mount.sensor_rotation(&tip.rotation);
        let back = mount.to_tip_in_base(&tool.compensate(&(raw - bias), &rs, &GRAVITY), &tip.rotation);
        assert!((back - w).norm() < 1e-12, "{back} vs {w}");
        // Seeded noise: the same seed gives the same readings, and it has the spread asked for.
        let noisy = SimSensor {
            mount,
            tool,
            bias,
            noise_std: Vector::<6>::repeat(0.1),
            seed: 7,
        };
        let (mut a, mut b) = (SensorModel::new(noisy), SensorModel::new(noisy));
        let n = 20_000;
        let mut sq = 0.0;
        for _ in 0..n {
            let ra = a.read(&tip, &w);
            assert_eq!(ra, b.read(&tip, &w));
            sq += (ra[1] - raw[1]).powi(2);
        }
        let sd = (sq / f64::from(n)).sqrt();
        assert!((sd / 0.1 - 1.0).abs() < 0.03, "σ = {sd}");
    }
}
