//! The SO(3) exponential and logarithm behind pose errors: exact round trips at every angle,
//! including the ranges where the textbook formulas lose digits (near 0 through `acos` of the
//! trace, near π through the skew part), and the pose deviation's two laws.

use impmap::robot::{so3, Pose, TaskPose};
use impmap::Vector;

#[test]
fn log_inverts_exp_at_small_medium_and_near_pi_angles() {
    let axis = Vector::<3>::new(0.36, -0.48, 0.8);
    for angle in [
        0.0,
        1e-12,
        3e-9,
        1e-5,
        0.1,
        1.0,
        2.5,
        3.0,
        3.1,
        std::f64::consts::PI - 1e-7,
    ] {
        let phi = axis * angle;
        let r = so3::exp(&phi);
        assert!(so3::orthonormality_error(&r) < 4e-16, "angle {angle}");
        let back = so3::log(&r);
        let err = (back - phi).norm();
        // Relative accuracy near 0 (where acos would give ~1e-8 absolute); near π the
        // conditioning of the axis is 1/(π − θ) at worst.
        let tol = if angle > 3.0 { 1e-9 } else { 4e-16 * angle };
        assert!(err <= tol, "angle {angle}: |log(exp φ) − φ| = {err:e}");
    }
}

#[test]
fn rpy_is_rz_ry_rx() {
    let (r, p, y) = (0.3, -0.7, 1.9);
    let rx = so3::exp(&Vector::<3>::new(r, 0.0, 0.0));
    let ry = so3::exp(&Vector::<3>::new(0.0, p, 0.0));
    let rz = so3::exp(&Vector::<3>::new(0.0, 0.0, y));
    assert!((so3::from_rpy(r, p, y) - rz * ry * rx).amax() < 1e-15);
}

#[test]
fn pose_deviation_and_displacement_are_inverse() {
    let x0 = Pose::new(
        Vector::<3>::new(0.4, -0.1, 0.7),
        so3::exp(&Vector::<3>::new(0.2, 1.1, -0.4)),
    );
    let e = Vector::<6>::new(0.01, -0.2, 0.05, 0.3, -0.6, 0.9);
    let x = x0.displaced(&e);
    assert!((x.deviation_from(&x0) - e).amax() < 1e-15);
    assert!((x.rotation_distance(&x0) - e.fixed_rows::<3>(3).norm()).abs() < 1e-15);
    assert!((x.position_distance(&x0) - e.fixed_rows::<3>(0).norm()).abs() < 1e-16);
    // The rotation error is in base axes: R = exp([e_r]ₓ) R₀, not R₀ exp([e_r]ₓ).
    let local = Pose::new(
        x.position,
        x0.rotation * so3::exp(&Vector::<3>::new(0.3, -0.6, 0.9)),
    );
    assert!((local.deviation_from(&x0) - e).amax() > 1e-2);
}
