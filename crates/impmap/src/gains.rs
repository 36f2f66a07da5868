//! Cartesian impedance gains: the plain triple [`CartesianImpedance`] and its validated form
//! [`CartesianGains`].

use crate::error::FieldPath;
use crate::{Error, GainProblem, Matrix, Result};

/// Relative tolerance of the symmetry check: `|A - Aᵀ| ≤ SYMMETRY_TOL · max(1, max |A|)`.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// A desired Cartesian impedance `(M_x, D_x, K_x)`, each `M×M` in task coordinates of the
/// base frame. Units for a position task: mass \[kg\], damping [N·s/m], stiffness [N/m].
///
/// This is plain data (no checks); laws and controllers take a [`CartesianGains`], which is
/// built from it by validation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianImpedance<const M: usize> {
    /// Desired mass `M_x`, `M×M` \[kg\].
    pub mass: Matrix<M, M>,
    /// Desired damping `D_x`, `M×M` [N·s/m].
    pub damping: Matrix<M, M>,
    /// Desired stiffness `K_x`, `M×M` [N/m].
    pub stiffness: Matrix<M, M>,
}

impl<const M: usize> CartesianImpedance<M> {
    /// Diagonal gains from per-axis values `mass[i]` \[kg\], `damping[i]` [N·s/m],
    /// `stiffness[i]` [N/m].
    #[must_use]
    pub fn diagonal(mass: [f64; M], damping: [f64; M], stiffness: [f64; M]) -> Self {
        Self {
            mass: Matrix::from_diagonal(&mass.into()),
            damping: Matrix::from_diagonal(&damping.into()),
            stiffness: Matrix::from_diagonal(&stiffness.into()),
        }
    }
}

/// Validated Cartesian gains: `M_x` symmetric positive definite, `D_x` and `K_x` symmetric
/// positive semi-definite, all finite. Also holds `M_x⁻¹`, computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianGains<const M: usize> {
    imp: CartesianImpedance<M>,
    mass_inv: Matrix<M, M>,
}

impl<const M: usize> CartesianGains<M> {
    /// Validates `imp`.
    ///
    /// # Errors
    /// [`Error::InvalidGain`] naming `mass`, `damping` or `stiffness` and the problem.
    pub fn new(imp: CartesianImpedance<M>) -> Result<Self> {
        check_matrix("mass", &imp.mass, true)?;
        check_matrix("damping", &imp.damping, false)?;
        check_matrix("stiffness", &imp.stiffness, false)?;
        let mass_inv = imp
            .mass
            .cholesky()
            .map(|c| c.inverse())
            .ok_or(Error::InvalidGain {
                field: "mass".into(),
                problem: GainProblem::NotPositiveDefinite {
                    min_eigenvalue: min_eigenvalue(&imp.mass),
                },
            })?;
        Ok(Self { imp, mass_inv })
    }

    /// Diagonal gains, validated (see [`CartesianImpedance::diagonal`]).
    ///
    /// # Errors
    /// As [`CartesianGains::new`].
    pub fn diagonal(mass: [f64; M], damping: [f64; M], stiffness: [f64; M]) -> Result<Self> {
        Self::new(CartesianImpedance::diagonal(mass, damping, stiffness))
    }

    /// Moves every gain the fraction `beta` (clamped to `[0, 1]`) of the way toward `target`:
    /// `G ← G + beta (G_target − G)` for `M_x`, `D_x` and `K_x`. The result is a convex
    /// combination of two valid gains, hence valid, so no eigenvalue check is repeated;
    /// `M_x⁻¹` is refactored by a stack Cholesky. Allocates nothing (for gain blending inside a
    /// control loop). Should rounding ever defeat the factorisation, the gains snap to `target`.
    pub fn blend_toward(&mut self, target: &CartesianGains<M>, beta: f64) {
        let beta = if beta.is_nan() { 1.0 } else { beta.clamp(0.0, 1.0) };
        let (a, t) = (&mut self.imp, &target.imp);
        a.mass += (t.mass - a.mass) * beta;
        a.damping += (t.damping - a.damping) * beta;
        a.stiffness += (t.stiffness - a.stiffness) * beta;
        match a.mass.cholesky() {
            Some(c) => self.mass_inv = c.inverse(),
            None => *self = *target,
        }
    }

    /// The gains as a plain triple.
    #[must_use]
    pub fn impedance(&self) -> &CartesianImpedance<M> {
        &self.imp
    }
    /// `M_x` \[kg\].
    #[must_use]
    pub fn mass(&self) -> &Matrix<M, M> {
        &self.imp.mass
    }
    /// `D_x` [N·s/m].
    #[must_use]
    pub fn damping(&self) -> &Matrix<M, M> {
        &self.imp.damping
    }
    /// `K_x` [N/m].
    #[must_use]
    pub fn stiffness(&self) -> &Matrix<M, M> {
        &self.imp.stiffness
    }
    /// `M_x⁻¹` [1/kg].
    #[must_use]
    pub fn mass_inverse(&self) -> &Matrix<M, M> {
        &self.mass_inv
    }
}

fn min_eigenvalue<const M: usize>(a: &Matrix<M, M>) -> f64 {
    // Construction-time only: a dynamic copy reaches nalgebra's symmetric eigen-solver,
    // which const-generic dimensions cannot name.
    let sym = (a + a.transpose()) * 0.5;
    let dynamic = nalgebra::DMatrix::from_column_slice(M, M, sym.as_slice());
    dynamic.symmetric_eigenvalues().min()
}

/// Checks finiteness, symmetry and definiteness of one gain matrix.
///
/// # Errors
/// [`Error::InvalidGain`] with `field` (a dotted path, see [`FieldPath::parse`]) and the
/// first problem found; a non-finite element is named by its row and column
/// (`mass[0][1]`).
pub fn check_matrix<const M: usize>(field: &'static str, a: &Matrix<M, M>, definite: bool) -> Result<()> {
    let field = FieldPath::parse(field);
    // Column-major storage: element `k` is row `k % M`, column `k / M`.
    if let Some(k) = a.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidGain {
            field: field.index(k % M).index(k / M),
            problem: GainProblem::NonFinite,
        });
    }
    let scale = a.amax().max(1.0);
    let asym = (a - a.transpose()).amax();
    if asym > SYMMETRY_TOL * scale {
        return Err(Error::InvalidGain {
            field,
            problem: GainProblem::NotSymmetric { asymmetry: asym },
        });
    }
    let min = min_eigenvalue(a);
    if definite && min <= 0.0 {
        return Err(Error::InvalidGain {
            field,
            problem: GainProblem::NotPositiveDefinite { min_eigenvalue: min },
        });
    }
    if !definite && min < -SYMMETRY_TOL * scale {
        return Err(Error::InvalidGain {
            field,
            problem: GainProblem::Indefinite { min_eigenvalue: min },
        });
    }
    Ok(())
}
