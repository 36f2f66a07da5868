//! Shared helpers: repository paths, fixture reading, building chains from the shipped robots.

use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::robot::{chain_from_urdf_file, AnyChain, Chain, ChainSelection, ChainSpec};
use impmap::{CartesianGains, Vector};
use serde_json::Value;
use std::path::PathBuf;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fixture file of `tests/fixtures/kinematics/`, parsed.
pub fn fixture(name: &str) -> Value {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/fixtures/kinematics/{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// The chain a fixture describes (its URDF, base, tip and locks).
pub fn fixture_spec(fx: &Value) -> ChainSpec {
    let lock = fx["lock"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_f64().unwrap()))
        .collect();
    let sel = ChainSelection {
        base: Some(fx["base"].as_str().unwrap().to_owned()),
        tip: fx["tip"].as_str().unwrap().to_owned(),
        lock,
    };
    chain_from_urdf_file(&repo().join(fx["urdf"].as_str().unwrap()), &sel).unwrap()
}

/// The fixture's chain, compiled.
pub fn fixture_chain(fx: &Value) -> AnyChain {
    AnyChain::new(&fixture_spec(fx)).unwrap()
}

/// A JSON array of numbers.
pub fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A JSON array of rows.
pub fn rows_of(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vec_of).collect()
}

/// The shipped Panda to `panda_hand_tcp`, fingers locked at 0 m.
pub fn panda() -> Chain<7> {
    let sel = ChainSelection {
        base: None,
        tip: "panda_hand_tcp".into(),
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
    };
    Chain::<7>::new(&chain_from_urdf_file(&repo().join("robots/panda/panda.urdf"), &sel).unwrap()).unwrap()
}

/// The UR5's equilibrium of the 6-D tests [rad]: away from its singularities.
pub fn ur5_q0() -> Vector<6> {
    Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4])
}

/// The shipped UR5 to `tool0`, its singularity measure normalised at [`ur5_q0`].
pub fn ur5() -> Chain<6> {
    let spec = chain_from_urdf_file(
        &repo().join("robots/ur5/ur5.urdf"),
        &ChainSelection::to_tip("tool0"),
    )
    .unwrap();
    Chain::<6>::new(&spec).unwrap().with_reference(&ur5_q0()).unwrap()
}

/// 6×6 pose-task gains of the 6-D tests: `[linear; angular]` blocks.
pub fn pose_gains() -> CartesianGains<6> {
    CartesianGains::diagonal(
        [5.0, 5.0, 5.0, 0.05, 0.05, 0.05],
        [80.0, 80.0, 80.0, 1.5, 1.5, 1.5],
        [300.0, 300.0, 300.0, 10.0, 10.0, 10.0],
    )
    .unwrap()
}

/// A 30 N force pulse over 0–1 s, then a 3 N·m moment pulse over 1–2 s, both scaled by `scale`.
pub fn force_then_moment(scale: f64) -> ForceProfile<6> {
    ForceProfile::new(vec![
        ForceSegment::new(
            PulseShape::Sin2,
            0.0,
            1.0,
            30.0 * scale,
            Vector::<6>::new(0.2, -1.0, 0.4, 0.0, 0.0, 0.0),
        )
        .unwrap(),
        ForceSegment::new(
            PulseShape::Sin2,
            1.0,
            1.0,
            3.0 * scale,
            Vector::<6>::new(0.0, 0.0, 0.0, 0.3, -1.0, 0.5),
        )
        .unwrap(),
    ])
}
