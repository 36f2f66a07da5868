//! `RobotSim::step_with_load`: an external joint torque on the plant, evaluated at every solver
//! stage. A constant load is the held-torque plant with the load added after saturation; a
//! spring load shifts the servo's rest pose by the closed-form amount; a time- and
//! state-dependent load is integrated to the solver's order; no load is `step` bit for bit; the
//! ideal plant never evaluates the load.

use crate::common;

use impmap::integrate::{PhaseState, Solver};
use impmap::plant::{
    mass_matrix, saturate_torque, HeldTorque, JointCommand, NoExternalLoad, PlantParams, PositionController,
    PositionControllerConfig, PositionGains, PositionLaw, RobotSim, SimTiming,
};
use impmap::{Matrix, Vector};
use std::cell::Cell;
use std::f64::consts::{FRAC_PI_2, PI};

fn v(a: f64, b: f64) -> Vector<2> {
    Vector::<2>::new(a, b)
}

fn q0() -> Vector<2> {
    v(0.0, FRAC_PI_2)
}

fn reference(t: f64) -> JointCommand {
    common::sine_reference(q0(), t)
}

fn controller(p: PlantParams, law: PositionLaw, omega: f64) -> PositionController {
    let cfg = PositionControllerConfig {
        law,
        gains: PositionGains::uniform(omega, 1.0),
    };
    PositionController::new(p, cfg).unwrap()
}

fn sim(p: PlantParams, law: PositionLaw, omega: f64, timing: SimTiming) -> RobotSim {
    RobotSim::new(
        p,
        controller(p, law, omega),
        timing,
        PhaseState::new(q0(), Vector::zeros()),
    )
    .unwrap()
}

fn bits(x: &Vector<2>) -> [u64; 2] {
    [x[0].to_bits(), x[1].to_bits()]
}

#[test]
fn a_constant_load_is_the_held_torque_plant_with_the_load_added_after_saturation() {
    // Low torque limits and a command that starts off the arm's pose, so the motors saturate
    // at the start; the load must not be clamped with them.
    let mut p = PlantParams::fum_scara();
    p.joints[0].torque_limit = 6.0;
    p.joints[1].torque_limit = 3.0;
    let timing = SimTiming::default();
    let ctrl = controller(p, PositionLaw::ComputedTorque, 40.0);
    let mut robot = RobotSim::new(p, ctrl, timing, PhaseState::new(q0(), Vector::zeros())).unwrap();
    let c = v(2.5, -4.0); // |c₂| above joint 2's limit
    let load = |_t: f64, _q: &Vector<2>, _qd: &Vector<2>| c;

    let steps = timing.steps_per_period().unwrap();
    let mut y = PhaseState::new(q0(), Vector::zeros());
    let mut saturated_periods = 0;
    for k in 0..1500 {
        let mut cmd = reference(k as f64 * 1e-3);
        cmd.pos += v(0.2, -0.2);
        let m = robot.step_with_load(&cmd, &load).unwrap();

        // By hand: the controller's torque at the sampled state, saturated, plus the load,
        // held over the period.
        let tau_cmd = ctrl.torque(&y.pos, &y.vel, &cmd);
        let (tau, sat) = saturate_torque(&p, &tau_cmd);
        let sys = HeldTorque {
            params: &p,
            torque: tau + c,
        };
        let t0 = k as f64 * timing.control_period;
        for i in 0..steps {
            y = timing
                .solver
                .step(&sys, t0 + i as f64 * timing.plant_step, &y, timing.plant_step)
                .unwrap();
        }
        assert_eq!(bits(&m.pos), bits(&y.pos), "period {k}");
        assert_eq!(bits(&m.vel), bits(&y.vel), "period {k}");
        // The measurement reports the motor torques only.
        assert_eq!(m.torque_commanded, tau_cmd, "period {k}");
        assert_eq!(m.torque_applied, tau, "period {k}");
        assert_eq!(m.saturated, sat, "period {k}");
        if sat.iter().any(|&s| s) {
            saturated_periods += 1;
        }
    }
    assert!(saturated_periods > 0, "the test must exercise the torque limits");
    // The load moved the arm: without it the trajectory differs.
    let mut free = RobotSim::new(p, ctrl, timing, PhaseState::new(q0(), Vector::zeros())).unwrap();
    for k in 0..1500 {
        let mut cmd = reference(k as f64 * 1e-3);
        cmd.pos += v(0.2, -0.2);
        free.step(&cmd).unwrap();
    }
    assert!((free.state().pos - y.pos).amax() > 1e-4);
}

#[test]
fn a_spring_load_shifts_the_computed_torque_servos_rest_pose_by_the_closed_form_amount() {
    // Computed-torque servo holding θ₀, a joint spring τ = −K_s (θ − θ_s) pulling toward
    // θ_s = θ₀ + δ. At rest the motor torque is M(θ) ω² (θ₀ − θ) (bias and friction vanish at
    // θ̇ = 0), so the deflection e = θ − θ₀ solves (ω² M(θ) + K_s) e = K_s δ, with M at the
    // deflected pose.
    let p = PlantParams::fum_scara();
    let omega = 30.0;
    let mut robot = sim(p, PositionLaw::ComputedTorque, omega, SimTiming::default());
    let ks = Matrix::<2, 2>::new(100.0, 0.0, 0.0, 40.0); // [N·m/rad]
    let delta = v(0.15, -0.25);
    let target = q0() + delta;
    let spring = |_t: f64, q: &Vector<2>, _qd: &Vector<2>| -(ks * (q - target));
    for _ in 0..4000 {
        robot.step_with_load(&JointCommand::hold(q0()), &spring).unwrap();
    }
    let s = robot.state();
    assert!(s.vel.amax() < 1e-10, "at rest: {}", s.vel);
    // The motors hold the spring within their limits (else the rest pose is elsewhere).
    assert_eq!(robot.last_measurement().saturated, [false; 2]);
    let e = s.pos - q0();
    let lhs = mass_matrix(&p, &s.pos) * (omega * omega) + ks;
    let expected = lhs.try_inverse().unwrap() * (ks * delta);
    assert!((e - expected).amax() < 1e-10, "{e} vs {expected}");
    // A deflection well away from both the servo's pose and the spring's.
    assert!(e.amax() > 0.02 && (e - delta).amax() > 0.02, "{e}");
}

/// `θ(1 s)` of a friction-free PD servo tracking the reference under a spring–damper load
/// with a time-varying push, `control_period / plant_step = k`.
fn loaded_trajectory(solver: Solver, k: u32) -> Vector<2> {
    let p = PlantParams::fum_scara().without_friction();
    let timing = SimTiming {
        plant_step: 1e-3 / f64::from(k),
        control_period: 1e-3,
        solver,
    };
    let mut robot = sim(p, PositionLaw::Pd, 40.0, timing);
    let load = |t: f64, q: &Vector<2>, qd: &Vector<2>| {
        let push = v(3.0 * (2.0 * PI * 3.0 * t).sin(), 1.5 * (2.0 * PI * 5.0 * t).cos());
        -(q - q0()) * 200.0 - qd * 2.0 + push
    };
    for n in 0..1000 {
        robot.step_with_load(&reference(n as f64 * 1e-3), &load).unwrap();
    }
    robot.state().pos
}

#[test]
fn a_state_and_time_dependent_load_is_integrated_to_the_solvers_order() {
    // Within a control period the motor torque is constant and the load smooth in (t, θ, θ̇),
    // so refining the plant step converges at the solver's order only when the load is
    // evaluated at every stage, at the stage's own time and state; a load held over a plant
    // step (or taken at the wrong time) converges at first order.
    for solver in [Solver::Ode3, Solver::Ode4] {
        let exact = loaded_trajectory(solver, 128);
        let errs: Vec<f64> = [2, 4, 8]
            .iter()
            .map(|&k| (loaded_trajectory(solver, k) - exact).amax())
            .collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            let p = f64::from(solver.order());
            assert!(
                (order - p).abs() < 0.35,
                "{solver}: observed order {order} from errors {errs:?}"
            );
        }
        assert!(errs[0] > 1e-13, "{solver}: errors above roundoff: {errs:?}");
    }
}

#[test]
fn without_load_it_is_step_bit_for_bit() {
    for (law, solver) in [
        (PositionLaw::ComputedTorque, Solver::Ode4),
        (PositionLaw::PdFeedforward, Solver::Ode5),
        (PositionLaw::Pd, Solver::Ode2),
    ] {
        let timing = SimTiming {
            solver,
            ..Default::default()
        };
        let p = PlantParams::fum_scara();
        let mut plain = sim(p, law, 50.0, timing);
        let mut none = sim(p, law, 50.0, timing);
        let mut zero = sim(p, law, 50.0, timing);
        let zeros = |_t: f64, _q: &Vector<2>, _qd: &Vector<2>| Vector::<2>::zeros();
        for k in 0..2000 {
            // Start with holds at rest (signed zeros everywhere), then track.
            let cmd = if k < 50 {
                JointCommand::hold(q0())
            } else {
                reference(k as f64 * 1e-3)
            };
            let a = plain.step(&cmd).unwrap();
            let b = none.step_with_load(&cmd, &NoExternalLoad).unwrap();
            let c = zero.step_with_load(&cmd, &zeros).unwrap();
            assert_eq!(bits(&a.pos), bits(&b.pos), "{law:?} period {k}");
            assert_eq!(bits(&a.vel), bits(&b.vel), "{law:?} period {k}");
            assert_eq!(a, b, "{law:?} period {k}");
            // `+0` differs from the identity only in the sign of a zero.
            assert_eq!(a, c, "{law:?} period {k}");
        }
    }
}

#[test]
fn the_load_is_evaluated_once_per_solver_stage_and_never_on_the_ideal_plant() {
    let p = PlantParams::fum_scara();
    let calls = Cell::new(0usize);
    let times = Cell::new((f64::INFINITY, f64::NEG_INFINITY));
    let load = |t: f64, _q: &Vector<2>, _qd: &Vector<2>| {
        calls.set(calls.get() + 1);
        let (lo, hi) = times.get();
        times.set((lo.min(t), hi.max(t)));
        v(0.1, 0.0)
    };
    for (solver, stages) in [(Solver::Ode1, 1), (Solver::Ode4, 4), (Solver::Ode5, 6)] {
        let timing = SimTiming {
            solver,
            ..Default::default()
        };
        let mut robot = sim(p, PositionLaw::ComputedTorque, 50.0, timing);
        robot.step(&JointCommand::hold(q0())).unwrap();
        calls.set(0);
        times.set((f64::INFINITY, f64::NEG_INFINITY));
        robot.step_with_load(&JointCommand::hold(q0()), &load).unwrap();
        assert_eq!(calls.get(), stages * 10, "{solver}");
        // The second period spans [1 ms, 2 ms]; its stages lie in it.
        let (lo, hi) = times.get();
        assert!(
            (lo - 1e-3).abs() < 1e-15 && hi <= 2e-3 + 1e-15 && hi > 1.8e-3,
            "{solver}: {lo} {hi}"
        );
    }

    let mut ideal = RobotSim::ideal(1e-3, q0()).unwrap();
    calls.set(0);
    let cmd = reference(0.25);
    let m = ideal.step_with_load(&cmd, &load).unwrap();
    assert_eq!(calls.get(), 0);
    assert_eq!((m.pos, m.vel), (cmd.pos, cmd.vel));
    // A non-finite load fails the dynamic step and leaves the robot as it was.
    let mut robot = sim(p, PositionLaw::ComputedTorque, 50.0, SimTiming::default());
    let before = robot;
    let bad = |_t: f64, _q: &Vector<2>, _qd: &Vector<2>| v(f64::NAN, 0.0);
    assert!(robot.step_with_load(&JointCommand::hold(q0()), &bad).is_err());
    assert_eq!(robot, before);
}
