//! One `Controller::update` of the 2-DOF FUM SCARA arm at 1 kHz, per mode (target for LDMM:
//! ≤ 200 ns median), with the paper's Table 2 gains, ode3, a low-pass filter and axis
//! selection on, under a slowly varying push.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use impmap::control::{Controller, ControllerConfig, Input, Mode, Output, SensorConfig};
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::{CartesianGains, Vector};

fn bench_update(c: &mut Criterion) {
    let gains = CartesianGains::diagonal([25.0; 2], [125.0; 2], [50.0; 2]).unwrap();
    let q0 = Vector::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    let mut group = c.benchmark_group("controller_update");
    for (name, mode) in [
        ("ldmm", Mode::Joint(Method::Ldmm)),
        ("smm", Mode::Joint(Method::Smm)),
        ("cct", Mode::Joint(Method::Cct)),
        ("cic", Mode::Cic),
    ] {
        let mut cfg = ControllerConfig::new(PlanarArm::fum_scara(), mode, gains, q0);
        cfg.sensor = SensorConfig {
            cutoff_hz: Some(20.0),
            ..SensorConfig::default()
        }
        .with_only_axis(1);
        let mut ctrl = Controller::with_inverse_kinematics(cfg, PlanarArm::fum_scara()).unwrap();
        let mut out = Output::default();
        let mut k = 0u64;
        group.bench_function(name, |b| {
            b.iter(|| {
                // A push that rises and falls over 20 s, so the state keeps changing but stays
                // in the workspace however many iterations criterion runs.
                k += 1;
                let phase = (k % 20_000) as f64 * 1e-3;
                let f = -10.0 * (std::f64::consts::PI * phase / 20.0).sin().powi(2);
                let input = Input::new(Vector::<2>::new(0.5, f), 1e-3);
                black_box(ctrl.update(black_box(&input), &mut out));
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_update);
criterion_main!(benches);
