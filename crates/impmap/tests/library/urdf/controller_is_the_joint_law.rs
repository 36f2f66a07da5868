//! On the Panda's pose task with null space, the controller's joint modes are exactly the
//! project's joint law, bit for bit: one cycle is one solver step of `JointLaw` with the cycle's
//! wrench held, and the acceleration command is the law's acceleration at the new command. The
//! controller reuses the last cycle's final evaluation as the next cycle's first stage; the
//! run includes what must invalidate it (a rejected wrench that stops the command, a gain
//! change), so a stale reuse would show here as a differing bit. The reported singularity
//! measure is, bit for bit, the chain's answer to the warning threshold's query at the command
//! (the controller takes it from the law's own computation where that gives the same bits).

use super::common::pose_gains;
use super::controller_pose_task::{nullspace7, panda_chain, panda_q0};
use impmap::control::{Controller, ControllerConfig, Input, Mode, DEFAULT_SINGULARITY_WARNING};
use impmap::force::ConstantForce;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::SerialChain;
use impmap::{CartesianGains, Vector};

fn wrench(k: usize) -> Vector<6> {
    let t = k as f64 * 1e-3;
    let s = (std::f64::consts::PI * t / 0.6).sin();
    Vector::<6>::new(20.0 * s, -12.0 * s * s, 8.0, 0.6 * s, -0.4, 0.3 * s * s)
}

fn stiffer() -> CartesianGains<6> {
    CartesianGains::diagonal(
        [5.0, 5.0, 5.0, 0.05, 0.05, 0.05],
        [110.0, 110.0, 110.0, 2.0, 2.0, 2.0],
        [600.0, 600.0, 600.0, 20.0, 20.0, 20.0],
    )
    .unwrap()
}

fn check(method: Method) {
    let chain = panda_chain();
    let q0 = panda_q0();
    let mut cfg = ControllerConfig::new(&chain, Mode::Joint(method), pose_gains(), q0);
    cfg.nullspace = Some(nullspace7());
    cfg.gain_time_constant = 0.0;
    let mut ctrl = Controller::new(cfg).unwrap();
    let mut out = ctrl.rest_output();
    let mut law = JointLaw::redundant(method, &chain, pose_gains(), nullspace7(), q0).unwrap();
    let mut y = PhaseState::new(q0, Vector::zeros());
    let dt = 1e-3;
    let mut moved: f64 = 0.0;
    for k in 0..1200 {
        if k == 700 {
            ctrl.set_gains(stiffer());
            law.set_gains(stiffer());
        }
        let rejected = k == 400 || k == 401;
        let w = if rejected {
            Vector::<6>::repeat(f64::NAN)
        } else {
            wrench(k)
        };
        let status = ctrl.update(&Input::new(w, dt), &mut out);
        assert_eq!(status.is_held(), rejected, "{method:?} cycle {k}: {status}");
        if rejected {
            // A held cycle stops the command where it is.
            y.vel = Vector::zeros();
            assert_eq!((out.q_cmd, out.qd_cmd), (y.pos, y.vel), "{method:?} cycle {k}");
            continue;
        }
        let held = ConstantForce(w);
        y = Solver::Ode3.step(&law.driven_by(&held), 0.0, &y, dt).unwrap();
        let qdd = law.acceleration(&y.pos, &y.vel, &w).unwrap();
        assert_eq!(out.q_cmd, y.pos, "{method:?} cycle {k}: position");
        assert_eq!(out.qd_cmd, y.vel, "{method:?} cycle {k}: velocity");
        assert_eq!(out.qdd_cmd, qdd, "{method:?} cycle {k}: acceleration");
        let j = SerialChain::<7, 6>::jacobian(&chain, &y.pos);
        let measure = SerialChain::<7, 6>::singularity_measure_above(&chain, &j, DEFAULT_SINGULARITY_WARNING);
        assert_eq!(out.singularity_measure, measure, "{method:?} cycle {k}: measure");
        moved = moved.max((y.pos - q0).amax());
    }
    // Not a trivial run: the joints moved by a tenth of a radian or so.
    assert!(moved > 0.02, "{method:?}: the arm moved {moved} rad");
}

#[test]
fn ldmm_and_smm_on_the_panda_are_their_joint_laws_bit_for_bit() {
    check(Method::Ldmm);
    check(Method::Smm);
}

#[test]
fn cct_on_the_panda_is_its_joint_law_bit_for_bit() {
    check(Method::Cct);
}
