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
//! | `ImpmapRuntimeError` | `RuntimeError` | a failure of a valid computation, or an output that could not be written (base of the one below) |
//! | `SingularityError` | `ImpmapRuntimeError` | a singular Jacobian or joint mass matrix |
//! | `ScenarioWarning` | `UserWarning` | a warning of the scenario preflight (issued, not raised) |

use pyo3::prelude::*;

mod arrays;
mod closed_loop;
mod controller;
mod errors;
mod gains;
mod mapping;
mod robot;
mod sim;

pub(crate) use errors::{
    app_err, core_err, shape_err, GainError, ImpmapRuntimeError, ImpmapValueError, NonFiniteError,
    ScenarioError, ScenarioWarning, ShapeError, SingularityError, UrdfError,
};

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
