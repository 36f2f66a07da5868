//! The admittance controller: configuration, per-cycle input and output, and the loop itself.

// `!(x > t)` is deliberate throughout: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::ik::{IkError, InverseKinematics};
use super::sensor::{ForcePipeline, Rejection, SensorConfig};
use super::status::Status;
use crate::force::ConstantForce;
use crate::integrate::{OdeSystem, PhaseState, Solver};
use crate::law::{CicLaw, JointLaw, DEFAULT_SINGULARITY_THRESHOLD};
use crate::mapping::Method;
use crate::robot::{KinematicState, SerialChain};
use crate::{CartesianGains, CartesianImpedance, Error, Matrix, Result, Vector};

/// Default warning threshold of the singularity measure (dimensionless; for the 2R arm
/// `|sin θ₂|`): below it every cycle reports [`Status::SINGULARITY_WARNING`].
pub const DEFAULT_SINGULARITY_WARNING: f64 = 0.1;
/// Default time constant of the gain blend after [`Controller::set_gains`] [s].
pub const DEFAULT_GAIN_TIME_CONSTANT: f64 = 0.1;
/// Default largest accepted cycle time [s]; longer cycles are held (the explicit solvers are
/// not meant to take arbitrarily long steps).
pub const DEFAULT_MAX_DT: f64 = 0.05;
/// A gain blend ends (the gains snap to the target) once `max |G − G_target|` is below this
/// fraction of `max(1, max |G_target|)`.
pub const BLEND_SNAP_TOL: f64 = 1e-10;
/// Largest difference [rad] accepted between the equilibrium and the inverse kinematics of
/// its own task position when a CIC-mode controller is built.
pub const IK_CHECK_TOL: f64 = 1e-9;

/// What the controller integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Mode {
    /// The joint-space law of a mapping method (SMM, CCT or LDMM, spec §3), integrated in
    /// joint space: force → `τ = Jᵀ F` → joint impedance → `θ` (the paper's fig. 3 loop).
    Joint(Method),
    /// Cartesian impedance integrated in task space (spec §2), followed by exact inverse
    /// kinematics on the equilibrium's solution branch.
    Cic,
}

/// Joint command limits; each is off when `None`.
///
/// Both also shape a held cycle (see [`Controller::update`]): with `max_acceleration` set, a
/// hold brings a moving command to rest at that deceleration instead of within one cycle;
/// without it, a hold stops the command at once, whatever its speed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits<const N: usize> {
    /// Per joint `|θ̇_cmd| ≤ max_velocity` [rad/s], each `> 0`.
    pub max_velocity: Option<Vector<N>>,
    /// Per joint `|θ̇_cmd(k) − θ̇_cmd(k−1)| / dt ≤ max_acceleration` and
    /// `|θ̈_cmd| ≤ max_acceleration` [rad/s²], each `> 0`, on good and on held cycles alike.
    pub max_acceleration: Option<Vector<N>>,
}

/// Everything [`Controller::new`] needs; build with [`ControllerConfig::new`] and adjust the
/// public fields.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig<R, const N: usize, const M: usize> {
    /// The robot (kinematics only).
    pub robot: R,
    /// What to integrate.
    pub mode: Mode,
    /// Desired Cartesian impedance `(M_x, D_x, K_x)` [kg, N·s/m, N/m], task coordinates of the
    /// base frame.
    pub gains: CartesianGains<M>,
    /// Equilibrium joint positions `θ₀` [rad]; the command starts here, at rest, and the
    /// equilibrium task position is `X₀ = X(θ₀)`.
    pub equilibrium: Vector<N>,
    /// Fixed-step solver for one cycle (default [`Solver::Ode3`], the paper's).
    pub solver: Solver,
    /// Solver steps per cycle, `≥ 1` (default 1): each takes `dt / substeps`, with the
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
    /// Time constant `τ` of the first-order gain blend after [`Controller::set_gains`] [s],
    /// `≥ 0` (0 switches at once; default [`DEFAULT_GAIN_TIME_CONSTANT`]).
    pub gain_time_constant: f64,
    /// Largest accepted cycle time [s], `> 0` (default [`DEFAULT_MAX_DT`]).
    pub max_dt: f64,
}

impl<R, const N: usize, const M: usize> ControllerConfig<R, N, M> {
    /// A configuration with the given robot, mode, gains and equilibrium `θ₀` [rad] and the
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
        }
    }
}

/// One cycle's measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input<const N: usize, const M: usize> {
    /// Measured wrench at the end-effector, raw, in the sensor frame, M-vector [N]. It is
    /// processed by the [`SensorConfig`] pipeline and held constant over the cycle.
    pub wrench: Vector<M>,
    /// Measured joint positions [rad], if available. Used only for monitoring: checked for
    /// finiteness (a non-finite value holds the command) and compared with the previous
    /// command ([`Output::tracking_error`]). The admittance model itself is driven by its own
    /// state, as in the paper's loop, not by the measurement.
    pub q_measured: Option<Vector<N>>,
    /// Time since the previous cycle [s], finite and in `(0, max_dt]`.
    pub dt: f64,
}

impl<const N: usize, const M: usize> Input<N, M> {
    /// An input with a wrench (sensor frame [N]) and a cycle time [s], without measured joints.
    #[must_use]
    pub fn new(wrench: Vector<M>, dt: f64) -> Self {
        Self {
            wrench,
            q_measured: None,
            dt,
        }
    }
}

/// One cycle's commands for the robot's joint position controller, and what happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output<const N: usize, const M: usize> {
    /// Joint position command `θ = θ₀ + θₑ` [rad] (absolute).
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
    /// Processed force that drove this cycle, base frame [N]; zero when the wrench was rejected.
    pub force: Vector<M>,
    /// Task position of the command `X(q_cmd)`, base frame [m].
    pub x_cmd: Vector<M>,
    /// Singularity measure at `q_cmd` (dimensionless; for the 2R arm `|sin θ₂|`).
    pub singularity_measure: f64,
    /// Previous cycle's `q_cmd` minus this cycle's `q_measured` [rad]: how far the robot lags
    /// the command. `None` when no (finite) measurement was given.
    pub tracking_error: Option<Vector<N>>,
}

impl<const N: usize, const M: usize> Default for Output<N, M> {
    fn default() -> Self {
        Self {
            q_cmd: Vector::zeros(),
            qd_cmd: Vector::zeros(),
            qdd_cmd: Vector::zeros(),
            status: Status::OK,
            force: Vector::zeros(),
            x_cmd: Vector::zeros(),
            singularity_measure: 0.0,
            tracking_error: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Law<R: SerialChain<N, M>, const N: usize, const M: usize> {
    Joint(JointLaw<R, N, M>),
    Cic(CicLaw<M>),
}

/// The real-time admittance controller (see the [module docs](super) for the loop).
///
/// Built once by [`Controller::new`]; then [`Controller::update`] every cycle. `update`,
/// [`Controller::set_gains`] and [`Controller::tare`] allocate nothing, take no lock and do not
/// panic (as long as the robot's kinematics and `R::clone` do not).
#[derive(Debug, Clone, PartialEq)]
pub struct Controller<R: SerialChain<N, M>, const N: usize, const M: usize> {
    robot: R,
    mode: Mode,
    law: Law<R, N, M>,
    target: CartesianGains<M>,
    /// `true` while the law's gains are still on their way to `target`.
    blending: bool,
    solver: Solver,
    substeps: usize,
    limits: Limits<N>,
    stop: f64,
    warn: f64,
    gain_tau: f64,
    max_dt: f64,
    /// The last accepted cycle time [s]; a held cycle with an invalid `dt` decelerates over it.
    /// Starts at `max_dt`, which is never used: the command only moves after a good cycle.
    last_dt: f64,
    sensor: ForcePipeline<M>,
    q0: Vector<N>,
    x0: Vector<M>,
    joint: PhaseState<N>,
    qdd: Vector<N>,
    task: PhaseState<M>,
    x_cmd: Vector<M>,
    measure: f64,
    /// Sign of `det J` at the equilibrium for a square 2×2 Jacobian (the elbow branch), else 0
    /// (not checked). A step whose `det J` has another sign has crossed the singularity.
    branch: f64,
    time: f64,
    kin: KinematicState<N, M>,
    beta_cache: (f64, f64),
}

fn invalid(field: &'static str, reason: String) -> Error {
    Error::InvalidParameter { field, reason }
}

fn check_positive_vector<const N: usize>(field: &'static str, v: &Option<Vector<N>>) -> Result<()> {
    if let Some(v) = v {
        if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !(x.is_finite() && **x > 0.0)) {
            return Err(invalid(
                field,
                format!(
                    "joint {} has limit {x}; every limit must be finite and > 0",
                    i + 1
                ),
            ));
        }
    }
    Ok(())
}

/// The flag a failed integration or evaluation maps to.
fn held_flag(e: &Error) -> Status {
    match e {
        Error::Singular { .. } => Status::HELD_SINGULAR,
        _ => Status::HELD_NUMERICAL,
    }
}

impl<R, const N: usize, const M: usize> Controller<R, N, M>
where
    R: SerialChain<N, M, Pose = Vector<M>> + InverseKinematics<N, M> + Clone,
{
    /// Validates `config` and builds the controller, at rest at the equilibrium.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field: `robot` (needs `N = M`), `equilibrium`,
    /// `substeps`, `singularity_threshold`, `singularity_warning`, `gain_time_constant`,
    /// `max_dt`, `limits.max_velocity`, `limits.max_acceleration`, `sensor.*`, or `mode` (CIC
    /// on a robot without inverse kinematics, or whose inverse kinematics does not reproduce
    /// the equilibrium); [`Error::Singular`] when the equilibrium is at or below the stop
    /// threshold.
    pub fn new(config: ControllerConfig<R, N, M>) -> Result<Self> {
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
        } = config;
        if N != M {
            return Err(invalid(
                "robot",
                format!("the controller needs as many joints as task coordinates (got {N} joints, {M} coordinates)"),
            ));
        }
        if q0.iter().any(|v| !v.is_finite()) {
            return Err(invalid(
                "equilibrium",
                "joint positions must be finite [rad]".into(),
            ));
        }
        if substeps == 0 {
            return Err(invalid("substeps", "must be at least 1".into()));
        }
        if !(stop.is_finite() && stop >= 0.0) {
            return Err(invalid(
                "singularity_threshold",
                format!("{stop} is not a finite number >= 0"),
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
        check_positive_vector("limits.max_velocity", &limits.max_velocity)?;
        check_positive_vector("limits.max_acceleration", &limits.max_acceleration)?;
        let sensor = ForcePipeline::new(sensor)?;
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
        let law = match mode {
            // The law itself refuses only the exact singularity; the controller applies the
            // stop threshold to each step (see `leaves_safe_region`), so that a command at
            // rest beyond it may still move back out.
            Mode::Joint(method) => {
                Law::Joint(JointLaw::with_threshold(method, robot.clone(), gains, q0, 0.0)?)
            }
            Mode::Cic => {
                let q = robot.inverse_kinematics(&x0, &q0).map_err(|e| match e {
                    IkError::Unsupported => invalid(
                        "mode",
                        "CIC mode needs inverse kinematics, and this robot has none; use a joint mode".into(),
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
                Law::Cic(CicLaw::new(gains))
            }
        };
        Ok(Self {
            robot,
            mode,
            law,
            target: gains,
            blending: false,
            solver,
            substeps,
            limits,
            stop,
            warn,
            gain_tau,
            max_dt,
            last_dt: max_dt,
            sensor,
            q0,
            x0,
            joint: PhaseState::new(q0, Vector::zeros()),
            qdd: Vector::zeros(),
            task: PhaseState::new(Vector::zeros(), Vector::zeros()),
            x_cmd: x0,
            measure,
            branch: det_2x2(&kin.j).map_or(0.0, f64::signum),
            time: 0.0,
            kin,
            beta_cache: (f64::NAN, 0.0),
        })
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
    /// Equilibrium joint positions `θ₀` [rad].
    #[must_use]
    pub fn equilibrium(&self) -> &Vector<N> {
        &self.q0
    }
    /// Equilibrium task position `X₀ = X(θ₀)`, base frame [m].
    #[must_use]
    pub fn equilibrium_task(&self) -> &Vector<M> {
        &self.x0
    }
    /// Time integrated so far, the sum of the accepted cycle times [s].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The current command `(θ, θ̇)` [rad, rad/s] (the admittance model's joint state).
    #[must_use]
    pub fn command(&self) -> &PhaseState<N> {
        &self.joint
    }
    /// CIC mode's task-space model state `(Xₑ, Ẋₑ)` [m, m/s], deviations from `X₀`; in joint
    /// modes it stays zero.
    #[must_use]
    pub fn task_state(&self) -> &PhaseState<M> {
        &self.task
    }
    /// The gains in effect this cycle (blended while a blend is running) [kg, N·s/m, N/m].
    #[must_use]
    pub fn gains(&self) -> &CartesianImpedance<M> {
        self.law_gains().impedance()
    }
    /// The target gains of the last [`Controller::set_gains`] (or of the configuration).
    #[must_use]
    pub fn target_gains(&self) -> &CartesianGains<M> {
        &self.target
    }
    /// `true` while gains are being blended toward the target.
    #[must_use]
    pub fn is_blending(&self) -> bool {
        self.blending
    }
    /// The force processing and its state.
    #[must_use]
    pub fn sensor(&self) -> &ForcePipeline<M> {
        &self.sensor
    }

    /// The output to send before the first cycle: the current command, at rest.
    #[must_use]
    pub fn rest_output(&self) -> Output<N, M> {
        Output {
            q_cmd: self.joint.pos,
            x_cmd: self.x_cmd,
            singularity_measure: self.measure,
            ..Output::default()
        }
    }

    /// Tares the force sensor on its last finite raw reading (see [`ForcePipeline::tare`]);
    /// returns the new bias (sensor frame [N]) or `None` if no reading has been seen yet.
    pub fn tare(&mut self) -> Option<Vector<M>> {
        self.sensor.tare()
    }

    /// Puts the controller back at rest at the equilibrium, with the target gains in effect,
    /// the filter at zero force and the clock at zero; the bias is kept.
    pub fn reset(&mut self) {
        self.joint = PhaseState::new(self.q0, Vector::zeros());
        self.qdd = Vector::zeros();
        self.task = PhaseState::new(Vector::zeros(), Vector::zeros());
        self.x_cmd = self.x0;
        self.robot.jacobian_into(&self.q0, &mut self.kin.j);
        self.measure = self.robot.singularity_measure(&self.kin.j);
        self.blending = false;
        self.set_law_gains(self.target);
        self.time = 0.0;
        self.sensor.reset();
    }

    /// Changes the Cartesian gains while running. The gains in effect move toward `gains`
    /// with the first-order filter `G ← G + (1 − exp(−dt/τ)) (G_target − G)` per cycle
    /// (`τ` = `gain_time_constant`; the exact discretisation of `τ Ġ = G_target − G`), applied
    /// to `M_x`, `D_x` and `K_x`, so the command does not jump. Every intermediate gain is a
    /// convex combination of two valid gains, hence valid. With `τ = 0` the switch is immediate.
    /// `gains` are validated by their type, so this cannot fail; it allocates nothing.
    pub fn set_gains(&mut self, gains: CartesianGains<M>) {
        self.target = gains;
        if self.gain_tau > 0.0 {
            self.blending = true;
        } else {
            self.set_law_gains(gains);
            self.blending = false;
        }
    }

    /// The gains the law uses this cycle.
    fn law_gains(&self) -> &CartesianGains<M> {
        match &self.law {
            Law::Joint(law) => law.gains(),
            Law::Cic(law) => law.gains(),
        }
    }

    fn set_law_gains(&mut self, gains: CartesianGains<M>) {
        match &mut self.law {
            Law::Joint(law) => law.set_gains(gains),
            Law::Cic(law) => law.set_gains(gains),
        }
    }

    /// One control cycle: processes `input.wrench`, integrates the admittance model over
    /// `input.dt` with that force held, applies the limits and writes the commands into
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
    ///   one when it is the `dt` that is invalid (then [`Controller::time`] does not advance).
    ///   The velocity only shrinks, so `max_velocity` stays respected. Once at rest, the
    ///   command stays still.
    ///
    /// The model is put where the command is, with the command's velocity, so the next cycle
    /// with good data continues from there: from rest at the held command, or from the
    /// decelerating state, without a jump.
    ///
    /// The singularity takes precedence over the acceleration limit: where a braking cycle
    /// would end at or below the stop threshold, or with `det J` of the other sign (a jump
    /// across the singularity onto the other elbow branch), the command stops at once at its
    /// current pose and the cycle reports [`Status::HELD_SINGULAR`]. A command therefore never
    /// enters the stop band nor crosses the singularity; set the warning threshold high enough
    /// that the approach is reported in time to slow down. Steps that move away from the
    /// singularity (a released push) are taken, so the command recovers.
    pub fn update(&mut self, input: &Input<N, M>, output: &mut Output<N, M>) -> Status {
        let mut status = Status::OK;
        output.tracking_error = None;
        if let Some(qm) = &input.q_measured {
            if qm.iter().all(|v| v.is_finite()) {
                output.tracking_error = Some(self.joint.pos - qm);
            } else {
                status |= Status::HELD_Q_MEASURED_NON_FINITE;
            }
        }
        let dt = input.dt;
        if !(dt.is_finite() && dt > 0.0 && dt <= self.max_dt) {
            return self.hold(status | Status::HELD_DT_INVALID, None, output);
        }
        self.last_dt = dt;
        self.advance_blend(dt);
        if self.blending {
            status |= Status::BLENDING_GAINS;
        }
        let force = match self.sensor.process(&input.wrench, dt) {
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
        let t = self.time;
        self.time += dt;
        let f = match force {
            Some(f) if !status.is_held() => f,
            _ => return self.hold(status, force, output),
        };
        let step = match self.mode {
            Mode::Joint(_) => self.step_joint(&f, t, dt),
            Mode::Cic => self.step_cic(&f, t, dt),
        };
        match step {
            Ok(flags) => {
                status |= flags;
                if self.measure < self.warn {
                    status |= Status::SINGULARITY_WARNING;
                }
                output.q_cmd = self.joint.pos;
                output.qd_cmd = self.joint.vel;
                output.qdd_cmd = self.qdd;
                output.status = status;
                output.force = f;
                output.x_cmd = self.x_cmd;
                output.singularity_measure = self.measure;
                status
            }
            Err(flag) => self.hold(status | flag, Some(f), output),
        }
    }

    /// A held cycle (see [`Controller::update`]): stops the command at once, or, with an
    /// acceleration limit, decelerates it toward rest over the last accepted cycle time.
    fn hold(&mut self, mut status: Status, force: Option<Vector<M>>, output: &mut Output<N, M>) -> Status {
        let moving = self.joint.vel.iter().any(|v| *v != 0.0);
        match self.limits.max_acceleration {
            Some(amax) if moving => status |= self.decelerate(&amax, &force.unwrap_or_else(Vector::zeros)),
            _ => {
                self.joint.vel = Vector::zeros();
                self.qdd = Vector::zeros();
                self.task.vel = Vector::zeros();
            }
        }
        if self.measure < self.warn {
            status |= Status::SINGULARITY_WARNING;
        }
        output.q_cmd = self.joint.pos;
        output.qd_cmd = self.joint.vel;
        output.qdd_cmd = self.qdd;
        output.status = status;
        output.force = force.unwrap_or_else(Vector::zeros);
        output.x_cmd = self.x_cmd;
        output.singularity_measure = self.measure;
        status
    }

    /// One held cycle of braking at `amax` [rad/s²] over `last_dt`, with the model following
    /// the command; returns [`Status::ACCELERATION_LIMITED`] while some joint still moves.
    /// `f` is the cycle's processed force (base frame [N], zero if rejected), used only for
    /// the kinematic state's `K_g`.
    fn decelerate(&mut self, amax: &Vector<N>, f: &Vector<M>) -> Status {
        let h = self.last_dt;
        let v = self.joint.vel;
        let mut v_new = v;
        for i in 0..N {
            let dv = amax[i] * h;
            v_new[i] = if v[i].abs() > dv {
                v[i] - dv.copysign(v[i])
            } else {
                0.0
            };
        }
        let q_new = self.joint.pos + (v + v_new) * (0.5 * h);
        if !q_new.iter().all(|x| x.is_finite()) {
            // Cannot happen with a finite state; stop at once rather than send a NaN.
            self.joint.vel = Vector::zeros();
            self.qdd = Vector::zeros();
            self.task.vel = Vector::zeros();
            return Status::OK;
        }
        let mut kin = self.kin;
        self.robot.kinematic_state_into(&q_new, &v_new, f, &mut kin);
        let measure = self.robot.singularity_measure(&kin.j);
        if !(measure > self.stop) || self.crosses_branch(&kin.j) {
            // Braking would reach the stop threshold (or jump past the singularity): the
            // singularity takes precedence over the acceleration limit, so stop here at once.
            self.joint.vel = Vector::zeros();
            self.qdd = -v / h;
            self.task.vel = Vector::zeros();
            return Status::HELD_SINGULAR;
        }
        self.qdd = (v_new - v) / h;
        self.joint = PhaseState::new(q_new, v_new);
        self.kin = kin;
        self.measure = measure;
        self.x_cmd = self.kin.x;
        if self.mode == Mode::Cic {
            self.task = PhaseState::new(self.robot.task_error(&self.kin.x, &self.x0), self.kin.j * v_new);
        }
        if v_new.iter().any(|x| *x != 0.0) {
            Status::ACCELERATION_LIMITED
        } else {
            Status::OK
        }
    }

    fn advance_blend(&mut self, dt: f64) {
        if !self.blending {
            return;
        }
        if self.beta_cache.0 != dt {
            self.beta_cache = (dt, -(-dt / self.gain_tau).exp_m1());
        }
        let mut g = *self.law_gains();
        g.blend_toward(&self.target, self.beta_cache.1);
        let (a, t) = (g.impedance(), self.target.impedance());
        let scale = 1f64
            .max(t.mass.amax())
            .max(t.damping.amax())
            .max(t.stiffness.amax());
        let diff = (t.mass - a.mass)
            .amax()
            .max((t.damping - a.damping).amax())
            .max((t.stiffness - a.stiffness).amax());
        if diff <= BLEND_SNAP_TOL * scale {
            g = self.target;
            self.blending = false;
        }
        self.set_law_gains(g);
    }

    fn limit(
        &self,
        prev: &PhaseState<N>,
        q_new: &Vector<N>,
        v_new: &Vector<N>,
        dt: f64,
    ) -> (Vector<N>, Vector<N>, Status) {
        let mut flags = Status::OK;
        let (mut q, mut v) = (*q_new, *v_new);
        let mut touched = [false; N];
        if let Some(amax) = &self.limits.max_acceleration {
            for i in 0..N {
                let lim = amax[i] * dt;
                let dv = v[i] - prev.vel[i];
                if dv.abs() > lim {
                    v[i] = prev.vel[i] + lim.copysign(dv);
                    touched[i] = true;
                    flags |= Status::ACCELERATION_LIMITED;
                }
            }
        }
        if let Some(vmax) = &self.limits.max_velocity {
            for i in 0..N {
                if v[i].abs() > vmax[i] {
                    v[i] = vmax[i].copysign(v[i]);
                    touched[i] = true;
                    flags |= Status::VELOCITY_LIMITED;
                }
            }
        }
        for i in 0..N {
            if touched[i] {
                q[i] = prev.pos[i] + 0.5 * (prev.vel[i] + v[i]) * dt;
            }
        }
        (q, v, flags)
    }

    fn clamp_acceleration(&self, qdd: &mut Vector<N>, flags: &mut Status) {
        if let Some(amax) = &self.limits.max_acceleration {
            for i in 0..N {
                if qdd[i].abs() > amax[i] {
                    qdd[i] = amax[i].copysign(qdd[i]);
                    *flags |= Status::ACCELERATION_LIMITED;
                }
            }
        }
    }

    fn step_joint(&mut self, f: &Vector<M>, t0: f64, dt: f64) -> std::result::Result<Status, Status> {
        let Law::Joint(law) = &self.law else {
            return Err(Status::HELD_NUMERICAL);
        };
        let y = integrate_cycle(
            self.solver,
            self.substeps,
            &law.driven_by(&ConstantForce(*f)),
            self.joint,
            t0,
            dt,
        )?;
        let (q, qd, mut flags) = self.limit(&self.joint, &y.pos, &y.vel, dt);
        let mut kin = self.kin;
        let mut qdd = law.evaluate(&q, &qd, f, &mut kin).map_err(|e| held_flag(&e))?;
        let measure = self.robot.singularity_measure(&kin.j);
        if self.leaves_safe_region(measure) || self.crosses_branch(&kin.j) {
            return Err(Status::HELD_SINGULAR);
        }
        self.clamp_acceleration(&mut qdd, &mut flags);
        self.kin = kin;
        self.measure = measure;
        self.joint = PhaseState::new(q, qd);
        self.qdd = qdd;
        self.x_cmd = kin.x;
        Ok(flags)
    }

    fn step_cic(&mut self, f: &Vector<M>, t0: f64, dt: f64) -> std::result::Result<Status, Status> {
        let Law::Cic(law) = &self.law else {
            return Err(Status::HELD_NUMERICAL);
        };
        let y = integrate_cycle(
            self.solver,
            self.substeps,
            &law.driven_by(&ConstantForce(*f)),
            self.task,
            t0,
            dt,
        )?;
        let x = self.robot.task_compose(&self.x0, &y.pos);
        let q_ik = self
            .robot
            .inverse_kinematics(&x, &self.joint.pos)
            .map_err(|e| match e {
                IkError::Unreachable { .. } => Status::HELD_UNREACHABLE,
                _ => Status::HELD_NUMERICAL,
            })?;
        let mut kin = self.kin;
        // J at the new pose (J̇ and K_g are not needed yet), then θ̇ = J⁻¹ Ẋ.
        self.robot.jacobian_into(&q_ik, &mut kin.j);
        let jtj_inv = self.invert_at(&kin.j)?;
        let qd_ik = jtj_inv * kin.j.tr_mul(&y.vel);
        let (q, qd, mut flags) = self.limit(&self.joint, &q_ik, &qd_ik, dt);
        self.robot.kinematic_state_into(&q, &qd, f, &mut kin);
        let jtj_inv = if flags.is_ok() {
            jtj_inv
        } else {
            self.invert_at(&kin.j)?
        };
        let task = if flags.is_ok() {
            y
        } else {
            // A saturated command leaves the model where the command is.
            PhaseState::new(self.robot.task_error(&kin.x, &self.x0), kin.j * qd)
        };
        let xdd = law.acceleration(&task.pos, &task.vel, f);
        let mut qdd = jtj_inv * kin.j.tr_mul(&(xdd - kin.j_dot * qd));
        if !(qdd.iter().all(|v| v.is_finite()) && qd.iter().all(|v| v.is_finite())) {
            return Err(Status::HELD_NUMERICAL);
        }
        self.clamp_acceleration(&mut qdd, &mut flags);
        self.measure = self.robot.singularity_measure(&kin.j);
        self.kin = kin;
        self.task = task;
        self.joint = PhaseState::new(q, qd);
        self.qdd = qdd;
        self.x_cmd = kin.x;
        Ok(flags)
    }

    /// `true` when a step ending at singularity measure `measure` must be held: at or below
    /// the stop threshold and not above the current command's measure (NaN counts as both).
    /// A step that raises the measure is let through even below the threshold, which only a
    /// command braked to rest past it ([`Limits::max_acceleration`]) can be at.
    fn leaves_safe_region(&self, measure: f64) -> bool {
        !(measure > self.stop) && !(measure > self.measure)
    }

    /// `true` when `det J` has left the equilibrium's sign: the step jumped across the
    /// singularity onto the other elbow branch (checked for square 2×2 Jacobians).
    fn crosses_branch(&self, j: &Matrix<M, N>) -> bool {
        self.branch != 0.0 && det_2x2(j).is_some_and(|d| !(d * self.branch > 0.0))
    }

    /// `(JᵀJ)⁻¹` at a pose the step may reach (see `leaves_safe_region`), else the held flag.
    fn invert_at(&self, j: &Matrix<M, N>) -> std::result::Result<Matrix<N, N>, Status> {
        let measure = self.robot.singularity_measure(j);
        if self.leaves_safe_region(measure) || !(measure > 0.0) || self.crosses_branch(j) {
            return Err(Status::HELD_SINGULAR);
        }
        j.tr_mul(j).try_inverse().ok_or(Status::HELD_SINGULAR)
    }
}

/// Integrates `sys` from `y` at `t0` over one cycle `dt` in `substeps` equal solver steps; a
/// failing step becomes the matching held flag.
fn integrate_cycle<S: OdeSystem>(
    solver: Solver,
    substeps: usize,
    sys: &S,
    mut y: S::State,
    t0: f64,
    dt: f64,
) -> std::result::Result<S::State, Status> {
    let h = dt / substeps as f64;
    for i in 0..substeps {
        y = solver
            .step(sys, t0 + i as f64 * h, &y, h)
            .map_err(|e| held_flag(&e))?;
    }
    Ok(y)
}

/// `det J` of a square 2×2 Jacobian, `None` for other shapes.
fn det_2x2<const M: usize, const N: usize>(j: &Matrix<M, N>) -> Option<f64> {
    (M == 2 && N == 2).then(|| j[(0, 0)] * j[(1, 1)] - j[(0, 1)] * j[(1, 0)])
}
