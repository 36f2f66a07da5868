//! Shared helpers: repository paths, fixture reading, building chains from the shipped robots.

use impmap::robot::{chain_from_urdf_file, AnyChain, Chain, ChainSelection, ChainSpec};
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
