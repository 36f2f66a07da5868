//! The joint modes of the controller integrate exactly the project's joint law: one cycle is
//! `substeps` solver steps of `JointLaw` with the cycle's force held (zero-order hold), and the
//! acceleration command is the law's acceleration at the commanded state.

use impmap::control::{Controller, ControllerConfig, Input, Mode, Output};
use impmap::force::ConstantForce;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::{JointLaw, DEFAULT_SINGULARITY_THRESHOLD};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Vector};
use std::f64::consts::FRAC_PI_2;

fn force_at(k: usize) -> Vector<2> {
    let t = k as f64 * 1e-3;
    Vector::<2>::new(6.0 * (1.3 * t).sin(), -12.0 * (0.7 * t).sin().powi(2) - 2.0)
}

fn dt_at(k: usize, jitter: bool) -> f64 {
    if jitter {
        1e-3 * (1.0 + 0.3 * ((k * 7919) % 13) as f64 / 13.0 - 0.15)
    } else {
        1e-3
    }
}

fn check(method: Method, solver: Solver, substeps: usize, jitter: bool) {
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
    // One robot description, borrowed by both the controller and the law.
    let arm = PlanarArm::fum_scara();
    let mut cfg = ControllerConfig::new(&arm, Mode::Joint(method), gains, q0);
    cfg.solver = solver;
    cfg.substeps = substeps;
    let mut ctrl = Controller::new(cfg).unwrap();
    let law = JointLaw::with_threshold(method, &arm, gains, q0, DEFAULT_SINGULARITY_THRESHOLD).unwrap();

    let mut y = PhaseState::new(q0, Vector::zeros());
    let mut t = 0.0;
    let mut out = Output::default();
    let mut max_dev: f64 = 0.0;
    for k in 0..3000 {
        let (f, dt) = (force_at(k), dt_at(k, jitter));
        let status = ctrl.update(&Input::new(f, dt), &mut out);
        assert!(!status.is_held(), "cycle {k}: {status}");
        let h = dt / substeps as f64;
        let held = ConstantForce(f);
        let sys = law.driven_by(&held);
        for _ in 0..substeps {
            y = solver.step(&sys, t, &y, h).unwrap();
            t += h;
        }
        let qdd = law.acceleration(&y.pos, &y.vel, &f).unwrap();
        let dev = (out.q_cmd - y.pos)
            .amax()
            .max((out.qd_cmd - y.vel).amax())
            .max((out.qdd_cmd - qdd).amax() * 1e-3);
        max_dev = max_dev.max(dev);
        assert_eq!(out.force, f, "raw sensor config must pass the force through");
    }
    assert!(
        max_dev < 1e-12,
        "{method} {solver} x{substeps}: deviation {max_dev:e}"
    );
    // The run is not trivial: the arm moved by centimetres.
    assert!((y.pos - q0).amax() > 1e-2);
}

#[test]
fn ldmm_controller_is_the_ldmm_joint_law() {
    check(Method::Ldmm, Solver::Ode3, 1, false);
    check(Method::Ldmm, Solver::Ode3, 4, true);
}

#[test]
fn smm_and_cct_controllers_are_their_joint_laws() {
    check(Method::Smm, Solver::Ode3, 1, true);
    check(Method::Cct, Solver::Ode3, 2, false);
}

#[test]
fn every_solver_is_honoured() {
    for solver in Solver::ALL {
        check(Method::Ldmm, solver, 1, false);
    }
}

#[test]
fn solver_choice_changes_the_result() {
    // Guards the test above: two solvers give measurably different commands at 1 kHz.
    let run = |solver| {
        let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
        let q0 = Vector::<2>::new(0.0, FRAC_PI_2);
        let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(Method::Ldmm), gains, q0);
        cfg.solver = solver;
        let mut ctrl = Controller::new(cfg).unwrap();
        let mut out = Output::default();
        for k in 0..500 {
            ctrl.update(&Input::new(force_at(k) * 5.0, 1e-3), &mut out);
        }
        out.q_cmd
    };
    assert!((run(Solver::Ode1) - run(Solver::Ode4)).amax() > 1e-9);
}
