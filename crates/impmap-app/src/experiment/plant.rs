//! The robot under the operator's hand: the FUM SCARA's rigid-body plant, driven by its joint
//! position controller **and** by the hand's force on the end-effector.
//!
//! [`impmap::plant::RobotSim`] simulates the arm under its position controller alone; in the
//! experiment the operator's push also acts on the arm, as the joint torque `Jᵀ F`, and the
//! position controller has to reject it — part of the tracking error that keeps LDMM's
//! measured error above zero on hardware. [`LoadedRobot`] is the same loop as `RobotSim`
//! (the controller's torque computed from the sampled state at every control tick, saturated,
//! held over `k = control_period / plant_step` solver steps) with the hand's force evaluated
//! continuously, at every solver stage, from the arm's own state:
//!
//! ```text
//! M(θ) θ̈ + C(θ, θ̇) θ̇ + τ_f(θ̇) = sat(τ_motor) + J(θ)ᵀ F_hand(t, X(θ) − X₀, J(θ) θ̇)
//! ```
//!
//! The ideal plant follows the command exactly (`θ = θ_cmd`, `θ̇ = θ̇_cmd` at every tick); the
//! hand's force then only reaches the sensor.

use super::operator::Hand;
use impmap::integrate::{OdeSystem, PhaseState, Solver};
use impmap::plant::{forward_dynamics, saturate_torque, JointCommand, PlantParams, PositionController};
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{Result, Vector};

/// A force on the end-effector that depends on time and on how the end-effector moves.
pub trait EndEffectorLoad {
    /// Force on the end-effector [N], base frame, at time `t` [s] for the end-effector's
    /// deviation `xe = X − X₀` [m] and velocity `xd` [m/s].
    fn force(&self, t: f64, xe: &Vector<2>, xd: &Vector<2>) -> Vector<2>;
}

impl EndEffectorLoad for Hand {
    #[inline]
    fn force(&self, t: f64, xe: &Vector<2>, xd: &Vector<2>) -> Vector<2> {
        Hand::force(self, t, xe, xd)
    }
}

/// No load at all (a replayed log drives the controller only).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoLoad;

impl EndEffectorLoad for NoLoad {
    #[inline]
    fn force(&self, _t: f64, _xe: &Vector<2>, _xd: &Vector<2>) -> Vector<2> {
        Vector::zeros()
    }
}

/// The plant ODE with a held motor torque and the load's force.
struct Loaded<'a, L> {
    params: &'a PlantParams,
    arm: &'a PlanarArm<2>,
    hand: &'a L,
    x0: Vector<2>,
    torque: Vector<2>,
}

impl<L: EndEffectorLoad> OdeSystem for Loaded<'_, L> {
    type State = PhaseState<2>;

    #[inline]
    fn derivative(&self, t: f64, y: &PhaseState<2>) -> Result<PhaseState<2>> {
        let j = self.arm.jacobian(&y.pos);
        let xe = self.arm.forward_kinematics(&y.pos) - self.x0;
        let f = self.hand.force(t, &xe, &(j * y.vel));
        let tau = self.torque + j.tr_mul(&f);
        Ok(PhaseState::new(
            y.vel,
            forward_dynamics(self.params, &y.pos, &y.vel, &tau),
        ))
    }
}

/// Which plant, with what it needs (one per run; boxing the large variant would allocate).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
enum Lane {
    Dynamic {
        params: PlantParams,
        controller: PositionController,
        solver: Solver,
        plant_step: f64,
        steps: usize,
    },
    Ideal,
}

/// The simulated arm under the hand; one control period per [`LoadedRobot::step`].
#[derive(Debug, Clone)]
pub struct LoadedRobot {
    lane: Lane,
    arm: PlanarArm<2>,
    x0: Vector<2>,
    period: f64,
    state: PhaseState<2>,
    periods: u64,
    saturated: [bool; 2],
}

impl LoadedRobot {
    /// A dynamic arm: plant `params` (its link lengths give the kinematics), position
    /// `controller`, plant `solver` and `plant_step` [s], `steps` plant steps per control
    /// period, at rest at `q0` [rad]. The caller has validated everything (see
    /// [`impmap::plant::RobotSim::new`] for the checks).
    ///
    /// # Errors
    /// [`impmap::Error::InvalidParameter`] naming `link_lengths` for invalid lengths.
    pub fn dynamic(
        params: PlantParams,
        controller: PositionController,
        solver: Solver,
        plant_step: f64,
        steps: usize,
        q0: Vector<2>,
    ) -> Result<Self> {
        let arm = params.arm()?;
        Ok(Self::with_lane(
            Lane::Dynamic {
                params,
                controller,
                solver,
                plant_step,
                steps,
            },
            arm,
            plant_step * steps as f64,
            q0,
        ))
    }

    /// An ideal arm with kinematics `arm`, sampled every `period` [s], at rest at `q0` [rad].
    #[must_use]
    pub fn ideal(arm: PlanarArm<2>, period: f64, q0: Vector<2>) -> Self {
        Self::with_lane(Lane::Ideal, arm, period, q0)
    }

    fn with_lane(lane: Lane, arm: PlanarArm<2>, period: f64, q0: Vector<2>) -> Self {
        Self {
            lane,
            x0: arm.forward_kinematics(&q0),
            arm,
            period,
            state: PhaseState::new(q0, Vector::zeros()),
            periods: 0,
            saturated: [false; 2],
        }
    }

    /// The arm's state `(θ, θ̇)` [rad, rad/s] at the current tick.
    #[must_use]
    pub fn state(&self) -> &PhaseState<2> {
        &self.state
    }

    /// Time of the current tick [s].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.periods as f64 * self.period
    }

    /// Which joints hit their torque limit in the last period.
    #[must_use]
    pub fn saturated(&self) -> [bool; 2] {
        self.saturated
    }

    /// End-effector deviation `X(θ) − X₀` [m] and velocity `J θ̇` [m/s] at the current tick.
    #[must_use]
    pub fn end_effector(&self) -> (Vector<2>, Vector<2>) {
        let j = self.arm.jacobian(&self.state.pos);
        (
            self.arm.forward_kinematics(&self.state.pos) - self.x0,
            j * self.state.vel,
        )
    }

    /// Advances one control period under `cmd`, with `hand` pushing (the ideal plant ignores
    /// it). Allocation-free.
    ///
    /// # Errors
    /// [`impmap::Error::NonFinite`] for a non-finite command or torque, or when the plant
    /// state diverges; the arm is then unchanged.
    pub fn step<L: EndEffectorLoad>(&mut self, cmd: &JointCommand, hand: &L) -> Result<()> {
        if !cmd.is_finite() {
            return Err(impmap::Error::NonFinite {
                what: "joint command",
            });
        }
        let t0 = self.time();
        match &self.lane {
            Lane::Ideal => {
                self.state = PhaseState::new(cmd.pos, cmd.vel);
                self.saturated = [false; 2];
            }
            Lane::Dynamic {
                params,
                controller,
                solver,
                plant_step,
                steps,
            } => {
                let tau_cmd = controller.torque(&self.state.pos, &self.state.vel, cmd);
                if !tau_cmd.iter().all(|v| v.is_finite()) {
                    return Err(impmap::Error::NonFinite { what: "torque" });
                }
                let (torque, saturated) = saturate_torque(params, &tau_cmd);
                let sys = Loaded {
                    params,
                    arm: &self.arm,
                    hand,
                    x0: self.x0,
                    torque,
                };
                let mut y = self.state;
                for i in 0..*steps {
                    y = solver.step(&sys, t0 + i as f64 * plant_step, &y, *plant_step)?;
                }
                self.state = y;
                self.saturated = saturated;
            }
        }
        self.periods += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use impmap::plant::{PositionControllerConfig, PositionGains, PositionLaw, RobotSim, SimTiming};

    /// A smooth joint command along a circle of small amplitude.
    fn command(k: usize) -> JointCommand {
        let t = k as f64 * 1e-3;
        let w = 2.0;
        JointCommand {
            pos: Vector::<2>::new(
                0.1 * (w * t).sin(),
                std::f64::consts::FRAC_PI_2 + 0.1 * (w * t).cos() - 0.1,
            ),
            vel: Vector::<2>::new(0.1 * w * (w * t).cos(), -0.1 * w * (w * t).sin()),
            acc: Vector::<2>::new(-0.1 * w * w * (w * t).sin(), -0.1 * w * w * (w * t).cos()),
        }
    }

    #[test]
    fn without_load_it_is_the_core_robot_sim() {
        let params = PlantParams::fum_scara();
        let cfg = PositionControllerConfig {
            law: PositionLaw::PdFeedforward,
            gains: PositionGains::uniform(40.0, 1.0),
        };
        let controller = PositionController::new(params, cfg).unwrap();
        let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
        let timing = SimTiming::default();
        let mut core =
            RobotSim::new(params, controller, timing, PhaseState::new(q0, Vector::zeros())).unwrap();
        let mut ours =
            LoadedRobot::dynamic(params, controller, timing.solver, timing.plant_step, 10, q0).unwrap();
        for k in 0..2000 {
            let cmd = command(k);
            let m = core.step(&cmd).unwrap();
            ours.step(&cmd, &NoLoad).unwrap();
            assert_eq!(ours.state().pos, m.pos, "period {k}");
            assert_eq!(ours.state().vel, m.vel, "period {k}");
        }
        assert!((ours.time() - 2.0).abs() < 1e-12);
    }

    /// A constant force on the end-effector.
    struct Push(Vector<2>);
    impl EndEffectorLoad for Push {
        fn force(&self, _t: f64, _xe: &Vector<2>, _xd: &Vector<2>) -> Vector<2> {
            self.0
        }
    }

    #[test]
    fn a_steady_push_deflects_a_pd_servo_by_k_inverse_j_transpose_f() {
        // Friction-free plant under inertia-scaled PD holding θ₀: once at rest the motor
        // torque M(θ) Kp (θ₀ − θ) balances Jᵀ F, so θ − θ₀ = (M(θ) Kp)⁻¹ J(θ)ᵀ F exactly, with
        // M and J at the deflected pose.
        let params = PlantParams::fum_scara().without_friction();
        let gains = PositionGains::uniform(40.0, 1.0);
        let cfg = PositionControllerConfig {
            law: PositionLaw::Pd,
            gains,
        };
        let controller = PositionController::new(params, cfg).unwrap();
        let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
        let mut arm = LoadedRobot::dynamic(params, controller, Solver::Ode4, 1e-4, 10, q0).unwrap();
        let f = Vector::<2>::new(0.0, -5.0);
        for _ in 0..3000 {
            arm.step(&JointCommand::hold(q0), &Push(f)).unwrap();
        }
        let q = arm.state().pos;
        let j = params.arm().unwrap().jacobian(&q);
        let m = impmap::plant::mass_matrix(&params, &q);
        let expected = (m * 1600.0).try_inverse().unwrap() * j.tr_mul(&f);
        let e = q - q0;
        assert!(
            (e - expected).norm() < 1e-9 * expected.norm().max(1.0) + 1e-9,
            "{e} vs {expected}"
        );
        assert!(e.norm() > 1e-4, "the push deflects the arm: {e}");
        // The ideal plant ignores the load.
        let mut ideal = LoadedRobot::ideal(params.arm().unwrap(), 1e-3, q0);
        ideal.step(&JointCommand::hold(q0), &Push(f)).unwrap();
        assert_eq!(ideal.state().pos, q0);
    }
}
