//! The simulated robot: plant state plus joint position controller, advanced one control
//! period at a time.

use super::dynamics::{forward_dynamics, saturate_torque, PlantParams};
use super::position_control::{JointCommand, PositionController, PositionControllerConfig};
use crate::integrate::{OdeSystem, PhaseState, Solver};
use crate::{Error, Result, Vector};

/// The plant's equations of motion with the applied joint torque held constant (zero-order
/// hold) — an [`OdeSystem`] in the state `(θ [rad], θ̇ [rad/s])`:
/// `d/dt (θ, θ̇) = (θ̇, M⁻¹(τ − C θ̇ − τ_f(θ̇)))`.
#[derive(Debug, Clone, Copy)]
pub struct HeldTorque<'a> {
    /// The plant model.
    pub params: &'a PlantParams,
    /// The applied joint torque, already saturated [N·m].
    pub torque: Vector<2>,
}

impl OdeSystem for HeldTorque<'_> {
    type State = PhaseState<2>;

    #[inline]
    fn derivative(&self, _t: f64, y: &PhaseState<2>) -> Result<PhaseState<2>> {
        Ok(PhaseState::new(
            y.vel,
            forward_dynamics(self.params, &y.pos, &y.vel, &self.torque),
        ))
    }
}

/// An external joint torque on the plant besides the motors, evaluated at every solver stage
/// from the stage's time and state — e.g. a hand or an environment pushing on the
/// end-effector, mapped to the joints as `J(θ)ᵀ F`.
///
/// The torque `τ_ext` [N·m], in joint space (joint `i`'s component is about joint axis `i`,
/// counter-clockwise about z positive, the same sign as the motor torque), is **added** to the
/// saturated motor torque:
///
/// ```text
/// M(θ) θ̈ + C(θ, θ̇) θ̇ + τ_f(θ̇) = sat(τ_motor) + τ_ext(t, θ, θ̇)
/// ```
///
/// It is not saturated (it does not pass through the motors). Any
/// `Fn(f64, &Vector<2>, &Vector<2>) -> Vector<2>` closure is a load. Implementations are
/// called `stages × k` times per control period and should not allocate.
pub trait ExternalLoad {
    /// External joint torque `τ_ext` [N·m] at time `t` \[s\] on the plant in state `q` = `θ`
    /// \[rad\], `qd` = `θ̇` [rad/s]. A non-finite value makes the plant state non-finite and
    /// the step fail.
    fn joint_torque(&self, t: f64, q: &Vector<2>, qd: &Vector<2>) -> Vector<2>;
}

impl<F> ExternalLoad for F
where
    F: Fn(f64, &Vector<2>, &Vector<2>) -> Vector<2>,
{
    #[inline]
    fn joint_torque(&self, t: f64, q: &Vector<2>, qd: &Vector<2>) -> Vector<2> {
        self(t, q, qd)
    }
}

/// No external load: [`RobotSim::step`] is [`RobotSim::step_with_load`] with this.
///
/// It returns `−0` on both joints, the exact additive identity of IEEE arithmetic
/// (`x + (−0) = x` for every `x`, `−0` included), so the loaded equations reproduce the
/// held-torque plant ([`HeldTorque`]) bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoExternalLoad;

impl ExternalLoad for NoExternalLoad {
    #[inline]
    fn joint_torque(&self, _t: f64, _q: &Vector<2>, _qd: &Vector<2>) -> Vector<2> {
        Vector::<2>::repeat(-0.0)
    }
}

/// The plant's equations of motion with a held motor torque plus an external load evaluated
/// at the stage's time and state: `d/dt (θ, θ̇) = (θ̇, M⁻¹(τ + τ_ext(t, θ, θ̇) − C θ̇ − τ_f))`.
struct LoadedPlant<'a, L: ?Sized> {
    params: &'a PlantParams,
    torque: Vector<2>,
    load: &'a L,
}

impl<L: ExternalLoad + ?Sized> OdeSystem for LoadedPlant<'_, L> {
    type State = PhaseState<2>;

    #[inline]
    fn derivative(&self, t: f64, y: &PhaseState<2>) -> Result<PhaseState<2>> {
        let tau = self.torque + self.load.joint_torque(t, &y.pos, &y.vel);
        Ok(PhaseState::new(
            y.vel,
            forward_dynamics(self.params, &y.pos, &y.vel, &tau),
        ))
    }
}

/// Time steps of the simulated robot.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SimTiming {
    /// Integration step of the plant \[s\]; finite and `> 0`.
    pub plant_step: f64,
    /// Period of the position controller (and of the commands) \[s\]; an integer multiple of
    /// `plant_step` to a relative tolerance of 1e-9.
    pub control_period: f64,
    /// Solver that integrates the plant.
    pub solver: Solver,
}

impl Default for SimTiming {
    /// 10 kHz plant integrated with `ode4`, 1 kHz control.
    fn default() -> Self {
        Self {
            plant_step: 1e-4,
            control_period: 1e-3,
            solver: Solver::Ode4,
        }
    }
}

/// Relative tolerance of the "control period is a multiple of the plant step" check.
pub const PERIOD_RATIO_TOL: f64 = 1e-9;

impl SimTiming {
    /// The number of plant steps per control period, `k = control_period / plant_step`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `plant_step` or `control_period` when a value is
    /// not finite and `> 0`, or naming `control_period` when it is not `k · plant_step` for an
    /// integer `k ≥ 1` within `PERIOD_RATIO_TOL · control_period`.
    pub fn steps_per_period(&self) -> Result<usize> {
        let (h, tc) = (self.plant_step, self.control_period);
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::InvalidParameter {
                field: "plant_step".into(),
                reason: format!("{h}; must be finite and > 0 [s]"),
            });
        }
        if !(tc.is_finite() && tc > 0.0) {
            return Err(Error::InvalidParameter {
                field: "control_period".into(),
                reason: format!("{tc}; must be finite and > 0 [s]"),
            });
        }
        let k = (tc / h).round();
        if k < 1.0 || (k * h - tc).abs() > PERIOD_RATIO_TOL * tc || k > u32::MAX as f64 {
            return Err(Error::InvalidParameter {
                field: "control_period".into(),
                reason: format!(
                    "{tc} s is not an integer multiple of the plant step {h} s (ratio {})",
                    tc / h
                ),
            });
        }
        Ok(k as usize)
    }
}

/// Which plant a [`RobotSim`] simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum PlantKind {
    /// Rigid-body dynamics with friction and torque limits under the position controller.
    #[default]
    Dynamic,
    /// A perfect position servo: at the end of every control period `θ = θ_cmd`,
    /// `θ̇ = θ̇_cmd` exactly, no torque involved. The reference for comparisons.
    Ideal,
}

impl PlantKind {
    /// Both kinds, the default first.
    pub const ALL: [PlantKind; 2] = [PlantKind::Dynamic, PlantKind::Ideal];

    /// The name in experiment files and summaries (`"dynamic"`, `"ideal"`); serde reads and
    /// writes the same.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            PlantKind::Dynamic => "dynamic",
            PlantKind::Ideal => "ideal",
        }
    }
}

/// Everything a [`RobotSim`] needs, as plain (serialisable) data. The position controller's
/// model is the plant's own parameters (a perfect model); use [`RobotSim::new`] with a
/// separately built [`PositionController`] to study model error.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct RobotSimConfig {
    /// Dynamic or ideal plant.
    pub kind: PlantKind,
    /// Plant parameters (ignored for the ideal plant).
    pub params: PlantParams,
    /// Position controller law and gains (ignored for the ideal plant).
    pub controller: PositionControllerConfig,
    /// Plant step, control period, solver (only `control_period` is used by the ideal plant).
    pub timing: SimTiming,
}

/// What the robot reports after a control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMeasurement {
    /// Time at the end of the period \[s\].
    pub time: f64,
    /// Measured joint positions \[rad\].
    pub pos: Vector<2>,
    /// Measured joint velocities [rad/s].
    pub vel: Vector<2>,
    /// Torque the position controller asked for over the period [N·m] (zero for the ideal
    /// plant).
    pub torque_commanded: Vector<2>,
    /// Torque the motors applied, after saturation [N·m] (zero for the ideal plant).
    pub torque_applied: Vector<2>,
    /// Which joints hit their torque limit during the period.
    pub saturated: [bool; 2],
}

// One plant model per robot; boxing the large variant would allocate and lose `Copy`.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
enum PlantModel {
    Dynamic {
        params: PlantParams,
        controller: PositionController,
        solver: Solver,
        plant_step: f64,
        steps: usize,
    },
    Ideal,
}

/// The simulated robot: owns the plant state and the position controller and advances one
/// control period per [`RobotSim::step`] (or [`RobotSim::step_with_load`], with an external
/// joint torque such as a hand's `Jᵀ F` acting as well).
///
/// Each step samples the state, computes the controller's torque from it and the command,
/// saturates it, holds it over `k = control_period / plant_step` solver steps and returns
/// the state at the end of the period — the measurement the next control tick sees. Stepping
/// allocates nothing. A failed step leaves the robot unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSim {
    model: PlantModel,
    control_period: f64,
    state: PhaseState<2>,
    periods: u64,
    last: JointMeasurement,
}

impl RobotSim {
    /// A dynamic robot with plant `params`, position `controller`, `timing` and initial
    /// state `initial` (`θ` \[rad\], `θ̇` [rad/s]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] from [`PlantParams::validate`] or
    /// [`SimTiming::steps_per_period`], naming `natural_frequency` when the gains are
    /// unstable at this control period ([`super::PositionGains::check_sampled_stability`]),
    /// or naming `initial` for a non-finite initial state.
    pub fn new(
        params: PlantParams,
        controller: PositionController,
        timing: SimTiming,
        initial: PhaseState<2>,
    ) -> Result<Self> {
        params.validate()?;
        let steps = timing.steps_per_period()?;
        controller
            .gains()
            .check_sampled_stability(timing.control_period)?;
        Self::with_model(
            PlantModel::Dynamic {
                params,
                controller,
                solver: timing.solver,
                plant_step: timing.plant_step,
                steps,
            },
            timing.control_period,
            initial,
        )
    }

    /// An ideal robot (see [`PlantKind::Ideal`]) sampled every `control_period` \[s\], starting
    /// at rest at `initial_pos` \[rad\].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `control_period` when it is not finite and `> 0`, or
    /// `initial` when `initial_pos` is not finite.
    pub fn ideal(control_period: f64, initial_pos: Vector<2>) -> Result<Self> {
        if !(control_period.is_finite() && control_period > 0.0) {
            return Err(Error::InvalidParameter {
                field: "control_period".into(),
                reason: format!("{control_period}; must be finite and > 0 [s]"),
            });
        }
        Self::with_model(
            PlantModel::Ideal,
            control_period,
            PhaseState::new(initial_pos, Vector::zeros()),
        )
    }

    /// A robot from a plain configuration; the controller's model is `config.params`.
    ///
    /// # Errors
    /// As [`RobotSim::new`] or [`RobotSim::ideal`], and those of [`PositionController::new`].
    pub fn from_config(config: &RobotSimConfig, initial: PhaseState<2>) -> Result<Self> {
        match config.kind {
            PlantKind::Dynamic => {
                let controller = PositionController::new(config.params, config.controller)?;
                Self::new(config.params, controller, config.timing, initial)
            }
            PlantKind::Ideal => {
                let mut sim = Self::ideal(config.timing.control_period, initial.pos)?;
                sim.reset(initial)?;
                Ok(sim)
            }
        }
    }

    fn with_model(model: PlantModel, control_period: f64, initial: PhaseState<2>) -> Result<Self> {
        let mut sim = Self {
            model,
            control_period,
            state: initial,
            periods: 0,
            last: measurement(0.0, &initial, Vector::zeros(), Vector::zeros(), [false; 2]),
        };
        sim.reset(initial)?;
        Ok(sim)
    }

    /// Puts the robot at `state` at time 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `initial` when the state is not finite (the robot is
    /// then unchanged).
    pub fn reset(&mut self, state: PhaseState<2>) -> Result<()> {
        use crate::integrate::OdeState;
        if !state.is_finite() {
            return Err(Error::InvalidParameter {
                field: "initial".into(),
                reason: "the initial joint state must be finite".into(),
            });
        }
        self.state = state;
        self.periods = 0;
        self.last = measurement(0.0, &state, Vector::zeros(), Vector::zeros(), [false; 2]);
        Ok(())
    }

    /// Advances one control period under the command `cmd` and returns the measurement at its
    /// end. Allocation-free. The same as [`RobotSim::step_with_load`] with [`NoExternalLoad`].
    ///
    /// # Errors
    /// [`Error::NonFinite`] with `what = "joint command"` for a non-finite command, or from
    /// the solver when the plant state diverges; in both cases nothing changes.
    pub fn step(&mut self, cmd: &JointCommand) -> Result<JointMeasurement> {
        self.step_with_load(cmd, &NoExternalLoad)
    }

    /// Advances one control period under the command `cmd` with the external joint torque
    /// `load` acting on the plant (see [`ExternalLoad`] for its sign and frame), and returns
    /// the measurement at the period's end. Allocation-free.
    ///
    /// The position controller's torque is computed once, from the state sampled at the start
    /// of the period, saturated and held; the load is evaluated at every solver stage, at the
    /// stage's time `t` \[s\] (the robot's own clock, [`RobotSim::time`] at the period's start)
    /// and state, so a state-dependent load (a spring, a damper, a hand) is integrated to the
    /// solver's order. `torque_commanded` and `torque_applied` in the measurement are the
    /// motor torques only; the load is not included.
    ///
    /// The ideal plant ([`PlantKind::Ideal`]) follows the command exactly whatever acts on
    /// it: the load is never evaluated and changes nothing.
    ///
    /// # Errors
    /// As [`RobotSim::step`]; a non-finite load torque ends in [`Error::NonFinite`] from the
    /// solver. Nothing changes on error.
    pub fn step_with_load<L: ExternalLoad + ?Sized>(
        &mut self,
        cmd: &JointCommand,
        load: &L,
    ) -> Result<JointMeasurement> {
        if !cmd.is_finite() {
            return Err(Error::NonFinite {
                what: "joint command",
            });
        }
        let time = (self.periods + 1) as f64 * self.control_period;
        let out = match &self.model {
            PlantModel::Ideal => {
                let state = PhaseState::new(cmd.pos, cmd.vel);
                (
                    state,
                    measurement(time, &state, Vector::zeros(), Vector::zeros(), [false; 2]),
                )
            }
            PlantModel::Dynamic {
                params,
                controller,
                solver,
                plant_step,
                steps,
            } => {
                let tau_cmd = controller.torque(&self.state.pos, &self.state.vel, cmd);
                if !tau_cmd.iter().all(|v| v.is_finite()) {
                    return Err(Error::NonFinite { what: "torque" });
                }
                let (tau, saturated) = saturate_torque(params, &tau_cmd);
                let sys = LoadedPlant {
                    params,
                    torque: tau,
                    load,
                };
                let t0 = self.periods as f64 * self.control_period;
                let mut y = self.state;
                for i in 0..*steps {
                    y = solver.step(&sys, t0 + i as f64 * plant_step, &y, *plant_step)?;
                }
                (y, measurement(time, &y, tau_cmd, tau, saturated))
            }
        };
        self.state = out.0;
        self.periods += 1;
        self.last = out.1;
        Ok(out.1)
    }

    /// The current plant state (`θ` \[rad\], `θ̇` [rad/s]).
    #[must_use]
    pub fn state(&self) -> &PhaseState<2> {
        &self.state
    }

    /// The last measurement (the initial state at time 0 before the first step).
    #[must_use]
    pub fn last_measurement(&self) -> &JointMeasurement {
        &self.last
    }

    /// Simulated time \[s\], `periods · control_period`.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.periods as f64 * self.control_period
    }

    /// Control period \[s\].
    #[must_use]
    pub fn control_period(&self) -> f64 {
        self.control_period
    }

    /// Plant steps per control period (1 for the ideal plant).
    #[must_use]
    pub fn steps_per_period(&self) -> usize {
        match &self.model {
            PlantModel::Dynamic { steps, .. } => *steps,
            PlantModel::Ideal => 1,
        }
    }

    /// Which plant this is.
    #[must_use]
    pub fn kind(&self) -> PlantKind {
        match &self.model {
            PlantModel::Dynamic { .. } => PlantKind::Dynamic,
            PlantModel::Ideal => PlantKind::Ideal,
        }
    }

    /// The plant parameters (`None` for the ideal plant).
    #[must_use]
    pub fn params(&self) -> Option<&PlantParams> {
        match &self.model {
            PlantModel::Dynamic { params, .. } => Some(params),
            PlantModel::Ideal => None,
        }
    }

    /// The position controller (`None` for the ideal plant).
    #[must_use]
    pub fn controller(&self) -> Option<&PositionController> {
        match &self.model {
            PlantModel::Dynamic { controller, .. } => Some(controller),
            PlantModel::Ideal => None,
        }
    }
}

#[inline]
fn measurement(
    time: f64,
    s: &PhaseState<2>,
    torque_commanded: Vector<2>,
    torque_applied: Vector<2>,
    saturated: [bool; 2],
) -> JointMeasurement {
    JointMeasurement {
        time,
        pos: s.pos,
        vel: s.vel,
        torque_commanded,
        torque_applied,
        saturated,
    }
}
