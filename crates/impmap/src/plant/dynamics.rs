//! Rigid-body dynamics of the planar 2R arm with joint friction and motor torque limits.
//!
//! The model is plain data ([`PlantParams`]); the algorithms are free functions over
//! `(params, q, q̇, …)` in the style of Pinocchio and MuJoCo. See the [module docs](super)
//! for the frames, units and the assumed FUM SCARA values.
//!
//! With `cᵢ = cos θᵢ`, `sᵢ = sin θᵢ`, link `i` of mass `mᵢ`, centre of mass at `rᵢ` along the
//! link, inertia `Iᵢ` about its centre of mass, and reflected rotor inertia `aᵢ` on joint `i`,
//! the Euler–Lagrange equations give
//!
//! ```text
//! M₁₁ = a₁ + I₁ + m₁ r₁² + I₂ + m₂ (l₁² + r₂² + 2 l₁ r₂ c₂)
//! M₁₂ = M₂₁ = I₂ + m₂ (r₂² + l₁ r₂ c₂)
//! M₂₂ = a₂ + I₂ + m₂ r₂²
//! C   = h [ −θ̇₂  −(θ̇₁ + θ̇₂) ]      h = m₂ l₁ r₂ s₂
//!         [  θ̇₁        0     ]
//! ```
//!
//! `C` is built from the Christoffel symbols of `M`, so `Ṁ − 2C` is skew-symmetric. The joint
//! equation of motion is `M(θ) θ̈ + C(θ, θ̇) θ̇ + τ_f(θ̇) = τ`, with the friction
//! `τ_f,i = bᵢ θ̇ᵢ + τ_c,i tanh(θ̇ᵢ / v_ε)` and `τ` the torque the motors apply, already
//! clamped to `±τ_max` by [`saturate_torque`].

use crate::{Error, Matrix, Result, Vector};

/// Inertial parameters of one rigid link turning about a vertical joint axis.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LinkInertia {
    /// Mass of the link with everything it carries \[kg\]; `> 0`.
    pub mass: f64,
    /// Distance of the centre of mass from the link's joint axis, measured along the link
    /// (from joint `i` toward joint `i + 1` or the tip) \[m\]; any finite value.
    pub com_distance: f64,
    /// Moment of inertia about the vertical axis through the centre of mass [kg·m²]; `≥ 0`.
    pub inertia: f64,
}

impl LinkInertia {
    /// A uniform slender rod of `length` \[m\] and `rod_mass` \[kg\] with a point mass `tip_mass`
    /// \[kg\] at its far end: `m = m_rod + m_tip`, `r = (m_rod l/2 + m_tip l)/m`,
    /// `I = m_rod l²/3 + m_tip l² − m r²` (parallel-axis theorem, about the centre of mass).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `length`, `rod_mass` or `tip_mass` when the length
    /// is not finite and `> 0`, a mass is negative or non-finite, or both masses are zero.
    pub fn rod_with_tip_mass(length: f64, rod_mass: f64, tip_mass: f64) -> Result<Self> {
        if !(length.is_finite() && length > 0.0) {
            return Err(invalid("length", format!("{length}; must be finite and > 0 [m]")));
        }
        if !(rod_mass.is_finite() && rod_mass >= 0.0) {
            return Err(invalid(
                "rod_mass",
                format!("{rod_mass}; must be finite and >= 0 [kg]"),
            ));
        }
        if !(tip_mass.is_finite() && tip_mass >= 0.0) {
            return Err(invalid(
                "tip_mass",
                format!("{tip_mass}; must be finite and >= 0 [kg]"),
            ));
        }
        let mass = rod_mass + tip_mass;
        if mass <= 0.0 {
            return Err(invalid("rod_mass", "rod_mass + tip_mass must be > 0 [kg]".into()));
        }
        let com_distance = (rod_mass * 0.5 * length + tip_mass * length) / mass;
        let about_joint = rod_mass * length * length / 3.0 + tip_mass * length * length;
        // The parallel-axis subtraction can go a hair negative by rounding for a pure point mass.
        let inertia = (about_joint - mass * com_distance * com_distance).max(0.0);
        Ok(Self {
            mass,
            com_distance,
            inertia,
        })
    }

    /// Moment of inertia about the link's own joint axis, `I + m r²` [kg·m²].
    #[must_use]
    pub fn inertia_about_joint(&self) -> f64 {
        self.inertia + self.mass * self.com_distance * self.com_distance
    }
}

/// Drive-side parameters of one joint: reflected rotor inertia, friction and torque limit.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct JointDrive {
    /// Rotor inertia reflected through the gearbox (gear ratio² × rotor inertia), added to the
    /// diagonal of `M` (MuJoCo's "armature") [kg·m²]; `≥ 0`.
    pub armature: f64,
    /// Viscous friction coefficient `b` [N·m·s/rad]; `≥ 0`.
    pub viscous: f64,
    /// Coulomb friction level `τ_c` [N·m]; `≥ 0`. Smoothed with `tanh(θ̇ / v_ε)`, see
    /// [`PlantParams::coulomb_smoothing`].
    pub coulomb: f64,
    /// Motor torque limit `τ_max` at the joint [N·m]; `> 0` (`f64::INFINITY` for none). The
    /// applied torque is clamped to `[−τ_max, τ_max]`.
    pub torque_limit: f64,
}

/// The plant model of the planar 2R arm: geometry, link inertias and joint drives.
///
/// Plain data; [`PlantParams::validate`] (called by every constructor that takes it) checks
/// it once, after which the dynamics functions cannot fail. See the [module docs](super) for
/// the values of [`PlantParams::fum_scara`] and why they were chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PlantParams {
    /// Link lengths `(l₁, l₂)` \[m\], joint axis to joint axis and joint 2 to tip; `> 0`.
    pub link_lengths: [f64; 2],
    /// Inertial parameters of link 1 and link 2.
    pub links: [LinkInertia; 2],
    /// Drive parameters of joint 1 and joint 2.
    pub joints: [JointDrive; 2],
    /// Velocity scale `v_ε` of the smoothed Coulomb friction `τ_c tanh(θ̇ / v_ε)` [rad/s];
    /// `> 0`. Below `v_ε` the Coulomb term acts like a steep viscous term of slope `τ_c / v_ε`,
    /// which keeps the ODE Lipschitz (no stick–slip switching) and integrable by the explicit
    /// fixed-step solvers. The default 0.01 rad/s gives time constants of a few milliseconds,
    /// well above a 0.1 ms plant step.
    pub coulomb_smoothing: f64,
}

const LINK_MASS: [&str; 2] = ["links[0].mass", "links[1].mass"];
const LINK_COM: [&str; 2] = ["links[0].com_distance", "links[1].com_distance"];
const LINK_INERTIA: [&str; 2] = ["links[0].inertia", "links[1].inertia"];
const JOINT_ARMATURE: [&str; 2] = ["joints[0].armature", "joints[1].armature"];
const JOINT_VISCOUS: [&str; 2] = ["joints[0].viscous", "joints[1].viscous"];
const JOINT_COULOMB: [&str; 2] = ["joints[0].coulomb", "joints[1].coulomb"];
const JOINT_LIMIT: [&str; 2] = ["joints[0].torque_limit", "joints[1].torque_limit"];

fn invalid(field: &'static str, reason: String) -> Error {
    Error::InvalidParameter {
        field: field.into(),
        reason,
    }
}

impl PlantParams {
    /// Assumed parameters of the FUM SCARA's planar part (the paper gives only the lengths
    /// `l₁ = 0.4 m`, `l₂ = 0.3 m`); the values and their reasons are in the [module docs](super).
    ///
    /// | | link 1 | link 2 |
    /// | --- | --- | --- |
    /// | mass \[kg\] | 7.0 (rod 4.0 + elbow drive 3.0) | 3.5 (rod 2.0 + z-axis/wrist 1.5) |
    /// | COM distance \[m\] | 2/7 ≈ 0.2857 | 0.75/3.5 ≈ 0.2143 |
    /// | inertia about COM [kg·m²] | ≈ 0.1219 | ≈ 0.0343 |
    /// | armature [kg·m²] | 0.05 | 0.02 |
    /// | viscous [N·m·s/rad] | 0.4 | 0.2 |
    /// | Coulomb [N·m] | 0.5 | 0.3 |
    /// | torque limit [N·m] | 40 | 20 |
    ///
    /// with `v_ε = 0.01 rad/s`.
    #[must_use]
    pub fn fum_scara() -> Self {
        let (l1, l2) = (0.4, 0.3);
        Self {
            link_lengths: [l1, l2],
            links: [rod_with_tip(l1, 4.0, 3.0), rod_with_tip(l2, 2.0, 1.5)],
            joints: [
                JointDrive {
                    armature: 0.05,
                    viscous: 0.4,
                    coulomb: 0.5,
                    torque_limit: 40.0,
                },
                JointDrive {
                    armature: 0.02,
                    viscous: 0.2,
                    coulomb: 0.3,
                    torque_limit: 20.0,
                },
            ],
            coulomb_smoothing: 0.01,
        }
    }

    /// The same model without friction (`viscous = coulomb = 0` on both joints).
    #[must_use]
    pub fn without_friction(mut self) -> Self {
        for j in &mut self.joints {
            j.viscous = 0.0;
            j.coulomb = 0.0;
        }
        self
    }

    /// The same model without torque limits (`torque_limit = ∞` on both joints).
    #[must_use]
    pub fn without_torque_limits(mut self) -> Self {
        for j in &mut self.joints {
            j.torque_limit = f64::INFINITY;
        }
        self
    }

    /// The validated model.
    ///
    /// # Errors
    /// See [`PlantParams::validate`].
    pub fn new(
        link_lengths: [f64; 2],
        links: [LinkInertia; 2],
        joints: [JointDrive; 2],
        coulomb_smoothing: f64,
    ) -> Result<Self> {
        let p = Self {
            link_lengths,
            links,
            joints,
            coulomb_smoothing,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks every field: lengths finite and `> 0`; masses finite and `> 0`; COM distances
    /// finite; inertias, armatures and friction coefficients finite and `≥ 0`; torque limits
    /// `> 0` (infinity allowed); `coulomb_smoothing` finite and `> 0`; and each link has some
    /// inertia about its joint (`aᵢ + Iᵢ + mᵢ rᵢ² > 0`), which makes `M(θ)` positive definite
    /// at every pose.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first offending field, e.g. `links[1].mass` or
    /// `joints[0].coulomb`.
    pub fn validate(&self) -> Result<()> {
        for (i, &l) in self.link_lengths.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(invalid(
                    "link_lengths",
                    format!("link {} has length {l}; must be finite and > 0 [m]", i + 1),
                ));
            }
        }
        for (i, link) in self.links.iter().enumerate() {
            if !(link.mass.is_finite() && link.mass > 0.0) {
                return Err(invalid(
                    LINK_MASS[i],
                    format!("{}; must be finite and > 0 [kg]", link.mass),
                ));
            }
            if !link.com_distance.is_finite() {
                return Err(invalid(
                    LINK_COM[i],
                    format!("{}; must be finite [m]", link.com_distance),
                ));
            }
            if !(link.inertia.is_finite() && link.inertia >= 0.0) {
                return Err(invalid(
                    LINK_INERTIA[i],
                    format!("{}; must be finite and >= 0 [kg·m²]", link.inertia),
                ));
            }
        }
        for (i, j) in self.joints.iter().enumerate() {
            if !(j.armature.is_finite() && j.armature >= 0.0) {
                return Err(invalid(
                    JOINT_ARMATURE[i],
                    format!("{}; must be finite and >= 0 [kg·m²]", j.armature),
                ));
            }
            if !(j.viscous.is_finite() && j.viscous >= 0.0) {
                return Err(invalid(
                    JOINT_VISCOUS[i],
                    format!("{}; must be finite and >= 0 [N·m·s/rad]", j.viscous),
                ));
            }
            if !(j.coulomb.is_finite() && j.coulomb >= 0.0) {
                return Err(invalid(
                    JOINT_COULOMB[i],
                    format!("{}; must be finite and >= 0 [N·m]", j.coulomb),
                ));
            }
            // +∞ means "no limit".
            if j.torque_limit.is_nan() || j.torque_limit <= 0.0 {
                return Err(invalid(
                    JOINT_LIMIT[i],
                    format!("{}; must be > 0 [N·m] (infinity for no limit)", j.torque_limit),
                ));
            }
        }
        if !(self.coulomb_smoothing.is_finite() && self.coulomb_smoothing > 0.0) {
            return Err(invalid(
                "coulomb_smoothing",
                format!("{}; must be finite and > 0 [rad/s]", self.coulomb_smoothing),
            ));
        }
        for (i, (link, joint)) in self.links.iter().zip(&self.joints).enumerate() {
            if joint.armature + link.inertia_about_joint() <= 0.0 {
                return Err(invalid(
                    LINK_INERTIA[i],
                    format!(
                        "link {} has no inertia about its joint (armature + inertia + mass·com_distance² = 0), \
                         so the mass matrix would be singular",
                        i + 1
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The kinematic model with the same link lengths, for end-effector positions and
    /// Jacobians.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `link_lengths` when a length is invalid.
    pub fn arm(&self) -> Result<crate::robot::PlanarArm<2>> {
        crate::robot::PlanarArm::new(self.link_lengths)
    }
}

impl Default for PlantParams {
    /// [`PlantParams::fum_scara`].
    fn default() -> Self {
        Self::fum_scara()
    }
}

/// `rod_with_tip_mass` for the built-in values, which are valid by construction.
fn rod_with_tip(length: f64, rod_mass: f64, tip_mass: f64) -> LinkInertia {
    let mass = rod_mass + tip_mass;
    let com_distance = (rod_mass * 0.5 * length + tip_mass * length) / mass;
    let about_joint = rod_mass * length * length / 3.0 + tip_mass * length * length;
    LinkInertia {
        mass,
        com_distance,
        inertia: about_joint - mass * com_distance * com_distance,
    }
}

/// Pose-independent parts of `M`: `(α, β, δ)` with `M₁₁ = α + 2β c₂ + a₁`,
/// `M₁₂ = δ + β c₂`, `M₂₂ = δ + a₂`, and `β = m₂ l₁ r₂`.
#[inline]
fn inertia_constants(p: &PlantParams) -> (f64, f64, f64) {
    let [l1, _] = p.link_lengths;
    let [k1, k2] = p.links;
    let delta = k2.inertia + k2.mass * k2.com_distance * k2.com_distance;
    let alpha = k1.inertia_about_joint() + delta + k2.mass * l1 * l1;
    let beta = k2.mass * l1 * k2.com_distance;
    (alpha, beta, delta)
}

/// Joint-space mass matrix `M(θ)`, 2×2, symmetric positive definite for valid parameters
/// [kg·m²]; `q` = `(θ₁, θ₂)` \[rad\].
#[inline]
#[must_use]
pub fn mass_matrix(params: &PlantParams, q: &Vector<2>) -> Matrix<2, 2> {
    mass_matrix_at(params, &inertia_constants(params), q[1].cos())
}

/// `M` from the constants of [`inertia_constants`] and `c₂ = cos θ₂`.
#[inline]
fn mass_matrix_at(params: &PlantParams, k: &(f64, f64, f64), c2: f64) -> Matrix<2, 2> {
    let (alpha, beta, delta) = *k;
    let m11 = alpha + 2.0 * beta * c2 + params.joints[0].armature;
    let m12 = delta + beta * c2;
    let m22 = delta + params.joints[1].armature;
    Matrix::<2, 2>::new(m11, m12, m12, m22)
}

/// `C θ̇` from `h = β sin θ₂`.
#[inline]
fn bias_at(h: f64, qd: &Vector<2>) -> Vector<2> {
    Vector::<2>::new(-h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0])
}

/// Coriolis/centrifugal matrix `C(θ, θ̇)`, 2×2 [kg·m²/s], from the Christoffel symbols of
/// `M`, so that `Ṁ − 2C` is skew-symmetric. The bias torque is `C θ̇`.
#[inline]
#[must_use]
pub fn coriolis(params: &PlantParams, q: &Vector<2>, qd: &Vector<2>) -> Matrix<2, 2> {
    let (_, beta, _) = inertia_constants(params);
    let h = beta * q[1].sin();
    Matrix::<2, 2>::new(-h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], 0.0)
}

/// Bias torque `C(θ, θ̇) θ̇` [N·m]: `(−h (2θ̇₁θ̇₂ + θ̇₂²), h θ̇₁²)` with `h = m₂ l₁ r₂ sin θ₂`.
#[inline]
#[must_use]
pub fn bias_torque(params: &PlantParams, q: &Vector<2>, qd: &Vector<2>) -> Vector<2> {
    let (_, beta, _) = inertia_constants(params);
    bias_at(beta * q[1].sin(), qd)
}

/// Joint friction torque `τ_f,i = bᵢ θ̇ᵢ + τ_c,i tanh(θ̇ᵢ / v_ε)` [N·m], opposing motion
/// (it appears on the left of `M θ̈ + C θ̇ + τ_f = τ`); `qd` [rad/s].
#[inline]
#[must_use]
pub fn friction_torque(params: &PlantParams, qd: &Vector<2>) -> Vector<2> {
    let ve = params.coulomb_smoothing;
    Vector::<2>::from_fn(|i, _| {
        let j = &params.joints[i];
        j.viscous * qd[i] + j.coulomb * (qd[i] / ve).tanh()
    })
}

/// The torque the motors can apply: `tau` [N·m] clamped elementwise to `±torque_limit`, and
/// which joints were clamped. A NaN element stays NaN (and is not flagged).
#[inline]
#[must_use]
pub fn saturate_torque(params: &PlantParams, tau: &Vector<2>) -> (Vector<2>, [bool; 2]) {
    let mut out = *tau;
    let mut clamped = [false; 2];
    for i in 0..2 {
        let lim = params.joints[i].torque_limit;
        if tau[i] > lim {
            out[i] = lim;
            clamped[i] = true;
        } else if tau[i] < -lim {
            out[i] = -lim;
            clamped[i] = true;
        }
    }
    (out, clamped)
}

/// Joint accelerations `θ̈ = M⁻¹ (τ − C θ̇ − τ_f(θ̇))` [rad/s²] for the applied joint torque
/// `tau` [N·m] (already saturated; see [`saturate_torque`]).
///
/// Solved with the closed-form 2×2 inverse; valid parameters make `det M > 0` at every pose.
#[inline]
#[must_use]
pub fn forward_dynamics(params: &PlantParams, q: &Vector<2>, qd: &Vector<2>, tau: &Vector<2>) -> Vector<2> {
    let k = inertia_constants(params);
    let (s2, c2) = q[1].sin_cos();
    let m = mass_matrix_at(params, &k, c2);
    let rhs = tau - bias_at(k.1 * s2, qd) - friction_torque(params, qd);
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    Vector::<2>::new(
        (m[(1, 1)] * rhs[0] - m[(0, 1)] * rhs[1]) / det,
        (m[(0, 0)] * rhs[1] - m[(1, 0)] * rhs[0]) / det,
    )
}

/// Rigid-body inverse dynamics `τ = M(θ) θ̈ + C(θ, θ̇) θ̇` [N·m], without friction; add
/// [`friction_torque`] for the torque that realises `qdd` on the plant.
#[inline]
#[must_use]
pub fn inverse_dynamics(params: &PlantParams, q: &Vector<2>, qd: &Vector<2>, qdd: &Vector<2>) -> Vector<2> {
    mass_matrix(params, q) * qdd + bias_torque(params, q, qd)
}

/// Kinetic energy `½ θ̇ᵀ M(θ) θ̇` \[J\], rotors included. With no gravity in the horizontal
/// plane this is the whole mechanical energy of the arm.
#[inline]
#[must_use]
pub fn kinetic_energy(params: &PlantParams, q: &Vector<2>, qd: &Vector<2>) -> f64 {
    0.5 * qd.dot(&(mass_matrix(params, q) * qd))
}

/// Rigid-body inverse dynamics by the recursive Newton–Euler algorithm, an independent
/// formulation of [`inverse_dynamics`] (same result to rounding).
///
/// Works in the base frame: a forward pass propagates the angular velocity and acceleration
/// of each link and the linear accelerations of the elbow and both centres of mass; a
/// backward pass sums forces and moments from the tip to the base; the joint torque is the
/// moment about the joint axis plus `aᵢ θ̈ᵢ` for the rotor. `q` \[rad\], `qd` [rad/s], `qdd`
/// [rad/s²]; returns [N·m].
#[must_use]
pub fn rnea(params: &PlantParams, q: &Vector<2>, qd: &Vector<2>, qdd: &Vector<2>) -> Vector<2> {
    fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
        a[0] * b[1] - a[1] * b[0]
    }
    let [l1, _] = params.link_lengths;
    let [k1, k2] = params.links;
    // Link 1.
    let (phi1, w1, al1) = (q[0], qd[0], qdd[0]);
    let e1 = [phi1.cos(), phi1.sin()];
    let n1 = [-e1[1], e1[0]];
    // Acceleration of a point at distance d along a link through the origin: α d n − ω² d e.
    let acc = |d: f64, e: [f64; 2], n: [f64; 2], w: f64, al: f64| {
        [al * d * n[0] - w * w * d * e[0], al * d * n[1] - w * w * d * e[1]]
    };
    let a_c1 = acc(k1.com_distance, e1, n1, w1, al1);
    let a_elbow = acc(l1, e1, n1, w1, al1);
    // Link 2.
    let (phi2, w2, al2) = (q[0] + q[1], qd[0] + qd[1], qdd[0] + qdd[1]);
    let e2 = [phi2.cos(), phi2.sin()];
    let n2 = [-e2[1], e2[0]];
    let rel = acc(k2.com_distance, e2, n2, w2, al2);
    let a_c2 = [a_elbow[0] + rel[0], a_elbow[1] + rel[1]];
    // Backward pass: force f₂ that link 1 exerts on link 2 at the elbow, moment about joint 2.
    let f2 = [k2.mass * a_c2[0], k2.mass * a_c2[1]];
    let r2 = [k2.com_distance * e2[0], k2.com_distance * e2[1]];
    let n_joint2 = k2.inertia * al2 + cross(r2, f2);
    // Link 1: its own inertial force plus f₂ transmitted from the elbow.
    let f1_own = [k1.mass * a_c1[0], k1.mass * a_c1[1]];
    let r1 = [k1.com_distance * e1[0], k1.com_distance * e1[1]];
    let elbow = [l1 * e1[0], l1 * e1[1]];
    let n_joint1 = k1.inertia * al1 + cross(r1, f1_own) + n_joint2 + cross(elbow, f2);
    Vector::<2>::new(
        n_joint1 + params.joints[0].armature * qdd[0],
        n_joint2 + params.joints[1].armature * qdd[1],
    )
}
