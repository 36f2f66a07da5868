//! The Cartesian reference model (CIC) of one control cycle, for every kind of task pose.
//!
//! A controller in [`Mode::Cic`](crate::control::Mode::Cic) keeps a task-space model state and
//! advances it by one solver step at a time under a wrench held constant. What that state is
//! depends on the task: for vector poses (planar and position tasks) it is the deviation and
//! its rate `(Xₑ, Ẋₑ)` integrated as a vector (spec §2); for a 6-D [`Pose`] it is the position,
//! the twist `v = [ṗ; ω]` and the rotation `base_R_tip`, integrated on SE(3) by the
//! Runge–Kutta–Munthe-Kaas form of the solver (spec §8), never as a vector of angles.
//! [`CicTask`] is that choice, made once per pose type.

use super::{cic_acceleration, CicSystem};
use crate::force::ConstantForce;
use crate::integrate::so3::{GroupOdeSystem, GroupState};
use crate::integrate::{PhaseState, Solver};
use crate::robot::{Pose, TaskPose};
use crate::{CartesianGains, Error, Matrix, Result, Vector};

/// A task pose on which the Cartesian reference `M_x v̇ + D_x v + K_x e = w` can be integrated,
/// with `e` the pose's [`TaskPose::deviation_from`] the equilibrium and `v` the rate the
/// Jacobian gives (`v = J θ̇`: `Ẋₑ` for vectors, the twist `[ṗ; ω]` in base axes for a
/// [`Pose`]). Implemented for `Vector<M>` and [`Pose`].
pub trait CicTask<const M: usize>: TaskPose<M> {
    /// The model's state: `PhaseState<M>` of `(Xₑ, Ẋₑ)` [m, m/s] for vectors; for a [`Pose`] a
    /// `GroupState` of `[p; v]` (position \[m\], twist [m/s, rad/s], base axes) and the
    /// rotation.
    type State: Copy + core::fmt::Debug + PartialEq;

    /// The state at pose `x` moving at rate `v` (`M`-vector, see the trait docs), about the
    /// equilibrium `x0`.
    fn cic_state(x0: &Self, x: &Self, v: &Vector<M>) -> Self::State;

    /// The pose of a state.
    fn cic_pose(x0: &Self, s: &Self::State) -> Self;

    /// The deviation `e` of a state's pose from `x0` (`M`-vector [m, rad]).
    fn cic_deviation(x0: &Self, s: &Self::State) -> Vector<M>;

    /// The rate `v` of a state (`M`-vector [m/s, rad/s]).
    fn cic_rate(s: &Self::State) -> Vector<M>;

    /// The same state at rest (rate zero).
    fn cic_stopped(s: &Self::State) -> Self::State;

    /// One step `h` \[s\] of `solver` from `s` at time `t` under the wrench `w` (base axes
    /// [N, N·m], held over the step) and `gains`, about `x0`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite wrench or a non-finite new state.
    fn cic_step(
        solver: Solver,
        gains: &CartesianGains<M>,
        x0: &Self,
        s: &Self::State,
        w: &Vector<M>,
        t: f64,
        h: f64,
    ) -> Result<Self::State>;
}

impl<const M: usize> CicTask<M> for Vector<M> {
    type State = PhaseState<M>;
    #[inline]
    fn cic_state(x0: &Self, x: &Self, v: &Vector<M>) -> PhaseState<M> {
        PhaseState::new(x.deviation_from(x0), *v)
    }
    #[inline]
    fn cic_pose(x0: &Self, s: &PhaseState<M>) -> Self {
        x0.displaced(&s.pos)
    }
    #[inline]
    fn cic_deviation(_x0: &Self, s: &PhaseState<M>) -> Vector<M> {
        s.pos
    }
    #[inline]
    fn cic_rate(s: &PhaseState<M>) -> Vector<M> {
        s.vel
    }
    #[inline]
    fn cic_stopped(s: &PhaseState<M>) -> PhaseState<M> {
        PhaseState::new(s.pos, Vector::zeros())
    }
    #[inline]
    fn cic_step(
        solver: Solver,
        gains: &CartesianGains<M>,
        _x0: &Self,
        s: &PhaseState<M>,
        w: &Vector<M>,
        t: f64,
        h: f64,
    ) -> Result<PhaseState<M>> {
        let sys = CicSystem {
            gains,
            force: &ConstantForce(*w),
        };
        solver.step(&sys, t, s, h)
    }
}

/// CIC on SE(3) under borrowed gains and a held wrench (the controller's per-cycle model).
struct PoseCicSystem<'a> {
    gains: &'a CartesianGains<6>,
    x0: &'a Pose,
    w: &'a Vector<6>,
}

impl GroupOdeSystem for PoseCicSystem<'_> {
    type Vector = Vector<9>;
    #[inline]
    fn derivative(&self, _t: f64, y: &Vector<9>, rotation: &Matrix<3, 3>) -> Result<(Vector<9>, Vector<3>)> {
        let x = Pose::new(y.fixed_rows::<3>(0).into_owned(), *rotation);
        let v = y.fixed_rows::<6>(3).into_owned();
        let e = x.deviation_from(self.x0);
        let a = cic_acceleration(self.gains, &e, &v, self.w);
        let mut d = Vector::<9>::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&v.fixed_rows::<3>(0));
        d.fixed_rows_mut::<6>(3).copy_from(&a);
        Ok((d, v.fixed_rows::<3>(3).into_owned()))
    }
}

impl CicTask<6> for Pose {
    type State = GroupState<Vector<9>>;
    #[inline]
    fn cic_state(_x0: &Self, x: &Self, v: &Vector<6>) -> Self::State {
        let mut y = Vector::<9>::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(&x.position);
        y.fixed_rows_mut::<6>(3).copy_from(v);
        GroupState {
            y,
            rotation: x.rotation,
        }
    }
    #[inline]
    fn cic_pose(_x0: &Self, s: &Self::State) -> Self {
        Pose::new(s.y.fixed_rows::<3>(0).into_owned(), s.rotation)
    }
    #[inline]
    fn cic_deviation(x0: &Self, s: &Self::State) -> Vector<6> {
        Self::cic_pose(x0, s).deviation_from(x0)
    }
    #[inline]
    fn cic_rate(s: &Self::State) -> Vector<6> {
        s.y.fixed_rows::<6>(3).into_owned()
    }
    #[inline]
    fn cic_stopped(s: &Self::State) -> Self::State {
        let mut out = *s;
        out.y.fixed_rows_mut::<6>(3).fill(0.0);
        out
    }
    #[inline]
    fn cic_step(
        solver: Solver,
        gains: &CartesianGains<6>,
        x0: &Self,
        s: &Self::State,
        w: &Vector<6>,
        t: f64,
        h: f64,
    ) -> Result<Self::State> {
        if w.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "force" });
        }
        solver.step_group(&PoseCicSystem { gains, x0, w }, t, s, h)
    }
}
