//! Design-time helpers for Cartesian gains (allocation is fine here; call them before the loop).

use crate::gains::check_matrix;
use crate::{Error, Matrix, Result};
use nalgebra::DMatrix;

/// Cartesian damping `D_x` [N·s/m] that gives **every** mode of `M_x Ẍ + D_x Ẋ + K_x X = 0`
/// the damping ratio `zeta`, for full (non-diagonal) symmetric `M_x` \[kg\] (positive definite)
/// and `K_x` [N/m] (positive semi-definite), all `M×M`.
///
/// Per-axis `2ζ√(m k)` is only right when both matrices are diagonal. In general the modes
/// are the solutions of the generalized eigenproblem `K_x v = λ M_x v`: with the Cholesky
/// factor `M_x = L Lᵀ` and the symmetric eigendecomposition `L⁻¹ K_x L⁻ᵀ = Q Λ Qᵀ`, the
/// substitution `X = L⁻ᵀ Q y` decouples the system into `ÿᵢ + 2ζωᵢ ẏᵢ + ωᵢ² yᵢ = 0` with
/// `ωᵢ = √λᵢ` when
///
/// `D_x = L Q diag(2ζ√λᵢ) Qᵀ Lᵀ`,
///
/// which is symmetric positive semi-definite. For diagonal gains it reduces to
/// `diag(2ζ√(mᵢ kᵢ))`. A zero-stiffness mode (`λᵢ = 0`) gets zero damping.
///
/// # Errors
/// [`Error::InvalidGain`] naming `mass` or `stiffness`; [`Error::InvalidParameter`] naming
/// `zeta` unless it is finite and `≥ 0`.
pub fn damping_from_ratio<const M: usize>(
    mass: &Matrix<M, M>,
    stiffness: &Matrix<M, M>,
    zeta: f64,
) -> Result<Matrix<M, M>> {
    check_matrix("mass", mass, true)?;
    check_matrix("stiffness", stiffness, false)?;
    if !(zeta.is_finite() && zeta >= 0.0) {
        return Err(Error::InvalidParameter {
            field: "zeta".into(),
            reason: format!("{zeta} is not a finite damping ratio >= 0"),
        });
    }
    let sym = |a: &Matrix<M, M>| DMatrix::from_column_slice(M, M, ((a + a.transpose()) * 0.5).as_slice());
    let m = sym(mass);
    let k = sym(stiffness);
    let chol = m.cholesky().ok_or(Error::InvalidGain {
        field: "mass".into(),
        problem: crate::GainProblem::NotPositiveDefinite {
            min_eigenvalue: f64::NAN,
        },
    })?;
    let l = chol.l();
    // A = L⁻¹ K L⁻ᵀ, through two triangular solves.
    let l_inv_k = l.solve_lower_triangular(&k).ok_or(Error::SingularMass)?;
    let a = l
        .solve_lower_triangular(&l_inv_k.transpose())
        .ok_or(Error::SingularMass)?;
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let q = &eig.eigenvectors;
    let modal = DMatrix::from_diagonal(&eig.eigenvalues.map(|lambda| 2.0 * zeta * lambda.max(0.0).sqrt()));
    let lq = &l * q;
    let d = &lq * modal * lq.transpose();
    let d = (&d + d.transpose()) * 0.5;
    Ok(Matrix::<M, M>::from_column_slice(d.as_slice()))
}
