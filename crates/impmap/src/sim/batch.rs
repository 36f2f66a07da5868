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
use crate::simd::{and, any, not, sin_cos4, F4, M4};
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
struct Kin {
    x: [F4; 2],
    j: [F4; 4],
    jd: [F4; 4],
    g: [F4; 2],
}

/// One joint model of four lanes.
#[derive(Debug, Clone)]
struct Model {
    method: Method,
    q: [F4; 2],
    qd: [F4; 2],
    /// Kinematics at the state with `K_g` for the force at the current time.
    next: Kin,
    measure_next: F4,
    /// `J` and `X` of the zero-force view (the last step that passed the guard).
    view_j: [F4; 4],
    view_x: [F4; 2],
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
    f_peak: [f64; LANES],
}

#[inline(always)]
fn mv(a: &[F4; 4], v: [F4; 2]) -> [F4; 2] {
    [a[0] * v[0] + a[1] * v[1], a[2] * v[0] + a[3] * v[1]]
}

#[inline(always)]
fn norm(v: [F4; 2]) -> F4 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

#[inline(always)]
fn sel2(m: M4, a: [F4; 2], b: [F4; 2]) -> [F4; 2] {
    [F4::select(m, a[0], b[0]), F4::select(m, a[1], b[1])]
}

#[inline(always)]
fn sel4(m: M4, a: [F4; 4], b: [F4; 4]) -> [F4; 4] {
    std::array::from_fn(|i| F4::select(m, a[i], b[i]))
}

/// `X`, `J`, `J̇` and `K_g` at `(q, q̇, F)`: [`PlanarArm`]'s `kinematic_state_into`, operation
/// for operation.
#[inline(always)]
fn kinematics(p: &Params, q: [F4; 2], qd: [F4; 2], f: [F4; 2]) -> Kin {
    let phi0 = F4::splat(0.0) + q[0];
    let phi1 = phi0 + q[1];
    let (sn0, cs0) = sin_cos4(phi0);
    let (sn1, cs1) = sin_cos4(phi1);
    let s1 = [p.l2 * cs1, p.l2 * sn1];
    let s0 = [p.l1 * cs0 + s1[0], p.l1 * sn0 + s1[1]];
    let zero = F4::splat(0.0);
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
fn measure(p: &Params, j: &[F4; 4]) -> F4 {
    (j[0] * j[3] - j[1] * j[2]).abs() / p.scale
}

/// Why some lanes of one stage could not be evaluated.
#[derive(Clone, Copy)]
struct StageFail {
    singular: M4,
    mass: M4,
    accel: M4,
}

/// `θ̈` of `method` from kinematics at `(q, q̇, F)`: `JointLawParams::acceleration_from_kinematics`
/// for the square planar task, operation for operation (the force check is the caller's).
#[inline(always)]
fn joint_acceleration(
    p: &Params,
    method: Method,
    q: [F4; 2],
    qd: [F4; 2],
    f: [F4; 2],
    kin: &Kin,
    meas: F4,
) -> ([F4; 2], StageFail) {
    let singular = meas.test(p.threshold, |m, t| m.is_nan() || m <= t);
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
    let mass = det.test(F4::splat(0.0), |x, z| x == z);
    let r = F4::splat(1.0) / det;
    let qdd = [(d * tau[0] - b * tau[1]) * r, (a * tau[1] - c * tau[0]) * r];
    let accel = not(and(qdd[0].finite(), qdd[1].finite()));
    (
        qdd,
        StageFail {
            singular,
            mass,
            accel,
        },
    )
}

/// The divergence guard's `(B, V)` ([`DivergenceGuard::bounds`]) of every lane.
#[inline(always)]
fn guard_bounds(p: &Params, f_peak: F4) -> (F4, F4) {
    let b = F4::splat(super::DIVERGENCE_FACTOR) * (p.compliance * f_peak + p.length);
    (b, b * p.rate)
}

/// `M_x⁻¹ (F − D_x Ẋ − K_x X)`.
#[inline(always)]
fn cic_acceleration(p: &Params, x: [F4; 2], v: [F4; 2], f: [F4; 2]) -> [F4; 2] {
    let dv = mv(&p.d, v);
    let kx = mv(&p.k, x);
    let t = [(f[0] - dv[0]) - kx[0], (f[1] - dv[1]) - kx[1]];
    mv(&p.m_inv, t)
}

/// Records `error(lane)` as the step's error of every lane of `bad` that is live and has none.
#[inline(always)]
fn note(errs: &mut [Option<Error>; LANES], live: M4, bad: M4, error: impl Fn(usize) -> Error) {
    let hit = and(live, bad);
    if any(hit) {
        for i in 0..LANES {
            if hit[i] && errs[i].is_none() {
                errs[i] = Some(error(i));
            }
        }
    }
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
                field: "cells",
                reason: format!("a batch holds 1 to {LANES} cells, got {}", cells.len()),
            });
        }
        if !(cfg.step.is_finite() && cfg.step > 0.0) {
            return Err(Error::InvalidParameter {
                field: "step",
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
        let mut next = Kin::default();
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
                q: p.q0,
                qd: [F4::splat(0.0); 2],
                next,
                measure_next,
                view_j: next.j,
                view_x: next.x,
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
            f_peak,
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
        self.run_steps::<S>(n);
    }

    fn run_portable<const S: usize>(&mut self, n: u64) {
        self.run_steps::<S>(n);
    }

    #[inline(always)]
    fn run_steps<const S: usize>(&mut self, n: u64) {
        let tab = self.solver.tableau();
        for _ in 0..n {
            self.step::<S>(tab);
        }
    }

    /// One step of every live model of every lane: [`Comparison::step`](super::Comparison::step).
    #[inline(always)]
    fn step<const S: usize>(&mut self, tab: &Tableau) {
        let h = self.h;
        let t = self.steps_done as f64 * h;
        let t_new = (self.steps_done + 1) as f64 * h;
        // The force of every lane at the stage times (F(t) is known) and at the step's end.
        let times: [f64; MAX_STAGES] = std::array::from_fn(|i| stage_time(&tab.c, i, t, h));
        let mut fs = [[F4::default(); 2]; S];
        let mut fbad = [[false; LANES]; S];
        let mut f_new = [F4::default(); 2];
        for lane in 0..LANES {
            let input = self.forces[lane];
            for i in 0..S {
                let (fx, fy) = if times[i] == t {
                    (self.f_now[0].0[lane], self.f_now[1].0[lane])
                } else {
                    let f = input.force(times[i]);
                    (f[0], f[1])
                };
                fs[i][0].0[lane] = fx;
                fs[i][1].0[lane] = fy;
                fbad[i][lane] = !(fx.is_finite() && fy.is_finite());
            }
            let f = input.force(t_new);
            f_new[0].0[lane] = f[0];
            f_new[1].0[lane] = f[1];
        }
        let p = self.p;
        let f_peak = F4(self.f_peak);

        // CIC.
        let cic = &mut self.cic;
        let live = not(cic.dead);
        if any(live) {
            let mut errs: [Option<Error>; LANES] = [None, None, None, None];
            let (y_x, y_v) = (cic.x, cic.v);
            let mut kx = [[F4::default(); 2]; S];
            let mut kv = [[F4::default(); 2]; S];
            let (mut acc_x, mut acc_v) = (y_x, y_v);
            for i in 0..S {
                let (mut xi, mut vi) = (y_x, y_v);
                for jj in 0..i {
                    let a = tab.a[i][jj];
                    if a != 0.0 {
                        let ha = h * a;
                        xi = [xi[0] + kx[jj][0] * ha, xi[1] + kx[jj][1] * ha];
                        vi = [vi[0] + kv[jj][0] * ha, vi[1] + kv[jj][1] * ha];
                    }
                }
                note(&mut errs, live, fbad[i], |_| Error::NonFinite { what: "force" });
                kx[i] = vi;
                kv[i] = cic_acceleration(&p, xi, vi, fs[i]);
                if tab.b[i] != 0.0 {
                    let hb = h * tab.b[i];
                    acc_x = [acc_x[0] + kx[i][0] * hb, acc_x[1] + kx[i][1] * hb];
                    acc_v = [acc_v[0] + kv[i][0] * hb, acc_v[1] + kv[i][1] * hb];
                }
            }
            let finite = and(
                and(acc_x[0].finite(), acc_x[1].finite()),
                and(acc_v[0].finite(), acc_v[1].finite()),
            );
            note(&mut errs, live, not(finite), |_| Error::NonFinite {
                what: "state",
            });
            let ok: M4 = std::array::from_fn(|i| live[i] && errs[i].is_none());
            cic.x = sel2(ok, acc_x, cic.x);
            cic.v = sel2(ok, acc_v, cic.v);
            let dn = norm(cic.x);
            let vn = norm(cic.v);
            cic.peak = F4::select(ok, cic.peak.max(dn), cic.peak);
            let (bound, vbound) = guard_bounds(&p, f_peak);
            let far = dn.test(bound, |x, b| x > b);
            let fast = vn.test(vbound, |v, b| v > b);
            // The guard's failure keeps the new state (as the scalar engine does).
            let mut guard_errs: [Option<Error>; LANES] = [None, None, None, None];
            note(&mut guard_errs, ok, far, |i| Error::Diverged {
                what: "displacement [m]",
                value: dn.0[i],
                bound: bound.0[i],
            });
            note(&mut guard_errs, ok, fast, |i| Error::Diverged {
                what: "task velocity [m/s]",
                value: vn.0[i],
                bound: vbound.0[i],
            });
            // Left the workspace: ‖X₀ + Xₑ‖ outside [inner, reach] by more than 1e-12 reach.
            let r = norm([p.x0[0] + cic.x[0], p.x0[1] + cic.x[1]]);
            let tol = F4::splat(1e-12) * p.reach;
            let inside_outer = r.test(p.reach + tol, |r, o| r <= o);
            let inside_inner = (r + tol).test(p.inner, |r, i| r >= i);
            let out = not(and(inside_outer, inside_inner));
            if any(and(ok, out)) {
                for i in 0..LANES {
                    if ok[i] && out[i] && cic.left[i].is_none() {
                        cic.left[i] = Some(t_new);
                    }
                }
            }
            for i in 0..LANES {
                if let Some(error) = errs[i].take().or_else(|| guard_errs[i].take()) {
                    cic.failure[i] = Some(Failure { time: t, error });
                    cic.dead[i] = true;
                }
            }
        }
        let cic_ok = not(cic.dead);
        let xe_cic = cic.x;
        let windows = &self.windows;

        // The joint models.
        for m in &mut self.models {
            let live = not(m.dead);
            if !any(live) {
                continue;
            }
            let mut errs: [Option<Error>; LANES] = [None, None, None, None];
            let mut sing_measure = F4::splat(f64::NAN);
            let (y_q, y_qd) = (m.q, m.qd);
            let mut kq = [[F4::default(); 2]; S];
            let mut kqd = [[F4::default(); 2]; S];
            let (mut acc_q, mut acc_qd) = (y_q, y_qd);
            for i in 0..S {
                let (mut qi, mut qdi) = (y_q, y_qd);
                for jj in 0..i {
                    let a = tab.a[i][jj];
                    if a != 0.0 {
                        let ha = h * a;
                        qi = [qi[0] + kq[jj][0] * ha, qi[1] + kq[jj][1] * ha];
                        qdi = [qdi[0] + kqd[jj][0] * ha, qdi[1] + kqd[jj][1] * ha];
                    }
                }
                note(&mut errs, live, fbad[i], |_| Error::NonFinite { what: "force" });
                let (qdd, fail, meas) = if i == 0 {
                    let (qdd, fail) =
                        joint_acceleration(&p, m.method, qi, qdi, fs[i], &m.next, m.measure_next);
                    (qdd, fail, m.measure_next)
                } else {
                    let kin = kinematics(&p, qi, qdi, fs[i]);
                    let meas = measure(&p, &kin.j);
                    let (qdd, fail) = joint_acceleration(&p, m.method, qi, qdi, fs[i], &kin, meas);
                    (qdd, fail, meas)
                };
                let before: M4 = std::array::from_fn(|l| errs[l].is_none());
                note(&mut errs, live, fail.singular, |l| Error::Singular {
                    measure: meas.0[l],
                    threshold: p.threshold.0[l],
                });
                // The measure of the stage that hit the threshold counts toward the minimum.
                let hit = and(and(live, before), fail.singular);
                sing_measure = F4::select(hit, meas, sing_measure);
                note(&mut errs, live, fail.mass, |_| Error::SingularMass);
                note(&mut errs, live, fail.accel, |_| Error::NonFinite {
                    what: "acceleration",
                });
                kq[i] = qdi;
                kqd[i] = qdd;
                if tab.b[i] != 0.0 {
                    let hb = h * tab.b[i];
                    acc_q = [acc_q[0] + kq[i][0] * hb, acc_q[1] + kq[i][1] * hb];
                    acc_qd = [acc_qd[0] + kqd[i][0] * hb, acc_qd[1] + kqd[i][1] * hb];
                }
            }
            let finite = and(
                and(acc_q[0].finite(), acc_q[1].finite()),
                and(acc_qd[0].finite(), acc_qd[1].finite()),
            );
            note(&mut errs, live, not(finite), |_| Error::NonFinite {
                what: "state",
            });
            let ok: M4 = std::array::from_fn(|i| live[i] && errs[i].is_none());
            m.q = sel2(ok, acc_q, m.q);
            m.qd = sel2(ok, acc_qd, m.qd);
            m.next = kinematics(&p, m.q, m.qd, f_new);
            let v = norm(mv(&m.next.j, m.qd));
            let (_, vbound) = guard_bounds(&p, f_peak);
            note(&mut errs, ok, v.test(vbound, |v, b| v > b), |i| Error::Diverged {
                what: "task velocity [m/s]",
                value: v.0[i],
                bound: vbound.0[i],
            });
            let ok2: M4 = std::array::from_fn(|i| ok[i] && errs[i].is_none());
            m.view_j = sel4(ok2, m.next.j, m.view_j);
            m.view_x = sel2(ok2, m.next.x, m.view_x);
            let meas = measure(&p, &m.next.j);
            m.measure_next = F4::select(ok2, meas, m.measure_next);
            m.min_measure = F4::select(ok2, m.min_measure.min(meas), m.min_measure);
            let upd = and(ok2, cic_ok);
            if any(upd) {
                let e = [
                    (m.view_x[0] - p.x0[0]) - xe_cic[0],
                    (m.view_x[1] - p.x0[1]) - xe_cic[1],
                ];
                let n = norm(e);
                let ea = [e[0].abs(), e[1].abs()];
                m.max_norm = F4::select(upd, m.max_norm.max(n), m.max_norm);
                m.max_abs = sel2(upd, [m.max_abs[0].max(ea[0]), m.max_abs[1].max(ea[1])], m.max_abs);
                m.final_norm = F4::select(upd, n, m.final_norm);
                for (w, wm) in m.windows.iter_mut().enumerate() {
                    let (a, b) = windows[w];
                    if t_new >= a && t_new <= b {
                        wm.0 = F4::select(upd, wm.0.max(n), wm.0);
                        wm.1 = sel2(upd, [wm.1[0].max(ea[0]), wm.1[1].max(ea[1])], wm.1);
                    }
                }
            }
            for i in 0..LANES {
                if let Some(error) = errs[i].take() {
                    if matches!(error, Error::Singular { .. }) {
                        m.min_measure.0[i] = m.min_measure.0[i].min(sing_measure.0[i]);
                    }
                    m.failure[i] = Some(Failure { time: t, error });
                    m.dead[i] = true;
                }
            }
        }
        self.f_now = f_new;
        for i in 0..LANES {
            let n = (f_new[0].0[i] * f_new[0].0[i] + f_new[1].0[i] * f_new[1].0[i]).sqrt();
            self.f_peak[i] = self.f_peak[i].max(n);
        }
        self.steps_done += 1;
    }

    /// The results of the batch's cells, in the order they were given.
    #[must_use]
    pub fn outcomes(&self) -> Vec<CellOutcome> {
        (0..self.cells)
            .map(|i| {
                let v2 = |a: &[F4; 2]| Vector::<2>::new(a[0].0[i], a[1].0[i]);
                CellOutcome {
                    cic_state: PhaseState::new(v2(&self.cic.x), v2(&self.cic.v)),
                    cic_failure: self.cic.failure[i].clone(),
                    cic_peak_displacement: self.cic.peak.0[i],
                    cic_left_workspace: self.cic.left[i],
                    models: self
                        .models
                        .iter()
                        .map(|m| {
                            let state = PhaseState::new(v2(&m.q), v2(&m.qd));
                            let j = Matrix::<2, 2>::new(
                                m.view_j[0].0[i],
                                m.view_j[1].0[i],
                                m.view_j[2].0[i],
                                m.view_j[3].0[i],
                            );
                            LaneOutcome {
                                method: m.method,
                                state,
                                failure: m.failure[i].clone(),
                                stats: ErrorStats {
                                    max_error_norm: m.max_norm.0[i],
                                    max_error_abs: v2(&m.max_abs),
                                    window_max: m.windows.iter().map(|(n, a)| (n.0[i], v2(a))).collect(),
                                    final_error_norm: m.final_norm.0[i],
                                    min_singularity_measure: m.min_measure.0[i],
                                },
                                task_velocity: j * state.vel,
                            }
                        })
                        .collect(),
                }
            })
            .collect()
    }
}
