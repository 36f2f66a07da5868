//! One `Controller::update` of the 7-joint Panda on its 6-D pose task at 1 kHz (issue 9
//! target: ≤ 3 µs median): LDMM with null-space impedance, ode3, one sub-step, and the six-axis
//! sensor processing (mount, 1 kg tool gravity compensation at the current tip rotation,
//! 30 Hz low-pass, dead band, range check) — plus SMM, CCT and CIC mode with damped-least-squares
//! inverse kinematics, and the UR5's LDMM for comparison. The push turns in 3-D and twists,
//! rising and falling over 4 s, so the state keeps changing.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use impmap::control::ik::DampedLeastSquares;
use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{Controller, ControllerConfig, Input, InverseKinematics, Mode, SensorConfig};
use impmap::law::nullspace::NullSpaceGains;
use impmap::mapping::Method;
use impmap::robot::{chain_from_urdf_file, so3, Chain, ChainSelection, Pose, SerialChain};
use impmap::{CartesianGains, Vector};
use std::path::PathBuf;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

fn panda() -> (Chain<7>, Vector<7>) {
    let sel = ChainSelection {
        base: None,
        tip: "panda_hand_tcp".into(),
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
    };
    let spec = chain_from_urdf_file(&repo("robots/panda/panda.urdf"), &sel).unwrap();
    let q0 = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]);
    (Chain::<7>::new(&spec).unwrap().with_reference(&q0).unwrap(), q0)
}

fn ur5() -> (Chain<6>, Vector<6>) {
    let spec = chain_from_urdf_file(&repo("robots/ur5/ur5.urdf"), &ChainSelection::to_tip("tool0")).unwrap();
    let q0 = Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4]);
    (Chain::<6>::new(&spec).unwrap().with_reference(&q0).unwrap(), q0)
}

fn gains() -> CartesianGains<6> {
    CartesianGains::diagonal(
        [5.0, 5.0, 5.0, 0.05, 0.05, 0.05],
        [80.0, 80.0, 80.0, 1.5, 1.5, 1.5],
        [300.0, 300.0, 300.0, 10.0, 10.0, 10.0],
    )
    .unwrap()
}

/// The sensor processing of the benchmark: mount, 1 kg tool, low-pass, dead band, range.
pub fn sensor() -> SensorConfig<6> {
    SensorConfig {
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
    }
}

/// The raw reading of cycle `k`: a push that turns and twists, rising and falling over 4 s,
/// on top of the tool's weight (roughly; the controller removes its exact model).
pub fn wrench(k: u64) -> Vector<6> {
    let t = (k % 4000) as f64 * 1e-3;
    let s = (std::f64::consts::PI * t / 4.0).sin().powi(2);
    Vector::<6>::new(
        12.0 * s * (1.3 * t).cos(),
        -9.0 * s,
        6.0 * s - 9.81,
        0.4 * s,
        -0.3 * s,
        0.5 * s * (2.0 * t).cos(),
    )
}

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
