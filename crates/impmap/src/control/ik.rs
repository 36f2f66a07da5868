//! Exact inverse kinematics, as the controller's CIC mode needs it.
//!
//! [`InverseKinematics`] is a capability only [`Mode::Cic`](super::Mode::Cic) asks for: a
//! controller in CIC mode is built with an inverse-kinematics object
//! ([`ControllerModel::with_inverse_kinematics`](super::ControllerModel::with_inverse_kinematics));
//! joint modes need none and default to [`NoInverseKinematics`].
//! [`PlanarArm<2>`](crate::robot::PlanarArm) implements it in closed form (see
//! `PlanarArm::<2>::inverse_kinematics_elbow`). A solver that cannot answer keeps the default
//! method, which answers [`IkError::Unsupported`]; the controller then refuses the CIC mode at
//! construction.

use crate::Vector;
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

/// Exact inverse kinematics of a serial chain with `N` joints and an `M`-dimensional task.
pub trait InverseKinematics<const N: usize, const M: usize> {
    /// Joint positions `θ` \[rad\] with `X(θ) = x` (task coordinates in the base frame, \[m\]),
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
    fn inverse_kinematics(&self, x: &Vector<M>, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        let _ = (x, reference);
        Err(IkError::Unsupported)
    }
}

/// The inverse-kinematics object of a controller built without one: every query answers
/// [`IkError::Unsupported`], so a CIC-mode controller is refused at construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoInverseKinematics;

impl<const N: usize, const M: usize> InverseKinematics<N, M> for NoInverseKinematics {}

impl<T: InverseKinematics<N, M> + ?Sized, const N: usize, const M: usize> InverseKinematics<N, M> for &T {
    #[inline(always)]
    fn inverse_kinematics(&self, x: &Vector<M>, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        (**self).inverse_kinematics(x, reference)
    }
}

impl<T: InverseKinematics<N, M> + ?Sized, const N: usize, const M: usize> InverseKinematics<N, M>
    for std::sync::Arc<T>
{
    #[inline(always)]
    fn inverse_kinematics(&self, x: &Vector<M>, reference: &Vector<N>) -> Result<Vector<N>, IkError> {
        (**self).inverse_kinematics(x, reference)
    }
}
