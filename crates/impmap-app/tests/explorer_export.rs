//! The explorer (issue 11) downloads its state as a scenario file; `impmap simulate` must
//! accept that file and reproduce the explorer's summary. On one platform the two run the same
//! code on the same numbers, so the `models` and `cic` blocks must agree bit for bit.

use impmap_wasm::state::{validate, State};
use impmap_wasm::{run, toml};
use serde_json::Value;
use std::process::Command;

fn varied() -> State {
    let mut s = State::canonical();
    s.robot.kind = "planar-2r".into();
    s.robot.link_lengths = Some([0.45, 0.35]);
    s.equilibrium_deg = [15.5, 72.25];
    s.gains.mass = [[8.0, 1.5], [1.5, 12.0]];
    s.gains.stiffness = [[150.0, 20.0], [20.0, 80.0]];
    s.gains.damping_ratio = Some(0.7);
    s.force[0].shape = "trapezoid".into();
    s.force[0].rise = Some(0.75);
    s.force[0].direction = [0.3, -0.8];
    s.force[0].amplitude = 35.0;
    s.force[1].shape = "ramp".into();
    s.force[1].direction = [-0.6427876096865393, 0.766044443118978];
    s.solver = "ode5".into();
    s.step = 5e-4;
    s.end_time = 17.3;
    s
}

fn singular() -> State {
    let mut s = State::canonical();
    s.equilibrium_deg = [0.0, 30.0];
    s.force.truncate(1);
    s.force[0].amplitude = 60.0;
    s.force[0].direction = [1.0, 0.2];
    s.end_time = 8.0;
    s
}

#[test]
fn exported_scenarios_reproduce_the_explorers_summary() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, state) in [
        ("canonical", State::canonical()),
        ("varied", varied()),
        ("singular", singular()),
    ] {
        let setup = validate(&state).unwrap_or_else(|e| panic!("{name}: {e}"));
        let engine = run::run(&setup).expect("runs");
        // Through text, as summary.json is read back: the same numbers print the same digits,
        // which then parse alike.
        let engine: Value =
            serde_json::from_str(&serde_json::to_string(&engine.summary).expect("json")).expect("json");

        let file = dir.path().join(format!("{name}.toml"));
        std::fs::write(&file, toml::scenario_toml(&state).expect("toml")).expect("write");
        let out = dir.path().join(name);
        let status = Command::new(env!("CARGO_BIN_EXE_impmap"))
            .arg("simulate")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("impmap runs");
        // Exit code 3 when a joint model stopped (4 when the reference did); the summary is
        // written either way.
        let stopped = engine["models"]
            .as_object()
            .expect("models")
            .values()
            .any(|m| m["failure"].is_object());
        let expected = if engine["cic"]["failure"].is_object() {
            4
        } else if stopped {
            3
        } else {
            0
        };
        assert_eq!(
            status.status.code(),
            Some(expected),
            "{name}: {}",
            String::from_utf8_lossy(&status.stderr)
        );
        let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
        let cli: Value = serde_json::from_str(&text).expect("json");
        for key in [
            "models",
            "cic",
            "gains",
            "solver",
            "step",
            "steps",
            "end_time",
            "output_interval",
            "samples",
            "robot",
            "link_lengths",
            "scenario",
        ] {
            assert_eq!(engine[key], cli[key], "{name}: `{key}`");
        }
        if name == "singular" {
            assert!(cli["models"]["SMM"]["failure"].is_object(), "{name}: SMM stops");
        }
    }
}
