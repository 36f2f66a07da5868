//! Plant benchmarks: one plant step (ode4 and ode5 on the FUM SCARA dynamics) and one 1 kHz
//! control period (position controller + 10 plant steps of 0.1 ms), also with an external
//! joint load evaluated at every stage.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use impmap::integrate::{PhaseState, Solver};
use impmap::plant::{
    forward_dynamics, HeldTorque, JointCommand, PlantParams, PositionController, PositionControllerConfig,
    PositionLaw, RobotSim, SimTiming,
};
use impmap::Vector;

fn plant_step(c: &mut Criterion) {
    let p = PlantParams::fum_scara();
    let y = PhaseState::new(Vector::<2>::new(0.1, 1.4), Vector::<2>::new(0.3, -0.2));
    let sys = HeldTorque {
        params: &p,
        torque: Vector::<2>::new(2.0, -1.0),
    };
    c.bench_function("plant/forward_dynamics", |b| {
        b.iter(|| {
            forward_dynamics(
                black_box(&p),
                black_box(&y.pos),
                black_box(&y.vel),
                black_box(&sys.torque),
            )
        })
    });
    for solver in [Solver::Ode4, Solver::Ode5] {
        c.bench_function(&format!("plant/step_{solver}"), |b| {
            b.iter(|| solver.step(black_box(&sys), 0.0, black_box(&y), 1e-4))
        });
    }
}

fn control_period(c: &mut Criterion) {
    let p = PlantParams::fum_scara();
    let start = PhaseState::new(Vector::<2>::new(0.0, 1.5), Vector::zeros());
    for law in [PositionLaw::ComputedTorque, PositionLaw::Pd] {
        let cfg = PositionControllerConfig {
            law,
            ..Default::default()
        };
        let ctrl = PositionController::new(p, cfg).expect("valid controller");
        let mut sim = RobotSim::new(p, ctrl, SimTiming::default(), start).expect("valid robot");
        let cmd = JointCommand {
            pos: Vector::<2>::new(0.01, 1.49),
            vel: Vector::<2>::new(0.1, -0.1),
            acc: Vector::zeros(),
        };
        let name = format!("plant/control_period_10_steps_ode4_{law:?}");
        c.bench_function(&name, |b| {
            b.iter(|| {
                // Keep the arm near the same pose so every iteration does the same work.
                if sim.time() > 1.0 {
                    sim.reset(start).expect("finite state");
                }
                sim.step(black_box(&cmd))
            })
        });
    }
    // The same period with a joint spring–damper evaluated at every solver stage.
    let ctrl = PositionController::new(p, PositionControllerConfig::default()).expect("valid controller");
    let mut sim = RobotSim::new(p, ctrl, SimTiming::default(), start).expect("valid robot");
    let cmd = JointCommand::hold(start.pos + Vector::<2>::new(0.01, -0.01));
    let spring = |_t: f64, q: &Vector<2>, qd: &Vector<2>| -(q - start.pos) * 50.0 - qd * 0.5;
    c.bench_function("plant/control_period_10_steps_ode4_spring_load", |b| {
        b.iter(|| {
            if sim.time() > 1.0 {
                sim.reset(start).expect("finite state");
            }
            sim.step_with_load(black_box(&cmd), &spring)
        })
    });
    let mut ideal = RobotSim::ideal(1e-3, start.pos).expect("valid robot");
    let cmd = JointCommand::hold(start.pos);
    c.bench_function("plant/control_period_ideal", |b| {
        b.iter(|| ideal.step(black_box(&cmd)))
    });
}

criterion_group!(benches, plant_step, control_period);
criterion_main!(benches);
