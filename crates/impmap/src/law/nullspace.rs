//! Null-space impedance of redundant arms, `n > m` (spec §9).
//!
//! `Jᵀ M_x J` is `n × n` of rank `m` and cannot be inverted, so every joint law of a redundant
//! arm adds an impedance on the null space of `J`. With the projector `P = I − J⁺J`
//! (`J⁺ = Jᵀ(J Jᵀ)⁻¹`) and null-space gains `M_n`, `D_n`, `K_n`:
//!
//! ```text
//! M_θ = JᵀM_xJ + Pᵀ M_n P        D_θ = (the method's D_θ) + Pᵀ D_n P
//! M_θ θ̈ = (the method's right-hand side) − Pᵀ D_n P θ̇ − Pᵀ K_n P (θ − θ₀)
//! ```
//!
//! `J⁺ᵀPᵀ = 0` and `J⁺ᵀJᵀ = I`, so multiplying the LDMM law by `J⁺ᵀ` removes every null-space
//! term: LDMM's task motion stays exactly CIC whatever the null-space gains; they shape only
//! the self-motion.
//!
//! Near a singularity of `J` itself `(J Jᵀ)⁻¹` blows up, so the pseudo-inverse is damped there:
//! `J⁺ = Jᵀ(J Jᵀ + λ² I)⁻¹` with `λ² = λ²_max (1 − (s/s₀)²)` while the singularity measure `s`
//! is below `s₀`, and `λ = 0` (the exact projector) above it. Damping makes `P` only nearly a
//! projector, so inside that band LDMM is exact only up to `O(λ²)`; a run reports the
//! singularity as usual.

use crate::gains::check_matrix;
use crate::{Error, Matrix, Result, Vector};

/// Validated null-space gains `M_n`, `D_n`, `K_n` (`N×N`): `M_n` symmetric positive definite
/// [kg·m²], `D_n` and `K_n` symmetric positive semi-definite [N·m·s/rad], [N·m/rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullSpaceGains<const N: usize> {
    mass: Matrix<N, N>,
    damping: Matrix<N, N>,
    stiffness: Matrix<N, N>,
    /// `Some(m)` when `M_n = m I`: `P M_n P` is then `(m P) P`, one product instead of two.
    mass_scalar: Option<f64>,
    /// `Some((d, k))` when `D_n = d I` and `K_n = k I`.
    damping_stiffness_scalars: Option<(f64, f64)>,
}

impl<const N: usize> NullSpaceGains<N> {
    /// Gains from full matrices.
    ///
    /// # Errors
    /// [`Error::InvalidGain`] naming `nullspace.mass`, `nullspace.damping` or
    /// `nullspace.stiffness` for a non-finite, non-symmetric, or not (semi-)definite matrix.
    pub fn new(mass: Matrix<N, N>, damping: Matrix<N, N>, stiffness: Matrix<N, N>) -> Result<Self> {
        check_matrix("nullspace.mass", &mass, true)?;
        check_matrix("nullspace.damping", &damping, false)?;
        check_matrix("nullspace.stiffness", &stiffness, false)?;
        Ok(Self {
            mass,
            damping,
            stiffness,
            mass_scalar: scalar_of(&mass),
            damping_stiffness_scalars: scalar_of(&damping).zip(scalar_of(&stiffness)),
        })
    }

    /// The same scalar on every joint: `M_n = m I`, `D_n = d I`, `K_n = k I`.
    ///
    /// # Errors
    /// As [`NullSpaceGains::new`].
    pub fn scalar(mass: f64, damping: f64, stiffness: f64) -> Result<Self> {
        let i = Matrix::<N, N>::identity();
        Self::new(i * mass, i * damping, i * stiffness)
    }

    /// Diagonal gains, one entry per joint.
    ///
    /// # Errors
    /// As [`NullSpaceGains::new`].
    pub fn diagonal(mass: [f64; N], damping: [f64; N], stiffness: [f64; N]) -> Result<Self> {
        let d = |v: [f64; N]| Matrix::<N, N>::from_diagonal(&Vector::<N>::from(v));
        Self::new(d(mass), d(damping), d(stiffness))
    }

    /// `M_n` [kg·m²].
    #[must_use]
    pub fn mass(&self) -> &Matrix<N, N> {
        &self.mass
    }
    /// `D_n` [N·m·s/rad].
    #[must_use]
    pub fn damping(&self) -> &Matrix<N, N> {
        &self.damping
    }
    /// `K_n` [N·m/rad].
    #[must_use]
    pub fn stiffness(&self) -> &Matrix<N, N> {
        &self.stiffness
    }

    /// `Some(m)` when `M_n = m I` [kg·m²], `None` otherwise.
    #[must_use]
    pub fn mass_scalar(&self) -> Option<f64> {
        self.mass_scalar
    }

    /// `Some((d, k))` when `D_n = d I` [N·m·s/rad] and `K_n = k I` [N·m/rad], `None` otherwise.
    #[must_use]
    pub fn damping_stiffness_scalars(&self) -> Option<(f64, f64)> {
        self.damping_stiffness_scalars
    }

    /// `P M_n P` [kg·m²] for a symmetric `N×N` projector `p`.
    #[must_use]
    #[inline]
    pub fn projected_mass(&self, p: &Matrix<N, N>) -> Matrix<N, N> {
        match self.mass_scalar {
            // (p · m I) = m p entry for entry, so this is the general form's value.
            Some(m) => (p * m) * p,
            None => p * self.mass * p,
        }
    }
}

/// `Some(s)` when `a = s I` exactly, `None` otherwise (and for `N = 0`).
fn scalar_of<const N: usize>(a: &Matrix<N, N>) -> Option<f64> {
    let s = if N > 0 { a[(0, 0)] } else { 0.0 };
    let scalar = N > 0 && (0..N).all(|r| (0..N).all(|c| a[(r, c)] == if r == c { s } else { 0.0 }));
    scalar.then_some(s)
}

/// The null-space projector `P = I − J⁺J` of a task Jacobian `j` (`M×N`, `N > M`), with the
/// pseudo-inverse damped by `lambda2 = λ² ≥ 0` (0 for the exact projector). `N×N` and exactly
/// symmetric (computed as `I − YᵀY`, `Y = L⁻¹J`).
///
/// # Errors
/// [`Error::SingularJacobian`] when `J Jᵀ + λ² I` cannot be factored.
pub fn projector<const M: usize, const N: usize>(j: &Matrix<M, N>, lambda2: f64) -> Result<Matrix<N, N>> {
    let jjt = j * j.transpose() + Matrix::<M, M>::identity() * lambda2;
    let chol = jjt.cholesky().ok_or(Error::SingularJacobian)?;
    projector_from_factor(j, chol.l_dirty())
}

/// [`projector`] from the lower Cholesky factor `l` of `J Jᵀ + λ² I` (`M×M`, only its lower
/// triangle is read): `J⁺J = Jᵀ (L Lᵀ)⁻¹ J = Yᵀ Y` with `Y = L⁻¹ J`, one triangular solve, and
/// `P = I − YᵀY` exactly symmetric.
///
/// # Errors
/// [`Error::SingularJacobian`] when `l` has a zero on its diagonal.
pub fn projector_from_factor<const M: usize, const N: usize>(
    j: &Matrix<M, N>,
    l: &Matrix<M, M>,
) -> Result<Matrix<N, N>> {
    let mut y = *j;
    if !l.solve_lower_triangular_mut(&mut y) {
        return Err(Error::SingularJacobian);
    }
    Ok(Matrix::<N, N>::identity() - y.tr_mul(&y))
}

/// The damping `λ²` of [`projector`] at singularity measure `measure`: 0 at and above
/// `band`, rising smoothly to `lambda2_max` at a singularity.
#[must_use]
pub fn damping_for(measure: f64, band: f64, lambda2_max: f64) -> f64 {
    if !damps(measure, band) {
        return 0.0;
    }
    let r = (measure / band).max(0.0);
    lambda2_max * (1.0 - r * r)
}

/// `true` when [`damping_for`] damps at `measure` (below a positive `band`), so that a caller
/// may form `lambda2_max` only then.
#[inline(always)]
pub(crate) fn damps(measure: f64, band: f64) -> bool {
    !(measure.is_nan() || measure >= band || band <= 0.0)
}
