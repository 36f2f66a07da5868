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
//!    command; the measured `θ(t_k)` goes in for monitoring.
//! 4. The arm follows the command for one period: the rigid-body dynamics of the URDF under
//!    computed-torque position control at the control rate ([`ChainPlant`]), or exactly (the
//!    ideal plant).
//! 5. The twin integrates CIC on SE(3) over `T`, with the controller's solver and substeps, fed
//!    the processed wrench the controller used.
//!
//! The runs are independent (each has its own arm, operator and a sensor started from the same
//! seed); they are advanced in lockstep only so that one `timeseries.csv` row holds every
//! method at the same time. Statistics are folded every cycle and samples streamed, so memory
//! does not grow with the run.

// `!(x > 0)` is deliberate: it is true for NaN, which must count as no contact.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::config::{ChainExperiment, Operator3, SimSensor};
use crate::chain::run::{ChainModelOutcome, ChainOutcome};
use crate::chain::scenario::TaskGains;
use crate::error::{AppError, AppResult};
use crate::experiment::operator::Hand;
use crate::export::{record_capacity, TimeseriesStream};
use crate::record::{FailureRecord, RunRecord};
use impmap::control::{Controller, ControllerConfig, Input, Limits, Mode, Output, Status};
use impmap::force::{ConstantForce, ForceInput};
use impmap::integrate::PhaseState;
use impmap::law::se3::{CicPoseLaw, PoseState};
use impmap::mapping::{map_to_joint, Method};
use impmap::plant::{ChainCommand, ChainPlant, ChainPlantConfig, PlantKind};
use impmap::robot::{Chain, KinematicState, Pose, SerialChain, TaskPose, GRAVITY};
use impmap::{with_chain, CartesianGains, Vector};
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

/// Statistics of one run, folded every control cycle.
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

/// One method's run: its controller, arm, operator, sensor and twin.
pub(crate) struct Lane<'a, const N: usize> {
    pub(crate) method: Method,
    pub(crate) ctrl: Controller<&'a Chain<N>, N, 6>,
    pub(crate) arm: Arm<'a, N>,
    pub(crate) hand: Hand,
    pub(crate) sensor: SensorModel,
    pub(crate) twin: CicPoseLaw,
    pub(crate) y: PoseState,
    pub(crate) out: Output<N, 6, Pose>,
    /// The raw reading of the last cycle, sensor axes [N, N·m].
    pub(crate) raw: Vector<6>,
    pub(crate) stats: LaneStats,
}

impl<'a, const N: usize> Lane<'a, N> {
    /// The run of `m` on `c` under `exp`, at rest at `θ₀`.
    ///
    /// # Errors
    /// [`AppError::Core`] when the controller or the plant cannot be built.
    pub(crate) fn new(exp: &ChainExperiment, c: &'a Chain<N>, m: Method) -> AppResult<Self> {
        let gains = gains6(exp)?;
        let q0 = Vector::<N>::from_column_slice(&exp.equilibrium);
        let ctrl = Controller::new(controller_config(exp, c, Mode::Joint(m))?)?;
        let arm = match exp.plant.kind {
            PlantKind::Ideal => Arm::Ideal(PhaseState::new(q0, Vector::zeros())),
            PlantKind::Dynamic => Arm::Dynamic(Box::new(ChainPlant::new(c, plant_config::<N>(exp), q0)?)),
        };
        let x0 = *ctrl.equilibrium_task();
        let twin = CicPoseLaw::new(gains, x0);
        let y = twin.rest();
        let out = ctrl.rest_output();
        Ok(Lane {
            method: m,
            ctrl,
            arm,
            hand: Hand::new(exp.operator.hand),
            sensor: SensorModel::new(exp.sensor),
            twin,
            y,
            out,
            raw: Vector::zeros(),
            stats: LaneStats {
                min_singularity_measure: f64::INFINITY,
                ..LaneStats::default()
            },
        })
    }

    /// One control cycle from `t` [s] (see the module docs).
    pub(crate) fn step(
        &mut self,
        exp: &ChainExperiment,
        c: &Chain<N>,
        x0: &Pose,
        t: f64,
        source: Source<'_>,
        vel_limits: &[f64; N],
    ) {
        let (solver, substeps) = (exp.controller.solver, exp.controller.substeps);
        let period = exp.control_period();
        let h = period / substeps as f64;
        step_lane(
            self,
            c,
            x0,
            t,
            period,
            source,
            solver,
            substeps,
            h,
            vel_limits,
            &exp.operator,
        );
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

/// The controller configuration of one run of `exp` in `mode` on `c`.
///
/// # Errors
/// [`AppError::Core`] for gains or null-space gains of the wrong size.
pub fn controller_config<'a, const N: usize>(
    exp: &ChainExperiment,
    c: &'a Chain<N>,
    mode: Mode,
) -> AppResult<ControllerConfig<&'a Chain<N>, N, 6>> {
    let TaskGains::Pose(g) = exp.gains else {
        return Err(AppError::Usage("a URDF experiment needs 6×6 pose gains".into()));
    };
    let q0 = Vector::<N>::from_column_slice(&exp.equilibrium);
    let s = &exp.controller;
    let mut cfg = ControllerConfig::new(c, mode, g, q0);
    cfg.solver = s.solver;
    cfg.substeps = s.substeps;
    cfg.sensor = s.sensor;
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

fn gains6(exp: &ChainExperiment) -> AppResult<CartesianGains<6>> {
    match exp.gains {
        TaskGains::Pose(g) => Ok(g),
        _ => Err(AppError::Usage("a URDF experiment needs 6×6 pose gains".into())),
    }
}

/// A pose's six coordinates: position [m], then the rotation vector `log(R)^∨` [rad].
fn coordinates(p: &Pose) -> Vector<6> {
    p.deviation_from(&Pose::origin())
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
    with_chain!(&exp.chain, c, N => run_n::<N>(exp, c, methods, source, cycles, csv, progress))
}

#[allow(clippy::too_many_lines)]
fn run_n<const N: usize>(
    exp: &ChainExperiment,
    c: &Chain<N>,
    methods: &[Method],
    source: Source<'_>,
    cycles: usize,
    csv: &Path,
    progress: &mut dyn FnMut(u64),
) -> AppResult<ExperimentOutcome> {
    let gains = gains6(exp)?;
    let q0 = Vector::<N>::from_column_slice(&exp.equilibrium);
    let period = exp.control_period();
    let mut lanes: Vec<Lane<'_, N>> = Vec::with_capacity(methods.len());
    for &m in methods {
        lanes.push(Lane::new(exp, c, m)?);
    }
    let reference = lanes.iter().position(|l| l.method == Method::Ldmm).unwrap_or(0);
    let x0 = c.pose(&q0);
    let stride = exp.output_stride();
    let samples = cycles / stride + 1;
    let mut record = RunRecord::new(
        &exp.name,
        Vec::new(),
        q0.as_slice(),
        coordinates(&x0).as_slice(),
        methods,
        record_capacity(samples, true),
    )
    .with_coordinates(crate::chain::scenario::TaskKind::Pose.coordinates());
    let mut stream = TimeseriesStream::create(csv, &record, samples)?;
    let mut kin = KinematicState::<N, 6, Pose>::default();
    let vel_limits: [f64; N] =
        std::array::from_fn(|i| exp.plant.velocity_limits.get(i).copied().unwrap_or(f64::INFINITY));
    let mut ref_peak = (0.0_f64, 0.0_f64);

    let sample =
        |lanes: &[Lane<'_, N>], t: f64, rec: &mut RunRecord, kin: &mut KinematicState<N, 6, Pose>| {
            let r = &lanes[reference];
            let twin = if r.stats.failure.is_none() {
                coordinates(&CicPoseLaw::pose(&r.y))
            } else {
                Vector::<6>::repeat(f64::NAN)
            };
            rec.push_reference(t, &r.out.force, &twin);
            for (m, lane) in rec.models.iter_mut().zip(lanes) {
                if lane.stats.failure.is_some() {
                    continue;
                }
                let st = lane.arm.state();
                let tw = CicPoseLaw::pose(&lane.y);
                c.kinematic_state_into(&lane.out.q_cmd, &lane.out.qd_cmd, &lane.out.force, kin);
                let error = c.task_error(&kin.x, &tw);
                let measure = SerialChain::<N, 6>::singularity_measure(c, &kin.j);
                let imp = map_to_joint(lane.method, kin, gains.impedance());
                m.series.push(
                    &st.pos,
                    &st.vel,
                    &coordinates(&c.pose(&st.pos)),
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
            let d = CicPoseLaw::pose(&r.y).deviation_from(&x0);
            ref_peak.0 = ref_peak.0.max(d.fixed_rows::<3>(0).norm());
            ref_peak.1 = ref_peak.1.max(d.fixed_rows::<3>(3).norm());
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
    let models = lanes
        .iter()
        .map(|l| ChainModelOutcome {
            method: l.method,
            max_position_error: l.stats.max_error_norm,
            max_error_abs: Vec::new(),
            max_rotation_error: Some(l.stats.max_rotation_error),
            windows: Vec::new(),
            final_position_error: l.stats.final_error_norm,
            final_rotation_error: Some(l.stats.final_rotation_error),
            min_singularity_measure: l.stats.min_singularity_measure,
            failure: l.stats.failure.clone(),
        })
        .collect();
    let reference_method = lanes[reference].method;
    Ok(ExperimentOutcome {
        chain: ChainOutcome {
            record,
            models,
            cic_peak_displacement: ref_peak.0,
            cic_peak_rotation: Some(ref_peak.1),
            cic_failure: None,
            cic_left_workspace: None,
            arm,
            windows: Vec::new(),
            steps: cycles as u64,
            integration,
        },
        lanes: lanes.into_iter().map(|l| (l.method, l.stats)).collect(),
        reference: reference_method,
    })
}

/// One control cycle of one run (see the module docs).
#[allow(clippy::too_many_arguments)]
fn step_lane<const N: usize>(
    lane: &mut Lane<'_, N>,
    c: &Chain<N>,
    x0: &Pose,
    t: f64,
    period: f64,
    source: Source<'_>,
    solver: impmap::integrate::Solver,
    substeps: usize,
    h: f64,
    vel_limits: &[f64; N],
    op: &Operator3,
) {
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
    let input = Input {
        wrench: raw,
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
    let force = ConstantForce(out.force);
    for i in 0..substeps {
        match solver.step_group(&lane.twin.driven_by(&force), t + i as f64 * h, &lane.y, h) {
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
    let tw = CicPoseLaw::pose(&lane.y);
    let (pe, re) = (cmd_pose.position_distance(&tw), cmd_pose.rotation_distance(&tw));
    s.max_error_norm = s.max_error_norm.max(pe);
    s.max_rotation_error = s.max_rotation_error.max(re);
    s.final_error_norm = pe;
    s.final_rotation_error = re;
    let arm_pose = c.pose(&st.pos);
    s.max_tracking_error = s.max_tracking_error.max(arm_pose.position_distance(&cmd_pose));
    s.max_tracking_rotation = s.max_tracking_rotation.max(arm_pose.rotation_distance(&cmd_pose));
    let d = cmd_pose.position - x0.position;
    let along = u.dot(&d);
    s.max_along = s.max_along.max(along);
    s.max_off_axis = s.max_off_axis.max((d - u * along).norm());
    s.min_singularity_measure = s.min_singularity_measure.min(out.singularity_measure);
    s.peak_force = s.peak_force.max(out.force.fixed_rows::<3>(0).norm());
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
