//! Cartesian → joint → Cartesian round trips of every mapping method with full (non-diagonal)
//! SPD gains at random states, SMM's parallel form against the serial one under `J ↔ J⁻¹`, and
//! the structural facts of spec §3: `M_θ` symmetric and the same in every method, LDMM's
//! damping `Jᵀ D_x J + Jᵀ M_x J̇` not symmetric, CCT equal to SMM without force.

use impmap::mapping::{
    map_to_cartesian, map_to_joint, smm_parallel_to_cartesian, smm_parallel_to_joint, JointStiffness, Method,
};
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianImpedance, Error, Matrix, Vector};
use proptest::prelude::*;

/// `L Lᵀ + c I`, symmetric positive definite for `c > 0`.
fn spd(l: [f64; 3], c: f64) -> Matrix<2, 2> {
    let l = Matrix::<2, 2>::new(l[0], 0.0, l[1], l[2]);
    l * l.transpose() + Matrix::identity() * c
}

fn rel(a: &Matrix<2, 2>, b: &Matrix<2, 2>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

fn gains() -> impl Strategy<Value = CartesianImpedance<2>> {
    let f = || [-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64];
    (f(), f(), f(), 0.1..5.0f64).prop_map(|(m, d, k, c)| CartesianImpedance {
        mass: spd(m, c),
        damping: spd(d, c),
        stiffness: spd(k, c),
    })
}

/// Joint poses kept away from the singularity `sin θ₂ = 0` (|sin θ₂| ≥ 0.2).
fn pose() -> impl Strategy<Value = Vector<2>> {
    (-3.0..3.0f64, 0.2..2.94f64, prop::bool::ANY)
        .prop_map(|(a, b, neg)| Vector::<2>::new(a, if neg { -b } else { b }))
}

fn vec2(r: f64) -> impl Strategy<Value = Vector<2>> {
    [-r..r, -r..r].prop_map(Vector::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn cartesian_to_joint_to_cartesian(cart in gains(), q in pose(), qd in vec2(3.0), f in vec2(50.0)) {
        let arm = PlanarArm::fum_scara();
        let kin = arm.kinematic_state(&q, &qd, &f);
        for method in Method::ALL {
            let joint = map_to_joint(method, &kin, &cart);
            let back = map_to_cartesian(method, &kin, &joint).unwrap();
            prop_assert!(rel(&back.mass, &cart.mass) < 1e-9, "{method} mass");
            prop_assert!(rel(&back.damping, &cart.damping) < 1e-9, "{method} damping");
            prop_assert!(rel(&back.stiffness, &cart.stiffness) < 1e-9, "{method} stiffness");
        }
    }

    #[test]
    fn joint_images_have_the_structure_of_spec_section_3(cart in gains(), q in pose(), qd in vec2(3.0), f in vec2(50.0)) {
        let arm = PlanarArm::fum_scara();
        let kin = arm.kinematic_state(&q, &qd, &f);
        let [smm, cct, ldmm] = Method::ALL.map(|m| map_to_joint(m, &kin, &cart));
        // M_θ: one formula, symmetric, positive definite.
        prop_assert_eq!(smm.mass, cct.mass);
        prop_assert_eq!(smm.mass, ldmm.mass);
        prop_assert!((smm.mass - smm.mass.transpose()).amax() <= 1e-12 * smm.mass.amax());
        prop_assert!(smm.mass.determinant() > 0.0 && smm.mass[(0, 0)] > 0.0);
        prop_assert_eq!(smm.damping, cct.damping);
        // CCT stiffness is SMM's plus the geometric stiffness, which finite differences of
        // Jᵀ F confirm independently.
        let (JointStiffness::Joint(k_smm), JointStiffness::Joint(k_cct)) = (smm.stiffness, cct.stiffness) else {
            panic!("SMM and CCT give a joint stiffness");
        };
        let eps = 1e-6;
        for jj in 0..2 {
            let mut e = Vector::<2>::zeros();
            e[jj] = eps;
            let fd = (arm.jacobian(&(q + e)).tr_mul(&f) - arm.jacobian(&(q - e)).tr_mul(&f)) / (2.0 * eps);
            let diff = (k_cct - k_smm).row(jj).transpose();
            prop_assert!((diff - fd).amax() < 1e-6 * (1.0 + f.amax()));
        }
        // LDMM: D_θ − Jᵀ D_x J = Jᵀ M_x J̇ with J̇ from finite differences along θ̇.
        let jd_fd = (arm.jacobian(&(q + qd * eps)) - arm.jacobian(&(q - qd * eps))) / (2.0 * eps);
        let expected = kin.j.transpose() * cart.mass * jd_fd;
        prop_assert!(((ldmm.damping - smm.damping) - expected).amax() < 1e-6 * (1.0 + cart.mass.amax()));
        let JointStiffness::Quasi(kq) = ldmm.stiffness else { panic!("LDMM gives a quasi-stiffness") };
        prop_assert!((kq - kin.j.transpose() * cart.stiffness).amax() < 1e-12 * (1.0 + kq.amax()));
    }

    #[test]
    fn parallel_form_is_the_serial_form_with_the_inverse_jacobian(cart in gains(), q in pose()) {
        let arm = PlanarArm::fum_scara();
        let kin = arm.kinematic_state(&q, &Vector::zeros(), &Vector::zeros());
        let j_inv = kin.j.try_inverse().unwrap();
        let serial = map_to_joint(Method::Smm, &kin, &cart);
        let parallel = smm_parallel_to_joint(&j_inv, &cart).unwrap();
        let (JointStiffness::Joint(ks), JointStiffness::Joint(kp)) = (serial.stiffness, parallel.stiffness) else {
            panic!("SMM gives a joint stiffness");
        };
        prop_assert!(rel(&parallel.mass, &serial.mass) < 1e-9);
        prop_assert!(rel(&parallel.damping, &serial.damping) < 1e-9);
        prop_assert!(rel(&kp, &ks) < 1e-9);
        let back = smm_parallel_to_cartesian(&j_inv, &parallel).unwrap();
        prop_assert!(rel(&back.mass, &cart.mass) < 1e-9);
        prop_assert!(rel(&back.damping, &cart.damping) < 1e-9);
        prop_assert!(rel(&back.stiffness, &cart.stiffness) < 1e-9);
    }
}

#[test]
fn ldmm_damping_is_not_symmetric() {
    let arm = PlanarArm::fum_scara();
    let cart = CartesianImpedance::diagonal([10.0; 2], [100.0; 2], [100.0; 2]);
    let kin = arm.kinematic_state(
        &Vector::<2>::new(0.3, 1.2),
        &Vector::<2>::new(1.0, -0.5),
        &Vector::zeros(),
    );
    let d = map_to_joint(Method::Ldmm, &kin, &cart).damping;
    let asym = (d[(0, 1)] - d[(1, 0)]).abs();
    assert!(asym > 1e-2 * d.amax(), "D_θ = {d}");
    // SMM's damping at the same state is symmetric.
    let d_smm = map_to_joint(Method::Smm, &kin, &cart).damping;
    assert!((d_smm[(0, 1)] - d_smm[(1, 0)]).abs() <= 1e-12 * d_smm.amax());
}

#[test]
fn cct_without_force_is_smm() {
    let arm = PlanarArm::fum_scara();
    let cart = CartesianImpedance {
        mass: spd([1.0, 0.5, 2.0], 1.0),
        damping: spd([3.0, -1.0, 2.0], 0.5),
        stiffness: spd([5.0, 2.0, -3.0], 2.0),
    };
    let kin = arm.kinematic_state(
        &Vector::<2>::new(-0.7, 2.1),
        &Vector::<2>::new(0.4, 0.9),
        &Vector::zeros(),
    );
    assert_eq!(
        map_to_joint(Method::Cct, &kin, &cart),
        map_to_joint(Method::Smm, &kin, &cart)
    );
    // With a force they differ.
    let loaded = arm.kinematic_state(
        &Vector::<2>::new(-0.7, 2.1),
        &Vector::<2>::new(0.4, 0.9),
        &Vector::<2>::new(5.0, -3.0),
    );
    assert_ne!(
        map_to_joint(Method::Cct, &loaded, &cart),
        map_to_joint(Method::Smm, &loaded, &cart)
    );
}

#[test]
fn paper_pose_images() {
    // At θ₀ = (0, 90°): J = [[−0.3, −0.3], [0.4, 0]], so with K_x = 100 I,
    // K_θ = 100 JᵀJ = [[25, 9], [9, 9]].
    let arm = PlanarArm::fum_scara();
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let kin = arm.kinematic_state(&q0, &Vector::zeros(), &Vector::zeros());
    let cart = CartesianImpedance::diagonal([10.0; 2], [100.0; 2], [100.0; 2]);
    let JointStiffness::Joint(k) = map_to_joint(Method::Smm, &kin, &cart).stiffness else {
        panic!()
    };
    assert!(
        (k - Matrix::<2, 2>::new(25.0, 9.0, 9.0, 9.0)).amax() < 1e-12,
        "{k}"
    );
}

#[test]
fn inverse_mappings_report_their_errors() {
    let arm = PlanarArm::fum_scara();
    let cart = CartesianImpedance::diagonal([10.0; 2], [100.0; 2], [100.0; 2]);
    let kin = arm.kinematic_state(&Vector::<2>::new(0.2, 1.0), &Vector::zeros(), &Vector::zeros());
    let smm = map_to_joint(Method::Smm, &kin, &cart);
    let ldmm = map_to_joint(Method::Ldmm, &kin, &cart);
    assert!(matches!(
        map_to_cartesian(Method::Ldmm, &kin, &smm),
        Err(Error::StiffnessKind { method: "LDMM", .. })
    ));
    assert!(matches!(
        map_to_cartesian(Method::Smm, &kin, &ldmm),
        Err(Error::StiffnessKind { method: "SMM", .. })
    ));
    assert!(matches!(
        smm_parallel_to_cartesian(&kin.j, &ldmm),
        Err(Error::StiffnessKind { .. })
    ));
    let singular = arm.kinematic_state(&Vector::<2>::new(0.2, 0.0), &Vector::zeros(), &Vector::zeros());
    let mut exact = singular;
    exact.j = Matrix::<2, 2>::new(1.0, 2.0, 2.0, 4.0);
    assert_eq!(
        map_to_cartesian(Method::Smm, &exact, &smm),
        Err(Error::SingularJacobian)
    );
    assert_eq!(
        smm_parallel_to_joint(&exact.j, &cart),
        Err(Error::SingularJacobian)
    );
}
