//! The fixed-step solvers on `Rᴰ × SO(3)`: Runge–Kutta–Munthe-Kaas (spec §8).
//!
//! A system is `ẏ = f(t, y, R)` for a vector part `y` and `Ṙ = [ω(t, y, R)]ₓ R` for a rotation
//! `R`, with `ω` in base axes (a left-trivialised, "spatial" angular velocity). Each solver
//! keeps its Butcher tableau (stage times `cᵢ`, weights `bⱼ`, coefficients `aᵢⱼ`), with the
//! rotation's stages in the Lie algebra:
//!
//! ```text
//! Θᵢ = h Σⱼ aᵢⱼ Kⱼ,   Rᵢ = exp([Θᵢ]ₓ) Rₙ,   Kᵢ = dexp⁻¹(Θᵢ, ωᵢ),   ωᵢ = ω(tₙ + cᵢh, yᵢ, Rᵢ)
//! Rₙ₊₁ = exp([Θ]ₓ) Rₙ  with  Θ = h Σⱼ bⱼ Kⱼ
//! ```
//!
//! and `dexp⁻¹(Θ, ω) = ω − ½ Θ × ω + β(|Θ|) Θ × (Θ × ω)`, `β(θ) = (1 − (θ/2) cot(θ/2))/θ²`, in
//! closed form (series below 1e-3 rad). The new rotation is projected back onto SO(3) by one
//! Newton step of the polar decomposition, so it stays orthonormal to round-off over any number
//! of steps; and each solver keeps its order even when the rotations of different stages do
//! not commute.
//! (Multiplying the stages' exponentials one after the other with the vector tableau — the
//! tempting shortcut — is only second order with ode3's coefficients.)

use super::{OdeState, Solver, Tableau, MAX_STAGES, ODE1, ODE2, ODE3, ODE4, ODE5};
use crate::robot::so3;
use crate::{Error, Matrix, Result, Vector};

/// A state on `Rᴰ × SO(3)`: the vector part `y` and the rotation `R` (`base_R_body`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupState<S> {
    /// The vector part (positions, velocities, angular velocities, …).
    pub y: S,
    /// The rotation, a 3×3 orthonormal matrix.
    pub rotation: Matrix<3, 3>,
}

/// An ODE on `Rᴰ × SO(3)` whose right-hand side may fail.
pub trait GroupOdeSystem {
    /// The vector part's type.
    type Vector: OdeState;
    /// `(ẏ, ω)` at `(t, y, R)`: the vector part's rate and the angular velocity `ω` [rad/s] in
    /// base axes, `Ṙ = [ω]ₓ R`.
    ///
    /// # Errors
    /// Whatever the model reports at this state.
    fn derivative(
        &self,
        t: f64,
        y: &Self::Vector,
        rotation: &Matrix<3, 3>,
    ) -> Result<(Self::Vector, Vector<3>)>;
}

/// `dexp⁻¹(Θ, ω)` on SO(3): the Lie-algebra rate `Θ̇` for which `d/dt exp([Θ]ₓ) R₀ =
/// [ω]ₓ exp([Θ]ₓ) R₀`.
#[inline]
#[must_use]
pub fn dexp_inv(theta: &Vector<3>, omega: &Vector<3>) -> Vector<3> {
    let t2 = theta.norm_squared();
    // β(θ) = 1/12 + θ²/720 + θ⁴/30240 + …
    let beta = if t2 < 1e-6 {
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let t = t2.sqrt();
        let half = 0.5 * t;
        (1.0 - half * half.cos() / half.sin()) / t2
    };
    let c = theta.cross(omega);
    omega - c * 0.5 + theta.cross(&c) * beta
}

impl Solver {
    /// Advances `state` at time `t` by one step `h` \[s\] on `Rᴰ × SO(3)` with this solver's
    /// tableau in Runge–Kutta–Munthe-Kaas form (see the [module docs](self)).
    ///
    /// # Errors
    /// Any error of the system's right-hand side, or [`Error::NonFinite`] when the new state
    /// is not finite.
    pub fn step_group<G: GroupOdeSystem>(
        self,
        sys: &G,
        t: f64,
        state: &GroupState<G::Vector>,
        h: f64,
    ) -> Result<GroupState<G::Vector>> {
        let out = match self {
            Solver::Ode1 => rkmk_step::<G, 1>(&ODE1, sys, t, state, h),
            Solver::Ode2 => rkmk_step::<G, 2>(&ODE2, sys, t, state, h),
            Solver::Ode3 => rkmk_step::<G, 3>(&ODE3, sys, t, state, h),
            Solver::Ode4 => rkmk_step::<G, 4>(&ODE4, sys, t, state, h),
            Solver::Ode5 => rkmk_step::<G, 6>(&ODE5, sys, t, state, h),
        }?;
        if out.y.is_finite() && out.rotation.iter().all(|v| v.is_finite()) {
            Ok(out)
        } else {
            Err(Error::NonFinite { what: "state" })
        }
    }
}

#[inline(always)]
fn rkmk_step<G: GroupOdeSystem, const STAGES: usize>(
    tab: &Tableau,
    sys: &G,
    t: f64,
    state: &GroupState<G::Vector>,
    h: f64,
) -> Result<GroupState<G::Vector>> {
    debug_assert!(STAGES <= MAX_STAGES && STAGES == tab.stages);
    let mut k = [G::Vector::zero(); STAGES];
    let mut kk = [Vector::<3>::zeros(); STAGES];
    let mut y_acc = state.y;
    let mut theta_acc = Vector::<3>::zeros();
    for i in 0..STAGES {
        let mut yi = state.y;
        let mut theta = Vector::<3>::zeros();
        for j in 0..i {
            let a = tab.a[i][j];
            if a != 0.0 {
                yi = yi + k[j] * (h * a);
                theta += kk[j] * (h * a);
            }
        }
        let ri = if i == 0 {
            state.rotation
        } else {
            so3::exp(&theta) * state.rotation
        };
        let (ki, wi) = sys.derivative(super::stage_time(&tab.c, i, t, h), &yi, &ri)?;
        k[i] = ki;
        kk[i] = if i == 0 { wi } else { dexp_inv(&theta, &wi) };
        if tab.b[i] != 0.0 {
            y_acc = y_acc + k[i] * (h * tab.b[i]);
            theta_acc += kk[i] * (h * tab.b[i]);
        }
    }
    let r = so3::exp(&theta_acc) * state.rotation;
    // One Newton step of the polar decomposition, R (3I − RᵀR)/2: it removes the round-off
    // that the products of a long run would otherwise accumulate (its effect is second order
    // in that round-off, so the method's own error is untouched).
    let rotation = r * (Matrix::<3, 3>::identity() * 3.0 - r.transpose() * r) * 0.5;
    Ok(GroupState { y: y_acc, rotation })
}
