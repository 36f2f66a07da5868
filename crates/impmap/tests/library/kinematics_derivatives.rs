//! The exact derivatives of the planar arms against finite differences: `J` against central
//! differences of `X(θ)`, `J̇` against `d/dε J(θ + ε θ̇)`, `K_g` against central differences of
//! `J(θ)ᵀ F` (and symmetric), for the 2R and 3R arms, through both the specialised one-pass
//! `kinematic_state_into` and the trait's default path over the manipulator Hessian.

use impmap::robot::{
    geometric_stiffness_from_hessian, jacobian_dot_from_hessian, KinematicState, PlanarArm, SerialChain,
};
use impmap::{Matrix, Vector};
use proptest::prelude::*;

/// Step of the central differences [rad]; truncation ~ ε² ≈ 1e-12, roundoff ~ 1e-16/ε.
const EPS: f64 = 1e-6;
/// Tolerance of a central difference against the exact derivative (values are O(1)).
const FD_TOL: f64 = 1e-8;

/// A chain that only provides the required methods, so `kinematic_state_into` and
/// `singularity_measure` take the trait's default path.
struct DefaultPath<const N: usize>(PlanarArm<N>);

impl<const N: usize> SerialChain<N, 2> for DefaultPath<N> {
    type Pose = Vector<2>;

    fn forward_kinematics(&self, q: &Vector<N>) -> Vector<2> {
        self.0.forward_kinematics(q)
    }
    fn jacobian_into(&self, q: &Vector<N>, j: &mut Matrix<2, N>) {
        self.0.jacobian_into(q, j);
    }
    fn hessian_into(&self, q: &Vector<N>, h: &mut [Matrix<2, N>; N]) {
        self.0.hessian_into(q, h);
    }
    fn manipulability_scale(&self) -> f64 {
        self.0.manipulability_scale()
    }
}

fn unit<const N: usize>(k: usize) -> Vector<N> {
    let mut e = Vector::<N>::zeros();
    e[k] = 1.0;
    e
}

fn check_jacobian<const N: usize>(
    chain: &impl SerialChain<N, 2, Pose = Vector<2>>,
    q: &Vector<N>,
    j: &Matrix<2, N>,
) {
    for k in 0..N {
        let e = unit::<N>(k) * EPS;
        let fd = (chain.forward_kinematics(&(q + e)) - chain.forward_kinematics(&(q - e))) / (2.0 * EPS);
        let err = (fd - j.column(k)).amax();
        assert!(
            err < FD_TOL,
            "J column {k} at {q:?}: finite difference {fd:?}, exact {:?}",
            j.column(k)
        );
    }
}

fn check_jacobian_dot<const N: usize>(
    chain: &impl SerialChain<N, 2, Pose = Vector<2>>,
    q: &Vector<N>,
    qd: &Vector<N>,
    jd: &Matrix<2, N>,
) {
    let fd = (chain.jacobian(&(q + qd * EPS)) - chain.jacobian(&(q - qd * EPS))) / (2.0 * EPS);
    let err = (fd - jd).amax();
    assert!(
        err < FD_TOL * (1.0 + qd.amax()),
        "J̇ at {q:?}, {qd:?}: finite difference {fd}, exact {jd}"
    );
}

fn check_geometric_stiffness<const N: usize>(
    chain: &impl SerialChain<N, 2, Pose = Vector<2>>,
    q: &Vector<N>,
    f: &Vector<2>,
    kg: &Matrix<N, N>,
) {
    // Row j of K_g is ∂(Jᵀ F)/∂θⱼ.
    for jj in 0..N {
        let e = unit::<N>(jj) * EPS;
        let fd = (chain.jacobian(&(q + e)).tr_mul(f) - chain.jacobian(&(q - e)).tr_mul(f)) / (2.0 * EPS);
        let err = (fd.transpose() - kg.row(jj)).amax();
        assert!(
            err < FD_TOL * (1.0 + f.amax()),
            "K_g row {jj} at {q:?}, F {f:?}: finite difference {fd:?}, exact {kg}"
        );
    }
    let asym = (kg - kg.transpose()).amax();
    assert!(asym <= 1e-15 * (1.0 + kg.amax()), "K_g not symmetric: {kg}");
}

/// Checks both paths at one state and that they agree with each other.
fn check_state<const N: usize>(arm: PlanarArm<N>, q: Vector<N>, qd: Vector<N>, f: Vector<2>) {
    let default_path = DefaultPath(arm);
    let special = arm.kinematic_state(&q, &qd, &f);
    let generic = default_path.kinematic_state(&q, &qd, &f);
    for kin in [&special, &generic] {
        assert!((kin.x - arm.forward_kinematics(&q)).amax() < 1e-15);
        check_jacobian(&arm, &q, &kin.j);
        check_jacobian_dot(&arm, &q, &qd, &kin.j_dot);
        check_geometric_stiffness(&arm, &q, &f, &kin.k_g);
    }
    let agree = |a: &KinematicState<N, 2>, b: &KinematicState<N, 2>| {
        (a.x - b.x)
            .amax()
            .max((a.j - b.j).amax())
            .max((a.j_dot - b.j_dot).amax())
            .max((a.k_g - b.k_g).amax())
    };
    let scale = 1.0 + qd.amax() + f.amax();
    assert!(
        agree(&special, &generic) < 1e-13 * scale,
        "paths disagree:\n{special:?}\n{generic:?}"
    );

    // The Hessian helpers, fed by `hessian_into`, agree with the one-pass result too.
    let mut h = [Matrix::<2, N>::zeros(); N];
    arm.hessian_into(&q, &mut h);
    assert!((jacobian_dot_from_hessian(&h, &qd) - special.j_dot).amax() < 1e-13 * scale);
    assert!((geometric_stiffness_from_hessian(&h, &f) - special.k_g).amax() < 1e-13 * scale);
    // And the Hessian itself is the derivative of J: ∂J/∂θₖ by central differences.
    for (k, hk) in h.iter().enumerate() {
        let e = unit::<N>(k) * EPS;
        let fd = (arm.jacobian(&(q + e)) - arm.jacobian(&(q - e))) / (2.0 * EPS);
        assert!(
            (fd - hk).amax() < FD_TOL,
            "∂J/∂θ{k}: finite difference {fd}, exact {hk}"
        );
    }
    // The singularity measure of both paths is sqrt(det(J Jᵀ)) / scale. The reference uses
    // Cauchy–Binet, det(J Jᵀ) = Σ (2×2 minors of J)², which stays accurate near a singularity;
    // forming J Jᵀ first loses about half the digits there (an absolute error of order
    // sqrt(ε)·‖J‖²), which the tolerance allows for.
    let j = &special.j;
    let mut minors = 0.0;
    for a in 0..N {
        for b in a + 1..N {
            let m = j[(0, a)] * j[(1, b)] - j[(0, b)] * j[(1, a)];
            minors += m * m;
        }
    }
    let scale_m = arm.manipulability_scale();
    let expected = minors.sqrt() / scale_m;
    let tol = 1e-12 + 1e-7 * j.norm_squared() / scale_m;
    assert!((arm.singularity_measure(&special.j) - expected).abs() < tol);
    assert!((default_path.singularity_measure(&generic.j) - expected).abs() < tol);
}

fn angle() -> impl Strategy<Value = f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}
fn rate() -> impl Strategy<Value = f64> {
    -3.0..3.0f64
}
fn force() -> impl Strategy<Value = f64> {
    -50.0..50.0f64
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn planar_2r_derivatives_match_finite_differences(
        q in [angle(), angle()], qd in [rate(), rate()], f in [force(), force()],
        l in [0.05..1.5f64, 0.05..1.5f64],
    ) {
        let arm = PlanarArm::new(l).unwrap();
        check_state(arm, Vector::from(q), Vector::from(qd), Vector::from(f));
    }

    #[test]
    fn planar_3r_derivatives_match_finite_differences(
        q in [angle(), angle(), angle()], qd in [rate(), rate(), rate()], f in [force(), force()],
        l in [0.05..1.5f64, 0.05..1.5f64, 0.05..1.5f64],
    ) {
        let arm = PlanarArm::new(l).unwrap();
        check_state(arm, Vector::from(q), Vector::from(qd), Vector::from(f));
    }

    #[test]
    fn fum_scara_matches_the_closed_form_of_spec_section_4(q in [angle(), angle()], qd in [rate(), rate()]) {
        let (l1, l2) = (0.4, 0.3);
        let (t1, t12) = (q[0], q[0] + q[1]);
        let x = Vector::<2>::new(l1 * t1.cos() + l2 * t12.cos(), l1 * t1.sin() + l2 * t12.sin());
        let j = Matrix::<2, 2>::new(
            -l1 * t1.sin() - l2 * t12.sin(), -l2 * t12.sin(),
            l1 * t1.cos() + l2 * t12.cos(), l2 * t12.cos(),
        );
        let arm = PlanarArm::fum_scara();
        let kin = arm.kinematic_state(&Vector::from(q), &Vector::from(qd), &Vector::zeros());
        prop_assert!((kin.x - x).amax() < 1e-15);
        prop_assert!((kin.j - j).amax() < 1e-15);
        prop_assert!((arm.jacobian(&Vector::from(q)) - j).amax() < 1e-15);
        // det J = l₁ l₂ sin θ₂, so the measure is |sin θ₂|.
        prop_assert!((j.determinant() - l1 * l2 * q[1].sin()).abs() < 1e-15);
        prop_assert!((arm.singularity_measure(&kin.j) - q[1].sin().abs()).abs() < 1e-14);
        // With zero force there is no geometric stiffness.
        prop_assert_eq!(kin.k_g, Matrix::<2, 2>::zeros());
    }
}

#[test]
fn equilibrium_pose_of_the_paper() {
    let arm = PlanarArm::fum_scara();
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let x0 = arm.forward_kinematics(&q0);
    assert!((x0 - Vector::<2>::new(0.4, 0.3)).amax() < 1e-15, "X₀ = {x0:?}");
    assert!((arm.singularity_measure(&arm.jacobian(&q0)) - 1.0).abs() < 1e-15);
    assert!(arm.singularity_measure(&arm.jacobian(&Vector::<2>::new(0.3, 0.0))) < 1e-15);
    assert!(arm.singularity_measure(&arm.jacobian(&Vector::<2>::new(-1.0, std::f64::consts::PI))) < 1e-15);
}

/// A case the random search once found next to the θ₂ = π singularity, where forming `J Jᵀ`
/// loses digits; the measure check must allow for that without hiding a real error.
#[test]
fn near_singular_pose_regression() {
    let arm = PlanarArm::new([0.05, 1.4698944347394556]).unwrap();
    check_state(
        arm,
        Vector::<2>::new(0.5645927375343281, 3.134595480278121),
        Vector::zeros(),
        Vector::zeros(),
    );
}
