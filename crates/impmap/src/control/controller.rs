//! The admittance controller: configuration, per-cycle input and output, the validated
//! immutable [`ControllerModel`], the per-cycle [`ControllerState`], and the loop itself
//! ([`ControllerModel::update`]); [`Controller`] pairs one model with one state.

// `!(x > t)` is deliberate throughout: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::blend::GainBlend;
use super::ik::{IkError, InverseKinematics, NoInverseKinematics};
use super::limiter::{BrakeState, Limiter, Limits};
use super::sensor::{ForcePipeline, Rejection, SensorConfig};
use super::status::Status;
use crate::force::ConstantForce;
use crate::integrate::{OdeSystem, PhaseState, Solver};
use crate::law::nullspace::NullSpaceGains;
use crate::law::{CicTask, JointLawParams, JointSystem, Prepared, DEFAULT_SINGULARITY_THRESHOLD};
use crate::mapping::Method;
use crate::robot::{KinematicState, SerialChain, TaskPose};
use crate::{CartesianGains, CartesianImpedance, Error, Matrix, Result, Vector};

/// Default warning threshold of the singularity measure (dimensionless; for the 2R arm
/// `|sin θ₂|`): below it every cycle reports [`Status::SINGULARITY_WARNING`].
pub const DEFAULT_SINGULARITY_WARNING: f64 = 0.1;
/// Default time constant of the gain blend after [`Controller::set_gains`] \[s\].
pub const DEFAULT_GAIN_TIME_CONSTANT: f64 = 0.1;
/// Default largest accepted cycle time \[s\]; longer cycles are held (the explicit solvers are
/// not meant to take arbitrarily long steps).
pub const DEFAULT_MAX_DT: f64 = 0.05;
/// Largest difference \[rad\] accepted between the equilibrium and the inverse kinematics of
/// its own task position when a CIC-mode controller is built.
pub const IK_CHECK_TOL: f64 = 1e-9;

/// Most solver steps per control cycle ([`ControllerConfig::substeps`]): beyond this one
/// update no longer fits a real-time cycle (1e8 sub-steps took 11 s for one "1 kHz" update).
pub const MAX_SUBSTEPS: usize = 1000;

/// What the controller integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Mode {
    /// The joint-space law of a mapping method (SMM, CCT or LDMM, spec §3), integrated in
    /// joint space: force → `τ = Jᵀ F` → joint impedance → `θ` (the paper's fig. 3 loop).
    Joint(Method),
    /// Cartesian impedance integrated in task space (spec §2), followed by exact inverse
    /// kinematics on the equilibrium's solution branch. The only mode that needs an
    /// inverse-kinematics object ([`ControllerModel::with_inverse_kinematics`]).
    Cic,
}

/// Everything [`ControllerModel::new`] needs; build with [`ControllerConfig::new`] and adjust
/// the public fields.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig<R, const N: usize, const M: usize> {
    /// The robot (kinematics only): owned, borrowed (`&R`) or shared (`Arc<R>`); the model
    /// keeps this one handle.
    pub robot: R,
    /// What to integrate.
    pub mode: Mode,
    /// Desired Cartesian impedance `(M_x, D_x, K_x)` [kg, N·s/m, N/m], task coordinates of the
    /// base frame.
    pub gains: CartesianGains<M>,
    /// Equilibrium joint positions `θ₀` \[rad\]; the command starts here, at rest, and the
    /// equilibrium task position is `X₀ = X(θ₀)`.
    pub equilibrium: Vector<N>,
    /// Fixed-step solver for one cycle (default [`Solver::Ode3`], the paper's).
    pub solver: Solver,
    /// Solver steps per cycle, `1 ..= MAX_SUBSTEPS` (default 1): each takes `dt / substeps`, with the
    /// cycle's force held (zero-order hold).
    pub substeps: usize,
    /// Force sensor processing (default: none).
    pub sensor: SensorConfig<M>,
    /// Joint command limits (default: none).
    pub limits: Limits<N>,
    /// Stop threshold of the singularity measure (dimensionless, `≥ 0`; default
    /// [`DEFAULT_SINGULARITY_THRESHOLD`]): a step that would end at or below it, and not
    /// farther from the singularity than the current command, is held. It is checked at the
    /// end of each cycle; the solver's intermediate stages may evaluate the law closer to the
    /// singularity (only the exact singularity is refused there).
    pub singularity_threshold: f64,
    /// Warning threshold of the singularity measure (dimensionless, `>` the stop threshold;
    /// default [`DEFAULT_SINGULARITY_WARNING`]).
    pub singularity_warning: f64,
    /// Time constant `τ` of the first-order gain blend after [`Controller::set_gains`] \[s\],
    /// `≥ 0` (0 switches at once; default [`DEFAULT_GAIN_TIME_CONSTANT`]).
    pub gain_time_constant: f64,
    /// Largest accepted cycle time \[s\], `> 0` (default [`DEFAULT_MAX_DT`]).
    pub max_dt: f64,
    /// Null-space impedance `M_n`, `D_n`, `K_n` (`N×N`; spec §9) of the joint modes on a
    /// redundant arm (`N > M`), required there; ignored for `N = M` and by [`Mode::Cic`],
    /// whose inverse kinematics takes the minimum-norm posture change (default: none).
    pub nullspace: Option<NullSpaceGains<N>>,
}

impl<R, const N: usize, const M: usize> ControllerConfig<R, N, M> {
    /// A configuration with the given robot, mode, gains and equilibrium `θ₀` \[rad\] and the
    /// defaults documented on each field.
    #[must_use]
    pub fn new(robot: R, mode: Mode, gains: CartesianGains<M>, equilibrium: Vector<N>) -> Self {
        Self {
            robot,
            mode,
            gains,
            equilibrium,
            solver: Solver::Ode3,
            substeps: 1,
            sensor: SensorConfig::default(),
            limits: Limits::default(),
            singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
            singularity_warning: DEFAULT_SINGULARITY_WARNING,
            gain_time_constant: DEFAULT_GAIN_TIME_CONSTANT,
            max_dt: DEFAULT_MAX_DT,
            nullspace: None,
        }
    }
}

/// One cycle's measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input<const N: usize, const M: usize> {
    /// Measured wrench at the end-effector, raw, in the sensor frame, M-vector \[N\]. It is
    /// processed by the [`SensorConfig`] pipeline and held constant over the cycle.
    pub wrench: Vector<M>,
    /// Measured joint positions \[rad\], if available. Used only for monitoring: checked for
    /// finiteness (a non-finite value holds the command) and compared with the previous
    /// command ([`Output::tracking_error`]). The admittance model itself is driven by its own
    /// state, as in the paper's loop, not by the measurement.
    pub q_measured: Option<Vector<N>>,
    /// Time since the previous cycle \[s\], finite and in `(0, max_dt]`.
    pub dt: f64,
}

impl<const N: usize, const M: usize> Input<N, M> {
    /// An input with a wrench (sensor frame \[N\]) and a cycle time \[s\], without measured joints.
    #[must_use]
    pub fn new(wrench: Vector<M>, dt: f64) -> Self {
        Self {
            wrench,
            q_measured: None,
            dt,
        }
    }
}

/// One cycle's commands for the robot's joint position controller, and what happened. `P` is
/// the task's pose type ([`SerialChain::Pose`]): `Vector<M>` for planar and position tasks,
/// [`Pose`](crate::robot::Pose) for 6-D tasks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output<const N: usize, const M: usize, P = Vector<M>> {
    /// Joint position command `θ = θ₀ + θₑ` \[rad\] (absolute).
    pub q_cmd: Vector<N>,
    /// Joint velocity command `θ̇` [rad/s] (feedforward). On a held cycle: zero without
    /// [`Limits::max_acceleration`], else the velocity of the command decelerating to rest.
    pub qd_cmd: Vector<N>,
    /// Joint acceleration command `θ̈` [rad/s²] (feedforward): the admittance model's
    /// acceleration at the commanded state. On a held cycle: zero without
    /// [`Limits::max_acceleration`], else the deceleration `(θ̇(k) − θ̇(k−1)) / dt`.
    pub qdd_cmd: Vector<N>,
    /// The cycle's flags (the same value `update` returns).
    pub status: Status,
    /// Processed force that drove this cycle, base frame \[N\] (for 6-D tasks the wrench
    /// `[f; m]` at the tip origin [N, N·m]); zero when the wrench was rejected.
    pub force: Vector<M>,
    /// Task pose of the command `X(q_cmd)`, base frame (\[m\]; for 6-D tasks position and
    /// rotation `base_R_tip`).
    pub x_cmd: P,
    /// Singularity measure at `q_cmd` (dimensionless; for the 2R arm `|sin θ₂|`). Exact at or
    /// below the warning threshold; above it, in the joint modes, a chain may report a lower
    /// bound that is still above the warning threshold
    /// ([`SerialChain::singularity_measure_above`]; the planar arms are always exact).
    pub singularity_measure: f64,
    /// Previous cycle's `q_cmd` minus this cycle's `q_measured` \[rad\]: how far the robot lags
    /// the command. `None` when no (finite) measurement was given.
    pub tracking_error: Option<Vector<N>>,
}

impl<const N: usize, const M: usize, P: TaskPose<M>> Default for Output<N, M, P> {
    fn default() -> Self {
        Self {
            q_cmd: Vector::zeros(),
            qd_cmd: Vector::zeros(),
            qdd_cmd: Vector::zeros(),
            status: Status::OK,
            force: Vector::zeros(),
            x_cmd: P::origin(),
            singularity_measure: 0.0,
            tracking_error: None,
        }
    }
}

/// The admittance law a controller model integrates; its gains are the state's
/// ([`GainBlend`]), since a blend changes them from cycle to cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ModelLaw<const N: usize, const M: usize, P> {
    Joint(JointLawParams<N, M, P>),
    Cic,
}

/// The validated, immutable controller: configuration, law and robot (see the
/// [module docs](super) for the loop).
///
/// Built once by [`ControllerModel::new`] (or [`ControllerModel::with_inverse_kinematics`]
/// for [`Mode::Cic`]); then [`ControllerModel::update`] every cycle on a [`ControllerState`]
/// from [`ControllerModel::initial_state`]. One model serves any number of states (several
/// controllers of the same robot and configuration, on as many threads: the model is only
/// read). `update`, [`ControllerModel::set_gains`] and [`ControllerModel::reset`] allocate
/// nothing, take no lock and do not panic (as long as the robot's kinematics and the inverse
/// kinematics do not).
///
/// `K` is the inverse kinematics, used only by [`Mode::Cic`]; joint modes take the default
/// [`NoInverseKinematics`].
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerModel<R: SerialChain<N, M>, const N: usize, const M: usize, K = NoInverseKinematics> {
    robot: R,
    ik: K,
    mode: Mode,
    law: ModelLaw<N, M, R::Pose>,
    gains: CartesianGains<M>,
    solver: Solver,
    substeps: usize,
    limiter: Limiter<N>,
    stop: f64,
    warn: f64,
    gain_tau: f64,
    max_dt: f64,
    /// The validated sensor pipeline at rest, copied into every new state.
    sensor: ForcePipeline<M>,
    q0: Vector<N>,
    x0: R::Pose,
    /// The kinematics at the equilibrium, at rest and under zero force.
    kin0: KinematicState<N, M, R::Pose>,
    measure0: f64,
    /// Sign of the robot's [`SerialChain::branch_indicator`] at the equilibrium (for the 2R
    /// arm the elbow branch), else 0 (not checked). A step whose indicator has another sign
    /// has crossed the singularity.
    branch: f64,
}

/// Every per-cycle buffer of a controller: the command, the admittance model's state, the
/// kinematics at the command, the clock, the sensor pipeline's filter and bias, the gain blend
/// and the braking hold. Made by [`ControllerModel::initial_state`], advanced by
/// [`ControllerModel::update`], put back at rest by [`ControllerModel::reset`]; every part can
/// be inspected. `P` is the task's pose type, whose [`CicTask::State`] is CIC mode's model
/// state.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerState<const N: usize, const M: usize, P: CicTask<M> = Vector<M>> {
    joint: PhaseState<N>,
    qdd: Vector<N>,
    task: P::State,
    x_cmd: P,
    measure: f64,
    time: f64,
    kin: KinematicState<N, M, P>,
    sensor: ForcePipeline<M>,
    blend: GainBlend<M>,
    brake: BrakeState,
    /// The force-independent part of the joint law at the command, from the last cycle's
    /// final evaluation: the next cycle's first solver stage is at exactly that state, so it
    /// only completes it for the new force. Valid while `prepared_valid` (set by a moving
    /// joint-mode cycle, cleared by every other) and for the gains of the blend's revision
    /// `prepared_gains` only.
    prepared: Prepared<N, M>,
    prepared_gains: u64,
    prepared_valid: bool,
}

impl<const N: usize, const M: usize, P: CicTask<M>> ControllerState<N, M, P> {
    /// Time integrated so far, the sum of the accepted cycle times \[s\].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The current command `(θ, θ̇)` [rad, rad/s] (the admittance model's joint state).
    #[must_use]
    pub fn command(&self) -> &PhaseState<N> {
        &self.joint
    }
    /// The commanded acceleration of the last cycle [rad/s²].
    #[must_use]
    pub fn command_acceleration(&self) -> &Vector<N> {
        &self.qdd
    }
    /// CIC mode's task-space model state ([`CicTask::State`]: for vector tasks `(Xₑ, Ẋₑ)`
    /// [m, m/s], deviations from `X₀`; for 6-D tasks position, twist and rotation); in joint
    /// modes it stays at rest at the equilibrium.
    #[must_use]
    pub fn task_state(&self) -> &P::State {
        &self.task
    }
    /// Task pose of the command `X(q_cmd)`, base frame \[m\].
    #[must_use]
    pub fn task_command(&self) -> &P {
        &self.x_cmd
    }
    /// Singularity measure at the command (dimensionless).
    #[must_use]
    pub fn singularity_measure(&self) -> f64 {
        self.measure
    }
    /// The kinematics at the command (`J` always; `X` and `J̇` as of the last cycle that moved
    /// the command; `K_g`, for that cycle's force, only in CCT mode, the one that reads it).
    #[must_use]
    pub fn kinematics(&self) -> &KinematicState<N, M, P> {
        &self.kin
    }
    /// The gain blend: the gains in effect and their target.
    #[must_use]
    pub fn blend(&self) -> &GainBlend<M> {
        &self.blend
    }
    /// The braking hold's memory (the last accepted cycle time).
    #[must_use]
    pub fn brake(&self) -> &BrakeState {
        &self.brake
    }
    /// The force processing and its state.
    #[must_use]
    pub fn sensor(&self) -> &ForcePipeline<M> {
        &self.sensor
    }
    /// Tares the force sensor on its last finite raw reading (see [`ForcePipeline::tare`]);
    /// returns the new bias (sensor frame \[N\]) or `None` if no reading has been seen yet.
    pub fn tare(&mut self) -> Option<Vector<M>> {
        self.sensor.tare()
    }
}

fn invalid(field: &'static str, reason: String) -> Error {
    Error::InvalidParameter {
        field: field.into(),
        reason,
    }
}

/// The flag a failed integration or evaluation maps to.
fn held_flag(e: &Error) -> Status {
    match e {
        Error::Singular { .. } => Status::HELD_SINGULAR,
        _ => Status::HELD_NUMERICAL,
    }
}

impl<R, const N: usize, const M: usize> ControllerModel<R, N, M>
where
    R: SerialChain<N, M>,
    R::Pose: CicTask<M>,
{
    /// Validates `config` and builds a model without inverse kinematics: joint modes only.
    ///
    /// # Errors
    /// As [`ControllerModel::with_inverse_kinematics`]; [`Mode::Cic`] is refused naming
    /// `mode`.
    pub fn new(config: ControllerConfig<R, N, M>) -> Result<Self> {
        Self::with_inverse_kinematics(config, NoInverseKinematics)
    }
}

impl<R, K, const N: usize, const M: usize> ControllerModel<R, N, M, K>
where
    R: SerialChain<N, M>,
    R::Pose: CicTask<M>,
    K: InverseKinematics<N, M, R::Pose>,
{
    /// Validates `config` and builds the model, with `ik` as the inverse kinematics of
    /// [`Mode::Cic`] (unused in joint modes).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field: `robot` (needs `N ≥ M`), `nullspace`
    /// (a joint mode on a redundant arm without null-space gains), `equilibrium`,
    /// `substeps`, `singularity_threshold`, `singularity_warning`, `gain_time_constant`,
    /// `max_dt`, `limits.max_velocity[i]`, `limits.max_acceleration[i]`, `sensor.*` (the
    /// sensor's paths of [`SensorConfig::validate`] under `sensor.`), or `mode` (CIC
    /// without inverse kinematics, or with one that does not reproduce the equilibrium);
    /// [`Error::Singular`] when the equilibrium is at or below the stop threshold.
    pub fn with_inverse_kinematics(config: ControllerConfig<R, N, M>, ik: K) -> Result<Self> {
        let ControllerConfig {
            robot,
            mode,
            gains,
            equilibrium: q0,
            solver,
            substeps,
            sensor,
            limits,
            singularity_threshold: stop,
            singularity_warning: warn,
            gain_time_constant: gain_tau,
            max_dt,
            nullspace,
        } = config;
        if N < M {
            return Err(invalid(
                "robot",
                format!("the controller needs at least as many joints as task coordinates (got {N} joints, {M} coordinates)"),
            ));
        }
        if q0.iter().any(|v| !v.is_finite()) {
            return Err(invalid(
                "equilibrium",
                "joint positions must be finite [rad]".into(),
            ));
        }
        if !(1..=MAX_SUBSTEPS).contains(&substeps) {
            return Err(invalid(
                "substeps",
                format!("{substeps} is not in 1..={MAX_SUBSTEPS}; expected solver steps per control cycle"),
            ));
        }
        if !(stop.is_finite() && (0.0..1.0).contains(&stop)) {
            return Err(invalid(
                "singularity_threshold",
                format!(
                    "{stop} is not in [0, 1); the measure is 1 at the reference pose and 0 at a singularity"
                ),
            ));
        }
        if !(warn.is_finite() && warn > stop) {
            return Err(invalid(
                "singularity_warning",
                format!("{warn} must be finite and above the stop threshold {stop}"),
            ));
        }
        if !(gain_tau.is_finite() && gain_tau >= 0.0) {
            return Err(invalid(
                "gain_time_constant",
                format!("{gain_tau} is not a finite time >= 0 [s]"),
            ));
        }
        if !(max_dt.is_finite() && max_dt > 0.0) {
            return Err(invalid(
                "max_dt",
                format!("{max_dt} is not a finite time > 0 [s]"),
            ));
        }
        let limiter = Limiter::new(limits).map_err(|e| e.within("limits"))?;
        let sensor = ForcePipeline::new(sensor).map_err(|e| e.within("sensor"))?;
        let mut kin = KinematicState::default();
        robot.kinematic_state_into(&q0, &Vector::zeros(), &Vector::zeros(), &mut kin);
        let measure = robot.singularity_measure(&kin.j);
        if !(measure > stop) {
            return Err(Error::Singular {
                measure,
                threshold: stop,
            });
        }
        let x0 = kin.x;
        if x0.rotation().is_none() {
            if sensor.config().mount.is_some() {
                return Err(invalid(
                    "sensor.mount",
                    "a sensor mount needs a pose task (the tip's rotation)".into(),
                ));
            }
            if sensor.config().tool.is_some() {
                return Err(invalid(
                    "sensor.tool",
                    "tool gravity compensation needs a pose task (the tip's rotation)".into(),
                ));
            }
        }
        let law = match mode {
            // The law itself refuses only the exact singularity; the controller applies the
            // stop threshold to each step (see `leaves_safe_region`), so that a command at
            // rest beyond it may still move back out.
            Mode::Joint(method) => ModelLaw::Joint(JointLawParams::new(method, &robot, q0, 0.0, nullspace)?),
            Mode::Cic => {
                let q = ik.inverse_kinematics(&x0, &q0).map_err(|e| match e {
                    IkError::Unsupported => invalid(
                        "mode",
                        "CIC mode needs inverse kinematics, and none was given; build with `with_inverse_kinematics` or use a joint mode".into(),
                    ),
                    other => invalid(
                        "mode",
                        format!("inverse kinematics of the equilibrium failed: {other}"),
                    ),
                })?;
                let err = (q - q0).amax();
                if !(err <= IK_CHECK_TOL) {
                    return Err(invalid(
                        "mode",
                        format!("inverse kinematics of X(θ₀) differs from θ₀ by {err:.3e} rad"),
                    ));
                }
                ModelLaw::Cic
            }
        };
        let branch = robot.branch_indicator(&kin.j).map_or(0.0, f64::signum);
        Ok(Self {
            robot,
            ik,
            mode,
            law,
            gains,
            solver,
            substeps,
            limiter,
            stop,
            warn,
            gain_tau,
            max_dt,
            sensor,
            q0,
            x0,
            kin0: kin,
            measure0: measure,
            branch,
        })
    }

    /// A state at rest at the equilibrium, with the configured gains in effect, the filter at
    /// zero force, no bias and the clock at zero.
    #[must_use]
    pub fn initial_state(&self) -> ControllerState<N, M, R::Pose> {
        ControllerState {
            joint: PhaseState::new(self.q0, Vector::zeros()),
            qdd: Vector::zeros(),
            task: R::Pose::cic_state(&self.x0, &self.x0, &Vector::zeros()),
            x_cmd: self.x0,
            measure: self.measure0,
            time: 0.0,
            kin: self.kin0,
            sensor: self.sensor.clone(),
            blend: GainBlend::new(self.gains),
            brake: BrakeState::new(self.max_dt),
            prepared: Prepared::default(),
            prepared_gains: 0,
            prepared_valid: false,
        }
    }

    /// The mode.
    #[must_use]
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The robot.
    #[must_use]
    pub fn robot(&self) -> &R {
        &self.robot
    }
    /// The inverse kinematics (used by [`Mode::Cic`] only).
    #[must_use]
    pub fn inverse_kinematics(&self) -> &K {
        &self.ik
    }
    /// The configured gains (the start of every state's blend) [kg, N·s/m, N/m].
    #[must_use]
    pub fn configured_gains(&self) -> &CartesianGains<M> {
        &self.gains
    }
    /// The command limits.
    #[must_use]
    pub fn limiter(&self) -> &Limiter<N> {
        &self.limiter
    }
    /// Equilibrium joint positions `θ₀` \[rad\].
    #[must_use]
    pub fn equilibrium(&self) -> &Vector<N> {
        &self.q0
    }
    /// Equilibrium task pose `X₀ = X(θ₀)`, base frame \[m\].
    #[must_use]
    pub fn equilibrium_task(&self) -> &R::Pose {
        &self.x0
    }
    /// Null-space gains of a redundant arm's joint mode, if any.
    #[must_use]
    pub fn nullspace(&self) -> Option<&NullSpaceGains<N>> {
        match &self.law {
            ModelLaw::Joint(p) => p.nullspace.as_ref(),
            ModelLaw::Cic => None,
        }
    }
    /// Time constant of the gain blend \[s\].
    #[must_use]
    pub fn gain_time_constant(&self) -> f64 {
        self.gain_tau
    }

    /// The output to send before the first cycle of `state`: its command, at rest.
    #[must_use]
    pub fn rest_output(&self, state: &ControllerState<N, M, R::Pose>) -> Output<N, M, R::Pose> {
        Output {
            q_cmd: state.joint.pos,
            x_cmd: state.x_cmd,
            singularity_measure: state.measure,
            ..Output::default()
        }
    }

    /// Puts `state` back at rest at the equilibrium, with the target gains in effect, the
    /// filter at zero force and the clock at zero; the bias is kept.
    pub fn reset(&self, state: &mut ControllerState<N, M, R::Pose>) {
        state.joint = PhaseState::new(self.q0, Vector::zeros());
        state.qdd = Vector::zeros();
        state.task = R::Pose::cic_state(&self.x0, &self.x0, &Vector::zeros());
        state.x_cmd = self.x0;
        self.robot.jacobian_into(&self.q0, &mut state.kin.j);
        state.measure = self.robot.singularity_measure(&state.kin.j);
        state.blend.settle();
        state.time = 0.0;
        state.sensor.reset();
        state.prepared_valid = false;
    }

    /// Puts `state` at rest at the measured joint positions `q` [rad or m] instead of at the
    /// equilibrium, as a controller activated on a robot that is not at `θ₀` must start: the
    /// command begins where the robot is (no jump), at rest, and the admittance model then
    /// pulls it toward `θ₀` with the impedance's own dynamics. Everything else is as
    /// [`ControllerModel::reset`] leaves it. A `q` whose entries are not all finite leaves
    /// `state` at the equilibrium (the plain reset). Allocation-free.
    pub fn reset_at(&self, state: &mut ControllerState<N, M, R::Pose>, q: &Vector<N>) {
        self.reset(state);
        if !q.iter().all(|v| v.is_finite()) {
            return;
        }
        let x = self.robot.forward_kinematics(q);
        state.joint = PhaseState::new(*q, Vector::zeros());
        state.task = R::Pose::cic_state(&self.x0, &x, &Vector::zeros());
        state.x_cmd = x;
        self.robot.jacobian_into(q, &mut state.kin.j);
        state.measure = self.robot.singularity_measure(&state.kin.j);
    }

    /// Changes the Cartesian gains of `state` while running. The gains in effect move toward
    /// `gains` with the first-order filter `G ← G + (1 − exp(−dt/τ)) (G_target − G)` per cycle
    /// (`τ` = `gain_time_constant`; the exact discretisation of `τ Ġ = G_target − G`), applied
    /// to `M_x`, `D_x` and `K_x`, so the command does not jump. Every intermediate gain is a
    /// convex combination of two valid gains, hence valid. With `τ = 0` the switch is immediate.
    /// `gains` are validated by their type, so this cannot fail; it allocates nothing.
    pub fn set_gains(&self, state: &mut ControllerState<N, M, R::Pose>, gains: CartesianGains<M>) {
        state.blend.set_target(gains, self.gain_tau);
    }

    /// One control cycle of `state`: processes `input.wrench`, integrates the admittance model
    /// over `input.dt` with that force held, applies the limits and writes the commands into
    /// `output`. Returns the cycle's [`Status`] (also in `output.status`).
    ///
    /// Never fails: on bad data (non-finite or out-of-range wrench, non-finite `q_measured`,
    /// invalid `dt`), at the singularity stop threshold, on an unreachable CIC target or a
    /// numerical failure, it holds the last safe command and sets the matching `HELD_*` flag:
    ///
    /// - without [`Limits::max_acceleration`] the command stops at once: `q_cmd` stays, `qd_cmd`
    ///   and `qdd_cmd` are zero, whatever the speed before (an unbounded deceleration);
    /// - with it, a moving command comes to rest at no more than that deceleration: per joint
    ///   `v' = v − sign(v)·min(|v|, a_max·dt)`, `q' = q + ½(v + v')·dt` (trapezoid rule),
    ///   `qdd_cmd = (v' − v)/dt`, and [`Status::ACCELERATION_LIMITED`] is set while some joint
    ///   is still moving at the end of the cycle. `dt` is the cycle's own, or the last accepted
    ///   one when it is the `dt` that is invalid (then the state's time does not advance).
    ///   The velocity only shrinks, so `max_velocity` stays respected. Once at rest, the
    ///   command stays still.
    ///
    /// The model is put where the command is, with the command's velocity, so the next cycle
    /// with good data continues from there: from rest at the held command, or from the
    /// decelerating state, without a jump.
    ///
    /// The singularity takes precedence over the acceleration limit: where a braking cycle
    /// would end at or below the stop threshold, or on the other side of the singularity (for
    /// the 2R arm, `det J` of the other sign: the other elbow branch), the command stops at
    /// once at its current pose and the cycle reports [`Status::HELD_SINGULAR`]. A command
    /// therefore never enters the stop band nor crosses the singularity; set the warning
    /// threshold high enough that the approach is reported in time to slow down. Steps that
    /// move away from the singularity (a released push) are taken, so the command recovers.
    pub fn update(
        &self,
        state: &mut ControllerState<N, M, R::Pose>,
        input: &Input<N, M>,
        output: &mut Output<N, M, R::Pose>,
    ) -> Status {
        let mut status = Status::OK;
        // Only a cycle that moves the command in joint mode leaves a prepared law behind.
        let reuse = std::mem::replace(&mut state.prepared_valid, false);
        output.tracking_error = None;
        if let Some(qm) = &input.q_measured {
            if qm.iter().all(|v| v.is_finite()) {
                output.tracking_error = Some(state.joint.pos - qm);
            } else {
                status |= Status::HELD_Q_MEASURED_NON_FINITE;
            }
        }
        let dt = input.dt;
        if !(dt.is_finite() && dt > 0.0 && dt <= self.max_dt) {
            return self.hold(state, status | Status::HELD_DT_INVALID, None, output);
        }
        state.brake.accept(dt);
        state.blend.advance(dt, self.gain_tau);
        if state.blend.is_blending() {
            status |= Status::BLENDING_GAINS;
        }
        let r_tip = state.kin.x.rotation();
        let force = match state.sensor.process_at(&input.wrench, dt, r_tip.as_ref()) {
            Ok(f) => Some(f),
            Err(Rejection::NonFinite) => {
                status |= Status::HELD_WRENCH_NON_FINITE;
                None
            }
            Err(Rejection::OverLimit { .. }) => {
                status |= Status::HELD_WRENCH_OVER_LIMIT;
                None
            }
            Err(Rejection::InvalidDt) => {
                status |= Status::HELD_DT_INVALID;
                None
            }
        };
        let t = state.time;
        state.time += dt;
        let f = match force {
            Some(f) if !status.is_held() => f,
            _ => return self.hold(state, status, force, output),
        };
        let step = match &self.law {
            ModelLaw::Joint(params) => self.step_joint(state, params, &f, t, dt, reuse),
            ModelLaw::Cic => self.step_cic(state, &f, t, dt),
        };
        match step {
            Ok(flags) => {
                status |= flags;
                if state.measure < self.warn {
                    status |= Status::SINGULARITY_WARNING;
                }
                output.q_cmd = state.joint.pos;
                output.qd_cmd = state.joint.vel;
                output.qdd_cmd = state.qdd;
                output.status = status;
                output.force = f;
                output.x_cmd = state.x_cmd;
                output.singularity_measure = state.measure;
                status
            }
            Err(flag) => self.hold(state, status | flag, Some(f), output),
        }
    }

    /// A held cycle (see [`ControllerModel::update`]): stops the command at once, or, with an
    /// acceleration limit, decelerates it toward rest over the last accepted cycle time.
    fn hold(
        &self,
        state: &mut ControllerState<N, M, R::Pose>,
        mut status: Status,
        force: Option<Vector<M>>,
        output: &mut Output<N, M, R::Pose>,
    ) -> Status {
        match self.limiter.brake(&state.brake, &state.joint) {
            Some(braked) => status |= self.decelerate(state, braked, &force.unwrap_or_else(Vector::zeros)),
            None => {
                state.joint.vel = Vector::zeros();
                state.qdd = Vector::zeros();
                state.task = R::Pose::cic_stopped(&state.task);
            }
        }
        if state.measure < self.warn {
            status |= Status::SINGULARITY_WARNING;
        }
        output.q_cmd = state.joint.pos;
        output.qd_cmd = state.joint.vel;
        output.qdd_cmd = state.qdd;
        output.status = status;
        output.force = force.unwrap_or_else(Vector::zeros);
        output.x_cmd = state.x_cmd;
        output.singularity_measure = state.measure;
        status
    }

    /// Takes one braking cycle `(q', v', h)` of [`Limiter::brake`], with the model following
    /// the command, unless it would reach the singularity; returns
    /// [`Status::ACCELERATION_LIMITED`] while some joint still moves. `f` is the cycle's
    /// processed force (base frame [N], zero if rejected), used only for the kinematic state's
    /// `K_g`.
    fn decelerate(
        &self,
        state: &mut ControllerState<N, M, R::Pose>,
        (q_new, v_new, h): (Vector<N>, Vector<N>, f64),
        f: &Vector<M>,
    ) -> Status {
        let v = state.joint.vel;
        if !q_new.iter().all(|x| x.is_finite()) {
            // Cannot happen with a finite state; stop at once rather than send a NaN.
            state.joint.vel = Vector::zeros();
            state.qdd = Vector::zeros();
            state.task = R::Pose::cic_stopped(&state.task);
            return Status::OK;
        }
        let mut kin = state.kin;
        self.robot.kinematic_state_into(&q_new, &v_new, f, &mut kin);
        let measure = self.robot.singularity_measure(&kin.j);
        if !(measure > self.stop) || self.crosses_branch(&kin.j) {
            // Braking would reach the stop threshold (or jump past the singularity): the
            // singularity takes precedence over the acceleration limit, so stop here at once.
            state.joint.vel = Vector::zeros();
            state.qdd = -v / h;
            state.task = R::Pose::cic_stopped(&state.task);
            return Status::HELD_SINGULAR;
        }
        state.qdd = (v_new - v) / h;
        state.joint = PhaseState::new(q_new, v_new);
        state.kin = kin;
        state.measure = measure;
        state.x_cmd = state.kin.x;
        if self.mode == Mode::Cic {
            state.task = R::Pose::cic_state(&self.x0, &state.kin.x, &(state.kin.j * v_new));
        }
        if v_new.iter().any(|x| *x != 0.0) {
            Status::ACCELERATION_LIMITED
        } else {
            Status::OK
        }
    }

    fn step_joint(
        &self,
        state: &mut ControllerState<N, M, R::Pose>,
        params: &JointLawParams<N, M, R::Pose>,
        f: &Vector<M>,
        t0: f64,
        dt: f64,
        reuse: bool,
    ) -> std::result::Result<Status, Status> {
        let gains = state.blend.current();
        let sys = JointSystem {
            robot: &self.robot,
            gains,
            params,
            force: &ConstantForce(*f),
        };
        // The first stage is at exactly the command of the last cycle, whose law is prepared
        // (CCT's K_g depends on the force, so CCT evaluates it anew).
        let k1 = (reuse && params.method != Method::Cct && state.prepared_gains == state.blend.revision())
            .then(|| {
                state
                    .prepared
                    .finish(f, None)
                    .map(|qdd| PhaseState::new(state.joint.vel, qdd))
            });
        let y = integrate_cycle(self.solver, self.substeps, &sys, state.joint, t0, dt, k1)?;
        let (q, qd, mut flags) = self.limiter.limit(&state.joint, &y.pos, &y.vel, dt);
        let mut kin = state.kin;
        if params.method == Method::Cct {
            self.robot.kinematic_state_into(&q, &qd, f, &mut kin);
        } else {
            // Only CCT reads K_g.
            self.robot.kinematic_state_without_kg_into(&q, &qd, &mut kin);
        }
        // The law's measure, and the controller's: exact at or below the warning threshold,
        // where the stop and the warning are decided; above it a chain may answer with a
        // cheaper lower bound (still above the warning). One computation when they agree, or
        // when the law's floor is below the warning and its answer above it: that answer is
        // then what the warning's query gives too (the same bound when the bound is above the
        // warning; the exact value when the bound is at or below the law's floor, where the
        // warning's query is exact as well), so the measure keeps its bits. The margin keeps
        // the comparison clear of rounding: a chain compares in its own scaled units.
        let floor = params.measure_floor();
        let (law_measure, gram) = self.robot.singularity_measure_above_with_gram(&kin.j, floor);
        let clear = self.warn > floor && law_measure > self.warn * (1.0 + 1e-9);
        let measure = if self.warn == floor || clear {
            law_measure
        } else {
            self.robot.singularity_measure_above(&kin.j, self.warn)
        };
        params.prepare_from_kinematics(
            &self.robot,
            gains,
            &q,
            &qd,
            &kin,
            law_measure,
            gram.as_ref(),
            &mut state.prepared,
        );
        let extra = (params.method == Method::Cct).then(|| kin.k_g * (q - params.q0));
        let mut qdd = state
            .prepared
            .finish(f, extra.as_ref())
            .map_err(|e| held_flag(&e))?;
        if self.leaves_safe_region(state, measure) || self.crosses_branch(&kin.j) {
            return Err(Status::HELD_SINGULAR);
        }
        self.limiter.clamp_acceleration(&mut qdd, &mut flags);
        state.prepared_gains = state.blend.revision();
        state.prepared_valid = true;
        state.kin = kin;
        state.measure = measure;
        state.joint = PhaseState::new(q, qd);
        state.qdd = qdd;
        state.x_cmd = kin.x;
        Ok(flags)
    }

    fn step_cic(
        &self,
        state: &mut ControllerState<N, M, R::Pose>,
        f: &Vector<M>,
        t0: f64,
        dt: f64,
    ) -> std::result::Result<Status, Status> {
        let gains = state.blend.current();
        let h = dt / self.substeps as f64;
        let mut y = state.task;
        for i in 0..self.substeps {
            y = R::Pose::cic_step(self.solver, gains, &self.x0, &y, f, t0 + i as f64 * h, h)
                .map_err(|e| held_flag(&e))?;
        }
        let x = R::Pose::cic_pose(&self.x0, &y);
        let q_ik = self
            .ik
            .inverse_kinematics(&x, &state.joint.pos)
            .map_err(|e| match e {
                IkError::Unreachable { .. } => Status::HELD_UNREACHABLE,
                IkError::NotConverged { .. } => Status::HELD_IK_NOT_CONVERGED,
                _ => Status::HELD_NUMERICAL,
            })?;
        let mut kin = state.kin;
        // J at the new pose (J̇ and K_g are not needed yet), then θ̇ = J⁺ v.
        self.robot.jacobian_into(&q_ik, &mut kin.j);
        let inv = self.invert_at(state, &kin.j)?;
        let qd_ik = inv.apply(&kin.j, &R::Pose::cic_rate(&y));
        let (q, qd, mut flags) = self.limiter.limit(&state.joint, &q_ik, &qd_ik, dt);
        self.robot.kinematic_state_into(&q, &qd, f, &mut kin);
        let inv = if flags.is_ok() {
            inv
        } else {
            self.invert_at(state, &kin.j)?
        };
        let task = if flags.is_ok() {
            y
        } else {
            // A saturated command leaves the model where the command is.
            R::Pose::cic_state(&self.x0, &kin.x, &(kin.j * qd))
        };
        let xdd = crate::law::cic_acceleration(
            gains,
            &R::Pose::cic_deviation(&self.x0, &task),
            &R::Pose::cic_rate(&task),
            f,
        );
        let mut qdd = inv.apply(&kin.j, &(xdd - kin.j_dot * qd));
        if !(qdd.iter().all(|v| v.is_finite()) && qd.iter().all(|v| v.is_finite())) {
            return Err(Status::HELD_NUMERICAL);
        }
        self.limiter.clamp_acceleration(&mut qdd, &mut flags);
        state.measure = self.robot.singularity_measure(&kin.j);
        state.kin = kin;
        state.task = task;
        state.joint = PhaseState::new(q, qd);
        state.qdd = qdd;
        state.x_cmd = kin.x;
        Ok(flags)
    }

    /// `true` when a step ending at singularity measure `measure` must be held: at or below
    /// the stop threshold and not above the current command's measure (NaN counts as both).
    /// A step that raises the measure is let through even below the threshold, which only a
    /// command braked to rest past it ([`Limits::max_acceleration`]) can be at.
    fn leaves_safe_region(&self, state: &ControllerState<N, M, R::Pose>, measure: f64) -> bool {
        !(measure > self.stop) && !(measure > state.measure)
    }

    /// `true` when the robot's branch indicator has left the equilibrium's sign: the step
    /// jumped across the singularity onto another branch (for the 2R arm, the other elbow).
    fn crosses_branch(&self, j: &Matrix<M, N>) -> bool {
        self.branch != 0.0
            && self
                .robot
                .branch_indicator(j)
                .is_some_and(|d| !(d * self.branch > 0.0))
    }

    /// The inverse that maps task rates to joint rates at a pose the step may reach (see
    /// `leaves_safe_region`), else the held flag.
    fn invert_at(
        &self,
        state: &ControllerState<N, M, R::Pose>,
        j: &Matrix<M, N>,
    ) -> std::result::Result<RateInverse<N, M>, Status> {
        let measure = self.robot.singularity_measure(j);
        if self.leaves_safe_region(state, measure) || !(measure > 0.0) || self.crosses_branch(j) {
            return Err(Status::HELD_SINGULAR);
        }
        RateInverse::new(j).ok_or(Status::HELD_SINGULAR)
    }
}

/// `J⁺` in the form that suits the task: `(JᵀJ)⁻¹Jᵀ` for a square `J` (`N = M`), the
/// minimum-norm `Jᵀ(JJᵀ)⁻¹` for a redundant arm (`N > M`); kept factored so the product with a
/// task vector costs two matrix–vector products.
#[derive(Clone, Copy)]
enum RateInverse<const N: usize, const M: usize> {
    Square(Matrix<N, N>),
    Redundant(Matrix<M, M>),
}

impl<const N: usize, const M: usize> RateInverse<N, M> {
    #[inline]
    fn new(j: &Matrix<M, N>) -> Option<Self> {
        if N == M {
            j.tr_mul(j).try_inverse().map(Self::Square)
        } else {
            (j * j.transpose()).try_inverse().map(Self::Redundant)
        }
    }
    /// `J⁺ v` for a task vector `v`.
    #[inline]
    fn apply(&self, j: &Matrix<M, N>, v: &Vector<M>) -> Vector<N> {
        match self {
            Self::Square(jtj_inv) => jtj_inv * j.tr_mul(v),
            Self::Redundant(jjt_inv) => j.tr_mul(&(jjt_inv * v)),
        }
    }
}

/// Integrates `sys` from `y` at `t0` over one cycle `dt` in `substeps` equal solver steps; a
/// failing step becomes the matching held flag. `first`, when given, is the first step's first
/// stage `f(t0, y)` (or the error its evaluation gives), computed by the caller.
fn integrate_cycle<S: OdeSystem>(
    solver: Solver,
    substeps: usize,
    sys: &S,
    mut y: S::State,
    t0: f64,
    dt: f64,
    first: Option<Result<S::State>>,
) -> std::result::Result<S::State, Status> {
    let h = dt / substeps as f64;
    let mut first = first;
    for i in 0..substeps {
        let t = t0 + i as f64 * h;
        y = match first.take() {
            Some(k1) => k1.and_then(|k1| solver.step_with_first_derivative(sys, t, &y, h, &k1)),
            None => solver.step(sys, t, &y, h),
        }
        .map_err(|e| held_flag(&e))?;
    }
    Ok(y)
}

/// One controller: a [`ControllerModel`] and the [`ControllerState`] it drives, for the
/// common case of one state per model. Every method forwards to the model with this state.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller<R: SerialChain<N, M>, const N: usize, const M: usize, K = NoInverseKinematics>
where
    R::Pose: CicTask<M>,
{
    model: ControllerModel<R, N, M, K>,
    state: ControllerState<N, M, R::Pose>,
}

impl<R, const N: usize, const M: usize> Controller<R, N, M>
where
    R: SerialChain<N, M>,
    R::Pose: CicTask<M>,
{
    /// Validates `config` and builds the controller, at rest at the equilibrium; joint modes
    /// only (see [`ControllerModel::new`]).
    ///
    /// # Errors
    /// As [`ControllerModel::with_inverse_kinematics`]; [`Mode::Cic`] is refused naming
    /// `mode`.
    pub fn new(config: ControllerConfig<R, N, M>) -> Result<Self> {
        Self::with_inverse_kinematics(config, NoInverseKinematics)
    }
}

impl<R, K, const N: usize, const M: usize> Controller<R, N, M, K>
where
    R: SerialChain<N, M>,
    R::Pose: CicTask<M>,
    K: InverseKinematics<N, M, R::Pose>,
{
    /// Validates `config` and builds the controller, at rest at the equilibrium, with `ik` as
    /// the inverse kinematics of [`Mode::Cic`] (see
    /// [`ControllerModel::with_inverse_kinematics`]).
    ///
    /// # Errors
    /// As [`ControllerModel::with_inverse_kinematics`].
    pub fn with_inverse_kinematics(config: ControllerConfig<R, N, M>, ik: K) -> Result<Self> {
        Ok(Self::from_model(ControllerModel::with_inverse_kinematics(
            config, ik,
        )?))
    }

    /// `model` with a fresh state at rest.
    #[must_use]
    pub fn from_model(model: ControllerModel<R, N, M, K>) -> Self {
        let state = model.initial_state();
        Self { model, state }
    }

    /// The validated model.
    #[must_use]
    pub fn model(&self) -> &ControllerModel<R, N, M, K> {
        &self.model
    }
    /// The per-cycle state.
    #[must_use]
    pub fn state(&self) -> &ControllerState<N, M, R::Pose> {
        &self.state
    }
    /// The model and the state, taken apart.
    #[must_use]
    pub fn into_parts(self) -> (ControllerModel<R, N, M, K>, ControllerState<N, M, R::Pose>) {
        (self.model, self.state)
    }

    /// The mode.
    #[must_use]
    pub fn mode(&self) -> Mode {
        self.model.mode()
    }
    /// The robot.
    #[must_use]
    pub fn robot(&self) -> &R {
        self.model.robot()
    }
    /// Equilibrium joint positions `θ₀` \[rad\].
    #[must_use]
    pub fn equilibrium(&self) -> &Vector<N> {
        self.model.equilibrium()
    }
    /// Equilibrium task pose `X₀ = X(θ₀)`, base frame \[m\].
    #[must_use]
    pub fn equilibrium_task(&self) -> &R::Pose {
        self.model.equilibrium_task()
    }
    /// Time integrated so far, the sum of the accepted cycle times \[s\].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.state.time()
    }
    /// The current command `(θ, θ̇)` [rad, rad/s] (the admittance model's joint state).
    #[must_use]
    pub fn command(&self) -> &PhaseState<N> {
        self.state.command()
    }
    /// CIC mode's task-space model state (see [`ControllerState::task_state`]).
    #[must_use]
    pub fn task_state(&self) -> &<R::Pose as CicTask<M>>::State {
        self.state.task_state()
    }
    /// The gains in effect this cycle (blended while a blend is running) [kg, N·s/m, N/m].
    #[must_use]
    pub fn gains(&self) -> &CartesianImpedance<M> {
        self.state.blend().current().impedance()
    }
    /// The target gains of the last [`Controller::set_gains`] (or of the configuration).
    #[must_use]
    pub fn target_gains(&self) -> &CartesianGains<M> {
        self.state.blend().target()
    }
    /// `true` while gains are being blended toward the target.
    #[must_use]
    pub fn is_blending(&self) -> bool {
        self.state.blend().is_blending()
    }
    /// The force processing and its state.
    #[must_use]
    pub fn sensor(&self) -> &ForcePipeline<M> {
        self.state.sensor()
    }
    /// The output to send before the first cycle: the current command, at rest.
    #[must_use]
    pub fn rest_output(&self) -> Output<N, M, R::Pose> {
        self.model.rest_output(&self.state)
    }
    /// Tares the force sensor on its last finite raw reading (see [`ForcePipeline::tare`]);
    /// returns the new bias (sensor frame \[N\]) or `None` if no reading has been seen yet.
    pub fn tare(&mut self) -> Option<Vector<M>> {
        self.state.tare()
    }
    /// Puts the controller back at rest (see [`ControllerModel::reset`]).
    pub fn reset(&mut self) {
        self.model.reset(&mut self.state);
    }
    /// Puts the controller at rest at the measured joint positions `q` (see
    /// [`ControllerModel::reset_at`]).
    pub fn reset_at(&mut self, q: &Vector<N>) {
        self.model.reset_at(&mut self.state, q);
    }
    /// Changes the Cartesian gains while running (see [`ControllerModel::set_gains`]).
    pub fn set_gains(&mut self, gains: CartesianGains<M>) {
        self.model.set_gains(&mut self.state, gains);
    }
    /// One control cycle (see [`ControllerModel::update`]).
    pub fn update(&mut self, input: &Input<N, M>, output: &mut Output<N, M, R::Pose>) -> Status {
        self.model.update(&mut self.state, input, output)
    }
}
