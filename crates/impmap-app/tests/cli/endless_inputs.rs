//! Every input is checked before it is read: a file that is not a regular file (`/dev/zero`,
//! a pipe, a folder) is refused, and so is one larger than the input cap of 256 MiB, each
//! naming the file — as a scenario, an experiment file, a force log, a sweep file, a URDF, and
//! for `check`. The runs are made under a 2 GB address-space limit, so a reader that reads
//! without bound fails the test instead of the machine.

use crate::common;
use common::*;
use std::path::Path;
use std::process::Output;

/// `impmap args` in `cwd` with its address space limited to 2 GB.
fn limited(cwd: &Path, args: &[&str]) -> Output {
    std::process::Command::new("sh")
        .current_dir(cwd)
        .arg("-c")
        .arg("ulimit -v 2000000; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_impmap"))
        .args(args)
        .output()
        .expect("sh runs")
}

fn refused(cwd: &Path, args: &[&str], code: i32, says: &str) {
    let o = limited(cwd, args);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {}", stderr(&o));
    assert!(
        stderr(&o).contains(says),
        "{args:?}: expected {says:?} in {}",
        stderr(&o)
    );
}

const NOT_REGULAR: &str = "/dev/zero: not a regular file (a device, a pipe or a folder); give impmap a file";

#[cfg(unix)]
#[test]
fn dev_zero_is_refused_as_every_kind_of_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("push.csv"),
        include_str!("../../../../scenarios/example-push.csv"),
    )
    .unwrap();
    for args in [
        &["simulate", "/dev/zero", "--out", "o"][..],
        &["check", "/dev/zero"],
        &["experiment", "/dev/zero", "--out", "o"],
        &["replay", "/dev/zero", "--out", "o"],
        &["replay", "push.csv", "--config", "/dev/zero", "--out", "o"],
        &["sweep", "/dev/zero", "--out", "o"],
    ] {
        refused(dir.path(), args, 1, NOT_REGULAR);
    }
    // A URDF is refused where it is named, by the URDF reader (exit 2, as every URDF refusal).
    refused(
        dir.path(),
        &["kinematics", "--urdf", "/dev/zero", "--tip", "t", "--q", "0"],
        2,
        "/dev/zero: not a regular file",
    );
    let ur5 = include_str!("../../../../scenarios/ur5-pose.toml");
    let at = ur5.find("urdf = ").unwrap();
    let end = at + ur5[at..].find('\n').unwrap();
    let text = format!("{}urdf = \"/dev/zero\"{}", &ur5[..at], &ur5[end..]);
    std::fs::write(dir.path().join("arm.toml"), text).unwrap();
    // Named in a scenario, at the scenario's line of `robot.urdf`.
    refused(
        dir.path(),
        &["simulate", "arm.toml", "--out", "o"],
        1,
        "`robot.urdf`: /dev/zero: not a regular file",
    );
    assert!(!dir.path().join("o").exists());
}

#[test]
fn a_file_beyond_the_input_cap_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    // Sparse: no disk is used.
    let big = std::fs::File::create(dir.path().join("big.toml")).unwrap();
    big.set_len((256 << 20) + 1).unwrap();
    let says = "big.toml: 268435457 bytes; an input file may have at most 268435456 bytes (256 MiB)";
    refused(dir.path(), &["simulate", "big.toml", "--out", "o"], 1, says);
    refused(dir.path(), &["check", "big.toml"], 1, says);
    std::fs::rename(dir.path().join("big.toml"), dir.path().join("big.csv")).unwrap();
    refused(
        dir.path(),
        &["replay", "big.csv", "--out", "o"],
        1,
        "big.csv: 268435457 bytes; an input file may have at most 268435456 bytes (256 MiB)",
    );
    assert!(!dir.path().join("o").exists());
}
