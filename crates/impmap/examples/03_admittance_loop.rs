//! A 1 kHz admittance loop as it would run in a robot's real-time thread: the controller is
//! built once (validation and allocation happen here), then `update` is called every cycle
//! with the sensor's wrench and the measured joint positions, and its joint commands go to the
//! robot's position controller. Here the sensor is synthetic — an operator pushing along −y
//! with a smooth 20 N sin² pulse plus a small bias and a crosstalk component on x — and the
//! "robot" follows the command perfectly.
//!
//! Run with `cargo run --release -p impmap --example 03_admittance_loop`.

use impmap::control::{
    damping_from_ratio, Controller, ControllerConfig, Input, Limits, Mode, Output, SensorConfig,
};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, CartesianImpedance, Matrix, Vector};
use std::f64::consts::{FRAC_PI_2, PI};

fn main() -> Result<(), impmap::Error> {
    // --- setup, outside the real-time thread -------------------------------------------
    // Table 2 of the paper: M_x = 25 kg, D_x = 125 N s/m, K_x = 50 N/m on both axes.
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2])?;
    let q0 = Vector::<2>::new(0.0, FRAC_PI_2); // equilibrium, X₀ = (0.4, 0.3) m
    let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), Mode::Joint(Method::Ldmm), gains, q0);
    cfg.sensor = SensorConfig {
        bias: Some(Vector::<2>::new(0.4, -0.3)), // the sensor's known offset [N]
        cutoff_hz: Some(25.0),                   // low-pass [Hz]
        dead_band: Some(Vector::<2>::new(0.2, 0.2)),
        max_force: Some(100.0), // anything larger is a fault, not a push [N]
        ..SensorConfig::default()
    }
    .with_only_axis(1); // keep the pushing axis (base y) only, as in the paper
    cfg.limits = Limits {
        max_velocity: Some(Vector::<2>::repeat(2.0)),      // [rad/s]
        max_acceleration: Some(Vector::<2>::repeat(50.0)), // [rad/s²]
    };
    let mut ctrl = Controller::new(cfg)?;
    // Stiffer gains for later, critically damped for the full M_x, K_x (design-time helper).
    let (mass, stiffness) = (
        Matrix::<2, 2>::from_diagonal_element(25.0),
        Matrix::<2, 2>::new(120.0, 20.0, 20.0, 90.0),
    );
    let stiff = CartesianGains::new(CartesianImpedance {
        mass,
        damping: damping_from_ratio(&mass, &stiffness, 1.0)?,
        stiffness,
    })?;

    // --- the loop: no allocation, no lock, no panic from here on ------------------------
    let dt = 1e-3;
    let mut out: Output<2, 2> = ctrl.rest_output();
    println!("    t [s]   Fy [N]   q1 [rad]   q2 [rad]   x [m]     y [m]    status");
    for k in 0..12_000 {
        let t = k as f64 * dt;
        let push = if t < 5.0 {
            20.0 * (PI * t / 5.0).sin().powi(2)
        } else {
            0.0
        };
        let wrench = Vector::<2>::new(0.4 + 0.1 * push, -0.3 - push); // raw sensor frame [N]
        if k == 8_000 {
            ctrl.set_gains(stiff); // blended in over gain_time_constant, no jump
        }
        let input = Input {
            wrench,
            q_measured: Some(out.q_cmd), // an ideal robot is where it was told to be
            dt,
        };
        let status = ctrl.update(&input, &mut out);
        // ... send out.q_cmd, out.qd_cmd, out.qdd_cmd to the joint position controller ...
        if k % 1000 == 0 || status.is_held() {
            println!(
                "{t:9.3} {:8.3} {:10.5} {:10.5} {:8.5} {:8.5}   {status}",
                out.force[1], out.q_cmd[0], out.q_cmd[1], out.x_cmd[0], out.x_cmd[1]
            );
        }
    }
    Ok(())
}
