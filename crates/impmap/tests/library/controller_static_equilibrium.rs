//! Under a constant force the LDMM controller settles where Cartesian impedance does,
//! `X = X₀ + K_x⁻¹ F` (closed form), also for full stiffness matrices; SMM does not.

use impmap::control::{damping_from_ratio, Controller, ControllerConfig, Input, Mode, Output};
use impmap::mapping::Method;
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianGains, CartesianImpedance, Matrix, Vector};
use std::f64::consts::FRAC_PI_2;

/// Runs 60 s at 1 kHz: the slowest Table 2 mode decays as exp(−0.44 t), far below 1e-9 by then.
fn settle(method: Method, imp: CartesianImpedance<2>, f: Vector<2>) -> (Vector<2>, Output<2, 2>) {
    let gains = CartesianGains::new(imp).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let cfg = ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(method), gains, q0);
    let mut ctrl = Controller::new(cfg).unwrap();
    let mut out = Output::default();
    for _ in 0..60_000 {
        let s = ctrl.update(&Input::new(f, 1e-3), &mut out);
        assert!(!s.is_held(), "{s}");
    }
    (*ctrl.equilibrium_task(), out)
}

#[test]
fn ldmm_settles_at_the_cic_equilibrium_diagonal_gains() {
    let imp = CartesianImpedance::diagonal([25.0; 2], [125.0; 2], [50.0; 2]);
    let f = Vector::<2>::new(3.0, -8.0);
    let (x0, out) = settle(Method::Ldmm, imp, f);
    let expected = x0 + Vector::<2>::new(3.0 / 50.0, -8.0 / 50.0);
    let x = PlanarArm::fum_scara().forward_kinematics(&out.q_cmd);
    assert!((x - expected).amax() < 1e-9, "x = {x}, expected {expected}");
    assert!(out.qd_cmd.amax() < 1e-9);
    assert!((out.x_cmd - x).amax() < 1e-15);
}

#[test]
fn ldmm_settles_at_the_cic_equilibrium_full_gains() {
    let mass = Matrix::<2, 2>::new(20.0, 4.0, 4.0, 30.0);
    let stiffness = Matrix::<2, 2>::new(80.0, -25.0, -25.0, 60.0);
    let damping = damping_from_ratio(&mass, &stiffness, 1.0).unwrap();
    let imp = CartesianImpedance {
        mass,
        damping,
        stiffness,
    };
    let f = Vector::<2>::new(-4.0, -9.0);
    let (x0, out) = settle(Method::Ldmm, imp, f);
    let expected = x0 + stiffness.try_inverse().unwrap() * f;
    let x = PlanarArm::fum_scara().forward_kinematics(&out.q_cmd);
    assert!((x - expected).amax() < 1e-9, "x = {x}, expected {expected}");
}

#[test]
fn smm_misses_the_cic_equilibrium_at_large_displacement() {
    let imp = CartesianImpedance::diagonal([25.0; 2], [125.0; 2], [50.0; 2]);
    let f = Vector::<2>::new(0.0, -10.0);
    let (x0, out) = settle(Method::Smm, imp, f);
    let expected = x0 + f / 50.0;
    let x = PlanarArm::fum_scara().forward_kinematics(&out.q_cmd);
    assert!(
        (x - expected).amax() > 1e-3,
        "SMM is only first-order exact: {x} vs {expected}"
    );
}
