//! The tail of the controller's update time, which real-time users care about: 10⁶ updates of
//! the Panda's pose task (LDMM, null space, six-axis sensor processing, as in
//! `controller_pose`), each timed alone with `Instant`, then the median, the 99th and 99.9th
//! percentiles and the worst case. Plain harness (no criterion): `cargo bench -p impmap --bench
//! controller_tail`. The timer's own cost (two `Instant::now` calls, tens of nanoseconds) is
//! included in every sample; the worst case includes whatever the operating system did.

#[path = "common/pose_setup.rs"]
mod pose_setup;

use impmap::control::{Controller, ControllerConfig, Input, Mode};
use impmap::law::nullspace::NullSpaceGains;
use impmap::mapping::Method;
use pose_setup::{gains, panda, sensor, wrench};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing and must stay quick.
    let full = std::env::args().any(|a| a == "--bench");
    let n: usize = if full { 1_000_000 } else { 1000 };
    let (chain, q0) = panda();
    let mut cfg = ControllerConfig::new(&chain, Mode::Joint(Method::Ldmm), gains(), q0);
    cfg.nullspace = Some(NullSpaceGains::scalar(0.2, 4.0, 10.0).unwrap());
    cfg.sensor = sensor();
    let mut ctrl = Controller::new(cfg).unwrap();
    let mut out = ctrl.rest_output();
    let mut samples = Vec::with_capacity(n);
    let mut held = 0u64;
    for k in 0..n as u64 {
        let w = wrench(k);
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
