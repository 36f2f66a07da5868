//! Exact inverse kinematics, as the controller's CIC mode needs it.
//!
//! [`InverseKinematics`] is a capability only [`Mode::Cic`](super::Mode::Cic) asks for: a
//! controller in CIC mode is built with an inverse-kinematics object
//! ([`ControllerModel::with_inverse_kinematics`](super::ControllerModel::with_inverse_kinematics));
//! joint modes need none and default to [`NoInverseKinematics`].
//! [`PlanarArm<2>`](crate::robot::PlanarArm) implements it in closed form (see
//! `PlanarArm::<2>::inverse_kinematics_elbow`); [`DampedLeastSquares`] serves any serial chain
//! (URDF arms, pose tasks, redundant arms), seeded with the previous command. A solver that cannot answer keeps the default
//! method, which answers [`IkError::Unsupported`]; the controller then refuses the CIC mode at
//! construction.

use crate::robot::SerialChain;
use crate::{Matrix, Vector};

pub use crate::robot::{Elbow, IkError, InverseKinematics, NoInverseKinematics};

/// Default iteration budget of [`DampedLeastSquares`].
pub const DLS_MAX_ITERATIONS: usize = 30;
/// Default tolerance of [`DampedLeastSquares`] on the largest component of the task error
/// [m or rad].
pub const DLS_TOLERANCE: f64 = 1e-12;
/// Default damping `λ²` of [`DampedLeastSquares`] \[m²\].
pub const DLS_DAMPING: f64 = 1e-8;

/// Inverse kinematics of any serial chain by damped least squares (Levenberg–Marquardt form),
/// seeded with the reference configuration — for a controller, its previous command:
///
/// ```text
/// e  = x ⊖ X(θ)                       (SerialChain::task_error, base axes)
/// Δθ = Jᵀ (J Jᵀ + λ² I)⁻¹ e,   θ ← θ + Δθ
/// ```
///
/// until `max |e| ≤ tolerance`. For a pose the error is `[p − p(θ); log(R R(θ)ᵀ)^∨]`, the
/// twist coordinates the geometric Jacobian gives, so each step is a Gauss–Newton step on
/// SE(3). For a redundant arm (`N > M`) the step is the minimum-norm one: the posture moves as
/// little as the task needs. From a seed one control cycle away the solver converges in two or
/// three iterations; a target it cannot reach within `max_iterations` is
/// [`IkError::NotConverged`] with the residual, never a partial answer. Allocation-free and
/// panic-free (a failed factorisation or a non-finite iterate ends the search as not
/// converged).
#[derive(Debug, Clone, PartialEq)]
pub struct DampedLeastSquares<R> {
    robot: R,
    /// Largest number of iterations, `≥ 1`.
    pub max_iterations: usize,
    /// Convergence tolerance on `max |e|` [m or rad], `> 0`.
    pub tolerance: f64,
    /// Damping `λ² ≥ 0` \[m²\] added to `J Jᵀ`; it keeps a step finite near a singularity and
    /// does not move the converged solution.
    pub damping: f64,
}

impl<R> DampedLeastSquares<R> {
    /// A solver for `robot` (owned, borrowed or shared) with the default budget
    /// ([`DLS_MAX_ITERATIONS`]), tolerance ([`DLS_TOLERANCE`]) and damping ([`DLS_DAMPING`]).
    #[must_use]
    pub fn new(robot: R) -> Self {
        Self {
            robot,
            max_iterations: DLS_MAX_ITERATIONS,
            tolerance: DLS_TOLERANCE,
            damping: DLS_DAMPING,
        }
    }

    /// The robot.
    #[must_use]
    pub fn robot(&self) -> &R {
        &self.robot
    }
}

impl<R, const N: usize, const M: usize> InverseKinematics<N, M, R::Pose> for DampedLeastSquares<R>
where
    R: SerialChain<N, M>,
{
    fn inverse_kinematics(&self, x: &R::Pose, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        if reference.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let mut q = *reference;
        let mut j = Matrix::<M, N>::zeros();
        let mut residual = f64::INFINITY;
        let lambda2 = if self.damping.is_finite() {
            self.damping.max(0.0)
        } else {
            0.0
        };
        for it in 0..self.max_iterations.max(1) {
            let e = self.robot.task_error(x, &self.robot.forward_kinematics(&q));
            if e.iter().any(|v| !v.is_finite()) {
                return Err(IkError::NonFinite);
            }
            residual = e.amax();
            if residual <= self.tolerance {
                return Ok(q);
            }
            self.robot.jacobian_into(&q, &mut j);
            let jjt = j * j.transpose() + Matrix::<M, M>::identity() * lambda2;
            let Some(chol) = jjt.cholesky() else {
                return Err(IkError::NotConverged {
                    residual,
                    iterations: it,
                });
            };
            let dq = j.tr_mul(&chol.solve(&e));
            if dq.iter().any(|v| !v.is_finite()) {
                return Err(IkError::NotConverged {
                    residual,
                    iterations: it,
                });
            }
            q += dq;
        }
        let e = self.robot.task_error(x, &self.robot.forward_kinematics(&q));
        let last = e.amax();
        if last <= self.tolerance {
            return Ok(q);
        }
        Err(IkError::NotConverged {
            residual: if last.is_finite() { last } else { residual },
            iterations: self.max_iterations.max(1),
        })
    }
}
