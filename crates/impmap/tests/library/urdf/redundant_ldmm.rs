//! A redundant arm (the 7-joint Panda, 6-D pose task) with null-space impedance (spec §9):
//! LDMM's task motion is exactly CIC on SE(3) (≤ 1e-9 m and rad over every step) whatever the
//! null-space gains; started displaced along the self-motion manifold with no wrench, LDMM's
//! tip stays at its pose (≤ 1e-9) while the posture settles, where SMM and CCT move the tip by
//! millimetres; and without null-space gains the law is refused with the reason.

use super::common::{panda, pose_gains as gains};
use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::{PhaseState, Solver};
use impmap::law::nullspace::{projector, NullSpaceGains};
use impmap::law::se3::CicPoseLaw;
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::{Chain, TaskPose};
use impmap::{Error, Vector};

fn q0() -> Vector<7> {
    Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8])
}

fn nullspace() -> NullSpaceGains<7> {
    NullSpaceGains::scalar(0.2, 4.0, 10.0).unwrap()
}

fn chain() -> Chain<7> {
    panda().with_reference(&q0()).unwrap()
}

#[test]
fn ldmm_task_motion_is_cic_on_a_redundant_arm() {
    let c = chain();
    let force = ForceProfile::new(vec![
        ForceSegment::new(
            PulseShape::Sin2,
            0.0,
            1.0,
            25.0,
            Vector::<6>::new(0.3, -1.0, 0.2, 0.0, 0.0, 0.0),
        )
        .unwrap(),
        ForceSegment::new(
            PulseShape::Sin2,
            1.0,
            1.0,
            2.0,
            Vector::<6>::new(0.0, 0.0, 0.0, -0.4, 0.2, 1.0),
        )
        .unwrap(),
    ]);
    let law = JointLaw::redundant(Method::Ldmm, &c, gains(), nullspace(), q0()).unwrap();
    let cic = CicPoseLaw::new(gains(), c.pose(&q0()));
    let (js, cs) = (law.driven_by(&force), cic.driven_by(&force));
    let (mut q, mut x) = (PhaseState::new(q0(), Vector::zeros()), cic.rest());
    let (mut ep, mut er, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    let h = 1e-3;
    for i in 0..3000 {
        let t = i as f64 * h;
        q = Solver::Ode3.step(&js, t, &q, h).unwrap();
        x = Solver::Ode3.step_group(&cs, t, &x, h).unwrap();
        let (p, r) = (c.pose(&q.pos), CicPoseLaw::pose(&x));
        ep = ep.max(p.position_distance(&r));
        er = er.max(p.rotation_distance(&r));
        peak = peak.max(r.deviation_from(cic.equilibrium()).norm());
    }
    assert!(peak > 0.05, "{peak}");
    assert!(
        ep <= 1e-9 && er <= 1e-9,
        "LDMM vs CIC on the Panda: {ep:e} m, {er:e} rad"
    );
}

/// A posture `offset` rad along the self-motion manifold from `q0`: same tip pose.
fn self_motion(c: &Chain<7>, offset: f64) -> Vector<7> {
    let target = c.pose(&q0());
    let mut q = q0();
    let n_steps = 300;
    let mut last = Vector::<7>::zeros();
    for _ in 0..n_steps {
        let p = projector(&c.jacobian6(&q), 0.0).unwrap();
        // The null space is one-dimensional: P = n nᵀ; keep the direction continuous.
        let mut n = p.column(0).into_owned();
        for k in 1..7 {
            if p.column(k).norm() > n.norm() {
                n = p.column(k).into_owned();
            }
        }
        n /= n.norm();
        if n.dot(&last) < 0.0 {
            n = -n;
        }
        last = n;
        q += n * (offset / n_steps as f64);
        // Newton back onto the pose.
        for _ in 0..3 {
            let j = c.jacobian6(&q);
            let e = c.pose(&q).deviation_from(&target);
            let jjt = j * j.transpose();
            q -= j.transpose() * jjt.try_inverse().unwrap() * e;
        }
    }
    q
}

#[test]
fn pure_self_motion_keeps_ldmm_s_tip_still_and_moves_smm_and_cct() {
    let c = chain();
    let q_start = self_motion(&c, 0.3);
    let x0 = c.pose(&q0());
    assert!(c.pose(&q_start).deviation_from(&x0).norm() < 1e-12);
    assert!((q_start - q0()).norm() > 0.25);
    let none = ForceProfile::<6>::new(vec![]);
    let mut moved = Vec::new();
    for m in [Method::Ldmm, Method::Smm, Method::Cct] {
        let law = JointLaw::redundant(m, &c, gains(), nullspace(), q0()).unwrap();
        let sys = law.driven_by(&none);
        let mut q = PhaseState::new(q_start, Vector::zeros());
        let mut tip: f64 = 0.0;
        let h = 1e-3;
        for i in 0..4000 {
            q = Solver::Ode3.step(&sys, i as f64 * h, &q, h).unwrap();
            tip = tip.max(c.pose(&q.pos).deviation_from(&x0).norm());
        }
        moved.push((m, tip, (q.pos - q0()).norm()));
    }
    let (_, ldmm_tip, ldmm_posture) = moved[0];
    assert!(ldmm_tip <= 1e-9, "LDMM's tip moved {ldmm_tip:e}");
    assert!(
        ldmm_posture < 0.05,
        "the posture settles toward θ₀: {ldmm_posture}"
    );
    for &(m, tip, _) in &moved[1..] {
        assert!(
            tip > 1e-3,
            "{m} should move the tip (by millimetres), moved {tip:e}"
        );
    }
}

#[test]
fn a_redundant_law_without_null_space_gains_is_refused_with_the_reason() {
    let c = chain();
    let e = JointLaw::new(Method::Ldmm, &c, gains(), q0()).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::InvalidParameter { .. }), "{msg}");
    assert!(msg.contains("null-space") && msg.contains("JᵀM_xJ"), "{msg}");
}
