//! `map_to_joint` and `map_to_cartesian`, for one state or a batch of states in one call.

use crate::arrays::Rows;
use crate::arrays::{
    array_in, batch_len, check_finite, fast_opt_vec, fast_vec, load, matrix_out, new_array, opt_state_arg,
    shape_str, state_arg, write_row_major, StateArg,
};
use crate::gains::{PyCartesianGains, PyCartesianImpedance};
use crate::robot::{robot_arg, with_robot};
use crate::{core_err, shape_err, ImpmapValueError};
use impmap::mapping::{JointImpedance, JointStiffness, Method};
use impmap::robot::{KinematicState, SerialChain};
use impmap::{CartesianImpedance, Matrix, Vector};
use numpy::ndarray::ArrayViewD;
use numpy::PyArrayMethods;
use pyo3::prelude::*;
use pyo3::types::PyString;

/// Parses `method`: `"smm"`, `"cct"` or `"ldmm"`, in any case.
pub(crate) fn parse_method(obj: &Bound<'_, PyAny>) -> PyResult<Method> {
    let bad = |got: String| {
        ImpmapValueError::new_err(format!(
            "`method` must be one of \"smm\", \"cct\", \"ldmm\"; got {got}"
        ))
    };
    let s = obj.cast::<PyString>().map_err(|_| bad(obj.to_string()))?;
    let s = s.to_str()?;
    match s {
        "smm" | "SMM" => Ok(Method::Smm),
        "cct" | "CCT" => Ok(Method::Cct),
        "ldmm" | "LDMM" => Ok(Method::Ldmm),
        _ => match s.to_ascii_lowercase().as_str() {
            "smm" => Ok(Method::Smm),
            "cct" => Ok(Method::Cct),
            "ldmm" => Ok(Method::Ldmm),
            _ => Err(bad(format!("{s:?}"))),
        },
    }
}

/// A joint-space impedance `(M_θ, D_θ, K_θ or K'_θ)`: what `map_to_joint` returns.
///
/// For one state: `mass` and `damping` `(N, N)`, `stiffness` `(N, N)` (SMM, CCT: `K_θ`
/// [N·m/rad], multiplying `θ − θ₀`) or `(N, M)` (LDMM: the quasi-stiffness `K'_θ = Jᵀ K_x`
/// [N], multiplying `X(θ) − X₀`). For a batch of `n` states each has a leading `n` axis.
#[pyclass(module = "impmap", frozen, name = "JointImpedance")]
pub(crate) struct PyJointImpedance {
    /// `M_θ = Jᵀ M_x J` [kg·m²], symmetric.
    #[pyo3(get)]
    mass: Py<PyAny>,
    /// `D_θ` [N·m·s/rad]; LDMM adds `Jᵀ M_x J̇` (not symmetric).
    #[pyo3(get)]
    damping: Py<PyAny>,
    /// `K_θ` (SMM, CCT) or `K'_θ = Jᵀ K_x` (LDMM).
    #[pyo3(get)]
    stiffness: Py<PyAny>,
    /// `"smm"`, `"cct"` or `"ldmm"`.
    #[pyo3(get)]
    method: &'static str,
    /// `"joint"` (`K_θ`, SMM and CCT) or `"quasi"` (`K'_θ`, LDMM).
    #[pyo3(get)]
    stiffness_kind: &'static str,
}

#[pymethods]
impl PyJointImpedance {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "JointImpedance(method={:?}, mass={}, damping={}, stiffness={})",
            self.method,
            self.mass.bind(py),
            self.damping.bind(py),
            self.stiffness.bind(py)
        )
    }
    /// `(mass, damping, stiffness)`, so that `m, d, k = map_to_joint(...)` works.
    fn __iter__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let t = pyo3::types::PyTuple::new(
            py,
            [
                self.mass.clone_ref(py),
                self.damping.clone_ref(py),
                self.stiffness.clone_ref(py),
            ],
        )?;
        Ok(t.try_iter()?.into_any().unbind())
    }
}

fn stiffness_cols(method: Method, n: usize, m: usize) -> usize {
    if method == Method::Ldmm {
        m
    } else {
        n
    }
}

/// Writes one state's joint impedance row-major into the three output slices.
#[inline(always)]
fn write_joint<const N: usize, const M: usize>(
    imp: &JointImpedance<N, M>,
    m: &mut [f64],
    d: &mut [f64],
    k: &mut [f64],
) {
    write_row_major(&imp.mass, m);
    write_row_major(&imp.damping, d);
    match &imp.stiffness {
        JointStiffness::Joint(s) => write_row_major(s, k),
        JointStiffness::Quasi(s) => write_row_major(s, k),
    }
}

/// One state, from vectors already read (the fast path of `map_to_joint`).
fn joint_one<R, const N: usize, const M: usize>(
    py: Python<'_>,
    r: &R,
    method: Method,
    q: &Vector<N>,
    qd: &Vector<N>,
    w: &Vector<M>,
    cart: &CartesianImpedance<M>,
) -> PyJointImpedance
where
    R: SerialChain<N, M>,
{
    let mut kin = KinematicState::<N, M, R::Pose>::default();
    r.kinematic_state_into(q, qd, w, &mut kin);
    let imp = impmap::mapping::map_to_joint(method, &kin, cart);
    let (stiffness, kind) = match &imp.stiffness {
        JointStiffness::Joint(k) => (matrix_out(py, k, &[N, N]), "joint"),
        JointStiffness::Quasi(k) => (matrix_out(py, k, &[N, M]), "quasi"),
    };
    PyJointImpedance {
        mass: matrix_out(py, &imp.mass, &[N, N]).into_any().unbind(),
        damping: matrix_out(py, &imp.damping, &[N, N]).into_any().unbind(),
        stiffness: stiffness.into_any().unbind(),
        method: method.name(),
        stiffness_kind: kind,
    }
}

#[allow(clippy::too_many_arguments)]
fn joint_impl<'py, R, const N: usize, const M: usize>(
    py: Python<'py>,
    r: &R,
    method: Method,
    q: &StateArg<'_>,
    qd: Option<&StateArg<'_>>,
    w: Option<&StateArg<'_>>,
    cart: &CartesianImpedance<M>,
) -> PyResult<PyJointImpedance>
where
    R: SerialChain<N, M> + Sync,
{
    let n = batch_len(&[("q", Some(q)), ("qd", qd), ("wrench", w)])?;
    let kc = stiffness_cols(method, N, M);
    let (lead, count): (Vec<usize>, usize) = match n {
        Some(n) => (vec![n], n),
        None => (vec![], 1),
    };
    let shape = |c: usize| -> Vec<usize> { lead.iter().copied().chain([N, c]).collect() };
    let (am, ad, ak) = (
        new_array(py, &shape(N)),
        new_array(py, &shape(N)),
        new_array(py, &shape(kc)),
    );
    {
        // SAFETY: the arrays were just created, are C-contiguous and not shared yet.
        let (sm, sd, sk) = unsafe { (am.as_slice_mut(), ad.as_slice_mut(), ak.as_slice_mut()) };
        let (Ok(sm), Ok(sd), Ok(sk)) = (sm, sd, sk) else {
            return Err(crate::ImpmapRuntimeError::new_err(
                "output arrays are not contiguous",
            ));
        };
        let qr = Rows::new(q.rows());
        let qdr = qd.map(|a| Rows::new(a.rows()));
        let wr = w.map(|a| Rows::new(a.rows()));
        let mut work = move || {
            let mut kin = KinematicState::<N, M, R::Pose>::default();
            let outs = sm
                .chunks_exact_mut(N * N)
                .zip(sd.chunks_exact_mut(N * N))
                .zip(sk.chunks_exact_mut(N * kc))
                .take(count);
            for (i, ((om, od), ok)) in outs.enumerate() {
                let qv = qr.load::<N>(i);
                let qdv = qdr.as_ref().map_or_else(Vector::zeros, |a| a.load::<N>(i));
                let wv = wr.as_ref().map_or_else(Vector::zeros, |a| a.load::<M>(i));
                r.kinematic_state_into(&qv, &qdv, &wv, &mut kin);
                let imp = impmap::mapping::map_to_joint(method, &kin, cart);
                write_joint(&imp, om, od, ok);
            }
        };
        if count >= 256 {
            py.detach(work);
        } else {
            work();
        }
    }
    Ok(PyJointImpedance {
        mass: am.into_any().unbind(),
        damping: ad.into_any().unbind(),
        stiffness: ak.into_any().unbind(),
        method: method.name(),
        stiffness_kind: if method == Method::Ldmm { "quasi" } else { "joint" },
    })
}

/// `map_to_joint(method, robot, q, qd, wrench, gains)`: the joint-space image of the Cartesian
/// impedance `gains` under `method` (`"smm"`, `"cct"` or `"ldmm"`), at one state or a batch.
///
/// - `q`: joint positions, `(N,)` or `(n, N)` [rad or m];
/// - `qd`: joint rates, same shapes [rad/s], or `None` for zeros (used by LDMM's `J̇`);
/// - `wrench`: the external force (wrench) at the tip, `(M,)` or `(n, M)` [N, N·m], base axes,
///   or `None` for zeros (used by CCT's `K_g`);
/// - `gains`: a `CartesianGains` of dimension `M`.
///
/// A `(k,)` argument next to batched ones applies to every state. Returns a `JointImpedance`.
#[pyfunction]
#[pyo3(signature = (method, robot, q, qd, wrench, gains))]
fn map_to_joint(
    py: Python<'_>,
    method: &Bound<'_, PyAny>,
    robot: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    qd: Option<&Bound<'_, PyAny>>,
    wrench: Option<&Bound<'_, PyAny>>,
    gains: &Bound<'_, PyAny>,
) -> PyResult<PyJointImpedance> {
    let method = parse_method(method)?;
    let robot = robot_arg(robot)?.get();
    let gains = gains_arg(gains)?;
    let g = gains.get();
    g.check_dim(robot.inner.task_dim())?;
    with_robot!(&robot.inner, r, N, M => {
        let cart = g.impedance::<M>();
        if let (Some(qv), Some(qdv), Some(wv)) = (fast_vec::<N>(q), fast_opt_vec::<N>(qd), fast_opt_vec::<M>(wrench)) {
            return Ok(joint_one::<_, N, M>(py, r, method, &qv, &qdv, &wv, &cart));
        }
        let q = state_arg(q, "q", N)?;
        let qd = opt_state_arg(qd, "qd", N)?;
        let w = opt_state_arg(wrench, "wrench", M)?;
        joint_impl::<_, N, M>(py, r, method, &q, qd.as_ref(), w.as_ref(), &cart)
    })
}

pub(crate) fn gains_arg<'a, 'py>(obj: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyCartesianGains>> {
    obj.cast::<PyCartesianGains>()
        .map_err(|_| shape_err("`gains` must be an impmap.CartesianGains(mass, damping, stiffness)"))
}

/// A joint matrix argument: `(r, c)` for every state or `(n, r, c)` per state.
struct JointMat<'py> {
    arr: crate::arrays::ArrIn<'py>,
    batch: Option<usize>,
}

fn joint_mat<'py>(obj: &Bound<'py, PyAny>, name: &str, r: usize, c: usize) -> PyResult<JointMat<'py>> {
    let expected = format!("({r}, {c}) or (n, {r}, {c})");
    let arr = array_in(obj, name, &expected)?;
    let shape = arr.shape();
    let batch = match shape.as_slice() {
        [a, b] if *a == r && *b == c => None,
        [n, a, b] if *a == r && *b == c => Some(*n),
        _ => {
            return Err(shape_err(format!(
                "`{name}` must have shape {expected}; got shape {}",
                shape_str(&shape)
            )))
        }
    };
    check_finite(&arr.view(), name)?;
    Ok(JointMat { arr, batch })
}

fn mat_at<const R: usize, const C: usize>(v: &ArrayViewD<'_, f64>, i: usize) -> Matrix<R, C> {
    if v.ndim() == 2 {
        Matrix::<R, C>::from_fn(|a, b| v[[a, b]])
    } else {
        Matrix::<R, C>::from_fn(|a, b| v[[i, a, b]])
    }
}

/// The inverse mapping for a square task (`N = M = D`).
#[allow(clippy::too_many_arguments)]
fn cartesian_impl<'py, R, const N: usize, const M: usize, const D: usize>(
    py: Python<'py>,
    r: &R,
    method: Method,
    q: &StateArg<'_>,
    qd: Option<&StateArg<'_>>,
    w: Option<&StateArg<'_>>,
    joint: [&JointMat<'_>; 3],
) -> PyResult<PyCartesianImpedance>
where
    R: SerialChain<N, M>,
{
    if N != D || M != D {
        return Err(shape_err("map_to_cartesian needs a square Jacobian"));
    }
    let mut n = batch_len(&[("q", Some(q)), ("qd", qd), ("wrench", w)])?;
    for (name, j) in ["joint.mass", "joint.damping", "joint.stiffness"]
        .iter()
        .zip(joint)
    {
        if let Some(b) = j.batch {
            match n {
                None => n = Some(b),
                Some(k) if k != b => {
                    return Err(shape_err(format!(
                        "`{name}` has {b} states but the state arguments have {k}"
                    )))
                }
                _ => {}
            }
        }
    }
    let (lead, count): (Vec<usize>, usize) = match n {
        Some(n) => (vec![n], n),
        None => (vec![], 1),
    };
    let shape: Vec<usize> = lead.iter().copied().chain([D, D]).collect();
    let outs = [
        new_array(py, &shape),
        new_array(py, &shape),
        new_array(py, &shape),
    ];
    let qr = q.rows();
    let qdr = qd.map(StateArg::rows);
    let wr = w.map(StateArg::rows);
    let views = [joint[0].arr.view(), joint[1].arr.view(), joint[2].arr.view()];
    let mut kin = KinematicState::<N, M, R::Pose>::default();
    let mut result = Vec::with_capacity(count);
    for i in 0..count {
        let qv = load::<N>(&qr, i);
        let qdv = qdr.as_ref().map_or_else(Vector::zeros, |a| load::<N>(a, i));
        let wv = wr.as_ref().map_or_else(Vector::zeros, |a| load::<M>(a, i));
        r.kinematic_state_into(&qv, &qdv, &wv, &mut kin);
        let sq = KinematicState::<D, D> {
            x: Vector::<D>::zeros(),
            j: Matrix::<D, D>::from_column_slice(kin.j.as_slice()),
            j_dot: Matrix::<D, D>::from_column_slice(kin.j_dot.as_slice()),
            k_g: Matrix::<D, D>::from_column_slice(kin.k_g.as_slice()),
        };
        let k = mat_at::<D, D>(&views[2], i);
        let imp = JointImpedance::<D, D> {
            mass: mat_at::<D, D>(&views[0], i),
            damping: mat_at::<D, D>(&views[1], i),
            stiffness: if method == Method::Ldmm {
                JointStiffness::Quasi(k)
            } else {
                JointStiffness::Joint(k)
            },
        };
        result.push(impmap::mapping::map_to_cartesian(method, &sq, &imp).map_err(core_err)?);
    }
    for (a, pick) in outs.iter().zip(0..3) {
        // SAFETY: the arrays were just created, are C-contiguous and not shared yet.
        let s = unsafe { a.as_slice_mut() }
            .map_err(|_| crate::ImpmapRuntimeError::new_err("output arrays are not contiguous"))?;
        for (i, c) in result.iter().enumerate() {
            let m = match pick {
                0 => &c.mass,
                1 => &c.damping,
                _ => &c.stiffness,
            };
            write_row_major(m, &mut s[i * D * D..(i + 1) * D * D]);
        }
    }
    let [m, d, k] = outs;
    Ok(PyCartesianImpedance {
        mass: m.into_any().unbind(),
        damping: d.into_any().unbind(),
        stiffness: k.into_any().unbind(),
    })
}

/// `map_to_cartesian(method, robot, q, qd, wrench, joint)`: the Cartesian impedance whose
/// joint-space image under `method` is `joint` (spec §3, joint → Cartesian), for a square
/// task (`N = M`: the 2R arm, a 3-joint position chain, a 6-joint pose chain).
///
/// `joint` is a `JointImpedance` (as `map_to_joint` returns) or a tuple `(mass, damping,
/// stiffness)` of `(N, N)` or `(n, N, N)` arrays (LDMM's stiffness is the quasi-stiffness
/// `Jᵀ K_x`). `q`, `qd`, `wrench` as for `map_to_joint`. Returns a `CartesianImpedance`.
/// Raises `SingularityError` where `J` cannot be inverted.
#[pyfunction]
#[pyo3(signature = (method, robot, q, qd, wrench, joint))]
fn map_to_cartesian(
    py: Python<'_>,
    method: &Bound<'_, PyAny>,
    robot: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    qd: Option<&Bound<'_, PyAny>>,
    wrench: Option<&Bound<'_, PyAny>>,
    joint: &Bound<'_, PyAny>,
) -> PyResult<PyCartesianImpedance> {
    let method = parse_method(method)?;
    let robot = robot_arg(robot)?.get();
    let (nj, mt) = (robot.inner.dof(), robot.inner.task_dim());
    if nj != mt {
        return Err(shape_err(format!(
            "map_to_cartesian needs a square Jacobian (N = M); this robot has N = {nj} joints and a task of dimension M = {mt}"
        )));
    }
    let (jm, jd, jk) = match joint.cast::<PyJointImpedance>() {
        Ok(j) => {
            let j = j.get();
            if j.method != method.name() {
                return Err(ImpmapValueError::new_err(format!(
                    "`joint` was mapped with {:?}, not {:?}",
                    j.method,
                    method.name()
                )));
            }
            (
                j.mass.bind(py).clone(),
                j.damping.bind(py).clone(),
                j.stiffness.bind(py).clone(),
            )
        }
        Err(_) => joint
            .extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>, Bound<'_, PyAny>)>()
            .map_err(|_| {
                shape_err("`joint` must be a JointImpedance or a tuple (mass, damping, stiffness) of arrays")
            })?,
    };
    with_robot!(&robot.inner, r, N, M => {
        let q = state_arg(q, "q", N)?;
        let qd = opt_state_arg(qd, "qd", N)?;
        let w = opt_state_arg(wrench, "wrench", M)?;
        let mats = [
            joint_mat(&jm, "joint.mass", N, N)?,
            joint_mat(&jd, "joint.damping", N, N)?,
            joint_mat(&jk, "joint.stiffness", N, stiffness_cols(method, N, M))?,
        ];
        let refs = [&mats[0], &mats[1], &mats[2]];
        match N {
            2 => cartesian_impl::<_, N, M, 2>(py, r, method, &q, qd.as_ref(), w.as_ref(), refs),
            3 => cartesian_impl::<_, N, M, 3>(py, r, method, &q, qd.as_ref(), w.as_ref(), refs),
            6 => cartesian_impl::<_, N, M, 6>(py, r, method, &q, qd.as_ref(), w.as_ref(), refs),
            _ => Err(shape_err(format!("map_to_cartesian supports square tasks of dimension 2, 3 or 6; got {N}"))),
        }
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyJointImpedance>()?;
    m.add_function(wrap_pyfunction!(map_to_joint, m)?)?;
    m.add_function(wrap_pyfunction!(map_to_cartesian, m)?)?;
    Ok(())
}
