//! Array arguments and results: float64 numpy arrays (or plain sequences of numbers) in, checked
//! for shape and finiteness with messages that name the argument; C-contiguous float64 arrays
//! out.

use crate::{shape_err, NonFiniteError};
use impmap::{Matrix, Vector};
use numpy::ndarray::{ArrayD, ArrayView2, ArrayViewD, Axis, Dimension, Ix1, Ix2, IxDyn};
use numpy::{
    dtype, PyArray, PyArray1, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

/// An input array: a borrowed float64 numpy array, or a copy of a list or tuple of numbers.
pub(crate) enum ArrIn<'py> {
    Np(PyReadonlyArrayDyn<'py, f64>),
    Owned(ArrayD<f64>),
}

impl ArrIn<'_> {
    pub(crate) fn view(&self) -> ArrayViewD<'_, f64> {
        match self {
            ArrIn::Np(a) => a.as_array(),
            ArrIn::Owned(a) => a.view(),
        }
    }
    pub(crate) fn shape(&self) -> Vec<usize> {
        self.view().shape().to_vec()
    }
}

/// `(2,)`, `(n, 2)`, `(3, 3)`: a shape as Python prints it.
pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            shape.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// Reads `obj` as a float64 array; `expected` describes the shape wanted, for the message.
///
/// A numpy array must already be float64 (no silent conversion of integer or float32 data); a
/// list or tuple of numbers (or of equal-length lists of numbers) is copied.
pub(crate) fn array_in<'py>(obj: &Bound<'py, PyAny>, name: &str, expected: &str) -> PyResult<ArrIn<'py>> {
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        let py = obj.py();
        if !arr.dtype().is_equiv_to(&dtype::<f64>(py)) {
            return Err(shape_err(format!(
                "`{name}` must be a float64 array of shape {expected}; got dtype {}",
                arr.dtype()
            )));
        }
        let a: PyReadonlyArrayDyn<'py, f64> = obj.extract()?;
        return Ok(ArrIn::Np(a));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        if let Ok(v) = obj.extract::<Vec<f64>>() {
            let n = v.len();
            return Ok(ArrIn::Owned(
                ArrayD::from_shape_vec(IxDyn(&[n]), v).map_err(|e| shape_err(e.to_string()))?,
            ));
        }
        if let Ok(rows) = obj.extract::<Vec<Vec<f64>>>() {
            let cols = rows.first().map_or(0, Vec::len);
            if rows.iter().all(|r| r.len() == cols) {
                let n = rows.len();
                let flat: Vec<f64> = rows.into_iter().flatten().collect();
                return Ok(ArrIn::Owned(
                    ArrayD::from_shape_vec(IxDyn(&[n, cols]), flat).map_err(|e| shape_err(e.to_string()))?,
                ));
            }
            return Err(shape_err(format!(
                "`{name}` must be a float64 array of shape {expected}; got rows of different lengths"
            )));
        }
    }
    let ty = obj
        .get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string());
    Err(shape_err(format!(
        "`{name}` must be a float64 array of shape {expected}; got {ty}"
    )))
}

/// Fails with a `NonFiniteError` naming `name` and the index of the first NaN or infinity.
pub(crate) fn check_finite(v: &ArrayViewD<'_, f64>, name: &str) -> PyResult<()> {
    if v.iter().all(|x| x.is_finite()) {
        return Ok(());
    }
    let (idx, x) = v
        .indexed_iter()
        .find(|(_, x)| !x.is_finite())
        .map(|(i, x)| (i.slice().to_vec(), *x))
        .unwrap_or_default();
    let idx = match idx.as_slice() {
        [i] => i.to_string(),
        _ => format!(
            "({})",
            idx.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")
        ),
    };
    Err(NonFiniteError::new_err(format!(
        "`{name}` has a non-finite element ({x} at index {idx}); every element must be finite"
    )))
}

/// The fast path of a single-state argument: `obj` as a `K`-vector when it is a contiguous 1-D
/// float64 array of length `K` with finite elements (copied at once, under the GIL); `None`
/// otherwise, and the general path ([`state_arg`]) then reads it or explains what is wrong.
#[inline]
pub(crate) fn fast_vec<const K: usize>(obj: &Bound<'_, PyAny>) -> Option<Vector<K>> {
    let a = obj.cast::<PyArray1<f64>>().ok()?;
    // SAFETY: the GIL is held for the whole copy and no Rust reference to the array's data
    // exists; the slice does not outlive this statement.
    let s = unsafe { a.as_slice() }.ok()?;
    if s.len() != K {
        return None;
    }
    let v = Vector::<K>::from_column_slice(s);
    v.iter().all(|x| x.is_finite()).then_some(v)
}

/// [`fast_vec`] of an optional argument: `Some(zeros)` for `None`.
#[inline]
pub(crate) fn fast_opt_vec<const K: usize>(obj: Option<&Bound<'_, PyAny>>) -> Option<Vector<K>> {
    match obj {
        None => Some(Vector::zeros()),
        Some(o) if o.is_none() => Some(Vector::zeros()),
        Some(o) => fast_vec::<K>(o),
    }
}

/// A per-state argument: `(k,)` for one state, or `(n, k)` for a batch of `n` states.
pub(crate) struct StateArg<'py> {
    arr: ArrIn<'py>,
    /// `Some(n)` for a `(n, k)` array.
    pub(crate) batch: Option<usize>,
}

impl StateArg<'_> {
    /// The data as `(rows, k)`: one row for a single state (which then applies to every state
    /// of a batch), `n` rows for a batch.
    pub(crate) fn rows(&self) -> ArrayView2<'_, f64> {
        let v = self.arr.view();
        match v.ndim() {
            1 => v
                .into_dimensionality::<Ix1>()
                .map(|a| a.insert_axis(Axis(0)))
                .unwrap_or_else(|_| unreachable_view()),
            _ => v
                .into_dimensionality::<Ix2>()
                .unwrap_or_else(|_| unreachable_view()),
        }
    }
}

/// Never reached (the dimensionality is checked when a [`StateArg`] is built); an empty view
/// keeps the conversion panic-free.
fn unreachable_view<'a>() -> ArrayView2<'a, f64> {
    let empty: &[[f64; 0]] = &[];
    ArrayView2::from(empty)
}

/// Reads the per-state argument `name` of width `k`, checked finite.
pub(crate) fn state_arg<'py>(obj: &Bound<'py, PyAny>, name: &str, k: usize) -> PyResult<StateArg<'py>> {
    let expected = format!("({k},) or (n, {k})");
    let arr = array_in(obj, name, &expected)?;
    let shape = arr.shape();
    let batch = match shape.as_slice() {
        [c] if *c == k => None,
        [n, c] if *c == k => Some(*n),
        _ => {
            return Err(shape_err(format!(
                "`{name}` must have shape {expected}; got shape {}",
                shape_str(&shape)
            )))
        }
    };
    check_finite(&arr.view(), name)?;
    Ok(StateArg { arr, batch })
}

/// Reads an optional per-state argument; `None` means zeros.
pub(crate) fn opt_state_arg<'py>(
    obj: Option<&Bound<'py, PyAny>>,
    name: &str,
    k: usize,
) -> PyResult<Option<StateArg<'py>>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => state_arg(o, name, k).map(Some),
    }
}

/// The number of states of a call: the batch size all batched arguments agree on, or `None`
/// for a single state.
pub(crate) fn batch_len(args: &[(&str, Option<&StateArg<'_>>)]) -> PyResult<Option<usize>> {
    let mut n: Option<(usize, &str)> = None;
    for (name, a) in args {
        if let Some(m) = a.and_then(|a| a.batch) {
            match n {
                None => n = Some((m, name)),
                Some((k, other)) if k != m => {
                    return Err(shape_err(format!(
                        "`{name}` has {m} states but `{other}` has {k}; batched arguments must have the same number of rows"
                    )))
                }
                _ => {}
            }
        }
    }
    Ok(n.map(|(k, _)| k))
}

/// Row `i` of `rows` (row 0 when it has a single row) as a vector.
#[inline]
pub(crate) fn load<const K: usize>(rows: &ArrayView2<'_, f64>, i: usize) -> Vector<K> {
    let r = if rows.nrows() == 1 { 0 } else { i };
    Vector::<K>::from_fn(|j, _| rows[[r, j]])
}

/// The rows of a per-state argument for a hot loop: a plain row-major slice when the array is
/// C-contiguous (most inputs), else the strided view.
pub(crate) enum Rows<'a> {
    Slice { data: &'a [f64], single: bool },
    View(ArrayView2<'a, f64>),
}

impl<'a> Rows<'a> {
    pub(crate) fn new(v: ArrayView2<'a, f64>) -> Self {
        let single = v.nrows() == 1;
        match v.to_slice() {
            Some(data) => Rows::Slice { data, single },
            None => Rows::View(v),
        }
    }

    /// Row `i` (row 0 when there is a single row) as a vector.
    #[inline(always)]
    pub(crate) fn load<const K: usize>(&self, i: usize) -> Vector<K> {
        match self {
            Rows::Slice { data, single } => {
                let r = if *single { 0 } else { i };
                Vector::<K>::from_column_slice(&data[r * K..(r + 1) * K])
            }
            Rows::View(v) => load::<K>(v, i),
        }
    }
}

/// Reads a `rows × cols` matrix argument, checked finite.
pub(crate) fn matrix_arg<const R: usize, const C: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Matrix<R, C>> {
    let expected = shape_str(&[R, C]);
    let arr = array_in(obj, name, &expected)?;
    let v = arr.view();
    if v.shape() != [R, C] {
        return Err(shape_err(format!(
            "`{name}` must have shape {expected}; got shape {}",
            shape_str(v.shape())
        )));
    }
    check_finite(&v, name)?;
    Ok(Matrix::<R, C>::from_fn(|i, j| v[[i, j]]))
}

/// A new C-contiguous float64 array of `shape`, uninitialised; every element must be written
/// before it is returned to Python.
pub(crate) fn new_array<'py>(py: Python<'py>, shape: &[usize]) -> Bound<'py, PyArrayDyn<f64>> {
    // SAFETY: callers fill every element (see `fill_*` and the batch loops) before the array
    // is visible to Python.
    unsafe { PyArray::<f64, IxDyn>::new(py, shape, false) }
}

/// A new array of `shape` holding `m` (row-major), `shape` being `(R, C)` or `(C,)` for `R = 1`.
pub(crate) fn matrix_out<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &Matrix<R, C>,
    shape: &[usize],
) -> Bound<'py, PyArrayDyn<f64>> {
    let a = new_array(py, shape);
    // SAFETY: the array was just created and is not shared yet.
    if let Ok(s) = unsafe { a.as_slice_mut() } {
        write_row_major(m, s);
    }
    a
}

/// Writes `m` row-major into `out` (length `R·C`).
#[inline]
pub(crate) fn write_row_major<const R: usize, const C: usize>(m: &Matrix<R, C>, out: &mut [f64]) {
    for i in 0..R {
        for j in 0..C {
            out[i * C + j] = m[(i, j)];
        }
    }
}

/// A new 1-D array holding `v`.
pub(crate) fn vec_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArrayDyn<f64>> {
    let a = new_array(py, &[v.len()]);
    // SAFETY: the array was just created and is not shared yet.
    if let Ok(s) = unsafe { a.as_slice_mut() } {
        s.copy_from_slice(v);
    }
    a
}

/// A new array of `shape` that takes ownership of `data` (row-major), without copying.
pub(crate) fn owned_out<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| crate::ImpmapRuntimeError::new_err(e.to_string()))?;
    Ok(PyArray::from_owned_array(py, a))
}
