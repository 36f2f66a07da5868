//! Robots: `Robot` (any serial chain: a planar arm, or a URDF chain with a pose or position
//! task) and its subclass `PlanarArm`; `fum_scara()`.

use crate::arrays::{matrix_out, opt_state_arg, state_arg, vec_out};
use crate::shape_err;
use crate::{core_err, ImpmapValueError, UrdfError};
use impmap::robot::{AnyChain, Chain, ChainSelection, KinematicState, PlanarArm, Pose, SerialChain, GRAVITY};
use impmap::{Matrix, Vector};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// A planar arm of 1 to 7 links (task: the tip position, `M = 2`).
#[derive(Debug, Clone)]
pub(crate) enum Planar {
    P1(PlanarArm<1>),
    P2(PlanarArm<2>),
    P3(PlanarArm<3>),
    P4(PlanarArm<4>),
    P5(PlanarArm<5>),
    P6(PlanarArm<6>),
    P7(PlanarArm<7>),
}

/// The robot inside a `Robot`. Built once per Python object and never moved afterwards, so the
/// size of the chain variant does not matter (as for the core's `AnyChain`).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub(crate) enum RobotImpl {
    Planar(Planar),
    /// A URDF chain; `pose` selects the 6-D pose task, else the 3-D position task.
    Chain {
        chain: AnyChain,
        pose: bool,
    },
}

/// Runs `$body` with `$r` bound to the concrete robot (`&PlanarArm<N>` or `&Chain<N>`) and the
/// constants `$n` (joints) and `$m` (task dimension) in scope. Generic code in the body must
/// name `N` and `M` (`f::<_, N, M>(r, …)`), since a `Chain<N>` is both a pose and a position
/// chain.
macro_rules! with_robot {
    ($robot:expr, $r:ident, $n:ident, $m:ident => $body:expr) => {{
        use impmap::robot::AnyChain as __A;
        use $crate::robot::{Planar as __P, RobotImpl as __R};
        match $robot {
            __R::Planar(__P::P1($r)) => {
                const $n: usize = 1;
                const $m: usize = 2;
                $body
            }
            __R::Planar(__P::P2($r)) => {
                const $n: usize = 2;
                const $m: usize = 2;
                $body
            }
            __R::Planar(__P::P3($r)) => {
                const $n: usize = 3;
                const $m: usize = 2;
                $body
            }
            __R::Planar(__P::P4($r)) => {
                const $n: usize = 4;
                const $m: usize = 2;
                $body
            }
            __R::Planar(__P::P5($r)) => {
                const $n: usize = 5;
                const $m: usize = 2;
                $body
            }
            __R::Planar(__P::P6($r)) => {
                const $n: usize = 6;
                const $m: usize = 2;
                $body
            }
            __R::Planar(__P::P7($r)) => {
                const $n: usize = 7;
                const $m: usize = 2;
                $body
            }
            __R::Chain {
                chain: __A::J1($r),
                pose: true,
            } => {
                const $n: usize = 1;
                const $m: usize = 6;
                $body
            }
            __R::Chain {
                chain: __A::J2($r),
                pose: true,
            } => {
                const $n: usize = 2;
                const $m: usize = 6;
                $body
            }
            __R::Chain {
                chain: __A::J3($r),
                pose: true,
            } => {
                const $n: usize = 3;
                const $m: usize = 6;
                $body
            }
            __R::Chain {
                chain: __A::J4($r),
                pose: true,
            } => {
                const $n: usize = 4;
                const $m: usize = 6;
                $body
            }
            __R::Chain {
                chain: __A::J5($r),
                pose: true,
            } => {
                const $n: usize = 5;
                const $m: usize = 6;
                $body
            }
            __R::Chain {
                chain: __A::J6($r),
                pose: true,
            } => {
                const $n: usize = 6;
                const $m: usize = 6;
                $body
            }
            __R::Chain {
                chain: __A::J7($r),
                pose: true,
            } => {
                const $n: usize = 7;
                const $m: usize = 6;
                $body
            }
            __R::Chain {
                chain: __A::J1($r),
                pose: false,
            } => {
                const $n: usize = 1;
                const $m: usize = 3;
                $body
            }
            __R::Chain {
                chain: __A::J2($r),
                pose: false,
            } => {
                const $n: usize = 2;
                const $m: usize = 3;
                $body
            }
            __R::Chain {
                chain: __A::J3($r),
                pose: false,
            } => {
                const $n: usize = 3;
                const $m: usize = 3;
                $body
            }
            __R::Chain {
                chain: __A::J4($r),
                pose: false,
            } => {
                const $n: usize = 4;
                const $m: usize = 3;
                $body
            }
            __R::Chain {
                chain: __A::J5($r),
                pose: false,
            } => {
                const $n: usize = 5;
                const $m: usize = 3;
                $body
            }
            __R::Chain {
                chain: __A::J6($r),
                pose: false,
            } => {
                const $n: usize = 6;
                const $m: usize = 3;
                $body
            }
            __R::Chain {
                chain: __A::J7($r),
                pose: false,
            } => {
                const $n: usize = 7;
                const $m: usize = 3;
                $body
            }
        }
    }};
}
pub(crate) use with_robot;

impl RobotImpl {
    pub(crate) fn dof(&self) -> usize {
        match self {
            RobotImpl::Planar(p) => match p {
                Planar::P1(_) => 1,
                Planar::P2(_) => 2,
                Planar::P3(_) => 3,
                Planar::P4(_) => 4,
                Planar::P5(_) => 5,
                Planar::P6(_) => 6,
                Planar::P7(_) => 7,
            },
            RobotImpl::Chain { chain, .. } => chain.dof(),
        }
    }
    pub(crate) fn task_dim(&self) -> usize {
        match self {
            RobotImpl::Planar(_) => 2,
            RobotImpl::Chain { pose: true, .. } => 6,
            RobotImpl::Chain { pose: false, .. } => 3,
        }
    }
}

/// The pose of a chain as Python sees it: the task vector (or tip position) and, for a pose
/// task, the rotation matrix.
pub(crate) trait PoseOut {
    fn position(&self) -> Vec<f64>;
    fn rotation(&self) -> Option<Matrix<3, 3>>;
}

impl<const M: usize> PoseOut for Vector<M> {
    fn position(&self) -> Vec<f64> {
        self.as_slice().to_vec()
    }
    fn rotation(&self) -> Option<Matrix<3, 3>> {
        None
    }
}

impl PoseOut for Pose {
    fn position(&self) -> Vec<f64> {
        self.position.as_slice().to_vec()
    }
    fn rotation(&self) -> Option<Matrix<3, 3>> {
        Some(self.rotation)
    }
}

/// A serial robot: kinematics `X`, `J`, `J̇`, `K_g` and the singularity measure, exact.
///
/// Build one with `PlanarArm(link_lengths)`, `fum_scara()` or `Robot.from_urdf(...)`. A robot
/// is immutable; share it freely between threads and calls.
#[pyclass(module = "impmap", frozen, subclass, name = "Robot")]
pub(crate) struct PyRobot {
    pub(crate) inner: RobotImpl,
    /// What `repr` shows.
    label: String,
}

/// A planar arm of revolute joints about parallel axes; the task is the tip position `(x, y)`
/// [m] in the base frame. The FUM SCARA's planar part is `PlanarArm([0.4, 0.3])`.
#[pyclass(module = "impmap", frozen, extends = PyRobot, name = "PlanarArm")]
pub(crate) struct PyPlanarArm {}

fn planar_impl(lengths: &[f64]) -> PyResult<RobotImpl> {
    fn arm<const N: usize>(l: &[f64]) -> PyResult<PlanarArm<N>> {
        let mut a = [0.0; N];
        a.copy_from_slice(l);
        PlanarArm::new(a).map_err(core_err)
    }
    let p = match lengths.len() {
        1 => Planar::P1(arm(lengths)?),
        2 => Planar::P2(arm(lengths)?),
        3 => Planar::P3(arm(lengths)?),
        4 => Planar::P4(arm(lengths)?),
        5 => Planar::P5(arm(lengths)?),
        6 => Planar::P6(arm(lengths)?),
        7 => Planar::P7(arm(lengths)?),
        n => {
            return Err(shape_err(format!(
                "`link_lengths` must have shape (n,) with 1 <= n <= 7; got {n} lengths"
            )))
        }
    };
    Ok(RobotImpl::Planar(p))
}

fn planar_init(lengths: &[f64]) -> PyResult<PyClassInitializer<PyPlanarArm>> {
    let inner = planar_impl(lengths)?;
    let label = format!("PlanarArm(link_lengths={lengths:?})");
    Ok(PyClassInitializer::from(PyRobot { inner, label }).add_subclass(PyPlanarArm {}))
}

#[pymethods]
impl PyPlanarArm {
    /// `PlanarArm(link_lengths)`: link lengths [m], 1 to 7 of them, each finite and > 0.
    #[new]
    fn new(link_lengths: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        let a = crate::arrays::array_in(link_lengths, "link_lengths", "(n,)")?;
        let v = a.view();
        if v.ndim() != 1 {
            return Err(shape_err(format!(
                "`link_lengths` must have shape (n,); got shape {}",
                crate::arrays::shape_str(v.shape())
            )));
        }
        let l: Vec<f64> = v.iter().copied().collect();
        planar_init(&l)
    }

    /// Link lengths `l₁ … l_N` [m], shape `(N,)`.
    #[getter]
    fn link_lengths<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArrayDyn<f64>> {
        let py = slf.py();
        let base = slf.as_super();
        let l: Vec<f64> = match &base.inner {
            RobotImpl::Planar(p) => match p {
                Planar::P1(a) => a.link_lengths().to_vec(),
                Planar::P2(a) => a.link_lengths().to_vec(),
                Planar::P3(a) => a.link_lengths().to_vec(),
                Planar::P4(a) => a.link_lengths().to_vec(),
                Planar::P5(a) => a.link_lengths().to_vec(),
                Planar::P6(a) => a.link_lengths().to_vec(),
                Planar::P7(a) => a.link_lengths().to_vec(),
            },
            RobotImpl::Chain { .. } => Vec::new(),
        };
        vec_out(py, &l)
    }
}

/// `fum_scara()`: the planar part of the FUM SCARA, `l₁ = 0.4 m`, `l₂ = 0.3 m` (the paper's
/// robot).
#[pyfunction]
fn fum_scara(py: Python<'_>) -> PyResult<Py<PyPlanarArm>> {
    let a = PlanarArm::fum_scara();
    Py::new(py, planar_init(a.link_lengths())?)
}

/// Kinematics at one state; see `Robot.kinematics`.
#[pyclass(module = "impmap", frozen, name = "Kinematics")]
pub(crate) struct PyKinematics {
    /// The task vector `X(θ)`, shape `(M,)` [m], for a position task; the tip position `p`,
    /// shape `(3,)` [m], for a pose task. Base frame.
    #[pyo3(get)]
    x: Py<PyAny>,
    /// `base_R_tip`, shape `(3, 3)`, for a pose task; `None` otherwise.
    #[pyo3(get)]
    rotation: Py<PyAny>,
    /// Jacobian `J = ∂X/∂θ`, shape `(M, N)` [m/rad] (pose task: linear rows first, then
    /// angular [rad/rad], LOCAL_WORLD_ALIGNED).
    #[pyo3(get)]
    j: Py<PyAny>,
    /// `J̇ = Σₖ (∂J/∂θₖ) θ̇ₖ`, shape `(M, N)`.
    #[pyo3(get)]
    j_dot: Py<PyAny>,
    /// Geometric stiffness `K_g = ∂(Jᵀ w)/∂θ` for the wrench held fixed, shape `(N, N)`
    /// [N·m/rad]; row = torque component, column = joint.
    #[pyo3(get)]
    k_g: Py<PyAny>,
    /// Normalised distance from a singularity (dimensionless; `|sin θ₂|` for the 2R arm).
    #[pyo3(get)]
    singularity_measure: f64,
}

#[pymethods]
impl PyKinematics {
    fn __repr__(&self) -> String {
        format!("Kinematics(singularity_measure={})", self.singularity_measure)
    }
}

fn kinematics_impl<R, const N: usize, const M: usize>(
    py: Python<'_>,
    r: &R,
    q: &Vector<N>,
    qd: &Vector<N>,
    w: &Vector<M>,
) -> PyResult<PyKinematics>
where
    R: SerialChain<N, M>,
    R::Pose: PoseOut,
{
    let mut kin = KinematicState::<N, M, R::Pose>::default();
    r.kinematic_state_into(q, qd, w, &mut kin);
    let measure = r.singularity_measure(&kin.j);
    let rotation = match kin.x.rotation() {
        Some(rot) => matrix_out(py, &rot, &[3, 3]).into_any().unbind(),
        None => py.None(),
    };
    Ok(PyKinematics {
        x: vec_out(py, &kin.x.position()).into_any().unbind(),
        rotation,
        j: matrix_out(py, &kin.j, &[M, N]).into_any().unbind(),
        j_dot: matrix_out(py, &kin.j_dot, &[M, N]).into_any().unbind(),
        k_g: matrix_out(py, &kin.k_g, &[N, N]).into_any().unbind(),
        singularity_measure: measure,
    })
}

/// One state's `q` (required), `qd` and `wrench` (zeros when `None`) as vectors.
pub(crate) fn one_state<const N: usize, const M: usize>(
    q: &Bound<'_, PyAny>,
    qd: Option<&Bound<'_, PyAny>>,
    wrench: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vector<N>, Vector<N>, Vector<M>)> {
    if let (Some(qv), Some(qdv), Some(wv)) = (
        crate::arrays::fast_vec::<N>(q),
        crate::arrays::fast_opt_vec::<N>(qd),
        crate::arrays::fast_opt_vec::<M>(wrench),
    ) {
        return Ok((qv, qdv, wv));
    }
    let one = |name: &str, k: usize| format!("`{name}` must have shape ({k},) here (one state)");
    let q = state_arg(q, "q", N)?;
    if q.batch.is_some() {
        return Err(shape_err(one("q", N)));
    }
    let qd = opt_state_arg(qd, "qd", N)?;
    let w = opt_state_arg(wrench, "wrench", M)?;
    if qd.as_ref().is_some_and(|a| a.batch.is_some()) {
        return Err(shape_err(one("qd", N)));
    }
    if w.as_ref().is_some_and(|a| a.batch.is_some()) {
        return Err(shape_err(one("wrench", M)));
    }
    let qv = crate::arrays::load::<N>(&q.rows(), 0);
    let qdv = qd.map_or_else(Vector::zeros, |a| crate::arrays::load::<N>(&a.rows(), 0));
    let wv = w.map_or_else(Vector::zeros, |a| crate::arrays::load::<M>(&a.rows(), 0));
    Ok((qv, qdv, wv))
}

/// `AnyChain` with its singularity measure normalised at `q0`.
fn with_reference(chain: AnyChain, q0: &[f64]) -> PyResult<AnyChain> {
    macro_rules! arm {
        ($c:expr, $v:ident, $n:literal) => {{
            if q0.len() != $n {
                return Err(shape_err(format!(
                    "`reference` must have shape ({},); got {} values",
                    $n,
                    q0.len()
                )));
            }
            AnyChain::$v(
                $c.with_reference(&Vector::<$n>::from_column_slice(q0))
                    .map_err(core_err)?,
            )
        }};
    }
    Ok(match chain {
        AnyChain::J1(c) => arm!(c, J1, 1),
        AnyChain::J2(c) => arm!(c, J2, 2),
        AnyChain::J3(c) => arm!(c, J3, 3),
        AnyChain::J4(c) => arm!(c, J4, 4),
        AnyChain::J5(c) => arm!(c, J5, 5),
        AnyChain::J6(c) => arm!(c, J6, 6),
        AnyChain::J7(c) => arm!(c, J7, 7),
    })
}

fn chain_ref<const N: usize>(r: &RobotImpl) -> Option<&Chain<N>> {
    let any = match r {
        RobotImpl::Chain { chain, .. } => chain,
        RobotImpl::Planar(_) => return None,
    };
    impmap::with_chain!(any, c, K => {
        if K == N {
            // SAFETY-free downcast: the const check above makes the types equal.
            (c as &dyn std::any::Any).downcast_ref::<Chain<N>>()
        } else {
            None
        }
    })
}

#[pymethods]
impl PyRobot {
    /// `Robot.from_urdf(path, tip, base=None, lock=None, task="pose", reference=None)`: the
    /// serial chain of a URDF file from `base` (default: the root link) to the link `tip`.
    ///
    /// `lock` maps joint names to values [rad or m] held fixed; `task` is `"pose"` (6-D: tip
    /// position and orientation, wrench `[f; m]`) or `"position"` (3-D: tip position, force);
    /// `reference` is the joint vector at which the singularity measure is 1 (default θ = 0).
    #[staticmethod]
    #[pyo3(signature = (path, tip, base=None, lock=None, task="pose", reference=None))]
    fn from_urdf(
        path: PathBuf,
        tip: &str,
        base: Option<String>,
        lock: Option<&Bound<'_, PyDict>>,
        task: &str,
        reference: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let pose = match task {
            "pose" => true,
            "position" => false,
            other => {
                return Err(ImpmapValueError::new_err(format!(
                    "`task` must be \"pose\" or \"position\"; got {other:?}"
                )))
            }
        };
        let mut locked = Vec::new();
        if let Some(d) = lock {
            for (k, v) in d.iter() {
                let name: String = k
                    .extract()
                    .map_err(|_| shape_err("`lock` must map joint names (str) to values (float)"))?;
                let value: f64 = v
                    .extract()
                    .map_err(|_| shape_err(format!("`lock[{name:?}]` must be a float [rad or m]")))?;
                locked.push((name, value));
            }
        }
        let sel = ChainSelection {
            base,
            tip: tip.to_owned(),
            lock: locked,
        };
        let spec = impmap::robot::chain_from_urdf_file(&path, &sel)
            .map_err(|e| UrdfError::new_err(e.to_string()))?;
        let mut chain = AnyChain::new(&spec).map_err(|e| UrdfError::new_err(e.to_string()))?;
        if let Some(r) = reference.filter(|r| !r.is_none()) {
            let a = crate::arrays::array_in(r, "reference", &format!("({},)", chain.dof()))?;
            crate::arrays::check_finite(&a.view(), "reference")?;
            let v: Vec<f64> = a.view().iter().copied().collect();
            chain = with_reference(chain, &v)?;
        }
        let label = format!(
            "Robot.from_urdf({:?}, tip={:?}, task={task:?}, dof={})",
            path.display().to_string(),
            tip,
            chain.dof()
        );
        Ok(Self {
            inner: RobotImpl::Chain { chain, pose },
            label,
        })
    }

    /// Number of joints `N`.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// Task dimension `M`: 2 (planar arm), 3 (position task) or 6 (pose task).
    #[getter]
    fn task_dim(&self) -> usize {
        self.inner.task_dim()
    }

    /// The moving joints' names, base to tip (`joint1`, `joint2`, … for a planar arm).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        match &self.inner {
            RobotImpl::Chain { chain, .. } => chain.joint_names().to_vec(),
            RobotImpl::Planar(_) => (1..=self.inner.dof()).map(|i| format!("joint{i}")).collect(),
        }
    }

    /// `kinematics(q, qd=None, wrench=None)` at one state: joint positions `q` (N,) [rad or
    /// m], rates `qd` (N,) [rad/s] (zeros if `None`), and the wrench `wrench` (M,) [N, N·m],
    /// base axes (zeros if `None`). Returns a `Kinematics`: `x` (and `rotation` for a pose
    /// task), `j`, `j_dot`, `k_g`, `singularity_measure`.
    #[pyo3(signature = (q, qd=None, wrench=None))]
    fn kinematics(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        wrench: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyKinematics> {
        with_robot!(&self.inner, r, N, M => {
            let (q, qd, w) = one_state::<N, M>(q, qd, wrench)?;
            kinematics_impl::<_, N, M>(py, r, &q, &qd, &w)
        })
    }

    /// `mass_matrix(q)`: the joint-space mass matrix `M(θ)` of a URDF chain (CRBA), shape
    /// `(N, N)` [kg·m², kg for prismatic rows]. A planar arm has no inertias: `ImpmapValueError`.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
        macro_rules! go {
            ($($n:literal),*) => {
                match self.inner.dof() {
                    $($n => {
                        let c = chain_ref::<$n>(&self.inner).ok_or_else(no_dynamics)?;
                        let (q, _, _) = one_state::<$n, 1>(q, None, None)?;
                        Ok(matrix_out(py, &c.mass_matrix(&q), &[$n, $n]))
                    })*
                    _ => Err(no_dynamics()),
                }
            };
        }
        go!(1, 2, 3, 4, 5, 6, 7)
    }

    /// `nonlinear_effects(q, qd, gravity=None)`: `C(θ, θ̇) θ̇ + g(θ)` of a URDF chain (RNEA),
    /// shape `(N,)` [N·m or N]; `gravity` (3,) [m/s²] in base axes, default `(0, 0, −9.81)`.
    #[pyo3(signature = (q, qd, gravity=None))]
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
        let g = match gravity.filter(|g| !g.is_none()) {
            Some(g) => {
                let a = state_arg(g, "gravity", 3)?;
                if a.batch.is_some() {
                    return Err(shape_err("`gravity` must have shape (3,)"));
                }
                crate::arrays::load::<3>(&a.rows(), 0)
            }
            None => GRAVITY,
        };
        macro_rules! go {
            ($($n:literal),*) => {
                match self.inner.dof() {
                    $($n => {
                        let c = chain_ref::<$n>(&self.inner).ok_or_else(no_dynamics)?;
                        let (q, qd, _) = one_state::<$n, 1>(q, Some(qd), None)?;
                        Ok(vec_out(py, c.nonlinear_effects(&q, &qd, &g).as_slice()))
                    })*
                    _ => Err(no_dynamics()),
                }
            };
        }
        go!(1, 2, 3, 4, 5, 6, 7)
    }

    fn __repr__(&self) -> String {
        self.label.clone()
    }
}

fn no_dynamics() -> PyErr {
    ImpmapValueError::new_err(
        "this robot has no rigid-body model: mass_matrix and nonlinear_effects need a URDF chain with inertials (Robot.from_urdf)",
    )
}

/// The robot argument `obj` (a `Robot` or `PlanarArm`).
pub(crate) fn robot_arg<'a, 'py>(obj: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyRobot>> {
    obj.cast::<PyRobot>().map_err(|_| {
        let ty = obj
            .get_type()
            .name()
            .map_or_else(|_| "?".to_string(), |n: Bound<'_, PyString>| n.to_string());
        shape_err(format!(
            "`robot` must be an impmap.Robot (PlanarArm, fum_scara() or Robot.from_urdf); got {ty}"
        ))
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobot>()?;
    m.add_class::<PyPlanarArm>()?;
    m.add_class::<PyKinematics>()?;
    m.add_function(wrap_pyfunction!(fum_scara, m)?)?;
    Ok(())
}
