//! General serial chains of revolute and prismatic joints with exact `X`, `J`, `J̇`, the
//! manipulator Hessian and `K_g`, in Pinocchio's LOCAL_WORLD_ALIGNED convention (spec §7–§8).
//!
//! A [`ChainSpec`] is the run-time description (joint count chosen at run time, names,
//! limits); [`Chain<N>`] is the same chain compiled for `N` joints, immutable and allocation-
//! free in every kinematic call; [`AnyChain`] holds one of `Chain<1>` … `Chain<7>` for code
//! that learns the joint count at run time (the CLI, bindings).
//!
//! # Conventions
//! - The pose is `(p, R)`: the tip origin in base coordinates [m] and `base_R_tip`.
//! - `J` is `6×N`: rows 0–2 the linear velocity of the tip origin, rows 3–5 the angular
//!   velocity, both in base axes: `[ṗ; ω] = J θ̇`. For a revolute joint with unit axis `zᵢ`
//!   through `oᵢ` (base frame) the column is `[zᵢ × (p − oᵢ); zᵢ]`; for a prismatic joint
//!   `[zᵢ; 0]`.
//! - `J̇` is the classical `dJ/dt = Σₖ (∂J/∂θₖ) θ̇ₖ`, so `[p̈; ω̇] = J θ̈ + J̇ θ̇`.
//! - `K_g = ∂(Jᵀ w)/∂θ` for a wrench `w = [f; m]` at the tip origin, fixed in base axes;
//!   `K_g[(i, k)] = ∂(Jᵀw)ᵢ/∂θₖ` (row = torque component, column = joint). Symmetric in its
//!   force part only.
//! - A position task (`M = 3`) is the top three rows; a pose task (`M = 6`) all six, with the
//!   deviation `[p − p₀; log(R R₀ᵀ)^∨]`.
//!
//! # The exact derivatives
//! With `Jᵢ` the column of joint `i`, `J_{k,v}` the linear part of column `k`:
//! - `k < i`, `k` revolute: `∂Jᵢ/∂θₖ = zₖ × Jᵢ` (both halves: joint `k` rotates everything
//!   downstream rigidly);
//! - `k < i`, `k` prismatic: `0` (it translates everything downstream rigidly);
//! - `k ≥ i`, `i` revolute: `∂Jᵢ/∂θₖ = [zᵢ × J_{k,v}; 0]` (only the tip moves relative to
//!   joint `i`);
//! - `k ≥ i`, `i` prismatic: `0`.
//!
//! Hence, with `Ωᵢ = Σ_{k<i, revolute} θ̇ₖ zₖ` and `Vᵢ = Σ_{k≥i} θ̇ₖ J_{k,v}`,
//! `J̇ᵢ = Ωᵢ × Jᵢ + [zᵢ × Vᵢ; 0]` (the second term for revolute `i` only), and
//! `K_g[(i, k)] = zₖ · (J_{i,v} × f + J_{i,ω} × m)` for `k < i` revolute,
//! `K_g[(i, k)] = zᵢ · (J_{k,v} × f)` for `k ≥ i` with `i` revolute, else 0. Everything is
//! `O(N²)` dot products after one forward pass; no finite differences.

use super::inertia::BodyInertia;
use super::pose::Pose;
use super::{so3, KinematicState, SerialChain};
use crate::{Error, Matrix, Result, Vector};
use std::sync::Arc;

/// The largest number of moving joints a chain may have (the monomorphs of [`AnyChain`]).
pub const MAX_JOINTS: usize = 7;

/// A pose is singular, for normalising the singularity measure there, when
/// `σ_min ≤ SINGULAR_RATIO · σ_max` of the scaled Jacobian (6-row `diag(I/L, I) J` or 3-row
/// `J_v / L`), both taken by a singular value decomposition (accurate to about `1e-16 σ_max`).
/// The measure itself comes from the Gram matrix `J Jᵀ`, accurate to about `1e-8 σ_max`; at a
/// reference above this ratio its normalising value is therefore good to 1 % or better, while
/// at a singular pose `σ_min` is round-off (1e-9 to 1e-8 on the stretched Panda), which no
/// absolute threshold tells from a small but true value.
pub const SINGULAR_RATIO: f64 = 1e-6;

/// How a moving joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum JointKind {
    /// Rotation about the axis by `θ` \[rad\] (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis by `θ` \[m\] (URDF `prismatic`).
    Prismatic,
}

/// Limits of one joint as the description states them; kept for controllers and plants.
/// Units: \[rad\] or \[m\] for positions, [rad/s] or [m/s], [N·m] or \[N\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (−∞ for a continuous joint).
    pub lower: f64,
    /// Upper position limit (+∞ for a continuous joint).
    pub upper: f64,
    /// Velocity limit (+∞ when not given).
    pub velocity: f64,
    /// Effort limit (+∞ when not given).
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: JointLimits = JointLimits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
    };
}

/// One moving joint of a [`ChainSpec`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// The joint's name (from the description).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Placement of the joint frame in the frame of the previous moving joint's child link
    /// (for the first joint: in the base frame), with every fixed joint and locked joint in
    /// between folded in.
    pub placement: Pose,
    /// Unit axis in the joint frame.
    pub axis: Vector<3>,
    /// The joint's limits.
    pub limits: JointLimits,
}

/// A serial chain with its joint count known at run time: what a URDF (or a hand-written
/// description) turns into before it is compiled to a [`Chain<N>`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSpec {
    /// Name of the base link (the frame `p`, `R`, `J` are expressed in).
    pub base: String,
    /// Name of the tip link (the frame whose origin and orientation are the pose).
    pub tip: String,
    /// The moving joints from base to tip.
    pub joints: Vec<JointSpec>,
    /// Placement of the tip frame in the last moving joint's child frame (fixed and locked
    /// joints folded in); for a chain without joints, in the base frame.
    pub tip_placement: Pose,
    /// Joints held at fixed values, with those values (folded into the placements).
    pub locked: Vec<(String, f64)>,
    /// The inertia of each moving body: every link rigidly attached to joint `i`'s child frame
    /// (through fixed or locked joints, on the chain or off it), combined and expressed in
    /// that frame. Empty for a description without inertials (then all zero).
    pub bodies: Vec<BodyInertia>,
    /// Moving joints off the chain that are not locked and carry links (e.g. unlocked gripper
    /// fingers): the kinematics do not need them, the dynamics leave their links out.
    pub unmodelled: Vec<String>,
}

impl ChainSpec {
    /// Checks every number and axis: finite placements, unit axes, ordered limits, and at most
    /// [`MAX_JOINTS`] joints.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `joints` (with the joint's name in the reason).
    pub fn validate(&self) -> Result<()> {
        let bad = |reason: String| {
            Err(Error::InvalidParameter {
                field: "joints".into(),
                reason,
            })
        };
        if self.joints.len() > MAX_JOINTS {
            return bad(format!(
                "the chain from `{}` to `{}` has {} moving joints; at most {MAX_JOINTS} are supported (lock the others)",
                self.base,
                self.tip,
                self.joints.len()
            ));
        }
        for j in &self.joints {
            if !pose_is_finite(&j.placement) {
                return bad(format!("joint `{}`: its origin is not finite", j.name));
            }
            let n = j.axis.norm();
            if !(j.axis.iter().all(|v| v.is_finite()) && (n - 1.0).abs() < 1e-9) {
                return bad(format!(
                    "joint `{}`: its axis {:?} is not a unit vector",
                    j.name,
                    j.axis.as_slice()
                ));
            }
            let l = &j.limits;
            if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
                return bad(format!(
                    "joint `{}`: its position limits [{}, {}] are not ordered",
                    j.name, l.lower, l.upper
                ));
            }
            if l.velocity.is_nan() || l.velocity < 0.0 || l.effort.is_nan() || l.effort < 0.0 {
                return bad(format!(
                    "joint `{}`: its velocity or effort limit is negative or NaN",
                    j.name
                ));
            }
        }
        if !pose_is_finite(&self.tip_placement) {
            return bad(format!("the placement of the tip `{}` is not finite", self.tip));
        }
        Ok(())
    }

    /// The number of moving joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The chain's length scale `L` \[m\]: the sum of the distances between consecutive joint
    /// origins and from the last joint to the tip, i.e. the reach of the chain stretched out
    /// (prismatic travel excluded); 1 m for a chain with no length at all (a lone wrist). Used
    /// to make the singularity measure unit-invariant.
    #[must_use]
    pub fn length_scale(&self) -> f64 {
        let links: f64 = self
            .joints
            .iter()
            .skip(1)
            .map(|j| j.placement.position.norm())
            .sum();
        let l = links + self.tip_placement.position.norm();
        if l > 0.0 && l.is_finite() {
            l
        } else {
            1.0
        }
    }
}

fn pose_is_finite(p: &Pose) -> bool {
    p.position.iter().chain(p.rotation.iter()).all(|v| v.is_finite())
}

/// Names and descriptive data of a chain, shared between clones without allocating.
#[derive(Debug, PartialEq)]
struct ChainInfo {
    base: String,
    tip: String,
    names: Vec<String>,
    locked: Vec<(String, f64)>,
    unmodelled: Vec<String>,
}

/// A serial chain of `N` moving joints, compiled for the hot path: every kinematic call is
/// allocation-free, lock-free and panic-free. Immutable once built; clones share the names
/// (an `Arc`), so cloning allocates nothing either.
///
/// It implements [`SerialChain<N, 6>`] (pose task, [`Pose`]) and [`SerialChain<N, 3>`]
/// (position task, `Vector<3>`); the inherent methods give the full 6-row quantities
/// without naming the task.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain<const N: usize> {
    kinds: [JointKind; N],
    placements: [Pose; N],
    axes: [Vector<3>; N],
    /// `Some((k, ±1))` when the axis is `±e_k` in its joint frame (most URDF axes): the joint's
    /// rotation then turns two columns of the frame instead of a full exponential.
    aligned: [Option<(usize, f64)>; N],
    /// `true` when the placement's rotation is the identity (a pure offset).
    offset_only: [bool; N],
    tip: Pose,
    limits: [JointLimits; N],
    inertias: [BodyInertia; N],
    length_scale: f64,
    /// `σ_min` of the scaled 6×N and 3×N Jacobians at the reference pose (1 for a task the
    /// reference is singular for).
    sigma_ref: [f64; 2],
    /// Whether `sigma_ref` is the value at the reference (6-row, 3-row task).
    normalised: [bool; 2],
    reference: Vector<N>,
    /// The first joint's origin (fixed in the base) and an upper bound on the distance of the
    /// tip from it over every configuration [m]; `None` when a prismatic joint has no finite
    /// travel. See [`Chain::reach`].
    reach: Option<(Vector<3>, f64)>,
    info: Arc<ChainInfo>,
}

/// Per-joint quantities of one forward pass, in base axes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frames<const N: usize> {
    /// Axis `zᵢ`.
    pub(crate) z: [Vector<3>; N],
    /// Joint origin `oᵢ` [m].
    pub(crate) o: [Vector<3>; N],
}

impl<const N: usize> Chain<N> {
    /// Compiles `spec` for `N` joints. The singularity measure is normalised at the default
    /// reference pose, the first of these that is not singular for either task (see
    /// [`SINGULAR_RATIO`]):
    /// 1. `θ = 0`;
    /// 2. the middle of the joint limits, `θᵢ = (lowerᵢ + upperᵢ) / 2` (0 for a joint without
    ///    finite limits);
    /// 3. the middle plus 0.5 rad on every revolute joint, clamped to its limits
    ///    (prismatic joints stay in the middle).
    ///
    /// `θ = 0` is the stretched, singular arm of the Panda, the xArm 7 and the UR5; the Panda's
    /// and the xArm's reference is the middle of their limits, the UR5's (limits ±2π) the third pose. When none of the three
    /// is regular for both tasks, the first regular for one of them is taken and the other
    /// task's measure is `σ_min` itself, not normalised ([`Chain::singularity_normalised`]);
    /// with none regular at all, `θ = 0` and neither is normalised. Use
    /// [`Chain::with_reference`] to normalise the measure at the equilibrium.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `joints` when the spec has another number of joints
    /// or fails [`ChainSpec::validate`].
    pub fn new(spec: &ChainSpec) -> Result<Self> {
        spec.validate()?;
        if spec.dof() != N {
            return Err(Error::InvalidParameter {
                field: "joints".into(),
                reason: format!("the chain has {} moving joints, not {N}", spec.dof()),
            });
        }
        let mut kinds = [JointKind::Revolute; N];
        let mut placements = [Pose::identity(); N];
        let mut axes = [Vector::<3>::zeros(); N];
        let mut limits = [JointLimits::NONE; N];
        let mut aligned = [None; N];
        let mut inertias = [BodyInertia::ZERO; N];
        for (i, b) in spec.bodies.iter().enumerate().take(N) {
            inertias[i] = *b;
        }
        let mut offset_only = [false; N];
        for (i, j) in spec.joints.iter().enumerate() {
            kinds[i] = j.kind;
            placements[i] = j.placement;
            axes[i] = j.axis;
            limits[i] = j.limits;
            aligned[i] = (0..3).find_map(|k| {
                let others_zero = (0..3).all(|r| r == k || j.axis[r] == 0.0);
                (others_zero && j.axis[k].abs() == 1.0).then_some((k, j.axis[k]))
            });
            offset_only[i] = j.placement.rotation == Matrix::<3, 3>::identity();
        }
        let length_scale = spec.length_scale();
        let mut chain = Self {
            kinds,
            placements,
            axes,
            aligned,
            offset_only,
            tip: spec.tip_placement,
            limits,
            inertias,
            length_scale,
            sigma_ref: [1.0, 1.0],
            normalised: [false, false],
            reference: Vector::zeros(),
            reach: None,
            info: Arc::new(ChainInfo {
                base: spec.base.clone(),
                tip: spec.tip.clone(),
                names: spec.joints.iter().map(|j| j.name.clone()).collect(),
                locked: spec.locked.clone(),
                unmodelled: spec.unmodelled.clone(),
            }),
        };
        chain.reach = chain.reach_bound();
        let candidates = chain.reference_candidates();
        let regular: Vec<[bool; 2]> = candidates.iter().map(|q| chain.regular_at(q)).collect();
        let pick = (0..candidates.len())
            .find(|&k| regular[k] == [true, true])
            .or_else(|| (0..candidates.len()).find(|&k| regular[k].contains(&true)));
        if let Some(k) = pick {
            let s = chain.raw_sigmas(&candidates[k]);
            for t in 0..2 {
                if regular[k][t] {
                    chain.sigma_ref[t] = s[t];
                    chain.normalised[t] = true;
                }
            }
            chain.reference = candidates[k];
        }
        Ok(chain)
    }

    /// The default reference's candidates, in order (see [`Chain::new`]).
    fn reference_candidates(&self) -> [Vector<N>; 3] {
        let mut mid = Vector::<N>::zeros();
        let mut bent = Vector::<N>::zeros();
        for i in 0..N {
            let l = self.limits[i];
            let m = if l.lower.is_finite() && l.upper.is_finite() {
                0.5 * (l.lower + l.upper)
            } else {
                0.0
            };
            mid[i] = m;
            bent[i] = match self.kinds[i] {
                JointKind::Revolute => (m + 0.5).clamp(l.lower, l.upper),
                JointKind::Prismatic => m,
            };
        }
        [Vector::zeros(), mid, bent]
    }

    /// Whether `q` is regular for the pose (6-row) and the position (3-row) task: `σ_min` of the
    /// scaled Jacobian above [`SINGULAR_RATIO`] `σ_max`, both by a singular value decomposition.
    fn regular_at(&self, q: &Vector<N>) -> [bool; 2] {
        let r = self.singular_ratios(q);
        [r[0] > SINGULAR_RATIO, r[1] > SINGULAR_RATIO]
    }

    /// `σ_min / σ_max` of the scaled 6-row and 3-row Jacobians at `q`, by a singular value
    /// decomposition (0 when it does not converge or the Jacobian is not finite). Allocates:
    /// for building and checking references, not for the hot path.
    fn singular_ratios(&self, q: &Vector<N>) -> [f64; 2] {
        let j = self.scaled(&self.jacobian6(q));
        let ratio = |rows: usize| {
            let m = nalgebra::DMatrix::from_fn(rows, N, |r, c| j[(r, c)]);
            if m.iter().any(|v| !v.is_finite()) {
                return 0.0;
            }
            match nalgebra::linalg::SVD::try_new(m, false, false, f64::EPSILON, 1000) {
                Some(svd) => {
                    let s = &svd.singular_values;
                    let (lo, hi) = (s.min(), s.max());
                    if hi > 0.0 && lo.is_finite() {
                        lo / hi
                    } else {
                        0.0
                    }
                }
                None => 0.0,
            }
        };
        [ratio(6), ratio(3)]
    }

    /// The first joint's origin `o₁` (base frame, fixed whatever the configuration) and the
    /// radius `R` \[m\] of a ball about it that holds the tip in every configuration:
    /// `R = Σᵢ |oᵢ₊₁ − oᵢ| + |p − o_N|` at `θ = 0`, each segment's length being constant for a
    /// revolute joint (it turns about an axis through `oᵢ`) and growing by at most the joint's
    /// largest travel `max(|lower|, |upper|)` for a prismatic one. `None` when a prismatic
    /// joint has an infinite limit. A tip position farther than `R` from `o₁` is reached by no
    /// configuration; inside the ball nothing is claimed.
    #[must_use]
    pub fn reach(&self) -> Option<(Vector<3>, f64)> {
        self.reach
    }

    fn reach_bound(&self) -> Option<(Vector<3>, f64)> {
        if N == 0 {
            return None;
        }
        let q = Vector::<N>::zeros();
        let (fr, tip) = self.frames(&q);
        let mut r = 0.0;
        for i in 0..N {
            let next = if i + 1 < N { fr.o[i + 1] } else { tip.position };
            r += (next - fr.o[i]).norm();
            if self.kinds[i] == JointKind::Prismatic {
                let l = self.limits[i];
                let travel = l.lower.abs().max(l.upper.abs());
                if !travel.is_finite() {
                    return None;
                }
                r += travel;
            }
        }
        r.is_finite().then_some((fr.o[0], r))
    }

    /// Whether the tip position `p` \[m\] can be reached: `Some(false)` when it lies outside the
    /// ball of [`Chain::reach`] (with a relative tolerance of 1e-12), `None` otherwise.
    #[must_use]
    pub fn position_reachable(&self, p: &Vector<3>) -> Option<bool> {
        let (o, r) = self.reach?;
        ((p - o).norm() > r * (1.0 + 1e-12)).then_some(false)
    }

    /// The same chain with its singularity measure normalised at `q0` (so it is 1 there),
    /// for both tasks.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `equilibrium` for a non-finite `q0`;
    /// [`Error::Singular`] when the chain is singular at `q0` for either task: `σ_min` of the
    /// scaled Jacobian at most [`SINGULAR_RATIO`] `σ_max` (the error's `measure` is that ratio,
    /// its `threshold` [`SINGULAR_RATIO`]).
    pub fn with_reference(mut self, q0: &Vector<N>) -> Result<Self> {
        if q0.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "equilibrium".into(),
                reason: "joint positions must be finite".into(),
            });
        }
        let ratios = self.singular_ratios(q0);
        let worst = ratios[0].min(ratios[1]);
        if worst.is_nan() || worst <= SINGULAR_RATIO {
            return Err(Error::Singular {
                measure: worst,
                threshold: SINGULAR_RATIO,
            });
        }
        self.sigma_ref = self.raw_sigmas(q0);
        self.normalised = [true, true];
        self.reference = *q0;
        Ok(self)
    }

    /// The pose at which the singularity measure is 1: the default of [`Chain::new`] unless
    /// set by [`Chain::with_reference`].
    #[must_use]
    pub fn reference(&self) -> &Vector<N> {
        &self.reference
    }

    /// Whether the singularity measure is normalised at [`Chain::reference`] for the pose
    /// (6-row) and the position (3-row) task; `false` when the chain has no regular pose for
    /// that task among [`Chain::new`]'s candidates, and the measure is `σ_min` itself.
    #[must_use]
    pub fn singularity_normalised(&self) -> [bool; 2] {
        self.normalised
    }
    /// The base link's name.
    #[must_use]
    pub fn base_name(&self) -> &str {
        &self.info.base
    }
    /// The tip link's name.
    #[must_use]
    pub fn tip_name(&self) -> &str {
        &self.info.tip
    }
    /// The moving joints' names, base to tip.
    #[must_use]
    pub fn joint_names(&self) -> &[String] {
        &self.info.names
    }
    /// The locked joints and their values.
    #[must_use]
    pub fn locked_joints(&self) -> &[(String, f64)] {
        &self.info.locked
    }
    /// Each joint's kind.
    #[must_use]
    pub fn joint_kinds(&self) -> &[JointKind; N] {
        &self.kinds
    }
    /// Each joint's limits.
    #[must_use]
    pub fn joint_limits(&self) -> &[JointLimits; N] {
        &self.limits
    }
    /// Each moving body's inertia, in its joint's child frame (see [`ChainSpec::bodies`]).
    #[must_use]
    pub fn inertias(&self) -> &[BodyInertia; N] {
        &self.inertias
    }
    /// Moving joints off the chain that carry links and are not locked: their links are not
    /// in [`Chain::inertias`], so the dynamics leave them out (see [`ChainSpec::unmodelled`]).
    #[must_use]
    pub fn unmodelled_joints(&self) -> &[String] {
        &self.info.unmodelled
    }
    /// The length scale `L` \[m\] of the singularity measure ([`ChainSpec::length_scale`]).
    #[must_use]
    pub fn length_scale(&self) -> f64 {
        self.length_scale
    }

    /// One forward pass: the joint axes and origins in base axes and the tip pose.
    #[inline(always)]
    fn frames(&self, q: &Vector<N>) -> (Frames<N>, Pose) {
        self.frames_with(q, |_, _| {})
    }

    /// The forward pass with every body's child frame (after its joint's motion) in base
    /// axes: the axes and joint origins, the rotations and the frame origins.
    pub(crate) fn frames_full(&self, q: &Vector<N>) -> (Frames<N>, [Matrix<3, 3>; N], [Vector<3>; N]) {
        let mut rots = [Matrix::<3, 3>::identity(); N];
        let mut origins = [Vector::<3>::zeros(); N];
        let (fr, _) = self.frames_with(q, |i, t| {
            rots[i] = t.rotation;
            origins[i] = t.position;
        });
        (fr, rots, origins)
    }

    /// The forward pass, calling `child(i, frame)` with each body's child frame.
    #[inline(always)]
    fn frames_with(&self, q: &Vector<N>, mut child: impl FnMut(usize, &Pose)) -> (Frames<N>, Pose) {
        let mut fr = Frames {
            z: [Vector::<3>::zeros(); N],
            o: [Vector::<3>::zeros(); N],
        };
        let mut t = Pose::identity();
        for i in 0..N {
            let pl = &self.placements[i];
            if self.offset_only[i] {
                t.position += t.rotation * pl.position;
            } else {
                t = t.compose(pl);
            }
            let z = match self.aligned[i] {
                Some((k, sign)) => t.rotation.column(k) * sign,
                None => t.rotation * self.axes[i],
            };
            fr.z[i] = z;
            fr.o[i] = t.position;
            match (self.kinds[i], self.aligned[i]) {
                (JointKind::Revolute, Some((k, sign))) => {
                    // R ← R Rₖ(±θ): only the two columns orthogonal to e_k turn.
                    let (sn, cs) = (sign * q[i]).sin_cos();
                    let (a, b) = match k {
                        0 => (1, 2),
                        1 => (2, 0),
                        _ => (0, 1),
                    };
                    let ca = t.rotation.column(a).into_owned();
                    let cb = t.rotation.column(b).into_owned();
                    t.rotation.set_column(a, &(ca * cs + cb * sn));
                    t.rotation.set_column(b, &(cb * cs - ca * sn));
                }
                (JointKind::Revolute, None) => {
                    t.rotation = so3::exp(&(z * q[i])) * t.rotation;
                }
                (JointKind::Prismatic, _) => t.position += z * q[i],
            }
            child(i, &t);
        }
        (fr, t.compose(&self.tip))
    }

    /// The joint origins `oᵢ` \[m\] and unit joint axes `zᵢ` of the moving joints at `q`, base
    /// frame, base to tip (the point and direction each joint turns about or slides along).
    /// Used to draw the arm and to check the geometry of a task.
    #[must_use]
    pub fn joint_frames(&self, q: &Vector<N>) -> ([Vector<3>; N], [Vector<3>; N]) {
        let (fr, _) = self.frames(q);
        (fr.o, fr.z)
    }

    /// The tip pose `(p, base_R_tip)` at `q`.
    #[must_use]
    pub fn pose(&self, q: &Vector<N>) -> Pose {
        self.frames(q).1
    }

    /// The 6×N geometric Jacobian from a forward pass.
    #[inline(always)]
    fn jacobian_from(&self, fr: &Frames<N>, p: &Vector<3>, j: &mut Matrix<6, N>) {
        for i in 0..N {
            let z = fr.z[i];
            let (lin, ang) = match self.kinds[i] {
                JointKind::Revolute => (z.cross(&(p - fr.o[i])), z),
                JointKind::Prismatic => (z, Vector::<3>::zeros()),
            };
            for r in 0..3 {
                j[(r, i)] = lin[r];
                j[(r + 3, i)] = ang[r];
            }
        }
    }

    /// The 6×N geometric Jacobian at `q` (LOCAL_WORLD_ALIGNED: `[ṗ; ω] = J θ̇`).
    #[must_use]
    pub fn jacobian6(&self, q: &Vector<N>) -> Matrix<6, N> {
        let (fr, x) = self.frames(q);
        let mut j = Matrix::<6, N>::zeros();
        self.jacobian_from(&fr, &x.position, &mut j);
        j
    }

    /// Fills `out` with the full pose-task state at `(q, qd, w)`: pose, 6×N `J`, classical
    /// `J̇` and `K_g` for the wrench `w = [f; m]` (\[N\], [N·m], base axes, at the tip origin).
    /// Allocation-free; `O(N²)`.
    #[inline]
    pub fn kinematics_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        w: &Vector<6>,
        out: &mut KinematicState<N, 6, Pose>,
    ) {
        self.kinematics_with(q, qd, Some(w), out);
    }

    /// [`Chain::kinematics_into`]; `K_g` only when the wrench `w` is given (else `out.k_g` is
    /// left as it was).
    #[inline(always)]
    fn kinematics_with(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        w: Option<&Vector<6>>,
        out: &mut KinematicState<N, 6, Pose>,
    ) {
        let (fr, x) = self.frames(q);
        out.x = x;
        self.jacobian_from(&fr, &x.position, &mut out.j);
        let j = &out.j;
        let col = |i: usize| -> (Vector<3>, Vector<3>) {
            (
                Vector::<3>::new(j[(0, i)], j[(1, i)], j[(2, i)]),
                Vector::<3>::new(j[(3, i)], j[(4, i)], j[(5, i)]),
            )
        };
        let zero = Vector::<6>::zeros();
        let with_kg = w.is_some();
        let w = w.unwrap_or(&zero);
        let f = Vector::<3>::new(w[0], w[1], w[2]);
        let m = Vector::<3>::new(w[3], w[4], w[5]);
        // V_i = Σ_{k ≥ i} θ̇ₖ J_{k,v}, accumulated from the tip; Ω_i = Σ_{k<i, rev} θ̇ₖ zₖ.
        let mut v_tail = [Vector::<3>::zeros(); N];
        let mut acc = Vector::<3>::zeros();
        for i in (0..N).rev() {
            acc += col(i).0 * qd[i];
            v_tail[i] = acc;
        }
        let mut omega = Vector::<3>::zeros();
        // b_k = J_{k,v} × f.
        let mut b = [Vector::<3>::zeros(); N];
        if with_kg {
            for (k, bk) in b.iter_mut().enumerate() {
                *bk = col(k).0.cross(&f);
            }
        }
        for i in 0..N {
            let (jv, jw) = col(i);
            let (mut dv, dw) = (omega.cross(&jv), omega.cross(&jw));
            let revolute = self.kinds[i] == JointKind::Revolute;
            if revolute {
                dv += fr.z[i].cross(&v_tail[i]);
            }
            for r in 0..3 {
                out.j_dot[(r, i)] = dv[r];
                out.j_dot[(r + 3, i)] = dw[r];
            }
            if revolute {
                omega += fr.z[i] * qd[i];
            }
            if !with_kg {
                continue;
            }
            // Row i of K_g.
            let a = jv.cross(&f) + jw.cross(&m);
            for (k, bk) in b.iter().enumerate() {
                out.k_g[(i, k)] = if k < i {
                    if self.kinds[k] == JointKind::Revolute {
                        fr.z[k].dot(&a)
                    } else {
                        0.0
                    }
                } else if revolute {
                    fr.z[i].dot(bk)
                } else {
                    0.0
                };
            }
        }
    }

    /// The manipulator Hessian of the 6-row Jacobian: `h[k] = ∂J/∂θₖ` (6×N each).
    pub fn hessian6_into(&self, q: &Vector<N>, h: &mut [Matrix<6, N>; N]) {
        let (fr, x) = self.frames(q);
        let mut j = Matrix::<6, N>::zeros();
        self.jacobian_from(&fr, &x.position, &mut j);
        for (k, hk) in h.iter_mut().enumerate() {
            for i in 0..N {
                let jv = Vector::<3>::new(j[(0, i)], j[(1, i)], j[(2, i)]);
                let jw = Vector::<3>::new(j[(3, i)], j[(4, i)], j[(5, i)]);
                let (dv, dw) = if k < i {
                    if self.kinds[k] == JointKind::Revolute {
                        (fr.z[k].cross(&jv), fr.z[k].cross(&jw))
                    } else {
                        (Vector::zeros(), Vector::zeros())
                    }
                } else if self.kinds[i] == JointKind::Revolute {
                    let jkv = Vector::<3>::new(j[(0, k)], j[(1, k)], j[(2, k)]);
                    (fr.z[i].cross(&jkv), Vector::zeros())
                } else {
                    (Vector::zeros(), Vector::zeros())
                };
                for r in 0..3 {
                    hk[(r, i)] = dv[r];
                    hk[(r + 3, i)] = dw[r];
                }
            }
        }
    }

    /// `σ_min` of the scaled Jacobian `diag(I/L, I) J` (6-row) and of `J_v / L` (3-row), without
    /// normalisation.
    fn raw_sigmas(&self, q: &Vector<N>) -> [f64; 2] {
        let j = self.jacobian6(q);
        [
            self.scaled_sigma_min(&j),
            self.scaled_sigma_min(&j.fixed_rows::<3>(0).into_owned()),
        ]
    }

    /// `σ_min` of `J` with its linear rows (the first three) divided by `L`.
    #[inline]
    fn scaled_sigma_min<const M: usize>(&self, j: &Matrix<M, N>) -> f64 {
        sigma_min(&self.scaled(j))
    }

    /// [`sigma_min_above`] of the scaled `J`.
    #[inline]
    fn scaled_sigma_min_above<const M: usize>(&self, j: &Matrix<M, N>, floor: f64) -> f64 {
        sigma_min_above(&self.scaled(j), floor)
    }

    /// The measure above `floor` (normalised by `sigma_ref`) and the Cholesky factor of the
    /// unscaled `J Jᵀ`: the scaled Gram matrix is `S J Jᵀ S` with `S = diag(I/L, I)`, so its
    /// factor is `S` times that of `J Jᵀ`, whose linear rows are the scaled factor's times `L`.
    #[inline(always)]
    fn measure_and_gram<const M: usize>(
        &self,
        j: &Matrix<M, N>,
        floor: f64,
        sigma_ref: f64,
    ) -> (f64, Option<Matrix<M, M>>) {
        let (s, l) = sigma_min_above_with_factor(&self.scaled(j), floor * sigma_ref);
        (s / sigma_ref, l.map(|l| self.unscaled_factor(l)))
    }

    /// The factor of `J Jᵀ` from that of the scaled Gram matrix (see [`Chain::measure_and_gram`]).
    #[inline(always)]
    fn unscaled_factor<const M: usize>(&self, mut l: Matrix<M, M>) -> Matrix<M, M> {
        for r in 0..3.min(M) {
            for c in 0..M {
                l[(r, c)] *= self.length_scale;
            }
        }
        l
    }

    /// [`SerialChain::singularity_clearance_with_gram`]: with `floor ≤ 0`, where the bound of
    /// [`sigma_min_above_with_factor`] is sure to come out finite and positive
    /// ([`bound_is_positive`]), the measure is above `floor` and `f64::INFINITY` stands for it;
    /// the factor is the one [`Chain::measure_and_gram`] returns, bit for bit. Otherwise that
    /// function's answer.
    #[inline(always)]
    fn clearance_and_gram<const M: usize>(
        &self,
        j: &Matrix<M, N>,
        floor: f64,
        sigma_ref: f64,
    ) -> (f64, Option<Matrix<M, M>>) {
        if M <= N && floor <= 0.0 {
            if let Some(l) = crate::small::cholesky(&crate::small::gram(&self.scaled(j))) {
                if bound_is_positive(&l) {
                    return (f64::INFINITY, Some(self.unscaled_factor(l)));
                }
            }
        }
        self.measure_and_gram(j, floor, sigma_ref)
    }

    /// `J` with its linear rows (the first three) divided by `L`.
    #[inline(always)]
    fn scaled<const M: usize>(&self, j: &Matrix<M, N>) -> Matrix<M, N> {
        let mut s = *j;
        for r in 0..3.min(M) {
            for c in 0..N {
                s[(r, c)] /= self.length_scale;
            }
        }
        s
    }
}

/// A lower bound of `σ_min(a)` when it lies above `floor`, else `σ_min(a)` itself (see
/// [`sigma_min`]): from the Cholesky factor `L` of the Gram matrix `G`,
/// `λ_min(G) ≥ 1 / tr(G⁻¹) = 1 / ‖L⁻¹‖_F²`, which is within a factor `√K` of `σ_min` (`K` the
/// Gram matrix's size) and costs a fraction of the eigenvalue computation. Allocation-free.
#[must_use]
pub fn sigma_min_above<const M: usize, const N: usize>(a: &Matrix<M, N>, floor: f64) -> f64 {
    sigma_min_above_with_factor(a, floor).0
}

/// [`sigma_min_above`], and, for a wide or square `a` (`M ≤ N`), the lower Cholesky factor of
/// `a aᵀ` it computed on the way (`None` when `M > N` or the factorisation failed).
#[must_use]
pub fn sigma_min_above_with_factor<const M: usize, const N: usize>(
    a: &Matrix<M, N>,
    floor: f64,
) -> (f64, Option<Matrix<M, M>>) {
    fn bound<const K: usize>(l: &Matrix<K, K>) -> Option<f64> {
        // ‖L⁻¹‖_F² by forward substitution, column by column of the identity.
        let mut sum = 0.0;
        for c in 0..K {
            let mut x = [0.0; K];
            for r in c..K {
                let mut v = if r == c { 1.0 } else { 0.0 };
                for k in c..r {
                    v -= l[(r, k)] * x[k];
                }
                x[r] = v / l[(r, r)];
                sum += x[r] * x[r];
            }
        }
        (sum.is_finite() && sum > 0.0).then(|| (1.0 / sum).sqrt())
    }
    let (lower, factor) = if M <= N {
        let l = crate::small::cholesky(&crate::small::gram(a));
        (l.as_ref().and_then(bound), l)
    } else {
        (
            (a.transpose() * a).cholesky().and_then(|c| bound(&c.unpack())),
            None,
        )
    };
    match lower {
        Some(b) if b > floor => (b, factor),
        _ => (sigma_min(a), factor),
    }
}

/// `true` when the sum `‖L⁻¹‖_F²` that [`sigma_min_above_with_factor`] forms from the lower
/// Cholesky factor `l` (`K×K`, `K ≤ 6`) is sure to be finite and positive, so that its bound is
/// finite and positive too, without forming the sum. With every diagonal entry at least
/// `d = 1e-10` and every entry at most `c = 1e10` in size, forward substitution bounds each
/// entry of `L⁻¹` by `(1/d)(1 + c/d)^(K−1) ≤ 1e10 · (1 + 1e20)⁵ ≈ 1e110`, so the sum of their
/// squares stays below `1e222`; and it is at least `1/L₀₀² ≥ 1e-20`. `false` (the caller then
/// computes the sum) otherwise, and for NaN entries.
#[inline(always)]
pub(crate) fn bound_is_positive<const K: usize>(l: &Matrix<K, K>) -> bool {
    if K > 6 {
        return false;
    }
    // Column-major: column `c` holds its diagonal entry at `c` and the lower triangle below.
    l.data
        .0
        .iter()
        .enumerate()
        .all(|(c, col)| col[c] >= 1e-10 && col[c..].iter().all(|v| v.abs() <= 1e10))
}

/// The smallest singular value of `a` (the smallest of its `min(M, N)` values), from the
/// eigenvalues of the smaller Gram matrix. Allocation-free.
#[must_use]
pub fn sigma_min<const M: usize, const N: usize>(a: &Matrix<M, N>) -> f64 {
    let lambda = if M <= N {
        min_eigenvalue(a * a.transpose())
    } else {
        min_eigenvalue(a.transpose() * a)
    };
    if lambda.is_nan() {
        return f64::NAN;
    }
    lambda.max(0.0).sqrt()
}

/// Smallest eigenvalue of the symmetric matrix `a`: Householder reduction to tridiagonal form,
/// then the implicit QL iteration, to about `1e-16` of the largest eigenvalue — the Gram
/// matrix's own accuracy (so `σ_min = √λ_min` is good to about `1e-8 σ_max` at a singularity).
/// Allocation-free; `O(K³)`.
fn min_eigenvalue<const K: usize>(mut a: Matrix<K, K>) -> f64 {
    if a.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    // Householder: for each column k, reflect rows/columns k+1.. so that a[(i, k)] = 0, i > k+1.
    let mut d = [0.0; K];
    let mut e = [0.0; K]; // e[i] couples i and i+1
    for k in 0..K.saturating_sub(2) {
        let mut alpha2 = 0.0;
        for i in k + 1..K {
            alpha2 += a[(i, k)] * a[(i, k)];
        }
        let x0 = a[(k + 1, k)];
        let alpha = if x0 > 0.0 { -alpha2.sqrt() } else { alpha2.sqrt() };
        let mut v = [0.0; K];
        v[k + 1] = x0 - alpha;
        for i in k + 2..K {
            v[i] = a[(i, k)];
        }
        let vnorm2: f64 = v.iter().map(|x| x * x).sum();
        if vnorm2 == 0.0 {
            continue;
        }
        // A ← H A H with H = I − 2 v vᵀ / (vᵀv):  p = A v · 2/(vᵀv), w = p − (vᵀp / vᵀv) v.
        let beta = 2.0 / vnorm2;
        let mut pv = [0.0; K];
        for i in 0..K {
            let mut acc = 0.0;
            for j in k + 1..K {
                acc += a[(i, j)] * v[j];
            }
            pv[i] = acc * beta;
        }
        let vp: f64 = (k + 1..K).map(|i| v[i] * pv[i]).sum();
        let c = 0.5 * beta * vp;
        let mut w = [0.0; K];
        for i in 0..K {
            w[i] = pv[i] - c * v[i];
        }
        for i in 0..K {
            for j in 0..K {
                a[(i, j)] -= v[i] * w[j] + w[i] * v[j];
            }
        }
    }
    for i in 0..K {
        d[i] = a[(i, i)];
        if i + 1 < K {
            e[i] = a[(i + 1, i)];
        }
    }
    // Implicit QL with Wilkinson-like shifts on the tridiagonal (eigenvalues only).
    let mut iterations = 0;
    for l in 0..K {
        loop {
            let mut m = l;
            while m + 1 < K {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            iterations += 1;
            if iterations > 30 * K {
                return f64::NAN;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = (g * g + 1.0).sqrt();
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut deflated = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = (f * f + g * g).sqrt();
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    deflated = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
            }
            if deflated {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    d.iter().cloned().fold(f64::INFINITY, f64::min)
}

impl<const N: usize> SerialChain<N, 6> for Chain<N> {
    type Pose = Pose;

    fn forward_kinematics(&self, q: &Vector<N>) -> Pose {
        self.pose(q)
    }
    fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<6, N>) {
        let (fr, x) = self.frames(q);
        self.jacobian_from(&fr, &x.position, j);
    }
    fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<6, N>; N]) {
        self.hessian6_into(q, h);
    }
    /// `σ_min` of the scaled Jacobian at the reference pose.
    fn manipulability_scale(&self) -> f64 {
        self.sigma_ref[0]
    }
    #[inline]
    fn kinematic_state_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<6>,
        out: &mut KinematicState<N, 6, Pose>,
    ) {
        self.kinematics_into(q, qd, f, out);
    }
    #[inline]
    fn kinematic_state_without_kg_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        out: &mut KinematicState<N, 6, Pose>,
    ) {
        self.kinematics_with(q, qd, None, out);
    }
    /// `σ_min(diag(I/L, I) J) / σ_ref` (spec §8): dimensionless, invariant to the unit of
    /// length, 1 at the reference pose and 0 at a singularity.
    fn singularity_measure(&self, j: &Matrix<6, N>) -> f64 {
        self.scaled_sigma_min(j) / self.sigma_ref[0]
    }
    fn singularity_measure_above(&self, j: &Matrix<6, N>, floor: f64) -> f64 {
        self.scaled_sigma_min_above(j, floor * self.sigma_ref[0]) / self.sigma_ref[0]
    }
    fn singularity_measure_above_with_gram(
        &self,
        j: &Matrix<6, N>,
        floor: f64,
    ) -> (f64, Option<Matrix<6, 6>>) {
        self.measure_and_gram(j, floor, self.sigma_ref[0])
    }
    fn singularity_clearance_with_gram(&self, j: &Matrix<6, N>, floor: f64) -> (f64, Option<Matrix<6, 6>>) {
        self.clearance_and_gram(j, floor, self.sigma_ref[0])
    }
    /// `Some(false)` when the tip position lies outside the chain's reach ([`Chain::reach`]).
    fn reachable(&self, x: &Pose) -> Option<bool> {
        self.position_reachable(&x.position)
    }
}

impl<const N: usize> SerialChain<N, 3> for Chain<N> {
    type Pose = Vector<3>;

    fn forward_kinematics(&self, q: &Vector<N>) -> Vector<3> {
        self.pose(q).position
    }
    fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<3, N>) {
        j.copy_from(&self.jacobian6(q).fixed_rows::<3>(0));
    }
    fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<3, N>; N]) {
        let mut h6 = [Matrix::<6, N>::zeros(); N];
        self.hessian6_into(q, &mut h6);
        for (d, s) in h.iter_mut().zip(h6.iter()) {
            d.copy_from(&s.fixed_rows::<3>(0));
        }
    }
    /// `σ_min` of the scaled position Jacobian at the reference pose.
    fn manipulability_scale(&self) -> f64 {
        self.sigma_ref[1]
    }
    #[inline]
    fn kinematic_state_into(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        f: &Vector<3>,
        out: &mut KinematicState<N, 3>,
    ) {
        let mut full = KinematicState::<N, 6, Pose>::default();
        let w = Vector::<6>::new(f[0], f[1], f[2], 0.0, 0.0, 0.0);
        self.kinematics_into(q, qd, &w, &mut full);
        out.x = full.x.position;
        out.j.copy_from(&full.j.fixed_rows::<3>(0));
        out.j_dot.copy_from(&full.j_dot.fixed_rows::<3>(0));
        out.k_g = full.k_g;
    }
    #[inline]
    fn kinematic_state_without_kg_into(&self, q: &Vector<N>, qd: &Vector<N>, out: &mut KinematicState<N, 3>) {
        let mut full = KinematicState::<N, 6, Pose>::default();
        self.kinematics_with(q, qd, None, &mut full);
        out.x = full.x.position;
        out.j.copy_from(&full.j.fixed_rows::<3>(0));
        out.j_dot.copy_from(&full.j_dot.fixed_rows::<3>(0));
    }
    /// `σ_min(J_v / L) / σ_ref` for the position rows (spec §8).
    fn singularity_measure(&self, j: &Matrix<3, N>) -> f64 {
        self.scaled_sigma_min(j) / self.sigma_ref[1]
    }
    fn singularity_measure_above(&self, j: &Matrix<3, N>, floor: f64) -> f64 {
        self.scaled_sigma_min_above(j, floor * self.sigma_ref[1]) / self.sigma_ref[1]
    }
    fn singularity_measure_above_with_gram(
        &self,
        j: &Matrix<3, N>,
        floor: f64,
    ) -> (f64, Option<Matrix<3, 3>>) {
        self.measure_and_gram(j, floor, self.sigma_ref[1])
    }
    fn singularity_clearance_with_gram(&self, j: &Matrix<3, N>, floor: f64) -> (f64, Option<Matrix<3, 3>>) {
        self.clearance_and_gram(j, floor, self.sigma_ref[1])
    }
    /// `Some(false)` when the position lies outside the chain's reach ([`Chain::reach`]).
    fn reachable(&self, x: &Vector<3>) -> Option<bool> {
        self.position_reachable(x)
    }
}

/// A [`Chain`] whose joint count is known only at run time: one of `Chain<1>` … `Chain<7>`.
/// Use [`with_chain!`](crate::with_chain) to run const-generic code on it.
///
/// The variants differ in size (a 7-joint chain is about 2 kB on the stack); an `AnyChain` is
/// built once at the boundary and borrowed from then on, so it is not boxed.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs, clippy::large_enum_variant)]
pub enum AnyChain {
    J1(Chain<1>),
    J2(Chain<2>),
    J3(Chain<3>),
    J4(Chain<4>),
    J5(Chain<5>),
    J6(Chain<6>),
    J7(Chain<7>),
}

/// Runs `$body` with `$c` bound to the `&Chain<N>` inside an [`AnyChain`] and the constant
/// `N` in scope as `$n`: `with_chain!(any, c, N => c.joint_names().len() == N)`.
#[macro_export]
macro_rules! with_chain {
    ($any:expr, $c:ident, $n:ident => $body:expr) => {
        match $any {
            $crate::robot::AnyChain::J1($c) => {
                const $n: usize = 1;
                $body
            }
            $crate::robot::AnyChain::J2($c) => {
                const $n: usize = 2;
                $body
            }
            $crate::robot::AnyChain::J3($c) => {
                const $n: usize = 3;
                $body
            }
            $crate::robot::AnyChain::J4($c) => {
                const $n: usize = 4;
                $body
            }
            $crate::robot::AnyChain::J5($c) => {
                const $n: usize = 5;
                $body
            }
            $crate::robot::AnyChain::J6($c) => {
                const $n: usize = 6;
                $body
            }
            $crate::robot::AnyChain::J7($c) => {
                const $n: usize = 7;
                $body
            }
        }
    };
}

impl AnyChain {
    /// Compiles `spec` for its own number of joints.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `joints` for a chain with no moving joint, more than
    /// [`MAX_JOINTS`], or one that fails [`ChainSpec::validate`].
    pub fn new(spec: &ChainSpec) -> Result<Self> {
        spec.validate()?;
        Ok(match spec.dof() {
            1 => AnyChain::J1(Chain::new(spec)?),
            2 => AnyChain::J2(Chain::new(spec)?),
            3 => AnyChain::J3(Chain::new(spec)?),
            4 => AnyChain::J4(Chain::new(spec)?),
            5 => AnyChain::J5(Chain::new(spec)?),
            6 => AnyChain::J6(Chain::new(spec)?),
            7 => AnyChain::J7(Chain::new(spec)?),
            n => {
                return Err(Error::InvalidParameter {
                    field: "joints".into(),
                    reason: format!(
                        "the chain from `{}` to `{}` has {n} moving joints; 1 to {MAX_JOINTS} are supported",
                        spec.base, spec.tip
                    ),
                })
            }
        })
    }

    /// The number of moving joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        with_chain!(self, _c, N => N)
    }

    /// The moving joints' names, base to tip.
    #[must_use]
    pub fn joint_names(&self) -> &[String] {
        with_chain!(self, c, _N => c.joint_names())
    }

    /// The same chain with its singularity measure normalised at `q0` (one value per moving
    /// joint), as [`Chain::with_reference`].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `equilibrium` when `q0` has the wrong length or a
    /// non-finite value; [`Error::Singular`] when the chain is singular at `q0`.
    pub fn with_reference(self, q0: &[f64]) -> Result<Self> {
        if q0.len() != self.dof() {
            return Err(Error::InvalidParameter {
                field: "equilibrium".into(),
                reason: format!(
                    "{} joint positions for a chain of {} joints",
                    q0.len(),
                    self.dof()
                ),
            });
        }
        macro_rules! re {
            ($($v:ident),*) => {
                match self {
                    $(AnyChain::$v(c) => AnyChain::$v(c.with_reference(&Vector::from_column_slice(q0))?),)*
                }
            };
        }
        Ok(re!(J1, J2, J3, J4, J5, J6, J7))
    }
}

/// `Rot(axis, angle)` applied to `v`, used by the URDF reader for locked joints.
pub(crate) fn joint_motion(kind: JointKind, axis: &Vector<3>, value: f64) -> Pose {
    match kind {
        JointKind::Revolute => Pose::new(Vector::zeros(), so3::exp(&(axis * value))),
        JointKind::Prismatic => Pose::new(axis * value, Matrix::identity()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `‖L⁻¹‖_F²` by forward substitution (what the bound sums).
    fn inverse_norm2<const K: usize>(l: &Matrix<K, K>) -> f64 {
        let mut id = Matrix::<K, K>::identity();
        assert!(l.solve_lower_triangular_mut(&mut id));
        id.norm_squared()
    }

    #[test]
    fn bound_is_positive_refuses_tiny_pivots_huge_entries_and_nan() {
        let id = Matrix::<6, 6>::identity();
        assert!(bound_is_positive(&id));
        let mut l = id;
        l[(3, 3)] = 1e-11;
        assert!(!bound_is_positive(&l));
        let mut l = id;
        l[(4, 1)] = -2e10;
        assert!(!bound_is_positive(&l));
        let mut l = id;
        l[(5, 0)] = f64::NAN;
        assert!(!bound_is_positive(&l));
        assert!(!bound_is_positive(&Matrix::<7, 7>::identity()));
    }

    #[test]
    fn the_worst_admitted_factor_keeps_the_sum_finite() {
        // Smallest pivots and largest entries the test admits, all pushing the same way.
        let mut l = Matrix::<6, 6>::identity() * 1e-10;
        for r in 0..6 {
            for c in 0..r {
                l[(r, c)] = -1e10;
            }
        }
        assert!(bound_is_positive(&l));
        let sum = inverse_norm2(&l);
        assert!(sum.is_finite() && sum > 1e200, "{sum:e}");
        // Further out the sum overflows: the test must refuse such a factor.
        let mut l = Matrix::<6, 6>::identity() * 1e-20;
        for r in 0..6 {
            for c in 0..r {
                l[(r, c)] = -1e20;
            }
        }
        assert!(!bound_is_positive(&l));
        assert!(!inverse_norm2(&l).is_finite());
    }
}
