//! Cartesian gains: `CartesianGains` (validated, as the CLI validates a scenario's `[gains]`),
//! `CartesianImpedance` (plain, what `map_to_cartesian` returns) and `damping_from_ratio`.

use crate::arrays::{array_in, check_finite, matrix_out, shape_str};
use crate::{core_err, shape_err, GainError};
use impmap::{CartesianGains, CartesianImpedance, Matrix};
use numpy::PyArrayDyn;
use pyo3::prelude::*;

/// The task dimensions a gain matrix may have: 2 (planar), 3 (position), 6 (pose).
const DIMS: [usize; 3] = [2, 3, 6];

/// A square gain argument, given as its diagonal `(M,)` or in full `(M, M)`; row-major.
fn gain_matrix(obj: &Bound<'_, PyAny>, name: &str, dim: Option<usize>) -> PyResult<(usize, Vec<f64>)> {
    let expected = dim.map_or_else(
        || "(M,) or (M, M) with M in {2, 3, 6}".to_string(),
        |m| format!("({m},) or ({m}, {m})"),
    );
    let a = array_in(obj, name, &expected)?;
    let v = a.view();
    check_finite(&v, name)?;
    let (m, full) = match v.shape() {
        [m] => {
            let mut full = vec![0.0; m * m];
            for (i, x) in v.iter().enumerate() {
                full[i * m + i] = *x;
            }
            (*m, full)
        }
        [r, c] if r == c => (*r, v.iter().copied().collect()),
        s => {
            return Err(shape_err(format!(
                "`{name}` must have shape {expected}; got shape {}",
                shape_str(s)
            )))
        }
    };
    if dim.is_some_and(|d| d != m) || !DIMS.contains(&m) {
        return Err(shape_err(format!(
            "`{name}` must have shape {expected}; got shape {}",
            shape_str(v.shape())
        )));
    }
    Ok((m, full))
}

/// The message the CLI gives for `[gains]` (without the file and line).
fn gain_message(e: impmap::Error) -> PyErr {
    match e {
        impmap::Error::InvalidGain { field, problem } => {
            // The matrix, not its element: the message names the argument.
            let field = field.without_indices();
            let need = match field.leaf() {
                "mass" => "M_x must be symmetric positive definite [kg]",
                "damping" => "D_x must be symmetric positive semi-definite [N·s/m]",
                _ => "K_x must be symmetric positive semi-definite [N/m]",
            };
            GainError::new_err(format!("`gains.{field}`: the matrix {problem}; {need}"))
        }
        other => core_err(other),
    }
}

fn matrix<const M: usize>(row_major: &[f64]) -> Matrix<M, M> {
    Matrix::<M, M>::from_row_slice(row_major)
}

/// Desired Cartesian impedance `(M_x, D_x, K_x)`, validated: `M_x` symmetric positive
/// definite, `D_x` and `K_x` symmetric positive semi-definite, all finite.
///
/// `CartesianGains(mass, damping, stiffness)`: each `(M,)` (a diagonal) or `(M, M)`, with
/// `M` = 2 (planar arm), 3 (position task) or 6 (pose task). Units for a position task: mass
/// [kg], damping [N·s/m], stiffness [N/m] (pose task: rotational rows in kg·m², N·m·s/rad,
/// N·m/rad). Invalid gains raise `GainError` with the CLI's message.
#[pyclass(module = "impmap", frozen, name = "CartesianGains")]
pub(crate) struct PyCartesianGains {
    pub(crate) dim: usize,
    /// Row-major `M_x`, `D_x`, `K_x`.
    pub(crate) mass: Vec<f64>,
    pub(crate) damping: Vec<f64>,
    pub(crate) stiffness: Vec<f64>,
}

impl PyCartesianGains {
    /// The gains as the core's plain triple (`M` must be `self.dim`; checked by callers).
    pub(crate) fn impedance<const M: usize>(&self) -> CartesianImpedance<M> {
        CartesianImpedance {
            mass: matrix::<M>(&self.mass),
            damping: matrix::<M>(&self.damping),
            stiffness: matrix::<M>(&self.stiffness),
        }
    }

    /// The validated core gains (`M` must be `self.dim`).
    pub(crate) fn validated<const M: usize>(&self) -> PyResult<CartesianGains<M>> {
        CartesianGains::new(self.impedance::<M>()).map_err(gain_message)
    }

    /// Fails unless the gains are `M×M`.
    pub(crate) fn check_dim(&self, m: usize) -> PyResult<()> {
        if self.dim != m {
            return Err(shape_err(format!(
                "`gains` must be {m}x{m} for this robot's task (dimension {m}); got {0}x{0}",
                self.dim
            )));
        }
        Ok(())
    }
}

fn validate(dim: usize, mass: &[f64], damping: &[f64], stiffness: &[f64]) -> PyResult<()> {
    fn v<const M: usize>(a: &[f64], b: &[f64], c: &[f64]) -> PyResult<()> {
        CartesianGains::new(CartesianImpedance {
            mass: matrix::<M>(a),
            damping: matrix::<M>(b),
            stiffness: matrix::<M>(c),
        })
        .map(|_| ())
        .map_err(gain_message)
    }
    match dim {
        2 => v::<2>(mass, damping, stiffness),
        3 => v::<3>(mass, damping, stiffness),
        _ => v::<6>(mass, damping, stiffness),
    }
}

#[pymethods]
impl PyCartesianGains {
    #[new]
    fn new(
        mass: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
        stiffness: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (dim, m) = gain_matrix(mass, "mass", None)?;
        let (_, d) = gain_matrix(damping, "damping", Some(dim))?;
        let (_, k) = gain_matrix(stiffness, "stiffness", Some(dim))?;
        validate(dim, &m, &d, &k)?;
        Ok(Self {
            dim,
            mass: m,
            damping: d,
            stiffness: k,
        })
    }

    /// Task dimension `M`.
    #[getter]
    fn dim(&self) -> usize {
        self.dim
    }
    /// `M_x`, shape `(M, M)` [kg].
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        square_out(py, self.dim, &self.mass)
    }
    /// `D_x`, shape `(M, M)` [N·s/m].
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        square_out(py, self.dim, &self.damping)
    }
    /// `K_x`, shape `(M, M)` [N/m].
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        square_out(py, self.dim, &self.stiffness)
    }
    fn __repr__(&self) -> String {
        format!(
            "CartesianGains(dim={}, mass={:?}, damping={:?}, stiffness={:?})",
            self.dim, self.mass, self.damping, self.stiffness
        )
    }
}

fn square_out<'py>(py: Python<'py>, m: usize, data: &[f64]) -> Bound<'py, PyArrayDyn<f64>> {
    let a = crate::arrays::new_array(py, &[m, m]);
    // SAFETY: the array was just created and is not shared yet.
    if let Ok(s) = unsafe { numpy::PyArrayMethods::as_slice_mut(&a) } {
        s.copy_from_slice(data);
    }
    a
}

/// A Cartesian impedance `(M_x, D_x, K_x)` as computed (not validated): what
/// `map_to_cartesian` returns. Arrays of shape `(M, M)` (or `(n, M, M)` for a batch).
#[pyclass(module = "impmap", frozen, name = "CartesianImpedance")]
pub(crate) struct PyCartesianImpedance {
    /// `M_x` [kg].
    #[pyo3(get)]
    pub(crate) mass: Py<PyAny>,
    /// `D_x` [N·s/m].
    #[pyo3(get)]
    pub(crate) damping: Py<PyAny>,
    /// `K_x` [N/m].
    #[pyo3(get)]
    pub(crate) stiffness: Py<PyAny>,
}

#[pymethods]
impl PyCartesianImpedance {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "CartesianImpedance(mass={}, damping={}, stiffness={})",
            self.mass.bind(py),
            self.damping.bind(py),
            self.stiffness.bind(py)
        )
    }
}

/// `damping_from_ratio(mass, stiffness, zeta)`: the Cartesian damping `D_x` [N·s/m] that gives
/// every mode of `M_x Ẍ + D_x Ẋ + K_x X = 0` the damping ratio `zeta` (≥ 0), for full
/// symmetric `mass` [kg] and `stiffness` [N/m], each `(M,)` or `(M, M)`. Returns `(M, M)`.
#[pyfunction]
fn damping_from_ratio<'py>(
    py: Python<'py>,
    mass: &Bound<'py, PyAny>,
    stiffness: &Bound<'py, PyAny>,
    zeta: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (dim, m) = gain_matrix(mass, "mass", None)?;
    let (_, k) = gain_matrix(stiffness, "stiffness", Some(dim))?;
    fn go<'py, const M: usize>(
        py: Python<'py>,
        m: &[f64],
        k: &[f64],
        zeta: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = impmap::control::damping_from_ratio(&matrix::<M>(m), &matrix::<M>(k), zeta)
            .map_err(gain_message)?;
        Ok(matrix_out(py, &d, &[M, M]))
    }
    match dim {
        2 => go::<2>(py, &m, &k, zeta),
        3 => go::<3>(py, &m, &k, zeta),
        _ => go::<6>(py, &m, &k, zeta),
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCartesianGains>()?;
    m.add_class::<PyCartesianImpedance>()?;
    m.add_function(wrap_pyfunction!(damping_from_ratio, m)?)?;
    Ok(())
}
