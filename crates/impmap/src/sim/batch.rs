//! The batched engine: up to [`LANES`] independent comparisons of the planar 2R arm (the
//! FUM SCARA's position task, [`PlanarArm<2>`]) advanced side by side, one cell per lane of a
//! structure-of-arrays state ([`F4`]), with the sine and cosine of the kinematics and the
//! Runge–Kutta stage combinations evaluated four lanes at a time.
//!
//! A lane computes exactly what [`Comparison`](super::Comparison) computes for its cell — the
//! same operations in the same order, the same `sin`/`cos` ([`crate::simd::sin_cos`], which
//! [`PlanarArm`] uses too), no fused multiply–adds — so its results equal the scalar engine's
//! bit for bit: CIC and every joint model, their per-step error statistics ([`ErrorStats`],
//! window maxima included), and their failures (non-finite force, state or acceleration, a
//! singular configuration or mass matrix, the divergence guard) at the same step with the
//! same error. Lanes never mix, so a cell's result does not depend on which cells share its
//! batch, nor on the thread that runs it.
//!
//! The cells of one batch share the methods, the solver (any of the five), the step size,
//! the number of steps, the singularity threshold and the error windows; each has its own
//! arm, gains, equilibrium and force. A batch of fewer than [`LANES`] cells repeats its last
//! cell in the spare lanes and reports only its own cells.
//!
//! The CPU is chosen at run time ([`Isa::detect`]): on x86-64 with AVX2 the step loop is
//! compiled for 256-bit registers, elsewhere for the baseline instruction set; both give the
//! same bits. [`Batch::run`] allocates nothing.

// Lanes are indexed across several parallel arrays at once (forces, masks, errors).
#![allow(clippy::needless_range_loop)]

use super::{DivergenceGuard, ErrorStats, Failure};
use crate::force::ForceInput;
use crate::integrate::{stage_time, PhaseState, Solver, Tableau, MAX_STAGES};
use crate::law::JointLawParams;
use crate::mapping::Method;
use crate::robot::{KinematicState, PlanarArm, SerialChain};
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx;
use crate::simd::{any, not, sin_cos_lanes, Real, F4, M4};
use crate::{CartesianGains, Error, Matrix, Result, Vector};

/// Cells one batch advances side by side (one `f64` lane each of a 256-bit register).
pub const LANES: usize = 4;

/// The instruction set the step loop is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Baseline instructions of the target (SSE2 on x86-64): runs on every CPU.
    Portable,
    /// AVX2 on x86-64, chosen only where the processor reports it.
    Avx2,
}

impl Isa {
    /// The best instruction set this processor supports.
    #[must_use]
    pub fn detect() -> Self {
        if Isa::Avx2.available() {
            Isa::Avx2
        } else {
            Isa::Portable
        }
    }

    /// Whether this processor can run the loop compiled for `self`.
    #[must_use]
    pub fn available(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            Isa::Avx2 => false,
        }
    }

    /// `"avx2"` or `"portable"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            Isa::Avx2 => "avx2",
        }
    }
}

/// What the cells of one batch share.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchConfig {
    /// Joint models beside CIC, in output order (at least one is not required).
    pub methods: Vec<Method>,
    /// Fixed-step solver.
    pub solver: Solver,
    /// Step size `h` \[s\], finite and `> 0`.
    pub step: f64,
    /// Steps to run from `t = 0`.
    pub steps: u64,
    /// Singularity threshold of every joint model (dimensionless, finite, `≥ 0`).
    pub singularity_threshold: f64,
    /// Windows `[start, end]` \[s\] over which error maxima are also kept separately.
    pub windows: Vec<(f64, f64)>,
}

/// One cell of a batch: what differs between the lanes.
#[derive(Debug)]
pub struct BatchCell<'a, F> {
    /// The arm (link lengths \[m\]).
    pub robot: PlanarArm<2>,
    /// Validated Cartesian gains.
    pub gains: CartesianGains<2>,
    /// Equilibrium (initial) joint positions `θ₀` \[rad\].
    pub equilibrium: Vector<2>,
    /// The force `F(t)` \[N\], base frame.
    pub force: &'a F,
}

impl<F> Clone for BatchCell<'_, F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F> Copy for BatchCell<'_, F> {}

/// What one joint model of one cell gave, as [`Comparison::lanes`](super::Comparison::lanes)
/// reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneOutcome {
    /// The mapping method.
    pub method: Method,
    /// Final `(θ, θ̇)` [rad, rad/s] (the last completed step's).
    pub state: PhaseState<2>,
    /// When and why the model stopped, if it did.
    pub failure: Option<Failure>,
    /// Error statistics against CIC.
    pub stats: ErrorStats<2>,
    /// `J θ̇` [m/s] with the Jacobian of [`JointLane::kinematics`](super::JointLane::kinematics)
    /// and the final `θ̇`.
    pub task_velocity: Vector<2>,
}

/// What one cell gave.
#[derive(Debug, Clone, PartialEq)]
pub struct CellOutcome {
    /// Final CIC state `(Xₑ, Ẋₑ)` [m, m/s].
    pub cic_state: PhaseState<2>,
    /// When and why CIC stopped, if it did.
    pub cic_failure: Option<Failure>,
    /// `max ‖X_CIC − X₀‖` over every step \[m\].
    pub cic_peak_displacement: f64,
    /// When the CIC reference first left the reachable workspace \[s\], if it did.
    pub cic_left_workspace: Option<f64>,
    /// The joint models, in the order of [`BatchConfig::methods`].
    pub models: Vec<LaneOutcome>,
}

/// Per-lane constants.
#[derive(Debug, Clone, Copy)]
struct Params {
    l1: F4,
    l2: F4,
    /// `l₁ l₂`, the manipulability scale.
    scale: F4,
    q0: [F4; 2],
    x0: [F4; 2],
    /// Row-major `[a₀₀, a₀₁, a₁₀, a₁₁]`.
    m: [F4; 4],
    d: [F4; 4],
    k: [F4; 4],
    m_inv: [F4; 4],
    threshold: F4,
    compliance: F4,
    length: F4,
    rate: F4,
    reach: F4,
    inner: F4,
}

/// Kinematics of four lanes: `X`, `J`, `J̇` (row-major) and `K_g` (`[g₀₀, g₀₁ = g₁₀ = g₁₁]`).
#[derive(Debug, Clone, Copy, Default)]
struct Kin<V = F4> {
    x: [V; 2],
    j: [V; 4],
    jd: [V; 4],
    g: [V; 2],
}

impl<V: Real> Kin<V> {
    #[inline(always)]
    fn load(k: &Kin) -> Self {
        Kin {
            x: ld::<V, _>(k.x),
            j: ld::<V, _>(k.j),
            jd: ld::<V, _>(k.jd),
            g: ld::<V, _>(k.g),
        }
    }
    #[inline(always)]
    fn store(&self) -> Kin {
        Kin {
            x: st::<V, _>(self.x),
            j: st::<V, _>(self.j),
            jd: st::<V, _>(self.jd),
            g: st::<V, _>(self.g),
        }
    }
}

/// [`Params`] in registers of one lane type.
#[derive(Clone, Copy)]
struct Pv<V> {
    l1: V,
    l2: V,
    scale: V,
    q0: [V; 2],
    x0: [V; 2],
    m: [V; 4],
    d: [V; 4],
    k: [V; 4],
    m_inv: [V; 4],
    threshold: V,
    compliance: V,
    length: V,
    rate: V,
    reach: V,
    inner: V,
}

impl<V: Real> Pv<V> {
    #[inline(always)]
    fn load(p: &Params) -> Self {
        let l = V::load;
        Pv {
            l1: l(p.l1),
            l2: l(p.l2),
            scale: l(p.scale),
            q0: ld::<V, _>(p.q0),
            x0: ld::<V, _>(p.x0),
            m: ld::<V, _>(p.m),
            d: ld::<V, _>(p.d),
            k: ld::<V, _>(p.k),
            m_inv: ld::<V, _>(p.m_inv),
            threshold: l(p.threshold),
            compliance: l(p.compliance),
            length: l(p.length),
            rate: l(p.rate),
            reach: l(p.reach),
            inner: l(p.inner),
        }
    }
}

/// One joint model of four lanes.
#[derive(Debug, Clone)]
struct Model {
    method: Method,
    /// One method per lane, when the lanes are one scenario's joint models side by side
    /// ([`Batch::with_lanes`]): the methods and how many of the lanes are distinct models.
    per_lane: Option<([Method; LANES], usize)>,
    q: [F4; 2],
    qd: [F4; 2],
    /// Kinematics at the state with `K_g` for the force at the current time.
    next: Kin,
    measure_next: F4,
    /// `J` of the zero-force view (the last step that passed the guard) of the lanes that
    /// failed; a live lane's is `next.j`.
    view_j: [F4; 4],
    dead: M4,
    failure: [Option<Failure>; LANES],
    max_norm: F4,
    max_abs: [F4; 2],
    final_norm: F4,
    min_measure: F4,
    windows: Vec<(F4, [F4; 2])>,
}

/// CIC of four lanes.
#[derive(Debug, Clone)]
struct Cic {
    x: [F4; 2],
    v: [F4; 2],
    peak: F4,
    dead: M4,
    failure: [Option<Failure>; LANES],
    left: [Option<f64>; LANES],
}

/// Up to [`LANES`] cells advanced side by side (see the module docs).
#[derive(Debug, Clone)]
pub struct Batch<'a, F> {
    cells: usize,
    forces: [&'a F; LANES],
    p: Params,
    cic: Cic,
    models: Vec<Model>,
    solver: Solver,
    h: f64,
    steps: u64,
    steps_done: u64,
    windows: Vec<(f64, f64)>,
    f_now: [F4; 2],
    /// `max ‖F‖` so far of every lane \[N\].
    f_peak: F4,
    /// The first error of each lane on the current step; empty between steps.
    errs: [Option<Error>; LANES],
    /// Every lane holds the same force input (one scenario's models side by side): the
    /// force is evaluated once per time and broadcast.
    shared_force: bool,
    /// CIC runs in the last lane of the one joint model ([`Batch::with_lanes`] with fewer
    /// than [`LANES`] methods) instead of a pass of its own: that lane's `q`, `q̇` hold
    /// CIC's `Xₑ`, `Ẋₑ`, and [`Cic`] keeps its failure, peak and workspace exit in the lane.
    cic_in_lane: bool,
}

/// `V::load` of every element (a loop, not `map`: see [`Batch::step`]).
#[inline(always)]
fn ld<V: Real, const N: usize>(a: [F4; N]) -> [V; N] {
    let mut out = [V::c(0.0); N];
    for i in 0..N {
        out[i] = V::load(a[i]);
    }
    out
}

/// `V::store` of every element (a loop, not `map`).
#[inline(always)]
fn st<V: Real, const N: usize>(a: [V; N]) -> [F4; N] {
    let mut out = [F4::default(); N];
    for i in 0..N {
        out[i] = a[i].store();
    }
    out
}

#[inline(always)]
fn mv<V: Real>(a: &[V; 4], v: [V; 2]) -> [V; 2] {
    [a[0] * v[0] + a[1] * v[1], a[2] * v[0] + a[3] * v[1]]
}

#[inline(always)]
fn norm<V: Real>(v: [V; 2]) -> V {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

#[inline(always)]
fn sel2<V: Real>(m: V::Mask, a: [V; 2], b: [V; 2]) -> [V; 2] {
    [V::sel(m, a[0], b[0]), V::sel(m, a[1], b[1])]
}

/// `X`, `J`, `J̇` and `K_g` at `(q, q̇, F)`: [`PlanarArm`]'s `kinematic_state_into`, operation
/// for operation.
#[inline(always)]
fn kinematics<V: Real>(p: &Pv<V>, q: [V; 2], qd: [V; 2], f: [V; 2]) -> Kin<V> {
    let zero = V::c(0.0);
    let phi0 = zero + q[0];
    let phi1 = phi0 + q[1];
    let (sn0, cs0) = sin_cos_lanes(phi0);
    let (sn1, cs1) = sin_cos_lanes(phi1);
    let s1 = [p.l2 * cs1, p.l2 * sn1];
    let s0 = [p.l1 * cs0 + s1[0], p.l1 * sn0 + s1[1]];
    let mut head = qd[0] + qd[1];
    let jd01 = -(head * s1[0] + zero);
    let jd11 = -(head * s1[1] + zero);
    let tail = [zero + qd[1] * s1[0], zero + qd[1] * s1[1]];
    head = head - qd[1];
    let jd00 = -(head * s0[0] + tail[0]);
    let jd10 = -(head * s0[1] + tail[1]);
    Kin {
        x: s0,
        j: [-s0[1], -s1[1], s0[0], s1[0]],
        jd: [jd00, jd01, jd10, jd11],
        g: [-(f[0] * s0[0] + f[1] * s0[1]), -(f[0] * s1[0] + f[1] * s1[1])],
    }
}

/// `|det J| / (l₁ l₂)`, the singularity measure.
#[inline(always)]
fn measure<V: Real>(p: &Pv<V>, j: &[V; 4]) -> V {
    (j[0] * j[3] - j[1] * j[2]).abs() / p.scale
}

/// Why some lanes of one stage could not be evaluated.
#[derive(Clone, Copy)]
struct StageFail<K> {
    singular: K,
    mass: K,
    accel: K,
}

/// `θ̈` of `method` from kinematics at `(q, q̇, F)`: `JointLawParams::acceleration_from_kinematics`
/// for the square planar task, operation for operation (the force check is the caller's).
#[inline(always)]
fn joint_acceleration<V: Real>(
    p: &Pv<V>,
    method: Method,
    q: [V; 2],
    qd: [V; 2],
    f: [V; 2],
    kin: &Kin<V>,
    meas: V,
) -> ([V; 2], StageFail<V::Mask>) {
    let tau = joint_torque(p, method, q, qd, f, kin);
    solve_mass(p, &kin.j, tau, meas)
}

/// Which law each lane of a model evaluates.
#[derive(Clone, Copy)]
enum LawSel<K> {
    /// One method in every lane.
    One(Method),
    /// A method per lane: CCT where `cct`, LDMM where `ldmm`, SMM elsewhere.
    PerLane { cct: K, ldmm: K },
}

impl<K: Copy> LawSel<K> {
    /// The selection of `m`'s lanes.
    #[inline(always)]
    fn of<V: Real<Mask = K>>(m: &Model) -> Self {
        match m.per_lane {
            None => LawSel::One(m.method),
            Some((methods, _)) => LawSel::PerLane {
                cct: V::mask(methods.map(|x| x == Method::Cct)),
                ldmm: V::mask(methods.map(|x| x == Method::Ldmm)),
            },
        }
    }
}

/// [`joint_acceleration`] with the law of every lane chosen by `sel`: with one method per
/// lane, every law's torque is formed and each lane keeps its own (the laws share `J`, the
/// mass matrix and its solve), so a lane's bits are its method's.
#[inline(always)]
fn law_acceleration<V: Real>(
    p: &Pv<V>,
    sel: LawSel<V::Mask>,
    q: [V; 2],
    qd: [V; 2],
    f: [V; 2],
    kin: &Kin<V>,
    meas: V,
) -> ([V; 2], StageFail<V::Mask>) {
    match sel {
        LawSel::One(method) => joint_acceleration(p, method, q, qd, f, kin, meas),
        LawSel::PerLane { cct, ldmm } => {
            let tau = joint_torque_per_lane(p, cct, ldmm, q, qd, f, kin);
            solve_mass(p, &kin.j, tau, meas)
        }
    }
}

/// [`joint_torque`] of CCT where `cct`, LDMM where `ldmm` and SMM elsewhere, with the terms
/// the laws share formed once: the three differ only in the stiffness term subtracted from
/// `F − D_x J θ̇` (LDMM's `M_x J̇ θ̇ + K_x (X − X₀)`, else `K_x J (θ − θ₀)`) and in CCT's
/// `K_g (θ − θ₀)` subtracted from `Jᵀ w`, so each lane's operations are its law's.
#[inline(always)]
fn joint_torque_per_lane<V: Real>(
    p: &Pv<V>,
    cct: V::Mask,
    ldmm: V::Mask,
    q: [V; 2],
    qd: [V; 2],
    f: [V; 2],
    kin: &Kin<V>,
) -> [V; 2] {
    let j = &kin.j;
    let xd = mv(j, qd);
    let dxd = mv(&p.d, xd);
    let w0 = [f[0] - dxd[0], f[1] - dxd[1]];
    let qe = [q[0] - p.q0[0], q[1] - p.q0[1]];
    let kjq = mv(&p.k, mv(j, qe));
    let a = mv(&p.m, mv(&kin.jd, qd));
    let b = mv(&p.k, [kin.x[0] - p.x0[0], kin.x[1] - p.x0[1]]);
    let stiff = sel2::<V>(ldmm, [a[0] + b[0], a[1] + b[1]], kjq);
    let w = [w0[0] - stiff[0], w0[1] - stiff[1]];
    let tau = [j[0] * w[0] + j[2] * w[1], j[1] * w[0] + j[3] * w[1]];
    let g = kin.g;
    let e = [g[0] * qe[0] + g[1] * qe[1], g[1] * qe[0] + g[1] * qe[1]];
    sel2::<V>(cct, [tau[0] - e[0], tau[1] - e[1]], tau)
}

/// The joint torque `τ` of `method`'s law at `(q, q̇, F)` from kinematics there.
#[inline(always)]
fn joint_torque<V: Real>(
    p: &Pv<V>,
    method: Method,
    q: [V; 2],
    qd: [V; 2],
    f: [V; 2],
    kin: &Kin<V>,
) -> [V; 2] {
    let j = &kin.j;
    let xd = mv(j, qd);
    let dxd = mv(&p.d, xd);
    let mut w = [f[0] - dxd[0], f[1] - dxd[1]];
    let mut extra = None;
    match method {
        Method::Smm | Method::Cct => {
            let qe = [q[0] - p.q0[0], q[1] - p.q0[1]];
            let kjq = mv(&p.k, mv(j, qe));
            w = [w[0] - kjq[0], w[1] - kjq[1]];
            if method == Method::Cct {
                let g = kin.g;
                extra = Some([g[0] * qe[0] + g[1] * qe[1], g[1] * qe[0] + g[1] * qe[1]]);
            }
        }
        Method::Ldmm => {
            let a = mv(&p.m, mv(&kin.jd, qd));
            let b = mv(&p.k, [kin.x[0] - p.x0[0], kin.x[1] - p.x0[1]]);
            w = [w[0] - (a[0] + b[0]), w[1] - (a[1] + b[1])];
        }
    }
    let mut tau = [j[0] * w[0] + j[2] * w[1], j[1] * w[0] + j[3] * w[1]];
    if let Some(e) = extra {
        tau = [tau[0] - e[0], tau[1] - e[1]];
    }
    tau
}

/// `θ̈ = (Jᵀ M_x J)⁻¹ τ` and which lanes could not be evaluated (singular at `meas`, singular
/// mass matrix, non-finite acceleration).
#[inline(always)]
fn solve_mass<V: Real>(p: &Pv<V>, j: &[V; 4], tau: [V; 2], meas: V) -> ([V; 2], StageFail<V::Mask>) {
    let singular = V::or(V::is_nan(meas), V::le(meas, p.threshold));
    let m = &p.m;
    let mj = [
        m[0] * j[0] + m[1] * j[2],
        m[0] * j[1] + m[1] * j[3],
        m[2] * j[0] + m[3] * j[2],
        m[2] * j[1] + m[3] * j[3],
    ];
    let a = j[0] * mj[0] + j[2] * mj[2];
    let b = j[0] * mj[1] + j[2] * mj[3];
    let c = j[1] * mj[0] + j[3] * mj[2];
    let d = j[1] * mj[1] + j[3] * mj[3];
    let det = a * d - b * c;
    let mass = V::eq(det, V::c(0.0));
    let r = V::c(1.0) / det;
    let qdd = [(d * tau[0] - b * tau[1]) * r, (a * tau[1] - c * tau[0]) * r];
    let finite = V::and(V::finite(qdd[0]), V::finite(qdd[1]));
    (
        qdd,
        StageFail {
            singular,
            mass,
            // Not finite: ¬finite ∧ all-true.
            accel: V::andnot(finite, V::eq(V::c(0.0), V::c(0.0))),
        },
    )
}

/// The divergence guard's `(B, V)` ([`DivergenceGuard::bounds`]) of every lane.
#[inline(always)]
fn guard_bounds<V: Real>(p: &Pv<V>, f_peak: V) -> (V, V) {
    let b = V::c(super::DIVERGENCE_FACTOR) * (p.compliance * f_peak + p.length);
    (b, b * p.rate)
}

/// `M_x⁻¹ (F − D_x Ẋ − K_x X)`.
#[inline(always)]
fn cic_acceleration<V: Real>(p: &Pv<V>, x: [V; 2], v: [V; 2], f: [V; 2]) -> [V; 2] {
    let dv = mv(&p.d, v);
    let kx = mv(&p.k, x);
    let t = [(f[0] - dv[0]) - kx[0], (f[1] - dv[1]) - kx[1]];
    mv(&p.m_inv, t)
}

/// Records `error(lane)` as the step's error of every lane of `hit` that has none yet (`bad`
/// holds the lanes of `errs` that have one), and adds `hit` to `bad`.
#[inline(always)]
fn note<V: Real>(
    errs: &mut [Option<Error>; LANES],
    bad: &mut V::Mask,
    hit: V::Mask,
    error: impl Fn(usize) -> Error,
) {
    let new = V::andnot(*bad, hit);
    if V::any(new) {
        note_lanes(errs, V::bits(new), error);
    }
    *bad = V::or(*bad, hit);
}

/// The errors of one stage of a joint model, in the scalar engine's order: a non-finite
/// force (`fbad`, on the `live` lanes; `None` when every stage's force is finite), then on
/// the `joint` lanes a singular configuration (whose measure `meas` goes to `sing_measure`,
/// since it counts toward the minimum), a singular mass matrix and a non-finite
/// acceleration. One test of all of them when no lane has a new one.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn note_stage<V: Real>(
    errs: &mut [Option<Error>; LANES],
    bad: &mut V::Mask,
    sing_measure: &mut V,
    live: V::Mask,
    joint: V::Mask,
    fbad: Option<V::Mask>,
    fail: &StageFail<V::Mask>,
    meas: V,
    p: &Pv<V>,
) {
    let mut any = V::and(joint, V::or(V::or(fail.singular, fail.mass), fail.accel));
    if let Some(fbad) = fbad {
        any = V::or(any, V::and(live, fbad));
    }
    // Nothing new: every note below would leave `errs` and `bad` as they are.
    if !V::any(V::andnot(*bad, any)) {
        return;
    }
    if let Some(fbad) = fbad {
        note::<V>(errs, bad, V::and(live, fbad), |_| Error::NonFinite {
            what: "force",
        });
    }
    let hit = V::andnot(*bad, V::and(joint, fail.singular));
    *sing_measure = V::sel(hit, meas, *sing_measure);
    note::<V>(errs, bad, hit, |l| Error::Singular {
        measure: lane(meas, l),
        threshold: lane(p.threshold, l),
    });
    note::<V>(errs, bad, V::and(joint, fail.mass), |_| Error::SingularMass);
    note::<V>(errs, bad, V::and(joint, fail.accel), |_| Error::NonFinite {
        what: "acceleration",
    });
}

/// The rare part of [`note`]: builds the errors of the lanes of `new`.
#[cold]
#[inline(never)]
fn note_lanes(errs: &mut [Option<Error>; LANES], new: M4, error: impl Fn(usize) -> Error) {
    for i in 0..LANES {
        if new[i] {
            errs[i] = Some(error(i));
        }
    }
}

/// Lane `i` of `v`.
#[inline(always)]
fn lane<V: Real>(v: V, i: usize) -> f64 {
    v.store().0[i]
}

impl<'a, F: ForceInput<2>> Batch<'a, F> {
    /// Builds 1 to [`LANES`] cells at rest at their equilibria, `t = 0`, as
    /// [`Comparison::new`](super::Comparison::new) builds each.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `cells` (none, or more than [`LANES`]), `step`, or
    /// anything [`Comparison::new`](super::Comparison::new) refuses for a cell.
    pub fn new(cfg: &BatchConfig, cells: &[BatchCell<'a, F>]) -> Result<Self> {
        if cells.is_empty() || cells.len() > LANES {
            return Err(Error::InvalidParameter {
                field: "cells".into(),
                reason: format!("a batch holds 1 to {LANES} cells, got {}", cells.len()),
            });
        }
        if !(cfg.step.is_finite() && cfg.step > 0.0) {
            return Err(Error::InvalidParameter {
                field: "step".into(),
                reason: format!("{} is not a finite step size > 0 [s]", cfg.step),
            });
        }
        let lane = |i: usize| &cells[i.min(cells.len() - 1)];
        let forces: [&F; LANES] = std::array::from_fn(|i| lane(i).force);
        let per = |f: &dyn Fn(&BatchCell<'a, F>) -> f64| F4(std::array::from_fn(|i| f(lane(i))));
        let mat = |f: &dyn Fn(&CartesianGains<2>) -> Matrix<2, 2>| -> [F4; 4] {
            std::array::from_fn(|e| {
                let (r, c) = (e / 2, e % 2);
                F4(std::array::from_fn(|i| f(&lane(i).gains)[(r, c)]))
            })
        };
        let mut x0 = [F4::default(); 2];
        let (mut compliance, mut length, mut rate) = (F4::default(), F4::default(), F4::default());
        let mut f_now = [F4::default(); 2];
        let mut f_peak = [0.0; LANES];
        let mut init = Vec::with_capacity(LANES * cfg.methods.len());
        for i in 0..LANES {
            let c = lane(i);
            for &method in &cfg.methods {
                JointLawParams::new(method, &c.robot, c.equilibrium, cfg.singularity_threshold, None)?;
            }
            let x = c.robot.forward_kinematics(&c.equilibrium);
            let guard = DivergenceGuard::new(&c.gains, x.norm());
            (x0[0].0[i], x0[1].0[i]) = (x[0], x[1]);
            (compliance.0[i], length.0[i], rate.0[i]) = (guard.compliance, guard.length, guard.rate);
            let f = c.force.force(0.0);
            (f_now[0].0[i], f_now[1].0[i]) = (f[0], f[1]);
            f_peak[i] = f.norm();
            let mut kin = KinematicState::default();
            c.robot
                .kinematic_state_into(&c.equilibrium, &Vector::zeros(), &f, &mut kin);
            init.push((kin, c.robot.singularity_measure(&kin.j)));
        }
        let p = Params {
            l1: per(&|c| c.robot.link_lengths()[0]),
            l2: per(&|c| c.robot.link_lengths()[1]),
            scale: per(&|c| c.robot.manipulability_scale()),
            q0: [per(&|c| c.equilibrium[0]), per(&|c| c.equilibrium[1])],
            x0,
            m: mat(&|g| *g.mass()),
            d: mat(&|g| *g.damping()),
            k: mat(&|g| *g.stiffness()),
            m_inv: mat(&|g| *g.mass_inverse()),
            threshold: F4::splat(cfg.singularity_threshold),
            compliance,
            length,
            rate,
            reach: per(&|c| c.robot.reach()),
            inner: per(&|c| c.robot.inner_reach()),
        };
        // Every lane's kinematics at t = 0 come from the arm itself (the same functions the
        // scalar engine calls), so the first step starts from identical values.
        let mut next: Kin = Kin::default();
        let mut measure_next = F4::default();
        for (i, (kin, meas)) in init.iter().enumerate().take(LANES) {
            next.x[0].0[i] = kin.x[0];
            next.x[1].0[i] = kin.x[1];
            for e in 0..4 {
                next.j[e].0[i] = kin.j[(e / 2, e % 2)];
                next.jd[e].0[i] = kin.j_dot[(e / 2, e % 2)];
            }
            next.g[0].0[i] = kin.k_g[(0, 0)];
            next.g[1].0[i] = kin.k_g[(0, 1)];
            measure_next.0[i] = *meas;
        }
        let models = cfg
            .methods
            .iter()
            .map(|&method| Model {
                method,
                per_lane: None,
                q: p.q0,
                qd: [F4::splat(0.0); 2],
                next,
                measure_next,
                view_j: next.j,
                dead: [false; LANES],
                failure: [None, None, None, None],
                max_norm: F4::splat(0.0),
                max_abs: [F4::splat(0.0); 2],
                final_norm: F4::splat(0.0),
                min_measure: measure_next,
                windows: vec![(F4::splat(0.0), [F4::splat(0.0); 2]); cfg.windows.len()],
            })
            .collect();
        Ok(Self {
            cells: cells.len(),
            forces,
            p,
            cic: Cic {
                x: [F4::splat(0.0); 2],
                v: [F4::splat(0.0); 2],
                peak: F4::splat(0.0),
                dead: [false; LANES],
                failure: [None, None, None, None],
                left: [None; LANES],
            },
            models,
            solver: cfg.solver,
            h: cfg.step,
            steps: cfg.steps,
            steps_done: 0,
            windows: cfg.windows.clone(),
            f_now,
            f_peak: F4(f_peak),
            errs: [None, None, None, None],
            shared_force: false,
            cic_in_lane: false,
        })
    }

    /// Cells of this batch (the lanes beyond them repeat the last cell).
    #[must_use]
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Completed steps.
    #[must_use]
    pub fn steps_done(&self) -> u64 {
        self.steps_done
    }

    /// Runs the remaining steps of [`BatchConfig::steps`] with the step loop compiled for
    /// `isa` (the portable loop where the processor lacks it). Allocates nothing.
    pub fn run(&mut self, isa: Isa) {
        let n = self.steps - self.steps_done;
        match self.solver {
            Solver::Ode1 => self.dispatch::<1>(isa, n),
            Solver::Ode2 => self.dispatch::<2>(isa, n),
            Solver::Ode3 => self.dispatch::<3>(isa, n),
            Solver::Ode4 => self.dispatch::<4>(isa, n),
            Solver::Ode5 => self.dispatch::<6>(isa, n),
        }
    }

    fn dispatch<const S: usize>(&mut self, isa: Isa, n: u64) {
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx2 && isa.available() {
            // SAFETY: the processor reports AVX2 (checked just above).
            unsafe { self.run_avx2::<S>(n) };
            return;
        }
        let _ = isa;
        self.run_portable::<S>(n);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2")]
    unsafe fn run_avx2<const S: usize>(&mut self, n: u64) {
        self.run_steps::<Avx, S>(n);
    }

    fn run_portable<const S: usize>(&mut self, n: u64) {
        self.run_steps::<F4, S>(n);
    }

    #[inline(always)]
    fn run_steps<V: Real, const S: usize>(&mut self, n: u64) {
        // The tableau as a constant of `S` (each solver has its own stage count), so the
        // zero coefficients drop out at compile time; the per-lane constants loaded once.
        let tab = match S {
            1 => Solver::Ode1.tableau(),
            2 => Solver::Ode2.tableau(),
            3 => Solver::Ode3.tableau(),
            4 => Solver::Ode4.tableau(),
            _ => Solver::Ode5.tableau(),
        };
        debug_assert!(std::ptr::eq(tab, self.solver.tableau()));
        let p = Pv::<V>::load(&self.p);
        for _ in 0..n {
            self.step::<V, S>(tab, &p);
        }
    }

    /// One step of every live model of every lane: [`Comparison::step`](super::Comparison::step).
    ///
    /// Which lanes hit an error this step is kept as a lane mask beside `self.errs` (which
    /// holds the first error of each such lane, and is empty between steps), so the error
    /// payloads are only built on the step a lane fails.
    #[inline(always)]
    fn step<V: Real, const S: usize>(&mut self, tab: &Tableau, p: &Pv<V>) {
        let h = self.h;
        let t = self.steps_done as f64 * h;
        let t_new = (self.steps_done + 1) as f64 * h;
        // The force of every lane at the stage times (F(t) is known) and at the step's end.
        let times: [f64; MAX_STAGES] = std::array::from_fn(|i| stage_time(&tab.c, i, t, h));
        let fs4: [[F4; 2]; S] = std::array::from_fn(|i| {
            if times[i] == t {
                self.f_now
            } else {
                self.force_at(times[i])
            }
        });
        let f_new4 = self.force_at(t_new);
        let all = V::eq(V::c(0.0), V::c(0.0));
        // Plain loops, not closures: a closure is compiled without the loop's instruction set,
        // and the vector operations inside it would become calls.
        let mut fs = [[V::c(0.0); 2]; S];
        let mut fbad = [all; S];
        for i in 0..S {
            fs[i] = [V::load(fs4[i][0]), V::load(fs4[i][1])];
            // Not finite: ¬(finite x ∧ finite y) ∧ all-true.
            fbad[i] = V::andnot(V::and(V::finite(fs[i][0]), V::finite(fs[i][1])), all);
        }
        let f_new = ld::<V, _>(f_new4);
        let f_peak = V::load(self.f_peak);
        let (bound, vbound) = guard_bounds(p, f_peak);
        // Whether no lane's force is non-finite at any stage: then no pass notes one.
        let mut fany = V::andnot(all, all);
        for m in &fbad {
            fany = V::or(fany, *m);
        }
        let forces_finite = !V::any(fany);
        let fb = (&fbad, forces_finite);
        if self.cic_in_lane {
            self.fused_pass::<V, S>(tab, t, t_new, &fs, fb, f_new, p, bound, vbound);
        } else {
            self.passes::<V, S>(tab, t, t_new, &fs, fb, f_new, p, bound, vbound);
        }
        self.f_now = f_new4;
        // f64::max: a NaN peak (a non-finite force at t = 0) gives way to the new norm.
        let fp = V::load(self.f_peak);
        let fnorm = norm(f_new);
        self.f_peak = V::sel(V::is_nan(fp), fnorm, fp.max(fnorm)).store();
        self.steps_done += 1;
    }

    /// Every lane's force \[N\] at `t`: once, broadcast, when the lanes share their input.
    #[inline(always)]
    fn force_at(&self, t: f64) -> [F4; 2] {
        if self.shared_force {
            let f = self.forces[0].force(t);
            [F4::splat(f[0]), F4::splat(f[1])]
        } else {
            let f = F::force_each(&self.forces, t);
            [
                F4(std::array::from_fn(|l| f[l][0])),
                F4(std::array::from_fn(|l| f[l][1])),
            ]
        }
    }

    /// The step's passes over the lanes: CIC, then each joint model (the cell-batched
    /// layout, and the lane layout with [`LANES`] or more methods).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn passes<V: Real, const S: usize>(
        &mut self,
        tab: &Tableau,
        t: f64,
        t_new: f64,
        fs: &[[V; 2]; S],
        (fbad, forces_finite): (&[V::Mask; S], bool),
        f_new: [V; 2],
        p: &Pv<V>,
        bound: V,
        vbound: V,
    ) {
        let h = self.h;
        let all = V::eq(V::c(0.0), V::c(0.0));
        let errs = &mut self.errs;

        // CIC.
        let cic = &mut self.cic;
        let live4 = not(cic.dead);
        let mut xe_cic = ld::<V, _>(cic.x);
        if any(live4) {
            let live = V::mask(live4);
            let mut bad = V::andnot(all, all);
            let (y_x, y_v) = (xe_cic, ld::<V, _>(cic.v));
            let mut kx = [[V::c(0.0); 2]; S];
            let mut kv = [[V::c(0.0); 2]; S];
            let (mut acc_x, mut acc_v) = (y_x, y_v);
            for i in 0..S {
                let (mut xi, mut vi) = (y_x, y_v);
                for jj in 0..i {
                    let a = tab.a[i][jj];
                    if a != 0.0 {
                        let ha = V::c(h * a);
                        xi = [xi[0] + kx[jj][0] * ha, xi[1] + kx[jj][1] * ha];
                        vi = [vi[0] + kv[jj][0] * ha, vi[1] + kv[jj][1] * ha];
                    }
                }
                if !forces_finite {
                    note::<V>(errs, &mut bad, V::and(live, fbad[i]), |_| Error::NonFinite {
                        what: "force",
                    });
                }
                kx[i] = vi;
                kv[i] = cic_acceleration(p, xi, vi, fs[i]);
                if tab.b[i] != 0.0 {
                    let hb = V::c(h * tab.b[i]);
                    acc_x = [acc_x[0] + kx[i][0] * hb, acc_x[1] + kx[i][1] * hb];
                    acc_v = [acc_v[0] + kv[i][0] * hb, acc_v[1] + kv[i][1] * hb];
                }
            }
            let finite = V::and(
                V::and(V::finite(acc_x[0]), V::finite(acc_x[1])),
                V::and(V::finite(acc_v[0]), V::finite(acc_v[1])),
            );
            note::<V>(errs, &mut bad, V::andnot(finite, live), |_| Error::NonFinite {
                what: "state",
            });
            let ok = V::andnot(bad, live);
            let x = sel2::<V>(ok, acc_x, y_x);
            let v = sel2::<V>(ok, acc_v, y_v);
            let dn = norm(x);
            let vn = norm(v);
            cic.peak = V::sel(ok, V::load(cic.peak).max(dn), V::load(cic.peak)).store();
            // The guard's failure keeps the new state (as the scalar engine does); it is noted
            // only on lanes without an earlier error, so the earlier error wins.
            note::<V>(errs, &mut bad, V::and(ok, V::gt(dn, bound)), |i| {
                Error::Diverged {
                    what: "displacement [m]",
                    value: lane(dn, i),
                    bound: lane(bound, i),
                }
            });
            note::<V>(errs, &mut bad, V::and(ok, V::gt(vn, vbound)), |i| {
                Error::Diverged {
                    what: "task velocity [m/s]",
                    value: lane(vn, i),
                    bound: lane(vbound, i),
                }
            });
            // Left the workspace: ‖X₀ + Xₑ‖ outside [inner, reach] by more than 1e-12 reach.
            let r = norm([p.x0[0] + x[0], p.x0[1] + x[1]]);
            let tol = V::c(1e-12) * p.reach;
            let inside = V::and(V::le(r, p.reach + tol), V::ge(r + tol, p.inner));
            let out = V::andnot(inside, ok);
            if V::any(out) {
                let bits = V::bits(out);
                for i in 0..LANES {
                    if bits[i] && cic.left[i].is_none() {
                        cic.left[i] = Some(t_new);
                    }
                }
                // A reference out of reach has failed (after the guard's errors, as in the
                // scalar engine).
                note::<V>(errs, &mut bad, out, |i| Error::OutOfReach {
                    displacement: lane(dn, i),
                });
            }
            if V::any(bad) {
                for i in 0..LANES {
                    if let Some(error) = errs[i].take() {
                        cic.failure[i] = Some(Failure { time: t, error });
                        cic.dead[i] = true;
                    }
                }
            }
            cic.x = st::<V, _>(x);
            cic.v = st::<V, _>(v);
            xe_cic = x;
        }
        let cic_ok = V::mask(not(cic.dead));
        let windows = &self.windows;

        // The joint models.
        for m in &mut self.models {
            let live4 = not(m.dead);
            if !any(live4) {
                continue;
            }
            let live = V::mask(live4);
            let sel = LawSel::of::<V>(m);
            let mut bad = V::andnot(all, all);
            let mut sing_measure = V::c(f64::NAN);
            let (y_q, y_qd) = (ld::<V, _>(m.q), ld::<V, _>(m.qd));
            let prev = Kin::<V>::load(&m.next);
            let measure_next = V::load(m.measure_next);
            let mut kq = [[V::c(0.0); 2]; S];
            let mut kqd = [[V::c(0.0); 2]; S];
            let (mut acc_q, mut acc_qd) = (y_q, y_qd);
            for i in 0..S {
                let (mut qi, mut qdi) = (y_q, y_qd);
                for jj in 0..i {
                    let a = tab.a[i][jj];
                    if a != 0.0 {
                        let ha = V::c(h * a);
                        qi = [qi[0] + kq[jj][0] * ha, qi[1] + kq[jj][1] * ha];
                        qdi = [qdi[0] + kqd[jj][0] * ha, qdi[1] + kqd[jj][1] * ha];
                    }
                }
                let (qdd, fail, meas) = if i == 0 {
                    let (qdd, fail) = law_acceleration(p, sel, qi, qdi, fs[i], &prev, measure_next);
                    (qdd, fail, measure_next)
                } else {
                    let kin = kinematics(p, qi, qdi, fs[i]);
                    let meas = measure(p, &kin.j);
                    let (qdd, fail) = law_acceleration(p, sel, qi, qdi, fs[i], &kin, meas);
                    (qdd, fail, meas)
                };
                let fbad_i = (!forces_finite).then_some(fbad[i]);
                note_stage::<V>(
                    errs,
                    &mut bad,
                    &mut sing_measure,
                    live,
                    live,
                    fbad_i,
                    &fail,
                    meas,
                    p,
                );
                kq[i] = qdi;
                kqd[i] = qdd;
                if tab.b[i] != 0.0 {
                    let hb = V::c(h * tab.b[i]);
                    acc_q = [acc_q[0] + kq[i][0] * hb, acc_q[1] + kq[i][1] * hb];
                    acc_qd = [acc_qd[0] + kqd[i][0] * hb, acc_qd[1] + kqd[i][1] * hb];
                }
            }
            let finite = V::and(
                V::and(V::finite(acc_q[0]), V::finite(acc_q[1])),
                V::and(V::finite(acc_qd[0]), V::finite(acc_qd[1])),
            );
            note::<V>(errs, &mut bad, V::andnot(finite, live), |_| Error::NonFinite {
                what: "state",
            });
            let ok = V::andnot(bad, live);
            let q = sel2::<V>(ok, acc_q, y_q);
            let qd = sel2::<V>(ok, acc_qd, y_qd);
            let next = kinematics(p, q, qd, f_new);
            let v = norm(mv(&next.j, qd));
            note::<V>(errs, &mut bad, V::and(ok, V::gt(v, vbound)), |i| {
                Error::Diverged {
                    what: "task velocity [m/s]",
                    value: lane(v, i),
                    bound: lane(vbound, i),
                }
            });
            // The lanes that pass this step. A lane that does not fails now, and its view
            // (the last step that passed) is `prev`; every other lane's view is `next`.
            let ok2 = V::andnot(bad, ok);
            let meas = measure(p, &next.j);
            m.measure_next = V::sel(ok2, meas, measure_next).store();
            let min_measure = V::load(m.min_measure);
            let mut min_measure = V::sel(ok2, min_measure.min(meas), min_measure);
            let upd = V::and(ok2, cic_ok);
            if V::any(upd) {
                let e = [
                    (next.x[0] - p.x0[0]) - xe_cic[0],
                    (next.x[1] - p.x0[1]) - xe_cic[1],
                ];
                let n = norm(e);
                let ea = [e[0].abs(), e[1].abs()];
                let max_norm = V::load(m.max_norm);
                m.max_norm = V::sel(upd, max_norm.max(n), max_norm).store();
                let max_abs = ld::<V, _>(m.max_abs);
                m.max_abs = st::<V, _>(sel2::<V>(
                    upd,
                    [max_abs[0].max(ea[0]), max_abs[1].max(ea[1])],
                    max_abs,
                ));
                m.final_norm = V::sel(upd, n, V::load(m.final_norm)).store();
                for (w, wm) in m.windows.iter_mut().enumerate() {
                    let (a, b) = windows[w];
                    if t_new >= a && t_new <= b {
                        let (wn, wa) = (V::load(wm.0), ld::<V, _>(wm.1));
                        wm.0 = V::sel(upd, wn.max(n), wn).store();
                        wm.1 = st::<V, _>(sel2::<V>(upd, [wa[0].max(ea[0]), wa[1].max(ea[1])], wa));
                    }
                }
            }
            if V::any(bad) {
                let mut mm = min_measure.store();
                let sm = sing_measure.store();
                let pj = st::<V, _>(prev.j);
                for i in 0..LANES {
                    if let Some(error) = errs[i].take() {
                        if matches!(error, Error::Singular { .. }) {
                            mm.0[i] = mm.0[i].min(sm.0[i]);
                        }
                        m.failure[i] = Some(Failure { time: t, error });
                        m.dead[i] = true;
                        for e in 0..4 {
                            m.view_j[e].0[i] = pj[e].0[i];
                        }
                    }
                }
                min_measure = V::load(mm);
            }
            m.min_measure = min_measure.store();
            m.q = st::<V, _>(q);
            m.qd = st::<V, _>(qd);
            m.next = next.store();
        }
    }

    /// The lane layout's one pass with CIC in the last lane ([`Batch::cic_in_lane`]): the
    /// joint models' pass of [`Batch::passes`] in the other lanes, and in the last one CIC's
    /// pass, operation for operation. The Runge–Kutta combinations are the same for both
    /// (`Xₑ`, `Ẋₑ` stand where `θ`, `θ̇` do), the stage derivative is CIC's where the lane is
    /// CIC's, each side notes only its own errors in its own order, and the joint models'
    /// error statistics take CIC's new `Xₑ` from the last lane.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn fused_pass<V: Real, const S: usize>(
        &mut self,
        tab: &Tableau,
        t: f64,
        t_new: f64,
        fs: &[[V; 2]; S],
        (fbad, forces_finite): (&[V::Mask; S], bool),
        f_new: [V; 2],
        p: &Pv<V>,
        bound: V,
        vbound: V,
    ) {
        const C: usize = LANES - 1;
        let h = self.h;
        let all = V::eq(V::c(0.0), V::c(0.0));
        let cic_lane = V::mask([false, false, false, true]);
        let joint = V::andnot(cic_lane, all);
        let errs = &mut self.errs;
        let cic = &mut self.cic;
        let windows = &self.windows;
        let Some(m) = self.models.first_mut() else {
            return;
        };
        let live4 = not(m.dead);
        if !any(live4) {
            return;
        }
        let live = V::mask(live4);
        let jlive = V::and(live, joint);
        let sel = LawSel::of::<V>(m);
        let mut bad = V::andnot(all, all);
        let mut sing_measure = V::c(f64::NAN);
        let (y_q, y_qd) = (ld::<V, _>(m.q), ld::<V, _>(m.qd));
        let prev = Kin::<V>::load(&m.next);
        let measure_next = V::load(m.measure_next);
        let mut kq = [[V::c(0.0); 2]; S];
        let mut kqd = [[V::c(0.0); 2]; S];
        let (mut acc_q, mut acc_qd) = (y_q, y_qd);
        for i in 0..S {
            let (mut qi, mut qdi) = (y_q, y_qd);
            for jj in 0..i {
                let a = tab.a[i][jj];
                if a != 0.0 {
                    let ha = V::c(h * a);
                    qi = [qi[0] + kq[jj][0] * ha, qi[1] + kq[jj][1] * ha];
                    qdi = [qdi[0] + kqd[jj][0] * ha, qdi[1] + kqd[jj][1] * ha];
                }
            }
            let (qdd, fail, meas) = if i == 0 {
                let (qdd, fail) = law_acceleration(p, sel, qi, qdi, fs[i], &prev, measure_next);
                (qdd, fail, measure_next)
            } else {
                let kin = kinematics(p, qi, qdi, fs[i]);
                let meas = measure(p, &kin.j);
                let (qdd, fail) = law_acceleration(p, sel, qi, qdi, fs[i], &kin, meas);
                (qdd, fail, meas)
            };
            let fbad_i = (!forces_finite).then_some(fbad[i]);
            note_stage::<V>(
                errs,
                &mut bad,
                &mut sing_measure,
                live,
                jlive,
                fbad_i,
                &fail,
                meas,
                p,
            );
            kq[i] = qdi;
            kqd[i] = sel2::<V>(cic_lane, cic_acceleration(p, qi, qdi, fs[i]), qdd);
            if tab.b[i] != 0.0 {
                let hb = V::c(h * tab.b[i]);
                acc_q = [acc_q[0] + kq[i][0] * hb, acc_q[1] + kq[i][1] * hb];
                acc_qd = [acc_qd[0] + kqd[i][0] * hb, acc_qd[1] + kqd[i][1] * hb];
            }
        }
        let finite = V::and(
            V::and(V::finite(acc_q[0]), V::finite(acc_q[1])),
            V::and(V::finite(acc_qd[0]), V::finite(acc_qd[1])),
        );
        note::<V>(errs, &mut bad, V::andnot(finite, live), |_| Error::NonFinite {
            what: "state",
        });
        let ok = V::andnot(bad, live);
        let q = sel2::<V>(ok, acc_q, y_q);
        let qd = sel2::<V>(ok, acc_qd, y_qd);
        let next = kinematics(p, q, qd, f_new);
        // CIC's lane: its peak displacement and its guard on the displacement first; then
        // every lane's velocity guard (CIC's ‖Ẋₑ‖, a joint model's ‖J θ̇‖).
        let cic_ok = V::and(ok, cic_lane);
        let dn = norm(q);
        let peak = V::load(cic.peak);
        cic.peak = V::sel(cic_ok, peak.max(dn), peak).store();
        note::<V>(errs, &mut bad, V::and(cic_ok, V::gt(dn, bound)), |i| {
            Error::Diverged {
                what: "displacement [m]",
                value: lane(dn, i),
                bound: lane(bound, i),
            }
        });
        let v = V::sel(cic_lane, norm(qd), norm(mv(&next.j, qd)));
        note::<V>(errs, &mut bad, V::and(ok, V::gt(v, vbound)), |i| {
            Error::Diverged {
                what: "task velocity [m/s]",
                value: lane(v, i),
                bound: lane(vbound, i),
            }
        });
        // Left the workspace: ‖X₀ + Xₑ‖ outside [inner, reach] by more than 1e-12 reach.
        let r = norm([p.x0[0] + q[0], p.x0[1] + q[1]]);
        let tol = V::c(1e-12) * p.reach;
        let inside = V::and(V::le(r, p.reach + tol), V::ge(r + tol, p.inner));
        let out = V::andnot(inside, cic_ok);
        if V::any(out) {
            if cic.left[C].is_none() {
                cic.left[C] = Some(t_new);
            }
            // A reference out of reach has failed (after the guard's errors, as in the scalar
            // engine).
            note::<V>(errs, &mut bad, out, |i| Error::OutOfReach {
                displacement: lane(dn, i),
            });
        }
        // CIC's new Xₑ in every lane, and whether it passed this step.
        let xe_cic = [q[0].splat_last(), q[1].splat_last()];
        let cic_passed = V::bits(V::andnot(bad, live))[C];
        let ok2 = V::andnot(bad, ok);
        let meas = measure(p, &next.j);
        m.measure_next = V::sel(ok2, meas, measure_next).store();
        let min_measure = V::load(m.min_measure);
        let mut min_measure = V::sel(ok2, min_measure.min(meas), min_measure);
        if cic_passed && V::any(V::and(ok2, joint)) {
            let upd = V::and(ok2, joint);
            let e = [
                (next.x[0] - p.x0[0]) - xe_cic[0],
                (next.x[1] - p.x0[1]) - xe_cic[1],
            ];
            let n = norm(e);
            let ea = [e[0].abs(), e[1].abs()];
            let max_norm = V::load(m.max_norm);
            m.max_norm = V::sel(upd, max_norm.max(n), max_norm).store();
            let max_abs = ld::<V, _>(m.max_abs);
            m.max_abs = st::<V, _>(sel2::<V>(
                upd,
                [max_abs[0].max(ea[0]), max_abs[1].max(ea[1])],
                max_abs,
            ));
            m.final_norm = V::sel(upd, n, V::load(m.final_norm)).store();
            for (w, wm) in m.windows.iter_mut().enumerate() {
                let (a, b) = windows[w];
                if t_new >= a && t_new <= b {
                    let (wn, wa) = (V::load(wm.0), ld::<V, _>(wm.1));
                    wm.0 = V::sel(upd, wn.max(n), wn).store();
                    wm.1 = st::<V, _>(sel2::<V>(upd, [wa[0].max(ea[0]), wa[1].max(ea[1])], wa));
                }
            }
        }
        if V::any(bad) {
            let mut mm = min_measure.store();
            let sm = sing_measure.store();
            let pj = st::<V, _>(prev.j);
            for i in 0..LANES {
                if let Some(error) = errs[i].take() {
                    m.dead[i] = true;
                    if i == C {
                        cic.failure[i] = Some(Failure { time: t, error });
                        cic.dead[i] = true;
                        continue;
                    }
                    if matches!(error, Error::Singular { .. }) {
                        mm.0[i] = mm.0[i].min(sm.0[i]);
                    }
                    m.failure[i] = Some(Failure { time: t, error });
                    for e in 0..4 {
                        m.view_j[e].0[i] = pj[e].0[i];
                    }
                }
            }
            min_measure = V::load(mm);
        }
        m.min_measure = min_measure.store();
        m.q = st::<V, _>(q);
        m.qd = st::<V, _>(qd);
        m.next = next.store();
    }

    /// The results of the batch's cells, in the order they were given.
    #[must_use]
    pub fn outcomes(&self) -> Vec<CellOutcome> {
        (0..self.cells)
            .map(|i| CellOutcome {
                models: self.models.iter().map(|m| m.outcome(i)).collect(),
                ..self.cic_outcome(i)
            })
            .collect()
    }

    /// CIC of lane `i`, with no joint models.
    fn cic_outcome(&self, i: usize) -> CellOutcome {
        let v2 = |a: &[F4; 2]| Vector::<2>::new(a[0].0[i], a[1].0[i]);
        CellOutcome {
            cic_state: PhaseState::new(v2(&self.cic.x), v2(&self.cic.v)),
            cic_failure: self.cic.failure[i].clone(),
            cic_peak_displacement: self.cic.peak.0[i],
            cic_left_workspace: self.cic.left[i],
            models: Vec::new(),
        }
    }

    /// One scenario's comparison with its joint models side by side: the methods of `cfg`
    /// [`LANES`] at a time, one per lane of a model (a last model of fewer methods repeats
    /// its last method in the spare lanes). With fewer than [`LANES`] methods CIC takes the
    /// last lane of the one model ([`Batch::fused_pass`]); otherwise it has a pass of its
    /// own with the cell in every lane. The force is evaluated once per time and broadcast.
    /// [`Batch::lane_outcome`] gives the result.
    ///
    /// # Errors
    /// As [`Batch::new`] for this one cell.
    pub(super) fn with_lanes(cfg: &BatchConfig, cell: BatchCell<'a, F>) -> Result<Self> {
        let groups: Vec<([Method; LANES], usize)> = cfg
            .methods
            .chunks(LANES)
            .map(|c| (std::array::from_fn(|i| c[i.min(c.len() - 1)]), c.len()))
            .collect();
        let leads = BatchConfig {
            methods: groups.iter().map(|g| g.0[0]).collect(),
            ..cfg.clone()
        };
        let mut b = Self::new(&leads, &[cell])?;
        for &method in &cfg.methods {
            JointLawParams::new(
                method,
                &cell.robot,
                cell.equilibrium,
                cfg.singularity_threshold,
                None,
            )?;
        }
        for (m, g) in b.models.iter_mut().zip(groups) {
            m.per_lane = Some(g);
        }
        b.shared_force = true;
        // With a spare lane, CIC takes it: one pass per step instead of two. Its state starts
        // at rest at the equilibrium, `Xₑ = Ẋₑ = 0`.
        if let [m] = b.models.as_mut_slice() {
            if m.per_lane.is_some_and(|g| g.1 < LANES) {
                b.cic_in_lane = true;
                m.q[0].0[LANES - 1] = 0.0;
                m.q[1].0[LANES - 1] = 0.0;
                m.qd[0].0[LANES - 1] = 0.0;
                m.qd[1].0[LANES - 1] = 0.0;
            }
        }
        Ok(b)
    }

    /// The result of a batch built by [`Batch::with_lanes`]: CIC of lane 0 (every lane holds
    /// the same) and the joint models in the order of [`BatchConfig::methods`].
    pub(super) fn lane_outcome(&self) -> CellOutcome {
        let models = self
            .models
            .iter()
            .flat_map(|m| {
                let n = m.per_lane.map_or(1, |g| g.1);
                (0..n).map(move |i| m.outcome(i))
            })
            .collect();
        if self.cic_in_lane {
            let c = LANES - 1;
            let m = &self.models[0];
            let v2 = |a: &[F4; 2]| Vector::<2>::new(a[0].0[c], a[1].0[c]);
            return CellOutcome {
                cic_state: PhaseState::new(v2(&m.q), v2(&m.qd)),
                models,
                ..self.cic_outcome(c)
            };
        }
        CellOutcome {
            models,
            ..self.cic_outcome(0)
        }
    }
}

impl Model {
    /// What lane `i` of this model gave.
    fn outcome(&self, i: usize) -> LaneOutcome {
        let v2 = |a: &[F4; 2]| Vector::<2>::new(a[0].0[i], a[1].0[i]);
        let state = PhaseState::new(v2(&self.q), v2(&self.qd));
        // The frozen view is written only when a lane fails; a live lane's is its latest J.
        let vj = if self.dead[i] { &self.view_j } else { &self.next.j };
        let j = Matrix::<2, 2>::new(vj[0].0[i], vj[1].0[i], vj[2].0[i], vj[3].0[i]);
        LaneOutcome {
            method: self.per_lane.map_or(self.method, |g| g.0[i]),
            state,
            failure: self.failure[i].clone(),
            stats: ErrorStats {
                max_error_norm: self.max_norm.0[i],
                max_error_abs: v2(&self.max_abs),
                window_max: self.windows.iter().map(|(n, a)| (n.0[i], v2(a))).collect(),
                final_error_norm: self.final_norm.0[i],
                min_singularity_measure: self.min_measure.0[i],
            },
            task_velocity: j * state.vel,
        }
    }
}
