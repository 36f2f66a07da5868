//! The robot under the operator's hand: the FUM SCARA's rigid-body plant, driven by its joint
//! position controller **and** by the hand's force on the end-effector.
//!
//! In the experiment the operator's push acts on the arm as the joint torque `Jᵀ F`, and the
//! position controller has to reject it — part of the tracking error that keeps LDMM's
//! measured error above zero on hardware. [`LoadedRobot`] is [`impmap::plant::RobotSim`]
//! stepped with [`RobotSim::step_with_load`], the load being the hand's force evaluated at
//! every solver stage from the arm's own state and mapped to the joints:
//!
//! ```text
//! M(θ) θ̈ + C(θ, θ̇) θ̇ + τ_f(θ̇) = sat(τ_motor) + J(θ)ᵀ F_hand(t, X(θ) − X₀, J(θ) θ̇)
//! ```
//!
//! The wrapper adds only the kinematics the experiment needs around it (the end-effector's
//! deviation from where it started, for the sensor). The ideal plant follows the command
//! exactly (`θ = θ_cmd`, `θ̇ = θ̇_cmd` at every tick); the hand's force then only reaches the
//! sensor.

use crate::operator::Hand;
use impmap::integrate::{PhaseState, Solver};
use impmap::plant::{JointCommand, PlantParams, PositionController, RobotSim, SimTiming};
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{Result, Vector};

/// A force on the end-effector that depends on time and on how the end-effector moves.
pub trait EndEffectorLoad {
    /// Force on the end-effector \[N\], base frame, at time `t` \[s\] for the end-effector's
    /// deviation `xe = X − X₀` \[m\] and velocity `xd` \[m/s\].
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
pub struct NoEndEffectorLoad;

impl EndEffectorLoad for NoEndEffectorLoad {
    #[inline]
    fn force(&self, _t: f64, _xe: &Vector<2>, _xd: &Vector<2>) -> Vector<2> {
        Vector::zeros()
    }
}

/// The simulated arm under the hand; one control period per [`LoadedRobot::step`].
#[derive(Debug, Clone)]
pub struct LoadedRobot {
    sim: RobotSim,
    arm: PlanarArm<2>,
    x0: Vector<2>,
}

impl LoadedRobot {
    /// A dynamic arm: plant `params` (its link lengths give the kinematics), position
    /// `controller`, plant `solver` and `plant_step` \[s\], `steps` plant steps per control
    /// period (so the control period is `steps · plant_step`), at rest at `q0` \[rad\].
    ///
    /// # Errors
    /// [`impmap::Error::InvalidParameter`] from [`RobotSim::new`]: invalid parameters, a
    /// zero `steps` or a non-positive step, gains unstable at this control period, or a
    /// non-finite `q0`.
    pub fn dynamic(
        params: PlantParams,
        controller: PositionController,
        solver: Solver,
        plant_step: f64,
        steps: usize,
        q0: Vector<2>,
    ) -> Result<Self> {
        let arm = params.arm()?;
        let timing = SimTiming {
            plant_step,
            control_period: plant_step * steps as f64,
            solver,
        };
        let sim = RobotSim::new(params, controller, timing, PhaseState::new(q0, Vector::zeros()))?;
        Ok(Self::around(sim, arm))
    }

    /// An ideal arm with kinematics `arm`, sampled every `period` \[s\], at rest at `q0` \[rad\].
    ///
    /// # Errors
    /// [`impmap::Error::InvalidParameter`] from [`RobotSim::ideal`] for a period that is not
    /// finite and `> 0` or a non-finite `q0`.
    pub fn ideal(arm: PlanarArm<2>, period: f64, q0: Vector<2>) -> Result<Self> {
        Ok(Self::around(RobotSim::ideal(period, q0)?, arm))
    }

    fn around(sim: RobotSim, arm: PlanarArm<2>) -> Self {
        Self {
            x0: arm.forward_kinematics(&sim.state().pos),
            sim,
            arm,
        }
    }

    /// The arm's state `(θ, θ̇)` \[rad, rad/s\] at the current tick.
    #[must_use]
    pub fn state(&self) -> &PhaseState<2> {
        self.sim.state()
    }

    /// Which joints hit their torque limit in the last period.
    #[must_use]
    pub fn saturated(&self) -> [bool; 2] {
        self.sim.last_measurement().saturated
    }

    /// End-effector deviation `X(θ) − X₀` \[m\] and velocity `J θ̇` \[m/s\] at the current tick.
    #[must_use]
    pub fn end_effector(&self) -> (Vector<2>, Vector<2>) {
        let q = &self.sim.state().pos;
        let j = self.arm.jacobian(q);
        (self.arm.forward_kinematics(q) - self.x0, j * self.sim.state().vel)
    }

    /// Advances one control period under `cmd`, with `hand` pushing (the ideal plant ignores
    /// it): [`RobotSim::step_with_load`] with the joint torque `J(θ)ᵀ F_hand` at every solver
    /// stage. Allocation-free.
    ///
    /// # Errors
    /// [`impmap::Error::NonFinite`] for a non-finite command or torque, or when the plant
    /// state diverges; the arm is then unchanged.
    pub fn step<L: EndEffectorLoad>(&mut self, cmd: &JointCommand, hand: &L) -> Result<()> {
        let (arm, x0) = (&self.arm, self.x0);
        let load = |t: f64, q: &Vector<2>, qd: &Vector<2>| {
            let j = arm.jacobian(q);
            let f = hand.force(t, &(arm.forward_kinematics(q) - x0), &(j * qd));
            j.tr_mul(&f)
        };
        self.sim.step_with_load(cmd, &load)?;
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
            ours.step(&cmd, &NoEndEffectorLoad).unwrap();
            assert_eq!(ours.state().pos, m.pos, "period {k}");
            assert_eq!(ours.state().vel, m.vel, "period {k}");
        }
        assert!((core.time() - 2.0).abs() < 1e-12);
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
        let mut ideal = LoadedRobot::ideal(params.arm().unwrap(), 1e-3, q0).unwrap();
        ideal.step(&JointCommand::hold(q0), &Push(f)).unwrap();
        assert_eq!(ideal.state().pos, q0);
    }
}
