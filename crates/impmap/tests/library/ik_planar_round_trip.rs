//! Closed-form inverse kinematics of the planar 2R arm: `X(IK(x)) = x` on both elbow branches,
//! the branch and the `2π` representative follow the reference, and bad targets are typed
//! errors.

use impmap::control::{Elbow, IkError, InverseKinematics};
use impmap::robot::{PlanarArm, SerialChain};
use impmap::Vector;
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

fn target(arm: &PlanarArm<2>, u: f64, phi: f64) -> Vector<2> {
    // Radius strictly inside the annulus, so the arm is not singular there.
    let (inner, outer) = (arm.inner_reach(), arm.reach());
    let r = inner + (outer - inner) * (0.02 + 0.96 * u);
    Vector::<2>::new(r * phi.cos(), r * phi.sin())
}

proptest! {
    #[test]
    fn round_trip_on_both_branches(u in 0.0f64..1.0, phi in -PI..PI, l1 in 0.1f64..1.0, l2 in 0.1f64..1.0) {
        let arm = PlanarArm::new([l1, l2]).unwrap();
        let x = target(&arm, u, phi);
        for elbow in [Elbow::Positive, Elbow::Negative] {
            let q = arm.inverse_kinematics_elbow(&x, elbow).unwrap();
            let back = arm.forward_kinematics(&q);
            prop_assert!((back - x).amax() < 1e-12, "{elbow:?}: X(IK(x)) = {back}, x = {x}");
            prop_assert_eq!(Elbow::of_angle(q[1]), elbow);
            prop_assert!(q[0] > -PI - 1e-15 && q[0] <= PI + 1e-15);
        }
    }

    #[test]
    fn trait_follows_the_reference_branch_and_turn(
        q1 in -3.0f64..3.0, q2 in 0.2f64..2.9, neg in any::<bool>(), turns in -3i32..3, d1 in -0.3f64..0.3, d2 in -0.1f64..0.1,
    ) {
        let arm = PlanarArm::fum_scara();
        let q2 = if neg { -q2 } else { q2 };
        let q_true = Vector::<2>::new(q1 + turns as f64 * TAU, q2 + turns as f64 * TAU);
        let x = arm.forward_kinematics(&q_true);
        // The reference is a nearby configuration (the previous command, in the controller).
        let reference = q_true + Vector::<2>::new(d1, d2);
        let q = arm.inverse_kinematics(&x, &reference).unwrap();
        prop_assert!((q - q_true).amax() < 1e-9, "IK = {q}, expected {q_true}");
    }
}

#[test]
fn fum_scara_equilibrium_is_recovered() {
    let arm = PlanarArm::fum_scara();
    let q = arm
        .inverse_kinematics_elbow(&Vector::<2>::new(0.4, 0.3), Elbow::Positive)
        .unwrap();
    assert!((q - Vector::<2>::new(0.0, PI / 2.0)).amax() < 1e-15);
    let q = arm
        .inverse_kinematics_elbow(&Vector::<2>::new(0.4, 0.3), Elbow::Negative)
        .unwrap();
    // The other branch: θ₂ = −90°, θ₁ = 2 atan2(0.3, 0.4) (mirror about the line to the target).
    let expected = Vector::<2>::new(2.0 * 0.3f64.atan2(0.4), -PI / 2.0);
    assert!((q - expected).amax() < 1e-15, "{q}");
}

#[test]
fn unreachable_and_non_finite_targets_are_errors() {
    let arm = PlanarArm::fum_scara();
    for r in [0.70001, 2.0, 0.09999, 0.0] {
        let e = arm.inverse_kinematics_elbow(&Vector::<2>::new(r, 0.0), Elbow::Positive);
        match e {
            Err(IkError::Unreachable { radius, inner, outer }) => {
                assert!((radius - r).abs() < 1e-15);
                assert!((inner - 0.1).abs() < 1e-15 && (outer - 0.7).abs() < 1e-15);
            }
            other => panic!("r = {r}: {other:?}"),
        }
    }
    let nan = Vector::<2>::new(f64::NAN, 0.3);
    assert_eq!(
        arm.inverse_kinematics_elbow(&nan, Elbow::Positive),
        Err(IkError::NonFinite)
    );
    let q_ref = Vector::<2>::new(f64::NAN, 1.0);
    assert_eq!(
        arm.inverse_kinematics(&Vector::<2>::new(0.4, 0.3), &q_ref),
        Err(IkError::NonFinite)
    );
    // Boundary points are reachable (singular, both branches coincide).
    let q = arm
        .inverse_kinematics_elbow(&Vector::<2>::new(0.7, 0.0), Elbow::Negative)
        .unwrap();
    assert!(q.amax() < 1e-7);
}

#[test]
fn arms_with_other_link_counts_have_no_closed_form() {
    let arm = PlanarArm::new([0.3, 0.3, 0.2]).unwrap();
    let r = arm.inverse_kinematics(&Vector::<2>::new(0.4, 0.3), &Vector::<3>::zeros());
    assert_eq!(r, Err(IkError::Unsupported));
}
