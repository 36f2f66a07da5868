//! The joint position controller on the plant: its tracking error of a smooth reference
//! shrinks as the gains rise (the source of LDMM's residual hardware error), vanishes for the
//! ideal plant, and the sampled-loop stability bound matches the simulation.

use crate::common;

use impmap::integrate::PhaseState;
use impmap::plant::{
    JointCommand, PlantKind, PlantParams, PositionController, PositionControllerConfig, PositionGains,
    PositionLaw, RobotSim, RobotSimConfig, SimTiming,
};
use impmap::Vector;
use std::f64::consts::FRAC_PI_2;

fn v(a: f64, b: f64) -> Vector<2> {
    Vector::<2>::new(a, b)
}

const Q0: [f64; 2] = [0.0, FRAC_PI_2];

fn reference(t: f64) -> JointCommand {
    common::sine_reference(v(Q0[0], Q0[1]), t)
}

/// Max |θ_cmd − θ| over 4 s, sampled at every control tick, starting on the reference.
fn max_tracking_error(mut sim: RobotSim) -> f64 {
    let tc = sim.control_period();
    let start = reference(0.0);
    sim.reset(PhaseState::new(start.pos, start.vel)).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..4000 {
        // The command for the period [k Tc, (k+1) Tc] is the reference at its start (what a
        // 1 kHz controller sends); the error is measured against the reference at its end.
        let meas = sim.step(&reference(k as f64 * tc)).unwrap();
        worst = worst.max((reference(meas.time).pos - meas.pos).amax());
    }
    worst
}

fn dynamic(law: PositionLaw, omega: f64) -> RobotSim {
    dynamic_with(PlantParams::fum_scara(), law, omega)
}

fn dynamic_with(p: PlantParams, law: PositionLaw, omega: f64) -> RobotSim {
    let cfg = PositionControllerConfig {
        law,
        gains: PositionGains::uniform(omega, 1.0),
    };
    let ctrl = PositionController::new(p, cfg).unwrap();
    RobotSim::new(
        p,
        ctrl,
        SimTiming::default(),
        PhaseState::new(v(Q0[0], Q0[1]), Vector::zeros()),
    )
    .unwrap()
}

const OMEGAS: [f64; 4] = [15.0, 30.0, 60.0, 120.0];

fn errors_over_gains(p: PlantParams, law: PositionLaw) -> Vec<f64> {
    OMEGAS
        .iter()
        .map(|&w| max_tracking_error(dynamic_with(p, law, w)))
        .collect()
}

#[test]
fn tracking_error_shrinks_as_the_gains_rise() {
    // With friction the error of the feedforward laws is partly the held friction
    // compensation at velocity reversals, an impulse whose response falls as 1/ω_n; the
    // rest falls as 1/ω_n². Each doubling of ω_n must cut the error at least 2×.
    for law in [
        PositionLaw::ComputedTorque,
        PositionLaw::PdFeedforward,
        PositionLaw::Pd,
    ] {
        let errors = errors_over_gains(PlantParams::fum_scara(), law);
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                ratio > 2.0,
                "{law:?}: doubling ω_n cut the error only {ratio:.2}× ({errors:?})"
            );
        }
    }
}

#[test]
fn without_friction_the_tracking_error_falls_as_one_over_omega_squared() {
    // Left: the sampled-data error of the held torque (feedforward laws) or the lag
    // θ̈_cmd/ω_n² (pure PD), both ∝ 1/ω_n².
    for law in [
        PositionLaw::ComputedTorque,
        PositionLaw::PdFeedforward,
        PositionLaw::Pd,
    ] {
        let errors = errors_over_gains(PlantParams::fum_scara().without_friction(), law);
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (3.0..5.0).contains(&ratio),
                "{law:?}: ratio {ratio:.2} per doubling ({errors:?})"
            );
        }
    }
}

#[test]
fn feedforward_tracks_far_better_than_pure_pd() {
    let ct = max_tracking_error(dynamic(PositionLaw::ComputedTorque, 30.0));
    let ff = max_tracking_error(dynamic(PositionLaw::PdFeedforward, 30.0));
    let pd = max_tracking_error(dynamic(PositionLaw::Pd, 30.0));
    // Pure PD lags by about θ̈_cmd / ω_n² ≈ 0.4·(1.4π)² / 900 ≈ 9 mrad.
    assert!(pd > 3e-3 && pd < 3e-2, "pure PD error {pd}");
    assert!(
        ct < 0.1 * pd && ff < 0.1 * pd,
        "feedforward {ct}, {ff} vs PD {pd}"
    );
}

#[test]
fn model_error_increases_the_tracking_error() {
    let p = PlantParams::fum_scara();
    let mut wrong = p;
    wrong.links[1].mass *= 1.3; // overestimated tip load
    wrong.joints[0].coulomb = 0.0; // and unmodelled Coulomb friction on joint 1
    let cfg = PositionControllerConfig {
        law: PositionLaw::ComputedTorque,
        gains: PositionGains::uniform(30.0, 1.0),
    };
    let q0 = PhaseState::new(v(Q0[0], Q0[1]), Vector::zeros());
    let exact = RobotSim::new(
        p,
        PositionController::new(p, cfg).unwrap(),
        SimTiming::default(),
        q0,
    )
    .unwrap();
    let off = RobotSim::new(
        p,
        PositionController::new(wrong, cfg).unwrap(),
        SimTiming::default(),
        q0,
    )
    .unwrap();
    let (e_exact, e_off) = (max_tracking_error(exact), max_tracking_error(off));
    assert!(
        e_off > 2.0 * e_exact,
        "model error {e_off} vs exact model {e_exact}"
    );
}

#[test]
fn ideal_plant_follows_commands_exactly() {
    let mut sim = RobotSim::ideal(1e-3, v(Q0[0], Q0[1])).unwrap();
    assert_eq!(sim.kind(), PlantKind::Ideal);
    for k in 0..500 {
        let cmd = reference(k as f64 * 1e-3);
        let meas = sim.step(&cmd).unwrap();
        assert_eq!(meas.pos, cmd.pos);
        assert_eq!(meas.vel, cmd.vel);
        assert_eq!(sim.state().pos, cmd.pos);
        assert!((meas.time - (k + 1) as f64 * 1e-3).abs() < 1e-15);
    }
    // The same through the plain configuration.
    let cfg = RobotSimConfig {
        kind: PlantKind::Ideal,
        ..Default::default()
    };
    let mut sim = RobotSim::from_config(&cfg, PhaseState::new(v(Q0[0], Q0[1]), Vector::zeros())).unwrap();
    let cmd = reference(0.123);
    assert_eq!(sim.step(&cmd).unwrap().pos, cmd.pos);
}

#[test]
fn holding_still_at_rest_stays_exactly_put_and_a_step_settles() {
    let mut sim = dynamic(PositionLaw::ComputedTorque, 50.0);
    let q0 = v(Q0[0], Q0[1]);
    for _ in 0..100 {
        let m = sim.step(&JointCommand::hold(q0)).unwrap();
        assert_eq!(m.pos, q0);
        assert_eq!(m.torque_applied, Vector::<2>::zeros());
    }
    // A small step: critically damped, ω_n = 50 rad/s settles to 1e-6 of the step within 0.5 s
    // (e(t) = (1 + ω t) e^{−ω t} ≈ 3.6e-10 at t = 0.5 s) and never overshoots noticeably.
    let target = q0 + v(0.01, -0.02);
    let mut overshoot: f64 = 0.0;
    for _ in 0..500 {
        let m = sim.step(&JointCommand::hold(target)).unwrap();
        overshoot = overshoot
            .max((m.pos[0] - target[0]) / 0.01)
            .max((target[1] - m.pos[1]) / 0.02);
    }
    assert!(
        (sim.state().pos - target).amax() < 2e-8,
        "{:?}",
        sim.state().pos - target
    );
    assert!(overshoot < 0.02, "overshoot {overshoot}");
}

#[test]
fn sampled_stability_bound_is_enforced_and_stable_just_inside() {
    // ζ = 1, T = 1 ms: stable iff ζ ω_n T < 1, i.e. ω_n < 1000 rad/s.
    let p = PlantParams::fum_scara().without_torque_limits();
    let make = |w: f64| {
        let cfg = PositionControllerConfig {
            law: PositionLaw::ComputedTorque,
            gains: PositionGains::uniform(w, 1.0),
        };
        let ctrl = PositionController::new(p, cfg).unwrap();
        RobotSim::new(
            p,
            ctrl,
            SimTiming::default(),
            PhaseState::new(v(Q0[0], Q0[1]), Vector::zeros()),
        )
    };
    match make(1010.0) {
        Err(impmap::Error::InvalidParameter { field, .. }) => assert_eq!(field, "natural_frequency"),
        other => panic!("expected an error, got {other:?}"),
    }
    // Just inside the bound the loop still converges, slowly and oscillating: for the held
    // double integrator the eigenvalues at ω_n T = 0.99 are about 0.50 and −0.97.
    let mut sim = make(990.0).unwrap();
    let target = v(Q0[0] + 1e-3, Q0[1] - 1e-3);
    for _ in 0..3000 {
        sim.step(&JointCommand::hold(target)).unwrap();
    }
    assert!(
        (sim.state().pos - target).amax() < 1e-9,
        "{:?}",
        sim.state().pos - target
    );
}
