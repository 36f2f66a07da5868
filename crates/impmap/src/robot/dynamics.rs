//! Rigid-body dynamics of a [`Chain`]: inverse dynamics by the recursive Newton–Euler algorithm
//! (RNEA), the joint-space mass matrix by the composite-rigid-body algorithm (CRBA), the
//! gravity torque and the non-linear effects, from the URDF's `<inertial>` elements.
//!
//! The equation of motion is `M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ) = τ`, `τ` the joint torques [N·m]
//! (forces [N] for prismatic joints). Everything is computed in base axes with 3-vectors, as
//! the kinematics are: for each moving body `i` (everything rigidly attached to joint `i`'s
//! child frame, fixed and locked joints folded in) its mass `mᵢ`, centre of mass `cᵢ` and
//! inertia `Iᵢ` about `cᵢ`.
//!
//! - RNEA, outward: `ωᵢ = ωᵢ₋₁ + zᵢ θ̇ᵢ`, `ω̇ᵢ = ω̇ᵢ₋₁ + zᵢ θ̈ᵢ + ωᵢ₋₁ × zᵢ θ̇ᵢ` (revolute), the
//!   acceleration of each frame origin from the previous body's rigid motion, plus
//!   `2 ωᵢ₋₁ × zᵢ θ̇ᵢ + zᵢ θ̈ᵢ` for a prismatic joint; gravity enters as a base acceleration
//!   `−g`. Inward: `fᵢ = mᵢ a_cᵢ + fᵢ₊₁`, `nᵢ = Iᵢ ω̇ᵢ + ωᵢ × Iᵢ ωᵢ + (cᵢ − oᵢ) × mᵢ a_cᵢ +
//!   nᵢ₊₁ + (oᵢ₊₁ − oᵢ) × fᵢ₊₁` (moments about the joint origin `oᵢ`), `τᵢ = zᵢ · nᵢ`
//!   (revolute) or `zᵢ · fᵢ` (prismatic).
//! - CRBA: the composite body `Cᵢ` of bodies `i … N−1` (mass, centre of mass, inertia about it),
//!   accumulated from the tip; a unit rate of joint `i` accelerates it with the wrench
//!   `F = m_C (zᵢ × (c_C − oᵢ))`, `N_C = I_C zᵢ` (revolute) or `F = m_C zᵢ`, `N_C = 0`
//!   (prismatic), and `M[j][i] = zⱼ · (N_C + (c_C − oⱼ) × F)` (revolute `j`) or `zⱼ · F`
//!   (prismatic `j`) for `j ≤ i`.
//!
//! All of it is allocation-free and `O(N)` (RNEA) or `O(N²)` (CRBA).

use super::chain::{Chain, JointKind};
use super::inertia::parallel_axis;
use crate::{Error, Matrix, Result, Vector};

/// Standard gravity along −z of the base frame, `[0, 0, −9.81]` m/s².
pub const GRAVITY: Vector<3> = Vector::<3>::new(0.0, 0.0, -9.81);

/// Per-body quantities of one pass, base axes.
struct Bodies<const N: usize> {
    z: [Vector<3>; N],
    /// Joint origin `oᵢ` [m].
    o: [Vector<3>; N],
    /// Child frame origin `pᵢ` (= `oᵢ` for revolute joints) [m].
    p: [Vector<3>; N],
    /// Centre of mass `cᵢ` [m].
    c: [Vector<3>; N],
    /// Inertia about `cᵢ`, base axes [kg·m²].
    i: [Matrix<3, 3>; N],
}

impl<const N: usize> Chain<N> {
    fn bodies(&self, q: &Vector<N>) -> Bodies<N> {
        let (fr, rots, origins) = self.frames_full(q);
        let mut b = Bodies {
            z: fr.z,
            o: fr.o,
            p: origins,
            c: [Vector::<3>::zeros(); N],
            i: [Matrix::<3, 3>::zeros(); N],
        };
        for k in 0..N {
            let body = &self.inertias()[k];
            b.c[k] = origins[k] + rots[k] * body.com;
            b.i[k] = rots[k] * body.inertia * rots[k].transpose();
        }
        b
    }

    /// Inverse dynamics `τ = M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ)` by RNEA, for the gravity vector
    /// `gravity` in base axes [m/s²] (use [`GRAVITY`]). Allocation-free, `O(N)`.
    #[must_use]
    pub fn inverse_dynamics(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        qdd: &Vector<N>,
        gravity: &Vector<3>,
    ) -> Vector<N> {
        let b = self.bodies(q);
        let m = self.inertias();
        // Outward: angular velocity/acceleration of body i, linear acceleration of its origin pᵢ.
        let mut w = [Vector::<3>::zeros(); N];
        let mut wd = [Vector::<3>::zeros(); N];
        let mut a = [Vector::<3>::zeros(); N];
        let (mut w_prev, mut wd_prev, mut a_prev, mut p_prev) = (
            Vector::<3>::zeros(),
            Vector::<3>::zeros(),
            -gravity,
            Vector::<3>::zeros(),
        );
        for k in 0..N {
            let z = b.z[k];
            // The point pₖ seen as a point of body k−1.
            let d = b.p[k] - p_prev;
            let a_point = a_prev + wd_prev.cross(&d) + w_prev.cross(&w_prev.cross(&d));
            match self.joint_kinds()[k] {
                JointKind::Revolute => {
                    w[k] = w_prev + z * qd[k];
                    wd[k] = wd_prev + z * qdd[k] + w_prev.cross(&(z * qd[k]));
                    a[k] = a_point;
                }
                JointKind::Prismatic => {
                    w[k] = w_prev;
                    wd[k] = wd_prev;
                    a[k] = a_point + w_prev.cross(&(z * qd[k])) * 2.0 + z * qdd[k];
                }
            }
            (w_prev, wd_prev, a_prev, p_prev) = (w[k], wd[k], a[k], b.p[k]);
        }
        // Inward: force fₖ and moment nₖ about oₖ that body k−1 exerts on bodies k…N−1.
        let mut tau = Vector::<N>::zeros();
        let (mut f_next, mut n_next, mut o_next) =
            (Vector::<3>::zeros(), Vector::<3>::zeros(), Vector::<3>::zeros());
        for k in (0..N).rev() {
            let r = b.c[k] - b.p[k];
            let ac = a[k] + wd[k].cross(&r) + w[k].cross(&w[k].cross(&r));
            let fk = ac * m[k].mass;
            let nk = b.i[k] * wd[k] + w[k].cross(&(b.i[k] * w[k]));
            let f = fk + f_next;
            let n = nk + (b.c[k] - b.o[k]).cross(&fk) + n_next + (o_next - b.o[k]).cross(&f_next);
            tau[k] = match self.joint_kinds()[k] {
                JointKind::Revolute => b.z[k].dot(&n),
                JointKind::Prismatic => b.z[k].dot(&f),
            };
            (f_next, n_next, o_next) = (f, n, b.o[k]);
        }
        tau
    }

    /// The non-linear effects `C(θ, θ̇) θ̇ + g(θ)` [N·m] (RNEA with `θ̈ = 0`).
    #[must_use]
    pub fn nonlinear_effects(&self, q: &Vector<N>, qd: &Vector<N>, gravity: &Vector<3>) -> Vector<N> {
        self.inverse_dynamics(q, qd, &Vector::zeros(), gravity)
    }

    /// The gravity torque `g(θ)` [N·m] (RNEA with `θ̇ = θ̈ = 0`).
    #[must_use]
    pub fn gravity_torque(&self, q: &Vector<N>, gravity: &Vector<3>) -> Vector<N> {
        self.inverse_dynamics(q, &Vector::zeros(), &Vector::zeros(), gravity)
    }

    /// The joint-space mass matrix `M(θ)` (`N×N`, symmetric) by CRBA [kg·m², kg for prismatic
    /// rows]. Allocation-free, `O(N²)`.
    #[must_use]
    pub fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N, N> {
        let b = self.bodies(q);
        let m = self.inertias();
        let mut out = Matrix::<N, N>::zeros();
        // Composite body of k…N−1: mass, centre of mass, inertia about it (base axes).
        let (mut mc, mut cc, mut ic) = (0.0, Vector::<3>::zeros(), Matrix::<3, 3>::zeros());
        for i in (0..N).rev() {
            let mi = m[i].mass;
            let total = mc + mi;
            let c_new = if total > 0.0 {
                (cc * mc + b.c[i] * mi) / total
            } else {
                b.c[i]
            };
            ic = ic + parallel_axis(mc, &(cc - c_new)) + b.i[i] + parallel_axis(mi, &(b.c[i] - c_new));
            (mc, cc) = (total, c_new);
            let z = b.z[i];
            let (f, n_c) = match self.joint_kinds()[i] {
                JointKind::Revolute => (z.cross(&(cc - b.o[i])) * mc, ic * z),
                JointKind::Prismatic => (z * mc, Vector::<3>::zeros()),
            };
            for j in 0..=i {
                let v = match self.joint_kinds()[j] {
                    JointKind::Revolute => b.z[j].dot(&(n_c + (cc - b.o[j]).cross(&f))),
                    JointKind::Prismatic => b.z[j].dot(&f),
                };
                out[(j, i)] = v;
                out[(i, j)] = v;
            }
        }
        out
    }

    /// Forward dynamics `θ̈ = M(θ)⁻¹ (τ − C(θ, θ̇) θ̇ − g(θ))` [rad/s²].
    ///
    /// # Errors
    /// [`Error::SingularMass`] when `M(θ)` is not positive definite (a moving body with no mass
    /// or inertia); [`Error::NonFinite`] for a non-finite result.
    pub fn forward_dynamics(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        tau: &Vector<N>,
        gravity: &Vector<3>,
    ) -> Result<Vector<N>> {
        let rhs = tau - self.nonlinear_effects(q, qd, gravity);
        let qdd = self
            .mass_matrix(q)
            .cholesky()
            .ok_or(Error::SingularMass)?
            .solve(&rhs);
        if qdd.iter().all(|v| v.is_finite()) {
            Ok(qdd)
        } else {
            Err(Error::NonFinite { what: "acceleration" })
        }
    }

    /// Kinetic energy `½ θ̇ᵀ M(θ) θ̇` \[J\].
    #[must_use]
    pub fn kinetic_energy(&self, q: &Vector<N>, qd: &Vector<N>) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Potential energy `−Σ mᵢ g · cᵢ` \[J\] (zero at the base origin's height).
    #[must_use]
    pub fn potential_energy(&self, q: &Vector<N>, gravity: &Vector<3>) -> f64 {
        let b = self.bodies(q);
        (0..N)
            .map(|k| -self.inertias()[k].mass * gravity.dot(&b.c[k]))
            .sum()
    }
}
