//! Serial-chain kinematics: forward kinematics `X(θ)`, Jacobian `J = ∂X/∂θ`, its time
//! derivative `J̇`, and the geometric stiffness `K_g(θ, F) = ∂(Jᵀ F)/∂θ` (spec §1, §7).
//!
//! A robot is an immutable description implementing [`SerialChain`]; per-call results go into a
//! caller-owned [`KinematicState`]. `N` is the number of joints, `M` the task dimension. All
//! derivatives are exact (closed form or exact recursion over the manipulator Hessian
//! `∂J/∂θₖ`); finite differences appear only in tests, as the check.

mod chain;
mod dynamics;
mod ik;
mod planar;
mod plane;
mod pose;
pub mod so3;
#[cfg(feature = "urdf")]
mod urdf;

pub use chain::{
    sigma_min, sigma_min_above, sigma_min_above_with_factor, AnyChain, Chain, ChainSpec, JointKind,
    JointLimits, JointSpec, MAX_JOINTS, SINGULAR_RATIO,
};
pub use dynamics::{BodyInertia, GRAVITY};
pub use ik::{Elbow, IkError, InverseKinematics, NoInverseKinematics};
pub use planar::{PlanarArm, PlanarPoseArm};
pub use plane::PlanarChain;
pub use pose::{Pose, TaskPose};
#[cfg(feature = "urdf")]
pub use urdf::{
    chain_from_urdf_file, chain_from_urdf_str, ChainSelection, UrdfError, MAX_URDF_DEPTH, MAX_URDF_LENGTH,
};

use crate::{Matrix, Vector};

/// Everything a mapping or impedance law needs at one state `(θ, θ̇, F)`.
///
/// Filled by [`SerialChain::kinematic_state_into`]; all quantities are in the robot's base
/// frame, in the task coordinates of the chain (for [`PlanarArm`]: end-effector position
/// `(x, y)` in metres). `P` is the chain's pose type ([`SerialChain::Pose`]): the `M`-vector
/// itself for position and planar tasks, a [`Pose`] for 6-D tasks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicState<const N: usize, const M: usize, P = Vector<M>> {
    /// End-effector pose `X(θ)` (for vector tasks an `M`-vector \[m\]; for 6-D tasks position
    /// and rotation, base frame).
    pub x: P,
    /// Jacobian `J = ∂X/∂θ`, `M×N` [m/rad].
    pub j: Matrix<M, N>,
    /// `J̇ = Σₖ (∂J/∂θₖ) θ̇ₖ`, `M×N` [m/(rad·s)].
    pub j_dot: Matrix<M, N>,
    /// Geometric stiffness `K_g = ∂(Jᵀ F)/∂θ` with `F` held fixed, `N×N` [N·m/rad]; row `i`
    /// is the torque component, column `k` the joint: `K_g[(i, k)] = ∂(Jᵀ F)ᵢ/∂θₖ`. Symmetric
    /// for a pure force on a position task (the Hessian of `F·X(θ)`); not when moments act
    /// (spec §7).
    pub k_g: Matrix<N, N>,
}

impl<const N: usize, const M: usize, P: TaskPose<M>> Default for KinematicState<N, M, P> {
    fn default() -> Self {
        Self {
            x: P::origin(),
            j: Matrix::zeros(),
            j_dot: Matrix::zeros(),
            k_g: Matrix::zeros(),
        }
    }
}

/// A serial kinematic chain with `N` joints and an `M`-dimensional task.
///
/// Implementors describe the robot only (no state inside). The required methods are the forward
/// kinematics, the Jacobian and the manipulator Hessian; `J̇` and `K_g` follow from the Hessian
/// exactly, and an implementor may override [`SerialChain::kinematic_state_into`] with a faster
/// specialised pass (as [`PlanarArm`] does).
pub trait SerialChain<const N: usize, const M: usize> {
    /// What forward kinematics returns: `Vector<M>` for position and planar tasks, [`Pose`]
    /// for 6-D tasks. All pose arithmetic goes through [`SerialChain::task_error`] and
    /// [`SerialChain::task_compose`].
    type Pose: TaskPose<M>;

    /// Forward kinematics `X(θ)` for joint positions `q` (N-vector, \[rad\] or \[m\] per joint).
    fn forward_kinematics(&self, q: &Vector<N>) -> Self::Pose;

    /// Fills `j` with the Jacobian `∂X/∂θ` at `q` (`M×N`).
    fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<M, N>);

    /// Fills `h[k]` with `∂J/∂θₖ` at `q`, for every joint `k` (N matrices, each `M×N`).
    fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<M, N>; N]);

    /// Normalising constant of [`SerialChain::singularity_measure`]: the measure is
    /// `sqrt(det(J Jᵀ)) / manipulability_scale()`, dimensionless.
    fn manipulability_scale(&self) -> f64;

    /// Task-space deviation `Xₑ` of the pose `x` from the equilibrium pose `x0`, in the
    /// coordinates whose rate the Jacobian gives (`Ẋₑ = J θ̇`): [`TaskPose::deviation_from`],
    /// `x − x0` for vector poses and `[p − p₀; log(R R₀ᵀ)^∨]` for a [`Pose`] (spec §8). LDMM's
    /// quasi-stiffness acts on this deviation, and the comparison with CIC measures it.
    #[inline]
    fn task_error(&self, x: &Self::Pose, x0: &Self::Pose) -> Vector<M> {
        x.deviation_from(x0)
    }

    /// The pose at deviation `xe` from `x0`, the inverse of [`SerialChain::task_error`]
    /// (`task_error(task_compose(x0, xe), x0) = xe`): how a task-space model's state (CIC) is
    /// turned back into a pose, e.g. for inverse kinematics. Default
    /// [`TaskPose::displaced`]; override it together with `task_error`.
    #[inline]
    fn task_compose(&self, x0: &Self::Pose, xe: &Vector<M>) -> Self::Pose {
        x0.displaced(xe)
    }

    /// The Jacobian at `q` (allocating-free twin: [`SerialChain::jacobian_into`]).
    #[must_use]
    fn jacobian(&self, q: &Vector<N>) -> Matrix<M, N> {
        let mut j = Matrix::zeros();
        self.jacobian_into(q, &mut j);
        j
    }

    /// [`SerialChain::kinematic_state_into`] without `K_g` (left as it was in `out`): what a
    /// law that does not read it needs. Default: the full state, with zero force.
    #[inline]
    fn kinematic_state_without_kg_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        out: &mut KinematicState<N, M, Self::Pose>,
    ) {
        self.kinematic_state_into(q, qd, &Vector::zeros(), out);
    }

    /// Fills `out` with `X`, `J`, `J̇` (for joint velocities `qd`) and `K_g` (for the force `f`,
    /// an M-vector in task coordinates \[N\]) at `q`, in one pass.
    fn kinematic_state_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
        out: &mut KinematicState<N, M, Self::Pose>,
    ) {
        let mut h = [Matrix::<M, N>::zeros(); N];
        self.hessian_into(q, &mut h);
        out.x = self.forward_kinematics(q);
        self.jacobian_into(q, &mut out.j);
        out.j_dot = jacobian_dot_from_hessian(&h, qd);
        out.k_g = geometric_stiffness_from_hessian(&h, f);
    }

    /// The kinematic state at `(q, qd, f)` (allocating-free twin:
    /// [`SerialChain::kinematic_state_into`]).
    #[must_use]
    fn kinematic_state(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
    ) -> KinematicState<N, M, Self::Pose> {
        let mut s = KinematicState::default();
        self.kinematic_state_into(q, qd, f, &mut s);
        s
    }

    /// Normalised distance from a singularity, dimensionless, `sqrt(det(J Jᵀ))` divided by
    /// [`SerialChain::manipulability_scale`]. It is zero exactly at a singularity; for the
    /// planar 2R arm it equals `|sin θ₂|`.
    fn singularity_measure(&self, j: &Matrix<M, N>) -> f64 {
        if M == 2 && N == 2 {
            // Square J: sqrt(det(J Jᵀ)) = |det J|, without the square root.
            let det = j[(0, 0)] * j[(1, 1)] - j[(0, 1)] * j[(1, 0)];
            return det.abs() / self.manipulability_scale();
        }
        let jjt = j * j.transpose();
        let det = match M {
            1 => jjt[(0, 0)],
            2 => jjt[(0, 0)] * jjt[(1, 1)] - jjt[(0, 1)] * jjt[(1, 0)],
            // det(J Jᵀ) = Π Lᵢᵢ² for the Cholesky factor L; not positive definite → singular.
            _ => jjt
                .cholesky()
                .map_or(0.0, |c| c.l_dirty().diagonal().iter().map(|d| d * d).product()),
        };
        det.max(0.0).sqrt() / self.manipulability_scale()
    }

    /// The singularity measure where it matters, a cheap lower bound where it does not: the
    /// exact [`SerialChain::singularity_measure`] whenever it is at or below `floor`, otherwise
    /// any value above `floor` that does not exceed it. The joint laws ask only whether the
    /// measure lies below their threshold (or their damping band), so a chain may answer that
    /// question without the full eigenvalue computation. Default: the exact measure.
    #[inline]
    fn singularity_measure_above(&self, j: &Matrix<M, N>, floor: f64) -> f64 {
        let _ = floor;
        self.singularity_measure(j)
    }

    /// [`SerialChain::singularity_measure_above`], and the lower Cholesky factor `L` of
    /// `J Jᵀ` (`M×M`, `L Lᵀ = J Jᵀ`) when the chain computed it on the way, for a null-space
    /// projector to reuse. Default: the measure alone.
    #[inline]
    fn singularity_measure_above_with_gram(
        &self,
        j: &Matrix<M, N>,
        floor: f64,
    ) -> (f64, Option<Matrix<M, M>>) {
        (self.singularity_measure_above(j, floor), None)
    }

    /// [`SerialChain::singularity_measure_above_with_gram`] for a caller that only compares
    /// the measure with `floor` and keeps nothing of it (a solver stage of the joint law): the
    /// same answer, except that where it lies above `floor` the chain may return any value
    /// above `floor` instead (`f64::INFINITY` when it can tell without computing the bound).
    /// The factor is the same. Default: [`SerialChain::singularity_measure_above_with_gram`].
    #[inline]
    fn singularity_clearance_with_gram(&self, j: &Matrix<M, N>, floor: f64) -> (f64, Option<Matrix<M, M>>) {
        self.singularity_measure_above_with_gram(j, floor)
    }

    /// Whether the task pose `x` lies inside the robot's reachable workspace: `Some(false)`
    /// when no joint configuration reaches it, `None` (the default) when the chain does not
    /// know its workspace. The planar arms answer from their annulus
    /// `inner reach ≤ |X| ≤ Σ lᵢ`; a comparison uses it to say when the Cartesian reference
    /// left the workspace, which the joint models then cannot follow.
    #[inline]
    fn reachable(&self, x: &Self::Pose) -> Option<bool> {
        let _ = x;
        None
    }

    /// A quantity whose sign changes only when a configuration crosses a singularity onto
    /// another solution branch, at the Jacobian `j`; `None` (the default) when the chain does
    /// not track branches. The planar 2R arm answers `det J` (its elbow branch); the
    /// controller refuses a step that changes this sign. Must not allocate or panic.
    #[inline]
    fn branch_indicator(&self, j: &Matrix<M, N>) -> Option<f64> {
        let _ = j;
        None
    }
}

/// Forwards every [`SerialChain`] method of a shared handle to the chain it points to, so a
/// law, a comparison or a controller can borrow one robot (`&Chain<7>`) or share ownership of
/// it (`Arc<Chain<7>>`) instead of owning a copy.
macro_rules! forward_serial_chain {
    ($($handle:ty),*) => {$(
        impl<T, const N: usize, const M: usize> SerialChain<N, M> for $handle
        where
            T: SerialChain<N, M> + ?Sized,
        {
            type Pose = T::Pose;
            #[inline(always)]
            fn forward_kinematics(&self, q: &Vector<N>) -> Self::Pose {
                (**self).forward_kinematics(q)
            }
            #[inline(always)]
            fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<M, N>) {
                (**self).jacobian_into(q, j);
            }
            #[inline(always)]
            fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<M, N>; N]) {
                (**self).hessian_into(q, h);
            }
            #[inline(always)]
            fn manipulability_scale(&self) -> f64 {
                (**self).manipulability_scale()
            }
            #[inline(always)]
            fn task_error(&self, x: &Self::Pose, x0: &Self::Pose) -> Vector<M> {
                (**self).task_error(x, x0)
            }
            #[inline(always)]
            fn task_compose(&self, x0: &Self::Pose, xe: &Vector<M>) -> Self::Pose {
                (**self).task_compose(x0, xe)
            }
            #[inline(always)]
            fn jacobian(&self, q: &Vector<N>) -> Matrix<M, N> {
                (**self).jacobian(q)
            }
            #[inline(always)]
            fn kinematic_state_into(
                &self,
                q: &Vector<N>,
                qd: &Vector<N>,
                f: &Vector<M>,
                out: &mut KinematicState<N, M, Self::Pose>,
            ) {
                (**self).kinematic_state_into(q, qd, f, out);
            }
            #[inline(always)]
            fn kinematic_state_without_kg_into(
                &self,
                q: &Vector<N>,
                qd: &Vector<N>,
                out: &mut KinematicState<N, M, Self::Pose>,
            ) {
                (**self).kinematic_state_without_kg_into(q, qd, out);
            }
            #[inline(always)]
            fn kinematic_state(
                &self,
                q: &Vector<N>,
                qd: &Vector<N>,
                f: &Vector<M>,
            ) -> KinematicState<N, M, Self::Pose> {
                (**self).kinematic_state(q, qd, f)
            }
            #[inline(always)]
            fn singularity_measure(&self, j: &Matrix<M, N>) -> f64 {
                (**self).singularity_measure(j)
            }
            #[inline(always)]
            fn singularity_measure_above(&self, j: &Matrix<M, N>, floor: f64) -> f64 {
                (**self).singularity_measure_above(j, floor)
            }
            #[inline(always)]
            fn singularity_measure_above_with_gram(
                &self,
                j: &Matrix<M, N>,
                floor: f64,
            ) -> (f64, Option<Matrix<M, M>>) {
                (**self).singularity_measure_above_with_gram(j, floor)
            }
            #[inline(always)]
            fn singularity_clearance_with_gram(&self, j: &Matrix<M, N>, floor: f64) -> (f64, Option<Matrix<M, M>>) {
                (**self).singularity_clearance_with_gram(j, floor)
            }
            #[inline(always)]
            fn reachable(&self, x: &Self::Pose) -> Option<bool> {
                (**self).reachable(x)
            }
            #[inline(always)]
            fn branch_indicator(&self, j: &Matrix<M, N>) -> Option<f64> {
                (**self).branch_indicator(j)
            }
        }
    )*};
}

forward_serial_chain!(&T, std::sync::Arc<T>);

/// `J̇ = Σₖ (∂J/∂θₖ) θ̇ₖ` from the manipulator Hessian `h` (see [`SerialChain::hessian_into`]).
#[must_use]
pub fn jacobian_dot_from_hessian<const N: usize, const M: usize>(
    h: &[Matrix<M, N>; N],
    qd: &Vector<N>,
) -> Matrix<M, N> {
    let mut jd = Matrix::<M, N>::zeros();
    for (hk, &qdk) in h.iter().zip(qd.iter()) {
        jd += hk * qdk;
    }
    jd
}

/// `K_g[(i, k)] = ∂(Jᵀ F)ᵢ/∂θₖ = Σᵣ Fᵣ ∂J[(r, i)]/∂θₖ`, i.e. column `k` of `K_g` is
/// `(∂J/∂θₖ)ᵀ F` (row = torque component, column = joint), from the manipulator Hessian `h`
/// and the force `f` (M-vector in task coordinates, \[N\] or [N, N·m]); `N×N` [N·m/rad].
/// Symmetric for a pure force on a position task; not when moments act on a 6-D task.
#[must_use]
pub fn geometric_stiffness_from_hessian<const N: usize, const M: usize>(
    h: &[Matrix<M, N>; N],
    f: &Vector<M>,
) -> Matrix<N, N> {
    let mut kg = Matrix::<N, N>::zeros();
    for (k, hk) in h.iter().enumerate() {
        kg.set_column(k, &hk.tr_mul(f));
    }
    kg
}
