//! A warmed-up control period of the simulated robot (controller + saturation + k plant
//! steps) allocates nothing, for every law and solver, with or without an external load, and
//! neither do the bare dynamics or a rejected command.

use impmap::integrate::{PhaseState, Solver};
use impmap::plant::{
    forward_dynamics, inverse_dynamics, rnea, HeldTorque, JointCommand, NoExternalLoad, PlantParams,
    PositionController, PositionControllerConfig, PositionGains, PositionLaw, RobotSim, SimTiming,
};
use impmap::Vector;

use crate::common;

use common::counting::allocations;

fn command(t: f64) -> JointCommand {
    let w = 3.0;
    JointCommand {
        pos: Vector::<2>::new(0.2 * (w * t).sin(), 1.5 - 0.3 * (w * t).sin()),
        vel: Vector::<2>::new(0.2 * w * (w * t).cos(), -0.3 * w * (w * t).cos()),
        acc: Vector::<2>::new(-0.2 * w * w * (w * t).sin(), 0.3 * w * w * (w * t).sin()),
    }
}

// The count is this thread's own: the other tests of the binary may allocate meanwhile.
#[test]
fn control_periods_allocate_nothing() {
    let p = PlantParams::fum_scara();
    let start = PhaseState::new(Vector::<2>::new(0.0, 1.5), Vector::zeros());
    let mut sims = Vec::new();
    for law in [
        PositionLaw::ComputedTorque,
        PositionLaw::PdFeedforward,
        PositionLaw::Pd,
    ] {
        for solver in Solver::ALL {
            let cfg = PositionControllerConfig {
                law,
                gains: PositionGains::uniform(40.0, 1.0),
            };
            let ctrl = PositionController::new(p, cfg).unwrap();
            let timing = SimTiming {
                solver,
                ..Default::default()
            };
            sims.push(RobotSim::new(p, ctrl, timing, start).unwrap());
        }
    }
    sims.push(RobotSim::ideal(1e-3, start.pos).unwrap());
    let mut bad = command(0.0);
    bad.pos[0] = f64::INFINITY;
    // Warm up.
    for sim in &mut sims {
        sim.step(&command(0.0)).unwrap();
    }

    // A spring–damper toward the start pose with a time-varying push, evaluated per stage.
    let spring = |t: f64, q: &Vector<2>, qd: &Vector<2>| {
        -(q - start.pos) * 50.0 - qd * 0.5 + Vector::<2>::new((5.0 * t).sin(), 0.0)
    };
    let mut loaded = sims.clone();
    for sim in &mut loaded {
        sim.step_with_load(&command(0.0), &spring).unwrap();
    }

    let before = allocations();
    let mut checksum = 0.0;
    for sim in &mut sims {
        for k in 1..2000 {
            let m = sim.step(&command(k as f64 * 1e-3)).unwrap();
            checksum += m.pos[0] + m.torque_applied[1];
            if k % 100 == 0 {
                assert!(sim.step(&bad).is_err());
            }
        }
    }
    for sim in &mut loaded {
        for k in 1..2000 {
            let cmd = command(k as f64 * 1e-3);
            let m = sim.step_with_load(&cmd, &spring).unwrap();
            checksum += m.pos[1] + m.torque_applied[0];
            checksum += sim.step_with_load(&cmd, &NoExternalLoad).unwrap().vel[0];
            if k % 100 == 0 {
                assert!(sim.step_with_load(&bad, &spring).is_err());
            }
        }
    }
    // The bare algorithms and one plant step.
    let (q, qd, qdd) = (
        Vector::<2>::new(0.3, 1.1),
        Vector::<2>::new(-0.5, 2.0),
        Vector::<2>::new(4.0, -1.0),
    );
    checksum += inverse_dynamics(&p, &q, &qd, &qdd)[0] + rnea(&p, &q, &qd, &qdd)[1];
    checksum += forward_dynamics(&p, &q, &qd, &qdd)[0];
    let sys = HeldTorque {
        params: &p,
        torque: qdd,
    };
    checksum += Solver::Ode5
        .step(&sys, 0.0, &PhaseState::new(q, qd), 1e-4)
        .unwrap()
        .pos[0];
    let after = allocations();

    assert!(checksum.is_finite());
    assert_eq!(
        after - before,
        0,
        "{} allocations in the stepping loop",
        after - before
    );
}
