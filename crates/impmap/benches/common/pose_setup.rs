//! The setup shared by the pose-task controller benchmarks (`controller_pose`,
//! `controller_tail`): the Panda and the UR5 from their URDFs with their equilibria, the
//! 6-D gains, the six-axis sensor processing and the raw reading of each cycle.

// Each benchmark uses part of the setup.
#![allow(dead_code)]

use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::SensorConfig;
use impmap::robot::{chain_from_urdf_file, so3, Chain, ChainSelection};
use impmap::{CartesianGains, Vector};
use std::path::PathBuf;

/// `rel` from the repository root.
fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

/// The Panda to `panda_hand_tcp`, fingers locked, normalised at its equilibrium.
pub fn panda() -> (Chain<7>, Vector<7>) {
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

/// The UR5 to `tool0`, normalised at its equilibrium.
pub fn ur5() -> (Chain<6>, Vector<6>) {
    let spec = chain_from_urdf_file(&repo("robots/ur5/ur5.urdf"), &ChainSelection::to_tip("tool0")).unwrap();
    let q0 = Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4]);
    (Chain::<6>::new(&spec).unwrap().with_reference(&q0).unwrap(), q0)
}

/// 6×6 pose-task gains: `[linear; angular]` blocks.
pub fn gains() -> CartesianGains<6> {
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
