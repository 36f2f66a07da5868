//! A file of another kind than the command reads (issue 24): a sweep given to `simulate`, an
//! experiment to `sweep`, a scenario to `experiment`, ... was refused with "unknown field"; it
//! is now named for what it is, with the command that reads it, exit 2 (a usage error).

use crate::common;
use common::*;
use std::path::PathBuf;

fn shipped(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
        .display()
        .to_string()
}

fn refused(args: &[&str], says: &str) {
    let dir = tempfile::tempdir().unwrap();
    let o = impmap(dir.path(), args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains(says), "{args:?}: {err}");
    assert!(!err.contains("unknown field"), "{args:?}: {err}");
}

#[test]
fn each_command_names_a_file_of_another_kind_and_the_command_that_reads_it() {
    let sweep = shipped("sweep-fum-scara.toml");
    let sweep_ur5 = shipped("sweep-ur5.toml");
    let experiment = shipped("paper-experiment.toml");
    let panda = shipped("panda-experiment.toml");
    let scenario = shipped("paper-simulation.toml");
    let ur5 = shipped("ur5-pose.toml");
    refused(
        &["simulate", &sweep, "--out", "o"],
        &format!("{sweep}: this is a sweep file (it has a [sweep] table), not a scenario file; use `impmap sweep {sweep}`"),
    );
    refused(
        &["simulate", &sweep_ur5, "--out", "o"],
        &format!("use `impmap sweep {sweep_ur5}`"),
    );
    refused(
        &["simulate", &experiment, "--out", "o"],
        &format!("this is an experiment file (it has [controller], [plant] or [operator]), not a scenario file; use `impmap experiment {experiment}`"),
    );
    refused(
        &["simulate", &panda, "--out", "o"],
        &format!("use `impmap experiment {panda}`"),
    );
    refused(
        &["sweep", &experiment, "--out", "o"],
        &format!("not a sweep file; use `impmap experiment {experiment}`"),
    );
    refused(
        &["sweep", &scenario, "--out", "o"],
        &format!("this is a scenario file, not a sweep file; use `impmap simulate {scenario}`"),
    );
    refused(
        &["experiment", &scenario, "--out", "o"],
        &format!("this is a scenario file, not an experiment file; use `impmap simulate {scenario}`"),
    );
    refused(
        &["experiment", &ur5, "--out", "o"],
        &format!("use `impmap simulate {ur5}`"),
    );
    refused(
        &["experiment", &sweep, "--out", "o"],
        &format!("use `impmap sweep {sweep}`"),
    );
    let log = shipped("example-push.csv");
    refused(
        &["replay", &log, "--config", &scenario, "--out", "o"],
        &format!("this is a scenario file, not an experiment file; use `impmap simulate {scenario}`"),
    );
}
