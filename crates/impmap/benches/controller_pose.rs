//! One `Controller::update` of the 7-joint Panda on its 6-D pose task at 1 kHz (issue 9
//! target: ≤ 3 µs median): LDMM with null-space impedance, ode3, one sub-step, and the six-axis
//! sensor processing (mount, 1 kg tool gravity compensation at the current tip rotation,
//! 30 Hz low-pass, dead band, range check) — plus SMM, CCT and CIC mode with damped-least-squares
//! inverse kinematics, and the UR5's LDMM for comparison. The push turns in 3-D and twists,
//! rising and falling over 4 s, so the state keeps changing.

#[path = "common/pose_setup.rs"]
mod pose_setup;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use impmap::control::ik::DampedLeastSquares;
use impmap::control::{Controller, ControllerConfig, Input, InverseKinematics, Mode};
use impmap::law::nullspace::NullSpaceGains;
use impmap::mapping::Method;
use impmap::robot::{Pose, SerialChain};
use pose_setup::{gains, panda, sensor, ur5, wrench};

fn bench_one<R, K, const N: usize>(c: &mut Criterion, name: &str, mut ctrl: Controller<R, N, 6, K>)
where
    R: SerialChain<N, 6, Pose = Pose>,
    K: InverseKinematics<N, 6, Pose>,
{
    let mut out = ctrl.rest_output();
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            let input = Input::new(wrench(k), 1e-3);
            black_box(ctrl.update(black_box(&input), &mut out));
        })
    });
}

fn bench_update(c: &mut Criterion) {
    let (p, q0) = panda();
    for (name, m) in [
        ("controller_update_pose/panda/ldmm_nullspace_sensor", Method::Ldmm),
        ("controller_update_pose/panda/smm_nullspace_sensor", Method::Smm),
        ("controller_update_pose/panda/cct_nullspace_sensor", Method::Cct),
    ] {
        let mut cfg = ControllerConfig::new(&p, Mode::Joint(m), gains(), q0);
        cfg.nullspace = Some(NullSpaceGains::scalar(0.2, 4.0, 10.0).unwrap());
        cfg.sensor = sensor();
        bench_one(c, name, Controller::new(cfg).unwrap());
    }
    let mut cfg = ControllerConfig::new(&p, Mode::Cic, gains(), q0);
    cfg.sensor = sensor();
    bench_one(
        c,
        "controller_update_pose/panda/cic_dls_sensor",
        Controller::with_inverse_kinematics(cfg, DampedLeastSquares::new(&p)).unwrap(),
    );
    let (u, q0) = ur5();
    let mut cfg = ControllerConfig::new(&u, Mode::Joint(Method::Ldmm), gains(), q0);
    cfg.sensor = sensor();
    bench_one(
        c,
        "controller_update_pose/ur5/ldmm_sensor",
        Controller::new(cfg).unwrap(),
    );
}

criterion_group!(benches, bench_update);
criterion_main!(benches);
