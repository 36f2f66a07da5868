//! The planar closed loop: the operator's hand, the force sensor, the admittance controller,
//! the 2R arm and the CIC twin, advanced together one control period at a time.
//!
//! # One control cycle `k` (from `t_k = k T` to `t_{k+1} = t_k + T`)
//!
//! 1. The sensor reads the hand's force on the arm as it is at `t_k`: `w_k = F_k + b + noise`
//!    (or a recorded log gives `w_k`, interpolated at `t_k`).
//! 2. The controller processes `w_k` (bias, low-pass, axis selection) into `f_k`, integrates
//!    the admittance model over `T` with `f_k` held and returns the command
//!    `(θ_cmd, θ̇_cmd, θ̈_cmd)(t_{k+1})`; the measured `θ(t_k)` goes in for monitoring.
//! 3. The robot follows the command for one period (its position controller at the tick, the
//!    plant at its own step, the hand pushing all along) and reaches `θ(t_{k+1})`.
//! 4. The CIC twin integrates `M_x Ẍₑ + D_x Ẋₑ + K_x Xₑ = f_k` over `T` with the controller's
//!    own solver and substeps, so it sees exactly the force the controller saw.
//!
//! [`PlanarLoop::step`] does one cycle and returns its [`PlanarSample`] (the state at
//! `t_{k+1}` and the force `f_k` held over the cycle); [`PlanarLoop::initial_sample`] is
//! sample 0, the rest state. A stopped plant or twin ends the loop with a [`Failure`]; the
//! counts of held, limited and saturated cycles are in [`PlanarLoop::events`]. `step`
//! allocates nothing.

use crate::operator::{ForceSensor, Hand};
use crate::plant::{EndEffectorLoad, LoadedRobot, NoEndEffectorLoad};
use crate::{Events, Failure, Stage};
use impmap::control::{Controller, ControllerConfig, Input, Output, Status};
use impmap::force::{ConstantForce, ForceInput, SampledForce};
use impmap::integrate::{PhaseState, Solver};
use impmap::law::CicLaw;
use impmap::plant::{JointCommand, PlantParams, PositionController};
use impmap::robot::{InverseKinematics, PlanarArm, SerialChain};
use impmap::{Error, Result, Vector};
use std::borrow::Borrow;

/// Where the raw sensor reading of each cycle comes from.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum ForceSource<'a> {
    /// The simulated operator, read through the simulated sensor.
    Operator {
        /// The hand (also the load on the arm).
        hand: Hand,
        /// The sensor.
        sensor: ForceSensor,
    },
    /// A recorded raw sensor log `t, Fx, Fy` \[s, N\] (its times relative to the run's start),
    /// interpolated linearly at each tick; it does not act on the arm.
    Log(&'a SampledForce<2>),
}

/// The arm the planar loop drives (a configuration value, read once when the loop is built).
#[derive(Debug, Clone, Copy)]
#[allow(clippy::large_enum_variant)]
pub enum PlanarPlant {
    /// The arm follows the command exactly (`θ = θ_cmd`, `θ̇ = θ̇_cmd` at every tick), with
    /// the controller's robot as its kinematics; the hand's force only reaches the sensor.
    Ideal,
    /// The closed-form 2R rigid-body plant under its joint position controller, pushed by the
    /// hand ([`LoadedRobot::dynamic`]).
    Dynamic {
        /// Plant parameters (its link lengths give the plant's kinematics).
        params: PlantParams,
        /// The joint position controller.
        controller: PositionController,
        /// The plant's solver.
        solver: Solver,
        /// The plant's step \[s\], `> 0`.
        plant_step: f64,
        /// Plant steps per control period, `≥ 1`.
        steps_per_period: usize,
    },
}

/// Everything a [`PlanarLoop`] is built from.
#[derive(Debug, Clone)]
pub struct PlanarLoopConfig<'a, R> {
    /// The admittance controller: robot handle (owned, `&PlanarArm<2>` or `Arc`), mode,
    /// gains, equilibrium `θ₀` \[rad\], solver, substeps, sensor processing, limits. The CIC
    /// twin uses the same gains, solver and substeps.
    pub controller: ControllerConfig<R, 2, 2>,
    /// Control period `T` \[s\], finite and `> 0`.
    pub control_period: f64,
    /// The arm.
    pub plant: PlanarPlant,
    /// Where the sensor readings come from.
    pub source: ForceSource<'a>,
}

/// What the loop recorded at one sample time `t_i = i T`; base frame, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarSample {
    /// Sample time `t_i` \[s\].
    pub t: f64,
    /// Raw sensor reading held over the cycle ending at `t_i` \[N\] (sample 0: zero).
    pub force_raw: Vector<2>,
    /// Processed force the controller used over that cycle \[N\] (sample 0: zero).
    pub force: Vector<2>,
    /// Joint position command `θ_cmd(t_i)` \[rad\].
    pub q_cmd: Vector<2>,
    /// Joint velocity command \[rad/s\].
    pub qd_cmd: Vector<2>,
    /// Joint acceleration command \[rad/s²\].
    pub qdd_cmd: Vector<2>,
    /// Measured joint positions `θ(t_i)` \[rad\].
    pub q: Vector<2>,
    /// Actual end-effector position `X(θ)` \[m\].
    pub x: Vector<2>,
    /// Commanded end-effector position `X(θ_cmd)` \[m\].
    pub x_cmd: Vector<2>,
    /// The CIC twin's end-effector position `X₀ ⊕ Xₑ` \[m\].
    pub x_twin: Vector<2>,
    /// The controller's status of the cycle ending at `t_i` (sample 0: empty).
    pub status: Status,
}

/// The planar closed loop (see the [module docs](self)), over the robot handle `R`.
pub struct PlanarLoop<'a, R>
where
    R: SerialChain<2, 2, Pose = Vector<2>>,
{
    ctrl: Controller<R, 2, 2, PlanarArm<2>>,
    robot: LoadedRobot,
    source: ForceSource<'a>,
    period: f64,
    solver: Solver,
    substeps: usize,
    h: f64,
    twin_law: CicLaw<2>,
    x0: Vector<2>,
    twin: PhaseState<2>,
    twin_time: f64,
    out: Output<2, 2>,
    cycle: usize,
    events: Events,
    failure: Option<Failure>,
}

impl<'a, R> PlanarLoop<'a, R>
where
    R: SerialChain<2, 2, Pose = Vector<2>> + Borrow<PlanarArm<2>>,
    PlanarArm<2>: InverseKinematics<2, 2, Vector<2>>,
{
    /// Validates `config` and builds the loop at rest at the equilibrium, cycle 0. The
    /// inverse kinematics of a CIC-mode controller is the arm's closed form.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field: `control_period`, `hand.*`, `sensor.*`,
    /// any of the controller's (see [`Controller::with_inverse_kinematics`]) and the plant's
    /// (see [`LoadedRobot::dynamic`], [`LoadedRobot::ideal`]).
    pub fn new(config: PlanarLoopConfig<'a, R>) -> Result<Self> {
        let PlanarLoopConfig {
            controller,
            control_period: period,
            plant,
            source,
        } = config;
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::InvalidParameter {
                field: "control_period".into(),
                reason: format!("must be finite and > 0, got {period}"),
            });
        }
        if let ForceSource::Operator { hand, sensor } = &source {
            hand.params().validate()?;
            sensor.params().validate()?;
        }
        let (solver, substeps, gains, q0) = (
            controller.solver,
            controller.substeps,
            controller.gains,
            controller.equilibrium,
        );
        let arm: PlanarArm<2> = *controller.robot.borrow();
        let ctrl = Controller::with_inverse_kinematics(controller, arm)?;
        let robot = match plant {
            PlanarPlant::Ideal => LoadedRobot::ideal(arm, period, q0)?,
            PlanarPlant::Dynamic {
                params,
                controller,
                solver,
                plant_step,
                steps_per_period,
            } => LoadedRobot::dynamic(params, controller, solver, plant_step, steps_per_period, q0)?,
        };
        let x0 = *ctrl.equilibrium_task();
        let out = ctrl.rest_output();
        Ok(Self {
            ctrl,
            robot,
            source,
            period,
            solver,
            substeps,
            h: period / substeps as f64,
            twin_law: CicLaw::new(gains),
            x0,
            twin: PhaseState::new(Vector::<2>::zeros(), Vector::<2>::zeros()),
            twin_time: 0.0,
            out,
            cycle: 0,
            events: Events::default(),
            failure: None,
        })
    }

    /// Sample 0: at rest at the equilibrium, no force, empty status.
    #[must_use]
    pub fn initial_sample(&self) -> PlanarSample {
        let q0 = *self.ctrl.equilibrium();
        PlanarSample {
            t: 0.0,
            force_raw: Vector::zeros(),
            force: Vector::zeros(),
            q_cmd: q0,
            qd_cmd: Vector::zeros(),
            qdd_cmd: Vector::zeros(),
            q: q0,
            x: self.x0,
            x_cmd: self.x0,
            x_twin: self.x0,
            status: Status::default(),
        }
    }

    /// One control cycle (see the [module docs](self)): returns sample `k + 1`.
    /// Allocation-free.
    ///
    /// # Errors
    /// The [`Failure`] that stopped the loop: the plant or the twin stopped in this cycle, or
    /// in an earlier one (the loop then no longer moves).
    // A failure ends the loop and is returned once; boxing it would put an allocation on
    // the loop's only error path for no gain.
    #[allow(clippy::result_large_err)]
    pub fn step(&mut self) -> std::result::Result<PlanarSample, Failure> {
        if let Some(f) = &self.failure {
            return Err(f.clone());
        }
        let period = self.period;
        let t = self.cycle as f64 * period;
        let state = *self.robot.state();
        let raw = match &mut self.source {
            ForceSource::Operator { hand, sensor } => {
                let (xe, xd) = self.robot.end_effector();
                sensor.read(&EndEffectorLoad::force(hand, t, &xe, &xd))
            }
            ForceSource::Log(log) => ForceInput::force(*log, t),
        };
        let input = Input {
            wrench: raw,
            q_measured: Some(state.pos),
            dt: period,
        };
        let status = self.ctrl.update(&input, &mut self.out);
        let out = &self.out;
        let cmd = JointCommand {
            pos: out.q_cmd,
            vel: out.qd_cmd,
            acc: out.qdd_cmd,
        };
        let stepped = match &self.source {
            ForceSource::Operator { hand, .. } => self.robot.step(&cmd, hand),
            ForceSource::Log(_) => self.robot.step(&cmd, &NoEndEffectorLoad),
        };
        if let Err(error) = stepped {
            return Err(self.stop(t, Stage::Plant, error));
        }
        // The twin: the same solver, substeps and held force as the controller.
        let force = ConstantForce(out.force);
        for _ in 0..self.substeps {
            match self.solver.step(
                &self.twin_law.driven_by(&force),
                self.twin_time,
                &self.twin,
                self.h,
            ) {
                Ok(y) => self.twin = y,
                Err(error) => return Err(self.stop(t, Stage::Twin, error)),
            }
            self.twin_time += self.h;
        }
        self.events.count(status, t + period);
        if self.robot.saturated().iter().any(|&s| s) {
            self.events.torque_saturated_periods += 1;
        }
        self.cycle += 1;
        let q = self.robot.state().pos;
        let robot = self.ctrl.robot();
        let out = &self.out;
        Ok(PlanarSample {
            t: t + period,
            force_raw: raw,
            force: out.force,
            q_cmd: out.q_cmd,
            qd_cmd: out.qd_cmd,
            qdd_cmd: out.qdd_cmd,
            q,
            x: robot.forward_kinematics(&q),
            x_cmd: out.x_cmd,
            x_twin: robot.task_compose(&self.x0, &self.twin.pos),
            status,
        })
    }

    /// Up to `cycles` control cycles from where the loop is: the samples of the cycles that
    /// completed, and the failure if the loop stopped (allocates the samples).
    #[must_use]
    pub fn run(&mut self, cycles: usize) -> (Vec<PlanarSample>, Option<Failure>) {
        let mut samples = Vec::with_capacity(cycles);
        for _ in 0..cycles {
            match self.step() {
                Ok(s) => samples.push(s),
                Err(f) => return (samples, Some(f)),
            }
        }
        (samples, None)
    }

    fn stop(&mut self, time: f64, stage: Stage, error: Error) -> Failure {
        let f = Failure { time, stage, error };
        self.failure = Some(f.clone());
        f
    }

    /// Cycles completed so far (the time is `cycles() · T`).
    #[must_use]
    pub fn cycles(&self) -> usize {
        self.cycle
    }

    /// Control period `T` \[s\].
    #[must_use]
    pub fn control_period(&self) -> f64 {
        self.period
    }

    /// Held, limited and saturated cycles so far.
    #[must_use]
    pub fn events(&self) -> &Events {
        &self.events
    }

    /// The failure that stopped the loop, if any.
    #[must_use]
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }

    /// The controller (model and state).
    #[must_use]
    pub fn controller(&self) -> &Controller<R, 2, 2, PlanarArm<2>> {
        &self.ctrl
    }

    /// The arm.
    #[must_use]
    pub fn plant(&self) -> &LoadedRobot {
        &self.robot
    }

    /// The CIC twin's state `(Xₑ, Ẋₑ)` \[m, m/s\], deviation from `X₀`.
    #[must_use]
    pub fn twin(&self) -> &PhaseState<2> {
        &self.twin
    }

    /// The equilibrium's end-effector position `X₀` \[m\], base frame.
    #[must_use]
    pub fn equilibrium_task(&self) -> &Vector<2> {
        &self.x0
    }
}
