//! Inverse kinematics as a capability of a robot: the [`InverseKinematics`] trait that the
//! controller's CIC mode asks for, its errors ([`IkError`]), the planar arm's elbow branches
//! ([`Elbow`]), and the planar 2R arm's exact closed form. The iterative solver for any serial
//! chain, damped least squares, is the controller's (`control::ik`).

use super::PlanarArm;
use crate::Vector;
use std::f64::consts::{PI, TAU};
use std::fmt;

/// Why an inverse-kinematics query has no answer. Plain data: producing one allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkError {
    /// The target is outside the reachable workspace. For the planar 2R arm `radius` is the
    /// target's distance from the base \[m\] and `[inner, outer]` the reachable annulus \[m\].
    Unreachable {
        /// Distance of the target from the base \[m\].
        radius: f64,
        /// Inner radius of the workspace \[m\].
        inner: f64,
        /// Outer radius of the workspace \[m\].
        outer: f64,
    },
    /// The target or the reference configuration is not finite.
    NonFinite,
    /// This robot has no inverse-kinematics solver.
    Unsupported,
    /// An iterative solver ([`DampedLeastSquares`](crate::control::ik::DampedLeastSquares)) stopped after its iteration budget with
    /// the task error still above its tolerance.
    NotConverged {
        /// Largest component of the remaining task error `x ⊖ X(θ)` [m or rad].
        residual: f64,
        /// Iterations taken.
        iterations: usize,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IkError::Unreachable { radius, inner, outer } => write!(
                f,
                "target at distance {radius:.6} m is outside the workspace [{inner:.6}, {outer:.6}] m"
            ),
            IkError::NonFinite => f.write_str("target or reference configuration is not finite"),
            IkError::Unsupported => f.write_str("this robot has no inverse kinematics"),
            IkError::NotConverged { residual, iterations } => write!(
                f,
                "inverse kinematics did not converge: task error {residual:.3e} after {iterations} iterations"
            ),
        }
    }
}

impl std::error::Error for IkError {}

/// Elbow branch of a planar 2R arm: the sign of `sin θ₂` (`θ₂` the elbow angle, measured
/// counter-clockwise from the first link's direction to the second's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Elbow {
    /// `sin θ₂ ≥ 0`, i.e. `θ₂ ∈ [0, π]` (the FUM SCARA's equilibrium `θ₂ = +90°` is here).
    Positive,
    /// `sin θ₂ < 0`, i.e. `θ₂ ∈ (−π, 0)`.
    Negative,
}

impl Elbow {
    /// The branch of the configuration whose elbow angle is `theta2` \[rad\].
    #[must_use]
    pub fn of_angle(theta2: f64) -> Self {
        if theta2.sin() >= 0.0 {
            Elbow::Positive
        } else {
            Elbow::Negative
        }
    }
}

/// Inverse kinematics of a serial chain with `N` joints and an `M`-dimensional task whose pose
/// type is `P` (`Vector<M>` for position and planar tasks, [`Pose`](crate::robot::Pose) for
/// 6-D tasks; see [`SerialChain::Pose`](super::SerialChain::Pose)).
pub trait InverseKinematics<const N: usize, const M: usize, P = Vector<M>> {
    /// Joint positions `θ` \[rad\] with `X(θ) = x` (task pose in the base frame, \[m\] and rotation),
    /// on the same solution branch as `reference` and with every revolute angle chosen as
    /// the representative (modulo `2π`) nearest to the corresponding angle of `reference`.
    ///
    /// Must not allocate, lock or panic: the controller calls it once per cycle with the
    /// previous command as `reference`, so consecutive commands never jump by `2π` and never
    /// switch branch.
    ///
    /// # Errors
    /// [`IkError::Unreachable`] outside the workspace, [`IkError::NonFinite`] for non-finite
    /// inputs; the default implementation answers [`IkError::Unsupported`].
    fn inverse_kinematics(&self, x: &P, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        let _ = (x, reference);
        Err(IkError::Unsupported)
    }
}

/// The inverse-kinematics object of a controller built without one: every query answers
/// [`IkError::Unsupported`], so a CIC-mode controller is refused at construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoInverseKinematics;

impl<const N: usize, const M: usize, P> InverseKinematics<N, M, P> for NoInverseKinematics {}

impl<T: InverseKinematics<N, M, P> + ?Sized, const N: usize, const M: usize, P> InverseKinematics<N, M, P>
    for &T
{
    #[inline(always)]
    fn inverse_kinematics(&self, x: &P, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        (**self).inverse_kinematics(x, reference)
    }
}

impl<T: InverseKinematics<N, M, P> + ?Sized, const N: usize, const M: usize, P> InverseKinematics<N, M, P>
    for std::sync::Arc<T>
{
    #[inline(always)]
    fn inverse_kinematics(&self, x: &P, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        (**self).inverse_kinematics(x, reference)
    }
}

impl PlanarArm<2> {
    /// Closed-form inverse kinematics of the 2R arm: the joint positions `(θ₁, θ₂)` \[rad\]
    /// whose end-effector position is `x` (base frame \[m\]), on the given elbow branch, with
    /// `θ₁ ∈ (−π, π]` and `θ₂ ∈ [0, π]` (positive elbow) or `(−π, 0)` (negative elbow).
    ///
    /// With `r² = x² + y²`, `cos θ₂ = (r² − l₁² − l₂²)/(2 l₁ l₂)`, `sin θ₂ = ±√(1 − cos² θ₂)`
    /// and `θ₁ = atan2(y (l₁ + l₂ c₂) − x l₂ s₂, x (l₁ + l₂ c₂) + y l₂ s₂)`. Exact up to
    /// rounding: `X(IK(x)) = x` to a few ulps of the link lengths. On the workspace boundary
    /// (`|cos θ₂| = 1`) the arm is singular and both branches coincide.
    ///
    /// # Errors
    /// [`IkError::Unreachable`] when `r ∉ [|l₁ − l₂|, l₁ + l₂]`; [`IkError::NonFinite`] for a
    /// non-finite `x`.
    pub fn inverse_kinematics_elbow(&self, x: &Vector<2>, elbow: Elbow) -> Result<Vector<2>, IkError> {
        let (px, py) = (x[0], x[1]);
        if !(px.is_finite() && py.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let [l1, l2] = *self.link_lengths();
        let r2 = px * px + py * py;
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&c2) {
            return Err(IkError::Unreachable {
                radius: r2.sqrt(),
                inner: (l1 - l2).abs(),
                outer: l1 + l2,
            });
        }
        let s_abs = (1.0 - c2 * c2).max(0.0).sqrt();
        let s2 = match elbow {
            Elbow::Positive => s_abs,
            Elbow::Negative => -s_abs,
        };
        let theta2 = s2.atan2(c2);
        // X = R(θ₁) (l₁ + l₂ c₂, l₂ s₂): rotate the target back by the elbow-frame angle.
        let (a, b) = (l1 + l2 * c2, l2 * s2);
        let theta1 = (py * a - px * b).atan2(px * a + py * b);
        Ok(Vector::<2>::new(theta1, theta2))
    }
}

/// The representative of `angle` modulo `2π` nearest to `reference` [rad].
fn nearest_turn(angle: f64, reference: f64) -> f64 {
    let turns = ((reference - angle + PI) / TAU).floor();
    angle + turns * TAU
}

/// Closed form for two links (see [`PlanarArm::inverse_kinematics_elbow`]); arms with any
/// other number of links answer [`IkError::Unsupported`].
impl<const N: usize> InverseKinematics<N, 2> for PlanarArm<N> {
    fn inverse_kinematics(&self, x: &Vector<2>, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        if N != 2 {
            return Err(IkError::Unsupported);
        }
        if reference.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let l = self.link_lengths();
        let arm = PlanarArm::<2>::new([l[0], l[1]]).map_err(|_| IkError::Unsupported)?;
        let q = arm.inverse_kinematics_elbow(x, Elbow::of_angle(reference[1]))?;
        let mut out = Vector::<N>::zeros();
        out[0] = nearest_turn(q[0], reference[0]);
        out[1] = nearest_turn(q[1], reference[1]);
        Ok(out)
    }
}
