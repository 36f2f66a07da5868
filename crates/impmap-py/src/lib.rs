//! Python bindings of impmap (`import impmap`): the Rust core's robots, gains, mappings,
//! scenario simulation and admittance controller, with numpy arrays in and out.
//!
//! Nothing is computed here: every number comes from `impmap` (the core crate) or
//! `impmap_app` (scenario files and summaries). This crate only checks shapes, converts arrays
//! and maps errors to Python exceptions:
//!
//! | exception | base | raised for |
//! | --- | --- | --- |
//! | `ImpmapValueError` | `ValueError` | every invalid input (base of the four below) |
//! | `ShapeError` | `ImpmapValueError` | a wrong shape, dtype or type; names the argument and the expected shape |
//! | `NonFiniteError` | `ImpmapValueError` | a NaN or infinity in an input array |
//! | `GainError` | `ImpmapValueError` | gains that fail validation (the CLI's message) |
//! | `ScenarioError` | `ImpmapValueError` | a scenario that cannot be read or is invalid (file, line, key) |
//! | `UrdfError` | `ImpmapValueError` | a URDF that cannot be read or whose chain is refused |
//! | `ImpmapRuntimeError` | `RuntimeError` | a failure of a valid computation (base of the one below) |
//! | `SingularityError` | `ImpmapRuntimeError` | a singular Jacobian or joint mass matrix |
//! | `ScenarioWarning` | `UserWarning` | a warning of the scenario preflight (issued, not raised) |

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;

mod arrays;
mod closed_loop;
mod controller;
mod gains;
mod mapping;
mod robot;
mod sim;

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
        E::NonFinite { .. } | E::Diverged { .. } => ImpmapRuntimeError::new_err(msg),
    }
}

/// The Python exception of an application error (scenario files), with its message.
pub(crate) fn app_err(e: impmap_app::AppError) -> PyErr {
    use impmap_app::AppError as A;
    let msg = e.to_string();
    match e {
        A::Scenario { .. } | A::Csv { .. } | A::Io { .. } | A::Usage(_) => ScenarioError::new_err(msg),
        A::Urdf(_) => UrdfError::new_err(msg),
        A::Core(c) => core_err(c),
        A::Plot { .. } => ImpmapRuntimeError::new_err(msg),
    }
}

/// A `ShapeError` with `msg`.
pub(crate) fn shape_err(msg: impl Into<String>) -> PyErr {
    ShapeError::new_err(msg.into())
}

/// The compiled part of the `impmap` package; import `impmap`, which re-exports everything.
#[pymodule]
fn _impmap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ImpmapValueError", py.get_type::<ImpmapValueError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    m.add("NonFiniteError", py.get_type::<NonFiniteError>())?;
    m.add("GainError", py.get_type::<GainError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("ImpmapRuntimeError", py.get_type::<ImpmapRuntimeError>())?;
    m.add("SingularityError", py.get_type::<SingularityError>())?;
    m.add("ScenarioWarning", py.get_type::<ScenarioWarning>())?;
    robot::register(m)?;
    gains::register(m)?;
    mapping::register(m)?;
    sim::register(m)?;
    controller::register(m)?;
    closed_loop::register(m)?;
    Ok(())
}
