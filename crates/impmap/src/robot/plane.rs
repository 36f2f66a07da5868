//! The planar position task of a spatial chain: the tip's `(x, y)` in the base frame, for a
//! chain whose moving joints all turn about axes parallel to the base `z` axis (a SCARA's
//! horizontal part, or a planar arm read from a URDF). It reduces a [`Chain`] to the paper's
//! 2-D setting, so a URDF planar arm reproduces [`PlanarArm`](super::PlanarArm) exactly.

use super::chain::{Chain, JointKind};
use super::{KinematicState, Pose, SerialChain};
use crate::{Error, Matrix, Result, Vector};

/// Largest `|z_xy|` of a joint axis, and `|J_z|`, `|J_ω,xy|` rows, still taken as planar.
const PLANAR_TOLERANCE: f64 = 1e-9;

/// A [`Chain`] with the planar task `X = (x, y)` \[m\] of its tip, base frame; the wrench is
/// `(Fx, Fy)` \[N\], in the base's x–y plane at the tip.
///
/// Built only for chains whose moving joints are all revolute about axes parallel to the base
/// `z` axis (checked at the chain's reference pose; parallel axes stay parallel at any pose).
/// Its singularity measure is that of the planar arm, `|det J| / (l₁ l₂)` for two joints
/// (`|sin θ₂|`) and `sqrt(det(J Jᵀ)) / ((Σ lᵢ)² / 4)` otherwise, with `lᵢ` the in-plane
/// distances from each joint axis to the next and from the last to the tip.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarChain<const N: usize> {
    chain: Chain<N>,
    link_lengths: [f64; N],
}

impl<const N: usize> PlanarChain<N> {
    /// The planar task of `chain`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `task` when a moving joint is prismatic, or its axis
    /// is not parallel to the base `z` axis, or the tip lies on the first joint's axis.
    pub fn new(chain: Chain<N>) -> Result<Self> {
        let q = *chain.reference();
        let (origins, axes) = chain.joint_frames(&q);
        for (i, (kind, z)) in chain.joint_kinds().iter().zip(axes.iter()).enumerate() {
            let name = chain.joint_names().get(i).map_or("?", String::as_str);
            if *kind != JointKind::Revolute {
                return Err(Error::InvalidParameter {
                    field: "task".into(),
                    reason: format!("the planar task needs revolute joints; joint `{name}` is prismatic"),
                });
            }
            if z[0].abs().max(z[1].abs()) > PLANAR_TOLERANCE {
                return Err(Error::InvalidParameter {
                    field: "task".into(),
                    reason: format!(
                        "the planar task needs every joint axis parallel to the base z axis; joint `{name}` turns about ({:.4}, {:.4}, {:.4})",
                        z[0], z[1], z[2]
                    ),
                });
            }
        }
        let tip: Pose = chain.pose(&q);
        let mut link_lengths = [0.0; N];
        for i in 0..N {
            let next = if i + 1 < N { origins[i + 1] } else { tip.position };
            link_lengths[i] = (next - origins[i]).fixed_rows::<2>(0).norm();
        }
        if link_lengths.iter().sum::<f64>() <= 0.0 {
            return Err(Error::InvalidParameter {
                field: "task".into(),
                reason: "the tip lies on the joint axes, so the planar task has no reach".into(),
            });
        }
        Ok(Self { chain, link_lengths })
    }

    /// The chain.
    #[must_use]
    pub fn chain(&self) -> &Chain<N> {
        &self.chain
    }

    /// In-plane link lengths `l₁ … l_N` \[m\]: from each joint axis to the next, the last to
    /// the tip.
    #[must_use]
    pub fn link_lengths(&self) -> &[f64; N] {
        &self.link_lengths
    }
}

impl<const N: usize> SerialChain<N, 2> for PlanarChain<N> {
    type Pose = Vector<2>;

    fn forward_kinematics(&self, q: &Vector<N>) -> Vector<2> {
        self.chain.pose(q).position.fixed_rows::<2>(0).into_owned()
    }
    fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<2, N>) {
        j.copy_from(&self.chain.jacobian6(q).fixed_rows::<2>(0));
    }
    fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<2, N>; N]) {
        let mut h6 = [Matrix::<6, N>::zeros(); N];
        self.chain.hessian6_into(q, &mut h6);
        for (d, s) in h.iter_mut().zip(h6.iter()) {
            d.copy_from(&s.fixed_rows::<2>(0));
        }
    }
    /// `inner reach ≤ |(x, y) − base axis| ≤ Σ lᵢ`, as for [`PlanarArm`](super::PlanarArm),
    /// about the first joint's axis.
    fn reachable(&self, x: &Vector<2>) -> Option<bool> {
        let (o, _) = self.chain.joint_frames(self.chain.reference());
        let r = (x - o[0].fixed_rows::<2>(0)).norm();
        let reach: f64 = self.link_lengths.iter().sum();
        let max = self.link_lengths.iter().copied().fold(0.0, f64::max);
        let inner = (2.0 * max - reach).max(0.0);
        let tol = 1e-12 * reach;
        Some(r <= reach + tol && r + tol >= inner)
    }

    /// `l₁ l₂` for two joints, else `(Σ lᵢ)² / 4`, as for [`PlanarArm`](super::PlanarArm).
    fn manipulability_scale(&self) -> f64 {
        if N == 2 {
            self.link_lengths[0] * self.link_lengths[1]
        } else {
            let r: f64 = self.link_lengths.iter().sum();
            r * r / 4.0
        }
    }
    #[inline]
    fn kinematic_state_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<2>,
        out: &mut KinematicState<N, 2>,
    ) {
        let mut full = KinematicState::<N, 6, Pose>::default();
        let w = Vector::<6>::new(f[0], f[1], 0.0, 0.0, 0.0, 0.0);
        self.chain.kinematics_into(q, qd, &w, &mut full);
        out.x = full.x.position.fixed_rows::<2>(0).into_owned();
        out.j.copy_from(&full.j.fixed_rows::<2>(0));
        out.j_dot.copy_from(&full.j_dot.fixed_rows::<2>(0));
        out.k_g = full.k_g;
    }
}
