//! Impedance laws as ODE right-hand sides (spec §2–§3).
//!
//! [`CicLaw`] is Cartesian impedance, the reference: `M_x Ẍₑ + D_x Ẋₑ + K_x Xₑ = F`.
//! [`JointLaw`] is the joint-space law of one mapping method, each evaluating `J`, `J̇` and
//! `K_g` at its own state:
//!
//! - SMM:  `(Jᵀ M_x J) θ̈ = Jᵀ F − Jᵀ D_x J θ̇ − Jᵀ K_x J θₑ`
//! - CCT:  `(Jᵀ M_x J) θ̈ = Jᵀ F − Jᵀ D_x J θ̇ − (Jᵀ K_x J + K_g) θₑ`
//! - LDMM: `(Jᵀ M_x J) θ̈ = Jᵀ F − (Jᵀ D_x J + Jᵀ M_x J̇) θ̇ − Jᵀ K_x (X(θ) − X₀)`
//!
//! [`se3::CicPoseLaw`] is CIC on SE(3), the reference of 6-D pose tasks (spec §8), whose
//! rotation is integrated on the group.
//!
//! The right-hand sides are evaluated in the factored form `Jᵀ(F − D_x J θ̇ − …)`, which is
//! the same algebra with fewer operations.
//!
//! A law borrows or shares its robot rather than copying it: `R` may be `&Chain<7>` or an
//! `Arc`. The robot-free part of a joint law (method, `θ₀`, `X₀`, threshold) is evaluated
//! against a robot and gains passed in, so the comparison and the controller keep one robot
//! and one set of gains for all their models.

pub mod nullspace;
pub mod se3;
pub mod task;

pub use task::CicTask;

use crate::force::ForceInput;
use crate::integrate::{OdeSystem, PhaseState};
use crate::mapping::{map_to_joint, JointImpedance, Method};
use crate::robot::{KinematicState, SerialChain};
use crate::{CartesianGains, Error, Matrix, Result, Vector};

/// Default singularity threshold of joint laws: a model stops when its normalised singularity
/// measure (for the 2R arm, `|sin θ₂|`) falls below this.
pub const DEFAULT_SINGULARITY_THRESHOLD: f64 = 1e-2;

/// Cartesian impedance (CIC) in task space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CicLaw<const M: usize> {
    gains: CartesianGains<M>,
}

impl<const M: usize> CicLaw<M> {
    /// A CIC law with validated gains.
    #[must_use]
    pub fn new(gains: CartesianGains<M>) -> Self {
        Self { gains }
    }

    /// The gains.
    #[must_use]
    pub fn gains(&self) -> &CartesianGains<M> {
        &self.gains
    }

    /// Replaces the gains (already validated, so this cannot fail and allocates nothing).
    pub fn set_gains(&mut self, gains: CartesianGains<M>) {
        self.gains = gains;
    }

    /// `Ẍₑ = M_x⁻¹ (F − D_x Ẋₑ − K_x Xₑ)` for deviation `xe` \[m\], its rate `xde` [m/s] and
    /// force `f` \[N\]; [m/s²].
    #[inline]
    #[must_use]
    pub fn acceleration(&self, xe: &Vector<M>, xde: &Vector<M>, f: &Vector<M>) -> Vector<M> {
        cic_acceleration(&self.gains, xe, xde, f)
    }

    /// Binds the law to a force input, giving an ODE in `(Xₑ, Ẋₑ)`.
    #[must_use]
    pub fn driven_by<'a, F: ForceInput<M>>(&'a self, force: &'a F) -> Driven<'a, Self, F> {
        Driven { law: self, force }
    }
}

/// `Ẍₑ = M_x⁻¹ (F − D_x Ẋₑ − K_x Xₑ)` under `gains` (see [`CicLaw::acceleration`]).
#[inline(always)]
pub(crate) fn cic_acceleration<const M: usize>(
    gains: &CartesianGains<M>,
    xe: &Vector<M>,
    xde: &Vector<M>,
    f: &Vector<M>,
) -> Vector<M> {
    gains.mass_inverse() * (f - gains.damping() * xde - gains.stiffness() * xe)
}

/// Cartesian impedance under borrowed `gains`, bound to a force input: the same ODE as
/// [`CicLaw::driven_by`] (what the controller integrates, its gains being blended).
pub(crate) struct CicSystem<'a, F, const M: usize> {
    pub(crate) gains: &'a CartesianGains<M>,
    pub(crate) force: &'a F,
}

impl<const M: usize, F: ForceInput<M>> OdeSystem for CicSystem<'_, F, M> {
    type State = PhaseState<M>;
    #[inline(always)]
    fn derivative(&self, t: f64, y: &PhaseState<M>) -> Result<PhaseState<M>> {
        let f = self.force.force(t);
        if f.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "force" });
        }
        Ok(PhaseState::new(
            y.vel,
            cic_acceleration(self.gains, &y.pos, &y.vel, &f),
        ))
    }
}

/// The joint-space impedance law of one mapping method for a robot `R` with `N` joints and an
/// `M`-dimensional task. The state is absolute joint position `θ` \[rad\] and velocity `θ̇`
/// [rad/s]; the equilibrium is `θ₀` with `X₀ = X(θ₀)`.
///
/// `R` is any [`SerialChain`]: the robot itself, a borrow of it (`JointLaw<&Chain<7>, 7, 6>`)
/// or a shared owner (`JointLaw<Arc<Chain<7>>, 7, 6>`), so many laws can use one robot
/// description without copying it.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLaw<R: SerialChain<N, M>, const N: usize, const M: usize> {
    robot: R,
    gains: CartesianGains<M>,
    params: JointLawParams<N, M, R::Pose>,
}

/// The robot-free part of a joint law: method, equilibrium `θ₀`, `X₀` and threshold. The
/// comparison and the controller keep one robot and one set of gains and evaluate each law
/// from these with [`JointLawParams::acceleration_from_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointLawParams<const N: usize, const M: usize, P> {
    pub(crate) method: Method,
    pub(crate) q0: Vector<N>,
    pub(crate) x0: P,
    pub(crate) threshold: f64,
    /// Null-space impedance of a redundant arm (`N > M`; spec §9), `None` otherwise.
    pub(crate) nullspace: Option<nullspace::NullSpaceGains<N>>,
}

impl<const N: usize, const M: usize, P: Copy> JointLawParams<N, M, P> {
    /// Validates the law's inputs on `robot` (see [`JointLaw::with_threshold`]).
    pub(crate) fn new<R: SerialChain<N, M, Pose = P>>(
        method: Method,
        robot: &R,
        q0: Vector<N>,
        threshold: f64,
        nullspace: Option<nullspace::NullSpaceGains<N>>,
    ) -> Result<Self> {
        if N < M {
            return Err(Error::InvalidParameter {
                field: "robot".into(),
                reason: format!(
                    "the joint law needs at least as many joints as task coordinates (got {N} joints, {M} coordinates)"
                ),
            });
        }
        if N > M && nullspace.is_none() {
            return Err(Error::InvalidParameter {
                field: "nullspace".into(),
                reason: format!(
                    "a redundant arm ({N} joints, {M} task coordinates) needs null-space gains: JᵀM_xJ is singular (rank {M} of {N}); give M_n, D_n, K_n"
                ),
            });
        }
        if !(threshold.is_finite() && threshold >= 0.0) {
            return Err(Error::InvalidParameter {
                field: "singularity_threshold".into(),
                reason: format!("{threshold} is not a finite number >= 0"),
            });
        }
        if q0.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "equilibrium".into(),
                reason: "joint positions must be finite".into(),
            });
        }
        let measure = robot.singularity_measure(&robot.jacobian(&q0));
        if measure <= threshold {
            return Err(Error::Singular { measure, threshold });
        }
        let x0 = robot.forward_kinematics(&q0);
        Ok(Self {
            method,
            q0,
            x0,
            threshold,
            nullspace: if N > M { nullspace } else { None },
        })
    }

    /// Evaluates the kinematics of `robot` at `(q, qd, f)` into `kin` and returns `θ̈`
    /// [rad/s²] under `gains` (see [`JointLaw::evaluate`]).
    #[inline(always)]
    pub(crate) fn evaluate<R: SerialChain<N, M, Pose = P>>(
        &self,
        robot: &R,
        gains: &CartesianGains<M>,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
        kin: &mut KinematicState<N, M, P>,
    ) -> Result<Vector<N>> {
        robot.kinematic_state_into(q, qd, f, kin);
        self.after_kinematics(robot, gains, q, qd, f, kin)
    }

    /// The law at `(q, qd, f)` once `kin` holds its kinematics: the singularity measure (with
    /// the factor of `J Jᵀ`), then `θ̈`.
    #[inline(always)]
    fn after_kinematics<R: SerialChain<N, M, Pose = P>>(
        &self,
        robot: &R,
        gains: &CartesianGains<M>,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
        kin: &KinematicState<N, M, P>,
    ) -> Result<Vector<N>> {
        let (measure, gram) = robot.singularity_measure_above_with_gram(&kin.j, self.measure_floor());
        self.acceleration_from_kinematics_and_gram(robot, gains, q, qd, f, kin, measure, gram.as_ref())
    }

    /// [`JointLawParams::evaluate`] for a solver stage, whose kinematic state is thrown away:
    /// `K_g` is computed only for CCT, the one method that reads it. The same `θ̈`, bit for bit.
    #[inline(always)]
    pub(crate) fn evaluate_stage<R: SerialChain<N, M, Pose = P>>(
        &self,
        robot: &R,
        gains: &CartesianGains<M>,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
    ) -> Result<Vector<N>>
    where
        P: crate::robot::TaskPose<M>,
    {
        let mut kin = KinematicState::default();
        if self.method == Method::Cct {
            robot.kinematic_state_into(q, qd, f, &mut kin);
        } else {
            robot.kinematic_state_without_kg_into(q, qd, &mut kin);
        }
        // The stage keeps no measure: the law only compares it with its floor (`prepare`
        // reads it only there, and above the floor any value gives the same bits).
        let (measure, gram) = robot.singularity_clearance_with_gram(&kin.j, self.measure_floor());
        self.acceleration_from_kinematics_and_gram(robot, gains, q, qd, f, &kin, measure, gram.as_ref())
    }

    /// The floor of this law's singularity measure ([`SerialChain::singularity_measure_above`]):
    /// the law asks only whether the measure is below its threshold, or, for a redundant arm,
    /// below the band where the pseudo-inverse is damped; above that a bound will do.
    #[inline(always)]
    pub(crate) fn measure_floor(&self) -> f64 {
        if N > M {
            10.0 * self.threshold
        } else {
            self.threshold
        }
    }

    /// `θ̈` [rad/s²] from kinematics `kin` already evaluated at `(q, qd, f)` and the
    /// singularity measure of `kin.j` (the second half of [`JointLawParams::evaluate`]; the
    /// comparison reuses what it computed at the end of the previous step for the first stage
    /// of the next one).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn acceleration_from_kinematics<R: SerialChain<N, M, Pose = P>>(
        &self,
        robot: &R,
        gains: &CartesianGains<M>,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
        kin: &KinematicState<N, M, P>,
        measure: f64,
    ) -> Result<Vector<N>> {
        self.acceleration_from_kinematics_and_gram(robot, gains, q, qd, f, kin, measure, None)
    }

    /// [`JointLawParams::acceleration_from_kinematics`] with the Cholesky factor of `J Jᵀ`,
    /// when known ([`SerialChain::singularity_measure_above_with_gram`]).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn acceleration_from_kinematics_and_gram<R: SerialChain<N, M, Pose = P>>(
        &self,
        robot: &R,
        gains: &CartesianGains<M>,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
        kin: &KinematicState<N, M, P>,
        measure: f64,
        gram: Option<&Matrix<M, M>>,
    ) -> Result<Vector<N>> {
        if f.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "force" });
        }
        let extra = (self.method == Method::Cct).then(|| kin.k_g * (q - self.q0));
        // The orthonormal form straight from its parts, where it applies: the same operations
        // as `prepare_from_kinematics` and `Prepared::finish`, without copying `Y`, `L` and
        // `M_x⁻¹` into a `Prepared` that is thrown away.
        if !(measure.is_nan() || measure <= self.threshold) {
            if let Some(l) = gram {
                let (ns, lambda2) = self.nullspace_and_damping(&kin.j, measure);
                if let Some(null_inv) = null_inverse(ns, lambda2) {
                    if let Some(y) = orthonormal_rows(&kin.j, l) {
                        let (damping_term, method_term) = self.task_terms(robot, gains, q, qd, kin);
                        let ns_term = ns.map(|ns| self.projected_nullspace_torque(ns, &y, q, qd));
                        let mut w = f - damping_term;
                        w -= method_term;
                        let qdd = orthonormal_acceleration(
                            &y,
                            l,
                            gains.mass_inverse(),
                            null_inv,
                            w,
                            ns_term.as_ref(),
                            extra.as_ref(),
                        )?;
                        return finite_acceleration(qdd);
                    }
                }
            }
        }
        let mut prepared = Prepared::default();
        self.prepare_from_kinematics(robot, gains, q, qd, kin, measure, gram, &mut prepared);
        prepared.finish(f, extra.as_ref())
    }

    /// `D_x J θ̇` and the method's own task-space term (SMM and CCT `K_x J (θ − θ₀)`, LDMM
    /// `M_x J̇ θ̇ + K_x e(X, X₀)`), at `(q, qd)` with kinematics `kin`.
    #[inline(always)]
    fn task_terms<R: SerialChain<N, M, Pose = P>>(
        &self,
        robot: &R,
        gains: &CartesianGains<M>,
        q: &Vector<N>,
        qd: &Vector<N>,
        kin: &KinematicState<N, M, P>,
    ) -> (Vector<M>, Vector<M>) {
        let (m, d, k) = (gains.mass(), gains.damping(), gains.stiffness());
        let j = &kin.j;
        let xd = j * qd;
        let damping_term = d * xd;
        let method_term = match self.method {
            Method::Smm | Method::Cct => k * (j * (q - self.q0)),
            Method::Ldmm => m * (kin.j_dot * qd) + k * robot.task_error(&kin.x, &self.x0),
        };
        (damping_term, method_term)
    }

    /// The null-space gains of a redundant arm and the projector's damping `λ²` at `measure`.
    #[inline(always)]
    fn nullspace_and_damping(
        &self,
        j: &Matrix<M, N>,
        measure: f64,
    ) -> (Option<&nullspace::NullSpaceGains<N>>, f64) {
        match (N > M, &self.nullspace) {
            (true, Some(ns)) => {
                let band = 10.0 * self.threshold;
                // λ²_max scales with J Jᵀ; formed only where the band damps (never in the
                // controller, whose law has threshold 0).
                let lambda2 = if nullspace::damps(measure, band) {
                    let jjt_scale = (0..M).map(|r| j.row(r).norm_squared()).sum::<f64>() / M as f64;
                    nullspace::damping_for(measure, band, 1e-3 * jjt_scale)
                } else {
                    0.0
                };
                (Some(ns), lambda2)
            }
            _ => (None, 0.0),
        }
    }

    /// The null-space torque `P (D_n P θ̇ + K_n P (θ − θ₀))` with `P v = v − Yᵀ(Y v)`, which is
    /// `P (d θ̇ + k (θ − θ₀))` for scalar `D_n = d I` and `K_n = k I` (`P² = P`).
    #[inline(always)]
    fn projected_nullspace_torque(
        &self,
        ns: &nullspace::NullSpaceGains<N>,
        y: &Matrix<M, N>,
        q: &Vector<N>,
        qd: &Vector<N>,
    ) -> Vector<N> {
        let project = |v: Vector<N>| v - y.tr_mul(&(y * v));
        let e = q - self.q0;
        match ns.damping_stiffness_scalars() {
            Some((d_n, k_n)) => project(qd * d_n + e * k_n),
            None => project(ns.damping() * project(*qd) + ns.stiffness() * project(e)),
        }
    }

    /// Everything of [`JointLawParams::acceleration_from_kinematics`] that does not depend on
    /// the force, at `(q, qd)` with the kinematic state `kin` (whose `K_g` is not read) and
    /// singularity measure `measure`, into `out`; [`Prepared::finish`] completes it for a
    /// force. The two together compute exactly what one evaluation computes, operation for
    /// operation, so reusing a prepared state for another force changes no bit.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn prepare_from_kinematics<R: SerialChain<N, M, Pose = P>>(
        &self,
        robot: &R,
        gains: &CartesianGains<M>,
        q: &Vector<N>,
        qd: &Vector<N>,
        kin: &KinematicState<N, M, P>,
        measure: f64,
        gram: Option<&Matrix<M, M>>,
        out: &mut Prepared<N, M>,
    ) {
        out.error = None;
        if measure.is_nan() || measure <= self.threshold {
            out.error = Some(Error::Singular {
                measure,
                threshold: self.threshold,
            });
            return;
        }
        let j = &kin.j;
        (out.damping_term, out.method_term) = self.task_terms(robot, gains, q, qd, kin);
        out.nullspace_term = None;
        let (ns, lambda2) = self.nullspace_and_damping(j, measure);
        // The orthonormal form, where it applies: the exact factor of J Jᵀ is known, and a
        // redundant arm's projector is exact and its M_n scalar.
        if let (Some(l_jjt), Some(inv_m)) = (gram, null_inverse(ns, lambda2)) {
            // Written in place where `out` holds this form already (a controller's state from
            // one cycle to the next), instead of moving a new one in.
            if !matches!(out.mass, MassSolve::Orthonormal { .. }) {
                out.mass = MassSolve::Orthonormal {
                    y: Matrix::zeros(),
                    l: Matrix::zeros(),
                    mass_inv: Matrix::zeros(),
                    null_inv: 0.0,
                };
            }
            if let MassSolve::Orthonormal {
                y,
                l,
                mass_inv,
                null_inv,
            } = &mut out.mass
            {
                y.copy_from(j);
                if crate::small::solve_lower(l_jjt, y) {
                    out.nullspace_term = ns.map(|ns| self.projected_nullspace_torque(ns, y, q, qd));
                    l.copy_from(l_jjt);
                    mass_inv.copy_from(gains.mass_inverse());
                    *null_inv = inv_m;
                    return;
                }
            }
        }
        let m = gains.mass();
        out.j = *j;
        let mut m_theta = j.tr_mul(&(m * j));
        if let Some(ns) = ns {
            // The exact projector from the factor of J Jᵀ the measure computed, if it did.
            let p = match gram.filter(|_| lambda2 == 0.0) {
                Some(l) => nullspace::projector_from_factor(j, l),
                None => nullspace::projector(j, lambda2),
            };
            let p = match p {
                Ok(p) => p,
                Err(e) => {
                    out.error = Some(e);
                    return;
                }
            };
            // P is symmetric (nullspace::projector), so Pᵀ M_n P = P M_n P.
            m_theta += ns.projected_mass(&p);
            out.nullspace_term = Some(p * (ns.damping() * (p * qd) + ns.stiffness() * (p * (q - self.q0))));
        }
        out.mass = MassSolve::Assembled(MassFactor::new(m_theta));
    }
}

/// How `M_θ θ̈ = τ` is solved: by the Cholesky factor of `M_θ`, or, where `M_θ` is not
/// positive definite, by its inverse; or, where the factor of `J Jᵀ` is known, in the
/// orthonormal form that never forms `M_θ` ([`MassSolve::Orthonormal`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum MassSolve<const N: usize, const M: usize> {
    /// `M_θ` assembled (`N×N`) and factored.
    Assembled(MassFactor<N>),
    /// `J = L Y` with `L Lᵀ = J Jᵀ` (lower triangular, `M×M`) and `Y = L⁻¹J` (`M×N`, rows
    /// orthonormal), the task mass's inverse `M_x⁻¹`, and `1/m` of a scalar null-space mass
    /// `M_n = m I` (0 for a square arm, which has no null space). Then
    /// `M_θ = Yᵀ (Lᵀ M_x L) Y + m (I − YᵀY)`, so
    /// `M_θ⁻¹ = Yᵀ L⁻¹ M_x⁻¹ L⁻ᵀ Y + (1/m)(I − YᵀY)` exactly, and for `τ = Jᵀw − e − n`
    /// (`n` the null-space torque, which `P = I − YᵀY` leaves unchanged, and `Y n = 0`):
    /// `θ̈ = Yᵀ L⁻¹ M_x⁻¹ (w − L⁻ᵀ Y e) − (n + P e)/m`: no `N×N` matrix is formed or factored.
    Orthonormal {
        y: Matrix<M, N>,
        l: Matrix<M, M>,
        mass_inv: Matrix<M, M>,
        null_inv: f64,
    },
}

/// An assembled joint-space mass `M_θ` (`N×N`), ready to solve `M_θ θ̈ = τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum MassFactor<const N: usize> {
    /// The lower Cholesky factor `L` of `M_θ = L Lᵀ`.
    Cholesky(Matrix<N, N>),
    /// `M_θ⁻¹`.
    Inverse(Matrix<N, N>),
    /// `M_θ` is singular.
    Singular,
    /// The 2×2 `M_θ` itself, solved in closed form.
    TwoByTwo(Matrix<N, N>),
}

impl<const N: usize> MassFactor<N> {
    #[inline(always)]
    fn new(m_theta: Matrix<N, N>) -> Self {
        if N == 2 {
            return MassFactor::TwoByTwo(m_theta);
        }
        match m_theta.cholesky() {
            Some(c) => MassFactor::Cholesky(c.unpack()),
            None => m_theta
                .try_inverse()
                .map_or(MassFactor::Singular, MassFactor::Inverse),
        }
    }

    /// `M_θ⁻¹ τ`, or `None` when `M_θ` is singular.
    #[inline(always)]
    fn solve(&self, tau: &Vector<N>) -> Option<Vector<N>> {
        match self {
            MassFactor::TwoByTwo(m) => solve_mass(m, tau),
            MassFactor::Cholesky(l) => Some(nalgebra::linalg::Cholesky::pack_dirty(*l).solve(tau)),
            MassFactor::Inverse(inv) => Some(inv * tau),
            MassFactor::Singular => None,
        }
    }
}

/// The force-independent part of one joint-law evaluation at a state `(θ, θ̇)`
/// ([`JointLawParams::prepare_from_kinematics`]): `J`, `D_x J θ̇`, the method's own task-space
/// term, the null-space torque and the solver of `M_θ`; or the error the evaluation stops at
/// once the force is known to be finite.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Prepared<const N: usize, const M: usize> {
    j: Matrix<M, N>,
    damping_term: Vector<M>,
    method_term: Vector<M>,
    nullspace_term: Option<Vector<N>>,
    mass: MassSolve<N, M>,
    error: Option<Error>,
}

impl<const N: usize, const M: usize> Default for Prepared<N, M> {
    fn default() -> Self {
        Self {
            j: Matrix::zeros(),
            damping_term: Vector::zeros(),
            method_term: Vector::zeros(),
            nullspace_term: None,
            mass: MassSolve::Assembled(MassFactor::Singular),
            error: None,
        }
    }
}

impl<const N: usize, const M: usize> Prepared<N, M> {
    /// `θ̈` for the task-space force `f` and the extra joint torque `extra` subtracted from
    /// `Jᵀ w` (CCT's `K_g (θ − θ₀)`; zero for the other methods).
    ///
    /// # Errors
    /// As [`JointLawParams::acceleration_from_kinematics`], in its order: a non-finite force
    /// first, then the prepared state's error, a singular `M_θ`, a non-finite result.
    #[inline(always)]
    pub(crate) fn finish(&self, f: &Vector<M>, extra: Option<&Vector<N>>) -> Result<Vector<N>> {
        if f.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "force" });
        }
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        let mut w = f - self.damping_term;
        w -= self.method_term;
        let qdd = match &self.mass {
            MassSolve::Orthonormal {
                y,
                l,
                mass_inv,
                null_inv,
            } => orthonormal_acceleration(y, l, mass_inv, *null_inv, w, self.nullspace_term.as_ref(), extra)?,
            MassSolve::Assembled(mass) => {
                let mut tau = self.j.tr_mul(&w);
                if let Some(e) = extra {
                    tau -= e;
                }
                if let Some(ns) = &self.nullspace_term {
                    tau -= ns;
                }
                mass.solve(&tau).ok_or(Error::SingularMass)?
            }
        };
        finite_acceleration(qdd)
    }
}

/// `1/m` of the orthonormal form ([`MassSolve::Orthonormal`]): 0 without null space, `1/m` for
/// a scalar null-space mass `M_n = m I` and an undamped projector; `None` where the form does
/// not apply.
#[inline(always)]
fn null_inverse<const N: usize>(ns: Option<&nullspace::NullSpaceGains<N>>, lambda2: f64) -> Option<f64> {
    match ns {
        None => Some(0.0),
        Some(ns) => ns.mass_scalar().filter(|_| lambda2 == 0.0).map(|m_n| 1.0 / m_n),
    }
}

/// `Y = L⁻¹ J` for the lower factor `l` of `J Jᵀ`; `None` when `l` has a zero pivot.
#[inline(always)]
fn orthonormal_rows<const N: usize, const M: usize>(
    j: &Matrix<M, N>,
    l: &Matrix<M, M>,
) -> Option<Matrix<M, N>> {
    let mut y = *j;
    crate::small::solve_lower(l, &mut y).then_some(y)
}

/// `θ̈ = Yᵀ L⁻¹ M_x⁻¹ (w − L⁻ᵀ Y e) − (n + P e)/m` (see [`MassSolve::Orthonormal`]) for the
/// task-space force balance `w`, the null-space torque `n` and the extra torque `e`.
#[inline(always)]
fn orthonormal_acceleration<const N: usize, const M: usize>(
    y: &Matrix<M, N>,
    l: &Matrix<M, M>,
    mass_inv: &Matrix<M, M>,
    null_inv: f64,
    mut w: Vector<M>,
    nullspace_term: Option<&Vector<N>>,
    extra: Option<&Vector<N>>,
) -> Result<Vector<N>> {
    let mut r = nullspace_term.copied().unwrap_or_else(Vector::zeros);
    if let Some(e) = extra {
        let mut z = y * e;
        r += e - y.tr_mul(&z);
        if !crate::small::solve_lower_transposed(l, &mut z) {
            return Err(Error::SingularMass);
        }
        w -= z;
    }
    let mut a = mass_inv * w;
    if !crate::small::solve_lower(l, &mut a) {
        return Err(Error::SingularMass);
    }
    let mut qdd = y.tr_mul(&a);
    if N > M {
        qdd -= r * null_inv;
    }
    Ok(qdd)
}

/// `qdd`, or the error for a non-finite acceleration.
#[inline(always)]
fn finite_acceleration<const N: usize>(qdd: Vector<N>) -> Result<Vector<N>> {
    if qdd.iter().all(|v| v.is_finite()) {
        Ok(qdd)
    } else {
        Err(Error::NonFinite { what: "acceleration" })
    }
}

pub(crate) struct JointSystem<'a, R: SerialChain<N, M>, F, const N: usize, const M: usize> {
    pub(crate) robot: &'a R,
    pub(crate) gains: &'a CartesianGains<M>,
    pub(crate) params: &'a JointLawParams<N, M, R::Pose>,
    pub(crate) force: &'a F,
}

impl<R: SerialChain<N, M>, F: ForceInput<M>, const N: usize, const M: usize> OdeSystem
    for JointSystem<'_, R, F, N, M>
{
    type State = PhaseState<N>;
    #[inline]
    fn derivative(&self, t: f64, y: &PhaseState<N>) -> Result<PhaseState<N>> {
        let f = self.force.force(t);
        let qdd = self
            .params
            .evaluate_stage(self.robot, self.gains, &y.pos, &y.vel, &f)?;
        Ok(PhaseState::new(y.vel, qdd))
    }
}

impl<R: SerialChain<N, M>, const N: usize, const M: usize> JointLaw<R, N, M> {
    /// A law for `method` on `robot` with equilibrium `q0` \[rad\] and the default singularity
    /// threshold. `robot` may be a borrow (`&arm`) or a shared owner (`Arc`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a redundant or under-actuated task (`N ≠ M`) or a
    /// non-finite `q0`; [`Error::Singular`] when `q0` is itself (near) singular.
    pub fn new(method: Method, robot: R, gains: CartesianGains<M>, q0: Vector<N>) -> Result<Self> {
        Self::with_threshold(method, robot, gains, q0, DEFAULT_SINGULARITY_THRESHOLD)
    }

    /// As [`JointLaw::new`] with an explicit singularity threshold (dimensionless, `≥ 0`).
    ///
    /// # Errors
    /// As [`JointLaw::new`], and [`Error::InvalidParameter`] naming `singularity_threshold`.
    pub fn with_threshold(
        method: Method,
        robot: R,
        gains: CartesianGains<M>,
        q0: Vector<N>,
        threshold: f64,
    ) -> Result<Self> {
        let params = JointLawParams::new(method, &robot, q0, threshold, None)?;
        Ok(Self { robot, gains, params })
    }

    /// The law of a redundant arm (`N > M`) with the null-space impedance `ns` (spec §9):
    /// `M_θ = JᵀM_xJ + Pᵀ M_n P` and the extra torque `−Pᵀ(D_n P θ̇ + K_n P (θ − θ₀))`, with
    /// `P = I − J⁺J`. LDMM's task motion stays exactly CIC; the gains shape the self-motion.
    /// For `N = M` the null space is empty and `ns` is ignored.
    ///
    /// # Errors
    /// As [`JointLaw::new`], except that a redundant arm is accepted.
    pub fn redundant(
        method: Method,
        robot: R,
        gains: CartesianGains<M>,
        ns: nullspace::NullSpaceGains<N>,
        q0: Vector<N>,
    ) -> Result<Self> {
        let params = JointLawParams::new(method, &robot, q0, DEFAULT_SINGULARITY_THRESHOLD, Some(ns))?;
        Ok(Self { robot, gains, params })
    }

    /// A law from parts already validated (the comparison's view of one of its models).
    pub(crate) fn from_parts(
        robot: R,
        gains: CartesianGains<M>,
        params: JointLawParams<N, M, R::Pose>,
    ) -> Self {
        Self { robot, gains, params }
    }

    /// The mapping method.
    #[must_use]
    pub fn method(&self) -> Method {
        self.params.method
    }
    /// The robot.
    #[must_use]
    pub fn robot(&self) -> &R {
        &self.robot
    }
    /// The Cartesian gains.
    #[must_use]
    pub fn gains(&self) -> &CartesianGains<M> {
        &self.gains
    }
    /// Replaces the gains; method, robot, equilibrium and threshold stay. The gains are
    /// already validated, so this cannot fail and allocates nothing (for gain changes inside a
    /// control loop).
    pub fn set_gains(&mut self, gains: CartesianGains<M>) {
        self.gains = gains;
    }
    /// Equilibrium joint positions `θ₀` \[rad\].
    #[must_use]
    pub fn equilibrium(&self) -> &Vector<N> {
        &self.params.q0
    }
    /// Equilibrium task pose `X₀ = X(θ₀)` (base frame \[m\], rotation for 6-D tasks).
    #[must_use]
    pub fn equilibrium_task(&self) -> &R::Pose {
        &self.params.x0
    }
    /// Singularity threshold (dimensionless).
    #[must_use]
    pub fn singularity_threshold(&self) -> f64 {
        self.params.threshold
    }

    /// Evaluates the kinematics at `(q, qd, f)` into `kin` and returns `θ̈` [rad/s²].
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite force; [`Error::Singular`] when the singularity
    /// measure is at or below the threshold; [`Error::SingularMass`] when `Jᵀ M_x J` cannot be
    /// inverted.
    #[inline(always)]
    pub fn evaluate(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
        kin: &mut KinematicState<N, M, R::Pose>,
    ) -> Result<Vector<N>> {
        self.params.evaluate(&self.robot, &self.gains, q, qd, f, kin)
    }

    /// `θ̈` [rad/s²] at `(q, qd)` under force `f` \[N\].
    ///
    /// # Errors
    /// As [`JointLaw::evaluate`].
    #[inline]
    pub fn acceleration(&self, q: &Vector<N>, qd: &Vector<N>, f: &Vector<M>) -> Result<Vector<N>> {
        let mut kin = KinematicState::default();
        self.evaluate(q, qd, f, &mut kin)
    }

    /// This method's joint impedance `(M_θ, D_θ, K_θ or K'_θ)` at `(q, qd, f)`, with the
    /// kinematics written into `kin`.
    pub fn impedance(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<M>,
        kin: &mut KinematicState<N, M, R::Pose>,
    ) -> JointImpedance<N, M> {
        self.robot.kinematic_state_into(q, qd, f, kin);
        map_to_joint(self.params.method, kin, self.gains.impedance())
    }

    /// Binds the law to a force input, giving an ODE in `(θ, θ̇)`.
    #[must_use]
    pub fn driven_by<'a, F: ForceInput<M>>(&'a self, force: &'a F) -> Driven<'a, Self, F> {
        Driven { law: self, force }
    }
}

/// A law bound to a force input: an [`OdeSystem`].
#[derive(Debug, Clone, Copy)]
pub struct Driven<'a, L, F> {
    /// The law.
    pub law: &'a L,
    /// The force input.
    pub force: &'a F,
}

impl<const M: usize, F: ForceInput<M>> OdeSystem for Driven<'_, CicLaw<M>, F> {
    type State = PhaseState<M>;
    #[inline(always)]
    fn derivative(&self, t: f64, y: &PhaseState<M>) -> Result<PhaseState<M>> {
        CicSystem {
            gains: &self.law.gains,
            force: self.force,
        }
        .derivative(t, y)
    }
}

impl<R: SerialChain<N, M>, const N: usize, const M: usize, F: ForceInput<M>> OdeSystem
    for Driven<'_, JointLaw<R, N, M>, F>
{
    type State = PhaseState<N>;
    #[inline]
    fn derivative(&self, t: f64, y: &PhaseState<N>) -> Result<PhaseState<N>> {
        let f = self.force.force(t);
        Ok(PhaseState::new(y.vel, self.law.acceleration(&y.pos, &y.vel, &f)?))
    }
}

/// `M_θ⁻¹ τ`, or `None` when `M_θ` is not invertible. The 2×2 case (the planar arm) is
/// Cramer's rule with one division, which the integration loop notices; larger ones a Cholesky
/// solve, with LU as the fallback.
#[inline(always)]
fn solve_mass<const N: usize>(m_theta: &Matrix<N, N>, tau: &Vector<N>) -> Option<Vector<N>> {
    if N == 2 {
        let (a, b, c, d) = (m_theta[(0, 0)], m_theta[(0, 1)], m_theta[(1, 0)], m_theta[(1, 1)]);
        let det = a * d - b * c;
        if det == 0.0 {
            return None;
        }
        let r = 1.0 / det;
        let mut x = Vector::<N>::zeros();
        x[0] = (d * tau[0] - b * tau[1]) * r;
        x[1] = (a * tau[1] - c * tau[0]) * r;
        Some(x)
    } else {
        // M_θ is symmetric positive definite wherever the law is well posed: a Cholesky solve
        // costs a fraction of an inverse. LU remains the fallback for what Cholesky refuses.
        match m_theta.cholesky() {
            Some(c) => Some(c.solve(tau)),
            None => m_theta.try_inverse().map(|inv| inv * tau),
        }
    }
}
