//! The three mapping methods between Cartesian and joint impedance (spec §3): Salisbury's
//! (SMM), Chen & Kao's conservative congruence transformation (CCT) and the large-displacement
//! mapping method (LDMM), in both directions, plus SMM's parallel-robot form.
//!
//! All functions are pure algebra over a [`KinematicState`] evaluated at the current
//! `(θ, θ̇, F)`; they allocate nothing.

use crate::robot::KinematicState;
use crate::{CartesianImpedance, Error, Matrix, Result};
use std::fmt;

/// A mapping method (spec §3). The names are the ones used in scenario files, on the command
/// line and in output column names (`smm`, `cct`, `ldmm`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Method {
    /// Salisbury: `K_θ = Jᵀ K_x J`, `D_θ = Jᵀ D_x J`, `M_θ = Jᵀ M_x J`.
    Smm,
    /// Chen & Kao: `K_θ = Jᵀ K_x J + K_g(θ, F)`, damping and mass as SMM.
    Cct,
    /// Large-displacement: `K'_θ = Jᵀ K_x` (acting on `X(θ) − X₀`),
    /// `D_θ = Jᵀ D_x J + Jᵀ M_x J̇`, `M_θ = Jᵀ M_x J`.
    Ldmm,
}

impl Method {
    /// All methods, in the order SMM, CCT, LDMM.
    pub const ALL: [Method; 3] = [Method::Smm, Method::Cct, Method::Ldmm];

    /// Upper-case label, as in the paper (`"SMM"`, `"CCT"`, `"LDMM"`).
    #[must_use]
    pub const fn label(self) -> &'static str {
        match self {
            Method::Smm => "SMM",
            Method::Cct => "CCT",
            Method::Ldmm => "LDMM",
        }
    }

    /// Lower-case name, as in files and flags (`"smm"`, `"cct"`, `"ldmm"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Method::Smm => "smm",
            Method::Cct => "cct",
            Method::Ldmm => "ldmm",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// The joint-space stiffness term of a method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointStiffness<const N: usize, const M: usize> {
    /// SMM and CCT: `K_θ`, `N×N` [N·m/rad], multiplying `θ − θ₀`.
    Joint(Matrix<N, N>),
    /// LDMM: the quasi-stiffness `K'_θ = Jᵀ K_x`, `N×M` \[N\], multiplying `X(θ) − X₀` \[m\].
    Quasi(Matrix<N, M>),
}

impl<const N: usize, const M: usize> JointStiffness<N, M> {
    /// The matrix's elements in column-major order (`N·N` for `Joint`, `N·M` for `Quasi`).
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        match self {
            JointStiffness::Joint(k) => k.as_slice(),
            JointStiffness::Quasi(k) => k.as_slice(),
        }
    }
}

/// A joint-space impedance `(M_θ, D_θ, K_θ or K'_θ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointImpedance<const N: usize, const M: usize> {
    /// Joint-space mass `M_θ = Jᵀ M_x J`, `N×N`, symmetric [kg·m²].
    pub mass: Matrix<N, N>,
    /// Joint-space damping `D_θ`, `N×N` [N·m·s/rad]; not symmetric under LDMM.
    pub damping: Matrix<N, N>,
    /// Joint stiffness (SMM, CCT) or quasi-stiffness (LDMM).
    pub stiffness: JointStiffness<N, M>,
}

/// Maps a Cartesian impedance to joint space with `method`, at the state whose kinematics are
/// `kin` (`J`, `J̇` and `K_g` are read from it; `K_g` must have been computed for the force
/// acting at that instant).
#[must_use]
pub fn map_to_joint<const N: usize, const M: usize, P>(
    method: Method,
    kin: &KinematicState<N, M, P>,
    cart: &CartesianImpedance<M>,
) -> JointImpedance<N, M> {
    let j = &kin.j;
    let jt = j.transpose();
    let mass = jt * cart.mass * j;
    let mut damping = jt * cart.damping * j;
    let stiffness = match method {
        Method::Smm => JointStiffness::Joint(jt * cart.stiffness * j),
        Method::Cct => JointStiffness::Joint(jt * cart.stiffness * j + kin.k_g),
        Method::Ldmm => {
            damping += jt * cart.mass * kin.j_dot;
            JointStiffness::Quasi(jt * cart.stiffness)
        }
    };
    JointImpedance {
        mass,
        damping,
        stiffness,
    }
}

/// Maps a joint impedance back to Cartesian space with `method` (spec §3, joint → Cartesian);
/// `J` must be square and invertible.
///
/// # Errors
/// [`Error::SingularJacobian`] when `J` cannot be inverted; [`Error::StiffnessKind`] when
/// `joint.stiffness` is not the variant `method` produces.
pub fn map_to_cartesian<const D: usize, P>(
    method: Method,
    kin: &KinematicState<D, D, P>,
    joint: &JointImpedance<D, D>,
) -> Result<CartesianImpedance<D>> {
    let j_inv = kin.j.try_inverse().ok_or(Error::SingularJacobian)?;
    let j_inv_t = j_inv.transpose();
    let mass = j_inv_t * joint.mass * j_inv;
    let (damping, stiffness) = match (method, &joint.stiffness) {
        (Method::Smm, JointStiffness::Joint(k)) => (j_inv_t * joint.damping * j_inv, j_inv_t * k * j_inv),
        (Method::Cct, JointStiffness::Joint(k)) => {
            (j_inv_t * joint.damping * j_inv, j_inv_t * (k - kin.k_g) * j_inv)
        }
        (Method::Ldmm, JointStiffness::Quasi(k)) => (
            j_inv_t * (joint.damping - joint.mass * j_inv * kin.j_dot) * j_inv,
            j_inv_t * k,
        ),
        (Method::Ldmm, _) => {
            return Err(Error::StiffnessKind {
                method: method.label(),
                expected: "quasi (Jᵀ K_x)",
            })
        }
        (_, _) => {
            return Err(Error::StiffnessKind {
                method: method.label(),
                expected: "joint (K_θ)",
            })
        }
    };
    Ok(CartesianImpedance {
        mass,
        damping,
        stiffness,
    })
}

/// SMM for a parallel robot whose Jacobian maps the other way, `θ̇ = J_p Ẋ` (`J_p` square):
/// `K_θ = J_p⁻ᵀ K_x J_p⁻¹`, and likewise for damping and mass.
///
/// # Errors
/// [`Error::SingularJacobian`] when `J_p` cannot be inverted.
pub fn smm_parallel_to_joint<const D: usize>(
    j_parallel: &Matrix<D, D>,
    cart: &CartesianImpedance<D>,
) -> Result<JointImpedance<D, D>> {
    let inv = j_parallel.try_inverse().ok_or(Error::SingularJacobian)?;
    let inv_t = inv.transpose();
    Ok(JointImpedance {
        mass: inv_t * cart.mass * inv,
        damping: inv_t * cart.damping * inv,
        stiffness: JointStiffness::Joint(inv_t * cart.stiffness * inv),
    })
}

/// Inverse of [`smm_parallel_to_joint`]: `K_x = J_pᵀ K_θ J_p`, and likewise for damping and
/// mass.
///
/// # Errors
/// [`Error::StiffnessKind`] when `joint.stiffness` is a quasi-stiffness.
pub fn smm_parallel_to_cartesian<const D: usize>(
    j_parallel: &Matrix<D, D>,
    joint: &JointImpedance<D, D>,
) -> Result<CartesianImpedance<D>> {
    let JointStiffness::Joint(k) = &joint.stiffness else {
        return Err(Error::StiffnessKind {
            method: Method::Smm.label(),
            expected: "joint (K_θ)",
        });
    };
    let jt = j_parallel.transpose();
    Ok(CartesianImpedance {
        mass: jt * joint.mass * j_parallel,
        damping: jt * joint.damping * j_parallel,
        stiffness: jt * k * j_parallel,
    })
}
