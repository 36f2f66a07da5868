//! Several impedance models driven side by side by the same force (spec §5): the CIC
//! reference and the joint law of each chosen mapping method, advanced in lockstep by one
//! fixed-step solver, with the error statistics of each joint model against CIC updated at
//! every integration step.
//!
//! [`pose::PoseComparison`] does the same for 6-D pose tasks, with CIC on SE(3).
//!
//! [`Comparison::step`] allocates nothing; one model failing (a singularity, a non-finite
//! state, or divergence, see [`DivergenceGuard`]) stops that model only, and the others run
//! on. The comparison holds the robot once
//! (owned, borrowed as `&R` or shared as an `Arc`); its joint models ([`JointLane`]) hold
//! only what differs between them.

pub mod batch;
pub mod lanes;
pub mod pose;

use crate::force::ForceInput;
use crate::integrate::{PhaseState, Solver, MAX_STAGES};
use crate::law::nullspace::NullSpaceGains;
use crate::law::{CicLaw, JointLaw, JointLawParams, JointSystem};
use crate::mapping::{map_to_joint, JointImpedance, Method};
use crate::robot::{KinematicState, SerialChain, TaskPose};
use crate::{CartesianGains, Error, Matrix, Result, Vector};

/// Why and when a model stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Start time of the step that could not be completed \[s\].
    pub time: f64,
    /// What went wrong.
    pub error: Error,
}

impl Failure {
    /// The reason of a joint model's failure as reported to users: the error, or, when the
    /// model stopped at or after the time `reference_left` \[s\] at which the Cartesian
    /// reference left the robot's reachable workspace ([`Comparison::cic_left_workspace`]),
    /// that cause first — no configuration could follow the reference, whatever the error.
    #[must_use]
    pub fn reason(&self, reference_left: Option<f64>) -> String {
        match reference_left.filter(|&t| self.time >= t - 1e-9) {
            Some(t) => format!(
                "the CIC reference left the robot's reachable workspace at t = {t:.4} s, so no joint configuration can follow it ({})",
                self.error
            ),
            None => self.error.to_string(),
        }
    }
}

/// Running error statistics of one joint model against CIC; `e = X_model − X_CIC` \[m\].
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorStats<const M: usize> {
    /// `max ‖e‖` over every integration step \[m\].
    pub max_error_norm: f64,
    /// Per-axis `max |eᵢ|` over every integration step \[m\].
    pub max_error_abs: Vector<M>,
    /// Per force window: `(max ‖e‖, per-axis max |eᵢ|)` over the steps inside that window.
    pub window_max: Vec<(f64, Vector<M>)>,
    /// `‖e‖` at the last completed step \[m\].
    pub final_error_norm: f64,
    /// Smallest singularity measure seen (dimensionless).
    pub min_singularity_measure: f64,
}

impl<const M: usize> ErrorStats<M> {
    fn new(windows: usize) -> Self {
        Self {
            max_error_norm: 0.0,
            max_error_abs: Vector::zeros(),
            window_max: vec![(0.0, Vector::zeros()); windows],
            final_error_norm: 0.0,
            min_singularity_measure: f64::INFINITY,
        }
    }
}

/// One joint-space model of a [`Comparison`]: its method, state, statistics and kinematics.
/// The robot and the gains are the comparison's ([`Comparison::law`] gives the law).
#[derive(Debug, Clone)]
pub struct JointLane<R: SerialChain<N, M>, const N: usize, const M: usize> {
    params: JointLawParams<N, M, R::Pose>,
    state: PhaseState<N>,
    failure: Option<Failure>,
    stats: ErrorStats<M>,
    /// Kinematics at the current state with `K_g` for zero force (what [`JointLane::kinematics`]
    /// shows).
    kin: KinematicState<N, M, R::Pose>,
    /// Kinematics at the current state with `K_g` for the force at the current time: exactly
    /// what the first stage of the next step evaluates, so that stage reuses it.
    kin_next: KinematicState<N, M, R::Pose>,
    /// Singularity measure of `kin_next.j`.
    measure_next: f64,
}

impl<R: SerialChain<N, M>, const N: usize, const M: usize> JointLane<R, N, M> {
    /// The mapping method of this model.
    #[must_use]
    pub fn method(&self) -> Method {
        self.params.method
    }
    /// Current `(θ, θ̇)` [rad, rad/s].
    #[must_use]
    pub fn state(&self) -> &PhaseState<N> {
        &self.state
    }
    /// `Some` once the model has stopped.
    #[must_use]
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }
    /// Error statistics so far.
    #[must_use]
    pub fn stats(&self) -> &ErrorStats<M> {
        &self.stats
    }
    /// Kinematics at the current state (force = 0 for `K_g`): `X`, `J`, `J̇`.
    #[must_use]
    pub fn kinematics(&self) -> &KinematicState<N, M, R::Pose> {
        &self.kin
    }
}

/// The CIC reference and several joint models, driven by one force `F` and advanced in lockstep.
#[derive(Debug, Clone)]
pub struct Comparison<R: SerialChain<N, M>, F, const N: usize, const M: usize> {
    robot: R,
    gains: CartesianGains<M>,
    cic: CicLaw<M>,
    cic_state: PhaseState<M>,
    cic_failure: Option<Failure>,
    cic_peak: f64,
    x0: R::Pose,
    lanes: Vec<JointLane<R, N, M>>,
    force: F,
    solver: Solver,
    h: f64,
    steps_done: u64,
    windows: Vec<(f64, f64)>,
    /// `F(t)` at the current time `t`.
    f_now: Vector<M>,
    guard: DivergenceGuard,
    /// `max ‖F‖` at the step ends so far \[N\].
    f_peak: f64,
    /// When CIC first left the robot's reachable workspace \[s\], if it did.
    cic_left_workspace: Option<f64>,
}

/// How many times what the scenario can produce a model may reach before it counts as
/// diverged (see [`DivergenceGuard`]).
pub const DIVERGENCE_FACTOR: f64 = 1e3;

/// Bounds that no stable model of a scenario can reach, derived from its gains, its
/// equilibrium and the largest force seen so far: a displacement
/// `B = DIVERGENCE_FACTOR · (‖K_x⁻¹‖ ‖F‖max + ‖X₀‖ + 1)` (task units: the static deflection
/// plus the robot's scale, with 1 m of margin) and a task velocity `V = B · ω`, with
/// `ω = max(√(λmax(K_x)/λmin(M_x)), λmax(D_x)/λmin(M_x), 1 s⁻¹)` the fastest rate of the
/// impedance. CIC past `B` or `V`, or a joint model whose task velocity `‖J θ̇‖` passes `V`, has
/// diverged — a step beyond the solver's stability limit, typically — and stops with
/// [`Error::Diverged`] instead of running on to `1e46`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergenceGuard {
    /// `‖K_x⁻¹‖₂` (`+∞` for a singular stiffness: no displacement bound).
    pub compliance: f64,
    /// `‖X₀‖ + 1`, the robot's scale with margin \[m\].
    pub length: f64,
    /// `ω` \[1/s\].
    pub rate: f64,
}

impl DivergenceGuard {
    /// The guard of `gains` around an equilibrium at distance `x0_norm` from the base origin.
    #[must_use]
    pub fn new<const M: usize>(gains: &CartesianGains<M>, x0_norm: f64) -> Self {
        // Construction-time only: a dynamic copy reaches nalgebra's symmetric eigen-solver.
        let ev = |m: &Matrix<M, M>| {
            nalgebra::DMatrix::from_column_slice(M, M, m.as_slice()).symmetric_eigenvalues()
        };
        let (k, mass, d) = (ev(gains.stiffness()), ev(gains.mass()), ev(gains.damping()));
        let k_min = k.min();
        let m_min = mass.min().max(f64::MIN_POSITIVE);
        let rate = ((k.max() / m_min).sqrt()).max(d.max() / m_min).max(1.0);
        Self {
            compliance: if k_min > 0.0 { 1.0 / k_min } else { f64::INFINITY },
            length: x0_norm + 1.0,
            rate,
        }
    }

    /// `(B, V)`: the displacement \[m\] and task velocity \[m/s\] bounds for a peak force
    /// `f_peak` \[N\].
    #[must_use]
    pub fn bounds(&self, f_peak: f64) -> (f64, f64) {
        let b = DIVERGENCE_FACTOR * (self.compliance * f_peak + self.length);
        (b, b * self.rate)
    }

    /// `Some(error)` when a displacement `x` or velocity `v` passes the bounds.
    #[must_use]
    pub fn check(&self, f_peak: f64, x: Option<f64>, v: f64) -> Option<Error> {
        let (b, vb) = self.bounds(f_peak);
        if let Some(x) = x {
            if x > b {
                return Some(Error::Diverged {
                    what: "displacement [m]",
                    value: x,
                    bound: b,
                });
            }
        }
        (v > vb).then_some(Error::Diverged {
            what: "task velocity [m/s]",
            value: v,
            bound: vb,
        })
    }
}

/// Everything a [`Comparison`] needs apart from the force.
#[derive(Debug, Clone)]
pub struct ComparisonConfig<R, const N: usize, const M: usize> {
    /// The robot, shared by every joint model: owned, borrowed (`&R`) or shared (`Arc<R>`).
    pub robot: R,
    /// Validated Cartesian gains.
    pub gains: CartesianGains<M>,
    /// Equilibrium (initial) joint positions `θ₀` \[rad\].
    pub equilibrium: Vector<N>,
    /// Joint models to run beside CIC.
    pub methods: Vec<Method>,
    /// Fixed-step solver.
    pub solver: Solver,
    /// Step size `h` \[s\], `> 0`.
    pub step: f64,
    /// Singularity threshold of every joint model (dimensionless).
    pub singularity_threshold: f64,
    /// Time windows `[start, end]` \[s\] over which error maxima are also kept separately
    /// (typically one per force pulse).
    pub windows: Vec<(f64, f64)>,
}

impl<R, F, const N: usize, const M: usize> Comparison<R, F, N, M>
where
    R: SerialChain<N, M>,
    F: ForceInput<M>,
{
    /// Builds the models at rest at the equilibrium, `t = 0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `step`; any error of [`JointLaw::with_threshold`].
    pub fn new(cfg: ComparisonConfig<R, N, M>, force: F) -> Result<Self> {
        Self::build(cfg, force, None)
    }

    /// Builds the models of a redundant arm (`N > M`) with the null-space impedance `ns`
    /// (spec §9) on every joint model; for `N = M` the gains are unused and this equals
    /// [`Comparison::new`].
    ///
    /// # Errors
    /// As [`Comparison::new`].
    pub fn with_nullspace(cfg: ComparisonConfig<R, N, M>, force: F, ns: NullSpaceGains<N>) -> Result<Self> {
        Self::build(cfg, force, Some(ns))
    }

    fn build(cfg: ComparisonConfig<R, N, M>, force: F, ns: Option<NullSpaceGains<N>>) -> Result<Self> {
        if !(cfg.step.is_finite() && cfg.step > 0.0) {
            return Err(Error::InvalidParameter {
                field: "step".into(),
                reason: format!("{} is not a finite step size > 0 [s]", cfg.step),
            });
        }
        let f_now = force.force(0.0);
        let mut lanes = Vec::with_capacity(cfg.methods.len());
        for &method in &cfg.methods {
            let params =
                JointLawParams::new(method, &cfg.robot, cfg.equilibrium, cfg.singularity_threshold, ns)?;
            let mut kin_next = KinematicState::default();
            cfg.robot
                .kinematic_state_into(&cfg.equilibrium, &Vector::zeros(), &f_now, &mut kin_next);
            let mut stats = ErrorStats::new(cfg.windows.len());
            let measure_next = cfg.robot.singularity_measure(&kin_next.j);
            stats.min_singularity_measure = measure_next;
            lanes.push(JointLane {
                params,
                state: PhaseState::new(cfg.equilibrium, Vector::zeros()),
                failure: None,
                stats,
                kin: zero_force_view(&kin_next),
                kin_next,
                measure_next,
            });
        }
        let x0 = cfg.robot.forward_kinematics(&cfg.equilibrium);
        let guard = DivergenceGuard::new(&cfg.gains, x0.deviation_from(&R::Pose::origin()).norm());
        Ok(Self {
            robot: cfg.robot,
            gains: cfg.gains,
            cic: CicLaw::new(cfg.gains),
            cic_state: PhaseState::new(Vector::zeros(), Vector::zeros()),
            cic_failure: None,
            cic_peak: 0.0,
            x0,
            lanes,
            force,
            solver: cfg.solver,
            h: cfg.step,
            steps_done: 0,
            windows: cfg.windows,
            f_peak: f_now.norm(),
            f_now,
            guard,
            cic_left_workspace: None,
        })
    }

    /// Current time `t = k h` \[s\].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.steps_done as f64 * self.h
    }
    /// Step size \[s\].
    #[must_use]
    pub fn step_size(&self) -> f64 {
        self.h
    }
    /// Completed steps.
    #[must_use]
    pub fn steps_done(&self) -> u64 {
        self.steps_done
    }
    /// Equilibrium task pose `X₀` (base frame).
    #[must_use]
    pub fn equilibrium_task(&self) -> &R::Pose {
        &self.x0
    }
    /// The force input.
    #[must_use]
    pub fn force(&self) -> &F {
        &self.force
    }
    /// CIC state `(Xₑ, Ẋₑ)` [m, m/s].
    #[must_use]
    pub fn cic_state(&self) -> &PhaseState<M> {
        &self.cic_state
    }
    /// CIC end-effector pose `X₀ ⊕ Xₑ` ([`TaskPose::displaced`]; for vector tasks `X₀ + Xₑ`
    /// \[m\]).
    #[must_use]
    pub fn cic_position(&self) -> R::Pose {
        self.x0.displaced(&self.cic_state.pos)
    }
    /// `Some` once CIC has stopped (a non-finite state: the step is too large for the gains).
    #[must_use]
    pub fn cic_failure(&self) -> Option<&Failure> {
        self.cic_failure.as_ref()
    }
    /// When the CIC reference first left the robot's reachable workspace \[s\] (`None` if it
    /// never did, or the chain does not know its workspace, [`SerialChain::reachable`]). A
    /// joint model that fails after it fails because no configuration reaches the reference.
    #[must_use]
    pub fn cic_left_workspace(&self) -> Option<f64> {
        self.cic_left_workspace
    }
    /// `max ‖X_CIC − X₀‖` over every step so far \[m\].
    #[must_use]
    pub fn cic_peak_displacement(&self) -> f64 {
        self.cic_peak
    }
    /// The joint models, in the order of `methods`.
    #[must_use]
    pub fn lanes(&self) -> &[JointLane<R, N, M>] {
        &self.lanes
    }
    /// The robot every model shares.
    #[must_use]
    pub fn robot(&self) -> &R {
        &self.robot
    }
    /// The Cartesian gains every model shares.
    #[must_use]
    pub fn gains(&self) -> &CartesianGains<M> {
        &self.gains
    }
    /// The joint law of `lane` (one of [`Comparison::lanes`]), borrowing the robot.
    #[must_use]
    pub fn law(&self, lane: &JointLane<R, N, M>) -> JointLaw<&R, N, M> {
        JointLaw::from_parts(&self.robot, self.gains, lane.params)
    }
    /// The joint impedance of `lane`'s method at its current state, under force `f` \[N\]
    /// (for recording; `kin` receives the kinematics with `K_g(θ, f)`).
    pub fn impedance(
        &self,
        lane: &JointLane<R, N, M>,
        f: &Vector<M>,
        kin: &mut KinematicState<N, M, R::Pose>,
    ) -> JointImpedance<N, M> {
        self.robot
            .kinematic_state_into(&lane.state.pos, &lane.state.vel, f, kin);
        map_to_joint(lane.params.method, kin, self.gains.impedance())
    }

    /// Advances every live model by one step `h` and updates the statistics. Allocates nothing.
    pub fn step(&mut self) {
        let t = self.time();
        let t_new = (self.steps_done + 1) as f64 * self.h;
        // Every model samples the force at the same stage times: evaluate it once per stage.
        let forces = StageForces::new(self.solver, t, self.h, &self.f_now, &self.force);
        let f_new = self.force.force(t_new);
        if self.cic_failure.is_none() {
            match self
                .solver
                .step(&self.cic.driven_by(&forces), t, &self.cic_state, self.h)
            {
                Ok(s) => {
                    self.cic_state = s;
                    self.cic_peak = self.cic_peak.max(s.pos.norm());
                    if let Some(error) = self.guard.check(self.f_peak, Some(s.pos.norm()), s.vel.norm()) {
                        self.cic_failure = Some(Failure { time: t, error });
                    }
                    if self.cic_left_workspace.is_none()
                        && self.robot.reachable(&self.robot.task_compose(&self.x0, &s.pos)) == Some(false)
                    {
                        self.cic_left_workspace = Some(t_new);
                        // A reference out of reach has failed: nothing can follow it.
                        if self.cic_failure.is_none() {
                            self.cic_failure = Some(Failure {
                                time: t,
                                error: Error::OutOfReach {
                                    displacement: s.pos.norm(),
                                },
                            });
                        }
                    }
                }
                Err(error) => self.cic_failure = Some(Failure { time: t, error }),
            }
        }
        let xe_cic = self.cic_state.pos;
        let cic_ok = self.cic_failure.is_none();
        for lane in &mut self.lanes {
            if lane.failure.is_some() {
                continue;
            }
            let sys = JointSystem {
                robot: &self.robot,
                gains: &self.gains,
                params: &lane.params,
                force: &forces,
            };
            // The first stage is at exactly (t, θ, θ̇) with the force F(t): the kinematics
            // computed at the end of the previous step are its kinematics.
            let k1 = lane
                .params
                .acceleration_from_kinematics(
                    &self.robot,
                    &self.gains,
                    &lane.state.pos,
                    &lane.state.vel,
                    &forces.force(t),
                    &lane.kin_next,
                    lane.measure_next,
                )
                .map(|qdd| PhaseState::new(lane.state.vel, qdd));
            let stepped = k1.and_then(|k1| {
                self.solver
                    .step_with_first_derivative(&sys, t, &lane.state, self.h, &k1)
            });
            match stepped {
                Ok(s) => lane.state = s,
                Err(error) => {
                    if let Error::Singular { measure, .. } = error {
                        // The stage that hit the threshold counts toward the minimum too.
                        lane.stats.min_singularity_measure = lane.stats.min_singularity_measure.min(measure);
                    }
                    lane.failure = Some(Failure { time: t, error });
                    continue;
                }
            }
            let robot = &self.robot;
            robot.kinematic_state_into(&lane.state.pos, &lane.state.vel, &f_new, &mut lane.kin_next);
            if let Some(error) =
                self.guard
                    .check(self.f_peak, None, (lane.kin_next.j * lane.state.vel).norm())
            {
                lane.failure = Some(Failure { time: t, error });
                continue;
            }
            lane.kin = zero_force_view(&lane.kin_next);
            let st = &mut lane.stats;
            lane.measure_next = robot.singularity_measure(&lane.kin_next.j);
            st.min_singularity_measure = st.min_singularity_measure.min(lane.measure_next);
            if cic_ok {
                // e = X_model − X_CIC, as deviations from X₀ in the chain's task coordinates.
                let e = robot.task_error(&lane.kin.x, &self.x0) - xe_cic;
                let n = e.norm();
                let a = e.abs();
                st.max_error_norm = st.max_error_norm.max(n);
                st.max_error_abs = st.max_error_abs.sup(&a);
                st.final_error_norm = n;
                for (w, wm) in self.windows.iter().zip(st.window_max.iter_mut()) {
                    if t_new >= w.0 && t_new <= w.1 {
                        wm.0 = wm.0.max(n);
                        wm.1 = wm.1.sup(&a);
                    }
                }
            }
        }
        self.f_now = f_new;
        self.f_peak = self.f_peak.max(f_new.norm());
        self.steps_done += 1;
    }

    /// Runs steps until `t ≥ end_time − h/2`; returns the number of steps taken.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `end_time` when it is not finite or would take more
    /// than [`MAX_STEPS`] steps from now (nothing is run then).
    pub fn run_until(&mut self, end_time: f64) -> Result<u64> {
        let steps = steps_until(self.time(), end_time, self.h)?;
        for _ in 0..steps {
            self.step();
        }
        Ok(steps)
    }
}

/// The most integration steps one `run_until` call takes, as `impmap simulate` allows per
/// run: at a few µs per model-step, about an hour.
pub const MAX_STEPS: u64 = 1_000_000_000;

/// The steps of `h` from `t` until `t ≥ end_time − h/2`, refused by name beyond [`MAX_STEPS`].
pub(crate) fn steps_until(t: f64, end_time: f64, h: f64) -> Result<u64> {
    let n = ((end_time - t) / h - 0.5).ceil().max(0.0);
    if !end_time.is_finite() || n.is_nan() || n > MAX_STEPS as f64 {
        return Err(Error::InvalidParameter {
            field: "end_time".into(),
            reason: format!(
                "{end_time} s is {n:.3e} steps of {h} s from t = {t} s; at most {MAX_STEPS:.0e} steps per run"
            ),
        });
    }
    Ok(n as u64)
}

/// The kinematics `kin` with `K_g` for zero force (`K_g` is linear in `F`, so it is zero).
#[inline]
fn zero_force_view<const N: usize, const M: usize, P: Copy>(
    kin: &KinematicState<N, M, P>,
) -> KinematicState<N, M, P> {
    KinematicState {
        k_g: Matrix::zeros(),
        ..*kin
    }
}

/// The force sampled once at the stage times of one step, shared by every model; any other
/// time falls through to the force input itself.
struct StageForces<'a, F, const M: usize> {
    times: [f64; MAX_STAGES],
    forces: [Vector<M>; MAX_STAGES],
    stages: usize,
    input: &'a F,
}

impl<'a, F: ForceInput<M>, const M: usize> StageForces<'a, F, M> {
    /// Samples `input` at the stage times of a step `h` from `t`; `f_t` is `F(t)`, known
    /// already.
    #[inline]
    fn new(solver: Solver, t: f64, h: f64, f_t: &Vector<M>, input: &'a F) -> Self {
        let times = solver.stage_times(t, h);
        let stages = solver.stages();
        let mut forces = [Vector::<M>::zeros(); MAX_STAGES];
        for i in 0..stages {
            forces[i] = if times[i] == t {
                *f_t
            } else {
                input.force(times[i])
            };
        }
        Self {
            times,
            forces,
            stages,
            input,
        }
    }
}

impl<F: ForceInput<M>, const M: usize> ForceInput<M> for StageForces<'_, F, M> {
    #[inline]
    fn force(&self, t: f64) -> Vector<M> {
        for i in 0..self.stages {
            if self.times[i] == t {
                return self.forces[i];
            }
        }
        self.input.force(t)
    }
}
