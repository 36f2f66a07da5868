//! The planar arm with `N` revolute joints about parallel (vertical) axes and a 2-D position
//! task — the planar part of the FUM SCARA for `N = 2` (spec §4).

use super::{KinematicState, SerialChain};
use crate::{Error, Matrix, Result, Vector};

/// Planar serial arm of `N` revolute joints, task = end-effector position `(x, y)` \[m\] in the
/// base frame (x along the first link at `θ = 0`, rotations counter-clockwise about z).
///
/// With `φᵢ = θ₁ + … + θᵢ`, `X = Σᵢ lᵢ (cos φᵢ, sin φᵢ)`. Writing
/// `Sₖ = Σ_{i ≥ k} lᵢ (cos φᵢ, sin φᵢ)` (the vector from joint `k` to the tip), the Jacobian
/// column is `Jₖ = (−Sₖ,y, Sₖ,x)` and the Hessian is `∂Jₖ/∂θⱼ = −S_{max(j,k)}`, both exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarArm<const N: usize> {
    link_lengths: [f64; N],
}

impl PlanarArm<2> {
    /// The planar part of the FUM SCARA: `l₁ = 0.4 m`, `l₂ = 0.3 m` (spec §4).
    #[must_use]
    pub const fn fum_scara() -> Self {
        Self {
            link_lengths: [0.4, 0.3],
        }
    }
}

impl<const N: usize> PlanarArm<N> {
    /// An arm with the given link lengths \[m\]; each must be finite and `> 0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `link_lengths`, or `link_lengths[i]` for the first
    /// invalid length (`i` 0-based), otherwise.
    pub fn new(link_lengths: [f64; N]) -> Result<Self> {
        if N == 0 {
            return Err(Error::InvalidParameter {
                field: "link_lengths".into(),
                reason: "an arm needs at least one link".into(),
            });
        }
        for (i, &l) in link_lengths.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(Error::InvalidParameter {
                    field: crate::FieldPath::key("link_lengths").index(i),
                    reason: format!(
                        "link {} has length {l}; every length must be finite and > 0 [m]",
                        i + 1
                    ),
                });
            }
        }
        Ok(Self { link_lengths })
    }

    /// Link lengths `l₁ … l_N` \[m\].
    #[must_use]
    pub fn link_lengths(&self) -> &[f64; N] {
        &self.link_lengths
    }

    /// Outer radius of the reachable workspace, `Σ lᵢ` \[m\].
    #[must_use]
    pub fn reach(&self) -> f64 {
        self.link_lengths.iter().sum()
    }

    /// Inner radius of the reachable workspace, `max(0, 2 max lᵢ − Σ lᵢ)` \[m\] (for `N = 2`:
    /// `|l₁ − l₂|`).
    #[must_use]
    pub fn inner_reach(&self) -> f64 {
        let max = self.link_lengths.iter().cloned().fold(0.0, f64::max);
        (2.0 * max - self.reach()).max(0.0)
    }

    /// Positions of the base, every joint and the tip, `N + 1` points \[m\] (for drawing).
    #[must_use]
    pub fn joint_positions(&self, q: &Vector<N>) -> Vec<[f64; 2]> {
        let mut pts = Vec::with_capacity(N + 1);
        let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
        pts.push([x, y]);
        for i in 0..N {
            phi += q[i];
            x += self.link_lengths[i] * phi.cos();
            y += self.link_lengths[i] * phi.sin();
            pts.push([x, y]);
        }
        pts
    }

    /// Suffix sums `Sₖ` (see the type's docs), one pair of `sin`/`cos` per joint
    /// ([`crate::simd::sin_cos`]).
    #[inline(always)]
    fn suffix_sums(&self, q: &Vector<N>) -> [[f64; 2]; N] {
        let mut s = [[0.0; 2]; N];
        let mut phi = 0.0;
        for i in 0..N {
            phi += q[i];
            // The project's sin/cos, which the batched engine evaluates four lanes at a time
            // with identical results (`crate::simd`).
            let (sn, cs) = crate::simd::sin_cos(phi);
            s[i] = [self.link_lengths[i] * cs, self.link_lengths[i] * sn];
        }
        for i in (0..N.saturating_sub(1)).rev() {
            s[i][0] += s[i + 1][0];
            s[i][1] += s[i + 1][1];
        }
        s
    }
}

impl<const N: usize> SerialChain<N, 2> for PlanarArm<N> {
    type Pose = Vector<2>;

    /// `det J` for two links (its sign is the elbow branch, `sin θ₂`); `None` otherwise.
    #[inline]
    fn branch_indicator(&self, j: &Matrix<2, N>) -> Option<f64> {
        (N == 2).then(|| j[(0, 0)] * j[(1, 1)] - j[(0, 1)] * j[(1, 0)])
    }

    fn forward_kinematics(&self, q: &Vector<N>) -> Vector<2> {
        let s = self.suffix_sums(q);
        Vector::<2>::new(s[0][0], s[0][1])
    }

    fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<2, N>) {
        let s = self.suffix_sums(q);
        for k in 0..N {
            j[(0, k)] = -s[k][1];
            j[(1, k)] = s[k][0];
        }
    }

    fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<2, N>; N]) {
        let s = self.suffix_sums(q);
        for (jj, hj) in h.iter_mut().enumerate() {
            for k in 0..N {
                let m = jj.max(k);
                hj[(0, k)] = -s[m][0];
                hj[(1, k)] = -s[m][1];
            }
        }
    }

    /// `inner_reach ≤ |X| ≤ reach`, to a relative `1e-12`.
    fn reachable(&self, x: &Vector<2>) -> Option<bool> {
        let r = x.norm();
        let tol = 1e-12 * self.reach();
        Some(r <= self.reach() + tol && r + tol >= self.inner_reach())
    }

    fn manipulability_scale(&self) -> f64 {
        if N == 2 {
            self.link_lengths[0] * self.link_lengths[1]
        } else if N == 1 {
            // A 1-link arm cannot span a 2-D task: det(J Jᵀ) is always 0.
            1.0
        } else {
            let l = self.reach();
            l * l / 4.0
        }
    }

    // Always inlined: the laws call it at every stage, and the caller then keeps `out` in registers.
    #[inline(always)]
    fn kinematic_state_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<2>,
        out: &mut KinematicState<N, 2>,
    ) {
        let s = self.suffix_sums(q);
        out.x = Vector::<2>::new(s[0][0], s[0][1]);
        // Prefix sums of θ̇ let J̇ₖ = −Σⱼ θ̇ⱼ S_{max(j,k)} = −(Σ_{j≤k} θ̇ⱼ) Sₖ − Σ_{j>k} θ̇ⱼ Sⱼ.
        let mut tail = [0.0f64; 2]; // Σ_{j>k} θ̇ⱼ Sⱼ, built from the tip down
        let mut head: f64 = qd.iter().sum(); // Σ_{j≤k} θ̇ⱼ, shrinking from k = N−1 down
        for k in (0..N).rev() {
            out.j[(0, k)] = -s[k][1];
            out.j[(1, k)] = s[k][0];
            out.j_dot[(0, k)] = -(head * s[k][0] + tail[0]);
            out.j_dot[(1, k)] = -(head * s[k][1] + tail[1]);
            tail[0] += qd[k] * s[k][0];
            tail[1] += qd[k] * s[k][1];
            head -= qd[k];
        }
        for jj in 0..N {
            for (k, sk) in s.iter().enumerate().skip(jj) {
                let v = -(f[0] * sk[0] + f[1] * sk[1]);
                out.k_g[(jj, k)] = v;
                out.k_g[(k, jj)] = v;
            }
        }
    }
}

/// A planar arm with the planar pose task `(x, y, φ)`: the tip position \[m\] and the
/// orientation of the last link `φ = θ₁ + … + θ_N` \[rad\], base frame. For `N = 3` the task is
/// square. `φ` is an exact SO(2) coordinate, so the analytic and geometric Jacobians coincide
/// (the third row is all ones) and its deviation is the plain difference; a wrench is
/// `(Fx, Fy, τz)` [N, N, N·m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarPoseArm<const N: usize> {
    arm: PlanarArm<N>,
}

impl<const N: usize> PlanarPoseArm<N> {
    /// The pose task of `arm`.
    #[must_use]
    pub const fn new(arm: PlanarArm<N>) -> Self {
        Self { arm }
    }
    /// The underlying arm (its position task).
    #[must_use]
    pub fn arm(&self) -> &PlanarArm<N> {
        &self.arm
    }
}

impl<const N: usize> SerialChain<N, 3> for PlanarPoseArm<N> {
    type Pose = Vector<3>;

    fn forward_kinematics(&self, q: &Vector<N>) -> Vector<3> {
        let s = self.arm.suffix_sums(q);
        Vector::<3>::new(s[0][0], s[0][1], q.sum())
    }

    fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<3, N>) {
        let s = self.arm.suffix_sums(q);
        for k in 0..N {
            j[(0, k)] = -s[k][1];
            j[(1, k)] = s[k][0];
            j[(2, k)] = 1.0;
        }
    }

    fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<3, N>; N]) {
        let s = self.arm.suffix_sums(q);
        for (jj, hj) in h.iter_mut().enumerate() {
            for k in 0..N {
                let m = jj.max(k);
                hj[(0, k)] = -s[m][0];
                hj[(1, k)] = -s[m][1];
                hj[(2, k)] = 0.0;
            }
        }
    }

    /// `l₁ l₂` for three links (`det J = l₁ l₂ sin θ₂`, as for the 2R position task);
    /// otherwise `(Σ lᵢ)² / 4`.
    fn manipulability_scale(&self) -> f64 {
        let l = self.arm.link_lengths();
        if N == 3 {
            l[0] * l[1]
        } else {
            let r = self.arm.reach();
            r * r / 4.0
        }
    }
}
