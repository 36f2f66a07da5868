//! The tail of the controller's update time, which real-time users care about: 10⁶ updates of
//! the Panda's pose task (LDMM, null space, six-axis sensor processing, as in
//! `controller_pose`), each timed alone with `Instant`, then the median, the 99th and 99.9th
//! percentiles and the worst case. Plain harness (no criterion): `cargo bench -p impmap --bench
//! controller_tail`. The timer's own cost (two `Instant::now` calls, tens of nanoseconds) is
//! included in every sample; the worst case includes whatever the operating system did.

use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{Controller, ControllerConfig, Input, Mode, SensorConfig};
use impmap::law::nullspace::NullSpaceGains;
use impmap::mapping::Method;
use impmap::robot::{chain_from_urdf_file, so3, Chain, ChainSelection};
use impmap::{CartesianGains, Vector};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing and must stay quick.
    let full = std::env::args().any(|a| a == "--bench");
    let n: usize = if full { 1_000_000 } else { 1000 };
    let sel = ChainSelection {
        base: None,
        tip: "panda_hand_tcp".into(),
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/panda/panda.urdf");
    let q0 = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]);
    let chain = Chain::<7>::new(&chain_from_urdf_file(&path, &sel).unwrap())
        .unwrap()
        .with_reference(&q0)
        .unwrap();
    let gains = CartesianGains::diagonal(
        [5.0, 5.0, 5.0, 0.05, 0.05, 0.05],
        [80.0, 80.0, 80.0, 1.5, 1.5, 1.5],
        [300.0, 300.0, 300.0, 10.0, 10.0, 10.0],
    )
    .unwrap();
    let mut cfg = ControllerConfig::new(&chain, Mode::Joint(Method::Ldmm), gains, q0);
    cfg.nullspace = Some(NullSpaceGains::scalar(0.2, 4.0, 10.0).unwrap());
    cfg.sensor = SensorConfig {
        mount: Some(SensorMount {
            rotation: so3::exp(&Vector::<3>::new(0.0, 0.0, -std::f64::consts::FRAC_PI_4)),
            offset: Vector::<3>::new(0.0, 0.0, -0.05),
        }),
        tool: Some(Tool {
            mass: 1.0,
            com: Vector::<3>::new(0.0, 0.01, 0.08),
        }),
        cutoff_hz: Some(30.0),
        dead_band: Some(Vector::<6>::new(0.2, 0.2, 0.2, 0.01, 0.01, 0.01)),
        max_force: Some(300.0),
        ..SensorConfig::default()
    };
    let mut ctrl = Controller::new(cfg).unwrap();
    let mut out = ctrl.rest_output();
    let mut samples = Vec::with_capacity(n);
    let mut held = 0u64;
    for k in 0..n as u64 {
        let t = (k % 4000) as f64 * 1e-3;
        let s = (std::f64::consts::PI * t / 4.0).sin().powi(2);
        let w = Vector::<6>::new(
            12.0 * s * (1.3 * t).cos(),
            -9.0 * s,
            6.0 * s - 9.81,
            0.4 * s,
            -0.3 * s,
            0.5 * s * (2.0 * t).cos(),
        );
        let input = Input::new(w, 1e-3);
        let start = Instant::now();
        let status = ctrl.update(black_box(&input), &mut out);
        let ns = start.elapsed().as_nanos() as u64;
        held += u64::from(status.is_held());
        samples.push(ns);
    }
    samples.sort_unstable();
    let at = |p: f64| samples[((n as f64 - 1.0) * p).round() as usize] as f64 / 1000.0;
    println!(
        "controller_tail/panda/ldmm_nullspace_sensor: {n} updates, median {:.2} µs, p99 {:.2} µs, p99.9 {:.2} µs, worst {:.2} µs, mean {:.2} µs ({held} held)",
        at(0.5),
        at(0.99),
        at(0.999),
        *samples.last().unwrap() as f64 / 1000.0,
        samples.iter().sum::<u64>() as f64 / n as f64 / 1000.0,
    );
}
