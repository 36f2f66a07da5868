//! Task poses and the only arithmetic on them: the deviation of one pose from another, and a
//! pose displaced by a deviation (spec §1, §8).
//!
//! A chain's forward kinematics returns its [`SerialChain::Pose`](super::SerialChain::Pose):
//! a plain vector for position tasks and planar tasks, or a [`Pose`] (position and rotation)
//! for 6-D tasks. The deviation lives in the coordinates whose rate the Jacobian gives
//! (`ė = J θ̇`), which is what stiffness acts on and what the comparison measures.

use super::so3;
use crate::{Matrix, Vector};

/// A task-space pose with an `M`-dimensional deviation.
///
/// Laws: `x0.displaced(&x.deviation_from(&x0)) = x` and
/// `x0.displaced(&e).deviation_from(&x0) = e` (for `e` within the chart, `|rotation| < π`).
pub trait TaskPose<const M: usize>: Copy + core::fmt::Debug + PartialEq {
    /// The pose at the base frame's origin: the zero vector, or the identity placement.
    fn origin() -> Self;

    /// The deviation `e = self ⊖ reference`, `M`-vector (for vectors `self − reference`; for
    /// a [`Pose`] `[p − p₀; log(R R₀ᵀ)^∨]`, base axes) [m, rad].
    fn deviation_from(&self, reference: &Self) -> Vector<M>;

    /// The pose `self ⊕ e` at deviation `e` from `self` (the inverse of
    /// [`TaskPose::deviation_from`]).
    fn displaced(&self, deviation: &Vector<M>) -> Self;

    /// The Euclidean distance of the position parts \[m\] (the whole vector for vector poses).
    fn position_distance(&self, other: &Self) -> f64;

    /// The rotation angle between the orientations, `|log(R Rₒᵀ)|` \[rad\]; 0 for poses with no
    /// orientation.
    fn rotation_distance(&self, _other: &Self) -> f64 {
        0.0
    }

    /// The orientation `base_R_tip` of the pose, if it has one (`None` for vector poses):
    /// what turns a wrench measured on the tip into base axes, and what the tool's weight
    /// is seen from.
    fn rotation(&self) -> Option<Matrix<3, 3>> {
        None
    }
}

impl<const M: usize> TaskPose<M> for Vector<M> {
    #[inline]
    fn origin() -> Self {
        Vector::zeros()
    }
    #[inline(always)]
    fn deviation_from(&self, reference: &Self) -> Vector<M> {
        self - reference
    }
    #[inline(always)]
    fn displaced(&self, deviation: &Vector<M>) -> Self {
        self + deviation
    }
    #[inline]
    fn position_distance(&self, other: &Self) -> f64 {
        (self - other).norm()
    }
}

/// A rigid placement in the base frame: `position` `p` (3-vector, base axes \[m\]) and `rotation`
/// `base_R_tip` (3×3, the tip's axes as columns in base axes, dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin of the frame in base coordinates \[m\].
    pub position: Vector<3>,
    /// Orientation `base_R_frame`.
    pub rotation: Matrix<3, 3>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The base frame itself: zero position, identity rotation.
    #[must_use]
    pub fn identity() -> Self {
        Self {
            position: Vector::zeros(),
            rotation: Matrix::identity(),
        }
    }

    /// A placement from its parts.
    #[must_use]
    pub fn new(position: Vector<3>, rotation: Matrix<3, 3>) -> Self {
        Self { position, rotation }
    }

    /// `self · other`: `other` expressed in `self`'s frame, placed in the base frame.
    #[inline]
    #[must_use]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            position: self.position + self.rotation * other.position,
            rotation: self.rotation * other.rotation,
        }
    }

    /// The inverse placement.
    #[must_use]
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose {
            position: -(rt * self.position),
            rotation: rt,
        }
    }
}

impl TaskPose<6> for Pose {
    fn origin() -> Self {
        Self::identity()
    }
    /// `[p − p₀; log(R R₀ᵀ)^∨]`, base axes [m, rad] (spec §8).
    #[inline]
    fn deviation_from(&self, reference: &Self) -> Vector<6> {
        let dp = self.position - reference.position;
        let dr = so3::log(&(self.rotation * reference.rotation.transpose()));
        Vector::<6>::new(dp[0], dp[1], dp[2], dr[0], dr[1], dr[2])
    }
    /// `(p₀ + e_p, exp([e_r]ₓ) R₀)`.
    #[inline]
    fn displaced(&self, deviation: &Vector<6>) -> Self {
        let dp = Vector::<3>::new(deviation[0], deviation[1], deviation[2]);
        let dr = Vector::<3>::new(deviation[3], deviation[4], deviation[5]);
        Pose {
            position: self.position + dp,
            rotation: so3::exp(&dr) * self.rotation,
        }
    }
    fn position_distance(&self, other: &Self) -> f64 {
        (self.position - other.position).norm()
    }
    fn rotation_distance(&self, other: &Self) -> f64 {
        so3::log(&(self.rotation * other.rotation.transpose())).norm()
    }
    #[inline]
    fn rotation(&self) -> Option<Matrix<3, 3>> {
        Some(self.rotation)
    }
}
