//! A controller reset at a measured pose away from `θ₀` starts its command there, at rest, and
//! LDMM's command then returns to `X₀` as Cartesian impedance does from that displacement: each
//! axis of a diagonal impedance follows `m ë + d ė + k e = 0` from `e(0) = X(q) − X₀`,
//! `ė(0) = 0` (closed form).

use impmap::control::{Controller, ControllerConfig, Input, Mode, Output};
use impmap::mapping::Method;
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianGains, Vector};
use std::f64::consts::FRAC_PI_2;

/// `e(t)` of `m ë + d ė + k e = 0`, underdamped, from `e0` at rest.
fn free_decay(m: f64, d: f64, k: f64, e0: f64, t: f64) -> f64 {
    let (wn, zeta) = ((k / m).sqrt(), d / (2.0 * (k * m).sqrt()));
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    e0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin())
}

#[test]
fn ldmm_reset_at_a_measured_pose_returns_to_the_equilibrium_as_cartesian_impedance_does() {
    let (m, d, k) = (2.0, 8.0, 50.0); // ω_n = 5 rad/s, ζ = 0.4
    let gains = CartesianGains::diagonal([m; 2], [d; 2], [k; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let arm = PlanarArm::fum_scara();
    let x0 = arm.forward_kinematics(&q0);
    let cfg = ControllerConfig::new(arm, Mode::Joint(Method::Ldmm), gains, q0);
    let mut ctrl = Controller::new(cfg).unwrap();
    let q = Vector::<2>::new(0.3, 1.2);
    ctrl.reset_at(&q);
    let rest = ctrl.rest_output();
    assert_eq!(rest.q_cmd, q, "the command starts at the measured pose");
    let e0 = arm.forward_kinematics(&q) - x0;
    assert!(e0.amax() > 0.05, "a large displacement: {e0}");
    let mut out = Output::default();
    let h = 1e-3;
    let mut worst: f64 = 0.0;
    for n in 1..=3000 {
        let s = ctrl.update(&Input::new(Vector::zeros(), h), &mut out);
        assert!(!s.is_held(), "{s}");
        let e = arm.forward_kinematics(&out.q_cmd) - x0;
        let t = n as f64 * h;
        for (ea, e0a) in e.iter().zip(e0.iter()) {
            worst = worst.max((ea - free_decay(m, d, k, *e0a, t)).abs());
        }
    }
    assert!(
        worst < 1e-7,
        "LDMM's command leaves the free decay of Cartesian impedance by {worst:e} m"
    );
    // After 3 s, six of the envelope's time constants 1/(ζ ω_n) = 0.5 s, it is back near X₀.
    let e = arm.forward_kinematics(&out.q_cmd) - x0;
    assert!(e.amax() < 0.01 * e0.amax(), "{e}");
}

#[test]
fn a_reset_at_the_equilibrium_is_the_plain_reset_and_a_non_finite_pose_is_ignored() {
    let gains = CartesianGains::diagonal([2.0; 2], [8.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let cfg = || ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(Method::Ldmm), gains, q0);
    let mut a = Controller::new(cfg()).unwrap();
    let mut b = Controller::new(cfg()).unwrap();
    let mut out = Output::default();
    for _ in 0..50 {
        a.update(&Input::new(Vector::<2>::new(1.0, -3.0), 1e-3), &mut out);
        b.update(&Input::new(Vector::<2>::new(-2.0, 4.0), 1e-3), &mut out);
    }
    a.reset();
    b.reset_at(&q0);
    assert_eq!(a.rest_output().q_cmd, b.rest_output().q_cmd);
    assert_eq!(a.rest_output().x_cmd, b.rest_output().x_cmd);
    b.reset_at(&Vector::<2>::new(f64::NAN, 1.0));
    assert_eq!(b.rest_output().q_cmd, q0);
}
