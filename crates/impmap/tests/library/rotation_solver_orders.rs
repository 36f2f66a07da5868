//! The solvers on Rᴰ × SO(3) (Runge–Kutta–Munthe-Kaas, spec §8) against rotations with known
//! solutions: exact for a constant ω; observed orders 1 to 5 for a torque about a fixed axis
//! (a scalar damped oscillator) and for the coning motion ω(t) = Rz(βt)(a + b ẑ), whose
//! rotations do not commute; the stage-by-stage product of exponentials that RKMK replaces is
//! only second order there with ode3's coefficients; and R stays orthonormal over 1e6 steps.

use impmap::integrate::so3::{dexp_inv, GroupOdeSystem, GroupState};
use impmap::integrate::Solver;
use impmap::robot::so3;
use impmap::{Matrix, Result, Vector};

fn rz(a: f64) -> Matrix<3, 3> {
    so3::rot_z(a)
}

fn angle_between(a: &Matrix<3, 3>, b: &Matrix<3, 3>) -> f64 {
    so3::log(&(a * b.transpose())).norm()
}

/// Pure kinematics `Ṙ = [ω(t)]ₓ R` (the vector part is an unused scalar).
struct Kinematic<F: Fn(f64) -> Vector<3>>(F);

impl<F: Fn(f64) -> Vector<3>> GroupOdeSystem for Kinematic<F> {
    type Vector = Vector<1>;
    fn derivative(&self, t: f64, _y: &Vector<1>, _r: &Matrix<3, 3>) -> Result<(Vector<1>, Vector<3>)> {
        Ok((Vector::<1>::zeros(), (self.0)(t)))
    }
}

/// A rotational spring–damper: `ω̇ = −k log(R)^∨ − d ω`, `Ṙ = [ω]ₓ R` (R₀ = I).
struct Spring {
    k: f64,
    d: f64,
}

impl GroupOdeSystem for Spring {
    type Vector = Vector<3>;
    fn derivative(&self, _t: f64, w: &Vector<3>, r: &Matrix<3, 3>) -> Result<(Vector<3>, Vector<3>)> {
        Ok((-so3::log(r) * self.k - w * self.d, *w))
    }
}

fn run<G: GroupOdeSystem>(
    solver: Solver,
    sys: &G,
    y0: G::Vector,
    r0: Matrix<3, 3>,
    t_end: f64,
    steps: usize,
) -> GroupState<G::Vector> {
    let h = t_end / steps as f64;
    let mut s = GroupState { y: y0, rotation: r0 };
    for i in 0..steps {
        s = solver.step_group(sys, i as f64 * h, &s, h).unwrap();
    }
    s
}

/// `log₂(e(h)/e(h/2))` averaged over two halvings.
fn observed_order(err: impl Fn(usize) -> f64, n0: usize) -> f64 {
    let e: Vec<f64> = (0..3).map(|k| err(n0 << k)).collect();
    ((e[0] / e[1]).log2() + (e[1] / e[2]).log2()) / 2.0
}

const A: [f64; 3] = [1.0, 0.5, -0.3];
const B: f64 = 0.7;
const BETA: f64 = 2.0;

fn coning_omega(t: f64) -> Vector<3> {
    rz(BETA * t) * (Vector::<3>::from(A) + Vector::<3>::z() * B)
}

fn coning_exact(t: f64, r0: &Matrix<3, 3>) -> Matrix<3, 3> {
    rz(BETA * t) * so3::exp(&((Vector::<3>::from(A) + Vector::<3>::z() * (B - BETA)) * t)) * r0
}

fn r0() -> Matrix<3, 3> {
    so3::exp(&Vector::<3>::new(0.3, -0.2, 0.9))
}

#[test]
fn a_constant_omega_is_integrated_exactly() {
    let w = Vector::<3>::new(0.4, -1.3, 2.2);
    let sys = Kinematic(|_| w);
    for solver in Solver::ALL {
        let s = run(solver, &sys, Vector::<1>::zeros(), r0(), 1.0, 7);
        let err = angle_between(&s.rotation, &(so3::exp(&w) * r0()));
        assert!(err < 1e-14, "{solver}: {err:e}");
    }
}

#[test]
fn each_solver_keeps_its_order_on_a_torque_about_a_fixed_axis() {
    // φ̈ + d φ̇ + k φ = 0 about the axis u, φ(0) = 0, φ̇(0) = w0.
    let (k, d, w0, t_end) = (4.0, 0.4, 1.5, 2.0);
    let u = Vector::<3>::new(2.0, -1.0, 2.0) / 3.0;
    let wd = (k - d * d / 4.0_f64).sqrt();
    let phi = (w0 / wd) * (-d * t_end / 2.0).exp() * (wd * t_end).sin();
    let exact = so3::exp(&(u * phi));
    let sys = Spring { k, d };
    for solver in Solver::ALL {
        let err = |n: usize| {
            let s = run(solver, &sys, u * w0, Matrix::identity(), t_end, n);
            angle_between(&s.rotation, &exact)
        };
        let p = observed_order(err, 40);
        let expected = solver.order() as f64;
        assert!(
            (p - expected).abs() < 0.25,
            "{solver}: observed order {p:.3}, expected {expected}"
        );
    }
}

#[test]
fn each_solver_keeps_its_order_on_the_coning_motion() {
    let sys = Kinematic(coning_omega);
    let exact = coning_exact(1.0, &r0());
    for solver in Solver::ALL {
        let err = |n: usize| {
            angle_between(
                &run(solver, &sys, Vector::<1>::zeros(), r0(), 1.0, n).rotation,
                &exact,
            )
        };
        let p = observed_order(err, 16);
        let expected = solver.order() as f64;
        assert!(
            (p - expected).abs() < 0.25,
            "{solver}: observed order {p:.3}, expected {expected}"
        );
    }
}

/// One step of the shortcut RKMK replaces: each stage's rotation is the product of the
/// previous stages' exponentials, `Rᵢ = Πⱼ exp(h aᵢⱼ [ωⱼ]ₓ) Rₙ`, with ode3's tableau.
fn product_of_exponentials_ode3(t: f64, r: &Matrix<3, 3>, h: f64) -> Matrix<3, 3> {
    // ω depends on t alone here, so the stage rotations do not feed back into ω.
    let w1 = coning_omega(t);
    let w2 = coning_omega(t + 0.5 * h);
    let w3 = coning_omega(t + 0.75 * h);
    so3::exp(&(w3 * (4.0 / 9.0 * h))) * so3::exp(&(w2 * (h / 3.0))) * so3::exp(&(w1 * (2.0 / 9.0 * h))) * r
}

#[test]
fn multiplying_stage_exponentials_is_only_second_order_where_rkmk_is_third() {
    let exact = coning_exact(1.0, &r0());
    let naive = |n: usize| {
        let h = 1.0 / n as f64;
        let mut r = r0();
        for i in 0..n {
            r = product_of_exponentials_ode3(i as f64 * h, &r, h);
        }
        angle_between(&r, &exact)
    };
    let p_naive = observed_order(naive, 32);
    assert!(
        (p_naive - 2.0).abs() < 0.2,
        "product of exponentials: order {p_naive:.3}"
    );
    let sys = Kinematic(coning_omega);
    let rkmk = |n: usize| {
        angle_between(
            &run(Solver::Ode3, &sys, Vector::<1>::zeros(), r0(), 1.0, n).rotation,
            &exact,
        )
    };
    let p = observed_order(rkmk, 32);
    assert!((p - 3.0).abs() < 0.2, "RKMK ode3: order {p:.3}");
}

#[test]
fn the_rotation_stays_orthonormal_over_a_million_steps() {
    let sys = Kinematic(coning_omega);
    let s = run(Solver::Ode3, &sys, Vector::<1>::zeros(), r0(), 10.0, 1_000_000);
    let drift = so3::orthonormality_error(&s.rotation);
    assert!(drift <= 1e-12, "|RᵀR − I| = {drift:e}");
    assert!(angle_between(&s.rotation, &coning_exact(10.0, &r0())) < 1e-9);
}

#[test]
fn dexp_inverse_matches_its_series_and_inverts_dexp() {
    // dexp(Θ) ω = ω + (1−cos θ)/θ² Θ×ω + (θ − sin θ)/θ³ Θ×(Θ×ω); dexp⁻¹ undoes it.
    for theta in [
        Vector::<3>::new(1e-5, 2e-5, -1e-5),
        Vector::<3>::new(0.4, -1.2, 0.9),
        Vector::<3>::new(2.0, 1.0, -1.5),
    ] {
        let w = Vector::<3>::new(0.3, -0.7, 1.1);
        let t = theta.norm();
        let c1 = (1.0 - t.cos()) / (t * t);
        let c2 = (t - t.sin()) / (t * t * t);
        let dexp_w = w + theta.cross(&w) * c1 + theta.cross(&theta.cross(&w)) * c2;
        let back = dexp_inv(&theta, &dexp_w);
        assert!((back - w).amax() < 1e-12, "θ = {t}: {:e}", (back - w).amax());
    }
}
