//! Cartesian impedance on SE(3), the reference of 6-D pose tasks (spec §8):
//!
//! ```text
//! M_x v̇ + D_x v + K_x e(p, R) = w,    ṗ = v_lin,    Ṙ = [ω]ₓ R,    v = [ṗ; ω]
//! e(p, R) = [p − p₀; log(R R₀ᵀ)^∨]
//! ```
//!
//! with the twist `v` and the wrench `w = [f; m]` in base axes at the tip origin. The state is
//! the position and twist (the vector part) and the rotation, integrated on the group by
//! [`Solver::step_group`](crate::integrate::Solver::step_group) — never as a vector of angles.

use crate::force::ForceInput;
use crate::integrate::so3::{GroupOdeSystem, GroupState};
use crate::robot::{Pose, TaskPose};
use crate::{CartesianGains, Error, Matrix, Result, Vector};

/// The state of [`CicPoseLaw`]: `y = [p; v]` (position \[m\], then the twist `[ṗ; ω]` [m/s,
/// rad/s], base axes) and the rotation `base_R_tip`.
pub type PoseState = GroupState<Vector<9>>;

/// CIC on SE(3) about the equilibrium pose `x0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CicPoseLaw {
    gains: CartesianGains<6>,
    x0: Pose,
}

impl CicPoseLaw {
    /// The law with validated 6×6 gains (`[linear; angular]` blocks: [kg, kg·m²], [N·s/m,
    /// N·m·s/rad], [N/m, N·m/rad]) about the pose `x0`.
    #[must_use]
    pub fn new(gains: CartesianGains<6>, x0: Pose) -> Self {
        Self { gains, x0 }
    }

    /// The gains.
    #[must_use]
    pub fn gains(&self) -> &CartesianGains<6> {
        &self.gains
    }

    /// The equilibrium pose.
    #[must_use]
    pub fn equilibrium(&self) -> &Pose {
        &self.x0
    }

    /// The state at rest at the equilibrium.
    #[must_use]
    pub fn rest(&self) -> PoseState {
        let p = self.x0.position;
        GroupState {
            y: Vector::<9>::from_column_slice(&[p[0], p[1], p[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            rotation: self.x0.rotation,
        }
    }

    /// The pose of a state.
    #[must_use]
    pub fn pose(state: &PoseState) -> Pose {
        Pose::new(state.y.fixed_rows::<3>(0).into_owned(), state.rotation)
    }

    /// The twist `v = [ṗ; ω]` of a state [m/s, rad/s].
    #[must_use]
    pub fn twist(state: &PoseState) -> Vector<6> {
        state.y.fixed_rows::<6>(3).into_owned()
    }

    /// `v̇ = M_x⁻¹ (w − D_x v − K_x e)` at pose `x` and twist `v` under the wrench `w`.
    #[inline]
    #[must_use]
    pub fn acceleration(&self, x: &Pose, v: &Vector<6>, w: &Vector<6>) -> Vector<6> {
        let e = x.deviation_from(&self.x0);
        self.gains.mass_inverse() * (w - self.gains.damping() * v - self.gains.stiffness() * e)
    }

    /// Binds the law to a wrench input, giving an ODE on `R⁹ × SO(3)`.
    #[must_use]
    pub fn driven_by<'a, F: ForceInput<6>>(&'a self, force: &'a F) -> DrivenPose<'a, F> {
        DrivenPose { law: self, force }
    }
}

/// [`CicPoseLaw`] bound to a wrench input: a [`GroupOdeSystem`].
#[derive(Debug, Clone, Copy)]
pub struct DrivenPose<'a, F> {
    /// The law.
    pub law: &'a CicPoseLaw,
    /// The wrench input `w(t)` [N, N·m], base axes.
    pub force: &'a F,
}

impl<F: ForceInput<6>> GroupOdeSystem for DrivenPose<'_, F> {
    type Vector = Vector<9>;
    #[inline]
    fn derivative(&self, t: f64, y: &Vector<9>, rotation: &Matrix<3, 3>) -> Result<(Vector<9>, Vector<3>)> {
        let w = self.force.force(t);
        if w.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "force" });
        }
        let x = Pose::new(y.fixed_rows::<3>(0).into_owned(), *rotation);
        let v = y.fixed_rows::<6>(3).into_owned();
        let a = self.law.acceleration(&x, &v, &w);
        let mut d = Vector::<9>::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&v.fixed_rows::<3>(0));
        d.fixed_rows_mut::<6>(3).copy_from(&a);
        Ok((d, v.fixed_rows::<3>(3).into_owned()))
    }
}
