//! The package's exceptions (the table in the crate's docs) and the conversions of the core's
//! and the scenario layer's errors to them, each with the Rust error's message.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;

create_exception!(
    impmap,
    ImpmapValueError,
    PyValueError,
    "An invalid input to impmap."
);
create_exception!(
    impmap,
    ShapeError,
    ImpmapValueError,
    "An argument has the wrong shape, dtype or type; the message names it and the expected shape."
);
create_exception!(
    impmap,
    NonFiniteError,
    ImpmapValueError,
    "An input array holds a NaN or an infinity."
);
create_exception!(
    impmap,
    GainError,
    ImpmapValueError,
    "Cartesian gains that fail validation (non-finite, not symmetric, not definite)."
);
create_exception!(
    impmap,
    ScenarioError,
    ImpmapValueError,
    "A scenario that cannot be read or is invalid; the message names file, line and key."
);
create_exception!(
    impmap,
    UrdfError,
    ImpmapValueError,
    "A URDF file that cannot be read, or whose chain is refused."
);
create_exception!(
    impmap,
    ImpmapRuntimeError,
    PyRuntimeError,
    "A computation on valid inputs failed."
);
create_exception!(
    impmap,
    SingularityError,
    ImpmapRuntimeError,
    "The Jacobian or the joint-space mass matrix is singular at this state."
);

create_exception!(
    impmap,
    ScenarioWarning,
    PyUserWarning,
    "A warning of the scenario preflight (what the CLI prints as `warning: ...`)."
);

/// The Python exception of a core error, with the core's message.
pub(crate) fn core_err(e: impmap::Error) -> PyErr {
    use impmap::Error as E;
    let msg = e.to_string();
    match e {
        E::InvalidGain { .. } => GainError::new_err(msg),
        E::InvalidParameter { .. } | E::StiffnessKind { .. } => ImpmapValueError::new_err(msg),
        E::Singular { .. } | E::SingularJacobian | E::SingularMass => SingularityError::new_err(msg),
        E::NonFinite { .. } | E::Diverged { .. } | E::OutOfReach { .. } => ImpmapRuntimeError::new_err(msg),
    }
}

/// The Python exception of an application error (scenario files), with its message.
pub(crate) fn app_err(e: impmap_app::AppError) -> PyErr {
    use impmap_app::AppError as A;
    let msg = e.to_string();
    match e {
        A::Scenario { .. } | A::Syntax { .. } | A::Csv { .. } | A::Io { .. } | A::Usage(_) | A::Input(_) => {
            ScenarioError::new_err(msg)
        }
        A::Output(_) => ImpmapRuntimeError::new_err(msg),
        A::Urdf(_) => UrdfError::new_err(msg),
        A::Core(c) => core_err(c),
        A::Plot { .. } => ImpmapRuntimeError::new_err(msg),
    }
}

/// A `ShapeError` with `msg`.
pub(crate) fn shape_err(msg: impl Into<String>) -> PyErr {
    ShapeError::new_err(msg.into())
}
