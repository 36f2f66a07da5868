//! CIC mode integrates Cartesian impedance in task space and maps it to joints by exact
//! inverse kinematics: `X(q_cmd)` is the CIC trajectory, `J q̇_cmd` its velocity and
//! `J q̈_cmd + J̇ q̇_cmd` its acceleration.

use crate::common;
use impmap::control::{ControllerConfig, Input, Mode, Output};
use impmap::force::ConstantForce;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::CicLaw;
use impmap::mapping::Method;
use impmap::robot::{PlanarArm, SerialChain};
use impmap::{CartesianGains, Vector};
use std::f64::consts::FRAC_PI_2;

fn force_at(k: usize) -> Vector<2> {
    let t = k as f64 * 1e-3;
    Vector::<2>::new(-9.0 * (0.9 * t).sin(), -15.0 * (0.5 * t).sin().powi(2))
}

#[test]
fn cic_mode_reproduces_the_cic_law_through_exact_ik() {
    let arm = PlanarArm::fum_scara();
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let mut cfg = ControllerConfig::new(arm, Mode::Cic, gains, q0);
    cfg.substeps = 2;
    let mut ctrl = common::planar_controller(cfg).unwrap();
    let law = CicLaw::new(gains);
    let x0 = arm.forward_kinematics(&q0);
    let mut y = PhaseState::new(Vector::<2>::zeros(), Vector::zeros());
    let mut out = Output::default();
    let mut peak: f64 = 0.0;
    for k in 0..6000 {
        let f = force_at(k);
        let s = ctrl.update(&Input::new(f, 1e-3), &mut out);
        assert!(!s.is_held(), "{s}");
        let held = ConstantForce(f);
        for i in 0..2 {
            y = Solver::Ode3
                .step(&law.driven_by(&held), (2 * k + i) as f64 * 5e-4, &y, 5e-4)
                .unwrap();
        }
        let x = arm.forward_kinematics(&out.q_cmd);
        assert!(
            (x - (x0 + y.pos)).amax() < 1e-12,
            "cycle {k}: X(q_cmd) = {x}, CIC {}",
            x0 + y.pos
        );
        let kin = arm.kinematic_state(&out.q_cmd, &out.qd_cmd, &f);
        assert!((kin.j * out.qd_cmd - y.vel).amax() < 1e-12);
        let xdd = law.acceleration(&y.pos, &y.vel, &f);
        assert!((kin.j * out.qdd_cmd + kin.j_dot * out.qd_cmd - xdd).amax() < 1e-10);
        // Same branch as the equilibrium, no 2π jumps.
        assert!(out.q_cmd[1].sin() > 0.0 && (out.q_cmd - q0).amax() < 1.0);
        peak = peak.max(y.pos.norm());
    }
    assert!(peak > 0.1, "the run must move far from equilibrium (peak {peak})");
}

#[test]
fn cic_mode_and_ldmm_agree_up_to_integration_error() {
    // LDMM is CIC exactly while J is invertible (spec §3): the two controllers, integrating in
    // different coordinates, agree to the solver's accuracy, far below the displacement.
    let arm = PlanarArm::fum_scara();
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let mut cic = common::planar_controller(ControllerConfig::new(arm, Mode::Cic, gains, q0)).unwrap();
    let mut ldmm =
        common::planar_controller(ControllerConfig::new(arm, Mode::Joint(Method::Ldmm), gains, q0)).unwrap();
    let (mut a, mut b) = (Output::default(), Output::default());
    let mut worst: f64 = 0.0;
    for k in 0..6000 {
        let input = Input::new(force_at(k), 1e-3);
        cic.update(&input, &mut a);
        ldmm.update(&input, &mut b);
        worst = worst.max((a.x_cmd - b.x_cmd).amax());
    }
    assert!(worst < 1e-8, "LDMM vs CIC mode: {worst:e} m");
}
