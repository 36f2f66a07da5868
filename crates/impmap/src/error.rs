//! Typed errors of the core library.
//!
//! Every fallible constructor and every step of an integrator returns [`Error`]. The variants
//! raised inside a hot loop ([`Error::Singular`], [`Error::NonFinite`],
//! [`Error::SingularMass`]) carry only plain numbers, so producing them allocates nothing.
//! Validation errors name the offending field by its [`FieldPath`] (`sensor.cutoff_hz`,
//! `limits.max_velocity[1]`), which front ends map to their own names.

use std::fmt;

mod path;
pub use path::{FieldPath, Segment};

/// What is wrong with a gain matrix (see [`Error::InvalidGain`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GainProblem {
    /// An element is NaN or infinite.
    NonFinite,
    /// `max |A - Aᵀ|` exceeds the tolerance; the value is that maximum.
    NotSymmetric {
        /// Largest absolute difference between `A[(i, j)]` and `A[(j, i)]`.
        asymmetry: f64,
    },
    /// The matrix must be positive definite (the mass); the value is its smallest eigenvalue.
    NotPositiveDefinite {
        /// Smallest eigenvalue of the symmetric part.
        min_eigenvalue: f64,
    },
    /// The matrix must be positive semi-definite (damping, stiffness); the value is its
    /// smallest eigenvalue, which is negative.
    Indefinite {
        /// Smallest eigenvalue of the symmetric part.
        min_eigenvalue: f64,
    },
}

impl fmt::Display for GainProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GainProblem::NonFinite => write!(f, "has a non-finite element (NaN or infinity)"),
            GainProblem::NotSymmetric { asymmetry } => write!(
                f,
                "is not symmetric (max |A - Aᵀ| = {asymmetry:.3e}); use a symmetric matrix"
            ),
            GainProblem::NotPositiveDefinite { min_eigenvalue } => write!(
                f,
                "is not positive definite (smallest eigenvalue {min_eigenvalue:.6e}); every eigenvalue must be > 0"
            ),
            GainProblem::Indefinite { min_eigenvalue } => write!(
                f,
                "is indefinite (smallest eigenvalue {min_eigenvalue:.6e}); every eigenvalue must be >= 0"
            ),
        }
    }
}

/// The error type of the core library.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A Cartesian gain matrix (`field` is `mass`, `damping` or `stiffness`, inside an
    /// enclosing key such as `nullspace.mass` where one applies) is invalid.
    #[error("gain `{field}` {problem}")]
    InvalidGain {
        /// Which gain: `mass`, `damping` or `stiffness`, with the enclosing keys.
        field: FieldPath,
        /// What is wrong with it.
        problem: GainProblem,
    },
    /// A scalar or vector parameter is out of its valid range.
    #[error("`{field}` is invalid: {reason}")]
    InvalidParameter {
        /// The parameter's path, as in the struct fields or constructor arguments, with the
        /// index of the offending element where there is one (`limits.max_velocity[1]`).
        field: FieldPath,
        /// What would be valid.
        reason: String,
    },
    /// The configuration is singular: the normalised singularity measure (see
    /// [`crate::robot::SerialChain::singularity_measure`]) fell below the threshold.
    #[error(
        "singular configuration: singularity measure {measure:.6e} is at or below the threshold {threshold:.6e}"
    )]
    Singular {
        /// Normalised singularity measure at the offending state, dimensionless.
        measure: f64,
        /// The threshold in force, dimensionless.
        threshold: f64,
    },
    /// A state, force or derivative became NaN or infinite.
    #[error("non-finite {what} (NaN or infinity); the step size may be too large for this model")]
    NonFinite {
        /// What was non-finite: `"state"`, `"force"`, `"acceleration"`, ...
        what: &'static str,
    },
    /// A model's state grew beyond what its scenario can produce: the step is beyond the
    /// solver's stability limit, or the model is unstable (see [`crate::sim::Comparison`]).
    #[error(
        "diverged: {what} {value:.3e} exceeds {bound:.3e}, far beyond what the force can cause; the step is likely beyond the solver's stability limit for these gains"
    )]
    Diverged {
        /// What grew: `"displacement [m]"`, `"task velocity [m/s]"`, ...
        what: &'static str,
        /// Its value.
        value: f64,
        /// The bound it passed.
        bound: f64,
    },
    /// The Cartesian reference left the robot's reachable workspace (the ball, or the planar
    /// annulus, that no configuration of the arm gets outside of; see
    /// [`crate::robot::SerialChain::reachable`]): no joint model can follow it, so nothing is
    /// compared with it from then on (see [`crate::sim::Comparison::cic_left_workspace`]).
    #[error(
        "the reference left the robot's reachable workspace, {displacement:.3e} m from the equilibrium, so no joint configuration can follow it; if the force cannot push it that far, the step is beyond the solver's stability limit for these gains"
    )]
    OutOfReach {
        /// The reference's distance from the equilibrium position, `‖p − p₀‖` \[m\].
        displacement: f64,
    },
    /// The joint-space mass matrix `Jᵀ M_x J` could not be inverted.
    #[error("the joint-space mass matrix Jᵀ M_x J is not invertible")]
    SingularMass,
    /// A mapping needs an invertible (square, non-singular) Jacobian.
    #[error("the Jacobian is not invertible at this pose")]
    SingularJacobian,
    /// The stiffness variant does not belong to the method (LDMM needs the quasi-stiffness
    /// `Jᵀ K_x`; SMM and CCT a joint stiffness `K_θ`).
    #[error("method {method} expects a {expected} stiffness")]
    StiffnessKind {
        /// The method asked for, by its label (`"SMM"`, `"CCT"`, `"LDMM"`: `Method::label`).
        method: &'static str,
        /// What that method expects.
        expected: &'static str,
    },
}

impl Error {
    /// The field a validation error names ([`Error::InvalidParameter`],
    /// [`Error::InvalidGain`]); `None` for every other error.
    #[must_use]
    pub fn field(&self) -> Option<&FieldPath> {
        match self {
            Error::InvalidParameter { field, .. } | Error::InvalidGain { field, .. } => Some(field),
            _ => None,
        }
    }

    /// The same error with its field inside `outer` (see [`FieldPath::within`]): how an
    /// enclosing configuration names a field of a part it validates. Other errors are
    /// returned as they are.
    #[must_use]
    pub fn within(mut self, outer: &'static str) -> Self {
        if let Error::InvalidParameter { field, .. } | Error::InvalidGain { field, .. } = &mut self {
            *field = field.within(outer);
        }
        self
    }
}

/// Result alias of the core library.
pub type Result<T, E = Error> = std::result::Result<T, E>;
