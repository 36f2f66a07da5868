//! The four models side by side on a 6-D pose task (spec §8): CIC on SE(3), integrated on the
//! group, and the joint law of each chosen method on a serial chain, advanced in lockstep by
//! one fixed-step solver. At every integration step each joint model's position error
//! `|p − p_CIC|` \[m\] and rotation error `|log(R R_CICᵀ)^∨|` \[rad\] update its statistics (over
//! every step, and per force window); a model that fails (a singularity, a non-finite state)
//! stops alone, with the time and the reason. The robot and the gains are held once and shared
//! by every model; a redundant arm runs with the null-space impedance of its config.

use super::{DivergenceGuard, Failure};
use crate::force::ForceInput;
use crate::integrate::{PhaseState, Solver};
use crate::law::nullspace::NullSpaceGains;
use crate::law::se3::{CicPoseLaw, PoseState};
use crate::law::{JointLawParams, JointSystem};
use crate::mapping::{map_to_joint, JointImpedance, Method};
use crate::robot::{KinematicState, Pose, SerialChain, TaskPose};
use crate::{CartesianGains, Error, Result, Vector};

/// Running error statistics of one joint model against CIC on SE(3).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseErrorStats {
    /// `max |p − p_CIC|` over every integration step \[m\].
    pub max_position_error: f64,
    /// `max |log(R R_CICᵀ)^∨|` over every integration step \[rad\].
    pub max_rotation_error: f64,
    /// Per force window `[start, end]`: `(max position error [m], max rotation error [rad])`
    /// over the steps inside it.
    pub window_max: Vec<(f64, f64)>,
    /// Position error at the last completed step \[m\].
    pub final_position_error: f64,
    /// Rotation error at the last completed step \[rad\].
    pub final_rotation_error: f64,
    /// Smallest singularity measure seen (dimensionless).
    pub min_singularity_measure: f64,
}

/// One joint model of a [`PoseComparison`].
#[derive(Debug, Clone)]
pub struct PoseLane<const N: usize> {
    params: JointLawParams<N, 6, Pose>,
    state: PhaseState<N>,
    failure: Option<Failure>,
    stats: PoseErrorStats,
}

impl<const N: usize> PoseLane<N> {
    /// The mapping method.
    #[must_use]
    pub fn method(&self) -> Method {
        self.params.method
    }
    /// Joint state `(θ, θ̇)` [rad, rad/s].
    #[must_use]
    pub fn state(&self) -> &PhaseState<N> {
        &self.state
    }
    /// `Some` once the model has stopped.
    #[must_use]
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }
    /// Error statistics against CIC.
    #[must_use]
    pub fn stats(&self) -> &PoseErrorStats {
        &self.stats
    }
}

/// What a [`PoseComparison`] runs.
#[derive(Debug, Clone)]
pub struct PoseComparisonConfig<R, const N: usize> {
    /// The robot, shared by every joint model.
    pub robot: R,
    /// Validated 6×6 Cartesian gains (`[linear; angular]`).
    pub gains: CartesianGains<6>,
    /// Equilibrium (initial) joint positions `θ₀` \[rad\].
    pub equilibrium: Vector<N>,
    /// Joint models to run beside CIC.
    pub methods: Vec<Method>,
    /// Fixed-step solver (RKMK for CIC's rotation).
    pub solver: Solver,
    /// Step size `h` \[s\], `> 0`.
    pub step: f64,
    /// Singularity threshold of every joint model (dimensionless).
    pub singularity_threshold: f64,
    /// Time windows `[start, end]` \[s\] with their own error maxima (one per force segment).
    pub windows: Vec<(f64, f64)>,
    /// Null-space impedance of every joint model of a redundant arm (`N > 6`); required there,
    /// ignored for `N = 6`.
    pub nullspace: Option<NullSpaceGains<N>>,
}

/// CIC on SE(3) and the joint models of a pose task, side by side.
#[derive(Debug, Clone)]
pub struct PoseComparison<R: SerialChain<N, 6, Pose = Pose>, F, const N: usize> {
    robot: R,
    gains: CartesianGains<6>,
    cic: CicPoseLaw,
    cic_state: PoseState,
    cic_failure: Option<Failure>,
    cic_peak_displacement: f64,
    cic_peak_rotation: f64,
    cic_left_workspace: Option<f64>,
    /// `log(R_CIC R₀ᵀ)^∨` at the last step \[rad\].
    cic_rotation: Vector<3>,
    cic_reached_pi: Option<f64>,
    lanes: Vec<PoseLane<N>>,
    force: F,
    solver: Solver,
    h: f64,
    steps_done: u64,
    windows: Vec<(f64, f64)>,
    guard: DivergenceGuard,
    /// `max ‖w‖` at the step ends so far.
    f_peak: f64,
}

impl<R, F, const N: usize> PoseComparison<R, F, N>
where
    R: SerialChain<N, 6, Pose = Pose>,
    F: ForceInput<6>,
{
    /// Builds the comparison; every model starts at rest at `θ₀`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `step`, or `nullspace` for a redundant arm without
    /// null-space gains; any error of [`crate::law::JointLaw::with_threshold`].
    pub fn new(cfg: PoseComparisonConfig<R, N>, force: F) -> Result<Self> {
        if !(cfg.step.is_finite() && cfg.step > 0.0) {
            return Err(Error::InvalidParameter {
                field: "step".into(),
                reason: format!("{} is not a finite step size > 0 [s]", cfg.step),
            });
        }
        let mut lanes = Vec::with_capacity(cfg.methods.len());
        for &m in &cfg.methods {
            let params = JointLawParams::new(
                m,
                &cfg.robot,
                cfg.equilibrium,
                cfg.singularity_threshold,
                cfg.nullspace,
            )?;
            let measure = cfg
                .robot
                .singularity_measure(&cfg.robot.jacobian(&cfg.equilibrium));
            lanes.push(PoseLane {
                params,
                state: PhaseState::new(cfg.equilibrium, Vector::zeros()),
                failure: None,
                stats: PoseErrorStats {
                    max_position_error: 0.0,
                    max_rotation_error: 0.0,
                    window_max: vec![(0.0, 0.0); cfg.windows.len()],
                    final_position_error: 0.0,
                    final_rotation_error: 0.0,
                    min_singularity_measure: measure,
                },
            });
        }
        let x0 = cfg.robot.forward_kinematics(&cfg.equilibrium);
        let guard = DivergenceGuard::new(&cfg.gains, x0.position.norm());
        let f_peak = force.force(0.0).norm();
        let cic = CicPoseLaw::new(cfg.gains, x0);
        Ok(Self {
            robot: cfg.robot,
            gains: cfg.gains,
            cic_state: cic.rest(),
            cic,
            cic_failure: None,
            cic_peak_displacement: 0.0,
            cic_peak_rotation: 0.0,
            cic_left_workspace: None,
            cic_rotation: Vector::zeros(),
            cic_reached_pi: None,
            lanes,
            force,
            solver: cfg.solver,
            h: cfg.step,
            steps_done: 0,
            windows: cfg.windows,
            guard,
            f_peak,
        })
    }

    /// Current time `t = k h` \[s\].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.steps_done as f64 * self.h
    }
    /// The CIC reference's pose.
    #[must_use]
    pub fn cic_pose(&self) -> Pose {
        CicPoseLaw::pose(&self.cic_state)
    }
    /// `Some` once CIC has stopped.
    #[must_use]
    pub fn cic_failure(&self) -> Option<&Failure> {
        self.cic_failure.as_ref()
    }
    /// `max |p_CIC − p₀|` over every step \[m\].
    #[must_use]
    pub fn cic_peak_displacement(&self) -> f64 {
        self.cic_peak_displacement
    }
    /// `max |log(R_CIC R₀ᵀ)^∨|` over every step \[rad\].
    #[must_use]
    pub fn cic_peak_rotation(&self) -> f64 {
        self.cic_peak_rotation
    }

    /// When the CIC reference first left the robot's reachable workspace \[s\]
    /// ([`SerialChain::reachable`] of its pose), if it did: no joint configuration can follow
    /// it from then on, which [`Failure::reason`] tells a model's failure.
    #[must_use]
    pub fn cic_left_workspace(&self) -> Option<f64> {
        self.cic_left_workspace
    }
    /// When the CIC reference's rotation error `log(R_CIC R₀ᵀ)^∨` first reached π \[s\], if it
    /// did (see [`crosses_cut_locus`]): π is the log map's cut locus, where the rotation vector
    /// jumps from `π u` to `−π u` and its derivative is singular, so from then on every
    /// rotation error against the reference is taken across that jump and a mapping that is
    /// exact through `log` (LDMM) is no longer exact there.
    #[must_use]
    pub fn cic_rotation_reached_pi(&self) -> Option<f64> {
        self.cic_reached_pi
    }
    /// The joint models, in the order of `methods`.
    #[must_use]
    pub fn lanes(&self) -> &[PoseLane<N>] {
        &self.lanes
    }
    /// The robot every model shares.
    #[must_use]
    pub fn robot(&self) -> &R {
        &self.robot
    }
    /// The Cartesian gains every model shares.
    #[must_use]
    pub fn gains(&self) -> &CartesianGains<6> {
        &self.gains
    }
    /// The external wrench input.
    #[must_use]
    pub fn force(&self) -> &F {
        &self.force
    }
    /// Integration steps taken so far.
    #[must_use]
    pub fn steps_done(&self) -> u64 {
        self.steps_done
    }
    /// Step size `h` \[s\].
    #[must_use]
    pub fn step_size(&self) -> f64 {
        self.h
    }
    /// The equilibrium pose `X₀ = X(θ₀)`, CIC's rest pose.
    #[must_use]
    pub fn equilibrium_pose(&self) -> &Pose {
        self.cic.equilibrium()
    }
    /// The joint impedance of `lane`'s method at its current state under the wrench `w`
    /// (`[f; m]`, \[N\], \[N·m\], base axes; for recording): `M_θ`, `D_θ` and `K_θ` (SMM,
    /// CCT) or LDMM's quasi-stiffness `Jᵀ K_x`. `kin` receives the kinematics with `K_g(θ, w)`.
    /// The null-space terms of a redundant arm are not part of it.
    pub fn impedance(
        &self,
        lane: &PoseLane<N>,
        w: &Vector<6>,
        kin: &mut KinematicState<N, 6, Pose>,
    ) -> JointImpedance<N, 6> {
        self.robot
            .kinematic_state_into(&lane.state.pos, &lane.state.vel, w, kin);
        map_to_joint(lane.params.method, kin, self.gains.impedance())
    }
    /// The tip pose of `lane` (one of [`PoseComparison::lanes`]) at its current state.
    #[must_use]
    pub fn lane_pose(&self, lane: &PoseLane<N>) -> Pose {
        self.robot.forward_kinematics(&lane.state.pos)
    }

    /// Advances every live model by one step `h` and updates the statistics.
    pub fn step(&mut self) {
        let t = self.time();
        let t_new = (self.steps_done + 1) as f64 * self.h;
        if self.cic_failure.is_none() {
            match self
                .solver
                .step_group(&self.cic.driven_by(&self.force), t, &self.cic_state, self.h)
            {
                Ok(s) => {
                    self.cic_state = s;
                    let e = CicPoseLaw::pose(&s).deviation_from(self.cic.equilibrium());
                    self.cic_peak_displacement = self.cic_peak_displacement.max(e.fixed_rows::<3>(0).norm());
                    self.cic_peak_rotation = self.cic_peak_rotation.max(e.fixed_rows::<3>(3).norm());
                    let v = CicPoseLaw::twist(&s).norm();
                    if let Some(error) = self
                        .guard
                        .check(self.f_peak, Some(e.fixed_rows::<3>(0).norm()), v)
                    {
                        self.cic_failure = Some(Failure { time: t, error });
                    }
                    let rotation = e.fixed_rows::<3>(3).into_owned();
                    if self.cic_reached_pi.is_none() && crosses_cut_locus(&self.cic_rotation, &rotation) {
                        self.cic_reached_pi = Some(t_new);
                    }
                    self.cic_rotation = rotation;
                    if self.cic_left_workspace.is_none()
                        && self.robot.reachable(&CicPoseLaw::pose(&s)) == Some(false)
                    {
                        self.cic_left_workspace = Some(t_new);
                        // A reference out of reach has failed: nothing can follow it.
                        if self.cic_failure.is_none() {
                            self.cic_failure = Some(Failure {
                                time: t,
                                error: Error::OutOfReach {
                                    displacement: e.fixed_rows::<3>(0).norm(),
                                },
                            });
                        }
                    }
                }
                Err(error) => self.cic_failure = Some(Failure { time: t, error }),
            }
        }
        let reference = self
            .cic_failure
            .is_none()
            .then(|| CicPoseLaw::pose(&self.cic_state));
        for lane in &mut self.lanes {
            if lane.failure.is_some() {
                continue;
            }
            let sys = JointSystem {
                robot: &self.robot,
                gains: &self.gains,
                params: &lane.params,
                force: &self.force,
            };
            match self.solver.step(&sys, t, &lane.state, self.h) {
                Ok(s) => lane.state = s,
                Err(error) => {
                    if let Error::Singular { measure, .. } = error {
                        lane.stats.min_singularity_measure = lane.stats.min_singularity_measure.min(measure);
                    }
                    lane.failure = Some(Failure { time: t, error });
                    continue;
                }
            }
            let robot = &self.robot;
            let j = robot.jacobian(&lane.state.pos);
            if let Some(error) = self.guard.check(self.f_peak, None, (j * lane.state.vel).norm()) {
                lane.failure = Some(Failure { time: t, error });
                continue;
            }
            let st = &mut lane.stats;
            st.min_singularity_measure = st.min_singularity_measure.min(robot.singularity_measure(&j));
            if let Some(r) = &reference {
                let x = robot.forward_kinematics(&lane.state.pos);
                let (ep, er) = (x.position_distance(r), x.rotation_distance(r));
                st.max_position_error = st.max_position_error.max(ep);
                st.max_rotation_error = st.max_rotation_error.max(er);
                st.final_position_error = ep;
                st.final_rotation_error = er;
                for (w, wm) in self.windows.iter().zip(st.window_max.iter_mut()) {
                    if t_new >= w.0 && t_new <= w.1 {
                        wm.0 = wm.0.max(ep);
                        wm.1 = wm.1.max(er);
                    }
                }
            }
        }
        self.f_peak = self.f_peak.max(self.force.force(t_new).norm());
        self.steps_done += 1;
    }

    /// Runs steps until `t ≥ end_time − h/2`; returns the number of steps taken.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `end_time` when it is not finite or would take more
    /// than [`MAX_STEPS`](super::MAX_STEPS) steps from now (nothing is run then).
    pub fn run_until(&mut self, end_time: f64) -> Result<u64> {
        let steps = super::steps_until(self.time(), end_time, self.h)?;
        for _ in 0..steps {
            self.step();
        }
        Ok(steps)
    }
}

/// Whether a rotation vector that went from `before` to `after` in one step \[rad\] reached
/// the log map's cut locus at π: `‖after‖` within 1e-9 rad of π, or the two pointing apart
/// with `‖before‖ + ‖after‖ > π` — across π the vector jumps from about `π u` to about `−π u`,
/// while through 0 (the other way to turn it around) the two norms sum to about the step's
/// small rotation.
#[must_use]
pub fn crosses_cut_locus(before: &Vector<3>, after: &Vector<3>) -> bool {
    use std::f64::consts::PI;
    after.norm() >= PI - 1e-9 || (before.dot(after) < 0.0 && before.norm() + after.norm() > PI)
}

#[cfg(test)]
mod cut_locus_tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_rotation_through_pi_is_seen_and_one_through_zero_is_not() {
        let u = Vector::<3>::new(0.0, 0.6, 0.8);
        // 3.1 rad about u, then 0.1 rad further: log gives 3.2 rad as −(2π − 3.2) u.
        assert!(crosses_cut_locus(&(u * 3.1), &(-u * (2.0 * PI - 3.2))));
        // Through zero, the other way to turn the vector around.
        assert!(!crosses_cut_locus(&(u * 0.05), &(-u * 0.05)));
        // Close to π but not there, and exactly there.
        assert!(!crosses_cut_locus(&(u * 3.0), &(u * 3.1)));
        assert!(crosses_cut_locus(&(u * 3.0), &(u * PI)));
    }
}
