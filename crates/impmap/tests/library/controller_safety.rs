//! Safety behaviour: velocity and acceleration saturation, held commands on bad data and at
//! the singularity stop, recovery afterwards, and the singularity warning before the stop.

use crate::common;
use impmap::control::{ControllerConfig, Input, Limits, Mode, Output, SensorConfig, Status};
use impmap::force::ConstantForce;
use impmap::integrate::{PhaseState, Solver};
use impmap::law::JointLaw;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Vector};
use std::f64::consts::FRAC_PI_2;

const DT: f64 = 1e-3;

fn q0() -> Vector<2> {
    Vector::<2>::new(0.0, FRAC_PI_2)
}

fn gains() -> CartesianGains<2> {
    CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap()
}

fn config(mode: Mode) -> ControllerConfig<PlanarArm<2>, 2, 2> {
    ControllerConfig::new(PlanarArm::fum_scara(), mode, gains(), q0())
}

/// Peak |q̇| (or |Δq|/dt), |Δq̇|/dt and |q̈| of a run under a strong push, and whether flags were raised.
fn push_run(limits: Limits<2>) -> (Vector<2>, Vector<2>, Vector<2>, Status) {
    let mut cfg = config(Mode::Joint(Method::Ldmm));
    cfg.limits = limits;
    let mut ctrl = common::planar_controller(cfg).unwrap();
    let mut out = ctrl.rest_output();
    let (mut vmax, mut amax, mut qdd_max) =
        (Vector::<2>::zeros(), Vector::<2>::zeros(), Vector::<2>::zeros());
    let mut seen = Status::OK;
    for k in 0..1500 {
        let prev = out;
        let f = Vector::<2>::new(-30.0, if k < 700 { -40.0 } else { 40.0 });
        seen |= ctrl.update(&Input::new(f, DT), &mut out);
        for i in 0..2 {
            vmax[i] = vmax[i].max(out.qd_cmd[i].abs());
            amax[i] = amax[i].max((out.qd_cmd[i] - prev.qd_cmd[i]).abs() / DT);
            qdd_max[i] = qdd_max[i].max(out.qdd_cmd[i].abs());
            // The position rate counts as velocity too.
            vmax[i] = vmax[i].max((out.q_cmd[i] - prev.q_cmd[i]).abs() / DT);
        }
    }
    (vmax, amax, qdd_max, seen)
}

#[test]
fn velocity_and_acceleration_commands_are_saturated_and_flagged() {
    let (v_free, a_free, _, s_free) = push_run(Limits::default());
    assert!(!s_free.intersects(Status::VELOCITY_LIMITED | Status::ACCELERATION_LIMITED));
    let vlim = Vector::<2>::new(0.6 * v_free[0], 0.5 * v_free[1]);
    let alim = Vector::<2>::new(0.7 * a_free[0], 0.6 * a_free[1]);
    let (v, a, qdd, s) = push_run(Limits {
        max_velocity: Some(vlim),
        max_acceleration: Some(alim),
    });
    assert!(
        s.contains(Status::VELOCITY_LIMITED | Status::ACCELERATION_LIMITED),
        "{s}"
    );
    assert!(!s.is_held());
    for i in 0..2 {
        assert!(
            v[i] <= vlim[i] * (1.0 + 1e-12),
            "joint {i}: |q̇| {} > {}",
            v[i],
            vlim[i]
        );
        assert!(
            a[i] <= alim[i] * (1.0 + 1e-9),
            "joint {i}: |Δq̇|/dt {} > {}",
            a[i],
            alim[i]
        );
        assert!(qdd[i] <= alim[i] * (1.0 + 1e-12));
        // The limits are reached, not merely respected.
        assert!(v[i] > 0.999 * vlim[i] && a[i] > 0.999 * alim[i]);
    }
}

/// Runs `n` good cycles, then one bad input, then good cycles again; checks the hold and
/// that the resumed commands are the joint law integrated from the held command at rest.
fn hold_and_recover(bad: Input<2, 2>, flag: Status, sensor: SensorConfig<2>) {
    let method = Method::Ldmm;
    let mut cfg = config(Mode::Joint(method));
    cfg.sensor = sensor;
    let mut ctrl = common::planar_controller(cfg).unwrap();
    let law = JointLaw::new(method, PlanarArm::fum_scara(), gains(), q0()).unwrap();
    let f = Vector::<2>::new(4.0, -12.0);
    let mut out = Output::default();
    for _ in 0..300 {
        assert!(ctrl.update(&Input::new(f, DT), &mut out).is_ok());
    }
    let before = out;
    assert!(before.qd_cmd.amax() > 1e-3, "moving when the bad sample arrives");
    let time_before = ctrl.time();
    let s = ctrl.update(&bad, &mut out);
    assert!(s.contains(flag) && s.is_held(), "{s}");
    assert_eq!(out.status, s);
    assert_eq!(out.q_cmd, before.q_cmd, "last safe command held");
    assert_eq!(out.qd_cmd, Vector::<2>::zeros());
    assert_eq!(out.qdd_cmd, Vector::<2>::zeros());
    assert!(out.q_cmd.iter().chain(out.x_cmd.iter()).all(|v| v.is_finite()));
    if flag == Status::HELD_DT_INVALID {
        assert_eq!(ctrl.time(), time_before, "time does not advance on a bad dt");
    }
    // Recovery: from the held command, at rest, exactly the joint law again.
    let mut y = PhaseState::new(before.q_cmd, Vector::zeros());
    let held = ConstantForce(f);
    for k in 0..200 {
        let s = ctrl.update(&Input::new(f, DT), &mut out);
        assert!(s.is_ok(), "cycle {k} after the bad sample: {s}");
        y = Solver::Ode3.step(&law.driven_by(&held), 0.0, &y, DT).unwrap();
        assert!((out.q_cmd - y.pos).amax() < 1e-12 && (out.qd_cmd - y.vel).amax() < 1e-12);
    }
}

#[test]
fn bad_measurements_hold_the_last_command_then_recover() {
    let f = Vector::<2>::new(4.0, -12.0);
    let raw = SensorConfig::default();
    hold_and_recover(
        Input::new(Vector::<2>::new(f64::NAN, -12.0), DT),
        Status::HELD_WRENCH_NON_FINITE,
        raw,
    );
    hold_and_recover(
        Input::new(Vector::<2>::new(4.0, f64::INFINITY), DT),
        Status::HELD_WRENCH_NON_FINITE,
        raw,
    );
    let limited = SensorConfig {
        max_force: Some(100.0),
        ..raw
    };
    hold_and_recover(
        Input::new(Vector::<2>::new(80.0, -80.0), DT),
        Status::HELD_WRENCH_OVER_LIMIT,
        limited,
    );
    hold_and_recover(Input::new(f, 0.0), Status::HELD_DT_INVALID, raw);
    hold_and_recover(Input::new(f, -DT), Status::HELD_DT_INVALID, raw);
    hold_and_recover(Input::new(f, f64::NAN), Status::HELD_DT_INVALID, raw);
    hold_and_recover(Input::new(f, 1.0), Status::HELD_DT_INVALID, raw);
    let nan_q = Input {
        q_measured: Some(Vector::<2>::new(0.0, f64::NAN)),
        ..Input::new(f, DT)
    };
    hold_and_recover(nan_q, Status::HELD_Q_MEASURED_NON_FINITE, raw);
}

#[test]
fn measured_positions_give_the_tracking_error() {
    let mut ctrl = common::planar_controller(config(Mode::Joint(Method::Ldmm))).unwrap();
    let mut out = Output::default();
    let f = Vector::<2>::new(0.0, -10.0);
    ctrl.update(&Input::new(f, DT), &mut out);
    let sent = out.q_cmd;
    let lagging = sent - Vector::<2>::new(1e-4, -2e-4);
    let input = Input {
        q_measured: Some(lagging),
        ..Input::new(f, DT)
    };
    ctrl.update(&input, &mut out);
    assert!((out.tracking_error.unwrap() - Vector::<2>::new(1e-4, -2e-4)).amax() < 1e-15);
}

/// Pushes the arm outward until it stretches toward the θ₂ = 0 singularity; returns the first
/// cycle with a warning, the first held cycle and the controller.
fn stretch(
    mode: Mode,
    stop: f64,
    warn: f64,
) -> (Option<usize>, Option<usize>, Status, common::PlanarController) {
    let mut cfg = config(mode);
    cfg.singularity_threshold = stop;
    cfg.singularity_warning = warn;
    let mut ctrl = common::planar_controller(cfg).unwrap();
    let mut out = Output::default();
    let outward = Vector::<2>::new(0.4, 0.3).normalize() * 40.0;
    let (mut first_warn, mut first_held, mut held_flags) = (None, None, Status::OK);
    for k in 0..8000 {
        let s = ctrl.update(&Input::new(outward, DT), &mut out);
        if s.contains(Status::SINGULARITY_WARNING) && first_warn.is_none() {
            first_warn = Some(k);
        }
        if s.is_held() {
            first_held.get_or_insert(k);
            held_flags |= s;
            assert!(out.singularity_measure > stop, "the held command is a safe one");
        } else {
            assert!(out.singularity_measure > stop);
        }
        if s.contains(Status::SINGULARITY_WARNING) {
            assert!(out.singularity_measure < warn);
        } else {
            assert!(out.singularity_measure >= warn);
        }
    }
    (first_warn, first_held, held_flags, ctrl)
}

#[test]
fn approaching_a_singularity_warns_before_the_stop_and_recovers() {
    for mode in [Mode::Joint(Method::Ldmm), Mode::Joint(Method::Smm), Mode::Cic] {
        let (warn, held, flags, mut ctrl) = stretch(mode, 0.02, 0.2);
        let (warn, held) = (warn.unwrap(), held.unwrap());
        assert!(warn < held, "{mode:?}: warning at cycle {warn}, stop at {held}");
        assert!(flags.contains(Status::HELD_SINGULAR), "{mode:?}: {flags}");
        // Releasing the push lets the arm return.
        let mut out = Output::default();
        let before = *ctrl.command();
        let mut resumed = false;
        for _ in 0..500 {
            let s = ctrl.update(&Input::new(Vector::<2>::zeros(), DT), &mut out);
            resumed |= !s.is_held();
        }
        assert!(
            resumed && (out.q_cmd - before.pos).amax() > 1e-3,
            "{mode:?} did not recover"
        );
    }
}

#[test]
fn unreachable_cic_target_holds_then_recovers() {
    // With the stop threshold at zero only the workspace boundary can stop CIC mode.
    let (_, held, flags, mut ctrl) = stretch(Mode::Cic, 0.0, 0.2);
    assert!(held.is_some());
    assert!(flags.contains(Status::HELD_UNREACHABLE), "{flags}");
    let mut out = Output::default();
    let inward = -Vector::<2>::new(0.4, 0.3).normalize() * 40.0;
    let s = ctrl.update(&Input::new(inward, DT), &mut out);
    assert!(!s.is_held(), "{s}");
    assert!(out.x_cmd.norm() < 0.7);
}
