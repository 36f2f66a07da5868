//! On the UR5 with a 6-D pose task, LDMM's joint law reproduces Cartesian impedance on SE(3)
//! (integrated on the group) to the integrators' error, under a force pulse and then a moment
//! pulse (spec §8): position and rotation errors ≤ 1e-9 over every step. SMM and CCT miss by
//! millimetres and milliradians; with no wrench every model rests, and for small wrenches
//! SMM's error grows as the square of the wrench.

use super::common::{force_then_moment as wrench, pose_gains as gains, ur5, ur5_q0 as q0};
use impmap::force::ForceProfile;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::se3::CicPoseLaw;
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::TaskPose;
use impmap::Vector;

/// Max position [m] and rotation [rad] error of `method` against CIC over every step.
fn max_errors(
    method: Method,
    force: &ForceProfile<6>,
    solver: Solver,
    h: f64,
    t_end: f64,
) -> (f64, f64, f64) {
    let chain = ur5();
    let law = JointLaw::new(method, chain.clone(), gains(), q0()).unwrap();
    let cic = CicPoseLaw::new(gains(), chain.pose(&q0()));
    let (jsys, csys) = (law.driven_by(force), cic.driven_by(force));
    let mut q = PhaseState::new(q0(), Vector::zeros());
    let mut x = cic.rest();
    let (mut ep, mut er, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    let steps = (t_end / h).round() as usize;
    for i in 0..steps {
        let t = i as f64 * h;
        q = solver.step(&jsys, t, &q, h).unwrap();
        x = solver.step_group(&csys, t, &x, h).unwrap();
        let pose = chain.pose(&q.pos);
        let ref_pose = CicPoseLaw::pose(&x);
        ep = ep.max(pose.position_distance(&ref_pose));
        er = er.max(pose.rotation_distance(&ref_pose));
        peak = peak.max(ref_pose.deviation_from(cic.equilibrium()).norm());
    }
    (ep, er, peak)
}

#[test]
fn ldmm_equals_cic_on_se3_and_smm_cct_miss() {
    let force = wrench(1.0);
    let (ep, er, peak) = max_errors(Method::Ldmm, &force, Solver::Ode3, 1e-3, 3.0);
    assert!(peak > 0.1, "the reference must move far: {peak}");
    assert!(ep <= 1e-9 && er <= 1e-9, "LDMM vs CIC: {ep:e} m, {er:e} rad");
    for m in [Method::Smm, Method::Cct] {
        let (ep, er, _) = max_errors(m, &force, Solver::Ode3, 1e-3, 3.0);
        assert!(ep > 1e-3 || er > 1e-3, "{m}: {ep:e} m, {er:e} rad");
    }
}

#[test]
fn smm_error_grows_as_the_square_of_a_small_wrench() {
    let e = |s: f64| {
        let (ep, er, _) = max_errors(Method::Smm, &wrench(s), Solver::Ode3, 2e-3, 2.0);
        ep.max(er)
    };
    let (e1, e2) = (e(0.01), e(0.02));
    let slope = (e2 / e1).log2();
    assert!(
        (slope - 2.0).abs() < 0.05,
        "log–log slope {slope:.4} ({e1:e}, {e2:e})"
    );
    let (ep, er, _) = max_errors(Method::Smm, &wrench(0.0), Solver::Ode3, 2e-3, 0.5);
    assert!(
        ep < 1e-15 && er < 1e-15,
        "at rest without a wrench: {ep:e}, {er:e}"
    );
}
