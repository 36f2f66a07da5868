//! The closed loop of a serial chain (a URDF arm): the 3-D operator, the six-axis sensor,
//! the admittance controller, the chain's plant and the CIC twin, one control period at a
//! time.
//!
//! # One control cycle `k` (from `t_k = k T` to `t_{k+1} = t_k + T`)
//!
//! 1. The operator's wrench at `t_k` follows from the *measured* tip (its deviation from `X₀`
//!    and its velocity `J(θ) θ̇`): a unilateral spring–damper along the push direction, a weak
//!    lateral hold across it, and a twist ([`operator_wrench`]).
//! 2. The simulated sensor, on the measured tip, reads that wrench plus the weight of the tool
//!    it carries, in its own axes, about its own origin, with its bias and seeded noise
//!    ([`SensorModel::read`]). A recorded log replaces steps 1–2 when it is the source.
//! 3. The controller processes the reading (mount, tool gravity, bias, low-pass, dead band,
//!    axis selection), integrates the admittance model over `T` and returns the joint
//!    command; the measured `θ(t_k)` goes in for monitoring. For a position task only the
//!    force part of the wrench acts: it is taken to the tip in base axes first
//!    ([`ChainTask::controller_input`]), and the controller processes three axes.
//! 4. The arm follows the command for one period: the rigid-body dynamics of the chain under
//!    computed-torque position control at the control rate
//!    ([`impmap::plant::ChainPlant`]), or exactly (the ideal plant).
//! 5. The twin integrates CIC over `T` (on SE(3) for a pose task, on the position for a
//!    position task), with the controller's solver and substeps, fed the processed wrench (or
//!    force) the controller used.
//!
//! Then [`ChainStats`] folds the cycle: errors against the twin, tracking, displacement,
//! singularity, force, and the [`Events`]. The loop is written once, generic in the joint
//! count `N` and the task (`M = 6` with [`Pose`], or `M = 3` with `Vector<3>`); `step`
//! allocates nothing.

// `!(x > 0)` is deliberate: it is true for NaN, which must count as no contact.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::operator::{Hand, HandParams};
use crate::{Events, Failure, Stage};
use impmap::control::ik::DampedLeastSquares;
use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{Controller, ControllerConfig, Input, Mode, Output, SensorConfig};
use impmap::force::{ForceInput, SampledForce};
use impmap::integrate::{PhaseState, Solver};
use impmap::law::CicTask;
use impmap::plant::{ChainCommand, ChainPlant, ChainPlantConfig};
use impmap::robot::{Chain, Pose, SerialChain, TaskPose, GRAVITY};
use impmap::{CartesianGains, Error, Matrix, Result, Vector};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The operator's hand in 3-D: the planar experiment's unilateral spring–damper with a moving
/// target ([`HandParams`], whose reach/hold/release profile it shares), along a unit
/// `direction` in base axes, with a lateral hold across it and a twist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Operator3 {
    /// The profile and spring–damper constants (`direction` unused: see `direction` here).
    pub hand: HandParams,
    /// Push direction `u`, unit vector, base axes.
    pub direction: Vector<3>,
    /// Moment the hand adds while it pushes \[N·m\], base axes, scaled by the push's progress
    /// `clamp(s(t) / reach, 0, 1)`.
    pub twist: Vector<3>,
}

/// The simulated six-axis sensor: where it sits, the tool it carries, bias and noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSensor {
    /// Its placement on the tip.
    pub mount: SensorMount,
    /// The tool whose weight it measures.
    pub tool: Tool,
    /// Constant bias added to every reading, sensor axes `[f; m]` \[N, N·m\].
    pub bias: Vector<6>,
    /// Per-axis standard deviation of white Gaussian noise \[N, N·m\].
    pub noise_std: Vector<6>,
    /// Seed of the noise generator (ChaCha8; every run starts from it).
    pub seed: u64,
}

/// The operator's wrench `[f; m]` on the tip at time `t` \[s\], at the tip origin in base axes,
/// for the tip's deviation `xe = p − p₀` \[m\] and velocity `xd` \[m/s\]: along `u`,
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

    /// The reading, sensor axes about the sensor origin `[f; m]` \[N, N·m\], for the external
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

/// What the closed loop needs of a chain's task pose type: [`Pose`] (`M = 6`) or
/// `Vector<3>` (`M = 3`, the tip's position).
pub trait ChainTask<const M: usize>: CicTask<M> {
    /// Whether the task has an orientation (its rotation errors are tracked).
    const HAS_ROTATION: bool;

    /// The task's part of a tip pose: the pose itself, or its position \[m\] (base frame).
    fn of_pose(p: &Pose) -> Self;

    /// The `M` coordinates of outputs: position \[m\], then for a pose the rotation vector
    /// `log(R)^∨` \[rad\] (base axes).
    fn coordinates(&self) -> Vector<M>;

    /// The controller's processing of this task's `M`-vector, from the six-axis
    /// configuration `s`: `s` itself for a pose task; for a position task its range check,
    /// low-pass, dead band and axis selection of the force axes (the bias, tool and mount act
    /// in [`ChainTask::controller_input`]).
    fn controller_sensor(s: &SensorConfig<6>) -> SensorConfig<M>;

    /// The controller's input for a raw six-axis reading `raw` (sensor axes about the sensor
    /// origin, `[f; m]` \[N, N·m\]): the reading itself for a pose task (the controller does
    /// the six-axis processing); for a position task the force at the tip in base axes \[N\],
    /// `R_s (f − b_f) − m_tool g`, with `R_s = base_R_tip · tip_R_sensor` at the tip
    /// orientation `tip()` of the command. Allocation-free.
    fn controller_input(
        s: &SensorConfig<6>,
        raw: &Vector<6>,
        tip: impl FnOnce() -> Matrix<3, 3>,
    ) -> Vector<M>;
}

impl ChainTask<6> for Pose {
    const HAS_ROTATION: bool = true;

    fn of_pose(p: &Pose) -> Self {
        *p
    }

    fn coordinates(&self) -> Vector<6> {
        self.deviation_from(&Pose::origin())
    }

    fn controller_sensor(s: &SensorConfig<6>) -> SensorConfig<6> {
        *s
    }

    fn controller_input(
        _s: &SensorConfig<6>,
        raw: &Vector<6>,
        _tip: impl FnOnce() -> Matrix<3, 3>,
    ) -> Vector<6> {
        *raw
    }
}

impl ChainTask<3> for Vector<3> {
    const HAS_ROTATION: bool = false;

    fn of_pose(p: &Pose) -> Self {
        p.position
    }

    fn coordinates(&self) -> Vector<3> {
        *self
    }

    fn controller_sensor(s: &SensorConfig<6>) -> SensorConfig<3> {
        SensorConfig {
            cutoff_hz: s.cutoff_hz,
            dead_band: s.dead_band.map(|d| Vector::<3>::new(d[0], d[1], d[2])),
            keep_axes: s.keep_axes.map(|k| [k[0], k[1], k[2]]),
            max_force: s.max_force,
            ..SensorConfig::default()
        }
    }

    fn controller_input(
        s: &SensorConfig<6>,
        raw: &Vector<6>,
        tip: impl FnOnce() -> Matrix<3, 3>,
    ) -> Vector<3> {
        let mut w = *raw;
        if let Some(b) = &s.bias {
            w -= b;
        }
        let f = match (&s.mount, &s.rotation) {
            (Some(mount), _) => {
                let r_tip = tip();
                if let Some(tool) = &s.tool {
                    w = tool.compensate(&w, &mount.sensor_rotation(&r_tip), &s.gravity.unwrap_or(GRAVITY));
                }
                mount.to_tip_in_base(&w, &r_tip)
            }
            (None, rotation) => {
                if let Some(tool) = &s.tool {
                    w = tool.compensate(&w, &tip(), &s.gravity.unwrap_or(GRAVITY));
                }
                rotation.map_or(w, |r| r * w)
            }
        };
        Vector::<3>::new(f[0], f[1], f[2])
    }
}

/// Where each cycle's raw reading comes from.
#[derive(Debug, Clone, Copy)]
pub enum ChainSource<'a> {
    /// The simulated operator through the simulated sensor.
    Operator,
    /// A recorded six-axis log `[f; m]` in sensor axes \[N, N·m\] (times relative to the run's
    /// start); it does not act on the arm.
    Log(&'a SampledForce<6>),
}

/// The arm a chain loop drives (a configuration value, read once when the loop is built).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum ChainPlantKind<const N: usize> {
    /// The arm follows the command exactly.
    Ideal,
    /// The chain's rigid-body dynamics under computed-torque position control.
    Dynamic(ChainPlantConfig<N>),
}

/// Everything a [`ChainLoop`] is built from; the loop borrows the chain of `controller.robot`.
#[derive(Debug, Clone)]
pub struct ChainLoopConfig<'a, const N: usize, const M: usize> {
    /// The admittance controller (chain, mode, gains, equilibrium `θ₀` \[rad\], solver,
    /// substeps, the task's sensor processing, limits, null space). The CIC twin uses the
    /// same gains, solver and substeps. A CIC-mode controller gets damped least squares as
    /// its inverse kinematics.
    pub controller: ControllerConfig<&'a Chain<N>, N, M>,
    /// The six-axis processing the experiment configured (for a position task the front
    /// end of [`ChainTask::controller_input`]; for a pose task the controller's own).
    pub sensor: SensorConfig<6>,
    /// Control period `T` \[s\], finite and `> 0`.
    pub control_period: f64,
    /// The arm.
    pub plant: ChainPlantKind<N>,
    /// Joint velocity limits \[rad/s\] the periods of [`Events::velocity_limit_periods`] are
    /// counted against (`∞` for none).
    pub velocity_limits: [f64; N],
    /// The operator; its direction is also the axis of [`ChainStats::max_along`].
    pub operator: Operator3,
    /// The simulated sensor.
    pub sim_sensor: SimSensor,
    /// Where the readings come from.
    pub source: ChainSource<'a>,
}

/// Statistics of one chain loop, folded every control cycle. The rotation fields stay 0 for
/// a position task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainStats {
    /// `max |p_cmd − p_twin|` \[m\].
    pub max_error_norm: f64,
    /// `max |log(R_cmd R_twinᵀ)|` \[rad\].
    pub max_rotation_error: f64,
    /// `|p_cmd − p_twin|` at the last cycle \[m\].
    pub final_error_norm: f64,
    /// `|log(R_cmd R_twinᵀ)|` at the last cycle \[rad\].
    pub final_rotation_error: f64,
    /// `max |p_arm − p_cmd|` \[m\]: how far the arm lags its command.
    pub max_tracking_error: f64,
    /// `max |log(R_arm R_cmdᵀ)|` \[rad\].
    pub max_tracking_rotation: f64,
    /// Largest displacement of the command along the push direction \[m\].
    pub max_along: f64,
    /// Largest displacement of the command across the push direction \[m\].
    pub max_off_axis: f64,
    /// Smallest singularity measure of the command.
    pub min_singularity_measure: f64,
    /// Largest processed force `|f|` \[N\].
    pub peak_force: f64,
    /// Held, limited and saturated cycles.
    pub events: Events,
}

impl Default for ChainStats {
    fn default() -> Self {
        Self {
            max_error_norm: 0.0,
            max_rotation_error: 0.0,
            final_error_norm: 0.0,
            final_rotation_error: 0.0,
            max_tracking_error: 0.0,
            max_tracking_rotation: 0.0,
            max_along: 0.0,
            max_off_axis: 0.0,
            min_singularity_measure: f64::INFINITY,
            peak_force: 0.0,
            events: Events::default(),
        }
    }
}

/// The controller of a chain loop: any mode, with damped least squares as the inverse
/// kinematics of [`Mode::Cic`] (the joint modes never call it).
pub type ChainController<'a, const N: usize, const M: usize> =
    Controller<&'a Chain<N>, N, M, DampedLeastSquares<&'a Chain<N>>>;

/// The arm of one loop.
enum Arm<'a, const N: usize> {
    Ideal(PhaseState<N>),
    Dynamic(Box<ChainPlant<'a, N>>),
}

impl<const N: usize> Arm<'_, N> {
    fn state(&self) -> PhaseState<N> {
        match self {
            Arm::Ideal(s) => *s,
            Arm::Dynamic(p) => *p.state(),
        }
    }
}

/// The closed loop of one controller mode on a chain (see the [module docs](self)), for a
/// task of `M` coordinates with pose type `P`.
pub struct ChainLoop<'a, const N: usize, const M: usize, P>
where
    P: ChainTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    chain: &'a Chain<N>,
    ctrl: ChainController<'a, N, M>,
    arm: Arm<'a, N>,
    hand: Hand,
    sensor: SensorModel,
    operator: Operator3,
    six_axis: SensorConfig<6>,
    source: ChainSource<'a>,
    period: f64,
    solver: Solver,
    substeps: usize,
    velocity_limits: [f64; N],
    tip0: Pose,
    gains: CartesianGains<M>,
    x0: P,
    y: P::State,
    out: Output<N, M, P>,
    raw: Vector<6>,
    cycle: usize,
    stats: ChainStats,
    failure: Option<Failure>,
}

impl<'a, const N: usize, const M: usize, P> ChainLoop<'a, N, M, P>
where
    P: ChainTask<M>,
    Chain<N>: SerialChain<N, M, Pose = P>,
{
    /// Validates `config` and builds the loop at rest at `θ₀`, cycle 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field: `control_period`, `hand.*`,
    /// `operator.direction`, any of the
    /// controller's (see [`Controller::with_inverse_kinematics`]) or the plant's (see
    /// [`ChainPlant::new`]).
    pub fn new(config: ChainLoopConfig<'a, N, M>) -> Result<Self> {
        let ChainLoopConfig {
            controller,
            sensor,
            control_period: period,
            plant,
            velocity_limits,
            operator,
            sim_sensor,
            source,
        } = config;
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::InvalidParameter {
                field: "control_period".into(),
                reason: format!("must be finite and > 0, got {period}"),
            });
        }
        if matches!(source, ChainSource::Operator) {
            operator.hand.validate()?;
            let u = operator.direction;
            if !(u.iter().all(|v| v.is_finite()) && (u.norm() - 1.0).abs() <= 1e-9) {
                return Err(Error::InvalidParameter {
                    field: "operator.direction".into(),
                    reason: format!("must be a unit vector, got [{}, {}, {}]", u[0], u[1], u[2]),
                });
            }
        }
        let c = controller.robot;
        let (gains, q0, solver, substeps) = (
            controller.gains,
            controller.equilibrium,
            controller.solver,
            controller.substeps,
        );
        let ctrl = Controller::with_inverse_kinematics(controller, DampedLeastSquares::new(c))?;
        let arm = match plant {
            ChainPlantKind::Ideal => Arm::Ideal(PhaseState::new(q0, Vector::zeros())),
            ChainPlantKind::Dynamic(cfg) => Arm::Dynamic(Box::new(ChainPlant::new(c, cfg, q0)?)),
        };
        let x0 = *ctrl.equilibrium_task();
        let y = P::cic_state(&x0, &x0, &Vector::zeros());
        let out = ctrl.rest_output();
        Ok(Self {
            chain: c,
            ctrl,
            arm,
            hand: Hand::new(operator.hand),
            sensor: SensorModel::new(sim_sensor),
            operator,
            six_axis: sensor,
            source,
            period,
            solver,
            substeps,
            velocity_limits,
            tip0: c.pose(&q0),
            gains,
            x0,
            y,
            out,
            raw: Vector::zeros(),
            cycle: 0,
            stats: ChainStats::default(),
            failure: None,
        })
    }

    /// One control cycle (see the [module docs](self)); the loop's output, twin, arm and
    /// statistics then hold the state at the cycle's end. Allocation-free.
    ///
    /// # Errors
    /// The [`Failure`] that stopped the loop: the plant or the twin stopped in this cycle, or
    /// in an earlier one (the loop then no longer moves).
    // A failure ends the loop and is returned once; boxing it would put an allocation on
    // the loop's only error path for no gain.
    #[allow(clippy::result_large_err)]
    pub fn step(&mut self) -> std::result::Result<(), Failure> {
        if let Some(f) = &self.failure {
            return Err(f.clone());
        }
        let c = self.chain;
        let (solver, substeps) = (self.solver, self.substeps);
        let period = self.period;
        let t = self.cycle as f64 * period;
        let h = period / substeps as f64;
        let u = &self.operator.direction;
        let x0 = &self.tip0;
        let state = self.arm.state();
        let raw = match self.source {
            ChainSource::Operator => {
                let tip = c.pose(&state.pos);
                let j = c.jacobian6(&state.pos);
                let v = j * state.vel;
                let xe = tip.position - x0.position;
                let xd = Vector::<3>::new(v[0], v[1], v[2]);
                let w = operator_wrench(&self.operator, &self.hand, t, &xe, &xd);
                self.sensor.read(&tip, &w)
            }
            ChainSource::Log(log) => log.force(t),
        };
        self.raw = raw;
        let q_cmd = self.out.q_cmd;
        let input = Input {
            wrench: P::controller_input(&self.six_axis, &raw, || c.pose(&q_cmd).rotation),
            q_measured: Some(state.pos),
            dt: period,
        };
        let status = self.ctrl.update(&input, &mut self.out);
        let out = &self.out;
        let cmd = ChainCommand {
            pos: out.q_cmd,
            vel: out.qd_cmd,
            acc: out.qdd_cmd,
        };
        let s = &mut self.stats;
        match &mut self.arm {
            Arm::Ideal(st) => *st = PhaseState::new(cmd.pos, cmd.vel),
            Arm::Dynamic(p) => {
                let before = p.saturated_periods();
                if let Err(error) = p.step(&cmd) {
                    return Err(stop(&mut self.failure, t, Stage::Plant, error));
                }
                s.events.torque_saturated_periods += p.saturated_periods() - before;
            }
        }
        for i in 0..substeps {
            match P::cic_step(
                solver,
                &self.gains,
                &self.x0,
                &self.y,
                &out.force,
                t + i as f64 * h,
                h,
            ) {
                Ok(y) => self.y = y,
                Err(error) => return Err(stop(&mut self.failure, t, Stage::Twin, error)),
            }
        }
        s.events.count(status, t + period);
        let st = self.arm.state();
        if st
            .vel
            .iter()
            .zip(&self.velocity_limits)
            .any(|(v, l)| v.abs() > *l)
        {
            s.events.velocity_limit_periods += 1;
        }
        let cmd_pose = c.pose(&out.q_cmd);
        let cmd_task = P::of_pose(&cmd_pose);
        let tw = P::cic_pose(&self.x0, &self.y);
        let (pe, re) = (cmd_task.position_distance(&tw), cmd_task.rotation_distance(&tw));
        s.max_error_norm = s.max_error_norm.max(pe);
        s.max_rotation_error = s.max_rotation_error.max(re);
        s.final_error_norm = pe;
        s.final_rotation_error = re;
        let arm_pose = c.pose(&st.pos);
        s.max_tracking_error = s.max_tracking_error.max(arm_pose.position_distance(&cmd_pose));
        if P::HAS_ROTATION {
            s.max_tracking_rotation = s.max_tracking_rotation.max(arm_pose.rotation_distance(&cmd_pose));
        }
        let d = cmd_pose.position - x0.position;
        let along = u.dot(&d);
        s.max_along = s.max_along.max(along);
        s.max_off_axis = s.max_off_axis.max((d - u * along).norm());
        s.min_singularity_measure = s.min_singularity_measure.min(out.singularity_measure);
        s.peak_force = s.peak_force.max(head3(&out.force).norm());
        self.cycle += 1;
        Ok(())
    }

    /// Up to `cycles` control cycles from where the loop is, calling `each(self)` after each
    /// completed one; the failure if the loop stopped.
    pub fn run(&mut self, cycles: usize, mut each: impl FnMut(&Self)) -> Option<Failure> {
        for _ in 0..cycles {
            if let Err(f) = self.step() {
                return Some(f);
            }
            each(self);
        }
        None
    }

    /// The controller mode.
    #[must_use]
    pub fn mode(&self) -> Mode {
        self.ctrl.mode()
    }

    /// The chain.
    #[must_use]
    pub fn chain(&self) -> &'a Chain<N> {
        self.chain
    }

    /// The controller (model and state).
    #[must_use]
    pub fn controller(&self) -> &ChainController<'a, N, M> {
        &self.ctrl
    }

    /// The controller's output of the last cycle (at rest before the first).
    #[must_use]
    pub fn output(&self) -> &Output<N, M, P> {
        &self.out
    }

    /// The raw reading of the last cycle, sensor axes `[f; m]` \[N, N·m\].
    #[must_use]
    pub fn raw(&self) -> &Vector<6> {
        &self.raw
    }

    /// The arm's state `(θ, θ̇)` \[rad, rad/s\] now.
    #[must_use]
    pub fn arm_state(&self) -> PhaseState<N> {
        self.arm.state()
    }

    /// The twin's task equilibrium `X₀` (base frame).
    #[must_use]
    pub fn equilibrium_task(&self) -> &P {
        &self.x0
    }

    /// The tip's pose at `θ₀` (base frame).
    #[must_use]
    pub fn equilibrium_tip(&self) -> &Pose {
        &self.tip0
    }

    /// The twin's state about `X₀` ([`CicTask::State`]).
    #[must_use]
    pub fn twin_state(&self) -> &P::State {
        &self.y
    }

    /// The twin's pose (base frame).
    #[must_use]
    pub fn twin(&self) -> P {
        P::cic_pose(&self.x0, &self.y)
    }

    /// Cycles completed so far (the time is `cycles() · T`).
    #[must_use]
    pub fn cycles(&self) -> usize {
        self.cycle
    }

    /// The statistics so far.
    #[must_use]
    pub fn stats(&self) -> &ChainStats {
        &self.stats
    }

    /// The failure that stopped the loop, if any.
    #[must_use]
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }
}

/// Records the failure of the cycle that began at `time` and returns it.
fn stop(slot: &mut Option<Failure>, time: f64, stage: Stage, error: Error) -> Failure {
    let f = Failure { time, stage, error };
    *slot = Some(f.clone());
    f
}

/// The first three components of `v` (the position or force part).
fn head3<const M: usize>(v: &Vector<M>) -> Vector<3> {
    Vector::<3>::new(v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use impmap::control::sensor::ForcePipeline;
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

    #[test]
    fn the_position_input_is_the_force_part_of_the_six_axis_processing() {
        // The three-axis front end (bias, tool, mount) followed by the controller's three-axis
        // stages must give the force part of the six-axis pipeline, whatever the moments.
        let six = SensorConfig::<6> {
            bias: Some(Vector::<6>::new(0.8, -1.1, 2.4, 0.03, 0.02, -0.04)),
            mount: Some(SensorMount {
                rotation: so3::from_rpy(0.2, -0.4, 0.9),
                offset: Vector::<3>::new(0.01, 0.0, -0.05),
            }),
            tool: Some(Tool {
                mass: 1.3,
                com: Vector::<3>::new(0.0, 0.02, 0.07),
            }),
            cutoff_hz: Some(30.0),
            dead_band: Some(Vector::<6>::new(0.3, 0.1, 0.2, 0.01, 0.01, 0.01)),
            keep_axes: Some([true, false, true, true, true, false]),
            max_force: Some(200.0),
            ..SensorConfig::default()
        };
        let mut p6 = ForcePipeline::new(six).unwrap();
        let mut p3 = ForcePipeline::new(<Vector<3> as ChainTask<3>>::controller_sensor(&six)).unwrap();
        let r_tip = so3::from_rpy(2.5, 0.3, -1.2);
        for k in 0..50 {
            let s = f64::from(k);
            let raw = Vector::<6>::new(
                3.0 + s.sin(),
                -12.0 * s.cos(),
                4.0 - 0.1 * s,
                0.5,
                -0.7 * s.sin(),
                0.2,
            );
            let w6 = p6.process_at(&raw, 1e-3, Some(&r_tip)).unwrap();
            let f3 = p3
                .process(
                    &<Vector<3> as ChainTask<3>>::controller_input(&six, &raw, || r_tip),
                    1e-3,
                )
                .unwrap();
            let f6 = Vector::<3>::new(w6[0], w6[1], w6[2]);
            assert!((f3 - f6).norm() < 1e-12, "cycle {k}: {f3} vs {f6}");
            assert_eq!(f3[1], 0.0, "fy is dropped");
        }
    }
}
