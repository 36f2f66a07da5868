//! `impmap_model`: a robot and its task, built once and read-only afterwards; the kinematics
//! and joint-space mappings at one state, as plain functions over it.

use crate::{
    c_str, guarded, impmap_method, impmap_status, impmap_task, method_of, realtime, status_of, Failure,
    IMPMAP_TASK_PLANAR, IMPMAP_TASK_POSE, IMPMAP_TASK_POSITION,
};
use impmap::law::nullspace;
use impmap::mapping::{map_to_joint, JointStiffness};
use impmap::robot::{chain_from_urdf_str, AnyChain, Chain, ChainSelection, PlanarArm, SerialChain};
use impmap::{with_chain, CartesianImpedance, Matrix, Vector};
use std::ffi::{c_char, CString};

use impmap_status::{
    IMPMAP_DIMENSION, IMPMAP_NON_FINITE, IMPMAP_NULL_ARG, IMPMAP_OK, IMPMAP_OUT_OF_RANGE, IMPMAP_PARSE,
};

/// The task a model controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// Position and orientation of the tip, `M = 6`.
    Pose,
    /// Position of the tip origin, `M = 3`.
    Position,
    /// The planar arm's `(x, y)`, `M = 2`.
    Planar,
}

impl Task {
    /// The task dimension `M`.
    #[must_use]
    pub fn dim(self) -> usize {
        match self {
            Task::Pose => 6,
            Task::Position => 3,
            Task::Planar => 2,
        }
    }
    /// The name used in configuration files and messages.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Task::Pose => "pose",
            Task::Position => "position",
            Task::Planar => "planar",
        }
    }
}

/// The robot of a model.
/// Built once inside the boxed model and only borrowed afterwards, so it is not boxed itself.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum Robot {
    /// A URDF chain, `N = 1 ..= 7` (singularity measure not normalised: the controller
    /// normalises its own copy at its equilibrium).
    Chain(AnyChain),
    /// The planar 2R arm (the FUM SCARA's planar part, or any link lengths).
    Planar(PlanarArm<2>),
}

/// A robot and its task: immutable once built, so it may be read by any number of threads at
/// once (`impmap_kinematics`, `impmap_map_to_joint` and `impmap_controller_new` only read it).
/// Free it with `impmap_model_free`; a controller keeps its own copy of the robot, so the model
/// may be freed while controllers built from it still run.
pub struct impmap_model {
    pub(crate) robot: Robot,
    pub(crate) task: Task,
    names: Vec<CString>,
}

impl impmap_model {
    /// Joint count `N`.
    #[must_use]
    pub fn dof(&self) -> usize {
        match &self.robot {
            Robot::Chain(c) => c.dof(),
            Robot::Planar(_) => 2,
        }
    }
    /// The moving joints' names, base to tip (`joint1`, `joint2` for the planar arm).
    #[must_use]
    pub fn joint_names(&self) -> Vec<String> {
        match &self.robot {
            Robot::Chain(c) => c.joint_names().to_vec(),
            Robot::Planar(_) => vec!["joint1".into(), "joint2".into()],
        }
    }
    fn boxed(robot: Robot, task: Task) -> Result<*mut impmap_model, Failure> {
        let mut m = impmap_model {
            robot,
            task,
            names: Vec::new(),
        };
        m.names = m
            .joint_names()
            .into_iter()
            .map(|n| CString::new(n).unwrap_or_default())
            .collect();
        Ok(Box::into_raw(Box::new(m)))
    }
}

unsafe fn set_out(out: *mut *mut impmap_model, m: *mut impmap_model) {
    // SAFETY: checked non-NULL by the callers.
    unsafe { *out = m };
}

/// Builds a model from a URDF document held in a string (as ros2_control hands over
/// `robot_description`), the chain from `base` (NULL: the root link) to `tip`, with
/// `n_locked` joints held at values (`locked_names[i]` at `locked_values[i]` [rad or m]; both
/// may be NULL when `n_locked` is 0), for the task `IMPMAP_TASK_POSE` or
/// `IMPMAP_TASK_POSITION`. On success `*out` is the new model (free it with
/// `impmap_model_free`); on failure `*out` is NULL and `err` says why, with the URDF line and
/// element where there is one (the document is named `robot_description`).
///
/// Status: `IMPMAP_NULL_ARG` (`urdf_xml`, `tip`, `out`, or a locked array while `n_locked > 0`),
/// `IMPMAP_PARSE` (malformed XML, unknown base, tip or locked joint, a joint type the chain
/// cannot hold, more than `IMPMAP_MAX_JOINTS` moving joints), `IMPMAP_OUT_OF_RANGE` (an unknown
/// task), `IMPMAP_NON_FINITE` (a locked value). Not real-time: allocates.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_from_urdf(
    urdf_xml: *const c_char,
    base: *const c_char,
    tip: *const c_char,
    locked_names: *const *const c_char,
    locked_values: *const f64,
    n_locked: usize,
    task: impmap_task,
    out: *mut *mut impmap_model,
    err: *mut c_char,
    err_len: usize,
) -> impmap_status {
    guarded(err, err_len, || {
        if out.is_null() {
            return Err(Failure::new(IMPMAP_NULL_ARG, "`out` is NULL"));
        }
        // SAFETY: non-NULL.
        unsafe { set_out(out, std::ptr::null_mut()) };
        // SAFETY: the contract gives NUL-terminated strings.
        let text = unsafe { c_str(urdf_xml, "urdf_xml") }?;
        let tip = unsafe { c_str(tip, "tip") }?.to_owned();
        let base = if base.is_null() {
            None
        } else {
            Some(unsafe { c_str(base, "base") }?.to_owned())
        };
        let task = match task {
            IMPMAP_TASK_POSE => Task::Pose,
            IMPMAP_TASK_POSITION => Task::Position,
            other => {
                return Err(Failure::new(
                    IMPMAP_OUT_OF_RANGE,
                    format!(
                    "`task` is {other}; a URDF model takes IMPMAP_TASK_POSE (0) or IMPMAP_TASK_POSITION (1)"
                ),
                ))
            }
        };
        let mut lock = Vec::with_capacity(n_locked);
        if n_locked > 0 {
            if locked_names.is_null() || locked_values.is_null() {
                return Err(Failure::new(
                    IMPMAP_NULL_ARG,
                    format!(
                        "`locked_names` and `locked_values` must both be given for n_locked = {n_locked}"
                    ),
                ));
            }
            for i in 0..n_locked {
                // SAFETY: the contract gives `n_locked` entries in each array.
                let name = unsafe { c_str(*locked_names.add(i), &format!("locked_names[{i}]")) }?;
                let v = unsafe { *locked_values.add(i) };
                if !v.is_finite() {
                    return Err(Failure::new(
                        IMPMAP_NON_FINITE,
                        format!("`locked_values[{i}]` (joint `{name}`) is {v}; a locked joint needs a finite value [rad or m]"),
                    ));
                }
                lock.push((name.to_owned(), v));
            }
        }
        let sel = ChainSelection { base, tip, lock };
        let spec = chain_from_urdf_str(text, "robot_description", &sel)
            .map_err(|e| Failure::new(IMPMAP_PARSE, e.to_string()))?;
        let chain = AnyChain::new(&spec)
            .map_err(|e| Failure::new(IMPMAP_PARSE, format!("robot_description: {e}")))?;
        let m = impmap_model::boxed(Robot::Chain(chain), task)?;
        // SAFETY: non-NULL.
        unsafe { set_out(out, m) };
        Ok(())
    })
}

/// Builds the planar 2R arm with link lengths `link_lengths[0..n_links]` [m] (each finite and
/// `> 0`; `n_links` must be 2), task `IMPMAP_TASK_PLANAR` (`M = 2`: `(x, y)` in the arm's
/// plane, base frame). Status as `impmap_model_from_urdf`, and `IMPMAP_DIMENSION` for
/// `n_links ≠ 2`. Not real-time.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_planar(
    link_lengths: *const f64,
    n_links: usize,
    out: *mut *mut impmap_model,
    err: *mut c_char,
    err_len: usize,
) -> impmap_status {
    guarded(err, err_len, || {
        if out.is_null() {
            return Err(Failure::new(IMPMAP_NULL_ARG, "`out` is NULL"));
        }
        // SAFETY: non-NULL.
        unsafe { set_out(out, std::ptr::null_mut()) };
        if link_lengths.is_null() {
            return Err(Failure::new(IMPMAP_NULL_ARG, "`link_lengths` is NULL"));
        }
        if n_links != 2 {
            return Err(Failure::new(
                IMPMAP_DIMENSION,
                format!("`n_links` is {n_links}; the planar arm has 2 links"),
            ));
        }
        // SAFETY: two entries, checked above.
        let l = unsafe { [*link_lengths, *link_lengths.add(1)] };
        let arm = PlanarArm::new(l).map_err(|e| Failure::new(status_of(&e), format!("link_lengths: {e}")))?;
        let m = impmap_model::boxed(Robot::Planar(arm), Task::Planar)?;
        // SAFETY: non-NULL.
        unsafe { set_out(out, m) };
        Ok(())
    })
}

/// Builds the FUM SCARA's planar 2R arm (`l₁ = 0.4 m`, `l₂ = 0.3 m`; spec §4), task
/// `IMPMAP_TASK_PLANAR`. Not real-time.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_fum_scara(
    out: *mut *mut impmap_model,
    err: *mut c_char,
    err_len: usize,
) -> impmap_status {
    guarded(err, err_len, || {
        if out.is_null() {
            return Err(Failure::new(IMPMAP_NULL_ARG, "`out` is NULL"));
        }
        let m = impmap_model::boxed(Robot::Planar(PlanarArm::fum_scara()), Task::Planar)?;
        // SAFETY: non-NULL.
        unsafe { set_out(out, m) };
        Ok(())
    })
}

/// Frees a model (NULL is allowed and does nothing). Not real-time.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_free(model: *mut impmap_model) {
    if !model.is_null() {
        // SAFETY: `model` came from `Box::into_raw` of a builder and is freed once.
        let _ = std::panic::catch_unwind(|| drop(unsafe { Box::from_raw(model) }));
    }
}

/// The joint count `N` (0 for NULL). Real-time safe.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_dof(model: *const impmap_model) -> usize {
    // SAFETY: NULL or a live model.
    unsafe { model.as_ref() }.map_or(0, impmap_model::dof)
}

/// The task dimension `M`: 6 for a pose, 3 for a position, 2 for the planar arm (0 for NULL).
/// Real-time safe.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_task_dim(model: *const impmap_model) -> usize {
    // SAFETY: NULL or a live model.
    unsafe { model.as_ref() }.map_or(0, |m| m.task.dim())
}

/// The name of moving joint `i` (base to tip), a NUL-terminated string owned by the model, or
/// NULL for a NULL model or `i ≥ N`. Real-time safe.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_joint_name(model: *const impmap_model, i: usize) -> *const c_char {
    // SAFETY: NULL or a live model.
    unsafe { model.as_ref() }
        .and_then(|m| m.names.get(i))
        .map_or(std::ptr::null(), |s| s.as_ptr())
}

/// `n` values at `p`, checked: `Ok(None)` for NULL when `optional`.
pub(crate) unsafe fn read<'a>(p: *const f64, n: usize) -> Option<&'a [f64]> {
    // SAFETY: the contract gives `n` readable values at a non-NULL `p`.
    (!p.is_null()).then(|| unsafe { std::slice::from_raw_parts(p, n) })
}

pub(crate) fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Copies `m` (column-major) to `dst` unless NULL.
pub(crate) unsafe fn write<const R: usize, const C: usize>(dst: *mut f64, m: &Matrix<R, C>) {
    if !dst.is_null() {
        // SAFETY: the contract gives R·C writable values at `dst`.
        unsafe { std::ptr::copy_nonoverlapping(m.as_slice().as_ptr(), dst, R * C) };
    }
}

/// The inputs of a state: `q` (N, required), `qd` (N, NULL: zero), `w` (M, NULL: zero).
unsafe fn state<const N: usize, const M: usize>(
    q: *const f64,
    qd: *const f64,
    w: *const f64,
) -> Result<(Vector<N>, Vector<N>, Vector<M>), impmap_status> {
    // SAFETY: the entry points' contracts.
    let q = unsafe { read(q, N) }.ok_or(IMPMAP_NULL_ARG)?;
    let qd = unsafe { read(qd, N) };
    let w = unsafe { read(w, M) };
    if !(finite(q) && qd.is_none_or(finite) && w.is_none_or(finite)) {
        return Err(IMPMAP_NON_FINITE);
    }
    Ok((
        Vector::<N>::from_column_slice(q),
        qd.map_or_else(Vector::zeros, Vector::<N>::from_column_slice),
        w.map_or_else(Vector::zeros, Vector::<M>::from_column_slice),
    ))
}

/// Where the tip is and how it is turned, for every task's pose type.
trait TipFrame<const N: usize, const M: usize>: SerialChain<N, M> {
    /// The tip origin [m] (base frame; the planar arm's `z = 0`).
    fn origin(x: &Self::Pose) -> Vector<3>;
    /// `base_R_tip` at `q` (the planar arm: the rotation about `z` by `θ₁ + θ₂`).
    fn rotation(&self, x: &Self::Pose, q: &Vector<N>) -> Matrix<3, 3>;
}

impl<const N: usize> TipFrame<N, 6> for Chain<N> {
    fn origin(x: &impmap::robot::Pose) -> Vector<3> {
        x.position
    }
    fn rotation(&self, x: &impmap::robot::Pose, _q: &Vector<N>) -> Matrix<3, 3> {
        x.rotation
    }
}

impl<const N: usize> TipFrame<N, 3> for Chain<N> {
    fn origin(x: &Vector<3>) -> Vector<3> {
        *x
    }
    fn rotation(&self, _x: &Vector<3>, q: &Vector<N>) -> Matrix<3, 3> {
        self.pose(q).rotation
    }
}

impl TipFrame<2, 2> for PlanarArm<2> {
    fn origin(x: &Vector<2>) -> Vector<3> {
        Vector::<3>::new(x[0], x[1], 0.0)
    }
    fn rotation(&self, _x: &Vector<2>, q: &Vector<2>) -> Matrix<3, 3> {
        impmap::robot::so3::rot_z(q[0] + q[1])
    }
}

#[allow(clippy::too_many_arguments)]
unsafe fn kinematics_of<R: TipFrame<N, M>, const N: usize, const M: usize>(
    robot: &R,
    q: *const f64,
    qd: *const f64,
    wrench: *const f64,
    p: *mut f64,
    r: *mut f64,
    j: *mut f64,
    j_dot: *mut f64,
    k_g: *mut f64,
) -> impmap_status {
    // SAFETY: the entry point's contract.
    let (q, qd, w) = match unsafe { state::<N, M>(q, qd, wrench) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    let kin = robot.kinematic_state(&q, &qd, &w);
    // SAFETY: the contract gives 3, 9, M·N, M·N and N·N writable values (or NULL).
    unsafe {
        write(p, &R::origin(&kin.x));
        if !r.is_null() {
            write(r, &robot.rotation(&kin.x, &q));
        }
        write(j, &kin.j);
        write(j_dot, &kin.j_dot);
        write(k_g, &kin.k_g);
    }
    IMPMAP_OK
}

/// Tip kinematics at `(q, qd)`: `p` (3) the tip origin [m] and `R` (3×3) `base_R_tip`, the
/// Jacobian `J` (M×N; `[v; ω]` rows in base axes at the tip origin, Pinocchio's
/// `LOCAL_WORLD_ALIGNED`; the position task keeps the 3 linear rows, the planar arm its `x, y`
/// rows), its derivative `J̇ = dJ/dt` (M×N) along `qd`, and the geometric stiffness
/// `K_g = ∂(Jᵀ w)/∂q` (N×N; row: torque, column: joint) for the wrench `w` held fixed.
/// Matrices column-major; any output may be NULL to skip it.
///
/// Inputs: `q` (N) [rad or m], `qd` (N) [rad/s or m/s; NULL: zero], `wrench` (M) `[f; m]` at
/// the tip origin in base axes [N, N·m] (NULL: zero). For the planar arm `p = (x, y, 0)` and
/// `R` turns about `z` by `θ₁ + θ₂`.
///
/// Status: `IMPMAP_NULL_ARG` (`model` or `q`), `IMPMAP_NON_FINITE` (an input). Real-time:
/// no allocation, lock or system call.
#[no_mangle]
pub unsafe extern "C" fn impmap_kinematics(
    model: *const impmap_model,
    q: *const f64,
    qd: *const f64,
    wrench: *const f64,
    p: *mut f64,
    R: *mut f64,
    J: *mut f64,
    J_dot: *mut f64,
    K_g: *mut f64,
) -> impmap_status {
    #![allow(non_snake_case)]
    realtime(|| {
        // SAFETY: NULL or a live model.
        let Some(m) = (unsafe { model.as_ref() }) else {
            return IMPMAP_NULL_ARG;
        };
        // SAFETY: forwarded contract.
        unsafe {
            match (&m.robot, m.task) {
                (Robot::Chain(c), Task::Pose) => {
                    with_chain!(c, c, N => kinematics_of::<_, N, 6>(c, q, qd, wrench, p, R, J, J_dot, K_g))
                }
                (Robot::Chain(c), _) => {
                    with_chain!(c, c, N => kinematics_of::<_, N, 3>(c, q, qd, wrench, p, R, J, J_dot, K_g))
                }
                (Robot::Planar(a), _) => kinematics_of::<_, 2, 2>(a, q, qd, wrench, p, R, J, J_dot, K_g),
            }
        }
    })
}

/// Reads an `R×C` matrix (column-major), `None` for NULL.
pub(crate) unsafe fn matrix<const R: usize, const C: usize>(p: *const f64) -> Option<Matrix<R, C>> {
    // SAFETY: the contract gives R·C values.
    unsafe { read(p, R * C) }.map(Matrix::<R, C>::from_column_slice)
}

#[allow(clippy::too_many_arguments)]
unsafe fn map_of<R: SerialChain<N, M>, const N: usize, const M: usize>(
    robot: &R,
    method: impmap_method,
    q: *const f64,
    qd: *const f64,
    wrench: *const f64,
    mx: *const f64,
    dx: *const f64,
    kx: *const f64,
    mn: *const f64,
    dn: *const f64,
    kn: *const f64,
    m_theta: *mut f64,
    d_theta: *mut f64,
    k_theta: *mut f64,
) -> impmap_status {
    let Some(method) = method_of(method) else {
        return IMPMAP_OUT_OF_RANGE;
    };
    // SAFETY: the entry point's contract.
    let (q, qd, w) = match unsafe { state::<N, M>(q, qd, wrench) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    let (Some(mx), Some(dx), Some(kx)) = (
        unsafe { matrix::<M, M>(mx) },
        unsafe { matrix::<M, M>(dx) },
        unsafe { matrix::<M, M>(kx) },
    ) else {
        return IMPMAP_NULL_ARG;
    };
    let null = (
        unsafe { matrix::<N, N>(mn) },
        unsafe { matrix::<N, N>(dn) },
        unsafe { matrix::<N, N>(kn) },
    );
    let ns = match null {
        (None, None, None) => None,
        (Some(a), Some(b), Some(c)) => Some((a, b, c)),
        _ => return IMPMAP_NULL_ARG,
    };
    let all_finite = [mx.as_slice(), dx.as_slice(), kx.as_slice()]
        .into_iter()
        .all(finite)
        && ns.is_none_or(|(a, b, c)| [a.as_slice(), b.as_slice(), c.as_slice()].into_iter().all(finite));
    if !all_finite {
        return IMPMAP_NON_FINITE;
    }
    let cart = CartesianImpedance {
        mass: mx,
        damping: dx,
        stiffness: kx,
    };
    let kin = robot.kinematic_state(&q, &qd, &w);
    let mut imp = map_to_joint(method, &kin, &cart);
    if let (Some((mn, dn, kn)), true) = (ns, N > M) {
        let Ok(p) = nullspace::projector(&kin.j, 0.0) else {
            return impmap_status::IMPMAP_SINGULAR;
        };
        let pt = p.transpose();
        imp.mass += pt * mn * p;
        imp.damping += pt * dn * p;
        if let JointStiffness::Joint(k) = &mut imp.stiffness {
            *k += pt * kn * p;
        }
    }
    // SAFETY: the contract gives N·N (and N·N or N·M) writable values, or NULL.
    unsafe {
        write(m_theta, &imp.mass);
        write(d_theta, &imp.damping);
        if !k_theta.is_null() {
            let k = imp.stiffness.as_slice();
            std::ptr::copy_nonoverlapping(k.as_ptr(), k_theta, k.len());
        }
    }
    IMPMAP_OK
}

/// The joint-space impedance of one method at one state `(q, qd, wrench)`, column-major:
/// `M_θ = Jᵀ M_x J` (N×N) [kg·m²]; `D_θ = Jᵀ D_x J`, plus `Jᵀ M_x J̇` for LDMM (N×N)
/// [N·m·s/rad]; `K_θ = Jᵀ K_x J` (SMM) or `Jᵀ K_x J + K_g` (CCT), N×N [N·m/rad], and for LDMM
/// the quasi-stiffness `Jᵀ K_x` (N×M) acting on the task deviation. `Mx`, `Dx`, `Kx` are the
/// Cartesian mass, damping and stiffness (M×M, task coordinates of the base frame), used as
/// given (`impmap_gains_new` validates gains; here they need only be finite).
///
/// The null-space gains `Mn`, `Dn`, `Kn` (N×N) are all NULL or all given. NULL: the task part
/// alone, as `impmap map` prints it. Given, on a redundant arm (`N > M`), the null-space
/// terms of the laws are added with the exact projector `P = I − J⁺J`: `Pᵀ M_n P` to `M_θ`,
/// `Pᵀ D_n P` to `D_θ` and, for SMM and CCT, `Pᵀ K_n P` to `K_θ` (LDMM's null-space
/// stiffness acts on `θ − θ₀`, not on the task deviation its `K_θ` multiplies, so it is not
/// in that matrix). For `N ≤ M` they are ignored. Any output may be NULL.
///
/// Status: `IMPMAP_NULL_ARG` (`model`, `q`, a Cartesian gain, or some but not all null-space
/// gains), `IMPMAP_OUT_OF_RANGE` (an unknown method), `IMPMAP_NON_FINITE` (an input),
/// `IMPMAP_SINGULAR` (`J Jᵀ` not invertible, for the null-space terms). Real-time: no
/// allocation, lock or system call.
#[no_mangle]
pub unsafe extern "C" fn impmap_map_to_joint(
    model: *const impmap_model,
    method: impmap_method,
    q: *const f64,
    qd: *const f64,
    wrench: *const f64,
    Mx: *const f64,
    Dx: *const f64,
    Kx: *const f64,
    Mn: *const f64,
    Dn: *const f64,
    Kn: *const f64,
    M_theta: *mut f64,
    D_theta: *mut f64,
    K_theta: *mut f64,
) -> impmap_status {
    #![allow(non_snake_case)]
    realtime(|| {
        // SAFETY: NULL or a live model.
        let Some(m) = (unsafe { model.as_ref() }) else {
            return IMPMAP_NULL_ARG;
        };
        // SAFETY: forwarded contract.
        unsafe {
            match (&m.robot, m.task) {
                (Robot::Chain(c), Task::Pose) => with_chain!(c, c, N => map_of::<_, N, 6>(
                    c, method, q, qd, wrench, Mx, Dx, Kx, Mn, Dn, Kn, M_theta, D_theta, K_theta
                )),
                (Robot::Chain(c), _) => with_chain!(c, c, N => map_of::<_, N, 3>(
                    c, method, q, qd, wrench, Mx, Dx, Kx, Mn, Dn, Kn, M_theta, D_theta, K_theta
                )),
                (Robot::Planar(a), _) => map_of::<_, 2, 2>(
                    a, method, q, qd, wrench, Mx, Dx, Kx, Mn, Dn, Kn, M_theta, D_theta, K_theta,
                ),
            }
        }
    })
}

/// The model's task (`IMPMAP_TASK_POSE`, `IMPMAP_TASK_POSITION` or `IMPMAP_TASK_PLANAR`;
/// `IMPMAP_TASK_POSE` for NULL). Real-time safe.
#[no_mangle]
pub unsafe extern "C" fn impmap_model_task(model: *const impmap_model) -> impmap_task {
    // SAFETY: NULL or a live model.
    match unsafe { model.as_ref() }.map(|m| m.task) {
        Some(Task::Pose) | None => IMPMAP_TASK_POSE,
        Some(Task::Position) => IMPMAP_TASK_POSITION,
        Some(Task::Planar) => IMPMAP_TASK_PLANAR,
    }
}
