//! Energy behaviour of the integrated plant: conserved without torque and friction (drift at
//! the solver's order), dissipated by friction at the rate `θ̇ · τ_f(θ̇)`, and torque
//! saturation seen in the integrated motion.

use impmap::integrate::{PhaseState, Solver};
use impmap::plant::{
    friction_torque, kinetic_energy, HeldTorque, JointCommand, PlantParams, PositionController,
    PositionControllerConfig, PositionGains, PositionLaw, RobotSim, SimTiming,
};
use impmap::Vector;
use std::f64::consts::FRAC_PI_2;

fn v(a: f64, b: f64) -> Vector<2> {
    Vector::<2>::new(a, b)
}

/// Largest |T(t) − T(0)| / T(0) over `duration` seconds of free motion with step `h`.
fn free_energy_drift(p: &PlantParams, solver: Solver, h: f64, duration: f64, y0: PhaseState<2>) -> f64 {
    let sys = HeldTorque {
        params: p,
        torque: Vector::zeros(),
    };
    let t0 = kinetic_energy(p, &y0.pos, &y0.vel);
    let steps = (duration / h).round() as usize;
    let mut y = y0;
    let mut worst: f64 = 0.0;
    for i in 0..steps {
        y = solver.step(&sys, i as f64 * h, &y, h).unwrap();
        worst = worst.max((kinetic_energy(p, &y.pos, &y.vel) - t0).abs() / t0);
    }
    worst
}

fn spinning() -> PhaseState<2> {
    // Fast enough that the Coriolis coupling matters: the elbow swings through many poses.
    PhaseState::new(v(0.0, 1.2), v(3.0, -5.0))
}

#[test]
fn energy_is_conserved_without_torque_and_friction() {
    let p = PlantParams::fum_scara().without_friction();
    for solver in [Solver::Ode4, Solver::Ode5] {
        let drift = free_energy_drift(&p, solver, 1e-4, 3.0, spinning());
        assert!(
            drift < 1e-10,
            "{solver}: relative energy drift {drift:e} at h = 1e-4"
        );
    }
}

#[test]
fn energy_drift_shrinks_at_the_solvers_order() {
    let p = PlantParams::fum_scara().without_friction();
    for solver in [Solver::Ode3, Solver::Ode4, Solver::Ode5] {
        let hs = [8e-3, 4e-3, 2e-3];
        let drifts: Vec<f64> = hs
            .iter()
            .map(|&h| free_energy_drift(&p, solver, h, 2.0, spinning()))
            .collect();
        for w in drifts.windows(2) {
            let order = (w[0] / w[1]).log2();
            let p_expected = f64::from(solver.order());
            assert!(
                (order - p_expected).abs() < 0.6,
                "{solver}: observed order {order:.2} (drifts {drifts:?}), expected {p_expected}"
            );
        }
    }
}

#[test]
fn friction_dissipates_energy_monotonically() {
    let p = PlantParams::fum_scara();
    let sys = HeldTorque {
        params: &p,
        torque: Vector::zeros(),
    };
    let h = 1e-4;
    let mut y = spinning();
    let e0 = kinetic_energy(&p, &y.pos, &y.vel);
    let mut e_prev = e0;
    for i in 0..30_000 {
        y = Solver::Ode4.step(&sys, i as f64 * h, &y, h).unwrap();
        let e = kinetic_energy(&p, &y.pos, &y.vel);
        assert!(
            e <= e_prev + 1e-14 * e0,
            "energy rose at step {i}: {e_prev} -> {e}"
        );
        e_prev = e;
    }
    assert!(
        e_prev < 0.1 * e0,
        "after 3 s only {:.3} of the energy is gone",
        1.0 - e_prev / e0
    );
}

#[test]
fn dissipation_rate_is_velocity_dot_friction() {
    // dT/dt = θ̇ · (τ − τ_f) with τ = 0: central difference of T along the integrated motion.
    let p = PlantParams::fum_scara();
    let sys = HeldTorque {
        params: &p,
        torque: Vector::zeros(),
    };
    let h = 1e-5;
    let y0 = PhaseState::new(v(0.4, 2.0), v(0.7, -1.3));
    let fwd = Solver::Ode5.step(&sys, 0.0, &y0, h).unwrap();
    let back = Solver::Ode5.step(&sys, 0.0, &y0, -h).unwrap();
    let rate =
        (kinetic_energy(&p, &fwd.pos, &fwd.vel) - kinetic_energy(&p, &back.pos, &back.vel)) / (2.0 * h);
    let expected = -y0.vel.dot(&friction_torque(&p, &y0.vel));
    assert!(
        expected < -0.5,
        "the test needs real friction power, got {expected}"
    );
    assert!(
        (rate - expected).abs() < 1e-6 * expected.abs(),
        "{rate} vs {expected}"
    );
}

#[test]
fn applied_torque_power_balances_energy_gain() {
    // No friction, constant torque: T(t) − T(0) = ∫ τ · θ̇ dt = τ · (θ(t) − θ(0)).
    let p = PlantParams::fum_scara().without_friction();
    let tau = v(2.0, -1.0);
    let sys = HeldTorque {
        params: &p,
        torque: tau,
    };
    let y0 = PhaseState::new(v(0.0, FRAC_PI_2), v(0.5, 0.0));
    let h = 1e-4;
    let mut y = y0;
    for i in 0..5_000 {
        y = Solver::Ode4.step(&sys, i as f64 * h, &y, h).unwrap();
    }
    let gain = kinetic_energy(&p, &y.pos, &y.vel) - kinetic_energy(&p, &y0.pos, &y0.vel);
    let work = tau.dot(&(y.pos - y0.pos));
    assert!(work.abs() > 0.1);
    assert!((gain - work).abs() < 1e-10 * work.abs(), "{gain} vs {work}");
}

#[test]
fn saturated_torque_drives_the_plant_at_the_limit() {
    // A 1 rad step at ω_n = 200 rad/s asks for thousands of N·m; the motors give ±limit.
    let p = PlantParams::fum_scara();
    let cfg = PositionControllerConfig {
        law: PositionLaw::ComputedTorque,
        gains: PositionGains::uniform(200.0, 1.0),
    };
    let ctrl = PositionController::new(p, cfg).unwrap();
    let q0 = v(0.0, FRAC_PI_2);
    let y0 = PhaseState::new(q0, Vector::zeros());
    let timing = SimTiming::default();
    let mut sim = RobotSim::new(p, ctrl, timing, y0).unwrap();
    let cmd = JointCommand::hold(q0 + v(1.0, -1.0));
    let meas = sim.step(&cmd).unwrap();
    assert!(meas.torque_commanded[0] > 40.0 && meas.torque_commanded[1] < -20.0);
    assert_eq!(meas.torque_applied, v(40.0, -20.0));
    assert_eq!(meas.saturated, [true, true]);

    // The same period integrated by hand with the limit torque gives the same state.
    let sys = HeldTorque {
        params: &p,
        torque: v(40.0, -20.0),
    };
    let mut y = y0;
    for i in 0..10 {
        y = timing
            .solver
            .step(&sys, i as f64 * timing.plant_step, &y, timing.plant_step)
            .unwrap();
    }
    assert_eq!(meas.pos, y.pos);
    assert_eq!(meas.vel, y.vel);

    // Without limits the arm would have moved much further in the same period.
    let ctrl = PositionController::new(p.without_torque_limits(), cfg).unwrap();
    let mut free = RobotSim::new(p.without_torque_limits(), ctrl, timing, y0).unwrap();
    let m_free = free.step(&cmd).unwrap();
    assert_eq!(m_free.saturated, [false, false]);
    assert!((m_free.pos - q0)[0] > 5.0 * (meas.pos - q0)[0]);
}
