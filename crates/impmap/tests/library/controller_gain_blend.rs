//! Changing gains while running: the gains follow a first-order filter of the configured time
//! constant, the blended law is the joint law with those gains, and the acceleration command
//! changes smoothly instead of stepping.

use crate::common;
use impmap::control::{ControllerConfig, Input, Mode, Output};
use impmap::force::ConstantForce;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Matrix, Vector};
use std::f64::consts::FRAC_PI_2;

const DT: f64 = 1e-3;

fn force(k: usize) -> Vector<2> {
    let t = k as f64 * DT;
    Vector::<2>::new(2.0 * (2.0 * t).sin(), -10.0 + 3.0 * (3.0 * t).sin())
}

fn start() -> CartesianGains<2> {
    CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap()
}

fn stiff() -> CartesianGains<2> {
    let full = impmap::CartesianImpedance {
        mass: Matrix::<2, 2>::new(30.0, 2.0, 2.0, 20.0),
        damping: Matrix::<2, 2>::new(200.0, 10.0, 10.0, 150.0),
        stiffness: Matrix::<2, 2>::new(250.0, -40.0, -40.0, 180.0),
    };
    CartesianGains::new(full).unwrap()
}

fn controller(mode: Mode, tau: f64) -> common::PlanarController {
    let mut cfg = ControllerConfig::new(
        PlanarArm::fum_scara(),
        mode,
        start(),
        Vector::<2>::new(0.0, FRAC_PI_2),
    );
    cfg.gain_time_constant = tau;
    common::planar_controller(cfg).unwrap()
}

/// Largest per-cycle change of `q̈_cmd` over cycles `from..to`, switching gains at `switch`.
fn max_qdd_step(mode: Mode, tau: f64, switch: usize, from: usize, to: usize) -> f64 {
    let mut ctrl = controller(mode, tau);
    let mut out = Output::default();
    let mut worst: f64 = 0.0;
    for k in 0..to {
        if k == switch {
            ctrl.set_gains(stiff());
        }
        let prev = out.qdd_cmd;
        assert!(!ctrl.update(&Input::new(force(k), DT), &mut out).is_held());
        if k >= from {
            worst = worst.max((out.qdd_cmd - prev).amax());
        }
    }
    worst
}

#[test]
fn gains_follow_a_first_order_filter_with_the_time_constant() {
    let tau = 0.05;
    let mut ctrl = controller(Mode::Joint(Method::Ldmm), tau);
    let mut out = Output::default();
    for k in 0..100 {
        ctrl.update(&Input::new(force(k), DT), &mut out);
    }
    ctrl.set_gains(stiff());
    let (g0, g1) = (*start().impedance(), *stiff().impedance());
    for n in 1..=400 {
        let s = ctrl.update(&Input::new(force(100 + n), DT), &mut out);
        let decay = (-(n as f64) * DT / tau).exp();
        let g = ctrl.gains();
        let err = (g.stiffness - (g1.stiffness + (g0.stiffness - g1.stiffness) * decay))
            .amax()
            .max((g.mass - (g1.mass + (g0.mass - g1.mass) * decay)).amax())
            .max((g.damping - (g1.damping + (g0.damping - g1.damping) * decay)).amax());
        assert!(err < 1e-9, "after {n} cycles: {err:e}");
        assert!(s.contains(impmap::control::Status::BLENDING_GAINS) == ctrl.is_blending());
    }
    // After ~30 τ the blend has snapped onto the target exactly.
    for n in 0..1200 {
        ctrl.update(&Input::new(force(500 + n), DT), &mut out);
    }
    assert!(!ctrl.is_blending());
    assert_eq!(ctrl.gains(), stiff().impedance());
}

#[test]
fn blended_cycles_integrate_the_joint_law_with_the_blended_gains() {
    let method = Method::Cct;
    let mut ctrl = controller(Mode::Joint(method), 0.02);
    let arm = PlanarArm::fum_scara();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    let mut out = Output::default();
    for k in 0..200 {
        ctrl.update(&Input::new(force(k), DT), &mut out);
    }
    ctrl.set_gains(stiff());
    for k in 200..400 {
        let y0 = *ctrl.command();
        ctrl.update(&Input::new(force(k), DT), &mut out);
        // Independent path: validated gains, a fresh JointLaw, one solver step.
        let gains = CartesianGains::new(*ctrl.gains()).unwrap();
        let law = JointLaw::new(method, arm, gains, q0).unwrap();
        let held = ConstantForce(force(k));
        let y: PhaseState<2> = Solver::Ode3.step(&law.driven_by(&held), 0.0, &y0, DT).unwrap();
        let qdd = law.acceleration(&y.pos, &y.vel, &force(k)).unwrap();
        assert!((out.q_cmd - y.pos).amax() < 1e-12 && (out.qd_cmd - y.vel).amax() < 1e-12);
        assert!((out.qdd_cmd - qdd).amax() < 1e-9);
    }
}

#[test]
fn blending_removes_the_acceleration_step_of_a_gain_change() {
    for mode in [Mode::Joint(Method::Ldmm), Mode::Cic] {
        // Normal per-cycle change of q̈ under this force, no gain change at all.
        let normal = max_qdd_step(mode, 0.3, usize::MAX, 1000, 3000);
        let instant = max_qdd_step(mode, 0.0, 1500, 1000, 3000);
        let blended = max_qdd_step(mode, 0.3, 1500, 1000, 3000);
        assert!(
            instant > 20.0 * normal,
            "{mode:?}: an unfiltered switch steps q̈ ({instant:e} vs {normal:e})"
        );
        // A first-order blend spreads the step over τ: the first cycle moves the gains by
        // β = 1 − exp(−dt/τ) of the way, so the step shrinks to about β times the unfiltered one.
        let beta = 1.0 - (-DT / 0.3f64).exp();
        println!("{mode:?}: normal {normal:e}, instant {instant:e}, blended {blended:e}");
        assert!(
            blended < normal + 2.0 * beta * instant,
            "{mode:?}: blended {blended:e}"
        );
        assert!(blended < instant / 50.0);
    }
}
