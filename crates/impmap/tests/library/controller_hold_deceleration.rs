//! A held cycle respects `Limits::max_acceleration`: a command moving at speed when bad data
//! arrives brakes at exactly the limit (velocity per cycle, position by the trapezoid rule)
//! until it is at rest, then stays still; without the limit it stops at once. Good data after
//! the hold continues from the braking state without a jump.

// Per-joint checks index several vectors with the same joint number.
#![allow(clippy::needless_range_loop)]

use crate::common;
use impmap::control::{ControllerConfig, Input, Limits, Mode, Output, Status};
use impmap::force::ConstantForce;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Vector};
use std::f64::consts::FRAC_PI_2;

const DT: f64 = 1e-3;
/// Braking limit [rad/s²] per joint; different per joint so the joints stop on different cycles.
const A_MAX: [f64; 2] = [6.0, 9.0];

fn q0() -> Vector<2> {
    Vector::<2>::new(0.0, FRAC_PI_2)
}

fn gains() -> CartesianGains<2> {
    CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap()
}

fn push() -> Vector<2> {
    Vector::<2>::new(12.0, -30.0)
}

fn controller(mode: Mode, limits: Limits<2>) -> common::PlanarController {
    let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), mode, gains(), q0());
    cfg.limits = limits;
    common::planar_controller(cfg).unwrap()
}

fn braking_limits() -> Limits<2> {
    Limits {
        max_velocity: Some(Vector::<2>::repeat(5.0)),
        max_acceleration: Some(Vector::<2>::from(A_MAX)),
    }
}

/// Runs `n` good cycles of `push()` with cycle time `dt`; returns the last output.
fn spin_up(ctrl: &mut common::PlanarController, n: usize, dt: f64) -> Output<2, 2> {
    let mut out = ctrl.rest_output();
    for _ in 0..n {
        let s = ctrl.update(&Input::new(push(), dt), &mut out);
        assert!(!s.is_held(), "{s}");
    }
    out
}

/// Feeds `bad` until the command is at rest and for 20 cycles more, checking every held cycle
/// against the braking rule with cycle time `h`: `v_k = sign(v₀)·max(|v₀| − k·a·h, 0)` in
/// closed form, `q_k = q_{k−1} + ½(v_{k−1} + v_k)·h`, `qdd_k = (v_k − v_{k−1})/h`. Returns the
/// number of braking cycles.
fn check_braking(
    ctrl: &mut common::PlanarController,
    before: &Output<2, 2>,
    bad: &Input<2, 2>,
    flag: Status,
    h: f64,
) -> usize {
    let v0 = before.qd_cmd;
    let cycles_to_rest = (0..2)
        .map(|i| (v0[i].abs() / (A_MAX[i] * h)).ceil() as usize)
        .max()
        .unwrap();
    assert!(
        cycles_to_rest >= 5,
        "moving fast enough to brake over several cycles: {v0}"
    );
    let mut prev = *before;
    let mut out = *before;
    for k in 1..=cycles_to_rest + 20 {
        let s = ctrl.update(bad, &mut out);
        assert!(s.contains(flag) && s.is_held(), "cycle {k}: {s}");
        let mut v = Vector::<2>::zeros();
        for i in 0..2 {
            v[i] = v0[i].signum() * (v0[i].abs() - k as f64 * A_MAX[i] * h).max(0.0);
        }
        assert!(
            (out.qd_cmd - v).amax() < 1e-12,
            "cycle {k}: qd {} vs {v}",
            out.qd_cmd
        );
        let q = prev.q_cmd + (prev.qd_cmd + v) * (0.5 * h);
        assert!(
            (out.q_cmd - q).amax() < 1e-14,
            "cycle {k}: q {} vs {q}",
            out.q_cmd
        );
        let a = (v - prev.qd_cmd) / h;
        assert!(
            (out.qdd_cmd - a).amax() < 1e-8,
            "cycle {k}: qdd {} vs {a}",
            out.qdd_cmd
        );
        for i in 0..2 {
            assert!(out.qdd_cmd[i].abs() <= A_MAX[i] * (1.0 + 1e-9));
            assert!(
                out.qd_cmd[i].abs() <= prev.qd_cmd[i].abs(),
                "the speed only falls"
            );
            // Braking at exactly the limit while the joint can still lose a full a·h.
            if prev.qd_cmd[i].abs() > A_MAX[i] * h {
                assert!((out.qdd_cmd[i].abs() - A_MAX[i]).abs() < 1e-8 * A_MAX[i]);
            }
        }
        let moving = out.qd_cmd.amax() > 0.0;
        assert_eq!(
            s.contains(Status::ACCELERATION_LIMITED),
            moving,
            "cycle {k}: flagged exactly while braking: {s}"
        );
        if k >= cycles_to_rest {
            assert!(!moving, "cycle {k}: at rest after {cycles_to_rest} cycles");
            assert_eq!(out.qdd_cmd, if k == cycles_to_rest { a } else { Vector::zeros() });
        }
        if k > cycles_to_rest {
            assert_eq!(out.q_cmd, prev.q_cmd, "cycle {k}: still once at rest");
        }
        // The model is where the command is, with its velocity.
        assert_eq!(*ctrl.command(), PhaseState::new(out.q_cmd, out.qd_cmd));
        prev = out;
    }
    cycles_to_rest
}

#[test]
fn nan_wrench_brakes_at_the_acceleration_limit_then_holds_still() {
    for mode in [Mode::Joint(Method::Ldmm), Mode::Joint(Method::Smm), Mode::Cic] {
        let mut ctrl = controller(mode, braking_limits());
        let before = spin_up(&mut ctrl, 150, DT);
        let bad = Input::new(Vector::<2>::new(f64::NAN, -30.0), DT);
        let n = check_braking(&mut ctrl, &before, &bad, Status::HELD_WRENCH_NON_FINITE, DT);
        // Total travel is the stopping distance v₀²/(2a) up to one cycle's worth of rounding.
        let travel = ctrl.command().pos - before.q_cmd;
        for i in 0..2 {
            let v0 = before.qd_cmd[i];
            let ideal = v0 * v0.abs() / (2.0 * A_MAX[i]);
            assert!(
                (travel[i] - ideal).abs() <= v0.abs() * DT,
                "{mode:?} joint {i}: travel {} vs v²/2a {ideal} over {n} cycles",
                travel[i]
            );
        }
        if mode == Mode::Cic {
            // CIC's task-space model follows the command too.
            let x = ctrl.rest_output().x_cmd;
            assert!((ctrl.task_state().pos - (x - ctrl.equilibrium_task())).amax() < 1e-15);
            assert!(ctrl.task_state().vel.amax() < 1e-15);
        }
    }
}

#[test]
fn a_bad_dt_brakes_over_the_last_accepted_cycle_time() {
    // 2 ms good cycles, then NaN cycle times: the braking uses 2 ms and the clock stands still.
    let h = 2e-3;
    let mut ctrl = controller(Mode::Joint(Method::Ldmm), braking_limits());
    let before = spin_up(&mut ctrl, 80, h);
    let t = ctrl.time();
    check_braking(
        &mut ctrl,
        &before,
        &Input::new(push(), f64::NAN),
        Status::HELD_DT_INVALID,
        h,
    );
    assert_eq!(ctrl.time(), t);
}

#[test]
fn without_an_acceleration_limit_a_hold_stops_at_once() {
    let limits = Limits {
        max_velocity: Some(Vector::<2>::repeat(5.0)),
        max_acceleration: None,
    };
    let mut ctrl = controller(Mode::Joint(Method::Ldmm), limits);
    let before = spin_up(&mut ctrl, 150, DT);
    assert!(before.qd_cmd.amax() > 0.01);
    let mut out = before;
    for _ in 0..3 {
        let s = ctrl.update(&Input::new(Vector::<2>::new(f64::NAN, 0.0), DT), &mut out);
        assert!(s.contains(Status::HELD_WRENCH_NON_FINITE) && !s.contains(Status::ACCELERATION_LIMITED));
        assert_eq!(out.q_cmd, before.q_cmd);
        assert_eq!(out.qd_cmd, Vector::<2>::zeros());
        assert_eq!(out.qdd_cmd, Vector::<2>::zeros());
    }
}

#[test]
fn good_data_after_a_hold_continues_from_the_braking_state() {
    let method = Method::Ldmm;
    let law = JointLaw::new(method, PlanarArm::fum_scara(), gains(), q0()).unwrap();
    let mut ctrl = controller(Mode::Joint(method), braking_limits());
    let before = spin_up(&mut ctrl, 150, DT);
    let mut out = before;
    for _ in 0..3 {
        ctrl.update(&Input::new(Vector::<2>::new(0.0, f64::INFINITY), DT), &mut out);
    }
    let braking = out;
    assert!(braking.qd_cmd.amax() > 0.5 * before.qd_cmd.amax(), "still moving");
    // Good data again: the joint law from the braking state (not from rest), followed by the
    // documented saturation of the velocity change at a·dt with the trapezoid position.
    let mut prev = PhaseState::new(braking.q_cmd, braking.qd_cmd);
    let f = ConstantForce(push());
    for k in 0..300 {
        let s = ctrl.update(&Input::new(push(), DT), &mut out);
        assert!(!s.is_held(), "cycle {k}: {s}");
        let y = Solver::Ode3.step(&law.driven_by(&f), 0.0, &prev, DT).unwrap();
        let mut expected = y;
        for i in 0..2 {
            let dv = y.vel[i] - prev.vel[i];
            if dv.abs() > A_MAX[i] * DT {
                expected.vel[i] = prev.vel[i] + (A_MAX[i] * DT).copysign(dv);
                expected.pos[i] = prev.pos[i] + 0.5 * (prev.vel[i] + expected.vel[i]) * DT;
            }
        }
        assert!(
            (out.q_cmd - expected.pos).amax() < 1e-12 && (out.qd_cmd - expected.vel).amax() < 1e-12,
            "cycle {k}: {} {} vs {} {}",
            out.q_cmd,
            out.qd_cmd,
            expected.pos,
            expected.vel
        );
        for i in 0..2 {
            assert!((out.qd_cmd[i] - prev.vel[i]).abs() <= A_MAX[i] * DT * (1.0 + 1e-9));
        }
        prev = PhaseState::new(out.q_cmd, out.qd_cmd);
    }
    // The first good cycle continued at the braking speed: a step of about v·dt, no jump.
    assert!(ctrl.command().pos != braking.q_cmd);
}

#[test]
fn a_singular_stop_takes_precedence_over_the_acceleration_limit_and_recovers() {
    // Braking would carry the command into the stop band, so the singularity takes precedence
    // over the acceleration limit: the command stops at once, above the threshold and on the
    // equilibrium's elbow branch, and every other cycle stays within the limit.
    let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(Method::Ldmm), gains(), q0());
    cfg.limits = braking_limits();
    cfg.singularity_threshold = 0.1;
    cfg.singularity_warning = 0.3;
    let mut ctrl = common::planar_controller(cfg).unwrap();
    let outward = Vector::<2>::new(0.4, 0.3).normalize() * 40.0;
    let mut out = ctrl.rest_output();
    let (mut first_held, mut held_speed, mut hard_stops) = (None, 0.0, 0);
    for k in 0..8000 {
        let prev = out;
        let s = ctrl.update(&Input::new(outward, DT), &mut out);
        let within = (0..2).all(|i| (out.qd_cmd[i] - prev.qd_cmd[i]).abs() <= A_MAX[i] * DT * (1.0 + 1e-9));
        if !within {
            // Only a stop at the threshold may exceed the limit, and it ends at rest.
            assert!(s.contains(Status::HELD_SINGULAR), "cycle {k}: {s}");
            assert_eq!(out.qd_cmd, Vector::<2>::zeros(), "cycle {k}");
            hard_stops += 1;
        }
        assert!(
            out.singularity_measure > 0.1,
            "cycle {k}: {}",
            out.singularity_measure
        );
        assert!(out.q_cmd[1] > 0.0, "cycle {k}: the elbow stays on its branch");
        if s.contains(Status::HELD_SINGULAR) && first_held.is_none() {
            first_held = Some(k);
            held_speed = out.qd_cmd.amax();
        }
    }
    assert!(first_held.is_some());
    // The step that would have ended inside the stop band is refused, and braking from there
    // would enter it too: the command stops at once (and again each time the push creeps it
    // back to the band).
    assert_eq!(held_speed, 0.0);
    assert!(hard_stops >= 1);
    assert_eq!(out.qd_cmd, Vector::<2>::zeros(), "at rest in the end");
    // Releasing the push lets the arm return.
    let rest = out.q_cmd;
    let mut resumed = false;
    for _ in 0..500 {
        resumed |= !ctrl
            .update(&Input::new(Vector::<2>::zeros(), DT), &mut out)
            .is_held();
    }
    assert!(resumed && (out.q_cmd - rest).amax() > 1e-3);
}

/// With the default stop threshold (0.01) the stopping distance from the approach speed is far
/// larger than the margin; braking must not carry the command through θ₂ = 0 onto the other
/// elbow branch (where it would settle at the mirrored pose for good).
#[test]
fn braking_never_crosses_the_singularity() {
    for mode in [Mode::Joint(Method::Ldmm), Mode::Joint(Method::Smm), Mode::Cic] {
        let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), mode, gains(), q0());
        cfg.limits = Limits {
            max_velocity: Some(Vector::<2>::repeat(5.0)),
            max_acceleration: Some(Vector::<2>::repeat(9.0)),
        };
        let mut ctrl = common::planar_controller(cfg).unwrap();
        let outward = Vector::<2>::new(0.4, 0.3).normalize() * 40.0;
        let mut out = ctrl.rest_output();
        let mut held = false;
        for k in 0..6000 {
            let s = ctrl.update(&Input::new(outward, DT), &mut out);
            held |= s.contains(Status::HELD_SINGULAR);
            assert!(out.q_cmd[1] > 0.0, "{mode:?} cycle {k}: θ₂ = {}", out.q_cmd[1]);
        }
        assert!(held, "{mode:?} reached the stop threshold");
        // Released, it returns to the equilibrium, not to a mirrored pose.
        for _ in 0..20_000 {
            ctrl.update(&Input::new(Vector::<2>::zeros(), DT), &mut out);
        }
        assert!(
            (out.q_cmd - q0()).amax() < 1e-3,
            "{mode:?} settled at {:?}",
            out.q_cmd
        );
    }
}
