//! `impmap_controller`: one real-time thread's admittance controller (the core's
//! `impmap::control::Controller`), with plain fixed-size input and output structs, and
//! `impmap_gains`, validated gains for `impmap_controller_set_gains`.

// `!(x > t)` is deliberate: it is true for NaN, which must count as failing.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::config::{self, Extras, Joints, Reader};
use crate::impmap_status::{
    IMPMAP_DIMENSION, IMPMAP_NON_FINITE, IMPMAP_NULL_ARG, IMPMAP_OK, IMPMAP_OUT_OF_RANGE, IMPMAP_SINGULAR,
};
use crate::model::{finite, impmap_model, matrix, read, Robot, Task};
use crate::{
    c_str, guarded, impmap_method, impmap_status, method_of, realtime, status_of, Failure, IMPMAP_MAX_JOINTS,
    IMPMAP_MAX_TASK,
};
use impmap::control::{Controller, Input, Output, Status};
use impmap::law::CicTask;
use impmap::robot::{Chain, JointKind, PlanarArm, Pose, SerialChain};
use impmap::{CartesianGains, CartesianImpedance, Vector};
use std::ffi::c_char;

/// The cycle held its last safe command (any of the core's `held_*` flags).
pub const IMPMAP_FLAG_HELD: u32 = 1 << 0;
/// A joint velocity or acceleration command was saturated at `controller.limits`.
pub const IMPMAP_FLAG_LIMITED: u32 = 1 << 1;
/// The tracking torque was clipped at a joint's URDF effort limit.
pub const IMPMAP_FLAG_SATURATED: u32 = 1 << 2;
/// The gains are still blending toward the last `impmap_controller_set_gains` target.
pub const IMPMAP_FLAG_BLENDING: u32 = 1 << 3;
/// The command's singularity measure is below `controller.singularity_warning`.
pub const IMPMAP_FLAG_NEAR_SINGULAR: u32 = 1 << 4;

/// One cycle's measurements. Plain data: fill it on the stack every cycle.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct impmap_controller_input {
    /// The measured wrench, raw; the first `M` entries are read. Pose task: the six-axis
    /// reading `[f; m]` in sensor axes about the sensor origin [N, N·m], processed as
    /// `[controller.sensor]` says (mount, tool gravity, bias, low-pass, dead band, axes).
    /// Position task: the force at the tip origin in base axes [N]. Planar arm: the force in the
    /// arm's plane, base axes [N].
    pub wrench: [f64; IMPMAP_MAX_TASK],
    /// Measured joint positions [rad or m], first `N` entries, read when `has_q` is nonzero:
    /// they give the tracking error and, with `qd`, the tracking torque; the admittance
    /// model itself follows its own state, as the paper's loop does.
    pub q: [f64; IMPMAP_MAX_JOINTS],
    /// Measured joint velocities [rad/s or m/s], first `N` entries, read when `has_qd` is
    /// nonzero (the tracking torque only).
    pub qd: [f64; IMPMAP_MAX_JOINTS],
    /// The time since the previous cycle, as measured [s]: finite and in `(0, max_dt]`.
    pub dt: f64,
    /// Nonzero when `q` holds a measurement.
    pub has_q: i32,
    /// Nonzero when `qd` holds a measurement.
    pub has_qd: i32,
}

/// One cycle's commands and what happened. Every field is written by every update that
/// returns `IMPMAP_OK`, `IMPMAP_NON_FINITE`, `IMPMAP_OUT_OF_RANGE` or `IMPMAP_SINGULAR`
/// (the command is then the last safe one, held, and safe to send); `IMPMAP_NULL_ARG` and
/// `IMPMAP_INTERNAL` write nothing.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct impmap_controller_output {
    /// Joint position command `θ = θ₀ + θₑ` [rad or m], first `N` entries (the rest 0).
    pub q_cmd: [f64; IMPMAP_MAX_JOINTS],
    /// Joint velocity command `θ̇` [rad/s] (feedforward).
    pub qd_cmd: [f64; IMPMAP_MAX_JOINTS],
    /// Joint acceleration command `θ̈` [rad/s²] (feedforward).
    pub qdd_cmd: [f64; IMPMAP_MAX_JOINTS],
    /// Tracking torque `τ = M(q) θ̈_cmd + C(q, q̇) q̇ + g(q) + K_p (θ_cmd − q) + K_d (θ̇_cmd − q̇)`
    /// [N·m or N] at the measured `(q, q̇)`, clipped at the URDF effort limits; valid when
    /// `tau_valid` is nonzero (a configured `[controller.tracking]` and a finite measured `q`
    /// and `qd`), else 0.
    pub tau: [f64; IMPMAP_MAX_JOINTS],
    /// The previous command minus this cycle's measured `q` [rad or m]; valid when
    /// `tracking_error_valid` is nonzero.
    pub tracking_error: [f64; IMPMAP_MAX_JOINTS],
    /// The task command's position `X(θ_cmd)` [m], base frame (the planar arm: `(x, y, 0)`).
    pub x_cmd: [f64; 3],
    /// The task command's rotation `base_R_tip` (3×3, column-major); pose tasks only, else 0.
    pub R_cmd: [f64; 9],
    /// The processed wrench that drove the cycle, base frame at the tip origin, first `M`
    /// entries [N, N·m]; 0 when the reading was rejected.
    pub force: [f64; IMPMAP_MAX_TASK],
    /// The singularity measure at the command (1 at `θ₀`, 0 at a singularity).
    pub singularity_measure: f64,
    /// Controller time: the sum of the accepted cycle times [s].
    pub time: f64,
    /// `IMPMAP_FLAG_*` bits: held, limited, saturated, blending, near singular.
    pub flags: u32,
    /// The core's status bits (bit 0 `held_wrench_non_finite`, 1 `held_wrench_over_limit`,
    /// 2 `held_q_measured_non_finite`, 3 `held_dt_invalid`, 4 `held_singular`,
    /// 5 `held_unreachable`, 6 `held_numerical`, 7 `singularity_warning`, 8 `velocity_limited`,
    /// 9 `acceleration_limited`, 10 `blending_gains`, 11 `held_ik_not_converged`).
    pub status_bits: u32,
    /// Nonzero when `tau` holds the tracking torque.
    pub tau_valid: i32,
    /// Nonzero when `tracking_error` holds a value.
    pub tracking_error_valid: i32,
    /// The joint count `N`.
    pub n: u32,
    /// The task dimension `M`.
    pub m: u32,
}

impl Default for impmap_controller_output {
    fn default() -> Self {
        Self {
            q_cmd: [0.0; IMPMAP_MAX_JOINTS],
            qd_cmd: [0.0; IMPMAP_MAX_JOINTS],
            qdd_cmd: [0.0; IMPMAP_MAX_JOINTS],
            tau: [0.0; IMPMAP_MAX_JOINTS],
            tracking_error: [0.0; IMPMAP_MAX_JOINTS],
            x_cmd: [0.0; 3],
            R_cmd: [0.0; 9],
            force: [0.0; IMPMAP_MAX_TASK],
            singularity_measure: 0.0,
            time: 0.0,
            flags: 0,
            status_bits: 0,
            tau_valid: 0,
            tracking_error_valid: 0,
            n: 0,
            m: 0,
        }
    }
}

/// What the handle needs of a task's pose type beyond the core's: its position and rotation.
trait TaskOut: Copy {
    fn position(&self) -> [f64; 3];
    fn rotation(&self) -> [f64; 9];
}

impl TaskOut for Pose {
    fn position(&self) -> [f64; 3] {
        [self.position[0], self.position[1], self.position[2]]
    }
    fn rotation(&self) -> [f64; 9] {
        std::array::from_fn(|i| self.rotation.as_slice()[i])
    }
}

impl TaskOut for Vector<3> {
    fn position(&self) -> [f64; 3] {
        [self[0], self[1], self[2]]
    }
    fn rotation(&self) -> [f64; 9] {
        [0.0; 9]
    }
}

impl TaskOut for Vector<2> {
    fn position(&self) -> [f64; 3] {
        [self[0], self[1], 0.0]
    }
    fn rotation(&self) -> [f64; 9] {
        [0.0; 9]
    }
}

/// The arm's rigid-body dynamics, where the robot has them.
trait Dynamics<const N: usize> {
    /// `M(q) qdd + C(q, qd) qd + g(q)` for gravity `g` [m/s², base axes].
    fn inverse_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>, g: &Vector<3>) -> Vector<N>;
    /// The effort limit of joint `i` (`+∞` when not given).
    fn effort_limit(&self, i: usize) -> f64;
}

impl<const N: usize> Dynamics<N> for Chain<N> {
    fn inverse_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>, g: &Vector<3>) -> Vector<N> {
        Chain::inverse_dynamics(self, q, qd, qdd, g)
    }
    fn effort_limit(&self, i: usize) -> f64 {
        self.joint_limits()[i].effort
    }
}

impl Dynamics<2> for PlanarArm<2> {
    fn inverse_dynamics(
        &self,
        _q: &Vector<2>,
        _qd: &Vector<2>,
        _qdd: &Vector<2>,
        _g: &Vector<3>,
    ) -> Vector<2> {
        // Never called: the reader refuses `[controller.tracking]` for the planar arm.
        Vector::zeros()
    }
    fn effort_limit(&self, _i: usize) -> f64 {
        f64::INFINITY
    }
}

/// One monomorph of the controller: the core's controller, its output buffer and the
/// handle's extras.
struct Lane<R: SerialChain<N, M>, const N: usize, const M: usize>
where
    R::Pose: CicTask<M>,
{
    ctl: Controller<R, N, M>,
    out: Output<N, M, R::Pose>,
    extras: Extras<N>,
}

fn copy_n<const K: usize>(dst: &mut [f64], v: &Vector<K>) {
    dst.iter_mut().for_each(|x| *x = 0.0);
    dst[..K].copy_from_slice(v.as_slice());
}

impl<R, const N: usize, const M: usize> Lane<R, N, M>
where
    R: SerialChain<N, M> + Dynamics<N>,
    R::Pose: CicTask<M> + TaskOut,
{
    fn write(&self, status: Status, tau: Option<(Vector<N>, bool)>, out: &mut impmap_controller_output) {
        let o = &self.out;
        copy_n(&mut out.q_cmd, &o.q_cmd);
        copy_n(&mut out.qd_cmd, &o.qd_cmd);
        copy_n(&mut out.qdd_cmd, &o.qdd_cmd);
        copy_n(&mut out.force, &o.force);
        match &o.tracking_error {
            Some(e) => {
                copy_n(&mut out.tracking_error, e);
                out.tracking_error_valid = 1;
            }
            None => {
                out.tracking_error = [0.0; IMPMAP_MAX_JOINTS];
                out.tracking_error_valid = 0;
            }
        }
        out.x_cmd = o.x_cmd.position();
        out.R_cmd = o.x_cmd.rotation();
        out.singularity_measure = o.singularity_measure;
        out.time = self.ctl.time();
        let mut flags = 0;
        if status.is_held() {
            flags |= IMPMAP_FLAG_HELD;
        }
        if status.intersects(Status::VELOCITY_LIMITED | Status::ACCELERATION_LIMITED) {
            flags |= IMPMAP_FLAG_LIMITED;
        }
        if status.contains(Status::BLENDING_GAINS) {
            flags |= IMPMAP_FLAG_BLENDING;
        }
        if status.contains(Status::SINGULARITY_WARNING) {
            flags |= IMPMAP_FLAG_NEAR_SINGULAR;
        }
        match tau {
            Some((t, saturated)) => {
                copy_n(&mut out.tau, &t);
                out.tau_valid = 1;
                if saturated {
                    flags |= IMPMAP_FLAG_SATURATED;
                }
            }
            None => {
                out.tau = [0.0; IMPMAP_MAX_JOINTS];
                out.tau_valid = 0;
            }
        }
        out.flags = flags;
        out.status_bits = u32::from(status.bits());
        out.n = N as u32;
        out.m = M as u32;
    }

    fn update(&mut self, inp: &impmap_controller_input, out: &mut impmap_controller_output) -> impmap_status {
        let wrench = Vector::<M>::from_fn(|i, _| inp.wrench[i]);
        let q = Vector::<N>::from_fn(|i, _| inp.q[i]);
        let qd = Vector::<N>::from_fn(|i, _| inp.qd[i]);
        let input = Input {
            wrench,
            q_measured: (inp.has_q != 0).then_some(q),
            dt: inp.dt,
        };
        let status = self.ctl.update(&input, &mut self.out);
        let qd_bad = inp.has_qd != 0 && !finite(qd.as_slice());
        let tau = match (&self.extras.tracking, inp.has_q != 0 && inp.has_qd != 0) {
            (Some(t), true) if finite(q.as_slice()) && !qd_bad => {
                let robot = self.ctl.robot();
                let mut tau = robot.inverse_dynamics(&q, &qd, &self.out.qdd_cmd, &t.gravity)
                    + t.kp.component_mul(&(self.out.q_cmd - q))
                    + t.kd.component_mul(&(self.out.qd_cmd - qd));
                let mut saturated = false;
                for i in 0..N {
                    let lim = robot.effort_limit(i);
                    if tau[i].abs() > lim {
                        tau[i] = tau[i].clamp(-lim, lim);
                        saturated = true;
                    }
                }
                Some((tau, saturated))
            }
            _ => None,
        };
        self.write(status, tau, out);
        if status.intersects(Status::HELD_WRENCH_NON_FINITE | Status::HELD_Q_MEASURED_NON_FINITE)
            || qd_bad
            || inp.dt.is_nan()
            || inp.dt.is_infinite()
        {
            IMPMAP_NON_FINITE
        } else if status.intersects(Status::HELD_DT_INVALID | Status::HELD_WRENCH_OVER_LIMIT) {
            IMPMAP_OUT_OF_RANGE
        } else if status.contains(Status::HELD_SINGULAR) {
            IMPMAP_SINGULAR
        } else {
            IMPMAP_OK
        }
    }

    fn reset(
        &mut self,
        q: &[f64],
        qd: Option<&[f64]>,
        out: Option<&mut impmap_controller_output>,
    ) -> impmap_status {
        if !(finite(q) && qd.is_none_or(finite)) {
            return IMPMAP_NON_FINITE;
        }
        self.ctl.reset();
        self.out = self.ctl.rest_output();
        if let Some(out) = out {
            self.write(Status::OK, None, out);
        }
        let q0 = self.ctl.equilibrium();
        let far = (0..N).any(|i| !((q[i] - q0[i]).abs() <= self.extras.reset_tolerance));
        if far {
            IMPMAP_OUT_OF_RANGE
        } else {
            IMPMAP_OK
        }
    }

    fn set_gains(&mut self, g: &Gains) -> impmap_status {
        match g.get::<M>() {
            Some(g) => {
                self.ctl.set_gains(g);
                IMPMAP_OK
            }
            None => IMPMAP_DIMENSION,
        }
    }
}

/// The closed set of controllers: the planar 2R arm, pose tasks on 6 and 7 joints, position
/// tasks on 3 to 7 joints.
enum AnyLane {
    Planar(Box<Lane<PlanarArm<2>, 2, 2>>),
    P6(Box<Lane<Chain<6>, 6, 6>>),
    P7(Box<Lane<Chain<7>, 7, 6>>),
    X3(Box<Lane<Chain<3>, 3, 3>>),
    X4(Box<Lane<Chain<4>, 4, 3>>),
    X5(Box<Lane<Chain<5>, 5, 3>>),
    X6(Box<Lane<Chain<6>, 6, 3>>),
    X7(Box<Lane<Chain<7>, 7, 3>>),
}

macro_rules! lane {
    ($any:expr, $l:ident => $body:expr) => {
        match $any {
            AnyLane::Planar($l) => $body,
            AnyLane::P6($l) => $body,
            AnyLane::P7($l) => $body,
            AnyLane::X3($l) => $body,
            AnyLane::X4($l) => $body,
            AnyLane::X5($l) => $body,
            AnyLane::X6($l) => $body,
            AnyLane::X7($l) => $body,
        }
    };
}

/// One real-time thread's controller: its own copy of the robot (normalised at its
/// equilibrium), the validated configuration and every per-cycle buffer. Not shared: use it
/// from one thread at a time (it may move between threads, e.g. from `on_configure`'s thread to
/// the control thread).
pub struct impmap_controller {
    lane: AnyLane,
    n: usize,
}

/// Validated Cartesian gains of an `M`-dimensional task, for `impmap_controller_set_gains`.
/// Immutable; may be shared by threads.
pub struct impmap_gains {
    gains: Gains,
}

// Built once and boxed in its handle, never moved in the loop: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Gains {
    G2(CartesianGains<2>),
    G3(CartesianGains<3>),
    G6(CartesianGains<6>),
}

impl Gains {
    fn get<const M: usize>(&self) -> Option<CartesianGains<M>> {
        let any: &dyn std::any::Any = match self {
            Gains::G2(g) => g,
            Gains::G3(g) => g,
            Gains::G6(g) => g,
        };
        any.downcast_ref::<CartesianGains<M>>().copied()
    }
}

fn build_lane<R, const N: usize, const M: usize>(
    robot: R,
    task: Task,
    method: impmap::mapping::Method,
    reader: &Reader,
    joints: &Joints,
) -> Result<Box<Lane<R, N, M>>, Failure>
where
    R: SerialChain<N, M> + Dynamics<N>,
    R::Pose: CicTask<M> + TaskOut,
{
    let (cfg, extras) = reader.config::<R, N, M>(robot, task, method, joints)?;
    let ctl = Controller::new(cfg).map_err(|e| reader.model_error(&e))?;
    let out = ctl.rest_output();
    Ok(Box::new(Lane { ctl, out, extras }))
}

fn chain_lane<const N: usize>(
    c: &Chain<N>,
    task: Task,
    method: impmap::mapping::Method,
    reader: &Reader,
) -> Result<AnyLane, Failure> {
    let limits: Vec<(f64, f64)> = c.joint_limits().iter().map(|l| (l.lower, l.upper)).collect();
    let joints = Joints {
        names: c.joint_names(),
        kinds: c.joint_kinds(),
        limits: &limits,
    };
    let q0 = Vector::<N>::from_column_slice(&reader.equilibrium(&joints)?);
    // The singularity measure is 1 at θ₀, as the experiment's chain (the thresholds are
    // fractions of the equilibrium's dexterity).
    let chain = c
        .clone()
        .with_reference(&q0)
        .map_err(|e| reader.model_error(&e))?;
    let any: &dyn std::any::Any = &chain;
    let wrong = || {
        Failure::new(
            IMPMAP_DIMENSION,
            format!(
                "a {} task controller needs {} joints; this chain has {N}",
                task.name(),
                if task == Task::Pose { "6 or 7" } else { "3 to 7" }
            ),
        )
    };
    macro_rules! mk {
        ($v:ident, $n:literal, $m:literal) => {{
            let c = any.downcast_ref::<Chain<$n>>().ok_or_else(wrong)?.clone();
            AnyLane::$v(build_lane::<Chain<$n>, $n, $m>(c, task, method, reader, &joints)?)
        }};
    }
    Ok(match (task, N) {
        (Task::Pose, 6) => mk!(P6, 6, 6),
        (Task::Pose, 7) => mk!(P7, 7, 6),
        (Task::Position, 3) => mk!(X3, 3, 3),
        (Task::Position, 4) => mk!(X4, 4, 3),
        (Task::Position, 5) => mk!(X5, 5, 3),
        (Task::Position, 6) => mk!(X6, 6, 3),
        (Task::Position, 7) => mk!(X7, 7, 3),
        _ => return Err(wrong()),
    })
}

/// Builds a controller of `model` running `method` (`IMPMAP_SMM`, `IMPMAP_CCT` or
/// `IMPMAP_LDMM`: the joint law integrated each cycle), configured by `config_toml`: the
/// `[controller]`, `[gains]`, `[nullspace]` and `[equilibrium]` tables of an experiment file
/// (the whole file may be given; its other tables are ignored). When `[controller] methods`
/// is given it must list `method`. The controller starts at rest at the equilibrium.
///
/// Controllers exist for the planar arm, pose tasks on 6 or 7 joints and position tasks on 3
/// to 7 joints. The controller copies what it needs: the model may be freed afterwards.
///
/// Status: `IMPMAP_NULL_ARG`, `IMPMAP_PARSE` (malformed TOML, an unknown or mistyped key, a
/// missing table), `IMPMAP_DIMENSION` (a list of the wrong length, a joint count without a
/// controller), `IMPMAP_OUT_OF_RANGE`, `IMPMAP_NON_FINITE`, `IMPMAP_GAIN` (a gain matrix that is
/// not symmetric positive (semi-)definite), `IMPMAP_SINGULAR` (a singular equilibrium); the
/// message names the key and its line. Not real-time: allocates.
#[no_mangle]
pub unsafe extern "C" fn impmap_controller_new(
    model: *const impmap_model,
    config_toml: *const c_char,
    method: impmap_method,
    out: *mut *mut impmap_controller,
    err: *mut c_char,
    err_len: usize,
) -> impmap_status {
    guarded(err, err_len, || {
        if out.is_null() {
            return Err(Failure::new(IMPMAP_NULL_ARG, "`out` is NULL"));
        }
        // SAFETY: non-NULL.
        unsafe { *out = std::ptr::null_mut() };
        // SAFETY: NULL or a live model.
        let m = unsafe { model.as_ref() }.ok_or_else(|| Failure::new(IMPMAP_NULL_ARG, "`model` is NULL"))?;
        // SAFETY: a NUL-terminated string.
        let src = unsafe { c_str(config_toml, "config_toml") }?;
        let method = method_of(method).ok_or_else(|| {
            Failure::new(
                IMPMAP_OUT_OF_RANGE,
                format!("`method` is {method}; expected IMPMAP_SMM (0), IMPMAP_CCT (1) or IMPMAP_LDMM (2)"),
            )
        })?;
        let raw = config::parse(src)?;
        let reader = Reader::new(src, &raw);
        let lane = match &m.robot {
            Robot::Chain(c) => impmap::with_chain!(c, c, N => chain_lane::<N>(c, m.task, method, &reader))?,
            Robot::Planar(arm) => {
                let names = ["joint1".to_owned(), "joint2".to_owned()];
                let joints = Joints {
                    names: &names,
                    kinds: &[JointKind::Revolute; 2],
                    limits: &[(f64::NEG_INFINITY, f64::INFINITY); 2],
                };
                AnyLane::Planar(build_lane::<PlanarArm<2>, 2, 2>(
                    *arm,
                    Task::Planar,
                    method,
                    &reader,
                    &joints,
                )?)
            }
        };
        let c = Box::new(impmap_controller { lane, n: m.dof() });
        // SAFETY: non-NULL.
        unsafe { *out = Box::into_raw(c) };
        Ok(())
    })
}

/// Frees a controller (NULL is allowed and does nothing). Not real-time.
#[no_mangle]
pub unsafe extern "C" fn impmap_controller_free(controller: *mut impmap_controller) {
    if !controller.is_null() {
        // SAFETY: from `Box::into_raw` in `impmap_controller_new`, freed once.
        let _ = std::panic::catch_unwind(|| drop(unsafe { Box::from_raw(controller) }));
    }
}

/// The controller's joint count `N` (0 for NULL). Real-time safe.
#[no_mangle]
pub unsafe extern "C" fn impmap_controller_dof(controller: *const impmap_controller) -> usize {
    // SAFETY: NULL or a live controller.
    unsafe { controller.as_ref() }.map_or(0, |c| c.n)
}

/// Puts the controller back at rest at its equilibrium `θ₀` (clock at zero, filter and gain
/// blend settled, sensor bias kept), from the measured joint state `q` (`n` values [rad or m])
/// and `qd` (`n` values, or NULL), as ros2_control's `on_activate` does. `out`, when not NULL,
/// receives the rest output (the command to send before the first update).
///
/// The command restarts at `θ₀`, not at `q`: the measurement is checked, and a robot farther
/// than `controller.reset_tolerance` from `θ₀` on any joint gives `IMPMAP_OUT_OF_RANGE` (the
/// controller is reset all the same; move the robot to `θ₀` first, or build the controller
/// with the measured pose as its equilibrium).
///
/// Status: `IMPMAP_NULL_ARG` (`controller`, `q`), `IMPMAP_DIMENSION` (`n ≠ N`),
/// `IMPMAP_NON_FINITE` (nothing is reset), `IMPMAP_OUT_OF_RANGE`. Real-time: no allocation,
/// lock or system call.
#[no_mangle]
pub unsafe extern "C" fn impmap_controller_reset(
    controller: *mut impmap_controller,
    q: *const f64,
    qd: *const f64,
    n: usize,
    out: *mut impmap_controller_output,
) -> impmap_status {
    realtime(|| {
        // SAFETY: NULL or a live controller, used by this thread only.
        let Some(c) = (unsafe { controller.as_mut() }) else {
            return IMPMAP_NULL_ARG;
        };
        if n != c.n {
            return IMPMAP_DIMENSION;
        }
        // SAFETY: `n` values each (or NULL).
        let (Some(q), qd) = (unsafe { read(q, n) }, unsafe { read(qd, n) }) else {
            return IMPMAP_NULL_ARG;
        };
        // SAFETY: NULL or a writable output.
        let out = unsafe { out.as_mut() };
        lane!(&mut c.lane, l => l.reset(q, qd, out))
    })
}

/// One control cycle: processes `input->wrench`, integrates the admittance model over
/// `input->dt` with that wrench held, applies the limits and writes the commands, flags and
/// (when configured) the tracking torque into `output`. Call it every cycle with the measured
/// period: it jitters, and libfranka's may be 2 or 3 ms after lost packets.
///
/// Bad data never stops the loop: the cycle holds the last safe command (braking at
/// `max_acceleration` when configured), writes it, sets `IMPMAP_FLAG_HELD` and returns
/// `IMPMAP_NON_FINITE` (a NaN or infinite wrench, `q`, `qd` or `dt`), `IMPMAP_OUT_OF_RANGE`
/// (`dt ≤ 0` or above `controller.max_dt`; a wrench above `max_force`) or `IMPMAP_SINGULAR`
/// (the step would reach the singularity stop). `IMPMAP_NULL_ARG` writes nothing.
///
/// Real-time: no allocation, lock or system call, a bounded number of steps; never panics.
#[no_mangle]
pub unsafe extern "C" fn impmap_controller_update(
    controller: *mut impmap_controller,
    input: *const impmap_controller_input,
    output: *mut impmap_controller_output,
) -> impmap_status {
    realtime(|| {
        // SAFETY: NULL or live objects, used by this thread only.
        let (Some(c), Some(inp), Some(out)) = (
            unsafe { controller.as_mut() },
            unsafe { input.as_ref() },
            unsafe { output.as_mut() },
        ) else {
            return IMPMAP_NULL_ARG;
        };
        lane!(&mut c.lane, l => l.update(inp, out))
    })
}

/// Blends the controller's gains toward `gains` with the time constant
/// `controller.gain_time_constant` (0: at once), as the core's `set_gains`: every intermediate
/// gain is valid, and `IMPMAP_FLAG_BLENDING` is set while the blend runs.
///
/// Status: `IMPMAP_NULL_ARG`, `IMPMAP_DIMENSION` (gains of another task dimension).
/// Real-time: no allocation, lock or system call (the gains were validated by
/// `impmap_gains_new`).
#[no_mangle]
pub unsafe extern "C" fn impmap_controller_set_gains(
    controller: *mut impmap_controller,
    gains: *const impmap_gains,
) -> impmap_status {
    realtime(|| {
        // SAFETY: NULL or live objects.
        let (Some(c), Some(g)) = (unsafe { controller.as_mut() }, unsafe { gains.as_ref() }) else {
            return IMPMAP_NULL_ARG;
        };
        lane!(&mut c.lane, l => l.set_gains(&g.gains))
    })
}

/// Validates Cartesian gains of an `m`-dimensional task (2, 3 or 6): the mass `Mx`, damping
/// `Dx` and stiffness `Kx` (each `m×m`, column-major) [kg, N·s/m, N/m; the rotation block of a
/// pose in kg·m², N·m·s/rad, N·m/rad], `Mx` symmetric positive definite, `Dx` and `Kx`
/// symmetric positive semi-definite. On success `*out` is the new gains (free with
/// `impmap_gains_free`).
///
/// Status: `IMPMAP_NULL_ARG`, `IMPMAP_DIMENSION` (`m` not 2, 3 or 6), `IMPMAP_GAIN` (the message
/// names the matrix and its smallest eigenvalue or asymmetry). Not real-time: call it before
/// the loop, or on another thread.
#[no_mangle]
pub unsafe extern "C" fn impmap_gains_new(
    m: usize,
    Mx: *const f64,
    Dx: *const f64,
    Kx: *const f64,
    out: *mut *mut impmap_gains,
    err: *mut c_char,
    err_len: usize,
) -> impmap_status {
    #![allow(non_snake_case)]
    guarded(err, err_len, || {
        if out.is_null() {
            return Err(Failure::new(IMPMAP_NULL_ARG, "`out` is NULL"));
        }
        // SAFETY: non-NULL.
        unsafe { *out = std::ptr::null_mut() };
        fn make<const M: usize>(
            mx: *const f64,
            dx: *const f64,
            kx: *const f64,
        ) -> Result<CartesianGains<M>, Failure> {
            // SAFETY: the contract gives M·M values at each non-NULL pointer.
            let (Some(mass), Some(damping), Some(stiffness)) = (
                unsafe { matrix::<M, M>(mx) },
                unsafe { matrix::<M, M>(dx) },
                unsafe { matrix::<M, M>(kx) },
            ) else {
                return Err(Failure::new(
                    IMPMAP_NULL_ARG,
                    "`Mx`, `Dx` and `Kx` must all be given",
                ));
            };
            CartesianGains::new(CartesianImpedance {
                mass,
                damping,
                stiffness,
            })
            .map_err(|e| Failure::new(status_of(&e), format!("{e}")))
        }
        let gains = match m {
            2 => Gains::G2(make::<2>(Mx, Dx, Kx)?),
            3 => Gains::G3(make::<3>(Mx, Dx, Kx)?),
            6 => Gains::G6(make::<6>(Mx, Dx, Kx)?),
            other => {
                return Err(Failure::new(
                    IMPMAP_DIMENSION,
                    format!(
                    "`m` is {other}; gains are for a task of dimension 2 (planar), 3 (position) or 6 (pose)"
                ),
                ))
            }
        };
        // SAFETY: non-NULL.
        unsafe { *out = Box::into_raw(Box::new(impmap_gains { gains })) };
        Ok(())
    })
}

/// Frees gains (NULL is allowed and does nothing). Not real-time.
#[no_mangle]
pub unsafe extern "C" fn impmap_gains_free(gains: *mut impmap_gains) {
    if !gains.is_null() {
        // SAFETY: from `Box::into_raw` in `impmap_gains_new`, freed once.
        let _ = std::panic::catch_unwind(|| drop(unsafe { Box::from_raw(gains) }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_of_a_held_update_names_the_bad_input() {
        // The planar arm of the paper with Table 2's gains, one NaN wrench, one dt of zero.
        let src = "[gains]\nmass = [25.0, 25.0]\ndamping = [125.0, 125.0]\nstiffness = [50.0, 50.0]\n[equilibrium]\nunit = \"deg\"\njoints = [0.0, 90.0]\n";
        let mut model = std::ptr::null_mut();
        let mut ctl = std::ptr::null_mut();
        let cfg = std::ffi::CString::new(src).unwrap();
        unsafe {
            assert_eq!(
                crate::model::impmap_model_fum_scara(&mut model, std::ptr::null_mut(), 0),
                IMPMAP_OK
            );
            assert_eq!(
                impmap_controller_new(
                    model,
                    cfg.as_ptr(),
                    crate::IMPMAP_LDMM,
                    &mut ctl,
                    std::ptr::null_mut(),
                    0
                ),
                IMPMAP_OK
            );
            let mut out = impmap_controller_output::default();
            let mut inp = impmap_controller_input {
                wrench: [0.0, -10.0, 0.0, 0.0, 0.0, 0.0],
                q: [0.0; 7],
                qd: [0.0; 7],
                dt: 1e-3,
                has_q: 0,
                has_qd: 0,
            };
            assert_eq!(impmap_controller_update(ctl, &inp, &mut out), IMPMAP_OK);
            assert!(out.qd_cmd[1] != 0.0 || out.qd_cmd[0] != 0.0);
            inp.wrench[0] = f64::NAN;
            assert_eq!(impmap_controller_update(ctl, &inp, &mut out), IMPMAP_NON_FINITE);
            assert_eq!(out.flags & IMPMAP_FLAG_HELD, IMPMAP_FLAG_HELD);
            inp.wrench[0] = 0.0;
            inp.dt = 0.0;
            assert_eq!(impmap_controller_update(ctl, &inp, &mut out), IMPMAP_OUT_OF_RANGE);
            assert_eq!(out.status_bits, u32::from(Status::HELD_DT_INVALID.bits()));
            inp.dt = 1e9;
            assert_eq!(impmap_controller_update(ctl, &inp, &mut out), IMPMAP_OUT_OF_RANGE);
            impmap_controller_free(ctl);
            crate::model::impmap_model_free(model);
        }
    }
}
