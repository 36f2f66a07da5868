//! A run never replaces its own inputs: `replay commands.csv --out .`, a force log named
//! `timeseries.csv` in the output folder, an experiment file named `experiment.toml` there, and
//! an output folder reached through a symlink are all refused before anything runs, naming the
//! input and the output; the inputs are left byte for byte. An input that no output shares a
//! name with may sit in the output folder.

use crate::common;
use common::*;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `args` in `dir`, expects exit code 2 and a message naming `input` and `output`, and
/// checks `input` still holds `text`.
fn refused(dir: &std::path::Path, args: &[&str], input: &str, output: &str, text: &str) {
    let o = impmap(dir, args);
    assert_eq!(o.status.code(), Some(2), "{args:?} accepted: {}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(input) && err.contains(output) && err.contains("would be replaced"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join(input)).unwrap(),
        text,
        "{input} changed"
    );
}

#[test]
fn replay_into_its_own_log_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let log = std::fs::read_to_string(repo().join("scenarios/example-push.csv")).unwrap();
    std::fs::write(dir.path().join("commands.csv"), &log).unwrap();
    refused(
        dir.path(),
        &["replay", "commands.csv", "--out", "."],
        "commands.csv",
        "./commands.csv",
        &log,
    );
    // The same log under another name replays into the same folder.
    std::fs::write(dir.path().join("push.csv"), &log).unwrap();
    let o = impmap(dir.path(), &["replay", "push.csv", "--out", "."]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(dir.path().join("push.csv")).unwrap(), log);
}

#[test]
fn a_force_log_or_experiment_file_in_the_output_folder_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let res = dir.path().join("res");
    std::fs::create_dir(&res).unwrap();
    let log = "t,Fx,Fy\n0,0,0\n1,0,-5\n2,0,0\n";
    std::fs::write(res.join("timeseries.csv"), log).unwrap();
    let t = first_pulse_only(CANONICAL);
    let start = t.find("\n[[force.segments]]").unwrap() + 1;
    let end = start + t[start..].find("\n[simulation]").unwrap();
    let t = format!("{}csv = \"res/timeseries.csv\"\n{}", &t[..start], &t[end..]);
    let t = replace_line(&t, "end_time =", "end_time = 2.0");
    std::fs::write(dir.path().join("s.toml"), &t).unwrap();
    refused(
        dir.path(),
        &["simulate", "s.toml", "--out", "res"],
        "res/timeseries.csv",
        "res/timeseries.csv",
        log,
    );

    let exp = std::fs::read_to_string(repo().join("scenarios/paper-experiment.toml")).unwrap();
    std::fs::write(res.join("experiment.toml"), &exp).unwrap();
    refused(
        dir.path(),
        &["experiment", "res/experiment.toml", "--out", "res"],
        "res/experiment.toml",
        "res/experiment.toml",
        &exp,
    );
}

#[cfg(unix)]
#[test]
fn an_output_folder_reached_through_a_symlink_counts() {
    let dir = tempfile::tempdir().unwrap();
    let t = replace_line(&first_pulse_only(CANONICAL), "end_time =", "end_time = 1.0");
    std::fs::write(dir.path().join("scenario.toml"), &t).unwrap();
    std::os::unix::fs::symlink(dir.path(), dir.path().join("link")).unwrap();
    refused(
        dir.path(),
        &["simulate", "scenario.toml", "--out", "link"],
        "scenario.toml",
        "link/scenario.toml",
        &t,
    );
    // A scenario of another name may live in its output folder.
    std::fs::write(dir.path().join("mine.toml"), &t).unwrap();
    let o = impmap(dir.path(), &["simulate", "mine.toml", "--out", "link"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(dir.path().join("mine.toml")).unwrap(), t);
}

/// A run's cleanup of the previous run's outputs never removes what the run reads: an
/// experiment's `experiment.toml`, replayed from its own folder into that folder, stays byte
/// for byte, whether named directly or through a symlink from elsewhere.
#[test]
fn a_replay_keeps_the_experiment_file_it_reads_from_the_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    let exp = std::fs::read_to_string(repo().join("scenarios/paper-experiment.toml")).unwrap();
    let exp = replace_line(&exp, "end_time = 20.0", "end_time = 2.0");
    std::fs::write(dir.path().join("e.toml"), &exp).unwrap();
    let log = std::fs::read_to_string(repo().join("scenarios/example-push.csv")).unwrap();
    std::fs::write(dir.path().join("push.csv"), &log).unwrap();
    let o = impmap(dir.path(), &["experiment", "e.toml", "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let copy = dir.path().join("res/experiment.toml");
    assert_eq!(std::fs::read_to_string(&copy).unwrap(), exp);
    let o = impmap(
        dir.path(),
        &[
            "replay",
            "push.csv",
            "--config",
            "res/experiment.toml",
            "--out",
            "res",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&copy).unwrap(), exp, "the input changed");
    // The experiment's figures, which the replay does not read, are stale and go.
    assert!(!listing(&dir.path().join("res"))
        .iter()
        .any(|n| n.ends_with(".svg")));

    // The same through a symlink outside the folder.
    let o = impmap(dir.path(), &["experiment", "e.toml", "--out", "res2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(
            dir.path().join("res2/experiment.toml"),
            dir.path().join("cfg.toml"),
        )
        .unwrap();
        let o = impmap(
            dir.path(),
            &["replay", "push.csv", "--config", "cfg.toml", "--out", "res2"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            std::fs::read_to_string(dir.path().join("res2/experiment.toml")).unwrap(),
            exp
        );
    }
}
