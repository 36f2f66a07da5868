//! `simulate(scenario)`: a scenario file (or a dict of the same schema) run by the same code as
//! `impmap simulate`, with the GIL released; the time series as numpy arrays and the summary as
//! the dict `summary.json` holds.

use crate::arrays::owned_out;
use crate::{app_err, shape_err, ScenarioError, ScenarioWarning};
use impmap_app::record::RunRecord;
use impmap_app::{simulate_scenario, ScenarioSource};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// A JSON value as the Python object `json.loads` would give for its text.
pub(crate) fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value as V;
    Ok(match v {
        V::Null => py.None(),
        V::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        V::Number(n) => {
            if let Some(i) = n.as_i64().filter(|_| !n.is_f64()) {
                i.into_pyobject(py)?.into_any().unbind()
            } else if let Some(u) = n.as_u64().filter(|_| !n.is_f64()) {
                u.into_pyobject(py)?.into_any().unbind()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN))
                    .into_any()
                    .unbind()
            }
        }
        V::String(s) => PyString::new(py, s).into_any().unbind(),
        V::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        V::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A Python value of a scenario dict as a TOML value.
fn py_to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(obj.extract()?));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| shape_err(format!("`scenario`: the keys of `{key}` must be strings")))?;
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            t.insert(k, py_to_toml(&v, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for x in obj.try_iter()? {
            a.push(py_to_toml(&x?, key)?);
        }
        return Ok(toml::Value::Array(a));
    }
    if obj.hasattr("tolist")? {
        // numpy arrays and scalars
        return py_to_toml(&obj.call_method0("tolist")?, key);
    }
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(shape_err(format!(
        "`scenario`: `{key}` has a value of type {} that a scenario file cannot hold",
        obj.get_type().name()?
    )))
}

/// One joint model's time series; see `SimResult.models`.
#[pyclass(module = "impmap", frozen, name = "ModelSeries")]
pub(crate) struct PyModelSeries {
    /// `"smm"`, `"cct"` or `"ldmm"`.
    #[pyo3(get)]
    method: &'static str,
    /// Sample times [s], shape `(k,)`: the result's `t` up to the model's failure (all of it
    /// when it did not fail).
    #[pyo3(get)]
    t: Py<PyAny>,
    /// Joint positions θ [rad], `(k, N)`.
    #[pyo3(get)]
    q: Py<PyAny>,
    /// Joint velocities θ̇ [rad/s], `(k, N)`.
    #[pyo3(get)]
    qd: Py<PyAny>,
    /// End-effector position X(θ) [m], base frame, `(k, M)`.
    #[pyo3(get)]
    x: Py<PyAny>,
    /// Error against CIC, `X − X_CIC` [m], `(k, M)`.
    #[pyo3(get)]
    error: Py<PyAny>,
    /// Singularity measure (`|sin θ₂|` for the 2R arm), `(k,)`.
    #[pyo3(get)]
    singularity: Py<PyAny>,
    /// `M_θ` [kg·m²], `(k, N, N)`.
    #[pyo3(get)]
    mass: Py<PyAny>,
    /// `D_θ` [N·m·s/rad], `(k, N, N)`.
    #[pyo3(get)]
    damping: Py<PyAny>,
    /// `K_θ` [N·m/rad], `(k, N, N)`; LDMM: `K'_θ = Jᵀ K_x` [N], `(k, N, M)`.
    #[pyo3(get)]
    stiffness: Py<PyAny>,
    /// `None`, or `{"time": s, "reason": str}` when the model stopped early.
    #[pyo3(get)]
    failure: Py<PyAny>,
}

#[pymethods]
impl PyModelSeries {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let k = self.t.bind(py).len()?;
        Ok(format!("ModelSeries(method={:?}, samples={k})", self.method))
    }
}

/// What `simulate` returns: the time series at the scenario's output interval, as numpy
/// arrays, and the summary.
#[pyclass(module = "impmap", frozen, name = "SimResult")]
pub(crate) struct PySimResult {
    /// Scenario name.
    #[pyo3(get)]
    name: String,
    /// Sample times [s], `(k,)`.
    #[pyo3(get)]
    t: Py<PyAny>,
    /// External force [N], base frame, `(k, M)`.
    #[pyo3(get)]
    force: Py<PyAny>,
    /// CIC end-effector position [m], `(k, M)` (NaN after a divergence of the reference).
    #[pyo3(get)]
    cic_x: Py<PyAny>,
    /// Joint models by upper-case label (`"SMM"`, `"CCT"`, `"LDMM"`), in the scenario's order.
    #[pyo3(get)]
    models: Py<PyAny>,
    /// The summary: exactly the dict `summary.json` holds (`json.load` of the file), with
    /// `provenance.date` and `timing` of this run.
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// The scenario text that ran (a dict scenario: its TOML form).
    #[pyo3(get)]
    scenario_toml: String,
    /// A pandas DataFrame of the time series when `simulate(..., dataframe=True)`, else `None`.
    #[pyo3(get)]
    dataframe: Py<PyAny>,
    /// The columns of timeseries.csv (`t`, `Fx`, …, `cic_x`, …, `smm_q1`, …).
    #[pyo3(get)]
    header: Vec<String>,
}

#[pymethods]
impl PySimResult {
    /// The time series as a pandas DataFrame with the columns of `timeseries.csv` (`header`:
    /// `t`, `Fx`, `Fy`, `cic_x`, `cic_y`, then `smm_q1`, …), in its order; a failed model's
    /// cells are NaN from its failure on. Needs pandas.
    fn to_dataframe(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        dataframe(py, self)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "SimResult(name={:?}, samples={}, models={})",
            self.name,
            self.t.bind(py).len()?,
            self.models.bind(py).call_method0("keys")?.str()?
        ))
    }
}

fn dataframe(py: Python<'_>, r: &PySimResult) -> PyResult<Py<PyAny>> {
    let pd = py.import("pandas")?;
    let np = py.import("numpy")?;
    let t = r.t.bind(py);
    let k = t.len()?;
    // The columns of timeseries.csv, in its order: t, the force, CIC, then each model's block
    // (NaN-padded after a failure).
    let parts = PyList::empty(py);
    parts.append(t.call_method1("reshape", ((k, 1usize),))?)?;
    parts.append(r.force.bind(py))?;
    parts.append(r.cic_x.bind(py))?;
    let models = r.models.bind(py).cast::<PyDict>()?.clone();
    for (_, s) in models.iter() {
        let s = s.cast::<PyModelSeries>()?.get();
        let block = PyList::empty(py);
        for a in [&s.q, &s.qd, &s.x, &s.error] {
            block.append(a.bind(py))?;
        }
        block.append(s.singularity.bind(py).call_method1("reshape", ((-1i64, 1i64),))?)?;
        for a in [&s.mass, &s.damping, &s.stiffness] {
            let a = a.bind(py);
            let rows = a.len()?;
            block.append(a.call_method1("reshape", ((rows, -1i64),))?)?;
        }
        let block = np.call_method1("hstack", (block,))?;
        let rows = block.len()?;
        let width: usize = block.getattr("shape")?.get_item(1)?.extract()?;
        let full = np.call_method1("full", ((k, width), f64::NAN))?;
        full.set_item(pyo3::types::PySlice::new(py, 0, rows as isize, 1), block)?;
        parts.append(full)?;
    }
    let data = np.call_method1("hstack", (parts,))?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("columns", r.header.clone())?;
    Ok(pd.getattr("DataFrame")?.call((data,), Some(&kwargs))?.unbind())
}

fn result_from(py: Python<'_>, out: impmap_app::SimOutcome, want_df: bool) -> PyResult<PySimResult> {
    let summary = json_to_py(py, &out.summary_json)?;
    let header = impmap_app::simulate::export::timeseries_header(&out.record);
    let RunRecord {
        task_dim,
        t,
        force,
        cic_x,
        models,
        ..
    } = out.record;
    let k = t.len();
    let md = PyDict::new(py);
    for rec in models {
        let s = rec.series;
        let n = s.n_joints;
        let m = s.task_dim;
        let kc = s.stiffness_cols;
        let len = s.len().min(k);
        let failure = match &rec.failure {
            None => py.None(),
            Some(f) => {
                let d = PyDict::new(py);
                d.set_item("time", f.time)?;
                d.set_item("reason", &f.reason)?;
                d.into_any().unbind()
            }
        };
        let series = PyModelSeries {
            method: rec.method.name(),
            t: owned_out(py, t[..len].to_vec(), &[len])?.into_any().unbind(),
            q: owned_out(py, s.q, &[len, n])?.into_any().unbind(),
            qd: owned_out(py, s.qd, &[len, n])?.into_any().unbind(),
            x: owned_out(py, s.x, &[len, m])?.into_any().unbind(),
            error: owned_out(py, s.error, &[len, m])?.into_any().unbind(),
            singularity: owned_out(py, s.singularity, &[len])?.into_any().unbind(),
            mass: owned_out(py, s.mass, &[len, n, n])?.into_any().unbind(),
            damping: owned_out(py, s.damping, &[len, n, n])?.into_any().unbind(),
            stiffness: owned_out(py, s.stiffness, &[len, n, kc])?.into_any().unbind(),
            failure,
        };
        md.set_item(rec.method.label(), Py::new(py, series)?)?;
    }
    let mut r = PySimResult {
        name: out.name,
        t: owned_out(py, t, &[k])?.into_any().unbind(),
        force: owned_out(py, force, &[k, task_dim])?.into_any().unbind(),
        cic_x: owned_out(py, cic_x, &[k, task_dim])?.into_any().unbind(),
        models: md.into_any().unbind(),
        summary,
        scenario_toml: out.scenario_toml,
        dataframe: py.None(),
        header,
    };
    if want_df {
        r.dataframe = dataframe(py, &r)?;
    }
    Ok(r)
}

/// `simulate(scenario=None, *, base_dir=None, dataframe=False)`: runs a scenario as `impmap
/// simulate` does — CIC and the scenario's joint models side by side — and returns a
/// `SimResult`.
///
/// `scenario` is a path to a scenario TOML file (`str` or `os.PathLike`), a dict with the
/// file's schema (`{"robot": {...}, "equilibrium": {...}, "gains": {...}, "force": {...},
/// "simulation": {...}}`), or `None` for the paper's canonical scenario (what `impmap paper`
/// runs). `base_dir` resolves a dict scenario's relative `force.csv` (default: the current
/// directory). The GIL is released while the scenario runs, so threads simulate in parallel.
///
/// Raises `ScenarioError` (a `ValueError`) for a scenario that cannot be read or is invalid,
/// with the file, line and key, exactly as the CLI reports it — including a step beyond the
/// solvers' stability margin, unless `allow_unstable=True` (the CLI's `--allow-unstable`).
/// The preflight's warnings (a step beyond the stability limit, a pulse shorter than four
/// steps, …) are issued as `ScenarioWarning`s, as the CLI prints them.
#[pyfunction]
#[pyo3(signature = (scenario=None, *, base_dir=None, dataframe=false, allow_unstable=false))]
fn simulate(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    base_dir: Option<PathBuf>,
    dataframe: bool,
    allow_unstable: bool,
) -> PyResult<PySimResult> {
    let out = match scenario.filter(|s| !s.is_none()) {
        None => py.detach(|| simulate_scenario(ScenarioSource::Canonical, false)),
        Some(s) if s.is_instance_of::<PyDict>() => {
            let v = py_to_toml(s, "")?;
            let text = toml::to_string(&v)
                .map_err(|e| ScenarioError::new_err(format!("`scenario`: cannot be written as TOML: {e}")))?;
            let base = base_dir.clone();
            py.detach(move || {
                simulate_scenario(
                    ScenarioSource::Text {
                        text: &text,
                        file: "<dict>",
                        base_dir: base.as_deref(),
                    },
                    allow_unstable,
                )
            })
        }
        Some(s) => {
            let path: PathBuf = s
                .extract()
                .map_err(|_| shape_err("`scenario` must be a path (str or os.PathLike), a dict, or None"))?;
            py.detach(move || simulate_scenario(ScenarioSource::File(&path), allow_unstable))
        }
    }
    .map_err(app_err)?;
    if !out.warnings.is_empty() {
        let warn = py.import("warnings")?;
        for w in &out.warnings {
            warn.call_method1("warn", (w.as_str(), py.get_type::<ScenarioWarning>(), 2))?;
        }
    }
    result_from(py, out, dataframe)
}

/// `canonical_scenario()`: the text of the paper's canonical scenario, as embedded in the
/// binary (`scenarios/paper-simulation.toml`, every key explained in comments).
#[pyfunction]
fn canonical_scenario() -> &'static str {
    impmap_app::simulate::scenario::CANONICAL_TOML
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimResult>()?;
    m.add_class::<PyModelSeries>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(canonical_scenario, m)?)?;
    Ok(())
}
