//! Exact inverse kinematics of the planar arm (closed form for two links).

use super::PlanarArm;
use crate::control::ik::{Elbow, IkError, InverseKinematics};
use crate::Vector;
use std::f64::consts::{PI, TAU};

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
